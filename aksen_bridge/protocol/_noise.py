"""Damaged frames as a sign of life: a board whose frames arrive broken is there, on a noisy
line (or at another baud rate), which is not the silence of a pulled cable.

At 3 % of the bytes dropped and 3 % corrupted each way, about one handshake try in eight gets
through and a reply to a keepalive Ping about one in three: the 5 s handshake failed one
delivery in ten and the 1 s silence rule, while reports were still off, one in twelve
(lockstep, 60 noise seeds). While damaged frames keep coming the host end therefore goes on
longer, up to ``give_up_s``, and retries the handshake at its first pace (tries decide on such
a line, not patience); with nothing at all arriving it keeps its short times. Either way the
message says which it was.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["LineNoise"]


@dataclass(slots=True)
class LineNoise:
    """Damaged frames since the last good one, and when the latest arrived."""

    damaged: int = 0
    last_at: float | None = None

    def damaged_frame(self, now: float) -> None:
        self.damaged += 1
        self.last_at = now

    def good_frame(self) -> None:
        self.damaged = 0
        self.last_at = None

    def silent_after(self, last_good: float, quiet_s: float, longest_s: float) -> float:
        """When the line counts as silent: ``quiet_s`` after the last frame of any kind, good
        or damaged, but no later than ``longest_s`` after the last good one."""
        heard = last_good if self.last_at is None else max(last_good, self.last_at)
        return max(last_good + quiet_s, min(heard + quiet_s, last_good + longest_s))

    def why(self, quiet_s: float, for_s: float) -> str:
        """Why the line counts as silent after ``for_s`` (``quiet_s``: the silence rule)."""
        if not self.damaged:
            return f"no frame from the board for {quiet_s:g} s"
        return (
            f"no good frame from the board for {for_s:.1f} s: {self.damaged} damaged frames "
            "arrived meanwhile, the line is too noisy"
        )
