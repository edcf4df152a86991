"""A sensor report as the link hands it up, made from the host end's ReportArrived. Apart from
link.py (asyncio), so the compiled build (``aksen_bridge/_compiled``) can take it with the
lockstep's hot path: every control cycle builds one."""

from __future__ import annotations

from dataclasses import dataclass

from ..protocol import quick_init
from ..protocol.host import ReportArrived

__all__ = ["Report", "report_of"]


@quick_init
@dataclass(frozen=True, slots=True)
class Report:
    """A sensor report as the link hands it up: the board time unwrapped to a running count of
    milliseconds since the link first heard this board, and the analog values by channel."""

    board_time_ms: int
    analog: dict[int, int]
    digital: int
    dips: int
    watchdog_hold: bool
    estop_hold: bool
    board_rx_error: bool
    ack: int
    received_at: float  # the event loop's clock, for latency figures only
    # The board's edge counters (mod 16): a crossing counted there survives lost reports.
    counts: tuple[int, ...] = (0, 0)


def report_of(event: ReportArrived, now: float) -> Report | None:
    """The Report a ReportArrived hands up (arrived at ``now``); None for the host end's own
    (a clock reading) and for a stream not asked for."""
    if not event.configured:
        return None
    r = event.report
    return Report(
        board_time_ms=event.board_time_ms,
        analog=dict(zip(event.channels, r.analog, strict=False)),
        digital=r.digital,
        dips=r.dips,
        watchdog_hold=r.watchdog_hold,
        estop_hold=r.estop_hold,
        board_rx_error=r.rx_error,
        ack=r.ack,
        received_at=now,
        counts=r.counts,
    )
