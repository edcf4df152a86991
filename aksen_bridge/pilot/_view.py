"""One report read through the wiring and thresholds: which sensors are on black, where the line
is under the sensor row, whether the button is pressed. Computed once per cycle."""

from __future__ import annotations

from dataclasses import dataclass

from ..wiring import Wiring
from ._types import Sensors
from .config import PilotConfig

__all__ = ["View", "look"]


@dataclass(frozen=True, slots=True)
class View:
    now: int
    left: bool  # line sensors on black (the seed's onLine)
    middle: bool
    right: bool
    side: bool  # either crossing sensor on black (the seed's isCrossing)
    button: bool
    seen: bool  # the smooth profile's "line visible": darkest line sensor above smooth.seen
    position: float  # weighted line position, -1 under the left sensor .. +1 under the right


def look(sensors: Sensors, config: PilotConfig, wiring: Wiring, now: int) -> View:
    """``now`` is the pilot's clock: board time less the time spent paused."""
    analog = sensors.analog
    black = wiring.black_threshold
    vl = analog.get(wiring.line_left, 0)
    vm = analog.get(wiring.line_middle, 0)
    vr = analog.get(wiring.line_right, 0)
    side = analog.get(wiring.cross_left, 0) > black or analog.get(wiring.cross_right, 0) > black
    white = config.smooth.white
    dl = max(0, vl - white)
    dm = max(0, vm - white)
    dr = max(0, vr - white)
    total = dl + dm + dr
    # Centroid of darkness with the sensors at -1, 0, +1: smooth enough for proportional steering
    # while the line is between two sensors, and exact in sign when it is under one.
    position = (dr - dl) / total if total else 0.0
    return View(
        now=now,
        left=vl > black,
        middle=vm > black,
        right=vr > black,
        side=side,
        button=bool(sensors.digital >> wiring.claw_button & 1),
        seen=max(vl, vm, vr) >= config.smooth.seen,
        position=position,
    )
