"""The course as a floor plan: black tape rectangles, barrier blocks and station walls.

World frame: metres, x to the right (column 0 at x = 0), y towards the far side (row 0 has the
largest y), so the robot starting on the last row faces +y. Every line of the grid is taped (the
mat is fixed; a course is set by where the barriers stand): each row and each column is one strip
from border to border. A station continues its border crossing's line outward by a short stub
that ends at a wall. Lookups go through buckets, one per crossing, so a query costs the same
anywhere on the course.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..courses.model import BLOCKED, STATION, Course
from .scenario import Layout

__all__ = ["SOLID_SLACK", "Box", "CourseGeometry", "disc_fraction"]

# solid_near() returns every solid box within this of the crossing's bucket.
SOLID_SLACK = 0.25


_OUTWARD = {"north": (0.0, 1.0), "south": (0.0, -1.0), "west": (-1.0, 0.0), "east": (1.0, 0.0)}


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned rectangle; ``kind`` is 'tape', 'barrier' or 'station_wall'."""

    x0: float
    x1: float
    y0: float
    y1: float
    kind: str
    cell: int = -1

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


def _chord(h: float) -> float:
    """Fraction of a unit disc left of the chord at x = h (clamped to -1..1)."""
    if h <= -1.0:
        return 0.0
    if h >= 1.0:
        return 1.0
    return (math.asin(h) + h * math.sqrt(1.0 - h * h)) / math.pi + 0.5


def disc_fraction(box: Box, x: float, y: float, r: float) -> float:
    """How much of a disc of radius ``r`` at (x, y) lies on ``box``. The product of the two axis
    fractions is exact away from the box's corners and close enough at them."""
    # Most spots lie wholly inside a strip's length (or width): that axis is 1 without trig.
    if box.x0 <= x - r and x + r <= box.x1:
        fx = 1.0
    else:
        fx = _chord((box.x1 - x) / r) - _chord((box.x0 - x) / r)
        if fx <= 0.0:
            return 0.0
    if box.y0 <= y - r and y + r <= box.y1:
        return fx
    return fx * (_chord((box.y1 - y) / r) - _chord((box.y0 - y) / r))


