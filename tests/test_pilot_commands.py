"""The plan executor: what each command and each W pairing does, in both profiles."""

from __future__ import annotations

import pytest
from pilot_helpers import GO, Scripted, snap

from aksen_bridge.pilot import Phase, Pilot, PilotConfig, Profile

pytestmark = pytest.mark.parallel_safe

SEED = PilotConfig(profile=Profile.SEED)
SMOOTH = PilotConfig(profile=Profile.SMOOTH)
BRISK = PilotConfig(profile=Profile.BRISK)


def _run(plan: str, config: PilotConfig, **world: int) -> Scripted:
    script = Scripted(Pilot({"A": plan, "B": plan}, config), **world)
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


def test_seed_w_backs_past_the_stations_crossing_and_the_l_turns_right() -> None:
    script = _run("FGWL", SEED)
    assert script.steps() == [
        "follow", "stop", "back", "undo-latency", "turn-right", "follow", "done",
    ]  # fmt: skip
    back = script.trace[2]
    assert back[2] == (-10, -10)
    # The station's own crossing is passed: the back-up ends on the second crossing.
    assert script.trace[3][0] - back[0] >= 3 * script.back_ms
    # The seed's crossing turn (turnCrossing), not crossTurn: the inner wheel stands, and the
    # sleep(500) holds even if the line shows earlier.
    assert script.trace[4][2] == (10, 0)
    assert script.trace[5][0] - script.trace[4][0] >= 500
    assert script.decisions[-1].progress.done == 4


def test_seed_w_before_r_turns_left_on_the_standing_left_wheel() -> None:
    script = _run("FGWR", SEED)
    assert script.steps()[2:] == ["back", "undo-latency", "turn-left", "follow", "done"]
    assert script.trace[4][2] == (0, 10)


def test_seed_undoes_the_latency_of_the_back_up_before_it_turns() -> None:
    # The host's concession (docs/pilot.md): the back-up stopped latency_ms after its crossing
    # showed, so the robot drives forward as long before the turn; latency 0 is the seed's.
    script = _run("FGWR", SEED)
    undo, turn = script.trace[3], script.trace[4]
    assert undo[2] == (10, 10)
    assert turn[0] - undo[0] >= SEED.latency_ms
    verbatim = _run("FGWR", SEED.model_copy(update={"latency_ms": 0}))
    assert "undo-latency" not in verbatim.steps()


def test_seed_w_before_f_is_the_three_point_turn() -> None:
    script = _run("FGWF", SEED)
    assert script.steps()[2:] == [
        "back", "undo-latency", "turn-left", "back", "turn-left", "follow", "done",
    ]  # fmt: skip
    motors = [m for _, _, m in script.trace[2:7]]
    assert motors == [(-10, -10), (10, 10), (0, 10), (-10, -10), (0, 10)]


def test_seed_w_on_a_crossing_backs_to_the_next_crossing_behind() -> None:
    script = _run("WL", SEED)  # the robot starts on the start crossing
    assert script.steps() == ["back", "undo-latency", "turn-right", "follow", "done"]
    back, turn = script.trace[0], script.trace[1]
    # The crossing under the sensors does not count: it must go white, then black again.
    assert script.back_ms <= turn[0] - back[0] < 2 * script.back_ms


def test_seed_turnaround_waits_for_the_next_moving_command() -> None:
    # A W onto the depot, the claw, then F: the G in between does not move the robot, so the F
    # owes the turnaround.
    script = _run("FGWGF", SEED)
    assert script.steps()[2:] == [
        "back",
        "stop",
        "undo-latency",
        "turn-left",
        "back",
        "turn-left",
        "follow",
        "done",
    ]


def test_smooth_w_spins_on_the_spot_and_drives_to_the_crossing_behind() -> None:
    script = _run("FWL", SMOOTH)
    assert script.steps() == [
        "follow",
        "u-turn",
        "follow",
        "advance",
        "turn-left",
        "follow",
        "done",
    ]
    spin = script.trace[1][2]
    assert spin[0] == -spin[1] != 0  # on the spot


def test_smooth_w_at_a_station_backs_off_the_wall_first() -> None:
    script = _run("FGWR", SMOOTH)
    assert script.steps() == [
        "follow",
        "stop",
        "back-off",
        "u-turn",
        "follow",
        "advance",
        "turn-right",
        "follow",
        "done",
    ]


@pytest.mark.parametrize(
    ("plan", "spin", "motors"),
    [("FGWL", "turn-right", (10, -10)), ("FGWR", "turn-left", (-10, 10))],
)
def test_brisk_w_before_a_turn_backs_onto_the_crossing_and_spins_the_other_way(
    plan: str, spin: str, motors: tuple[int, int]
) -> None:
    # The row reaches the station's own crossing after the time the tuned robot takes.
    script = _run(plan, BRISK, back_ms=BRISK.brisk.reverse_edge_ms)
    assert script.steps() == ["follow", "stop", "back", spin, "follow", "done"]
    back, turn = script.trace[2], script.trace[3]
    assert back[2] == (-10, -10)
    # Straight back by distance, counted from the station's own crossing (under the row from
    # back_ms on): the axle, not the row, ends over the crossing behind.
    assert turn[0] - back[0] == pytest.approx(
        script.back_ms + BRISK.brisk.reverse_after_edge_ms, abs=script.period_ms
    )
    # A quarter spin on the spot, the other way (backed onto the crossing facing the old way).
    assert turn[2] == motors
    assert script.decisions[-1].progress.done == 4


