"""The direct lockstep driver: a whole drive on the emulator without asyncio.

The asyncio lockstep (``run_on_emulator(lockstep=True)``) runs the link, the control loop and
the emulator as tasks, queues and timers on a virtual-clock event loop: about six loop
iterations, three emulator wake-ups and two link kicks per control cycle. Here the same parts
are called in turn on one simulated clock: the sans-I/O host end (where all of the link's
protocol lives), the control loop (``ControlLoop``, the very object ``drive_plan`` runs) and
the emulator's machine. The order of the calls within an instant, and the clock's arithmetic,
follow the virtual loop's, so a seed gives the same run as the asyncio lockstep: the same
bytes at the same instants both ways, hence the same world, events, audit and link figures
(``tests/test_lockstep_direct.py`` compares them).

Within one instant the virtual loop runs, in this order: the timers due (the emulator's clock,
which advances the machine and hands the host what arrived; the link's timer, which polls the
host end), then the link's reader (the host end takes the bytes), then the control loop (its
commands are submitted, each with a poll), then the emulator's reader (the machine takes what
the host wrote). The emulator's side and the host's side only meet through bytes stamped with
the instant, so the two timers commute, and what the host writes in one instant reaches the
machine as one chunk, as the in-process pipe hands it over.

What it does not do: reconnect (a link that goes down or gives up ends the drive, where the
asyncio link would reopen the port), pulled cables, board resets and wire faults (the chunks a
fault injector sees could differ), run records, stop requests, boards on a clock of their own
(uCsim), and stop-and-go's bursts (they come only when reports are sparse: a drive where they
come on ends with a failure that says so). ``run_direct`` refuses scenarios that need them.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable

from ..config import RobotConfig
from ..emulator import Emulator, RunResult, Scenario
from ..link import BoardNotResponding, LinkStats, Report, host_stats, report_of
from ..pilot import Pilot, edge_counters
from ..protocol import (
    Command,
    ConfigureCounters,
    ConfigureReports,
    EmergencyStop,
    Identify,
    Release,
    SetMotors,
)
from ..protocol.host import (
    BoardReset,
    CommandAcked,
    CommandFailed,
    CommandRefused,
    Connected,
    FrameDropped,
    GaveUp,
    Handle,
    HostEnd,
    HostEvent,
    LinkDown,
    NoAnswer,
    ReportArrived,
    VersionRefused,
)
from ..transport import MemoryPort
from .control_loop import WIND_DOWN_S, ControlLoop, DriveResult, ProgressListener, reset_failure

__all__ = ["DirectLockstep", "drive_direct"]

log = logging.getLogger("aksen_bridge.job")

# The asyncio lockstep's start: the host opens the link once the emulator has opened its
# port, which it looks for every 5 ms (emulator.wait_until_open); the emulator starts at 0.
_HOST_START_S = 0.005
_CLOCK_RESOLUTION_S = 1e-9  # the loop runs timers due within this of now (asyncio's)
_REPORT_QUEUE = 256  # the link's report queue: a slow consumer loses the oldest
_CLOSE_WAIT_S = 0.5  # Board.close waits this long for its SetMotors(0, 0)


class _Sent:
    """A submitted command, as the control loop sees it (a future's ``done``)."""

    __slots__ = ("handle",)

    def __init__(self, handle: Handle | None) -> None:
        self.handle = handle  # None: refused at once (the link had ended)

    def done(self) -> bool:
        handle = self.handle
        return handle is None or handle.done


class DirectLockstep:
    """The host end, a control loop and the emulator's machine on one simulated clock."""

    def __init__(self, emulator: Emulator, config: RobotConfig, max_ms: int) -> None:
        self.emulator = emulator
        self.machine = emulator.machine
        self.config = config
        self.host = HostEnd(config.link.host_settings())
        self.stats = LinkStats()
        self.now = 0.0  # the virtual loop's time, in its arithmetic
        self.identify: Identify | None = None
        self.resets = 0  # board resets seen: the drive cannot go on after one
        self.ended: str | None = None  # why the link ended (the drive cannot go on)
        self._limit = max_ms
        self._emu_at = 0.0  # the emulator's timer
        self._link_at: float | None = None  # the link's timer (the host end's deadline)
        self._stats_at: float | None = None  # the link's statistics timer (moves no bytes)
        self._to_host: list[bytes] = []  # arrived at the host's end, not read yet
        self._to_board: list[bytes] = []  # written by the host this instant
        self._discarded = False  # the host discarded its output (an e-stop's cut) this instant
        self._reports: deque[Report] = deque()
        self._newest = (0, 0.0)  # (board ms, arrival) of the newest report handed up
        self._failed: set[Handle] = set()  # commands that failed or were refused (waits ask)
        self._open = False  # the host's end of the pipe is read
        self._armed = True  # the link's timer is up to date with the host end's deadline
        self._closing = False

    # --- the clock -------------------------------------------------------------------------

    def _emulator_tick(self) -> None:
        m, limit = self.machine, self._limit
        target = int(self.now * 1000.0 + 1e-6)
        m.run_until(target if target < limit else limit)
        if m.host_out:
            self._to_host.append(m.take_host_bytes())
        if m.now >= limit:
            self._end("the emulator's time limit passed")
        due = m.next_due()
        self._emu_at = (due if due < limit else limit) / 1000.0

    def _board_reads(self) -> None:
        """The emulator's reader: the machine takes what the host wrote this instant."""
        if not self._to_board and not self._discarded:
            return
        data = b"".join(self._to_board)
        self._to_board.clear()
        m = self.machine
        loop_ms = self.now * 1000.0
        m.run_until(min(int(loop_ms + 1e-6), self._limit))
        if self._discarded:  # as the memory pipe's discard mark reaches the emulator's reader
            self._discarded = False
            m.host_discarded(loop_ms)
        if data:
            m.from_host(data, loop_ms)
        self._emu_at = min(m.next_due(), self._limit) / 1000.0

    def _host_reads(self) -> None:
        """The link's reader: the host end takes what arrived, then writes what it must."""
        data = b"".join(self._to_host)
        self._to_host.clear()
        self.stats.bytes_rx += len(data)
        self._handle(self.host.receive(data, self.now))
        self._kick()

    def step(self, deadline: float | None = None) -> bool:
        """End this instant and run the next one; False when ``deadline`` (a wait's timeout)
        is what came due."""
        self._board_reads()
        if not self._armed:
            self._arm()
        when = self._emu_at
        link_at, stats_at = self._link_at, self._stats_at
        if link_at is not None and link_at < when:
            when = link_at
        if stats_at is not None and stats_at < when:
            when = stats_at
        if deadline is not None and deadline < when:
            when = deadline
        now = self.now
        if when > now:  # the virtual selector's advance, in its arithmetic
            now = self.now = now + (when - now)
        end = now + _CLOCK_RESOLUTION_S
        if self._emu_at < end:
            self._emulator_tick()
        if link_at is not None and link_at < end:
            self._link_at = None
            self._kick()
        if stats_at is not None and stats_at < end:
            self._stats_at = now + self.config.link.stats_interval_s
        if self._open and self._to_host:
            self._host_reads()
        return deadline is None or deadline >= end

    def wait(self, done: Callable[[], bool], timeout_s: float | None = None) -> bool:
        """Run instants until ``done()`` (True) or ``timeout_s`` or the link's end (False)."""
        deadline = None if timeout_s is None else self.now + timeout_s
        while not done():
            if self.ended is not None or not self.step(deadline):
                return False
        return True

    # --- the link's part -------------------------------------------------------------------

    def open(self) -> Identify:
        """The emulator starts, the host opens its end and handshakes (Link.open)."""
        m = self.machine
        m.start()
        self._emulator_tick()
        self.wait(lambda: False, _HOST_START_S)
        if self.ended is not None:
            raise RuntimeError(f"the emulator ended before the host opened its port: {self.ended}")
        self._stats_at = self.now + self.config.link.stats_interval_s
        self._open = True
        self.host.connect(self.now, self.emulator.scenario.baud)
        self._kick()
        if self._to_host:
            self._host_reads()  # what the board sent before the host's end was read
        if not self.wait(lambda: self.identify is not None):
            raise BoardNotResponding(self.ended or "the board did not answer the handshake")
        assert self.identify is not None
        return self.identify

    def _kick(self) -> None:
        host, now = self.host, self.now
        for _ in range(8):  # events may ask for more output (a reset, a refusal); settles fast
            data = host.poll(now)
            if host.take_discard():  # Transport.discard_output: unread bytes never left
                self._to_board.clear()
                self._discarded = True
            if data:
                self._to_board.append(data)
            events = host.events()
            if not events:
                break
            self._handle(events)
            if len(events) == 1 and type(events[0]) is CommandAcked:
                # A SetMotors went out (each cycle): handling its ack touches nothing of the
                # host end, and a poll at the same instant on the same state finds nothing
                # more to do, so the poll again (the asyncio link's) is left out.
                break
        # The link re-arms its timer after every kick; only the last one of an instant counts,
        # so the deadline is asked for once, when the instant ends (``_arm``).
        self._armed = False

    def _arm(self) -> None:
        """The link's timer as its last kick left it: the host end's deadline, not before now."""
        self._armed = True
        deadline = self.host.next_deadline()
        if deadline is not None and not self._closing:
            now = self.now
            self._link_at = deadline if deadline > now else now
        else:
            self._link_at = None

    def submit(self, command: Command) -> _Sent:
        if self._closing or self.ended is not None:
            return _Sent(None)
        handle = self.host.submit(command, self.now)
        self._kick()
        return _Sent(handle)

    def drive(self, left: int, right: int) -> _Sent:
        return self.submit(SetMotors(left, right, 0))

    def send(self, command: Command, timeout_s: float | None = None) -> bool:
        """Submit and wait for the outcome; False on a timeout, a failure or the link's end."""
        sent = self.submit(command)
        if not self.wait(sent.done, timeout_s):
            return False
        return sent.handle is not None and sent.handle not in self._failed

    def report_age_s(self, report: Report) -> float:
        board_ms, at = self._newest
        return self.now - at + (board_ms - report.board_time_ms) / 1000

    def next_report(self) -> Report | None:
        """The next report, running instants until one has come; None once the link ended."""
        reports = self._reports
        while not reports:
            if self.ended is not None:
                return None
            self.step()
        return reports.popleft()

    def _handle(self, events: list[HostEvent]) -> None:
        for event in events:
            if type(event) is CommandAcked:
                continue  # the most common after reports, and nothing to do (a done handle)
            if isinstance(event, ReportArrived):
                item = report_of(event, self.now)
                if item is None:
                    continue
                self._newest = (item.board_time_ms, item.received_at)
                if len(self._reports) >= _REPORT_QUEUE:
                    self._reports.popleft()
                self._reports.append(item)
            elif isinstance(event, CommandFailed | CommandRefused):
                self._failed.add(event.handle)
            elif isinstance(event, FrameDropped):
                errors = self.stats.rx_errors
                errors[event.kind] = errors.get(event.kind, 0) + 1
            elif isinstance(event, Connected):
                self.identify = event.identify
            elif isinstance(event, BoardReset):
                if event.identify is not None:
                    self.identify = event.identify
                self.resets += 1
            elif isinstance(event, LinkDown | NoAnswer | GaveUp | VersionRefused):
                self._end(event.why)

    def _end(self, why: str) -> None:
        if self.ended is None:
            self.ended = why
            log.warning("direct lockstep: the link ended: %s", why)

    def close(self) -> None:
        """Board.close, then the emulator stops (its reader takes what is still written)."""
        if self.host.connected and self.ended is None:
            self.send(SetMotors(0, 0, 0), _CLOSE_WAIT_S)
        self._closing = True
        self.host.close(self.now)
        self._handle(self.host.events())
        self._board_reads()

    # --- the drive -------------------------------------------------------------------------

    def drive_plan(
        self,
        pilot: Pilot,
        *,
        period_ms: int,
        time_limit_ms: int,
        on_progress: ProgressListener | None = None,
    ) -> DriveResult:
        """``job.drive.drive_plan``'s course over this clock."""
        wiring = self.config.wiring
        if not self.send(ConfigureCounters(edge_counters(wiring))):
            raise BoardNotResponding(self.ended or "the board refused the edge counters")
        channels = tuple(sorted(set(wiring.analog_channels)))
        if not self.send(ConfigureReports(period_ms, channels)):
            raise BoardNotResponding(self.ended or "the board refused the report stream")
        cycle = ControlLoop(
            pilot,
            wiring,
            period_ms=period_ms,
            time_limit_ms=time_limit_ms,
            max_report_age_ms=self.config.link.max_report_age_ms,
            on_progress=on_progress,
        )
        failure: str | None = None
        counters = self.host.counters
        while True:
            report = self.next_report()
            if report is None:
                failure = f"link lost: {self.ended}"
                break
            if self.resets:
                break
            if cycle.step(report, self, self.report_age_s, counters["reports"]):
                failure = cycle.failure
                break
            assert cycle.decision is not None  # a step that went on decided
            if cycle.decision.burst_ms is not None:
                # The pilot counts on the drive stopping the motors after a burst (its clock
                # leaves out the time the robot stood); this driver has no BurstStops, so the
                # run would no longer be the asyncio lockstep's. Sparse reports bring it on.
                failure = (
                    "the direct lockstep driver does not drive stop-and-go bursts (reports "
                    "came too far apart): use the asyncio lockstep"
                )
                break
        if self.resets:
            failure = reset_failure(cycle.decision)
        connected = self.host.connected and self.ended is None
        if cycle.stopped and connected:
            self._stop_robot()
        if self.host.connected and self.ended is None:
            self._wind_down(release=cycle.stopped)
        return cycle.result(failure)

    def _stop_robot(self) -> None:
        identify = self.identify
        ttl_s = (identify.watchdog_ttl_ms if identify else 300) / 1000
        if not self.send(EmergencyStop(), ttl_s):
            log.warning("e-stop not confirmed; waiting out the watchdog")
            self.wait(lambda: False, ttl_s)

    def _wind_down(self, *, release: bool) -> None:
        stream_off = self.submit(ConfigureReports(0, ()))
        self.drive(0, 0)
        if release:
            self.submit(Release())
        deadline = self.now + WIND_DOWN_S
        while True:
            while self._reports:  # the wind-down answers every report with a stop
                self._reports.popleft()
                self.drive(0, 0)
            if stream_off.done() or self.ended is not None or not self.step(deadline):
                break


def drive_direct(
    scenario: Scenario,
    pilot: Pilot,
    config: RobotConfig,
    *,
    time_limit_ms: int,
    max_ms: int,
    on_progress: ProgressListener | None = None,
) -> tuple[DriveResult, dict[str, object], Emulator]:
    """One drive of ``pilot`` on a lockstep emulator of ``scenario``, directly: the drive's
    result, the link's statistics at its end and the emulator (``result`` set)."""
    _check(scenario)
    emulator = Emulator(scenario, port=MemoryPort(scenario.baud))
    lock = DirectLockstep(emulator, config, max_ms)
    started = time.perf_counter()
    lock.open()
    drive = lock.drive_plan(
        pilot,
        period_ms=config.report_period_ms,
        time_limit_ms=time_limit_ms,
        on_progress=on_progress,
    )
    link = host_stats(lock.stats, lock.host).snapshot()
    lock.close()
    m = emulator.machine
    m.sync_world()
    wall = time.perf_counter() - started
    m.close()
    summary = m.summary()
    summary["wall_s"] = round(wall, 4)
    emulator.result = RunResult(m.now, wall, list(m.world.events), summary, m.audit_summary())
    return drive, link, emulator


def _check(scenario: Scenario) -> None:
    why = []
    if scenario.clock != "lockstep":
        why.append("a real-time clock")
    if scenario.board != "python":
        why.append(f"the {scenario.board} board")
    faults = scenario.faults
    if faults.resets or faults.cable_pulls:
        why.append("board resets or cable pulls")
    if faults.to_board.active or faults.to_host.active:
        why.append("wire faults")
    if why:
        raise ValueError(
            f"the direct lockstep driver does not take {', '.join(why)}: use the asyncio "
            "lockstep (run_on_emulator without direct)"
        )
