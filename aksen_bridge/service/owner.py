"""The mission queue on the board's owner (board_owner.py): missions queued, made ready (the
emulator gets a fresh world for each), started, driven by the job's control loop, ended and
kept, every step on the owner's task."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from typing import Any

from ..board import Board
from ..courses import Course
from ..job import JobResult, StopRequest, drive_mission
from ..job.progress import deliveries_done
from ..link import Report
from ..pilot import Decision
from .board_owner import BoardOwner, dropped
from .errors import Conflict, Invalid, NotFound
from .missions import Prepared, prepare
from .models import EstopSource, Mission, MissionRequest, MissionState, Progress

__all__ = ["Owner"]

log = logging.getLogger("aksen_bridge.service")

# What became of a mission stopped from outside, by the StopRequest's reason.
_STOPPED_AS = {"cancel": MissionState.CANCELLED}


class Owner(BoardOwner):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """As BoardOwner: site, store, hub, config, course, metrics."""
        super().__init__(*args, **kwargs)
        self.missions: dict[str, Mission] = {}
        self._prepared: dict[str, Prepared] = {}
        self._number = self.store.last_number()

    async def start(self) -> None:
        for m in self.store.recover("the service stopped while it ran"):
            self.missions[m.id] = m
            if m.state is MissionState.QUEUED:
                try:
                    self._prepared[m.id] = prepare(m.request, self.course, self.config)
                except Invalid as exc:  # the catalogue or the configuration changed since
                    m.state, m.failure = MissionState.FAILED, f"cannot plan it now: {exc}"
                    self._save(m, "failed")
            if not m.state.ended:
                self.hub.publish("mission", m.model_dump(mode="json"), key=m.id)
        await super().start()

    def queue_length(self) -> int:
        return sum(1 for m in self.missions.values() if not m.state.ended)

    def _course_now(self) -> Course:
        ready = self._prepared.get(self.ready or "")
        return ready.course if ready is not None else self.course

    async def _started_by_board(self, mission_id: str) -> None:
        await self._start(mission_id, "the board")

    def _save(self, mission: Mission, event: str | None = None) -> None:
        mission.updated_at = time.time()
        self.store.save(mission)
        self.hub.publish("mission", mission.model_dump(mode="json"), key=mission.id,
                         retain=not mission.state.ended)  # fmt: skip
        if event is not None:
            failure = f": {mission.failure}" if mission.failure else ""
            log.info("mission %s %s%s", mission.id, event, failure)

    # --- missions --------------------------------------------------------------------------

    def get(self, mission_id: str) -> Mission:
        mission = self.missions.get(mission_id)
        if mission is None:
            raise NotFound(f"no mission {mission_id!r}", field="id")
        return mission

    async def add(
        self, request: MissionRequest, prepared: Prepared, mission_id: str
    ) -> tuple[Mission, bool]:
        """Queue a mission; returns it and whether it is new. The same ``mission_id`` with the
        same request again is the same mission (a retry); with another request, a conflict."""
        known = self.missions.get(mission_id)
        if known is not None:
            if known.request != request:
                raise Conflict(f"mission id {mission_id!r} is taken by another request",
                               field="mission_id")  # fmt: skip
            return known, False
        self._number += 1
        now = time.time()
        mission = Mission(
            id=mission_id, number=self._number, state=MissionState.QUEUED, created_at=now,
            updated_at=now, request=request, plan=prepared.to_dict(),
            progress=Progress(total=len(prepared.plan.commands)),
        )  # fmt: skip
        self.missions[mission.id] = mission
        self._prepared[mission.id] = prepared
        self._save(mission, "queued")
        await self._advance()
        return mission, True

    async def _advance(self) -> None:
        """The first queued mission becomes ready when the robot is free: the emulator gets a
        fresh world for its course. A mission asked to autostart then starts."""
        if self.ready is not None or self.running is not None or self.latched or self._closing:
            return
        queued = [m for m in self.missions.values() if m.state is MissionState.QUEUED]
        if not queued:
            return
        mission = min(queued, key=lambda m: m.number)
        await self._open(self._prepared[mission.id].course, prepare_only=True)
        if self.board is None:
            return
        mission.state = MissionState.READY
        self.ready = mission.id
        self._save(mission, "ready")
        self._publish_robot()
        if mission.request.autostart:
            await self._start(mission.id, "autostart")

    async def start_mission(self, mission_id: str) -> Mission:
        return await self.call(self._start, mission_id, "the API")

    async def _start(self, mission_id: str, by: str) -> Mission:
        mission = self.get(mission_id)
        if mission.state is not MissionState.READY:
            raise Conflict(f"mission {mission_id} is {mission.state.value}, not ready")
        if self.latched:
            raise Conflict("the e-stop is latched: release it first")
        board = self.board
        if board is None:
            raise Conflict("the robot is offline")
        await self._stop_monitor()
        self._manual_until_ms = None
        default_ttl = board.identify.watchdog_ttl_ms
        if self._watchdog_ms != default_ttl:
            await board.set_watchdog(default_ttl)  # manual driving may have shortened it
            self._watchdog_ms = default_ttl
        if self.latched or self.board is not board:  # changed while this waited: check again
            self._start_monitor()
            raise Conflict("the e-stop was latched or the link lost while the start waited")
        self.ready, self.running = None, mission.id
        mission.state = MissionState.RUNNING
        self._save(mission, f"running (started by {by})")
        self._stop = StopRequest()
        self._mission_task = asyncio.create_task(self._drive(mission, board, self._stop))
        self._publish_robot()
        return mission

    async def _drive(self, mission: Mission, board: Board, stop: StopRequest) -> None:
        prepared = self._prepared[mission.id]
        result: JobResult | None = None
        failure: str | None = None
        try:
            result = await drive_mission(
                board, prepared.course, prepared.plan, config=self.config,
                profile=mission.request.profile, world=self.site.world,
                board_name=self.site.name, on_progress=self._progress(mission, prepared),
                stop=stop,
            )  # fmt: skip
        except asyncio.CancelledError:
            # A stop that came before the control loop began (nothing moved yet).
            task = asyncio.current_task()
            if stop.reason is None or task is None:
                raise
            task.uncancel()
            failure = f"stopped by {stop.reason}"
        except Exception as exc:  # the mission fails with a reason; the service goes on
            log.exception("mission %s crashed", mission.id)
            failure = f"{type(exc).__name__}: {exc}"
        self._inbox.put_nowait((lambda: self._finish(mission, result, failure, stop), dropped()))

    def _progress(self, mission: Mission, prepared: Prepared) -> Callable[[Decision, Report], None]:
        loop = asyncio.get_running_loop()
        wiring = self.config.wiring

        def on_progress(decision: Decision, report: Report) -> None:
            # Right after the SetMotors went out: the host's sensor-to-motor latency.
            self.metrics.cycle.observe(loop.time() - report.received_at)
            self.motors = decision.motors
            if decision.servo is not None:
                self.claw = "open" if wiring.claw_is_open(decision.servo) else "closed"
            p = decision.progress
            if p.done != mission.progress.done or p.command != mission.progress.command:
                finished = p.done != mission.progress.done
                mission.progress = Progress(
                    done=p.done, total=p.total, command=p.command,
                    deliveries=len(deliveries_done(prepared.plan, p.done)),
                    board_time_ms=report.board_time_ms,
                )  # fmt: skip
                self._save(mission)
                if finished:
                    stations = len(prepared.plan.stations)
                    log.info("mission %s: command %d/%d done, delivered %d/%d (%.1f s)",
                             mission.id, p.done, p.total, mission.progress.deliveries,
                             stations, report.board_time_ms / 1000)  # fmt: skip
            self._on_report(report)

        return on_progress

    async def _finish(
        self, mission: Mission, result: JobResult | None, failure: str | None, stop: StopRequest
    ) -> None:
        self.running, self._mission_task, self._stop = None, None, None
        self.motors = (0, 0)
        self._quiet_since = asyncio.get_running_loop().time()  # its own e-stop is lifted
        if result is not None:
            mission.result = result.to_dict()
            failure = result.failure
        if result is not None and result.success:
            mission.state = MissionState.DONE  # a stop that came after the last command
        elif stop.reason is not None:
            mission.state = _STOPPED_AS.get(stop.reason, MissionState.INTERRUPTED)
            failure = f"stopped by {stop.reason}"
        else:
            mission.state = MissionState.FAILED
            if failure is not None and failure.startswith("link lost"):
                # The board's watchdog stopped it; the next mission waits for a person.
                self.estop(EstopSource.LINK, f"mission {mission.id}: {failure}")
        mission.failure = failure if mission.state is not MissionState.DONE else None
        self._save(mission, mission.state.value)
        self._prepared.pop(mission.id, None)
        self._start_monitor()
        self._publish_robot()
        await self._advance()

    async def cancel(self, mission_id: str) -> Mission:
        return await self.call(self._cancel, mission_id)

    async def _cancel(self, mission_id: str) -> Mission:
        mission = self.get(mission_id)
        if mission.state.ended:
            raise Conflict(f"mission {mission_id} already ended: {mission.state.value}")
        if mission.state is MissionState.RUNNING:
            assert self._stop is not None
            self._stop.request("cancel", self._mission_task)  # the drive e-stops the robot
            return mission
        self._end_unstarted(mission, MissionState.CANCELLED)
        await self._advance()
        return mission

    async def delete(self, mission_id: str) -> None:
        await self.call(self._delete, mission_id)

    async def _delete(self, mission_id: str) -> None:
        mission = self.get(mission_id)
        if mission.state not in (MissionState.QUEUED, MissionState.READY):
            raise Conflict(f"mission {mission_id} is {mission.state.value}: only a queued one "
                           "can be deleted (cancel a running one)")  # fmt: skip
        self._end_unstarted(mission, None)
        del self.missions[mission_id]
        self.store.delete(mission_id)
        self.hub.forget("mission", mission_id)
        log.info("mission %s deleted", mission_id)
        await self._advance()

    def _end_unstarted(self, mission: Mission, state: MissionState | None) -> None:
        if self.ready == mission.id:
            self.ready = None
        self._prepared.pop(mission.id, None)
        if state is not None:
            mission.state = state
            self._save(mission, state.value)
        self._publish_robot()
