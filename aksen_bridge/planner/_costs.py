"""The planner's cost model (seconds per manoeuvre, part of the robot configuration) and what a
command string costs under it: the one place the charging rules live."""

from __future__ import annotations

from collections.abc import Iterator

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["COST_TERMS", "CostModel", "TurnCosts", "command_terms", "command_time"]


class CostModel(BaseModel):
    """Seconds the robot needs per manoeuvre; the planner's ``fast`` strategy minimises their sum.

    The defaults are fitted by ``aksen-bridge calibrate-costs`` to lockstep runs of the default
    pilot profile on the catalogue (docs/planner.md, "Calibration"); a robot of its own is
    measured the same way from its run records. How each command is charged (the ``W``
    combinations in particular) is spelled out in docs/planner.md, "Cost model".
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    segment_s: float = Field(
        default=1.535, gt=0, description="follow the line to the next crossing"
    )
    turn_s: float = Field(default=0.192, ge=0, description="a quarter turn on a crossing")
    start_turn_s: float = Field(
        default=0.283,
        ge=0,
        description="a quarter turn out of the depot from a standstill (the start, a pickup)",
    )
    approach_s: float = Field(
        default=0.0, ge=0, description="slowing on the way to a crossing where a turn follows"
    )
    turnaround_s: float = Field(
        default=1.147, ge=0, description="W: drive backward onto the crossing just left"
    )
    cross_turn_s: float = Field(
        default=0.393, ge=0, description="L or R after W: the crossing turn on that crossing"
    )
    three_point_s: float = Field(
        default=0.754, ge=0, description="F after W, or a W on its own: the three-point turn"
    )
    claw_s: float = Field(default=0.12, ge=0, description="G: stop and open or close the claw")
    station_s: float = Field(
        default=0.401, ge=0, description="driving into a station up to the wall, beyond a segment"
    )
    pickup_s: float = Field(
        default=0.004,
        ge=0,
        description="stopping on the depot for the next pizza, beyond a segment",
    )
    min_gain_s: float = Field(
        default=0.1,
        ge=0,
        description="fast keeps the seed's plan unless its own is expected this much faster",
    )
    min_gain_fraction: float = Field(
        default=0.0,
        ge=0,
        le=1,
        description="... and faster by this fraction of the seed plan's expected time",
    )
    plan_s: float = Field(
        default=-0.336,
        ge=-10,
        le=10,
        description="once per plan: starting on the depot and stopping at the end",
    )


class TurnCosts:
    """The extra seconds for the turn on a crossing before a move, by the move's kind.

    After a ``W`` the robot has driven backward onto the crossing and still faces the way it
    came: a quarter turn there is one cross-turn, but going on "straight" (away from where it
    was) needs the three-point turn. Hence the separate ``after_w`` figures. ``claw`` is what a
    station visit costs besides its moves: driving into it up to the wall and the ``G``.
    """

    __slots__ = (
        "claw",
        "lone_w",
        "quarter",
        "quarter_after_w",
        "segment",
        "start_quarter",
        "straight_after_w",
        "w",
    )

    def __init__(self, costs: CostModel) -> None:
        self.segment = costs.segment_s
        self.quarter = costs.turn_s + costs.approach_s
        # Leaving the depot the robot stands still before the turn: nothing to slow down from,
        # and no speed to carry round the corner (brisk's arc is begun on the move).
        self.start_quarter = costs.start_turn_s
        self.straight_after_w = costs.three_point_s
        self.quarter_after_w = costs.cross_turn_s
        self.w = costs.turnaround_s
        # A W before G or at the end backs onto the crossing and turns round there.
        self.lone_w = costs.turnaround_s + costs.three_point_s
        self.claw = costs.station_s + costs.claw_s


COST_TERMS = (
    "segment_s",
    "turn_s",
    "approach_s",
    "turnaround_s",
    "cross_turn_s",
    "three_point_s",
    "claw_s",
    "station_s",
    "pickup_s",
    "plan_s",
    "start_turn_s",
)
"""The cost model's fields in the order of :func:`command_terms`' rows."""

Terms = tuple[float, ...]


def _charges(commands: str) -> Iterator[tuple[int, int, float]]:
    """(command index, index into COST_TERMS, how many): every charge of every command."""
    seg, turn, approach, w, cross, three, claw, station, pickup, whole, start_turn = range(
        len(COST_TERMS)
    )
    previous = ""
    claws = 0
    last = len(commands) - 1
    for index, command in enumerate(commands):
        following = commands[index + 1 : index + 2]
        if command in ("F", "L", "R"):
            yield index, seg, 1.0
            if previous == "W":
                yield index, three if command == "F" else cross, 1.0
            elif command != "F":
                # Out of the depot (the start, or after the pickup's G) from a standstill.
                yield index, start_turn if previous in ("", "G") else turn, 1.0
            if following in ("L", "R"):
                yield index, approach, 1.0
            elif following == "G":
                yield index, pickup if claws % 2 else station, 1.0
        elif command == "W":
            yield index, w, 1.0
            if following not in ("F", "L", "R"):
                yield index, three, 1.0
        elif command == "G":
            yield index, claw, 1.0
            claws += 1
        if index in (0, last):  # the start and the end stop: one figure, charged half each
            yield index, whole, 0.5 if last > 0 else 1.0
        previous = command


def command_terms(commands: str) -> list[Terms]:
    """How many of each of :data:`COST_TERMS` each command is charged: command i costs its row
    times the costs. Each charge sits on the command during which the robot spends that time
    (the slowing before a turn on the move before it), so measured per-command times fit it.

    A plan's ``G`` alternate between a station (the first) and the depot, so the move before an
    even-numbered ``G`` ends at a station wall and the move before an odd one on the depot.
    """
    rows = [[0.0] * len(COST_TERMS) for _ in commands]
    for index, term, amount in _charges(commands):
        rows[index][term] += amount
    return [tuple(row) for row in rows]


def command_time(commands: str, costs: CostModel) -> float:
    """Expected seconds to run ``commands`` (see docs/planner.md, "Cost model")."""
    counts = [0.0] * len(COST_TERMS)
    for _, term, amount in _charges(commands):
        counts[term] += amount
    values: list[float] = [getattr(costs, t) for t in COST_TERMS]
    return float(sum(n * v for n, v in zip(counts, values, strict=True) if n))
