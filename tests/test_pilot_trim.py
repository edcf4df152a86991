"""brisk's back-up out of a station is driven blind, so a weaker wheel turns it. The pilot learns
the wheels' mismatch from what its steering takes off one wheel on straight runs and trims the
back-up by it, beyond a tolerance that leaves the robot the timings were tuned on as it was
(docs/pilot.md, brisk: "A weaker wheel")."""

from __future__ import annotations

import asyncio

import pytest
from pilot_helpers import line_view, straight_run

from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import NoiseLevels, RobotSpec
from aksen_bridge.job import JobResult, run_on_emulator
from aksen_bridge.link import Report
from aksen_bridge.pilot import Decision, PilotConfig, Profile
from aksen_bridge.pilot._commands import wheel_trim
from aksen_bridge.pilot._motion import BACKWARD, drive
from aksen_bridge.pilot._steps import Back, Context
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

BRISK = PilotConfig(profile=Profile.BRISK)


def _brisk(**tuning: object) -> PilotConfig:
    return BRISK.model_copy(update={"brisk": BRISK.brisk.model_copy(update=tuning)})


def test_straight_runs_tell_which_wheel_is_weaker_and_by_how_much() -> None:
    # The rule of three straight runs alone: the early estimate (below) never trusted.
    ctx = Context(config=_brisk(early_trim_tolerance=99.0), wiring=Wiring(), smooth=True)
    assert wheel_trim(ctx) == 0.0  # nothing known yet: the back-up as tuned
    # The line held a little left of the middle: the steering runs the left wheel 2 units
    # slower than the right on every cycle, as a weaker right wheel needs.
    straight_run(ctx, 1500, position=-0.24)
    assert ctx.motors == (8, 10)
    straight_run(ctx, 1500, position=-0.24)
    assert wheel_trim(ctx) == 0.0  # two runs: not yet trusted
    straight_run(ctx, 1500, position=-0.24)
    assert wheel_trim(ctx) == pytest.approx(-2.0)
    # The mean over every cycle of the straight runs so far.
    straight_run(ctx, 1500, position=0.24)
    assert wheel_trim(ctx) == pytest.approx((3 * -2.0 + 2.0) / 4)


def test_before_three_straight_runs_only_a_mismatch_far_beyond_the_tuned_robots_is_trusted() -> (
    None
):
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    # One unit a cycle (a 12 % mismatch, about): within early_trim_tolerance, no trim yet.
    straight_run(ctx, 1500, position=-0.1)
    assert (ctx.steer_runs, wheel_trim(ctx)) == (1, 0.0)
    # Two units a cycle: beyond it, trusted from the first run on. Each follow's first
    # 800 ms (early_trim_skip_ms) are left out: 35 of its 74 cycles count.
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    straight_run(ctx, 1500, position=-0.24)
    assert (ctx.early_sum, ctx.early_cycles) == (-70, 35)
    assert wheel_trim(ctx) == pytest.approx(-2.0)
    # Fewer than early_trim_cycles cycles at cruise: nothing trusted.
    ctx = Context(config=_brisk(early_trim_cycles=36), wiring=Wiring(), smooth=True)
    straight_run(ctx, 1500, position=-0.24)
    assert wheel_trim(ctx) == 0.0
    # Once three straight runs have shown it, their mean rules, with the narrower tolerance.
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    straight_run(ctx, 1500, position=-0.24)
    for _ in range(3):
        straight_run(ctx, 1500, position=-0.1)
    assert wheel_trim(ctx) == pytest.approx((-148 - 3 * 74) / (4 * 74))


def test_a_mismatch_like_the_tuned_robots_leaves_the_back_up_as_tuned() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    ctx.steer_runs, ctx.steer_cycles = 3, 100
    ctx.steer_sum = -40  # the emulated robot's 2 % learned with noise (0 to 0.30 seen)
    assert wheel_trim(ctx) == 0.0
    ctx.steer_sum = -41
    assert wheel_trim(ctx) == pytest.approx(-0.41)


