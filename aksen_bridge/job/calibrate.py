"""Calibrating the planner's cost model from measured runs: emulated deliveries or run records.

A measured run is its command string and the seconds each command took, from the start of that
command to the start of the next (the last one to the end of the plan). Emulated runs are timed
exactly, on the drive's own progress. A run record, a real robot's or the emulator's, is timed
from the pilot's ``decision`` lines where it has them (the host's side of a record: phase,
command index and board time of every decision), as exactly; a record with the frames alone,
from the pilot's LCD lines ``Cmd i/n X`` and ``Plan done`` on the wire, which are late by up to
one LCD slot (``LCD_ROW_INTERVAL_MS``), so good to that much per command and in their sum.
``fit_costs`` turns many runs into costs.
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

from ..config import RobotConfig
from ..courses import (
    Course,
    CourseError,
    catalogue,
    generated_course,
    generated_name,
    generated_number,
)
from ..link import Report
from ..pilot import Decision, Phase
from ..planner import CostModel, command_terms, command_time, plan
from ..planner.fit import fit_costs
from ..protocol import Direction, FrameDecoder, LcdText, Received
from .job import run_on_emulator

__all__ = [
    "Calibration",
    "CalibrationError",
    "TimedRun",
    "calibrate",
    "calibrate_catalogue",
    "measure_catalogue",
    "measure_run",
    "timed_from_record",
]

_COMMAND_ROW = re.compile(r"^Cmd (\d+)/(\d+) (\S)")


class CalibrationError(ValueError):
    """A run that cannot be timed, or a record that cannot be read; the message says why."""


@dataclass(frozen=True, slots=True)
class TimedRun:
    """One delivery run as measured: ``seconds[i]`` is how long command i took."""

    source: str
    commands: str
    seconds: tuple[float, ...]
    sim_time_s: float | None = None  # the emulator's whole run, lamp wait included

    @property
    def drive_s(self) -> float:
        return sum(self.seconds)

    def error(self, costs: CostModel) -> float:
        """The cost model's relative error on this run's driving time (+: it overestimates)."""
        return command_time(self.commands, costs) / self.drive_s - 1


@dataclass(frozen=True, slots=True)
class Calibration:
    costs: CostModel
    runs: tuple[TimedRun, ...]
    before: CostModel
    checks: list[dict[str, Any]] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)  # runs left out: they did not deliver

    def summary(self) -> str:
        data = self.to_dict()
        lines = [f"{len(self.runs)} runs, {data['commands_measured']} commands measured", ""]
        lines += [f"{k} = {v:g}" for k, v in data["costs"].items()]
        lines += ["", "run: measured s, expected s, error (before the fit)"]
        lines += [
            f"  {r['source']}: {r['drive_s']:.2f}, {r['expected_s']:.2f}, "
            f"{r['error_pct']:+.1f} % ({r['error_before_pct']:+.1f} %)"
            for r in data["runs"]
        ]
        lines.append(f"worst error: {data['worst_error_pct']:.1f} %")
        lines += [f"left out, failed: {why}" for why in self.failed]
        for c in self.checks:
            verdict = "ok" if c["fast_not_slower"] else "SLOWER"
            lines.append(f"fast vs seed, {c['course']}: {c['fast_s']} vs {c['seed_s']} s {verdict}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {
            "costs": self.costs.model_dump(),
            "commands_measured": sum(len(r.commands) for r in self.runs),
            "runs": [
                {
                    "source": r.source,
                    "drive_s": round(r.drive_s, 3),
                    "sim_time_s": r.sim_time_s,
                    "expected_s": round(command_time(r.commands, self.costs), 3),
                    "error_pct": round(100 * r.error(self.costs), 2),
                    "error_before_pct": round(100 * r.error(self.before), 2),
                }
                for r in self.runs
            ],
            "worst_error_pct": round(max(abs(100 * r.error(self.costs)) for r in self.runs), 2),
            "fast_vs_seed": self.checks,
            "failed_runs": self.failed,
        }


def _timed(source: str, commands: str, starts: dict[int, int], end_ms: int | None) -> TimedRun:
    missing = [i for i in range(len(commands)) if i not in starts]
    if end_ms is None or missing:
        what = f"command {missing[0] + 1}'s start" if missing else "the end of the plan"
        raise CalibrationError(f"{source}: the run does not show {what}; only whole runs are timed")
    times = [starts[i] for i in range(len(commands))] + [end_ms]
    seconds = tuple((b - a) / 1000 for a, b in pairwise(times))
    return TimedRun(source, commands, seconds)


async def measure_run(
    course: Course, *, config: RobotConfig, profile: str, strategy: str, seed: int = 0
) -> TimedRun:
    """One lockstep delivery on the emulator, each command timed on the drive's progress."""
    starts: dict[int, int] = {}
    end: list[int] = []

    def note(decision: Decision, report: Report) -> None:
        if decision.phase is Phase.DRIVING:
            starts.setdefault(decision.progress.index, report.board_time_ms)
        elif decision.phase is Phase.DONE and not end:
            end.append(report.board_time_ms)

    result, _ = await run_on_emulator(
        course,
        config=config,
        profile=profile,
        strategy=strategy,
        seed=seed,
        lockstep=True,
        on_progress=note,
    )
    source = f"{course.name} from {_letter(course)} ({strategy}, {profile}, seed {seed})"
    if not result.success:
        raise CalibrationError(f"{source}: the run failed ({result.failure}); it cannot be timed")
    timed = _timed(source, result.commands, starts, end[0] if end else None)
    return TimedRun(timed.source, timed.commands, timed.seconds, result.sim_time_s)


