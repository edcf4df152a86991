"""The robot's last report as the service shows it, and the board's own start for a ready
mission (DIP 2, or armed and the lamp seen), by the wiring."""

from __future__ import annotations

import pytest

from aksen_bridge.link import Report
from aksen_bridge.service.missions import board_says_go, decode_sensors
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

WIRING = Wiring()


def _report(light: int, dips: int, digital: int = 0) -> Report:
    analog = {0: 40, 2: 220, 4: 40, 6: 220, 8: 40, 10: light}
    return Report(1234, analog, digital, dips, True, False, False, 0, 0.0)


def test_the_report_reads_as_the_wiring_says() -> None:
    armed = 1 << WIRING.dip_arm
    sensors = decode_sensors(_report(light=20, dips=armed, digital=1), WIRING)
    assert sensors["line"] == {"left": False, "middle": True, "right": False}
    assert sensors["crossing"] == {"left": True, "right": False}
    assert sensors["lamp"] is True and sensors["button"] is True
    assert sensors["dips"] == {"start_b": False, "show_plan": False, "no_lamp": False,
                               "armed": True}  # fmt: skip
    assert sensors["watchdog_hold"] is True and sensors["board_time_ms"] == 1234


def test_the_board_starts_a_ready_mission_as_the_seed_does() -> None:
    armed, no_lamp = 1 << WIRING.dip_arm, 1 << WIRING.dip_no_lamp
    assert not board_says_go(_report(light=40, dips=armed), WIRING)  # lamp off
    assert not board_says_go(_report(light=20, dips=0), WIRING)  # lamp on, not armed
    assert board_says_go(_report(light=20, dips=armed), WIRING)
    assert board_says_go(_report(light=40, dips=no_lamp), WIRING)  # DIP 2: no lamp needed
    dark = Report(0, {}, 0, armed, False, False, False, 0, 0.0)
    assert not board_says_go(dark, WIRING)  # no light reading is not a lamp
