"""The link's figures: reports/s against the wire limit, sensor-to-motor latency measured on the
board's side with the real pilot over a whole delivery, host CPU per control cycle, and the
wall time of a lockstep delivery.

The real-time figures run the emulator behind a real pty with the wire paced at the baud rate,
and the host opens it with pyserial, as a USB serial adapter."""

from __future__ import annotations

import asyncio
import tempfile
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from ..board import Board
from ..courses import catalogue
from ..emulator import Replay, Scenario, emulate_on_pty
from ..job import run_on_emulator
from ..link import LinkSettings
from ..protocol import (
    Direction,
    FrameDecoder,
    HostType,
    Received,
    SensorReport,
    SetMotors,
    encode_board_frame,
    encode_host_frame,
)

__all__ = ["run"]

SEED_CHANNELS = (0, 2, 4, 6, 8, 10)


@asynccontextmanager
async def _emulated_board(
    baud: int, seconds: float, record: Path | None = None
) -> AsyncIterator[Board]:
    """The seed course's emulated robot in real time behind a pty, opened by the link."""
    scenario = Scenario(course=catalogue.course("seed", "A"), clock="realtime", baud=baud)
    max_ms = int((seconds + 10) * 1000)
    async with emulate_on_pty(scenario, record=record, max_ms=max_ms) as emulator:
        assert emulator.port is not None
        async with Board.open(emulator.port.path, settings=LinkSettings(baudrate=baud)) as board:
            yield board
            await board.configure_reports(0, ())


async def _stream_rate(baud: int, seconds: float) -> dict[str, Any]:
    """Reports back to back (period 1 ms): how many arrive per second, against the limit."""
    report_bytes = len(encode_board_frame(SensorReport(0, 0, 0, False, False, False, 0, (0,) * 6)))
    async with _emulated_board(baud, seconds) as board:
        await board.configure_reports(1, SEED_CHANNELS)
        count = 0
        started = time.monotonic()
        async for report in board.reports():
            count += 1
            if count % 20 == 0:
                board.drive(0, 0)  # keep the watchdog fed, as a pilot does
            if count == 1:
                started = first_at = report.received_at
            if time.monotonic() - started >= seconds:
                span_s = report.received_at - first_at  # host arrivals: what got through
                break
    limit = baud / 10 / report_bytes
    achieved = (count - 1) / span_s
    return {
        "baud": baud,
        "report_wire_bytes": report_bytes,
        "wire_limit_reports_per_s": round(limit, 1),
        "achieved_reports_per_s": round(achieved, 1),
        "fraction_of_limit": round(achieved / limit, 4),
    }


async def _latency(course: str, record: Path, *, lockstep: bool = False) -> dict[str, Any]:
    """The real pilot over a whole delivery at 9600 baud (the job's own path: planner, pilot,
    link, the emulated board and world), in real time behind a pty, or in lockstep on the
    timed wire (no scheduling noise: what the protocol and the host end's order cost). The
    latency is board-side: from a report's sampling time (its time_ms) to the arrival of the
    first SetMotors after it, both on the board's clock (the run record has the arrivals)."""
    result, _ = await run_on_emulator(catalogue.course(course, "A"), seed=0, lockstep=lockstep,
                                      record=record)  # fmt: skip
    cycles = _cycles(record)
    latencies = sorted(ms for ms, _ in cycles)
    report_bytes = SensorReport.wire_size(len(SEED_CHANNELS))
    motors_bytes = len(encode_host_frame(SetMotors(0, 0, 0), 0))
    slow = [ahead for ms, ahead in cycles if ms > 30]
    return {
        "baud": 9600,
        "clock": "lockstep" if lockstep else "realtime",
        "course": course,
        "pilot": "the real pilot (default profile), a whole delivery",
        "success": result.success,
        "sim_time_s": result.sim_time_s,
        "samples": len(latencies),
        "sensor_to_motor_ms_p50": latencies[len(latencies) // 2],
        "sensor_to_motor_ms_p99": latencies[int(len(latencies) * 0.99)],
        "sensor_to_motor_ms_max": latencies[-1],
        # A report's and a SetMotors' bytes, back to back on an idle line.
        "wire_floor_ms": round((report_bytes + motors_bytes) * 10 / 9600 * 1000, 1),
        "cycles_over_30_ms": len(slow),
        "cycles_with_a_frame_arriving_first": sum(1 for _, ahead in cycles if ahead),
        "host_loop_cpu_us": result.cycle_cpu_us,
    }


def _cycles(record: Path) -> list[tuple[float, tuple[int, ...]]]:
    """Per report: (its sensor-to-motor latency in ms, the types of the host frames that
    reached the board between the report's arrival at the host and that SetMotors). A repeat
    of the SetMotors before (the host end's one repeat of a setpoint) answers no report."""
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    last_motors = b""
    waiting: int | None = None
    ahead: list[int] = []
    out: list[tuple[float, tuple[int, ...]]] = []
    for frame in Replay(record).frames():
        data = bytes.fromhex(frame["hex"])
        if frame["dir"] == "to_host":
            for event in decoder.feed(data):
                if isinstance(event, SensorReport) and waiting is None:
                    waiting, ahead = event.time_ms, []  # board ms, low 16 bits
        elif len(data) > 2:
            kind = _host_type(data)
            if kind == HostType.SET_MOTORS:
                repeat, last_motors = data == last_motors, data
                if waiting is not None and not repeat:
                    out.append((float((frame["t"] - waiting) % 65536), tuple(ahead)))
                    waiting = None
            elif kind is not None and waiting is not None:
                ahead.append(kind)
    return out


def _host_type(frame: bytes) -> int | None:
    events = FrameDecoder(Direction.HOST_TO_BOARD).feed(frame)
    return events[0].command.TYPE if events and isinstance(events[0], Received) else None


def _lockstep_delivery(repeats: int) -> dict[str, Any]:
    walls, cycles = [], []
    result = None
    for _ in range(repeats):
        result, _ = asyncio.run(run_on_emulator(catalogue.course("seed", "A"), seed=0))
        walls.append(result.wall_time_s)
        cycles.append(result.cycle_cpu_us)
    assert result is not None and result.success, result and result.failure
    best = min(walls)
    return {
        "course": "seed",
        "start": "A",
        "success": result.success,
        "sim_time_s": result.sim_time_s,
        "wall_time_s_best": best,
        "speedup": round((result.sim_time_s or 0.0) / best, 1),  # always set on the emulator
        "control_cycle_cpu_us": min(cycles, key=lambda c: c.get("p50", 0.0)),
    }


def run(quick: bool) -> dict[str, Any]:
    seconds = 1.5 if quick else 4.0
    with tempfile.TemporaryDirectory() as tmp:
        # quick: a short course (one station); otherwise the seed course, about 110 s
        course = "single" if quick else "seed"
        latency = asyncio.run(_latency(course, Path(tmp) / "latency.jsonl"))
        modelled = asyncio.run(_latency("seed", Path(tmp) / "modelled.jsonl", lockstep=True))
    return {
        "stream_9600": asyncio.run(_stream_rate(9600, seconds)),
        "stream_115200": asyncio.run(_stream_rate(115200, seconds)),
        "latency_9600": latency,
        "latency_9600_lockstep": modelled,
        "lockstep_delivery": _lockstep_delivery(1 if quick else 3),
    }
