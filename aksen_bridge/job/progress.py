"""Progress of a running job, one line per finished command, for stderr."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TextIO

from ..link import Report
from ..pilot import Decision, Phase
from ..planner import Plan

__all__ = ["ProgressPrinter", "deliveries_done"]


def deliveries_done(plan: Plan, commands_done: int) -> list[int]:
    """The stations whose drop ``G`` is among the first ``commands_done`` commands."""
    out: list[int] = []
    for step in plan.steps[:commands_done]:
        if step.command == "G" and step.cell in plan.stations and step.cell not in out:
            out.append(step.cell)
    return out


class ProgressPrinter:
    """Prints when the phase changes and when a command finishes: commands done of total, the
    deliveries so far, the command running, board time. Quiet otherwise, so a slow terminal
    never slows a run. ``plans`` (by start letter) lets it count the deliveries."""

    def __init__(
        self, plans: Mapping[str, Plan] | None = None, stream: TextIO | None = None
    ) -> None:
        self.plans = plans or {}
        self.stream = stream or sys.stderr
        self._done = -1
        self._phase: Phase | None = None

    def __call__(self, decision: Decision, report: Report) -> None:
        p = decision.progress
        if decision.phase is not self._phase:
            self._phase = decision.phase
            start = f", start {decision.start}" if decision.start else ""
            self._line(report, f"{decision.phase.value}{start}")
        if p.done != self._done and decision.phase is Phase.DRIVING:
            self._done = p.done
            plan = self.plans.get(decision.start or "")
            served = ""
            if plan is not None:
                served = f", delivered {len(deliveries_done(plan, p.done))}/{len(plan.stations)}"
            running = f", now {p.command} ({p.step})" if p.command else ""
            self._line(report, f"commands {p.done}/{p.total}{served}{running}")

    def _line(self, report: Report, text: str) -> None:
        print(f"[{report.board_time_ms / 1000:7.1f} s] {text}", file=self.stream, flush=True)
