"""`make test`'s runner (tests/run_all.py) on planted suites: every test runs once in one of its
three phases, a failure in any fails the run, and a phase that collected nothing fails it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel_safe

RUNNER = Path(__file__).resolve().parent / "run_all.py"


def _suite(tmp_path: Path, body: str) -> Path:
    (tmp_path / "test_planted.py").write_text(f"import pytest\n\n{body}", encoding="utf-8")
    return tmp_path / "test_planted.py"


def _run(suite: Path) -> subprocess.CompletedProcess[str]:
    # Only xdist of the installed plugins, which the runner needs: the planted suites need
    # none, and each run starts three pytest processes.
    pytest_args = [str(suite), "-p", "xdist", "-p", "no:cacheprovider", "-rA"]
    return subprocess.run(
        [sys.executable, str(RUNNER), "--workers", "1", "--", *pytest_args],
        capture_output=True,
        text=True,
        timeout=240,
        env={**os.environ, "PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1"},
    )


SAFE_PASSES = "@pytest.mark.parallel_safe\ndef test_safe():\n    pass\n\n"
SAFE_FAILS = "@pytest.mark.parallel_safe\ndef test_safe():\n    assert False\n\n"
TIMED_PASSES = "def test_timed():\n    pass\n\n"
TIMED_FAILS = "def test_timed():\n    assert False\n\n"
SIM_PASSES = "@pytest.mark.needs_ucsim\ndef test_sim():\n    pass\n"
SIM_FAILS = "@pytest.mark.needs_ucsim\ndef test_sim():\n    assert False\n"


def test_each_test_runs_once_in_its_phase_and_the_parallel_output_comes_last(
    tmp_path: Path,
) -> None:
    proc = _run(_suite(tmp_path, SAFE_PASSES + TIMED_PASSES + SIM_PASSES))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    alone, rest = proc.stdout.split("parallel-safe tests: running in the background")
    wall_clock, parallel = rest.split("--- parallel-safe tests ---")
    ran = {"alone": alone, "wall-clock": wall_clock, "parallel": parallel}
    where = {test: [phase for phase, out in ran.items() if f"::{test}" in out]
             for test in ("test_sim", "test_timed", "test_safe")}  # fmt: skip
    assert where == {"test_sim": ["alone"], "test_timed": ["wall-clock"], "test_safe": ["parallel"]}
    assert all("1 passed" in out for out in ran.values()), proc.stdout
    assert "uCsim exit 0" in proc.stdout and "parallel-safe exit 0" in proc.stdout


@pytest.mark.parametrize(
    "body",
    [
        SAFE_FAILS + TIMED_PASSES + SIM_PASSES,
        SAFE_PASSES + TIMED_FAILS + SIM_PASSES,
        SAFE_PASSES + TIMED_PASSES + SIM_FAILS,
    ],
    ids=["parallel-safe fails", "wall-clock fails", "uCsim fails"],
)
def test_a_failure_in_any_phase_fails_the_run(tmp_path: Path, body: str) -> None:
    proc = _run(_suite(tmp_path, body))
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "1 failed" in proc.stdout


def test_a_phase_that_collected_nothing_fails_the_run(tmp_path: Path) -> None:
    proc = _run(_suite(tmp_path, TIMED_PASSES + SIM_PASSES))  # nothing for the parallel phase
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "the parallel-safe phase collected no tests" in proc.stderr
