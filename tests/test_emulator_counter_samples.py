"""The Python board's edge-counter samples, run by the machine at the next tick: each at its own
millisecond, on the counters' channels, with no wake-up of their own."""

from __future__ import annotations

import random
from collections.abc import Sequence

import pytest

from aksen_bridge.emulator import PythonEmulatedBoard
from aksen_bridge.emulator.emulated_board import COUNTER_SAMPLE_MS
from aksen_bridge.protocol import (
    DELIMITER,
    PROTOCOL_VERSION,
    ConfigureCounters,
    EdgeCounter,
    IdentifyRequest,
    encode_host_frame,
)

pytestmark = pytest.mark.parallel_safe

BOOT_MS = 100  # world ms of the power-on: the board's clock starts there


def counting_board() -> PythonEmulatedBoard:
    """A board that counts rises above 100 on channel 3 and on channels 5 and 7."""
    board = PythonEmulatedBoard(random.Random(1))
    board.samples_run_by_caller = True
    board.power_on(BOOT_MS)
    counters = (EdgeCounter((3,), 100, 80), EdgeCounter((5, 7), 100, 80))
    frames = [(IdentifyRequest(PROTOCOL_VERSION, 2), 0), (ConfigureCounters(counters), 2)]
    board.receive(b"".join(DELIMITER + encode_host_frame(c, seq) for c, seq in frames), BOOT_MS)
    board.tick(BOOT_MS, 0)  # its first sample, at the tick that configured the counters
    return board


def test_samples_before_a_tick_run_each_at_its_own_millisecond() -> None:
    board = counting_board()
    # No report is configured: only the watchdog would make the board tick.
    assert board.next_tick_in(BOOT_MS) == board.end.watchdog_deadline_ms
    read_at: list[tuple[int, frozenset[int]]] = []

    def read(at_ms: int, channels: frozenset[int]) -> Sequence[int]:
        read_at.append((at_ms, channels))
        analog = [0] * 16
        analog[3] = 200 if at_ms >= BOOT_MS + 50 else 0  # a line under channel 3 from 50 ms on
        return analog

    board.run_samples(BOOT_MS + 61, read)
    wanted = frozenset((3, 5, 7))
    assert read_at == [(BOOT_MS + ms, wanted) for ms in range(COUNTER_SAMPLE_MS, 61, 20)]
    assert board.end.counts[:2] == [1, 0]  # the rise at 60 ms, counted once
    board.run_samples(BOOT_MS + 61, read)  # nothing more is due before that millisecond
    assert len(read_at) == 3
