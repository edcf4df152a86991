"""A fingerprint of seven direct lockstep deliveries, for speed work that must not change runs.

``python bench/lockstep_fingerprint.py before.json`` on the commit before a change, then
``python bench/lockstep_fingerprint.py after.json --against before.json`` after it: every field
of each run's JobResult but the wall-clock ones, the emulator's summary (boot ids aside), the
audit, the world time and a hash of the event list must be equal, bit for bit
(docs/benchmarks.md, "Faster parts, the same runs").
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

from aksen_bridge.courses import catalogue
from aksen_bridge.job import run_direct

RUNS = [("seed", "A", 0), ("seed", "A", 1), ("seed", "A", 5), ("seed", "B", 3),
        ("maze", "A", 2), ("open", "A", 4), ("split", "B", 7)]  # fmt: skip
_WALL_CLOCK = ("wall_time_s", "cycle_cpu_us")


def fingerprint() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, start, seed in RUNS:
        result, emulator = run_direct(catalogue.course(name, start), seed=seed)
        assert emulator.result is not None
        fields = asdict(result)
        for key in _WALL_CLOCK:
            fields.pop(key)
        summary = dict(emulator.result.summary)
        summary.pop("wall_s")
        summary.pop("boot_ids")  # a fresh boot nonce per start
        events = repr(emulator.result.events).encode()
        out[f"{name} {start} seed {seed}"] = {
            "result": fields,
            "summary": summary,
            "audit": emulator.result.audit,
            "world_ms": emulator.result.world_ms,
            "events_sha256": hashlib.sha256(events).hexdigest(),
        }
    # Through JSON, so a fresh fingerprint compares like one read back from a file.
    loaded: dict[str, Any] = json.loads(json.dumps(out, default=repr))
    return loaded


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="where to write this fingerprint (JSON)")
    parser.add_argument("--against", type=Path, help="a fingerprint to compare with")
    args = parser.parse_args()
    mine = fingerprint()
    args.out.write_text(json.dumps(mine, indent=1, sort_keys=True))
    if args.against is None:
        return 0
    theirs = json.loads(args.against.read_text())
    differ = [
        f"{run}: {part}"
        for run in sorted(set(mine) | set(theirs))
        for part in sorted(set(mine.get(run, {})) | set(theirs.get(run, {})))
        if mine.get(run, {}).get(part) != theirs.get(run, {}).get(part)
    ]
    print("\n".join(differ) if differ else f"identical: {len(mine)} runs")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
