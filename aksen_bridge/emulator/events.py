"""What happened during a run, as the world and the machine saw it (ground truth, not telemetry)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import StrEnum
from typing import Any

__all__ = ["Event", "EventKind", "EventLog"]


class EventKind(StrEnum):
    DELIVERY = "delivery"  # a pizza dropped at a station wall; ``cell`` is the station
    PICKUP = "pickup"  # the claw closed on a new pizza at the depot
    DROP = "drop"  # a pizza dropped anywhere else
    COLLISION = "collision"  # body or claw met a barrier or wall (the claw at a station: no)
    STATION_CONTACT = "station_contact"  # the claw touched a station wall: the button closed
    LINE_LOST = "line_lost"  # no tape near the sensor row for Layout-given time
    LINE_FOUND = "line_found"
    LEFT_COURSE = "left_course"  # the axle left the mat
    WATCHDOG = "watchdog"  # the board's watchdog stopped the motors
    BOARD_RESET = "board_reset"
    CABLE_PULLED = "cable_pulled"
    CABLE_RESTORED = "cable_restored"
    HOST_STALL = "host_stall"  # no longer emitted (the old lockstep rule); kept for old records


@dataclass(frozen=True, slots=True)
class Event:
    """``t_ms`` is world time (ms since the emulator started); ``cell`` the crossing concerned
    (-1 when none); ``detail`` a few words."""

    kind: EventKind
    t_ms: int
    cell: int = -1
    x: float = 0.0
    y: float = 0.0
    detail: str = ""

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["kind"] = str(self.kind)
        out["x"], out["y"] = round(self.x, 4), round(self.y, 4)
        return out


class EventLog:
    """Views of an ``events`` list, shared by the live World and the finished RunResult."""

    events: list[Event]

    @property
    def deliveries(self) -> list[Event]:
        return [e for e in self.events if e.kind is EventKind.DELIVERY]

    @property
    def collisions(self) -> list[Event]:
        return [e for e in self.events if e.kind is EventKind.COLLISION]
