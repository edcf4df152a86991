"""The plan as text for a terminal: the grid with the route, the commands and the figures."""

from __future__ import annotations

from ..courses.model import BLOCKED, STATION, Course
from ._types import Plan

__all__ = ["MAX_DRAWN_COLUMNS", "render_grid", "render_plan"]

# Wider grids do not fit a terminal line; the summary still prints.
MAX_DRAWN_COLUMNS = 60

LEGEND = "S start/depot, o route, * station served, F station unreachable, x blocked, . free"


def render_grid(course: Course, plan: Plan) -> list[str]:
    on_route = set(plan.path)
    served = set(plan.stations)
    width = len(str(course.columns - 1))
    label = len(str(course.rows - 1))
    lines = [" " * (label + 2) + " ".join(f"{c:>{width}}" for c in range(course.columns))]
    for row in range(course.rows):
        marks = []
        for col in range(course.columns):
            cell = course.cell(row, col)
            symbol = course.symbol(cell)
            if cell == course.start:
                mark = "S"
            elif symbol == STATION:
                mark = "*" if cell in served else "F"
            elif symbol == BLOCKED:
                mark = "x"
            else:
                mark = "o" if cell in on_route else "."
            marks.append(f"{mark:>{width}}")
        lines.append(f"{row:>{label}}  " + " ".join(marks))
    return lines


def render_plan(course: Course, plan: Plan) -> str:
    heading = (
        f"course {course.name} ({course.columns} x {course.rows}), start cell {course.start} "
        f"facing north, strategy {plan.strategy}"
    )
    lines = [heading, ""]
    if course.columns <= MAX_DRAWN_COLUMNS:
        lines += [*render_grid(course, plan), "", LEGEND, ""]
    else:
        lines += [f"(grid not drawn: wider than {MAX_DRAWN_COLUMNS} columns)", ""]
    if plan.stations:
        lines.append(f"commands ({len(plan.commands)}): {plan.commands}")
        lines.append("stations served, in order: " + ", ".join(map(str, plan.stations)))
    else:
        lines.append(
            "empty plan: "
            + ("no station is reachable" if plan.unreachable else "the job names no station")
        )
    for gone in plan.unreachable:
        lines.append(f"station {gone.station} unreachable: {gone.reason}")
    lines.append(f"expected time: {plan.expected_time_s:g} s")
    return "\n".join(lines)
