"""Property tests of the codec: round trips, resynchronisation, and the CRC's strength."""

from __future__ import annotations

import random

import pytest
from conftest import random_report
from hypothesis import given, settings
from hypothesis import strategies as st

from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    MAX_WIRE_FRAME,
    Ack,
    BoardMessage,
    Command,
    ConfigureReports,
    Direction,
    EmergencyStop,
    FrameDecoder,
    FrameError,
    Identify,
    IdentifyRequest,
    LcdClear,
    LcdText,
    Nak,
    Ping,
    Received,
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

pytestmark = pytest.mark.parallel_safe

u8 = st.integers(0, 255)
u16 = st.integers(0, 65535)
speed = st.integers(-10, 10)
lcd_text = st.integers(0, 15).flatmap(
    lambda col: st.tuples(
        st.integers(0, 1),
        st.just(col),
        st.text(st.characters(min_codepoint=32, max_codepoint=126), min_size=1, max_size=16 - col),
    )
)
commands: st.SearchStrategy[Command] = st.one_of(
    st.builds(IdentifyRequest, u8, u8),
    st.just(Ping()),
    st.builds(SetMotors, speed, speed, st.integers(0, DEADLINE_MODULO - 1)),
    st.builds(SetServo, st.integers(0, 7), st.integers(0, 180)),
    st.builds(SetLeds, u8, u8),
    lcd_text.map(lambda t: LcdText(*t)),
    st.just(LcdClear()),
    st.builds(
        ConfigureReports,
        st.one_of(st.just(0), st.integers(10, 60_000)),
        st.sets(st.integers(0, 15)).map(lambda s: tuple(sorted(s))),
    ),
    st.builds(SetWatchdog, st.integers(50, 10_000)),
    st.just(EmergencyStop()),
    st.just(Release()),
)
board_messages: st.SearchStrategy[BoardMessage] = st.one_of(
    st.builds(Identify, u8, u8, u8, u16, u8, u8, u8, u8, u8, u8, u8, u16, u8, u8, u8),
    st.builds(
        SensorReport,
        u16,
        u8,
        st.integers(0, 15),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        u8,
        st.lists(u8, max_size=16).map(tuple),
        st.booleans(),
    ),
    st.builds(Ack, u8),
    st.builds(Nak, u8, u8, u16),
)


@given(commands, u8)
def test_every_command_round_trips(command: Command, seq: int) -> None:
    wire = encode_host_frame(command, seq)
    assert len(wire) <= MAX_WIRE_FRAME
    assert wire.count(0) == 1 and wire.endswith(b"\x00")
    # An unsequenced command's frame has no seq byte: it arrives as seq 0.
    arrived = seq if command.SEQUENCED else 0
    received = Received(arrived, command, host_frame_crc(command, seq))
    assert FrameDecoder(Direction.HOST_TO_BOARD).feed(wire) == [received]


@given(board_messages)
def test_every_board_message_round_trips(message: BoardMessage) -> None:
    wire = encode_board_frame(message)
    assert len(wire) <= MAX_WIRE_FRAME
    assert FrameDecoder(Direction.BOARD_TO_HOST).feed(wire) == [message]


@given(st.binary(max_size=600))
def test_cobs_round_trips_and_removes_zeros(data: bytes) -> None:
    encoded = cobs_encode(data)
    assert 0 not in encoded
    assert len(encoded) <= len(data) + len(data) // 254 + 1
    assert cobs_decode(encoded) == data


@given(st.lists(board_messages, min_size=1, max_size=8), st.data())
def test_any_chunking_gives_the_same_events(
    messages: list[BoardMessage], data: st.DataObject
) -> None:
    stream = b"".join(encode_board_frame(m) for m in messages)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=10)))
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    events = []
    last = 0
    for cut in [*cuts, len(stream)]:
        events += decoder.feed(stream[last:cut])
        last = cut
    assert events == messages
    bytewise = FrameDecoder(Direction.BOARD_TO_HOST)
    assert [e for i in range(len(stream)) for e in bytewise.feed(stream[i : i + 1])] == messages


