"""Fault hooks: each does what it says, seeded, and lockstep survives them."""

from __future__ import annotations

import itertools
import random

import pytest

from aksen_bridge.emulator import ByteFaults, CablePull, EventKind, FaultPlan
from aksen_bridge.emulator.faults import ByteFaultInjector
from aksen_bridge.emulator.scripted import open_loop
from aksen_bridge.emulator.uart import PacedLine
from aksen_bridge.testing import drive, quiet

pytestmark = pytest.mark.parallel_safe

DATA = bytes(range(256)) * 40  # 10240 bytes
PATTERN = open_loop([(500, 6, 6), (500, -6, -6)])


def inject(faults: ByteFaults, seed: int = 1) -> list[tuple[float, bytes]]:
    return ByteFaultInjector(faults, random.Random(seed)).apply(DATA)


def joined(pieces: list[tuple[float, bytes]]) -> bytes:
    return b"".join(p for _, p in pieces)


def test_drop_removes_about_the_given_share() -> None:
    out = joined(inject(ByteFaults(drop=0.1)))
    assert 0.08 < 1 - len(out) / len(DATA) < 0.12


def test_corrupt_flips_one_bit_per_damaged_byte() -> None:
    out = joined(inject(ByteFaults(corrupt=0.05)))
    assert len(out) == len(DATA)
    flips = [bin(a ^ b).count("1") for a, b in zip(DATA, out, strict=True) if a != b]
    assert 0.03 < len(flips) / len(DATA) < 0.07
    assert set(flips) == {1}


def test_duplicate_repeats_bytes_in_place() -> None:
    out = joined(inject(ByteFaults(duplicate=0.05)))
    assert 0.03 < len(out) / len(DATA) - 1 < 0.07
    deduped = bytearray()
    i = 0
    while i < len(out):  # DATA never repeats a byte, so every repeat is a duplicate
        deduped.append(out[i])
        i += 2 if i + 1 < len(out) and out[i + 1] == out[i] else 1
    assert bytes(deduped) == DATA


def test_delay_stalls_the_line() -> None:
    pieces = inject(ByteFaults(delay=0.001, delay_ms=40))
    assert joined(pieces) == DATA
    stalls = [s for s, _ in pieces if s]
    assert stalls and set(stalls) == {40.0}
    line = PacedLine(None)  # lockstep: no wire time, but a stall still holds bytes back
    line.push(b"ab", 0.0, 40.0)
    assert line.pop(39.0) == b"" and line.pop(40.0) == b"ab"


def test_faults_are_seeded() -> None:
    f = ByteFaults(drop=0.05, corrupt=0.05, duplicate=0.05, delay=0.01)
    assert inject(f, 7) == inject(f, 7)
    assert inject(f, 7) != inject(f, 8)


def test_corrupted_commands_are_seen_by_the_board_and_runs_repeat() -> None:
    plan = FaultPlan(to_board=ByteFaults(corrupt=0.02))
    first, host, _ = drive(quiet(faults=plan, boot_nonce=3), PATTERN, 3000)
    second, _, _ = drive(quiet(faults=plan, boot_nonce=3), PATTERN, 3000)
    assert first.summary["faults_to_board"]["corrupted"] > 5
    assert any(r.rx_error for r in host.reports)  # the board says it saw damaged frames
    assert first.summary == {**second.summary, "wall_s": first.summary["wall_s"]}


def test_lost_reports_do_not_stall_lockstep() -> None:
    # From 500 ms on: the scripted host does not retry a damaged handshake, the link does.
    plan = FaultPlan(to_host=ByteFaults(drop=0.02, duplicate=0.01), from_ms=500)
    result, host, _ = drive(quiet(faults=plan), PATTERN, 3000)
    assert result.summary["faults_to_host"]["dropped"] > 5
    assert len(host.reports) < result.summary["reports"]  # some never arrived whole
    assert host.errors  # the host's decoder saw the damage
    assert host.reports[-1].time_ms >= 2800  # the world went on to the end despite the losses
    assert result.audit["faults"]["to_host"]["dropped"] > 5


def test_pulled_cable_on_a_memory_pipe_loses_bytes_both_ways() -> None:
    plan = FaultPlan(cable_pulls=(CablePull(at_ms=1000, duration_ms=500),))
    result, host, _ = drive(quiet(faults=plan), PATTERN, 3000)
    times = [r.time_ms for r in host.reports]
    gap = [b - a for a, b in itertools.pairwise(times)]
    assert max(gap) >= 500  # no report while the cable was out
    kinds = [(e.kind, e.t_ms) for e in result.events]
    assert (EventKind.CABLE_PULLED, 1000) in kinds and (EventKind.CABLE_RESTORED, 1500) in kinds
    assert result.summary["lost_to_cable"] > 0
