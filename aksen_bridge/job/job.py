"""A whole delivery job: plan both starts, drive the pilot over a board, report the outcome.

``run_on_emulator`` drives the built-in emulator (lockstep on an in-process pipe, or real time
behind a pty opened with pyserial, as a real port is); ``run_on_board`` drives a real robot.
"""

from __future__ import annotations

import asyncio
import statistics
import time
from collections.abc import Awaitable
from contextlib import AbstractAsyncContextManager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

from ..board import Board
from ..config import RobotConfig
from ..courses import Course
from ..emulator import (
    Emulator,
    FaultPlan,
    NoiseLevels,
    RobotSpec,
    RunResult,
    Scenario,
    World,
    emulate_on,
    emulate_on_pty,
    emulator_header,
    run_virtual_in_thread,
)
from ..link import Report
from ..pilot import Decision, Phase, Pilot
from ..planner import Plan
from ..transport import MemoryPort
from .drive import DriveResult, ProgressListener, StopRequest, drive_plan
from .limit import limit_fields
from .lockstep import drive_direct
from .pilots import make_pilot, plan_commands, plans_and_start, start_letter
from .progress import ProgressPrinter, deliveries_done
from .recording import JobRecorder, run_header
from .result import JobResult

__all__ = ["drive_mission", "run_direct", "run_on_board", "run_on_emulator"]

# The emulator runs this much longer than the drive may: the drive ends first, with a result.
_EMULATOR_SLACK_MS = 120_000

T = TypeVar("T")


def _listeners(*listeners: ProgressListener | None) -> ProgressListener | None:
    """One progress listener that calls every given one, in order."""
    chosen = [listener for listener in listeners if listener is not None]
    if len(chosen) <= 1:
        return chosen[0] if chosen else None

    def every(decision: Decision, report: Report) -> None:
        for listener in chosen:
            listener(decision, report)

    return every


async def _drive(
    opening: AbstractAsyncContextManager[Board],
    pilot: Pilot,
    config: RobotConfig,
    time_limit_ms: int,
    on_progress: ProgressListener | None,
    stop: StopRequest | None = None,
    recorder: JobRecorder | None = None,
) -> tuple[DriveResult, dict[str, Any]]:
    """Open the board, drive the plan, and keep the link's statistics of the drive."""
    async with opening as board:
        if recorder is not None:
            board.link.on_reset(recorder.board_reset)
        drive = await drive_plan(
            board,
            pilot,
            config.wiring,
            period_ms=config.report_period_ms,
            time_limit_ms=time_limit_ms,
            on_progress=_listeners(recorder, on_progress),
            stop=stop,
        )
        return drive, board.stats.snapshot()


