"""The dashboard at / in real headless Chromium (Debian's, driven by Playwright) against a live
service on the emulator: the map editor with the API's own errors, a whole mission watched to
the end (lockstep, seconds), the e-stop by button and by Escape checked on the emulated board's
motors, driving with the arrow keys and the TTL, the page through a service restart, and a
robot the service knows only through a serial port (the pilot's belief drawn, not a pose)."""

from __future__ import annotations

import asyncio
import contextlib
import os
import shutil
import socket
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from conftest import SEED_CELLS
from service_support import ServeProcess, Service, eventually, running_service

from aksen_bridge.config import RobotConfig
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import Scenario, emulate_on_pty
from aksen_bridge.planner import plan
from aksen_bridge.service.app import AppSettings
from aksen_bridge.service.site import PortSite
from aksen_bridge.service.ws import WsSettings

CHROMIUM = "/usr/bin/chromium"
UI_TIMEOUT_MS = 30_000  # generous: the machine is shared; no test asserts speed
# Where the run leaves its screenshots (build/ is not committed); docs/dashboard.png, in the
# README, is dashboard-running.png of such a run.
SHOTS = Path(__file__).resolve().parent.parent / "build" / "screenshots"


def _require_browser() -> Any:
    """Fail, never skip: CI installs both, and a dashboard untested in a browser is untested."""
    if not Path(CHROMIUM).exists() and not shutil.which("chromium"):
        pytest.fail(f"headless Chromium is needed at {CHROMIUM} (apt-get install chromium)")
    try:
        from playwright.async_api import async_playwright
    except ImportError:
        pytest.fail("Playwright is needed: pip install -e '.[test]' (or pip install playwright)")
    return async_playwright


@dataclass
class Tab:
    page: Any
    shots: Path
    console_errors: list[str] = field(default_factory=list)

    async def shot(self, name: str) -> None:
        await self.page.screenshot(path=str(self.shots / f"dashboard-{name}.png"))

    def errors(self, *expected: str) -> list[str]:
        """Console errors but the ones this test caused on purpose (a refused request)."""
        return [e for e in self.console_errors if not any(x in e for x in expected)]


@contextlib.asynccontextmanager
async def dashboard(url: str, token: str | None = None) -> AsyncIterator[Tab]:
    async_playwright = _require_browser()
    shots = Path(os.environ.get("AKSEN_SCREENSHOTS", SHOTS))
    shots.mkdir(parents=True, exist_ok=True)
    async with async_playwright() as pw:
        browser = await pw.chromium.launch(
            executable_path=CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium"),
            args=["--no-sandbox", "--disable-gpu"],
        )
        try:
            page = await browser.new_page(viewport={"width": 1400, "height": 950})
            page.set_default_timeout(UI_TIMEOUT_MS)
            tab = Tab(page, shots)

            def on_console(message: Any) -> None:
                if message.type == "error":
                    tab.console_errors.append(message.text)

            page.on("console", on_console)
            page.on("pageerror", lambda exc: tab.console_errors.append(f"uncaught: {exc}"))
            if token is not None:

                async def give_token(dialog: Any) -> None:
                    await dialog.accept(token)

                page.on("dialog", give_token)
            await page.goto(url + "/")
            await page.wait_for_selector("#conn.up")
            yield tab
        finally:
            await browser.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _serve(db: Path, port: int) -> ServeProcess:
    return ServeProcess("--lockstep", "--course", "seed", "--db", str(db),
                        "--listen", f"127.0.0.1:{port}")  # fmt: skip


def _moving(svc: Service) -> bool:
    motors = svc.board_motors()
    return motors is not None and motors != (0, 0)


def _stopped(svc: Service) -> bool:
    return svc.board_motors() == (0, 0)


async def test_the_page_and_its_files_need_no_token_but_every_call_it_makes_does(
    tmp_path: Path,
) -> None:
    async with running_service(tmp_path, settings=AppSettings(token="s3cret")) as svc:
        for path, kind in (("/", "text/html"), ("/static/app.js", "javascript"),
                           ("/static/style.css", "text/css")):  # fmt: skip
            async with svc.http.get(svc.url + path) as r:
                assert r.status == 200 and kind in r.content_type, path
        status, _ = await svc.json("GET", "/api/v1/robot")
        assert status == 401
        status, _ = await svc.json("GET", "/static/../api/v1/robot")  # no way round it
        assert status in (401, 404)
        status, _ = await svc.json("GET", "/static/missing.js")
        assert status == 404


@pytest.mark.needs_chromium
async def test_off_loopback_the_page_asks_for_the_token_once_then_calls_with_it(
    tmp_path: Path,
) -> None:
    settings = AppSettings(token="s3cret", ws=WsSettings(interval_s=0.02))
    async with (
        running_service(tmp_path, settings=settings) as svc,
        dashboard(svc.url, token="s3cret") as tab,  # connected: the ticket worked
    ):
        page = tab.page
        await page.wait_for_selector('#status[data-mode="idle"]')
        assert await page.evaluate("localStorage.getItem('aksen-bridge-token')") == "s3cret"
        await page.click("#estop")
        await page.wait_for_selector('#status[data-mode="estopped"]')
        assert svc.owner.latched
        assert tab.errors("status of 401") == []


