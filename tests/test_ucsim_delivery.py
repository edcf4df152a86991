"""The C stub's builds as working boards, with the emulator's default sensor noise: a whole
delivery of a short course on the uCsim build (the 8051 code in s51, real time) behind a pty from
another process and through ``run --board ucsim``, and on the host build (lockstep). Also what
made the uCsim board fail before: a world writing noisy sensors every tick (the handshake went
unanswered, the input FIFO overflowed) and s51's clock running ahead of the wall clock (85
reports/s where the period allowed 50). Needs gcc, sdcc and s51 (CI installs them)."""

from __future__ import annotations

import asyncio
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest
from firmware_support import Talk

from aksen_bridge.cli import main
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import NoiseLevels
from aksen_bridge.firmware import UcsimProcess, build
from aksen_bridge.job import run_on_board, run_on_emulator
from aksen_bridge.protocol import (
    ConfigureReports,
    Direction,
    FrameDecoder,
    Identify,
    SensorReport,
)

ROOT = Path(__file__).resolve().parent.parent
# s51 runs at 0.3x to 1.2x real time, by the machine: its deliveries take one station from B, about
# 8 s of world time (forward, right, grab, turn round, left); the host build drives a longer one.
COURSE, START, STATION = "seed-job", "B", 62
HOST_COURSE, HOST_START, HOST_STATION = "single", "A", 3  # 23 commands, about 36 s of world time


def _delivered(result: dict[str, object], *, world: bool = True, station: int = STATION) -> None:
    assert result["success"], result.get("failure")
    assert result["delivered"] == [station]
    # A job on a port knows no world (collisions None); the emulator's own output says the rest.
    assert result["collisions"] == ([] if world else None)


def test_the_default_scenario_has_sensor_noise() -> None:
    """The deliveries below run with the default noise, not a quiet world."""
    noise = NoiseLevels()
    assert noise.sensor_sd > 0 and noise.wheel_sd > 0


@pytest.mark.needs_sdcc
@pytest.mark.needs_ucsim
def test_noisy_inputs_every_ms_leave_the_handshake_answered() -> None:
    """A world changing all 16 channels every ms: the launcher coalesces, the firmware reads a
    bounded number of records per look, the FIFO never fills, the handshake is answered."""
    build("ucsim")
    rng = random.Random(7)
    with UcsimProcess() as board:

        def read(timeout: float) -> bytes:
            deadline = time.monotonic() + timeout
            out = bytearray()
            while time.monotonic() < deadline and not out:
                board.update_inputs([rng.randrange(256) for _ in range(16)], 0, 0b0100)
                out += board.read(0.001)
            return bytes(out)

        talk = Talk(board.write, read)
        talk.expect(lambda m: isinstance(m, Identify), 6.0)
        talk.handshake()
        talk.expect(lambda m: isinstance(m, Identify), 3.0)
        seq = talk.send(ConfigureReports(20, (0, 2, 4)))
        reports = [talk.expect(lambda m: isinstance(m, SensorReport), 3.0) for _ in range(5)]
        assert seq and all(isinstance(r, SensorReport) for r in reports)
        assert board.running


@pytest.mark.needs_sdcc
@pytest.mark.needs_ucsim
def test_the_ucsim_board_keeps_to_the_wall_clock() -> None:
    """Reports every 10 ms of 11 channels, as many as the UART carries: s51 left to itself sent
    them at its own, faster clock (85 reports/s where the period allowed 50). Held to the wall
    clock, the board's clock never runs ahead of it, so what it sends per wall second is at
    most what it sends per second of its own time (generous bound: 5 %, and 100 ms). On a slow
    machine s51 runs behind the wall clock (seen: 1.4 s of board time in 3 s, while the suite ran
    on the other core), so liveness is counted per second of the board's own time."""
    build("ucsim")
    with UcsimProcess() as board:
        talk = Talk(board.write, board.read)
        talk.expect(lambda m: isinstance(m, Identify), 6.0)
        talk.handshake()
        talk.expect(lambda m: isinstance(m, Identify), 3.0)
        talk.send(ConfigureReports(10, tuple(range(11))))
        board.read(0.3)
        decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        started = time.monotonic()
        received = bytearray()
        while time.monotonic() - started < 3.0:
            received += board.read(0.05)
        wall = time.monotonic() - started
    reports = [m for m in decoder.feed(bytes(received)) if isinstance(m, SensorReport)]
    assert len(reports) >= 2, f"{len(reports)} reports in {wall:.2f} s"
    span = (reports[-1].time_ms - reports[0].time_ms) % 65536 / 1000.0
    # It did report, and was not held back by a stall: its clock ran, and its UART (a 22-byte
    # frame at 9600 baud, about 43 a second) stayed busy for most of the board's time.
    assert span >= 0.5, f"board clock {span:.2f} s in {wall:.2f} s of wall time"
    assert len(reports) >= 30 * span, f"{len(reports)} reports in {span:.2f} s of board time"
    assert span <= wall * 1.05 + 0.1, f"board clock {span:.2f} s in {wall:.2f} s of wall time"


