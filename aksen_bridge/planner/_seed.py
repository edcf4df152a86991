"""The ``seed`` strategy: the seed's planner, minus its defects.

Like the seed's getIndexComplete: one shortest round trip per reachable station, in ascending
station order (the order getFinishList scans the cost map), each path found by walking the flood
back from the station to a neighbour one step nearer (the lowest cell index first, as a scan of
the cost map finds it) and driven back the same way (getIndex2Way).
"""

from __future__ import annotations

from array import array
from collections.abc import Sequence

from ._assemble import Trip
from ._grid import NORTH, Grid, Reach, back
from ._types import Unreachable

__all__ = ["BEHIND", "seed_trips", "turn_detour"]

BEHIND = "right behind the robot at the depot, with no other crossing there to turn on"


def _walk_back(grid: Grid, dist: Sequence[int], free: bytes, station: int) -> list[int]:
    # Python ints and bytes, not numpy scalars: this runs once per cell of every path. Past the
    # station's own crossing every move is between free crossings, where the neighbours are
    # the plain ones (the tables differ from them only next to stations).
    cols, size = grid.columns, len(free)
    path = [station]
    cell = int(grid.step[:, station].max())  # a station's only way out, onto its crossing
    path.append(cell)
    while dist[cell] > 0:
        nearer = dist[cell] - 1
        column = cell % cols
        near = [cell - cols, cell + cols]
        if column + 1 < cols:
            near.append(cell + 1)
        if column > 0:
            near.append(cell - 1)
        cell = min(n for n in near if 0 <= n < size and free[n] and dist[n] == nearer)
        path.append(cell)
    path.reverse()
    return path


def turn_detour(grid: Grid, start: int, heading: int) -> int | None:
    """A free crossing next to the depot to turn on when the station lies right behind.

    The robot cannot back into a station (the claw must meet the wall), so it drives out to a
    neighbouring crossing and comes back with ``W``, facing the station.
    """
    for d in (heading, (heading + 3) & 3, (heading + 1) & 3):
        n = int(grid.step[d, start])
        if n >= 0 and grid.free[n]:
            return n
    return None


def seed_trips(grid: Grid, reach: Reach, start: int) -> tuple[list[Trip], list[Unreachable]]:
    trips: list[Trip] = []
    missed: list[Unreachable] = []
    heading = NORTH
    dist = array("i", reach.dist.tobytes())
    free = grid.free.tobytes()
    for station in sorted(reach.reachable):
        out = _walk_back(grid, dist, free, station)
        if len(out) == 2 and grid.direction(start, station) == back(heading):
            via = turn_detour(grid, start, heading)
            if via is None:
                missed.append(Unreachable(station, BEHIND))
                continue
            cells = [start, via, start, station, start]
        else:
            cells = out + out[-2::-1]
        trips.append((station, cells))
        heading = grid.direction(cells[-2], cells[-1])
    return trips, missed
