"""The machine: a board, the world, both wire directions, the faults, the audit and the record,
advanced together in world milliseconds. The clock (runner.py) decides when time moves and when
the host's bytes come in; everything else happens here, the same way under either clock.
"""

from __future__ import annotations

import os
import random
from collections.abc import Callable
from math import ceil
from typing import TypeVar

from .audit import Audit
from .emulated_board import EmulatedBoard, PythonEmulatedBoard
from .events import EventKind
from .faults import ByteFaultInjector
from .record import RunRecorder
from .scenario import Scenario
from .uart import PacedLine
from .world import World

__all__ = ["Machine", "make_emulated_board"]


def make_emulated_board(scenario: Scenario) -> EmulatedBoard:
    """The board ``scenario.board`` names, with its boot ids from the scenario's seed and boot
    nonce (the same RNG for every board, so the Python and the C board boot with the same ids).
    Without a fixed nonce every start draws one: a restarted emulator is a new board."""
    nonce = scenario.boot_nonce
    if nonce is None:
        nonce = int.from_bytes(os.urandom(8), "big")
    rng = random.Random(f"{scenario.seed}:board:{nonce}")
    if scenario.board == "c-host":
        from .stub_boards import (
            HostBuildEmulatedBoard,  # imported here: the firmware launchers only when asked
        )

        return HostBuildEmulatedBoard(rng)
    if scenario.board == "ucsim":
        from .stub_boards import UcsimEmulatedBoard

        return UcsimEmulatedBoard(rng)
    w = scenario.wiring
    servos = [w.claw_closed_deg if i == w.claw_servo else 0 for i in range(8)]
    return PythonEmulatedBoard(rng, power_up_servos=servos)


_C = TypeVar("_C", bound=type)


def _python_class(cls: _C) -> _C:
    """Nothing at run time; a class decorator mypyc does not know keeps a compiled module's
    class a Python class, whose methods the benchmarks time by wrapping them."""
    return cls