class CourseGeometry:
    """The floor plan of one course under one layout."""

    def __init__(self, course: Course, layout: Layout) -> None:
        self.course = course
        self.layout = layout
        self._spacing = layout.spacing
        s, half = layout.spacing, layout.line_width / 2
        cols, rows = course.columns, course.rows
        self.width = (cols - 1) * s
        self.height = (rows - 1) * s
        tape: list[Box] = [
            Box(-half, self.width + half, y - half, y + half, "tape")
            for y in (r * s for r in range(rows))
        ]
        tape += [
            Box(x - half, x + half, -half, self.height + half, "tape")
            for x in (c * s for c in range(cols))
        ]
        solid: list[Box] = []
        self.station_walls: dict[int, Box] = {}
        self.station_faces: dict[int, tuple[float, float, float, float]] = {}
        b = layout.barrier_size / 2
        for cell, symbol in enumerate(course.cells):
            x, y = self.crossing(cell)
            if symbol == BLOCKED:
                solid.append(Box(x - b, x + b, y - b, y + b, "barrier", cell))
            elif symbol == STATION:
                stub, wall = self._station(cell, x, y)
                tape.append(stub)
                solid.append(wall)
                self.station_walls[cell] = wall
        self.tape = tape
        self.solid = solid
        reach = layout.station_stub + 0.03
        self.x_min, self.x_max = -max(layout.margin, reach), self.width + max(layout.margin, reach)
        self.y_min = -max(layout.margin, reach)
        self.y_max = self.height + max(layout.margin, reach)
        # Buckets: every box that comes within half a spacing (plus slack) of a crossing's cell.
        self._tape_buckets = self._bucket(tape, 0.02)
        self._solid_buckets = self._bucket(solid, SOLID_SLACK)

    def crossing(self, cell: int) -> tuple[float, float]:
        row, col = self.course.row_col(cell)
        s = self.layout.spacing
        return col * s, (self.course.rows - 1 - row) * s

    def outward(self, cell: int) -> tuple[float, float]:
        """The unit vector from a border crossing out of the course (the course's rule)."""
        side = self.course.station_side(cell)
        if side is None:
            raise ValueError(f"station {cell} is not on the border")
        return _OUTWARD[side]

    def _station(self, cell: int, x: float, y: float) -> tuple[Box, Box]:
        lay = self.layout
        ox, oy = self.outward(cell)
        half, d, ww, t = lay.line_width / 2, lay.station_stub, lay.station_wall_width / 2, 0.02
        fx, fy = x + ox * d, y + oy * d  # the wall face, where the stub ends
        self.station_faces[cell] = (fx, fy, ox, oy)
        if ox == 0.0:
            stub = Box(x - half, x + half, min(y, fy), max(y, fy), "tape", cell)
            wall = Box(
                x - ww, x + ww, min(fy, fy + oy * t), max(fy, fy + oy * t), "station_wall", cell
            )
        else:
            stub = Box(min(x, fx), max(x, fx), y - half, y + half, "tape", cell)
            wall = Box(
                min(fx, fx + ox * t), max(fx, fx + ox * t), y - ww, y + ww, "station_wall", cell
            )
        return stub, wall

    def _key(self, x: float, y: float) -> tuple[int, int]:
        s = self.layout.spacing
        return math.floor(x / s + 0.5), math.floor(y / s + 0.5)

    def _bucket(self, boxes: list[Box], slack: float) -> dict[tuple[int, int], tuple[Box, ...]]:
        s = self.layout.spacing
        out: dict[tuple[int, int], list[Box]] = {}
        c0, r0 = self._key(self.x_min - s, self.y_min - s)
        c1, r1 = self._key(self.x_max + s, self.y_max + s)
        for i in range(c0, c1 + 1):
            for j in range(r0, r1 + 1):
                lo_x, hi_x = (i - 0.5) * s - slack, (i + 0.5) * s + slack
                lo_y, hi_y = (j - 0.5) * s - slack, (j + 0.5) * s + slack
                near = [
                    b
                    for b in boxes
                    if b.x0 <= hi_x and b.x1 >= lo_x and b.y0 <= hi_y and b.y1 >= lo_y
                ]
                if near:
                    out[(i, j)] = near
        return {k: tuple(v) for k, v in out.items()}

    def tape_near(self, x: float, y: float) -> tuple[Box, ...]:
        return self._tape_buckets.get(self._key(x, y), ())

    def solid_near(self, x: float, y: float) -> tuple[Box, ...]:
        """Barriers and walls that an object within 0.25 m of (x, y) could touch."""
        return self._solid_buckets.get(self._key(x, y), ())

    def black_fraction(self, x: float, y: float, r: float) -> float:
        """How much of a sensor spot of radius ``r`` at (x, y) covers tape (0..1)."""
        white = 1.0
        s = self._spacing  # tape_near, inline: six spots a report
        for box in self._tape_buckets.get((math.floor(x / s + 0.5), math.floor(y / s + 0.5)), ()):
            if x + r < box.x0 or x - r > box.x1 or y + r < box.y0 or y - r > box.y1:
                continue
            f = disc_fraction(box, x, y, r)
            if f > 0.0:
                white *= 1.0 - f
        return 1.0 - white

    def line_distance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest tape centreline (inf when none is near)."""
        best = math.inf
        hypot = math.hypot
        s = self._spacing  # tape_near, inline (every 20 ms of a moving robot's world time)
        for box in self._tape_buckets.get((math.floor(x / s + 0.5), math.floor(y / s + 0.5)), ()):
            x0, x1, y0, y1 = box.x0, box.x1, box.y0, box.y1
            # The clamps as min(max()) would give them, without the calls.
            if x1 - x0 > y1 - y0:  # horizontal strip
                cx = x0 if x0 > x else x
                d = hypot(x - (x1 if x1 < cx else cx), y - (y0 + y1) / 2)
            else:
                cy = y0 if y0 > y else y
                d = hypot(x - (x0 + x1) / 2, y - (y1 if y1 < cy else cy))
            if d < best:
                best = d
        return best

    def on_course(self, x: float, y: float) -> bool:
        return self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max
