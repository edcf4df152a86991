"""Progress of a running job, one line per finished command, for stderr."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TextIO

from ..link import Report
from ..pilot import Decision, Phase
from ..planner import Plan
from ..wiring import Wiring

__all__ = ["ProgressPrinter", "deliveries_done", "waiting_for"]


def deliveries_done(plan: Plan, commands_done: int) -> list[int]:
    """The stations whose drop ``G`` is among the first ``commands_done`` commands."""
    out: list[int] = []
    for step in plan.steps[:commands_done]:
        if step.command == "G" and step.cell in plan.stations and step.cell not in out:
            out.append(step.cell)
    return out


def waiting_for(wiring: Wiring, report: Report) -> tuple[tuple[bool, bool], str]:
    """What the pilot waits for before it drives, as the seed's start does: the arm switch and
    the lamp, or the no-lamp switch; and what the board shows of them now (the arm switch and
    the lamp as a key, to tell a change from sensor noise)."""
    dips = report.dips
    armed = bool(dips >> wiring.dip_arm & 1)
    reading = report.analog.get(wiring.light)
    lamp = reading is not None and wiring.lamp_seen(reading)
    now = (
        f"DIP {wiring.dip_arm} (arm) {'on' if armed else 'off'}, lamp "
        f"{'seen' if lamp else 'not seen'} (light sensor {reading if reading is not None else '-'})"
    )
    return (armed, lamp), (
        f"waiting for DIP {wiring.dip_arm} (arm) on and the start lamp, or DIP "
        f"{wiring.dip_no_lamp} on to start without the lamp; now {now}"
    )


class ProgressPrinter:
    """Prints when the phase changes and when a command finishes: commands done of total, the
    deliveries so far, the command running, board time. While the pilot waits at the start it
    says what for (the arm switch and the lamp, or the no-lamp switch: ``wiring`` names them),
    again whenever the switches or the lamp change. Quiet otherwise, so a slow terminal never
    slows a run. ``plans`` (by start letter) lets it count the deliveries; ``fixed_start`` says
    the start letter was fixed by the user, so DIP 0 is not read."""

    def __init__(
        self, plans: Mapping[str, Plan] | None = None, stream: TextIO | None = None, *,
        wiring: Wiring | None = None, fixed_start: str | None = None,
    ) -> None:  # fmt: skip
        self.plans = plans or {}
        self.stream = stream or sys.stderr
        self.wiring = wiring or Wiring()
        self.fixed_start = fixed_start
        self._done = -1
        self._phase: Phase | None = None
        self._waiting: tuple[bool, bool] | None = None

    def __call__(self, decision: Decision, report: Report) -> None:
        p = decision.progress
        if decision.phase is not self._phase:
            self._phase = decision.phase
            start = f", start {decision.start}" if decision.start else ""
            if decision.start and self.fixed_start == decision.start:
                start += f" (fixed, DIP {self.wiring.dip_start_b} not read)"
            self._line(report, f"{decision.phase.value}{start}")
        if decision.phase is Phase.WAITING:
            key, text = waiting_for(self.wiring, report)
            if key != self._waiting:
                self._waiting = key
                self._line(report, text)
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
