"""Whether the report stream still carries enough to drive on: a link so noisy that most reports
are lost leaves the pilot blind between readings, and the safe end is to stop the robot and
say so, before it wanders off the line into a barrier."""

from __future__ import annotations

from collections import deque

__all__ = ["ReportLoss"]


class ReportLoss:
    """Counts the reports that arrive in a sliding window of board time against those the
    stream's period promises. With drops and corruption each at ``r`` per byte an 18-byte
    report survives (1 - r)^36: about 70 % at 1 %, 31 % at 3 % (measured over whole lockstep
    deliveries: 31 to 33 % on average, 21 % in the worst 4 s window of a run), 2 % at 10 %.
    The floor, 15 % over 4 s, stops a drive at 10 % within a window and lets 3 % go on. It
    was 22 % while the robot drove on between reports however far apart they came; with
    stop-and-go (pilot/_lossy.py) it moves at most a burst per report, so a thin stream slows
    it down rather than leaving it blind, and half the 3 % deliveries no longer stop at a
    worst window of 21 %."""

    def __init__(self, period_ms: int, *, window_ms: int = 4000, least: float = 0.15) -> None:
        self.period_ms = max(1, period_ms)
        self.window_ms = window_ms
        self.least = least
        self._seen: deque[tuple[int, int]] = deque()  # (board ms, reports arrived so far)
        self._first: int | None = None

    def note(self, board_ms: int, arrived: int) -> str | None:
        """Take the report of ``board_ms``, with the link's count of reports ``arrived`` so
        far (the link's, not the ones this loop took: a loop that falls behind drops the
        oldest from its queue, which is no fault of the wire); a failure message once too few
        arrived over the window."""
        if self._first is None:
            self._first = board_ms
        seen = self._seen
        seen.append((board_ms, arrived))
        while seen[0][0] <= board_ms - self.window_ms:
            seen.popleft()
        if board_ms - self._first < self.window_ms:
            return None  # not a whole window yet
        share = (arrived - seen[0][1] + 1) * self.period_ms / self.window_ms
        if share >= self.least:
            return None
        return (
            f"link too noisy: {share:.0%} of the reports arrived over the last "
            f"{self.window_ms / 1000:g} s of board time (at least {self.least:.0%} needed "
            f"to drive); the robot was stopped"
        )
