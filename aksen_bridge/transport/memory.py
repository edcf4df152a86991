"""An in-process pipe: two connected transports over asyncio queues, for tests and lockstep runs."""

from __future__ import annotations

from collections.abc import Callable

from .base import TransportClosed
from .inbox import Inbox

__all__ = ["MemoryTransport", "memory_pipe"]


class MemoryTransport:
    """One end of a memory pipe. Writes appear, in order and whole, at the other end's read."""

    def __init__(self, baudrate: int | None = None) -> None:
        # The baud rate of the wire it stands for (a lockstep emulator's): the link paces its
        # writes by it as on a serial port. None: an instant pipe.
        self.baudrate = baudrate
        # Called when the other end discarded its output (an emulator drops what its wire had
        # not carried yet), after the bytes read before the discard.
        self.on_peer_discard: Callable[[], None] | None = None
        self._inbox = Inbox()
        self._peer: MemoryTransport | None = None
        self._closed = False

    async def read(self) -> bytes:
        if self._closed:
            raise TransportClosed("transport is closed")
        try:
            return await self._inbox.take("the other end closed the pipe", self.on_peer_discard)
        except TransportClosed:
            self._closed = True
            raise

    def write(self, data: bytes) -> None:
        if self._closed or self._peer is None or self._peer._closed:
            raise TransportClosed("cannot write: the pipe is closed")
        self._peer._inbox.put(bytes(data))

    def discard_output(self) -> None:
        """What the other end has not read yet never left; it hears of the discard."""
        peer = self._peer
        if not self._closed and peer is not None and not peer._closed:
            peer._inbox.drop_unread()
            peer._inbox.discard()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._inbox.end()
        if self._peer is not None and not self._peer._closed:
            self._peer._inbox.end()

    @property
    def closed(self) -> bool:
        return self._closed


def memory_pipe(baudrate: int | None = None) -> tuple[MemoryTransport, MemoryTransport]:
    """Two connected ends: (host side, board side)."""
    host, board = MemoryTransport(baudrate), MemoryTransport(baudrate)
    host._peer, board._peer = board, host
    return host, board
