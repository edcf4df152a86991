"""From plan letters to steps: the seed's driveByPlan, one command at a time, in either profile.

The plan's meaning (the planner's discrete semantics, docs/planner.md): ``F`` drives to the next
crossing, ``L``/``R`` turn at this crossing and drive to the next, ``G`` toggles the claw, ``W``
reverses the heading and drives one crossing back. A command that brings the robot to a station
(the next one is a G that will open the claw) ends at the station wall, by the claw button, not
at the station's own crossing on the way in.

``W`` in the seed profile is the seed's rule: back onto the crossing behind, and leave the
turnaround to the next moving command, which does it as the seed did: before ``L``/``R`` the
crossing turn (turnCrossing) the other way, before ``F`` the three-point turn. The smooth
profile turns on the spot instead and drives forward to that crossing. Both leave the robot
where the plan expects it.
"""

from __future__ import annotations

from ._motion import BACKWARD, FORWARD, STOP, Side, cross_turn, drive, spin, turn
from ._steps import (
    Back,
    Claw,
    Context,
    End,
    Follow,
    Hold,
    Step,
    Turn,
    Until,
    full_speed_link,
    within,
)

__all__ = ["COMMANDS", "CommandError", "build"]

COMMANDS = frozenset("FLRWG")
_TURNS = {"L": Side.LEFT, "R": Side.RIGHT}


class CommandError(ValueError):
    """A plan the pilot cannot execute at this point: unknown letter, W after W."""


def build(plan: str, index: int, ctx: Context) -> list[Step]:
    """The steps of the command at ``index``, given where the robot is (``ctx``)."""
    letter = plan[index]
    after = plan[index + 1 : index + 2]
    if letter == "G":
        # The claw moves first so it has the whole stop to open or close before the robot
        # drives on (the seed: stop the motors one second and change the claw).
        return [Claw(), Hold(STOP, ctx.config.stop_ms, label="stop", after_claw=ctx.smooth)]
    if letter not in COMMANDS:
        raise CommandError(f"unknown command {letter!r}")
    if letter == "W" and plan[index - 1 : index] == "W" and index > 0:
        raise CommandError("W cannot follow W")
    to_station = after == "G" and not ctx.claw_open
    arrive = Follow(
        until=Until.WALL if to_station else Until.CROSSING,
        # Slow down before the coming crossing unless the plan goes straight on over it.
        approach=after != "F",
        learn=letter == "F" and after == "F" and not ctx.reversed,
        settle=letter != "F" or ctx.reversed,
        overdue_ms=overdue_ms(ctx) if ctx.smooth else None,
    )
    if ctx.smooth:
        return _smooth(letter, plan[index - 1 : index] if index else "", after, arrive, ctx)
    return _seed(letter, arrive, ctx)


def _seed(letter: str, arrive: Follow, ctx: Context) -> list[Step]:
    cfg = ctx.config
    speed = cfg.motor_speed
    if letter == "W":
        if ctx.reversed:
            # Turned round twice: the robot faces the plan's heading again, one crossing ahead.
            ctx.reversed = False
            return [arrive]
        ctx.reversed = True
        return [_back_to_crossing_behind(ctx)]
    if not ctx.reversed:
        if letter == "F":
            return [arrive]
        side = _TURNS[letter]
        return [
            Turn(turn(side, FORWARD, speed), cfg.turn_blind_ms, label=f"turn-{side.label}"),
            arrive,
        ]
    ctx.reversed = False
    # The host's concession: the backing drive stopped on the crossing ``latency_ms`` after the
    # side sensors saw it, where the seed's board stopped at once; driving forward as long
    # puts the turn where the seed began it (docs/pilot.md, "the seed profile under latency").
    undo = [Hold(drive(FORWARD, speed), cfg.latency_ms, label="undo-latency")]
    if letter in _TURNS:
        # Backed onto the crossing, still facing the old way: the new heading's left is the old
        # heading's right, hence the crossing turn the other way. The seed's "Kreuzungsdrehung"
        # is turnCrossing (inner wheel standing, 500 ms blind, on until the middle sensor sees
        # a line), not crossTurn: backed onto the crossing, the axle is a sensor-row length past
        # it, and crossTurn's wider arc (inner wheel at supportMotorSpeed) brings the row down
        # only at the next crossing, at a steep angle or on the cross line there.
        side = _TURNS[letter].opposite
        motors = turn(side, FORWARD, speed)
        return [*undo, Turn(motors, cfg.turn_blind_ms, label=f"turn-{side.label}"), arrive]
    # Before F the seed's three-point turn: left onto the side line, back onto the crossing,
    # left again onto the way back.
    left = turn(Side.LEFT, FORWARD, speed)
    return [
        *undo,
        Turn(left, cfg.turn_blind_ms, label="turn-left"),
        Follow(direction=BACKWARD, until=Until.TOUCH, label="back"),
        Turn(left, cfg.turn_blind_ms, label="turn-left"),
        arrive,
    ]


