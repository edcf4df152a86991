"""The planner: from a course and a start to a plan of ``F L R W G`` commands. Pure logic.

``plan(course, strategy="fast", costs=None)`` returns a :class:`Plan`. Strategies: ``seed``
(the seed's algorithm, faithfully) and ``fast`` (cheapest by the cost model). The plan checker
in :mod:`aksen_bridge.planner.checker` runs a command string independently of this code.
"""

from ._costs import COST_TERMS, CostModel, command_terms, command_time
from ._fast import trip_tables
from ._grid import NORTH, Grid, flood
from ._order import EXACT_MAX, exact_order, greedy_order, order_cost, search_order
from ._plan import STRATEGIES, plan
from ._types import Plan, PlanError, Step, Unreachable

__all__ = [
    "COST_TERMS",
    "EXACT_MAX",
    "NORTH",
    "STRATEGIES",
    "CostModel",
    "Grid",
    "Plan",
    "PlanError",
    "Step",
    "Unreachable",
    "command_terms",
    "command_time",
    "exact_order",
    "flood",
    "greedy_order",
    "order_cost",
    "plan",
    "search_order",
    "trip_tables",
]
