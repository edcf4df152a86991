"""One board at the table, for the commands that move it (calibrate, drive).

The session opens the board through the Board API (handshake, retransmits, reconnects and the
SetMotors deadlines are the link's), sets the board's watchdog to a short time-to-live, keeps
the newest report, and on every way out (an error, a cancelled task: Ctrl-C) stops the motors
before anything else, then gives the board back its own watchdog and ends the report stream.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Mapping
from contextlib import asynccontextmanager

from ..board import Board
from ..config import RobotConfig
from ..link import Report
from ..wiring import Wiring

__all__ = ["TableError", "TableSession", "open_session", "readings_line"]

_GOODBYE_S = 0.5  # each closing step waits at most this long for a link that broke


class TableError(Exception):
    """The board stopped answering mid-session: one line for the user."""


class TableSession:
    def __init__(self, board: Board, wiring: Wiring) -> None:
        self.board = board
        self.wiring = wiring
        self.latest: Report | None = None
        self.ended = False
        self.wheels = (0, 0)
        self._sinks: list[list[Report]] = []
        self._arrived = asyncio.Event()

    async def keep_reports(self) -> None:
        try:
            async for report in self.board.reports():
                self.latest = report
                for sink in self._sinks:
                    sink.append(report)
                self._arrived.set()
        finally:
            self.ended = True
            self._arrived.set()

    async def sample(self, count: int, timeout_s: float, settle_s: float = 0.2) -> list[Report]:
        """``count`` reports measured from ``settle_s`` on (the robot still rocks from the
        key press, and reports measured before it may still be on the wire), or TableError
        when they do not come in time."""
        got: list[Report] = []
        self._sinks.append(got)
        try:
            async with asyncio.timeout(timeout_s + settle_s):
                await asyncio.sleep(settle_s)
                got.clear()
                while len(got) < count and not self.ended:
                    self._arrived.clear()
                    await self._arrived.wait()
        except TimeoutError:
            pass
        finally:
            self._sinks.remove(got)
        if len(got) < count:
            raise TableError(
                f"only {len(got)} of {count} reports came in {timeout_s:g} s: the board stopped "
                "reporting (cable, power?)"
            )
        return got[:count]

    def drive(self, left: int, right: int) -> None:
        """The wheels (not the ports: the wiring maps them), without waiting for the wire."""
        self.wheels = (left, right)
        self.board.drive(*self.wiring.motor_ports(left, right))

    async def stop(self) -> None:
        """Both motors off, waiting (bounded) until the stop went out."""
        self.wheels = (0, 0)
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self.board.drive(0, 0), _GOODBYE_S)


@asynccontextmanager
async def open_session(
    path: str, config: RobotConfig, *, watchdog_ms: int
) -> AsyncIterator[TableSession]:
    """The board on ``path`` with reports on and the watchdog at ``watchdog_ms``."""
    async with Board.open(path, settings=config.link) as board:
        own_watchdog = board.identify.watchdog_ttl_ms
        session = TableSession(board, config.wiring)
        keeper = asyncio.create_task(session.keep_reports(), name="table-reports")
        try:
            await board.set_watchdog(watchdog_ms)
            await board.configure_reports(config.report_period_ms, config.wiring.analog_channels)
            yield session
        finally:
            await session.stop()  # first, whatever else fails below
            for step in (board.set_watchdog(own_watchdog), board.configure_reports(0, ())):
                with contextlib.suppress(Exception):
                    await asyncio.wait_for(step, _GOODBYE_S)
            keeper.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await keeper


def readings_line(
    wiring: Wiring, analog: Mapping[int, int], digital: int, dips: int, holds: str = ""
) -> str:
    """Readings under the wiring's names (# = black by its threshold)."""

    def reading(channel: int) -> str:
        v = analog.get(channel, 0)
        return f"{v:3d}{'#' if wiring.is_black(v) else ' '}"

    line = " ".join(reading(c) for c in (wiring.line_left, wiring.line_middle, wiring.line_right))
    cross = " ".join(reading(c) for c in (wiring.cross_left, wiring.cross_right))
    light = analog.get(wiring.light, 0)
    lamp = "lamp on" if wiring.lamp_seen(light) else "lamp off"
    claw = "pressed" if digital >> wiring.claw_button & 1 else "released"
    bits = "".join("1" if dips >> i & 1 else "0" for i in range(4))
    return (
        f"line L/M/R {line}  cross L/R {cross}  light {light:3d} ({lamp})  claw button {claw}"
        f"  DIP 0-3 {bits}{holds}"
    )
