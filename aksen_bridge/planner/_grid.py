"""The grid as flat numpy tables, the reachability flood and the reasons a station is out of reach.

Large courses (10^6 crossings) are the reason for numpy: the flood and the sweeps in ``_legs``
run one array operation per layer of the flood, not one Python step per cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..courses.model import FREE, STATION, Course
from ._types import Unreachable

__all__ = [
    "HEADINGS",
    "NORTH",
    "Grid",
    "Reach",
    "back",
    "flood",
]

NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3
HEADINGS = ("north", "east", "south", "west")

Cells = NDArray[np.int32]
Mask = NDArray[np.bool_]


def back(heading: int) -> int:
    return (heading + 2) & 3


@dataclass(frozen=True, slots=True)
class Grid:
    """A course as flat tables: ``step[d, cell]`` is the neighbour in direction d, or -1."""

    columns: int
    rows: int
    free: Mask
    station: Mask
    step: NDArray[np.int32]

    @classmethod
    def of(cls, course: Course) -> Grid:
        cols, size = course.columns, course.size
        codes = np.frombuffer(course.cells.encode("ascii"), dtype=np.uint8)
        cell = np.arange(size, dtype=np.int32)
        column = cell % cols
        step = np.empty((4, size), dtype=np.int32)
        step[NORTH] = cell - cols
        step[EAST] = np.where(column == cols - 1, -1, cell + 1)
        step[SOUTH] = np.where(cell + cols < size, cell + cols, -1)
        step[WEST] = np.where(column == 0, -1, cell - 1)
        # A station's line runs out of the course to its wall: the only way in is from the
        # crossing opposite its border side, heading out, and the only way out is back there.
        station = codes == ord(STATION)
        for s in np.flatnonzero(station).tolist():
            side = course.station_side(s)
            out = HEADINGS.index(side) if side is not None else -1
            for d in range(4):
                if d != back(out):
                    n = int(step[d, s])
                    step[d, s] = -1
                    if n >= 0:
                        step[back(d), n] = -1
        return cls(
            columns=cols, rows=course.rows, free=codes == ord(FREE), station=station, step=step
        )

    def direction(self, a: int, b: int) -> int:
        """The heading of the move from cell ``a`` to its neighbour ``b``."""
        # Arithmetic, not the tables: this runs once per move of a plan, 10^5 times on a big one.
        cols = self.columns
        if b == a - cols and a >= cols:
            return NORTH
        if b == a + cols and b < len(self.free):
            return SOUTH
        if b == a + 1 and b % cols:
            return EAST
        if b == a - 1 and a % cols:
            return WEST
        raise ValueError(f"cells {a} and {b} are not neighbours")


@dataclass(frozen=True, slots=True)
class Reach:
    """The flood from the start: step counts, its layers, and the targets split by reachability.

    ``dist[c]`` is the number of moves from the start to free cell or station ``c`` (-1 when out
    of reach). ``layers[k]`` holds the free crossings at distance k. Stations are dead ends:
    the flood enters them but never passes through them.
    """

    dist: NDArray[np.int32]
    layers: tuple[Cells, ...]
    reachable: tuple[int, ...]
    unreachable: tuple[Unreachable, ...]


def flood(grid: Grid, start: int, targets: tuple[int, ...]) -> Reach:
    dist = np.full(len(grid.free), -1, dtype=np.int32)
    dist[start] = 0
    frontier: Cells = np.array([start], dtype=np.int32)
    layers = [frontier]
    passable = grid.free | grid.station
    k = 0
    while frontier.size:
        k += 1
        reached = grid.step[:, frontier].ravel()
        reached = reached[reached >= 0]
        reached = np.unique(reached[(dist[reached] < 0) & passable[reached]])
        dist[reached] = k
        frontier = reached[grid.free[reached]]
        if frontier.size:
            layers.append(frontier)
    reachable = tuple(s for s in targets if dist[s] > 0)
    unreachable = tuple(Unreachable(s, _why(grid, s)) for s in targets if dist[s] <= 0)
    return Reach(dist, tuple(layers), reachable, unreachable)


def _why(grid: Grid, station: int) -> str:
    entry = [int(n) for n in grid.step[:, station] if n >= 0]
    if not entry:
        return "its line leads nowhere: no crossing inside the course before it"
    if not grid.free[entry[0]]:
        return f"its line comes from cell {entry[0]}, which is not a free crossing"
    return "cut off from the start by blocked crossings"
