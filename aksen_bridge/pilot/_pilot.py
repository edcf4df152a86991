"""The pilot: the seed's AksenMain and driveByPlan as a machine that takes one sensor snapshot
per control cycle and answers with one Decision. No I/O, no asyncio, no wall clock: board time
in the snapshots is the only clock, so lockstep and real time drive it the same way."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from ..wiring import Wiring
from ._commands import CommandError, build
from ._display import Rows, done_rows, driving_rows, failed_rows, plan_rows, start_rows
from ._lossy import StopAndGo
from ._motion import STOP
from ._steps import Context, Step
from ._types import Decision, Phase, Progress, Sensors
from ._view import View, edges, look
from .config import PilotConfig, Profile

__all__ = ["Pilot", "PlanSource"]

# Start letter ("A" or "B") -> the plan's command string. A mapping of both plans works too.
PlanSource = Callable[[str], str] | Mapping[str, str]

# Steps that end at once (the claw, a follow already on its crossing) chain within one cycle;
# this bounds the chain so a malformed step list cannot spin forever.
_MAX_STEPS_PER_CYCLE = 16


class Pilot:
    """Drives one plan. Construct, then call ``step`` with every sensor report, in order.

    ``plans`` gives the plan for a start letter; DIP 0 picks the letter (off A, on B) unless
    ``start`` fixes it. With ``wait_for_start`` (the seed's behaviour) the robot waits for the
    arm switch and the lamp, or DIP 2; without, it goes on the first report.
    """

    def __init__(
        self,
        plans: PlanSource,
        config: PilotConfig | None = None,
        *,
        wiring: Wiring | None = None,
        track: str = "",
        start: str | None = None,
        wait_for_start: bool = True,
    ) -> None:
        if start is not None and start not in ("A", "B"):
            raise ValueError(f"start must be 'A' or 'B', got {start!r}")
        self.config = config if config is not None else PilotConfig()
        self.wiring = wiring if wiring is not None else Wiring()
        self._plans = plans
        self._track = track
        self._fixed_start = start
        self._wait_for_start = wait_for_start
        self._ctx = Context(
            self.config, self.wiring, smooth=self.config.profile is not Profile.SEED
        )
        self._cache: dict[str, str] = {}
        self._phase = Phase.WAITING
        self._plan = ""
        self._start: str | None = None
        self._index = 0  # the current command's place in the plan
        self._done = 0  # commands finished
        self._steps: list[Step] = []
        self._step_at = 0
        self._command_began = 0
        self._paused_ms = 0  # board time in e-stop or watchdog hold, or stood after a burst
        self._paused_at: int | None = None
        self._claw_pending = False
        self._shown: Rows | None = None
        self._rows_key: tuple[object, ...] = ()
        self._rows_cached: Rows = ("", "")
        self._show_plan = False
        self._label = "wait"
        self._counts: tuple[int, ...] | None = None  # the last report's edge counts
        self._edges = (0, 0)
        self._last_report_ms: int | None = None
        self._bursts = StopAndGo(self.config.lossy)

    # --- public state ----------------------------------------------------------------------

    @property
    def phase(self) -> Phase:
        return self._phase

    @property
    def plan(self) -> str:
        """The plan being driven (empty while waiting)."""
        return self._plan

    @property
    def start(self) -> str | None:
        return self._start

    @property
    def claw_open(self) -> bool:
        return self._ctx.claw_open

    @property
    def failure(self) -> str | None:
        return self._ctx.failure

    # --- the control cycle -------------------------------------------------------------------

    def step(self, sensors: Sensors) -> Decision:
        """One control cycle: the answer to one sensor report."""
        ctx = self._ctx
        ctx.servo = None
        wiring = self.wiring
        self._claw_pending = sensors.claw_pending  # echoed in the decision, for run records
        # Counted from every report, also while held (the watchdog or the e-stop), and kept
        # until a driving cycle takes them: a crossing passed just before a hold still counts.
        new = edges(sensors.counts, self._counts)
        self._edges = (self._edges[0] + new[0], self._edges[1] + new[1])
        self._counts = sensors.counts
        if self._last_report_ms is not None:
            gap = sensors.time_ms - self._last_report_ms
            before = ctx.report_gap_ms
            ctx.report_gap_ms = 0.9 * before + 0.1 * gap if before else float(gap)
            if gap > 0:
                ctx.fastest_gap_ms = min(ctx.fastest_gap_ms or gap, gap)
            # Stood still after a burst: the pilot's clock stands too, as in a hold, so a
            # blind time or a debounce still means the distance or angle it means.
            self._paused_ms += self._bursts.stood_ms(gap)
            if ctx.smooth:
                self._bursts.observe(ctx.report_gap_ms)
                ctx.stop_and_go = self._bursts.active
        self._last_report_ms = sensors.time_ms
        self._show_plan = bool(sensors.dips >> wiring.dip_show_plan & 1)
        if self._phase is Phase.WAITING:
            rows = self._wait(sensors)
            if self._phase is Phase.WAITING or self._phase is Phase.FAILED:
                return self._decide(rows)
        if self._phase is not Phase.DRIVING:
            return self._decide(None)
        if sensors.estop or sensors.watchdog:
            # The board holds the motors off; freeze the pilot's clock so a held G or a
            # debounce does not run out while nothing moves, and carry on when released.
            if self._paused_at is None:
                self._paused_at = sensors.time_ms
            ctx.motors = STOP
            return self._decide(None)
        if self._paused_at is not None:
            self._paused_ms += sensors.time_ms - self._paused_at
            self._paused_at = None
        self._drive(sensors)
        return self._decide(None)

    def _wait(self, sensors: Sensors) -> Rows | None:
        wiring = self.wiring
        dips = sensors.dips
        letter = self._fixed_start or ("B" if dips >> wiring.dip_start_b & 1 else "A")
        try:
            plan = self._plan_for(letter)
        except ValueError as exc:
            self._phase = Phase.FAILED
            self._ctx.failure = f"no plan for start {letter}: {exc}"
            return failed_rows(str(exc))
        # A missing light reading must not look like the lamp: take the lamp-off extreme.
        reading = sensors.analog.get(wiring.light, 255 if wiring.lamp_reads_low else 0)
        lamp = wiring.lamp_seen(reading)
        armed = bool(dips >> wiring.dip_arm & 1)
        no_lamp = bool(dips >> wiring.dip_no_lamp & 1)
        self._plan = plan
        self._start = letter
        if not self._wait_for_start or no_lamp or (armed and lamp):
            self._phase = Phase.DRIVING
            self._edges = (0, 0)  # edges of the start area, before any command
            self._ctx.debounce_from = sensors.time_ms
            return None
        if self._show_plan:
            return plan_rows(plan)
        return start_rows(self._track, letter, lamp, armed)

    def _plan_for(self, letter: str) -> str:
        plan = self._cache.get(letter)
        if plan is None:
            source = self._plans
            plan = source[letter] if isinstance(source, Mapping) else source(letter)
            self._cache[letter] = plan
        return plan

    def _drive(self, sensors: Sensors) -> None:
        ctx = self._ctx
        now = sensors.time_ms - self._paused_ms
        view = look(sensors, self.config, self.wiring, now, self._edges)
        self._edges = (0, 0)
        for _ in range(_MAX_STEPS_PER_CYCLE):
            if not self._steps and not self._next_command(now, view):
                return
            if now - self._command_began > self.config.command_timeout_ms:
                self._fail(f"command took over {self.config.command_timeout_ms} ms")
                return
            step = self._steps[self._step_at]
            self._label = step.label
            if not step.tick(ctx, view):
                return
            if ctx.failure is not None:
                self._fail(None)
                return
            self._step_at += 1
            view = view.without_edges()
            if self._step_at < len(self._steps):
                self._steps[self._step_at].begin(ctx, view)
                continue
            self._done += 1
            self._index += 1
            self._steps = []
        self._fail("too many steps in one cycle")

    def _next_command(self, now: int, view: View) -> bool:
        """Starts the command at the current index; False when there is none to run."""
        ctx = self._ctx
        if self._index >= len(self._plan):
            ctx.motors = STOP
            self._phase = Phase.DONE
            self._label = "done"
            return False
        letter = self._plan[self._index]
        ctx.where = f"command {self._index + 1} of {len(self._plan)}, {letter!r}"
        try:
            self._steps = build(self._plan, self._index, ctx)
        except CommandError as exc:
            # The seed: an unknown command stops the motors and ends the plan.
            self._fail(str(exc))
            return False
        self._step_at = 0
        self._command_began = now
        ctx.debounce_from = now
        self._steps[0].begin(ctx, view)
        return True

    def _fail(self, reason: str | None) -> None:
        ctx = self._ctx
        if reason is not None:
            ctx.fail(reason)
        ctx.motors = STOP
        self._steps = []
        self._phase = Phase.FAILED
        self._label = "failed"

    # --- output ------------------------------------------------------------------------------

    def _decide(self, rows: Rows | None) -> Decision:
        ctx = self._ctx
        driving = self._phase is Phase.DRIVING
        motors = ctx.motors if driving else STOP
        letter = self._plan[self._index] if driving and self._index < len(self._plan) else None
        if rows is None:
            # Rebuilt only when what they show changed: the LCD text is the costliest part
            # of a cycle otherwise.
            key = (self._phase, self._index, self._label, self._show_plan)
            if key != self._rows_key:
                self._rows_key = key
                self._rows_cached = self._rows(letter)
            rows = self._rows_cached
        lcd = None
        if rows != self._shown:
            lcd = self._shown = rows
        return Decision(
            motors=motors,
            servo=ctx.servo,
            lcd=lcd,
            phase=self._phase,
            progress=Progress(self._done, len(self._plan), self._index, letter, self._label),
            start=self._start,
            failure=ctx.failure,
            claw_pending=self._claw_pending,
            burst_ms=self._bursts.burst(motors != STOP),
        )

    def _rows(self, letter: str | None) -> Rows:
        if self._phase is Phase.DONE:
            return done_rows(len(self._plan))
        if self._phase is Phase.FAILED:
            return failed_rows(_short(self._ctx.failure))
        if self._show_plan:
            return plan_rows(self._plan, self._index)
        return driving_rows(self._index, len(self._plan), letter or "-", self._label)


def _short(reason: str | None) -> str:
    """The failure reason without its "(command ...)" location: the LCD row is short."""
    if not reason:
        return ""
    return reason.split(" (", 1)[0]
