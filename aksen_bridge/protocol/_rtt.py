"""Retransmit timeout from measured round trips (RFC 6298, as Klipper's serialqueue does)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["RttEstimator"]


@dataclass(slots=True)
class RttEstimator:
    """Smoothed round trip and its variance; ``rto`` = SRTT + 4 RTTVAR within [floor, ceiling],
    doubled on each timeout until a fresh sample arrives.

    Samples come only from frames sent once (Karn's rule): the ack of a retransmitted frame
    cannot tell which copy it answers.
    """

    floor_s: float = 0.025
    ceiling_s: float = 1.0
    srtt_s: float | None = None
    rttvar_s: float = 0.0
    backoff: int = 1
    samples: int = 0

    def sample(self, rtt_s: float) -> None:
        if self.srtt_s is None:
            self.srtt_s = rtt_s
            self.rttvar_s = rtt_s / 2
        else:
            self.rttvar_s = 0.75 * self.rttvar_s + 0.25 * abs(self.srtt_s - rtt_s)
            self.srtt_s = 0.875 * self.srtt_s + 0.125 * rtt_s
        self.backoff = 1
        self.samples += 1

    def timed_out(self) -> None:
        """Double the timeout after a retransmission, until an ack brings a fresh sample."""
        self.backoff = min(self.backoff * 2, 64)

    @property
    def rto_s(self) -> float:
        base = self.ceiling_s / 4 if self.srtt_s is None else self.srtt_s + 4 * self.rttvar_s
        return min(max(base, self.floor_s) * self.backoff, self.ceiling_s)
