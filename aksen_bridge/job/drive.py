"""The control loop: board reports -> pilot -> board commands, until the plan is done.

One pass per sensor report: the report becomes a Sensors snapshot, the pilot decides, and the
decision goes out as frames: servo and LCD first when they changed, SetMotors last and every
cycle. SetMotors every cycle refreshes the board's watchdog.

The drive ends, besides the plan ending, in three ways that never claim what the host cannot
know: a board reset (the robot's position is unknown, so the mission fails and nothing after
the reset counts), a link that gives up (the drive ends with a result, not a hang), and a stop
request (a signal): the e-stop goes out first and is confirmed, or the watchdog's time passes.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..board import Board
from ..link import LinkError, Report
from ..pilot import Decision, Phase, Pilot, Sensors, edge_counters
from ..protocol import LCD_COLUMNS, ConfigureReports, Identify, LcdText, Release, SetServo
from ..wiring import Wiring
from .link_health import ReportLoss

__all__ = ["DriveResult", "ProgressListener", "StopRequest", "drive_plan"]

ProgressListener = Callable[[Decision, Report], None]

log = logging.getLogger("aksen_bridge.job")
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
    cycle_cpu_s: list[float] = field(default_factory=list, repr=False)
    # Board time from the first driving cycle (the start signal) to the plan's end: the
    # mission time the physical limit bounds (docs/pilot.md). None when it never drove.
    mission_ms: int | None = None

    @property
    def success(self) -> bool:
        return self.phase is Phase.DONE and self.failure is None


@dataclass
class StopRequest:
    """Set ``reason`` and cancel the task running ``drive_plan`` to stop a job from outside (a
    signal handler): the drive then e-stops the robot and returns its partial result."""

    reason: str | None = None
    # Leave the e-stop latched when the drive ends (the service's e-stop, which only a person
    # releases); by default the drive lifts the e-stop it set, once the motors are stopped.
    keep_estop: bool = False

    def request(self, reason: str, task: asyncio.Task[object] | None) -> None:
        first = self.reason is None
        self.reason = self.reason or reason
        if first and task is not None and not task.done():
            task.cancel()


async def _stop_robot(board: Board) -> None:
    """E-stop and wait for the board's confirmation; failing that, wait out the watchdog's
    time-to-live, after which the board has stopped the motors by itself."""
    ttl_s = (board.link.identify.watchdog_ttl_ms if board.link.identify else 300) / 1000
    try:
        await asyncio.wait_for(board.estop(), ttl_s)
        return
    except (TimeoutError, LinkError) as exc:
        log.warning("e-stop not confirmed (%s); waiting out the watchdog", exc)
    await asyncio.sleep(ttl_s)


# A whole LCD row is a 24-byte frame, 25 ms of a 9600-baud line: at most one every this many
# board milliseconds, so the display never crowds out the motor commands.
LCD_ROW_INTERVAL_MS = 200


class LcdWriter:
    """Sends the rows the pilot wants shown: only rows that changed, padded so a shorter line
    overwrites a longer one, one row per LCD_ROW_INTERVAL_MS, the latest wish winning."""

    def __init__(self) -> None:
        self._shown = ["", ""]
        self._wanted: tuple[str, str] | None = None
        self._next_ms = 0

    def want(self, rows: tuple[str, str]) -> None:
        self._wanted = rows

    def frame(self, now_ms: int) -> LcdText | None:
        if self._wanted is None or now_ms < self._next_ms:
            return None
        for row, text in enumerate(self._wanted):
            padded = text[:LCD_COLUMNS].ljust(LCD_COLUMNS)
            if padded != self._shown[row]:
                self._shown[row] = padded
                self._next_ms = now_ms + LCD_ROW_INTERVAL_MS
                return LcdText(row, 0, padded)
        self._wanted = None
        return None


async def _wind_down(board: Board, *, release: bool = False) -> None:
    """Stop the stream and the motors. Every report that still comes is answered with
    SetMotors(0, 0) until the stream is off: a stop lost on the wire must be resent, not waited
    for in silence. ``release`` lifts an e-stop this drive set, once the motors are stopped, so
    the next job finds the board as a fresh one (nothing moves without a new SetMotors)."""
    stream_off = board.submit(ConfigureReports(0, ()))
    board.drive(0, 0)
    if release:
        board.submit(Release())

    async def answer() -> None:
        async for _ in board.reports():
            board.drive(0, 0)

    answering = asyncio.create_task(answer())
    try:
        await asyncio.wait_for(stream_off, WIND_DOWN_S)
    except (TimeoutError, LinkError) as exc:
        # The watchdog stops the motors anyway; the job's outcome is already decided.
        why = str(exc) or f"no ack within {WIND_DOWN_S:g} s"
        log.warning("could not stop the report stream cleanly: %s", why)
    finally:
        answering.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await answering


async def drive_plan(
    board: Board,
    pilot: Pilot,
    wiring: Wiring,
    *,
    period_ms: int = 20,
    time_limit_ms: int = 15 * 60_000,
    on_progress: ProgressListener | None = None,
    stop: StopRequest | None = None,
) -> DriveResult:
    """Drive ``pilot`` over ``board`` until the plan is done or failed, until
    ``time_limit_ms`` of board time have passed (a failure naming the limit), the board
    resets, the link gives up, or ``stop`` is requested."""
    resets: list[Identify] = []
    board.link.on_reset(resets.append)
    # Counters first: every report of the stream then carries counts the pilot can trust.
    await board.configure_counters(edge_counters(wiring))
    await board.configure_reports(period_ms, wiring.analog_channels)
    decision: Decision | None = None
    first_ms: int | None = None
    driving_ms: int | None = None
    last_ms = 0
    failure: str | None = None
    stopped = False
    cycle_cpu: list[float] = []
    lcd = LcdWriter()
    loss = ReportLoss(period_ms)
    claw: asyncio.Future[None] | None = None  # the last SetServo, until the board acks it
    try:
        async for report in board.reports():
            if resets:
                failure = _reset_failure(decision)
                break
            started = time.process_time()
            noisy = loss.note(report.board_time_ms, board.link.host.counters["reports"])
            if noisy is not None:
                failure = noisy
                stopped = True  # e-stopped, confirmed or waited out, then released
                break
            if first_ms is None:
                first_ms = report.board_time_ms
            last_ms = report.board_time_ms
            decision = pilot.step(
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
            if driving_ms is None and decision.phase is not Phase.WAITING:
                driving_ms = report.board_time_ms
            if decision.servo is not None:
                claw = board.submit(SetServo(wiring.claw_servo, decision.servo))
            if decision.lcd is not None:
                lcd.want(decision.lcd)
            frame = lcd.frame(report.board_time_ms)
            if frame is not None:
                board.submit(frame)
            board.drive(*decision.motors)
            cycle_cpu.append(time.process_time() - started)
            if on_progress is not None:
                on_progress(decision, report)
            if decision.finished:
                failure = decision.failure
                break
            if last_ms - first_ms > time_limit_ms:
                failure = f"time limit: the plan took more than {time_limit_ms / 1000:.0f} s"
                break
        else:
            failure = f"link lost: {_link_failure(board)}"
    except asyncio.CancelledError:
        task = asyncio.current_task()
        if stop is None or stop.reason is None or task is None:
            raise
        task.uncancel()
        failure = f"stopped by {stop.reason}"
        stopped = True
    except LinkError as exc:
        failure = f"link lost: {exc}"
    if resets:  # whatever came after it, the reset is why the mission cannot go on
        failure = _reset_failure(decision)
    if stopped and board.link.connected:
        await _stop_robot(board)
    if board.link.connected:
        await _wind_down(board, release=stopped and not (stop is not None and stop.keep_estop))
    if decision is None:
        return DriveResult(
            Phase.FAILED, failure or "the board sent no report", None, 0, 0, 0, cycle_cpu
        )
    return DriveResult(
        phase=Phase.FAILED if failure is not None else decision.phase,
        failure=failure,
        start=decision.start,
        commands_done=decision.progress.done,
        commands_total=decision.progress.total,
        board_time_ms=last_ms - (first_ms or 0),
        cycle_cpu_s=cycle_cpu,
        mission_ms=None if driving_ms is None else last_ms - driving_ms,
    )


def _reset_failure(decision: Decision | None) -> str:
    if decision is None:
        return "board reset before the plan started; position unknown"
    p = decision.progress
    return f"board reset at command {p.done + 1} of {p.total}; position unknown"


def _link_failure(board: Board) -> str:
    why = getattr(board.link, "failure", None)
    return str(why) if why else "the board stopped answering"
