"""The direct lockstep driver (job/lockstep.py) gives the asyncio lockstep's run: the same world,
events, audit, link figures and drive result for a seed, on a short mission (one station of the
seed course, about 8.5 s of simulated time)."""

from __future__ import annotations

import asyncio
from dataclasses import asdict
from typing import Any

import pytest
from conftest import SEED_CELLS

from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import Course
from aksen_bridge.emulator import ByteFaults, FaultPlan
from aksen_bridge.job import run_direct, run_on_emulator

pytestmark = pytest.mark.parallel_safe

# Differ by nature: the wall-clock figures and the board's name.
_OWN = ("wall_time_s", "cycle_cpu_us", "board")


def _short() -> Course:
    return Course.parse(SEED_CELLS, "A", job=(56,))


def _comparable(result: Any) -> dict[str, Any]:
    data: dict[str, Any] = asdict(result)
    for key in _OWN:
        data.pop(key)
    return data


@pytest.mark.parametrize("seed", [0, 3])
def test_direct_gives_the_asyncio_lockstep_run(seed: int) -> None:
    course = _short()
    reference, ref_emu = asyncio.run(run_on_emulator(course, seed=seed))
    direct, direct_emu = run_direct(course, seed=seed)
    assert reference.success and reference.delivered == [56]
    assert _comparable(direct) == _comparable(reference)
    assert direct.board == "emulator (lockstep, direct)"
    # The emulator's own view: world time, reports, deliveries, the audit of every frame.
    assert ref_emu.result is not None and direct_emu.result is not None
    ref_summary, direct_summary = ref_emu.result.summary, direct_emu.result.summary
    for summary in (ref_summary, direct_summary):
        summary.pop("wall_s")
        summary.pop("boot_ids")  # a fresh boot nonce per start, as a restarted board
    assert direct_summary == ref_summary
    assert direct_emu.result.audit == ref_emu.result.audit
    assert direct_emu.result.world_ms == ref_emu.result.world_ms
    # Not a vacuous match: the link's round trip is a float of the exact byte times.
    assert direct.link["rtt_ms"] is not None and direct.link["frames_tx"] > 100


def test_direct_through_run_on_emulator() -> None:
    result, _ = asyncio.run(run_on_emulator(_short(), seed=1, direct=True))
    assert result.success and result.board == "emulator (lockstep, direct)"
    with pytest.raises(ValueError, match="direct driver"):
        asyncio.run(run_on_emulator(_short(), seed=1, direct=True, lockstep=False))


def test_direct_refuses_what_it_does_not_model() -> None:
    noisy_wire = FaultPlan(to_board=ByteFaults(drop=0.01))
    with pytest.raises(ValueError, match=r"wire faults.*asyncio lockstep"):
        run_direct(_short(), seed=1, faults=noisy_wire)
    with pytest.raises(ValueError, match="c-host board"):
        run_direct(_short(), seed=1, board="c-host")


def test_direct_ends_a_drive_that_stop_and_go_would_need() -> None:
    """Reports 60 ms apart bring stop-and-go on; the direct driver has no burst stops, so it
    says so and ends the drive instead of giving a run the asyncio lockstep would not."""
    sparse = RobotConfig(report_period_ms=60)
    result, _ = run_direct(_short(), seed=1, config=sparse)
    assert not result.success
    assert result.failure is not None and "stop-and-go bursts" in result.failure
    # The asyncio lockstep drives the bursts and delivers.
    reference, _ = asyncio.run(run_on_emulator(_short(), seed=1, config=sparse))
    assert reference.success and reference.delivered == [56]
