"""The drive's half of stop-and-go (pilot/_lossy.py): a decision that moves in a burst is sent
again while the burst lasts and followed by a stop at its end, sent again until a newer
decision comes (so is a stop the pilot decides). On a link this lossy one SetMotors in two is
lost: a burst whose only frame was lost would not move, and a burst whose only stop was lost
would drive on until the next report.

Each frame is sent one frame time after the one before (the line carries no more), so a burst
starts and ends at most a frame time or two late, alike at both ends: the robot moves about
the burst's length, which the pilot counts on its clock. A repeat of the decision is a new
SetMotors with its own deadline, sent only within the burst: every motion it causes ends
within the burst and a frame time of the report the decision was made on."""

from __future__ import annotations

import asyncio

from ..board import Board
from ..protocol import SetMotors, encode_host_frame
from ..wiring import Wiring

__all__ = ["BurstStops"]

# On the wire, COBS byte and delimiter included: the same for every SetMotors (8 bytes).
_SET_MOTORS_BYTES = len(encode_host_frame(SetMotors(0, 0, 0), 0))
# A stop goes this many times more a frame time apart, then every other frame time until the
# next decision, so the other frames (the claw's SetServo, which a G waits for, among them)
# have half the line. At 3 % byte damage one SetMotors in two arrives: a stop sent only a few
# times was lost now and then for a whole report gap, and the robot, spinning on, turned past
# its line (the pilot's clock counted a burst, the wheels ran 230 ms).
_QUICK_STOPS = 2


class BurstStops:
    def __init__(self, board: Board, wiring: Wiring, baudrate: int) -> None:
        self._board = board
        self._stop = wiring.motor_ports(0, 0)
        self._frame_s = _SET_MOTORS_BYTES * 10 / max(1, baudrate)
        self._timer: asyncio.TimerHandle | None = None
        self._ends_at = 0.0
        self.sent = 0  # frames sent for bursts (repeats and stops), for the run's figures

    def decided(self, ports: tuple[int, int], burst_ms: int | None) -> None:
        """A decision went out as ``ports``: drive it ``burst_ms`` (0: a stop, sent again
        until the next decision; None: it holds until then, nothing to do)."""
        self.cancel()
        if burst_ms is None:
            return
        loop = asyncio.get_running_loop()
        if burst_ms == 0 or ports == self._stop:
            self._timer = loop.call_later(self._frame_s, self._halt, _QUICK_STOPS)
            return
        self._ends_at = loop.time() + burst_ms / 1000
        self._timer = loop.call_later(self._frame_s, self._repeat, ports)

    def cancel(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _repeat(self, ports: tuple[int, int]) -> None:
        loop = asyncio.get_running_loop()
        now = loop.time()
        if now + self._frame_s < self._ends_at:
            self._send(ports)
            self._timer = loop.call_later(self._frame_s, self._repeat, ports)
        else:
            self._timer = loop.call_at(self._ends_at, self._halt, _QUICK_STOPS + 1)

    def _halt(self, quick: int) -> None:
        self._send(self._stop)
        wait = self._frame_s if quick > 1 else 2 * self._frame_s
        self._timer = asyncio.get_running_loop().call_later(wait, self._halt, quick - 1)

    def _send(self, ports: tuple[int, int]) -> None:
        self._board.drive(*ports)
        self.sent += 1
