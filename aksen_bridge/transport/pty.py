"""A pseudo-terminal that the host opens like a USB serial adapter (``serial.Serial(path)``).

The emulator keeps the master end; both ends are in raw mode, so no byte is translated, and the
master is in packet mode (TIOCPKT), so it hears when the host discards its output (``tcflush``
TCOFLUSH, pyserial's ``reset_output_buffer``): a pty hands every byte written to the master's
side at once, so the discard itself drops almost nothing; the emulator's wire, which carries
those bytes at the baud rate, drops what it had not sent (see ``on_peer_discard``). With
``link``, a symlink at that path points at the slave (as Klipper's /tmp/klipper_host_mcu does),
so the host's port name stays the same when the cable is pulled and the pty is made anew.
The emulator also holds the slave open itself, so the master never reads EIO just because the
host has not opened the port yet.
"""

from __future__ import annotations

import asyncio
import contextlib
import fcntl
import os
import struct
import termios
import tty
from collections.abc import Callable
from pathlib import Path

from .base import TransportClosed
from .inbox import Inbox

__all__ = ["PtyPort", "PtyTransport"]

_READ_CHUNK = 4096


class PtyTransport:
    """The emulator's end of a pty, as a Transport. Bytes the host does not read in time are
    dropped once the pty's buffer is full (counted in ``overflow``), as a UART would lose them."""

    def __init__(self, master_fd: int) -> None:
        self._fd = master_fd
        self._inbox = Inbox()
        self._closed = False
        # Called when the host discarded its output, after the bytes read before the discard.
        self.on_peer_discard: Callable[[], None] | None = None
        self.overflow = 0
        self._loop = asyncio.get_running_loop()
        self._loop.add_reader(self._fd, self._readable)

    def _readable(self) -> None:
        try:
            data = os.read(self._fd, _READ_CHUNK)
        except BlockingIOError:
            return
        except OSError:
            self._inbox.end()  # EIO: the slave side hung up
            return
        # Packet mode: a data packet starts with TIOCPKT_DATA (0), a status packet is one byte
        # of flags. The kernel hands the status over ahead of data the master has not read
        # yet, so bytes still unread at the discard come after it: they count as sent.
        if data[:1] == b"\0":
            self._inbox.put(data[1:])
        elif data and data[0] & termios.TIOCPKT_FLUSHWRITE:
            self._inbox.discard()

    async def read(self) -> bytes:
        if self._closed:
            raise TransportClosed("pty is closed")
        return await self._inbox.take("pty is closed", self.on_peer_discard)

    def write(self, data: bytes) -> None:
        if self._closed:
            raise TransportClosed("pty is closed")
        view = memoryview(data)
        while view:
            try:
                n = os.write(self._fd, view)
            except BlockingIOError:
                self.overflow += len(view)
                return
            view = view[n:]

    def discard_output(self) -> None:
        with contextlib.suppress(OSError):
            termios.tcflush(self._fd, termios.TCOFLUSH)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(ValueError, OSError):
            self._loop.remove_reader(self._fd)
        self._inbox.end()

    @property
    def closed(self) -> bool:
        return self._closed


class PtyPort:
    """Owns the pty pair and the stable link. ``open`` makes a new pty; ``close`` removes it
    (the link then dangles, as /dev/ttyUSB0 vanishes when the adapter is unplugged)."""

    def __init__(self, link: str | Path | None = None) -> None:
        self.link = Path(link) if link is not None else None
        self.slave_path = ""
        self._master = -1
        self._slave = -1
        self._transport: PtyTransport | None = None

    @property
    def path(self) -> str:
        """What the host opens: the link if there is one, else the slave device."""
        return str(self.link) if self.link is not None else self.slave_path

    @property
    def is_open(self) -> bool:
        return self._master >= 0

    def open(self) -> PtyTransport:
        """Make a new pty (and point the link at it); returns the emulator's transport."""
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        fcntl.ioctl(master, termios.TIOCPKT, struct.pack("i", 1))
        os.set_blocking(master, False)
        self.slave_path = os.ttyname(slave)
        if self.link is not None:
            tmp = self.link.with_name(self.link.name + ".new")
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            os.symlink(self.slave_path, tmp)
            os.replace(tmp, self.link)  # atomic: the host never sees a missing link mid-swap
        # Only now is the port open: whoever waits on is_open must find the link in place.
        self._master, self._slave = master, slave
        self._transport = PtyTransport(master)
        return self._transport

    def close(self) -> None:
        """Pull the cable: close both ends; the host's reads fail."""
        if self._transport is not None:
            self._transport.close()
            self._transport = None
        for fd in (self._master, self._slave):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = -1

    def remove_link(self) -> None:
        if self.link is not None and self.link.is_symlink():
            self.link.unlink()
