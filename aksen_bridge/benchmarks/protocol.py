"""Encode and decode throughput of the protocol codec (frames/s on this machine)."""

from __future__ import annotations

import time
from typing import Any

from ..protocol import (
    Direction,
    FrameDecoder,
    SensorReport,
    SetMotors,
    encode_board_frame,
    encode_host_frame,
)

__all__ = ["run"]


def _rate(fn: Any, count: int) -> float:
    started = time.perf_counter()
    fn(count)
    return count / (time.perf_counter() - started)


def run(quick: bool) -> dict[str, Any]:
    count = 20_000 if quick else 200_000
    report = SensorReport(12345, 17, 5, False, False, False, 1, (200, 30, 180, 40, 90, 12))
    wire = encode_board_frame(report)

    def encode_reports(n: int) -> None:
        for _ in range(n):
            encode_board_frame(report)

    def encode_motors(n: int) -> None:
        for i in range(n):
            encode_host_frame(SetMotors(7, -3, 1234), i & 0xFF)

    stream = wire * count

    def decode_stream(n: int) -> None:
        decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        events = decoder.feed(stream[: n * len(wire)])
        assert len(events) == n

    def decode_bytewise(n: int) -> None:
        decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        data = stream[: n * len(wire)]
        got = 0
        for i in range(len(data)):
            got += len(decoder.feed(data[i : i + 1]))
        assert got == n

    return {
        "report_wire_bytes": len(wire),
        "motor_wire_bytes": len(encode_host_frame(SetMotors(7, -3, 1234), 1)),
        "encode_report_frames_per_s": round(_rate(encode_reports, count)),
        "encode_motor_frames_per_s": round(_rate(encode_motors, count)),
        "decode_report_frames_per_s": round(_rate(decode_stream, count)),
        "decode_report_bytewise_frames_per_s": round(_rate(decode_bytewise, count // 10)),
        "frames_per_s_needed_at_9600_baud": round(960 / len(wire), 1),
    }
