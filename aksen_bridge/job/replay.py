"""A run record read back for people: the run as a timeline (commands sent, crossings and
deliveries, faults, the result), and the recorded reports replayed through the pilot offline,
to show where its decisions would differ from the recorded ones (a real robot's record, with
the configuration changed, shows what a threshold or a speed would have done there)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from ..config import RobotConfig
from ..pilot import Sensors
from ..protocol import (
    Ack,
    Direction,
    FrameDecoder,
    FrameError,
    LcdText,
    Received,
    SensorReport,
    SetMotors,
)
from ..record import RecordError, RunRecord
from .pilots import make_pilot
from .recording import decision_fields
from .result import JobResult

__all__ = ["Difference", "PilotReplay", "replay_pilot", "timeline"]

# Sent every cycle: counted at the end, not listed one by one.
_STREAMS = (SetMotors, LcdText)
# On a noisy line damage comes by the hundred: the first few each way show its kind.
_DAMAGED_LISTED = 10


def _stamp(record: dict[str, Any]) -> str:
    board = record.get("board_ms")
    on_board = f"board {board / 1000:7.2f} s" if isinstance(board, int) else " " * 15
    return f"{record['t'] / 1000:8.2f} s  {on_board}  "


def _describe_run(record: RunRecord) -> list[str]:
    source = record.header.get("source", "emulator")
    run = record.run
    if run is None:
        scenario = record.header.get("scenario", {})
        course = scenario.get("course", {})
        return [
            f"run record of the emulator (board side only): course {course.get('name')}, "
            f"start cell {course.get('start')}"
        ]
    course = run["course"]
    start = run["start"] or "by DIP 0"
    lines = [
        f"run record ({source}) on {run['board']}: course {course['name']} "
        f"(start cell {course['start']}), start {start}, profile {run['profile']}, "
        f"strategy {run['strategy']}"
    ]
    for letter, plan in run["plans"].items():
        lines.append(f"  plan {letter}: {plan['commands'] or '(empty)'}")
        for gone in plan.get("unreachable", []):
            lines.append(
                f"  plan {letter}: station {gone['station']} unreachable: {gone['reason']}"
            )
    return lines


def timeline(record: RunRecord) -> Iterator[str]:
    """The run, one line per thing that happened, then the totals and the result."""
    yield from _describe_run(record)
    decoders = {
        "to_board": FrameDecoder(Direction.HOST_TO_BOARD),
        "to_host": FrameDecoder(Direction.BOARD_TO_HOST),
    }
    frames: Counter[str] = Counter()
    streamed: Counter[str] = Counter()
    damaged: Counter[str] = Counter()
    failure: str | None = None
    result: dict[str, Any] | None = None
    for line in record.records():
        kind = line.get("type")
        if kind == "frame":
            direction = line["dir"]
            encoded = bytes.fromhex(line["hex"]).rstrip(b"\x00")
            if not encoded:
                continue  # a resynchronising delimiter, not a frame
            frames[direction] += 1
            message = decoders[direction].decode(encoded)
            if isinstance(message, FrameError):
                damaged[direction] += 1
                if damaged[direction] <= _DAMAGED_LISTED:
                    more = (
                        " (more are only counted)" if damaged[direction] == _DAMAGED_LISTED else ""
                    )
                    yield f"{_stamp(line)}fault: damaged frame {direction}: {message.detail}{more}"
            elif isinstance(message, Received):
                if isinstance(message.command, _STREAMS):
                    streamed[type(message.command).__name__] += 1
                else:
                    yield f"{_stamp(line)}host -> board  {message.command!r} (seq {message.seq})"
            elif not isinstance(message, SensorReport | Ack):
                yield f"{_stamp(line)}board -> host  {message!r}"
        elif kind == "event":
            who = "pilot" if line.get("by") == "host" else "world"
            if who == "pilot" and line["kind"] == "phase":
                yield f"{_stamp(line)}pilot: {line['detail']}"
                continue
            where = f" at {line['cell']}" if line.get("cell", -1) >= 0 else ""
            detail = f" ({line['detail']})" if line.get("detail") else ""
            yield f"{_stamp(line)}{who}: {line['kind']}{where}{detail}"
        elif kind == "decision" and line.get("failure") and failure is None:
            failure = line["failure"]
            yield f"{_stamp(line)}pilot: failed: {failure}"
        elif kind == "result":
            result = line["result"]
        elif kind == "end":
            yield f"{_stamp(line)}emulator: {_world_summary(line['summary'])}"
    yield (
        f"frames: {frames['to_board']} to the board ({damaged['to_board']} damaged), "
        f"{frames['to_host']} to the host ({damaged['to_host']} damaged); "
        + ", ".join(f"{n} {name}" for name, n in sorted(streamed.items()))
    )
    if result is None:
        yield "no result: the run ended before the job did (killed, or the board side only)"
    else:
        yield from JobResult(**result).summary().splitlines()


def _world_summary(summary: dict[str, Any]) -> str:
    """The emulator's end line in words: its world's count, and the faults it injected."""
    delivered = [cell for cell, _ in summary.get("deliveries", [])]
    words = [
        f"world time {summary.get('world_ms', 0) / 1000:.1f} s",
        f"{summary.get('reports', 0)} reports",
        f"delivered {delivered}",
        f"collisions {summary.get('collisions', 0)}",
        f"boots {len(summary.get('boot_ids', []))}",
    ]
    for way in ("to_board", "to_host"):
        faults = {k: n for k, n in summary.get(f"faults_{way}", {}).items() if n}
        if faults:
            words.append(f"faults {way.replace('_', ' ')} " + ", ".join(
                f"{n} {k}" for k, n in faults.items()))  # fmt: skip
    return ", ".join(words)


@dataclass(frozen=True)
class Difference:
    """One report at which the replayed pilot decided otherwise than the recorded one."""

    t_ms: int
    board_ms: int
    fields: dict[str, tuple[Any, Any]]  # name -> (recorded, replayed)

    def line(self) -> str:
        parts = ", ".join(f"{k} {a!r} -> {b!r}" for k, a, b in _sorted(self.fields))
        return f"{self.t_ms / 1000:8.2f} s  board {self.board_ms / 1000:7.2f} s  {parts}"


def _sorted(fields: dict[str, tuple[Any, Any]]) -> list[tuple[str, Any, Any]]:
    return [(k, *fields[k]) for k in sorted(fields)]


@dataclass
class PilotReplay:
    """The recorded reports through the pilot: how many, and where its decisions differ."""

    reports: int = 0
    differences: list[Difference] = field(default_factory=list)

    def lines(self, limit: int = 20) -> Iterator[str]:
        if not self.differences:
            yield f"replayed {self.reports} reports through the pilot: every decision the same"
            return
        first = self.differences[0]
        yield (
            f"replayed {self.reports} reports through the pilot: {len(self.differences)} "
            f"decisions differ, the first at board time {first.board_ms / 1000:.2f} s "
            "(recorded -> replayed; after the first, the recorded reports are no longer what "
            "this pilot would have seen)"
        )
        for difference in self.differences[:limit]:
            yield difference.line()
        if len(self.differences) > limit:
            yield f"... and {len(self.differences) - limit} more"


def replay_pilot(
    record: RunRecord, config: RobotConfig | None = None, profile: str | None = None
) -> PilotReplay:
    """Feed the recorded reports to a new pilot built as the job built its own (or with
    ``config`` and ``profile`` instead of the recorded ones) and compare its decisions."""
    run = record.run
    if run is None:
        raise RecordError(
            f"{record.path}: no job in this record (the emulator's board side only): record "
            "with `aksen-bridge run --record` to replay the pilot"
        )
    config = config or RobotConfig.model_validate(run["config"])
    pilot = make_pilot(
        {letter: p["commands"] for letter, p in run["plans"].items()}, config,
        profile or run["profile"], track=run["course"]["name"], start=run["start"],
        wait_for_start=run.get("wait_for_start", True),
    )  # fmt: skip
    out = PilotReplay()
    report: dict[str, Any] | None = None
    for line in record.records():
        kind = line.get("type")
        if kind == "report":
            report = line
        elif kind == "decision" and report is not None:
            decision = pilot.step(_sensors(report, bool(line.get("claw_pending"))))
            out.reports += 1
            wanted = {k: v for k, v in line.items() if k not in ("type", "t", "board_ms")}
            got = decision_fields(decision)
            fields = {
                k: (wanted.get(k), got.get(k)) for k in wanted.keys() | got.keys()
                if wanted.get(k) != got.get(k)
            }  # fmt: skip
            if fields:
                out.differences.append(Difference(line["t"], line["board_ms"], fields))
            report = None
    if out.reports == 0:
        raise RecordError(f"{record.path}: the record holds no reports to replay")
    return out


def _sensors(report: dict[str, Any], claw_pending: bool) -> Sensors:
    return Sensors(
        time_ms=report["board_ms"],
        analog={int(ch): v for ch, v in report["analog"].items()},
        digital=report["digital"],
        dips=report["dips"],
        estop=report["estop"],
        watchdog=report["watchdog"],
        counts=tuple(report["counts"]),
        claw_pending=claw_pending,
    )
