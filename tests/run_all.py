"""`make test`: every test once, in three phases.

1. The uCsim tests, alone. s51 keeps a core busy and on a slow machine simulates the board
   slower than real time; with every core taken it fell so far behind that the host stopped
   the robot for lack of reports (the link-health rule), seen once in CI. Only a few of them.
2. Then two phases at the same time:
   - The tests marked ``parallel_safe`` (pure logic, lockstep, virtual time) are most of the
     CPU. They run on pytest-xdist workers, one per core, at idle priority (SCHED_IDLE): they
     take only the cycles nothing else wants, and their verdicts do not depend on when.
   - The rest wait on the wall clock: real-time ptys at 9600 baud, servers, the browser. They
     run one at a time at normal priority, so the background work never takes the cores they
     keep time by. Mostly they wait, which is the time the parallel phase fills.

The phases in the foreground print as they go; the parallel phase's output follows them. The
exit code is the first failing phase's; a phase that collected no test is a failure (pytest's
exit code 5), so a run that tested nothing cannot pass.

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
    alone = _pytest("-m", "needs_ucsim and not parallel_safe", *options.extra)
    wall_clock = _pytest("-m", "not needs_ucsim and not parallel_safe", *options.extra)
    started = time.monotonic()
    finished: dict[str, tuple[int, float]] = {}

    print("uCsim tests: alone, before the others", flush=True)
    try:
        rc = subprocess.run(alone, cwd=ROOT, check=False).returncode
    except KeyboardInterrupt:
        return 130
    finished["uCsim"] = (rc, time.monotonic() - started)

    with tempfile.TemporaryFile("w+", encoding="utf-8") as log:
        print(
            "parallel-safe tests: running in the background at idle priority "
            f"({options.workers} workers); their output follows the wall-clock tests'",
            flush=True,
        )
        background = subprocess.Popen(
            parallel, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, preexec_fn=_idle_priority
        )
        try:
            rc = subprocess.run(wall_clock, cwd=ROOT, check=False).returncode
            finished["wall-clock"] = (rc, time.monotonic() - started)
            rc = background.wait()
            finished["parallel-safe"] = (rc, time.monotonic() - started)
        except KeyboardInterrupt:
            background.terminate()
            background.wait()
            return 130
        log.seek(0)
        print("\n--- parallel-safe tests ---", flush=True)
        sys.stdout.write(log.read())

    print(
        "test phases: "
        + ", ".join(f"{name} exit {rc} after {at:.0f} s" for name, (rc, at) in finished.items()),
        flush=True,
    )
    for name, (rc, _) in finished.items():
        if rc == NO_TESTS:
            print(f"error: the {name} phase collected no tests", file=sys.stderr)
            return 1
    return next((rc for rc, _ in finished.values() if rc), 0)


if __name__ == "__main__":
    sys.exit(main())
