"""The run record from the host's side (``run --record``, with ``--port`` too), read back by
``replay`` (the timeline; the pilot replayed offline) and ``picture`` (the drawing)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from aksen_bridge.cli import main
from aksen_bridge.protocol import Direction, FrameDecoder, SensorReport
from aksen_bridge.record import RunRecord

ROOT = Path(__file__).resolve().parent.parent
# One station straight ahead of start A on a 4 x 3 course: FFGWF, about ten seconds of driving.
TINY = ["--map", "xFxxx..xx..x", "--columns", "4", "--rows", "3", "--start", "A"]
SVG = "{http://www.w3.org/2000/svg}"


def _lines(path: Path, kind: str) -> list[dict[str, object]]:
    return list(RunRecord(path).of(kind))


def _replay(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def _check_picture(record: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    said = _replay(["picture", str(record), "--out", str(out)], capsys)
    if out.suffix == ".png":
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        return said
    root = ET.fromstring(out.read_text(encoding="utf-8"))
    labels = {el.text for el in root.iter(f"{SVG}text")}
    assert "1" in labels  # the station, by its number
    (trail,) = root.iter(f"{SVG}polyline")
    assert len(trail.attrib["points"].split()) >= 3
    return said


@pytest.fixture(scope="module")
def lockstep_record(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One lockstep run's record, shared: the run is the costly part."""
    record = tmp_path_factory.mktemp("record") / "run.jsonl"
    assert main(["run", *TINY, "--lockstep", "--quiet", "--record", str(record)]) == 0
    return record


