"""Helpers for the service tests: the real service (aiohttp on 127.0.0.1, port 0) over the
emulator in real time behind a pty, in this process so a test can look at the emulated board;
and `aksen-bridge serve` as a real process."""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import aiohttp
from aiohttp import web

from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import catalogue
from aksen_bridge.service.app import AppSettings, create_app
from aksen_bridge.service.hub import Hub
from aksen_bridge.service.metrics import Metrics
from aksen_bridge.service.owner import Owner
from aksen_bridge.service.site import EmulatorSite, Site
from aksen_bridge.service.store import MissionStore
from aksen_bridge.service.ws import WsSettings

__all__ = ["SHORT", "ServeProcess", "Service", "eventually", "running_service"]

# One station beside start A: F R R G W L L, about 16 s of board time.
SHORT = {"course": "beside-start", "stations": [65]}


@dataclass
class Service:
    owner: Owner
    http: aiohttp.ClientSession
    url: str

    async def json(self, method: str, path: str, **kw: Any) -> tuple[int, Any]:
        async with self.http.request(method, self.url + path, **kw) as r:
            body = await r.json() if r.content_type == "application/json" else await r.text()
            return r.status, body

    def board_motors(self) -> tuple[int, int] | None:
        return self.owner.site.board_motors()


@contextlib.asynccontextmanager
async def running_service(
    tmp: Path,
    *,
    settings: AppSettings | None = None,
    course: str = "beside-start",
    site: Site | None = None,
) -> AsyncIterator[Service]:
    """``site``: the board the service owns (default: its own emulator, real time on a pty)."""
    config = RobotConfig()
    owner = Owner(
        site or EmulatorSite(config), MissionStore(tmp / "missions.sqlite3"), Hub(), config,
        catalogue.course(course, "A"), Metrics(),
    )  # fmt: skip
    await owner.start()
    app = create_app(owner, settings or AppSettings(ws=WsSettings(interval_s=0.02)))
    runner = web.AppRunner(app, shutdown_timeout=2)
    await runner.setup()
    listening = web.TCPSite(runner, "127.0.0.1", 0)
    await listening.start()
    url = f"http://127.0.0.1:{runner.addresses[0][1]}"
    try:
        async with aiohttp.ClientSession() as http:
            yield Service(owner, http, url)
    finally:
        await runner.cleanup()


async def eventually(
    check: Callable[[], Any], timeout: float = 10.0, what: str = "the condition"
) -> Any:
    """Poll ``check`` (sync or async) until it returns something truthy."""
    deadline = time.monotonic() + timeout
    while True:
        value = check()
        if asyncio.iscoroutine(value):
            value = await value
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} did not happen within {timeout} s")
        await asyncio.sleep(0.05)


class ServeProcess:
    """`aksen-bridge serve` in a child process on a free loopback port."""

    def __init__(self, *args: str, env: dict[str, str] | None = None) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "aksen_bridge.cli", "serve", "--listen", "127.0.0.1:0",
             *args],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**os.environ, **(env or {})},
        )  # fmt: skip
        self.url = ""
        self.lines: list[str] = []

    def wait_serving(self, timeout: float = 20.0) -> str:
        assert self.proc.stdout is not None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            found = re.search(r"serving (http://\S+)/api/v1", line)
            if found:
                self.url = found.group(1)
                return self.url
        raise AssertionError(f"serve did not start: {self.lines} {self.stderr()}")

    def signal(self, sig: signal.Signals) -> None:
        self.proc.send_signal(sig)

    def wait(self, timeout: float = 20.0) -> int:
        return self.proc.wait(timeout)

    def stderr(self) -> str:
        if self.proc.poll() is None or self.proc.stderr is None:
            return ""
        return self.proc.stderr.read()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
