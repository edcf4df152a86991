"""Board time: the 16-bit counter unwraps, and reports become snapshots in channel order."""

from __future__ import annotations

from aksen_bridge.pilot import BoardClock, sensors_from_report
from aksen_bridge.protocol import SensorReport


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


def test_report_becomes_sensors_in_channel_order() -> None:
    report = SensorReport(
        time_ms=5, ack=0, dips=0b1010, watchdog_hold=False, estop_hold=True, rx_error=False,
        digital=0b1, analog=(1, 2, 3, 4, 5, 6),
    )  # fmt: skip
    sensors = sensors_from_report(report, (0, 2, 4, 6, 8, 10), BoardClock())
    assert sensors.analog == {0: 1, 2: 2, 4: 3, 6: 4, 8: 5, 10: 6}
    assert (sensors.time_ms, sensors.dips, sensors.digital) == (5, 0b1010, 1)
    assert sensors.estop and not sensors.watchdog
