"""Lockstep speed of the emulator on the virtual clock: world, board and the full byte path
(encode, paced pipe, decode on both ends) against real time, on the seed course, driven by a
scripted host in the same process; a whole seed-course delivery job (planner, pilot, link,
board, world), on the asyncio lockstep and on the direct driver, with the share of world and
board in it; and a sweep of noisy seed-course missions on two processes (direct driver),
extrapolated to 1,000. ``AKSEN_BENCH_SWEEP=1000`` runs the whole sweep (default 100, 2 quick).
``compiled`` says whether the mypyc build ran (``make fast-lockstep`` makes one; a fresh one
runs unless ``AKSEN_BRIDGE_COMPILED=0``), ``build`` why (aksen_bridge/_compiled.py).
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from .. import _compiled
from ..emulator import Scenario, emulate_in_memory, run_virtual, seed_course
from ..emulator.machine import Machine
from ..emulator.scripted import ScriptedHost, open_loop
from . import env_count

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


@contextlib.contextmanager
def _machine_clock() -> Iterator[list[float]]:
    """Time (perf_counter) spent in the emulator's machine, the world and the board, while
    the block runs: every Machine call the direct driver makes is wrapped."""
    spent = [0.0]
    clock = time.perf_counter
    saved = {name: getattr(Machine, name) for name in ("run_until", "from_host", "next_due")}

    def timed(method: Any) -> Any:
        def call(self: Machine, *args: Any) -> Any:
            started = clock()
            try:
                return method(self, *args)
            finally:
                spent[0] += clock() - started

        return call

    for name, method in saved.items():
        setattr(Machine, name, timed(method))
    try:
        yield spent
    finally:
        for name, method in saved.items():
            setattr(Machine, name, method)


def _job_direct(repeats: int) -> dict[str, Any]:
    """The same delivery on the direct lockstep driver (job/lockstep.py), and how much of it
    the world and the board take (the machine's calls, timed)."""
    from ..courses import catalogue
    from ..job import run_direct

    best: dict[str, Any] = {}
    for _ in range(repeats):
        with _machine_clock() as machine_s:
            cpu, wall = time.process_time(), time.perf_counter()
            result, _ = run_direct(catalogue.course("seed", "A"), seed=1)
            cpu_s, wall_s = time.process_time() - cpu, time.perf_counter() - wall
        sim_s = result.sim_time_s or 0.0
        if not best or cpu_s < best["cpu_s"]:
            best = {
                "success": result.success,
                "sim_s": sim_s,
                "wall_s": round(wall_s, 3),
                "cpu_s": round(cpu_s, 3),
                "speedup": round(sim_s / wall_s, 1),
                "speedup_per_cpu_s": round(sim_s / cpu_s, 1) if cpu_s else None,
                "cpu_us_per_report": round(cpu_s / max(1, result.link["reports"]) * 1e6, 1),
                # World + board: the machine's share of the wall time (the timing adds a
                # little); the rest is the host end, the pilot and the driver.
                "world_board_s": round(machine_s[0], 3),
                "world_board_speedup": round(sim_s / machine_s[0], 1) if machine_s[0] else None,
                # Its share of the CPU time (the CPU clock is a system call: too dear to read
                # around every call), and the speed-up of world + board per CPU second.
                "world_board_share": round(machine_s[0] / wall_s, 3),
                "world_board_speedup_per_cpu_s": round(sim_s / (cpu_s * machine_s[0] / wall_s), 1)
                if machine_s[0] and cpu_s
                else None,
            }
    return best


def _mission(seed: int) -> tuple[float, bool, float]:
    """One noisy seed-course delivery in lockstep on the direct driver (a sweep's unit): sim
    s, success, CPU s (planning included)."""
    from ..courses import catalogue
    from ..job import run_direct

    cpu = time.process_time()
    result, _ = run_direct(catalogue.course("seed", "A"), seed=seed)
    return result.sim_time_s or 0.0, result.success, time.process_time() - cpu  # None: no world


def _sweep(missions: int, workers: int = 2) -> dict[str, Any]:
    """``missions`` seed-course deliveries (seeds 0.., the emulator's default noise) on
    ``workers`` processes, one per core; extrapolated to a sweep of 1,000."""
    load = os.getloadavg()[0]
    started = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        runs = list(pool.map(_mission, range(missions), chunksize=max(1, missions // 50)))
    wall = time.perf_counter() - started
    cpu = sum(r[2] for r in runs)
    return {
        "missions": missions,
        "workers": workers,
        "driver": "direct",
        "succeeded": sum(1 for r in runs if r[1]),
        "sim_s_per_mission": round(sum(r[0] for r in runs) / missions, 2),
        "wall_s": round(wall, 2),
        "cpu_s_per_mission": round(cpu / missions, 3),
        "sweep_1000_wall_min": round(wall / missions * 1000 / 60, 1),
        # What two otherwise idle cores would take: the CPU time split over the workers.
        "sweep_1000_cpu_bound_min": round(cpu / missions * 1000 / workers / 60, 1),
        "target_sweep_1000_min": 10,
        # The machine is shared: the load average (1 min) before and after the sweep.
        "load_before": round(load, 2),
        "load_after": round(os.getloadavg()[0], 2),
    }


def run(quick: bool) -> dict[str, Any]:
    world_ms = 10_000 if quick else 60_000
    repeats = 1 if quick else 3
    with tempfile.TemporaryDirectory() as tmp:
        recorded = _best(20, world_ms, 1, Path(tmp) / "run.jsonl")
    return {
        "course": "seed",
        "clock": "lockstep",
        "compiled": _compiled.active(),
        "build": _compiled.status(),
        "substep_ms": Scenario().substep_ms,
        "pattern": PATTERN,
        "period_20ms": _best(20, world_ms, repeats),
        "period_40ms": _best(40, world_ms, repeats),
        "period_20ms_recorded": recorded,
        "job_seed_course": _job(1 if quick else 3),
        "job_seed_course_direct": _job_direct(1 if quick else 3),
        "sweep": _sweep(env_count("AKSEN_BENCH_SWEEP", 2 if quick else 100)),
        "target_speedup": 200,
        "target_world_board_speedup": 400,
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
