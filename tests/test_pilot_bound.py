"""The physical limit (pilot.mission_bound): the arithmetic of its parts on hand-made plans.
That no run beats it is tests/test_job.py's (whole lockstep deliveries)."""

from __future__ import annotations

import math

import pytest

from aksen_bridge.pilot import Kinematics, command_shares, mission_bound

pytestmark = pytest.mark.parallel_safe

K = Kinematics()
V = K.max_speed


def test_an_empty_plan_takes_no_time() -> None:
    bound = mission_bound("", K)
    assert bound.total_s == 0.0


def test_one_straight_segment_is_the_way_to_where_the_sensors_see_the_crossing() -> None:
    bound = mission_bound("F", K)
    assert bound.path_m == pytest.approx(K.spacing - K.lead)
    assert bound.lag_s == pytest.approx(K.lag_s)  # one start from rest
    assert bound.total_s == pytest.approx((K.spacing - K.lead) / V + K.lag_s)


def test_a_turn_on_the_way_costs_its_rotation_less_the_corner_it_cuts() -> None:
    straight = mission_bound("FFF", K)
    turned = mission_bound("FLF", K)
    quarter_s = (math.pi / 2) * (K.track / 2) / V
    cut = math.hypot(K.lead - K.band, K.lead - K.band)
    saving_s = (2 * K.lead - cut) / V
    assert turned.turns == 1
    assert turned.total_s - straight.total_s == pytest.approx(quarter_s - saving_s)
    # The sensors see the crossing a row ahead of the axle: the robot cuts more than the
    # quarter turn costs, so a turn on the way is no slower than going straight.
    assert turned.total_s < straight.total_s + quarter_s


def test_a_turn_from_rest_on_the_crossing_cuts_no_corner_before_it() -> None:
    from_rest = mission_bound("LF", K)
    on_the_way = mission_bound("FLF", K)
    assert from_rest.path_m - (on_the_way.path_m - K.spacing) > 0.0


def test_a_delivery_drives_to_the_wall_and_stops_as_long_as_the_servo_needs() -> None:
    bound = mission_bound("FGW", K)
    assert bound.claw_s == pytest.approx(K.claw_s)
    # To the wall (the claw reaches past the station's crossing), then back to the start.
    assert bound.path_m == pytest.approx(2 * (K.spacing + K.wall_offset) - K.lead)
    assert bound.turnaround_s == 0.0  # backing out: no rotation, and it stood already


def test_the_claw_must_face_the_next_station_so_a_straight_run_back_spins_once() -> None:
    # Out, back to the depot and on past it to the station behind, with no quarter turn to
    # change the robot's facing: backing out of the first station it faces away from the
    # second, so the one W must be a half turn.
    bound = mission_bound("FGWGFG", K)
    half_s = math.pi * (K.track / 2) / V
    assert bound.spins == 1
    assert bound.turnaround_s == pytest.approx(half_s)


def test_two_reversals_or_a_quarter_turn_let_the_robot_come_round_without_spinning() -> None:
    assert mission_bound("FGWGWFG", K).spins == 0
    bound = mission_bound("FGWGLG", K)
    assert bound.spins == 0
    assert bound.turnaround_s == 0.0


PLANS = ["F", "FRLFLRFFFFRLGWRLFFFFLRFFR", "FLGWRGWRLFLRFFFLGWRFFFLRFFRGWLFFLRF", "FGWGFG", "LFWF"]


@pytest.mark.parametrize("plan", PLANS)
def test_the_commands_shares_add_up_to_the_bound_and_none_is_negative(plan: str) -> None:
    shares = command_shares(plan, K)
    assert len(shares) == len(plan)
    assert sum(shares) == pytest.approx(mission_bound(plan, K).total_s)
    assert min(shares) > 0.0


def test_a_command_s_share_runs_from_where_the_sensors_see_one_crossing_to_the_next() -> None:
    shares = command_shares("FFFF", K)
    # From rest to where the row sees the first crossing, then a cell each: where the pilot's
    # F ends, not the bound's walk (which stands the axle on each crossing).
    assert shares[0] == pytest.approx((K.spacing - K.lead) / V + K.lag_s)
    assert shares[1:] == pytest.approx([K.spacing / V] * 3)
    # A turn: from the crossing it turns at, seen, to the next one, seen, round the corner.
    cut = math.hypot(K.lead - K.band, K.lead - K.band)
    quarter_s = (math.pi / 2) * (K.track / 2) / V
    turned = command_shares("FLF", K)
    assert turned[1] == pytest.approx((K.spacing - 2 * K.lead + cut) / V + quarter_s)


def test_the_command_into_a_station_ends_at_the_wall_and_the_claw_stop_is_the_g() -> None:
    shares = command_shares("FGW", K)
    assert shares[0] == pytest.approx((K.spacing + K.wall_offset) / V + K.lag_s)
    assert shares[1] == pytest.approx(K.claw_s + K.lag_s)  # the servo, then a start from rest