def _cycle_figures(drive: DriveResult) -> dict[str, float]:
    cpu = sorted(drive.cycle_cpu_s)
    if not cpu:
        return {}
    return {
        "mean": round(statistics.fmean(cpu) * 1e6, 1),
        "p50": round(cpu[len(cpu) // 2] * 1e6, 1),
        "p99": round(cpu[min(len(cpu) - 1, int(len(cpu) * 0.99))] * 1e6, 1),
    }


def _result(
    *,
    drive: DriveResult,
    chosen: Plan | None,
    plans: dict[str, Plan],
    delivered: list[int],
    collisions: list[dict[str, Any]] | None,
    events: list[dict[str, Any]],
    sim_time_s: float | None,
    wall_time_s: float,
    profile: str,
    strategy: str,
    board_name: str,
    link: dict[str, Any],
    audit: dict[str, Any] | None = None,
) -> JobResult:
    any_plan = chosen or next(iter(plans.values()), None)
    wanted = list(any_plan.stations) if any_plan else []
    gone = list(any_plan.unreachable) if any_plan else []
    unreachable = [{"station": u.station, "reason": u.reason} for u in gone]
    missed = [s for s in wanted if s not in delivered]  # the unreachable ones are apart
    success = drive.success and not collisions and not missed
    failure = drive.failure
    if drive.success and not success:
        failure = (
            f"the plan ran, but the world disagrees: delivered {delivered} of {wanted}, "
            f"{len(collisions or [])} collisions"
        )
    return JobResult(
        success=success,
        delivered=delivered,
        missed=missed,
        unreachable=unreachable,
        collisions=collisions,
        sim_time_s=None if sim_time_s is None else round(sim_time_s, 3),
        wall_time_s=round(wall_time_s, 3),
        board_time_s=round(drive.board_time_ms / 1000, 3),
        commands_done=drive.commands_done,
        commands_total=drive.commands_total,
        commands=chosen.commands if chosen else "",
        start=drive.start,
        profile=profile,
        strategy=strategy,
        board=board_name,
        failure=failure,
        events=events,
        link=link,
        cycle_cpu_us=_cycle_figures(drive),
        late_reports=drive.late_reports,
        audit=audit or {},
    )


async def _forward_stop(
    work: Awaitable[T],
    inner: list[tuple[asyncio.AbstractEventLoop, asyncio.Task[Any] | None]],
    stop: StopRequest | None,
) -> T:
    """Await ``work`` (a virtual loop on its thread); a stop request, which cancels this task,
    is passed on to the drive's task over there, which then stops the robot and returns."""
    future = asyncio.ensure_future(work)
    while True:
        try:
            return await asyncio.shield(future)
        except asyncio.CancelledError:
            task = asyncio.current_task()
            if future.done() or stop is None or stop.reason is None or not inner:
                raise
            if task is not None:
                task.uncancel()
            loop, drive = inner[0]
            if drive is not None:
                loop.call_soon_threadsafe(drive.cancel)


@dataclass
class _EmulatorJob:
    """What a job on the emulator starts from, whichever driver runs it."""

    scenario: Scenario
    plans: dict[str, Plan]
    letter_fixed: str | None
    pilot: Pilot
    on_progress: ProgressListener | None


def _emulator_job(
    course: Course,
    config: RobotConfig,
    *,
    profile: str,
    strategy: str,
    seed: int,
    lockstep: bool,
    board: Literal["python", "c-host", "ucsim"],
    noise: NoiseLevels | None,
    robot: RobotSpec | None,
    faults: FaultPlan | None,
    on_progress: ProgressListener | None,
    progress: bool,
) -> _EmulatorJob:
    extra: dict[str, Any] = {}
    if noise is not None:
        extra["noise"] = noise
    if faults is not None:
        extra["faults"] = faults
    if robot is not None:
        extra["robot"] = robot
    scenario = Scenario(
        course=course,
        seed=seed,
        clock="lockstep" if lockstep else "realtime",
        board=board,
        wiring=config.wiring,
        baud=config.link.baudrate,
        **extra,
    )
    # With a start letter the scenario sets DIP 0 from it and the pilot reads it.
    plans, letter_fixed = plans_and_start(course, strategy, config, None)
    pilot = make_pilot(plan_commands(plans), config, profile, track=course.name, start=letter_fixed)
    if progress and on_progress is None:
        on_progress = ProgressPrinter(plans, wiring=config.wiring)
    return _EmulatorJob(scenario, plans, letter_fixed, pilot, on_progress)


def _emulator_result(
    job: _EmulatorJob,
    drive: DriveResult,
    link: dict[str, Any],
    world: RunResult,
    *,
    wall_time_s: float,
    profile: str,
    strategy: str,
    board_name: str,
) -> JobResult:
    chosen = job.plans.get(drive.start or job.letter_fixed or "")
    result = _result(
        drive=drive,
        chosen=chosen,
        plans=job.plans,
        delivered=[e.cell for e in world.deliveries],
        collisions=[e.to_json() for e in world.collisions],
        events=[e.to_json() for e in world.events],
        sim_time_s=world.world_ms / 1000,
        wall_time_s=wall_time_s,
        profile=profile,
        strategy=strategy,
        board_name=board_name,
        link=link,
        audit=dict(getattr(world, "audit", None) or {}),
    )
    if chosen is not None:
        mission_ms = drive.mission_ms if drive.phase is Phase.DONE else None
        fields = limit_fields(chosen.commands, job.scenario, mission_ms, drive.command_end_ms)
        for name, value in fields.items():
            setattr(result, name, value)
    return result


async def run_on_emulator(
    course: Course,
    *,
    config: RobotConfig | None = None,
    profile: str = "brisk",
    strategy: str = "fast",
    seed: int = 0,
    lockstep: bool = True,
    board: Literal["python", "c-host", "ucsim"] = "python",
    record: str | Path | None = None,
    noise: NoiseLevels | None = None,
    robot: RobotSpec | None = None,
    faults: FaultPlan | None = None,
    pty_link: str | None = None,
    time_limit_ms: int = 15 * 60_000,
    on_progress: ProgressListener | None = None,
    progress: bool = False,
    stop: StopRequest | None = None,
    direct: bool = False,
) -> tuple[JobResult, Emulator]:
    """One job on the emulator; returns the result and the emulator (its world, for pictures).

    Lockstep runs on an in-process pipe; real time runs behind a pty that the link opens with
    pyserial, exactly as a USB serial adapter. ``board`` is the emulated board as
    ``Scenario.board`` names it (python, c-host, ucsim). ``direct`` runs a lockstep job with
    the direct driver (``run_direct``, on a thread): the same run, several times faster, for
    the scenarios it takes (no faults, record or stop request; the Python board)."""
    if direct:
        if not lockstep or record is not None or stop is not None or pty_link is not None:
            raise ValueError("the direct driver runs lockstep jobs without a record or a stop")
        return await asyncio.to_thread(
            run_direct, course, config=config, profile=profile, strategy=strategy, seed=seed,
            board=board, noise=noise, robot=robot, faults=faults, time_limit_ms=time_limit_ms,
            on_progress=on_progress, progress=progress,
        )  # fmt: skip
    config = config or RobotConfig()
    job = _emulator_job(
        course, config, profile=profile, strategy=strategy, seed=seed, lockstep=lockstep,
        board=board, noise=noise, robot=robot, faults=faults, on_progress=on_progress,
        progress=progress,
    )  # fmt: skip
    scenario, plans, letter_fixed, pilot = job.scenario, job.plans, job.letter_fixed, job.pilot
    on_progress = job.on_progress
    recorder = None
    if record is not None:
        header = {
            **emulator_header(scenario),
            "run": run_header(course, plans, config, profile=profile, strategy=strategy,
                              start=letter_fixed, board=f"emulator ({board})"),
        }  # fmt: skip
        recorder = JobRecorder.open(record, header, plans)
    target = recorder.writer if recorder is not None else None
    started = time.monotonic()
    limit = time_limit_ms + _EMULATOR_SLACK_MS
    if lockstep:
        # Host and emulator on one virtual-clock loop (its own thread): every timer of the link
        # and the board, and the wire's byte times, run in simulated time. A MemoryPort has a
        # cable, so a pulled one fails the link's reads and the link reconnects.
        inner: list[tuple[asyncio.AbstractEventLoop, asyncio.Task[Any] | None]] = []

        async def virtual() -> tuple[DriveResult, dict[str, Any], Emulator]:
            inner.append((asyncio.get_running_loop(), asyncio.current_task()))
            port = MemoryPort(scenario.baud)  # the host paces by the timed wire's rate
            async with emulate_on(port, scenario, record=target, max_ms=limit) as emu:
                if recorder is not None:
                    recorder.clock = emu.world_ms
                drive, link = await _drive(
                    Board.open(opener=port.connect, settings=config.link),
                    pilot,
                    config,
                    time_limit_ms=time_limit_ms,
                    on_progress=on_progress,
                    stop=stop,
                    recorder=recorder,
                )
            return drive, link, emu

        drive, link, emulator = await _forward_stop(run_virtual_in_thread(virtual), inner, stop)
        name = "emulator (lockstep)"
    else:
        async with emulate_on_pty(scenario, link=pty_link, record=target, max_ms=limit) as emu:
            assert emu.port is not None
            if recorder is not None:
                recorder.clock = emu.world_ms
            path = emu.port.path
            drive, link = await _drive(
                Board.open(path, settings=config.link),
                pilot,
                config,
                time_limit_ms=time_limit_ms,
                on_progress=on_progress,
                stop=stop,
                recorder=recorder,
            )
        emulator = emu
        name = f"emulator (real time, pty {path})"
    assert emulator.result is not None
    world = emulator.result
    result = _emulator_result(
        job, drive, link, world, wall_time_s=time.monotonic() - started, profile=profile,
        strategy=strategy, board_name=name,
    )  # fmt: skip
    if recorder is not None:
        recorder.finish(result, world.world_ms)
    return result, emulator


def run_direct(
    course: Course,
    *,
    config: RobotConfig | None = None,
    profile: str = "brisk",
    strategy: str = "fast",
    seed: int = 0,
    board: Literal["python", "c-host", "ucsim"] = "python",
    noise: NoiseLevels | None = None,
    robot: RobotSpec | None = None,
    faults: FaultPlan | None = None,
    time_limit_ms: int = 15 * 60_000,
    on_progress: ProgressListener | None = None,
    progress: bool = False,
) -> tuple[JobResult, Emulator]:
    """``run_on_emulator`` in lockstep with the direct driver (job/lockstep.py), from sync
    code: the host end, the control loop and the emulator called in turn without asyncio.
    The same run as the asyncio lockstep for a seed; a ValueError names what it does not
    take (wire faults, resets, cable pulls, a board other than the Python one)."""
    config = config or RobotConfig()
    job = _emulator_job(
        course, config, profile=profile, strategy=strategy, seed=seed, lockstep=True,
        board=board, noise=noise, robot=robot, faults=faults, on_progress=on_progress,
        progress=progress,
    )  # fmt: skip
    started = time.monotonic()
    drive, link, emulator = drive_direct(
        job.scenario, job.pilot, config, time_limit_ms=time_limit_ms,
        max_ms=time_limit_ms + _EMULATOR_SLACK_MS, on_progress=job.on_progress,
    )  # fmt: skip
    assert emulator.result is not None
    result = _emulator_result(
        job, drive, link, emulator.result, wall_time_s=time.monotonic() - started,
        profile=profile, strategy=strategy, board_name="emulator (lockstep, direct)",
    )  # fmt: skip
    return result, emulator


async def run_on_board(
    port: str,
    course: Course,
    *,
    config: RobotConfig | None = None,
    profile: str = "brisk",
    strategy: str = "fast",
    start: str | None = None,
    record: str | Path | None = None,
    time_limit_ms: int = 15 * 60_000,
    on_progress: ProgressListener | None = None,
    progress: bool = True,
    stop: StopRequest | None = None,
) -> JobResult:
    """One job on a real robot at ``port``. ``start`` fixes A or B; None lets DIP 0 decide. A
    course whose start is a cell index is driven from that cell (the robot placed there, facing
    row 0). ``record`` writes the host's side of a run record (docs/emulator.md)."""
    config = config or RobotConfig()
    plans, fixed = plans_and_start(course, strategy, config, start)
    pilot = make_pilot(plan_commands(plans), config, profile, track=course.name, start=fixed)
    if progress and on_progress is None:
        on_progress = ProgressPrinter(plans, wiring=config.wiring, fixed_start=fixed)
    recorder = None
    if record is not None:
        header = {"source": "robot", "run": run_header(
            course, plans, config, profile=profile, strategy=strategy, start=fixed, board=port,
        )}  # fmt: skip
        recorder = JobRecorder.open(record, header, plans)
    started = time.monotonic()
    try:
        drive, link = await _drive(
            Board.open(
                port, settings=config.link,
                on_bytes=recorder.bytes if recorder is not None else None,
            ),
            pilot,
            config,
            time_limit_ms=time_limit_ms,
            on_progress=on_progress,
            stop=stop,
            recorder=recorder,
        )  # fmt: skip
    except BaseException:
        if recorder is not None:
            recorder.writer.close()  # what the record holds up to the failure stays
        raise
    chosen = plans.get(drive.start or "")
    # No world to ask: a station counts as delivered once its drop G has run.
    delivered = deliveries_done(chosen, drive.commands_done) if chosen is not None else []
    result = _result(
        drive=drive,
        chosen=chosen,
        plans=plans,
        delivered=delivered,
        collisions=None,
        events=[],
        sim_time_s=None,
        wall_time_s=time.monotonic() - started,
        profile=profile,
        strategy=strategy,
        board_name=port,
        link=link,
    )
    if recorder is not None:
        recorder.finish(result)
    return result


async def drive_mission(
    board: Board,
    course: Course,
    chosen: Plan,
    *,
    config: RobotConfig,
    profile: str = "brisk",
    world: World | None = None,
    board_name: str = "",
    time_limit_ms: int = 15 * 60_000,
    on_progress: ProgressListener | None = None,
    stop: StopRequest | None = None,
) -> JobResult:
    """One delivery of ``chosen`` (a plan from the course's start A or B) on a board that is
    already open and stays open (the service keeps its link between missions). The pilot goes
    at once, without waiting for the lamp: whoever calls this has decided to start. ``world``
    (the emulator's) says what was delivered; without it a finished drop counts."""
    letter = start_letter(course) or "A"
    plans = {letter: chosen}
    pilot = make_pilot(
        plan_commands(plans), config, profile, track=course.name, start=letter, wait_for_start=False
    )
    started = time.monotonic()
    drive = await drive_plan(
        board, pilot, config.wiring, period_ms=config.report_period_ms,
        time_limit_ms=time_limit_ms, on_progress=on_progress, stop=stop,
    )  # fmt: skip
    if world is not None:
        delivered = [e.cell for e in world.deliveries]
        collisions = [e.to_json() for e in world.collisions]
        events = [e.to_json() for e in world.events]
    else:
        delivered, collisions, events = deliveries_done(chosen, drive.commands_done), None, []
    return _result(
        drive=drive, chosen=chosen, plans=plans, delivered=delivered, collisions=collisions,
        events=events, sim_time_s=drive.board_time_ms / 1000 if world is not None else None,
        wall_time_s=time.monotonic() - started, profile=profile, strategy=chosen.strategy,
        board_name=board_name, link=board.stats.snapshot(),
    )  # fmt: skip
