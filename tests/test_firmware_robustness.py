"""Bad input to the host build: garbage, overlong frames, unknown types and out-of-range values
are answered as the Python reference answers them, and the parser never crashes or sticks. The
fuzz test feeds 100,000 random chunks in lockstep and compares every step with BoardEnd; the
damage campaign feeds 1,000,000 damaged frames per damage class to the C decoder and counts the
ones it wrongly accepts."""

from __future__ import annotations

import random
import subprocess
from pathlib import Path

import pytest
from firmware_support import fuzz_build, host_build, lockstep_board

from aksen_bridge.firmware import HostBuildProcess, drain_socket
from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    HOST_MESSAGES,
    Ack,
    Command,
    ConfigureReports,
    Direction,
    EmergencyStop,
    FrameDecoder,
    FrameError,
    Identify,
    IdentifyRequest,
    LcdText,
    Nak,
    NakCode,
    Ping,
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
)
from aksen_bridge.testing import BOOT_ID, c_steps, host_frame, python_steps, wire_crc

pytestmark = pytest.mark.parallel_safe

__all__ = ["fuzz_build", "host_build", "lockstep_board"]

SYNC = "00" + encode_host_frame(IdentifyRequest(3, 1), 0).hex()


def _sealed(body: bytes, crc: int) -> str:
    return (cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00").hex()


_PING = bytes((0x02, 1))
_GOOD_PING = _sealed(_PING, crc16(_PING))
_V2_PING = bytes((0x02, 1, 0))  # v2's length byte reads as a payload byte in v3

# (name, rx after the handshake, the NAK code expected, or None for a silent drop). The NAK names
# seq 1 for a sequenced or unknown type, seq 0 for an unsequenced one (it has no seq byte).
BAD = [
    ("garbage", "deadbeef1234", None),
    ("overlong frame", "41" * 80, None),
    ("unknown type", host_frame(0x7E, 1, b""), NakCode.UNKNOWN_TYPE),
    ("motor speed 11", host_frame(0x03, None, bytes((11, 0, 0))), NakCode.OUT_OF_RANGE),
    ("motor right speed 15", host_frame(0x03, None, bytes((0xF0, 0, 0))), NakCode.OUT_OF_RANGE),
    ("motors of v1 (2 bytes)", host_frame(0x03, None, bytes((1, 1))), NakCode.BAD_LENGTH),
    ("motors of v2 (4 bytes)", host_frame(0x03, None, bytes((1, 1, 0, 0))), NakCode.BAD_LENGTH),
    ("motors with a seq byte", host_frame(0x03, 1, bytes((1, 1, 0))), NakCode.BAD_LENGTH),
    # Taken, it would resync to next_seq 200, and the ping with seq 1 below would be a gap.
    ("identify request 00 03", host_frame(0x01, None, bytes((0, 3, 3, 200))), NakCode.OUT_OF_RANGE),
    ("identify request 01 02", host_frame(0x01, None, bytes((1, 2, 3, 200))), NakCode.OUT_OF_RANGE),
    ("identify request of v2 (2 bytes)", host_frame(0x01, None, bytes((2, 9))), NakCode.BAD_LENGTH),
    ("servo angle 181", host_frame(0x04, 1, bytes((0, 181))), NakCode.OUT_OF_RANGE),
    ("servo port 1 (one servo)", host_frame(0x04, 1, bytes((1, 90))), NakCode.OUT_OF_RANGE),
    ("lcd row 2", host_frame(0x06, 1, bytes((2, 0)) + b"hi"), NakCode.OUT_OF_RANGE),
    ("lcd column 16", host_frame(0x06, 1, bytes((0, 16)) + b"h"), NakCode.OUT_OF_RANGE),
    ("lcd past the row end", host_frame(0x06, 1, bytes((1, 12)) + b"12345"), NakCode.OUT_OF_RANGE),
    ("lcd control char", host_frame(0x06, 1, bytes((0, 0)) + b"\x07"), NakCode.OUT_OF_RANGE),
    ("lcd 17 chars", host_frame(0x06, 1, bytes((0, 0)) + b"x" * 17), NakCode.BAD_LENGTH),
    ("led 4 (four LEDs)", host_frame(0x05, 1, bytes((0x10, 0x10))), NakCode.OUT_OF_RANGE),
    (
        "report channel list fine, period 60001",
        host_frame(0x08, 1, bytes((0x61, 0xEA, 1, 0))),
        NakCode.OUT_OF_RANGE,
    ),
    ("watchdog 49 ms", host_frame(0x09, 1, bytes((49, 0))), NakCode.OUT_OF_RANGE),
    ("ping with payload", host_frame(0x02, 1, b"\x00"), NakCode.BAD_LENGTH),
    ("a v2 ping (length byte)", _sealed(_V2_PING, crc16(_V2_PING)), NakCode.BAD_LENGTH),
    ("estop with payload (unsequenced)", host_frame(0x0A, None, b"\x00"), NakCode.BAD_LENGTH),
    # Structural: dropped, never NAKed, never feeding the watchdog.
    ("too short", (cobs_encode(bytes((0x02, 1))) + b"\x00").hex(), None),
    ("sequenced type without its seq byte", host_frame(0x02, None, b""), None),
    ("unknown type without a seq byte", host_frame(0x7E, None, b""), None),
    ("v1 CRC (no final xor)", _sealed(_PING, crc16_ccitt(_PING)), None),
    ("0x01 inserted before the delimiter", _GOOD_PING[:-2] + "0100", None),
]


def _nak_seq(wire_hex: str) -> int:
    """The seq a NAK of this frame names: its seq byte, or 0 for an unsequenced type."""
    body = cobs_decode(bytes.fromhex(wire_hex).rstrip(b"\x00"))
    cls = HOST_MESSAGES.get(body[0])
    return body[1] if cls is None or cls.SEQUENCED else 0


@pytest.mark.parametrize(("name", "rx", "code"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_answered_as_reference(
    lockstep_board: HostBuildProcess, name: str, rx: str, code: int | None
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
    expected = b"" if code is None else encode_board_frame(Nak(_nak_seq(rx), code, wire_crc(rx)))
    assert got[2]["tx"] == expected.hex()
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
    if roll < 0.75:  # a well-formed frame of any type and payload, with or without a seq byte
        payload = rng.randbytes(rng.randint(0, 20))
        frame_seq = seq if rng.random() < 0.5 else None
        return bytes.fromhex(host_frame(rng.randrange(0x0D), frame_seq, payload))
    if roll < 0.9:  # a valid command, maybe damaged, maybe stale
        command = SetMotors(rng.randint(-10, 10), 0, rng.randrange(DEADLINE_MODULO))
        frame = bytearray(encode_host_frame(command, seq))
        if rng.random() < 0.5:
            frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
        return bytes(frame)
    return bytes.fromhex(SYNC) if rng.random() < 0.3 else b"\x01" * rng.randint(20, 70)


def test_fuzz_100k_chunks_then_ping(lockstep_board: HostBuildProcess) -> None:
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
        {"t": t, "rx": "00" + encode_host_frame(IdentifyRequest(3, 9), 0).hex()},
        {"t": t + 1, "rx": encode_host_frame(Ping(), 9).hex()},
    ]
    answer = c_steps(lockstep_board, tail)
    assert answer[1]["tx"] == encode_board_frame(Ack(9)).hex()
    assert lockstep_board.running


# --- the damage-class campaign -----------------------------------------------------------

DAMAGE_CLASSES = ("insert", "delete", "truncate", "bit flips", "shifted delimiter", "overwrite")
FRAMES_PER_CLASS = 1_000_000


def _base_frames(rng: random.Random, count: int = 2000) -> list[tuple[bytes, bytes]]:
    """Valid host frames of every kind: (wire with its delimiter, body with its CRC)."""
    out = []
    for _ in range(count):
        kind = rng.randrange(8)
        seq = rng.randrange(256)
        command: Command
        if kind == 0:
            command = Ping()
        elif kind == 1:
            left, right = rng.randint(-10, 10), rng.randint(-10, 10)
            command = SetMotors(left, right, rng.randrange(DEADLINE_MODULO))
        elif kind == 2:
            command = SetServo(0, rng.randrange(181))
        elif kind == 3:
            text = "".join(chr(rng.randint(32, 126)) for _ in range(rng.randint(1, 16)))
            command = LcdText(rng.randrange(2), 0, text)
        elif kind == 4:
            channels = tuple(sorted(rng.sample(range(16), rng.randint(0, 16))))
            command = ConfigureReports(rng.choice((0, 20, 100)), channels)
        elif kind == 5:
            command = SetWatchdog(rng.randint(50, 10_000))
        elif kind == 6:
            command = SetLeds(rng.randrange(16), rng.randrange(16))
        else:
            command, seq = IdentifyRequest(3, rng.randrange(256)), 0
        wire = encode_host_frame(command, seq)
        out.append((wire, cobs_decode(wire[:-1])))
    return out


def _damaged(cls: int, rng: random.Random, frames: list[tuple[bytes, bytes]]) -> bytes:
    """One record for aksen-fuzz: a frame damaged the way class ``cls`` damages (the C side
    appends one 0x00 after it, the next frame's leading delimiter)."""
    wire, body = frames[rng.randrange(len(frames))]
    n = len(wire)  # the last byte is the delimiter
    if cls == 0:  # a byte inserted anywhere before the delimiter
        pos = rng.randrange(n)
        damaged = wire[:pos] + bytes((rng.randrange(256),)) + wire[pos:]
    elif cls == 1:  # a byte lost
        pos = rng.randrange(n - 1)
        damaged = wire[:pos] + wire[pos + 1 :]
    elif cls == 2:  # the frame cut short, then a delimiter
        damaged = wire[: rng.randrange(1, n - 1)] + b"\x00"
    elif cls == 3:  # 1..3 bits flipped
        flipped = bytearray(wire)
        for bit in rng.sample(range((n - 1) * 8), rng.randint(1, 3)):
            flipped[bit >> 3] ^= 1 << (bit & 7)
        damaged = bytes(flipped)
    elif cls == 4:  # the delimiter early (the frame split) or late (run into the next one)
        if rng.random() < 0.5:
            k = rng.randrange(1, n - 1)
            damaged = wire[:k] + b"\x00" + wire[k:-1]
        else:
            other = frames[rng.randrange(len(frames))][0]
            damaged = wire[:-1] + other[: rng.randrange(1, len(other) - 1)] + b"\x00"
    else:  # one byte overwritten with another value (0x00 included)
        pos = rng.randrange(n - 1)
        overwritten = bytearray(wire)
        overwritten[pos] = (overwritten[pos] + rng.randrange(1, 256)) & 0xFF
        damaged = bytes(overwritten)
    return bytes((cls, len(damaged))) + damaged + bytes((len(body),)) + body


@pytest.mark.slow
def test_damage_classes_on_the_c_decoder(fuzz_build: Path) -> None:
    """1,000,000 damaged frames per class through the C decoder (aksen-fuzz, frame.c itself):
    at most 2^-16 of the frames that reach the CRC check are accepted as a frame that was not
    sent. About 15 s: Python makes the damage, C decodes it."""
    rng = random.Random(20261216)
    frames = _base_frames(rng)
    process = subprocess.Popen([str(fuzz_build)], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    assert process.stdin is not None
    for cls in range(len(DAMAGE_CLASSES)):
        for _ in range(FRAMES_PER_CLASS // 100_000):
            chunk = [_damaged(cls, rng, frames) for _ in range(100_000)]
            process.stdin.write(b"".join(chunk))
    out, _ = process.communicate(timeout=120)
    assert process.returncode == 0
    rows = {}
    for line in out.decode().splitlines():
        f = line.split()
        rows[int(f[1])] = {f[i]: int(f[i + 1]) for i in range(2, len(f), 2)}
    assert sorted(rows) == list(range(len(DAMAGE_CLASSES)))
    for cls, name in enumerate(DAMAGE_CLASSES):
        row = rows[cls]
        assert row["records"] == FRAMES_PER_CLASS
        assert row["reached"] > 0, name
        rate = row["accepted"] / row["reached"]
        print(
            f"{name}: {row['accepted']} of {row['reached']} frames that reached the CRC check "
            f"accepted (rate {rate:.2e}; {row['candidates']} frames judged)"
        )
        assert rate <= 2**-16, f"{name}: {row}"


# --- sending: a frame starts only when it fits ---------------------------------------------


def test_a_frame_starts_only_when_the_ring_has_room(host_build: Path) -> None:
    """The HAL plays the 8051's 32-byte transmit ring (one byte out per board ms) and drops what
    is put into it when full: the core must never do that. Bursts whose answers (Identify 22,
    Nak 9, Ack 6, the e-stop's report, the 1 ms stream of 27-byte reports) far outgrow the
    line wait in the receive buffer instead, and every answer comes, whole and in order; the
    stream's reports find the gaps between bursts, and each e-stop's report comes at once."""
    with HostBuildProcess(
        lockstep=True, boot_id=BOOT_ID, uart="socket", executable=host_build, tx_ring=32
    ) as board:
        assert board.uart is not None
        board.set_analog([10 * i for i in range(16)])
        sent: list[str] = []  # the answer expected for each frame, in order
        estops: list[int] = []  # board times at which an e-stop was sent
        out = bytearray()

        def step(t: int, frames: bytes = b"") -> None:
            assert board.uart is not None
            board.uart.sendall(frames)
            board.step(t)
            out.extend(drain_socket(board.uart))

        step(0, bytes.fromhex(SYNC))
        sent.append("identify")
        step(1, encode_host_frame(ConfigureReports(1, tuple(range(16))), 1))
        seq = 1
        t = 2
        for burst in range(60):
            frames = encode_host_frame(Ping(), (seq + 1) % 256)  # the next: an Ack at once
            frames += encode_host_frame(Ping(), (seq + 9) % 256)  # a gap: Nak SEQ_GAP
            sent += ["ack", "gap"]
            seq = (seq + 1) % 256
            frames += encode_host_frame(IdentifyRequest(3, (seq + 1) % 256), 0)
            sent.append("identify")
            if burst % 10 == 5:
                frames += encode_host_frame(EmergencyStop(), 0)  # answered by a report
                estops.append(t)
            step(t, frames)
            for _ in range(99):  # a host keeps to the receive window: a burst every 100 ms
                t += 1
                step(t)
            t += 1
        step(t, encode_host_frame(ConfigureReports(0, ()), (seq + 1) % 256))
        sent.append("ack")  # the stream is off: an Ack frame
        for _ in range(200):  # let the line drain: one byte a millisecond
            t += 1
            step(t)
        state = board.state()

    assert state.tx_dropped == 0, "the core put bytes into a full transmit ring"
    events = FrameDecoder(Direction.BOARD_TO_HOST).feed(bytes(out))
    assert not [e for e in events if isinstance(e, FrameError)]
    answers = []
    for m in events:
        if isinstance(m, Identify):
            answers.append("identify")
        elif isinstance(m, Ack):
            answers.append("ack")
        elif isinstance(m, Nak):
            assert m.code == NakCode.SEQ_GAP
            answers.append("gap")
    assert answers[0] == "identify"  # the boot's, unasked
    assert answers[1:] == sent
    reports = [m for m in events if isinstance(m, SensorReport)]
    assert len(reports) > 60 and all(len(r.analog) == 16 for r in reports)
    # Each e-stop's report goes out right behind the report on the line when its burst came
    # (27 bytes) and the burst's 37 bytes of answers ahead of it: no scheduled report between.
    first_hold = [next(r.time_ms for r in reports if r.time_ms >= t) for t in estops]
    delays = [r - t for r, t in zip(first_hold, estops, strict=True)]
    assert all(37 - 5 - 1 <= d <= 27 + 37 for d in delays), delays  # it fits at 5 left
    assert all(r.estop_hold for r in reports if r.time_ms >= estops[0])
