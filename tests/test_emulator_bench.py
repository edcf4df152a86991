"""The emulator benchmark runs (quick) and is registered; the figure itself is for bench/."""

from __future__ import annotations

from aksen_bridge.benchmarks import BENCHMARKS
from aksen_bridge.benchmarks.emulator import run


def test_emulator_benchmark_quick() -> None:
    assert BENCHMARKS["emulator"] == "emulator:run"
    figures = run(quick=True)
    for key in ("period_20ms", "period_40ms", "period_20ms_recorded"):
        assert figures[key]["events"] == 0  # the pattern stays clear of the barriers
        assert figures[key]["speedup"] > 5  # it runs and is not absurdly slow; figures: bench/
    assert figures["period_20ms"]["reports"] >= 500