@given(st.binary(max_size=200), st.lists(board_messages, min_size=1, max_size=5))
def test_resynchronises_at_the_first_frame_after_garbage(
    garbage: bytes, messages: list[BoardMessage]
) -> None:
    # Garbage may run into the frame that follows it; a sender leads with a delimiter after
    # idle or errors so that frame survives too. Every later frame must come through.
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    decoder.feed(garbage)
    events = decoder.feed(b"\x00" + b"".join(encode_board_frame(m) for m in messages))
    assert events[-len(messages) :] == messages
    assert all(isinstance(e, FrameError) for e in events[: -len(messages)])


@given(st.binary(max_size=400))
@settings(max_examples=300)
def test_nothing_but_events_come_out_of_random_bytes(data: bytes) -> None:
    for direction in Direction:
        decoder = FrameDecoder(direction)
        whole = decoder.feed(data)
        for event in whole:
            assert isinstance(event, (FrameError, BoardMessage, Received))
        bytewise = FrameDecoder(direction)
        assert [e for i in range(len(data)) for e in bytewise.feed(data[i : i + 1])] == whole


def _corrupt(rng: random.Random, wire: bytes) -> bytes:
    """Damage a frame (delimiter excluded): 1-3 flipped bits, or random bytes overwritten."""
    body = bytearray(wire[:-1])
    if rng.random() < 0.5:
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(len(body))
            body[i] ^= 1 << rng.randrange(8)
    else:
        for _ in range(rng.randint(1, len(body))):
            body[rng.randrange(len(body))] = rng.randrange(256)
    return bytes(body)


def corruption_batch(seed: int, frames: int) -> tuple[int, int]:
    """Corrupt ``frames`` random reports; returns (frames actually changed, wrongly accepted)."""
    rng = random.Random(seed)
    changed = wrong = 0
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    for _ in range(frames):
        original = random_report(rng)
        wire = encode_board_frame(original)
        damaged = _corrupt(rng, wire)
        if damaged == wire[:-1]:
            continue
        changed += 1
        wrong += sum(
            not isinstance(e, FrameError) for e in decoder.feed(b"\x00" + damaged + b"\x00")
        )
    return changed, wrong


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=50, deadline=None)
def test_corrupted_frames_are_dropped_as_errors(seed: int) -> None:
    changed, wrong = corruption_batch(seed, 200)
    # One CRC-16 lets about 1 random corruption in 65,536 through: in 200, more than one
    # accepted frame would be a broken check, not bad luck.
    assert wrong <= 1, (changed, wrong)


def test_100k_corrupted_frames_accepted_only_as_crc_strength_allows() -> None:
    changed, wrong = corruption_batch(20261213, 100_000)
    assert changed >= 99_000
    # Expected at most changed / 65536 ~ 1.5; 6 is far beyond any plausible run of bad luck
    # (Poisson tail below 1e-3) yet far below what a missing or weak check would let through.
    assert wrong <= 6, wrong


def _crc_bitwise(data: bytes, xorout: int) -> int:
    """CRC-16 (poly 0x1021, init 0xFFFF) bit by bit, straight from its definition."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc ^ xorout


def test_crc_check_values() -> None:
    assert crc16(b"123456789") == 0xD64E  # CRC-16/GENIBUS, the v2 frame check
    assert crc16_ccitt(b"123456789") == 0x29B1  # CRC-16/CCITT-FALSE, v1's


@given(st.binary(max_size=64))
def test_crc_matches_the_bitwise_definition(data: bytes) -> None:
    assert crc16(data) == _crc_bitwise(data, 0xFFFF)
    assert crc16_ccitt(data) == _crc_bitwise(data, 0)


@given(st.binary(min_size=1, max_size=28), st.integers(1, 4))
def test_trailing_zeros_do_not_pass_the_check(data: bytes, zeros: int) -> None:
    # v1's check had residue zero: a frame plus zero bytes still checked. v2's must not.
    crc = crc16(data)
    sealed = data + bytes((crc >> 8, crc & 0xFF))
    padded = sealed + bytes(zeros)
    assert crc16(padded[:-2]) != (padded[-2] << 8 | padded[-1])
