"""The service under load, over the emulator in real time behind a pty at 9600 baud.

``estop``: from the HTTP request to the emulated board's motors off, while the robot drives by
hand and the host end holds a full queue of LCD frames waiting for the wire (the goal: one
frame time plus 5 ms). The e-stop has the frame in progress discarded; what of it still leaves
depends on the host's UART or USB adapter, which the emulator's wire models as a FIFO of
``host_fifo_bytes`` (0: the discard reaches every byte but the one on the line; 16: a 16550;
64: a USB adapter's chip, which holds a whole frame, as without any discard). ``control``:
the mission's report rate and its p99 sensor-to-motor latency (report received to its SetMotors
handed to the link) alone, then while another process sends HTTP requests and holds WebSocket
clients subscribed.
"""

from __future__ import annotations

import asyncio
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import aiohttp
from aiohttp import web

from ..config import RobotConfig
from ..courses import catalogue
from ..protocol import DELIMITER, EmergencyStop, LcdText, SetServo, encode_host_frame
from ..service.app import AppSettings, create_app
from ..service.hub import Hub
from ..service.metrics import Metrics
from ..service.models import EstopSource
from ..service.owner import Owner
from ..service.site import EmulatorSite
from ..service.store import MissionStore

__all__ = ["run"]

BAUD = 9600

# The load, in a process of its own so its work is not the server's: `rate` GET /robot a
# second and `clients` WebSocket subscribers reading everything, for `seconds`.
_LOAD = r"""
import asyncio, sys, aiohttp
url, rate, clients, seconds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
async def subscriber(http):
    async with http.ws_connect(url + "/api/v1/ws") as ws:
        topics = ["robot", "sensors", "mission", "link", "pose"]
        await ws.send_json({"type": "subscribe", "topics": topics})
        async for _ in ws:
            pass
async def main():
    async with aiohttp.ClientSession(connector=aiohttp.TCPConnector(limit=64)) as http:
        subs = [asyncio.create_task(subscriber(http)) for _ in range(clients)]
        loop = asyncio.get_running_loop(); end = loop.time() + seconds; sent = ok = 0
        async def get():
            nonlocal ok
            async with http.get(url + "/api/v1/robot") as r:
                await r.read(); ok += r.status == 200
        pending = set()
        begin = loop.time()
        while loop.time() < end:
            while sent < (loop.time() - begin) * rate:  # catch up: sleeps are coarse
                pending.add(asyncio.create_task(get())); sent += 1
            pending = {t for t in pending if not t.done()}
            await asyncio.sleep(0.005)
        await asyncio.gather(*pending, return_exceptions=True)
        for s in subs: s.cancel()
        print(sent, ok, loop.time() - begin, flush=True)
asyncio.run(main())
"""


class _Samples:
    """Stands in for the cycle histogram: keeps every sensor-to-motor time."""

    def __init__(self) -> None:
        self.values: list[float] = []

    def observe(self, value: float) -> None:
        self.values.append(value)


