"""The pilot in closed loop over the whole stack (planner, pilot, Board API, link, bytes,
emulator), in lockstep: success rates and mission times of the three profiles over noisy seeds,
their distance from the physical limit (pilot.mission_bound), the catalogue and generated
courses against ``seed`` + ``seed``, and the robustness sweep (sensor noise, wheel noise,
gain mismatch) up to where each profile breaks. docs/pilot.md and docs/benchmarks.md have the
tables. ``AKSEN_BENCH_CATALOGUE_SEEDS=100`` also runs ``brisk`` + ``fast`` on every course-start
over that many seeds at the default and the harsh noise (the direct lockstep driver: about
5,200 missions, 20 minutes on two cores with the compiled build, some 45 in pure Python)."""

from __future__ import annotations

import asyncio
import os
import statistics
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from ..courses import catalogue, course_named, generated_course, generated_name
from ..emulator import NoiseLevels, RobotSpec
from ..job import JobResult, run_on_emulator
from . import env_count

__all__ = ["generated_course", "run"]

PROFILES = ("brisk", "smooth", "seed")
# docs/emulator.md's harsh setting: sensor noise 8 counts, wheel noise 8 %, 6 % gain mismatch.
HARSH = {"sensor_sd": 8.0, "wheel_sd": 0.08, "gain_mismatch": 0.06}
DEFAULT = {"sensor_sd": 3.0, "wheel_sd": 0.03, "gain_mismatch": 0.02}
# The sweep: one figure at a time raised from the default, the others at their defaults.
SWEEP = {
    "sensor_sd": (3.0, 8.0, 15.0, 25.0, 40.0),
    "wheel_sd": (0.03, 0.08, 0.15, 0.25, 0.4),
    "gain_mismatch": (0.02, 0.06, 0.12, 0.2, 0.3),
}

Job = tuple[str, str, str, str, int, tuple[tuple[str, float], ...]]


def _job_result(job: Job, *, direct: bool = False) -> JobResult:
    name, start, profile, strategy, seed, levels = job
    figures = {**DEFAULT, **dict(levels)}
    result, _ = asyncio.run(
        run_on_emulator(
            course_named(name, start),
            profile=profile,
            strategy=strategy,
            seed=seed,
            noise=NoiseLevels(sensor_sd=figures["sensor_sd"], wheel_sd=figures["wheel_sd"]),
            robot=RobotSpec(gain_mismatch=figures["gain_mismatch"]),
            direct=direct,
        )
    )
    return result


def _one(job: Job) -> dict[str, Any]:
    result = _job_result(job)
    return {
        "success": result.success,
        "mission_s": result.mission_time_s,
        "bound_s": result.bound_s,
        "over_bound": result.time_over_bound,
        "bound": result.bound,
        "over_bound_rows": result.over_bound,
        "wall_s": result.wall_time_s,
        "cycle_p50_us": result.cycle_cpu_us.get("p50", 0.0),
        "cycle_p99_us": result.cycle_cpu_us.get("p99", 0.0),
        "failure": None if result.success else (result.failure or "")[:200],
    }


def _delivery(job: Job) -> dict[str, Any]:
    """One run of the catalogue-wide robustness check (the direct driver: the same run, faster):
    did it deliver, and if not, why."""
    result = _job_result(job, direct=True)
    return {
        "success": result.success,
        "collisions": len(result.collisions or []),
        "failure": None if result.success else (result.failure or "")[:200],
    }


def _robustness(rows: dict[Job, dict[str, Any]]) -> dict[str, Any]:
    """Per course-start, how many seeds delivered at the default and at the harsh noise, the
    failures by seed, and the totals."""
    delivered: Counter[tuple[str, str]] = Counter()
    ran: Counter[tuple[str, str]] = Counter()
    failures: dict[str, dict[str, str]] = {}
    collisions = 0
    for job, row in rows.items():
        key, noise = f"{job[0]} {job[1]}", "harsh" if job[5] else "default"
        for counted in ((key, noise), ("total", noise)):
            delivered[counted] += bool(row["success"])
            ran[counted] += 1
        collisions += row["collisions"]
        if not row["success"] or row["collisions"]:
            why = row["failure"] or f"{row['collisions']} collisions"
            failures.setdefault(key, {})[f"{noise} {job[4]}"] = why
    keys = dict.fromkeys(f"{job[0]} {job[1]}" for job in rows)

    def rate(key: str, noise: str) -> str:
        return f"{delivered[key, noise]}/{ran[key, noise]}"

    courses = {
        key: {"default": rate(key, "default"), "harsh": rate(key, "harsh"),
              "failures": failures.get(key, {})}
        for key in keys
    }  # fmt: skip
    total = {"default": rate("total", "default"), "harsh": rate("total", "harsh"),
             "collisions": collisions}  # fmt: skip
    return {"courses": courses, "total": total}


def _mean(values: list[float]) -> float | None:
    return round(statistics.fmean(values), 2) if values else None


def _rate(rows: list[tuple[Job, dict[str, Any]]]) -> dict[str, Any]:
    good = [r for _, r in rows if r["success"]]
    return {
        "success": len(good),
        "of": len(rows),
        "mission_s_mean": _mean([r["mission_s"] for r in good]),
        "over_bound_mean": _mean([r["over_bound"] for r in good]),
        "wall_s_mean": _mean([r["wall_s"] for _, r in rows]),
        "control_cycle_p50_us": round(statistics.median(r["cycle_p50_us"] for _, r in rows), 1),
        "control_cycle_p99_us": round(max(r["cycle_p99_us"] for _, r in rows), 1),
        "failures": {job[4]: r["failure"] for job, r in rows if not r["success"]},
    }


