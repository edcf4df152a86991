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


def _lag(dt_ms: int, tau_ms: float) -> float:
    """How far a wheel closes on its target in ``dt_ms`` (first-order lag, explicit step)."""
    return 1.0 if tau_ms <= 0.0 else min(1.0, dt_ms / tau_ms)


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
    target_left: float = 0.0
    target_right: float = 0.0
    _noise_left: float = 1.0
    _noise_right: float = 1.0
    _noise_due_ms: float = 0.0
    # Outline in the robot frame, computed once: (front, back, half width) of body and claw.
    body_outline: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    claw_outline: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    _tau_ms: float = 0.0  # spec values copied onto the slots: read every substep
    _track: float = 1.0
    # A whole substep's lag and length, with the substep and lag time they were worked out
    # for (a world runs one substep length, and drive is called a few times a control cycle).
    _whole: tuple[int, float, float, float] = (0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        s = self.spec
        self._tau_ms, self._track = s.motor_tau_ms, s.track
        self.body_outline = (s.body_front, -s.body_back, s.body_width / 2)
        self.claw_outline = (s.claw_reach, s.body_front, s.claw_width / 2)

    def set_pwm(self, left: int, right: int) -> None:
        self.pwm_left, self.pwm_right = left, right
        self.target_left = pwm_to_speed(left, self.spec)
        self.target_right = pwm_to_speed(right, self.spec) * (1.0 - self.spec.gain_mismatch)

    def _redraw_noise(self, now_ms: float) -> None:
        # Noise held for a while rather than white: a real wheel slips or sticks for a stretch,
        # and white noise at 2 ms would average away to nothing.
        sd = self.noise.wheel_sd
        if sd > 0.0:
            self._noise_left = 1.0 + self.rng.gauss(0.0, sd)
            self._noise_right = 1.0 + self.rng.gauss(0.0, sd)
        self._noise_due_ms = now_ms + self.noise.wheel_noise_ms

    def moving(self) -> bool:
        return bool(self.v_left or self.v_right or self.target_left or self.target_right)

    def drive(
        self, now_ms: int, end_ms: int, sub_ms: int, budget: float, reach: float
    ) -> tuple[int, float, tuple[float, float, float] | None]:
        """Substeps from ``now_ms`` towards ``end_ms`` while the robot's moves stay within
        ``budget`` (a distance within which nothing solid lies; ``reach`` is the robot's
        farthest point from the axle). Returns the time reached, the budget left, and, when
        the budget ran out, the next substep's pose, not applied: the world tests it for
        contact. The whole loop is one frame because it is lockstep's hot path."""
        tau, track = self._tau_ms, self._track
        cos, sin = math.cos, math.sin
        x, y, heading = self.x, self.y, self.heading
        vl, vr = self.v_left, self.v_right
        pose: tuple[float, float, float] | None = None
        # The targets change only with the noise (set_pwm comes between calls).
        noise_due = self._noise_due_ms
        tl = self.target_left * self._noise_left
        tr = self.target_right * self._noise_right
        whole = self._whole
        if whole[0] != sub_ms or whole[1] != tau:
            whole = self._whole = (sub_ms, tau, _lag(sub_ms, tau), sub_ms / 1000.0)
        a_sub, dt_sub = whole[2], whole[3]
        while now_ms < end_ms:
            if now_ms >= noise_due:
                self._redraw_noise(now_ms)
                noise_due = self._noise_due_ms
                tl = self.target_left * self._noise_left
                tr = self.target_right * self._noise_right
            if not (vl or vr or tl or tr):
                break  # at rest nothing changes (the wheel noise waits for the next move)
            dt_ms = end_ms - now_ms
            if dt_ms >= sub_ms:  # a whole substep: its lag and length worked out above
                dt_ms, a, dt = sub_ms, a_sub, dt_sub
            else:
                a, dt = _lag(dt_ms, tau), dt_ms / 1000.0
            vl += (tl - vl) * a
            vr += (tr - vr) * a
            # Stop a decaying wheel for good instead of creeping for ever on floats.
            if tl == 0.0 and -1e-4 < vl < 1e-4:
                vl = 0.0
            if tr == 0.0 and -1e-4 < vr < 1e-4:
                vr = 0.0
            v = (vl + vr) / 2
            w = (vr - vl) / track
            mid = heading + w * dt / 2  # midpoint rule
            nx, ny, nh = x + v * cos(mid) * dt, y + v * sin(mid) * dt, heading + w * dt
            # No point of the robot moves farther than this (L1 bounds the distance; a turn
            # moves the farthest point by reach times the angle).
            dx, dy, dh = nx - x, ny - y, nh - heading
            budget -= (
                (dx if dx >= 0.0 else -dx)
                + (dy if dy >= 0.0 else -dy)
                + reach * (dh if dh >= 0.0 else -dh)
            )
            now_ms += dt_ms
            if budget <= 0.0:
                pose = (nx, ny, nh)
                break
            x, y, heading = nx, ny, nh
        self.x, self.y, self.heading = x, y, heading
        self.v_left, self.v_right = vl, vr
        return now_ms, budget, pose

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
