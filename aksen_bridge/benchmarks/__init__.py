"""Benchmarks behind ``aksen-bridge bench``: each returns a dict of figures, written as JSON.

A benchmark is a function ``run(quick: bool) -> dict[str, object]`` in a module of this package,
listed in BENCHMARKS; modules load lazily so one benchmark's imports never slow another's.
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from typing import Any

__all__ = ["BENCHMARKS", "ENV_COUNTS", "BenchError", "env_count", "run_benchmarks"]

# name -> "module:function", relative to this package.
BENCHMARKS: dict[str, str] = {
    "protocol": "protocol:run",
    "planner": "planner:run",
    "costs": "costs:run",
    "emulator": "emulator:run",
    "pilot": "pilot:run",
    "link": "link:run",
    "faults": "faults:run",
    "service": "service:run",
}


# The workloads the environment may set (docs/benchmarks.md): name -> the least allowed.
ENV_COUNTS: dict[str, int] = {"AKSEN_BENCH_SWEEP": 1, "AKSEN_BENCH_CATALOGUE_SEEDS": 0}


class BenchError(ValueError):
    """A benchmark setting that cannot be used; the message names it."""


def env_count(name: str, default: int) -> int:
    """The whole number in environment variable ``name`` (one of ENV_COUNTS), ``default``
    when it is unset or empty."""
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    least = ENV_COUNTS[name]
    if not text.isdigit() or int(text) < least:
        raise BenchError(f"{name} must be a whole number, {least} or more, got {text!r}")
    return int(text)


def _load(spec: str) -> Callable[[bool], dict[str, Any]]:
    module, func = spec.split(":")
    fn: Callable[[bool], dict[str, Any]] = getattr(
        importlib.import_module(f".{module}", __name__), func
    )
    return fn


def run_benchmarks(only: list[str] | None, out: str | None, *, quick: bool = False) -> int:
    names = only or list(BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        print(
            f"aksen-bridge bench: error: unknown benchmark {unknown[0]!r}; "
            f"known: {', '.join(BENCHMARKS)}",
            file=sys.stderr,
        )
        return 2
    try:  # before minutes of measuring, not after
        for name in ENV_COUNTS:
            env_count(name, 0)
    except BenchError as exc:
        print(f"aksen-bridge bench: error: {exc}", file=sys.stderr)
        return 2
    results: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
        "quick": quick,
        "results": {},
    }
    for name in names:
        print(f"bench: {name} ...", file=sys.stderr, flush=True)
        started = time.perf_counter()
        figures = _load(BENCHMARKS[name])(quick)
        figures["bench_wall_s"] = round(time.perf_counter() - started, 3)
        results["results"][name] = figures
        print(f"bench: {name} done in {figures['bench_wall_s']} s", file=sys.stderr, flush=True)
    text = json.dumps(results, indent=2)
    if out:
        with open(out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        print(f"bench: wrote {out}", file=sys.stderr)
    else:
        print(text)
    return 0
