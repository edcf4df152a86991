"""The physical limit of a job on the emulator: the pilot's bound (pilot.mission_bound) with
the kinematics of the emulated robot and course, beside the mission time it bounds, and where
the time over it goes, command by command (pilot.command_shares)."""

from __future__ import annotations

from collections.abc import Sequence

from ..emulator import Scenario
from ..pilot import SERVO_DEG_PER_S, Kinematics, command_shares, mission_bound

__all__ = ["command_groups", "kinematics", "limit_fields", "over_bound"]


def kinematics(scenario: Scenario) -> Kinematics:
    """What the bound needs, read off the scenario's robot, layout and wiring."""
    robot, layout, wiring = scenario.robot, scenario.layout, scenario.wiring
    line_sensor_span = max(abs(robot.sensor_y[1]), abs(robot.sensor_y[3]))
    reach = layout.line_width / 2 + robot.sensor_radius
    return Kinematics(
        max_speed=robot.max_speed,
        track=robot.track,
        lag_s=robot.motor_tau_ms / 1000,
        spacing=layout.spacing,
        lead=robot.sensor_x + reach,
        band=line_sensor_span + reach,
        wall_offset=layout.station_stub - robot.claw_reach,
        claw_s=abs(wiring.claw_open_deg - wiring.claw_closed_deg) / SERVO_DEG_PER_S,
    )


def limit_fields(
    commands: str, scenario: Scenario, mission_ms: int | None, ends_ms: Sequence[int] = ()
) -> dict[str, object]:
    """The JobResult fields of the limit: the bound, its parts, the ratio and, for a mission
    whose every command's end is known (``ends_ms``), where the time over the bound goes."""
    k = kinematics(scenario)
    bound = mission_bound(commands, k)
    mission_s = None if mission_ms is None else mission_ms / 1000
    ratio = round(mission_s / bound.total_s, 3) if mission_s is not None and bound.total_s else None
    done = mission_s is not None and len(ends_ms) == len(commands)
    return {
        "mission_time_s": mission_s,
        "bound": bound.to_dict(),
        "bound_s": round(bound.total_s, 3),
        "time_over_bound": ratio,
        "over_bound": over_bound(commands, command_shares(commands, k), ends_ms) if done else None,
    }


def command_groups(commands: str) -> list[range]:
    """The plan cut into what is compared with the bound: each command alone, but a ``W`` with
    the command after it and a ``G`` with the command into it, which the pilot and the bound
    split between them differently (``pilot.command_shares``)."""
    groups: list[range] = []
    start = 0
    while start < len(commands):
        stop = start + 1
        if commands[start] == "W" and stop < len(commands):
            stop += 1
        while stop < len(commands) and commands[stop] == "G":
            stop += 1
        groups.append(range(start, stop))
        start = stop
    return groups


def over_bound(
    commands: str, shares: Sequence[float], ends_ms: Sequence[int]
) -> list[dict[str, object]]:
    """Where a drive's time over the bound went: per kind of group (``command_groups``, named by
    its letters), how many, their time, their share of the bound and the difference, the
    biggest difference first. ``ends_ms``: when each command ended, from the start signal."""
    kinds: dict[str, tuple[int, float, float]] = {}
    for group in command_groups(commands):
        letters = commands[group.start : group.stop]
        began = ends_ms[group.start - 1] if group.start else 0
        count, time_s, bound_s = kinds.get(letters, (0, 0.0, 0.0))
        kinds[letters] = (
            count + 1,
            time_s + (ends_ms[group.stop - 1] - began) / 1000,
            bound_s + sum(shares[group.start : group.stop]),
        )
    ranked = sorted(kinds.items(), key=lambda kind: kind[1][2] - kind[1][1])
    return [
        {
            "commands": letters,
            "count": count,
            "time_s": round(time_s, 3),
            "bound_s": round(bound_s, 3),
            "over_s": round(time_s - bound_s, 3),
        }
        for letters, (count, time_s, bound_s) in ranked
    ]
