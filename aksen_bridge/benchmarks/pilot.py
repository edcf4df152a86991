"""The pilot in closed loop: plan -> pilot -> the emulator, in-process and in lockstep, over the
real protocol (the emulator's scripted host, not the link). ``deliver`` runs one job (the tests
use it too); ``run`` is the benchmark: success rates of both profiles over noisy seeds on the
seed course, simulated and wall time per delivery, and the pilot's CPU per control cycle."""

from __future__ import annotations

import asyncio
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from ..courses import catalogue
from ..emulator import Emulator, EventKind, NoiseLevels, RobotSpec, RunResult, Scenario
from ..emulator.scripted import ScriptedHost
from ..pilot import (
    BoardClock,
    Decision,
    Pilot,
    PilotConfig,
    Profile,
    sensors_from_report,
)
from ..planner import plan
from ..protocol import LcdText, SensorReport, SetServo
from ..transport import memory_pipe

__all__ = ["Outcome", "deliver", "run"]


@dataclass
class Outcome:
    decision: Decision
    result: RunResult
    stations: tuple[int, ...]  # what the plan serves
    commands: str
    step_s: list[float] = field(default_factory=list)  # CPU of each pilot.step call

    @property
    def delivered(self) -> list[int]:
        return [e.cell for e in self.result.events if e.kind is EventKind.DELIVERY]

    @property
    def success(self) -> bool:
        return (
            self.decision.failure is None
            and self.decision.finished
            and sorted(self.delivered) == sorted(self.stations)
            and not self.result.collisions
        )

    def explain(self) -> str:
        events = [f"{e.t_ms} {e.kind} {e.cell} {e.detail}" for e in self.result.events]
        return (
            f"failure={self.decision.failure} progress={self.decision.progress} "
            f"delivered={self.delivered} want={sorted(self.stations)} events={events}"
        )


def deliver(
    course: str,
    start: str,
    profile: Profile | str = Profile.SMOOTH,
    *,
    seed: int = 0,
    period_ms: int = 20,
    config: PilotConfig | None = None,
    limit_ms: int = 900_000,
    noise: NoiseLevels | None = None,
    robot: RobotSpec | None = None,
) -> Outcome:
    """One whole job: the scenario's DIP 0 tells the pilot the start, the lamp starts it."""
    template = catalogue.template(course)
    plans = {letter: plan(template.course(letter)) for letter in "AB"}
    extra: dict[str, Any] = {"noise": noise} if noise is not None else {}
    if robot is not None:
        extra["robot"] = robot
    scenario = Scenario(course=template.course(start), seed=seed, **extra)
    wiring = scenario.wiring
    config = config or PilotConfig(profile=Profile(profile))
    pilot = Pilot(lambda letter: plans[letter].commands, config, wiring=wiring, track=course)
    clock = BoardClock()
    channels = wiring.analog_channels
    last: list[Decision] = []
    step_s: list[float] = []

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int]:
        started = time.perf_counter()
        decision = pilot.step(sensors_from_report(report, channels, clock))
        step_s.append(time.perf_counter() - started)
        last[:] = [decision]
        if decision.servo is not None:
            host.queue(SetServo(wiring.claw_servo, decision.servo))
        if decision.lcd is not None:
            for row, text in enumerate(decision.lcd):
                host.queue(LcdText(row, 0, text))
        if decision.finished:
            host.finish()
        return decision.motors

    host_end, board_end = memory_pipe()
    emulator = Emulator(scenario, board_end)
    host = ScriptedHost(host_end, policy, wiring=wiring, period_ms=period_ms, keep_reports=False)

    async def both() -> RunResult:
        result, _ = await asyncio.gather(emulator.run(max_ms=limit_ms), host.run(until_ms=limit_ms))
        return result

    result = asyncio.run(both())
    chosen = plans[start]
    return Outcome(last[0], result, chosen.stations, chosen.commands, step_s)


def _one(job: tuple[str, int]) -> dict[str, Any]:
    profile, seed = job
    started = time.perf_counter()
    outcome = deliver("seed", "A", profile, seed=seed)
    steps = sorted(outcome.step_s)
    return {
        "success": outcome.success,
        "sim_s": outcome.result.world_ms / 1000,
        "wall_s": time.perf_counter() - started,
        "step_p50_us": steps[len(steps) // 2] * 1e6,
        "step_p99_us": steps[int(len(steps) * 0.99)] * 1e6,
        "failure": None if outcome.success else outcome.explain()[:300],
    }


def run(quick: bool) -> dict[str, Any]:
    """Both profiles on the seed course from A over the same noisy seeds (the emulator's default
    sensor, wheel and gain noise, a different draw per seed)."""
    seeds = range(10 if quick else 100)
    jobs = [(profile, seed) for profile in ("smooth", "seed") for seed in seeds]
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        rows = list(pool.map(_one, jobs))
    out: dict[str, Any] = {"course": "seed", "start": "A", "seeds": len(seeds)}
    for profile in ("smooth", "seed"):
        mine = [r for (p, _), r in zip(jobs, rows, strict=True) if p == profile]
        good = [r for r in mine if r["success"]]
        out[profile] = {
            "success": len(good),
            "of": len(mine),
            "sim_s_mean": round(statistics.fmean(r["sim_s"] for r in good), 1) if good else None,
            "wall_s_mean": round(statistics.fmean(r["wall_s"] for r in mine), 3),
            "pilot_step_p50_us": round(statistics.median(r["step_p50_us"] for r in mine), 1),
            "pilot_step_p99_us": round(max(r["step_p99_us"] for r in mine), 1),
            "failures": {
                seed: r["failure"] for (p, seed), r in zip(jobs, rows, strict=True)
                if p == profile and not r["success"]
            },
        }  # fmt: skip
    return out
