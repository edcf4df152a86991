"""The primitives a command is made of, as resumable steps: the seed's blocking loops
(``while (!isCrossing()) followLine();``, ``sleep(500)``) turned inside out, so each report
advances them by one cycle and board time alone decides when they end.

A step's ``tick`` sets ``ctx.motors`` and returns True when it is over; a failing step also sets
``ctx.failure``. Steps are plain mutable dataclasses: a command builds a few, they run once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ..wiring import Wiring
from ._motion import FORWARD, STOP, Motors, Side, clamp_motor, drive, spin, turn
from ._view import View
from .config import PilotConfig

__all__ = ["Back", "Claw", "Context", "End", "Follow", "Hold", "Step", "Turn", "Until", "within"]


class End(Enum):
    """How the robot came to rest where it is: decides what a turnaround has to do there."""

    START = "start"  # on the start crossing, before any command
    CROSSING = "crossing"  # a follow ended on a crossing (side sensor on black)
    BUTTON = "button"  # a follow ended at a station wall (claw button)


@dataclass(slots=True)
class Context:
    """State shared by the steps of a run."""

    config: PilotConfig
    wiring: Wiring
    smooth: bool
    motors: Motors = STOP  # the seed's motors keep the last command until told otherwise
    servo: int | None = None  # set by a step when the claw must move this cycle
    claw_open: bool = False  # the robot starts with the claw closed, holding a pizza
    failure: str | None = None
    where: str = ""  # "command 3 (F) of 12": for failure messages
    ended_by: End = End.START
    # After a seed-profile W the robot has backed onto the crossing still facing the old way:
    # the next moving command owes the turnaround (the seed's W rule).
    reversed: bool = False
    debounce_from: int = 0  # start of the current command or turn: crossings ignored until +500
    last_position: float = 0.0  # where the line was last seen, for the search direction
    segment_ms: float | None = None  # learned crossing-to-crossing time at cruise (smooth)
    # The robot's speed against the one the profile was tuned for, as a time factor (2: half
    # as fast); None until a segment or a back-up has shown it (speed_scale in _commands).
    time_scale: float | None = None
    # The crossing-to-crossing time of straight runs driven at cruise throughout (no lossy-link
    # cap, no bursts): the robot's own speed, where ``segment_ms`` is also the pilot's.
    cruise_ms: float | None = None
    # What the follow's steering took off the left wheel against the right on the cycles of
    # the straight runs at cruise so far (motor units, in all; negative: the left wheel runs
    # faster), and over how many cycles and runs: the two wheels' mismatch, which a blind
    # back-up would otherwise turn by (wheel_trim in _commands).
    steer_sum: int = 0
    steer_cycles: int = 0
    steer_runs: int = 0
    # The same over every forward follow's cycles at cruise, straight runs or not (from the
    # depot, into a station, after a turn): before three straight runs, the only sign of a
    # mismatch large enough to swing the first back-ups (wheel_trim in _commands).
    early_sum: int = 0
    early_cycles: int = 0
    report_gap_ms: float = 0.0  # board time between the reports that arrive, averaged
    fastest_gap_ms: int = 0  # the shortest gap seen: the report period (0: none yet)
    stop_and_go: bool = False  # a lossy link: the robot drives in bursts (pilot/_lossy.py)

    def fail(self, reason: str) -> bool:
        self.motors = STOP
        self.failure = f"{reason} ({self.where})"
        return True


class Step:
    label: str = "step"

    def begin(self, ctx: Context, view: View) -> None:
        """Called once, on the cycle the step starts, before its first tick."""

    def tick(self, ctx: Context, view: View) -> bool:
        raise NotImplementedError


@dataclass(slots=True)
class Hold(Step):
    """Fixed motors for a fixed time: the G stop, the smooth profile's advance and back-off."""

    motors: Motors
    ms: int
    label: str = "hold"
    # Count ``ms`` only from the cycle in which the board has confirmed the claw command (the
    # G stop of smooth and brisk: a claw command lost on a noisy wire and resent must still
    # find the robot at the station).
    after_claw: bool = False
    _began: int | None = None
    _asked: int = 0

    def begin(self, ctx: Context, view: View) -> None:
        self._began = None if self.after_claw else view.now
        self._asked = view.now

    def tick(self, ctx: Context, view: View) -> bool:
        # The claw command goes out after this step's first cycle: its report cannot say yet.
        if self._began is None and view.now > self._asked and not view.claw_pending:
            self._began = view.now
        if self._began is not None and view.now - self._began >= self.ms:
            return True
        ctx.motors = self.motors
        return False


