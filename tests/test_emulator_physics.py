"""Physics sanity: straight lines, turns on the spot, the dead band, contact with the course."""

from __future__ import annotations

import math

import pytest

from aksen_bridge.emulator import EventKind, RobotSpec, World
from aksen_bridge.emulator.robot import pwm_to_speed
from aksen_bridge.testing import place, quiet

pytestmark = pytest.mark.parallel_safe


def run(world: World, ms: int, left: int, right: int) -> None:
    world.robot.set_pwm(left, right)
    for t in range(0, ms, 2):
        world.step(t, 2)


def test_equal_pwm_drives_straight_without_mismatch() -> None:
    world = World(quiet())
    x0, y0 = world.robot.x, world.robot.y
    run(world, 2000, 6, 6)
    assert world.robot.heading == math.pi / 2
    assert abs(world.robot.x - x0) < 1e-9
    assert 0.15 < world.robot.y - y0 < 0.22  # about 0.1 m/s for 2 s, less the motor lag


def test_equal_pwm_drifts_only_as_configured() -> None:
    mismatch = 0.05
    spec = RobotSpec(gain_mismatch=mismatch)
    world = World(quiet(robot=spec))
    run(world, 1000, 6, 6)
    v = pwm_to_speed(6, spec)
    expected = -(v * mismatch) / spec.track  # rad/s once the wheels are up to speed
    turned = world.robot.heading - math.pi / 2
    lag = spec.motor_tau_ms / 1000
    assert turned < 0  # the slower right wheel turns the robot right
    assert abs(turned - expected * (1.0 - lag)) < abs(expected) * 0.1


def test_opposite_pwm_turns_on_the_spot() -> None:
    world = World(quiet())
    x0, y0 = world.robot.x, world.robot.y
    run(world, 1000, 6, -6)
    assert math.hypot(world.robot.x - x0, world.robot.y - y0) < 1e-6
    assert world.robot.heading < math.pi / 2 - 1.0  # a clockwise turn of well over 1 rad


def test_dead_band_does_not_move() -> None:
    world = World(quiet())
    x0, y0 = world.robot.x, world.robot.y
    run(world, 1000, 2, -2)
    assert (world.robot.x, world.robot.y) == (x0, y0)


def test_barrier_is_a_collision_and_stops_the_robot() -> None:
    world = World(quiet())  # seed course, start A = cell 64; cell 50 (two ahead) is blocked
    run(world, 8000, 8, 8)
    collisions = [e for e in world.events if e.kind is EventKind.COLLISION]
    assert [e.cell for e in collisions] == [50]
    assert "barrier" in collisions[0].detail
    _bx, by = world.geometry.crossing(50)
    assert world.robot.y < by - world.scenario.layout.barrier_size / 2 - 0.12
    assert not world.button


def test_button_closes_at_a_station_wall_without_a_collision() -> None:
    world = World(quiet())
    x, y = world.geometry.crossing(56)  # station on the left border, row 8: its wall is at -x
    place(world, x + 0.1, y, 180.0)
    run(world, 3000, 5, 5)
    kinds = [e.kind for e in world.events]
    assert EventKind.STATION_CONTACT in kinds
    assert EventKind.COLLISION not in kinds
    assert world.button
    assert world.inputs(0).digital & 1
    run(world, 500, 0, 0)
    assert world.button  # still at the wall with the motors off
    run(world, 1000, -5, -5)
    assert not world.button


def test_body_against_a_station_wall_is_a_collision() -> None:
    world = World(quiet())
    x, y = world.geometry.crossing(14)  # station on the left border, row 2
    place(world, x + 0.1, y + 0.15, 180.0)  # off the stub: the claw misses, the body hits
    run(world, 4000, 6, 6)
    assert [(e.kind, e.cell) for e in world.events if e.kind is not EventKind.LINE_LOST] == [
        (EventKind.COLLISION, 14)
    ]
    assert "body hit station_wall" in world.collisions[0].detail


def test_leaving_the_course_is_an_event() -> None:
    world = World(quiet())
    place(world, world.robot.x, world.robot.y, -90.0)  # facing off the near edge
    run(world, 3000, 8, 8)
    assert EventKind.LEFT_COURSE in [e.kind for e in world.events]
    assert not world.geometry.on_course(world.robot.x, world.robot.y)
