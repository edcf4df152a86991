"""Calibrating the cost model: the fit, the timing of runs and records, the command."""

from __future__ import annotations

import asyncio
import json
import random
from pathlib import Path

import pytest

from aksen_bridge.cli import main
from aksen_bridge.config import ConfigError, RobotConfig, load_config, write_costs
from aksen_bridge.courses import catalogue
from aksen_bridge.job import run_on_emulator
from aksen_bridge.job.calibrate import (
    CalibrationError,
    TimedRun,
    calibrate,
    measure_run,
    timed_from_record,
)
from aksen_bridge.link import Report
from aksen_bridge.pilot import Decision
from aksen_bridge.planner import COST_TERMS, CostModel, command_terms, plan
from aksen_bridge.planner.fit import fit_costs

pytestmark = pytest.mark.parallel_safe

KNOWN = CostModel(
    segment_s=1.3, turn_s=0.9, approach_s=0.2, turnaround_s=2.1, cross_turn_s=1.4,
    three_point_s=0.6, claw_s=0.8, station_s=0.4, pickup_s=0.15, plan_s=-0.4,
)  # fmt: skip


def _synthetic(costs: CostModel, rng: random.Random) -> tuple[list[tuple[float, ...]], list[float]]:
    """Every catalogue plan, planned under varied costs so the plans differ, timed by ``costs``
    with a little noise per command."""
    terms: list[tuple[float, ...]] = []
    seconds: list[float] = []
    values = [getattr(costs, t) for t in COST_TERMS]
    for name in catalogue.names():
        for start in "AB":
            for strategy in ("fast", "seed"):
                course = catalogue.course(name, start)
                made = plan(course, strategy, CostModel(turn_s=rng.uniform(0, 3)))
                for row in command_terms(made.commands):
                    terms.append(row)
                    seconds.append(sum(c * v for c, v in zip(row, values, strict=True)))
    return terms, [s + rng.gauss(0, 0.02) for s in seconds]


def test_the_fit_recovers_known_costs_from_synthetic_timings() -> None:
    terms, seconds = _synthetic(KNOWN, random.Random(1))
    fitted = fit_costs(terms, seconds, CostModel())
    for term in COST_TERMS:
        assert getattr(fitted, term) == pytest.approx(getattr(KNOWN, term), abs=0.02), term


def test_the_fit_keeps_what_no_command_shows_and_never_goes_negative() -> None:
    terms, seconds = _synthetic(KNOWN.model_copy(update={"approach_s": 0.0}), random.Random(2))
    unused = COST_TERMS.index("cross_turn_s")
    kept = [(r, s) for r, s in zip(terms, seconds, strict=True) if not r[unused]]
    base = CostModel(cross_turn_s=7.5)
    fitted = fit_costs([r for r, _ in kept], [s for _, s in kept], base)
    assert fitted.cross_turn_s == 7.5  # no L/R after W in the data: the old figure stays
    assert fitted.approach_s >= 0  # noise around zero may not make it negative
    with pytest.raises(ValueError, match="no measured commands"):
        fit_costs([], [], base)


def test_a_turnaround_is_fitted_with_the_command_after_it() -> None:
    # Brisk's way: a W before a quarter turn backs out (short), before F it spins round (long),
    # and a turn from a standstill leaves part of its time to the follow after it. Per
    # command no figure can say so; fitted in pairs, every run's total comes out right.
    runs = []
    for name in catalogue.names():
        for start in "AB":
            for strategy in ("fast", "seed"):
                commands = plan(catalogue.course(name, start), strategy).commands
                seconds = [1.5 if c in "FLR" else 0.1 if c == "G" else 0.0 for c in commands]
                for i, c in enumerate(commands[:-1]):
                    if c == "W":
                        seconds[i] = 2.1 if commands[i + 1] == "F" else 1.2
                    elif c in "LR" and (i == 0 or commands[i - 1] == "G"):
                        seconds[i], seconds[i + 1] = 2.0, 1.7
                if commands:
                    runs.append(TimedRun(f"{name} {start} {strategy}", commands, tuple(seconds)))
    fitted = calibrate(runs, CostModel()).costs
    assert fitted.three_point_s - fitted.cross_turn_s == pytest.approx(0.9, abs=0.01)
    assert max(abs(run.error(fitted)) for run in runs) < 0.002


