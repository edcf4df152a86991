"""Shared pieces of the firmware tests: builds, the step replay on the C host build and on the
Python BoardEnd, and the mapping from applied commands to the actuator events the C board shows."""

from __future__ import annotations

import dataclasses
import select
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from aksen_bridge.firmware import (
    ActuatorEvent,
    HostBoard,
    LcdClearEvent,
    LcdTextEvent,
    LedEvent,
    MotorsEvent,
    ServoEvent,
    build,
)
from aksen_bridge.protocol import (
    BoardEnd,
    BoardInfo,
    Command,
    EmergencyStop,
    LcdClear,
    LcdText,
    SetLeds,
    SetMotors,
    SetServo,
)

BOOT_ID = 0x1234
SENSORS: dict[str, Any] = {"analog": [10 * i for i in range(16)], "digital": 1, "dips": 0b0100}


@pytest.fixture(scope="session")
def host_build() -> Path:
    """The host build, made by the tests themselves so that a clean clone works."""
    return build("host") / "aksen-host"


@pytest.fixture
def lockstep_board(host_build: Path) -> Iterator[HostBoard]:
    with HostBoard(lockstep=True, boot_id=BOOT_ID, uart="socket", executable=host_build) as b:
        yield b


def drain(sock: socket.socket, wait: float = 0.0) -> bytes:
    """Everything already in ``sock`` (a unix socket: written bytes are readable at once)."""
    out = bytearray()
    while True:
        ready, _, _ = select.select([sock], [], [], wait if not out else 0.0)
        if not ready:
            return bytes(out)
        chunk = sock.recv(65536)
        if not chunk:
            return bytes(out)
        out += chunk


def events_for(applied: list[Command], watchdog_trip: bool) -> list[ActuatorEvent]:
    """The actuator events the C board must show for what BoardEnd said to apply."""
    events: list[ActuatorEvent] = []
    for c in applied:
        if isinstance(c, SetMotors):
            events.append(MotorsEvent(c.left, c.right))
        elif isinstance(c, EmergencyStop):
            events.append(MotorsEvent(0, 0))
        elif isinstance(c, SetServo):
            events.append(ServoEvent(c.port, c.angle))
        elif isinstance(c, SetLeds):
            events += [LedEvent(i, bool(c.values >> i & 1)) for i in range(4) if c.mask >> i & 1]
        elif isinstance(c, LcdText):
            events.append(LcdTextEvent(c.row, c.column, c.text))
        elif isinstance(c, LcdClear):
            events.append(LcdClearEvent())
    if watchdog_trip:
        events.append(MotorsEvent(0, 0))
    return events


def python_steps(steps: list[dict[str, Any]], boot_id: int = BOOT_ID) -> list[dict[str, Any]]:
    """Each step's tx (hex) and events from a fresh Python BoardEnd (as tests/vectors does)."""
    end = BoardEnd(BoardInfo(), boot_id)
    results: list[dict[str, Any]] = []
    for step in steps:
        if step.get("boot"):
            end.boot()
            results.append({"tx": end.data_to_send().hex(), "events": []})
            continue
        t = step["t"]
        applied = end.receive_data(bytes.fromhex(step.get("rx", "")), t)
        trip = end.poll(t) is not None
        if end.report_due(t):
            s = step.get("sensors", SENSORS)
            end.send_report(t, s["digital"], s["dips"], s["analog"])
        results.append({"tx": end.data_to_send().hex(), "events": events_for(applied, trip)})
    return results


def c_steps(board: HostBoard, steps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The same steps on a lockstep host build whose UART is a socket."""
    assert board.uart is not None
    results: list[dict[str, Any]] = []
    sensors: dict[str, Any] | None = None
    for step in steps:
        if step.get("boot"):
            board.state()  # a barrier: the boot output has been written before the answer
            results.append({"tx": drain(board.uart).hex(), "events": board.events()})
            continue
        s = step.get("sensors", SENSORS)
        if s != sensors:
            board.set_analog(s["analog"])
            board.set_digital(s["digital"])
            board.set_dips(s["dips"])
            sensors = s
        board.uart.sendall(bytes.fromhex(step.get("rx", "")))
        events = board.step(step["t"])
        results.append({"tx": drain(board.uart).hex(), "events": events})
    return results


def plain(value: Any) -> Any:
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
