"""The board as the world sees it (the EmulatedBoard interface) and the Python board behind it.

The world needs only three things from a board: it sets the sensor values (``set_inputs``),
reads the actuator values (``actuators``), and lets the board's clock run (``tick``). Bytes reach
the board through ``receive`` and leave through ``take_output``. The Python board implements this
over the protocol's BoardEnd; a C board (the stub's host build behind its side channel) can
implement the same Protocol and be dropped in.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from ..protocol import (
    LCD_COLUMNS,
    LCD_ROWS,
    MAX_WIRE_FRAME,
    BoardEnd,
    BoardInfo,
    Command,
    EdgeCounter,
    EmergencyStop,
    FrameSplitter,
    LcdClear,
    LcdText,
    SensorReport,
    SetLeds,
    SetMotors,
    SetServo,
)

__all__ = [
    "COUNTER_SAMPLE_MS",
    "MAX_RAW_RUN",
    "TX_BUFFER",
    "Actuators",
    "CounterSampler",
    "EmulatedBoard",
    "FrameListener",
    "PythonEmulatedBoard",
    "SensorRead",
    "Tick",
    "feed_frames",
    "new_boot_id",
]

# The stub's transmit buffer: two wire frames. A report that would not fit behind what is still
# waiting for the UART is skipped, as the stub does, so a slow wire cannot build a backlog.
TX_BUFFER = 2 * MAX_WIRE_FRAME
# The stub runs its edge counters on every main-loop pass; an emulated board samples its
# sensors for them this often while a counter is configured: a line under a sensor at full
# speed stays there for about 100 ms, so ten samples see it.
COUNTER_SAMPLE_MS = 20


class CounterSampler:
    """When an emulated board runs its BoardEnd's edge counters over the sensors: every
    COUNTER_SAMPLE_MS of board time while a counter is configured (the stub samples on every
    pass; an emulator that sampled as often would spend its time reading sensors)."""

    __slots__ = ("next_ms",)

    def __init__(self) -> None:
        self.next_ms = 0

    def due(self, end: BoardEnd, ms: int) -> bool:
        return end.counting and ms >= self.next_ms

    def next_at(self, end: BoardEnd) -> int | None:
        """The board ms of the next sample, or None while no counter is configured."""
        return self.next_ms if end.counting else None

    def sample(self, end: BoardEnd, ms: int, analog: Sequence[int]) -> None:
        if self.due(end, ms):
            end.sample(analog)
            self.next_ms = ms + COUNTER_SAMPLE_MS


@dataclass(slots=True)
class Actuators:
    """What the board drives right now."""

    motors: list[int] = field(default_factory=lambda: [0, 0])  # signed PWM per port, -10..10
    servos: list[int] = field(default_factory=lambda: [0])  # degrees per port
    leds: int = 0
    lcd: list[str] = field(default_factory=lambda: [" " * LCD_COLUMNS] * LCD_ROWS)


@dataclass(frozen=True, slots=True)
class Tick:
    """What one tick did: a report queued, the watchdog fired, the actuators changed (a board
    that applies received commands only in its main loop, as the C stub does, says so here so
    the world takes the new values at this tick)."""

    reported: bool = False
    watchdog: bool = False
    actuated: bool = False


_IDLE = Tick()
# A tick's outcome by (reported, watchdog): the Python board's four, made once.
_TICKS = {(r, w): Tick(r, w) for r in (False, True) for w in (False, True)}

# (the frame's raw bytes without the delimiter, world ms, board ms): the board accepted it.
FrameListener = Callable[[bytes, int, int], None]
# (world ms, channels): the analog readings at that millisecond, of those channels at least.
SensorRead = Callable[[int, frozenset[int]], Sequence[int]]
MAX_RAW_RUN = 64  # a run this long without a delimiter is no frame (the limit is 32)


def new_boot_id(rng: random.Random, previous: int) -> int:
    """A boot id from ``rng`` that differs from the one before, so every reset is visible."""
    while True:
        boot_id = rng.randrange(1, 0x10000)
        if boot_id != previous:
            return boot_id


def feed_frames(
    end: BoardEnd,
    splitter: FrameSplitter,
    data: bytes,
    board_ms: int,
    world_ms: int,
    listener: FrameListener | None,
) -> list[Command]:
    """``end.receive_data`` one frame at a time, telling ``listener`` which frames the board
    accepted: those that gave a command to apply or moved the sequence state. ``splitter``
    carries a frame's first bytes from one call to the next."""
    if listener is None:
        return end.receive_data(data, board_ms)
    out: list[Command] = []
    for piece, raw in splitter.pieces(data):
        before = (end.last_seq, end.synced)
        applied = end.receive_data(piece, board_ms)
        if raw and (applied or (end.last_seq, end.synced) != before):
            listener(raw, world_ms, board_ms)
        out += applied
    return out


