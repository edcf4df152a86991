"""Whole deliveries under byte faults, and the watchdog after the host is killed.

``aksen-bridge bench --only faults`` (or ``bench --faults``): for each fault rate, every
catalogue course (start A, or B where A is blocked) over ten noise seeds in lockstep with the
timed wire, drops and corruption at that rate in both directions; the seed course in real time
over a pty; and the watchdog after ``kill -9`` of a host process driving the robot. The
figures are the outcome counts, the failure messages and the emulated board's audit (frames
accepted that the host never sent, frames applied twice, the oldest motor command applied).
docs/reliability.md has the table.
"""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from ..courses import Course, CourseError, catalogue
from ..emulator import ByteFaults, EventKind, FaultPlan, Scenario, emulate_on_pty
from ..job import run_on_emulator
from ..link import LinkError

__all__ = ["run", "run_case", "watchdog_after_kill"]

RATES = (0.01, 0.03, 0.10)
SEEDS = range(10)


def _course(name: str) -> Course:
    try:
        return catalogue.course(name, "A")
    except CourseError:
        return catalogue.course(name, "B")


def noise(rate: float) -> FaultPlan:
    """Drops and single-bit corruption, each at ``rate`` per byte, both directions."""
    both = ByteFaults(drop=rate, corrupt=rate)
    return FaultPlan(to_board=both, to_host=both)


def run_case(case: tuple[str, float, int, bool]) -> dict[str, Any]:
    """One whole delivery: (course, rate, seed, lockstep) -> its outcome and audit."""
    name, rate, seed, lockstep = case
    try:
        result, _ = asyncio.run(
            run_on_emulator(_course(name), seed=seed, lockstep=lockstep, faults=noise(rate))
        )
    except LinkError as exc:  # the opening failed (no handshake got through): nothing moved
        return {
            "course": name,
            "rate": rate,
            "seed": seed,
            "lockstep": lockstep,
            "success": False,
            "failure": f"link: {exc}",
            "collisions": 0,
            "sim_time_s": 0.0,
            "wall_time_s": 0.0,
            "retransmits": None,
            "forged_accepted": 0,
            "applied_twice": 0,
            "max_command_age_ms": None,
        }
    audit = result.audit
    return {
        "course": name,
        "rate": rate,
        "seed": seed,
        "lockstep": lockstep,
        "success": result.success,
        "failure": result.failure,
        "collisions": len(result.collisions or ()),
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "retransmits": result.link.get("retransmits"),
        "forged_accepted": audit.get("forged_accepted"),
        "applied_twice": audit.get("applied_twice"),
        "max_command_age_ms": audit.get("max_command_age_ms"),
    }


def _summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    ages = [r["max_command_age_ms"] for r in runs if r["max_command_age_ms"] is not None]
    return {
        "runs": len(runs),
        "succeeded": sum(r["success"] for r in runs),
        "collisions": sum(r["collisions"] for r in runs),
        "failures": dict(Counter(_kind(r["failure"]) for r in runs if not r["success"])),
        "forged_accepted": sum(r["forged_accepted"] or 0 for r in runs),
        "applied_twice": sum(r["applied_twice"] or 0 for r in runs),
        "max_command_age_ms": max(ages) if ages else None,
        "mean_sim_time_s": round(sum(r["sim_time_s"] for r in runs) / max(len(runs), 1), 1),
    }


def _kind(failure: str | None) -> str:
    """A failure message without its numbers, so alike failures count together."""
    text = failure or "the world disagrees"
    return "".join(ch for ch in text if not ch.isdigit())[:90]


async def _kill_host_and_watch(kill_after_s: float) -> dict[str, Any]:
    scenario = Scenario(clock="realtime")
    with tempfile.TemporaryDirectory() as tmp:
        link = Path(tmp) / "tty"
        async with emulate_on_pty(scenario, link=link, max_ms=120_000) as emulator:
            host = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "aksen_bridge.cli",
                    "run",
                    "--port",
                    str(link),
                    "--course",
                    "seed",
                    "--start",
                    "A",
                    "--quiet",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            await asyncio.sleep(kill_after_s)
            robot = emulator.world.robot
            for _ in range(2000):  # kill it while it drives, not during a claw stop
                if robot.pwm_left or robot.pwm_right:
                    break
                await asyncio.sleep(0.01)
            moving = bool(robot.pwm_left or robot.pwm_right)
            killed_at = emulator.machine.now
            host.send_signal(signal.SIGKILL)
            host.wait()
            await asyncio.sleep(1.0)
        events = [e for e in emulator.events if e.t_ms >= killed_at]
    stops = [e.t_ms for e in events if e.kind is EventKind.WATCHDOG]
    return {
        "moving_at_kill": moving,
        "kill_to_motors_off_ms": (stops[0] - killed_at) if stops else None,
    }


def watchdog_after_kill(kill_after_s: float = 3.0) -> dict[str, Any]:
    """A host process drives the emulator over a pty and is killed with SIGKILL: how long
    until the board's watchdog stops the motors (goal: the TTL, 300 ms, plus one frame)."""
    return asyncio.run(_kill_host_and_watch(kill_after_s))


def run(quick: bool) -> dict[str, Any]:
    started = time.perf_counter()
    names = ["seed"] if quick else catalogue.names()
    seeds = range(2) if quick else SEEDS
    cases = [(n, r, s, True) for r in RATES for n in names for s in seeds]
    realtime = [("seed", 0.01, s, False) for s in (range(1) if quick else range(4))]
    workers = min(4, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        lock = list(pool.map(run_case, cases))
    # Real-time runs wait on the wire, not the CPU: they run side by side.
    with ProcessPoolExecutor(max_workers=4) as pool:
        real = list(pool.map(run_case, realtime))
    by_rate = {f"{rate:g}": _summary([r for r in lock if r["rate"] == rate]) for rate in RATES}
    return {
        "lockstep": by_rate,
        "realtime_seed_1pct": _summary(real),
        "watchdog_after_kill": watchdog_after_kill(),
        "runs": lock + real,
        "wall_s": round(time.perf_counter() - started, 1),
    }
