"""Lockstep speed of the emulator on the virtual clock: world, board and the full byte path
(encode, paced pipe, decode on both ends) against real time, on the seed course, driven by a
scripted host in the same process; and a whole seed-course delivery job (planner, pilot, link,
board, world); and a sweep of noisy seed-course missions on two processes, extrapolated to 1,000.
"""

from __future__ import annotations

import asyncio
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from ..emulator import Scenario, emulate_in_memory, run_virtual, seed_course
from ..emulator.scripted import ScriptedHost, open_loop

__all__ = ["PATTERN", "run"]

# Forward and back along the start line, then a spin each way: it stays clear of the barriers,
# so the figure is the steady cost of driving, not of a robot pushing against a wall.
PATTERN = [(1500, 6, 6), (1500, -6, -6), (1000, 6, -6), (1000, -6, 6)]


async def _drive(period_ms: int, world_ms: int, record: Path | None) -> dict[str, Any]:
    scenario = Scenario(course=seed_course("A"), seed=7)
    host_end, emulator = emulate_in_memory(scenario, record=record)
    host = ScriptedHost(host_end, open_loop(PATTERN), period_ms=period_ms, keep_reports=False)
    cpu = time.process_time()
    result, _ = await asyncio.gather(emulator.run(), host.run(until_ms=world_ms))
    cpu_s = time.process_time() - cpu
    emulator_s = result.wall_s - host.busy_s
    return {
        "world_s": result.world_ms / 1000,
        "wall_s": round(result.wall_s, 3),
        "host_busy_s": round(host.busy_s, 3),
        # Everything in the process, the scripted host's decoding and deciding included.
        "speedup": round(result.speedup, 1),
        # Without the host's own work: what the world, the board and the pipe cost.
        "speedup_without_host": round(result.world_ms / 1000 / emulator_s, 1),
        # Per second of this process's CPU time: what one core gives, whatever else runs.
        "cpu_s": round(cpu_s, 3),
        "speedup_per_cpu_s": round(result.world_ms / 1000 / cpu_s, 1) if cpu_s else None,
        "reports": result.summary["reports"],
        "events": len(result.events),
    }


def _best(
    period_ms: int, world_ms: int, repeats: int, record: Path | None = None
) -> dict[str, Any]:
    # The best of a few runs: the machine is shared, and the figure is what the code can do.
    runs = [run_virtual(lambda: _drive(period_ms, world_ms, record)) for _ in range(repeats)]
    return max(runs, key=lambda r: r["speedup"])


def _job(repeats: int) -> dict[str, Any]:
    """A whole delivery on the seed course from A, everything in the process counted."""
    from ..courses import catalogue
    from ..job import run_on_emulator

    best: dict[str, Any] = {}
    for _ in range(repeats):
        cpu = time.process_time()
        result, _ = asyncio.run(run_on_emulator(catalogue.course("seed", "A"), seed=1))
        cpu_s = time.process_time() - cpu  # every thread's: the job's loop runs on its own
        sim_s = result.sim_time_s or 0.0  # always set on the emulator
        speedup = sim_s / result.wall_time_s if result.wall_time_s else 0.0
        if speedup > best.get("speedup", -1.0):
            best = {
                "success": result.success,
                "sim_s": result.sim_time_s,
                "wall_s": result.wall_time_s,
                "speedup": round(speedup, 1),
                "cpu_s": round(cpu_s, 3),
                "speedup_per_cpu_s": round(sim_s / cpu_s, 1) if cpu_s else None,
            }
    return best


def _mission(seed: int) -> tuple[float, bool, float]:
    """One noisy seed-course delivery in lockstep (a sweep's unit): sim s, success, CPU s."""
    from ..courses import catalogue
    from ..job import run_on_emulator

    cpu = time.process_time()
    result, _ = asyncio.run(run_on_emulator(catalogue.course("seed", "A"), seed=seed))
    return result.sim_time_s or 0.0, result.success, time.process_time() - cpu  # None: no world


def _sweep(missions: int, workers: int = 2) -> dict[str, Any]:
    """``missions`` seed-course deliveries (seeds 0.., the emulator's default noise) on
    ``workers`` processes, one per core; extrapolated to a sweep of 1,000."""
    started = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        runs = list(pool.map(_mission, range(missions)))
    wall = time.perf_counter() - started
    cpu = sum(r[2] for r in runs)
    return {
        "missions": missions,
        "workers": workers,
        "succeeded": sum(1 for r in runs if r[1]),
        "sim_s_per_mission": round(sum(r[0] for r in runs) / missions, 2),
        "wall_s": round(wall, 2),
        "cpu_s_per_mission": round(cpu / missions, 3),
        "sweep_1000_wall_min": round(wall / missions * 1000 / 60, 1),
        # What two otherwise idle cores would take: the CPU time split over the workers.
        "sweep_1000_cpu_bound_min": round(cpu / missions * 1000 / workers / 60, 1),
        "target_sweep_1000_min": 10,
    }


def run(quick: bool) -> dict[str, Any]:
    world_ms = 10_000 if quick else 60_000
    repeats = 1 if quick else 3
    with tempfile.TemporaryDirectory() as tmp:
        recorded = _best(20, world_ms, 1, Path(tmp) / "run.jsonl")
    return {
        "course": "seed",
        "clock": "lockstep",
        "substep_ms": Scenario().substep_ms,
        "pattern": PATTERN,
        "period_20ms": _best(20, world_ms, repeats),
        "period_40ms": _best(40, world_ms, repeats),
        "period_20ms_recorded": recorded,
        "job_seed_course": _job(1 if quick else 3),
        "sweep": _sweep(2 if quick else 40),
        "target_speedup": 200,
    }
