"""Every structural damage class is caught at least as well as a random 16-bit check.

A million damaged frames per class go into the Python decoder, half reports (board to host),
half SetMotors (host to board). A frame that decodes into anything the receiver acts on is
wrongly accepted: for reports, one with the six analog values of the stream the host configured
(the host end drops any other count as a damaged frame: there is no length byte since v3). The
figure that counts is wrongly accepted per frame that reached the CRC check (COBS and the size
floor catch many damaged frames before it, which would flatter a per-frame rate): it must not
exceed 2^-16, the rate of a random 16-bit check alone. docs/protocol.md section 2.2 has the table
these tests produce.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import pytest
from conftest import random_report

from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    Direction,
    FrameDecoder,
    FrameError,
    SensorReport,
    SetMotors,
    encode_board_frame,
    encode_host_frame,
)

pytestmark = pytest.mark.parallel_safe

# The damage, given the generator, the frame and a maker of the frame sent after it.
Damage = Callable[[random.Random, bytes, Callable[[], bytes]], bytes]


def _insert(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    body = bytearray(wire[:-1])
    body.insert(rng.randrange(len(body) + 1), rng.randrange(1, 256))
    return bytes(body) + b"\x00"


def _insert_before_delimiter(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    # v1's hole: 0x01 here decodes as one trailing zero byte, which CCITT-FALSE accepted.
    return wire[:-1] + bytes((rng.choice((1, 1, 1, rng.randrange(1, 256))),)) + b"\x00"


def _delete(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    body = bytearray(wire[:-1])
    del body[rng.randrange(len(body))]
    return bytes(body) + b"\x00"


def _truncate(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    return wire[: rng.randrange(1, len(wire) - 1)] + b"\x00"


def _bit_flips(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    body = bytearray(wire[:-1])
    for _ in range(rng.randint(1, 3)):
        body[rng.randrange(len(body))] ^= 1 << rng.randrange(8)
    return bytes(body) + b"\x00"


def _shifted_delimiter(rng: random.Random, wire: bytes, following: Callable[[], bytes]) -> bytes:
    """Two frames back to back with the delimiter between them moved: the first loses its
    tail, or swallows the head of the next. What ends at the moved delimiter is the frame."""
    joined = wire[:-1] + following()[:-1]
    cut = len(wire) - 1 + rng.choice((-3, -2, -1, 1, 2, 3))
    return joined[:cut] + b"\x00"


def _overwrite(rng: random.Random, wire: bytes, _next: Callable[[], bytes]) -> bytes:
    body = bytearray(wire[:-1])
    for _ in range(rng.randint(1, len(body))):
        body[rng.randrange(len(body))] = rng.randrange(256)
    return bytes(body) + b"\x00"


CLASSES: dict[str, Damage] = {
    "insertion": _insert,
    "insertion before the delimiter": _insert_before_delimiter,
    "deletion": _delete,
    "truncation": _truncate,
    "bit flips": _bit_flips,
    "shifted delimiter": _shifted_delimiter,
    "bytes overwritten": _overwrite,
}


_STREAM_CHANNELS = 6  # conftest.random_report's, as the host configured the stream


def _report(rng: random.Random) -> bytes:
    return encode_board_frame(random_report(rng))


def _motors(rng: random.Random) -> bytes:
    command = SetMotors(rng.randint(-10, 10), rng.randint(-10, 10), rng.randrange(DEADLINE_MODULO))
    return encode_host_frame(command, rng.getrandbits(8))


def campaign(damage: Damage, frames: int, seed: int) -> tuple[int, int, int]:
    """(frames damaged, frames that reached the CRC check, frames wrongly accepted)."""
    rng = random.Random(seed)
    decoders = {
        True: FrameDecoder(Direction.BOARD_TO_HOST),
        False: FrameDecoder(Direction.HOST_TO_BOARD),
    }
    damaged = wrong = 0
    for i in range(frames):
        board = i % 2 == 0
        make = _report if board else _motors
        wire = make(rng)
        bad = damage(rng, wire, partial(make, rng))
        if bad == wire:
            continue
        damaged += 1
        # A leading delimiter, as after any idle gap: the damaged frame is judged on its own.
        for event in decoders[board].feed(b"\x00" + bad):
            if isinstance(event, FrameError):
                continue
            if isinstance(event, SensorReport) and len(event.analog) != _STREAM_CHANNELS:
                continue  # HostEnd._report_fits: not the configured stream's size
            wrong += 1
    checked = sum(d.checked for d in decoders.values())
    return damaged, checked, wrong


@pytest.mark.parametrize("name", CLASSES)
def test_damage_class_is_caught_at_least_as_well_as_a_random_16_bit_check_quick(
    name: str,
) -> None:
    damaged, checked, wrong = campaign(CLASSES[name], 20_000, seed=7)
    assert damaged >= 19_000
    # 20,000 frames are far too few to measure 2^-16; they catch a class that leaks often
    # (v1 let every "insertion before the delimiter" through).
    assert wrong <= 1, (name, damaged, checked, wrong)


def _half(args: tuple[str, int]) -> tuple[int, int, int]:
    name, seed = args
    return campaign(CLASSES[name], 500_000, seed)


@pytest.mark.slow
@pytest.mark.parametrize("name", CLASSES)
def test_a_million_damaged_frames_per_class(name: str) -> None:
    # Two halves on the machine's two cores; each half has its own seed.
    with ProcessPoolExecutor(2) as pool:
        halves = list(pool.map(_half, [(name, 20261216), (name, 20261217)]))
    damaged, checked, wrong = (sum(h[i] for h in halves) for i in range(3))
    assert damaged >= 990_000
    assert wrong <= checked / 65536, (name, damaged, checked, wrong)
