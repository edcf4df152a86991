"""Byte transports: the Transport interface, an in-process pipe, and serial ports (pyserial)."""

from .base import Transport, TransportClosed
from .memory import MemoryTransport, memory_pipe
from .serial_port import SerialTransport, open_serial

__all__ = [
    "MemoryTransport",
    "SerialTransport",
    "Transport",
    "TransportClosed",
    "memory_pipe",
    "open_serial",
]
