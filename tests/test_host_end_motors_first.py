"""Motors first on the wire: in every control cycle SetMotors leads whatever else goes out
(servo, LCD, settings), LCD frames wait for room rather than hold up the next cycle's motors,
and a newer LCD text replaces an unsent one. The host end on a fake clock (testing.FakeClockSim),
and a whole lockstep delivery read back from its run record."""

from __future__ import annotations

import asyncio
import math
from pathlib import Path

import pytest

from aksen_bridge.benchmarks.link import _cycles
from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import Replay
from aksen_bridge.emulator.machine import Machine
from aksen_bridge.job import run_on_emulator
from aksen_bridge.protocol import (
    ConfigureReports,
    Direction,
    FrameDecoder,
    HostType,
    LcdClear,
    LcdText,
    Received,
    SensorReport,
    SetMotors,
    SetServo,
    encode_host_frame,
)
from aksen_bridge.protocol.host import CommandSuperseded, HostEvent, ReportArrived
from aksen_bridge.testing import FakeClockSim, acked, connected

pytestmark = pytest.mark.parallel_safe

CHANNELS = (0, 2, 4, 6, 8, 10)
MOTORS_BYTES = len(encode_host_frame(SetMotors(0, 0, 0), 0))  # 8 since protocol v3
MOTORS_S = MOTORS_BYTES * 10 / 9600  # a SetMotors frame's time on a 9600-baud line


def _wire(sim: FakeClockSim) -> list[tuple[float, int]]:
    """Record (time written, frame type) of every frame the host writes."""
    written: list[tuple[float, int]] = []
    send = sim.up.send

    def spy(data: bytes, now: float) -> None:
        for event in FrameDecoder(Direction.HOST_TO_BOARD).feed(data):
            if isinstance(event, Received):
                written.append((now, event.command.TYPE))
        send(data, now)

    sim.up.send = spy  # type: ignore[method-assign]
    return written


def _by_cycle(
    written: list[tuple[float, int]], reports: list[float]
) -> list[tuple[float, list[int]]]:
    """The frames written from each report's arrival up to the next one's. (A write at the
    arrival's instant may be a float's rounding before it: 16277.999999999998 for 16278.)"""
    cycles = []
    eps = 1e-6
    for i, start in enumerate(reports):
        end = reports[i + 1] if i + 1 < len(reports) else float("inf")
        cycles.append((start, [kind for t, kind in written if start - eps <= t < end - eps]))
    return cycles


def test_set_motors_leads_every_cycle_whatever_was_submitted_before_it() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    reports: list[float] = []
    cycle = 0

    def pilot(sim: FakeClockSim, event: HostEvent) -> None:
        # The worst order a caller can use: everything else first, the motors last.
        nonlocal cycle
        if not isinstance(event, ReportArrived) or not event.configured:
            return
        cycle += 1
        reports.append(sim.now)
        if cycle % 5 == 0:
            sim.host.submit(SetServo(0, 10 + cycle % 30), sim.now)
        if cycle % 3 == 0:
            sim.host.submit(LcdText(cycle % 2, cycle % 14, f"{cycle % 100:02d}"), sim.now)
        if cycle % 70 == 0:  # (a ConfigureReports restarts the board's report schedule)
            sim.host.submit(ConfigureReports(20, CHANNELS), sim.now)
        sim.host.submit(SetMotors(cycle % 10, 10 - cycle % 10, 0), sim.now)

    written = _wire(sim)
    sim.on_event = pilot
    sim.run(3.0)
    cycles = _by_cycle(written, reports)
    assert len(cycles) > 120
    busy = [kinds for _, kinds in cycles if len(kinds) > 1]
    assert len(busy) > 40  # the claim is tested on many cycles with more than one frame
    assert all(kinds[0] == HostType.SET_MOTORS for kinds in busy), busy
    # Each cycle's motors went out as its report arrived, or at most 4 ms later: what the
    # cycle before sent behind its motors had (nearly) left the line.
    # The host hands the OS one frame at a time (an e-stop must not queue behind more), so a
    # write time is a line time. After the ConfigureReports at cycle 70 restarts the board's
    # schedule its reports (95 % of the board's line at this period) slip against the host's
    # prediction, and a frame sent into a predicted gap can still hold the motors for what is
    # left of it: at most one short frame then.
    motors_at = [t for t, kind in written if kind == HostType.SET_MOTORS]
    delays = [min(t - start for t in motors_at if t >= start) for start, _ in cycles[:-1]]
    assert max(delays[:68]) <= 0.004 + 1e-9
    assert max(delays) <= MOTORS_S + 0.004 + 1e-9
    assert sum(delays) / len(delays) <= 0.003  # on average well inside the 4 ms slack
    # And nothing else was lost on the way: every servo, LCD and settings frame was acked.
    # (One frame at a time leaves fewer gaps: the last few may still wait when the run ends.)
    lcds = [c for _, c in sim.applied(LcdText)]
    assert len(lcds) + sim.host.waiting >= len(cycles) // 3 - 1


