"""The pilot in closed loop over the whole stack (planner, pilot, Board API, link, bytes,
emulator), in lockstep: success rates of both profiles over noisy seeds on the seed course,
simulated and wall time per delivery, and the CPU of one control cycle."""

from __future__ import annotations

import asyncio
import os
import statistics
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from ..courses import catalogue
from ..job import run_on_emulator

__all__ = ["run"]


def _one(job: tuple[str, int]) -> dict[str, Any]:
    profile, seed = job
    result, _ = asyncio.run(
        run_on_emulator(catalogue.course("seed", "A"), profile=profile, seed=seed)
    )
    return {
        "success": result.success,
        "sim_s": result.sim_time_s,
        "wall_s": result.wall_time_s,
        "cycle_p50_us": result.cycle_cpu_us.get("p50", 0.0),
        "cycle_p99_us": result.cycle_cpu_us.get("p99", 0.0),
        "failure": None if result.success else (result.failure or "")[:300],
    }


def run(quick: bool) -> dict[str, Any]:
    """Both profiles on the seed course from A over the same noisy seeds (the emulator's default
    sensor, wheel and gain noise, a different draw per seed)."""
    seeds = range(10 if quick else 100)
    jobs = [(profile, seed) for profile in ("smooth", "seed") for seed in seeds]
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        rows = list(pool.map(_one, jobs, chunksize=4))
    out: dict[str, Any] = {"course": "seed", "start": "A", "seeds": len(seeds)}
    for profile in ("smooth", "seed"):
        mine = [(seed, r) for (p, seed), r in zip(jobs, rows, strict=True) if p == profile]
        good = [r for _, r in mine if r["success"]]
        out[profile] = {
            "success": len(good),
            "of": len(mine),
            "sim_s_mean": round(statistics.fmean(r["sim_s"] for r in good), 1) if good else None,
            "wall_s_mean": round(statistics.fmean(r["wall_s"] for _, r in mine), 3),
            "control_cycle_p50_us": round(statistics.median(r["cycle_p50_us"] for _, r in mine), 1),
            "control_cycle_p99_us": round(max(r["cycle_p99_us"] for _, r in mine), 1),
            "failures": {seed: r["failure"] for seed, r in mine if not r["success"]},
        }
    return out
