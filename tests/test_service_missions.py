"""Missions and the robot through the API, with the emulated board's own motors as the judge:
the life cycle, cancel, the e-stop during a mission, manual driving stopping at its TTL, and
two clients racing. Real time (the TTL and the e-stop are about time); the emulated board is
in this process, so a test reads what its motors do, not what the service believes."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from service_support import SHORT, Service, eventually, running_service

from aksen_bridge.config import RobotConfig
from aksen_bridge.link import LinkSettings
from aksen_bridge.service.site import EmulatorSite


async def _running(svc: Service, mission_id: str = "m") -> dict[str, object]:
    status, mission = await svc.json(
        "POST", "/api/v1/missions", json={**SHORT, "mission_id": mission_id}
    )
    assert status == 201 and mission["state"] == "ready", mission
    status, mission = await svc.json("POST", f"/api/v1/missions/{mission_id}/start")
    assert status == 200 and mission["state"] == "running", mission
    await eventually(lambda: svc.board_motors() not in (None, (0, 0)), what="the robot moving")
    return mission


async def _state(svc: Service, mission_id: str) -> str:
    status, mission = await svc.json("GET", f"/api/v1/missions/{mission_id}")
    assert status == 200
    return str(mission["state"])


@pytest.mark.slow
async def test_a_mission_runs_from_ready_to_done(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await _running(svc)
        status, error = await svc.json("POST", "/api/v1/missions/m/start")
        assert status == 409 and "running" in error["detail"]
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "running" and robot["mission"] == "m"
        await eventually(
            lambda: svc.owner.missions["m"].state.ended, timeout=60, what="the mission ending"
        )
        status, mission = await svc.json("GET", "/api/v1/missions/m")
        assert mission["state"] == "done", mission["failure"]
        result = mission["result"]
        assert result["success"] is True and result["delivered"] == [65]
        assert result["commands"] == "FRRGWLL" and result["commands_done"] == 7
        assert mission["progress"]["done"] == 7 and mission["progress"]["deliveries"] == 1
        assert svc.board_motors() == (0, 0)
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "idle" and robot["queue_length"] == 0


async def test_cancel_stops_the_motors_and_the_next_mission_gets_ready(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await _running(svc, "first")
        await svc.json("POST", "/api/v1/missions", json={**SHORT, "mission_id": "second"})
        assert await _state(svc, "second") == "queued"
        status, _mission = await svc.json("POST", "/api/v1/missions/first/cancel")
        assert status == 202
        await eventually(lambda: svc.owner.missions["first"].state.ended, what="cancelled")
        assert await _state(svc, "first") == "cancelled"
        # A fresh emulator world for the next mission: its board drives nothing.
        await eventually(lambda: svc.owner.ready == "second", what="the next one ready")
        assert svc.board_motors() == (0, 0)
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["estop"] is False and robot["mode"] == "ready"


async def test_estop_during_a_mission_stops_the_board_and_latches(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await _running(svc)
        board = svc.owner.site.emulator.machine.board  # type: ignore[union-attr]
        status, answer = await svc.json("POST", "/api/v1/estop")
        assert status == 200 and answer["confirmed"] is True
        # Confirmed means a report showed the e-stop held: the board's motors are off now.
        assert svc.board_motors() == (0, 0)
        assert board.end.estop is True
        await eventually(lambda: svc.owner.missions["m"].state.ended, what="interrupted")
        status, mission = await svc.json("GET", "/api/v1/missions/m")
        assert mission["state"] == "interrupted" and "e-stop" in mission["failure"]
        # Latched: the drive's wind-down did not lift it, and nothing moves.
        await asyncio.sleep(0.3)
        assert board.end.estop is True and svc.board_motors() == (0, 0)
        status, _again = await svc.json("POST", "/api/v1/estop")
        assert status == 200  # idempotent
        status, error = await svc.json("PUT", "/api/v1/drive", json={"left": 5, "right": 5})
        assert status == 409 and "e-stop" in error["detail"]
        await svc.json("POST", "/api/v1/missions", json={**SHORT, "mission_id": "next"})
        assert await _state(svc, "next") == "queued"  # not ready while latched
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "estopped"
        for _ in range(2):
            status, _ = await svc.json("POST", "/api/v1/estop/release")
            assert status == 200
        await eventually(lambda: svc.owner.ready == "next", what="ready after release")
        async with svc.http.get(svc.url + "/metrics") as r:
            assert "aksen_estops_total 1.0" in await r.text()


async def test_manual_driving_stops_at_its_ttl_without_a_resend(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await eventually(lambda: svc.owner.last_report, what="a report")
        status, _ = await svc.json(
            "PUT", "/api/v1/drive", json={"left": 6, "right": -6, "ttl_ms": 400}
        )
        assert status == 200
        await eventually(lambda: svc.board_motors() == (6, -6), what="the motors on")
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "manual"
        started = asyncio.get_running_loop().time()
        await eventually(lambda: svc.board_motors() == (0, 0), timeout=3, what="the TTL stop")
        took = asyncio.get_running_loop().time() - started
        assert took < 2.0  # generous: the TTL is 400 ms of board time
        await asyncio.sleep(0.5)
        assert svc.board_motors() == (0, 0)  # and it stays off: nothing was resent
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "idle" and robot["motors"] == [0, 0]


async def test_manual_driving_is_refused_while_a_mission_runs(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await _running(svc)
        status, error = await svc.json("PUT", "/api/v1/drive", json={"left": 5, "right": 5})
        assert status == 409 and "running" in error["detail"]


async def test_two_clients_racing_for_the_robot(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await svc.json("POST", "/api/v1/missions", json={**SHORT, "mission_id": "race"})
        await eventually(lambda: svc.owner.last_report, what="a report")
        drive = {"left": 4, "right": 4, "ttl_ms": 1000}
        answers = await asyncio.gather(
            svc.json("POST", "/api/v1/missions/race/start"),
            svc.json("POST", "/api/v1/missions/race/start"),
            svc.json("PUT", "/api/v1/drive", json=drive),
        )
        starts = sorted(status for status, _ in answers[:2])
        assert starts == [200, 409]  # checked when it ran, one after the other
        drive_status, _ = answers[2]
        # The drive ran after the start (the mission owns the robot): refused. Had it run
        # first, the start takes the robot over; either way the mission drives alone.
        assert drive_status in (200, 409)
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "running"
        status, _error = await svc.json("PUT", "/api/v1/drive", json=drive)
        assert status == 409


async def test_an_estop_racing_a_drive_wins(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await eventually(lambda: svc.owner.last_report, what="a report")
        for ttl in (777, 888, 999):  # a new TTL: the drive waits for SetWatchdog's ack
            drive, estop = await asyncio.gather(
                svc.json("PUT", "/api/v1/drive", json={"left": 7, "right": 7, "ttl_ms": ttl}),
                svc.json("POST", "/api/v1/estop"),
            )
            assert estop[0] == 200 and drive[0] in (200, 409)
            await asyncio.sleep(0.2)
            assert svc.board_motors() == (0, 0)  # whichever ran first, nothing moves now
            _status, robot = await svc.json("GET", "/api/v1/robot")
            assert robot["mode"] == "estopped" and robot["motors"] == [0, 0]
            await svc.json("POST", "/api/v1/estop/release")


def _site_giving_up_soon() -> EmulatorSite:
    return EmulatorSite(RobotConfig(link=LinkSettings(give_up_s=1.5)))


@pytest.mark.slow
async def test_a_link_lost_while_driving_by_hand_latches_the_estop_naming_the_link(
    tmp_path: Path,
) -> None:
    site = _site_giving_up_soon()
    async with running_service(tmp_path, site=site) as svc:
        await eventually(lambda: svc.owner.last_report, what="a report")
        status, _ = await svc.json("PUT", "/api/v1/drive", json={"left": 4, "right": 4,
                                                                 "ttl_ms": 1000})  # fmt: skip
        assert status == 200
        await eventually(lambda: svc.board_motors() == (4, 4), what="the motors on")
        assert site.emulator is not None
        site.emulator.machine.cable_in = False  # the wire goes dead for good
        await eventually(lambda: svc.owner.latched, timeout=15, what="the latch on link loss")
        cause = svc.owner.estop_cause
        assert cause is not None and cause.source == "link" and "by hand" in cause.reason


@pytest.mark.slow
async def test_a_link_lost_during_a_mission_latches_the_estop_naming_the_link(
    tmp_path: Path,
) -> None:
    site = _site_giving_up_soon()
    async with running_service(tmp_path, site=site) as svc:
        mission = await _running(svc)
        assert site.emulator is not None
        # The wire goes dead for good (the pty stays: its number is not freed for another to
        # take while this link keeps reopening the path).
        site.emulator.machine.cable_in = False
        found = svc.owner.get(str(mission["id"]))
        await eventually(lambda: found.state.ended, timeout=15, what="the mission ending")
        assert found.state.value == "failed" and "link lost" in (found.failure or ""), found
        cause = svc.owner.estop_cause
        assert svc.owner.latched and cause is not None, found
        assert cause.source == "link" and "link lost" in cause.reason
        _, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["estop_cause"]["source"] == "link"
