"""The world: the robot on the course, the pizzas, and the events they make.

The world talks to a board only through Actuators (what the board drives) and the inputs it
returns (what the board reads), so any board (the Python one, the C stub's host build) fits.
Physics runs in substeps; a substep that would make the robot touch something is not taken
(the robot is stopped by what it touches), and the touch is an event.
"""

from __future__ import annotations

import math
import random
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from .emulated_board import Actuators
from .events import Event, EventKind, EventLog
from .geometry import SOLID_SLACK, Box, CourseGeometry
from .robot import Robot, overlaps
from .scenario import Scenario
from .sensors import SensorRow

__all__ = ["Inputs", "World"]

# The claw button closes when the claw is this close to a station wall (a substep that would
# touch is refused, so the claw stops a fraction of a millimetre short).
_BUTTON_REACH = 0.002
# The sensor row counts as off the line once it is this far from any tape centreline ...
_LOST_DISTANCE = 0.05
# ... for this long (a turn on a crossing sweeps the row off the tape for a moment).
_LOST_MS = 600
# Line and course watching is ground truth for events, not physics: every 20 ms is plenty.
_WATCH_MS = 20
_TRAIL_MS = 50  # the trajectory kept for pictures
# Touches of the same thing closer together than this are one contact, one event.
_CONTACT_GAP_MS = 250


@dataclass(slots=True)
class Inputs:
    analog: list[int]
    digital: int
    dips: int