async def _service(tmp: Path) -> tuple[Owner, web.AppRunner, str]:
    config = RobotConfig()
    owner = Owner(
        EmulatorSite(config), MissionStore(tmp / "bench.sqlite3"), Hub(), config,
        catalogue.course("seed", "A"), Metrics(),
    )  # fmt: skip
    await owner.start()
    runner = web.AppRunner(create_app(owner, AppSettings()), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", 0)
    await site.start()
    return owner, runner, f"http://127.0.0.1:{runner.addresses[0][1]}"


def _motors(owner: Owner) -> tuple[int, int]:
    motors = owner.site.board_motors()
    assert motors is not None
    return motors


async def _until(check: Any, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        if time.monotonic() > deadline:
            raise RuntimeError("the bench's robot did not do what it was told")
        await asyncio.sleep(0.001)


async def _motors_off_at(owner: Owner) -> float:
    while _motors(owner) != (0, 0):
        await asyncio.sleep(0.0002)
    return time.perf_counter()


async def _estop(
    owner: Owner, url: str, repeats: int, backlog: bool = True, fifo: int = 0
) -> dict[str, Any]:
    latencies: list[float] = []
    handed: list[float] = []  # the request's start to EmergencyStop handed to the link
    queued: list[int] = []
    latch = owner.estop

    def timed_estop(
        source: EstopSource = EstopSource.API, reason: str | None = None
    ) -> asyncio.Future[None] | None:
        handed.append(time.perf_counter())
        return latch(source, reason)

    owner.estop = timed_estop  # type: ignore[method-assign]
    site = owner.site
    assert isinstance(site, EmulatorSite) and site.emulator is not None
    machine = site.emulator.machine
    machine.host_fifo_bytes = fifo
    discarded = machine.discarded_by_host
    cuts = 0
    async with aiohttp.ClientSession() as http:
        for _ in range(repeats):
            async with http.put(url + "/api/v1/drive", json={"left": 5, "right": 5,
                                                             "ttl_ms": 1000}) as r:  # fmt: skip
                assert r.status == 200, await r.text()
            await _until(lambda: _motors(owner) == (5, 5))
            board = owner.site.board
            assert board is not None
            for n in range(60 if backlog else 0):  # the window full and more, LCD rows last
                board.submit(SetServo(0, 10 + n % 30))
                board.submit(LcdText(n % 2, 0, f"queued frame {n:>3}".ljust(16)))
            await asyncio.sleep(0.05)  # the backlog is on its way
            host = board.link.host
            queued.append(host.in_flight + host.waiting)
            cuts -= host.counters["line_cuts"]
            # The board stops the motors before its confirming report comes back: watch the
            # emulated board from the moment the request leaves.
            watcher = asyncio.create_task(_motors_off_at(owner))
            started = time.perf_counter()
            async with http.post(url + "/api/v1/estop") as r:
                await r.read()
            latencies.append(await asyncio.wait_for(watcher, 5) - started)
            handed[-1] -= started
            cuts += host.counters["line_cuts"]
            async with http.post(url + "/api/v1/estop/release") as r:
                assert r.status == 200
            await asyncio.sleep(0.3)
    frame_s = len(DELIMITER + encode_host_frame(EmergencyStop(), 0)) * 10 / BAUD
    ms = sorted(x * 1000 for x in latencies)
    return {
        "repeats": repeats,
        "frames_waiting": {"min": min(queued), "max": max(queued)} if queued else None,
        "host_fifo_bytes": fifo,
        "frames_cut": cuts,
        "bytes_discarded": machine.discarded_by_host - discarded,
        "estop_frame_ms": round(frame_s * 1000, 2),
        "goal_ms": round(frame_s * 1000 + 5, 2),
        "latency_ms": {
            "min": round(ms[0], 2),
            "median": round(statistics.median(ms), 2),
            "p99": round(ms[min(len(ms) - 1, int(len(ms) * 0.99))], 2),
            "max": round(ms[-1], 2),
        },
        "within_goal": sum(x <= frame_s * 1000 + 5 for x in ms),
        "to_link_ms": {"median": round(statistics.median(handed) * 1000, 2)},
        "note": "the emulated board's motors polled every 0.2 ms from the request's start",
    }


def _figures(samples: list[float], seconds: float) -> dict[str, Any]:
    if not samples:
        return {"reports_per_s": 0.0}
    ms = sorted(x * 1000 for x in samples)
    return {
        "reports_per_s": round(len(samples) / seconds, 1),
        "p50_ms": round(ms[len(ms) // 2], 3),
        "p99_ms": round(ms[min(len(ms) - 1, int(len(ms) * 0.99))], 3),
    }


async def _control(
    owner: Owner, url: str, seconds: float, rate: int, clients: int
) -> dict[str, Any]:
    samples = _Samples()
    owner.metrics.cycle = samples  # type: ignore[assignment]
    async with (
        aiohttp.ClientSession() as http,
        http.post(url + "/api/v1/missions", json={"autostart": True}) as r,
    ):
        assert r.status == 201, await r.text()
    await _until(lambda: owner.running is not None and len(samples.values) > 10)
    start = len(samples.values)
    await asyncio.sleep(seconds)
    alone = _figures(samples.values[start:], seconds)
    load = await asyncio.create_subprocess_exec(
        sys.executable, "-c", _LOAD, url, str(rate), str(clients), str(seconds + 1),
        stdout=subprocess.PIPE,
    )  # fmt: skip
    await asyncio.sleep(1.0)  # the clients connect and subscribe
    start = len(samples.values)
    await asyncio.sleep(seconds)
    loaded = _figures(samples.values[start:], seconds)
    out, _ = await load.communicate()
    sent, ok, took = (float(x) for x in out.split()) if out.strip() else (0.0, 0.0, 1.0)
    running = owner.running is not None
    return {
        "seconds": seconds,
        "alone": alone,
        "under_load": loaded,
        "load": {
            "requests_per_s_asked": rate,
            "requests_per_s_sent": round(sent / took, 1),
            "answered_ok": int(ok),
            "websocket_clients": clients,
        },
        "report_rate_kept": round(loaded["reports_per_s"] / alone["reports_per_s"], 3)
        if alone.get("reports_per_s")
        else None,
        "mission_still_running": running,
    }


async def _bench(quick: bool) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        owner, runner, url = await _service(Path(tmp))
        try:
            repeats = 3 if quick else 40
            estop = await _estop(owner, url, repeats)
            estop["without_backlog"] = await _estop(owner, url, repeats, False)
            # What the host's hardware still sends of the cut frame: a 16550's FIFO, and a
            # USB adapter's chip, which has the whole frame (as if nothing were discarded).
            estop["fifo_16"] = await _estop(owner, url, repeats, fifo=16)
            estop["fifo_64"] = await _estop(owner, url, repeats, fifo=64)
            control = await _control(
                owner, url, 3.0 if quick else 10.0, 100 if quick else 500, 10 if quick else 50
            )
        finally:
            await runner.cleanup()
    return {"baud": BAUD, "estop": estop, "control": control}


def run(quick: bool) -> dict[str, Any]:
    return asyncio.run(_bench(quick))
