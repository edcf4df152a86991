"""The physical limit: a lower bound of a plan's mission time from the robot's kinematics and
the course's geometry, no pilot that follows the tape can beat (derivation: docs/pilot.md,
"The physical limit").

The core inequality: a differential drive with both wheel speeds at most ``V`` has
``max(|v_l|, |v_r|) = |v| + (b/2)|w| <= V``, so over a mission ``V T >= L + (b/2) Theta``
(axle path length ``L``, total rotation ``Theta``) plus what the wheels' lag costs whenever
the robot starts from rest, stops or reverses. The plan gives the path between crossings; the
sensors, a row ``lead`` ahead of the axle, let a turn start no earlier than when they reach
the crossing, so the axle may cut each corner inside a square of half-side ``lead``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["SERVO_DEG_PER_S", "Kinematics", "MissionBound", "command_shares", "mission_bound"]

# A hobby servo's speed unloaded (0.15 s per 60 degrees at 4.8 V): the claw's travel time.
SERVO_DEG_PER_S = 400.0

# The deficit of the first-order wheel lag, in lag times: starting from rest (the wheel reaches
# V only asymptotically, 1 - e^(-t/tau)), braking to rest at full reverse drive (2 ln 2 - 1)
# and reversing from +V to -V (both phases).
_START_LAGS = 1.0
_BRAKE_LAGS = 2.0 * math.log(2.0) - 1.0
_REVERSE_LAGS = _BRAKE_LAGS + _START_LAGS


@dataclass(frozen=True, slots=True)
class Kinematics:
    """What the bound needs of the robot and the course. Lengths metres, times seconds.

    ``lead`` is how far ahead of the axle the side sensors first see a crossing (the row's
    offset plus half the tape and a sensor spot's radius); ``band`` how far off a line's centre
    the axle may be while the line sensors still have the line (half their span, plus half the
    tape and a spot's radius); ``wall_offset`` where the axle is, past the station's crossing,
    when the claw touches the wall (stub less claw reach); ``claw_s`` the servo's travel time.
    """

    max_speed: float = 0.20
    track: float = 0.12
    lag_s: float = 0.060
    spacing: float = 0.30
    lead: float = 0.08 + 0.0095 + 0.005
    band: float = 0.018 + 0.0095 + 0.005
    wall_offset: float = 0.12 - 0.13
    claw_s: float = 30 / SERVO_DEG_PER_S


@dataclass(frozen=True, slots=True)
class MissionBound:
    """The bound and where it comes from (seconds): ``path_s`` the axle's path at top speed,
    ``rotation_s`` the quarter turns, ``turnaround_s`` the cheapest way through the W's (a
    half turn where the claw must come to face a station, else a reversal's lag), ``lag_s`` the
    wheel lag at starts and stops, ``claw_s`` the servo."""

    total_s: float
    path_s: float
    rotation_s: float
    turnaround_s: float
    lag_s: float
    claw_s: float
    path_m: float
    turns: int
    spins: int

    def to_dict(self) -> dict[str, float | int]:
        return {
            "total_s": round(self.total_s, 3),
            "path_s": round(self.path_s, 3),
            "rotation_s": round(self.rotation_s, 3),
            "turnaround_s": round(self.turnaround_s, 3),
            "lag_s": round(self.lag_s, 3),
            "claw_s": round(self.claw_s, 3),
            "path_m": round(self.path_m, 3),
            "turns": self.turns,
            "spins": self.spins,
        }


def _corner_saving(k: Kinematics, before: float) -> float:
    """How much shorter than through the crossing's centre the axle's way round a corner can
    be: it leaves the old line's band no earlier than ``before`` ahead of the crossing and is in
    the new line's band no later than ``lead`` past it."""
    after = k.lead
    cut = math.hypot(max(0.0, before - k.band), max(0.0, after - k.band))
    return before + after - cut


def mission_bound(commands: str, k: Kinematics) -> MissionBound:
    """The lower bound of the time to drive ``commands`` (the planner's F L R W G), from the
    start crossing at rest, with a pizza in the closed claw."""
    bound = _parts(0.0, 0, 0.0, 0, 0.0, k)  # an empty plan's
    for bound in _prefixes(commands, k):  # noqa: B007 (the last one is the plan's)
        pass
    return bound


def command_shares(commands: str, k: Kinematics) -> list[float]:
    """Each command's share of the bound (seconds): the bound of the plan up to the end of that
    command less the bound up to the end of the one before; they add up to ``mission_bound``.
    A command ends here where the pilot ends it, so that a drive's time per command stands
    beside its share: an F, L or R where the side sensors see the next crossing (the bound's
    own walk puts the axle on the crossing before an F, L or R), a ``G`` when the claw is done.
    A ``W`` and the command after it, and a ``G`` and the command into it, are split otherwise
    by the pilot (a turnaround before ``F`` spins at the wall); compare those as pairs."""
    shares = []
    before = 0.0
    for bound in _prefixes(commands, k):
        shares.append(bound.total_s - before)
        before = bound.total_s
    return shares


def _prefixes(commands: str, k: Kinematics) -> Iterator[MissionBound]:
    """The bound of the plan up to the end of each of its commands (``command_shares``), in
    one pass; the last is the whole plan's."""
    s = k.spacing
    path = 0.0
    turns = 0
    lags = _START_LAGS if commands else 0.0
    claws = 0
    # Signed distance of the axle past the crossing it last reached (negative: short of it);
    # ``moving`` is False only at the start, on the start crossing's centre at rest.
    offset = 0.0
    moving = False
    claw_open = False
    previous = ""
    # The turnarounds: the claw must face each station it drops at, and a W either reverses
    # the drive (no rotation; a stop and a start unless the robot stands already) or spins
    # round (half a turn). Quarter turns may leave the robot facing either way. The cheapest
    # choice per W, by dynamic programming over the robot's facing (0 = along the plan's
    # heading): facing -> (seconds, spins).
    half_turn_s = math.pi * (k.track / 2) / k.max_speed
    best: dict[int, tuple[float, int]] = {0: (0.0, 0), 1: (math.inf, 0)}
    for index, letter in enumerate(commands):
        after = commands[index + 1 : index + 2]
        if letter == "G":
            claws += 1
            claw_open = not claw_open
            lags += _START_LAGS
            previous = letter
            turnaround_s, spins = min(best.values())
            yield _parts(path, turns, lags, claws, turnaround_s, k, spins)
            continue
        if letter == "W":
            path += s + offset  # back to the crossing behind
            reverse_s = 0.0 if previous == "G" else _REVERSE_LAGS * k.lag_s
            best = {f: _cheaper(best, f, reverse_s, half_turn_s) for f in (0, 1)}
        else:
            path += s - offset
            if letter in ("L", "R"):
                turns += 1
                path -= _corner_saving(k, min(k.lead, -offset) if offset < 0 else k.lead * moving)
                either = min(best.values())
                best = {0: either, 1: either}
        moving = True
        if after == "G" and not claw_open:
            offset = k.wall_offset  # at the station wall, the claw facing it
            best[1] = (math.inf, 0)
        elif after in ("G", "W", ""):
            offset = -k.lead  # the side sensors end the command on the crossing
            if after == "G":
                lags += _BRAKE_LAGS
        else:
            offset = 0.0
        path += offset
        previous = letter
        turnaround_s, spins = min(best.values())
        # The walk stands the axle on the crossing ahead; the command ends a lead short of it.
        short = k.lead if after in ("F", "L", "R") and letter != "W" else 0.0
        yield _parts(path - short, turns, lags, claws, turnaround_s, k, spins)


def _parts(
    path: float, turns: int, lags: float, claws: int, turnaround_s: float, k: Kinematics,
    spins: int = 0,
) -> MissionBound:  # fmt: skip
    """The bound of what has been walked: path and rotation at top speed, lags, claw."""
    rotation_s = turns * (math.pi / 2) * (k.track / 2) / k.max_speed
    path_s = path / k.max_speed
    lag_s = lags * k.lag_s
    claw_s = claws * k.claw_s
    return MissionBound(
        total_s=path_s + rotation_s + turnaround_s + lag_s + claw_s,
        path_s=path_s,
        rotation_s=rotation_s,
        turnaround_s=turnaround_s,
        lag_s=lag_s,
        claw_s=claw_s,
        path_m=path,
        turns=turns,
        spins=spins,
    )


def _cheaper(
    best: dict[int, tuple[float, int]], facing: int, reverse_s: float, half_turn_s: float
) -> tuple[float, int]:
    """The cheapest way to face ``facing`` after a W: reverse from the other facing, or spin
    round from this one."""
    reversed_cost, reversed_spins = best[1 - facing]
    spun_cost, spun_spins = best[facing]
    if reversed_cost + reverse_s <= spun_cost + half_turn_s:
        return reversed_cost + reverse_s, reversed_spins
    return spun_cost + half_turn_s, spun_spins + 1
