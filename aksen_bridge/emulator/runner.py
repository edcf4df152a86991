"""The two clocks that drive a Machine over a Transport.

Real time: world time follows the wall clock; bytes are paced at the baud rate both ways.

Lockstep (deterministic, as fast as the machine allows), THE LOCKSTEP RULE:
1. Before the report stream is configured, time stands still: every host frame is applied at
   the same instant and answered at once (time moves only while a delay fault holds bytes).
2. Once it streams, after each sensor report the world does not advance until the host has
   answered: every frame up to and including the next SetMotors or Ping frame with a new
   sequence number (a retransmission does not end the turn). Those frames are
   applied at that same board instant; then the world advances by one report period, physics
   in substeps.
3. A report that did not reach the host intact (fault hooks, cable out) is not waited for.
   A host silent for ``Scenario.host_timeout_s`` of wall time is a host_stall event, and the
   world moves on.
Under lockstep the wire takes no time: frames are applied at report instants.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..protocol import CobsError, HostType, cobs_decode
from ..transport import Transport, TransportClosed, memory_pipe
from .board import Board
from .events import Event, EventKind, EventLog
from .machine import Machine
from .pty import PtyPort
from .record import RunRecorder
from .scenario import Scenario
from .world import World

__all__ = ["Emulator", "RunResult", "emulate_in_memory", "emulate_on_pty"]

_ANSWER_TYPES = frozenset((HostType.SET_MOTORS.value, HostType.PING.value))
_REALTIME_TICK_S = 0.001


@dataclass
class RunResult(EventLog):
    world_ms: int
    wall_s: float
    events: list[Event]
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def speedup(self) -> float:
        return self.world_ms / 1000.0 / self.wall_s if self.wall_s > 0 else float("inf")


class Emulator:
    """One emulated robot on one transport. ``await run()`` until the host closes its end,
    ``stop()`` is called, or world time reaches ``max_ms``."""

    def __init__(
        self,
        scenario: Scenario,
        transport: Transport | None = None,
        *,
        port: PtyPort | None = None,
        board: Board | None = None,
        record: str | Path | None = None,
    ) -> None:
        if transport is None and port is None:
            raise ValueError("give a transport or a PtyPort")
        self.scenario = scenario
        self.port = port
        self.transport: Transport | None = transport
        self.recorder = RunRecorder(record, scenario) if record is not None else None
        realtime = scenario.clock == "realtime"
        self.machine = Machine(scenario, paced=realtime, board=board, recorder=self.recorder)
        self.machine.on_cable = self._on_cable
        self._stopped = False
        self._pending = bytearray()  # host bytes read but not yet applied (lockstep)
        self._scanned = 0
        self._answer_seq: int | None = None  # sequence number of the host's last answer
        self._main_task: asyncio.Task[Any] | None = None
        self._reading = False  # a lockstep read is pending (stop() may wake it)
        self._stop_cancel = False
        self._reader: asyncio.Task[None] | None = None
        self._waiting_since: float | None = None  # lockstep: when the answer wait began
        self._stall_fired = False
        self.result: RunResult | None = None

    @property
    def world(self) -> World:
        return self.machine.world

    @property
    def events(self) -> list[Event]:
        return self.machine.world.events

    def stop(self) -> None:
        """End the run. A lockstep run blocked on a read of a pty (whose host may never
        close its end) is woken: its read is cancelled and ends the run."""
        self._stopped = True
        task = self._main_task
        if self._reading and task is not None and not task.done():
            self._stop_cancel = True
            task.cancel()

    async def run(self, max_ms: int | None = None) -> RunResult:
        self._main_task = asyncio.current_task()
        opened = self.transport is None and self.port is not None
        if self.port is not None and opened:
            self.transport = self.port.open()
        started = time.perf_counter()
        try:
            if self.scenario.clock == "realtime":
                await self._run_realtime(max_ms)
            else:
                await self._run_lockstep(max_ms)
        finally:
            if self._reader is not None:
                self._reader.cancel()
            if opened and self.port is not None:
                self.port.close()  # the host's reads now fail, as when the board goes away
            wall = time.perf_counter() - started
            self.machine.close()
            summary = self.machine.summary()
            summary["wall_s"] = round(wall, 4)
            if self.recorder:
                self.recorder.close(self.machine.now, summary)
        self.result = RunResult(self.machine.now, wall, list(self.events), summary)
        return self.result

    # --- output ----------------------------------------------------------------------------

    def _flush(self) -> None:
        m = self.machine
        if not m.host_out:
            return
        data = m.take_host_bytes()
        if self.transport is not None and not self.transport.closed:
            with contextlib.suppress(TransportClosed):  # the host went away mid-run
                self.transport.write(data)

    def _on_cable(self, plugged: bool) -> None:
        if self.port is None:
            return  # an in-process pipe has no cable to pull: the machine drops the bytes
        if plugged:
            self.transport = self.port.open()
            if self.scenario.clock == "realtime":
                self._reader = asyncio.get_running_loop().create_task(self._read_loop())
        else:
            self.port.close()

    # --- lockstep --------------------------------------------------------------------------

    async def _run_lockstep(self, max_ms: int | None) -> None:
        main = asyncio.current_task()
        assert main is not None
        monitor = asyncio.get_running_loop().create_task(self._stall_monitor(main))
        try:
            await self._lockstep(max_ms)
        finally:
            monitor.cancel()

    async def _stall_monitor(self, main: asyncio.Task[Any]) -> None:
        """Ends an answer wait that has lasted host_timeout_s. One task for the whole run,
        because asyncio.timeout around every wait costs more than a period's physics."""
        limit = self.scenario.host_timeout_s
        while True:
            await asyncio.sleep(limit / 4)
            since = self._waiting_since
            if since is not None and time.monotonic() - since >= limit:
                self._stall_fired = True
                main.cancel()  # caught in _wait_answer_bytes, which un-cancels the task

    async def _lockstep(self, max_ms: int | None) -> None:
        m = self.machine
        m.start()
        while not self._stopped and (max_ms is None or m.now < max_ms):
            if m.service():
                self._flush()
                answer = await self._answer()
                if answer is None:
                    return
                m.from_host(answer)
                m.service()
            self._flush()
            if m.board.next_report_in(m.now) is not None or m.wire_busy:
                m.advance(max_ms)
                continue
            # Not streaming: time stands still until the host writes.
            if not self._pending:
                chunk = await self._read()
                if chunk is None:
                    return
                self._pending += chunk
            m.from_host(self._take_pending())

    def _take_pending(self) -> bytes:
        data = bytes(self._pending)
        self._pending.clear()
        self._scanned = 0
        return data

    async def _read(self) -> bytes | None:
        transport = self.transport
        if transport is None:
            return None
        self._reading = True
        try:
            return await transport.read()
        except TransportClosed:
            return None
        except asyncio.CancelledError:
            task = asyncio.current_task()
            if self._stop_cancel and task is not None and task.uncancel() == 0:
                self._stop_cancel = False
                return None  # stop() woke us: the run ends
            raise
        finally:
            self._reading = False

    async def _wait_answer_bytes(self) -> bytes | None:
        """A read that the stall monitor may end with TimeoutError."""
        self._waiting_since = time.monotonic()
        try:
            return await self._read()
        except asyncio.CancelledError:
            task = asyncio.current_task()
            if self._stall_fired and task is not None and task.uncancel() == 0:
                raise TimeoutError from None
            raise
        finally:
            self._waiting_since = None
            self._stall_fired = False

    def _split_answer(self) -> bytes | None:
        """The pending bytes up to the end of the host's answer, if it is complete.

        The answer is the next SetMotors or Ping frame with a sequence number the host has not
        used for an answer before. A retransmission repeats an old number: it is applied with
        the answer but does not end the turn, or every resend would push the host's real
        answers one report later each. The host's bytes are read as it sent them, before any
        fault touches them, so every frame decodes."""
        buf = self._pending
        start = self._scanned
        while True:
            end = buf.find(0, start)
            if end < 0:
                self._scanned = start
                return None
            if (
                end - start >= 2
                and buf[start + 1] in _ANSWER_TYPES
                and self._is_new(bytes(buf[start:end]))
            ):
                out = bytes(buf[: end + 1])
                del buf[: end + 1]
                self._scanned = 0
                return out
            start = end + 1

    def _is_new(self, encoded: bytes) -> bool:
        try:
            seq = cobs_decode(encoded)[1]
        except (CobsError, IndexError):
            return True  # not a frame we can read: let it end the turn rather than hang
        last = self._answer_seq
        if last is not None and not 0 < (seq - last) % 256 < 128:
            return False
        self._answer_seq = seq
        return True

    async def _answer(self) -> bytes | None:
        """Wait for the host's answer to a report; None when the host has gone."""
        while True:
            got = self._split_answer()
            if got is not None:
                return got
            try:
                chunk = await self._wait_answer_bytes()
            except TimeoutError:
                m = self.machine
                m.world.note(EventKind.HOST_STALL, m.now, -1, "no answer to a report")
                return self._take_pending()
            if chunk is None:
                return None
            self._pending += chunk

    # --- real time -------------------------------------------------------------------------

    async def _read_loop(self) -> None:
        transport = self.transport
        while transport is not None:
            try:
                data = await transport.read()
            except TransportClosed:
                if self.machine.cable_in and self.port is None:
                    self._stopped = True  # the host closed an in-process pipe: the run ends
                return
            self.machine.from_host(data)

    async def _run_realtime(self, max_ms: int | None) -> None:
        m = self.machine
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        m.start()
        self._reader = loop.create_task(self._read_loop())
        while not self._stopped and (max_ms is None or m.now < max_ms):
            target = int((loop.time() - t0) * 1000.0)
            if max_ms is not None:
                target = min(target, max_ms)
            while m.now < target:
                m.service()
                m.step(min(m.step_size(), target - m.now))
            m.service()
            self._flush()
            await asyncio.sleep(_REALTIME_TICK_S)


def emulate_in_memory(
    scenario: Scenario, *, record: str | Path | None = None, board: Board | None = None
) -> tuple[Transport, Emulator]:
    """An emulator on an in-process pipe: returns (the host's end, the emulator)."""
    host, board_end = memory_pipe()
    return host, Emulator(scenario, board_end, board=board, record=record)


async def wait_until_open(port: PtyPort, run: asyncio.Task[RunResult]) -> None:
    """Return once ``run`` has opened ``port``; raise what stopped the run if it ended first."""
    while not port.is_open:
        if run.done():
            await run
            raise RuntimeError("the emulator ended before it opened its pty")
        await asyncio.sleep(0.005)


@contextlib.asynccontextmanager
async def emulate_on_pty(
    scenario: Scenario,
    *,
    link: str | Path | None = None,
    record: str | Path | None = None,
    max_ms: int | None = None,
) -> AsyncIterator[Emulator]:
    """An emulator running behind a pty for the block: open ``emulator.port.path`` with
    pyserial as a real port. On exit it is stopped, the pty closed and the link removed;
    ``emulator.result`` then holds the run."""
    port = PtyPort(link)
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
