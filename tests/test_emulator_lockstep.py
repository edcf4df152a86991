"""Lockstep runs through the full byte path: deterministic, a followed line, a delivery, the
protocol behaviours the board must show (identify, watchdog, e-stop, reset)."""

from __future__ import annotations

import math
from pathlib import Path

from emulator_host import drive, place, quiet

from aksen_bridge.emulator import BoardReset, EventKind, FaultPlan, Replay, Scenario
from aksen_bridge.emulator.scripted import ScriptedHost, line_follower, open_loop
from aksen_bridge.protocol import EmergencyStop, SensorReport, SetServo

PATTERN = open_loop([(800, 6, 6), (600, 6, -6), (800, -6, -6)])


def frames(path: Path) -> list[tuple[int, str, str]]:
    return [(f["t"], f["dir"], f["hex"]) for f in Replay(path).frames()]


def test_same_seed_same_bytes(tmp_path: Path) -> None:
    scenario = Scenario(seed=42)
    drive(scenario, PATTERN, 3000, record=tmp_path / "a.jsonl")
    drive(scenario, PATTERN, 3000, record=tmp_path / "b.jsonl")
    drive(Scenario(seed=43), PATTERN, 3000, record=tmp_path / "c.jsonl")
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


def test_time_stands_still_until_reports_are_configured() -> None:
    result, host, _ = drive(quiet(), open_loop([(100, 0, 0)]), 200)
    assert host.identifies[0].boot_id == result.summary["boot_ids"][0]
    assert host.reports[0].time_ms == 0  # the handshake took no board time
    assert [r.time_ms for r in host.reports[:3]] == [0, 20, 40]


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

    async def both() -> None:
        await asyncio.gather(emulator.run(max_ms=8000), host.run(until_ms=5000))

    asyncio.run(both())
    deliveries = emulator.world.deliveries
    assert [d.cell for d in deliveries] == [56]
    assert not emulator.world.holding
    assert not emulator.world.collisions


def test_pickup_at_the_depot() -> None:
    from aksen_bridge.emulator import World
    from aksen_bridge.emulator.board import Actuators

    world = World(quiet())
    w = world.wiring
    world.apply(Actuators(servos=[w.claw_open_deg]), 0)  # drops the pizza at the start: no station
    world.apply(Actuators(servos=[w.claw_closed_deg]), 100)
    assert [e.kind for e in world.events] == [EventKind.DROP, EventKind.PICKUP]
    assert world.holding and world.depot == len(world.scenario.course.targets) - 2


def test_watchdog_stops_the_motors_when_the_host_goes_quiet() -> None:
    # The host stops answering at 200 ms; lockstep waits host_timeout_s per report, then moves
    # on, and the board's 300 ms watchdog stops the motors.
    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        return (6, 6) if host.t_ms < 200 else None

    result, host, _emulator = drive(quiet(host_timeout_s=0.02), policy, 700)
    kinds = [e.kind for e in result.events]
    assert EventKind.HOST_STALL in kinds
    watchdog = [e for e in result.events if e.kind is EventKind.WATCHDOG]
    assert len(watchdog) == 1 and 480 <= watchdog[0].t_ms <= 520  # last frame at 180 + 300
    assert host.reports[-1].watchdog_hold


def test_emergency_stop_holds_the_motors() -> None:
    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        if host.t_ms == 200:
            host.queue(EmergencyStop())
        return 6, 6

    _result, host, emulator = drive(quiet(), policy, 600)
    assert any(n.code == 5 for n in host.naks)  # ESTOP_ACTIVE for every SetMotors after it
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
    assert host.reports[-1].time_ms < 1000 - 300 + 40
    assert result.world_ms >= 1000
    assert math.isfinite(emulator.world.robot.x)
