"""What the user is told: the start's wait in words, a result on a real robot that claims no
world, success counted over the reachable stations, and every station numbered in the
trajectory pictures."""

from __future__ import annotations

import io
import struct
import xml.etree.ElementTree as ET
import zlib

import pytest

from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import CourseGeometry, Layout, render_png, render_svg
from aksen_bridge.job import JobResult, ProgressPrinter
from aksen_bridge.link import Report
from aksen_bridge.pilot import Decision, Phase, Progress
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

WAITING = Decision((0, 0), None, None, Phase.WAITING, Progress(0, 5, 0, None, "wait"), "A")


def _report(dips: int, light: int, t: int = 0) -> Report:
    return Report(t, {10: light}, 0, dips, False, False, False, 0, 0.0)


def test_the_wait_at_the_start_is_said_and_said_again_when_it_changes() -> None:
    out = io.StringIO()
    printer = ProgressPrinter(stream=out, wiring=Wiring(), fixed_start="A")
    printer(WAITING, _report(0, 200))  # not armed, dark
    printer(WAITING, _report(0, 201, 20))  # sensor noise: nothing new to say
    printer(WAITING, _report(1 << 3, 199, 40))  # armed
    lines = out.getvalue().splitlines()
    assert lines[0].endswith("waiting, start A (fixed, DIP 0 not read)")
    assert "waiting for DIP 3 (arm) on and the start lamp, or DIP 2 on to start without the " \
        "lamp; now DIP 3 (arm) off, lamp not seen (light sensor 200)" in lines[1]  # fmt: skip
    assert "now DIP 3 (arm) on, lamp not seen" in lines[2]
    assert len(lines) == 3


def _result(**changes: object) -> JobResult:
    fields: dict[str, object] = dict(
        success=True, delivered=[2], missed=[], unreachable=[], collisions=[], sim_time_s=50.0,
        wall_time_s=51.0, commands_done=9, commands_total=9, commands="FFG", start="A",
        profile="smooth", strategy="fast", board="emulator", board_time_s=49.5,
    )  # fmt: skip
    fields.update(changes)
    return JobResult(**fields)  # type: ignore[arg-type]


def test_a_result_on_a_real_robot_claims_no_simulated_time_and_no_collisions() -> None:
    text = _result(sim_time_s=None, collisions=None, board="/dev/ttyUSB0").summary()
    assert "board time 49.5 s, wall time 51.0 s" in text
    assert "simulated" not in text and "collisions 0" not in text
    assert "collisions 0" in _result().summary() and "simulated time 50.0 s" in _result().summary()


def test_success_counts_the_reachable_stations_and_names_the_unreachable_apart() -> None:
    gone = [{"station": 62, "reason": "cut off from the start by blocked crossings"}]
    text = _result(unreachable=gone).summary()
    assert text.splitlines()[0] == "success: delivered 1 of 1 reachable stations [2]"
    assert "unreachable (not counted): 62: cut off from the start" in text


def _png_pixels(png: bytes) -> tuple[int, int, bytes]:
    pos, chunks = 8, {}
    while pos < len(png):
        (length,) = struct.unpack(">I", png[pos : pos + 4])
        chunks[png[pos + 4 : pos + 8]] = png[pos + 8 : pos + 8 + length]
        pos += 12 + length
    width, height = struct.unpack(">II", chunks[b"IHDR"][:8])
    return width, height, zlib.decompress(chunks[b"IDAT"])


def test_every_station_is_numbered_inside_both_pictures() -> None:
    for name in catalogue.names():
        course = catalogue.course(name, "A")
        geometry = CourseGeometry(course, Layout())
        stations = {cell for cell, symbol in enumerate(course.cells) if symbol == "F"}
        root = ET.fromstring(render_svg(geometry, []))
        width, height = float(root.attrib["width"]), float(root.attrib["height"])
        labels = {}
        for text in root.iter("{http://www.w3.org/2000/svg}text"):
            x, y = float(text.attrib["x"]), float(text.attrib["y"])
            assert 6 <= x <= width - 6 and 6 <= y <= height - 6, (name, text.text, x, y)
            labels[int(text.text or "-1")] = (x, y)
        assert set(labels) == stations, name
        # The PNG draws the same numbers at the same places: wall-blue dots around each one.
        w, h, raw = _png_pixels(render_png(geometry, []))
        assert (w, h) == (round(width), round(height))
        for cell, (x, y) in labels.items():
            box = [
                raw[r * (1 + 3 * w) + 1 + 3 * c : r * (1 + 3 * w) + 4 + 3 * c]
                for r in range(round(y) - 5, round(y) + 5)
                for c in range(round(x) - 3, round(x) + 3)
            ]
            assert bytes((60, 90, 200)) in box, (name, cell)