class EmulatedBoard(Protocol):
    """A board in the world. ``now_ms`` is world time; the board keeps its own clock (reset to
    0 at every power-on), as ``akt_time()`` does."""

    @property
    def boot_id(self) -> int: ...

    @property
    def actuators(self) -> Actuators: ...

    def next_tick_in(self, now_ms: int) -> int:
        """Milliseconds until the board next needs a tick (a report, its watchdog). Nothing
        the board does on its own happens before that, so the world may run ahead to it.
        A board that cannot tell returns 1."""
        ...

    def power_on(self, now_ms: int) -> None:
        """Boot (or reset): state lost, a new boot id, the unasked Identify queued."""
        ...

    def receive(self, data: bytes, now_ms: int) -> None:
        """Bytes that have arrived on the board's RX pin (already paced by the wire)."""
        ...

    def wants_inputs(self, now_ms: int) -> bool:
        """True when the board will read its sensors at this tick (so the world samples them
        only then, which keeps lockstep fast)."""
        ...

    def set_inputs(self, analog: Sequence[int], digital: int, dips: int) -> None: ...

    def tick(self, now_ms: int, tx_backlog: int) -> Tick:
        """Run the board's main loop at ``now_ms``; ``tx_backlog`` is how many bytes the UART
        still has to send."""
        ...

    def take_output(self) -> bytes:
        """Bytes the board has queued for its TX pin since the last call."""
        ...


