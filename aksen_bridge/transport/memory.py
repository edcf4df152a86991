"""An in-process pipe: two connected transports over asyncio queues, for tests and lockstep runs."""

from __future__ import annotations

import asyncio

from .base import TransportClosed

__all__ = ["MemoryTransport", "memory_pipe"]

_EOF = b""


class MemoryTransport:
    """One end of a memory pipe. Writes appear, in order and whole, at the other end's read."""

    def __init__(self, baudrate: int | None = None) -> None:
        # The baud rate of the wire it stands for (a lockstep emulator's): the link paces its
        # writes by it as on a serial port. None: an instant pipe.
        self.baudrate = baudrate
        self._inbox: asyncio.Queue[bytes] = asyncio.Queue()
        self._peer: MemoryTransport | None = None
        self._closed = False

    async def read(self) -> bytes:
        if self._closed:
            raise TransportClosed("transport is closed")
        chunk = await self._inbox.get()
        if chunk == _EOF:
            self._closed = True
            raise TransportClosed("the other end closed the pipe")
        # Hand over everything already queued at once, as a serial driver would.
        parts = [chunk]
        while not self._inbox.empty():
            more = self._inbox.get_nowait()
            if more == _EOF:
                self._inbox.put_nowait(_EOF)
                break
            parts.append(more)
        return b"".join(parts)

    def write(self, data: bytes) -> None:
        if self._closed or self._peer is None or self._peer._closed:
            raise TransportClosed("cannot write: the pipe is closed")
        if data:
            self._peer._inbox.put_nowait(bytes(data))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._inbox.put_nowait(_EOF)
        if self._peer is not None and not self._peer._closed:
            self._peer._inbox.put_nowait(_EOF)

    @property
    def closed(self) -> bool:
        return self._closed


def memory_pipe(baudrate: int | None = None) -> tuple[MemoryTransport, MemoryTransport]:
    """Two connected ends: (host side, board side)."""
    host, board = MemoryTransport(baudrate), MemoryTransport(baudrate)
    host._peer, board._peer = board, host
    return host, board
