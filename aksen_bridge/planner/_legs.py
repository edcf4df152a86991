"""The cheapest shortest paths from the depot, one table per first move, by dynamic programming.

Every leg of a round trip is a shortest path (in moves) between the depot and a station, so it
runs down the flood's layers. Along such a path the cost only depends on the turns, and a turn
only on the heading the robot arrives with, so ``cost[h, v]`` (the cheapest way from the first
crossing ``p1`` to ``v``, arriving heading ``h``) follows from the layer before in one sweep.
There is one sweep per start (first move ``e`` out of the depot, normal or after a ``W``): the
arrival heading at the depot, which decides the turn into the next trip, is the reverse of e.
All sweeps run together, one array operation per layer and heading for all of them at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._grid import Grid, Reach, back

__all__ = ["INF", "Layers", "Legs", "SweepStart", "build_layers", "sweep_all"]

INF = math.inf

Moves = tuple[NDArray[np.int32], NDArray[np.int32]]
Layers = list[tuple[Moves, ...]]
"""``layers[k][h]``: the moves (v, u) from u into v heading h, v at distance k + 2."""


def build_layers(grid: Grid, reach: Reach, max_dist: int) -> Layers:
    dist, free, step = reach.dist, grid.free, grid.step
    layers: Layers = []
    for k in range(2, min(max_dist, len(reach.layers) - 1) + 1):
        v = reach.layers[k]
        row = []
        for h in range(4):
            u = step[back(h), v]
            ok = u >= 0
            ok[ok] = free[u[ok]] & (dist[u[ok]] == k - 1)
            row.append((v[ok], u[ok]))
        layers.append(tuple(row))
    return layers


@dataclass(frozen=True, slots=True)
class SweepStart:
    """One sweep: first move ``first`` onto ``p1``; the turn on p1 costs ``straight_on_p1`` or
    ``quarter_on_p1`` (after a ``W`` on the depot they differ from a normal start's)."""

    first: int
    p1: int
    after_w: bool
    straight_on_p1: float
    quarter_on_p1: float


@dataclass(slots=True)
class Legs:
    """Cheapest paths from the depot whose first move is ``first``, onto crossing ``p1``.

    ``after_w``: the first move was a ``W``, so the turn on ``p1`` is charged as after a W.
    ``arg[h, v]`` is the heading the best path had on the cell before ``v``.
    """

    first: int
    p1: int
    after_w: bool
    cost: NDArray[np.float64]
    arg: NDArray[np.int8]

    def cells_to(self, cell: int, heading: int, step: NDArray[np.int32]) -> list[int]:
        """The path from ``p1`` to ``cell``, arriving with ``heading``."""
        cells = [cell]
        while cell != self.p1:
            cell, heading = int(step[back(heading), cell]), int(self.arg[heading, cell])
            cells.append(cell)
        cells.reverse()
        return cells


def sweep_all(
    size: int, layers: Layers, starts: Sequence[SweepStart], *, segment: float, quarter: float
) -> list[Legs]:
    n = len(starts)
    if n == 0:
        return []
    # Cell-major: the n sweeps' values of one cell and heading sit side by side, so gathering a
    # layer's cells (scattered over the grid) costs one cache line per cell, not n.
    cost = np.full((size, 4, n), INF)
    arg = np.full((size, 4, n), -1, dtype=np.int8)
    for i, s in enumerate(starts):
        cost[s.p1, s.first, i] = 0.0
    first_straight = np.array([s.straight_on_p1 for s in starts])
    first_quarter = np.array([s.quarter_on_p1 for s in starts])
    for k, row in enumerate(layers):
        straight_extra = first_straight if k == 0 else 0.0
        quarter_extra = first_quarter if k == 0 else quarter
        for h in range(4):
            v, u = row[h]
            if not v.size:
                continue
            hl, hr = (h + 1) & 3, (h + 3) & 3
            around = cost[u]  # (cells, 4, n): one gather for the three headings
            # The same comparisons as one cell at a time: straight first, a turn only if cheaper.
            best = around[:, h] + straight_extra
            came = np.full(best.shape, h, dtype=np.int8)
            alt = around[:, hl] + quarter_extra
            better = alt < best
            best[better], came[better] = alt[better], hl
            alt = around[:, hr] + quarter_extra
            better = alt < best
            best[better], came[better] = alt[better], hr
            cost[v, h] = best + segment
            arg[v, h] = came
    return [
        Legs(s.first, s.p1, s.after_w, cost[:, :, i].T, arg[:, :, i].T)
        for i, s in enumerate(starts)
    ]
