"""Bad input to the host build: garbage, overlong frames, unknown types and out-of-range values
are answered as the Python reference answers them, and the parser never crashes or sticks. The
fuzz test feeds 100,000 random chunks in lockstep and compares every step with BoardEnd."""

from __future__ import annotations

import random

import pytest
from firmware_support import (
    c_steps,
    host_build,
    host_frame,
    lockstep_board,
    motors,
    python_steps,
    wire_crc,
)

from aksen_bridge.firmware import HostBoard
from aksen_bridge.protocol import (
    Ack,
    IdentifyRequest,
    Nak,
    NakCode,
    Ping,
    SetMotors,
    cobs_encode,
    crc16,
    crc16_ccitt,
    encode_board_frame,
    encode_host_frame,
)

__all__ = ["host_build", "lockstep_board"]

SYNC = "00" + encode_host_frame(IdentifyRequest(1, 1), 0).hex()


def _sealed(body: bytes, crc: int) -> str:
    return (cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00").hex()


_PING = bytes((0x02, 1, 0))
_GOOD_PING = _sealed(_PING, crc16(_PING))

# (name, rx after the handshake, the NAK code expected for seq 1, or None for a silent drop)
BAD = [
    ("garbage", "deadbeef1234", None),
    ("overlong frame", "41" * 80, None),
    ("unknown type", host_frame(0x7E, 1, b""), NakCode.UNKNOWN_TYPE),
    ("motor speed 11", host_frame(0x03, 1, bytes((11, 0, 0, 0))), NakCode.OUT_OF_RANGE),
    ("motor backward 15", host_frame(0x03, 1, bytes((0, 0x8F, 0, 0))), NakCode.OUT_OF_RANGE),
    ("motor reserved bits", host_frame(0x03, 1, bytes((0x20, 0, 0, 0))), NakCode.OUT_OF_RANGE),
    ("motors without deadline (v1 size)", host_frame(0x03, 1, bytes((1, 1))), NakCode.BAD_LENGTH),
    ("servo angle 181", host_frame(0x04, 1, bytes((0, 181))), NakCode.OUT_OF_RANGE),
    ("servo port 1 (one servo)", host_frame(0x04, 1, bytes((1, 90))), NakCode.OUT_OF_RANGE),
    ("lcd row 2", host_frame(0x06, 1, bytes((2, 0)) + b"hi"), NakCode.OUT_OF_RANGE),
    ("lcd column 16", host_frame(0x06, 1, bytes((0, 16)) + b"h"), NakCode.OUT_OF_RANGE),
    ("lcd past the row end", host_frame(0x06, 1, bytes((1, 12)) + b"12345"), NakCode.OUT_OF_RANGE),
    ("lcd control char", host_frame(0x06, 1, bytes((0, 0)) + b"\x07"), NakCode.OUT_OF_RANGE),
    ("lcd 17 chars", host_frame(0x06, 1, bytes((0, 0)) + b"x" * 17), NakCode.BAD_LENGTH),
    ("led 4 (four LEDs)", host_frame(0x05, 1, bytes((0x10, 0x10))), NakCode.OUT_OF_RANGE),
    ("report channel list fine, period 60001", host_frame(0x08, 1, bytes((0x61, 0xEA, 1, 0))),
     NakCode.OUT_OF_RANGE),
    ("watchdog 49 ms", host_frame(0x09, 1, bytes((49, 0))), NakCode.OUT_OF_RANGE),
    ("ping with payload", host_frame(0x02, 1, b"\x00"), NakCode.BAD_LENGTH),
    ("estop with payload (unsequenced)", host_frame(0x0A, 1, b"\x00"), NakCode.BAD_LENGTH),
    ("too short", _sealed(bytes((0x02, 1)), crc16(bytes((0x02, 1)))), None),
    # Structural in v2: dropped after the CRC, never NAKed, never feeding the watchdog.
    ("length byte says 1, payload 0", host_frame(0x02, 1, b"", length=1), None),
    ("length byte says 0, payload 2", host_frame(0x04, 1, bytes((0, 90)), length=0), None),
    ("v1 CRC (no final xor)", _sealed(_PING, crc16_ccitt(_PING)), None),
    ("0x01 inserted before the delimiter", _GOOD_PING[:-2] + "0100", None),
    ("trailing zero in the body", _sealed(_PING + b"\x00", crc16(_PING + b"\x00")), None),
]  # fmt: skip


@pytest.mark.parametrize(("name", "rx", "code"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_answered_as_reference(
    lockstep_board: HostBoard, name: str, rx: str, code: int | None
) -> None:
    ping = encode_host_frame(Ping(), 1).hex()
    steps = [
        {"boot": True},
        {"t": 0, "rx": SYNC},
        {"t": 1, "rx": rx},
        {"t": 2, "rx": "00" + ping},  # never stuck: the next frame is heard
    ]
    got = c_steps(lockstep_board, steps)
    assert got == python_steps(steps), name
    expected = "" if code is None else encode_board_frame(Nak(1, code, wire_crc(rx))).hex()
    assert got[2]["tx"] == expected
    assert got[2]["events"] == []  # a refused command changes nothing
    # Nothing consumed seq 1, neither a refusal nor a drop: the ping with seq 1 is the next.
    assert got[3]["tx"] == encode_board_frame(Ack(1)).hex()


def _chunk(rng: random.Random, seq: int) -> bytes:
    roll = rng.random()
    if roll < 0.55:
        data = bytearray(rng.randbytes(rng.randint(1, 12)))
        if rng.random() < 0.3:
            data[rng.randrange(len(data))] = 0
        return bytes(data)
    if roll < 0.75:  # a well-formed frame of any type and payload (sometimes a lying length)
        payload = rng.randbytes(rng.randint(0, 20))
        length = None if rng.random() < 0.9 else rng.randrange(26)
        return bytes.fromhex(host_frame(rng.randrange(0x0D), seq, payload, length))
    if roll < 0.9:  # a valid command, maybe damaged, maybe stale
        command = SetMotors(rng.randint(-10, 10), 0, rng.randrange(65536))
        frame = bytearray(encode_host_frame(command, seq))
        if rng.random() < 0.5:
            frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
        return bytes(frame)
    return bytes.fromhex(SYNC) if rng.random() < 0.3 else b"\x01" * rng.randint(20, 70)


def test_fuzz_100k_chunks_then_ping(lockstep_board: HostBoard) -> None:
    rng = random.Random(20260515)
    steps: list[dict[str, object]] = [{"boot": True}, {"t": 0, "rx": SYNC}]
    chunks = 0
    seq = 1
    for batch in range(200):
        parts = []
        for _ in range(500):
            parts.append(_chunk(rng, seq))
            seq = (seq + rng.choice((0, 1, 1, 2))) % 256
        chunks += len(parts)
        steps.append({"t": 1 + 7 * batch, "rx": b"".join(parts).hex()})
    assert chunks >= 100_000
    got = c_steps(lockstep_board, steps)  # type: ignore[arg-type]
    want = python_steps(steps)  # type: ignore[arg-type]
    for i, (a, b) in enumerate(zip(got, want, strict=True)):
        assert a == b, f"fuzz step {i} differs"
    # Still alive and in step: a fresh handshake and a ping are answered.
    t = 2000
    tail = [
        {"t": t, "rx": "00" + encode_host_frame(IdentifyRequest(1, 9), 0).hex()},
        {"t": t + 1, "rx": encode_host_frame(Ping(), 9).hex()},
    ]
    answer = c_steps(lockstep_board, tail)
    assert answer[1]["tx"] == encode_board_frame(Ack(9)).hex()
    assert lockstep_board.running
