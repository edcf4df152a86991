"""The machine: a board, the world, both wire directions, the faults and the record, advanced
together in world milliseconds. The clocks (runner.py) decide when time moves and when the
host's bytes come in; everything else happens here, the same way under either clock.
"""

from __future__ import annotations

import random
from collections.abc import Callable

from ..protocol import Direction, FrameDecoder, SensorReport
from .board import Board, PythonBoard
from .events import EventKind
from .faults import ByteFaultInjector
from .record import RunRecorder
from .scenario import Scenario
from .uart import PacedLine
from .world import World

__all__ = ["Machine", "make_board"]


def make_board(scenario: Scenario) -> Board:
    """The board ``scenario.board`` names, with its boot ids from the scenario's seed (the same
    RNG for every board, so the Python and the C board boot with the same ids)."""
    rng = random.Random(f"{scenario.seed}:board")
    if scenario.board == "c-host":
        from .cboard import CBoard  # imported here: the firmware launchers only when asked

        return CBoard(rng)
    if scenario.board == "ucsim":
        from .cboard import UcsimCBoard

        return UcsimCBoard(rng)
    w = scenario.wiring
    servos = [w.claw_closed_deg if i == w.claw_servo else 0 for i in range(8)]
    return PythonBoard(rng, power_up_servos=servos)


