"""The board side's audit: what the board accepted, against what the host really sent.

The machine hands the host's bytes here as the host wrote them, before any fault touches them;
the board reports every frame it accepted (its raw bytes, without the delimiter). A frame the
host never sent is forged (a corruption the CRC let through); a sequenced frame accepted a
second time was applied twice. A frame is the same frame when its bytes are the same and fewer
than 128 new host frames lie between (a retransmission); the same bytes a whole sequence wrap
(256 frames) later are a new frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..protocol import (
    DEADLINE_MODULO,
    Command,
    Direction,
    EmergencyStop,
    FrameDecoder,
    FrameSplitter,
    Received,
    SetMotors,
    deadline_after,
    quick_init,
)

__all__ = ["DEFAULT_MAX_AGE_MS", "AppliedSetMotors", "Audit"]

DEFAULT_MAX_AGE_MS = 100  # the host's default: deadline = its board-time estimate + 100 ms
_SAME_FRAME = 128  # new host frames within which equal bytes are a retransmission
_MAX_FRAME = 64  # longer runs without a delimiter are no frame (the limit is 32)
_FORGET_MS = 600_000
_KEEP_FRAMES = 50_000


@dataclass(slots=True)
class _Sent:
    seq: int
    command: Command
    sent_ms: float  # world ms when the host first wrote it
    ordinal: int
    applied: int = 0
    last_ms: float = 0.0  # its latest write (a retransmission may still be on the wire)


@quick_init
@dataclass(frozen=True, slots=True)
class AppliedSetMotors:
    """One SetMotors as the board applied it. ``sent_ms`` and ``applied_ms`` are world ms on
    the loop clock the host shares in process (world 0 is ``Emulator.origin_s`` there)."""

    seq: int
    left: int
    right: int
    deadline_ms: int | None  # the host's board-time estimate + max age (mod 16384)
    sent_ms: float
    applied_ms: int
    applied_board_ms: int


@dataclass
class Audit:
    max_age_ms: int = DEFAULT_MAX_AGE_MS
    forged_accepted: int = 0
    applied_twice: int = 0
    forged: list[tuple[int, str]] = field(default_factory=list)  # (world ms, frame hex)
    set_motors: list[AppliedSetMotors] = field(default_factory=list)
    estop_latency_ms: list[float] = field(default_factory=list)
    _decoder: FrameDecoder = field(default_factory=lambda: FrameDecoder(Direction.HOST_TO_BOARD))
    _splitter: FrameSplitter = field(default_factory=lambda: FrameSplitter(_MAX_FRAME))
    _sent: dict[bytes, _Sent] = field(default_factory=dict)
    _ordinal: int = 0

    # --- the host's side -------------------------------------------------------------------

    def host_sent(self, data: bytes, now_ms: float) -> None:
        """Bytes the host wrote at ``now_ms``, clean."""
        for raw in self._splitter.frames(data):
            if raw:
                self._register(raw, now_ms)

    def _register(self, raw: bytes, now_ms: float) -> None:
        known = self._sent.get(raw)
        if known is not None and self._ordinal - known.ordinal < _SAME_FRAME:
            known.last_ms = now_ms
            return  # a retransmission: the same frame
        event = self._decoder.decode(raw)
        if not isinstance(event, Received):
            return  # the host sent something undecodable: nothing the board may apply
        self._sent[raw] = _Sent(event.seq, event.command, now_ms, self._ordinal, 0, now_ms)
        self._ordinal += 1
        if len(self._sent) > _KEEP_FRAMES and self._ordinal % 4096 == 0:
            # Bounded memory: forget frames a whole wrap behind that the host has not written
            # for ten minutes. Not sooner: a host that floods a 9600-baud wire with resends
            # builds a backlog of minutes, and its frames must still be known when they land.
            old, stale = self._ordinal - 2 * _SAME_FRAME, now_ms - _FORGET_MS
            self._sent = {
                k: v for k, v in self._sent.items() if v.ordinal >= old or v.last_ms >= stale
            }

    # --- the board's side ------------------------------------------------------------------

    def board_accepted(self, raw: bytes, world_ms: int, board_ms: int) -> None:
        """The board accepted (applied, or took the sequence number of) this frame."""
        sent = self._sent.get(raw)
        if sent is None:
            self.forged_accepted += 1
            self.forged.append((world_ms, raw.hex()))
            return
        command = sent.command
        # An e-stop may be applied any number of times; a command or a setpoint only once.
        if sent.applied and (command.SEQUENCED or isinstance(command, SetMotors)):
            self.applied_twice += 1
        sent.applied += 1
        if isinstance(command, SetMotors):
            deadline = getattr(command, "deadline_ms", None)
            self.set_motors.append(
                AppliedSetMotors(
                    sent.seq,
                    command.left,
                    command.right,
                    deadline,
                    sent.sent_ms,
                    world_ms,
                    board_ms,
                )
            )
        elif isinstance(command, EmergencyStop) and sent.applied == 1:
            self.estop_latency_ms.append(world_ms - sent.sent_ms)

    # --- figures ---------------------------------------------------------------------------

    def _late(self, s: AppliedSetMotors) -> bool:
        """The board took it after its deadline: consumed, but it did not move the robot."""
        if s.deadline_ms is None:
            return False
        return deadline_after(s.applied_board_ms, s.deadline_ms)

    def command_ages_ms(self) -> list[float]:
        """Per SetMotors that moved the robot: application board time - (deadline - max age),
        i.e. from the host's decision (as the host estimated board time) to application;
        without a deadline (protocol v1), from the host's write to application.

        Late SetMotors are left out: the board consumed them without applying them (a late
        stop it does apply, since stopping is never a hazard; those are counted apart)."""
        return self._ages(self._moved_and_late()[0])

    def _moved_and_late(self) -> tuple[list[AppliedSetMotors], list[AppliedSetMotors]]:
        """The SetMotors applied in time, and the late ones, in one pass (a delivery applies
        thousands)."""
        moved: list[AppliedSetMotors] = []
        late: list[AppliedSetMotors] = []
        for s in self.set_motors:
            (late if self._late(s) else moved).append(s)
        return moved, late

    def _ages(self, moved: list[AppliedSetMotors]) -> list[float]:
        ages: list[float] = []
        half = DEADLINE_MODULO // 2
        for s in moved:
            if s.deadline_ms is None:
                ages.append(s.applied_ms - s.sent_ms)
            else:
                decided = s.deadline_ms - self.max_age_ms
                ages.append((s.applied_board_ms - decided + half) % DEADLINE_MODULO - half)
        return ages

    def summary(self, faults: dict[str, Any]) -> dict[str, Any]:
        moved, late = self._moved_and_late()
        ages = self._ages(moved)
        wire = [s.applied_ms - s.sent_ms for s in moved]
        return {
            "forged_accepted": self.forged_accepted,
            "applied_twice": self.applied_twice,
            "max_command_age_ms": round(max(ages), 3) if ages else None,
            "max_wire_age_ms": round(max(wire), 3) if wire else None,
            "set_motors_applied": len(moved),
            "late_set_motors_dropped": sum(1 for s in late if s.left or s.right),
            "late_stops_applied": sum(1 for s in late if not (s.left or s.right)),
            "estop_latency_ms": [round(x, 3) for x in self.estop_latency_ms],
            "faults": faults,
        }
