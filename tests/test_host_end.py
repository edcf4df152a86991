"""The host end against the board end on a fake clock: handshake, retransmits, window, pacing,
deadlines, refusals, resets, keepalive, versions. No sleeps, no I/O (testing.FakeClockSim)."""

from __future__ import annotations

import pytest

from aksen_bridge.protocol import (
    Direction,
    FrameDecoder,
    LcdText,
    NakCode,
    Ping,
    Received,
    SetLeds,
    SetMotors,
    SetServo,
    SetWatchdog,
)
from aksen_bridge.protocol.host import (
    BoardReset,
    CommandExpired,
    CommandRefused,
    CommandSuperseded,
    Connected,
    GaveUp,
    HostPhase,
    HostSettings,
    LinkDown,
    NoAnswer,
    RttEstimator,
    VersionRefused,
    WirePacer,
)
from aksen_bridge.testing import FakeClockSim, acked, connected

pytestmark = pytest.mark.parallel_safe


def test_handshake_retries_doubling_up_to_250_ms_and_gives_up_after_5_s() -> None:
    sim = FakeClockSim()
    sim.board.mute = True
    sim.connect()
    sim.run(6.0)
    # at 0, 0.1, 0.3, then every 0.25 s (0.55 .. 4.8): on a noisy line tries decide, and a
    # silent board costs 10 bytes per 250 ms
    assert sim.host.counters["handshakes"] == 3 + 18
    ((t, event),) = sim.of(NoAnswer)
    assert t == pytest.approx(5.0, abs=0.002)
    assert "no answer from the board within 5 s" in event.why  # type: ignore[attr-defined]
    assert "9600 baud" in event.why  # type: ignore[attr-defined]
    assert sim.host.phase is HostPhase.DOWN


def test_a_handshake_lost_in_noise_says_the_line_is_noisy() -> None:
    sim = FakeClockSim(damage=0.4)  # bytes arrive, but hardly a frame survives
    sim.connect()
    sim.run(6.0)
    # The board is there, the line noisy: past the 5 s of a silent board it keeps trying,
    # at the first retry's pace, until give_up_s.
    assert not sim.of(NoAnswer)
    tries = sim.host.counters["handshakes"]
    assert tries >= 50  # at 100 ms; doubling to 250 ms would have made about 25
    sim.run(4.5)
    ((_, event),) = sim.of(NoAnswer)
    assert event.why.startswith("no answer from the board within 10 s")  # type: ignore[attr-defined]
    assert "damaged frames arrived, no good one: the line is noisy" in event.why  # type: ignore[attr-defined]
    assert "9600 baud" in event.why  # type: ignore[attr-defined]


def test_handshake_reads_identify_and_applies_commands_once() -> None:
    sim = connected(FakeClockSim())
    ((_, event),) = sim.of(Connected)
    assert event.identify.boot_id == 0x1234  # type: ignore[attr-defined]
    handle = sim.submit(SetMotors(4, -4, 0))
    sim.run(0.2)
    assert acked(sim, handle)
    assert sim.board.motors == (4, -4)
    assert len(sim.applied(SetMotors)) == 1


def test_rto_follows_the_round_trip_and_karn_skips_resent_frames() -> None:
    rtt = RttEstimator(0.025, 1.0)
    assert rtt.rto_s == 0.25  # no sample yet: a quarter of the ceiling
    rtt.sample(0.010)
    assert rtt.rto_s == pytest.approx(0.030)  # 10 ms + 4 x 5 ms
    rtt.timed_out()
    assert rtt.rto_s == pytest.approx(0.060)
    for _ in range(10):
        rtt.timed_out()
    assert rtt.rto_s == 1.0
    sim = connected(FakeClockSim())
    samples = sim.host.rtt.samples
    sim.up.cut = True
    handle = sim.submit(SetServo(0, 10))
    sim.run(0.1)
    sim.up.cut = False
    sim.run(0.5, until=lambda: acked(sim, handle))
    assert acked(sim, handle) and sim.host.counters["retransmits"] >= 1
    assert sim.host.rtt.samples == samples  # the retransmitted frame gave no sample