def _letter(course: Course) -> str:
    if generated_number(course.name) is not None:
        return "A"
    for letter in "AB":
        if catalogue.course(course.name, letter).start == course.start:
            return letter
    return str(course.start)


def _starts(course_name: str) -> list[Course]:
    number = generated_number(course_name)
    if number is not None:
        return [generated_course(number)]
    out = []
    for letter in "AB":
        try:
            out.append(catalogue.course(course_name, letter))
        except CourseError:
            continue
    return out


def measure_catalogue(
    *,
    config: RobotConfig,
    profile: str,
    names: Iterable[str] | None = None,
    strategies: Sequence[str] = ("fast", "seed"),
    seeds: Sequence[int] = (0,),
    failed: list[str] | None = None,
) -> list[TimedRun]:
    """Every catalogue course (or ``names``; ``generated-N`` names a generated course, from A)
    from both starts, each strategy and noise seed.
    Courses that serve no station have nothing to time and are left out; so are runs that fail
    (the seed profile loses the line on some), each named in ``failed`` with its reason."""
    runs: list[TimedRun] = []
    for name in names or catalogue.names():
        for course in _starts(name):
            for strategy in strategies:
                for seed in seeds:
                    try:
                        run = asyncio.run(
                            measure_run(
                                course, config=config, profile=profile, strategy=strategy, seed=seed
                            )
                        )
                    except CalibrationError as exc:
                        if failed is None:
                            raise
                        failed.append(str(exc))
                        continue
                    if run.commands:
                        runs.append(run)
    return runs


def timed_from_record(path: str | Path) -> TimedRun:
    """A run record timed from the pilot's ``decision`` lines where the record has them (the
    host's side of a record), else from the LCD lines the pilot sent (see the module's
    docstring)."""
    decoder = FrameDecoder(Direction.HOST_TO_BOARD)
    letters: dict[int, str] = {}
    starts: dict[int, int] = {}
    total = 0
    end: int | None = None
    # A record with the host's side holds the pilot's decisions, each with its board time.
    decided, decided_end = False, None
    decided_letters: dict[int, str] = {}
    decided_starts: dict[int, int] = {}
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        why = getattr(exc, "strerror", None) or exc
        raise CalibrationError(f"cannot read {path}: {why}") from None
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            raise CalibrationError(f"{path}:{number}: not a JSON line ({exc.msg})") from None
        if not isinstance(record, dict):
            raise CalibrationError(f"{path}:{number}: a record line is a JSON object")
        if record.get("type") == "decision":
            try:
                phase, at = record["phase"], int(record["board_ms"])
                index, letter = int(record["index"]), record.get("command")
            except (KeyError, TypeError, ValueError):
                raise CalibrationError(
                    f"{path}:{number}: a decision line without its fields"
                ) from None
            decided = True
            if phase == Phase.DRIVING.value and isinstance(letter, str):
                total = max(total, int(record.get("total") or 0), index + 1)
                decided_letters.setdefault(index, letter)
                decided_starts.setdefault(index, at)
            elif phase == Phase.DONE.value and decided_end is None:
                decided_end = at
            continue
        if record.get("type") != "frame" or record.get("dir") != "to_board":
            continue
        try:
            wire, at = bytes.fromhex(record["hex"]), int(record["t"])
        except (KeyError, TypeError, ValueError):
            raise CalibrationError(f"{path}:{number}: a frame line without hex and t") from None
        for event in decoder.feed(wire):
            if not isinstance(event, Received) or not isinstance(event.command, LcdText):
                continue
            text = event.command.text
            found = _COMMAND_ROW.match(text)
            if found and event.command.row == 0:
                index = int(found.group(1)) - 1
                total = int(found.group(2))
                letters.setdefault(index, found.group(3))
                starts.setdefault(index, at)
            elif text.startswith("Plan done") and end is None:
                end = at
    if decided:  # the pilot's own decisions: exact, so they win over the LCD's lines
        letters, starts, end = decided_letters, decided_starts, decided_end
    if not total:
        raise CalibrationError(f"{path}: no 'Cmd i/n' line on the LCD: not a driven plan")
    commands = "".join(letters.get(i, "?") for i in range(total))
    return _timed(str(path), commands, starts, end)