@pytest.mark.parametrize("edge_ms", [300, 560])
def test_brisk_backs_out_for_longer_or_shorter_when_its_robot_is_slower_or_faster(
    edge_ms: int,
) -> None:
    """A row that reaches the station's own crossing sooner or later than the tuned robot's
    (less the loop's latency and the lag) is a faster or slower robot: the rest of the back-up
    takes that much less or more time, and so does the blind spin after it."""
    tuning = BRISK.brisk
    script = _run("FGWL", BRISK, back_ms=edge_ms, turn_ms=100)  # the line there at once
    back, turn, follow = script.trace[2], script.trace[3], script.trace[4]
    offset = tuning.reverse_edge_offset_ms
    scale = (edge_ms - offset) / (tuning.reverse_edge_ms - offset)  # 0.67 or 1.53
    assert turn[0] - back[0] == pytest.approx(
        edge_ms + tuning.reverse_after_edge_ms * scale, abs=script.period_ms
    )
    assert follow[0] - turn[0] == pytest.approx(
        tuning.reverse_spin_blind_ms * scale, abs=script.period_ms
    )


def test_brisk_w_backs_by_time_from_its_start_when_no_crossing_shows() -> None:
    script = Scripted(Pilot({"A": "FGWL", "B": "FGWL"}, BRISK), back_ms=60_000)
    script.run()
    back, turn = script.trace[2], script.trace[3]
    assert back[1] == "back" and turn[1] == "turn-right"
    assert turn[0] - back[0] == pytest.approx(BRISK.brisk.reverse_fallback_ms, abs=20)


def test_brisk_w_at_the_depot_after_its_g_backs_out_too() -> None:
    # To a station, drop, to the depot's crossing, pick up: then W L backs from the depot.
    steps = _run("FGFGWL", BRISK).steps()
    assert steps[3:] == ["stop", "back", "turn-right", "follow", "done"]


def test_brisk_w_before_f_or_at_the_plans_end_spins_round() -> None:
    for plan in ("FGWF", "FGW"):
        steps = _run(plan, BRISK).steps()
        assert steps[2:4] == ["back-off", "u-turn"], plan


@pytest.mark.parametrize("early", [True, False])
def test_brisk_turnaround_spin_ends_where_the_middle_sensor_meets_the_line_behind(
    early: bool,
) -> None:
    tuning = BRISK.brisk.model_copy(update={"uturn_early": early})
    pilot = Pilot({"A": "W", "B": "W"}, BRISK.model_copy(update={"brisk": tuning}))
    d = pilot.step(snap(0, middle=True, dips=GO))
    assert d.progress.step == "u-turn" and d.motors == (-10, 10)
    for t in range(20, 600, 20):  # blind, then off the line it started on
        d = pilot.step(snap(t, middle=t < 200))
        assert d.progress.step == "u-turn", t
    # The line behind under the middle sensor, still on the side the spin sweeps toward: the
    # wheels' reversal into the follow carries the robot on onto it, so brisk stops here.
    d = pilot.step(snap(600, left=True, middle=True))
    assert (d.progress.step == "follow") is early
    assert (d.motors == (-10, 10)) is not early


def _brisk_turnaround(spin_lead: bool) -> Pilot:
    tuning = BRISK.brisk.model_copy(update={"spin_lead": spin_lead})
    return Pilot({"A": "W", "B": "W"}, BRISK.model_copy(update={"brisk": tuning}))


@pytest.mark.parametrize("spin_lead", [True, False])
def test_brisk_turnaround_spin_ends_where_the_leading_sensor_meets_the_line_behind(
    spin_lead: bool,
) -> None:
    pilot = _brisk_turnaround(spin_lead)
    d = pilot.step(snap(0, middle=True, dips=GO))
    assert d.progress.step == "u-turn" and d.motors == (-10, 10)
    for t in range(20, 600, 20):  # blind, then off the line it started on
        d = pilot.step(snap(t, middle=t < 200))
        assert d.progress.step == "u-turn", t
    # The spin sweeps left: the left sensor meets the line behind a sensor spacing before the
    # middle one. The wheels' lag carries the robot on onto it, so brisk stops here.
    d = pilot.step(snap(600, left=True))
    assert (d.progress.step == "follow") is spin_lead
    assert (d.motors == (-10, 10)) is not spin_lead


def test_a_leading_sensor_black_since_the_spin_began_is_not_the_line_behind() -> None:
    # Askew at the start, the left sensor over the line the spin leaves: that black is the old
    # line, not the new one, until the sensor has seen white.
    pilot = _brisk_turnaround(True)
    d = pilot.step(snap(0, left=True, middle=True, dips=GO))
    for t in range(20, 700, 20):
        d = pilot.step(snap(t, left=True, middle=t < 200))
        assert d.progress.step == "u-turn", t
    assert pilot.step(snap(700)).progress.step == "u-turn"
    assert pilot.step(snap(720, left=True)).progress.step == "follow"