@_python_class
class Machine:
    def __init__(
        self,
        scenario: Scenario,
        *,
        paced: bool = True,
        whole_frames: bool = True,
        board: EmulatedBoard | None = None,
        recorder: RunRecorder | None = None,
    ) -> None:
        self.scenario = scenario
        seed = scenario.seed
        self.world = World(scenario)
        # A board made here from scenario.board is the machine's to close; a given one is not.
        self._owns_board = board is None
        self.board: EmulatedBoard = board or make_emulated_board(scenario)
        # A board whose UART runs on its own clock (s51's) paces its bytes itself: pacing them
        # again at the world's baud would, with a board clock faster than the wall's, build a
        # backlog that never drains (seconds of sensor latency).
        baud = scenario.baud if paced and not getattr(self.board, "paces_uart", False) else None
        self.to_board = PacedLine(baud)
        self.to_host = PacedLine(baud)
        self._lines = (self.to_board, self.to_host)
        # The clock sleeps until a whole frame has arrived (virtual time), or until each byte
        # (real time behind a pty, where the host sees bytes as a UART delivers them).
        self.whole_frames = whole_frames
        plan = scenario.faults
        self.faults_to_board = ByteFaultInjector(plan.to_board, random.Random(f"{seed}:to_board"))
        self.faults_to_host = ByteFaultInjector(plan.to_host, random.Random(f"{seed}:to_host"))
        self.recorder = recorder
        # Bytes the host's UART or USB adapter still sends after the host discarded its output
        # (beyond the byte on the line): a 16550 holds 16, a USB adapter's chip often a whole
        # frame. 0 models a driver that keeps nothing the discard cannot reach.
        self.host_fifo_bytes = 0
        self.discarded_by_host = 0  # bytes the host's discards kept off the wire
        self._wire_faults = plan.to_board.active or plan.to_host.active
        self.now = 0
        self.cable_in = True
        self.on_cable: Callable[[bool], None] | None = None  # the runner closes/reopens a pty
        self.host_out = bytearray()  # arrived at the host's end, for the runner to write
        self.reports = 0
        self.lost_to_cable = 0
        self.boot_ids: list[int] = []
        self._board_t0 = 0
        self._resets = sorted(r.at_ms for r in plan.resets)
        self._pulls = sorted((p.at_ms, p.at_ms + p.duration_ms) for p in plan.cable_pulls)
        self._pull_end: int | None = None
        self._recorded_events = 0
        self._serviced_at = -1
        self._due: int | None = None  # next_due, until something changes
        self._world_at = 0  # physics has run up to here (world ms)
        self._applied = (0, 0, 0)  # what the world last took of the actuators
        w = scenario.wiring  # the ports the world sees, looked up once (asked every SetMotors)
        self._ports = (w.motor_left, w.motor_right, w.claw_servo)
        self.audit = Audit()
        self.pulls_done = 0
        self.resets_done = 0
        # The last run_until stopped short of its target: the board, on a clock of its own
        # that lags (the uCsim build on a busy machine), holds the world (world_hold_ms).
        self.held = False
        self._hold: Callable[[], int | None] | None = getattr(self.board, "world_hold_ms", None)
        # The Python board's edge-counter samples (every 20 ms, on v3 2 ms from its reports):
        # half its sensor reads, which need only the counters' channels, and, as ticks of their
        # own, a wake-up of the machine each. The machine runs them at the next tick instead,
        # each at its own millisecond (``run_samples``): the same readings, fewer wake-ups.
        self._sampled: PythonEmulatedBoard | None = None
        if isinstance(self.board, PythonEmulatedBoard):
            self._sampled = self.board
            self.board.samples_run_by_caller = True
        if hasattr(self.board, "on_frame"):
            self.board.on_frame = self.audit.board_accepted

    # --- set-up ----------------------------------------------------------------------------

    def start(self) -> None:
        self._power_on()

    def _power_on(self) -> None:
        self.board.power_on(self.now)
        self._board_t0 = self.now
        self.boot_ids.append(self.board.boot_id)
        self.sync_world()
        self.world.apply(self.board.actuators, self.now)
        self._applied = self._actuator_key()

    def _actuator_key(self) -> tuple[int, int, int]:
        act = self.board.actuators
        left, right, claw = self._ports
        return act.motors[left], act.motors[right], act.servos[claw]

    def _actuate(self) -> None:
        """The world takes the board's actuators if what it sees of them (the motors, the
        claw) changed; only then must physics catch up first, with the old values."""
        key = self._actuator_key()
        if key != self._applied:
            self.sync_world()
            self.world.apply(self.board.actuators, self.now)
            self._applied = key

    # --- host side -------------------------------------------------------------------------

    def from_host(self, data: bytes, at_ms: float | None = None) -> None:
        """Bytes the host wrote, entering the wire at ``at_ms`` (default: now; the clock
        gives the exact time, which may lie between two milliseconds)."""
        at = float(self.now) if at_ms is None else max(at_ms, float(self.now))
        self.audit.host_sent(data, at)  # as the host sent them, before any fault
        self._due = None
        if not self.cable_in:
            self.lost_to_cable += len(data)
            return
        if self._wire_faults and self._faulty(self.faults_to_board):
            for stall, piece in self.faults_to_board.apply(data):
                self.to_board.push(piece, at, stall)
        elif self.to_board.byte_ms == 0.0 and self.to_board.idle:
            self._to_board(data)  # an unpaced wire, nothing held back: the board has it now
        else:
            self.to_board.push(data, at)

    def host_discarded(self, at_ms: float | None = None) -> None:
        """The host discarded its output at ``at_ms`` (tcflush): what the wire had not
        carried yet, beyond the host's FIFO, never arrives."""
        at = float(self.now) if at_ms is None else max(at_ms, float(self.now))
        self._due = None
        self.discarded_by_host += self.to_board.discard(at, self.host_fifo_bytes)

    def _to_board(self, data: bytes) -> None:
        if self.recorder:
            self.recorder.bytes("to_board", self.now, self.now - self._board_t0, data)
        self.board.receive(data, self.now)
        self._actuate()

    def take_host_bytes(self) -> bytes:
        out = bytes(self.host_out)
        self.host_out.clear()
        return out

    def _faulty(self, injector: ByteFaultInjector) -> bool:
        plan = self.scenario.faults
        if not (self._wire_faults and injector.faults.active) or self.now < plan.from_ms:
            return False
        return plan.until_ms is None or self.now < plan.until_ms

    # --- time ------------------------------------------------------------------------------

    def run_until(self, target_ms: int) -> None:
        """Advance to ``target_ms``: everything due on the way at its millisecond. Physics is
        lazy: the world catches up (in substeps) only when something touches it (a sensor
        read, an actuator change, an event), so a wake-up that only moves bytes costs none."""
        hold = self._hold
        if hold is not None:
            cap = hold()
            self.held = cap is not None and cap < target_ms
            if cap is not None and self.held:
                target_ms = max(self.now, cap)
        while True:
            if self._serviced_at != self.now:
                self.service()
            if self.now >= target_ms:
                return
            due = self.next_due()
            self.now = due if due < target_ms else target_ms

    def sync_world(self) -> None:
        """Physics up to now."""
        if self._world_at < self.now:
            self.world.run(self._world_at, self.now, self.scenario.substep_ms)
            self._world_at = self.now

    def _counter_read(self, at_ms: int, channels: frozenset[int]) -> list[int]:
        """An edge-counter sample's readings at ``at_ms`` (not after now), physics up to then,
        as a tick of the sample's own would have read them."""
        assert self._world_at <= at_ms, "a sample run after physics passed it"
        if self._world_at < at_ms:
            self.world.run(self._world_at, at_ms, self.scenario.substep_ms)
            self._world_at = at_ms
        return self.world.inputs(at_ms, channels).analog

    def next_due(self) -> int:
        """The next world millisecond at which something other than physics happens: the
        board's next tick (report, watchdog), a frame (or byte) arriving either way, a timed
        fault. Always later than now. Kept until the next service or host bytes."""
        if self._due is not None:
            return self._due
        self._due = due = self._next_due()
        return due

    def _next_due(self) -> int:
        now = self.now
        soonest = now + 1
        tick = self.board.next_tick_in(now)
        due = now + tick if tick > 1 else soonest
        for line in self._lines:
            if line.chunks:
                arrives = line.next_due(self.whole_frames)
                if arrives is not None:
                    at = ceil(arrives - 1e-9)
                    if at < due:
                        due = at if at > soonest else soonest
        if self._resets:
            due = min(due, max(soonest, self._resets[0]))
        if self._pull_end is not None:
            due = min(due, max(soonest, self._pull_end))
        elif self._pulls:
            due = min(due, max(soonest, self._pulls[0][0]))
        return due

    def service(self) -> None:
        """Everything due at ``now`` except physics."""
        now = self.now
        self._serviced_at = now
        self._due = None
        if self._sampled is not None:  # first: they come before anything of this tick
            self._sampled.run_samples(now, self._counter_read)
        if self._resets and now >= self._resets[0]:
            self._resets.pop(0)
            self._reset()
        if self._pulls or self._pull_end is not None:
            self._cable(now)
        board, world = self.board, self.world
        sampled = self._sampled
        to_board, to_host = self.to_board, self.to_host
        if to_board.chunks:
            rx = to_board.pop(now, self.whole_frames)
            if rx:
                self._to_board(rx)
        if board.wants_inputs(now):
            if self._world_at < now:
                self.sync_world()
            inputs = world.inputs(now, sampled.channels_read(now) if sampled is not None else None)
            board.set_inputs(inputs.analog, inputs.digital, inputs.dips)
        tick = board.tick(now, to_host.backlog() if to_host.chunks else 0)
        if tick.watchdog and (world.robot.pwm_left or world.robot.pwm_right):  # at rest: no news
            self.sync_world()
            world.note(EventKind.WATCHDOG, now, -1, "motors stopped by the watchdog")
        if tick.watchdog or tick.actuated:
            self._actuate()
        if tick.reported:
            self.reports += 1
            if self.recorder:
                self.sync_world()
                self.recorder.state(now, now - self._board_t0, world.state(), board.actuators)
        out = board.take_output()
        arrived = b""
        if out:
            if not self.cable_in:
                self.lost_to_cable += len(out)
            elif self._wire_faults and self._faulty(self.faults_to_host):
                for stall, piece in self.faults_to_host.apply(out):
                    to_host.push(piece, now, stall)
            elif to_host.byte_ms == 0.0 and not to_host.chunks:
                arrived = out  # an unpaced wire, nothing held back: the host has it now
            else:
                to_host.push(out, now)
        if to_host.chunks:
            arrived += to_host.pop(now, self.whole_frames)
        if arrived:
            self.host_out += arrived
            if self.recorder:
                self.recorder.bytes("to_host", now, now - self._board_t0, arrived)
        if self.recorder and len(world.events) > self._recorded_events:
            for event in world.events[self._recorded_events :]:
                self.recorder.event(event)
            self._recorded_events = len(world.events)

    def _reset(self) -> None:
        self.sync_world()
        self.resets_done += 1
        self.to_board.clear()  # bytes arriving at a rebooting board are lost
        self.world.note(EventKind.BOARD_RESET, self.now, -1, "board reset")
        self._power_on()

    def _cable(self, now: int) -> None:
        if self._pull_end is None and self._pulls and now >= self._pulls[0][0]:
            self.sync_world()
            self._pull_end = self._pulls.pop(0)[1]
            self.pulls_done += 1
            self.cable_in = False
            self.to_board.clear()
            self.to_host.clear()
            self.world.note(EventKind.CABLE_PULLED, now, -1, "cable pulled")
            if self.on_cable:
                self.on_cable(False)
        elif self._pull_end is not None and now >= self._pull_end:
            self.sync_world()
            self._pull_end = None
            self.cable_in = True
            self.world.note(EventKind.CABLE_RESTORED, now, -1, "cable back in")
            if self.on_cable:
                self.on_cable(True)

    def close(self) -> None:
        """End the board's process, if the machine made a board that has one."""
        close = getattr(self.board, "close", None)
        if self._owns_board and close is not None:
            close()

    def summary(self) -> dict[str, object]:
        board = self.board
        return {
            "world_ms": self.now,
            "reports": self.reports,
            "boot_ids": self.boot_ids,
            "deliveries": [(e.cell, e.t_ms) for e in self.world.deliveries],
            "collisions": len(self.world.collisions),
            "events": len(self.world.events),
            "faults_to_board": self.faults_to_board.counts,
            "faults_to_host": self.faults_to_host.counts,
            "lost_to_cable": self.lost_to_cable,
            "skipped_reports": getattr(board, "skipped_reports", 0),
            # A board on its own clock (uCsim): how far the world had to wait for it, at most.
            "board_lag_ms": getattr(board, "max_lag_ms", 0),
            "board": type(board).__name__,
            "divergences": len(getattr(board, "divergences", ())),
        }

    def audit_summary(self) -> dict[str, object]:
        """The audit's figures and the faults injected (``RunResult.audit``)."""
        audited = hasattr(self.board, "on_frame")
        figures = self.audit.summary(
            {
                "to_board": dict(self.faults_to_board.counts),
                "to_host": dict(self.faults_to_host.counts),
                "pulls": self.pulls_done,
                "resets": self.resets_done,
                "lost_to_cable": self.lost_to_cable,
            }
        )
        if not audited:  # a board that cannot say what it accepted (the uCsim build)
            figures["forged_accepted"] = figures["applied_twice"] = None
        return figures