@dataclass(slots=True)
class Back(Step):
    """Backing out of a station onto the crossing behind with the axle, not the sensor row,
    over it (brisk's reversed turnaround). Backing, the row trails the axle by its length: it
    sees the crossing behind only when the axle is that far past it, so the crossing is
    reached by distance instead, counted from the station's own border crossing, which the
    row passes about 7 cm after the start: ``after_edge_ms`` of full speed after that edge
    the axle is over the crossing behind (less what the loop's latency and the wheels' lag
    still carry it). Straight on, not following: following with the row trailing is unstable,
    and the robot came in straight; a heading error only moves the axle along the new line.
    Without the edge (a report lost, no taped border), ``fallback_ms`` from the start. At the
    depot the row stopped just past the depot's crossing, and backing it passes that crossing
    first, or, still on it, is already there: then the edge counts from the start, ``lag_ms``
    later (the wheels' lag from rest)."""

    motors: Motors
    after_edge_ms: int
    fallback_ms: int
    lag_ms: int = 0
    # Time factor for the robot's speed (Context.time_scale); None: unknown yet, then the edge's
    # own time tells it, ``edge_ms`` (of which ``edge_offset_ms`` latency and lag) for the
    # speed the timings are tuned for, within ``tolerance`` taken as that speed.
    scale: float | None = None
    edge_ms: int = 400
    edge_offset_ms: int = 100
    tolerance: float = 0.1
    # Motor units off the faster wheel (negative: the left one), as the follow's steering
    # took them on straight runs (wheel_trim in _commands): a 30 % weaker wheel turns the
    # 1.5 s of a blind back-up by about 40 degrees. Fractions are spread over the cycles.
    trim: float = 0.0
    label: str = "back"
    _cycles: int = 0
    _cut: int = 0  # units taken off the faster wheel in all
    _began: int = 0
    _edge_at: int | None = None
    _side_clear: bool = False
    _prev: int = 0  # the report before, for how well the edge is timed

    def begin(self, ctx: Context, view: View) -> None:
        self._began = self._prev = view.now
        self._cycles = self._cut = 0
        self._side_clear = not view.side
        self._edge_at = None if self._side_clear else view.now + self.lag_ms

    def tick(self, ctx: Context, view: View) -> bool:
        if self._edge_at is None:
            edge = view.side_edges > 0 if view.counted else view.side and self._side_clear
            if edge:
                self._edge_at = view.now
                # Timed only from a report that follows the one before closely: under lost
                # reports the edge shows late (a counted one, later still), which would read
                # as a slow robot.
                if self.scale is None and view.now - self._prev <= _TIMED_GAP_MS:
                    self.scale = ctx.time_scale = within(
                        (view.now - self._began - self.edge_offset_ms)
                        / (self.edge_ms - self.edge_offset_ms),
                        self.tolerance,
                    )
            if not view.side:
                self._side_clear = True
        self._prev = view.now
        scale = 1.0 if self.scale is None else self.scale
        due = (
            view.now - self._began >= self.fallback_ms * scale
            if self._edge_at is None
            else view.now - self._edge_at >= self.after_edge_ms * scale
        )
        if due:
            ctx.ended_by = End.CROSSING
            return True
        ctx.motors = self._trimmed() if self.trim else self.motors
        return False

    def _trimmed(self) -> Motors:
        self._cycles += 1
        cut = round(self._cycles * abs(self.trim)) - self._cut
        self._cut += cut
        left, right = self.motors
        if self.trim < 0:
            return (_slower(left, cut), right)
        return (left, _slower(right, cut))


def _slower(motor: int, by: int) -> int:
    """``motor`` that many units nearer standstill, never through it."""
    return max(0, motor - by) if motor > 0 else min(0, motor + by)


# A report gap over which a time the pilot takes reads late (a period and a half at the
# default 20 ms): an edge under lost reports shows after it passed.
_TIMED_GAP_MS = 30


def within(scale: float, tolerance: float) -> float:
    """A measured time factor: 1 within ``tolerance`` (what the timings stand), else kept
    between 0.5 and 2 (a measurement that far out is more likely a glitch than the robot)."""
    if abs(scale - 1.0) <= tolerance:
        return 1.0
    return min(2.0, max(0.5, scale))


