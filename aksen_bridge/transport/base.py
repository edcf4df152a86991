"""The byte pipe between host and board, whatever carries it (serial port, pty, in-process)."""

from __future__ import annotations

from typing import Protocol

__all__ = ["Transport", "TransportClosed"]


class TransportClosed(ConnectionError):
    """The other end went away (cable pulled, process ended, pipe closed)."""


class Transport(Protocol):
    """An ordered, unreliable-in-content byte stream.

    ``read`` returns at least one byte, waiting as long as it takes, and raises TransportClosed
    once the other end is gone; ``write`` queues bytes without waiting for them to leave.
    """

    async def read(self) -> bytes: ...

    def write(self, data: bytes) -> None: ...

    async def drain(self) -> None:
        """Wait until written bytes have been handed to the medium."""
        ...

    def close(self) -> None: ...

    @property
    def closed(self) -> bool: ...
