"""Synthetic sensor snapshots and a scripted stand-in for the world, for the pilot's unit tests."""

from __future__ import annotations

from dataclasses import dataclass, field

from aksen_bridge.pilot import Decision, Pilot, Sensors
from aksen_bridge.pilot._steps import Context, End, Follow
from aksen_bridge.pilot._view import View
from aksen_bridge.wiring import Wiring

WIRING = Wiring()
BLACK = 200  # well above the threshold of 140
WHITE = 30  # floor
LAMP_OFF = 200  # dark reads high on the seed's light sensor
LAMP_ON = 10


def snap(
    t: int,
    *,
    left: bool | int = False,
    middle: bool | int = False,
    right: bool | int = False,
    side: bool = False,
    light: int = LAMP_OFF,
    button: bool = False,
    dips: int = 0,
    estop: bool = False,
    watchdog: bool = False,
    counts: tuple[int, int] | None = None,
    claw_pending: bool = False,
) -> Sensors:
    """A snapshot; a bool sensor reads BLACK or WHITE, an int is the raw reading."""

    def level(value: bool | int) -> int:
        if isinstance(value, bool):
            return BLACK if value else WHITE
        return value

    analog = {
        WIRING.line_left: level(left),
        WIRING.line_middle: level(middle),
        WIRING.line_right: level(right),
        WIRING.cross_left: level(side),
        WIRING.cross_right: WHITE,
        WIRING.light: light,
    }
    return Sensors(
        time_ms=t,
        analog=analog,
        digital=1 << WIRING.claw_button if button else 0,
        dips=dips,
        estop=estop,
        watchdog=watchdog,
        counts=counts,
        claw_pending=claw_pending,
    )


GO = 1 << WIRING.dip_no_lamp  # DIP 2: start without the lamp


@dataclass
class Scripted:
    """Answers each decision as an idealised world would: a follow reaches its crossing after
    ``follow_ms`` (or the wall, when a delivering G comes next), a back-up passes a crossing
    every ``2 * back_ms``, a turn meets its line after ``turn_ms``. Records what the pilot
    did."""

    pilot: Pilot
    period_ms: int = 20
    follow_ms: int = 900
    back_ms: int = 300
    turn_ms: int = 700
    t: int = 0
    trace: list[tuple[int, str, tuple[int, int]]] = field(default_factory=list)
    servo: list[tuple[int, int]] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    _label: str = ""
    _since: int = 0

    def run(self, limit_ms: int = 120_000) -> Decision:
        decision = self.pilot.step(snap(self.t, middle=True, side=True, dips=GO))
        self._label, self._since = "", 0
        while not decision.finished and self.t < limit_ms:
            self._record(decision)
            key = f"{decision.progress.index}:{decision.progress.step}"
            if key != self._label:
                self._label, self._since = key, self.t
            self.t += self.period_ms
            decision = self.pilot.step(self._world(decision, self.t - self._since))
        self._record(decision)
        return decision

    def _record(self, d: Decision) -> None:
        self.decisions.append(d)
        if not self.trace or self.trace[-1][1] != d.progress.step:
            self.trace.append((self.t, d.progress.step, d.motors))
        if d.servo is not None:
            self.servo.append((self.t, d.servo))

    def _world(self, d: Decision, in_step: int) -> Sensors:
        step = d.progress.step
        plan, at = self.pilot.plan, d.progress.index
        t = self.t
        if step == "follow":
            # The wall when the command brings the robot to a station: the next one is a G that
            # will open the claw.
            wall = plan[at + 1 : at + 2] == "G" and not self.pilot.claw_open
            if in_step >= self.follow_ms:
                self._since = t  # the next segment starts here
                return snap(t, middle=True, button=wall, side=not wall)
            return snap(t, middle=True)
        if step == "back":
            # Backing over crossings: black for one back_ms window in every two.
            return snap(t, middle=True, side=in_step // self.back_ms % 2 == 1)
        if step.startswith(("turn", "u-turn")):
            return snap(t, middle=in_step >= self.turn_ms)
        return snap(t, middle=True)

    def steps(self) -> list[str]:
        """The labels in the order they ran, repeats collapsed."""
        return [label for _, label, _ in self.trace]


def line_view(now: int, *, position: float = 0.0, side: bool = False) -> View:
    """What a step sees on a line, the middle sensor on it, ``position`` across the row."""
    return View(now=now, left=False, middle=True, right=False, side=side, button=False,
                seen=True, position=position)  # fmt: skip


def straight_run(ctx: Context, took_ms: int, *, position: float = 0.0, period_ms: int = 20) -> None:
    """A straight F from one crossing to the next, ``took_ms`` long, the line held at
    ``position`` under the row."""
    ctx.ended_by = End.CROSSING
    ctx.debounce_from = 0
    follow = Follow(learn=True)
    follow.begin(ctx, line_view(0, position=position))
    for now in range(period_ms, took_ms, period_ms):
        assert not follow.tick(ctx, line_view(now, position=position))
    assert follow.tick(ctx, line_view(took_ms, position=position, side=True))