@dataclass(slots=True)
class Claw(Step):
    """The seed's changeClawStatus: toggle between open and closed, stop the motors."""

    label: str = "claw"

    def tick(self, ctx: Context, view: View) -> bool:
        ctx.claw_open = not ctx.claw_open
        w = ctx.wiring
        ctx.servo = w.claw_open_deg if ctx.claw_open else w.claw_closed_deg
        ctx.motors = STOP
        return True


@dataclass(slots=True)
class Turn(Step):
    """The seed's turnCrossing: fixed motors for ``blind_ms`` (the seed's sleep(500), so the line
    being left is not taken for the new one), then on until the middle sensor sees a line.
    Restarts the crossing debounce. ``timeout_ms`` bounds the search; ``centre`` (smooth) takes
    only a line met after the middle sensor left the old one, and waits until it is under the
    middle of the row, not just under the middle sensor."""

    motors: Motors
    blind_ms: int
    label: str = "turn"
    timeout_ms: int | None = None
    centre: bool = False
    # The crossing debounce runs from the turn's end, not its start (always in bursts): a spin
    # whose side sensors sweep over a line near its end must not count that line.
    rearm: bool = False
    # End where the middle sensor meets the new line, not once it is under the middle of the
    # row: a spin reversing into a forward drive turns on by the wheels' lag (about 10
    # degrees at full spin), which brings the line to the middle by itself.
    early: bool = False
    # With ``early``: end where the line sensor leading the sweep meets the new line, a sensor
    # spacing (about 13 degrees) before the middle one would. At full spin the wheels' lag
    # turns the robot on by about that much after the stop is sent; ended on the middle
    # sensor, it swung 9 to 12 degrees past the line and the follow spent a tenth of a second
    # steering back.
    lead: bool = False
    _began: int = 0
    _left_line: bool = False
    _lead_clear: bool = False  # the leading sensor has read white since the spin began
    _met: bool = False  # the middle sensor has met the new line

    def begin(self, ctx: Context, view: View) -> None:
        self._began = view.now
        self._left_line = False
        self._lead_clear = False
        self._met = False
        ctx.debounce_from = view.now

    def tick(self, ctx: Context, view: View) -> bool:
        elapsed = view.now - self._began
        if not view.middle or view.middle_edges:
            self._left_line = True
        lead_met = self.lead and self._lead_met(view)
        if elapsed >= self.blind_ms:
            if lead_met and self.early and self._left_line:
                ctx.last_position = view.position or self._toward() * _CENTRED
                return self._done(ctx, view)
            # The smooth profile also waits until the middle sensor has left the line it started
            # on: a robot already a few degrees askew, or a noisy reading at the edge, can still
            # show black there when the blind time is over. An edge the board counted is a line
            # met after white, even when the reports that showed it were lost.
            if (view.middle and (self._left_line or not self.centre)) or view.middle_edges:
                self._met = True
            if self._met and view.middle and self._centred(view):
                # A turn that runs on (a stop late on the wire) leaves the line behind it, on
                # the side it turned away from: search there if the follow loses it at once.
                ctx.last_position = view.position or -self._toward() * _CENTRED
                return self._done(ctx, view)
            if self._met and not view.middle:
                # Met, then past the middle sensor before a report showed it centred: the line
                # is behind the turn now. Stop; the follow steers (or searches) back to it.
                ctx.last_position = view.position if view.seen else -self._toward()
                return self._done(ctx, view)
        if self.timeout_ms is not None and elapsed > self.timeout_ms:
            return ctx.fail(f"{self.label}: no line found within {self.timeout_ms} ms of turning")
        ctx.motors = self.motors
        return False

    def _done(self, ctx: Context, view: View) -> bool:
        if ctx.stop_and_go or self.rearm:
            # In bursts a spin can end a few centimetres off the crossing, a side sensor over
            # the line it crosses: the debounce runs from here, not from the turn's start.
            ctx.debounce_from = view.now
        return True

    def _lead_met(self, view: View) -> bool:
        """The line sensor leading the sweep is on black, having read white since the turn
        began (black from the start is the line being left)."""
        on_black = view.right if self._toward() > 0 else view.left
        if not on_black:
            self._lead_clear = True
        return on_black and self._lead_clear

    def _toward(self) -> float:
        """-1 when the row sweeps toward the left (the line then shows left first), else +1."""
        left_wheel, right_wheel = self.motors
        return -1.0 if right_wheel > left_wheel else 1.0

    def _centred(self, view: View) -> bool:
        if not self.centre or self.early:
            return True
        # The row sweeps toward the side it turns to, so the new line first shows on that side
        # of the middle: stop once it is no longer there.
        if self._toward() < 0:
            return view.position >= -_CENTRED
        return view.position <= _CENTRED


