"""The robot's body and drive: a differential drive with lagging, mismatched, noisy wheels.

A plain dataclass on the hot path; RobotSpec (pydantic) only configures it. Pose is the axle
midpoint (x, y) and the heading (radians, 0 = +x, counter-clockwise).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from .geometry import Box
from .scenario import NoiseLevels, RobotSpec

__all__ = ["Robot", "overlaps", "pwm_to_speed"]

_PWM_MAX = 10


def pwm_to_speed(pwm: int, spec: RobotSpec) -> float:
    """Wheel speed (m/s) for a signed PWM: nothing inside the dead band, then linear to max."""
    level = abs(pwm)
    if level <= spec.dead_band:
        return 0.0
    speed = spec.max_speed * (level - spec.dead_band) / (_PWM_MAX - spec.dead_band)
    return speed if pwm > 0 else -speed


@dataclass(slots=True)
class Robot:
    spec: RobotSpec
    noise: NoiseLevels
    rng: random.Random
    x: float = 0.0
    y: float = 0.0
    heading: float = math.pi / 2
    v_left: float = 0.0  # actual wheel speeds, m/s
    v_right: float = 0.0
    pwm_left: int = 0
    pwm_right: int = 0
    _target_left: float = 0.0
    _target_right: float = 0.0
    _noise_left: float = 1.0
    _noise_right: float = 1.0
    _noise_due_ms: float = 0.0
    # Outline in the robot frame, computed once: (front, back, half width) of body and claw.
    _body: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    _claw: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    _tau_ms: float = 0.0  # spec values copied onto the slots: read every substep
    _track: float = 1.0

    def __post_init__(self) -> None:
        s = self.spec
        self._tau_ms, self._track = s.motor_tau_ms, s.track
        self._body = (s.body_front, -s.body_back, s.body_width / 2)
        self._claw = (s.claw_reach, s.body_front, s.claw_width / 2)

    def set_pwm(self, left: int, right: int) -> None:
        self.pwm_left, self.pwm_right = left, right
        self._target_left = pwm_to_speed(left, self.spec)
        self._target_right = pwm_to_speed(right, self.spec) * (1.0 - self.spec.gain_mismatch)

    def _redraw_noise(self, now_ms: float) -> None:
        # Noise held for a while rather than white: a real wheel slips or sticks for a stretch,
        # and white noise at 2 ms would average away to nothing.
        sd = self.noise.wheel_sd
        if sd > 0.0:
            self._noise_left = 1.0 + self.rng.gauss(0.0, sd)
            self._noise_right = 1.0 + self.rng.gauss(0.0, sd)
        self._noise_due_ms = now_ms + self.noise.wheel_noise_ms

    def moving(self) -> bool:
        return bool(self.v_left or self.v_right or self._target_left or self._target_right)

    def step(self, now_ms: float, dt_ms: float) -> tuple[float, float, float]:
        """The pose after ``dt_ms`` (not applied: the world checks for contact first)."""
        if now_ms >= self._noise_due_ms:
            self._redraw_noise(now_ms)
        dt = dt_ms / 1000.0
        tau = self._tau_ms
        a = 1.0 if tau <= 0.0 else min(1.0, dt_ms / tau)
        tl = self._target_left * self._noise_left
        tr = self._target_right * self._noise_right
        vl = self.v_left + (tl - self.v_left) * a
        vr = self.v_right + (tr - self.v_right) * a
        # Stop a decaying wheel for good instead of creeping for ever on floats.
        if tl == 0.0 and abs(vl) < 1e-4:
            vl = 0.0
        if tr == 0.0 and abs(vr) < 1e-4:
            vr = 0.0
        self.v_left, self.v_right = vl, vr
        v = (vl + vr) / 2
        w = (vr - vl) / self._track
        mid = self.heading + w * dt / 2
        return (
            self.x + v * math.cos(mid) * dt,
            self.y + v * math.sin(mid) * dt,
            self.heading + w * dt,
        )

    def sensor_points(self) -> list[tuple[float, float]]:
        """Floor positions of the six sensors, in the order of RobotSpec.sensor_y."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        sx = self.spec.sensor_x
        x, y = self.x, self.y
        return [(x + c * sx - s * sy, y + s * sx + c * sy) for sy in self.spec.sensor_y]

    def claw_tip(self) -> tuple[float, float]:
        r = self.spec.claw_reach
        return self.x + math.cos(self.heading) * r, self.y + math.sin(self.heading) * r


def overlaps(
    pose: tuple[float, float, float], part: tuple[float, float, float], box: Box, grow: float = 0.0
) -> bool:
    """Separating-axis test between a robot part (front, back, half width; robot frame) at
    ``pose`` and an axis-aligned box; ``grow`` extends the part forward (contact tolerance)."""
    x, y, th = pose
    front, back, half = part[0] + grow, part[1], part[2]
    c, s = math.cos(th), math.sin(th)
    xs: list[float] = []
    ys: list[float] = []
    for fx in (front, back):
        for fy in (half, -half):
            xs.append(x + c * fx - s * fy)
            ys.append(y + s * fx + c * fy)
    if max(xs) < box.x0 or min(xs) > box.x1 or max(ys) < box.y0 or min(ys) > box.y1:
        return False
    # The box's corners in the robot frame, against the part's own extents.
    us: list[float] = []
    vs: list[float] = []
    for bx in (box.x0, box.x1):
        for by in (box.y0, box.y1):
            dx, dy = bx - x, by - y
            us.append(c * dx + s * dy)
            vs.append(-s * dx + c * dy)
    return not (max(us) < back or min(us) > front or max(vs) < -half or min(vs) > half)
