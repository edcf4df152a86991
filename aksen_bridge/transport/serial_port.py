"""Serial ports through pyserial and pyserial-asyncio-fast: device paths, ptys and pyserial URLs.

pyserial-asyncio-fast watches the port's file descriptor with the event loop (add_reader), so a
byte is handed over as soon as the kernel has it, with no polling thread and no poll interval.
"""

from __future__ import annotations

import asyncio
import contextlib

import serial
import serial_asyncio_fast

from .base import TransportClosed

__all__ = ["SerialTransport", "open_serial"]


class _Receiver(asyncio.Protocol):
    def __init__(self, inbox: asyncio.Queue[bytes | BaseException]) -> None:
        self._inbox = inbox

    def data_received(self, data: bytes) -> None:
        self._inbox.put_nowait(data)

    def connection_lost(self, exc: Exception | None) -> None:
        self._inbox.put_nowait(exc or TransportClosed("the serial port was closed"))


class SerialTransport:
    """A serial port as a Transport. Reading after the device vanished raises TransportClosed."""

    def __init__(
        self,
        port: str,
        transport: serial_asyncio_fast.SerialTransport,
        inbox: asyncio.Queue[bytes | BaseException],
        baudrate: int,
    ) -> None:
        self.port = port
        self.baudrate = baudrate  # the link paces its writes to the board's receive ring by it
        self._transport = transport
        self._inbox = inbox
        self._closed = False

    async def read(self) -> bytes:
        if self._closed:
            raise TransportClosed(f"{self.port} is closed")
        item = await self._inbox.get()
        if isinstance(item, BaseException):
            self._closed = True
            raise TransportClosed(f"lost {self.port}: {item}") from item
        parts = [item]
        while not self._inbox.empty():
            more = self._inbox.get_nowait()
            if isinstance(more, BaseException):
                self._inbox.put_nowait(more)
                break
            parts.append(more)
        return b"".join(parts)

    def write(self, data: bytes) -> None:
        if self._closed or self._transport.is_closing():
            raise TransportClosed(f"cannot write: {self.port} is closed")
        self._transport.write(data)

    def discard_output(self) -> None:
        """Drop what is written and not sent yet: the transport's own buffer (bytes the OS
        would not take yet) and the OS's (tcflush TCOFLUSH). A UART's or USB adapter's own
        FIFO still sends what it holds (docs/reliability.md, the e-stop)."""
        if self._closed or self._transport.is_closing():
            return
        self._transport.flush()
        port = self._transport.serial
        if port is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                port.reset_output_buffer()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._transport.close()

    @property
    def closed(self) -> bool:
        return self._closed


async def open_serial(port: str, baudrate: int = 9600) -> SerialTransport:
    """Open a device path (``/dev/ttyUSB0``, a pty) or a pyserial URL (``socket://host:port``)."""
    inbox: asyncio.Queue[bytes | BaseException] = asyncio.Queue()
    loop = asyncio.get_running_loop()
    try:
        transport, _ = await serial_asyncio_fast.create_serial_connection(
            loop, lambda: _Receiver(inbox), port, baudrate=baudrate, exclusive=True
        )
    except (serial.SerialException, OSError, ValueError) as exc:
        raise TransportClosed(f"cannot open {port}: {exc}") from exc
    return SerialTransport(port, transport, inbox, baudrate)
