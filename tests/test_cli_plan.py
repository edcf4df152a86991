from __future__ import annotations

import json
import subprocess
import sys
import xml.dom.minidom
from pathlib import Path

import pytest
from conftest import SEED_CELLS

from aksen_bridge.cli import main
from aksen_bridge.courses import Course, catalogue, generated_course, start_cell
from aksen_bridge.planner.checker import check_plan

pytestmark = pytest.mark.parallel_safe

KEYS = {"commands", "path", "stations", "unreachable", "expected_time_s", "strategy"}


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("strategy", ["seed", "fast"])
def test_plan_json(capsys: pytest.CaptureFixture[str], strategy: str) -> None:
    code, out, _ = _run(
        ["plan", "--course", "seed", "--start", "A", "--strategy", strategy, "--json"], capsys
    )
    assert code == 0
    data = json.loads(out)
    assert set(data) >= KEYS
    assert data["strategy"] == strategy and data["path"][0] == 64
    assert sorted(data["stations"]) == [2, 14, 56]
    assert {u["station"] for u in data["unreachable"]} == {4, 20, 62}
    assert check_plan(Course.parse(SEED_CELLS, "A"), data["commands"], data["stations"]).ok


def test_plan_human_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["plan", "--course", "seed", "--start", "B"], capsys)
    assert code == 0
    assert "9  x . . x . S x" in out
    assert "commands (" in out and "stations served, in order: " in out
    assert "station 2 unreachable: cut off from the start" in out
    assert "expected time: " in out


def test_plan_from_a_map_with_terminator(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["plan", "--map", SEED_CELLS + "\n", "--start", "68", "--json"], capsys)
    assert code == 0 and json.loads(out)["path"][0] == 68


def test_plan_from_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "c.toml"
    path.write_text('grid = ["xFx", "...", "x.x"]\n')
    code, out, _ = _run(["plan", "--file", str(path), "--start", "A", "--json"], capsys)
    assert code == 0
    assert json.loads(out)["commands"] == "FFGWF"


def test_empty_plan_exits_0_with_the_reason(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["plan", "--course", "sealed", "--start", "A"], capsys)
    assert code == 0
    assert "empty plan: no station is reachable" in out
    code, out, _ = _run(["plan", "--course", "sealed", "--start", "A", "--json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["commands"] == "" and data["reason"].startswith("no station")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--map", "xx", "--start", "A"], "course has 2 cells, expected 70"),
        (
            ["--map", SEED_CELLS.replace("F", "?", 1), "--start", "A"],
            "unknown symbol '?' at cell 2",
        ),
        (["--course", "seed", "--start", "0"], "start cell 0 is blocked"),
        (["--course", "seed", "--start", "Q"], "start 'Q' is neither A, B nor a cell index"),
        (["--course", "nope", "--start", "A"], "no course named 'nope'"),
        (["--course", "generated-x", "--start", "A"], "known: seed, "),
        (["--file", "/nonexistent/c.toml", "--start", "A"], "cannot read course file"),
        (["--course", "seed", "--start", "A", "--config", "/nonexistent.toml"], "cannot read"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    code, out, err = _run(["plan", *argv], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("aksen-bridge plan: error: ")
    assert message in err


def test_bad_config_names_the_setting(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "robot.toml"
    config.write_text("[costs]\nturn_s = -1\n")
    code, _, err = _run(
        ["plan", "--course", "seed", "--start", "A", "--config", str(config)], capsys
    )
    assert code == 2 and "costs.turn_s" in err


def test_config_changes_the_expected_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "robot.json"
    zero = ("turn_s", "approach_s", "turnaround_s", "cross_turn_s", "three_point_s", "claw_s",
            "station_s", "pickup_s", "plan_s")  # fmt: skip
    config.write_text(json.dumps({"costs": {"segment_s": 1, **dict.fromkeys(zero, 0)}}))
    code, out, _ = _run(
        ["plan", "--course", "single", "--start", "A", "--json", "--config", str(config)], capsys
    )
    data = json.loads(out)
    # Every move costs one second except W, which drives backward at turnaround_s = 0.
    moves = len(data["path"]) - 1
    assert code == 0 and data["expected_time_s"] == moves - data["commands"].count("W")


def test_svg_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "route.svg"
    code, _, _ = _run(["plan", "--course", "maze", "--start", "A", "--svg", str(target)], capsys)
    assert code == 0
    doc = xml.dom.minidom.parseString(target.read_text())
    assert len(doc.getElementsByTagName("polyline")) == 1
    assert len(doc.getElementsByTagName("circle")) == 5


def test_courses_lists_the_catalogue(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["courses"], capsys)
    assert code == 0
    assert out.splitlines()[0].startswith("seed ")
    assert "wide" in out and "9x5" in out
    assert out.splitlines()[-1].startswith("generated-N ")


@pytest.mark.parametrize("start", ["A", "B"])
def test_a_generated_course_is_named_as_the_benchmarks_name_it(
    capsys: pytest.CaptureFixture[str], start: str
) -> None:
    code, out, _ = _run(["plan", "--course", "generated-5", "--start", start, "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    made = generated_course(5)
    assert data["path"][0] == start_cell(start, made.columns, made.rows)
    course = Course.build(name="g", cells=made.cells, start=start)
    assert check_plan(course, data["commands"], data["stations"]).ok
    assert len(data["stations"]) >= 3  # its border stations, every one of them a target


def test_console_script_runs_in_a_subprocess() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "aksen_bridge.cli",
            "plan",
            "--course",
            "seed",
            "--start",
            "A",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0
    assert set(json.loads(proc.stdout)) >= KEYS
    bad = subprocess.run(
        [sys.executable, "-m", "aksen_bridge.cli", "plan", "--map", "x", "--start", "A"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1


def test_plan_with_a_time_budget(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", "--course", "open", "--start", "B", "--json", "--time-budget"]
    code, out, _ = _run([*argv, "0.2"], capsys)
    assert code == 0
    data = json.loads(out)
    assert check_plan(catalogue.course("open", "B"), data["commands"], data["stations"]).ok
    code, out, err = _run([*argv, "0"], capsys)
    assert code == 2 and not out
    assert "time budget 0.0 s: expected a positive number of seconds" in err
