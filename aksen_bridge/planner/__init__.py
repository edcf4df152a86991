"""The planner: from a course and a start to a plan of ``F L R W G`` commands. Pure logic.

``plan(course, strategy="fast", costs=None)`` returns a :class:`Plan`. Strategies: ``seed``
(the seed's algorithm, faithfully) and ``fast`` (cheapest by the cost model). The plan checker
in :mod:`aksen_bridge.planner.checker` runs a command string independently of this code.
"""

from ._costs import COST_TERMS, CostModel, command_terms, command_time
from ._grid import Grid, flood
from ._plan import STRATEGIES, plan
from ._types import Plan, PlanError, Step, Unreachable

__all__ = [
    "COST_TERMS",
    "STRATEGIES",
    "CostModel",
    "Grid",
    "Plan",
    "PlanError",
    "Step",
    "Unreachable",
    "command_terms",
    "command_time",
    "flood",
    "plan",
]
