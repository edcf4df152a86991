from __future__ import annotations

import pytest
from conftest import SEED_CELLS, courses
from hypothesis import given, settings

from aksen_bridge.config import CostModel
from aksen_bridge.courses import Course, catalogue
from aksen_bridge.planner import PlanError, plan
from aksen_bridge.planner._costs import command_time
from aksen_bridge.planner.checker import check_plan

pytestmark = pytest.mark.parallel_safe

CUT_OFF = "cut off from the start by blocked crossings"


def test_seed_course_from_a_serves_the_left_half_in_ascending_order() -> None:
    result = plan(Course.parse(SEED_CELLS, "A"), "seed")
    assert result.stations == (2, 14, 56)
    assert [(u.station, u.reason) for u in result.unreachable] == [
        (4, CUT_OFF),
        (20, CUT_OFF),
        (62, CUT_OFF),
    ]
    assert result.commands == "FRLFFLRFFFRLGWRLFFFLRFFRLGWRLFFLRFFLGWRFFLRFFRLGWLGWR"
    assert result.path[0] == 64 and result.path[-1] == 64


def test_seed_course_from_b() -> None:
    result = plan(Course.parse(SEED_CELLS, "B"), "seed")
    assert result.stations == (4, 20, 62)
    assert {u.station for u in result.unreachable} == {2, 14, 56}


@pytest.mark.parametrize("start", ["A", "B"])
def test_fast_is_not_slower_than_seed_on_the_seed_course(start: str) -> None:
    course = Course.parse(SEED_CELLS, start)
    assert plan(course).expected_time_s <= plan(course, "seed").expected_time_s


def test_fast_is_the_default_strategy() -> None:
    assert plan(Course.parse(SEED_CELLS, "A")).strategy == "fast"


def test_unknown_strategy() -> None:
    with pytest.raises(PlanError, match="unknown strategy 'slow'; known: fast, seed"):
        plan(Course.parse(SEED_CELLS, "A"), "slow")


def test_delivery_rules_place_the_g_commands() -> None:
    # Drop on every station, pick up on the depot between trips, none after the last trip.
    result = plan(catalogue.course("open", "A"))
    grips = [s for s in result.steps if s.command == "G"]
    served = len(result.stations)
    assert len(grips) == 2 * served - 1
    assert [s.cell for s in grips if s.cell != 64] == list(result.stations)
    assert result.steps[-1].command != "G"
    assert result.steps[-1].cell == 64


def test_every_station_is_left_with_w() -> None:
    result = plan(catalogue.course("maze", "B"))
    commands = result.commands
    for i, step in enumerate(result.steps):
        if step.command == "G" and step.cell in result.stations:
            assert commands[i + 1] == "W"


def test_w_steps_expect_the_reversed_heading_on_the_crossing_backed_onto() -> None:
    result = plan(Course.parse(SEED_CELLS, "B"), "seed")
    i = result.commands.index("GW")
    station, backed = result.steps[i], result.steps[i + 1]
    assert station.cell == 4 and station.heading == "north"
    assert backed.cell == 11 and backed.heading == "south"


def test_no_reachable_station_gives_an_empty_plan_with_reasons() -> None:
    result = plan(catalogue.course("sealed", "A"))
    assert result.commands == "" and result.stations == () and result.path == (64,)
    assert result.expected_time_s == 0
    reasons = {u.station: u.reason for u in result.unreachable}
    assert reasons == {
        2: CUT_OFF,
        4: "its line comes from cell 11, which is not a free crossing",
        14: "its line comes from cell 15, which is not a free crossing",
        20: "its line comes from cell 19, which is not a free crossing",
    }
    assert result.reason is not None and result.reason.startswith("no station is reachable")


def test_a_course_without_stations() -> None:
    result = plan(Course.parse("." * 70, "A"))
    assert result.commands == "" and result.reason == "the job names no station"


def test_a_job_limits_the_stations() -> None:
    result = plan(catalogue.course("seed-job", "A"))
    assert result.stations == (2,)
    assert [u.station for u in result.unreachable] == [62]


def test_station_right_behind_the_start_is_reached_by_turning_on_a_neighbour() -> None:
    # Facing north on the centre, the station is behind: out, W back facing it, in, lone W.
    course = Course.build(cells="x.x...xFx", columns=3, rows=3, start=4)
    for strategy in ("seed", "fast"):
        result = plan(course, strategy)
        assert result.commands == "FWFGW"
        assert result.path == (4, 1, 4, 7, 4)
        assert check_plan(course, result.commands).ok


def test_stations_beside_the_depot_on_both_sides() -> None:
    # A lone W backs out of the first and turns round, so the second lies straight ahead.
    course = Course.build(cells="x.xF.Fx.x", columns=3, rows=3, start=4)
    result = plan(course)
    assert result.commands == "LGWGFGW"
    assert [(s.cell, s.heading) for s in result.steps[2:4]] == [(4, "east"), (4, "east")]


def test_station_behind_with_nowhere_to_turn_is_unreachable() -> None:
    course = Course.build(cells="xxxx.xxFx", columns=3, rows=3, start=4)
    for strategy in ("seed", "fast"):
        result = plan(course, strategy)
        assert result.stations == ()
        assert "right behind the robot" in result.unreachable[0].reason


def test_fast_orders_trips_to_turn_without_w_on_the_depot() -> None:
    # On the beside-start course fast saves the turn-arounds the seed's order forces.
    course = catalogue.course("beside-start", "A")
    every_gain = CostModel(min_gain_s=0, min_gain_fraction=0)  # the gain is about half a second
    assert plan(course, costs=every_gain).expected_time_s < plan(course, "seed").expected_time_s


