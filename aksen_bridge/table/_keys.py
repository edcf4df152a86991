"""Driving by hand, without I/O: key bytes to keys, keys to wheel speeds, and the hold that
lets go when the keys stop coming.

A terminal sends no key release, only the press and, while a key is held, its auto-repeat.
So every press drives for a short time-to-live and the next press (or repeat) extends it;
when none comes the hold is over and the wheels stop.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

__all__ = ["Hold", "Key", "KeyReader", "wheels_for"]

MIN_SPEED, MAX_SPEED = 3, 10  # below 3 the seed robot's wheels do not move (its dead band)


class Key(enum.Enum):
    UP = "up"
    DOWN = "down"
    LEFT = "left"
    RIGHT = "right"
    STOP = "stop"
    FASTER = "faster"
    SLOWER = "slower"
    ESTOP = "estop"
    RELEASE = "release"
    QUIT = "quit"
    INTERRUPT = "interrupt"  # Ctrl-C as a byte (a terminal without signals)


_ARROWS = {b"A": Key.UP, b"B": Key.DOWN, b"C": Key.RIGHT, b"D": Key.LEFT}
_PLAIN = {
    b"w": Key.UP, b"s": Key.DOWN, b"a": Key.LEFT, b"d": Key.RIGHT,
    b" ": Key.STOP, b"+": Key.FASTER, b"=": Key.FASTER, b"-": Key.SLOWER,
    b"x": Key.ESTOP, b"X": Key.ESTOP, b"r": Key.RELEASE, b"R": Key.RELEASE,
    b"q": Key.QUIT, b"Q": Key.QUIT, b"\x03": Key.INTERRUPT, b"\x04": Key.QUIT,
}  # fmt: skip


class KeyReader:
    """Bytes from a terminal in cbreak mode -> keys. An arrow is ESC [ A (ESC O A in the
    terminal's application mode), and a read may end inside one: the rest is kept."""

    def __init__(self) -> None:
        self._pending = b""

    def feed(self, data: bytes) -> list[Key]:
        buf = self._pending + data
        keys: list[Key] = []
        i = 0
        while i < len(buf):
            byte = buf[i : i + 1]
            if byte != b"\x1b":
                if byte in _PLAIN:
                    keys.append(_PLAIN[byte])
                i += 1
                continue
            if len(buf) - i < 3:
                break  # an escape sequence cut by the read: wait for its rest
            if buf[i + 1 : i + 2] in (b"[", b"O") and buf[i + 2 : i + 3] in _ARROWS:
                keys.append(_ARROWS[buf[i + 2 : i + 3]])
                i += 3
            else:
                i += 1  # another escape sequence: its bytes are no keys of ours
        self._pending = buf[i:]
        return keys


def wheels_for(key: Key, speed: int) -> tuple[int, int] | None:
    """(left, right) wheel speeds for a driving key; None for the other keys. Left and right
    turn on the spot: it is the easiest to steer by hand."""
    return {
        Key.UP: (speed, speed),
        Key.DOWN: (-speed, -speed),
        Key.LEFT: (-speed, speed),
        Key.RIGHT: (speed, -speed),
        Key.STOP: (0, 0),
    }.get(key)


@dataclass
class Hold:
    """The wheels a key asked for, until ``ttl_s`` after the last press (seconds on any
    monotonic clock the caller passes in)."""

    ttl_s: float
    wheels: tuple[int, int] = (0, 0)
    until: float = 0.0

    def press(self, wheels: tuple[int, int], now: float) -> None:
        self.wheels = wheels
        self.until = now + self.ttl_s if wheels != (0, 0) else 0.0

    def release(self) -> None:
        self.wheels, self.until = (0, 0), 0.0

    def now(self, now: float) -> tuple[int, int]:
        """The wheels at ``now``: the pressed ones within the TTL, else stopped."""
        if now >= self.until:
            self.wheels = (0, 0)
        return self.wheels
