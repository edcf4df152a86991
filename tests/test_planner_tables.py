"""The fast strategy's round-trip tables against a brute force over all shortest path pairs."""

from __future__ import annotations

import math
from itertools import pairwise

import pytest
from conftest import courses
from hypothesis import given, settings

from aksen_bridge.config import CostModel
from aksen_bridge.courses import Course
from aksen_bridge.planner._costs import command_time
from aksen_bridge.planner._fast import _Tables
from aksen_bridge.planner._grid import Grid, flood

pytestmark = pytest.mark.parallel_safe

_LETTER = "FRWL"


def _shortest_paths(grid: Grid, dist: list[int], start: int, station: int) -> list[list[int]]:
    found: list[list[int]] = []

    def walk(path: list[int]) -> None:
        cell = path[-1]
        if cell == start:
            found.append(path[::-1])
            return
        for d in range(4):
            n = grid.step[d][cell]
            if n >= 0 and grid.free[n] and dist[n] == dist[cell] - 1:
                walk([*path, n])

    walk([station])
    return found


def _letters(grid: Grid, cells: list[int], heading: int, station: int) -> tuple[str, int]:
    out = []
    for a, b in pairwise(cells):
        move = grid.direction(a, b)
        out.append(_LETTER[(move - heading) & 3])
        heading = move
        if b == station:
            out.append("G")
    return "".join(out), heading


@settings(max_examples=60, deadline=None)
@given(courses(max_side=5))
def test_round_trip_tables_match_brute_force(course: Course) -> None:
    # Every figure its own, so a rule charged in the wrong place shows; plan_s is charged once
    # per plan, not per trip, so it has no place in a trip's table.
    costs = CostModel(
        turn_s=1.5,
        approach_s=0.25,
        turnaround_s=0.7,
        cross_turn_s=0.875,
        three_point_s=2.125,
        station_s=0.375,
        plan_s=0.0,
    )
    grid = Grid.of(course)
    reach = flood(grid, course.start, course.targets)
    tables = _Tables(grid, reach, course.start, costs)
    for station in reach.reachable:
        if reach.dist[station] < 2:
            continue
        table = tables.table(station)
        paths = _shortest_paths(grid, reach.dist.tolist(), course.start, station)
        for h0 in range(4):
            best = [math.inf] * 4
            for out in paths:
                for back in paths:
                    if out[-2] != back[-2]:  # W backs onto the crossing the robot came in by
                        continue
                    text, arrive = _letters(grid, out + back[::-1][1:], h0, station)
                    if text[0] == "W" and not grid.free[out[1]]:
                        continue
                    best[arrive] = min(best[arrive], command_time(text, costs))
            assert [table[h0][ha].cost for ha in range(4)] == pytest.approx(best)