def test_fast_keeps_the_seed_plan_for_a_gain_the_model_cannot_resolve() -> None:
    course = catalogue.course("beside-start", "A")
    seed = plan(course, "seed")
    for margin, same in ((0.0, False), (1.0, True)):  # the model's gain there: 0.58 s
        fast = plan(course, costs=CostModel(min_gain_s=margin, min_gain_fraction=0))
        assert fast.strategy == "fast"
        assert (fast.commands == seed.commands) is same
    large_gain = catalogue.course("wide", "A")  # 1.7 s of 87 s: over 1 %
    assert plan(large_gain).commands != plan(large_gain, "seed").commands


def test_fast_prefers_fewer_turns_among_shortest_paths() -> None:
    # The seed's lowest-index walk back from the station zigzags round the two blocks.
    course = Course.build(
        cells=".x..F" + "....." * 2 + "x...." + ".....", columns=5, rows=5, start=20
    )
    # Every gain taken: fast's is 0.4 s, under min_gain_s.
    fast = plan(course, costs=CostModel(min_gain_s=0, min_gain_fraction=0))
    seed = plan(course, "seed")
    assert seed.commands == "RLFFRFFLGWRFFLFFR"
    assert fast.commands == "RFFFLFFFGWRFFLFFR"
    assert len(fast.path) == len(seed.path)
    assert fast.expected_time_s < seed.expected_time_s


def test_expected_time_follows_the_cost_model() -> None:
    costs = CostModel(
        segment_s=1,
        turn_s=10,
        start_turn_s=10,
        approach_s=0,
        turnaround_s=100,
        cross_turn_s=10,
        three_point_s=20,
        claw_s=1000,
        station_s=0,
        pickup_s=0,
        plan_s=0,
    )
    assert command_time("F", costs) == 1
    assert command_time("LR", costs) == 22
    assert command_time("WL", costs) == 100 + 11
    assert command_time("WF", costs) == 100 + 21
    assert command_time("GWG", costs) == 1000 + 120 + 1000
    assert command_time("W", costs) == 120
    result = plan(Course.parse(SEED_CELLS, "A"), costs=costs)
    assert result.expected_time_s == command_time(result.commands, costs)


def test_the_measured_figures_are_charged_where_the_time_goes() -> None:
    costs = CostModel(
        segment_s=1, turn_s=0, approach_s=0.5, turnaround_s=0, cross_turn_s=0, three_point_s=0,
        claw_s=0, station_s=10, pickup_s=100, plan_s=-0.25,
    )  # fmt: skip
    assert command_time("FF", costs) == 2 - 0.25  # the plan's start and end, once
    assert command_time("FL", costs) == 2 + 0.5 - 0.25  # slowing before the turn
    assert command_time("WL", costs) == 1 - 0.25  # a crossing turn after W: standing still
    # G alternate: a station first (the wall beyond the segment), then the depot.
    assert command_time("FGWFGF", costs) == 3 + 10 + 100 - 0.25


def test_the_cost_model_changes_the_fast_plan() -> None:
    course = catalogue.course("open", "B")
    cheap_turns = plan(course, costs=CostModel(turn_s=0.0))
    dear_turns = plan(course, costs=CostModel(turn_s=5.0))
    assert cheap_turns.commands != dear_turns.commands


def test_plans_on_a_large_grid() -> None:
    from aksen_bridge.benchmarks.planner import big_course

    course = big_course(40, 8)
    fast, seed = plan(course), plan(course, "seed")
    assert len(fast.stations) == 8
    assert check_plan(course, fast.commands).ok
    assert fast.expected_time_s <= seed.expected_time_s


@settings(max_examples=150, deadline=None)
@given(courses())
def test_random_courses_plan_checks_out_and_fast_is_never_slower(course: Course) -> None:
    seed, fast = plan(course, "seed"), plan(course, "fast")
    for result in (seed, fast):
        check = check_plan(course, result.commands, result.stations)
        assert check.ok, (result.strategy, result.commands, check.error)
        assert check.trace == tuple((s.cell, s.heading) for s in result.steps)
        served = set(result.stations)
        missed = {u.station for u in result.unreachable}
        assert served | missed == set(course.targets) and not served & missed
    assert set(seed.stations) <= set(fast.stations)
    if set(seed.stations) == set(fast.stations):
        assert fast.expected_time_s <= seed.expected_time_s + 1e-9


@settings(max_examples=60, deadline=None)
@given(courses(max_side=6))
def test_random_courses_with_other_costs(course: Course) -> None:
    costs = CostModel(segment_s=1.0, turn_s=3.0, turnaround_s=0.5, claw_s=0.0)
    seed, fast = plan(course, "seed", costs), plan(course, "fast", costs)
    assert check_plan(course, fast.commands, fast.stations).ok
    if set(seed.stations) == set(fast.stations):
        assert fast.expected_time_s <= seed.expected_time_s + 1e-9


def test_the_planner_imports_no_io_layer() -> None:
    import subprocess
    import sys

    code = (
        "import sys, aksen_bridge.planner, aksen_bridge.planner.checker, aksen_bridge.planner.svg;"
        "bad = [m for m in sys.modules if m.split('.')[1:2] and m.split('.')[0] == 'aksen_bridge'"
        " and m.split('.')[1] in ('link', 'emulator', 'pilot', 'service', 'protocol')];"
        "print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
