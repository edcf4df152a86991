"""One report read through the wiring and thresholds: which sensors are on black, where the line
is under the sensor row, whether the button is pressed. Computed once per cycle."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..protocol import COUNTER_MODULO, EdgeCounter, quick_init
from ..wiring import Wiring
from ._types import Sensors
from .config import PilotConfig

__all__ = ["COUNTER_CROSSING", "COUNTER_MIDDLE", "View", "edge_counters", "edges", "look"]


@quick_init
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
    # Edges the board counted since the last report (a crossing under a side sensor, a line
    # met by the middle one), including those the lost reports in between would have shown.
    # ``counted`` is False when the reports carry no counts: then only the levels above count.
    counted: bool = False
    claw_pending: bool = False
    side_edges: int = 0
    middle_edges: int = 0

    def without_edges(self) -> View:
        """The view for a step that began in this cycle: the edges belong to the one before."""
        if not (self.side_edges or self.middle_edges):
            return self
        return replace(self, side_edges=0, middle_edges=0)


# Which of the board's edge counters watches what (the job configures them from the wiring).
COUNTER_CROSSING = 0
COUNTER_MIDDLE = 1


def edge_counters(wiring: Wiring) -> tuple[EdgeCounter, EdgeCounter]:
    """The counters the pilot reads: either crossing sensor, and the middle line sensor,
    counting when a reading rises above the black threshold and re-arming once it is
    ``counter_hysteresis`` below it again, so sensor noise at a line's edge is one edge."""
    on = wiring.black_threshold
    off = max(0, on - wiring.counter_hysteresis)
    crossing = EdgeCounter(tuple(sorted({wiring.cross_left, wiring.cross_right})), on, off)
    return crossing, EdgeCounter((wiring.line_middle,), on, off)


def edges(counts: tuple[int, ...] | None, before: tuple[int, ...] | None) -> tuple[int, int]:
    """New edges per counter between two reports' counts (mod 16); none without both."""
    if counts is None or before is None:
        return 0, 0
    return (
        (counts[COUNTER_CROSSING] - before[COUNTER_CROSSING]) % COUNTER_MODULO,
        (counts[COUNTER_MIDDLE] - before[COUNTER_MIDDLE]) % COUNTER_MODULO,
    )


def look(
    sensors: Sensors,
    config: PilotConfig,
    wiring: Wiring,
    now: int,
    new_edges: tuple[int, int] = (0, 0),
) -> View:
    """``now`` is the pilot's clock: board time less the time spent paused; ``new_edges`` what
    ``edges`` gave for this report and the one before."""
    analog = sensors.analog
    black = wiring.black_threshold
    vl = analog.get(wiring.line_left, 0)
    vm = analog.get(wiring.line_middle, 0)
    vr = analog.get(wiring.line_right, 0)
    side = analog.get(wiring.cross_left, 0) > black or analog.get(wiring.cross_right, 0) > black
    white = config.tuning.white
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
        seen=max(vl, vm, vr) >= config.tuning.seen,
        position=position,
        counted=sensors.counts is not None,
        claw_pending=sensors.claw_pending,
        side_edges=new_edges[COUNTER_CROSSING],
        middle_edges=new_edges[COUNTER_MIDDLE],
    )