def test_rto_floor_covers_a_report_period_while_the_stream_runs() -> None:
    sim = connected(FakeClockSim(), period_ms=50)
    frame_s = 32 * 10 / 9600
    assert sim.host.rtt.floor_s == pytest.approx(0.050 + 2 * frame_s)
    sim.run(2.0)
    assert sim.host.counters["retransmits"] == 0


def test_window_caps_unacknowledged_frames() -> None:
    sim = connected(FakeClockSim(HostSettings(baudrate=None, window=4), baudrate=None))
    sim.board.mute = True  # no acks come back
    for i in range(10):
        sim.submit(SetServo(0, i))
    sim.run(0.005)
    assert sim.host.in_flight == 4
    assert sim.host.waiting == 6
    with pytest.raises(ValueError, match="window"):
        HostSettings(window=128)


def test_pacing_keeps_the_wire_backlog_within_one_frame() -> None:
    sim = connected(FakeClockSim())
    worst = 0.0
    for row in range(20):
        sim.host.submit(LcdText(row % 2, 0, f"row {row:<12}"), sim.now)
    for _ in range(800):
        sim._host_turn()
        worst = max(worst, sim.up.backlog_s - sim.now)
        sim.run(0.001)
    assert sim.host.waiting == 0
    assert worst <= 33 * 10 / 9600  # never more than about one maximal frame queued
    pacer = WirePacer(9600)
    assert pacer.free(0.0)  # any one frame on an idle line
    pacer.put(20, 0.0)
    assert not pacer.free(0.0)
    assert pacer.ready_at(0.0) == pytest.approx(20 * 10 / 9600, abs=1e-5)
    assert not pacer.free(19 * 10 / 9600)  # one byte left: nothing stacks behind it
    assert pacer.free(20 * 10 / 9600 + 1e-6)
    unpaced = WirePacer(None)
    unpaced.put(10_000, 0.0)
    assert unpaced.free(0.0)


def test_a_newer_set_motors_supersedes_one_not_yet_sent() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.host.submit(LcdText(0, 0, "x" * 16), sim.now)  # occupies the line
    first = sim.host.submit(SetMotors(1, 1, 0), sim.now)
    second = sim.host.submit(SetMotors(2, 2, 0), sim.now)
    sim._host_turn()
    sim.run(0.2)
    assert any(isinstance(e, CommandSuperseded) and e.handle is first for _, e in sim.events)
    assert acked(sim, second) and sim.board.motors == (2, 2)


def test_set_motors_carries_its_deadline_and_a_waiting_one_expires_unsent() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.run(0.05)
    decided = sim.now
    sim.submit(SetMotors(3, 3, 0))
    sim.run(0.1)
    ((_, command),) = sim.applied(SetMotors)
    board_decided = sim.board.ms(decided)
    assert command.deadline_ms == pytest.approx(board_decided + 100, abs=25)  # type: ignore[attr-defined]
    assert command.deadline_ms <= board_decided + 100  # type: ignore[attr-defined]
    # A full window never holds the motors back (they are not sequenced); a slow line can: at
    # 600 baud a 16-character LCD row holds the wire for over 400 ms, past the deadline.
    slow = FakeClockSim(HostSettings(baudrate=600), baudrate=600)
    connected(slow, period_ms=200)
    slow.submit(LcdText(0, 0, "x" * 16))
    handle = slow.submit(SetMotors(5, 5, 0))
    slow.run(1.0)
    assert any(isinstance(e, CommandExpired) and e.handle is handle for _, e in slow.events)
    assert not slow.applied(SetMotors)


def test_a_full_window_does_not_hold_the_motors_back() -> None:
    small = FakeClockSim(HostSettings(baudrate=9600, window=1))
    connected(small, period_ms=20)
    small.up.cut = True
    small.submit(SetServo(0, 5))  # lost: unacked, the window stays full
    small.run(0.05)
    assert small.host.in_flight == 1
    small.host.submit(SetMotors(5, 5, 0), small.now)
    sent = FrameDecoder(Direction.HOST_TO_BOARD).feed(small.host.poll(small.now))
    assert [type(e.command) for e in sent if isinstance(e, Received)] == [SetMotors]
    assert small.host.in_flight == 1  # sent outside the window, never to be resent


