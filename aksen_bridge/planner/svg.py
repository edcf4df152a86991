"""An SVG drawing of a course and a plan's route: pure string building, no I/O.

The look follows the seed's figure 1: the lines of the course, blocked crossings as red
squares, stations as blue circles (unreachable ones dashed and hollow, named in the caption);
the route on top in orange, the stations numbered in the order they are served.
"""

from __future__ import annotations

from html import escape

from ..courses.model import BLOCKED, STATION, Course
from ._types import Plan

__all__ = ["render_svg"]

_PITCH = 40  # pixels between neighbouring crossings
_MARGIN = 30


def _xy(course: Course, cell: int) -> tuple[int, int]:
    row, col = course.row_col(cell)
    return _MARGIN + col * _PITCH, _MARGIN + row * _PITCH


def render_svg(course: Course, plan: Plan | None = None) -> str:
    width = 2 * _MARGIN + (course.columns - 1) * _PITCH
    height = 2 * _MARGIN + (course.rows - 1) * _PITCH + 20
    title = f"course {course.name}" + (f", strategy {plan.strategy}" if plan else "")
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">',
        f"<title>{escape(title)}</title>",
        f'<rect width="{width}" height="{height}" fill="white"/>',
        '<g stroke="#222" stroke-width="3" stroke-linecap="round">',
    ]
    for cell in range(course.size):
        x, y = _xy(course, cell)
        for n in course.neighbours(cell):
            if n > cell:
                nx, ny = _xy(course, n)
                out.append(f'<line x1="{x}" y1="{y}" x2="{nx}" y2="{ny}"/>')
    out.append("</g>")
    if plan and len(plan.path) > 1:
        points = " ".join("{},{}".format(*_xy(course, c)) for c in plan.path)
        out.append(
            f'<polyline points="{points}" fill="none" stroke="orange" stroke-width="6" '
            'stroke-opacity="0.7" stroke-linejoin="round"/>'
        )
    order = {s: i + 1 for i, s in enumerate(plan.stations)} if plan else {}
    unreachable = {u.station: u.reason for u in plan.unreachable} if plan else {}
    for cell in range(course.size):
        x, y = _xy(course, cell)
        symbol = course.symbol(cell)
        if symbol == BLOCKED:
            out.append(f'<rect x="{x - 8}" y="{y - 8}" width="16" height="16" fill="#d22"/>')
        elif symbol == STATION and cell in unreachable:
            why = escape(f"station {cell} unreachable: {unreachable[cell]}")
            out.append(
                f'<circle cx="{x}" cy="{y}" r="9" fill="white" stroke="#999" stroke-width="2" '
                f'stroke-dasharray="3 2"><title>{why}</title></circle>'
            )
        elif symbol == STATION:
            out.append(f'<circle cx="{x}" cy="{y}" r="10" fill="#27c"/>')
            if cell in order:
                out.append(
                    f'<text x="{x}" y="{y + 4}" fill="white" text-anchor="middle">'
                    f"{order[cell]}</text>"
                )
    sx, sy = _xy(course, course.start)
    out.append(
        f'<polygon points="{sx},{sy - 11} {sx - 8},{sy + 7} {sx + 8},{sy + 7}" fill="#2a2"/>'
    )
    caption = f"start {course.start}"
    if plan:
        caption += f", {len(plan.stations)} served, expected {plan.expected_time_s:g} s"
        if unreachable:
            caption += ", unreachable (dashed): " + ", ".join(map(str, sorted(unreachable)))
    out.append(f'<text x="{_MARGIN - 10}" y="{height - 8}">{escape(caption)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
