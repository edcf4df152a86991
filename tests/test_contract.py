"""The contract every board keeps with the host, back to back as python-can tests its buses: the
same cases over every transport (a real pty opened with pyserial, the in-process pipe) and every
board (the Python BoardEnd, the C stub's host build). The host is the real stack: Board API,
Link, HostEnd. A board passes when it handshakes, applies a setpoint, streams reports, applies
and confirms an e-stop, refuses an out-of-range command with a NAK, and stops the motors by its
watchdog once the host falls silent."""

from __future__ import annotations

import asyncio
import contextlib
import socket
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import pytest
from firmware_support import host_build

from aksen_bridge.board import Board
from aksen_bridge.firmware import HostBuildProcess, MotorsEvent, drain_socket
from aksen_bridge.link import CommandRejected, LinkSettings
from aksen_bridge.testing import BoardDouble, PtyBoardDouble
from aksen_bridge.transport import MemoryTransport, Transport, memory_pipe, open_serial

__all__ = ["host_build"]  # the session fixture that builds the C board

SETTINGS = LinkSettings(handshake_timeout_s=3.0, handshake_retry_s=0.05)
TRANSPORTS = ("pty", "memory")
BOARDS = ("python", "c-host")
WATCHDOG_MS = 200


class CuttableTransport:
    """The host's transport with a cuttable transmit wire: while ``cut``, writes vanish (the
    host falls silent) and reads go on."""

    def __init__(self, inner: Transport) -> None:
        self.inner = inner
        self.cut = False

    async def read(self) -> bytes:
        return await self.inner.read()

    def write(self, data: bytes) -> None:
        if not self.cut:
            self.inner.write(data)

    def discard_output(self) -> None:
        self.inner.discard_output()

    def close(self) -> None:
        self.inner.close()

    @property
    def closed(self) -> bool:
        return self.inner.closed

    @property
    def baudrate(self) -> int | None:  # the link paces its writes by it
        return getattr(self.inner, "baudrate", None)


@dataclass
class Rig:
    """A board on a transport, as the host sees it (``open``) and as the test looks at it."""

    connect: Callable[[], Awaitable[Transport]]
    motors: Callable[[], tuple[int, int]]
    host_side: CuttableTransport | None = None

    async def open(self) -> Transport:
        self.host_side = CuttableTransport(await self.connect())
        return self.host_side


async def _pump_socket(sock: socket.socket, board_side: MemoryTransport) -> None:
    """Joins the C build's UART socket to the board end of a memory pipe, both ways."""
    loop = asyncio.get_running_loop()
    sock.setblocking(False)

    def readable() -> None:
        data = drain_socket(sock)
        if data and not board_side.closed:
            board_side.write(data)

    loop.add_reader(sock.fileno(), readable)
    try:
        while True:
            await loop.sock_sendall(sock, await board_side.read())
    finally:
        loop.remove_reader(sock.fileno())


class _CMotors:
    """The C board's motors, from the actuator events on its side channel."""

    def __init__(self, board: HostBuildProcess) -> None:
        self.board = board
        self.value = (0, 0)

    def __call__(self) -> tuple[int, int]:
        for event in self.board.events():
            if isinstance(event, MotorsEvent):
                self.value = (event.left, event.right)
        return self.value


@contextlib.asynccontextmanager
async def rig_for(transport: str, board: str, executable: Path) -> AsyncIterator[Rig]:
    tasks: list[asyncio.Task[None]] = []
    try:
        if board == "python":
            double = BoardDouble(boot_id=0x2222)
            if transport == "pty":
                pty = PtyBoardDouble(double)
                await pty.start()
                try:
                    yield Rig(lambda: open_serial(pty.path, 9600), lambda: double.motors)
                finally:
                    await pty.stop()
            else:
                host_end, board_end = memory_pipe()
                tasks.append(asyncio.create_task(double.serve(board_end)))

                async def memory() -> Transport:
                    return host_end

                yield Rig(memory, lambda: double.motors)
        else:
            uart: Literal["pty", "socket"] = "pty" if transport == "pty" else "socket"
            with HostBuildProcess(uart=uart, executable=executable) as c_board:
                if transport == "pty":
                    assert c_board.port is not None
                    path = c_board.port
                    yield Rig(lambda: open_serial(path, 9600), _CMotors(c_board))
                else:
                    assert c_board.uart is not None
                    host_end, board_end = memory_pipe()
                    tasks.append(asyncio.create_task(_pump_socket(c_board.uart, board_end)))

                    async def pumped() -> Transport:
                        return host_end

                    yield Rig(pumped, _CMotors(c_board))
    finally:
        for task in tasks:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task


