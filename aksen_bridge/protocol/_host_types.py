"""What the host end takes (settings, commands) and gives back (handles and events)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from ._constants import SEQ_MODULO
from ._messages import Command, Identify, SensorReport
from ._quick_init import quick_init

__all__ = [
    "BoardReset",
    "CommandAcked",
    "CommandExpired",
    "CommandFailed",
    "CommandRefused",
    "CommandSuperseded",
    "Connected",
    "EstopConfirmed",
    "FailReason",
    "FrameDropped",
    "GaveUp",
    "Handle",
    "HostEvent",
    "HostSettings",
    "LinkDown",
    "NoAnswer",
    "ReportArrived",
    "VersionRefused",
]


@dataclass(frozen=True, slots=True)
class HostSettings:
    """The host end's timing; times in seconds of the caller's clock."""

    baudrate: int | None = None  # set per connection: the in-process pipe has none (no pacing)
    window: int = 16  # unacknowledged sequenced frames at most
    max_command_age_ms: int = 100
    handshake_retry_s: float = 0.1
    handshake_retry_max_s: float = 0.25
    handshake_timeout_s: float = 5.0
    rto_floor_s: float = 0.025
    rto_ceiling_s: float = 1.0
    lost_after_s: float = 1.0
    keepalive_s: float = 0.1
    give_up_s: float = 10.0
    estop_resend_s: float = 0.03
    # A setpoint not followed by a newer one this long after it went out is sent once more,
    # with the same deadline: the board takes at most one of the two, so a lost frame costs
    # one repeat, not the watchdog's patience. 0 switches repeats off.
    setpoint_repeat_s: float = 0.03

    def __post_init__(self) -> None:
        # Half the sequence space: beyond it a cumulative ack and an old duplicate look alike.
        if not 1 <= self.window < SEQ_MODULO // 2:
            raise ValueError(f"window must be in 1..{SEQ_MODULO // 2 - 1}, got {self.window}")
        if not 0 < self.max_command_age_ms < 32768:
            raise ValueError("max_command_age_ms must be in 1..32767")


@dataclass(eq=False, slots=True)
class Handle:
    """One submitted command, until its outcome event. ``internal`` handles are the host end's
    own (keepalive pings, settings re-applied after a reset): nobody waits for them."""

    command: Command
    decided_at: float
    internal: bool = False
    expires_at: float | None = None  # SetMotors: decided_at + max age, on the host's clock
    done: bool = False


class FailReason(StrEnum):
    ESTOP = "estop"  # flushed by, or refused under, a latched e-stop
    LOST = "lost"  # in flight when the link went down or the board reset
    GAVE_UP = "gave_up"
    CLOSED = "closed"
    VERSION = "version"


@dataclass(frozen=True, slots=True)
class Connected:
    identify: Identify


@quick_init
@dataclass(frozen=True, slots=True)
class ReportArrived:
    """``configured`` is False for reports the host end asked for itself (a clock probe) or
    that still follow an older ConfigureReports than the one the caller wants."""

    report: SensorReport
    board_time_ms: int  # unwrapped, continued across resets
    channels: tuple[int, ...]
    configured: bool


@quick_init
@dataclass(frozen=True, slots=True)
class CommandAcked:
    handle: Handle


@dataclass(frozen=True, slots=True)
class CommandRefused:
    handle: Handle
    code: int


@dataclass(frozen=True, slots=True)
class CommandSuperseded:
    handle: Handle


@dataclass(frozen=True, slots=True)
class CommandExpired:
    """A SetMotors that waited in the host end past its deadline: never sent."""

    handle: Handle


@dataclass(frozen=True, slots=True)
class CommandFailed:
    handle: Handle
    reason: FailReason
    why: str


@dataclass(frozen=True, slots=True)
class BoardReset:
    identify: Identify | None  # None until the re-handshake has read the new Identify
    why: str


@dataclass(frozen=True, slots=True)
class LinkDown:
    """The board went silent or the transport broke: reopen it and call ``connect``."""

    why: str


@dataclass(frozen=True, slots=True)
class NoAnswer:
    """A handshake got no Identify within ``handshake_timeout_s``."""

    why: str


@dataclass(frozen=True, slots=True)
class GaveUp:
    why: str


@dataclass(frozen=True, slots=True)
class VersionRefused:
    board_version: int
    why: str


@dataclass(frozen=True, slots=True)
class EstopConfirmed:
    """A report shows the board holding the e-stop."""


@dataclass(frozen=True, slots=True)
class FrameDropped:
    kind: str
    detail: str


HostEvent = (
    Connected
    | ReportArrived
    | CommandAcked
    | CommandRefused
    | CommandSuperseded
    | CommandExpired
    | CommandFailed
    | BoardReset
    | LinkDown
    | NoAnswer
    | GaveUp
    | VersionRefused
    | EstopConfirmed
    | FrameDropped
)
