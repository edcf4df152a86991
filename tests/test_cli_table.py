"""``aksen-bridge calibrate`` and ``aksen-bridge drive`` as a person uses them: the command in
a child process on a real pty (its terminal), keys typed on that pty, against the emulated
board behind another pty (in this process, so the test sets the scene and reads the motors
the board applied from its audit)."""

from __future__ import annotations

import asyncio
import json
import os
import re
import signal
import subprocess
import termios
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path

import pytest
from service_support import ServeProcess
from table_support import Terminal

from aksen_bridge.cli import main
from aksen_bridge.config import load_config
from aksen_bridge.emulator import AppliedSetMotors, Scenario, World
from aksen_bridge.table._config_file import write_wiring
from aksen_bridge.table.calibrate import CalibrationSettings, calibrate
from aksen_bridge.testing import EmulatorThread, place_row_over, set_lamp

TTL_MS = 500  # well above a loaded machine's hiccups between two key presses


def _applied(emu: EmulatorThread) -> list[AppliedSetMotors]:
    return list(emu.emulator.machine.audit.set_motors)


def _wait_for(check: Callable[[], bool], timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        assert time.monotonic() < deadline, "it did not happen in time"
        time.sleep(0.02)


def _spawn_calibrate(
    term: Terminal, emu: EmulatorThread, config: Path, samples: int
) -> subprocess.Popen[bytes]:
    return term.spawn(
        "calibrate", "--port", emu.port.path, "--config", str(config), "--samples", str(samples)
    )


def _stopped_last(emu: EmulatorThread) -> None:
    """The last SetMotors the board applied stopped both motors (no watchdog needed)."""
    last = _applied(emu)[-1]
    assert (last.left, last.right) == (0, 0)


@pytest.mark.slow
def test_drive_moves_while_keys_come_stops_within_the_ttl_and_restores_the_terminal() -> None:
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu, Terminal() as term:
        before = termios.tcgetattr(term.slave)
        proc = term.spawn("drive", "--port", emu.port.path, "--ttl-ms", str(TTL_MS))
        term.expect("q: quit")
        line = term.expect("DIP 0-3")  # the live line, decoded by the wiring
        assert "line L/M/R" in line and "#" in line  # the middle sensor sits on the start line
        assert not termios.tcgetattr(term.slave)[3] & (termios.ICANON | termios.ECHO)
        start_y = emu.emulator.world.robot.y
        # Held Up: a press every 0.1 s for three TTLs; each refreshes the hold.
        for _ in range(15):
            term.type(b"\x1b[A")
            last_press = time.monotonic()
            time.sleep(0.1)
        _wait_for(lambda: any((a.left, a.right) == (0, 0) for a in _applied(emu)[1:]))
        applied = [(a.left, a.right) for a in _applied(emu)]
        first, last = applied.index((5, 5)), len(applied) - 1 - applied[::-1].index((5, 5))
        assert set(applied[first : last + 1]) == {(5, 5)}, "the hold let go while keys came"
        stop = next(a for a in _applied(emu)[last + 1 :] if (a.left, a.right) == (0, 0))
        # Letting go: the stop comes a TTL after the last press, not before (generous above).
        released_ms = emu.emulator.world_ms(last_press)
        assert released_ms + TTL_MS - 50 <= stop.applied_ms <= released_ms + TTL_MS + 3000
        assert emu.emulator.world.robot.y > start_y + 0.02  # it drove forward
        term.type(b"q")
        assert proc.wait(10) == 0, term.text
        assert termios.tcgetattr(term.slave) == before  # the terminal as it was
        assert emu.emulator.world.robot.pwm_left == emu.emulator.world.robot.pwm_right == 0


@pytest.mark.slow
def test_drive_latches_the_e_stop_on_x_says_how_to_release_it_and_drives_after_r() -> None:
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu, Terminal() as term:
        proc = term.spawn("drive", "--port", emu.port.path, "--ttl-ms", str(TTL_MS))
        term.expect("x: e-stop; r: release it")
        term.expect("DIP 0-3")
        term.type(b"x")
        _wait_for(lambda: bool(emu.emulator.machine.audit.estop_latency_ms))
        term.expect("E-STOP HOLD (r releases it)")
        applied = len(_applied(emu))
        start_y = emu.emulator.world.robot.y
        for _ in range(5):  # the keys ask, the hold refuses: nothing reaches the wheels
            term.type(b"\x1b[A")
            time.sleep(0.1)
        assert all((a.left, a.right) == (0, 0) for a in _applied(emu)[applied:])
        assert emu.emulator.world.robot.y == pytest.approx(start_y, abs=1e-3)
        term.type(b"r")
        _wait_for(lambda: not emu.emulator.machine.board.end.estop)
        for _ in range(5):
            term.type(b"\x1b[A")
            time.sleep(0.1)
        _wait_for(lambda: (5, 5) in [(a.left, a.right) for a in _applied(emu)[applied:]])
        term.type(b"q")
        assert proc.wait(10) == 0, term.text


@pytest.mark.slow
def test_calibrate_through_a_pty_writes_what_run_reads(tmp_path: Path) -> None:
    config = tmp_path / "robot.toml"
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu, Terminal() as term:
        proc = _spawn_calibrate(term, emu, config, samples=10)

        def step(name: str, scene: Callable[[World], object]) -> str:
            term.expect(name)
            term.expect("press Enter")
            emu.in_world(scene)
            term.type(b"\n")
            term.expect("sampled", 10)
            return term.expect("\n", 10)

        white = step("WHITE", lambda w: place_row_over(w, "white"))
        black = step("BLACK", lambda w: place_row_over(w, "black"))
        found = term.expect("below it")
        step("LAMP OFF", lambda w: (place_row_over(w, "white"), set_lamp(w, False)))
        step("LAMP ON", lambda w: set_lamp(w, True))
        lamp = term.expect("margin")
        for wheel, pulse in (("LEFT", (5, 0)), ("RIGHT", (0, 5))):
            term.expect(f"MOTOR {wheel}")
            term.expect("press Enter")
            term.type(b"\n")
            term.expect("did the")
            assert pulse in [(a.left, a.right) for a in _applied(emu)]
            term.type(b"y\n")
        written = term.expect("use it")
        assert proc.wait(10) == 0, term.text
    threshold = int(re.findall(r"black threshold (\d+)", found)[0])
    white_max = max(int(hi) for hi in re.findall(r"\d+\.\.(\d+)", white))
    black_min = min(int(lo) for lo in re.findall(r"(\d+)\.\.\d+", black))
    assert white_max < threshold < black_min
    assert "light threshold" in lamp and "the lamp is on below it" in lamp
    # The wheels turned one at a time and were stopped after each pulse.
    moves = [(a.left, a.right) for a in _applied(emu)]
    assert moves[-1] == (0, 0)
    assert moves.index((0, 5)) > moves.index((5, 0))
    assert (0, 0) in moves[moves.index((5, 0)) : moves.index((0, 5))]
    wiring = load_config(config).wiring
    assert wiring.black_threshold == threshold and str(config) in written
    assert wiring.lamp_reads_low and 10 < wiring.light_threshold < 40
    assert 0 < wiring.counter_hysteresis < threshold - white_max
    # run reads the file: the calibrated robot delivers; the same file made blind does not.
    args = ["run", "--lockstep", "--course", "single", "--start", "A", "--quiet"]
    assert main([*args, "--config", str(config)]) == 0
    config.write_text(config.read_text().replace(f"= {threshold}", "= 254"))
    assert load_config(config).wiring.black_threshold == 254
    assert main([*args, "--config", str(config)]) == 1


@pytest.mark.slow
def test_ctrl_c_while_driving_stops_the_motors_and_restores_the_terminal() -> None:
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu, Terminal() as term:
        before = termios.tcgetattr(term.slave)
        proc = term.spawn("drive", "--port", emu.port.path, "--ttl-ms", "1000")
        term.expect("DIP 0-3")
        for _ in range(3):
            term.type(b"\x1b[A")
            time.sleep(0.1)
        _wait_for(lambda: (5, 5) in [(a.left, a.right) for a in _applied(emu)])
        proc.send_signal(signal.SIGINT)  # well within the 1 s TTL: the session stops them
        assert proc.wait(10) == 128 + signal.SIGINT
        assert termios.tcgetattr(term.slave) == before
        _wait_for(lambda: emu.emulator.world.robot.pwm_left == 0, timeout=0.8)
        _stopped_last(emu)


@pytest.mark.slow
def test_ctrl_c_during_a_wheel_pulse_stops_it_and_writes_nothing(tmp_path: Path) -> None:
    config = tmp_path / "robot.toml"
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu, Terminal() as term:
        proc = _spawn_calibrate(term, emu, config, samples=5)
        scenes: list[Callable[[World], object]] = [
            lambda w: place_row_over(w, "white"),
            lambda w: place_row_over(w, "black"),
            lambda w: (place_row_over(w, "white"), set_lamp(w, False)),
            lambda w: set_lamp(w, True),
            lambda w: None,  # MOTOR LEFT
        ]
        for scene in scenes:
            term.expect("press Enter")
            emu.in_world(scene)
            term.type(b"\n")
        _wait_for(lambda: (5, 0) in [(a.left, a.right) for a in _applied(emu)])
        proc.send_signal(signal.SIGINT)  # in the middle of the 0.6 s pulse
        assert proc.wait(10) == 128 + signal.SIGINT, term.text
        _stopped_last(emu)
    assert not config.exists()


@pytest.mark.slow
def test_calibrate_yes_refuses_samples_that_overlap_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Nobody moves the robot between the steps: white and black are the same floor."""
    config = tmp_path / "robot.toml"
    with EmulatorThread(Scenario(clock="realtime")) as emu:
        emu.in_world(lambda w: place_row_over(w, "white"))
        code = main(["calibrate", "--port", emu.port.path, "--config", str(config), "--yes",
                     "--samples", "5"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 1, out
    assert "no black threshold separates white and black" in out
    assert re.search(r"an overlap of \d+ counts \(margin -\d+\)", out)
    assert "nothing written" in out and not config.exists()
    assert {(a.left, a.right) for a in _applied(emu)} <= {(0, 0)}  # nothing moved


def _one_line(err: str, command: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"aksen-bridge {command}: error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_drive_refuses_a_stdin_that_is_no_terminal(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    with open(os.devnull) as devnull:
        monkeypatch.setattr("sys.stdin", devnull)
        code = main(["drive", "--port", str(tmp_path / "ttyUSB9")])
    assert code == 2
    _one_line(capsys.readouterr().err, "drive", "stdin is not a terminal")


def test_calibrate_refuses_bad_options_and_a_missing_port(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    port = str(tmp_path / "ttyUSB9")
    cases = [
        (["--samples", "1"], "--samples must be 5..500"),
        (["--config", str(tmp_path / "no" / "robot.toml")], "does not exist"),
        ([], f"cannot open {port}: it does not exist"),
    ]
    for extra, needle in cases:
        assert main(["calibrate", "--port", port, "--config", str(tmp_path / "r.toml"),
                     *extra]) == 2  # fmt: skip
        _one_line(capsys.readouterr().err, "calibrate", needle)
    bad = tmp_path / "bad.toml"
    bad.write_text("[wiring]\nblack_treshold = 120\n")
    assert main(["calibrate", "--port", port, "--config", str(bad)]) == 2
    _one_line(capsys.readouterr().err, "calibrate", "wiring.black_treshold")


@pytest.mark.slow
def test_no_board_on_the_port_is_one_line_and_nothing_moves(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A silent pty: both commands say nothing answers, exit 2, and write no file."""
    master, slave = os.openpty()
    try:
        port = os.ttyname(slave)
        config = tmp_path / "robot.toml"
        assert main(["calibrate", "--port", port, "--config", str(config), "--yes"]) == 2
        _one_line(capsys.readouterr().err, "calibrate", f"nothing answers on {port}")
        assert not config.exists()
        with Terminal() as term:
            proc = term.spawn("drive", "--port", port)
            assert proc.wait(20) == 2
            term.expect("aksen-bridge drive: error: --port: nothing answers on")
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.slow
def test_serve_and_check_read_the_calibrated_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The values calibrate writes, as the service shows them and as check reads the wiring."""
    config = tmp_path / "robot.toml"
    write_wiring(config, {"black_threshold": 231, "light_threshold": 23}, ["calibrated"])
    serve = ServeProcess("--lockstep", "--config", str(config), "--db", str(tmp_path / "db"),
                         "--token-file", str(tmp_path / "token"))  # fmt: skip
    try:
        url = serve.wait_serving()
        deadline = time.monotonic() + 20
        while True:
            with urllib.request.urlopen(f"{url}/api/v1/robot", timeout=5) as answer:
                sensors = json.load(answer)["sensors"]
            if sensors is not None or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        assert sensors["thresholds"] == {"black": 231, "light": 23}
    finally:
        serve.kill()
    # check marks a reading black by the file's threshold: the tape (about 220) is not, now.
    with EmulatorThread(Scenario(clock="realtime")) as emu:
        main(["check", "--port", emu.port.path, "--seconds", "1.2", "--config", str(config)])
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("sensors"))
    assert "#" not in line.split("cross")[0], line


@pytest.mark.slow
def test_calibrate_swaps_the_motor_ports_when_each_pulse_turned_the_other_wheel(
    tmp_path: Path,
) -> None:
    """The plugs sit the other way round from the wiring (motor_left on port 1): the person
    answers what the emulated robot's wheels really did, and the file gets the ports right."""
    config = tmp_path / "robot.toml"
    write_wiring(config, {"motor_left": 1, "motor_right": 0}, [])
    said: list[str] = []
    with EmulatorThread(Scenario(clock="realtime", lamp_on_ms=None)) as emu:
        scenes: dict[str, Callable[[World], object]] = {
            "WHITE": lambda w: place_row_over(w, "white"),
            "BLACK": lambda w: place_row_over(w, "black"),
            "LAMP OFF": lambda w: (place_row_over(w, "white"), set_lamp(w, False)),
            "LAMP ON": lambda w: set_lamp(w, True),
        }
        pulsed: list[str] = []

        async def ask(question: str) -> str:
            for name, scene in scenes.items():
                if question.startswith(f"step      {name}:"):
                    emu.in_world(scene)
            if "did the" not in question:
                return ""
            # The wheel the emulated robot turned: port 0 drives its left wheel.
            last = next(a for a in reversed(_applied(emu)) if (a.left, a.right) != (0, 0))
            turned = "left" if last.left else "right"
            asked = question.split("did the ")[1].split()[0]
            pulsed.append(turned)
            return "y" if asked == turned else "n"

        loaded = load_config(config)
        settings = CalibrationSettings(config, samples=5)
        code = asyncio.run(calibrate(emu.port.path, loaded, settings, ask, said.append))
    assert code == 0, "\n".join(said)
    assert pulsed[0] == "right" and pulsed[-1] == "left"  # each pulse turned the other wheel
    wiring = load_config(config).wiring
    assert (wiring.motor_left, wiring.motor_right) == (0, 1)
    assert any("swaps the motor ports" in line for line in said)
    assert "motor_left = 0, motor_right = 1" in next(x for x in said if x.startswith("wrote"))
