"""Reliability as a user meets it, with real processes and real time: what the link-safety
figures of docs/reliability.md rest on."""

from __future__ import annotations

import asyncio

import pytest

from aksen_bridge.benchmarks.faults import run_case, watchdog_after_kill
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import ByteFaults, FaultPlan
from aksen_bridge.job import run_on_emulator


@pytest.mark.slow
def test_the_watchdog_stops_the_motors_after_the_host_is_killed() -> None:
    # A host process drives the emulator over a pty and dies by SIGKILL: nothing sends a
    # stop, so only the board's watchdog can. It must fire within its TTL (300 ms) plus the
    # frame that was on the wire; the bound leaves room for a loaded machine.
    figures = watchdog_after_kill()
    assert figures["moving_at_kill"]
    assert figures["kill_to_motors_off_ms"] is not None
    assert figures["kill_to_motors_off_ms"] <= 450


@pytest.mark.parallel_safe
@pytest.mark.parametrize("rate", [0.01, 0.10])
def test_under_byte_noise_nothing_stale_twice_or_forged_reaches_the_motors(rate: float) -> None:
    # Drops and corruption at ``rate`` per byte, both ways, through the whole stack in
    # lockstep with the timed wire. Whatever the outcome of the delivery, the board never
    # applies a frame the host did not send, never applies one twice, and never moves the
    # robot on a command decided more than 100 ms before; and the job ends with a result.
    run = run_case(("seed", rate, 3, True))
    assert run["forged_accepted"] == 0
    assert run["applied_twice"] == 0
    assert run["max_command_age_ms"] is None or run["max_command_age_ms"] <= 100
    assert run["success"] or run["failure"]


@pytest.mark.parallel_safe
def test_a_delivery_under_one_percent_noise_succeeds() -> None:
    # 1 % of bytes dropped and 1 % corrupted, both ways: a third of the reports are lost, so
    # crossings passed under lost reports come from the board's edge counters. (The sweep
    # over seeds and courses is in the faults benchmark.)
    run = run_case(("seed", 0.01, 0, True))
    assert run["success"], run["failure"]
    assert run["collisions"] == 0


@pytest.mark.parallel_safe
def test_a_link_that_turns_too_noisy_stops_the_robot_and_says_so() -> None:
    # Clean for the handshake and the first commands, then 10 % of bytes damaged both ways:
    # about 2 % of the reports arrive. The drive stops the robot and fails naming the link,
    # rather than driving blind into a barrier.
    noisy = ByteFaults(drop=0.10, corrupt=0.10)
    faults = FaultPlan(to_board=noisy, to_host=noisy, from_ms=6000)
    result, emulator = asyncio.run(
        run_on_emulator(catalogue.course("seed", "A"), seed=2, lockstep=True, faults=faults)
    )
    assert not result.success
    assert result.failure is not None and result.failure.startswith("link too noisy: ")
    assert "of the reports arrived over the last 4 s" in result.failure
    assert result.collisions == []
    robot = emulator.world.robot
    assert (robot.pwm_left, robot.pwm_right) == (0, 0)
    assert result.commands_done >= 1  # it drove before the noise came
