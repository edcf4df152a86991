"""How much of each turn's time over the physical limit a pilot could win back, from an
emulator run record (docs/pilot.md, "How much of a turn's excess any pilot could win back").

    aksen-bridge run --course seed-job --start A --lockstep --seed 0 --record run.jsonl
    python bench/turn_excess.py run.jsonl

Each command's time (the board's clock, from the report on which the command before it was
done to the one on which it was) splits into its share of the bound (pilot.command_shares) and
three parts over it, from the robot's pose at every report:
- slack: the time beyond ``(L + (b/2) Theta) / V`` for the path ``L`` and rotation ``Theta``
  driven, i.e. while no wheel was at full speed (the wheels' lag, a slow wheel);
- detour: what that path and rotation take beyond the straight line from the command's first
  pose to its last, turning only the angle between them;
- geometry: that straight line, turned at full speed, against the bound's share.
Printed per turn on the way (an L or R not after a W nor into a station), and summed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from pathlib import Path
from typing import Any

from aksen_bridge.emulator import Scenario
from aksen_bridge.job.limit import kinematics
from aksen_bridge.pilot import command_shares


def _read(path: Path) -> tuple[Scenario, str, list[tuple[int, float, float, float]], list[int]]:
    """The scenario, the plan driven, the poses (board ms, x, y, heading) and when each
    command ended (board ms)."""
    scenario: Scenario | None = None
    commands = ""
    poses: list[tuple[int, float, float, float]] = []
    ends: list[int] = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        try:
            item: dict[str, Any] = json.loads(line)
        except json.JSONDecodeError as exc:
            raise SystemExit(f"{path}:{number}: not a run record line: {exc}") from None
        kind = item.get("type")
        if kind == "header" and "scenario" in item:  # an emulator's record
            scenario = Scenario.model_validate(item["scenario"])
        elif kind == "state":
            poses.append((item["board_ms"], item["x"], item["y"], item["heading"]))
        elif kind == "decision":
            while item["done"] > len(ends):
                ends.append(item["board_ms"])
        elif kind == "result":
            commands = item["result"]["commands"]
    if scenario is None or not commands or len(ends) < len(commands):
        raise SystemExit(f"{path}: not the record of an emulated run that drove its whole plan")
    return scenario, commands, poses, ends


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("record", type=Path, help="an emulator run record (run --record)")
    args = parser.parse_args()
    scenario, commands, poses, ends = _read(args.record)
    k = kinematics(scenario)
    shares = command_shares(commands, k)
    total = {"over": 0.0, "slack": 0.0, "detour": 0.0, "geometry": 0.0}
    turns = 0
    print("index command  time_s  share_s  over_s  slack_s  detour_s  geometry_s")
    for index, letter in enumerate(commands):
        before, after = commands[index - 1 : index], commands[index + 1 : index + 2]
        if letter not in "LR" or before == "W" or after == "G" or index == 0:
            continue
        began, ended = ends[index - 1], ends[index]
        track = [(x, y, h) for ms, x, y, h in poses if began <= ms <= ended]
        path = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(track))
        rotation = sum(
            abs((b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi)
            for a, b in itertools.pairwise(track)
        )
        first, last = track[0], track[-1]
        chord = math.hypot(last[0] - first[0], last[1] - first[1])
        net = abs((last[2] - first[2] + math.pi) % (2 * math.pi) - math.pi)
        driven_s = (path + k.track / 2 * rotation) / k.max_speed
        straight_s = (chord + k.track / 2 * net) / k.max_speed
        time_s = (ended - began) / 1000
        parts = {
            "over": time_s - shares[index],
            "slack": time_s - driven_s,
            "detour": driven_s - straight_s,
            "geometry": straight_s - shares[index],
        }
        for key, value in parts.items():
            total[key] += value
        turns += 1
        print(
            f"{index:5d} {letter:7s} {time_s:7.3f} {shares[index]:8.3f} {parts['over']:+7.3f}"
            f" {parts['slack']:+8.3f} {parts['detour']:+9.3f} {parts['geometry']:+11.3f}"
        )
    print(f"{turns} turns on the way: " + ", ".join(f"{k} {v:+.2f} s" for k, v in total.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
