"""The typed board API over the link: what a pilot or a person at a prompt calls.

async with Board.open("/dev/ttyUSB0") as board:
    await board.configure_reports(20, (0, 2, 4, 6, 8, 10))
    await board.set_motors(5, 5)
    async for report in board.reports():
        ...
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager

from .link import ByteListener, Link, LinkSettings, LinkStats, Report
from .protocol import (
    Command,
    ConfigureCounters,
    ConfigureReports,
    EdgeCounter,
    Identify,
    LcdClear,
    LcdText,
    Ping,
    SetLeds,
    SetMotors,
    SetServo,
    SetWatchdog,
)
from .transport import Transport, open_serial

__all__ = ["Board"]


class Board:
    """One AkSen board (or anything that speaks protocol v1) behind a Link."""

    def __init__(self, link: Link) -> None:
        self.link = link

    @classmethod
    @asynccontextmanager
    async def open(
        cls,
        port: str | None = None,
        *,
        opener: Callable[[], Awaitable[Transport]] | None = None,
        settings: LinkSettings | None = None,
        on_bytes: ByteListener | None = None,
    ) -> AsyncIterator[Board]:
        """Connect to ``port`` (device path or pyserial URL) or through ``opener``.
        ``on_bytes`` sees every byte both ways from the handshake on (a run record)."""
        settings = settings or LinkSettings()
        if opener is None:
            if port is None:
                raise ValueError("Board.open needs a port or an opener")
            baud = settings.baudrate

            async def opener_() -> Transport:
                return await open_serial(port, baud)

            opener = opener_
        link = Link(opener, settings)
        if on_bytes is not None:
            link.on_bytes(on_bytes)
        await link.open()
        board = cls(link)
        try:
            yield board
        finally:
            await board.close()

    async def close(self) -> None:
        """Stop the motors if the link still works, then close it."""
        if self.link.connected:
            # Closing must not fail on a broken link; the watchdog stops the motors anyway.
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self.link.send(SetMotors(0, 0, 0)), 0.5)
        await self.link.close()

    @property
    def identify(self) -> Identify:
        assert self.link.identify is not None
        return self.link.identify

    @property
    def stats(self) -> LinkStats:
        return self.link.stats

    def reports(self) -> AsyncIterator[Report]:
        return self.link.reports()

    def submit(self, command: Command) -> asyncio.Future[None]:
        """Send without waiting: for per-cycle commands the next cycle supersedes."""
        return self.link.submit(command)

    async def set_motors(self, left: int, right: int) -> None:
        """Both wheels, -10..10 (negative is backward), changed together. The link stamps the
        deadline (now + max_command_age_ms, in board time): a late frame is never applied."""
        await self.link.send(SetMotors(left, right, 0))

    def drive(self, left: int, right: int) -> asyncio.Future[None]:
        """set_motors without waiting for the ack: the control loop's form."""
        return self.link.submit(SetMotors(left, right, 0))

    async def set_servo(self, angle: int, port: int = 0) -> None:
        await self.link.send(SetServo(port, angle))

    async def set_leds(self, mask: int, values: int) -> None:
        await self.link.send(SetLeds(mask, values))

    async def lcd(self, row: int, column: int, text: str) -> None:
        await self.link.send(LcdText(row, column, text))

    async def lcd_clear(self) -> None:
        await self.link.send(LcdClear())

    async def configure_reports(self, period_ms: int, channels: tuple[int, ...]) -> None:
        await self.link.send(ConfigureReports(period_ms, tuple(sorted(set(channels)))))

    async def configure_counters(self, counters: tuple[EdgeCounter, ...]) -> None:
        """Set the board's edge counters (and clear their counts); re-applied after a reset."""
        await self.link.send(ConfigureCounters(counters))

    async def set_watchdog(self, ttl_ms: int) -> None:
        await self.link.send(SetWatchdog(ttl_ms))

    async def estop(self) -> None:
        """Latch the e-stop: returns once a report shows the board holding it. It stays latched
        (re-applied after resets and reconnects, nonzero SetMotors refused) until release()."""
        await self.link.estop()

    async def release(self) -> None:
        """Send Release; returns once the board acknowledged it and the e-stop is unlatched."""
        await self.link.release()

    async def ping(self) -> None:
        await self.link.send(Ping())
