"""HostEnd against BoardEnd over a simulated serial line, on a fake clock: no sleeps, no I/O.

Each direction carries bytes one after another at 10 bits a byte (or instantly without a baud
rate), with optional random byte damage (dropped bytes and flipped bits, by the emulator's
seeded ByteFaultInjector). The board runs its main
loop every millisecond; the host is polled only when bytes arrive, when the test acts, or at
its own ``next_deadline()``, as the asyncio driver does, so a wrong deadline shows as a stall.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from ..emulator import ByteFaults
from ..emulator.faults import ByteFaultInjector
from ..protocol import (
    BoardEnd,
    BoardInfo,
    Command,
    ConfigureReports,
    EmergencyStop,
    SetMotors,
)
from ..protocol.host import CommandAcked, HostEnd, HostEvent, HostSettings
from .faults import patch_version

__all__ = ["FakeClockBoard", "FakeClockSim", "Line", "acked", "connected"]


@dataclass
class Line:
    baudrate: int | None = 9600
    damage: float = 0.0  # probability per byte of being damaged: half dropped, half a bit flipped
    rng: random.Random = field(default_factory=lambda: random.Random(1))
    cut: bool = False  # nothing gets through (the cable is out)
    _busy_until: float = 0.0
    _bytes: deque[tuple[float, int]] = field(default_factory=deque)
    _faults: ByteFaultInjector = field(init=False)

    def __post_init__(self) -> None:
        half = self.damage / 2
        self._faults = ByteFaultInjector(ByteFaults(drop=half, corrupt=half), self.rng)

    def send(self, data: bytes, now: float) -> None:
        if self.cut:
            return
        byte_s = 10 / self.baudrate if self.baudrate else 0.0
        t = max(now, self._busy_until)
        for _, piece in self._faults.apply(data):
            for byte in piece:
                t += byte_s
                self._bytes.append((t, byte))
        self._busy_until = t

    def discard(self, now: float, fifo: int = 0) -> int:
        """The sender discarded its output: the byte on the line and ``fifo`` more still
        arrive, the rest never does. Returns how many bytes were dropped."""
        byte_s = 10 / self.baudrate if self.baudrate else 0.0
        started = sum(1 for t, _ in self._bytes if t - byte_s < now - 1e-12)  # a prefix
        kept = list(self._bytes)[: started + fifo]
        dropped = len(self._bytes) - len(kept)
        self._bytes = deque(kept)
        self._busy_until = kept[-1][0] if kept else min(self._busy_until, now)
        return dropped

    def arrived(self, now: float) -> bytes:
        out = bytearray()
        while self._bytes and self._bytes[0][0] <= now + 1e-12:
            out.append(self._bytes.popleft()[1])
        return bytes(out)

    @property
    def backlog_s(self) -> float:
        return self._bytes[-1][0] if self._bytes else 0.0


@dataclass
class FakeClockBoard:
    """BoardEnd with motors, a clock that may restart (reset) and a record of what it applied."""

    end: BoardEnd
    t0: float = 0.0  # host time of the board's boot: board ms = (now - t0) * 1000
    motors: tuple[int, int] = (0, 0)
    applied: list[tuple[float, Command]] = field(default_factory=list)
    mute: bool = False
    version_patch: int | None = None

    def ms(self, now: float) -> int:
        return round((now - self.t0) * 1000)


class FakeClockSim:
    """A HostEnd and a FakeClockBoard joined by two Lines, advanced in steps of the board's loop."""

    def __init__(
        self,
        settings: HostSettings | None = None,
        *,
        baudrate: int | None = 9600,
        damage: float = 0.0,
        seed: int = 1,
        info: BoardInfo | None = None,
        boot_id: int = 0x1234,
        board_period_ms: float = 0.001,
    ) -> None:
        rng = random.Random(seed)
        self.settings = settings or HostSettings(baudrate=baudrate)
        self.host = HostEnd(self.settings)
        self.up = Line(baudrate, damage, random.Random(rng.random()))  # host -> board
        self.down = Line(baudrate, damage, random.Random(rng.random()))  # board -> host
        self.info = info or BoardInfo()
        self.board = FakeClockBoard(BoardEnd(self.info, boot_id))
        self.now = 0.0
        self.events: list[tuple[float, HostEvent]] = []
        self.step_s = board_period_ms
        self.on_event: Callable[[FakeClockSim, HostEvent], None] | None = None
        self.polls = 0
        self.honour_discards = True  # False: a driver that never discards (a planted fault)
        self.host_fifo = 0  # bytes the host's UART still sends after a discard
        self.discarded = 0
        self.board.end.boot()

    # --- actions -------------------------------------------------------------------------

    def connect(self) -> None:
        self.host.connect(self.now, self.settings.baudrate)
        self._host_turn()

    def submit(self, command: Command) -> object:
        handle = self.host.submit(command, self.now)
        self._host_turn()
        return handle

    def estop(self) -> object:
        handle = self.host.estop(self.now)
        self._host_turn()
        return handle

    def release(self) -> object:
        handle = self.host.release(self.now)
        self._host_turn()
        return handle

    def reset_board(self, boot_id: int) -> None:
        self.board.end = BoardEnd(self.info, boot_id)
        self.board.t0 = self.now
        self.board.motors = (0, 0)
        self.board.end.boot()

    # --- time ----------------------------------------------------------------------------

    def run(self, seconds: float, until: Callable[[], bool] | None = None) -> None:
        end = self.now + seconds
        while self.now < end - 1e-12:
            self.now = round(self.now + self.step_s, 9)
            self._board_turn()
            data = self.down.arrived(self.now)
            deadline = self.host.next_deadline()
            if data:
                self._record(self.host.receive(data, self.now))
                self._host_turn()
            elif deadline is not None and deadline <= self.now + 1e-9:
                self._host_turn()
            if until is not None and until():
                return

    def _host_turn(self) -> None:
        self.polls += 1
        out = self.host.poll(self.now)
        if self.host.take_discard() and self.honour_discards:
            self.discarded += self.up.discard(self.now, self.host_fifo)
        if out:
            self.up.send(out, self.now)
        self._record(self.host.events())

    def _record(self, events: list[HostEvent]) -> None:
        for event in events:
            self.events.append((self.now, event))
            if self.on_event is not None:
                self.on_event(self, event)

    def _board_turn(self) -> None:
        b = self.board
        ms = b.ms(self.now)
        data = self.up.arrived(self.now)
        if data:
            for command in b.end.receive_data(data, ms):
                b.applied.append((self.now, command))
                if isinstance(command, SetMotors):
                    b.motors = (command.left, command.right)
                elif isinstance(command, EmergencyStop):
                    b.motors = (0, 0)
        if b.end.poll(ms) is not None:
            b.motors = (0, 0)
        if b.end.report_due(ms):
            b.end.send_report(ms, 0, 0, [i * 10 for i in range(16)])
        out = b.end.data_to_send()
        if out and not b.mute:
            if b.version_patch is not None:
                out = patch_version(out, b.version_patch)
            self.down.send(out, self.now)

    # --- looking -------------------------------------------------------------------------

    def of(self, kind: type) -> list[tuple[float, object]]:
        return [(t, e) for t, e in self.events if isinstance(e, kind)]

    def applied(self, kind: type) -> list[tuple[float, Command]]:
        return [(t, c) for t, c in self.board.applied if isinstance(c, kind)]


def connected(sim: FakeClockSim, period_ms: int = 0) -> FakeClockSim:
    """``sim`` after its handshake (and, with ``period_ms``, with reports configured)."""
    sim.connect()
    sim.run(1.0, until=lambda: sim.host.connected and sim.host.waiting + sim.host.in_flight == 0)
    assert sim.host.connected
    if period_ms:
        sim.submit(ConfigureReports(period_ms, (0, 2, 4, 6, 8, 10)))
        sim.run(0.2)
    return sim


def acked(sim: FakeClockSim, handle: object) -> bool:
    return any(isinstance(e, CommandAcked) and e.handle is handle for _, e in sim.events)
