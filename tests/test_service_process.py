"""`aksen-bridge serve` as a real process: the queue and history across a SIGKILL, a clean
SIGTERM with a mission running, the token off loopback, and bad command lines."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import sqlite3
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any

import aiohttp
import pytest
from service_support import SHORT, ServeProcess, eventually


async def _call(url: str, method: str, path: str, **kw: Any) -> tuple[int, Any]:
    async with aiohttp.ClientSession() as http, http.request(method, url + path, **kw) as r:
        body = await r.json() if r.content_type == "application/json" else await r.text()
        return r.status, body


async def _state(url: str, mission_id: str) -> str:
    status, mission = await _call(url, "GET", f"/api/v1/missions/{mission_id}")
    assert status == 200, mission
    return str(mission["state"])


async def test_queue_and_history_survive_sigkill_and_a_running_mission_is_interrupted(
    tmp_path: Path,
) -> None:
    db = str(tmp_path / "missions.sqlite3")
    serve = ServeProcess("--db", db, "--course", "beside-start")
    try:
        url = serve.wait_serving()
        await _call(url, "POST", "/api/v1/missions", json={**SHORT, "mission_id": "cancelled"})
        await _call(url, "POST", "/api/v1/missions/cancelled/cancel")
        await _call(url, "POST", "/api/v1/missions", json={**SHORT, "mission_id": "running"})
        status, _ = await _call(url, "POST", "/api/v1/missions/running/start")
        assert status == 200
        await _call(url, "POST", "/api/v1/missions", json={**SHORT, "mission_id": "waiting"})
        await eventually(
            lambda: _progress_done(url, "running"), timeout=20, what="the mission under way"
        )
        serve.proc.send_signal(signal.SIGKILL)
        assert serve.wait() == -signal.SIGKILL
    finally:
        serve.kill()
    again = ServeProcess("--db", db, "--course", "beside-start")
    try:
        url = again.wait_serving()
        assert await _state(url, "running") == "interrupted"  # never restarted by itself
        assert await _state(url, "cancelled") == "cancelled"
        assert await _state(url, "waiting") == "ready"  # the queue came back
        status, listing = await _call(url, "GET", "/api/v1/missions")
        assert [m["id"] for m in listing["missions"]] == ["waiting", "running", "cancelled"]
        status, mission = await _call(url, "GET", "/api/v1/missions/running")
        assert "stopped while it ran" in mission["failure"]
        status, robot = await _call(url, "GET", "/api/v1/robot")
        assert robot["mode"] == "ready" and robot["motors"] == [0, 0]
    finally:
        again.kill()


async def _progress_done(url: str, mission_id: str) -> bool:
    _status, mission = await _call(url, "GET", f"/api/v1/missions/{mission_id}")
    return bool(mission["progress"]["done"] >= 1)


async def test_sigterm_stops_the_motors_interrupts_and_closes_sockets(tmp_path: Path) -> None:
    db = tmp_path / "missions.sqlite3"
    serve = ServeProcess("--db", str(db), "--course", "beside-start", "--start", "A")
    try:
        url = serve.wait_serving()
        async with aiohttp.ClientSession() as http:
            ws = await http.ws_connect(url + "/api/v1/ws")
            await ws.receive_json(timeout=5)

            async def running() -> bool:
                _status, listing = await _call(url, "GET", "/api/v1/missions?state=running")
                return bool(listing["missions"])

            await eventually(running, timeout=20, what="the autostarted mission running")
            serve.signal(signal.SIGTERM)
            closed = await ws.receive(timeout=20)
            assert closed.type is aiohttp.WSMsgType.CLOSE
            assert ws.close_code == aiohttp.WSCloseCode.GOING_AWAY
            await ws.close()
        assert await asyncio.to_thread(serve.wait) == 0
        log = serve.stderr()
        assert "running (started by autostart)" in log
        assert "interrupted: stopped by shutdown" in log
        with sqlite3.connect(db) as con:
            (body,) = con.execute("SELECT body FROM missions").fetchone()
        assert json.loads(body)["state"] == "interrupted"
    finally:
        serve.kill()


async def test_off_loopback_a_token_is_made_once_stored_0600_and_required(tmp_path: Path) -> None:
    token_file = tmp_path / "token"
    args = ("--listen", "0.0.0.0:0", "--token-file", str(token_file),
            "--db", str(tmp_path / "db.sqlite3"))  # fmt: skip
    serve = ServeProcess(*args)
    try:
        url = serve.wait_serving().replace("0.0.0.0", "127.0.0.1")
        shown = [line for line in serve.lines if "API token" in line]
        token = token_file.read_text().strip()
        assert len(shown) == 1 and token in shown[0]
        assert stat.S_IMODE(os.stat(token_file).st_mode) == 0o600
        status, error = await _call(url, "GET", "/api/v1/robot")
        assert status == 401 and error["error"] == "unauthorized"
        status, _ = await _call(url, "GET", "/api/v1/robot", headers={"X-Api-Key": token})
        assert status == 200
    finally:
        serve.kill()
    again = ServeProcess(*args)
    try:
        again.wait_serving()
        assert not [line for line in again.lines if "API token" in line]  # printed once only
    finally:
        again.kill()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--course", "nowhere"], "no course named"),
        (["--map", "xx"], "cells"),
        (["--listen", "nowhere"], "HOST:PORT"),
        (["--config", "/nonexistent.toml"], "nonexistent"),
        (["--port", "/dev/nonexistent-tty"], "nonexistent-tty"),
    ],
)
def test_bad_command_lines_are_one_line_and_exit_2(args: list[str], words: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "aksen_bridge.cli", "serve", *args],
        capture_output=True, text=True, timeout=30,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("aksen-bridge serve: error:")
    assert words in lines[0]


async def test_on_a_serial_port_the_boards_own_start_starts_a_ready_mission(
    tmp_path: Path,
) -> None:
    """`serve --port` on the emulated robot in another process, behind a pty as a USB adapter:
    its lamp comes on after a second and the robot is armed, so the board itself starts the
    ready mission (the seed's start), without a call to /start."""
    link = tmp_path / "tty"
    board = subprocess.Popen(
        [sys.executable, "-m", "aksen_bridge.cli", "emulate", "--course", "beside-start",
         "--start", "A", "--pty-link", str(link), "--lamp-ms", "500"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    serve: ServeProcess | None = None
    try:
        assert board.stdout is not None
        assert str(link) in board.stdout.readline()
        serve = ServeProcess("--port", str(link), "--course", "beside-start",
                             "--db", str(tmp_path / "db.sqlite3"))  # fmt: skip
        url = serve.wait_serving()
        status, robot = await _call(url, "GET", "/api/v1/robot")
        assert status == 200 and robot["board"]["protocol_version"] == 3
        status, _ = await _call(url, "POST", "/api/v1/missions",
                                json={**SHORT, "mission_id": "lamp"})  # fmt: skip
        assert status == 201

        async def running() -> bool:
            return await _state(url, "lamp") == "running"

        await eventually(running, timeout=10, what="the board's own start")
        status, _ = await _call(url, "POST", "/api/v1/missions/lamp/cancel")
        assert status == 202

        async def cancelled() -> bool:
            return await _state(url, "lamp") == "cancelled"

        await eventually(cancelled, timeout=10, what="the cancel")
        serve.signal(signal.SIGTERM)
        assert await asyncio.to_thread(serve.wait) == 0
        assert "running (started by the board)" in serve.stderr()
    finally:
        if serve is not None:
            serve.kill()
        board.send_signal(signal.SIGTERM)
        board.wait(timeout=10)
