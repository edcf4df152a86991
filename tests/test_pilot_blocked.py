"""A follow that finds no crossing stops the robot: pushing against a barrier, or lost on a line
that leads to one, a robot would otherwise stall its motors until the command's timeout."""

from __future__ import annotations

import asyncio

import pytest
from pilot_helpers import GO, snap

from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import catalogue
from aksen_bridge.job import job as job_module
from aksen_bridge.job import run_on_emulator
from aksen_bridge.pilot import LossyConfig, Phase, Pilot, PilotConfig, Profile

pytestmark = pytest.mark.parallel_safe


@pytest.mark.parametrize("profile", [Profile.SEED, Profile.SMOOTH, Profile.BRISK])
def test_a_follow_without_a_crossing_stops_and_fails_after_the_follow_timeout(
    profile: Profile,
) -> None:
    config = PilotConfig(profile=profile, follow_timeout_ms=2000, lossy=LossyConfig(enabled=False))
    pilot = Pilot({"A": "FF", "B": "FF"}, config)
    pilot.step(snap(0, middle=True, dips=GO, counts=(0, 0)))
    for t in range(20, 2020, 20):  # on the line, no crossing: still driving
        d = pilot.step(snap(t, middle=True, counts=(0, 0)))
        assert d.phase is Phase.DRIVING, t
        assert d.motors != (0, 0), t
    d = pilot.step(snap(2040, middle=True, counts=(0, 0)))
    assert d.phase is Phase.FAILED
    assert d.motors == (0, 0)
    assert d.failure is not None
    assert "no crossing within 2000 ms" in d.failure and "blocked or lost" in d.failure
    assert "command 1 of 2, 'F'" in d.failure


def _follow_until_it_ends(period_ms: int, until_ms: int) -> tuple[int, str | None]:
    """brisk following one straight line with no crossing on it: when it stopped, and why."""
    config = PilotConfig(profile=Profile.BRISK, lossy=LossyConfig(enabled=False))
    pilot = Pilot({"A": "FF", "B": "FF"}, config)
    pilot.step(snap(0, middle=True, dips=GO, counts=(0, 0)))
    for t in range(period_ms, until_ms, period_ms):
        d = pilot.step(snap(t, middle=True, counts=(0, 0)))
        if d.phase is not Phase.DRIVING:
            assert d.motors == (0, 0)
            return t, d.failure
        assert d.motors != (0, 0), t
    return until_ms, None


def test_brisk_stops_a_follow_at_full_speed_after_three_straight_runs_time() -> None:
    """A claw against a barrier presses no button: on a clean link, with the line in view, a
    follow that took three times the robot's straight run (here the tuned robot's 1545 ms: none
    learned yet) stops, long before the follow timeout."""
    stopped, failure = _follow_until_it_ends(20, 10_000)
    assert 3 * 1545 < stopped <= 3 * 1545 + 20
    assert failure is not None
    assert "3 x a straight run's time" in failure and "blocked or lost" in failure
    # Reports 40 ms apart: a crossing may show late, so the follow cannot tell a long cell
    # from a blocked one, and only the follow timeout stops it.
    stopped, failure = _follow_until_it_ends(40, 12_000)
    assert stopped > 10_000
    assert failure is not None and "no crossing within 10000 ms" in failure


def test_a_map_that_misses_a_barrier_stops_the_robot_at_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The map the team typed has crossing 50 open; the course has a barrier there. The plan
    drives into it: the claw meets the barrier once and the robot stops within the follow
    timeout, where it used to push for the whole command timeout (30 s); brisk, the default,
    stops it after three straight runs' time, 5.4 s before the follow timeout would."""
    world = catalogue.course("seed", "A")
    assert world.cells[50] == "x"
    wrong = world.model_copy(update={"cells": world.cells[:50] + "." + world.cells[51:]})
    planned = job_module.plans_and_start
    monkeypatch.setattr(job_module, "plans_and_start", lambda _course, *rest: planned(wrong, *rest))
    config = RobotConfig()
    result, emulator = asyncio.run(run_on_emulator(world, config=config, seed=0))
    assert not result.success
    assert result.failure is not None and "blocked or lost" in result.failure
    assert result.collisions is not None and len(result.collisions) == 1
    assert result.sim_time_s is not None
    assert result.sim_time_s < 4 + config.pilot.follow_timeout_ms / 1000
    assert "3 x a straight run's time" in result.failure
    assert result.sim_time_s < 4 + 3 * 1.545
    robot = emulator.world.robot
    assert robot.v_left == robot.v_right == 0.0
