"""`make test`: every test once, in two phases that run at the same time.

- The tests marked ``parallel_safe`` (pure logic, lockstep, virtual time) are most of the CPU.
  They run on pytest-xdist workers, one per core, at idle priority (SCHED_IDLE): they take only
  the cycles nothing else wants, and their verdicts do not depend on when they get them.
- The rest wait on the wall clock: real-time ptys at 9600 baud, uCsim, servers, the browser.
  They run one at a time at normal priority, so the background work never takes the cores they
  keep time by. Mostly they wait, which is the time the first phase fills.

The wall-clock phase prints as it goes; the parallel phase's output follows it. The exit code is
the first phase's failure, else the second's; a phase that collected no test is a failure
(pytest's exit code 5), so a run that tested nothing cannot pass.

    python tests/run_all.py [--workers N] [-- extra pytest arguments]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NO_TESTS = 5  # pytest's exit code when it collected nothing


def _idle_priority() -> None:
    """In the child before exec: SCHED_IDLE where Linux has it, else the lowest nice level."""
    try:
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (AttributeError, OSError):
        os.nice(19)


def _pytest(*args: str) -> list[str]:
    return [sys.executable, "-m", "pytest", "-q", *args]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--workers", default="auto", help="xdist workers of the parallel phase (default: auto)"
    )
    parser.add_argument("extra", nargs="*", help="more pytest arguments, after --")
    options = parser.parse_args(argv)
    parallel = _pytest(
        "-n", options.workers, "--dist", "worksteal", "-m", "parallel_safe", *options.extra
    )
    wall_clock = _pytest("-m", "not parallel_safe", *options.extra)

    with tempfile.TemporaryFile("w+", encoding="utf-8") as log:
        print(
            "parallel-safe tests: running in the background at idle priority "
            f"({options.workers} workers); their output follows the wall-clock tests'",
            flush=True,
        )
        started = time.monotonic()
        background = subprocess.Popen(
            parallel, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, preexec_fn=_idle_priority
        )
        try:
            second = subprocess.run(wall_clock, cwd=ROOT, check=False).returncode
            second_s = time.monotonic() - started
            first = background.wait()
        except KeyboardInterrupt:
            background.terminate()
            background.wait()
            return 130
        first_s = time.monotonic() - started
        log.seek(0)
        print("\n--- parallel-safe tests ---", flush=True)
        sys.stdout.write(log.read())

    print(
        f"test phases: parallel-safe exit {first} after {first_s:.0f} s, "
        f"wall-clock exit {second} after {second_s:.0f} s",
        flush=True,
    )
    for name, rc in (("parallel-safe", first), ("wall-clock", second)):
        if rc == NO_TESTS:
            print(f"error: the {name} phase collected no tests", file=sys.stderr)
            return 1
    return first or second


if __name__ == "__main__":
    sys.exit(main())
