"""The REST API against the real server on a loopback port, over the emulator in real time:
snapshots, plans, queries, and every kind of bad input answered with a 4xx JSON body."""

from __future__ import annotations

import asyncio
import shutil
import time
from pathlib import Path

import aiohttp
import pytest
from service_support import SHORT, eventually, running_service

from aksen_bridge.courses import Course, course_named, generated_course, start_cell
from aksen_bridge.planner.checker import check_plan
from aksen_bridge.protocol import Command, Release
from aksen_bridge.service.app import AppSettings
from aksen_bridge.service.missions import with_course
from aksen_bridge.service.models import PlanRequest
from aksen_bridge.service.ws import WsSettings


async def test_robot_snapshot_names_the_board_and_decodes_the_last_report(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await eventually(lambda: svc.owner.last_report, what="a report")
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert status == 200
        assert robot["mode"] == "idle" and robot["estop"] is False
        assert robot["board"]["protocol_version"] == 3
        assert robot["link"]["connected"] is True
        sensors = robot["sensors"]
        assert sensors["line"]["middle"] is True  # the robot stands on the start line
        assert set(sensors["dips"]) == {"start_b", "show_plan", "no_lamp", "armed"}
        assert robot["motors"] == [0, 0] and robot["queue_length"] == 0
        status, health = await svc.json("GET", "/healthz")
        assert status == 200 and health["ok"] is True


async def test_a_plan_is_computed_and_nothing_moves(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        status, plan = await svc.json("POST", "/api/v1/plans", json=SHORT)
        assert status == 200
        assert plan["commands"] == "FRRGWLL" and plan["stations"] == [65]
        status, missions = await svc.json("GET", "/api/v1/missions")
        assert missions["missions"] == []
        assert svc.board_motors() == (0, 0)


@pytest.mark.parametrize("start", ["A", "B"])
async def test_a_generated_course_is_planned_as_the_cli_plans_it(
    tmp_path: Path, start: str
) -> None:
    """``generated-N`` names the course the benchmarks and ``plan --course`` make from N."""
    async with running_service(tmp_path) as svc:
        status, plan = await svc.json(
            "POST", "/api/v1/plans", json={"course": "generated-5", "start": start}
        )
        assert status == 200, plan
        made = generated_course(5)
        assert plan["map"] == made.cells
        assert plan["path"][0] == start_cell(start, made.columns, made.rows)
        course = Course.build(name="g", cells=made.cells, start=start)
        assert check_plan(course, plan["commands"], plan["stations"]).ok
        assert len(plan["stations"]) >= 3
        assert svc.board_motors() == (0, 0)


def test_a_mission_naming_no_course_keeps_the_services_generated_one_by_name() -> None:
    own = course_named("generated-3", "A")
    assert with_course(PlanRequest(), own).course == "generated-3"
    custom = Course.build(name="custom", cells=own.cells, start="A")
    kept = with_course(PlanRequest(), custom)
    assert kept.course is None and kept.map == own.cells


BAD_BODIES = [
    (b"{not json", 422, None, "not JSON"),
    (b'{"start": 5}', 422, "start", "start"),
    (b'{"start": "C"}', 422, "start", "start"),
    (b'{"map": "' + b"x" * 68 + b'"}', 422, "map", "68 cells"),
    (b'{"map": "' + b"x" * 69 + b'q"}', 422, "map", "q"),
    (b'{"course": "nowhere"}', 422, "course", "no course named"),
    (b'{"course": "generated-x"}', 422, "course", "or generated-N"),
    (b'{"course": "seed", "map": "xx"}', 422, "map", "not both"),
    (b'{"course": "beside-start", "stations": [3]}', 422, "stations", "station"),
    (b'{"strategy": "fastest"}', 422, "strategy", "strategy"),
    (b'{"colour": "red"}', 422, "colour", "colour"),
    (b"[1, 2]", 422, None, "body"),
]


@pytest.mark.parametrize(("body", "status", "field", "words"), BAD_BODIES)
async def test_bad_bodies_are_refused_naming_the_field(
    tmp_path: Path, body: bytes, status: int, field: str | None, words: str
) -> None:
    async with running_service(tmp_path) as svc:
        for path in ("/api/v1/plans", "/api/v1/missions"):
            got, error = await svc.json(
                "POST", path, data=body, headers={"Content-Type": "application/json"}
            )
            assert got == status, error
            assert error["error"] == "invalid" and words in error["detail"], error
            assert error.get("field") == field
        assert svc.owner.missions == {}


async def test_wrong_requests_get_json_4xx_never_500(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        cases = [
            ("GET", "/api/v1/missions/nope", {}, 404, "not_found"),
            ("POST", "/api/v1/missions/nope/start", {}, 404, "not_found"),
            ("POST", "/api/v1/missions/nope/cancel", {}, 404, "not_found"),
            ("DELETE", "/api/v1/missions/nope", {}, 404, "not_found"),
            ("GET", "/api/v1/nothing", {}, 404, "not_found"),
            ("PATCH", "/api/v1/robot", {}, 405, "method_not_allowed"),
            ("GET", "/api/v1/missions?limit=many", {}, 422, "invalid"),
            ("GET", "/api/v1/missions?limit=0", {}, 422, "invalid"),
            ("GET", "/api/v1/missions?state=lost", {}, 422, "invalid"),
            ("PUT", "/api/v1/drive", {"json": {"left": 11, "right": 0}}, 422, "invalid"),
            ("PUT", "/api/v1/drive", {"json": {"left": 1, "right": 1, "ttl_ms": 5000}}, 422,
             "invalid"),
            ("POST", "/api/v1/plans", {"data": b"x" * 100_000}, 413, "request_entity_too_large"),
        ]  # fmt: skip
        for method, path, kw, status, code in cases:
            got, error = await svc.json(method, path, **kw)
            assert got == status, (method, path, error)
            assert error["error"] == code and error["detail"], (method, path, error)
        assert svc.board_motors() == (0, 0)


async def test_missions_list_newest_first_with_filters_and_pages(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        ids = []
        for n in range(4):
            status, m = await svc.json(
                "POST", "/api/v1/missions", json={**SHORT, "mission_id": f"m{n}"}
            )
            assert status == 201
            ids.append(m["id"])
        status, page = await svc.json("GET", "/api/v1/missions?limit=3")
        assert [m["id"] for m in page["missions"]] == ["m3", "m2", "m1"]
        status, rest = await svc.json("GET", f"/api/v1/missions?before={page['next_before']}")
        assert [m["id"] for m in rest["missions"]] == ["m0"] and rest["next_before"] is None
        status, ready = await svc.json("GET", "/api/v1/missions?state=ready")
        assert [m["id"] for m in ready["missions"]] == ["m0"]  # the first in line
        status, queued = await svc.json("GET", "/api/v1/missions?state=queued,ready&limit=10")
        assert len(queued["missions"]) == 4
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["queue_length"] == 4 and robot["mode"] == "ready"


async def test_the_same_mission_id_again_is_the_same_mission(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        body = {**SHORT, "mission_id": "order-17"}
        answers = await asyncio.gather(
            *(svc.json("POST", "/api/v1/missions", json=body) for _ in range(3))
        )
        statuses = sorted(status for status, _ in answers)
        assert statuses == [200, 200, 201]  # a retry (even a racing one) is not a new mission
        assert {m["id"] for _, m in answers} == {"order-17"}
        async with svc.http.post(svc.url + "/api/v1/missions", json=body) as r:
            assert r.status == 200 and r.headers["Location"] == "/api/v1/missions/order-17"
        status, error = await svc.json("POST", "/api/v1/missions", json={**body, "profile": "seed"})
        assert status == 409 and error["field"] == "mission_id"
        assert len(svc.owner.missions) == 1


async def test_delete_removes_only_missions_not_yet_started(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        for n in range(2):
            await svc.json("POST", "/api/v1/missions", json={**SHORT, "mission_id": f"d{n}"})
        async with svc.http.delete(svc.url + "/api/v1/missions/d1") as r:
            assert r.status == 204
        status, _ = await svc.json("GET", "/api/v1/missions/d1")
        assert status == 404
        status, cancelled = await svc.json("POST", "/api/v1/missions/d0/cancel")
        assert status == 202 and cancelled["state"] == "cancelled"
        status, error = await svc.json("DELETE", "/api/v1/missions/d0")
        assert status == 409 and "cancelled" in error["detail"]
        status, error = await svc.json("POST", "/api/v1/missions/d0/cancel")
        assert status == 409 and "already ended" in error["detail"]


async def test_openapi_document_and_its_page(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        status, doc = await svc.json("GET", "/api/v1/openapi.json")
        assert status == 200 and doc["openapi"].startswith("3.")
        assert {"/api/v1/missions", "/api/v1/estop", "/api/v1/drive"} <= set(doc["paths"])
        schemas = doc["components"]["schemas"]
        assert schemas["DriveRequest"]["properties"]["ttl_ms"]["maximum"] == 1000
        assert "MissionState" in schemas
        status, page = await svc.json("GET", "/api/v1/docs")
        assert status == 200 and "openapi.json" in page


async def test_metrics_in_prometheus_text(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        await svc.json("POST", "/api/v1/missions", json=SHORT)
        await svc.json("POST", "/api/v1/estop")
        async with svc.http.get(svc.url + "/metrics") as r:
            assert r.status == 200 and r.content_type == "text/plain"
            text = await r.text()
        assert "aksen_estops_total 1.0" in text
        assert 'aksen_missions{state="ready"} 1.0' in text
        assert "aksen_link_frames_rx_total" in text
        assert "aksen_control_cycle_seconds_bucket" in text


async def test_a_token_is_needed_off_loopback(tmp_path: Path) -> None:
    settings = AppSettings(token="s3cret", ws=WsSettings(interval_s=0.02))
    async with running_service(tmp_path, settings=settings) as svc:
        status, error = await svc.json("GET", "/api/v1/robot")
        assert status == 401 and "token" in error["detail"]
        status, error = await svc.json("GET", "/api/v1/robot", headers={"X-Api-Key": "guess"})
        assert status == 401 and error["detail"] == "wrong token"
        status, _ = await svc.json("GET", "/api/v1/robot", headers={"X-Api-Key": "s3cret"})
        assert status == 200
        bearer = {"Authorization": "Bearer s3cret"}
        status, _ = await svc.json("GET", "/api/v1/robot", headers=bearer)
        assert status == 200
        for open_path in ("/healthz", "/api/v1/openapi.json", "/api/v1/docs"):
            status, _ = await svc.json("GET", open_path)
            assert status == 200, open_path
        # Repeated failures are answered more and more slowly (the first two at once).
        started = time.monotonic()
        for _ in range(5):
            status, _ = await svc.json("GET", "/api/v1/robot", headers={"X-Api-Key": "no"})
            assert status == 401
        assert time.monotonic() - started >= 0.2 + 0.4 + 0.8
        # A one-use ticket for the WebSocket URL.
        status, ticket = await svc.json("POST", "/api/v1/ws/ticket", headers=bearer)
        assert status == 200
        url = f"{svc.url}/api/v1/ws?ticket={ticket['token']}"
        async with svc.http.ws_connect(url) as ws:
            hello = await ws.receive_json(timeout=5)
            assert hello["type"] == "hello"
        with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
            async with svc.http.ws_connect(url):
                pass
        assert refused.value.status == 401


async def test_cors_only_for_listed_origins(tmp_path: Path) -> None:
    settings = AppSettings(cors_origins=frozenset({"http://good.example"}))
    async with running_service(tmp_path, settings=settings) as svc:
        for origin, allowed in (("http://good.example", True), ("http://evil.example", False)):
            async with svc.http.get(svc.url + "/api/v1/robot", headers={"Origin": origin}) as r:
                assert (r.headers.get("Access-Control-Allow-Origin") == origin) is allowed
        async with svc.http.options(
            svc.url + "/api/v1/drive",
            headers={"Origin": "http://good.example", "Access-Control-Request-Method": "PUT"},
        ) as r:
            assert r.status == 204
            assert "X-Api-Key" in r.headers["Access-Control-Allow-Headers"]
    async with (
        running_service(tmp_path) as svc,
        svc.http.get(svc.url + "/api/v1/robot", headers={"Origin": "http://good.example"}) as r,
    ):
        assert "Access-Control-Allow-Origin" not in r.headers


async def test_the_estop_says_who_latched_it_and_why_in_the_snapshot_and_the_websocket(
    tmp_path: Path,
) -> None:
    async with running_service(tmp_path) as svc:
        _, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["estop_cause"] is None
        async with svc.http.ws_connect(svc.url + "/api/v1/ws") as ws:
            await ws.receive_json(timeout=5)  # hello
            await ws.send_json({"type": "subscribe", "topics": ["robot"]})
            await ws.receive_json(timeout=5)  # the snapshot
            body = {"source": "dashboard", "reason": "the cat is on the course"}
            status, answer = await svc.json("POST", "/api/v1/estop", json=body)
            assert status == 200
            cause = answer["robot"]["estop_cause"]
            assert cause["source"] == "dashboard" and cause["reason"] == body["reason"]
            while True:  # the same cause comes over the WebSocket
                update = await ws.receive_json(timeout=5)
                pushed = update["data"].get("robot", {}).get("estop_cause")
                if pushed:
                    assert pushed == cause
                    break
            _, again = await svc.json("POST", "/api/v1/estop", json={"reason": "me too"})
            assert again["robot"]["estop_cause"] == cause  # the first press counts
        await svc.json("POST", "/api/v1/estop/release")
        _, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["estop"] is False and robot["estop_cause"] is None

        # A body that does not parse never keeps the robot from stopping.
        status, answer = await svc.json("POST", "/api/v1/estop", data=b"{not json")
        assert status == 200 and answer["robot"]["estop_cause"]["source"] == "api"
        assert answer["robot"]["estop_cause"]["reason"] == "POST /api/v1/estop"
        await svc.json("POST", "/api/v1/estop/release")

        # An e-stop the service did not ask for (sent past it, as the board's own would be):
        # the service latches it too, naming the board.
        board = svc.owner.site.board
        assert board is not None
        await board.estop()
        await eventually(lambda: svc.owner.latched, what="the board's e-stop seen")
        assert svc.owner.estop_cause is not None
        assert svc.owner.estop_cause.source == "board"
        _, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "estopped"
        await svc.json("POST", "/api/v1/estop/release")
        await asyncio.sleep(0.3)  # later reports no longer show the hold: no new latch
        assert not svc.owner.latched


async def test_an_estop_pressed_while_a_release_waits_for_its_ack_holds(tmp_path: Path) -> None:
    """The e-stop goes past the owner's queue, so it can land while a release waits for the
    board: on the line the Release is cut and never sent again; acked already, it is undone by
    the new e-stop. Either way the robot stays e-stopped and the release answers 409 or 200."""
    async with running_service(tmp_path) as svc:
        board = svc.owner.site.board
        assert board is not None
        sent: list[Command] = []
        submit = board.link.submit

        def noting(command: Command) -> asyncio.Future[None]:
            sent.append(command)
            return submit(command)

        board.link.submit = noting  # type: ignore[method-assign]
        for wait in (0.0, 0.004, 0.012):
            sent.clear()
            status, _ = await svc.json("POST", "/api/v1/estop")
            assert status == 200
            release = asyncio.create_task(svc.json("POST", "/api/v1/estop/release"))
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline:  # until the Release is on its way
                if any(isinstance(c, Release) for c in sent) and board.link.host.in_flight:
                    break
                await asyncio.sleep(0.0005)
            await asyncio.sleep(wait)
            status, _ = await svc.json("POST", "/api/v1/estop")
            assert status == 200
            answer, _ = await release
            assert answer in (200, 409), answer
            _, robot = await svc.json("GET", "/api/v1/robot")
            assert robot["estop"] is True and robot["mode"] == "estopped", wait
            assert board.link.host.latched
            await eventually(lambda: svc.owner.site.board_motors() == (0, 0), 1.0, "stopped")
            status, _ = await svc.json("POST", "/api/v1/estop/release")
            assert status == 200


async def test_a_latched_estop_outlives_a_restart(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        status, _ = await svc.json("POST", "/api/v1/estop", json={"reason": "lunch"})
        assert status == 200
        status, mission = await svc.json("POST", "/api/v1/missions", json={"start": "B"})
        assert mission["request"]["course"] == "beside-start"  # the service's own, written in
    async with running_service(tmp_path, course="seed") as svc:
        status, robot = await svc.json("GET", "/api/v1/robot")
        assert robot["mode"] == "estopped" and robot["estop"] is True
        assert robot["estop_cause"]["reason"] == "lunch"  # the cause outlives it too
        (queued,) = svc.owner.missions.values()
        assert queued.state.value == "queued" and queued.plan["course"] == "beside-start"
        await svc.json("POST", "/api/v1/estop/release")
        await eventually(lambda: svc.owner.ready == queued.id, what="ready after release")


@pytest.mark.needs_chromium
@pytest.mark.skipif(not shutil.which("chromium"), reason="needs headless Chromium")
async def test_the_docs_page_renders_the_document_in_a_browser(tmp_path: Path) -> None:
    async with running_service(tmp_path) as svc:
        browser = await asyncio.create_subprocess_exec(
            "chromium", "--headless", "--no-sandbox", "--disable-gpu",
            f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000",
            "--dump-dom", svc.url + "/api/v1/docs",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL,
        )  # fmt: skip
        dom, _ = await asyncio.wait_for(browser.communicate(), 60)
    text = dom.decode()
    assert "POST /api/v1/missions" in text and "PUT /api/v1/drive" in text
    assert 'id="MissionRequest"' in text and "loading..." not in text