def _back_to_crossing_behind(ctx: Context) -> Follow:
    # At a station wall the station's own crossing lies between the sensors and the crossing
    # the plan means, so it is passed; on a crossing, the one under the sensors is not counted.
    skip = 1 if ctx.ended_by is End.BUTTON and ctx.config.station_crossing else 0
    return Follow(direction=BACKWARD, until=Until.BEHIND, skip=skip, label="back")


def _smooth(letter: str, before: str, after: str, arrive: Follow, ctx: Context) -> list[Step]:
    s = ctx.config.tuning
    if letter == "F":
        return [arrive]
    if ctx.reversed:
        # Backed onto the crossing still facing the old way (brisk's W before L or R): the new
        # heading's left is the old one's right, a quarter spin the other way.
        ctx.reversed = False
        side = _TURNS[letter].opposite
        return [
            Turn(
                spin(side, s.turn_speed),
                round(s.reverse_spin_blind_ms * (speed_scale(ctx) or 1.0)),
                label=f"turn-{side.label}",
                timeout_ms=s.turn_timeout_ms,
                centre=True,
                rearm=True,
                early=True,
                lead=s.spin_lead and full_speed_link(ctx),
            ),
            arrive,
        ]
    if letter == "W" and _reverses(before, after, ctx):
        ctx.reversed = True
        at_wall = ctx.ended_by is End.BUTTON
        return [
            Back(
                drive(BACKWARD, s.cruise_speed),
                s.reverse_after_edge_ms,
                s.reverse_fallback_ms if at_wall else s.reverse_after_edge_ms + s.reverse_lag_ms,
                lag_ms=s.reverse_lag_ms,
                scale=speed_scale(ctx),
                edge_ms=s.reverse_edge_ms,
                edge_offset_ms=s.reverse_edge_offset_ms,
                tolerance=s.speed_tolerance,
                trim=wheel_trim(ctx),
            )
        ]
    if letter in _TURNS and s.arc_turns and full_speed_link(ctx):
        # Begun the moment the side sensors see the crossing, the axle a row's length short of
        # it: standing on the inner wheel, the axle swings round the corner's inside and comes
        # out near the new line, which the follow then pulls in (docs/pilot.md, brisk). Only
        # from full speed: a follow slowed for a thinning stream rolls on less past the
        # crossing, and the row then swings round 6 cm beside the new line and on past it (the
        # 1 % sweep's seed course seed 8 turned 204 degrees and took the line behind).
        side = _TURNS[letter]
        return [
            Turn(
                cross_turn(side, FORWARD, s.turn_speed, s.arc_inner_speed),
                s.spin_blind_ms,
                label=f"turn-{side.label}",
                timeout_ms=s.turn_timeout_ms,
                # Under lost reports an arc can end late, still 45 degrees short of the new
                # heading, its side sensors yet to sweep over the line it leaves.
                rearm=True,
            ),
            arrive,
        ]
    if letter in _TURNS:
        side = _TURNS[letter]
        # Drive on until the axle rather than the sensor row is over the crossing, then spin on
        # the spot: the robot comes out centred on the new line, not in the seed's wide arc.
        # At the start the axle is on the crossing already.
        advance = 0 if ctx.ended_by is End.START else _advance_ms(ctx)
        return [
            # Following, not driving blind: a wheel mismatch would leave the robot askew.
            Follow(until=Until.TIME, ms=advance, label="advance"),
            Turn(
                spin(side, s.turn_speed),
                _spin_blind_ms(ctx),
                label=f"turn-{side.label}",
                timeout_ms=s.turn_timeout_ms,
                centre=True,
                # On a thinning stream a spin runs on past the new line (130 degrees instead of
                # 90 on wide, seed 1 at 1 %) and a side sensor sweeps the line it leaves: the
                # debounce runs from the turn's end, as in stop-and-go.
                rearm=not full_speed_link(ctx),
            ),
            arrive,
        ]
    # W: spin round on the spot and drive forward to the crossing that was behind. At a station
    # wall, first back off so the claw clears the wall while it swings round.
    backoff = s.uturn_backoff_ms if ctx.ended_by is End.BUTTON else 0
    return [
        Hold(drive(BACKWARD, s.approach_speed), backoff, label="back-off"),
        Turn(
            spin(Side.LEFT, s.turn_speed),
            _uturn_blind_ms(ctx),
            label="u-turn",
            timeout_ms=s.turn_timeout_ms,
            centre=True,
            early=s.uturn_early and not ctx.stop_and_go,
            lead=s.spin_lead and full_speed_link(ctx),
        ),
        arrive,
    ]


