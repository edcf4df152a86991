"""docs/protocol.md says what the codec does: type numbers, payload sizes and worked bytes."""

from __future__ import annotations

import re

import pytest
from conftest import ROOT, load_vectors

from aksen_bridge.protocol import BOARD_MESSAGES, HOST_MESSAGES, LcdText, SensorReport

pytestmark = pytest.mark.parallel_safe

SPEC = (ROOT / "docs" / "protocol.md").read_text(encoding="utf-8")
ROW = re.compile(r"^\| 0x([0-9A-F]{2}) \| (\w+) \| ([0-9.]+) \|", re.MULTILINE)
VARIABLE = {LcdText: "3..18", SensorReport: "6..22"}


def test_message_tables_match_the_codec() -> None:
    rows = {int(t, 16): (name, size) for t, name, size in ROW.findall(SPEC)}
    table = {**HOST_MESSAGES, **BOARD_MESSAGES}
    assert set(rows) == set(table)
    for type_byte, cls in table.items():
        name, size = rows[type_byte]
        assert name == cls.__name__
        assert size == VARIABLE.get(cls, str(cls.SIZE)), name  # type: ignore[call-overload]


def test_worked_examples_are_golden_vectors() -> None:
    wires = {case["wire"] for case in load_vectors("frames.json")["frames"]}
    examples = re.findall(r"wire\s+((?:[0-9a-f]{2} )+00)", SPEC)
    assert len(examples) >= 4
    for example in examples:
        wire = example.replace(" ", "")
        assert wire in wires or wire.removeprefix("00") in wires, example
