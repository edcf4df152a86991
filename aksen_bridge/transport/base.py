"""The byte pipe between host and board, whatever carries it (serial port, pty, in-process)."""

from __future__ import annotations

from typing import Protocol

__all__ = ["Transport", "TransportClosed"]


class TransportClosed(ConnectionError):
    """The other end went away (cable pulled, process ended, pipe closed)."""


class Transport(Protocol):
    """An ordered, unreliable-in-content byte stream.

    ``read`` returns at least one byte, waiting as long as it takes, and raises TransportClosed
    once the other end is gone; ``write`` queues bytes without waiting for them to leave. There is
    no ``drain``: the host end paces its writes to the wire's byte rate itself (the protocol's
    WirePacer keeps what the line still carries to about one frame), so nothing waits on the
    carrier's buffer.
    """

    async def read(self) -> bytes: ...

    def write(self, data: bytes) -> None: ...

    def discard_output(self) -> None:
        """Drop the bytes written that have not left yet, as far as the carrier can (what a
        UART's or USB adapter's own FIFO holds still leaves)."""

    def close(self) -> None: ...

    @property
    def closed(self) -> bool: ...
