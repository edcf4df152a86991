"""The seed's four motion primitives as (left, right) motor values, negative = backward."""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "BACKWARD",
    "FORWARD",
    "STOP",
    "Motors",
    "Side",
    "clamp_motor",
    "cross_turn",
    "drive",
    "spin",
    "turn",
]

Motors = tuple[int, int]

FORWARD = 1
BACKWARD = -1
STOP: Motors = (0, 0)
_MAX = 10


class Side(IntEnum):
    LEFT = -1
    RIGHT = 1

    @property
    def opposite(self) -> Side:
        return Side.RIGHT if self is Side.LEFT else Side.LEFT

    @property
    def label(self) -> str:
        return self.name.lower()


def clamp_motor(value: float) -> int:
    return max(-_MAX, min(_MAX, round(value)))


def drive(direction: int, speed: int) -> Motors:
    """Both wheels at ``speed`` in ``direction``."""
    return (direction * speed, direction * speed)


def turn(side: Side, direction: int, speed: int) -> Motors:
    """The seed's turn: the wheel on ``side`` stands, the other runs in ``direction``."""
    outer = direction * speed
    return (0, outer) if side is Side.LEFT else (outer, 0)


def cross_turn(side: Side, direction: int, speed: int, support: int) -> Motors:
    """The seed's crossTurn: like turn, but the inner wheel runs at ``support``."""
    outer = direction * speed
    inner = direction * support
    return (inner, outer) if side is Side.LEFT else (outer, inner)


def spin(side: Side, speed: int) -> Motors:
    """Turn on the spot toward ``side``: the wheels run opposite (smooth profile)."""
    return (-speed, speed) if side is Side.LEFT else (speed, -speed)
