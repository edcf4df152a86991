"""Where the host end stands in a control cycle, so that no frame holds up the next SetMotors.

A control loop answers every report with SetMotors. What else goes to the board (the claw, the
LCD, settings) goes behind a cycle's SetMotors, and only if the line has carried it by the time
the next cycle's SetMotors is due, give or take HOLD_SLACK_S: at 9600 baud a 20 ms cycle leaves
8.5 ms of line after an 11-byte SetMotors, and a whole LCD row (25 bytes) behind it would hold
the next one up by 17 ms. A frame held for HOLD_PATIENCE_S takes the next gap whole, right
behind a cycle's motors, where it costs the next cycle least. Pure: times are passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ._host_types import Handle

__all__ = ["HOLD_PATIENCE_S", "HOLD_SLACK_S", "ControlCycle"]

HOLD_SLACK_S = 0.004
HOLD_PATIENCE_S = 0.2


@dataclass(slots=True)
class ControlCycle:
    motors_sent_at: float = float("-inf")
    report_at: float = float("-inf")  # the latest report's arrival
    # When the next report can arrive at the earliest: the board's schedule from the latest
    # report's stamp, plus the report's time on the line (the host end works it out).
    next_report_at: float = float("inf")
    gap_used: bool = False  # a frame went behind the latest SetMotors
    starved: Handle | None = None  # waited too long: goes at the next chance the pacing gives

    def reported(self, now: float, next_report_at: float) -> None:
        self.report_at, self.next_report_at = now, next_report_at

    def motors_sent(self, now: float) -> None:
        self.motors_sent_at, self.gap_used = now, False

    def running(self, now: float, period_s: float) -> bool:
        """Reports are being answered with SetMotors."""
        return now - self.motors_sent_at <= 2 * period_s

    def next_motors_at(self, now: float, period_s: float) -> float:
        """At once if the latest report has not been answered yet, else when the next report
        can arrive (a later one, if that time has passed without it)."""
        if self.motors_sent_at < self.report_at:
            return self.report_at
        late = max(0.0, now - self.next_report_at)
        return self.next_report_at + math.ceil(late / period_s) * period_s

    def choose(
        self, handle: Handle, now: float, period_s: float, done_at: float
    ) -> tuple[bool, float | None]:
        """Whether ``handle`` (its frame off the line at ``done_at`` if written now) may go
        while the loop runs; if not, until when it may wait (None: the next SetMotors decides)."""
        if handle is self.starved or done_at <= self.next_motors_at(now, period_s) + HOLD_SLACK_S:
            return True, None
        patience_ends = handle.decided_at + HOLD_PATIENCE_S
        if now < patience_ends:
            return False, patience_ends
        if self._gap_begins(now, period_s):
            self.starved = handle
            return True, None
        return False, self.motors_sent_at + 2 * period_s + 1e-6  # (when the loop has ended)

    def _gap_begins(self, now: float, period_s: float) -> bool:
        """The latest report is answered, nothing has gone behind its SetMotors yet, and the
        cycle is in its first half (the next SetMotors is as far off as it gets)."""
        answered = self.motors_sent_at >= self.report_at
        early = now - self.motors_sent_at < period_s / 2
        return answered and early and not self.gap_used
