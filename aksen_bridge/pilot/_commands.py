"""From plan letters to steps: the seed's driveByPlan, one command (or a W and the command it
consumes) at a time, in either profile.

Both profiles leave the robot in the same place after each command, so a plan means the same
to both: F follows to the next crossing (or station wall); L and R turn at this crossing and
follow; G stops and toggles the claw; W turns around and executes the next command on the way
back, consuming it.
"""

from __future__ import annotations

from ._motion import BACKWARD, FORWARD, STOP, Side, cross_turn, drive, spin, turn
from ._steps import Claw, Context, End, Follow, Hold, Step, Turn

__all__ = ["COMMANDS", "CommandError", "build"]

COMMANDS = frozenset("FLRWG")
_TURNS = {"L": Side.LEFT, "R": Side.RIGHT}


class CommandError(ValueError):
    """A plan the pilot cannot execute at this point: unknown letter, W without a partner."""


def build(plan: str, index: int, ctx: Context) -> tuple[list[Step], int]:
    """The steps of the command at ``index`` and how many letters they consume."""
    letter = plan[index]
    # Slow down before the coming crossing unless the plan goes straight on over it.
    after = plan[index + 2 : index + 3] if letter == "W" else plan[index + 1 : index + 2]
    approach = after != "F"
    if letter == "F":
        return [Follow(approach=approach, learn=not approach)], 1
    if letter in _TURNS:
        return _turn_and_follow(_TURNS[letter], ctx, approach), 1
    if letter == "G":
        # The claw moves first so it has the whole stop to open or close before the robot
        # drives on (the seed: stop the motors one second and change the claw).
        return [Claw(), Hold(STOP, ctx.config.claw_stop_ms, label="stop")], 1
    if letter == "W":
        partner = plan[index + 1 : index + 2]
        if partner not in ("L", "R", "F"):
            shown = repr(partner) if partner else "the end of the plan"
            raise CommandError(f"W must be followed by L, R or F, not {shown}")
        steps = (
            _smooth_turnaround(partner, ctx, approach)
            if ctx.smooth
            else _seed_turnaround(partner, ctx, approach)
        )
        return steps, 2
    raise CommandError(f"unknown command {letter!r}")


def _turn_and_follow(side: Side, ctx: Context, approach: bool) -> list[Step]:
    cfg = ctx.config
    label = f"turn-{side.label}"
    if not ctx.smooth:
        return [
            Turn(turn(side, FORWARD, cfg.motor_speed), cfg.turn_blind_ms, label=label),
            Follow(approach=approach),
        ]
    s = cfg.smooth
    # Drive on until the axle rather than the sensor row is over the crossing, then spin on the
    # spot: the robot comes out centred on the new line instead of in the seed's wide arc.
    return [
        Hold(drive(FORWARD, s.approach_speed), s.turn_advance_ms, label="advance"),
        Turn(spin(side, s.turn_speed), s.spin_blind_ms, label=label, timeout_ms=s.turn_timeout_ms),
        Follow(approach=approach, settle=True),
    ]


def _seed_turnaround(partner: str, ctx: Context, approach: bool) -> list[Step]:
    cfg = ctx.config
    speed = cfg.motor_speed
    back = Follow(direction=BACKWARD, immediate=True, label="back")
    if partner in _TURNS:
        # Backed onto the crossing, still facing the old way: the new heading's left is the old
        # heading's right, hence the cross-turn the other way.
        side = _TURNS[partner].opposite
        return [
            back,
            Turn(
                cross_turn(side, FORWARD, speed, cfg.support_motor_speed),
                cfg.turn_blind_ms,
                label=f"cross-turn-{side.label}",
            ),
            Follow(approach=approach),
        ]
    # Before F the seed's three-point turn: left onto the side line, back onto the crossing,
    # left again onto the way back.
    return [
        back,
        Turn(turn(Side.LEFT, FORWARD, speed), cfg.turn_blind_ms, label="turn-left"),
        Follow(direction=BACKWARD, immediate=True, label="back"),
        Turn(turn(Side.LEFT, FORWARD, speed), cfg.turn_blind_ms, label="turn-left"),
        Follow(approach=approach),
    ]


def _smooth_turnaround(partner: str, ctx: Context, approach: bool) -> list[Step]:
    s = ctx.config.smooth
    if ctx.ended_by is End.CROSSING and partner in _TURNS:
        # On a crossing, turning around and then left is one right turn (and vice versa).
        return _turn_and_follow(_TURNS[partner].opposite, ctx, approach)
    # Back off (from the station wall, or so the spin circle of the sensor row clears the
    # crossing line), spin until the middle sensor meets the line behind, follow.
    uturn: list[Step] = [
        Hold(drive(BACKWARD, s.approach_speed), s.uturn_backoff_ms, label="back-off"),
        Turn(
            spin(Side.LEFT, s.turn_speed),
            s.uturn_blind_ms,
            label="u-turn",
            timeout_ms=s.turn_timeout_ms,
        ),
    ]
    if ctx.ended_by is End.CROSSING:
        return [*uturn, Follow(approach=approach, settle=True)]
    # At a station wall the crossing is still behind: reach it, then do the partner there.
    reach = Follow(approach=True, settle=True)
    if partner == "F":
        return [*uturn, reach, Follow(approach=approach)]
    return [*uturn, reach, *_turn_and_follow(_TURNS[partner], ctx, approach)]
