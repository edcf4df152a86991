"""Lockstep runs through the full byte path on the virtual clock: deterministic, a followed line,
a delivery, the protocol behaviours the board must show (identify, watchdog, e-stop, reset)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from aksen_bridge.emulator import BoardReset, EventKind, FaultPlan, Replay, Scenario
from aksen_bridge.emulator.scripted import ScriptedHost, line_follower, open_loop
from aksen_bridge.protocol import EmergencyStop, SensorReport, SetServo
from aksen_bridge.testing import drive, place, quiet

pytestmark = pytest.mark.parallel_safe

PATTERN = open_loop([(800, 6, 6), (600, 6, -6), (800, -6, -6)])


def frames(path: Path) -> list[tuple[int, str, str]]:
    return [(f["t"], f["dir"], f["hex"]) for f in Replay(path).frames()]


def test_same_seed_same_bytes(tmp_path: Path) -> None:
    scenario = Scenario(seed=42, boot_nonce=7)
    drive(scenario, PATTERN, 3000, record=tmp_path / "a.jsonl")
    drive(scenario, PATTERN, 3000, record=tmp_path / "b.jsonl")
    drive(Scenario(seed=43, boot_nonce=7), PATTERN, 3000, record=tmp_path / "c.jsonl")
    a, b, c = (frames(tmp_path / n) for n in ("a.jsonl", "b.jsonl", "c.jsonl"))
    assert len(a) > 300
    assert a == b
    assert a != c  # another boot id, other noise


def test_line_follower_reaches_the_first_crossing() -> None:
    result, host, emulator = drive(Scenario(seed=3), line_follower(), 10_000)
    world = emulator.world
    assert world.nearest_crossing() == 57  # one row up from start A (64)
    kinds = {e.kind for e in result.events}
    assert EventKind.COLLISION not in kinds and EventKind.LINE_LOST not in kinds
    x57, _ = world.geometry.crossing(57)
    assert abs(world.robot.x - x57) < 0.02  # still on the line
    assert 1000 < host.t_ms < 5000


def test_a_new_boot_id_at_every_start_unless_the_nonce_is_fixed() -> None:
    boots = [drive(quiet(seed=5), PATTERN, 100)[0].summary["boot_ids"][0] for _ in range(3)]
    assert len(set(boots)) == 3  # the same seed, three starts: three boards to the host
    fixed = [drive(quiet(seed=5, boot_nonce=1), PATTERN, 100)[0] for _ in range(2)]
    assert fixed[0].summary["boot_ids"] == fixed[1].summary["boot_ids"]


def test_the_handshake_takes_wire_time() -> None:
    # IdentifyRequest (8 bytes) and the Identify (24) cross a 9600-baud wire: 1.04 ms a byte.
    result, host, _ = drive(quiet(), open_loop([(100, 0, 0)]), 200)
    assert host.identifies[0].boot_id == result.summary["boot_ids"][0]
    first = host.reports[0].time_ms
    assert 20 <= first <= 60  # the ConfigureReports arrived after the handshake's round trip
    assert [r.time_ms - first for r in host.reports[:3]] == [0, 20, 40]


def test_delivery_at_a_station() -> None:
    scenario = quiet()
    opened = {"done": False}

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        if report.digital & 1 and not opened["done"]:  # claw button: at the wall
            host.queue(SetServo(0, scenario.wiring.claw_open_deg))
            opened["done"] = True
        if opened["done"]:
            return 0, 0
        return 5, 5

    from aksen_bridge.emulator import Emulator
    from aksen_bridge.transport import memory_pipe

    host_end, board_end = memory_pipe()
    emulator = Emulator(scenario, board_end)
    x, y = emulator.world.geometry.crossing(56)
    place(emulator.world, x + 0.12, y, 180.0)
    host = ScriptedHost(host_end, policy)

    import asyncio

    from aksen_bridge.emulator import run_virtual

    async def both() -> None:
        await asyncio.gather(emulator.run(max_ms=8000), host.run(until_ms=5000))

    run_virtual(both)
    deliveries = emulator.world.deliveries
    assert [d.cell for d in deliveries] == [56]
    assert not emulator.world.holding
    assert not emulator.world.collisions


def test_pickup_at_the_depot() -> None:
    from aksen_bridge.emulator import World
    from aksen_bridge.emulator.emulated_board import Actuators

    world = World(quiet())
    w = world.wiring
    world.apply(Actuators(servos=[w.claw_open_deg]), 0)  # drops the pizza at the start: no station
    world.apply(Actuators(servos=[w.claw_closed_deg]), 100)
    assert [e.kind for e in world.events] == [EventKind.DROP, EventKind.PICKUP]
    assert world.holding and world.depot == len(world.scenario.course.targets) - 2


def test_watchdog_stops_the_motors_when_the_host_goes_quiet() -> None:
    # The host stops answering at 200 ms of board time; time runs on, and the board's 300 ms
    # watchdog stops the motors 300 ms after the last SetMotors arrived.
    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        return (6, 6) if host.t_ms < 200 else None

    result, host, _emulator = drive(quiet(), policy, 700)
    watchdog = [e for e in result.events if e.kind is EventKind.WATCHDOG]
    last = max(s.applied_ms for s in _emulator.machine.audit.set_motors)
    assert len(watchdog) == 1 and watchdog[0].t_ms == last + 300
    assert host.reports[-1].watchdog_hold


def test_emergency_stop_holds_the_motors() -> None:
    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        if host.t_ms == 200:
            host.queue(EmergencyStop())
        return 6, 6

    _result, host, emulator = drive(quiet(), policy, 600)
    assert not host.naks  # the setpoints after it are ignored, never answered
    assert host.reports[-1].estop_hold
    assert emulator.world.robot.pwm_left == 0


def test_reset_gives_a_new_boot_id_and_an_identify() -> None:
    scenario = quiet(faults=FaultPlan(resets=(BoardReset(at_ms=300),)))
    result, host, emulator = drive(scenario, PATTERN, 1000)
    boots = result.summary["boot_ids"]
    assert len(boots) == 2 and boots[0] != boots[1]
    assert list(dict.fromkeys(i.boot_id for i in host.identifies)) == boots  # boot, then answers
    assert any(e.kind is EventKind.BOARD_RESET and e.t_ms == 300 for e in result.events)
    # Board time restarts at the reset, world time runs on; the host re-synced and streams.
    assert host.reports[-1].time_ms < 1000 - 300 + 150  # the re-handshake takes wire time
    assert result.world_ms >= 1000
    assert math.isfinite(emulator.world.robot.x)


def test_lcd_leds_and_dips() -> None:
    from aksen_bridge.emulator import Dips
    from aksen_bridge.protocol import LcdClear, LcdText, SetLeds

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        if host.t_ms == 0:
            host.queue(LcdText(0, 0, "plan FLRG"))
            host.queue(LcdText(1, 10, "lamp"))
            host.queue(SetLeds(0b0101, 0b0001))
        if host.t_ms == 100:
            host.queue(LcdText(0, 5, "W"))
            host.queue(SetLeds(0b0100, 0b0100))
        return 0, 0

    scenario = quiet(start="B", dips=Dips(show_plan=True, armed=False))
    _, host, emulator = drive(scenario, policy, 300)
    act = emulator.machine.board.actuators
    assert act.lcd == ["plan WLRG       ", "          lamp  "]
    assert act.leds == 0b0101
    assert host.reports[-1].dips == 0b0011  # start B, show plan, lamp wait, not armed
    _, _, cleared = drive(quiet(), lambda h, r: (h.queue(LcdClear()), (0, 0))[1], 100)
    assert cleared.machine.board.actuators.lcd == [" " * 16] * 2