def _reverses(before: str, after: str, ctx: Context) -> bool:
    """Whether a W backs out instead of spinning round: before a quarter turn, from a stop at a
    station wall (its border crossing taped) or on the depot's crossing after a G, on a clean
    link (in bursts a distance is not its time)."""
    s = ctx.config.tuning
    if ctx.ended_by is End.BUTTON:
        where = ctx.config.station_crossing
    else:
        where = ctx.ended_by is End.CROSSING and before == "G"
    return s.reverse_turnarounds and after in _TURNS and where and not ctx.stop_and_go


def _advance_ms(ctx: Context) -> int:
    """How long a turn on the spot drives on past the crossing first: the profile's own
    advance, or, for a profile that turns in arcs and so has none, the lossy link's."""
    s = ctx.config.tuning
    return ctx.config.lossy.turn_advance_ms if s.arc_turns else s.turn_advance_ms


def _uturn_blind_ms(ctx: Context) -> int:
    """A turnaround's blind spin. On a clean link the spin runs on for the control loop's
    latency after the blind time (brisk's 550 ms at full spin come to about 120 degrees); in
    bursts it stops where its reports say, and a burst that moved less than the pilot counts
    shortens it further: at least the lossy link's, halfway between the side line (90) and
    the line behind (180)."""
    s = ctx.config.tuning
    if not ctx.stop_and_go:
        return round(s.uturn_blind_ms * (speed_scale(ctx) or 1.0))
    return max(s.uturn_blind_ms, ctx.config.lossy.uturn_blind_ms)


def _spin_blind_ms(ctx: Context) -> int:
    """A quarter turn's blind spin: the lossy link's at most (see LossyConfig)."""
    s = ctx.config.tuning
    if not ctx.stop_and_go:
        return s.spin_blind_ms
    return min(s.spin_blind_ms, ctx.config.lossy.spin_blind_ms)


def wheel_trim(ctx: Context) -> float:
    """What a blind drive at cruise takes off the faster wheel (Back.trim): the steering that
    kept straight runs on their line, its mean over all their cycles. Within the profile's
    ``trim_tolerance`` it is 0, so a robot like the one tuned on (whose 2 % mismatch the
    back-up's timings already hold) backs out exactly as tuned. Before ``trim_runs`` straight
    runs have shown it (one run's mean on the tuned robot, whose mismatch is 0.16, was as
    much as 0.61), only a mismatch beyond ``early_trim_tolerance`` in every forward follow's
    cruise so far counts: the first back-ups may come before any straight run."""
    s = ctx.config.tuning
    if ctx.steer_runs >= s.trim_runs:
        return _beyond(ctx.steer_sum / ctx.steer_cycles, s.trim_tolerance)
    # Before them, every forward follow's cruise so far, trusted only for a mismatch far
    # beyond what noise and the heading a turn left make of the tuned robot's.
    if ctx.early_cycles < s.early_trim_cycles:
        return 0.0
    return _beyond(ctx.early_sum / ctx.early_cycles, s.early_trim_tolerance)


def _beyond(bias: float, tolerance: float) -> float:
    """``bias`` where it is more than ``tolerance`` either way, else 0."""
    return 0.0 if abs(bias) <= tolerance else bias


def overdue_ms(ctx: Context) -> int | None:
    """How long a follow at cruise on a clean link may go without its crossing or wall
    before the robot counts as blocked or lost (Follow.overdue_ms): ``blocked_after`` times
    the robot's straight run, the tuned one's as speed_scale adapts it (one cell is at most
    1.33 of it on the catalogue). A claw against a barrier, which presses no button, stalls
    the wheels until then instead of for the whole follow timeout. None for a profile that
    has no straight-run time (``cruise_segment_ms``)."""
    s = ctx.config.tuning
    if s.cruise_segment_ms is None:
        return None
    return round(s.blocked_after * s.cruise_segment_ms * (speed_scale(ctx) or 1.0))


def speed_scale(ctx: Context) -> float | None:
    """How much longer than the profile's timings say this robot takes to cover a distance
    or an angle at full drive: its crossing-to-crossing time on straight runs at cruise
    (Context.cruise_ms) against the one the timings were tuned for, else what its first
    back-up showed, else None (unknown: the timings as they stand). Within the profile's
    tolerance it is 1, so a robot like the one tuned on runs exactly as tuned; 1 too while
    reports are being lost."""
    s = ctx.config.tuning
    if s.cruise_segment_ms is None:
        return None
    if ctx.report_gap_ms > 1.1 * ctx.fastest_gap_ms:
        # Reports lost (a noisy line): every time the pilot measures reads late, and a run
        # that did not deliver at 1 % byte noise read as a robot 20 % slow. The timings stand.
        return 1.0
    if ctx.cruise_ms is not None:
        return within(ctx.cruise_ms / s.cruise_segment_ms, s.speed_tolerance)
    return ctx.time_scale
