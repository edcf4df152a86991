"""One control cycle, without I/O or a clock: a board report becomes a Sensors snapshot, the
pilot decides, and the decision goes out as commands, SetMotors first and every cycle, then
servo and LCD when they changed (SetMotors every cycle refreshes the board's watchdog).

A report older than ``max_report_age_ms`` when the loop takes it (the host was busy, reports
queued up) still goes through the pilot, so its state and the edge counts stay whole, but the
motors get a stop instead of its decision: the robot never moves on a picture of the course
that old. The fresh reports behind it replace the stop, on the wire already or not yet.

Both drivers run it: ``job/drive.py`` over a Board (asyncio) and ``job/lockstep.py`` on one
simulated clock. It has no coroutine, so the compiled build (``aksen_bridge/_compiled``)
can take it with the rest of the lockstep's hot path.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from ..link import Report
from ..pilot import Decision, Phase, Pilot, Sensors
from ..protocol import LCD_COLUMNS, Command, LcdText, SetServo
from ..wiring import Wiring
from .link_health import ReportLoss

__all__ = [
    "CPU_SAMPLE_EVERY",
    "LCD_CHARS_PER_FRAME",
    "WIND_DOWN_S",
    "ControlLoop",
    "DriveResult",
    "LateReports",
    "LcdWriter",
    "Pending",
    "ProgressListener",
    "Sender",
    "reset_failure",
]

ProgressListener = Callable[[Decision, Report], None]

# How long either driver's wind-down waits for the report stream to stop, answering every
# report that still comes with a stop.
WIND_DOWN_S = 5.0


@dataclass
class DriveResult:
    """How a drive ended, as the host saw it (the emulator's world has its own view)."""

    phase: Phase
    failure: str | None
    start: str | None
    commands_done: int
    commands_total: int
    board_time_ms: int
    cycle_cpu_s: list[float] = field(default_factory=list, repr=False)  # every 8th cycle
    late_reports: int = 0  # reports too old to move the robot on: it was stopped instead
    # Board time from the first driving cycle (the start signal) to the plan's end: the
    # mission time the physical limit bounds (docs/pilot.md). None when it never drove.
    mission_ms: int | None = None
    # When each finished command ended, board ms from the start signal (the report on which
    # the pilot counted it done): beside the bound's share of each (job/limit.py).
    command_end_ms: list[int] = field(default_factory=list, repr=False)

    @property
    def success(self) -> bool:
        return self.phase is Phase.DONE and self.failure is None


CPU_SAMPLE_EVERY = 8  # control cycles per one whose CPU time is measured

# Characters per LcdText frame: 2 make an 11-byte frame, which fits, with the host end's slack,
# into what a 9600-baud line has left of a 20 ms cycle after its 11-byte SetMotors. A whole row
# (25 bytes, 26 ms) would hold up the next cycle's motors; the host end holds back a frame that
# would, so bigger frames would only wait. What changed is sent, a few characters a cycle.
LCD_CHARS_PER_FRAME = 2


_UNKNOWN = "\0"  # a character whose place on the board's LCD shows what nobody knows yet


class LcdWriter:
    """Sends what the pilot wants shown and the board does not show yet: the first stretch of
    changed characters, at most ``chars_per_frame`` of them a frame, rows padded so a shorter
    line overwrites a longer one, the latest wish winning."""

    def __init__(self, chars_per_frame: int = LCD_CHARS_PER_FRAME) -> None:
        self._shown = [_UNKNOWN * LCD_COLUMNS] * 2
        self._wanted: tuple[str, str] | None = None
        self._chars = chars_per_frame

    def want(self, rows: tuple[str, str]) -> None:
        self._wanted = rows

    def frame(self) -> LcdText | None:
        if self._wanted is None:
            return None
        for row, text in enumerate(self._wanted):
            wanted, shown = text[:LCD_COLUMNS].ljust(LCD_COLUMNS), self._shown[row]
            changed = [i for i in range(LCD_COLUMNS) if wanted[i] != shown[i]]
            if not changed:
                continue
            first = changed[0]
            last = max(i for i in changed if i < first + self._chars)
            self._shown[row] = shown[:first] + wanted[first : last + 1] + shown[last + 1 :]
            return LcdText(row, first, wanted[first : last + 1])
        self._wanted = None
        return None


class Pending(Protocol):
    """A submitted command whose outcome may still come (an asyncio future, or the direct
    lockstep driver's handle)."""

    def done(self) -> bool: ...


class Sender(Protocol):
    """Where a control cycle's commands go: the Board, or the direct lockstep driver."""

    def drive(self, left: int, right: int) -> object: ...

    def submit(self, command: Command) -> Pending: ...


class ControlLoop:
    """The work of one report, without I/O or a clock of its own: the report becomes a
    Sensors snapshot, the pilot decides, the decision goes out through a Sender. Both
    ``drive_plan`` (over a Board) and the direct lockstep driver (job/lockstep.py) run it, so
    the two drive alike."""

    def __init__(
        self,
        pilot: Pilot,
        wiring: Wiring,
        *,
        period_ms: int,
        time_limit_ms: int,
        max_report_age_ms: int,
        on_progress: ProgressListener | None = None,
    ) -> None:
        self.pilot = pilot
        self.wiring = wiring
        self.time_limit_ms = time_limit_ms
        self.on_progress = on_progress
        self.decision: Decision | None = None
        self.first_ms: int | None = None
        self.driving_ms: int | None = None
        self.last_ms = 0
        self.failure: str | None = None
        self.stopped = False  # the robot is to be e-stopped (and released) before the end
        self.cycle_cpu: list[float] = []
        self.cycles = 0
        self.lcd = LcdWriter()
        self.lcd_sent: Pending | None = None
        self.loss = ReportLoss(period_ms)
        self.too_old = LateReports(max_report_age_ms)
        self.claw: Pending | None = None  # the last SetServo, until the board acks it
        self.ports = (0, 0)  # the SetMotors the last step sent (motor 0, motor 1)
        self.command_end_ms: list[int] = []

    def step(
        self, report: Report, send: Sender, age_s: Callable[[Report], float], arrived: int
    ) -> bool:
        """Take ``report`` (``arrived``: the link's count of reports so far; ``age_s``: how
        old a report is now); True when the drive ends here (``failure`` says why, if not
        the plan's own end)."""
        # The CPU clock is a system call (tens of us on a loaded machine, where a call is
        # also a chance to lose the core): every CPU_SAMPLE_EVERY-th cycle is timed.
        timed = self.cycles % CPU_SAMPLE_EVERY == 0
        self.cycles += 1
        started = time.process_time() if timed else 0.0
        noisy = self.loss.note(report.board_time_ms, arrived)
        if noisy is not None:
            self.failure = noisy
            self.stopped = True  # e-stopped, confirmed or waited out, then released
            return True
        if self.first_ms is None:
            self.first_ms = report.board_time_ms
        self.last_ms = report.board_time_ms
        claw = self.claw
        wiring = self.wiring
        decision = self.decision = self.pilot.step(
            Sensors(
                time_ms=report.board_time_ms,
                analog=report.analog,
                digital=report.digital,
                dips=report.dips,
                estop=report.estop_hold,
                watchdog=report.watchdog_hold,
                counts=report.counts,
                claw_pending=claw is not None and not claw.done(),
            )
        )
        if self.driving_ms is None and decision.phase is not Phase.WAITING:
            self.driving_ms = report.board_time_ms
        ends = self.command_end_ms
        while decision.progress.done > len(ends):  # a command is done only while driving
            drove_from = self.driving_ms if self.driving_ms is not None else report.board_time_ms
            ends.append(report.board_time_ms - drove_from)
        # The motors first: the host end sends them ahead of anything else anyway, and
        # each submit goes to the line at once when it is free.
        motors = self.too_old.motors(age_s(report), decision.motors)
        ports = self.ports = wiring.motor_ports(*motors)
        send.drive(*ports)
        if decision.servo is not None:
            self.claw = send.submit(SetServo(wiring.claw_servo, decision.servo))
        if decision.lcd is not None:
            self.lcd.want(decision.lcd)
        if self.lcd_sent is None or self.lcd_sent.done():
            # One LCD frame at a time: a second would only queue behind the first.
            frame = self.lcd.frame()
            self.lcd_sent = send.submit(frame) if frame is not None else None
        if timed:
            self.cycle_cpu.append(time.process_time() - started)
        if self.on_progress is not None:
            self.on_progress(decision, report)
        if decision.finished:
            self.failure = decision.failure
            return True
        if self.last_ms - self.first_ms > self.time_limit_ms:
            limit_s = self.time_limit_ms / 1000
            self.failure = f"time limit: the plan took more than {limit_s:.0f} s"
            return True
        return False

    def result(self, failure: str | None) -> DriveResult:
        """How the drive ended, with ``failure`` (None: it ran to the plan's end)."""
        decision, too_old = self.decision, self.too_old
        if decision is None:
            failure = failure or "the board sent no report"
            return DriveResult(Phase.FAILED, failure, None, 0, 0, 0, self.cycle_cpu, too_old.count)
        driving_ms, last_ms = self.driving_ms, self.last_ms
        return DriveResult(
            phase=Phase.FAILED if failure is not None else decision.phase,
            failure=failure,
            start=decision.start,
            commands_done=decision.progress.done,
            commands_total=decision.progress.total,
            board_time_ms=last_ms - (self.first_ms or 0),
            cycle_cpu_s=self.cycle_cpu,
            late_reports=too_old.count,
            mission_ms=None if driving_ms is None else last_ms - driving_ms,
            command_end_ms=self.command_end_ms,
        )


class LateReports:
    """Stops the motors on a report older than ``max_age_ms`` (``Link.report_age_s``)."""

    def __init__(self, max_age_ms: int) -> None:
        self.max_age_s = max_age_ms / 1000
        self.count = 0

    def motors(self, age_s: float, wanted: tuple[int, int]) -> tuple[int, int]:
        if wanted == (0, 0) or age_s <= self.max_age_s:
            return wanted
        self.count += 1
        return (0, 0)


def reset_failure(decision: Decision | None) -> str:
    if decision is None:
        return "board reset before the plan started; position unknown"
    p = decision.progress
    return f"board reset at command {p.done + 1} of {p.total}; position unknown"
