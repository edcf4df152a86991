"""A model of the board's UART receive ring, so the host never writes faster than it drains."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ReceiveRing"]


@dataclass(slots=True)
class ReceiveRing:
    """What we have written that may still sit in the board's receive ring.

    The ring is modelled, not acknowledged: it fills with what we write and drains at the
    wire's byte rate (10 bits a byte), since the board takes each frame out as soon as it is
    complete. Waiting for acks instead would stall a lockstep board, which sends its next report
    (and the ack on it) only after our SetMotors has arrived. Without a baud rate (the
    in-process pipe) there is no ring to overflow and nothing ever waits.
    """

    window: int
    baudrate: int | None
    level: float = 0.0
    at: float = 0.0

    def wait_s(self, size: int, now: float) -> float:
        """Seconds until ``size`` more bytes fit (0: now). An empty ring takes any frame."""
        if not self.baudrate:
            return 0.0
        self.level = max(0.0, self.level - (now - self.at) * self.baudrate / 10)
        self.at = now
        if self.level == 0 or self.level + size <= self.window:
            return 0.0
        return (self.level + size - self.window) * 10 / self.baudrate

    def fill(self, size: int) -> None:
        if self.baudrate:
            self.level += size
