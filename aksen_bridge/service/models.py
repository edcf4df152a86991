"""The HTTP API's request and response bodies (pydantic v2): they validate what comes in, and
the OpenAPI document is generated from them."""

from __future__ import annotations

from enum import StrEnum
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "DriveRequest",
    "ErrorBody",
    "EstopCause",
    "EstopRequest",
    "EstopSource",
    "Mission",
    "MissionList",
    "MissionRequest",
    "MissionState",
    "PlanRequest",
    "Progress",
    "RobotMode",
    "RobotSnapshot",
    "WsTicket",
]

_STRICT = ConfigDict(extra="forbid")
MAX_MISSION_ID = 64


class MissionState(StrEnum):
    QUEUED = "queued"  # waiting its turn
    READY = "ready"  # first in line, the robot prepared: waits for start (API or the board's)
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"
    CANCELLED = "cancelled"
    INTERRUPTED = "interrupted"  # e-stop, shutdown or crash: never restarted by itself

    @property
    def ended(self) -> bool:
        return self not in (MissionState.QUEUED, MissionState.READY, MissionState.RUNNING)


class RobotMode(StrEnum):
    OFFLINE = "offline"
    IDLE = "idle"
    READY = "ready"
    RUNNING = "running"
    MANUAL = "manual"
    ESTOPPED = "estopped"


class EstopSource(StrEnum):
    """Who latched the e-stop."""

    API = "api"  # POST /api/v1/estop by a program
    DASHBOARD = "dashboard"  # the page's button or its Escape key
    BOARD = "board"  # a report showed the board holding an e-stop the service had not asked for
    LINK = "link"  # the link was lost while the robot moved (a mission, manual driving)


class EstopRequest(BaseModel):
    """Optional body of POST /api/v1/estop: who asks, and why (shown on the dashboard)."""

    model_config = _STRICT

    source: Literal["api", "dashboard"] = "api"
    reason: str | None = Field(default=None, max_length=200, description="why, in words")


class EstopCause(BaseModel):
    """Why the e-stop is latched: the first press counts (a second one changes nothing)."""

    source: EstopSource
    reason: str
    at: float = Field(description="when it latched (Unix time, the service's clock)")


class PlanRequest(BaseModel):
    """A course from the catalogue or a map string, and the start. Without either, the
    service's own course (``serve --course/--map``)."""

    model_config = _STRICT

    course: str | None = Field(
        default=None, description="a course of the catalogue, or generated-N"
    )
    map: str | None = Field(
        default=None, description="the AkSen map string, row 0 first (x blocked, . free, F)"
    )
    start: Literal["A", "B"] = "A"
    strategy: Literal["fast", "seed"] = "fast"
    stations: list[int] | None = Field(default=None, description="the stations to serve")
    time_budget_s: float | None = Field(
        default=None, gt=0, le=1, description="at most this long for fast's search of the order"
    )


class MissionRequest(PlanRequest):
    profile: Literal["seed", "smooth", "brisk"] = "brisk"
    mission_id: str | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_MISSION_ID,
        pattern=r"^[A-Za-z0-9._-]+$",
        description="chosen by the client: posting the same id again returns the same mission",
    )
    autostart: bool = Field(default=False, description="start as soon as it is ready")


class DriveRequest(BaseModel):
    """Manual driving: the motors run for ``ttl_ms`` of board time, then stop; never resent."""

    model_config = _STRICT

    left: int = Field(ge=-10, le=10)
    right: int = Field(ge=-10, le=10)
    ttl_ms: int = Field(default=300, ge=50, le=1000)


class Progress(BaseModel):
    done: int = 0
    total: int = 0
    command: str | None = None
    deliveries: int = 0
    board_time_ms: int = 0


class Mission(BaseModel):
    id: str
    number: int = Field(description="creation order; use it as ?before= to page")
    state: MissionState
    created_at: float
    updated_at: float
    request: MissionRequest
    plan: dict[str, Any]
    progress: Progress = Progress()
    result: dict[str, Any] | None = Field(default=None, description="as `run --json`")
    failure: str | None = None


class MissionList(BaseModel):
    missions: list[Mission]
    next_before: int | None = None


class RobotSnapshot(BaseModel):
    mode: RobotMode
    estop: bool
    estop_cause: EstopCause | None = Field(description="who latched it and why; None released")
    link: dict[str, Any]
    board: dict[str, Any] | None
    sensors: dict[str, Any] | None
    motors: tuple[int, int]
    claw: Literal["open", "closed", "unknown"]
    mission: str | None
    queue_length: int


class ErrorBody(BaseModel):
    error: str = Field(description="a short code: bad_request, not_found, conflict, ...")
    detail: str
    field: str | None = None


class WsTicket(BaseModel):
    token: str
    expires_in_s: float