def test_refusal_renumbers_the_later_commands_and_a_stale_nak_is_ignored() -> None:
    sim = connected(FakeClockSim(HostSettings(baudrate=None), baudrate=None))
    a = sim.host.submit(SetServo(0, 5), sim.now)
    bad = sim.host.submit(SetServo(3, 10), sim.now)  # the stub has one servo: OUT_OF_RANGE
    c = sim.host.submit(SetWatchdog(400), sim.now)
    d = sim.host.submit(SetServo(0, 20), sim.now)
    sim._host_turn()
    sim.run(0.2)
    refused = [e for _, e in sim.of(CommandRefused)]
    assert [(e.handle, e.code) for e in refused] == [(bad, NakCode.OUT_OF_RANGE)]  # type: ignore[attr-defined]
    assert all(acked(sim, h) for h in (a, c, d))
    assert [cmd for _, cmd in sim.board.applied] == [SetServo(0, 5), SetServo(0, 20)]
    assert sim.board.end.ttl_ms == 400
    # A NAK naming a frame that is no longer outstanding changes nothing.
    from aksen_bridge.protocol import Nak, encode_board_frame

    before = sim.host.counters["naks"]
    sim.host.receive(encode_board_frame(Nak(sim.host.next_seq, 3, 0xBEEF)), sim.now)
    assert sim.host.counters["naks"] == before + 1 and sim.host.connected


def test_reset_by_boot_id_reapplies_settings_servo_leds_and_lcd() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    for command in (SetServo(0, 40), SetLeds(0b11, 0b01), LcdText(1, 0, "hello")):
        sim.submit(command)
    sim.run(0.3)
    sim.reset_board(0x9999)
    sim.run(1.0)
    resets = sim.of(BoardReset)
    assert len(resets) == 1 and "boot id" in resets[0][1].why  # type: ignore[attr-defined]
    end = sim.board.end
    assert end.synced and end.period_ms == 20
    after = [c for t, c in sim.board.applied if t > resets[0][0]]
    assert SetServo(0, 40) in after and SetLeds(0b11, 0b01) in after
    assert LcdText(1, 0, "hello" + " " * 11) in after


def test_reset_seen_by_time_running_backwards_and_by_not_synced() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.run(0.5)
    # A board whose clock restarted but that otherwise looks the same (no Identify seen).
    old = sim.board.end
    sim.reset_board(old.boot_id)
    new = sim.board.end
    new.data_to_send()
    new.synced, new.last_seq, new.period_ms, new.channels = True, old.last_seq, 20, old.channels
    sim.run(0.3)
    assert any("backwards" in e.why for _, e in sim.of(BoardReset))  # type: ignore[attr-defined]
    sim2 = connected(FakeClockSim(), period_ms=20)
    sim2.down.cut = True  # the boot Identify is lost
    sim2.reset_board(0x4242)
    sim2.run(0.05)
    sim2.down.cut = False
    sim2.submit(SetServo(0, 1))
    sim2.run(1.0)
    assert sim2.of(BoardReset) and sim2.board.end.synced and sim2.board.end.period_ms == 20


def test_unasked_identify_is_a_reset() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.board.end.boot()  # same boot id, but unasked (last_seq 0)
    sim.board.end.last_seq = 0
    sim.run(0.5)
    assert any("unasked" in e.why for _, e in sim.of(BoardReset))  # type: ignore[attr-defined]


def test_keepalive_with_reports_off_keeps_a_healthy_board_connected() -> None:
    sim = connected(FakeClockSim())
    first = sim.submit(SetMotors(2, 2, 0))
    sim.run(2.0)
    second = sim.submit(SetMotors(3, 3, 0))
    sim.run(0.2)
    assert acked(sim, first) and acked(sim, second)
    assert not sim.of(LinkDown)
    assert sim.host.counters["keepalives"] >= 15
    assert sim.board.motors == (3, 3)


