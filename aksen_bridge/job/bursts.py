"""The drive's half of stop-and-go (pilot/_lossy.py): a decision that moves in a burst is sent
again while the burst lasts and followed by a stop at its end, sent again until a newer decision
comes. On a link this lossy one SetMotors in two is lost: a burst whose only frame was lost
would not move, and a burst whose only stop was lost would drive on until the next report.

Each frame is sent one frame time after the one before (the line carries no more), so a burst
starts and ends at most a frame time or two late, alike at both ends: the robot moves about
the burst's length, which the pilot counts on its clock. A repeat of the decision is a new
SetMotors with its own deadline, sent only within the burst: every motion it causes ends
within the burst and a frame time of the report the decision was made on."""

from __future__ import annotations

import asyncio

from ..board import Board
from ..wiring import Wiring

__all__ = ["BurstStops"]

_SET_MOTORS_BYTES = 11  # on the wire, delimiter and COBS included


class BurstStops:
    def __init__(self, board: Board, wiring: Wiring, baudrate: int) -> None:
        self._board = board
        self._stop = wiring.motor_ports(0, 0)
        self._frame_s = _SET_MOTORS_BYTES * 10 / max(1, baudrate)
        self._timer: asyncio.TimerHandle | None = None
        self._ends_at = 0.0
        self.sent = 0  # frames sent for bursts (repeats and stops), for the run's figures

    def decided(self, ports: tuple[int, int], burst_ms: int | None) -> None:
        """A decision went out as ``ports``: drive it ``burst_ms`` (None: it holds until the
        next decision, nothing to do)."""
        self.cancel()
        if burst_ms is None:
            return
        loop = asyncio.get_running_loop()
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
            self._timer = loop.call_at(self._ends_at, self._halt)

    def _halt(self) -> None:
        self._send(self._stop)
        self._timer = asyncio.get_running_loop().call_later(self._frame_s, self._halt)

    def _send(self, ports: tuple[int, int]) -> None:
        self._board.drive(*ports)
        self.sent += 1
