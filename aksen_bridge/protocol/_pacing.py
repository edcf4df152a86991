"""How many bytes the host has on the wire: a model of the line, one frame at a time."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["WirePacer"]

_EPSILON = 1e-6  # bytes: rounding in the drain must not hold a frame back


@dataclass(slots=True)
class WirePacer:
    """Bytes written that the line has not carried yet, draining at 10 bits a byte.

    One frame at a time: the next frame is handed over only once the line has carried the one
    before, so an e-stop (written past the pacing) has at most the frame in progress ahead of
    it, which the host end has the driver discard (``restart``); whatever else waits stays in
    the host end's own queues, where the e-stop jumps or flushes it. Letting frames stack up
    to a byte budget instead put the e-stop behind a frame and a half on average (35 ms at
    9600 baud behind a queue of LCD rows). The price is the driver's wake-up latency as a gap
    between frames. Any single frame fits the board's receive ring (MAX_WIRE_FRAME) with the
    e-stop's ten bytes behind it. Without a baud rate (the in-process pipe) nothing is ever
    held back.
    """

    baudrate: int | None = None
    level: float = 0.0
    at: float = 0.0

    def _drain(self, now: float) -> None:
        # (max() by hand: the same values, a few times every poll)
        if now > self.at:
            if self.baudrate:
                level = self.level - (now - self.at) * self.baudrate / 10
                self.level = level if level > 0.0 else 0.0
            self.at = now

    def free(self, now: float) -> bool:
        """The line has carried everything written: the next frame may go."""
        if not self.baudrate:
            return True
        self._drain(now)
        return self.level <= _EPSILON

    def ready_at(self, now: float) -> float:
        """When the line will be free (``now`` when it is already)."""
        if self.free(now) or not self.baudrate:
            return now
        # A hair late rather than early: a timer that fires before the line is free would fire
        # again at once, and on a virtual clock the same instant would come round for ever.
        return now + self.level * 10 / self.baudrate + 1e-6

    def drained_at(self, now: float) -> float:
        """When the line will have carried everything written so far."""
        if not self.baudrate:
            return now
        self._drain(now)
        return now + self.level * 10 / self.baudrate

    def put(self, size: int, now: float) -> None:
        if self.baudrate:
            self._drain(now)
            self.level += size

    def restart(self, now: float) -> None:
        """The driver discarded what the OS held for the line: nothing is on it from ``now``
        (a USB adapter's own FIFO still sends a few bytes; the model does not count them)."""
        self.level, self.at = 0.0, max(self.at, now)

    def byte_time_s(self, size: int) -> float:
        return size * 10 / self.baudrate if self.baudrate else 0.0