def _emulate(link: Path, board: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "aksen_bridge.cli", "emulate", "--board", board,
           "--course", COURSE, "--start", START, "--pty-link", str(link)]  # fmt: skip
    process = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    deadline = time.monotonic() + 30
    while not link.exists():
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f"the emulator did not open its pty: {process.communicate()}")
        time.sleep(0.05)
    return process


@pytest.mark.slow
@pytest.mark.needs_sdcc
@pytest.mark.needs_ucsim
def test_ucsim_board_behind_a_pty_delivers_a_short_course(tmp_path: Path) -> None:
    """``emulate --board ucsim`` in its own process, the job on its pty as on a robot's port."""
    build("ucsim")
    link = tmp_path / "board"
    emulator = _emulate(link, "ucsim")
    try:
        course = catalogue.course(COURSE, START)
        result = asyncio.run(
            run_on_board(str(link), course, start=START, progress=False, time_limit_ms=150_000)
        )
    finally:
        emulator.send_signal(2)  # SIGINT: the emulator ends cleanly and prints its events
        out, err = emulator.communicate(timeout=30)
    assert result.to_dict()["success"], (result.to_dict().get("failure"), out, err)
    _delivered(result.to_dict(), world=False)
    # One connection, no reset: a slow s51 may answer the first IdentifyRequest after its 0.1 s
    # retry (handshakes 2, seen under the suite's load), never lose the link on the way.
    link = result.to_dict()["link"]
    assert (link["reconnects"], link["resets"]) == (0, 0), link
    assert link["handshakes"] <= 3, link
    assert f"delivery  {STATION} " in out, out + err
    assert "collision" not in out, out


@pytest.mark.slow
@pytest.mark.needs_sdcc
@pytest.mark.needs_ucsim
def test_run_board_ucsim_delivers_a_short_course(capsys: pytest.CaptureFixture[str]) -> None:
    """``run --board ucsim``: the uCsim build in the world, the job in this process."""
    build("ucsim")
    code = main(["run", "--course", COURSE, "--start", START, "--board", "ucsim", "--json",
                 "--quiet"])  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert code == 0, (result.get("failure"), result.get("link"))
    _delivered(result)
    assert result["board"].startswith("emulator (real time")


@pytest.mark.slow
def test_c_host_board_delivers_a_short_course() -> None:
    """The host build in lockstep, with noise: the same delivery, and the C board never
    diverged from protocol v2's reference."""
    course = catalogue.course(HOST_COURSE, HOST_START)
    result, emulator = asyncio.run(run_on_emulator(course, lockstep=True, board="c-host", seed=3))
    _delivered(result.to_dict(), station=HOST_STATION)
    assert emulator.result is not None
    assert emulator.result.summary["board"] == "HostBuildEmulatedBoard"
    assert emulator.result.summary["divergences"] == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--board", "ucsim", "--lockstep"], "--board ucsim runs on the simulator's own clock"),
        (["--board", "c-host", "--port", "/dev/null"], "--board need the emulator, not --port"),
    ],
)
def test_run_board_refusals_are_one_line(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["run", "--course", COURSE, "--start", "A", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1, err