async def _until(predicate: Callable[[], bool], timeout: float = 3.0) -> None:
    async def wait() -> None:
        while not predicate():
            await asyncio.sleep(0.005)

    await asyncio.wait_for(wait(), timeout)


@pytest.fixture(params=[(t, b) for t in TRANSPORTS for b in BOARDS], ids=lambda p: "-".join(p))
async def rig(request: pytest.FixtureRequest, host_build: Path) -> AsyncIterator[Rig]:
    transport, board = request.param
    async with rig_for(transport, board, host_build) as made:
        yield made


def _api(rig: Rig) -> contextlib.AbstractAsyncContextManager[Board]:
    return Board.open(opener=rig.open, settings=SETTINGS)


async def test_handshake(rig: Rig) -> None:
    async with _api(rig) as api:
        assert api.identify.protocol_version == 3
        assert api.identify.rx_window > 0
        await api.ping()


async def test_set_motors_reaches_the_board(rig: Rig) -> None:
    async with _api(rig) as api:
        await api.set_motors(4, -3)
        await _until(lambda: rig.motors() == (4, -3))
        await api.set_motors(0, 2)
        await _until(lambda: rig.motors() == (0, 2))


async def test_a_report_stream_arrives(rig: Rig) -> None:
    async with _api(rig) as api:
        await api.configure_reports(20, (0, 1, 2))
        times: list[int] = []

        async def collect() -> None:
            async for report in api.reports():
                assert set(report.analog) == {0, 1, 2}
                times.append(report.board_time_ms)
                if len(times) == 10:
                    return

        await asyncio.wait_for(collect(), 3.0)
        assert times == sorted(times) and times[-1] > times[0]


async def test_estop_is_applied_and_confirmed(rig: Rig) -> None:
    async with _api(rig) as api:
        await api.set_motors(5, 5)
        await _until(lambda: rig.motors() == (5, 5))
        await api.estop()  # returns once a report shows the board holding it
        await _until(lambda: rig.motors() == (0, 0))
        await api.release()
        await api.set_motors(2, 2)
        await _until(lambda: rig.motors() == (2, 2))


async def test_an_out_of_range_command_is_refused_by_nak(rig: Rig) -> None:
    async with _api(rig) as api:
        with pytest.raises(CommandRejected, match="OUT_OF_RANGE"):
            await api.set_servo(40, port=3)  # a valid frame, but both boards have one servo
        await api.ping()  # the link goes on


async def test_the_watchdog_stops_the_motors_when_the_host_falls_silent(rig: Rig) -> None:
    async with _api(rig) as api:
        await api.set_watchdog(WATCHDOG_MS)
        await api.configure_reports(20, (0,))
        holds: list[bool] = []

        async def watch() -> None:
            async for report in api.reports():
                holds.append(report.watchdog_hold)

        async def control_loop() -> None:  # a setpoint every 50 ms feeds the watchdog
            while True:
                api.drive(3, 3)
                await asyncio.sleep(0.05)

        tasks = [asyncio.create_task(watch()), asyncio.create_task(control_loop())]
        try:
            await _until(lambda: rig.motors() == (3, 3))
            await asyncio.sleep(3 * WATCHDOG_MS / 1000)  # fed, it never trips
            assert rig.motors() == (3, 3) and not any(holds)
            assert rig.host_side is not None
            rig.host_side.cut = True  # nothing more reaches the board
            await _until(lambda: rig.motors() == (0, 0))
            await _until(lambda: any(holds))  # and the reports say why
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            if rig.host_side is not None:
                rig.host_side.cut = False
