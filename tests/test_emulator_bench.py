"""The emulator benchmark runs (quick), is registered and reports its figures; how large they
are is for bench/, not for a test."""

from __future__ import annotations

import pytest

from aksen_bridge.benchmarks import BENCHMARKS
from aksen_bridge.benchmarks.emulator import run

pytestmark = pytest.mark.parallel_safe


def test_emulator_benchmark_quick() -> None:
    assert BENCHMARKS["emulator"] == "emulator:run"
    figures = run(quick=True)
    for key in ("period_20ms", "period_40ms", "period_20ms_recorded"):
        assert figures[key]["events"] == 0  # the pattern stays clear of the barriers
        assert figures[key]["speedup"] > 0  # reported; how fast is the benchmark's figure
    assert figures["period_20ms"]["reports"] >= 500
    direct = figures["job_seed_course_direct"]  # the direct lockstep driver's delivery
    assert direct["success"] and 0 < direct["world_board_s"] < direct["wall_s"]
    sweep = figures["sweep"]  # noisy seed-course missions on two processes, extrapolated
    assert sweep["succeeded"] == sweep["missions"] > 0
    assert sweep["sweep_1000_wall_min"] > 0