class World(EventLog):
    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.geometry = CourseGeometry(scenario.course, scenario.layout)
        self.wiring = scenario.wiring
        rng = random.Random(f"{scenario.seed}:world")
        self.robot = Robot(scenario.robot, scenario.noise, random.Random(f"{scenario.seed}:wheels"))
        self.sensors = SensorRow(
            self.geometry, scenario.noise, scenario.wiring, rng, scenario.robot.sensor_radius
        )
        self.start_cell = scenario.start_cell
        self.robot.x, self.robot.y = self.geometry.crossing(self.start_cell)
        self.robot.heading = math.pi / 2
        self.holding = True  # the robot starts with one pizza in the closed claw
        self.depot = scenario.depot_pizzas
        self.claw_open = False
        self.events: list[Event] = []
        self.trail: list[tuple[int, float, float]] = [(0, self.robot.x, self.robot.y)]
        self._contacts: dict[tuple[str, int], int] = {}  # (part, cell) -> last touch ms
        self._button = False
        self._off_line_since: int | None = None
        self._line_lost = False
        self._off_course = False
        self._dips = scenario.dip_bits
        self._lamp_ms = scenario.lamp_on_ms
        spec = scenario.robot
        reach = math.hypot(
            max(spec.claw_reach + _BUTTON_REACH, spec.body_front, spec.body_back),
            max(spec.body_width, spec.claw_width) / 2,
        )
        self._reach = reach
        self._reach2 = reach * reach
        self._clear = 0.0  # free distance left before contact tests are needed again

    # --- board side ------------------------------------------------------------------------

    def apply(self, act: Actuators, now_ms: int) -> None:
        """Take what the board drives now: motor PWM, the claw servo."""
        w = self.wiring
        self.robot.set_pwm(act.motors[w.motor_left], act.motors[w.motor_right])
        opened = w.claw_is_open(act.servos[w.claw_servo])
        if opened != self.claw_open:
            self.claw_open = opened
            self._claw_moved(now_ms)

    def inputs(self, now_ms: int, only: AbstractSet[int] | None = None) -> Inputs:
        """What the board reads now; with ``only``, of the analog channels just those
        (``SensorRow.read``: the same noise drawn, the other channels read 0)."""
        lamp = self._lamp_ms is not None and now_ms >= self._lamp_ms
        digital = int(self._button) << self.wiring.claw_button
        return Inputs(self.sensors.read(self.robot, lamp, only), digital, self._dips)

    # --- pizzas ----------------------------------------------------------------------------

    def _claw_moved(self, now_ms: int) -> None:
        tx, ty = self.robot.claw_tip()
        if self.claw_open and self.holding:
            self.holding = False
            station = self._station_at(tx, ty)
            if station >= 0:
                self.note(EventKind.DELIVERY, now_ms, station, "pizza delivered")
            else:
                self.note(EventKind.DROP, now_ms, -1, "pizza dropped off any station")
        elif not self.claw_open and not self.holding and self.depot > 0:
            sx, sy = self.geometry.crossing(self.start_cell)
            if math.hypot(tx - sx, ty - sy) <= self.scenario.layout.depot_radius:
                self.depot -= 1
                self.holding = True
                self.note(EventKind.PICKUP, now_ms, self.start_cell, f"{self.depot} left")

    def _station_at(self, x: float, y: float) -> int:
        """The station whose wall the claw tip is at (within 3 cm of its face), else -1."""
        for cell, (fx, fy, ox, oy) in self.geometry.station_faces.items():
            along = (fx - x) * ox + (fy - y) * oy  # >= 0 while the tip is before the face
            across = abs((x - fx) * oy - (y - fy) * ox)
            if -0.005 <= along <= 0.03 and across <= self.scenario.layout.station_wall_width / 2:
                return cell
        return -1

    # --- physics ---------------------------------------------------------------------------

    def step(self, now_ms: int, dt_ms: int) -> None:
        """Advance from ``now_ms`` by ``dt_ms`` in one step."""
        self.run(now_ms, now_ms + dt_ms, dt_ms)

    def run(self, now_ms: int, end_ms: int, sub_ms: int) -> None:
        """Advance from ``now_ms`` to ``end_ms`` in substeps of ``sub_ms``. The robot drives
        on its own while nothing solid is within reach; the world steps in for contact tests,
        line and course watching (every 20 ms) and the trail (every 50 ms)."""
        robot = self.robot
        # (robot.moving() and min() by hand: a few times every control cycle)
        while now_ms < end_ms and (
            robot.v_left or robot.v_right or robot.target_left or robot.target_right
        ):
            stop = (now_ms // _WATCH_MS + 1) * _WATCH_MS
            trail = (now_ms // _TRAIL_MS + 1) * _TRAIL_MS
            if trail < stop:
                stop = trail
            if end_ms < stop:
                stop = end_ms
            t, self._clear, pose = robot.drive(now_ms, stop, sub_ms, self._clear, self._reach)
            if pose is not None:
                self._contact_step(pose, t)
            elif self._clear > 0.0:
                self._button = False  # the budget held: nothing solid within reach
            if t % _WATCH_MS == 0:
                self._watch_course(t)
            if t % _TRAIL_MS == 0:
                self.trail.append((t, robot.x, robot.y))
            now_ms = t

    def _contact_step(self, pose: tuple[float, float, float], now_ms: int) -> None:
        """A step with something solid within reach: take it unless it makes contact."""
        robot = self.robot
        boxes = self.geometry.solid_near(pose[0], pose[1])
        if boxes and self._touches(pose, boxes, now_ms):
            robot.v_left = robot.v_right = 0.0  # stopped by what it touched
        else:
            robot.x, robot.y, robot.heading = pose
        self._button = bool(boxes) and self._claw_at_wall(boxes)
        self._clear = self._clearance(boxes)

    def _clearance(self, boxes: tuple[Box, ...]) -> float:
        """How far the robot can move before it could touch anything: boxes outside this
        bucket are at least the bucket's slack away."""
        x, y = self.robot.x, self.robot.y
        nearest = SOLID_SLACK
        for box in boxes:
            dx = max(box.x0 - x, x - box.x1, 0.0)
            dy = max(box.y0 - y, y - box.y1, 0.0)
            nearest = min(nearest, math.hypot(dx, dy))
        return nearest - self._reach

    def _touches(
        self, pose: tuple[float, float, float], boxes: tuple[Box, ...], now_ms: int
    ) -> bool:
        robot = self.robot
        body, claw = robot.body_outline, robot.claw_outline
        x, y = pose[0], pose[1]
        r2 = self._reach2
        touched = False
        for box in boxes:
            # Broad phase: nothing of the robot is farther than its reach from the axle.
            dx = max(box.x0 - x, x - box.x1, 0.0)
            dy = max(box.y0 - y, y - box.y1, 0.0)
            if dx * dx + dy * dy > r2:
                continue
            if overlaps(pose, body, box):
                touched = True
                self._touch(box, "body", now_ms)
            if overlaps(pose, claw, box):
                touched = True
                self._touch(box, "claw", now_ms)
        return touched

    def _touch(self, box: Box, part: str, now_ms: int) -> None:
        key = (part, box.cell)
        last = self._contacts.get(key)
        self._contacts[key] = now_ms
        if last is not None and now_ms - last <= _CONTACT_GAP_MS:
            return  # still the same contact (a pushing robot touches, stops, creeps, touches)
        if part == "claw" and box.kind == "station_wall":
            self.note(EventKind.STATION_CONTACT, now_ms, box.cell, "claw at the station wall")
        else:
            self.note(EventKind.COLLISION, now_ms, box.cell, f"{part} hit {box.kind}")

    def _claw_at_wall(self, boxes: tuple[Box, ...]) -> bool:
        robot = self.robot
        x, y = robot.x, robot.y
        r2 = self._reach2
        for box in boxes:
            if box.kind != "station_wall":
                continue
            dx = max(box.x0 - x, x - box.x1, 0.0)
            dy = max(box.y0 - y, y - box.y1, 0.0)
            if dx * dx + dy * dy <= r2 and overlaps(
                (x, y, robot.heading), robot.claw_outline, box, _BUTTON_REACH
            ):
                return True
        return False

    def _watch_course(self, now_ms: int) -> None:
        g, robot = self.geometry, self.robot
        c, s = math.cos(robot.heading), math.sin(robot.heading)
        sx = self.scenario.robot.sensor_x
        row_x, row_y = robot.x + c * sx, robot.y + s * sx
        if g.line_distance(row_x, row_y) > _LOST_DISTANCE:
            if self._off_line_since is None:
                self._off_line_since = now_ms
            elif not self._line_lost and now_ms - self._off_line_since >= _LOST_MS:
                self._line_lost = True
                self.note(EventKind.LINE_LOST, self._off_line_since, -1, "no tape under the row")
        else:
            self._off_line_since = None
            if self._line_lost:
                self._line_lost = False
                self.note(EventKind.LINE_FOUND, now_ms, -1, "")
        on = g.on_course(robot.x, robot.y)
        if not on and not self._off_course:
            self.note(EventKind.LEFT_COURSE, now_ms, -1, "the axle left the mat")
        self._off_course = not on

    def note(self, kind: EventKind, now_ms: int, cell: int, detail: str) -> None:
        self.events.append(Event(kind, now_ms, cell, self.robot.x, self.robot.y, detail))

    # --- views -----------------------------------------------------------------------------

    @property
    def button(self) -> bool:
        """The claw button: closed while the claw is at a station wall."""
        return self._button

    def nearest_crossing(self) -> int:
        s = self.scenario.layout.spacing
        course = self.scenario.course
        col = min(max(round(self.robot.x / s), 0), course.columns - 1)
        row = course.rows - 1 - min(max(round(self.robot.y / s), 0), course.rows - 1)
        return course.cell(row, col)

    def state(self) -> dict[str, Any]:
        """The world at this instant, for the run record."""
        r = self.robot
        return {
            "x": round(r.x, 5),
            "y": round(r.y, 5),
            "heading": round(r.heading, 5),
            "v": [round(r.v_left, 4), round(r.v_right, 4)],
            "pwm": [r.pwm_left, r.pwm_right],
            "claw_open": self.claw_open,
            "holding": self.holding,
            "button": self._button,
            "cell": self.nearest_crossing(),
            "black": [round(b, 3) for b in self.sensors.black(r)],
        }
