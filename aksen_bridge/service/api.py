"""The REST handlers under /api/v1: parse and validate, then hand the robot's part to the
owner's task."""

from __future__ import annotations

import asyncio
import contextlib
import json
import uuid
from typing import Any, TypeVar

from aiohttp import web
from pydantic import BaseModel, ValidationError

from .errors import Invalid
from .missions import prepare, with_course
from .models import (
    DriveRequest,
    EstopRequest,
    EstopSource,
    Mission,
    MissionList,
    MissionRequest,
    MissionState,
    PlanRequest,
)
from .owner import Owner

__all__ = ["OWNER", "routes"]

OWNER = web.AppKey("owner", Owner)
M = TypeVar("M", bound=BaseModel)
ESTOP_CONFIRM_S = 1.0
routes = web.RouteTableDef()


async def parse(request: web.Request, model: type[M]) -> M:
    """The body as ``model``: not JSON is a 400, a wrong field a 422 naming it."""
    raw = await request.read()  # over client_max_size: aiohttp answers 413
    try:
        data = json.loads(raw or b"{}")
    except ValueError as exc:
        raise Invalid(f"the body is not JSON: {exc}") from None
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(part) for part in first["loc"]) or None
        raise Invalid(f"{where or 'body'}: {first['msg']}", field=where) from None


def reply(model: BaseModel | dict[str, Any], status: int = 200, **headers: str) -> web.Response:
    body = model.model_dump_json() if isinstance(model, BaseModel) else json.dumps(model)
    return web.Response(
        text=body, status=status, content_type="application/json", headers=headers or None
    )


def _owner(request: web.Request) -> Owner:
    return request.app[OWNER]


@routes.get("/api/v1/robot")
async def get_robot(request: web.Request) -> web.Response:
    return reply(_owner(request).robot())


@routes.post("/api/v1/plans")
async def post_plan(request: web.Request) -> web.Response:
    owner = _owner(request)
    body = await parse(request, PlanRequest)
    return reply(prepare(body, owner.course, owner.config).to_dict())


@routes.post("/api/v1/missions")
async def post_mission(request: web.Request) -> web.Response:
    owner = _owner(request)
    body = with_course(await parse(request, MissionRequest), owner.course)
    prepared = prepare(body, owner.course, owner.config)
    mission_id = body.mission_id or uuid.uuid4().hex[:12]
    mission, new = await owner.call(owner.add, body, prepared, mission_id)
    location = f"/api/v1/missions/{mission.id}"
    return reply(mission, 201 if new else 200, Location=location)


def _int_query(request: web.Request, name: str, default: int | None, low: int, high: int) -> Any:
    raw = request.query.get(name)
    if raw is None:
        return default
    try:
        value = int(raw)
    except ValueError:
        raise Invalid(f"{name} must be an integer, got {raw!r}", field=name) from None
    if not low <= value <= high:
        raise Invalid(f"{name} must be within {low}..{high}, got {value}", field=name)
    return value


@routes.get("/api/v1/missions")
async def list_missions(request: web.Request) -> web.Response:
    owner = _owner(request)
    state = request.query.get("state")
    wanted: set[MissionState] | None = None
    if state is not None:
        try:
            wanted = {MissionState(s) for s in state.split(",")}
        except ValueError:
            known = ", ".join(s.value for s in MissionState)
            raise Invalid(f"unknown state in {state!r}; known: {known}", field="state") from None
    limit = _int_query(request, "limit", 50, 1, 500)
    before = _int_query(request, "before", None, 0, 1 << 62)
    found: list[Mission] = []
    for m in sorted(owner.missions.values(), key=lambda m: -m.number):
        if (wanted is None or m.state in wanted) and (before is None or m.number < before):
            found.append(m)
            if len(found) > limit:
                break
    more = len(found) > limit
    found = found[:limit]
    return reply(MissionList(missions=found, next_before=found[-1].number if more else None))


@routes.get("/api/v1/missions/{id}")
async def get_mission(request: web.Request) -> web.Response:
    return reply(_owner(request).get(request.match_info["id"]))


@routes.post("/api/v1/missions/{id}/start")
async def start_mission(request: web.Request) -> web.Response:
    return reply(await _owner(request).start_mission(request.match_info["id"]))


@routes.post("/api/v1/missions/{id}/cancel")
async def cancel_mission(request: web.Request) -> web.Response:
    return reply(await _owner(request).cancel(request.match_info["id"]), 202)


@routes.delete("/api/v1/missions/{id}")
async def delete_mission(request: web.Request) -> web.Response:
    await _owner(request).delete(request.match_info["id"])
    return web.Response(status=204)


@routes.post("/api/v1/estop")
async def post_estop(request: web.Request) -> web.Response:
    owner = _owner(request)
    try:
        body = await parse(request, EstopRequest)
    except (Invalid, web.HTTPException):
        body = EstopRequest()  # a bad body must never keep the robot from stopping
    confirmation = owner.estop(EstopSource(body.source), body.reason)
    confirmed = False
    if confirmation is not None:
        with contextlib.suppress(Exception):
            await asyncio.wait_for(asyncio.shield(confirmation), ESTOP_CONFIRM_S)
            confirmed = True
    return reply({"estop": True, "confirmed": confirmed, "robot": owner.robot()})


@routes.post("/api/v1/estop/release")
async def post_release(request: web.Request) -> web.Response:
    owner = _owner(request)
    await owner.release()
    return reply({"estop": False, "robot": owner.robot()})


@routes.put("/api/v1/drive")
async def put_drive(request: web.Request) -> web.Response:
    owner = _owner(request)
    body = await parse(request, DriveRequest)
    await owner.drive(body)
    return reply({"motors": [body.left, body.right], "ttl_ms": body.ttl_ms})


@routes.get("/healthz")
async def healthz(request: web.Request) -> web.Response:
    owner = _owner(request)
    up = owner.board is not None
    return reply({"ok": up, "mode": owner.mode.value}, 200 if up else 503)


@routes.get("/metrics")
async def metrics(request: web.Request) -> web.Response:
    text = _owner(request).metrics.text()
    return web.Response(body=text, headers={"Content-Type": "text/plain; version=0.0.4"})
