"""The clock that drives a Machine over a Transport, real or virtual.

One machinery for both clocks: world time is the event loop's time since the run began; the
runner sleeps until the next thing is due (a board tick, a frame's last byte arriving either
way, a timed fault) and wakes at once when the host writes. Both wire directions are paced at
the baud rate under either clock.

Real time (``clock="realtime"``): an ordinary loop; world time follows the wall clock, and the
wire hands bytes over one at a time, as a UART does.

Lockstep (``clock="lockstep"``): the same, on the virtual-clock loop (vclock.py) that the host
shares, so the host's timers, the watchdog and the wire's byte times all run in simulated time,
deterministically and as fast as the machine allows; frames are delivered whole at the instant
their last byte arrives. A fault case ends the same way as in real time. Run host and emulator
with ``run_virtual`` (or ``run_virtual_in_thread`` from async code).
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..transport import (
    MemoryPort,
    MemoryTransport,
    Port,
    PtyPort,
    PtyTransport,
    Transport,
    TransportClosed,
    memory_pipe,
)
from .emulated_board import EmulatedBoard
from .events import Event, EventLog
from .machine import Machine
from .record import RecordTarget, RunRecorder
from .scenario import Scenario
from .vclock import VirtualEventLoop
from .world import World

__all__ = [
    "Emulator",
    "RunResult",
    "emulate_in_memory",
    "emulate_on",
    "emulate_on_pty",
    "wait_until_open",
]


@dataclass
class RunResult(EventLog):
    world_ms: int
    wall_s: float
    events: list[Event]
    summary: dict[str, Any] = field(default_factory=dict)
    # The board side's audit (audit.py): forged_accepted, applied_twice, max_command_age_ms,
    # max_wire_age_ms, set_motors_applied, estop_latency_ms, faults.
    audit: dict[str, Any] = field(default_factory=dict)

    @property
    def speedup(self) -> float:
        return self.world_ms / 1000.0 / self.wall_s if self.wall_s > 0 else float("inf")


class Emulator:
    """One emulated robot on one transport. ``await run()`` until the host closes its end (an
    in-process pipe given as ``transport``), ``stop()`` is called, or world time reaches
    ``max_ms``. With a ``port`` (PtyPort, MemoryPort) the run outlives the host's connections
    and a pulled cable closes the port."""

    def __init__(
        self,
        scenario: Scenario,
        transport: Transport | None = None,
        *,
        port: Port | None = None,
        board: EmulatedBoard | None = None,
        record: RecordTarget | None = None,
    ) -> None:
        if transport is None and port is None:
            raise ValueError("give a transport or a port (PtyPort, MemoryPort)")
        self.scenario = scenario
        self.port = port
        self.transport: Transport | None = transport
        self.recorder = RunRecorder(record, scenario) if record is not None else None
        # Byte by byte only where a host in another process reads a real device in real time.
        whole_frames = scenario.clock == "lockstep" or not isinstance(port, PtyPort)
        self.machine = Machine(
            scenario, whole_frames=whole_frames, board=board, recorder=self.recorder
        )
        self.machine.on_cable = self._on_cable
        if isinstance(port, MemoryPort):
            port.on_reopen = self._attach
        self.origin_s = 0.0  # the loop's time at world 0 (the host shares it in process)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stopped = False
        self._limit = 1 << 62
        self._done: asyncio.Future[None] | None = None
        self._timer: asyncio.TimerHandle | None = None
        self._reader: asyncio.Task[None] | None = None
        self.result: RunResult | None = None

    @property
    def world(self) -> World:
        return self.machine.world

    @property
    def events(self) -> list[Event]:
        return self.machine.world.events

    def world_ms(self, loop_time: float) -> float:
        """World time (ms) of a loop time: for a host in process stamping its decisions."""
        return (loop_time - self.origin_s) * 1000.0

    def stop(self) -> None:
        """End the run (at once: the clock is woken)."""
        self._stopped = True
        self._wake_up()

    async def run(self, max_ms: int | None = None) -> RunResult:
        loop = asyncio.get_running_loop()
        if self.scenario.clock == "lockstep" and not isinstance(loop, VirtualEventLoop):
            raise RuntimeError(
                "lockstep runs on the virtual clock: run the host and the emulator on one "
                "VirtualEventLoop (emulator.run_virtual / run_virtual_in_thread)"
            )
        self._loop = loop
        if self.transport is None and self.port is not None:
            self.transport = self.port.open()
        started = time.perf_counter()
        try:
            await self._run(loop, max_ms)
        finally:
            if self._reader is not None:
                self._reader.cancel()
            if self.port is not None:
                self.port.close()  # the host's reads now fail, as when the board goes away
            elif self.transport is not None:
                self.transport.close()  # likewise: a host waiting for a report must not hang
            wall = time.perf_counter() - started
            self.machine.close()
            summary = self.machine.summary()
            summary["wall_s"] = round(wall, 4)
            if self.recorder:
                self.recorder.close(self.machine.now, summary)
        m = self.machine
        self.result = RunResult(m.now, wall, list(self.events), summary, m.audit_summary())
        return self.result

    async def _run(self, loop: asyncio.AbstractEventLoop, max_ms: int | None) -> None:
        m = self.machine
        self.origin_s = loop.time()
        self._limit = max_ms if max_ms is not None else 1 << 62
        self._done = loop.create_future()
        m.start()
        if self.transport is not None:
            self._start_reader(self.transport)
        self._tick()
        try:
            await self._done
        finally:
            if self._timer is not None:
                self._timer.cancel()
            m.sync_world()

    # --- time ------------------------------------------------------------------------------
    # The clock is a timer callback, not a task: one loop iteration per wake-up.

    def _loop_ms(self) -> float:
        assert self._loop is not None
        return (self._loop.time() - self.origin_s) * 1000.0

    def _tick(self) -> None:
        """Catch the machine up with the loop's present, hand the host what arrived, and sleep
        until the next thing is due."""
        self._timer = None
        m = self.machine
        done = self._done
        if done is None or done.done():
            return
        if not self._stopped:
            m.run_until(min(int(self._loop_ms() + 1e-6), self._limit))
            self._flush()
        if self._stopped or m.now >= self._limit:
            done.set_result(None)
            return
        self._schedule()

    def _schedule(self) -> None:
        loop = self._loop
        assert loop is not None
        when = self.origin_s + min(self.machine.next_due(), self._limit) / 1000.0
        if self.machine.held:  # world time lags the loop's: look again in a ms, not at once
            when = max(when, loop.time() + 0.001)
        timer = self._timer
        if timer is not None:
            if timer.when() == when:
                return
            timer.cancel()
        self._timer = loop.call_at(when, self._tick)

    def _wake_up(self) -> None:
        """Run the clock now (safe from another thread: stop() may come from one)."""
        loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self._tick)

    # --- bytes -----------------------------------------------------------------------------

    def _flush(self) -> None:
        m = self.machine
        if not m.host_out:
            return
        data = m.take_host_bytes()
        if self.transport is not None and not self.transport.closed:
            with contextlib.suppress(TransportClosed):  # the host went away mid-run
                self.transport.write(data)

    def _start_reader(self, transport: Transport) -> None:
        assert self._loop is not None
        if self._reader is not None:
            self._reader.cancel()
        if isinstance(transport, PtyTransport | MemoryTransport):
            transport.on_peer_discard = self._host_discarded
        self._reader = self._loop.create_task(self._read_loop(transport))

    def _attach(self, transport: Transport) -> None:
        """A new transport on the same cable (the host reopened a MemoryPort)."""
        self.transport = transport
        if self._loop is not None:
            self._start_reader(transport)

    async def _read_loop(self, transport: Transport) -> None:
        m = self.machine
        while True:
            try:
                data = await transport.read()
            except TransportClosed:
                if m.cable_in and self.port is None:
                    self.stop()  # the host closed an in-process pipe: the run ends
                return
            loop_ms = self._loop_ms()
            m.run_until(min(int(loop_ms + 1e-6), self._limit))
            m.from_host(data, loop_ms)
            if self._done is not None and not self._done.done():
                self._schedule()  # the next frame to the board may be due before the timer

    def _host_discarded(self) -> None:
        """The host discarded its output: the wire loses what it had not carried by now."""
        m = self.machine
        loop_ms = self._loop_ms()
        m.run_until(min(int(loop_ms + 1e-6), self._limit))
        m.host_discarded(loop_ms)
        self._flush()
        if self._done is not None and not self._done.done():
            self._schedule()

    def _on_cable(self, plugged: bool) -> None:
        if self.port is None:
            return  # an in-process pipe has no cable to pull: the machine drops the bytes
        if plugged:
            self._attach(self.port.open())
        else:
            if self._reader is not None:
                self._reader.cancel()
                self._reader = None
            self.port.close()
            self.transport = None


def emulate_in_memory(
    scenario: Scenario, *, record: RecordTarget | None = None, board: EmulatedBoard | None = None
) -> tuple[Transport, Emulator]:
    """An emulator on an in-process pipe: returns (the host's end, the emulator)."""
    host, board_end = memory_pipe()
    return host, Emulator(scenario, board_end, board=board, record=record)


async def wait_until_open(port: Port, run: asyncio.Task[RunResult]) -> None:
    """Return once ``run`` has opened ``port``; raise what stopped the run if it ended first."""
    while not port.is_open:
        if run.done():
            await run
            raise RuntimeError("the emulator ended before it opened its port")
        await asyncio.sleep(0.005)


@contextlib.asynccontextmanager
async def emulate_on(
    port: Port,
    scenario: Scenario,
    *,
    record: RecordTarget | None = None,
    max_ms: int | None = None,
) -> AsyncIterator[Emulator]:
    """An emulator running behind ``port`` for the block. On exit it is stopped, the port
    closed and its link removed; ``emulator.result`` then holds the run."""
    emulator = Emulator(scenario, port=port, record=record)
    run = asyncio.create_task(emulator.run(max_ms=max_ms))
    await wait_until_open(port, run)
    try:
        yield emulator
    finally:
        emulator.stop()
        await run
        port.close()
        port.remove_link()


def emulate_on_pty(
    scenario: Scenario,
    *,
    link: str | Path | None = None,
    record: RecordTarget | None = None,
    max_ms: int | None = None,
) -> contextlib.AbstractAsyncContextManager[Emulator]:
    """An emulator behind a pty for the block: open ``emulator.port.path`` with pyserial as a
    real port (``link``: a stable symlink to it)."""
    return emulate_on(PtyPort(link), scenario, record=record, max_ms=max_ms)