def test_lcd_frames_wait_for_room_behind_the_motors_and_never_delay_the_next_cycle() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    reports: list[float] = []

    def pilot(sim: FakeClockSim, event: HostEvent) -> None:
        if isinstance(event, ReportArrived) and event.configured:
            reports.append(sim.now)
            sim.host.submit(SetMotors(4, 4, 0), sim.now)
            if len(reports) % 4 == 1:  # a small text: fits behind this cycle's motors
                sim.host.submit(LcdText(0, 0, "ab"), sim.now)

    written = _wire(sim)
    sim.on_event = pilot
    sim.run(2.0)
    lcd_at = [t for t, kind in written if kind == HostType.LCD_TEXT]
    assert len(lcd_at) >= len(reports) // 4 - 1
    for _, kinds in _by_cycle(written, reports):
        assert kinds[:1] == [HostType.SET_MOTORS]
    # Each LCD frame went right behind its cycle's motors, once they had left the line (one
    # frame at a time), and had left it too (8 + 10 bytes) by the time the next report came,
    # give or take the host end's 4 ms.
    for t in lcd_at:
        assert any(0 <= t - (r + MOTORS_S) < 0.002 for r in reports), t  # the clock's 1 ms
        nxt = min((r for r in reports if r > t), default=None)
        if nxt is not None:
            assert t + MOTORS_S <= nxt + 0.004 + 1e-9


def test_a_whole_lcd_row_is_held_while_the_loop_runs_but_not_starved() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sent_at: list[float] = []

    def pilot(sim: FakeClockSim, event: HostEvent) -> None:
        if isinstance(event, ReportArrived) and event.configured:
            sim.host.submit(SetMotors(4, 4, 0), sim.now)

    written = _wire(sim)
    sim.on_event = pilot
    sim.run(0.1)
    decided = sim.now
    row = sim.submit(LcdText(1, 0, "x" * 16))  # 24 bytes: more than a cycle has room for
    sim.run(0.5)
    sent_at = [t for t, kind in written if kind == HostType.LCD_TEXT]
    assert acked(sim, row) and len(sent_at) == 1
    # Held back (it would delay the next motors by 17 ms), but sent once it waited 0.2 s.
    assert 0.2 - 0.001 <= sent_at[0] - decided <= 0.2 + 0.021
    # Without a control loop (no motors answering the reports) it goes at once.
    idle = connected(FakeClockSim(), period_ms=20)
    idle_written = _wire(idle)
    idle.run(0.1)
    at = idle.now
    idle.submit(LcdText(1, 0, "x" * 16))
    assert [t for t, kind in idle_written if kind == HostType.LCD_TEXT] == [at]


