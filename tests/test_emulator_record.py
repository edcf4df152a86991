"""The run record is written as the run goes and replays; the pictures are valid SVG and PNG."""

from __future__ import annotations

import json
import struct
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

import pytest

from aksen_bridge.emulator import CourseGeometry, Replay, Scenario, render_png, render_svg
from aksen_bridge.emulator.scripted import line_follower
from aksen_bridge.protocol import Direction, FrameDecoder, SensorReport
from aksen_bridge.testing import drive

pytestmark = pytest.mark.parallel_safe


def test_record_is_written_and_replays(tmp_path: Path) -> None:
    path = tmp_path / "run.jsonl"
    result, host, emulator = drive(Scenario(seed=5), line_follower(), 5000, record=path)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert lines[0]["type"] == "header" and lines[-1]["type"] == "end"
    replay = Replay(path)
    assert replay.scenario == Scenario(seed=5)
    states = list(replay.states())
    assert len(states) == result.summary["reports"]
    assert states[0]["x"] == emulator.world.geometry.crossing(64)[0]
    assert [s["t"] for s in states] == sorted(s["t"] for s in states)
    # The frames to the host decode to exactly the reports the host received.
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    decoded = [
        m
        for f in replay.frames()
        if f["dir"] == "to_host"
        for m in decoder.feed(bytes.fromhex(f["hex"]))
    ]
    reports = [m for m in decoded if isinstance(m, SensorReport)]
    assert reports[: len(host.reports)] == host.reports
    assert len(reports) - len(host.reports) <= 1  # the last may follow the host's goodbye
    assert any(f["dir"] == "to_board" for f in replay.frames())
    assert replay.summary() is not None
    assert replay.trajectory()[-1][2] > replay.trajectory()[0][2]  # it drove forward


def test_record_is_flushed_while_running(tmp_path: Path) -> None:
    from aksen_bridge.emulator import RunRecorder

    path = tmp_path / "live.jsonl"
    recorder = RunRecorder(path, Scenario())
    recorder.bytes("to_host", 3, 3, b"\x01\x02\x00\x05")
    assert len(path.read_text().splitlines()) == 2  # header and one frame, before close
    recorder.close(4, {})


def test_pictures_are_valid(tmp_path: Path) -> None:
    scenario = Scenario(seed=5)
    _, _, emulator = drive(scenario, line_follower(), 4000)
    world = emulator.world
    geometry = CourseGeometry(scenario.course, scenario.layout)
    svg = render_svg(geometry, world.trail, world.events)
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg")
    assert any(el.tag.endswith("polyline") for el in root.iter())
    png = render_png(geometry, world.trail, world.events)
    (tmp_path / "trail.png").write_bytes(png)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(png):
        (length,) = struct.unpack(">I", png[pos : pos + 4])
        tag, body = png[pos + 4 : pos + 8], png[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", png[pos + 8 + length : pos + 12 + length])
        assert zlib.crc32(tag + body) == crc
        chunks[tag] = body
        pos += 12 + length
    width, height = struct.unpack(">II", chunks[b"IHDR"][:8])
    assert len(zlib.decompress(chunks[b"IDAT"])) == height * (1 + 3 * width)
    assert b"IEND" in chunks


def test_recorded_events_come_back(tmp_path: Path) -> None:
    from aksen_bridge.emulator.scripted import open_loop

    path = tmp_path / "crash.jsonl"
    result, _, _ = drive(Scenario(seed=2), open_loop([(1000, 8, 8)]), 6000, record=path)
    assert result.collisions  # into the barrier on cell 50
    back = Replay(path).event_objects()
    assert [(e.kind, e.t_ms, e.cell, e.detail) for e in back] == [
        (e.kind, e.t_ms, e.cell, e.detail) for e in result.events
    ]
