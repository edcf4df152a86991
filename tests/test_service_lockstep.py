"""`aksen-bridge serve --lockstep`: the whole service on the virtual clock, so whole missions
run in seconds. Where speed matters (missions to the end, a queue of them) the tests are here;
where the behaviour is about time (the e-stop, the TTL, a slow client, shutdown) they run in
real time (test_service_missions.py, test_service_ws.py), because in lockstep every timeout of
the web side would count in simulated time too (no heartbeat, no slow-client verdict there).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import aiohttp
import pytest
from service_support import SHORT, ServeProcess, eventually


async def _call(url: str, method: str, path: str, **kw: Any) -> tuple[int, Any]:
    # A fresh connection each time: a simulated minute may pass between two requests.
    connector = aiohttp.TCPConnector(force_close=True)
    async with (
        aiohttp.ClientSession(connector=connector) as http,
        http.request(method, url + path, **kw) as r,
    ):
        return r.status, await r.json()


async def _ended(url: str, mission_id: str) -> dict[str, Any] | None:
    _status, mission = await _call(url, "GET", f"/api/v1/missions/{mission_id}")
    ended = mission["state"] not in ("queued", "ready", "running")
    return mission if ended else None


@pytest.mark.slow
async def test_the_seed_mission_of_make_run_delivers_everything(tmp_path: Path) -> None:
    serve = ServeProcess("--lockstep", "--start", "A", "--db", str(tmp_path / "db.sqlite3"))
    try:
        url = serve.wait_serving()
        _status, listing = await _call(url, "GET", "/api/v1/missions")
        (mission,) = listing["missions"]
        done = await eventually(lambda: _ended(url, mission["id"]), timeout=60,
                                what="the seed mission ending")  # fmt: skip
        assert done["state"] == "done", done["failure"]
        result = done["result"]
        assert result["success"] and result["board"] == "emulator (lockstep)"
        assert sorted(result["delivered"]) == sorted(done["plan"]["stations"])
        assert result["sim_time_s"] > 5 * result["wall_time_s"]  # faster than real time
    finally:
        serve.kill()


@pytest.mark.slow
async def test_a_queue_of_missions_runs_in_order_each_on_a_fresh_world(tmp_path: Path) -> None:
    serve = ServeProcess("--lockstep", "--course", "beside-start",
                         "--db", str(tmp_path / "db.sqlite3"))  # fmt: skip
    try:
        url = serve.wait_serving()
        bodies = [
            {**SHORT, "mission_id": "one", "autostart": True},
            {"course": "beside-start", "start": "B", "mission_id": "two", "autostart": True},
            {**SHORT, "mission_id": "three"},
        ]
        for body in bodies:
            status, _ = await _call(url, "POST", "/api/v1/missions", json=body)
            assert status == 201
        one = await eventually(lambda: _ended(url, "one"), timeout=60, what="one ending")
        two = await eventually(lambda: _ended(url, "two"), timeout=60, what="two ending")
        assert one["state"] == "done" and one["result"]["delivered"] == [65]
        assert two["state"] == "done" and two["result"]["start"] == "B"
        assert two["created_at"] < two["updated_at"]

        # Without autostart the third waits, ready, for a person to start it.
        async def ready() -> bool:
            _status, three = await _call(url, "GET", "/api/v1/missions/three")
            return bool(three["state"] == "ready")

        await eventually(ready, what="three ready")
        status, _started = await _call(url, "POST", "/api/v1/missions/three/start")
        assert status == 200
        three = await eventually(lambda: _ended(url, "three"), timeout=60, what="three ending")
        assert three["state"] == "done"
    finally:
        serve.kill()
