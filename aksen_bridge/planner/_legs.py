"""The cheapest shortest paths from the depot, one table per first move, by dynamic programming.

Every leg of a round trip is a shortest path (in moves) between the depot and a station, so it
runs down the flood's layers. Along such a path the cost only depends on the turns, and a turn
only on the heading the robot arrives with, so ``cost[h][v]`` (the cheapest way from the first
crossing ``p1`` to ``v``, arriving heading ``h``) follows from the layer before in one sweep.
The sweep runs once per first move ``e`` (the depot has at most four neighbours) because the
arrival heading at the depot, which decides the turn into the next trip, is the reverse of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ._grid import Grid, Reach, back

__all__ = ["INF", "Layers", "Legs", "build_layers", "sweep"]

INF = math.inf

Layers = list[tuple[list[tuple[int, int]], ...]]
"""``layers[k][h]``: the moves (v, u) from u into v heading h, v at distance k + 2."""


def build_layers(grid: Grid, reach: Reach, max_dist: int) -> Layers:
    dist, free, step = reach.dist, grid.free, grid.step
    layers: Layers = [([], [], [], []) for _ in range(max(0, max_dist - 1))]
    for v in reach.order:
        k = dist[v]
        if k < 2 or k > max_dist:
            continue
        row = layers[k - 2]
        for h in range(4):
            u = step[back(h)][v]
            if u >= 0 and free[u] and dist[u] == k - 1:
                row[h].append((v, u))
    return layers


@dataclass(slots=True)
class Legs:
    """Cheapest paths from the depot whose first move is ``first``, onto crossing ``p1``.

    ``after_w``: the first move was a ``W``, so the turn on ``p1`` is charged as after a W.
    ``arg[h][v]`` is the heading the best path had on the cell before ``v``.
    """

    first: int
    p1: int
    after_w: bool
    cost: list[list[float]]
    arg: list[list[int]]

    def cells_to(self, cell: int, heading: int, step: tuple[tuple[int, ...], ...]) -> list[int]:
        """The path from ``p1`` to ``cell``, arriving with ``heading``."""
        cells = [cell]
        while cell != self.p1:
            cell, heading = step[back(heading)][cell], self.arg[heading][cell]
            cells.append(cell)
        cells.reverse()
        return cells


def sweep(
    size: int,
    layers: Layers,
    first: int,
    p1: int,
    *,
    after_w: bool,
    segment: float,
    quarter: float,
    straight_on_p1: float,
    quarter_on_p1: float,
) -> Legs:
    cost = [[INF] * size for _ in range(4)]
    arg = [[-1] * size for _ in range(4)]
    cost[first][p1] = 0.0
    for k, row in enumerate(layers):
        straight_extra = straight_on_p1 if k == 0 else 0.0
        quarter_extra = quarter_on_p1 if k == 0 else quarter
        for h in range(4):
            moves = row[h]
            if not moves:
                continue
            here, left, right, args = cost[h], cost[(h + 1) & 3], cost[(h + 3) & 3], arg[h]
            hl, hr = (h + 1) & 3, (h + 3) & 3
            for v, u in moves:
                best, came = here[u] + straight_extra, h
                alt = left[u] + quarter_extra
                if alt < best:
                    best, came = alt, hl
                alt = right[u] + quarter_extra
                if alt < best:
                    best, came = alt, hr
                if best < INF:
                    here[v] = best + segment
                    args[v] = came
    return Legs(first, p1, after_w, cost, arg)
