"""The plan executor: what each command and each W pairing does, in both profiles."""

from __future__ import annotations

import pytest
from pilot_helpers import GO, Scripted, snap

from aksen_bridge.pilot import Phase, Pilot, PilotConfig, Profile

SEED = PilotConfig(profile=Profile.SEED)
SMOOTH = PilotConfig(profile=Profile.SMOOTH)


def _run(plan: str, config: PilotConfig) -> Scripted:
    script = Scripted(Pilot({"A": plan, "B": plan}, config))
    script.run()
    return script


def test_f_follows_to_the_next_crossing() -> None:
    script = _run("FF", SEED)
    assert script.steps() == ["follow", "done"]
    assert script.decisions[-1].phase is Phase.DONE
    assert script.decisions[-1].progress.done == 2
    assert script.decisions[-1].motors == (0, 0)


@pytest.mark.parametrize(
    ("plan", "turn", "motors"), [("L", "turn-left", (0, 10)), ("R", "turn-right", (10, 0))]
)
def test_seed_turn_stands_on_the_inner_wheel_then_follows(
    plan: str, turn: str, motors: tuple[int, int]
) -> None:
    script = _run(plan, SEED)
    assert script.steps() == [turn, "follow", "done"]
    assert script.trace[0][2] == motors
    # The seed's sleep(500): the turn runs at least that long even if the line shows earlier.
    assert script.trace[1][0] - script.trace[0][0] >= 500


# The plans below start with F and G: the robot drives to a station wall, opens the claw, and
# the W then begins away from any crossing, as it does in a delivery.


def test_seed_w_before_l_backs_onto_the_crossing_and_cross_turns_right() -> None:
    script = _run("FGWL", SEED)
    assert script.steps() == ["follow", "stop", "back", "cross-turn-right", "follow", "done"]
    assert script.trace[2][2] == (-10, -10)
    assert script.trace[3][2] == (10, 4)  # inner wheel at supportMotorSpeed
    assert script.decisions[-1].progress.done == 4  # the W counts with the L it consumed


def test_seed_w_before_r_cross_turns_left() -> None:
    script = _run("FGWR", SEED)
    assert script.steps()[2:] == ["back", "cross-turn-left", "follow", "done"]
    assert script.trace[3][2] == (4, 10)


def test_seed_w_before_f_is_the_three_point_turn() -> None:
    script = _run("FGWF", SEED)
    assert script.steps()[2:] == ["back", "turn-left", "back", "turn-left", "follow", "done"]
    motors = [m for _, _, m in script.trace[2:6]]
    assert motors == [(-10, -10), (0, 10), (-10, -10), (0, 10)]


def test_seed_w_on_a_crossing_backs_up_no_further() -> None:
    script = _run("WL", SEED)  # the robot starts on the start crossing
    assert script.steps() == ["cross-turn-right", "follow", "done"]


def test_smooth_w_at_a_crossing_before_l_is_one_right_turn() -> None:
    script = _run("FWL", SMOOTH)
    assert script.steps() == ["follow", "advance", "turn-right", "follow", "done"]


def test_smooth_w_at_a_crossing_before_f_spins_around() -> None:
    script = _run("FWF", SMOOTH)
    assert script.steps() == ["follow", "back-off", "u-turn", "follow", "done"]
    spin = script.trace[2][2]
    assert spin[0] == -spin[1] != 0  # on the spot


def test_smooth_w_at_a_station_reaches_the_crossing_then_turns() -> None:
    script = _run("FGWL", SMOOTH)
    assert script.steps() == [
        "follow", "stop", "back-off", "u-turn", "follow", "advance", "turn-left",
        "follow", "done",
    ]  # fmt: skip


def test_g_stops_for_one_second_of_board_time_and_toggles_the_claw() -> None:
    for config in (SEED, SMOOTH):
        script = _run("FGWFG", config)
        assert [angle for _, angle in script.servo] == [40, 10]  # open at the station, close
        stops = [d for d in script.decisions if d.progress.command == "G"]
        assert all(d.motors == (0, 0) for d in stops)
        first_g = [d for d in stops if d.progress.index == 1]
        # One decision a report from the claw on; the next command's first comes 1000 ms later.
        assert len(first_g) * script.period_ms == 1000


def test_g_stop_is_timed_by_board_time_alone() -> None:
    pilot = Pilot({"A": "G", "B": "G"}, SEED)
    d = pilot.step(snap(0, dips=GO))
    assert d.servo == 40 and d.motors == (0, 0)
    assert pilot.step(snap(999, dips=GO)).phase is Phase.DRIVING
    assert pilot.step(snap(1000, dips=GO)).phase is Phase.DONE
    assert pilot.claw_open


def test_button_ends_a_command() -> None:
    pilot = Pilot({"A": "FG", "B": "FG"}, SEED)
    pilot.step(snap(0, middle=True, dips=GO))
    d = pilot.step(snap(100, middle=True, button=True))  # within the debounce: still counts
    assert d.progress.done == 1 and d.progress.command == "G" and d.servo == 40


def test_unknown_command_stops_and_fails() -> None:
    pilot = Pilot({"A": "FQF", "B": "FQF"}, SEED)
    pilot.step(snap(0, middle=True, dips=GO))
    pilot.step(snap(600, middle=True))
    d = pilot.step(snap(620, middle=True, side=True))
    assert d.phase is Phase.FAILED and d.motors == (0, 0)
    assert d.failure is not None and "unknown command 'Q'" in d.failure
    assert d.progress.done == 1
    later = pilot.step(snap(640, middle=True))
    assert later.finished and later.motors == (0, 0)


@pytest.mark.parametrize("plan", ["W", "WG", "WW"])
def test_w_without_a_partner_fails(plan: str) -> None:
    pilot = Pilot({"A": plan, "B": plan}, SEED)
    d = pilot.step(snap(0, middle=True, dips=GO))
    assert d.phase is Phase.FAILED
    assert d.failure is not None and "W must be followed by L, R or F" in d.failure


def test_a_command_that_never_ends_fails_after_the_timeout() -> None:
    config = PilotConfig(profile=Profile.SEED, command_timeout_ms=2000)
    pilot = Pilot({"A": "L", "B": "L"}, config)
    pilot.step(snap(0, dips=GO))
    d = pilot.step(snap(2100))
    assert d.phase is Phase.FAILED and d.failure is not None and "2000 ms" in d.failure


def test_estop_pauses_the_pilot_clock() -> None:
    pilot = Pilot({"A": "G", "B": "G"}, SEED)
    pilot.step(snap(0, dips=GO))
    held = pilot.step(snap(500, estop=True))
    assert held.motors == (0, 0) and held.phase is Phase.DRIVING
    assert pilot.step(snap(5000, estop=True)).phase is Phase.DRIVING
    # Released at 5400 with 500 ms of the stop done: 500 more to go.
    assert pilot.step(snap(5400)).phase is Phase.DRIVING
    assert pilot.step(snap(5880)).phase is Phase.DRIVING
    assert pilot.step(snap(5900)).phase is Phase.DONE


def test_empty_plan_is_done_at_once() -> None:
    d = Pilot({"A": "", "B": ""}).step(snap(0, dips=GO))
    assert d.phase is Phase.DONE and d.failure is None