def test_smooth_turn_at_the_start_does_not_advance() -> None:
    # The robot starts with its axle on the start crossing already.
    assert _run("L", SMOOTH).steps() == ["turn-left", "follow", "done"]
    assert _run("FL", SMOOTH).steps() == ["follow", "advance", "turn-left", "follow", "done"]


def test_the_way_into_a_station_ends_at_the_wall_not_its_crossing() -> None:
    for config in (SEED, SMOOTH):
        pilot = Pilot({"A": "FG", "B": "FG"}, config)
        pilot.step(snap(0, middle=True, dips=GO))
        pilot.step(snap(600, middle=True))
        d = pilot.step(snap(620, middle=True, side=True))  # the station's own crossing
        assert d.progress.done == 0
        pilot.step(snap(640, middle=True))
        d = pilot.step(snap(900, middle=True, button=True))
        assert d.progress.done == 1 and d.servo == 40


def test_the_way_to_the_depot_ends_at_its_crossing() -> None:
    pilot = Pilot({"A": "FGWFG", "B": ""}, SEED)
    script = Scripted(pilot)
    script.run()
    assert [a for _, a in script.servo] == [40, 10]
    assert script.decisions[-1].phase is Phase.DONE


@pytest.mark.parametrize(
    ("config", "stop_ms"),
    [(SEED, 1000), (SMOOTH, 1000 + 20), (BRISK, 80 + 20)],
    ids=["seed", "smooth", "brisk"],
)
def test_g_stops_the_robot_while_the_claw_moves_and_toggles_it(
    config: PilotConfig, stop_ms: int
) -> None:
    script = _run("FGWFG", config)
    assert [angle for _, angle in script.servo] == [40, 10]  # open at the station, close
    stops = [d for d in script.decisions if d.progress.command == "G"]
    assert all(d.motors == (0, 0) for d in stops)
    first_g = [d for d in stops if d.progress.index == 1]
    # One decision a report from the claw on. The seed stops one second of board time; smooth
    # and brisk count their stop from the first report that can confirm the claw command (the
    # next one: here every claw command is confirmed at once), brisk only the servo's travel.
    assert len(first_g) * script.period_ms == stop_ms


def test_brisk_holds_the_g_stop_until_the_board_has_confirmed_the_claw() -> None:
    pilot = Pilot({"A": "G", "B": "G"}, BRISK)
    assert pilot.step(snap(0, dips=GO)).servo == 40
    # The SetServo was lost on the wire and is being resent: the robot stays where it is.
    for t in range(20, 1000, 20):
        d = pilot.step(snap(t, claw_pending=True))
        assert d.phase is Phase.DRIVING and d.motors == (0, 0)
    assert pilot.step(snap(1000)).phase is Phase.DRIVING  # confirmed: the servo's 75 ms now
    assert pilot.step(snap(1060)).phase is Phase.DRIVING
    assert pilot.step(snap(1080)).phase is Phase.DONE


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


@pytest.mark.parametrize("config", [SMOOTH, BRISK], ids=["smooth", "brisk"])
def test_a_wall_where_the_plan_has_a_crossing_stops_the_robot_at_once(config: PilotConfig) -> None:
    # Lost onto a station's stub (the harsh noise's beside-start B seed 5: a back-up swung 20
    # degrees, the spin met the stub, the follow drove into the station), the robot stops on
    # the button instead of taking the wall for a crossing and pushing against it.
    pilot = Pilot({"A": "FFR", "B": "FFR"}, config)
    pilot.step(snap(0, middle=True, dips=GO))
    assert pilot.step(snap(600, middle=True)).motors != (0, 0)
    d = pilot.step(snap(620, middle=True, button=True))
    assert d.phase is Phase.FAILED and d.motors == (0, 0) and d.progress.done == 0
    assert d.failure is not None
    assert "the claw touched a wall where the plan has a crossing" in d.failure
    assert "command 1 of 3" in d.failure


def test_the_seed_takes_the_button_for_the_end_of_any_command_as_it_did() -> None:
    pilot = Pilot({"A": "FFR", "B": "FFR"}, SEED)
    pilot.step(snap(0, middle=True, dips=GO))
    pilot.step(snap(600, middle=True))
    d = pilot.step(snap(620, middle=True, button=True))
    assert d.phase is Phase.DRIVING and d.progress.done == 1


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


def test_w_after_w_fails() -> None:
    script = Scripted(Pilot({"A": "WW", "B": "WW"}, SEED))
    d = script.run()
    assert d.phase is Phase.FAILED and d.motors == (0, 0)
    assert d.failure is not None and "W cannot follow W" in d.failure


def test_w_at_the_end_of_the_plan_only_backs_up() -> None:
    script = _run("FGW", SEED)
    assert script.steps()[2:] == ["back", "done"]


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