def test_the_costs_go_into_a_config_and_the_rest_stays(tmp_path: Path) -> None:
    toml = tmp_path / "robot.toml"
    toml.write_text('report_period_ms = 25\n\n[costs]\nturn_s = 9.0\n\n[pilot]\nprofile = "seed"\n')
    write_costs(toml, KNOWN)
    config = load_config(toml)
    assert config.costs == KNOWN and config.report_period_ms == 25
    assert config.pilot.profile.value == "seed"
    as_json = tmp_path / "robot.json"
    as_json.write_text('{"report_period_ms": 30}')
    write_costs(as_json, KNOWN)
    assert load_config(as_json).costs == KNOWN and load_config(as_json).report_period_ms == 30
    with pytest.raises(ConfigError, match="cannot write"):
        write_costs(tmp_path / "no" / "such.toml", KNOWN)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short lockstep delivery (seed-job from B, one station) with its run record."""
    path = tmp_path_factory.mktemp("calibrate") / "run.jsonl"
    course = catalogue.course("seed-job", "B")
    asyncio.run(run_on_emulator(course, lockstep=True, record=path))
    return path


@pytest.mark.slow
def test_a_record_is_timed_like_the_drive_itself(recorded: Path) -> None:
    course = catalogue.course("seed-job", "B")
    drive = asyncio.run(measure_run(course, config=RobotConfig(), profile="brisk", strategy="fast"))
    record = timed_from_record(recorded)
    assert record.commands == drive.commands
    # The LCD line of a command goes out at most one LCD slot (0.2 s) after the command starts.
    for measured, seen in zip(drive.seconds, record.seconds, strict=True):
        assert seen == pytest.approx(measured, abs=0.25)
    assert record.drive_s == pytest.approx(drive.drive_s, abs=0.25)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "start"), [("single", "A"), ("seed-job", "B")])
def test_the_default_costs_predict_the_default_pilot(name: str, start: str) -> None:
    course = catalogue.course(name, start)
    config = RobotConfig()
    run = asyncio.run(
        measure_run(course, config=config, profile=config.pilot.profile.value, strategy="fast")
    )
    # Calibrated to within 1 % on these (docs/planner.md); 10 % leaves room for a changed pilot.
    assert abs(run.error(config.costs)) < 0.10


@pytest.mark.slow
def test_calibrate_costs_from_a_record_writes_the_config(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "robot.toml"
    code = main(["calibrate-costs", "--record", str(recorded), "--write", str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["runs"][0]["source"] == str(recorded)
    assert abs(data["worst_error_pct"]) < 5
    assert load_config(out).costs == CostModel(**data["costs"])


def test_calibrate_costs_refuses_what_it_cannot_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"type": "header", "version": 1}\nnot json\n')
    assert main(["calibrate-costs", "--record", str(bad)]) == 2
    assert "bad.jsonl:2: not a JSON line" in capsys.readouterr().err
    empty = tmp_path / "empty.jsonl"
    empty.write_text('{"type": "header", "version": 1}\n')
    with pytest.raises(CalibrationError, match="no 'Cmd i/n' line"):
        timed_from_record(empty)
    assert main(["calibrate-costs", "--courses", "nowhere"]) == 2
    assert "no course named 'nowhere'" in capsys.readouterr().err
    for seeds in ("0", "-1", "two"):
        with pytest.raises(SystemExit) as refused:
            main(["calibrate-costs", "--courses", "single", "--seeds", seeds])
        assert refused.value.code == 2
        assert "--seeds" in capsys.readouterr().err


@pytest.mark.slow
def test_a_record_with_the_pilots_decisions_is_timed_by_them(tmp_path: Path) -> None:
    # The host's side of a record: one decision line per report, with its board time.
    course = catalogue.course("seed-job", "B")
    path = tmp_path / "host.jsonl"
    lines = ['{"type": "header", "version": 2}']

    def note(decision: Decision, report: Report) -> None:
        p = decision.progress
        fields = {
            "type": "decision",
            "t": 0,
            "board_ms": report.board_time_ms,
            "total": p.total,
            "phase": decision.phase.value,
            "index": p.index,
            "command": p.command,
        }
        lines.append(json.dumps(fields))

    asyncio.run(run_on_emulator(course, lockstep=True, on_progress=note))
    path.write_text("\n".join(lines) + "\n")
    drive = asyncio.run(measure_run(course, config=RobotConfig(), profile="brisk", strategy="fast"))
    record = timed_from_record(path)
    assert record.commands == drive.commands and record.seconds == drive.seconds


@pytest.mark.slow
def test_generated_courses_fit_the_turn_from_a_standstill(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """No delivering catalogue course turns out of the depot from a standstill (a pickup, then
    L or R), so a fit to the catalogue keeps what it was given for ``start_turn_s``; generated
    course 8 does, and measures it."""
    config = tmp_path / "robot.toml"
    write_costs(config, RobotConfig().costs.model_copy(update={"start_turn_s": 5.0}))
    fits = {}
    for courses in ("single", "single,generated-8"):
        argv = ["calibrate-costs", "--courses", courses, "--config", str(config), "--json"]
        assert main(argv) == 0
        fits[courses] = json.loads(capsys.readouterr().out)
    assert fits["single"]["costs"]["start_turn_s"] == 5.0
    fitted = fits["single,generated-8"]
    assert 0.1 < fitted["costs"]["start_turn_s"] < 2.0
    assert any(r["source"].startswith("generated-8 from A") for r in fitted["runs"])
    assert abs(fitted["worst_error_pct"]) < 5
    assert main(["calibrate-costs", "--courses", "generated-x"]) == 2
    assert "no course named 'generated-x'" in capsys.readouterr().err
