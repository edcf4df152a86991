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


def test_a_lockstep_delivery_under_one_percent_byte_noise_succeeds() -> None:
    run = run_case(("seed", 0.01, 3, True))
    assert run["success"], run["failure"]
    assert run["collisions"] == 0
