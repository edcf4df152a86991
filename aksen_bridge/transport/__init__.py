"""Byte transports: the Transport interface, an in-process pipe, and serial ports (pyserial)."""

from .base import Transport, TransportClosed
from .memory import MemoryTransport, memory_pipe

__all__ = ["MemoryTransport", "Transport", "TransportClosed", "memory_pipe"]
