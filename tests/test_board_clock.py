"""Board time: the reports' 16-bit millisecond counter unwraps, and carries on over a reset."""

from __future__ import annotations

import pytest

from aksen_bridge.protocol import BoardClock

pytestmark = pytest.mark.parallel_safe


def test_clock_starts_at_the_board_time_and_counts_on() -> None:
    clock = BoardClock()
    assert clock.unwrap(1000) == 1000
    assert clock.unwrap(1020) == 1020


def test_clock_unwraps_past_65536() -> None:
    clock = BoardClock()
    assert clock.unwrap(65_530) == 65_530
    assert clock.unwrap(4) == 65_540  # 6 ms to the wrap, 4 after it
    assert clock.unwrap(30) == 65_566
    assert clock.unwrap(65_000) == 65_536 + 65_000


def test_clock_carries_on_over_a_board_reset() -> None:
    clock = BoardClock()
    clock.unwrap(40_000)
    assert clock.unwrap(40_020) == 40_020
    clock.rebase()  # the board reset: its counter restarts at 0
    assert clock.unwrap(5) == 40_020
    assert clock.unwrap(25) == 40_040
