"""Emulator runs for tests: a quiet scenario, a drive over a memory pipe with the tiny scripted
host (handshake, ConfigureReports, SetMotors every report), and an emulator on a pty in a thread
of its own for a host that talks pyserial."""

from __future__ import annotations

import asyncio
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, TypeVar

from ..emulator import (
    Emulator,
    NoiseLevels,
    RobotSpec,
    RunResult,
    Scenario,
    World,
    run_virtual,
)
from ..emulator.scripted import Policy, ScriptedHost
from ..protocol import BoardMessage, FrameDecoder, FrameError, Received
from ..transport import PtyPort, memory_pipe

__all__ = [
    "EmulatorThread",
    "drive",
    "place",
    "place_row_over",
    "quiet",
    "read_messages",
    "set_lamp",
]

T = TypeVar("T")


def quiet(**changes: Any) -> Scenario:
    """A scenario without noise or wheel mismatch, for exact physics checks."""
    robot = changes.pop("robot", RobotSpec(gain_mismatch=0.0))
    noise = changes.pop("noise", NoiseLevels(sensor_sd=0.0, wheel_sd=0.0))
    return Scenario(robot=robot, noise=noise, **changes)


def place(world: World, x: float, y: float, heading_deg: float) -> None:
    world.robot.x, world.robot.y = x, y
    world.robot.heading = math.radians(heading_deg)


def place_row_over(world: World, floor: Literal["white", "black"]) -> None:
    """Put the robot, facing row 0, beside its start crossing with the whole sensor row over
    white floor (the middle of a cell) or along the black tape of the start row, as a person
    at the table holds it for ``calibrate``. The robot stands still there."""
    spacing = world.scenario.layout.spacing
    x, y = world.geometry.crossing(world.start_cell)
    row_at = y + (spacing / 2 if floor == "white" else 0.0)  # where the sensor row lies
    place(world, x + spacing / 2, row_at - world.scenario.robot.sensor_x, 90.0)
    world.robot.set_pwm(0, 0)
    world.robot.v_left = world.robot.v_right = 0.0
    want = 0.0 if floor == "white" else 1.0
    assert all(b == want for b in world.sensors.black(world.robot)), "the row is not placed"


def set_lamp(world: World, on: bool) -> None:
    """Switch the start lamp on or off now (the scenario's ``lamp_on_ms`` is a time)."""
    world._lamp_ms = 0 if on else None


def drive(
    scenario: Scenario,
    policy: Policy,
    until_ms: int,
    *,
    record: Path | None = None,
    period_ms: int = 20,
) -> tuple[RunResult, ScriptedHost, Emulator]:
    host_end, board_end = memory_pipe()
    emulator = Emulator(scenario, board_end, record=record)
    host = ScriptedHost(host_end, policy, wiring=scenario.wiring, period_ms=period_ms)

    async def both() -> RunResult:  # the pipe's queues bind to the loop they are first used on
        result, _ = await asyncio.gather(
            emulator.run(max_ms=until_ms + 5000), host.run(until_ms=until_ms)
        )
        return result

    # Lockstep runs host and emulator on one virtual-clock loop; real time on an ordinary one.
    result = run_virtual(both) if scenario.clock == "lockstep" else asyncio.run(both())
    return result, host, emulator


class EmulatorThread:
    """An emulator on a pty, in real time, on a thread of its own (the test talks pyserial)."""

    def __init__(
        self, scenario: Scenario, link: Path | None = None, record: Path | None = None
    ) -> None:
        self.port = PtyPort(link)
        self.emulator = Emulator(scenario, port=self.port, record=record)
        self.result: RunResult | None = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._loop: asyncio.AbstractEventLoop | None = None

    def _run(self) -> None:
        async def run() -> RunResult:
            self._loop = asyncio.get_running_loop()
            return await self.emulator.run()

        self.result = asyncio.run(run())

    def in_world(self, change: Callable[[World], T]) -> T:
        """``change(world)`` on the emulator's own thread, between two of its steps."""
        assert self._loop is not None, "the emulator is not running"
        done = threading.Event()
        out: list[T] = []

        def call() -> None:
            try:
                out.append(change(self.emulator.world))
            finally:
                done.set()

        self._loop.call_soon_threadsafe(call)
        assert done.wait(5), "the emulator's loop did not run the change"
        assert out, "the change failed (see the emulator thread's output)"
        return out[0]

    def __enter__(self) -> EmulatorThread:
        self._thread.start()
        deadline = time.monotonic() + 5
        while not self.port.is_open and time.monotonic() < deadline:
            time.sleep(0.005)
        assert self.port.is_open, "the emulator did not open its pty"
        return self

    def __exit__(self, *exc: object) -> None:
        self.emulator.stop()
        self._thread.join(timeout=5)
        self.port.close()
        self.port.remove_link()


def read_messages(
    ser: Any, decoder: FrameDecoder, seconds: float
) -> list[tuple[float, BoardMessage | Received | FrameError]]:
    """Decoded board messages with their arrival times, for ``seconds`` (``ser`` is a
    ``serial.Serial`` with a read timeout)."""
    out: list[tuple[float, BoardMessage | Received | FrameError]] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        data = ser.read(256)
        now = time.monotonic()
        out.extend((now, m) for m in decoder.feed(data))
    return out
