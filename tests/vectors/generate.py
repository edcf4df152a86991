"""Writes the golden vectors of protocol v3 (frames.json, errors.json, conversations.json) from the codec.

Run it only when the protocol changes on purpose, then review the diff against docs/protocol.md:
    .venv/bin/python tests/vectors/generate.py
The worked examples in docs/protocol.md were checked by hand against these bytes.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))
sys.path.insert(0, str(HERE))

from conversation import message_fields, run_steps  # noqa: E402

from aksen_bridge.protocol import (  # noqa: E402
    PROTOCOL_VERSION,
    Ack,
    BoardInfo,
    BoardMessage,
    Command,
    ConfigureCounters,
    ConfigureReports,
    EdgeCounter,
    EmergencyStop,
    Identify,
    IdentifyRequest,
    LcdClear,
    LcdText,
    Nak,
    Ping,
    Release,
    SensorReport,
    SetLeds,
    SetMotors,
    SetServo,
    SetWatchdog,
    cobs_decode,
    cobs_encode,
    crc16,
    crc16_ccitt,
    encode_board_frame,
    encode_host_frame,
    host_frame_crc,
)

# The job's counters on the default wiring: a crossing under either side sensor, a line under
# the middle one; black above 140, white again below 100.
_COUNTERS = (EdgeCounter((6, 8), 140, 100), EdgeCounter((2,), 140, 100))

HOST_CASES: list[tuple[str, Command, int]] = [
    ("identify request", IdentifyRequest(3, 1), 0),
    ("ping", Ping(), 7),
    ("motors forward full", SetMotors(10, 10, 1234), 0),
    ("motors spin left", SetMotors(-5, 5, 16383), 0),
    ("motors stop", SetMotors(0, 0, 100), 0),
    ("servo claw open", SetServo(0, 40), 3),
    ("leds 0 and 2 on", SetLeds(0b0101, 0b0101), 4),
    ("lcd text", LcdText(1, 3, "Start A"), 5),
    ("lcd full row", LcdText(0, 0, "xxFxFxx..x..xF.x"), 6),
    ("lcd clear", LcdClear(), 8),
    ("reports seed channels 20 ms", ConfigureReports(20, (0, 2, 4, 6, 8, 10)), 9),
    ("reports off", ConfigureReports(0, ()), 10),
    ("watchdog 500 ms", SetWatchdog(500), 11),
    ("emergency stop", EmergencyStop(), 0),
    ("release", Release(), 13),
    ("seq holding zero bytes", SetMotors(0, 0, 0), 0),
    ("counters crossing and middle", ConfigureCounters(_COUNTERS), 14),
    ("counters off", ConfigureCounters((EdgeCounter(), EdgeCounter())), 15),
]

BOARD_CASES: list[tuple[str, BoardMessage]] = [
    (
        "identify",
        Identify(3, 1, 0, 0xBEEF, 0, 16, 8, 4, 2, 1, 4, 300, 10, 16, 32),
    ),
    (
        "report seed channels",
        SensorReport(1234, 7, 0b1001, False, False, False, 1, (200, 35, 220, 40, 38, 90)),
    ),
    ("report holds and error", SensorReport(65535, 0, 0, True, True, True, 0, (0, 255))),
    ("report stale command", SensorReport(500, 3, 0, False, False, False, 0, (7,), True)),
    ("report no channels", SensorReport(0, 255, 15, False, False, False, 255, ())),
    (
        "report edge counts",
        SensorReport(77, 1, 0, False, False, False, 0, (90,), counts=(3, 15)),
    ),
    ("ack", Ack(42)),
    ("nak out of range", Nak(9, 3, 0xABCD)),
]


def _seal(body: bytes) -> str:
    crc = crc16(body)
    return (cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00").hex()


def _host(frame_type: int, seq: int | None, payload: bytes) -> str:
    """A hand-made host frame; ``seq`` None for an unsequenced type (no seq byte)."""
    return _seal(bytes((frame_type,) if seq is None else (frame_type, seq)) + payload)


def _v1_board_frame(body: bytes) -> str:
    """A frame as a protocol v1 board sent it: no length byte, the CRC without final xor."""
    crc = crc16_ccitt(body)
    return (cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00").hex()


def _board(frame_type: int, payload: bytes) -> str:
    return _seal(bytes((frame_type,)) + payload)


def _v2_board_frame(frame_type: int, payload: bytes) -> str:
    """A frame as a protocol v2 board sent it: a length byte after the type."""
    return _seal(bytes((frame_type, len(payload))) + payload)


def frames() -> dict[str, Any]:
    out = []
    for name, command, seq in HOST_CASES:
        out.append({
            "name": name, "direction": "host_to_board", "type": type(command).__name__,
            "seq": seq, "fields": message_fields(command), "wire": encode_host_frame(command, seq).hex(),
            "crc": host_frame_crc(command, seq),
        })  # fmt: skip
    for name, message in BOARD_CASES:
        out.append({
            "name": name, "direction": "board_to_host", "type": type(message).__name__,
            "fields": message_fields(message), "wire": encode_board_frame(message).hex(),
        })  # fmt: skip
    return {"protocol_version": PROTOCOL_VERSION, "frames": out}


def _crc_of(wire_hex: str) -> int:
    body = cobs_decode(bytes.fromhex(wire_hex)[:-1])
    return body[-2] << 8 | body[-1]


def errors() -> dict[str, Any]:
    good = encode_host_frame(SetMotors(3, 3, 40), 5)
    flipped = bytearray(good)
    flipped[1] ^= 0x04  # the type byte
    inserted = good[:-1] + b"\x01\x00"  # COBS reads it as a trailing zero byte
    truncated = good[:-2] + b"\x00"
    v1_identify = _v1_board_frame(
        bytes((0x80, 1, 1, 0, 0x34, 0x12, 0, 16, 8, 4, 2, 1, 4, 0x2C, 1, 1, 16, 32))
    )
    v2_identify = _v2_board_frame(
        0x80, bytes((2, 1, 0, 0x34, 0x12, 0, 16, 8, 4, 2, 1, 4, 0x2C, 1, 1, 16, 32))
    )
    h = "host_to_board"
    b = "board_to_host"
    cases = [
        ("crc damaged", h, bytes(flipped).hex(), "bad_crc", None, None),
        ("zero inserted before the delimiter", h, inserted.hex(), "bad_crc", None, None),
        ("last byte lost", h, truncated.hex(), "garbage", None, None),
        ("cobs code past end", h, "0511223300", "garbage", None, None),
        ("too short for type and crc", h, (cobs_encode(b"\x02\x05") + b"\x00").hex(), "bad_length", None, None),
        ("sequenced type without its seq byte", h, _seal(b"\x02"), "bad_length", None, None),
        ("oversize run", h, "01" * 40 + "00", "oversize", None, None),
        ("unknown host type", h, _host(0x7E, 4, b""), "unknown_type", 0x7E, 4),
        ("unknown board type", b, _board(0x10, b""), "unknown_type", 0x10, None),
        ("motor speed 11", h, _host(0x03, None, bytes((11, 0, 0))), "out_of_range", 0x03, 0),
        ("motor right speed 12", h, _host(0x03, None, bytes((0xC0, 0, 0))), "out_of_range", 0x03, 0),
        ("motors payload short", h, _host(0x03, None, bytes((1, 1))), "bad_length", 0x03, 0),
        ("motors payload long", h, _host(0x03, None, bytes((1, 1, 0, 0))), "bad_length", 0x03, 0),
        ("identify request not 00 02", h, _host(0x01, None, bytes((0, 3, 3, 1))), "out_of_range", 0x01, 0),
        ("servo angle 181", h, _host(0x04, 7, bytes((0, 181))), "out_of_range", 0x04, 7),
        ("lcd row 2", h, _host(0x06, 8, bytes((2, 0)) + b"hi"), "out_of_range", 0x06, 8),
        ("lcd past column 16", h, _host(0x06, 8, bytes((0, 10)) + b"1234567"), "out_of_range", 0x06, 8),
        ("lcd empty text", h, _host(0x06, 8, bytes((0, 0))), "bad_length", 0x06, 8),
        ("lcd non ascii", h, _host(0x06, 8, bytes((0, 0, 0xE4))), "out_of_range", 0x06, 8),
        ("report period 60001 ms", h, _host(0x08, 9, bytes((0x61, 0xEA, 1, 0))), "out_of_range", 0x08, 9),
        ("watchdog 10 ms", h, _host(0x09, 9, bytes((10, 0))), "out_of_range", 0x09, 9),
        ("report too long", b, _board(0x81, bytes(23)), "bad_length", 0x81, None),
        ("report too short", b, _board(0x81, bytes(5)), "bad_length", 0x81, None),
        ("counter off above on", h, _host(0x0C, 9, bytes((0x40, 0, 100, 120, 0, 0, 0, 0))), "out_of_range", 0x0C, 9),
        ("counters payload short", h, _host(0x0C, 9, bytes(4)), "bad_length", 0x0C, 9),
        ("a protocol 1 identify", b, v1_identify, "legacy", None, None),
        ("a protocol 2 identify", b, v2_identify, "legacy", None, None),
    ]  # fmt: skip
    rows = []
    for n, d, w, e, t, s in cases:
        crc = _crc_of(w) if t is not None else None
        rows.append(
            {
                "name": n,
                "direction": d,
                "wire": w,
                "error": e,
                "frame_type": t,
                "seq": s,
                "crc": crc,
            }
        )
    return {"protocol_version": PROTOCOL_VERSION, "errors": rows}


SENSORS = {"analog": [10 * i for i in range(16)], "digital": 1, "dips": 0b0100}
BOARD = {"info": dataclasses.asdict(BoardInfo()), "boot_id": 0x1234}


def _h(command: Command, seq: int) -> str:
    return encode_host_frame(command, seq).hex()


def conversations() -> dict[str, Any]:
    sync = "00" + _h(IdentifyRequest(3, 1), 0)
    stream = _h(ConfigureReports(20, (0, 2, 4, 6, 8, 10)), 1)
    stop = _h(EmergencyStop(), 0)

    def step(t: int, rx: str = "", sensors: dict[str, Any] = SENSORS) -> dict[str, Any]:
        return {"t": t, "rx": rx, "sensors": sensors}

    def dark(*channels: int) -> dict[str, Any]:
        analog = [30] * 16  # white floor
        for ch in channels:
            analog[ch] = 200
        return {"analog": analog, "digital": 0, "dips": 0}

    counters = _h(ConfigureCounters(_COUNTERS), 2)

    def motors(left: int, right: int, t: int, deadline: int | None = None) -> str:
        # A setpoint, not sequenced: seq 0, taken when fresh and newer than the last one.
        return _h(SetMotors(left, right, t + 100 if deadline is None else deadline), 0)

    talks: dict[str, list[dict[str, Any]]] = {
        "boot and handshake": [{"boot": True}, step(0, sync)],
        "command before handshake is refused": [
            {"boot": True}, step(0, _h(SetServo(0, 10), 1)), step(1, motors(5, 5, 1)),
        ],
        "stream with ack riding on reports": [
            {"boot": True}, step(0, sync), step(0, stream), step(5, _h(SetServo(0, 40), 2)),
            step(6, motors(4, 4, 6)), step(20), step(30, motors(4, -4, 30)), step(40),
        ],
        "duplicate applied once": [
            {"boot": True}, step(0, sync), step(1, _h(SetServo(0, 40), 1)),
            step(2, _h(SetServo(0, 40), 1)), step(3, _h(Ping(), 2)), step(4, _h(Ping(), 2)),
        ],
        "motor setpoints: the newest wins, repeats and older ones are ignored": [
            {"boot": True}, step(0, sync), step(1, motors(6, 6, 1)), step(2, motors(6, 6, 1)),
            step(3, motors(5, 5, 0)), step(4, motors(4, 4, 4)),
            step(5, motors(3, 3, 0, deadline=16300) + motors(2, 2, 5)),
        ],
        "gap is refused, then filled": [
            {"boot": True}, step(0, sync), step(1, _h(SetServo(0, 10), 2)),
            step(2, _h(SetServo(0, 40), 1)), step(3, _h(SetServo(0, 10), 2)),
        ],
        "watchdog stops the motors": [
            {"boot": True}, step(0, sync), step(10, motors(7, 7, 10)), step(200),
            step(309), step(310), step(400), step(401, _h(Ping(), 1)),
        ],
        "duplicates do not feed the watchdog": [
            {"boot": True}, step(0, sync), step(10, motors(7, 7, 10) + _h(Ping(), 1)),
            step(200, motors(7, 7, 10) + _h(Ping(), 1)), step(309), step(310),
        ],
        "emergency stop holds until release": [
            {"boot": True}, step(0, sync), step(1, motors(5, 5, 1)),
            step(2, stop), step(3, motors(5, 5, 3)),
            step(4, motors(5, 5, 4)), step(5, motors(0, 0, 5)),
            step(6, _h(Release(), 1)), step(7, motors(5, 5, 7)),
        ],
        "emergency stop before the handshake and behind a gap": [
            {"boot": True}, step(0, stop), step(1, sync), step(2, motors(5, 5, 2)),
            step(3, _h(Ping(), 3) + stop), step(4, _h(Ping(), 1)),
        ],
        "emergency stop answered while streaming": [
            {"boot": True}, step(0, sync), step(0, stream), step(5, motors(4, 4, 5)),
            step(8, stop), step(20), step(21, stop),
        ],
        "late motor command is not applied": [
            {"boot": True}, step(0, sync), step(0, stream), step(50, motors(6, 6, 0, deadline=49)),
            step(60), step(61, motors(0, 0, 0, deadline=10)), step(62, motors(3, 3, 0, deadline=62)),
            step(80),
        ],
        "a stop is taken once, also when its repeat comes late": [
            {"boot": True}, step(0, sync), step(1, motors(5, 5, 0, deadline=40)),
            step(2, motors(0, 0, 0, deadline=50)), step(60, motors(0, 0, 0, deadline=50)),
            step(61, motors(0, 0, 0, deadline=55)), step(62, motors(4, 4, 0, deadline=90)),
        ],
        "a pause over half the deadline window does not block setpoints": [
            # The last deadline taken (101) has passed: 9100 is 8999 after it mod 16384, which
            # would read as older, but a passed deadline orders nothing.
            {"boot": True}, step(0, sync), step(1, motors(5, 5, 1)), step(150, motors(0, 0, 150)),
            step(9000, motors(4, 4, 9000)), step(9001, motors(4, 4, 0, deadline=9099)),
        ],
        "late commands do not feed the watchdog": [
            {"boot": True}, step(0, sync), step(10, motors(7, 7, 10)),
            step(200, motors(7, 7, 0, deadline=150)), step(310),
        ],
        "refused command consumes nothing": [
            {"boot": True}, step(0, sync), step(1, _h(SetServo(3, 10), 1)),
            step(2, _h(SetServo(3, 10), 1)), step(3, _h(SetServo(0, 10), 2)),
            step(4, _h(SetServo(0, 10), 1)), step(5, _h(SetLeds(0x10, 0x10), 2)),
            step(6, _h(Ping(), 2)),
        ],
        "bad frames are dropped or refused": [
            {"boot": True}, step(0, sync), step(1, "deadbeef00"),
            step(2, _host(0x04, 1, bytes((0, 181)))), step(3, _host(0x7E, 1, b"")),
            step(4, "01" * 40 + "00" + _h(Ping(), 1)),
            step(5, _seal(b"\x02")), step(5, _host(0x03, None, bytes((1, 1, 0, 0)))),
            step(6, _h(ConfigureReports(20, (0,)), 2)), step(20),
        ],
        "edge counters count what no report shows": [
            # Reports every 20 ms; a crossing passes under a side sensor at 3..5 and again at
            # 9..11, the middle sensor meets a line at 13, the side sensor at 21 (with the report).
            # Dark at configuration (t=1) is not an edge.
            {"boot": True}, step(0, sync), step(0, stream, dark(6)), step(1, counters, dark(6)),
            step(2, "", dark()), step(3, "", dark(6)), step(5, "", dark(8)), step(7, "", dark()),
            step(9, "", dark(6, 8)), step(11, "", dark()), step(13, "", dark(2)),
            step(15, "", dark(2)), step(17, "", dark()), step(20, "", dark(6)),
            step(25, "", dark()), step(40, "", dark()),
        ],
        "garbage then resync": [
            {"boot": True}, step(0, "7f3c11" + sync), step(1, "00" + sync),
            step(2, _h(LcdText(0, 0, "Pizza!"), 1) + _h(LcdClear(), 2)),
        ],
    }  # fmt: skip
    return {
        "protocol_version": PROTOCOL_VERSION,
        "board": BOARD,
        "conversations": [{"name": n, "steps": run_steps(BOARD, s)} for n, s in talks.items()],
    }


def main() -> None:
    for name, data in (
        ("frames.json", frames()),
        ("errors.json", errors()),
        ("conversations.json", conversations()),
    ):
        (HERE / name).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