@pytest.mark.parametrize("start", [0.79, 1.23, 2.07, 3.3, 4.51])
def test_a_poll_at_next_deadline_moves_the_deadline_on(start: float) -> None:
    """A virtual clock jumps to exactly ``next_deadline()``: if poll there does nothing (the
    keepalive checked ``now - last_tx >= 0.1`` while the deadline was ``last_tx + 0.1``, and
    0.89 - 0.79 < 0.1 in floating point), the clock never moves again and lockstep hangs."""
    sim = connected(FakeClockSim())
    sim.run(start - sim.now - 0.2)  # healthy, reports off, nothing waiting
    host = sim.host
    before = host.counters["keepalives"]
    now = start
    for _ in range(5):  # 0.5 s: well within the 1 s after which the silent board is lost
        host.poll(now)
        deadline = host.next_deadline()
        assert deadline is not None and deadline > now, f"stuck at {now!r}"
        now = deadline
    assert host.counters["keepalives"] - before >= 2


def test_silence_with_reports_on_is_link_loss_and_then_giving_up() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.board.mute = True
    sim.run(1.2)
    ((t, _),) = sim.of(LinkDown)
    assert t == pytest.approx(1.0 + sim.now - 1.2, abs=0.05)
    sim.connect()  # the driver reopened the transport; the board stays mute
    sim.run(10.0)
    assert sim.of(GaveUp) and sim.host.phase is HostPhase.ENDED


def test_a_board_speaking_another_version_is_refused() -> None:
    sim = FakeClockSim()
    sim.board.version_patch = 9
    sim.connect()
    sim.run(1.0)
    ((_, event),) = sim.of(VersionRefused)
    assert "board speaks protocol 9, this host speaks 3" in event.why  # type: ignore[attr-defined]


def test_a_v1_board_is_recognised_and_named() -> None:
    from aksen_bridge.protocol import cobs_encode, crc16_ccitt

    sim = connected(FakeClockSim(HostSettings(baudrate=None), baudrate=None))
    host = type(sim.host)(HostSettings())
    host.connect(0.0)
    out = host.poll(0.0) + host.poll(0.3)
    assert out.count(b"\x00\x02\x01") or len(out) > 12  # the second try adds a v1 request
    body = bytes((0x80, 1, 1, 0)) + bytes(14)
    crc = crc16_ccitt(body)
    frame = cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00"
    events = host.receive(frame, 0.31)
    refused = [e for e in events if isinstance(e, VersionRefused)]
    assert refused and "board speaks protocol 1, this host speaks 3" in refused[0].why


def test_a_v2_board_answers_the_v3_request_and_is_named() -> None:
    from aksen_bridge.protocol import cobs_decode, cobs_encode, crc16

    host = type(connected(FakeClockSim()).host)(HostSettings())
    host.connect(0.0)
    out = host.poll(0.0)
    # What a v2 board reads: type, seq 0, length 2, then host version and next seq.
    body = cobs_decode(out.strip(b"\x00"))
    assert body[:3] == bytes((0x01, 0, 2)) and body[3] == 3
    v2_body = bytes((0x80, 17, 2, 1, 0)) + bytes(14)  # a v2 Identify: its length byte, then v2
    crc = crc16(v2_body)
    frame = cobs_encode(v2_body + bytes((crc >> 8, crc & 0xFF))) + b"\x00"
    events = host.receive(frame, 0.01)
    refused = [e for e in events if isinstance(e, VersionRefused)]
    assert refused and "board speaks protocol 2, this host speaks 3" in refused[0].why


def test_pings_measure_the_round_trip() -> None:
    sim = connected(FakeClockSim())
    for _ in range(5):
        sim.submit(Ping())
        sim.run(0.05)
    assert sim.host.rtt.srtt_s is not None and 0.005 < sim.host.rtt.srtt_s < 0.05


def test_frames_go_one_at_a_time_small_ones_too() -> None:
    sim = connected(FakeClockSim())
    line, send = sim.up, sim.up.send
    stacked: list[float] = []

    def watched(data: bytes, now: float) -> None:
        if line.backlog_s > now + 1e-9:
            stacked.append(now)  # written while the line still carried a frame
        send(data, now)

    line.send = watched  # type: ignore[method-assign]
    for n in range(12):
        sim.host.submit(SetServo(0, n), sim.now)
        # Each text on cells of its own: a newer text supersedes an unsent one it overwrites.
        sim.host.submit(LcdText(n % 2, n, f"{n:x}"), sim.now)
    sim._host_turn()
    sim.run(1.0, until=lambda: len(sim.applied(LcdText)) == 12)
    assert sim.host.waiting == 0 and len(sim.applied(LcdText)) == 12
    assert stacked == []
