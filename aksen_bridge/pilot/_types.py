"""What goes into the pilot each control cycle and what comes out: plain dataclasses, built once
per sensor report, so the hot path stays cheap."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum

from ..protocol import SensorReport

__all__ = [
    "BoardClock",
    "Decision",
    "Phase",
    "Progress",
    "Sensors",
    "sensors_from_report",
]

_TIME_MODULO = 1 << 16  # SensorReport.time_ms is a u16 of board milliseconds


@dataclass(frozen=True, slots=True)
class Sensors:
    """One sensor report as the pilot sees it. ``time_ms`` is unwrapped board time (see
    BoardClock): the pilot's only clock. ``analog`` maps channel number to reading 0..255."""

    time_ms: int
    analog: Mapping[int, int]
    digital: int = 0
    dips: int = 0
    estop: bool = False
    watchdog: bool = False


class Phase(StrEnum):
    WAITING = "waiting"  # start sequence: plan shown, waiting for arm + lamp or DIP 2
    DRIVING = "driving"
    DONE = "done"  # the whole plan ran
    FAILED = "failed"  # see Decision.failure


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

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.FAILED)


@dataclass(slots=True)
class BoardClock:
    """Unwraps the board's 16-bit millisecond counter. Reports arrive far more often than every
    65 s, so the step from one report to the next is the difference modulo 65536."""

    _last_raw: int | None = None
    _now: int | None = None

    def unwrap(self, raw_ms: int) -> int:
        if self._now is None:
            self._now = raw_ms
        elif self._last_raw is not None:
            self._now += (raw_ms - self._last_raw) % _TIME_MODULO
        self._last_raw = raw_ms
        return self._now

    def rebase(self) -> None:
        """After a board reset (a new boot id) its counter starts again from 0: the next report
        carries on from the time reached, instead of looking like a jump of up to 65 s."""
        self._last_raw = None


def sensors_from_report(
    report: SensorReport, channels: Sequence[int], clock: BoardClock
) -> Sensors:
    """A Sensors snapshot from a report whose analog values come in ``channels`` order (the
    ascending channels of ConfigureReports)."""
    return Sensors(
        time_ms=clock.unwrap(report.time_ms),
        analog=dict(zip(channels, report.analog, strict=True)),
        digital=report.digital,
        dips=report.dips,
        estop=report.estop_hold,
        watchdog=report.watchdog_hold,
    )
