"""An in-process serial port with a cable: what the pty is to a host in another process, for a
host in this one (lockstep on the virtual clock).

The emulator ``open``s it (the cable is in) and ``close``s it (pulled: the host's reads fail,
as when a USB adapter is unplugged). The host opens it with ``connect`` (a Link opener), which
fails while the cable is out; a host that closed its end and connects again gets a fresh pipe
on the same cable, as reopening /dev/ttyUSB0 does.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from .base import Transport, TransportClosed
from .memory import MemoryTransport, memory_pipe

__all__ = ["MemoryPort", "Port"]


class Port(Protocol):
    """Where the emulator's transport comes from: a pty (PtyPort) or MemoryPort."""

    @property
    def path(self) -> str: ...

    @property
    def is_open(self) -> bool: ...

    def open(self) -> Transport: ...

    def close(self) -> None: ...

    def remove_link(self) -> None: ...


class MemoryPort:
    def __init__(self, baudrate: int | None = None) -> None:
        self.baudrate = baudrate  # of the emulated wire: the host paces its writes by it
        self._host: MemoryTransport | None = None
        self._board: MemoryTransport | None = None
        self.on_reopen: Callable[[Transport], None] | None = None  # the emulator's new end

    @property
    def path(self) -> str:
        return "memory"

    @property
    def is_open(self) -> bool:
        return self._board is not None

    def open(self) -> MemoryTransport:
        """The cable goes in: a new pipe; returns the emulator's end."""
        self._host, self._board = memory_pipe(self.baudrate)
        return self._board

    def close(self) -> None:
        """The cable comes out: both ends close, the host's reads fail."""
        if self._board is not None:
            self._board.close()
        self._host = self._board = None

    def remove_link(self) -> None:
        pass

    async def connect(self) -> Transport:
        """The host's opener."""
        if self._board is None:
            raise TransportClosed("cannot open the emulator's port: the cable is out")
        if self._host is None or self._host.closed:
            board = self.open()
            if self.on_reopen is not None:
                self.on_reopen(board)
        assert self._host is not None
        return self._host
