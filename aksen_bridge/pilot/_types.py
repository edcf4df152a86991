"""What goes into the pilot each control cycle and what comes out: plain dataclasses, built once
per sensor report, so the hot path stays cheap."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from ..protocol import quick_init

__all__ = [
    "Decision",
    "Phase",
    "Progress",
    "Sensors",
]


@quick_init
@dataclass(frozen=True, slots=True)
class Sensors:
    """One sensor report as the pilot sees it. ``time_ms`` is unwrapped board time (the link's
    ``Report.board_time_ms``, see protocol.BoardClock): the pilot's only clock. ``analog`` maps
    channel number to reading 0..255."""

    time_ms: int
    analog: Mapping[int, int]
    digital: int = 0
    dips: int = 0
    estop: bool = False
    watchdog: bool = False
    # The board's edge counters (crossing, middle line sensor; mod 16, see ``edge_counters``),
    # or None from a source without them: then only the levels in ``analog`` count.
    counts: tuple[int, ...] | None = None
    # The last claw command the pilot gave is not yet confirmed by the board (the link's ack):
    # smooth and brisk hold the G stop until it is, then as long as the servo needs. False
    # from a source that cannot tell.
    claw_pending: bool = False


class Phase(StrEnum):
    WAITING = "waiting"  # start sequence: plan shown, waiting for arm + lamp or DIP 2
    DRIVING = "driving"
    DONE = "done"  # the whole plan ran
    FAILED = "failed"  # see Decision.failure


@quick_init
@dataclass(frozen=True, slots=True)
class Progress:
    """``done`` of ``total`` commands finished; ``index`` is the current command's place in the
    plan and ``command`` its letter (None outside driving); ``step`` names the primitive running
    now (``follow``, ``turn-left``, ``back``, ``claw``, ...)."""

    done: int
    total: int
    index: int
    command: str | None
    step: str


@quick_init
@dataclass(frozen=True, slots=True)
class Decision:
    """What to do after one report. ``motors`` (left, right) in -10..10, negative = backward, to
    send every cycle; ``servo`` an angle for the claw servo when it must move, else None; ``lcd``
    the two LCD rows when they changed, else None; ``start`` the chosen start letter."""

    motors: tuple[int, int]
    servo: int | None
    lcd: tuple[str, str] | None
    phase: Phase
    progress: Progress
    start: str | None = None
    failure: str | None = None
    # The input it was decided on that no report shows: the board had not yet confirmed the
    # claw command (Sensors.claw_pending). A run record keeps it so a replay sees it too.
    claw_pending: bool = False
    # Stop-and-go on a lossy link (pilot/_lossy.py): the motors are to stop this many ms
    # after they were sent unless a newer decision comes first (0: a stop, to be sent again
    # until then); None: they hold until the next decision, as on a clean link.
    burst_ms: int | None = None

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.FAILED)