def calibrate(runs: Sequence[TimedRun], base: CostModel) -> Calibration:
    """The costs fitted to every command of ``runs``."""
    rows = [row for run in runs for row in _equations(run)]
    terms = [terms for terms, _ in rows]
    seconds = [s for _, s in rows]
    return Calibration(fit_costs(terms, seconds, base), tuple(runs), base)


def _equations(run: TimedRun) -> Iterable[tuple[tuple[float, ...], float]]:
    """One equation per command, except that a ``W``, or a quarter turn out of the depot from
    a standstill, makes one with the command after it. How long a turnaround takes depends on
    what follows (brisk backs out before a quarter turn and spins round before ``F``), which
    the charging rules put on the follower (``cross_turn_s``, ``three_point_s``); a turn from
    a standstill ends before the robot is aligned and up to speed, which the follow after it
    pays. Only the pair's sum measures either."""
    pending: tuple[list[float], float] | None = None
    previous = ""
    rows = zip(run.commands, command_terms(run.commands), run.seconds, strict=True)
    for letter, row, took in rows:
        if pending is not None:
            merged = [a + b for a, b in zip(pending[0], row, strict=True)]
            row, took, pending = tuple(merged), pending[1] + took, None
        standing = letter in ("L", "R") and previous in ("", "G")
        previous = letter
        if letter == "W" or standing:
            pending = (list(row), took)
            continue
        yield row, took
    if pending is not None:
        yield tuple(pending[0]), pending[1]


def calibrate_catalogue(
    *,
    config: RobotConfig,
    profile: str,
    names: Iterable[str] | None = None,
    seeds: Sequence[int] = (0,),
    generated: int = 0,
) -> Calibration:
    """Fit the costs to ``fast`` and ``seed`` runs on the catalogue (or ``names``) and on
    ``generated`` generated courses (0..N-1: some plans there pick up at the depot and turn
    out of it from a standstill, which no delivering catalogue course does, so only they
    measure ``start_turn_s``), then drive ``fast`` again with the fitted costs: its plans
    change, and each must not be slower than ``seed``'s."""
    chosen = [*(names or catalogue.names()), *(generated_name(n) for n in range(generated))]
    failed: list[str] = []
    runs = measure_catalogue(
        config=config, profile=profile, names=chosen, seeds=seeds, failed=failed
    )
    if not runs:
        raise CalibrationError("no run delivered everything: " + "; ".join(failed))
    fitted = calibrate(runs, config.costs)
    again = config.model_copy(update={"costs": fitted.costs})
    by_source = {r.source: r for r in runs}
    checks: list[dict[str, Any]] = []
    for name in chosen:
        for course in _starts(name):
            for seed in seeds:
                tag = f"{name} from {_letter(course)}"
                seed_run = by_source.get(f"{tag} (seed, {profile}, seed {seed})")
                fast = by_source.get(f"{tag} (fast, {profile}, seed {seed})")
                if seed_run is None or fast is None:
                    continue
                if plan(course, "fast", fitted.costs).commands != fast.commands:
                    try:
                        fast = asyncio.run(
                            measure_run(
                                course, config=again, profile=profile, strategy="fast", seed=seed
                            )
                        )
                    except CalibrationError as exc:
                        failed.append(str(exc))
                        continue
                checks.append(
                    {
                        "course": tag,
                        "seed": seed,
                        "fast_s": round(fast.drive_s, 3),
                        "seed_s": round(seed_run.drive_s, 3),
                        "fast_expected_s": round(command_time(fast.commands, fitted.costs), 3),
                        "seed_expected_s": round(command_time(seed_run.commands, fitted.costs), 3),
                        "fast_not_slower": fast.drive_s <= seed_run.drive_s + 1e-9,
                    }
                )
    return Calibration(fitted.costs, fitted.runs, fitted.before, checks, failed)
