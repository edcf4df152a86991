"""brisk's reversed turnaround over the whole stack, lockstep: a W at a station wall before a
quarter turn backs straight out onto the crossing behind and spins the quarter turn there the
other way (docs/pilot.md, brisk), and the robot comes out on the line the plan means."""

from __future__ import annotations

import asyncio

import pytest

from aksen_bridge.benchmarks.pilot import HARSH
from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import NoiseLevels, RobotSpec
from aksen_bridge.job import JobResult, run_on_emulator
from aksen_bridge.link import Report
from aksen_bridge.pilot import Decision

pytestmark = pytest.mark.parallel_safe


def _run(
    course: str, start: str, seed: int, *, harsh: bool = False
) -> tuple[JobResult, list[str], tuple[float, float], tuple[float, float]]:
    """The result, the pilot's steps in order (repeats collapsed), the robot's final axle
    position and the depot crossing's, in metres."""
    steps: list[str] = []

    def watch(decision: Decision, report: Report) -> None:
        step = decision.progress.step
        if not steps or steps[-1] != step:
            steps.append(step)

    noise = NoiseLevels(sensor_sd=HARSH["sensor_sd"], wheel_sd=HARSH["wheel_sd"])
    robot = RobotSpec(gain_mismatch=HARSH["gain_mismatch"])
    result, emulator = asyncio.run(
        run_on_emulator(
            catalogue.course(course, start), profile="brisk", seed=seed, on_progress=watch,
            noise=noise if harsh else None, robot=robot if harsh else None,
        )
    )  # fmt: skip
    world = emulator.machine.world
    return result, steps, (world.robot.x, world.robot.y), world.geometry.crossing(world.start_cell)


def test_a_w_before_a_turn_backs_out_and_comes_out_on_the_way_back_to_the_depot() -> None:
    # seed-job from B is FRGWL: to the station, drop, then W L back to the depot, where the
    # plan ends with the side sensors on the depot's crossing.
    result, steps, (x, y), (depot_x, depot_y) = _run("seed-job", "B", 0)
    assert result.success, result.failure
    assert result.collisions == []
    # Backed out and spun the quarter turn the other way (the old heading's right): no half
    # turn at the wall, no back-off.
    assert steps[steps.index("back") + 1] == "turn-right"
    assert "u-turn" not in steps and "back-off" not in steps
    # On the depot's column line, the axle a sensor row's length short of the crossing.
    assert abs(x - depot_x) < 0.02
    assert 0.03 < y - depot_y < 0.12


def test_a_w_before_f_still_spins_round_at_the_wall() -> None:
    # split from A has a GWF: backing through the crossing behind would need a backward
    # follow with the sensor row trailing, so that W keeps the half turn.
    result, steps, _, _ = _run("split", "A", 0)
    assert result.success, result.failure
    assert "back" in steps and "u-turn" in steps


@pytest.mark.slow
@pytest.mark.parametrize(("course", "start"), [("seed-job", "B"), ("single", "B")])
def test_reversed_turnarounds_deliver_at_the_harsh_noise(course: str, start: str) -> None:
    # Harsh noise (docs/emulator.md): 6 % gain mismatch and 8 % wheel noise swing the blind
    # back-up by up to 15 degrees; the spin's blind time keeps the old line from being taken
    # again and its debounce from the spin's end keeps the old line from counting as a crossing.
    for seed in range(8):
        result, steps, _, _ = _run(course, start, seed, harsh=True)
        assert result.success, (seed, result.failure)
        assert result.collisions == [], seed
        assert "back" in steps, seed


def _course(name: str, max_speed: float, tolerance: float) -> JobResult:
    config = RobotConfig()
    brisk = config.pilot.brisk.model_copy(update={"speed_tolerance": tolerance})
    config = config.model_copy(update={"pilot": config.pilot.model_copy(update={"brisk": brisk})})
    result, _ = asyncio.run(
        run_on_emulator(
            catalogue.course(name, "A"), profile="brisk", seed=0, config=config,
            robot=RobotSpec(max_speed=max_speed),
        )
    )  # fmt: skip
    return result


@pytest.mark.slow
@pytest.mark.parametrize(
    ("max_speed", "name"), [(0.15, "maze"), (0.26, "seed")], ids=["25%-slower", "30%-faster"]
)
def test_a_robot_faster_or_slower_than_tuned_backs_out_as_far_and_delivers(
    max_speed: float, name: str
) -> None:
    """The back-up and the blind spins are timed for the emulated robot's 0.2 m/s; a real one
    on a fresh or a tired battery is not that robot. Its own first back-up (the time to the
    station's border line) tells the pilot how much longer or shorter to back out and spin.
    (A slower robot with fixed timings now finds its way on the seed course, since an arc
    turn's debounce runs from its end and the costs are fitted in pairs; on the maze it goes
    astray at every seed tried.)"""
    adapted = _course(name, max_speed, 0.1)
    assert adapted.success, adapted.failure
    assert not adapted.collisions
    fixed = _course(name, max_speed, 0.5)  # the same timings whatever the robot: it goes astray
    assert not fixed.success
