"""The drive over a Board: board reports -> control loop -> board commands, until the plan is
done. Each report goes through one ``ControlLoop`` step (job/control_loop.py: the pilot's
decision, SetMotors first and every cycle, servo and LCD when they changed).

The drive ends, besides the plan ending, in three ways that never claim what the host cannot
know: a board reset (the robot's position is unknown, so the mission fails and nothing after
the reset counts), a link that gives up (the drive ends with a result, not a hang), and a stop
request (a signal): the e-stop goes out first and is confirmed, or the watchdog's time passes.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from dataclasses import dataclass

from ..board import Board
from ..link import LinkError
from ..pilot import Pilot, edge_counters
from ..protocol import ConfigureReports, Identify, Release
from ..wiring import Wiring
from .bursts import BurstStops
from .control_loop import (
    WIND_DOWN_S,
    ControlLoop,
    DriveResult,
    LateReports,
    Pending,
    ProgressListener,
    Sender,
    reset_failure,
)

__all__ = [
    "ControlLoop",
    "DriveResult",
    "LateReports",
    "Pending",
    "ProgressListener",
    "Sender",
    "StopRequest",
    "drive_plan",
    "reset_failure",
]

log = logging.getLogger("aksen_bridge.job")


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
    cycle = ControlLoop(
        pilot,
        wiring,
        period_ms=period_ms,
        time_limit_ms=time_limit_ms,
        max_report_age_ms=board.link.settings.max_report_age_ms,
        on_progress=on_progress,
    )
    failure: str | None = None
    stopped = False
    bursts = BurstStops(board, wiring, board.link.settings.baudrate)
    try:
        async for report in board.reports():
            if resets:
                failure = reset_failure(cycle.decision)
                break
            if cycle.step(
                report, board, board.link.report_age_s, board.link.host.counters["reports"]
            ):
                failure, stopped = cycle.failure, cycle.stopped
                break
            assert cycle.decision is not None  # a step that went on decided
            bursts.decided(cycle.ports, cycle.decision.burst_ms)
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
    finally:
        bursts.cancel()
    if resets:  # whatever came after it, the reset is why the mission cannot go on
        failure = reset_failure(cycle.decision)
    if stopped and board.link.connected:
        await _stop_robot(board)
    if board.link.connected:
        await _wind_down(board, release=stopped and not (stop is not None and stop.keep_estop))
    return cycle.result(failure)


def _link_failure(board: Board) -> str:
    why = getattr(board.link, "failure", None)
    return str(why) if why else "the board stopped answering"
