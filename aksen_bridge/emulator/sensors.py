"""Analog readings of the sensor row: floor reflectance under each spot, light, noise.

The seed's sensors read dark high: a spot fully on white reads ``white``, fully on tape
``black``, in between in proportion to the black part of the spot. A brighter room lowers every
reading by ``ambient``; the lit start lamp moves the light sensor by ``lamp_counts`` (down with
``Wiring.lamp_reads_low``, up otherwise). Near-gaussian noise on top, clamped to 0..255.
"""

from __future__ import annotations

import math
import random
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field

from ..wiring import Wiring
from .geometry import CourseGeometry
from .robot import Robot
from .scenario import NoiseLevels

__all__ = ["SensorRow"]

_CHANNELS = 16
_LIGHT = 4  # the light sensor's place in the row
_IRWIN_HALL = 3.0**0.5  # scales a sum of four uniforms (variance 1/3) to unit variance


@dataclass(slots=True)
class SensorRow:
    geometry: CourseGeometry
    noise: NoiseLevels
    wiring: Wiring
    rng: random.Random
    radius: float
    _channels: tuple[int, ...] = field(init=False, default=())

    def __post_init__(self) -> None:
        w = self.wiring
        # Channel of each sensor, in RobotSpec.sensor_y order (left crossing ... right crossing).
        self._channels = (
            w.cross_left,
            w.line_left,
            w.line_middle,
            w.line_right,
            w.light,
            w.cross_right,
        )

    def black(self, robot: Robot) -> list[float]:
        """Black fraction under each of the six spots, noise-free (tests and the record)."""
        g, r = self.geometry, self.radius
        return [g.black_fraction(x, y, r) for x, y in robot.sensor_points()]

    def read(self, robot: Robot, lamp_on: bool, only: AbstractSet[int] | None = None) -> list[int]:
        """All 16 analog channels (unwired ones read 0). On the hot path of every report.

        With ``only``, just those channels are worked out (the rest read 0): an edge-counter
        sample reads three of the six spots. The skipped spots' noise is still drawn, so every
        reading after this one is the same as after a full read."""
        n = self.noise
        span = n.black - n.white
        base = n.white - n.ambient
        sd = n.sensor_sd
        rnd = self.rng.random
        black_fraction = self.geometry.black_fraction
        r = self.radius
        analog = [0] * _CHANNELS
        channels = self._channels
        lamp = (-n.lamp_counts if self.wiring.lamp_reads_low else n.lamp_counts) if lamp_on else 0
        # The spots as Robot.sensor_points places them, without the list.
        c, s = math.cos(robot.heading), math.sin(robot.heading)
        x0, y0 = robot.x + c * robot.spec.sensor_x, robot.y + s * robot.spec.sensor_x
        for i, sy in enumerate(robot.spec.sensor_y):
            channel = channels[i]
            if only is not None and channel not in only:
                if sd > 0.0:
                    rnd(), rnd(), rnd(), rnd()  # the four draws the reading below makes
                continue
            value = base + span * black_fraction(x0 - s * sy, y0 + c * sy, r)
            if i == _LIGHT:
                value += lamp
            if sd > 0.0:
                # Near-gaussian (the sum of four uniforms, unit variance, bounded at 3.5 sd):
                # a third of random.gauss's cost, on the hot path of every report.
                value += sd * _IRWIN_HALL * (rnd() + rnd() + rnd() + rnd() - 2.0)
            analog[channel] = 0 if value < 0.0 else 255 if value > 255.0 else int(value + 0.5)
        return analog
