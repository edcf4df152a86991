"""The C stub as the world's board: its host build in lockstep (``HostBuildEmulatedBoard``) and
its uCsim build in real time (``UcsimEmulatedBoard``), both behind the emulator's EmulatedBoard
interface (emulated_board.py).

HostBuildEmulatedBoard: the world writes the host's bytes into the C board's UART (a socket) and,
at each tick, sends the sensor values and ``T <board ms>`` over the side channel: one pass of the
C main loop (all UART bytes so far, the watchdog, a due report). The pass's UART output goes on to
the host, its actuator events become ``Actuators``. The bytes and the actuators the world sees are
the C board's.

The side channel does not tell when the C board will next report or when its watchdog will trip,
and the clocks need both before the tick (``next_tick_in``; ``wants_inputs``
decides whether the world samples its noisy sensors, which must happen exactly when the board
reads them, or a run's noise stream shifts). So HostBuildEmulatedBoard keeps a reference
``BoardEnd`` fed the same bytes at the same board times as a schedule, and checks every pass
against it: output bytes that differ are a ``Divergence`` (kept in ``divergences``, never hidden),
not a failure of the run.
"""

from __future__ import annotations

import random
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Self

from ..firmware import (
    ActuatorEvent,
    HostBuildProcess,
    LcdClearEvent,
    LcdTextEvent,
    LedEvent,
    MotorsEvent,
    ServoEvent,
    UcsimProcess,
    build,
    drain_socket,
)
from ..protocol import (
    LCD_COLUMNS,
    LCD_ROWS,
    BoardEnd,
    BoardInfo,
    Direction,
    FrameDecoder,
    FrameSplitter,
    SensorReport,
)
from .emulated_board import (
    MAX_RAW_RUN,
    Actuators,
    CounterSampler,
    FrameListener,
    Tick,
    feed_frames,
    new_boot_id,
)

__all__ = ["Divergence", "HostBuildEmulatedBoard", "UcsimEmulatedBoard"]

# How far the world may run ahead of the uCsim board's clock (ms): its clock lines come every 16.
_HOLD_SLACK_MS = 20
# A board clock that has not moved for this long (wall s) no longer holds the world: a
# simulation that stopped must show as a dead board, not freeze the run.
_FROZEN_CLOCK_S = 2.0


@dataclass(frozen=True, slots=True)
class Divergence:
    """A C main-loop pass whose UART output is not what the protocol (BoardEnd) sends."""

    board_ms: int
    world_ms: int
    expected: bytes  # BoardEnd's output for the same bytes in at the same board time
    got: bytes  # the C board's
    what: str = "uart"  # or "watchdog": BoardEnd tripped, the C board did not stop the motors


def _apply(act: Actuators, events: Sequence[ActuatorEvent]) -> None:
    """The C board's actuator events into the world's view of its actuators."""
    for e in events:
        if isinstance(e, MotorsEvent):
            act.motors[0], act.motors[1] = e.left, e.right
        elif isinstance(e, ServoEvent):
            if e.port < len(act.servos):
                act.servos[e.port] = e.angle
        elif isinstance(e, LedEvent):
            act.leds = act.leds | 1 << e.n if e.on else act.leds & ~(1 << e.n)
        elif isinstance(e, LcdTextEvent):
            line = act.lcd[e.row]
            act.lcd[e.row] = line[: e.column] + e.text + line[e.column + len(e.text) :]
        elif isinstance(e, LcdClearEvent):
            act.lcd = [" " * LCD_COLUMNS] * LCD_ROWS


