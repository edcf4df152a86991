"""The one task that owns the board, and the robot's live state.

Every command that reaches the robot (a mission's start and cancel, manual driving, the
release of the e-stop) is a job in the owner's inbox, run one at a time by its task, and
checks the robot's state when it runs, not when it was asked. Only the e-stop goes past the
inbox: ``estop()`` hands EmergencyStop to the link at once, where the host end sends it ahead
of everything waiting for the wire, and then lets the owner catch up.

Reports have one reader at a time: the mission's control loop (``job.drive_mission``) while a
mission runs, else the owner's monitor, which publishes the sensors and ends a manual drive at
its time-to-live in board time. The mission queue on top of this is owner.py.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Awaitable, Callable
from dataclasses import asdict
from typing import Any, TypeVar

from ..board import Board
from ..config import RobotConfig
from ..courses import Course
from ..job import StopRequest
from ..link import EStopActive, LinkError, Report
from ..protocol import EmergencyStop
from ..transport import TransportClosed
from .errors import Conflict
from .hub import Hub
from .metrics import Metrics
from .missions import board_says_go, decode_sensors
from .models import DriveRequest, EstopCause, EstopSource, RobotMode
from .site import Site
from .store import MissionStore

__all__ = ["BoardOwner", "dropped"]

log = logging.getLogger("aksen_bridge.service")
T = TypeVar("T")
Job = Callable[[], Awaitable[Any]]
REOPEN_S = 2.0
_DEFAULT_REASON = {
    EstopSource.API: "POST /api/v1/estop",
    EstopSource.DASHBOARD: "the e-stop on the dashboard",
    EstopSource.BOARD: "the board reported holding an e-stop the service had not asked for "
    "(held from before this service, or the board's own)",
    EstopSource.LINK: "the link to the board was lost while the robot moved",
}


class BoardOwner:
    def __init__(
        self,
        site: Site,
        store: MissionStore,
        hub: Hub,
        config: RobotConfig,
        course: Course,
        metrics: Metrics,
    ) -> None:
        self.site = site
        self.store = store
        self.hub = hub
        self.config = config
        self.course = course
        self.metrics = metrics
        self._inbox: asyncio.Queue[tuple[Job, asyncio.Future[Any]]] = asyncio.Queue()
        self._task: asyncio.Task[None] | None = None
        self._monitor: asyncio.Task[None] | None = None
        self._mission_task: asyncio.Task[None] | None = None
        self._stop: StopRequest | None = None
        self.running: str | None = None
        self.ready: str | None = None
        self.latched = False
        self.estop_cause: EstopCause | None = None
        # Reports older than this may still show the hold a release or a mission's own stop
        # just lifted: only a later one shows the board's own e-stop.
        self._quiet_since = 0.0
        self.motors: tuple[int, int] = (0, 0)
        self.claw: str = "unknown"
        self.last_report: Report | None = None
        self._manual_until_ms: int | None = None
        self._watchdog_ms: int | None = None
        self._board_go: str | None = None  # the ready mission the board's own start asked for
        self._stats_of: Board | None = None
        self._closing = False

    # --- life cycle ------------------------------------------------------------------------

    async def start(self) -> None:
        """Open the board (raising if it cannot be) and start the owner's task."""
        self.latched = self.store.estop_latched()  # a latched e-stop outlives a restart
        self.estop_cause = self.store.estop_cause() if self.latched else None
        await self._open(self.course, first=True)
        self._task = asyncio.create_task(self._serve(), name="owner")
        await self.call(self._advance)

    async def halt(self) -> None:
        """Shutdown, part one: the motors stop, a running mission ends interrupted."""
        self._closing = True
        if self._mission_task is not None and self._stop is not None:
            self._stop.request("shutdown", self._mission_task)
            await asyncio.wait({self._mission_task}, timeout=10)
            if self._task is not None and not self._task.done():
                await self.call(asyncio.sleep, 0)  # after the mission's _finish: saved
        board = self.site.board
        if board is not None and board.link.connected and self.motors != (0, 0):
            with contextlib.suppress(Exception):
                await asyncio.wait_for(board.set_motors(0, 0), 0.5)
            self.motors = (0, 0)

    async def close(self) -> None:
        """Shutdown, part two: the owner's task and the link."""
        await self.halt()
        for task in (self._task, self._monitor):
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await task
        await self.site.close()
        self.store.close()

    async def call(self, job: Callable[..., Awaitable[T]], *args: Any) -> T:
        """Run ``job(*args)`` on the owner's task, after everything asked before it."""
        future: asyncio.Future[T] = asyncio.get_running_loop().create_future()
        self._inbox.put_nowait((lambda: job(*args), future))
        return await future

    async def _serve(self) -> None:
        while True:
            job, future = await self._inbox.get()
            try:
                result = await job()
            except Exception as exc:
                if not future.done():
                    future.set_exception(exc)
            else:
                if not future.done():
                    future.set_result(result)

    # --- the board -------------------------------------------------------------------------

    @property
    def board(self) -> Board | None:
        board = self.site.board
        return board if board is not None and board.link.connected else None

    async def _open(
        self, course: Course, *, prepare_only: bool = False, first: bool = False
    ) -> None:
        """Open (or, for a mission, prepare) the board and watch its reports. Failing, the
        robot is offline and the owner tries again; at the very first open it raises."""
        await self._stop_monitor()
        try:
            board = (
                await self.site.prepare(course) if prepare_only else await self.site.open(course)
            )
        except (LinkError, TransportClosed, OSError) as exc:
            if first:
                raise
            log.error("cannot open the board: %s", exc)
            self._publish_robot()
            self._reopen_later()
            return
        if board is not self._stats_of:  # a new board (not the same one prepared again)
            self._stats_of = board
            self._watchdog_ms = board.identify.watchdog_ttl_ms
            board.link.on_stats(lambda stats: self.hub.publish("link", stats.snapshot()))
        if self.latched:
            board.link.submit(EmergencyStop())
        self._start_monitor()

    def _start_monitor(self) -> None:
        board = self.board
        if self._closing:
            return
        if board is None:
            self._reopen_later()
            return
        self._monitor = asyncio.create_task(self._watch(board), name="monitor")

    def _reopen_later(self) -> None:
        """The link gave up (a cable out for longer than give_up_s): try again and again."""
        if not self._closing and self._task is not None:
            loop = asyncio.get_running_loop()
            loop.call_later(REOPEN_S, self._inbox.put_nowait, (self._reopen, dropped()))

    async def _reopen(self) -> None:
        if self._closing or self.board is not None or self.running is not None:
            return
        log.warning("reopening the board")
        await self.site.close()
        await self._open(self._course_now())
        if self.board is None:
            self._reopen_later()

    async def _stop_monitor(self) -> None:
        task, self._monitor = self._monitor, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task

    async def _watch(self, board: Board) -> None:
        try:
            await board.configure_reports(
                self.config.report_period_ms, self.config.wiring.analog_channels
            )
            async for report in board.reports():
                self._on_report(report)
        except LinkError as exc:
            log.warning("report stream ended: %s", exc)
        if self._manual_until_ms is not None and not board.link.connected:
            # The stream ends only with the link (it outlasts reconnects): the watchdog
            # stopped the motors, and nothing moves again before a person has looked.
            self.estop(EstopSource.LINK, "the link was lost while driving by hand")
        self._publish_robot()
        if self.site.board is board and not board.link.connected:
            self._reopen_later()

    def _on_report(self, report: Report) -> None:
        self.last_report = report
        self.hub.publish("sensors", decode_sensors(report, self.config.wiring))
        pose = self.site.pose()
        if pose is not None:
            self.hub.publish("pose", pose)
        until = self._manual_until_ms
        if until is not None and (report.board_time_ms >= until or report.watchdog_hold):
            # The board's watchdog stops the motors at the TTL by itself; this only makes
            # sure, and tells. Nothing is ever resent for the client.
            self._manual_until_ms = None
            if self.motors != (0, 0) and self.board is not None:
                self.board.drive(0, 0)
            self.motors = (0, 0)
        idle = self.running is None and not self.latched
        if report.estop_hold and idle and report.received_at > self._quiet_since:
            self.estop(EstopSource.BOARD)
            idle = False
        ready = self.ready
        if ready is not None and idle and self._board_go != ready and self._go(report):
            self._board_go = ready
            self._inbox.put_nowait((lambda: self._started_by_board(ready), dropped()))
        self._publish_robot()

    def _go(self, report: Report) -> bool:
        return board_says_go(report, self.config.wiring)

    def _board_time_now(self) -> int:
        report = self.last_report
        if report is None:
            return 0
        elapsed = asyncio.get_running_loop().time() - report.received_at
        return report.board_time_ms + int(elapsed * 1000)

    # --- the robot's state -----------------------------------------------------------------

    @property
    def mode(self) -> RobotMode:
        if self.board is None:
            return RobotMode.OFFLINE
        if self.latched:
            return RobotMode.ESTOPPED
        if self.running is not None:
            return RobotMode.RUNNING
        if self._manual_until_ms is not None:
            return RobotMode.MANUAL
        if self.ready is not None:
            return RobotMode.READY
        return RobotMode.IDLE

    def robot(self) -> dict[str, Any]:
        board = self.site.board
        report = self.last_report
        return {
            "mode": self.mode.value,
            "estop": self.latched,
            "estop_cause": self.estop_cause.model_dump(mode="json") if self.estop_cause else None,
            "link": board.stats.snapshot() if board is not None else {"connected": False},
            "board": asdict(board.identify) if board is not None and board.link.identify else None,
            "sensors": decode_sensors(report, self.config.wiring) if report else None,
            "motors": self.motors,
            "claw": self.claw,
            "mission": self.running or self.ready,
            "queue_length": self.queue_length(),
        }

    def _publish_robot(self) -> None:
        r = self.robot()
        r.pop("sensors")  # its own topic
        r.pop("link")
        self.hub.publish("robot", r)

    # --- e-stop and manual driving ---------------------------------------------------------

    def estop(
        self, source: EstopSource = EstopSource.API, reason: str | None = None
    ) -> asyncio.Future[None] | None:
        """Latch the e-stop now, ahead of the inbox and of everything waiting for the wire.
        Returns the link's confirmation (a report showing the e-stop held), None offline.
        The first latch names the cause; pressing it again changes nothing."""
        # The wire before the disk and the log: the frame goes out (cutting the one in
        # progress) before the SQLite commit, which can take milliseconds. A crash in between
        # loses only the record; the board holds the e-stop through a restart and reports it.
        board = self.board
        confirmed = board.link.submit(EmergencyStop()) if board is not None else None
        first = not self.latched
        self.latched = True
        if first:
            why = reason or _DEFAULT_REASON[source]
            self.estop_cause = EstopCause(source=source, reason=why, at=time.time())
            self.store.set_estop_latched(True, self.estop_cause)
            self.metrics.estops.inc()
            log.warning("e-stop latched by %s: %s", source.value, why)
        self._manual_until_ms = None
        self.motors = (0, 0)
        if self._mission_task is not None and self._stop is not None:
            self._stop.keep_estop = True
            self._stop.request("e-stop", self._mission_task)
        self._publish_robot()
        return confirmed

    async def release(self) -> None:
        await self.call(self._release)

    async def _release(self) -> None:
        if not self.latched:
            return
        if self.running is not None:
            raise Conflict("the interrupted mission is still stopping; try again")
        board = self.board
        if board is not None:
            try:
                await board.release()
            except EStopActive as exc:  # the Release was on the line when the e-stop came
                raise Conflict("the e-stop was pressed again while releasing: it holds") from exc
            if board.link.host.latched:  # pressed again after the Release went out
                raise Conflict("the e-stop was pressed again while releasing: it holds")
        self.latched, self.estop_cause = False, None
        self._quiet_since = asyncio.get_running_loop().time()
        self.store.set_estop_latched(False)
        log.warning("e-stop released")
        self._publish_robot()
        await self._advance()

    async def drive(self, request: DriveRequest) -> None:
        await self.call(self._drive_manual, request)

    async def _drive_manual(self, request: DriveRequest) -> None:
        if self.running is not None:
            raise Conflict(f"mission {self.running} is running: cancel it to drive by hand")
        if self.latched:
            raise Conflict("the e-stop is latched: release it first")
        board = self.board
        if board is None:
            raise Conflict("the robot is offline")
        if self._watchdog_ms != request.ttl_ms:
            # The board stops the motors itself once ttl_ms pass without a new setpoint, so the
            # TTL holds where the motors are even if this service dies.
            await board.set_watchdog(request.ttl_ms)
            self._watchdog_ms = request.ttl_ms
            if self.latched or self.board is not board:  # changed while this waited
                raise Conflict("the e-stop was latched or the link lost while the drive waited")
        moving = (request.left, request.right) != (0, 0)
        self._manual_until_ms = self._board_time_now() + request.ttl_ms if moving else None
        self.motors = (request.left, request.right)
        board.drive(*self.config.wiring.motor_ports(request.left, request.right))
        self._publish_robot()

    # --- what the mission queue fills in (owner.py) ------------------------------------------

    def queue_length(self) -> int:
        return 0

    def _course_now(self) -> Course:
        """The course the board is to be opened for: the ready mission's, else the own."""
        return self.course

    async def _advance(self) -> None:
        """The robot became free: the next mission may get ready."""

    async def _started_by_board(self, mission_id: str) -> None:
        """The board's own start (DIP and lamp) for the ready mission."""


def dropped() -> asyncio.Future[Any]:
    """A future nobody awaits (jobs the owner posts to itself); errors are logged."""
    future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
    future.add_done_callback(_log_failure)
    return future


def _log_failure(future: asyncio.Future[Any]) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.warning("%s", future.exception())