def _by_command(runs: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Where brisk's time over the bound went (JobResult.over_bound), the mean over ``runs``:
    per command or pair, how many and the seconds over, the most first."""
    over: dict[str, list[float]] = {}
    counts: dict[str, int] = {}
    for run in runs:
        for row in run["over_bound_rows"] or []:
            over.setdefault(row["commands"], []).append(row["over_s"])
            counts[row["commands"]] = row["count"]
    ranked = sorted(over.items(), key=lambda kind: -statistics.fmean(kind[1]))
    return {key: {"count": counts[key], "over_s": _mean(values)} for key, values in ranked}


def _courses(
    rows: dict[Job, dict[str, Any]], names: list[tuple[str, str]], seeds: range
) -> dict[str, Any]:
    """Each course: ``seed`` + ``seed`` and ``brisk`` + ``fast`` over the same seeds at the
    default noise, their mean mission times over the delivered runs, the bound and the ratios.
    (The seed course from A also has the 100-seed runs, the harsh ones among them: those are
    not the course's figures.)"""

    def runs(name: str, start: str, profile: str, strategy: str) -> list[dict[str, Any]]:
        key = (name, start, profile, strategy)
        return [r for job, r in rows.items() if job[:4] == key and job[4] in seeds and not job[5]]

    out: dict[str, Any] = {}
    for name, start in names:
        ref = runs(name, start, "seed", "seed")
        mine = runs(name, start, "brisk", "fast")
        ref_good = [r for r in ref if r["success"]]
        good = [r for r in mine if r["success"]]
        time_s = _mean([r["mission_s"] for r in good])
        ref_s = _mean([r["mission_s"] for r in ref_good])
        out[f"{name} {start}"] = {
            "seed_seed_s": ref_s,
            "seed_seed_success": f"{len(ref_good)}/{len(ref)}",
            "seed_seed_failures": [r["failure"] for r in ref if not r["success"]],
            "brisk_fast_s": time_s,
            "brisk_success": f"{len(good)}/{len(mine)}",
            "brisk_over_seed_seed": round(time_s / ref_s, 3) if time_s and ref_s else None,
            "bound_s": mine[0]["bound_s"] if mine else None,
            "brisk_over_bound": _mean([r["over_bound"] for r in good]),
            "seed_seed_over_bound": _mean([r["over_bound"] for r in ref_good]),
            "brisk_over_bound_by_command": _by_command(good),
        }
    return out


def run(quick: bool) -> dict[str, Any]:
    n = 10 if quick else 100
    sweep_n = 4 if quick else 10
    course_seeds = range(2 if quick else 5)
    jobs: list[Job] = []
    for profile in PROFILES:
        jobs += [("seed", "A", profile, "fast", s, ()) for s in range(n)]
    for profile in PROFILES:
        jobs += [("seed", "A", profile, "fast", s, tuple(HARSH.items())) for s in range(n)]
    catalogue_names = [
        (c, s) for c in catalogue.names() if c != "sealed" for s in "AB"
    ]  # sealed has no station to drive to
    generated = [(generated_name(g), "A") for g in range(4 if quick else 10)]
    for name, start in catalogue_names + generated:
        jobs += [(name, start, "seed", "seed", s, ()) for s in course_seeds]
        jobs += [(name, start, "brisk", "fast", s, ()) for s in course_seeds]
    # The sweep on the seed-job course, which every profile delivers at the default noise.
    for figure, values in SWEEP.items():
        for value in values[1:]:
            for profile in PROFILES:
                jobs += [
                    ("seed-job", "A", profile, "fast", s, ((figure, value),))
                    for s in range(sweep_n)
                ]
    robust: list[Job] = [
        (name, start, "brisk", "fast", s, levels)
        for levels in ((), tuple(HARSH.items()))
        for name, start in catalogue_names + generated
        for s in range(env_count("AKSEN_BENCH_CATALOGUE_SEEDS", 0))
    ]
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        results = dict(zip(jobs, pool.map(_one, jobs, chunksize=4), strict=True))
        delivered = dict(zip(robust, pool.map(_delivery, robust, chunksize=4), strict=True))
    out: dict[str, Any] = {"seeds": n}
    for profile in PROFILES:
        rows = [(j, r) for j, r in results.items() if j[:4] == ("seed", "A", profile, "fast")]
        out[f"seed A {profile}"] = _rate([(j, r) for j, r in rows if not j[5]])
        out[f"seed A {profile} harsh"] = _rate([(j, r) for j, r in rows if j[5]])
    out["courses"] = _courses(results, catalogue_names + generated, course_seeds)
    sweep: dict[str, Any] = {}
    for figure, values in SWEEP.items():
        for value in values[1:]:
            for profile in PROFILES:
                rows = [
                    (j, r)
                    for j, r in results.items()
                    if j[0] == "seed-job" and j[2] == profile and j[5] == ((figure, value),)
                ]
                rate = _rate(rows)
                sweep[f"{figure}={value} {profile}"] = {
                    k: rate[k] for k in ("success", "of", "mission_s_mean", "failures")
                }
    out["sweep seed-job A"] = sweep
    if robust:
        out["catalogue robustness"] = {"seeds": robust[-1][4] + 1, **_robustness(delivered)}
    return out