def test_a_newer_lcd_text_replaces_an_unsent_one_it_overwrites() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    host, now = sim.host, sim.now
    host.submit(SetServo(0, 30), now)  # the line is busy: the LCD frames below wait
    old = host.submit(LcdText(0, 0, "a" * 16), now)
    part = host.submit(LcdText(0, 4, "bb"), now)  # overwritten by the row below
    other_row = host.submit(LcdText(1, 0, "kept"), now)
    newer = host.submit(LcdText(0, 0, "c" * 16), now)
    beside = host.submit(LcdText(0, 10, "dddddd"), now)  # overlaps "c"*16 only: both kept
    sim.run(0.3)
    superseded = [e.handle for _, e in sim.of(CommandSuperseded)]  # type: ignore[attr-defined]
    assert superseded == [old, part]
    assert all(acked(sim, h) for h in (other_row, newer, beside))
    assert [c for _, c in sim.applied(LcdText)] == [
        LcdText(1, 0, "kept"),
        LcdText(0, 0, "c" * 16),
        LcdText(0, 10, "dddddd"),
    ]
    assert host.counters["superseded"] == 2
    # LcdClear wipes every text queued before it; one submitted after it stays.
    host.submit(SetServo(0, 40), sim.now)
    before = host.submit(LcdText(1, 0, "gone"), sim.now)
    host.submit(LcdClear(), sim.now)
    after = host.submit(LcdText(1, 0, "new"), sim.now)
    sim.run(0.3)
    assert before in [e.handle for _, e in sim.of(CommandSuperseded)]  # type: ignore[attr-defined]
    assert acked(sim, after)
    assert [type(c).__name__ for _, c in sim.board.applied][-2:] == ["LcdClear", "LcdText"]


@pytest.mark.slow  # a whole delivery, about 2 s
def test_set_motors_leads_every_cycle_of_a_whole_lockstep_delivery(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The wire's entry: what the host wrote, when (world ms), as the machine takes it.
    written: list[tuple[float, int]] = []
    take = Machine.from_host

    def spy(machine: Machine, data: bytes, at_ms: float | None = None) -> None:
        for event in FrameDecoder(Direction.HOST_TO_BOARD).feed(data):
            if isinstance(event, Received):
                written.append((at_ms if at_ms is not None else machine.now, event.command.TYPE))
        take(machine, data, at_ms)

    monkeypatch.setattr(Machine, "from_host", spy)
    record = tmp_path / "run.jsonl"
    result, _ = asyncio.run(run_on_emulator(catalogue.course("single", "A"), seed=3, record=record))
    assert result.success, result.failure
    cycles = _by_cycle(written, _report_arrivals(record))
    assert len(cycles) > 1000
    # (The wind-down's last frames, the stream turned off and the LCD, are no control cycle.)
    busy = [kinds for _, kinds in cycles if len(kinds) > 1 and HostType.SET_MOTORS in kinds]
    assert len(busy) > 50  # the claw and the LCD went out too, after the motors
    assert all(kinds[0] == HostType.SET_MOTORS for kinds in busy), busy
    kinds = [kind for _, kind in written]
    assert kinds.count(HostType.SET_SERVO) >= 1 and kinds.count(HostType.LCD_TEXT) > 10
    # On the board's side: no cycle's SetMotors came later than 4 ms behind the floor.
    latencies = [ms for ms, _ in _cycles(record)]
    floor = (SensorReport.wire_size(6) + MOTORS_BYTES) * 10 / 9600 * 1000
    assert max(latencies[5:]) <= math.ceil(floor) + 4


def _report_arrivals(record: Path) -> list[float]:
    decoder = FrameDecoder(Direction.BOARD_TO_HOST)
    out = []
    for frame in Replay(record).frames():
        if frame["dir"] == "to_host":
            for event in decoder.feed(bytes.fromhex(frame["hex"])):
                if isinstance(event, SensorReport):
                    out.append(float(frame["t"]))
    return out
