"""The ``fast`` strategy: the cheapest shortest round trips, in the cheapest order.

A round trip leaves the depot and comes back to it, so the only thing one trip hands to the
next is the robot's heading on the depot. Each station therefore gets a 4 x 4 table: the cost
of its round trip from each heading at the depot to each heading back on it. The ordering
(``_order``) works on those tables alone; the paths are rebuilt only for the chosen trips.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._assemble import Trip
from ._costs import CostModel, TurnCosts
from ._grid import NORTH, Grid, Reach, back
from ._legs import INF, Legs, SweepStart, build_layers, sweep_all
from ._order import Table, best_order
from ._seed import BEHIND
from ._types import Unreachable

__all__ = ["fast_trips", "trip_tables"]


@dataclass(frozen=True, slots=True)
class _Recipe:
    """How to drive one round trip: enough to rebuild its cells."""

    cost: float
    beside: int  # the crossing next to the station; the depot for a station beside it
    out_legs: Legs | None
    out_heading: int
    back_legs: Legs | None
    back_heading: int
    detour: int = -1  # crossing to turn on when the station lies right behind the robot


_NONE = _Recipe(INF, -1, None, -1, None, -1)
_INF_PICK: tuple[float, int, Legs | None] = (INF, -1, None)


class _Tables:
    def __init__(self, grid: Grid, reach: Reach, start: int, costs: CostModel) -> None:
        self.grid, self.reach, self.start = grid, reach, start
        self.tc = tc = TurnCosts(costs)
        far = max((int(reach.dist[s]) for s in reach.reachable), default=0)
        layers = build_layers(grid, reach, far - 1)
        starts: list[SweepStart] = []
        for e in range(4):
            p1 = int(grid.step[e, start])
            if p1 < 0 or not grid.free[p1]:
                continue
            starts.append(SweepStart(e, p1, False, 0.0, tc.quarter))
            starts.append(SweepStart(e, p1, True, tc.straight_after_w, tc.quarter_after_w))
        legs = sweep_all(len(grid.free), layers, starts, segment=tc.segment, quarter=tc.quarter)
        self.normal: dict[int, Legs] = {g.first: g for g in legs if not g.after_w}
        self.after_w: dict[int, Legs] = {g.first: g for g in legs if g.after_w}

    def table(self, station: int) -> list[list[_Recipe]]:
        """``table[h0][ha]``: the best round trip from heading h0 on the depot to heading ha."""
        if self.reach.dist[station] == 1:
            return self._beside(station)
        out = [[_NONE] * 4 for _ in range(4)]
        tc, grid, dist = self.tc, self.grid, self.reach.dist
        for f in range(4):
            c = int(grid.step[back(f), station])
            if c < 0 or not grid.free[c] or dist[c] != dist[station] - 1:
                continue
            # f: the heading of the last move, from c into the station.
            best_out = [self._into(c, f, legs, tc.quarter, 0.0) for legs in self.normal.values()]
            best_out_w = [self._into(c, f, legs, tc.quarter, 0.0) for legs in self.after_w.values()]
            best_back = [
                self._into(c, f, legs, tc.quarter_after_w, tc.straight_after_w)
                for legs in self.normal.values()
            ]
            for h0 in range(4):
                going = _INF_PICK
                for (cost, h, legs), (cost_w, h_w, legs_w) in zip(
                    best_out, best_out_w, strict=True
                ):
                    e = legs.first
                    if e == back(h0):
                        cand = (tc.w + cost_w, h_w, legs_w)
                    else:
                        cand = (tc.segment + (0.0 if e == h0 else tc.start_quarter) + cost, h, legs)
                    if cand[0] < going[0]:
                        going = cand
                if going[0] == INF:
                    continue
                for back_cost, bh, blegs in best_back:
                    total = going[0] + tc.claw + tc.w + back_cost
                    ha = back(blegs.first)
                    if total < out[h0][ha].cost:
                        out[h0][ha] = _Recipe(total, c, going[2], going[1], blegs, bh)
        return out

    def _into(
        self, c: int, f: int, legs: Legs, quarter: float, straight: float
    ) -> tuple[float, int, Legs]:
        """Cheapest cost to drive from the depot (first move done) via c into the station."""
        tc = self.tc
        if c == legs.p1:
            if legs.after_w:  # the turn on p1 follows the W on the depot
                straight, quarter = tc.straight_after_w, tc.quarter_after_w
            turn = straight if f == legs.first else quarter
            return turn + tc.segment, legs.first, legs
        best, arrive = INF, -1
        for h in (f, (f + 1) & 3, (f + 3) & 3):
            value = float(legs.cost[h, c]) + (straight if h == f else quarter)
            if value < best:
                best, arrive = value, h
        return best + tc.segment, arrive, legs

    def _beside(self, station: int) -> list[list[_Recipe]]:
        tc, grid, start = self.tc, self.grid, self.start
        e_s = grid.direction(start, station)
        ha = back(e_s)
        out = [[_NONE] * 4 for _ in range(4)]
        for h0 in range(4):
            detour = -1
            if e_s == h0:
                going = tc.segment
            elif e_s != back(h0):
                going = tc.start_quarter + tc.segment
            else:
                going = INF
                for d in (h0, (h0 + 3) & 3, (h0 + 1) & 3):
                    n = int(grid.step[d, start])
                    if n < 0 or not grid.free[n]:
                        continue
                    turn = tc.straight_after_w if e_s == back(d) else tc.quarter_after_w
                    cost = (0.0 if d == h0 else tc.start_quarter) + tc.segment + tc.w + turn
                    if cost + tc.segment < going:
                        going, detour = cost + tc.segment, n
            if going < INF:
                total = going + tc.claw + tc.lone_w
                out[h0][ha] = _Recipe(total, start, None, -1, None, -1, detour)
        return out

    def cells(self, station: int, recipe: _Recipe) -> list[int]:
        start = self.start
        if recipe.out_legs is None or recipe.back_legs is None:
            if recipe.detour >= 0:
                return [start, recipe.detour, start, station, start]
            return [start, station, start]
        step = self.grid.step
        going = recipe.out_legs.cells_to(recipe.beside, recipe.out_heading, step)
        coming = recipe.back_legs.cells_to(recipe.beside, recipe.back_heading, step)
        return [start, *going, station, *reversed(coming), start]


def fast_trips(
    grid: Grid, reach: Reach, start: int, costs: CostModel, time_budget_s: float | None = None
) -> tuple[list[Trip], list[Unreachable]]:
    tables = _Tables(grid, reach, start, costs)
    recipes = {s: tables.table(s) for s in reach.reachable}
    order, headings, left_out = best_order(
        {s: [[r.cost for r in row] for row in tab] for s, tab in recipes.items()},
        start_heading=NORTH,
        seed_order=sorted(reach.reachable),
        time_budget_s=time_budget_s,
    )
    trips: list[Trip] = []
    for station, (h0, ha) in zip(order, headings, strict=True):
        trips.append((station, tables.cells(station, recipes[station][h0][ha])))
    return trips, [Unreachable(s, BEHIND) for s in left_out]


def trip_tables(grid: Grid, reach: Reach, start: int, costs: CostModel) -> dict[int, Table]:
    """Each reachable station's 4 x 4 round-trip costs, as the order search sees them."""
    tables = _Tables(grid, reach, start, costs)
    return {s: [[r.cost for r in row] for row in tables.table(s)] for s in reach.reachable}