_CENTRED = 0.15  # line position counted as under the middle sensor


class Until(Enum):
    """What ends a follow."""

    CROSSING = "crossing"  # the next crossing, after the debounce and white first
    WALL = "wall"  # the claw button only: driving over the station's own crossing to its wall
    BEHIND = "behind"  # backing up: the next crossing behind, passing ``skip`` crossings first
    TOUCH = "touch"  # a crossing under the side sensors, even the one there now
    TIME = "time"  # ``ms`` of following, crossings or not (the smooth profile's advance)


@dataclass(slots=True)
class Follow(Step):
    """Line following (the seed's ``while (!isCrossing()) followLine()``) until ``until``; going
    forward the claw button ends it too (the seed: normally the next command is G).

    ``approach``: the crossing ahead ends in a turn or a stop, so the smooth profile slows down
    near it. ``settle``: just turned, start slowly. ``learn``: a straight run from crossing to
    crossing that teaches the smooth profile how long a segment takes.
    """

    direction: int = FORWARD
    until: Until = Until.CROSSING
    skip: int = 0
    ms: int = 0
    approach: bool = False
    settle: bool = False
    learn: bool = False
    # Driven at cruise with every report in time and the line kept, this long without the
    # crossing or the wall means blocked or lost (overdue_ms in _commands); None: only the
    # follow timeout.
    overdue_ms: int | None = None
    label: str = "follow"
    _began: int = 0
    _side_clear: bool = False
    _button_clear: bool = False
    _passed: int = 0
    _lost_since: int | None = None
    _prev_position: float = 0.0
    _prev_ms: int = 0
    _started_on_crossing: bool = field(default=False)
    # Not a measure of the robot's speed: drove below cruise at some point (the lossy-link
    # cap, bursts), lost the line, or went without a report for longer than a period and a
    # half (a crossing under lost reports shows late).
    _untimed: bool = False
    _last: int = 0
    _steer_sum: int = 0  # left less right over the cycles of a learning run at cruise
    _steer_cycles: int = 0
    _early_sum: int = 0  # the same over this follow's forward cycles at cruise (any follow)
    _early_cycles: int = 0

    def begin(self, ctx: Context, view: View) -> None:
        self._began = view.now
        self._side_clear = not view.side
        self._button_clear = not view.button
        self._passed = 0
        self._prev_ms = view.now
        self._prev_position = view.position
        self._started_on_crossing = ctx.ended_by is End.CROSSING
        self._untimed = ctx.stop_and_go
        self._last = view.now
        self._steer_sum = self._steer_cycles = 0
        self._early_sum = self._early_cycles = 0
        if not ctx.smooth and ctx.motors == STOP:
            # The seed drives off (drive(dir)) before it follows: its followLine only changes
            # the motors when a sensor sees black, so a robot standing where no sensor does
            # (past the end of the depot's line after a G) would otherwise never move.
            ctx.motors = drive(self.direction, ctx.config.motor_speed)

    def tick(self, ctx: Context, view: View) -> bool:
        cfg = ctx.config
        if view.now - self._last > _TIMED_GAP_MS:
            self._untimed = True
        self._last = view.now
        if self.until is Until.TIME:
            if view.now - self._began >= self.ms:
                return True
        elif view.now - self._began > cfg.follow_timeout_ms:
            return ctx.fail(
                f"{self.label}: no crossing within {cfg.follow_timeout_ms} ms: the robot is "
                "blocked or lost (a barrier ahead, or on the wrong line); stopped"
            )
        elif self._overdue(view):
            return ctx.fail(
                f"{self.label}: no crossing within {view.now - self._began} ms at full speed, "
                f"{cfg.tuning.blocked_after:g} x a straight run's time: the robot is blocked or "
                "lost (a barrier ahead, or on the wrong line); stopped"
            )
        if self.direction == FORWARD and view.button and self._button_clear:
            if ctx.smooth and self.until is Until.CROSSING:
                # Only a station has a wall across the line: a robot that meets one where the
                # plan has a crossing is on the wrong line, and would push against the wall
                # for the follow's timeout (the seed ends the command there, as it did).
                return ctx.fail(
                    f"{self.label}: the claw touched a wall where the plan has a crossing: "
                    "the robot is lost (on the wrong line); stopped"
                )
            self._fold_early(ctx)
            ctx.ended_by = End.BUTTON
            return True
        if not view.button:
            self._button_clear = True
        if (view.side or view.side_edges) and self._crossing(ctx, view):
            self._learn(ctx, view)
            self._fold_early(ctx)
            ctx.ended_by = End.CROSSING
            return True
        if not view.side:
            self._side_clear = True
        if ctx.smooth:
            return self._smooth(ctx, view)
        ctx.motors = _seed_follow(ctx.motors, view, self.direction, cfg.motor_speed)
        return False

    def _overdue(self, view: View) -> bool:
        # A report late or the line lost, and a crossing may have shown late or the follow
        # searched: only the follow timeout can tell then.
        limit = self.overdue_ms
        return limit is not None and not self._untimed and view.now - self._began > limit

    def _crossing(self, ctx: Context, view: View) -> bool:
        """Whether a crossing under the side sensors (on black now, or counted by the board
        since the last report) ends the follow."""
        until = self.until
        if until is Until.TOUCH:
            return True
        if until is Until.WALL or until is Until.TIME:
            return False
        if until is Until.BEHIND:
            if self._started_on_crossing and view.now - self._began < 2 * ctx.config.latency_ms:
                # The crossing it stopped on does not count, also where the host's latency let
                # the sensor row roll past it before the stop: backing, the row comes onto it
                # again within about as long as it rolled on.
                self._side_clear = not view.side
                return False
            # Count each crossing once: the board's edges where it counts them (a crossing
            # passed between two reports, or under lost ones, still counts), else on its first
            # black after white.
            if view.counted:
                self._passed += view.side_edges
                if view.side:
                    self._side_clear = False
                return view.side_edges > 0 and self._passed > self.skip
            if not self._side_clear:
                return False
            self._side_clear = False
            self._passed += 1
            return self._passed > self.skip
        if view.now - ctx.debounce_from < ctx.config.crossing_debounce_ms:
            return False
        if view.counted:
            # The board saw white before this black (its counter re-arms only then), so an edge
            # is a crossing not yet counted; black without an edge is the same one still.
            if not view.side_edges and (ctx.config.crossing_edge or not view.side):
                return False
        elif ctx.config.crossing_edge and not self._side_clear:
            return False
        # While the smooth profile searches for a lost line it sweeps over lines at all angles.
        return not (ctx.smooth and self._lost_since is not None)

    def _learn(self, ctx: Context, view: View) -> None:
        if not (ctx.smooth and self.learn and self._started_on_crossing):
            return
        took = float(view.now - self._began)
        ctx.segment_ms = took if ctx.segment_ms is None else 0.7 * ctx.segment_ms + 0.3 * took
        if not (self._untimed or ctx.stop_and_go):
            ctx.cruise_ms = took if ctx.cruise_ms is None else 0.7 * ctx.cruise_ms + 0.3 * took
            if self._steer_cycles:
                ctx.steer_sum += self._steer_sum
                ctx.steer_cycles += self._steer_cycles
                ctx.steer_runs += 1

    def _fold_early(self, ctx: Context) -> None:
        # Only a follow that ended where the plan expected, kept its line and had every report
        # in time: a search or late reports steer for other reasons than the wheels.
        if self._early_cycles and not (self._untimed or ctx.stop_and_go):
            ctx.early_sum += self._early_sum
            ctx.early_cycles += self._early_cycles

    def _smooth(self, ctx: Context, view: View) -> bool:
        s = ctx.config.tuning
        if view.seen:
            self._lost_since = None
            if abs(view.position) >= _CENTRED:
                # Only a line off the middle says which side it would be lost to; one under
                # the middle keeps the side it was last off to (or a turn's hint: a spin that
                # ran on past it, setpoints lost on the wire, left it behind the spin). Noise
                # on a centred reading picked the side before, and at 1 % byte noise sent the
                # search away from a line a spin had overshot.
                ctx.last_position = view.position
            speed = self._speed(ctx, view)
            if speed < ctx.config.tuning.cruise_speed and not (self.settle or self.approach):
                self._untimed = True
            dt = max(1, view.now - self._prev_ms)
            rate = (view.position - self._prev_position) * 100.0 / dt
            self._prev_position = view.position
            self._prev_ms = view.now
            # Positive position = line to the right: turn right. The same yaw sign holds when
            # backing up, because the sensor row is then the trailing end that must swing over.
            steer = s.kp * view.position + s.kd * rate
            ctx.motors = _mix(self.direction * speed, steer)
            left_less_right = ctx.motors[0] - ctx.motors[1]
            if self.learn:
                self._steer_sum += left_less_right
                self._steer_cycles += 1
            if (
                self.direction == FORWARD
                and speed >= s.cruise_speed
                and view.now - self._began >= s.early_trim_skip_ms
            ):
                self._early_sum += left_less_right
                self._early_cycles += 1
            return False
        if self.until is Until.TIME:
            # An advance may run past the end of a line (the depot on the last row): straight on.
            ctx.motors = drive(self.direction, s.approach_speed)
            return False
        if self._lost_since is None:
            self._lost_since = view.now
            self._untimed = True
        lost_for = view.now - self._lost_since
        if lost_for < s.lost_grace_ms:
            return False  # keep the last motors: noise or a lighter patch, not yet a loss
        searched = lost_for - s.lost_grace_ms
        toward = Side.RIGHT if ctx.last_position > 0 else Side.LEFT
        if searched < s.search_ms:
            ctx.motors = spin(toward, s.search_speed)
        elif searched < 3 * s.search_ms:
            ctx.motors = spin(toward.opposite, s.search_speed)
        else:
            return ctx.fail(
                f"line lost: last seen to the {toward.label}, searched {toward.label} "
                f"{s.search_ms} ms and {toward.opposite.label} {2 * s.search_ms} ms"
            )
        return False

    def _speed(self, ctx: Context, view: View) -> int:
        s = ctx.config.tuning
        since = view.now - self._began
        if self.until is Until.TIME:
            return s.approach_speed
        settling = self.settle and since < s.settle_ms
        approaching = (
            self.approach
            and ctx.segment_ms is not None
            and since >= s.approach_fraction * ctx.segment_ms
        )
        speed = s.approach_speed if settling or approaching else s.cruise_speed
        return min(speed, _lossy_cap(ctx))


