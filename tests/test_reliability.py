"""Reliability as a user meets it, with real processes and real time: what the link-safety
figures of docs/reliability.md rest on."""

from __future__ import annotations

import pytest

from aksen_bridge.benchmarks.faults import run_case, watchdog_after_kill


@pytest.mark.slow
def test_the_watchdog_stops_the_motors_after_the_host_is_killed() -> None:
    # A host process drives the emulator over a pty and dies by SIGKILL: nothing sends a
    # stop, so only the board's watchdog can. It must fire within its TTL (300 ms) plus the
    # frame that was on the wire; the bound leaves room for a loaded machine.
    figures = watchdog_after_kill()
    assert figures["moving_at_kill"]
    assert figures["kill_to_motors_off_ms"] is not None
    assert figures["kill_to_motors_off_ms"] <= 450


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
