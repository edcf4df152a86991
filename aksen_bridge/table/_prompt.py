"""Asking the person at the table, without blocking the event loop (the link keeps running
while the prompt waits), and running a table command so that a signal ends it cleanly."""

from __future__ import annotations

import asyncio
import os
import signal
import termios
from collections.abc import Awaitable, Callable

__all__ = ["Aborted", "LineReader", "run_guarded"]


class Aborted(Exception):
    """The person went away (end of input) or said to give up."""


class LineReader:
    """Lines from a file descriptor: a terminal in its normal (canonical) mode, a pipe or a
    file. Typed-ahead lines are dropped before each question on a terminal, so a second Enter
    pressed by mistake does not answer the next one."""

    def __init__(self, fd: int, say: Callable[[str], None]) -> None:
        self.fd = fd
        self.say = say
        self._buffer = b""
        self._tty = os.isatty(fd)

    async def ask(self, question: str) -> str:
        """Print ``question``, return the answer without its line end; Aborted at the end of
        the input."""
        if self._tty:
            termios.tcflush(self.fd, termios.TCIFLUSH)
            self._buffer = b""
        self.say(question)
        while b"\n" not in self._buffer:
            data = await self._read()
            if not data:
                raise Aborted("the input ended before the calibration did")
            self._buffer += data
        line, _, self._buffer = self._buffer.partition(b"\n")
        return line.decode("utf-8", "replace").strip()

    async def _read(self) -> bytes:
        loop = asyncio.get_running_loop()
        ready: asyncio.Future[None] = loop.create_future()

        def wake() -> None:
            if not ready.done():
                ready.set_result(None)

        try:
            loop.add_reader(self.fd, wake)
        except PermissionError:  # a regular file cannot be watched; its reads never wait
            return os.read(self.fd, 4096)
        try:
            await ready
        finally:
            loop.remove_reader(self.fd)
        return os.read(self.fd, 4096)


_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def run_guarded(main: Callable[[], Awaitable[int]]) -> int:
    """``asyncio.run(main())``; SIGINT (Ctrl-C), SIGTERM and SIGHUP cancel it, so its
    ``finally`` blocks stop the motors and restore the terminal, and the exit status is 128 +
    the signal's number."""
    caught: list[int] = []

    async def guarded() -> int:
        loop = asyncio.get_running_loop()
        task = asyncio.current_task()
        assert task is not None

        def on_signal(number: int) -> None:
            caught.append(number)
            task.cancel()

        for sig in _SIGNALS:
            loop.add_signal_handler(sig, on_signal, int(sig))
        try:
            return await main()
        except asyncio.CancelledError:
            if caught:
                return 128 + caught[0]
            raise
        finally:
            for sig in _SIGNALS:
                loop.remove_signal_handler(sig)

    return asyncio.run(guarded())
