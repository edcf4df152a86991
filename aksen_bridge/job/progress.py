"""Progress of a running job, one line per finished command, for stderr."""

from __future__ import annotations

import sys
from typing import TextIO

from ..link import Report
from ..pilot import Decision, Phase

__all__ = ["ProgressPrinter"]


class ProgressPrinter:
    """Prints when the phase changes and when a command finishes: commands done of total,
    the command running, board time. Quiet otherwise, so a slow terminal never slows a run."""

    def __init__(self, stream: TextIO | None = None) -> None:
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
            running = f", now {p.command} ({p.step})" if p.command else ""
            self._line(report, f"commands {p.done}/{p.total}{running}")

    def _line(self, report: Report, text: str) -> None:
        print(f"[{report.board_time_ms / 1000:7.1f} s] {text}", file=self.stream, flush=True)
