"""``aksen-bridge drive --port DEV``: drive the robot by hand from the terminal.

Arrow keys (or w a s d) drive while they come: every press, and every auto-repeat of a held
key, drives for a short time-to-live (``--ttl-ms``), so letting go stops the robot within it.
Space stops, + and - change the speed, x latches the board's e-stop and r releases it, q quits.
A live line shows the motors and the sensors as the wiring names them; while the board holds an
e-stop (this session's, or one an earlier host left latched: a handshake does not lift it) the
line says so and how to release it, since the wheels then ignore every key.

The terminal is put in cbreak mode (termios: no line buffering, no echo; Ctrl-C still a
signal) and restored on every way out; the session stops the motors on every way out, and the
board's own watchdog runs on the same TTL, so a host that dies stops the robot as well.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import shutil
import termios
import tty
from collections.abc import Awaitable, Iterator
from dataclasses import dataclass
from typing import TextIO

from ..config import RobotConfig
from ._keys import MAX_SPEED, MIN_SPEED, Hold, Key, KeyReader, wheels_for
from ._session import TableError, TableSession, open_session, readings_line

__all__ = ["DriveSettings", "cbreak", "drive_by_hand"]

_TICK_S = 0.05  # how often the hold is looked at: a stop is at most this late after the TTL
_REFRESH_S = 0.1  # a held setpoint is sent again this often (it feeds the board's watchdog)
_SHOW_S = 0.1  # the live line is drawn at most this often


@dataclass(frozen=True)
class DriveSettings:
    ttl_ms: int = 400
    speed: int = 5


@contextlib.contextmanager
def cbreak(fd: int) -> Iterator[None]:
    """The terminal on ``fd`` in cbreak mode for the block, restored as it was afterwards."""
    saved = termios.tcgetattr(fd)
    tty.setcbreak(fd, termios.TCSANOW)
    try:
        yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


async def drive_by_hand(
    path: str, config: RobotConfig, settings: DriveSettings, fd: int, out: TextIO
) -> int:
    """Drive from the terminal on ``fd`` until q (0) or the end of its input."""
    with cbreak(fd):
        async with open_session(path, config, watchdog_ms=settings.ttl_ms) as session:
            out.write(
                f"drive     arrows or w a s d: drive while pressed ({settings.ttl_ms} ms a "
                "press); space: stop; + -: speed; x: e-stop; r: release it; q: quit\n"
            )
            return await _Driver(session, settings, fd, out).run()


class _Driver:
    def __init__(self, session: TableSession, settings: DriveSettings, fd: int, out: TextIO):
        self.session = session
        self.fd = fd
        self.out = out
        self.speed = settings.speed
        self.hold = Hold(settings.ttl_ms / 1000.0)
        self.keys: asyncio.Queue[Key] = asyncio.Queue()
        self._reader = KeyReader()
        self._sent_at = 0.0
        self._shown_at = 0.0
        self._estop_task: asyncio.Task[None] | None = None
        self._latched = False  # this session's e-stop: the link refuses driving from x to r
        self._estop_problem: str | None = None

    def _readable(self) -> None:
        try:
            data = os.read(self.fd, 64)
        except OSError:  # the terminal went away (a closed window): as the end of input
            data = b""
        for key in self._reader.feed(data) if data else [Key.QUIT]:
            self.keys.put_nowait(key)

    async def run(self) -> int:
        loop = asyncio.get_running_loop()
        loop.add_reader(self.fd, self._readable)
        try:
            while True:
                try:
                    key: Key | None = await asyncio.wait_for(self.keys.get(), _TICK_S)
                except TimeoutError:
                    key = None
                if key in (Key.QUIT, Key.INTERRUPT):
                    return 0 if key is Key.QUIT else 130
                self._take(key, loop.time())
                self._show(loop.time())
        finally:
            loop.remove_reader(self.fd)
            self.out.write("\n")
            self.out.flush()

    def _take(self, key: Key | None, now: float) -> None:
        if key is Key.FASTER:
            self.speed = min(self.speed + 1, MAX_SPEED)
        elif key is Key.SLOWER:
            self.speed = max(self.speed - 1, MIN_SPEED)
        elif key in (Key.ESTOP, Key.RELEASE):
            self.hold.release()
            self._estop(key)
        elif key is not None and (wheels := wheels_for(key, self.speed)) is not None:
            self.hold.press(wheels, now)
        if self.session.ended:
            raise TableError("the board stopped reporting (cable, power?): the robot is stopped")
        if self._estop_problem is not None:
            raise TableError(self._estop_problem)
        if self._held():
            self.hold.release()  # the link refuses nonzero speeds now: asking only fails
        wheels = self.hold.now(now)
        changed = wheels != self.session.wheels
        if changed or (wheels != (0, 0) and now - self._sent_at >= _REFRESH_S):
            self.session.drive(*wheels)
            self._sent_at = now

    def _held(self) -> bool:
        """The e-stop holds: latched by this session, or shown by the board's reports."""
        report = self.session.latest
        return self._latched or (report is not None and report.estop_hold)

    def _estop(self, key: Key) -> None:
        """An e-stop always goes out at once; a Release waits until the e-stop before it is
        confirmed (the link would otherwise latch again behind it) and is ignored until then."""
        pending = self._estop_task is not None and not self._estop_task.done()
        board = self.session.board
        if key is Key.ESTOP:
            self._latched = True
            step = board.estop()
        elif pending:
            return
        else:
            step = board.release()
        self._estop_task = asyncio.create_task(self._await(step, key))

    async def _await(self, step: Awaitable[None], key: Key) -> None:
        try:
            await step
            if key is Key.RELEASE and self._estop_task is asyncio.current_task():
                self._latched = False  # not when an x came while it was on its way
        except Exception as exc:  # the link's failure, for the user, once
            what = "the e-stop" if key is Key.ESTOP else "releasing the e-stop"
            self._estop_problem = f"{what} failed: {exc}; the robot is stopped"

    def _show(self, now: float) -> None:
        if now - self._shown_at < _SHOW_S:
            return
        self._shown_at = now
        left, right = self.session.wheels
        text = f"motors {left:+3d} {right:+3d} (speed {self.speed})  "
        report = self.session.latest
        if report is None:
            text += "no report yet"
        else:
            holds = "  E-STOP HOLD (r releases it)" if self._held() else ""
            wiring = self.session.wiring
            text += readings_line(wiring, report.analog, report.digital, report.dips, holds)
        width = shutil.get_terminal_size().columns
        self.out.write("\r\x1b[K" + text[: max(width - 1, 20)])
        self.out.flush()
