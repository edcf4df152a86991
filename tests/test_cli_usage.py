"""A user's mistakes on the command line: each one line on stderr naming the option, exit
status 2, before anything starts: output files in a missing directory or on a directory, a pty
link that would replace a file or another emulator's link, values out of range, a port with no
board behind it (a pyserial URL), a reader that closes the pipe early."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aksen_bridge.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _one_line(argv: list[str], capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"aksen-bridge {argv[0]}: error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


RUN = ["run", "--course", "single", "--start", "A", "--lockstep", "--quiet"]
EMULATE = ["emulate", "--start", "A"]


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        ([*RUN, "--picture", "{missing}/trip"], ["--picture {missing}/trip.svg", "does not exist"]),
        ([*RUN, "--record", "{missing}/r.jsonl"], ["--record {missing}/r.jsonl", "does not exist"]),
        ([*RUN, "--record", "{dir}"], ["--record {dir}: is a directory"]),
        ([*EMULATE, "--picture", "{missing}/x"], ["--picture", "does not exist"]),
        ([*EMULATE, "--record", "{missing}/x"], ["--record", "does not exist"]),
        ([*EMULATE, "--pty-link", "{missing}/tty"], ["--pty-link", "does not exist"]),
        ([*EMULATE, "--pty-link", "{dir}"], ["--pty-link {dir}: is a directory"]),
        ([*EMULATE, "--pty-link", "{file}"], ["--pty-link {file}: a file is there"]),
        ([*RUN, "--record", "{file}/r.jsonl"], ["--record {file}/r.jsonl:", "is not a directory"]),
        ([*RUN, "--record", "/proc/r.jsonl"], ["--record /proc/r.jsonl: not writable here"]),
        ([*RUN, "--picture", "/proc/trip"], ["--picture /proc/trip.svg: not writable here"]),
        ([*EMULATE, "--pty-link", "/proc/tty-link"], ["--pty-link /proc/tty-link: not writable"]),
        (["picture", "{file}", "--out", "/proc/p.svg"], ["--out /proc/p.svg: not writable"]),
        (["replay", "{file}", "--limit", "-1"], ["--limit must be 0 or more"]),
        (["bench", "--out", "{missing}/b.json"], ["--out {missing}/b.json", "does not exist"]),
        (
            ["run", "--port", "/dev/x", "--picture", "p"],
            ["give --record FILE", "aksen-bridge picture"],
        ),
        (["plan", "--course", "seed"], ["the following arguments are required: --start"]),
        (["run", "--course", "seed", "--bogus"], ["unrecognized arguments: --bogus"]),
        ([*EMULATE, "--baud", "0"], ["--baud 0:", "300"]),
        ([*EMULATE, "--lamp-ms", "-5"], ["--lamp-ms -5:"]),
        (["plan", "--course", "seed", "--start", "A", "--svg", "{dir}"], ["--svg {dir}"]),
    ],
)
def test_bad_paths_and_values_are_one_line(
    argv: list[str], needles: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("keep me", encoding="utf-8")
    names = {"missing": str(tmp_path / "missing"), "dir": str(tmp_path),
             "file": str(tmp_path / "file")}  # fmt: skip
    argv = [a.format(**names) for a in argv]
    try:
        _one_line(argv, capsys, *(n.format(**names) for n in needles))
    except SystemExit as exc:  # argparse's own refusals end the process: one line all the same
        err = capsys.readouterr().err.strip().splitlines()
        assert exc.code == 2 and len(err) == 1 and "error: " in err[0], err
        assert all(n in err[0] for n in needles), err
    assert (tmp_path / "file").read_text(encoding="utf-8") == "keep me"


@pytest.mark.parametrize(
    ("name", "value", "least"),
    [("AKSEN_BENCH_SWEEP", "0", 1), ("AKSEN_BENCH_SWEEP", "ten", 1),
     ("AKSEN_BENCH_CATALOGUE_SEEDS", "-3", 0)],
)  # fmt: skip
def test_a_bad_benchmark_workload_is_refused_before_anything_runs(
    name: str, value: str, least: int, tmp_path: Path,
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    # A sweep of 0 missions ended in a ZeroDivisionError after the other benchmarks' minutes.
    monkeypatch.setenv(name, value)
    out = tmp_path / "b.json"
    argv = ["bench", "--only", "protocol", "--quick", "--out", str(out)]
    _one_line(argv, capsys, f"{name} must be a whole number, {least} or")
    assert not out.exists()


def test_a_second_emulator_on_one_link_is_refused(tmp_path: Path) -> None:
    link = tmp_path / "tty"
    emulate = [sys.executable, "-m", "aksen_bridge.cli", *EMULATE, "--pty-link", str(link)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    first = subprocess.Popen(emulate, cwd=ROOT, stdout=subprocess.DEVNULL, env=env)
    try:
        deadline = time.monotonic() + 20
        while not link.exists():
            assert first.poll() is None and time.monotonic() < deadline, "no first emulator"
            time.sleep(0.05)
        # In its own process: were it not refused, it would run until the timeout.
        second = subprocess.run(emulate, cwd=ROOT, capture_output=True, text=True, env=env,
                                timeout=30)  # fmt: skip
        assert second.returncode == 2, second.stderr
        assert second.stderr.strip().startswith("aksen-bridge emulate: error: --pty-link")
        assert "another emulator is on this link" in second.stderr
        assert len(second.stderr.strip().splitlines()) == 1
    finally:
        first.send_signal(2)
        first.wait(timeout=20)
    assert not link.is_symlink()  # the first removed its link on the way out


def test_a_dangling_link_left_by_an_ended_emulator_is_replaced(tmp_path: Path) -> None:
    from aksen_bridge.usage import check_pty_link

    link = tmp_path / "tty"
    link.symlink_to(tmp_path / "gone")
    check_pty_link(link)  # no error: nothing runs behind it


def test_a_pyserial_url_that_is_not_a_board(capsys: pytest.CaptureFixture[str]) -> None:
    """loop:// echoes the host's own frames: bytes, never a board's frame."""
    _one_line(["run", "--port", "loop://", "--course", "single", "--start", "A"], capsys,
              "--port: bytes arrive on loop://", "no valid frame")  # fmt: skip