@pytest.mark.slow
@pytest.mark.needs_chromium
async def test_a_pasted_map_is_checked_planned_run_to_done_and_the_page_outlives_a_restart(
    tmp_path: Path,
) -> None:
    port, db = _free_port(), tmp_path / "missions.sqlite3"
    serve = _serve(db, port)
    try:
        url = serve.wait_serving()
        async with dashboard(url) as tab:
            page = tab.page
            await page.wait_for_selector('#status[data-mode="idle"]')
            assert await page.locator("[data-cell]").count() == 70

            await page.fill("#map", SEED_CELLS[:-2])  # the API's own words come back
            await page.wait_for_selector("#plan-error:has-text('course has 68 cells')")
            assert await page.locator("[data-route]").count() == 0
            await page.fill("#map", SEED_CELLS)
            await page.wait_for_selector("[data-route='planned']")
            await page.wait_for_function("!document.querySelector('#plan-error').textContent")
            assert await page.locator(".route-order").count() == 3  # the three stations
            assert await page.locator("[data-cell='2']").get_attribute("class") == "cell station"

            await page.click("[data-cell='2']")  # F -> x: station 2 blocked, out of the plan
            await page.wait_for_function("document.querySelectorAll('.route-order').length == 2")
            assert await page.input_value("#map") == SEED_CELLS[:2] + "x" + SEED_CELLS[3:]
            await page.click("[data-cell='2']")
            await page.click("[data-cell='2']")  # x -> . -> F: back as it was
            await page.wait_for_function("document.querySelectorAll('.route-order').length == 3")
            assert await page.input_value("#map") == SEED_CELLS
            await tab.shot("plan")

            # Every deliveries count the page shows, as it shows it.
            await page.evaluate("""() => {
                window.seenDeliveries = new Set();
                new MutationObserver(() => document.querySelectorAll('.running [data-deliveries]')
                    .forEach(d => window.seenDeliveries.add(Number(d.dataset.deliveries))))
                    .observe(document.querySelector('#missions'), {childList: true, subtree: true});
            }""")
            await page.click("#queue")
            ready = page.locator(".mission[data-state='ready']")
            await ready.locator("button.start").click()
            await page.wait_for_selector(".mission.running [data-deliveries='1']")
            await tab.shot("running")
            done = page.locator(".mission[data-state='done']")
            await done.wait_for(timeout=90_000)
            # In the order the planner (with the configured costs) chose, as the page drew it.
            order = ", ".join(map(str, plan(catalogue.course("seed", "A")).stations))
            assert f"deliveries 3 of 3: {order}" in await done.inner_text()
            assert f"delivered {order}" in await done.inner_text()
            seen = await page.evaluate("[...window.seenDeliveries]")
            assert {1, 2} <= set(seen), seen  # they appeared one by one while it ran
            await page.wait_for_selector('#status[data-mode="idle"]')
            await tab.shot("done")

            serve.kill()  # the service goes away: the page says so
            await page.wait_for_selector("#conn.down")
            await page.wait_for_selector('#status[data-mode="disconnected"]')
            assert "DISCONNECTED" in await page.inner_text("#status")
            await tab.shot("disconnected")

            serve = _serve(db, port)  # back on the same address: a fresh snapshot
            serve.wait_serving()
            await page.wait_for_selector("#conn.up", timeout=60_000)
            await page.wait_for_selector('#status[data-mode="idle"]')
            await page.wait_for_selector("#notice:has-text('restarted')")
            await page.locator(".mission[data-state='done']").wait_for()  # the history again
            refused = ("ERR_CONNECTION_REFUSED", "WebSocket connection", "status of 422")
            assert tab.errors(*refused) == []
    finally:
        serve.kill()


