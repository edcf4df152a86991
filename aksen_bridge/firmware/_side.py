"""The side channel's text lines (docs/firmware.md): actuator events and the state snapshot."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ActuatorEvent",
    "BoardState",
    "LcdClearEvent",
    "LcdTextEvent",
    "LedEvent",
    "MotorsEvent",
    "ServoEvent",
    "parse_event",
    "parse_state",
]


@dataclass(frozen=True, slots=True)
class MotorsEvent:
    """``M <left> <right>``: the motors were set (-10..10, negative backward)."""

    left: int
    right: int


@dataclass(frozen=True, slots=True)
class ServoEvent:
    """``V <port> <angle>``."""

    port: int
    angle: int


@dataclass(frozen=True, slots=True)
class LedEvent:
    """``L <n> <0|1>``: one LED switched."""

    n: int
    on: bool


@dataclass(frozen=True, slots=True)
class LcdTextEvent:
    """``X <row> <column> <hex>``: text written at row, column."""

    row: int
    column: int
    text: str


@dataclass(frozen=True, slots=True)
class LcdClearEvent:
    """``C``: the LCD was cleared."""


ActuatorEvent = MotorsEvent | ServoEvent | LedEvent | LcdTextEvent | LcdClearEvent


def parse_event(line: str) -> ActuatorEvent | None:
    """The actuator event of one line, or None for a line that is not one."""
    f = line.split()
    try:
        if f[0] == "M" and len(f) == 3:
            return MotorsEvent(int(f[1]), int(f[2]))
        if f[0] == "V" and len(f) == 3:
            return ServoEvent(int(f[1]), int(f[2]))
        if f[0] == "L" and len(f) == 3:
            return LedEvent(int(f[1]), f[2] == "1")
        if f[0] == "X" and len(f) == 4:
            return LcdTextEvent(int(f[1]), int(f[2]), bytes.fromhex(f[3]).decode("ascii"))
        if f == ["C"]:
            return LcdClearEvent()
    except (IndexError, ValueError):
        return None
    return None


@dataclass(frozen=True, slots=True)
class BoardState:
    """The ``=`` answer to ``?``: what the actuators and the protocol core hold now."""

    time_ms: int
    motors: tuple[int, int]
    servo: int
    leds: int
    estop: bool
    watchdog_hold: bool
    synced: bool
    lcd: tuple[str, str]
    tx_dropped: int = 0  # bytes put into a full --tx-ring: the core must never cause one


def parse_state(line: str) -> BoardState:
    """Parse ``= t=.. motors=l,r servo=.. leds=.. estop=.. watchdog=.. synced=.. txdrop=..
    lcd0=..`` (the LCD rows as hex, ``lcd1`` too; ``txdrop`` may be absent)."""
    f = line.split()
    if not f or f[0] != "=":
        raise ValueError(f"not a state line: {line!r}")
    kv = dict(item.split("=", 1) for item in f[1:])
    left, right = (int(v) for v in kv["motors"].split(","))
    return BoardState(
        time_ms=int(kv["t"]),
        motors=(left, right),
        servo=int(kv["servo"]),
        leds=int(kv["leds"]),
        estop=kv["estop"] == "1",
        watchdog_hold=kv["watchdog"] == "1",
        synced=kv["synced"] == "1",
        lcd=(
            bytes.fromhex(kv["lcd0"]).decode("ascii"),
            bytes.fromhex(kv["lcd1"]).decode("ascii"),
        ),
        tx_dropped=int(kv.get("txdrop", "0")),
    )
