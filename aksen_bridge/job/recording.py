"""The host's side of a run record (the format: aksen_bridge/record).

On a real port the host's side is the whole record: every frame both ways as the link wrote and
read it, with the board time the host knew then; every report the pilot got and its decision
on it; and the job's events as the host believes them (the phase, each crossing the pilot
counted, each drop it finished, board resets). With the emulator behind the link, the
emulator writes the frames (as its wire delivered them) and the world's events into the same
file, and the host adds its reports, decisions and events. The job's lines:

- header ``run``: ``course``, ``strategy``, ``profile``, ``config`` (RobotConfig), ``plans`` (by
  start letter, Plan.to_dict), ``start`` (the letter fixed, or null: DIP 0 picks),
  ``wait_for_start``, ``board``;
- ``report``: ``t``, ``board_ms``, ``analog`` (channel -> value), ``digital``, ``dips``,
  ``watchdog``, ``estop``, ``counts``;
- ``decision``: ``t``, ``board_ms``, ``phase``, ``motors``, ``start``, ``done``, ``total``,
  ``index``, ``command``, ``step``, and ``servo``, ``lcd``, ``failure`` when given;
- ``event`` with ``by: "host"``: ``t``, ``board_ms``, ``kind`` (``phase``, ``crossing``,
  ``delivered``, ``board_reset``, ``output_cut``: an e-stop dropped what the link had not sent
  yet), ``cell`` and ``detail``;
- ``result``: the JobResult, as ``run --json`` prints it.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..config import RobotConfig
from ..courses import Course
from ..link import Report
from ..pilot import Decision, Phase
from ..planner import Plan
from ..protocol import Identify
from ..record import RecordWriter
from .result import JobResult

__all__ = ["JobRecorder", "decision_fields", "run_header"]


def run_header(
    course: Course, plans: Mapping[str, Plan], config: RobotConfig, *, profile: str,
    strategy: str, start: str | None, board: str, wait_for_start: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """What a replay needs to rebuild this job's pilot, as the header's ``run``."""
    return {
        "course": course.model_dump(mode="json"),
        "strategy": strategy,
        "profile": profile,
        "config": config.model_dump(mode="json"),
        "plans": {letter: p.to_dict() for letter, p in plans.items()},
        "start": start,
        "wait_for_start": wait_for_start,
        "board": board,
    }


class JobRecorder:
    """Fed by the link (``bytes``, on a real port), the drive (called with each decision and
    its report, as a progress listener) and the job (``finish``). ``clock`` turns the event
    loop's time into the record's milliseconds: time since the start on a real port, the
    emulator's world time with one behind the link."""

    def __init__(self, writer: RecordWriter, plans: Mapping[str, Plan]) -> None:
        self.writer = writer
        self.plans = plans
        origin = asyncio.get_running_loop().time()
        self.clock: Callable[[float], float] = lambda now: (now - origin) * 1000.0
        self._last: Report | None = None
        self._phase: Phase | None = None
        self._done = 0

    @classmethod
    def open(
        cls, path: str | Path, header: Mapping[str, Any], plans: Mapping[str, Plan]
    ) -> JobRecorder:
        return cls(RecordWriter(path, header), plans)

    def _board_ms(self, now: float) -> int | None:
        """The board's clock at loop time ``now``, from the latest report."""
        if self._last is None:
            return None
        return self._last.board_time_ms + round((now - self._last.received_at) * 1000)

    def bytes(self, direction: str, data: bytes, now: float) -> None:
        if direction == "discarded":
            # The frame lines before this one say what the host wrote; the e-stop's cut means
            # the last of them may not be what the board got.
            self._event(now, "output_cut", -1, "an e-stop dropped the output not sent yet: "
                        "the frame written before it may have reached the board in part or "
                        "not at all")  # fmt: skip
            return
        self.writer.bytes(direction, self.clock(now), data, self._board_ms(now))

    def board_reset(self, identify: Identify) -> None:
        now = asyncio.get_running_loop().time()
        self._event(now, "board_reset", -1, f"new boot id {identify.boot_id:04x}")

    def _event(self, now: float, kind: str, cell: int, detail: str) -> None:
        self.writer.write("event", self.clock(now), {
            "by": "host", "board_ms": self._board_ms(now), "kind": kind, "cell": cell,
            "detail": detail,
        })  # fmt: skip

    def __call__(self, decision: Decision, report: Report) -> None:
        self._last = report
        t = self.clock(report.received_at)
        ms = report.board_time_ms
        self.writer.write("report", t, {
            "board_ms": ms, "analog": {str(ch): v for ch, v in report.analog.items()},
            "digital": report.digital, "dips": report.dips, "watchdog": report.watchdog_hold,
            "estop": report.estop_hold, "counts": list(report.counts),
        })  # fmt: skip
        self.writer.write("decision", t, {"board_ms": ms, **decision_fields(decision)})
        plan = self.plans.get(decision.start or "")
        done = decision.progress.done
        if plan is not None:
            for step in plan.steps[self._done : done]:
                drop = step.command == "G" and step.cell in plan.stations
                self._event(report.received_at, "delivered" if drop else "crossing", step.cell,
                            step.command)  # fmt: skip
        self._done = max(self._done, done)
        if decision.phase is not self._phase:
            self._phase = decision.phase
            self._event(report.received_at, "phase", -1, decision.phase.value)

    def finish(self, result: JobResult, t_ms: float | None = None) -> None:
        """The result line (at ``t_ms``, else now), and the file closed."""
        if self.writer.closed:
            return
        if t_ms is None:
            t_ms = self.clock(asyncio.get_running_loop().time())
        self.writer.write("result", t_ms, {"result": result.to_dict()})
        self.writer.close()


def decision_fields(decision: Decision) -> dict[str, Any]:
    """A decision as a record's ``decision`` line holds it (and a replay compares it)."""
    p = decision.progress
    out: dict[str, Any] = {
        "phase": decision.phase.value, "motors": list(decision.motors),
        "start": decision.start, "done": p.done, "total": p.total, "index": p.index,
        "command": p.command, "step": p.step,
    }  # fmt: skip
    if decision.servo is not None:
        out["servo"] = decision.servo
    if decision.lcd is not None:
        out["lcd"] = list(decision.lcd)
    if decision.failure is not None:
        out["failure"] = decision.failure
    if decision.claw_pending:
        out["claw_pending"] = True
    return out
