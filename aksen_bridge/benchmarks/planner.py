"""The planner at scale: planning time and memory on large random courses, the anytime order
search against its time budget, and its distance from the exact order where that is known.

Limits from issue 14: ``fast`` within 1 s on 200 x 200 with 100 stations, within 2 s on
1000 x 1000 with 20, under 500 MB there.
"""

from __future__ import annotations

import math
import random
import resource
import statistics
import time
import tracemalloc
from collections.abc import Callable, Sequence
from typing import Any

from ..courses.model import Course
from ..planner import (
    NORTH,
    CostModel,
    Grid,
    exact_order,
    flood,
    greedy_order,
    order_cost,
    plan,
    search_order,
    trip_tables,
)

__all__ = ["big_course", "run"]

LIMITS_S = {(200, 100): 1.0, (1000, 20): 2.0, (200, 20): 1.0}
MEMORY_LIMIT_MB = 500


def big_course(
    size: int, stations: int, *, blocked: float = 0.2, seed: int = 4, middle: bool = False
) -> Course:
    """A random size x size course: ``blocked`` of the inner crossings closed, stations on the
    border where an open crossing leads to them, all reachable from A. The depot sits in the
    middle of the last row, or with ``middle`` in the middle of the course: four first moves
    there, so four times the tables (the planner's worst case for its size)."""
    rng = random.Random(seed)
    cells = [
        "x" if r in (0, size - 1) or c in (0, size - 1) or rng.random() < blocked else "."
        for r in range(size)
        for c in range(size)
    ]
    if middle:
        start = (size // 2) * size + size // 2
        for cell in (start, start - 1, start + 1, start - size, start + size):
            cells[cell] = "."
    else:
        start = (size - 1) * size + size // 2
        cells[start] = cells[start - size] = "."
    probe = Course(cells="".join(cells), columns=size, rows=size, start=start)
    dist = flood(Grid.of(probe), start, ()).dist
    border = [
        (edge, inner)
        for edge, inner in (
            *((c, c + size) for c in range(1, size - 1)),
            *((r * size, r * size + 1) for r in range(1, size - 1)),
            *((r * size + size - 1, r * size + size - 2) for r in range(1, size - 1)),
        )
        if dist[inner] > 0
    ]
    for edge, _ in rng.sample(border, stations):
        cells[edge] = "F"
    name = f"random-{size}" + "-middle" * middle
    return Course(name=name, cells="".join(cells), columns=size, rows=size, start=start)


def _median_s(course: Course, strategy: str, repeats: int) -> tuple[float, float]:
    """Median wall and CPU seconds of one plan: on a shared machine the CPU time is the
    planner's own cost, the wall time what a user waits."""
    wall, cpu = [], []
    for _ in range(repeats):
        started, used = time.perf_counter(), time.process_time()
        plan(course, strategy)
        wall.append(time.perf_counter() - started)
        cpu.append(time.process_time() - used)
    return statistics.median(wall), statistics.median(cpu)


def _peak_mb(course: Course) -> float:
    """The most memory one ``fast`` plan holds at once (numpy's arrays included)."""
    tracemalloc.start()
    try:
        plan(course)
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def _scale(size: int, stations: int, repeats: int, middle: bool = False) -> dict[str, Any]:
    course = big_course(size, stations, middle=middle)
    fast, seed = plan(course), plan(course, "seed")
    fast_s, seed_s = _median_s(course, "fast", repeats), _median_s(course, "seed", repeats)
    out: dict[str, Any] = {
        "grid": f"{size}x{size}",
        "stations": stations,
        "depot": "middle" if middle else "last row",
        "fast_plan_s": round(fast_s[0], 3),
        "fast_plan_cpu_s": round(fast_s[1], 3),
        "seed_plan_s": round(seed_s[0], 3),
        "seed_plan_cpu_s": round(seed_s[1], 3),
        "fast_expected_s": fast.expected_time_s,
        "seed_expected_s": seed.expected_time_s,
        "fast_peak_mb": round(_peak_mb(course), 1),
    }
    if (size, stations) in LIMITS_S:
        out["limit_s"] = LIMITS_S[(size, stations)]
    return out


def _anytime(size: int, stations: int, budgets: list[float | None]) -> list[dict[str, Any]]:
    course = big_course(size, stations)
    seed = plan(course, "seed").expected_time_s
    out: list[dict[str, Any]] = [{"grid": f"{size}x{size}", "stations": stations}]
    for budget in budgets:
        started = time.process_time()
        made = plan(course, time_budget_s=budget)
        out.append(
            {
                "time_budget_s": budget,
                "plan_cpu_s": round(time.process_time() - started, 3),
                "expected_s": made.expected_time_s,
                "gain_over_seed_pct": round(100 * (1 - made.expected_time_s / seed), 2),
            }
        )
    return out


Tables = dict[int, Sequence[Sequence[float]]]


def _tables(course: Course) -> Tables:
    grid = Grid.of(course)
    reach = flood(grid, course.start, course.targets)
    return trip_tables(grid, reach, course.start, CostModel())


def _random_tables(n: int, seed: int) -> Tables:
    """Trip tables harder than a course's: a base cost, heading extras drawn at random, 40 % of
    the entries impossible, one way round each trip always open."""
    rng = random.Random(seed)
    out: Tables = {}
    for s in range(n):
        base = rng.uniform(10, 60)
        extras = (0, 1, 2, 2.5, 4)
        row = [
            [math.inf if rng.random() < 0.4 else base + rng.choice(extras) for _ in "1234"]
            for _ in "1234"
        ]
        row[rng.randrange(4)][rng.randrange(4)] = base
        out[s] = row
    return out


def _gap(
    counts: list[int], instances: int, budget: float, source: Callable[[int, int], Tables]
) -> list[dict[str, Any]]:
    """The heuristic order against the exact one, on instances small enough for the exact DP."""
    out = []
    for n in counts:
        plain: list[float] = []
        timed: list[float] = []
        for k in range(instances):
            tables = source(n, 100 + k)
            greedy = greedy_order(sorted(tables), tables, NORTH)
            seed = sorted(greedy)  # the trips some order can drive, as the planner has them
            best = exact_order(seed, tables, NORTH)[1]
            for budget_s, into in ((None, plain), (budget, timed)):
                found = search_order(seed, greedy, tables, NORTH, budget_s)
                into.append(100 * (order_cost(found, tables, NORTH) / best - 1))
        out.append(
            {
                "stations": n,
                "instances": instances,
                "gap_pct_mean": round(statistics.fmean(plain), 3),
                "gap_pct_max": round(max(plain), 3),
                "exact_found": sum(g < 1e-9 for g in plain),
                f"gap_pct_max_budget_{budget:g}s": round(max(timed), 3),
                f"exact_found_budget_{budget:g}s": sum(g < 1e-9 for g in timed),
            }
        )
    return out


def _course_tables(n: int, seed: int) -> Tables:
    return _tables(big_course(30, n, seed=seed))


def run(quick: bool) -> dict[str, Any]:
    if quick:
        scale = [_scale(60, 20, 2), _scale(60, 60, 2)]
        anytime = _anytime(60, 60, [0.01, None])
        gap = _gap([9], 3, 0.02, _course_tables)
        gap_random = _gap([9], 3, 0.02, _random_tables)
    else:
        scale = [
            _scale(200, 20, 5),
            _scale(200, 100, 5),
            _scale(200, 400, 1),
            _scale(500, 10, 3),
            _scale(1000, 20, 3),
            _scale(1000, 20, 3, middle=True),
        ]
        anytime = _anytime(200, 400, [0.05, 0.2, 1.0, None])
        gap = _gap([9, 10, 11, 12], 10, 0.05, _course_tables)
        gap_random = _gap([9, 10, 11, 12], 10, 0.05, _random_tables)
    return {
        "scale": scale,
        "anytime": anytime,
        "gap_from_exact_courses": gap,
        "gap_from_exact_random_tables": gap_random,
        "process_max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "memory_limit_mb": MEMORY_LIMIT_MB,
    }
