"""The fast strategy's trip order: exact on few trips, anytime on many, always a valid plan."""

from __future__ import annotations

import math
import random
from itertools import permutations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aksen_bridge.benchmarks.planner import big_course
from aksen_bridge.config import CostModel
from aksen_bridge.planner import PlanError, plan
from aksen_bridge.planner._fast import _Tables
from aksen_bridge.planner._grid import Grid, flood
from aksen_bridge.planner._order import (
    best_order,
    exact_order,
    greedy_order,
    order_cost,
    search_order,
)
from aksen_bridge.planner.checker import check_plan

pytestmark = pytest.mark.parallel_safe

Tables = dict[int, list[list[float]]]


def _random_tables(rng: random.Random, n: int) -> Tables:
    """Trip tables like the planner's: a base cost, heading-dependent extras, some entries
    impossible (the robot cannot arrive with every heading)."""
    out: Tables = {}
    for s in range(n):
        base = rng.uniform(10, 60)
        out[s] = [
            [
                math.inf if rng.random() < 0.4 else base + rng.choice((0, 1, 2, 2.5, 4))
                for _ in "1234"
            ]
            for _ in "1234"
        ]
        out[s][rng.randrange(4)][rng.randrange(4)] = base  # at least one way round
    return out


def _brute_force(tables: Tables, start: int) -> float:
    return min(order_cost(p, tables, start) for p in permutations(tables))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(0, 3), st.randoms(use_true_random=False))
def test_the_exact_order_is_the_brute_force_optimum(n: int, start: int, rng: random.Random) -> None:
    tables = _random_tables(rng, n)
    optimum = _brute_force(tables, start)
    order, cost = exact_order(list(tables), tables, start)
    assert sorted(order) == sorted(tables)
    assert cost == pytest.approx(optimum) and order_cost(order, tables, start) == pytest.approx(
        optimum
    )
    if optimum < math.inf:  # best_order: exact up to EXACT_MAX trips
        found, headings, left_out = best_order(tables, start_heading=start, seed_order=list(tables))
        if not left_out:
            assert order_cost(found, tables, start) == pytest.approx(optimum)
            assert len(headings) == n


def test_small_courses_get_the_exact_order_on_the_ground() -> None:
    course = big_course(24, 7, seed=11)
    # Every gain counts here (no tie rule): the test is the order search, not the tie-break.
    fast = plan(course, costs=CostModel(min_gain_s=0, min_gain_fraction=0))
    seed = plan(course, "seed")
    assert check_plan(course, fast.commands).ok
    # Every order of the seven trips, each with its own best trips: none is cheaper than fast's.
    grid = Grid.of(course)
    reach = flood(grid, course.start, course.targets)
    tabs = _Tables(grid, reach, course.start, CostModel())
    tables = {s: [[r.cost for r in row] for row in tabs.table(s)] for s in reach.reachable}
    costs = CostModel()
    pickups = (len(tables) - 1) * (costs.claw_s + costs.pickup_s) + costs.plan_s
    assert fast.expected_time_s == pytest.approx(_brute_force(tables, 0) + pickups)
    assert fast.expected_time_s <= seed.expected_time_s


@pytest.mark.parametrize("budget", [1e-4, 0.05, None])
def test_anytime_plans_on_many_stations_all_pass_the_checker(budget: float | None) -> None:
    course = big_course(50, 40, seed=5)
    fast = plan(course, time_budget_s=budget)
    seed = plan(course, "seed")
    check = check_plan(course, fast.commands)
    assert check.ok, check.error
    assert sorted(fast.stations) == sorted(course.targets)
    # The seed's order is among the starts, so even a budget cut short never loses to it.
    assert fast.expected_time_s <= seed.expected_time_s + 1e-9


def test_a_longer_budget_is_never_worse() -> None:
    course = big_course(50, 40, seed=5)
    quick = plan(course, time_budget_s=1e-4)
    longer = plan(course, time_budget_s=0.1)
    assert longer.expected_time_s <= plan(course).expected_time_s + 1e-9
    assert longer.expected_time_s <= quick.expected_time_s + 1e-9


@pytest.mark.parametrize("budget", [0.0, -1.0, math.nan])
def test_a_budget_that_is_no_positive_time_is_refused(budget: float) -> None:
    with pytest.raises(PlanError, match="time budget"):
        plan(big_course(20, 3), time_budget_s=budget)


@settings(max_examples=12, deadline=None)
@given(st.integers(9, 14), st.integers(0, 3), st.randoms(use_true_random=False))
def test_the_search_never_loses_to_its_starts_nor_beats_the_optimum(
    n: int, start: int, rng: random.Random
) -> None:
    tables = _random_tables(rng, n)
    greedy = greedy_order(list(tables), tables, start)
    seed = sorted(greedy)  # as the planner does: only trips some order can drive
    found = search_order(seed, greedy, tables, start, None)
    assert sorted(found) == sorted(seed)
    value = order_cost(found, tables, start)
    # Equal orders' sums may differ in the last bit (their terms added in another order).
    starts = min(order_cost(seed, tables, start), order_cost(greedy, tables, start))
    assert value <= starts + 1e-9
    if len(seed) <= 9:
        assert value >= exact_order(seed, tables, start)[1] - 1e-9
