"""The control cycle's CPU figures (``run --json``'s ``cycle_cpu_us``) are CPU times: one cycle in
every eight is timed, and a cycle where a command ends is timed like any other."""

from __future__ import annotations

import pytest

from aksen_bridge.courses import catalogue
from aksen_bridge.job import run_direct

pytestmark = pytest.mark.parallel_safe


def test_the_cycle_cpu_figures_are_cpu_times_also_where_commands_end() -> None:
    # seed-job from B: five commands in 7 s, so several timed cycles are ones where a command
    # ended. Their start time was once overwritten by the command's board time, which made the
    # mean about -10 s on the seed course.
    result, _ = run_direct(catalogue.course("seed-job", "B"), seed=0)
    assert result.success, result.failure
    cpu = result.cycle_cpu_us
    assert 0 < cpu["p50"] <= cpu["p99"] < 100_000, cpu
    assert 0 < cpu["mean"] < 100_000, cpu
    assert result.to_dict()["commands_done"] == 5