def full_speed_link(ctx: Context) -> bool:
    """Whether reports come often enough for the follow to run at full speed (no stop-and-go,
    no slowing for a thinning stream)."""
    return not ctx.stop_and_go and ctx.report_gap_ms <= ctx.config.tuning.sensing_gap_ms


def _lossy_factor(ctx: Context) -> float:
    """1 while reports come at least every ``sensing_gap_ms``; beyond (a lossy link), that
    interval over the one measured."""
    gap = ctx.report_gap_ms
    if ctx.stop_and_go or gap <= ctx.config.tuning.sensing_gap_ms:
        return 1.0  # (in bursts the robot moves no further between readings at full speed)
    return ctx.config.tuning.sensing_gap_ms / gap


def _lossy_cap(ctx: Context) -> int:
    """The fastest follow the report rate allows: full speed while reports come often enough,
    slower in proportion beyond, never below ``min_lossy_speed``."""
    s = ctx.config.tuning
    return max(s.min_lossy_speed, int(s.cruise_speed * _lossy_factor(ctx)))


def _seed_follow(last: Motors, view: View, direction: int, speed: int) -> Motors:
    """The seed's followLine / followLineBackwards: later tests win, so the middle sensor on
    black means straight on; no sensor on black keeps the last motors."""
    # Backing up, the sensor row trails: to bring it back over a line seen on the left the
    # robot must yaw left, which backward means standing on the right wheel.
    seen_left, seen_right = (
        (Side.LEFT, Side.RIGHT) if direction == FORWARD else (Side.RIGHT, Side.LEFT)
    )
    motors = last
    if view.left:
        motors = turn(seen_left, direction, speed)
    if view.right:
        motors = turn(seen_right, direction, speed)
    if view.middle:
        motors = drive(direction, speed)
    return motors


def _mix(speed: int, steer: float) -> Motors:
    """Wheel speeds for a forward (or, negative, backward) speed and a steering term; when a
    wheel would exceed the motor range both come down together so the difference survives."""
    left = speed + steer
    right = speed - steer
    over = max(abs(left), abs(right)) - 10
    if over > 0:
        shrink = -over if speed > 0 else over
        left += shrink
        right += shrink
    return (clamp_motor(left), clamp_motor(right))
