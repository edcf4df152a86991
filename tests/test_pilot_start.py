"""The start sequence: the plan first, the LCD of figure 20, arm switch and lamp or DIP 2,
DIP 0 choosing the start, DIP 1 showing the plan."""

from __future__ import annotations

import pytest
from pilot_helpers import LAMP_ON, WIRING, snap

from aksen_bridge.pilot import Phase, Pilot, PilotConfig
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

ARM = 1 << WIRING.dip_arm
GO = 1 << WIRING.dip_no_lamp
START_B = 1 << WIRING.dip_start_b
SHOW = 1 << WIRING.dip_show_plan
PLANS = {"A": "FFLG", "B": "FRRG"}


def test_waits_until_armed_and_the_lamp_is_seen() -> None:
    pilot = Pilot(PLANS, track="seed")
    d = pilot.step(snap(0, middle=True))
    assert d.phase is Phase.WAITING and d.motors == (0, 0)
    assert d.lcd == ("seed     Start A", "Lamp:off Arm:off")
    assert d.progress.total == 4  # the plan is computed before the wait
    d = pilot.step(snap(20, middle=True, light=LAMP_ON))
    assert d.phase is Phase.WAITING  # lamp without the arm switch: no
    assert d.lcd == ("seed     Start A", "Lamp:on  Arm:off")
    d = pilot.step(snap(40, middle=True, dips=ARM))
    assert d.phase is Phase.WAITING and d.lcd == ("seed     Start A", "Lamp:off Arm:on ")
    assert pilot.step(snap(60, middle=True, dips=ARM)).lcd is None  # unchanged: not resent
    d = pilot.step(snap(80, middle=True, dips=ARM, light=LAMP_ON))
    assert d.phase is Phase.DRIVING and d.motors == (10, 10)


def test_dip2_goes_without_the_lamp() -> None:
    d = Pilot(PLANS).step(snap(0, middle=True, dips=GO))
    assert d.phase is Phase.DRIVING and d.start == "A"


def test_dip0_picks_start_b_and_its_plan() -> None:
    pilot = Pilot(PLANS, track="seed")
    d = pilot.step(snap(0, middle=True, dips=START_B))
    assert d.lcd is not None and d.lcd[0].endswith("Start B")
    d = pilot.step(snap(20, middle=True, dips=START_B | GO))
    assert d.start == "B" and pilot.plan == "FRRG"


def test_plan_source_may_be_a_callable_asked_once_per_start() -> None:
    asked: list[str] = []

    def plans(start: str) -> str:
        asked.append(start)
        return PLANS[start]

    pilot = Pilot(plans)
    for t in range(0, 100, 20):
        pilot.step(snap(t, dips=START_B if t >= 40 else 0))
    assert asked == ["A", "B"]


def test_a_plan_source_error_fails_the_start() -> None:
    def plans(start: str) -> str:
        raise ValueError("start cell is blocked")

    d = Pilot(plans).step(snap(0, dips=GO))
    assert d.phase is Phase.FAILED and d.failure is not None and "blocked" in d.failure


def test_dip1_shows_the_plan() -> None:
    long = {"A": "F" * 20 + "LRG", "B": "G"}
    d = Pilot(long).step(snap(0, dips=SHOW))
    assert d.lcd == ("F" * 16, "FFFFLRG         ")


def test_dip1_while_driving_shows_the_plan_from_the_current_command() -> None:
    pilot = Pilot({"A": "FLG", "B": "G"}, PilotConfig())
    pilot.step(snap(0, middle=True, side=True, dips=GO | SHOW))
    pilot.step(snap(600, middle=True, dips=GO | SHOW))
    d = pilot.step(snap(620, middle=True, side=True, dips=GO | SHOW))
    assert d.progress.index == 1
    assert d.lcd is not None and d.lcd[0].startswith("LG ")


def test_fixed_start_ignores_dip0() -> None:
    d = Pilot(PLANS, start="B").step(snap(0, dips=GO))
    assert d.start == "B"


def test_lamp_direction_is_configurable() -> None:
    pilot = Pilot(PLANS, wiring=Wiring(lamp_reads_low=False))
    assert pilot.step(snap(0, dips=ARM, light=LAMP_ON)).phase is Phase.WAITING
    assert pilot.step(snap(20, dips=ARM, light=200)).phase is Phase.DRIVING


def test_without_waiting_the_first_report_starts() -> None:
    assert Pilot(PLANS, wait_for_start=False).step(snap(0)).phase is Phase.DRIVING
