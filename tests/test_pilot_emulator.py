"""Closed loop on the emulator, in lockstep: plan -> pilot -> deliveries, for every catalogue
course, both starts and both profiles, and the smooth profile over noisy seeds.

Runs are independent and CPU-bound, so they are computed once, in a process pool, and each test
looks its run up.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from functools import cache

import pytest

from aksen_bridge.benchmarks.pilot import Outcome, deliver
from aksen_bridge.courses import catalogue

PROFILES = ("smooth", "seed")
CASES = [(name, start, p) for name in catalogue.names() for start in "AB" for p in PROFILES]
SEEDS = range(1, 21)  # the 100-seed sweep is a benchmark: aksen-bridge bench --only pilot


def _run(case: tuple[str, str, str, int]) -> tuple[bool, str, int]:
    name, start, profile, seed = case
    outcome: Outcome = deliver(name, start, profile, seed=seed)
    return outcome.success, outcome.explain(), outcome.result.world_ms


@cache
def _results() -> dict[tuple[str, str, str, int], tuple[bool, str, int]]:
    cases = [(*c, 0) for c in CASES] + [("seed", "A", "smooth", s) for s in SEEDS]
    with ProcessPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        return dict(zip(cases, pool.map(_run, cases), strict=True))


@pytest.mark.slow
@pytest.mark.parametrize(("course", "start"), [(c, s) for c, s, p in CASES if p == "smooth"])
def test_smooth_delivers_every_catalogue_course(course: str, start: str) -> None:
    ok, why, _ = _results()[(course, start, "smooth", 0)]
    assert ok, why


@pytest.mark.slow
@pytest.mark.parametrize(("course", "start"), [(c, s) for c, s, p in CASES if p == "seed"])
def test_seed_profile_delivers_every_catalogue_course(course: str, start: str) -> None:
    # single B and wide B used to fail: the W's turn was crossTurn (inner wheel at
    # supportMotorSpeed), whose wide arc from a robot backed onto the crossing brought the row
    # down only at the next crossing, where it counted it twice or took the cross line.
    ok, why, _ = _results()[(course, start, "seed", 0)]
    assert ok, why


@pytest.mark.slow
def test_smooth_delivers_the_seed_course_over_noisy_seeds() -> None:
    runs = {s: _results()[("seed", "A", "smooth", s)] for s in SEEDS}
    failed = {s: why for s, (ok, why, _) in runs.items() if not ok}
    assert not failed, failed


def test_one_delivery_is_deterministic() -> None:
    a = deliver("seed-job", "B", "smooth", seed=3)
    b = deliver("seed-job", "B", "smooth", seed=3)
    assert a.success, a.explain()
    assert a.result.world_ms == b.result.world_ms
    assert [(e.kind, e.t_ms) for e in a.result.events] == [
        (e.kind, e.t_ms) for e in b.result.events
    ]