class PythonEmulatedBoard:
    """The Python board: BoardEnd for the protocol, plus the actuators and the board clock."""

    def __init__(
        self,
        rng: random.Random,
        info: BoardInfo | None = None,
        power_up_servos: Sequence[int] = (10,),
    ) -> None:
        self._rng = rng
        self._info = info or BoardInfo()
        self._power_up_servos = list(power_up_servos)
        self._end = BoardEnd(self._info, 0)
        self._act = Actuators()
        self._t0 = 0
        self._analog: list[int] = [0] * self._info.analog_channels
        self._digital = 0
        self._dips = 0
        self._splitter = FrameSplitter(MAX_RAW_RUN)
        self._sampler = CounterSampler()
        self._counted: tuple[tuple[EdgeCounter, ...], frozenset[int]] = ((), frozenset())
        self.skipped_reports = 0
        self.on_frame: FrameListener | None = None  # the machine's audit
        # Set by a caller that runs the edge-counter samples itself (``run_samples``): they
        # are then no reason for a tick of their own.
        self.samples_run_by_caller = False

    @property
    def boot_id(self) -> int:
        return self._end.boot_id

    @property
    def end(self) -> BoardEnd:
        return self._end

    @property
    def actuators(self) -> Actuators:
        return self._act

    def next_tick_in(self, now_ms: int) -> int:
        end, ms = self._end, now_ms - self._t0
        due = end.next_due_ms()  # the clock asks at every wake-up: no lists here
        if not self.samples_run_by_caller and end.counting:
            sample = self._sampler.next_ms
            if due is None or sample < due:
                due = sample
        return max(due - ms, 0) if due is not None else 1 << 30

    def power_on(self, now_ms: int) -> None:
        # A fresh boot id from the board's RNG (seed and start nonce), so a reset is visible.
        self._end = BoardEnd(self._info, new_boot_id(self._rng, self._end.boot_id))
        self._splitter.clear()
        self._sampler = CounterSampler()
        self._t0 = now_ms
        self._act = Actuators(
            motors=[0] * self._info.motors,
            servos=(self._power_up_servos + [0] * self._info.servos)[: self._info.servos],
        )
        self._end.boot()

    def _ms(self, now_ms: int) -> int:
        return now_ms - self._t0

    def receive(self, data: bytes, now_ms: int) -> None:
        ms = self._ms(now_ms)
        for command in feed_frames(self._end, self._splitter, data, ms, now_ms, self.on_frame):
            self._apply(command)

    def _apply(self, command: Command) -> None:
        act = self._act
        if isinstance(command, SetMotors):
            act.motors[0], act.motors[1] = command.left, command.right
        elif isinstance(command, SetServo):
            act.servos[command.port] = command.angle
        elif isinstance(command, SetLeds):
            act.leds = (act.leds & ~command.mask) | (command.values & command.mask)
        elif isinstance(command, LcdText):
            line = act.lcd[command.row]
            end = command.column + len(command.text)
            act.lcd[command.row] = line[: command.column] + command.text + line[end:]
        elif isinstance(command, LcdClear):
            act.lcd = [" " * LCD_COLUMNS] * LCD_ROWS
        elif isinstance(command, EmergencyStop):
            act.motors = [0] * len(act.motors)
        # Release only lifts the hold (BoardEnd); the host must set the motors again.

    def wants_inputs(self, now_ms: int) -> bool:
        end, ms = self._end, now_ms - self._t0
        return end.report_due(ms) or (end.counting and ms >= self._sampler.next_ms)

    def channels_read(self, now_ms: int) -> frozenset[int] | None:
        """The analog channels this tick reads when it reads only for its edge counters (a
        sample, no report due), so the world need not work out the others; None when it
        reads them all. Ask only when ``wants_inputs`` said yes."""
        if self._end.report_due(now_ms - self._t0):
            return None
        return self._counted_channels()

    def _counted_channels(self) -> frozenset[int]:
        end = self._end
        counters, channels = self._counted
        if counters is not end.counters:  # configured anew (or a fresh boot)
            channels = frozenset(ch for counter in end.counters for ch in counter.channels)
            self._counted = (end.counters, channels)
        return channels

    def run_samples(self, now_ms: int, read: SensorRead) -> None:
        """Run the edge-counter samples due before ``now_ms`` (world ms), each at its own
        millisecond on the sensors as ``read`` gives them then, for a caller that ticks the
        board only when something else is due (``samples_run_by_caller``). It must call this
        first thing at every tick: between two ticks nothing reaches the board, so a sample
        run late sees what a tick of its own would have (on v3 a sample falls 2 ms from each
        report; a tick of its own was a wake-up of the whole machine)."""
        end, sampler, t0 = self._end, self._sampler, self._t0
        if not end.counting or sampler.next_ms + t0 >= now_ms:
            return
        channels = self._counted_channels()
        while sampler.next_ms + t0 < now_ms:
            ms = sampler.next_ms
            sampler.sample(end, ms, read(ms + t0, channels))

    def set_inputs(self, analog: Sequence[int], digital: int, dips: int) -> None:
        self._analog = list(analog)
        self._digital = digital
        self._dips = dips

    def tick(self, now_ms: int, tx_backlog: int) -> Tick:
        ms = now_ms - self._t0
        end = self._end
        tripped = end.poll(ms) is not None
        if tripped:
            self._act.motors = [0] * len(self._act.motors)
        if end.counting and ms >= self._sampler.next_ms:  # (sample's own test, without a call)
            self._sampler.sample(end, ms, self._analog)
        if not end.report_due(ms):
            return _TICKS[False, True] if tripped else _IDLE
        if tx_backlog + SensorReport.wire_size(len(end.channels)) > TX_BUFFER:
            # report() clears the flags; the next report must still carry them
            rx_error, stale = end.rx_error, end.stale
            end.report(ms, self._digital, self._dips, self._analog)  # reschedules, not sent
            end.rx_error, end.stale = rx_error, stale
            self.skipped_reports += 1
            return _TICKS[False, tripped]
        end.send_report(ms, self._digital, self._dips, self._analog)
        return _TICKS[True, tripped]

    def take_output(self) -> bytes:
        return self._end.data_to_send()