class _Owned:
    """Close on context exit; a board the emulator made from a Scenario is closed by it."""

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class HostBuildEmulatedBoard(_Owned):
    """The host build (firmware_stub/build/host/aksen-host) in lockstep as the world's board.

    Board time is set by the world at every tick (board ms = world ms since power-on), so it
    works under both emulator clocks: in lockstep the run is deterministic, in real time world
    time follows the wall clock and the C clock follows world time.
    """

    def __init__(
        self,
        rng: random.Random,
        *,
        executable: Path | None = None,
        info: BoardInfo | None = None,
        step_timeout_s: float = 5.0,
    ) -> None:
        self._rng = rng
        self._exe = executable
        self._info = info or BoardInfo()
        self._timeout = step_timeout_s
        self._host: HostBuildProcess | None = None
        self._ref = BoardEnd(self._info, 0)
        self._act = Actuators()
        self._t0 = 0
        self._analog: list[int] = [0] * 16
        self._digital = 0
        self._dips = 0
        self._sent: tuple[tuple[int, ...], int, int] | None = None  # inputs the C board holds
        self._rx = bytearray()  # host bytes received since the last pass
        self._out = bytearray()
        self._splitter = FrameSplitter(MAX_RAW_RUN)
        self._sampler = CounterSampler()
        self.divergences: list[Divergence] = []
        self.passes = 0
        # The machine's audit. What the C board accepts is judged by the reference, which
        # takes the same bytes at the same board times (a difference would be a divergence).
        self.on_frame: FrameListener | None = None

    # --- EmulatedBoard ------------------------------------------------------------------------

    @property
    def boot_id(self) -> int:
        return self._ref.boot_id

    @property
    def actuators(self) -> Actuators:
        return self._act

    def next_tick_in(self, now_ms: int) -> int:
        ref, ms = self._ref, now_ms - self._t0
        due = ref.next_due_ms()
        deadlines = [d for d in (due, self._sampler.next_at(ref)) if d is not None]
        return max(min(deadlines, default=ms + (1 << 30)) - ms, 0)

    def power_on(self, now_ms: int) -> None:
        # A new process is a cold boot: RAM cleared, the clock back at 0, a fresh boot id drawn
        # as the Python board draws it, so the same scenario gives the same Identify.
        self.close()
        if self._exe is None:
            self._exe = build("host") / "aksen-host"  # once: make is not free on every reset
        boot_id = new_boot_id(self._rng, self._ref.boot_id)
        host = HostBuildProcess(lockstep=True, boot_id=boot_id, uart="socket", executable=self._exe)
        self._host = host.start()
        self._t0 = now_ms
        self._ref = BoardEnd(self._info, boot_id)
        self._ref.boot()
        self._rx.clear()
        self._splitter.clear()
        self._sent = None
        self._sampler = CounterSampler()
        state = host.state(self._timeout)  # a barrier: the boot output has been written
        self._act = Actuators(
            motors=list(state.motors), servos=[state.servo], leds=state.leds, lcd=list(state.lcd)
        )
        _apply(self._act, host.events())
        self._check(0, now_ms, self._ref.data_to_send(), self._take_uart())

    def receive(self, data: bytes, now_ms: int) -> None:
        # The C board takes UART bytes in its next main-loop pass, which the machine runs at
        # this same instant (tick); the reference takes them now, so wants_inputs sees a
        # ConfigureReports that makes a report due at this tick.
        self._rx += data
        feed_frames(self._ref, self._splitter, data, now_ms - self._t0, now_ms, self.on_frame)

    def wants_inputs(self, now_ms: int) -> bool:
        ref, ms = self._ref, now_ms - self._t0
        return ref.report_due(ms) or self._sampler.due(ref, ms)

    def set_inputs(self, analog: Sequence[int], digital: int, dips: int) -> None:
        self._analog = list(analog)
        self._digital = digital
        self._dips = dips

    def tick(self, now_ms: int, tx_backlog: int) -> Tick:
        # tx_backlog is not used: the host build's UART is a socket, which takes every byte,
        # so the C board never skips a report (the paced wire holds any backlog instead).
        host = self._running()
        ms = now_ms - self._t0
        ref = self._ref
        tripped = ref.poll(ms) is not None
        # The C pass below samples the same inputs (core_count), as on every pass.
        self._sampler.sample(ref, ms, self._analog)
        due = ref.report_due(ms)
        if due:
            ref.send_report(ms, self._digital, self._dips, self._analog)
        inputs = (tuple(self._analog[:16]), self._digital, self._dips)
        if inputs != self._sent:
            host.set_analog(inputs[0])
            host.set_digital(inputs[1])
            host.set_dips(inputs[2])
            self._sent = inputs
        if self._rx:
            assert host.uart is not None
            host.uart.sendall(bytes(self._rx))
            self._rx.clear()
        events = host.step(ms, self._timeout)
        self.passes += 1
        _apply(self._act, events)
        got = self._take_uart()
        expected = ref.data_to_send()
        reported = due
        if got != expected:
            self._check(ms, now_ms, expected, got)
            reported = any(
                isinstance(m, SensorReport) for m in FrameDecoder(Direction.BOARD_TO_HOST).feed(got)
            )
        stopped = tripped and MotorsEvent(0, 0) in events
        if tripped and not stopped:
            self.divergences.append(Divergence(ms, now_ms, b"", b"", "watchdog"))
        return Tick(reported, stopped, bool(events))

    def take_output(self) -> bytes:
        out = bytes(self._out)
        self._out.clear()
        return out

    # --- life cycle ----------------------------------------------------------------------

    def close(self) -> None:
        if self._host is not None:
            self._host.close()
            self._host = None

    @property
    def running(self) -> bool:
        return self._host is not None and self._host.running

    # --- internals -----------------------------------------------------------------------

    def _running(self) -> HostBuildProcess:
        if self._host is None:
            raise RuntimeError("the C board is off; the machine powers it on")
        return self._host

    def _take_uart(self) -> bytes:
        host = self._running()
        assert host.uart is not None
        got = drain_socket(host.uart)
        self._out += got
        return got

    def _check(self, board_ms: int, world_ms: int, expected: bytes, got: bytes) -> None:
        if got != expected:
            self.divergences.append(Divergence(board_ms, world_ms, expected, got))


