"""Helpers for the emulator tests: a quiet scenario, and a drive over a memory pipe with the
tiny scripted host (handshake, ConfigureReports, SetMotors every report)."""

from __future__ import annotations

import asyncio
import math
from pathlib import Path
from typing import Any

from aksen_bridge.emulator import Emulator, NoiseLevels, RobotSpec, RunResult, Scenario, World
from aksen_bridge.emulator.scripted import Policy, ScriptedHost

__all__ = ["drive", "place", "quiet"]


def quiet(**changes: Any) -> Scenario:
    """A scenario without noise or wheel mismatch, for exact physics checks."""
    robot = changes.pop("robot", RobotSpec(gain_mismatch=0.0))
    noise = changes.pop("noise", NoiseLevels(sensor_sd=0.0, wheel_sd=0.0))
    return Scenario(robot=robot, noise=noise, **changes)


def place(world: World, x: float, y: float, heading_deg: float) -> None:
    world.robot.x, world.robot.y = x, y
    world.robot.heading = math.radians(heading_deg)


def drive(
    scenario: Scenario,
    policy: Policy,
    until_ms: int,
    *,
    record: Path | None = None,
    period_ms: int = 20,
) -> tuple[RunResult, ScriptedHost, Emulator]:
    from aksen_bridge.transport import memory_pipe

    host_end, board_end = memory_pipe()
    emulator = Emulator(scenario, board_end, record=record)
    host = ScriptedHost(host_end, policy, wiring=scenario.wiring, period_ms=period_ms)

    async def both() -> RunResult:
        result, _ = await asyncio.gather(emulator.run(max_ms=until_ms + 5000),
                                         host.run(until_ms=until_ms))  # fmt: skip
        return result

    return asyncio.run(both()), host, emulator