@pytest.mark.parametrize("command", ["plan", "replay"])
def test_a_reader_closing_the_pipe_is_no_traceback(command: str, tmp_path: Path) -> None:
    """As ``plan ... | head -1`` when head has gone before the output is written."""
    if command == "plan":
        argv = ["plan", "--course", "seed", "--start", "A"]
    else:
        from aksen_bridge.emulator import RunRecorder, Scenario

        RunRecorder(tmp_path / "r.jsonl", Scenario()).close(0, {})
        argv = ["replay", str(tmp_path / "r.jsonl")]
    reader, writer = os.pipe()
    os.close(reader)  # nobody will read: the first write fails with EPIPE
    script = "import sys; from aksen_bridge.cli import main; sys.exit(main(sys.argv[1:]))"
    result = subprocess.run(
        [sys.executable, "-c", script, *argv],
        cwd=ROOT, stdout=writer, stderr=subprocess.PIPE, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    os.close(writer)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip() == f"aksen-bridge {command}: error: the output pipe closed early"


@pytest.mark.parametrize(("section", "key"), [("wiring", "blak_threshold"), ("link", "baudrte")])
def test_a_typo_in_a_config_section_is_refused(
    section: str, key: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "robot.toml"
    config.write_text(f"[{section}]\n{key} = 150\n", encoding="utf-8")
    _one_line(["plan", "--course", "seed", "--start", "A", "--config", str(config)], capsys,
              f"{section}.{key}", "not permitted")  # fmt: skip