def test_a_lockstep_record_holds_both_sides_and_replays_the_same(
    lockstep_record: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = lockstep_record
    capsys.readouterr()
    header = RunRecord(record).header
    assert header["source"] == "emulator" and "scenario" in header
    assert header["run"]["plans"]["A"]["commands"] == "FFGWF"
    assert _lines(record, "state") and _lines(record, "report") and _lines(record, "decision")
    world = [e for e in _lines(record, "event") if "by" not in e]
    pilot = [e for e in _lines(record, "event") if e.get("by") == "host"]
    assert [e["cell"] for e in world if e["kind"] == "delivery"] == [1]
    assert [e["cell"] for e in pilot if e["kind"] == "delivered"] == [1]
    out = _replay(["replay", str(record), "--pilot"], capsys)
    assert "every decision the same" in out
    assert "success: delivered 1 of 1 stations [1]" in out
    said = _check_picture(record, tmp_path / "run.svg", capsys)
    assert "emulator's world" in said


def test_replay_with_another_configuration_shows_where_the_pilot_would_differ(
    lockstep_record: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = lockstep_record
    config = tmp_path / "slow.toml"
    config.write_text("[pilot.brisk]\ncruise_speed = 4\n", encoding="utf-8")
    capsys.readouterr()
    out = _replay(["replay", str(record), "--config", str(config), "--limit", "3"], capsys)
    summary = next(line for line in out.splitlines() if line.startswith("replayed "))
    assert "decisions differ, the first at board time" in summary
    assert "motors" in out and "... and" in out


def test_the_timeline_shows_the_faults_on_the_wire(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = tmp_path / "noisy.jsonl"
    main(["run", *TINY, "--lockstep", "--quiet", "--faults", "corrupt=0.01", "--record",
          str(record)])  # fmt: skip
    capsys.readouterr()
    out = _replay(["replay", str(record)], capsys).splitlines()
    damaged = [line for line in out if "fault: damaged frame" in line]
    assert 0 < len(damaged) <= 20  # the first ten each way; the rest are counted
    (world,) = [line for line in out if "emulator: world time" in line]
    assert "corrupted" in world
    assert any(line.startswith("frames: ") and "damaged" in line for line in out)


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (None, "No such file"),
        ("not json\n", "not a run record"),
        ('{"type":"header","version":99}\n', "a version 99 run record"),
    ],
)
def test_a_file_that_is_no_record_is_one_line(
    content: str | None, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "r.jsonl"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    for argv in (["replay", str(path)], ["picture", str(path), "--out", str(tmp_path / "p.svg")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err


def test_an_emulators_own_record_has_no_pilot_to_replay(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from aksen_bridge.emulator import RunRecorder, Scenario

    path = tmp_path / "board.jsonl"
    RunRecorder(path, Scenario()).close(0, {})
    assert main(["replay", str(path)]) == 0
    assert main(["replay", str(path), "--pilot"]) == 2
    assert "record with `aksen-bridge run --record`" in capsys.readouterr().err


@pytest.mark.slow
def test_a_real_time_run_on_a_port_is_recorded_replayed_and_drawn(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The emulator behind a pty in its own process, the host with ``--port`` as on a robot."""
    link, record = tmp_path / "tty", tmp_path / "robot.jsonl"
    emulate = [sys.executable, "-m", "aksen_bridge.cli", "emulate", *TINY, "--pty-link", str(link),
               "--lamp-ms", "3000"]  # fmt: skip
    board = subprocess.Popen(emulate, cwd=ROOT, stdout=subprocess.DEVNULL,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    try:
        deadline = time.monotonic() + 20
        while not link.exists():
            assert board.poll() is None and time.monotonic() < deadline, "no emulator"
            time.sleep(0.05)
        code = main(["run", "--port", str(link), *TINY, "--record", str(record)])
        done = capsys.readouterr()
    finally:
        board.send_signal(signal.SIGINT)
        board.wait(timeout=20)
    assert code == 0, done.err
    # What the user was told: what the start waits for, and no world the host cannot see.
    assert "waiting for DIP 3 (arm) on and the start lamp, or DIP 2 on" in done.err
    assert "start A (fixed, DIP 0 not read)" in done.err
    assert "board time" in done.out and "simulated" not in done.out
    assert "collisions 0" not in done.out
    # The record: the host's side only, every frame both ways with board time.
    rec = RunRecord(record)
    assert rec.header["source"] == "robot" and "scenario" not in rec.header
    frames = _lines(record, "frame")
    assert {f["dir"] for f in frames} == {"to_board", "to_host"}
    assert all("board_ms" in f for f in frames[len(frames) // 2 :])
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    reports = [
        m for f in frames if f["dir"] == "to_host"
        for m in decoder.feed(bytes.fromhex(str(f["hex"])))
        if isinstance(m, SensorReport)
    ]  # fmt: skip
    assert len(reports) >= len(_lines(record, "report")) > 100
    assert _lines(record, "state") == []
    result = rec.result()
    assert result is not None and result["success"] and result["delivered"] == [1]
    assert result["sim_time_s"] is None and result["collisions"] is None
    assert result["board_time_s"] > 5
    # replay: the timeline and the pilot offline, deciding as it did on the day.
    out = _replay(["replay", str(record), "--pilot"], capsys)
    assert "run record (robot)" in out
    assert "host -> board  ConfigureReports" in out
    assert "pilot: delivered at 1 (G)" in out
    assert "every decision the same" in out
    # picture: the pilot's belief, the crossings it counted.
    said = _check_picture(record, tmp_path / "robot.svg", capsys)
    assert "the pilot's belief" in said
    _check_picture(record, tmp_path / "robot.png", capsys)
    json.dumps(result)  # the result line is plain JSON


@pytest.mark.slow
async def test_a_robot_started_on_a_cell_is_driven_from_it_and_recorded(tmp_path: Path) -> None:
    """run_on_board is `run --port`; the emulator in lockstep behind a pty stands in for the
    robot, placed on cell 6 (no start letter's): that start is honoured, not dropped."""
    from aksen_bridge.courses import Course
    from aksen_bridge.emulator import Scenario, emulate_on_pty, run_virtual_in_thread
    from aksen_bridge.job import JobResult, run_on_board

    course = Course.parse("xFxxx..xx..x", 6, columns=4, rows=3)
    record = tmp_path / "robot.jsonl"

    async def job() -> JobResult:
        async with emulate_on_pty(Scenario(course=course, clock="lockstep"), max_ms=60_000) as emu:
            assert emu.port is not None
            return await run_on_board(emu.port.path, course, record=record, progress=False)

    result = await run_virtual_in_thread(job)
    assert result.success and result.delivered == [1], result.failure
    run = RunRecord(record).run
    assert run is not None and run["start"] == "A" and run["plans"]["A"]["start"] == 6
    assert result.sim_time_s is None and result.collisions is None
