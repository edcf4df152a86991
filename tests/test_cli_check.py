"""``aksen-bridge check --port DEV`` against real ptys: the emulator and the C stub's host build
answer and are healthy; a silent pty, a pty sending garbage, a port in use, a port without
permission and a missing port are each told apart in one line."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
import tty
from collections.abc import Iterator
from pathlib import Path

import pytest

from aksen_bridge.cli import main
from aksen_bridge.firmware import HostBuildProcess

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def pty() -> Iterator[tuple[int, str]]:
    """A raw pty: (the master fd this test drives, the slave path the check opens)."""
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    try:
        yield master, os.ttyname(slave)
    finally:
        os.close(master)
        os.close(slave)


def _check(port: str, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str, str]:
    code = main(["check", "--port", port, "--seconds", "1.5", *extra])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _verdict(out: str) -> str:
    lines = [line for line in out.splitlines() if line.startswith("verdict")]
    assert len(lines) == 1, out
    return lines[0]


def test_check_against_the_emulator_behind_a_pty(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    link = tmp_path / "board"
    cmd = [sys.executable, "-m", "aksen_bridge.cli", "emulate", "--start", "A",
           "--pty-link", str(link)]  # fmt: skip
    emulator = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, text=True,
                                env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    try:
        deadline = time.monotonic() + 20
        while not link.exists():
            assert emulator.poll() is None and time.monotonic() < deadline, "no emulator pty"
            time.sleep(0.05)
        code, out, err = _check(str(link), capsys)
    finally:
        emulator.send_signal(2)
        emulator.wait(timeout=20)
    assert code == 0, out + err
    assert "protocol v3, boot id 0x" in out
    assert "16 analog" in out and "receive window 32 bytes" in out
    sensors = [line for line in out.splitlines() if line.startswith("sensors")]
    assert sensors and "line L/M/R" in sensors[0] and "claw button released" in sensors[0]
    assert "#" in sensors[0]  # the middle line sensor sits on the start line's tape
    verdict = _verdict(out)
    assert verdict.startswith("verdict   healthy: ") and "0 bad frames" in verdict


def test_check_against_the_c_stub_host_build(capsys: pytest.CaptureFixture[str]) -> None:
    """The C firmware itself (host build, real clock) behind a pty."""
    with HostBuildProcess(boot_id=0xC0DE) as board:
        assert board.port is not None
        board.set_analog([40] * 16)
        code, out, err = _check(board.port, capsys)
    assert code == 0, out + err
    assert "boot id 0xc0de" in out
    assert _verdict(out).startswith("verdict   healthy: ")


def test_a_silent_port_is_nothing_answers(
    pty: tuple[int, str], capsys: pytest.CaptureFixture[str]
) -> None:
    _, port = pty
    code, out, _ = _check(port, capsys)
    assert code == 1
    assert _verdict(out).startswith(f"verdict   nothing answers on {port}")


def test_garbage_is_bytes_but_no_valid_frame(
    pty: tuple[int, str], capsys: pytest.CaptureFixture[str]
) -> None:
    """What a board at another baud rate sends: bytes, delimiters, never a frame (a COBS code
    0x55 wants 84 bytes before the next delimiter and gets 4)."""
    master, port = pty
    done = threading.Event()

    def babble() -> None:
        while not done.is_set():
            os.write(master, b"\x55\xaa\xf0\x0f\x00" * 4)
            time.sleep(0.02)

    talker = threading.Thread(target=babble, daemon=True)
    talker.start()
    try:
        code, out, _ = _check(port, capsys)
    finally:
        done.set()
        talker.join()
    assert code == 1
    verdict = _verdict(out)
    assert "bytes arrive on" in verdict and "but no valid frame" in verdict
    assert "baud rate (this host: 9600)" in verdict


def _one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("aksen-bridge check: error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_a_port_in_use_names_the_program(
    pty: tuple[int, str], capsys: pytest.CaptureFixture[str]
) -> None:
    _, port = pty
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import serial, sys, time; port = serial.Serial(sys.argv[1], exclusive=True); "
         "print('open', flush=True); time.sleep(60)", port],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "open"
        code, _, err = _check(port, capsys)
    finally:
        holder.kill()
        holder.wait()
    _one_line_error(code, err, f"{port} is in use by", f"pid {holder.pid}")


@pytest.mark.skipif(shutil.which("setpriv") is None, reason="needs setpriv (util-linux)")
def test_no_permission_names_the_dialout_group(pty: tuple[int, str]) -> None:
    """As an unprivileged user (root may open anything), on a port only root may open."""
    _, port = pty
    os.chmod(port, 0o600)
    script = "import sys; from aksen_bridge.cli import main; sys.exit(main(sys.argv[1:]))"
    result = subprocess.run(
        ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable,
         "-c", script, "check", "--port", port],
        cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=60,
    )  # fmt: skip
    _one_line_error(result.returncode, result.stderr, "no permission", "'dialout' group")


def test_a_missing_port_and_bad_options_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = str(tmp_path / "ttyUSB9")
    code, _, err = _check(missing, capsys)
    _one_line_error(code, err, f"cannot open {missing}: it does not exist")
    code, _, err = _check(missing, capsys, "--seconds", "0")
    _one_line_error(code, err, "--seconds must be 0.5..600")
    code, _, err = _check(missing, capsys, "--baud", "-5")
    _one_line_error(code, err, "--baud must be a positive")