def test_a_run_the_lossy_cap_slowed_teaches_nothing() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    ctx.report_gap_ms = 60.0  # the lossy-link cap drives slower: its steering is its own
    ctx.fastest_gap_ms = 60
    straight_run(ctx, 1500, position=-0.24)
    assert ctx.steer_runs == 0
    assert ctx.segment_ms is not None  # (the run itself counted: it ended on its crossing)


def _backing(trim: float, cycles: int = 10) -> list[tuple[int, int]]:
    """The motors of a back-up's first ``cycles`` cycles, trimmed by ``trim``."""
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    back = Back(drive(BACKWARD, 10), after_edge_ms=5000, fallback_ms=5000, trim=trim)
    back.begin(ctx, line_view(0))
    seen = []
    for now in range(20, 20 * (cycles + 1), 20):
        assert not back.tick(ctx, line_view(now))
        seen.append(ctx.motors)
    return seen


def test_the_back_up_takes_the_trim_off_the_faster_wheel_spread_over_the_cycles() -> None:
    seen = _backing(-2.4)
    assert {right for _, right in seen} == {-10}
    assert sum(left for left, _ in seen) == -10 * 10 + 24  # 7.6 units backward on average
    assert {left for left, _ in seen} == {-7, -8}
    seen = _backing(0.5)
    assert {left for left, _ in seen} == {-10}
    assert sum(right for _, right in seen) == -10 * 10 + 5


def _run(
    gain_mismatch: float, seed: int, pilot: PilotConfig = BRISK, course: str = "seed-job"
) -> tuple[JobResult, set[tuple[int, int]]]:
    """``course`` from A (seed-job's W backs out of the station before an R), and the motors
    of the back-ups."""
    backing: set[tuple[int, int]] = set()

    def watch(decision: Decision, report: Report) -> None:
        if decision.progress.step == "back":
            backing.add(decision.motors)

    result, _ = asyncio.run(
        run_on_emulator(
            catalogue.course(course, "A"), profile="brisk", strategy="fast", seed=seed,
            robot=RobotSpec(gain_mismatch=gain_mismatch), noise=NoiseLevels(),
            config=RobotConfig(pilot=pilot), on_progress=watch, direct=True,
        )
    )  # fmt: skip
    return result, backing


@pytest.mark.parametrize("seed", [0, 1])
def test_a_robot_with_a_30_percent_weaker_wheel_backs_out_straight_and_delivers(
    seed: int,
) -> None:
    result, backing = _run(0.3, seed)
    assert result.success, result.failure
    assert not result.collisions
    assert {left for left, _ in backing} == {-7, -8}  # trimmed: 7.6 of the right wheel's 10
    # Untrimmed, the back-up swung far enough that the quarter spin found no line.
    untrimmed = _brisk(trim_tolerance=99.0, early_trim_tolerance=99.0)
    result, backing = _run(0.3, seed, untrimmed)
    assert backing == {(-10, -10)}
    assert not result.success
    assert "no line found" in (result.failure or "")


@pytest.mark.parametrize("seed", [0, 1])
def test_before_its_first_straight_run_a_30_percent_weaker_wheel_backs_out_trimmed(
    seed: int,
) -> None:
    """The seed course from A backs out of two stations before its first F F: only the early
    estimate can trim those back-ups, and without it the robot is lost after them."""
    result, backing = _run(0.3, seed, course="seed")
    assert result.success, result.failure
    assert not result.collisions
    assert any(left > -10 for left, _ in backing)  # the right wheel's 10, the left's less
    result, backing = _run(0.3, seed, _brisk(early_trim_tolerance=99.0), course="seed")
    assert not result.success
    assert "lost" in (result.failure or "") or "no line found" in (result.failure or "")


@pytest.mark.parametrize("course", ["seed-job", "seed"])
def test_the_robot_the_timings_were_tuned_on_backs_out_untrimmed(course: str) -> None:
    result, backing = _run(RobotSpec().gain_mismatch, seed=0, course=course)
    assert result.success, result.failure
    assert backing == {(-10, -10)}
