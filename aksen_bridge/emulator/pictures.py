"""The trajectory over the course, as SVG (for the docs and the page) and PNG (CI artifacts).

Both draw the same things from the same geometry: tape, barriers, station walls with their
cell numbers (inside the drawing, beside each station's stub), the depot, the path driven and
the events (deliveries green, collisions red).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from xml.sax.saxutils import escape

from .events import Event, EventKind
from .geometry import CourseGeometry
from .png import Canvas

__all__ = ["render_png", "render_svg"]

_TAPE = (20, 20, 20)
_BARRIER = (150, 110, 60)
_WALL = (60, 90, 200)
_PATH = (230, 120, 0)
_DEPOT = (120, 200, 120)
_EVENT_COLOURS = {EventKind.DELIVERY: (0, 170, 0), EventKind.COLLISION: (220, 0, 0)}

Trail = Sequence[tuple[int, float, float]]


# A station's number sits beside its stub, between the course's outer line and the wall, so it
# is inside the drawing on every side (beyond the wall there is only a few centimetres of mat).
_LABEL_OUT = 0.07
_LABEL_SIDE = 0.07


def _labels(g: CourseGeometry) -> dict[int, tuple[float, float]]:
    """Where each station's number goes (world metres)."""
    out: dict[int, tuple[float, float]] = {}
    for cell, (fx, fy, ox, oy) in g.station_faces.items():
        x, y = fx - ox * g.layout.station_stub, fy - oy * g.layout.station_stub  # the crossing
        out[cell] = (x + ox * _LABEL_OUT - oy * _LABEL_SIDE, y + oy * _LABEL_OUT + ox * _LABEL_SIDE)
    return out


def _hex(c: tuple[int, int, int]) -> str:
    return f"#{c[0]:02x}{c[1]:02x}{c[2]:02x}"


def render_svg(
    geometry: CourseGeometry, trail: Trail, events: Sequence[Event] = (), scale: float = 200.0
) -> str:
    """An SVG document; ``scale`` pixels per metre. World y grows upward, SVG y downward."""
    g = geometry
    width = (g.x_max - g.x_min) * scale
    height = (g.y_max - g.y_min) * scale

    def px(x: float) -> float:
        return round((x - g.x_min) * scale, 2)

    def py(y: float) -> float:
        return round((g.y_max - y) * scale, 2)

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
        f'viewBox="0 0 {width:.2f} {height:.2f}">',
        f"<title>{escape(g.course.name)}: trajectory</title>",
        f'<rect width="{width:.2f}" height="{height:.2f}" fill="white"/>',
    ]
    sx, sy = g.crossing(g.course.start)
    r = g.layout.depot_radius * scale
    out.append(
        f'<circle cx="{px(sx)}" cy="{py(sy)}" r="{r:.2f}" fill="{_hex(_DEPOT)}" '
        'fill-opacity="0.5"><title>depot</title></circle>'
    )
    for box in g.tape:
        out.append(
            f'<rect x="{px(box.x0)}" y="{py(box.y1)}" width="{px(box.x1) - px(box.x0):.2f}"'
            f' height="{py(box.y0) - py(box.y1):.2f}" fill="{_hex(_TAPE)}"/>'
        )
    for box in g.solid:
        colour = _BARRIER if box.kind == "barrier" else _WALL
        out.append(
            f'<rect x="{px(box.x0)}" y="{py(box.y1)}" width="{px(box.x1) - px(box.x0):.2f}"'
            f' height="{py(box.y0) - py(box.y1):.2f}" fill="{_hex(colour)}">'
            f"<title>{box.kind} {box.cell}</title></rect>"
        )
    for cell, (lx, ly) in _labels(g).items():
        out.append(
            f'<text x="{px(lx)}" y="{py(ly)}" font-size="12" fill="{_hex(_WALL)}" '
            f'text-anchor="middle" dominant-baseline="middle">{cell}</text>'
        )
    if trail:
        points = " ".join(f"{px(x)},{py(y)}" for _, x, y in trail)
        out.append(
            f'<polyline points="{points}" fill="none" stroke="{_hex(_PATH)}" '
            'stroke-width="3" stroke-linejoin="round"/>'
        )
    for e in events:
        mark = _EVENT_COLOURS.get(e.kind)
        if mark is not None:
            label = f"{escape(str(e.kind))} {e.cell} at {e.t_ms} ms"
            out.append(
                f'<circle cx="{px(e.x)}" cy="{py(e.y)}" r="6" fill="{_hex(mark)}">'
                f"<title>{label}</title></circle>"
            )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def render_png(
    geometry: CourseGeometry, trail: Trail, events: Sequence[Event] = (), scale: float = 200.0
) -> bytes:
    g = geometry
    canvas = Canvas(round((g.x_max - g.x_min) * scale), round((g.y_max - g.y_min) * scale))

    def px(x: float) -> float:
        return (x - g.x_min) * scale

    def py(y: float) -> float:
        return (g.y_max - y) * scale

    sx, sy = g.crossing(g.course.start)
    canvas.disc(px(sx), py(sy), g.layout.depot_radius * scale, _DEPOT)
    for box in g.tape:
        canvas.rect(px(box.x0), py(box.y1), px(box.x1), py(box.y0), _TAPE)
    for box in g.solid:
        colour = _BARRIER if box.kind == "barrier" else _WALL
        canvas.rect(px(box.x0), py(box.y1), px(box.x1), py(box.y0), colour)
    for cell, (lx, ly) in _labels(g).items():
        canvas.number(px(lx), py(ly), cell, _WALL)
    for (_, x0, y0), (_, x1, y1) in itertools.pairwise(trail):
        canvas.line(px(x0), py(y0), px(x1), py(y1), 3.0, _PATH)
    for e in events:
        mark = _EVENT_COLOURS.get(e.kind)
        if mark is not None:
            canvas.disc(px(e.x), py(e.y), 6.0, mark)
    return canvas.png()
