"""The C stub's numbers are the Python reference's: config.h, core.h and commands.def are parsed
and checked against aksen_bridge.protocol, so a change on one side that the other misses fails
here, before any byte is compared."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from conftest import ROOT

from aksen_bridge.protocol import (
    HOST_MESSAGES,
    LCD_COLUMNS,
    BoardInfo,
    BoardType,
    LcdText,
    NakCode,
    _constants,
)

pytestmark = pytest.mark.parallel_safe

SRC = ROOT / "firmware_stub" / "src"
DEFINE = re.compile(r"^#define\s+(\w+)\s+(\d+|0x[0-9A-Fa-f]+)u?\b", re.MULTILINE)
COMMAND = re.compile(
    r"^COMMAND\((0x[0-9A-Fa-f]{2}),\s*(\w+),\s*([^,]+),\s*([^,]+),\s*([^,]+),", re.MULTILINE
)
SHARED = [
    "PROTOCOL_VERSION",
    "MAX_WIRE_FRAME",
    "MAX_BODY_SIZE",
    "CRC_SIZE",
    "HOST_HEADER_SIZE",
    "BOARD_HEADER_SIZE",
    "DEADLINE_MODULO",
    "MAX_MOTOR_SPEED",
    "MAX_SERVO_ANGLE",
    "LCD_ROWS",
    "LCD_COLUMNS",
    "MAX_ANALOG_CHANNELS",
    "MIN_REPORT_PERIOD_MS",
    "MAX_REPORT_PERIOD_MS",
    "DEFAULT_WATCHDOG_TTL_MS",
    "MIN_WATCHDOG_TTL_MS",
    "MAX_WATCHDOG_TTL_MS",
    "COUNTERS",
    "COUNTER_MODULO",
]
BOARD_INFO = {
    "firmware_major": "FIRMWARE_MAJOR",
    "firmware_minor": "FIRMWARE_MINOR",
    "analog_channels": "BOARD_ANALOG_CHANNELS",
    "digital_inputs": "BOARD_DIGITAL_INPUTS",
    "dip_switches": "BOARD_DIP_SWITCHES",
    "motors": "BOARD_MOTORS",
    "servos": "BOARD_SERVOS",
    "leds": "BOARD_LEDS",
    "max_report_channels": "BOARD_MAX_REPORT_CHANNELS",
    "rx_window": "BOARD_RX_WINDOW",
}
BOARD_TYPES = {
    "IDENTIFY": "TYPE_IDENTIFY",
    "REPORT": "TYPE_REPORT",
    "ACK": "TYPE_ACK",
    "NAK": "TYPE_NAK",
}


def _snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def mismatches(src: Path) -> list[str]:
    """Every number of the C sources in ``src`` that disagrees with the Python reference."""
    c: dict[str, int] = {}
    for header in ("config.h", "core.h"):
        for key, value in DEFINE.findall((src / header).read_text(encoding="utf-8")):
            c[key] = int(value, 0)
    wrong: list[str] = []

    def expect(define: str, value: int) -> None:
        if c.get(define) != value:
            wrong.append(f"{define} is {c.get(define)} in C, {value} in Python")

    for name in SHARED:
        expect(name, getattr(_constants, name))
    for code in NakCode:
        expect(f"NAK_{code.name}", code.value)
    for kind in BoardType:
        expect(BOARD_TYPES[kind.name], kind.value)
    info = BoardInfo()
    for field, define in BOARD_INFO.items():
        expect(define, getattr(info, field))

    def length(expr: str) -> int:
        return sum(c.get(t, 0) if t in c else int(t) for t in (p.strip() for p in expr.split("+")))

    rows = COMMAND.findall((src / "commands.def").read_text(encoding="utf-8"))
    table = {int(t, 16): (name, length(lo), length(hi), flags) for t, name, lo, hi, flags in rows}
    if set(table) != set(HOST_MESSAGES):
        wrong.append(f"commands.def has types {sorted(table)}, Python {sorted(HOST_MESSAGES)}")
    for type_byte, cls in HOST_MESSAGES.items():
        if type_byte not in table:
            continue
        name, low, high, flags = table[type_byte]
        sizes = (3, 2 + LCD_COLUMNS) if cls is LcdText else (cls.SIZE, cls.SIZE)
        if name != _snake(cls.__name__) or (low, high) != sizes:
            wrong.append(f"commands.def row 0x{type_byte:02x} {name} {low}..{high}: {sizes}")
        if ("CMD_UNSEQUENCED" in flags) == cls.SEQUENCED:
            wrong.append(f"commands.def row {name}: sequenced in Python is {cls.SEQUENCED}")
    return wrong


def test_the_c_numbers_are_the_python_numbers() -> None:
    assert mismatches(SRC) == []


@pytest.mark.parametrize(
    ("file", "old", "new"),
    [
        ("config.h", "#define PROTOCOL_VERSION 3", "#define PROTOCOL_VERSION 9"),
        ("config.h", "#define HOST_HEADER_SIZE 2", "#define HOST_HEADER_SIZE 3"),
        ("config.h", "#define DEADLINE_MODULO 16384u", "#define DEADLINE_MODULO 65536u"),
        ("config.h", "#define BOARD_RX_WINDOW 32", "#define BOARD_RX_WINDOW 64"),
        ("core.h", "#define NAK_SEQ_GAP 4", "#define NAK_SEQ_GAP 7"),
        ("commands.def", "set_motors, 3, 3,", "set_motors, 4, 4,"),
        ("commands.def", "identify_request, 4, 4,", "identify_request, 2, 2,"),
        ("commands.def", "emergency_stop, 0, 0, CMD_UNSEQUENCED,", "emergency_stop, 0, 0, 0,"),
    ],
)
def test_a_number_changed_on_one_side_is_caught(
    tmp_path: Path, file: str, old: str, new: str
) -> None:
    copy = tmp_path / "src"
    shutil.copytree(SRC, copy)
    text = (copy / file).read_text(encoding="utf-8")
    assert old in text
    (copy / file).write_text(text.replace(old, new), encoding="utf-8")
    assert len(mismatches(copy)) == 1, mismatches(copy)