@pytest.mark.slow
@pytest.mark.needs_chromium
async def test_the_estop_by_button_and_by_escape_and_driving_with_the_arrow_keys(
    tmp_path: Path,
) -> None:
    async with running_service(tmp_path) as svc, dashboard(svc.url) as tab:
        page = tab.page
        await page.wait_for_selector('#status[data-mode="idle"]')

        # Held, the robot drives; let go, it stops (the page sends 0, 0 at once).
        await page.keyboard.down("ArrowUp")
        await eventually(lambda: _moving(svc), what="the robot driving on ArrowUp")
        left, right = svc.board_motors() or (0, 0)
        assert left > 0 and right > 0
        await page.keyboard.up("ArrowUp")
        await eventually(lambda: _stopped(svc), timeout=2, what="a stop on release")

        # Held and the page frozen: no release ever comes, the board's watchdog (the TTL)
        # stops the motors while the page still hangs.
        await page.keyboard.down("ArrowUp")
        await eventually(lambda: _moving(svc), what="the robot driving again")
        hang = "() => { const t = performance.now(); while (performance.now() - t < 4000) {} }"
        freeze = asyncio.create_task(page.evaluate(hang))
        await eventually(lambda: _stopped(svc), timeout=3, what="the TTL stopping the robot")
        assert not freeze.done(), "the page was not frozen while the TTL ran out"
        await freeze
        await page.keyboard.up("ArrowUp")

        # The on-screen buttons, held with the mouse: a turn on the spot, then a stop.
        await page.hover("#drive [data-dir='left']")
        await page.mouse.down()
        await eventually(lambda: _moving(svc), what="the robot turning on the left button")
        left, right = svc.board_motors() or (0, 0)
        assert left < 0 < right
        await page.mouse.up()
        await eventually(lambda: _stopped(svc), timeout=2, what="a stop on the button's release")

        # A mission, stopped by the big button: the emulated board's motors go to 0.
        await page.click("#queue-start")
        await page.wait_for_selector(".mission[data-state='running']")
        await eventually(lambda: _moving(svc), what="the mission driving")
        await page.click("#estop")
        await eventually(lambda: _stopped(svc), timeout=2, what="the e-stop stopping the motors")
        assert svc.owner.latched
        await page.wait_for_selector('#status[data-mode="estopped"]')
        status = await page.inner_text("#status")
        assert "STOPPED by the dashboard because the E-STOP button was pressed" in status
        assert svc.owner.estop_cause is not None and svc.owner.estop_cause.source == "dashboard"
        await page.wait_for_selector(".mission[data-state='interrupted']")
        await page.wait_for_selector("#status:has-text('the board holds the motors at 0')")
        await tab.shot("estopped")

        await page.click("#release")
        await page.wait_for_selector('#status[data-mode="idle"]')
        assert not svc.owner.latched

        # A second mission, stopped with the Escape key.
        await page.click("#queue-start")
        await page.wait_for_selector(".mission[data-state='running']")
        await eventually(lambda: _moving(svc), what="the second mission driving")
        await page.keyboard.press("Escape")
        await eventually(lambda: _stopped(svc), timeout=2, what="Escape stopping the motors")
        await page.wait_for_selector("#status:has-text('because the Escape key was pressed')")
        assert svc.owner.latched
        await page.wait_for_function(
            "document.querySelectorAll(\".mission[data-state='interrupted']\").length == 2"
        )

        # Released again, a queued mission is cancelled before it starts; nothing moved.
        await page.click("#release")
        await page.wait_for_selector('#status[data-mode="idle"]')
        await page.click("#queue")
        await page.locator(".mission[data-state='ready'] button.cancel").click()
        await page.wait_for_selector(".mission[data-state='cancelled']")
        assert _stopped(svc)
        assert tab.errors() == []


@pytest.mark.slow
@pytest.mark.needs_chromium
async def test_a_robot_on_a_serial_port_is_drawn_as_the_pilots_belief(tmp_path: Path) -> None:
    """The service on a plain serial port (an emulator in another part of this process behind
    a pty, which the service cannot see into): no pose comes, so the page draws where the
    pilot believes the robot is, marked as such, and it moves on as crossings are passed."""
    config = RobotConfig()
    scenario = Scenario(
        course=catalogue.course("beside-start", "A"), clock="realtime", wiring=config.wiring,
        baud=config.link.baudrate, lamp_on_ms=None,
    )  # fmt: skip
    async with emulate_on_pty(scenario) as emulator:
        assert emulator.port is not None
        site = PortSite(config, emulator.port.path)
        async with running_service(tmp_path, site=site) as svc, dashboard(svc.url) as tab:
            page = tab.page
            await page.wait_for_selector('#status[data-mode="idle"]')
            await page.wait_for_function("!document.querySelector('#queue').disabled")
            await page.click("#queue-start")
            await page.wait_for_selector(".mission[data-state='running']")
            await page.wait_for_selector("#belief:not(.hidden)")
            assert "the pilot's belief" in await page.inner_text("#course-caption")
            assert await page.text_content("#belief-label") == "belief"  # marked in the drawing
            assert await page.is_visible("#belief-label")
            assert "hidden" in (await page.get_attribute("#robot", "class") or "")  # no pose
            first = await page.get_attribute("#belief", "transform")
            (mission,) = svc.owner.missions.values()
            await eventually(lambda: mission.progress.done >= 2, timeout=30, what="2 commands")
            await page.wait_for_function(
                "t => document.querySelector('#belief').getAttribute('transform') !== t", arg=first
            )
            await tab.shot("belief")
            # It stands on a crossing of the planned route: the one the pilot passed last.
            steps = mission.plan["steps"]
            route = {f"translate({c})" for c in await page.evaluate(
                """cells => cells.map(c => document.querySelector(`[data-cell='${c}']`)
                    .getAttribute('transform').slice(10, -1))""",
                [step["cell"] for step in steps],
            )}  # fmt: skip
            now = await page.get_attribute("#belief", "transform") or ""
            assert now.split(" rotate")[0] in route, (now, route)
            status, _ = await svc.json("POST", "/api/v1/estop")
            assert status == 200
            await page.wait_for_selector("#status:has-text('STOPPED by an API client')")
            await page.wait_for_selector(".mission[data-state='interrupted']")
            assert tab.errors() == []
