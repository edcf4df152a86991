"""The planner's results: plain frozen dataclasses, cheap to build and to compare."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Plan", "PlanError", "Step", "Unreachable"]


class PlanError(ValueError):
    """A request the planner cannot serve, such as an unknown strategy."""


@dataclass(frozen=True, slots=True)
class Unreachable:
    """A target station the plan cannot serve, and why."""

    station: int
    reason: str


@dataclass(frozen=True, slots=True)
class Step:
    """One command and where the robot should be after it.

    After a ``W`` the cell is the crossing it backed onto and the heading the one it drives on
    with (the reverse of the one it had): the pilot runs ``W`` together with the next command.
    """

    command: str
    cell: int
    heading: str


@dataclass(frozen=True, slots=True)
class Plan:
    """A delivery run: what to send to the pilot and what to expect while it drives.

    ``path`` holds the cells the robot passes, beginning at the start (one entry per move);
    ``stations`` the stations served, in order; ``expected_time_s`` the cost model's estimate.
    """

    strategy: str
    course: str
    start: int
    commands: str
    path: tuple[int, ...]
    steps: tuple[Step, ...]
    stations: tuple[int, ...]
    unreachable: tuple[Unreachable, ...]
    expected_time_s: float

    @property
    def reason(self) -> str | None:
        """Why the plan is empty, or None when it serves a station."""
        if self.stations:
            return None
        if not self.unreachable:
            return "the job names no station"
        return "no station is reachable: " + "; ".join(
            f"{u.station}: {u.reason}" for u in self.unreachable
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "strategy": self.strategy,
            "course": self.course,
            "start": self.start,
            "commands": self.commands,
            "path": list(self.path),
            "stations": list(self.stations),
            "unreachable": [{"station": u.station, "reason": u.reason} for u in self.unreachable],
            "expected_time_s": self.expected_time_s,
            "steps": [
                {"command": s.command, "cell": s.cell, "heading": s.heading} for s in self.steps
            ],
            "reason": self.reason,
        }
