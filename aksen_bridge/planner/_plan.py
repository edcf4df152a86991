"""The planner's entry point: flood, strategy, assembly."""

from __future__ import annotations

from dataclasses import replace

from ..courses.model import Course
from ._assemble import Trip, assemble
from ._costs import CostModel
from ._fast import fast_trips
from ._grid import Grid, Reach, flood
from ._seed import seed_trips
from ._types import Plan, PlanError, Unreachable

__all__ = ["STRATEGIES", "plan"]

STRATEGIES = ("fast", "seed")


def plan(
    course: Course,
    strategy: str = "fast",
    costs: CostModel | None = None,
    *,
    time_budget_s: float | None = None,
) -> Plan:
    """The delivery plan for ``course`` from its start, by ``strategy``.

    ``time_budget_s`` bounds the ``fast`` order search when there are many stations (see
    ``_order``): it then stops with the best order found so far, and spends the time left on
    restarts. None: the search runs until no single move of a trip helps.
    """
    if strategy not in STRATEGIES:
        raise PlanError(f"unknown strategy {strategy!r}; known: {', '.join(STRATEGIES)}")
    if time_budget_s is not None and not time_budget_s > 0:
        raise PlanError(f"time budget {time_budget_s!r} s: expected a positive number of seconds")
    costs = costs or CostModel()
    grid = Grid.of(course)
    reach = flood(grid, course.start, course.targets)
    seed = _assembled(grid, course, "seed", *seed_trips(grid, reach, course.start), reach, costs)
    if strategy == "seed":
        return seed
    trips, missed = fast_trips(grid, reach, course.start, costs, time_budget_s)
    fast = _assembled(grid, course, "fast", trips, missed, reach, costs)
    # Within the model's resolution two plans are a tie in reality too, and a tie keeps the
    # seed's plan: so fast is never slower than seed by more than the model can tell. The
    # resolution grows with the mission (on open, brisk: 1.55 s, 0.55 %, predicted, 0.4 s
    # slower in reality), hence a fraction of it besides the fixed floor.
    same = fast.stations and set(fast.stations) == set(seed.stations)
    gain = max(costs.min_gain_s, costs.min_gain_fraction * seed.expected_time_s)
    if same and fast.expected_time_s > seed.expected_time_s - gain:
        return replace(seed, strategy="fast")
    return fast


def _assembled(
    grid: Grid,
    course: Course,
    strategy: str,
    trips: list[Trip],
    missed: list[Unreachable],
    reach: Reach,
    costs: CostModel,
) -> Plan:
    unreachable = sorted([*reach.unreachable, *missed], key=lambda u: u.station)
    return assemble(
        grid,
        strategy=strategy,
        course_name=course.name,
        start=course.start,
        trips=trips,
        unreachable=unreachable,
        costs=costs,
    )