class UcsimEmulatedBoard(_Owned):
    """The uCsim build in s51 as the world's board, in real time only: s51 runs its own clock
    (about real time, faster in bursts), which the world can neither set nor step. The world
    sends changed sensor values at every tick through the simulator interface (the newest once
    the firmware has read the last), and learns the board's state from what it sends: the
    reports (the watchdog hold) and the actuator events. It cannot predict the next report, so
    ``next_tick_in`` is 1 and the world ticks it every substep. Every tick also paces s51
    (UcsimProcess.pace): its clock, and so its UART, keeps to the wall clock."""

    # s51 clocks the 8051's UART itself (9600 baud from timer 1), on its own clock held to the
    # wall clock: the machine does not pace the wire again (machine.py).
    paces_uart = True

    def __init__(self, rng: random.Random, *, image: Path | None = None) -> None:
        self._rng = rng
        self._image = image
        self._sim: UcsimProcess | None = None
        self._boot_id = 0
        self._act = Actuators()
        self._out = bytearray()
        self._sniff = FrameDecoder(Direction.BOARD_TO_HOST)
        self._hold = False
        self._live = False  # the program runs: its boot output has come
        self._held = bytearray()  # host bytes that came before that
        self.reports = 0
        # How s51's clock kept to the world's: the wall time pace held it stopped, and the most
        # the world had to wait for it (all power-ons together).
        self.paused_s = 0.0
        self.max_lag_ms = 0
        self._offset: int | None = None  # world ms - board ms, from the first "T" of a boot
        self._clock_seen = (-1, 0.0)  # the board ms last seen, and the wall time it changed

    @property
    def boot_id(self) -> int:
        return self._boot_id

    @property
    def actuators(self) -> Actuators:
        return self._act

    def next_tick_in(self, now_ms: int) -> int:
        return 1

    def power_on(self, now_ms: int) -> None:
        self.close()
        if self._image is None:
            self._image = build("ucsim") / "ucsim.ihx"
        self._boot_id = new_boot_id(self._rng, self._boot_id)
        self._sim = UcsimProcess(boot_id=self._boot_id, image=self._image).start()
        self._act = Actuators(servos=[10])  # POWERUP_SERVO_ANGLE: the claw closed
        self._sniff = FrameDecoder(Direction.BOARD_TO_HOST)
        self._hold = False
        self._live = False
        self._held.clear()
        self._offset = None

    def receive(self, data: bytes, now_ms: int) -> None:
        # s51 takes a while to start and load the image, and bytes that reach its UART before
        # the program runs are lost. That delay is the simulator's, not the board's (the other
        # boards are up at once), so host bytes wait until the board's boot output has come.
        if self._live:
            self._running().write(data)
        else:
            self._held += data

    def wants_inputs(self, now_ms: int) -> bool:
        return True  # the board samples on its own clock: keep its inputs current

    def set_inputs(self, analog: Sequence[int], digital: int, dips: int) -> None:
        # Coalesced by the launcher: with noisy sensors every channel changes every tick.
        self._running().update_inputs(analog, digital, dips)

    def tick(self, now_ms: int, tx_backlog: int) -> Tick:
        sim = self._running()
        got = sim.read_available()
        if sim.board_ms >= 0:
            if self._offset is None:
                self._offset = now_ms - sim.board_ms
            self.max_lag_ms = max(self.max_lag_ms, now_ms - self._offset - sim.board_ms)
        if got and not self._live:
            self._live = True
            if self._held:
                sim.write(bytes(self._held))
                self._held.clear()
        events = sim.events()
        _apply(self._act, events)
        reported = tripped = False
        if got:
            self._out += got
            for message in self._sniff.feed(got):
                if isinstance(message, SensorReport):
                    reported = True
                    self.reports += 1
                    tripped = message.watchdog_hold and not self._hold
                    self._hold = message.watchdog_hold
        return Tick(reported, tripped, bool(events))

    def world_hold_ms(self) -> int | None:
        """The latest world ms the world may run to now: a few ms past the board's clock, so
        that a lagging s51 is waited for. None (no limit) before the board's first clock line
        and once s51 has ended, so that a dead simulator cannot stop the world."""
        sim = self._sim
        if sim is None or self._offset is None or not sim.running:
            return None
        sim.pace()
        now = time.monotonic()
        if sim.board_ms != self._clock_seen[0]:
            self._clock_seen = (sim.board_ms, now)
        elif now - self._clock_seen[1] > _FROZEN_CLOCK_S + sim.paused_for():
            return None
        return self._offset + sim.board_ms + _HOLD_SLACK_MS

    def take_output(self) -> bytes:
        out = bytes(self._out)
        self._out.clear()
        return out

    def close(self) -> None:
        if self._sim is not None:
            self._sim.close()
            self.paused_s += self._sim.paused_s
            self._sim = None

    def _running(self) -> UcsimProcess:
        if self._sim is None:
            raise RuntimeError("the uCsim board is off; the machine powers it on")
        return self._sim