class Machine:
    def __init__(
        self,
        scenario: Scenario,
        *,
        paced: bool,
        board: Board | None = None,
        recorder: RunRecorder | None = None,
    ) -> None:
        self.scenario = scenario
        seed = scenario.seed
        self.world = World(scenario)
        # A board made here from scenario.board is the machine's to close; a given one is not.
        self._owns_board = board is None
        self.board: Board = board or make_board(scenario)
        # A board whose UART runs on its own clock (s51's) paces its bytes itself: pacing them
        # again at the world's baud would, with a board clock faster than the wall's, build a
        # backlog that never drains (seconds of sensor latency).
        baud = scenario.baud if paced and not getattr(self.board, "paces_uart", False) else None
        self.to_board = PacedLine(baud)
        self.to_host = PacedLine(baud)
        plan = scenario.faults
        self.faults_to_board = ByteFaultInjector(plan.to_board, random.Random(f"{seed}:to_board"))
        self.faults_to_host = ByteFaultInjector(plan.to_host, random.Random(f"{seed}:to_host"))
        self.recorder = recorder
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
        # With faults on the way to the host, only decoding tells whether a report got through.
        self._sniff = (
            FrameDecoder(Direction.BOARD_TO_HOST)
            if plan.to_host.active or plan.cable_pulls
            else None
        )
        self._recorded_events = 0

    # --- set-up ----------------------------------------------------------------------------

    def start(self) -> None:
        self._power_on()

    def _power_on(self) -> None:
        self.board.power_on(self.now)
        self._board_t0 = self.now
        self.boot_ids.append(self.board.boot_id)
        self.world.apply(self.board.actuators, self.now)

    # --- host side -------------------------------------------------------------------------

    def from_host(self, data: bytes) -> None:
        """Bytes the host wrote, entering the wire now."""
        if not self.cable_in:
            self.lost_to_cable += len(data)
            return
        if self._faulty(self.faults_to_board):
            for stall, piece in self.faults_to_board.apply(data):
                self.to_board.push(piece, self.now, stall)
        elif self.to_board.byte_ms == 0.0 and self.to_board.idle:
            self._to_board(data)  # lockstep, nothing held back: the board has it now
        else:
            self.to_board.push(data, self.now)

    def _to_board(self, data: bytes) -> None:
        if self.recorder:
            self.recorder.bytes("to_board", self.now, data)
        self.board.receive(data, self.now)
        self.world.apply(self.board.actuators, self.now)

    def take_host_bytes(self) -> bytes:
        out = bytes(self.host_out)
        self.host_out.clear()
        return out

    def _faulty(self, injector: ByteFaultInjector) -> bool:
        plan = self.scenario.faults
        if not injector.faults.active or self.now < plan.from_ms:
            return False
        return plan.until_ms is None or self.now < plan.until_ms

    # --- time ------------------------------------------------------------------------------

    def service(self) -> bool:
        """Everything due at ``now`` except physics. True when a sensor report reached the
        host intact at this instant (under lockstep the world then waits for the answer)."""
        now = self.now
        if self._resets and now >= self._resets[0]:
            self._resets.pop(0)
            self._reset()
        if self._pulls or self._pull_end is not None:
            self._cable(now)
        board, world = self.board, self.world
        to_board, to_host = self.to_board, self.to_host
        if not to_board.idle:
            rx = to_board.pop(now)
            if rx:
                self._to_board(rx)
        if board.wants_inputs(now):
            inputs = world.inputs(now)
            board.set_inputs(inputs.analog, inputs.digital, inputs.dips)
        tick = board.tick(now, to_host.backlog() if not to_host.idle else 0)
        if tick.watchdog and (world.robot.pwm_left or world.robot.pwm_right):  # at rest: no news
            world.note(EventKind.WATCHDOG, now, -1, "motors stopped by the watchdog")
        if tick.watchdog or tick.actuated:
            world.apply(board.actuators, now)
        if tick.reported:
            self.reports += 1
            if self.recorder:
                self.recorder.state(now, now - self._board_t0, world.state(), board.actuators)
        out = board.take_output()
        arrived = b""
        if out:
            if not self.cable_in:
                self.lost_to_cable += len(out)
            elif self._faulty(self.faults_to_host):
                for stall, piece in self.faults_to_host.apply(out):
                    to_host.push(piece, now, stall)
            elif to_host.byte_ms == 0.0 and to_host.idle:
                arrived = out  # lockstep, nothing held back: the host has it now
            else:
                to_host.push(out, now)
        if not to_host.idle:
            arrived += to_host.pop(now)
        intact = False
        if arrived:
            self.host_out += arrived
            if self.recorder:
                self.recorder.bytes("to_host", now, arrived)
            if self._sniff is None:
                intact = tick.reported
            else:
                intact = any(isinstance(e, SensorReport) for e in self._sniff.feed(arrived))
        if self.recorder and len(world.events) > self._recorded_events:
            for event in world.events[self._recorded_events :]:
                self.recorder.event(event)
            self._recorded_events = len(world.events)
        return intact

    def step(self, dt_ms: int) -> None:
        """Physics from ``now`` to ``now + dt_ms``."""
        self.world.step(self.now, dt_ms)
        self.now += dt_ms

    def step_size(self) -> int:
        """The next physics step: a substep, cut short so the board reports on time."""
        dt = self.scenario.substep_ms
        due = self.board.next_report_in(self.now)
        if due is not None and 0 < due < dt:
            return due
        return dt

    def advance(self, limit_ms: int | None = None) -> None:
        """Physics up to the next instant something other than physics is due: the board's
        next tick, a timed fault, a byte arriving (every ms while the wire is busy)."""
        due = max(1, self.board.next_tick_in(self.now))
        if self.wire_busy:
            due = 1
        if self._resets:
            due = min(due, max(1, self._resets[0] - self.now))
        if self._pull_end is not None:
            due = min(due, max(1, self._pull_end - self.now))
        elif self._pulls:
            due = min(due, max(1, self._pulls[0][0] - self.now))
        if limit_ms is not None:
            due = min(due, max(1, limit_ms - self.now))
        end = self.now + due
        self.world.run(self.now, end, self.scenario.substep_ms)
        self.now = end

    @property
    def wire_busy(self) -> bool:
        return not (self.to_board.idle and self.to_host.idle)

    def _reset(self) -> None:
        self.to_board.clear()  # bytes arriving at a rebooting board are lost
        self.world.note(EventKind.BOARD_RESET, self.now, -1, "board reset")
        self._power_on()

    def _cable(self, now: int) -> None:
        if self._pull_end is None and self._pulls and now >= self._pulls[0][0]:
            self._pull_end = self._pulls.pop(0)[1]
            self.cable_in = False
            self.to_board.clear()
            self.to_host.clear()
            self.world.note(EventKind.CABLE_PULLED, now, -1, "cable pulled")
            if self.on_cable:
                self.on_cable(False)
        elif self._pull_end is not None and now >= self._pull_end:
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
            "board": type(board).__name__,
            "divergences": len(getattr(board, "divergences", ())),
        }
