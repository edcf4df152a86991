"""The OpenAPI 3.1 document, generated from the pydantic models (their JSON schema), and a
page that renders it without anything from the network."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from .. import __version__
from .models import (
    DriveRequest,
    ErrorBody,
    EstopRequest,
    Mission,
    MissionList,
    MissionRequest,
    MissionState,
    PlanRequest,
    RobotSnapshot,
    WsTicket,
)

__all__ = ["PAGE", "openapi_document"]

_MODELS: tuple[type[BaseModel], ...] = (
    PlanRequest,
    MissionRequest,
    DriveRequest,
    EstopRequest,
    Mission,
    MissionList,
    RobotSnapshot,
    ErrorBody,
    WsTicket,
)


def _ref(model: type[BaseModel]) -> dict[str, str]:
    return {"$ref": f"#/components/schemas/{model.__name__}"}


def _json(schema: dict[str, Any], description: str) -> dict[str, Any]:
    return {"description": description, "content": {"application/json": {"schema": schema}}}


def _errors(*codes: int) -> dict[str, Any]:
    return {str(code): _json(_ref(ErrorBody), "refused, with the reason") for code in codes}


_ANY: dict[str, Any] = {"type": "object"}
_ID = {"name": "id", "in": "path", "required": True, "schema": {"type": "string"}}


def _op(
    summary: str,
    responses: dict[str, Any],
    body: type[BaseModel] | None = None,
    parameters: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    op: dict[str, Any] = {"summary": summary, "responses": {**responses, **_errors(401)}}
    if body is not None:
        op["requestBody"] = {"required": True, **_json(_ref(body), body.__doc__ or "")}
        op["responses"].update(_errors(400, 413, 422))
    if parameters:
        op["parameters"] = parameters
    return op


def _estop_op() -> dict[str, Any]:
    op = _op("latch the e-stop, ahead of everything", {"200": _json(_ANY, "latched")})
    # Optional, and never refused: a body that does not parse still stops the robot.
    op["requestBody"] = {"required": False, **_json(_ref(EstopRequest), EstopRequest.__doc__ or "")}
    return op


def _paths() -> dict[str, Any]:
    mission = _json(_ref(Mission), "the mission")
    query = [
        {
            "name": "state",
            "in": "query",
            "schema": {"type": "string"},
            "description": "comma-separated: " + ", ".join(s.value for s in MissionState),
        },
        {
            "name": "limit",
            "in": "query",
            "schema": {"type": "integer", "minimum": 1, "maximum": 500},
        },
        {
            "name": "before",
            "in": "query",
            "schema": {"type": "integer", "minimum": 0},
            "description": "only missions with a smaller number (the last page's next_before)",
        },
    ]
    return {
        "/api/v1/robot": {"get": _op("the robot now", {"200": _json(_ref(RobotSnapshot), "")})},
        "/api/v1/plans": {
            "post": _op("plan only; nothing moves", {"200": _json(_ANY, "the plan")}, PlanRequest)
        },
        "/api/v1/missions": {
            "post": _op(
                "queue a mission",
                {
                    "201": mission,
                    "200": _json(_ref(Mission), "the same mission_id again"),
                    **_errors(409),
                },
                MissionRequest,
            ),
            "get": _op(
                "queue and history, newest first",
                {"200": _json(_ref(MissionList), ""), **_errors(422)},
                parameters=query,
            ),
        },
        "/api/v1/missions/{id}": {
            "get": _op("one mission", {"200": mission, **_errors(404)}, parameters=[_ID]),
            "delete": _op(
                "remove a mission not yet started",
                {"204": {"description": "removed"}, **_errors(404, 409)},
                parameters=[_ID],
            ),
        },
        "/api/v1/missions/{id}/start": {
            "post": _op(
                "start a ready mission", {"200": mission, **_errors(404, 409)}, parameters=[_ID]
            )
        },
        "/api/v1/missions/{id}/cancel": {
            "post": _op(
                "cancel; a running one stops",
                {"202": mission, **_errors(404, 409)},
                parameters=[_ID],
            )
        },
        "/api/v1/estop": {"post": _estop_op()},
        "/api/v1/estop/release": {
            "post": _op("release the e-stop", {"200": _json(_ANY, "released"), **_errors(409)})
        },
        "/api/v1/drive": {
            "put": _op(
                "drive by hand for ttl_ms of board time",
                {"200": _json(_ANY, "sent once"), **_errors(409)},
                DriveRequest,
            )
        },
        "/api/v1/ws/ticket": {
            "post": _op("a one-use WebSocket ticket", {"200": _json(_ref(WsTicket), "")})
        },
        "/healthz": {
            "get": {
                "summary": "health",
                "responses": {"200": _json(_ANY, "up"), "503": _json(_ANY, "the robot is offline")},
            }
        },
        "/metrics": {
            "get": {
                "summary": "Prometheus text",
                "responses": {
                    "200": {
                        "description": "metrics",
                        "content": {"text/plain": {"schema": {"type": "string"}}},
                    }
                },
            }
        },
    }


def openapi_document() -> dict[str, Any]:
    schemas: dict[str, Any] = {}
    for model in _MODELS:
        schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
        schemas.update(schema.pop("$defs", {}))
        schemas[model.__name__] = schema
    return {
        "openapi": "3.1.0",
        "info": {
            "title": "aksen-bridge",
            "version": __version__,
            "description": "The robot's HTTP API (docs/api.md).",
        },
        "paths": _paths(),
        "components": {
            "schemas": schemas,
            "securitySchemes": {
                "apiKey": {"type": "apiKey", "in": "header", "name": "X-Api-Key"},
                "bearer": {"type": "http", "scheme": "bearer"},
            },
        },
        "security": [{}, {"apiKey": []}, {"bearer": []}],
    }


PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>aksen-bridge API</title>
<style>body{font:14px sans-serif;margin:2em;max-width:60em}code{background:#eee;padding:0 3px}
h2{border-bottom:1px solid #ccc}pre{background:#f6f6f6;padding:.5em;overflow:auto}</style>
</head><body><h1>aksen-bridge API</h1><p>From <a href="openapi.json">openapi.json</a>.</p>
<div id="doc">loading...</div>
<script>
fetch("openapi.json").then(r => r.json()).then(doc => {
  const out = [];
  for (const [path, ops] of Object.entries(doc.paths)) {
    for (const [method, op] of Object.entries(ops)) {
      out.push(`<h2><code>${method.toUpperCase()} ${path}</code></h2><p>${op.summary}</p>`);
      if (op.requestBody) {
        const ref = op.requestBody.content["application/json"].schema.$ref.split("/").pop();
        out.push(`<p>body: <a href="#${ref}">${ref}</a></p>`);
      }
      out.push("<p>answers: " + Object.keys(op.responses).join(", ") + "</p>");
    }
  }
  for (const [name, schema] of Object.entries(doc.components.schemas)) {
    out.push(`<h2 id="${name}">${name}</h2><pre>${JSON.stringify(schema, null, 2)}</pre>`);
  }
  document.getElementById("doc").innerHTML = out.join("\\n");
});
</script></body></html>
"""
