"""Flat neighbour tables, the reachability flood and the reasons a station is out of reach."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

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


def back(heading: int) -> int:
    return (heading + 2) & 3


@dataclass(frozen=True, slots=True)
class Grid:
    """A course as flat tables: ``step[d][cell]`` is the neighbour in direction d, or -1."""

    columns: int
    rows: int
    free: tuple[bool, ...]
    station: tuple[bool, ...]
    step: tuple[tuple[int, ...], ...]

    @classmethod
    def of(cls, course: Course) -> Grid:
        cols, size = course.columns, course.size
        cells = range(size)
        north = tuple(c - cols if c >= cols else -1 for c in cells)
        east = tuple(c + 1 if c % cols != cols - 1 else -1 for c in cells)
        south = tuple(c + cols if c + cols < size else -1 for c in cells)
        west = tuple(c - 1 if c % cols != 0 else -1 for c in cells)
        step = [list(north), list(east), list(south), list(west)]
        # A station's line runs out of the course to its wall: the only way in is from the
        # crossing opposite its border side, heading out, and the only way out is back there.
        for cell, ch in enumerate(course.cells):
            if ch != STATION:
                continue
            side = course.station_side(cell)
            out = HEADINGS.index(side) if side is not None else -1
            for d in range(4):
                if d != back(out):
                    n = step[d][cell]
                    step[d][cell] = -1
                    if n >= 0:
                        step[back(d)][n] = -1
        return cls(
            columns=cols,
            rows=course.rows,
            free=tuple(ch == FREE for ch in course.cells),
            station=tuple(ch == STATION for ch in course.cells),
            step=tuple(tuple(row) for row in step),
        )

    def direction(self, a: int, b: int) -> int:
        """The heading of the move from cell ``a`` to its neighbour ``b``."""
        for d in range(4):
            if self.step[d][a] == b:
                return d
        raise ValueError(f"cells {a} and {b} are not neighbours")


@dataclass(frozen=True, slots=True)
class Reach:
    """The flood from the start: step counts, BFS order, and the targets split by reachability.

    ``dist[c]`` is the number of moves from the start to free cell or station ``c`` (-1 when out
    of reach). Stations are dead ends: the flood enters them but never passes through them.
    """

    dist: tuple[int, ...]
    order: tuple[int, ...]
    reachable: tuple[int, ...]
    unreachable: tuple[Unreachable, ...]


def flood(grid: Grid, start: int, targets: tuple[int, ...]) -> Reach:
    dist = [-1] * len(grid.free)
    dist[start] = 0
    order = [start]
    queue = deque(order)
    steps, free, station = grid.step, grid.free, grid.station
    while queue:
        cell = queue.popleft()
        nxt = dist[cell] + 1
        for d in range(4):
            n = steps[d][cell]
            if n >= 0 and dist[n] < 0 and (free[n] or station[n]):
                dist[n] = nxt
                if free[n]:
                    order.append(n)
                    queue.append(n)
    reachable = tuple(s for s in targets if dist[s] > 0)
    unreachable = tuple(Unreachable(s, _why(grid, s)) for s in targets if dist[s] <= 0)
    return Reach(tuple(dist), tuple(order), reachable, unreachable)


def _why(grid: Grid, station: int) -> str:
    entry = [n for n in (grid.step[d][station] for d in range(4)) if n >= 0]
    if not entry:
        return "its line leads nowhere: no crossing inside the course before it"
    if not grid.free[entry[0]]:
        return f"its line comes from cell {entry[0]}, which is not a free crossing"
    return "cut off from the start by blocked crossings"
