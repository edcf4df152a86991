"""How many bytes the host may have on the wire: a model of the line and the board's ring."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["WirePacer"]

_EPSILON = 1e-6  # bytes: rounding in the drain must not hold a frame back


@dataclass(slots=True)
class WirePacer:
    """Bytes written that the line has not carried yet, draining at 10 bits a byte.

    The board takes each frame out of its receive ring as soon as the frame is complete, so what
    can overflow the ring is what the line still carries. The backlog is kept at ``limit`` bytes
    (at most about one maximal frame) because a byte handed to the UART cannot be taken back: an
    e-stop written now waits behind all of it. Any single frame may go on an idle line. Without a
    baud rate (the in-process pipe) nothing is ever held back.
    """

    baudrate: int | None = None
    limit: int = 24
    level: float = 0.0
    at: float = 0.0

    def _drain(self, now: float) -> None:
        if self.baudrate and now > self.at:
            self.level = max(0.0, self.level - (now - self.at) * self.baudrate / 10)
        self.at = max(self.at, now)

    def fits(self, size: int, now: float) -> bool:
        if not self.baudrate:
            return True
        self._drain(now)
        return self.level <= _EPSILON or self.level + size <= self.limit + _EPSILON

    def ready_at(self, size: int, now: float) -> float:
        """When ``size`` more bytes will fit (``now`` when they fit already)."""
        if self.fits(size, now) or not self.baudrate:
            return now
        excess = min(self.level, self.level + size - self.limit)
        # A hair late rather than early: a timer that fires before the bytes fit would fire
        # again at once, and on a virtual clock the same instant would come round for ever.
        return now + excess * 10 / self.baudrate + 1e-6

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

    def byte_time_s(self, size: int) -> float:
        return size * 10 / self.baudrate if self.baudrate else 0.0
