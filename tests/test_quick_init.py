"""quick_init: the faster __init__ of hot frozen dataclasses builds the same objects."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from aksen_bridge.protocol import SensorReport, SetMotors, quick_init

pytestmark = pytest.mark.parallel_safe


@quick_init
@dataclasses.dataclass(frozen=True, slots=True)
class _Pair:
    a: int
    b: str = "x"

    def __post_init__(self) -> None:
        if self.a < 0:
            raise ValueError("a must not be negative")


@dataclasses.dataclass(frozen=True, slots=True)
class _Plain:
    a: int
    b: str = "x"


def test_builds_what_the_generated_init_builds() -> None:
    assert _Pair(1) == _Pair(a=1, b="x") and repr(_Pair(2, "y")) == "_Pair(a=2, b='y')"
    assert inspect.signature(_Pair) == inspect.signature(_Plain)
    assert hash(_Pair(3, "z")) == hash(_Pair(3, "z"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        _Pair(1).a = 2  # type: ignore[misc]
    with pytest.raises(ValueError, match="negative"):
        _Pair(-1)  # __post_init__ still runs
    with pytest.raises(TypeError):
        _Pair()  # type: ignore[call-arg]


def test_the_protocol_messages_keep_their_checks() -> None:
    # left 3, right 3 backward (bit 9), deadline 7 in bits 10..23
    assert SetMotors(3, -3, 7).pack() == bytes((0x33, 0x02 | 7 << 2, 0))
    with pytest.raises(ValueError, match="left must be in"):
        SetMotors(11, 0, 0)
    with pytest.raises(ValueError, match="deadline_ms must be in"):
        SetMotors(0, 0, 16_384)
    report = SensorReport(5, 1, 2, False, True, False, 0, (9,))
    assert report.counts == (0, 0) and not report.stale


def test_refuses_what_it_cannot_rebuild() -> None:
    @dataclasses.dataclass(slots=True)
    class Mutable:
        a: int

    with pytest.raises(TypeError, match="frozen, slotted"):
        quick_init(Mutable)

    @dataclasses.dataclass(frozen=True, slots=True)
    class Factory:
        a: list[int] = dataclasses.field(default_factory=list)

    with pytest.raises(TypeError, match="plain init fields"):
        quick_init(Factory)
