"""Link statistics: counted as frames pass, read as a snapshot every second."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from ..protocol import FrameErrorKind

__all__ = ["LinkStats"]


@dataclass
class LinkStats:
    """Running totals since the link was created. ``line()`` is the one-line log form."""

    frames_rx: int = 0
    frames_tx: int = 0
    bytes_rx: int = 0
    bytes_tx: int = 0
    reports: int = 0
    retransmits: int = 0
    naks: int = 0
    handshakes: int = 0
    resets: int = 0
    reconnects: int = 0
    rx_errors: dict[str, int] = field(default_factory=lambda: {k.value: 0 for k in FrameErrorKind})
    board_rx_errors: int = 0  # reports whose flag says the board dropped a frame of ours
    stale_reports: int = 0  # reports whose flag says a SetMotors arrived past its deadline
    expired: int = 0  # SetMotors dropped in the host end: past their deadline before sending
    superseded: int = 0  # SetMotors replaced by a newer one before they went out
    setpoint_repeats: int = 0  # SetMotors sent a second time: no newer one came in time
    estops_sent: int = 0
    line_cuts: int = 0  # e-stops that had the OS discard the frame in progress
    keepalives: int = 0
    rtt_ms: float | None = None
    rto_ms: float = 0.0
    connected: bool = False

    def snapshot(self) -> dict[str, Any]:
        data = asdict(self)
        data["rx_errors_total"] = sum(self.rx_errors.values())
        return data

    def line(self) -> str:
        rtt = "-" if self.rtt_ms is None else f"{self.rtt_ms:.1f}"
        errors = sum(self.rx_errors.values())
        return (
            f"link: rx {self.frames_rx} frames/{self.bytes_rx} B, tx {self.frames_tx} frames/"
            f"{self.bytes_tx} B, reports {self.reports}, rx errors {errors}, board rx errors "
            f"{self.board_rx_errors}, retransmits {self.retransmits}, naks {self.naks}, "
            f"rtt {rtt} ms, rto {self.rto_ms:.0f} ms, resets {self.resets}, "
            f"reconnects {self.reconnects}, stale {self.stale_reports}, expired {self.expired}"
        )
