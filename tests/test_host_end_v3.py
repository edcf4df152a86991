"""What protocol v3's smaller frames ask of the two ends (docs/protocol.md 3.5a, 3.6): a passed
motor deadline orders nothing, however long the pause; a report whose size is not its stream's
is a damaged frame, since no length byte says so."""

from __future__ import annotations

import pytest

from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    BoardEnd,
    BoardInfo,
    FrameErrorKind,
    IdentifyRequest,
    SensorReport,
    SetMotors,
    encode_board_frame,
    encode_host_frame,
)
from aksen_bridge.protocol.host import FrameDropped, ReportArrived
from aksen_bridge.testing import FakeClockSim, connected

pytestmark = pytest.mark.parallel_safe

HALF_WINDOW_S = DEADLINE_MODULO / 2 / 1000  # 8.2 s


def test_setpoints_after_a_pause_over_half_the_deadline_window_are_applied() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.submit(SetMotors(4, 4, 0))
    sim.run(0.1)
    sim.submit(SetMotors(0, 0, 0))
    sim.run(HALF_WINDOW_S + 1.0)  # standing: no setpoint, the reports and the watchdog go on
    assert sim.board.motors == (0, 0)
    sim.submit(SetMotors(3, 3, 0))
    sim.run(0.1)
    # Judged against the last deadline, 9.2 s back, the new one would read as older (and the
    # host would have pushed it just past the old one, long late): the robot would not move.
    assert sim.board.motors == (3, 3)
    assert sim.board.end.stale is False
    # And it carries a true deadline: decided plus the 100 ms it may age, not the last one + 1
    # (which the board would read as 7 s ahead: an ageless command).
    at, applied = sim.applied(SetMotors)[-1]
    assert isinstance(applied, SetMotors)
    ahead = (applied.deadline_ms - sim.board.ms(at)) % DEADLINE_MODULO
    assert ahead <= 100


def test_the_board_forgets_a_passed_deadline_but_still_ignores_a_repeat() -> None:
    board = BoardEnd(BoardInfo(), 1)
    taken: list[SetMotors] = []

    def send(command: SetMotors, now_ms: int) -> None:
        for applied in board.receive_data(encode_host_frame(command, 0), now_ms):
            assert isinstance(applied, SetMotors)
            taken.append(applied)

    board.receive_data(encode_host_frame(IdentifyRequest(3, 1), 0), 0)
    send(SetMotors(5, 5, 100), 0)
    send(SetMotors(5, 5, 100), 50)  # a repeat while its deadline stands: ignored
    later = 9_000  # (9100 - 100) mod 16384 = 9000: "older" by the modular rule alone
    send(SetMotors(4, 4, later + 100), later)
    send(SetMotors(4, 4, later + 100), later + 1)  # and its repeat
    assert taken == [SetMotors(5, 5, 100), SetMotors(4, 4, later + 100)]


def test_a_report_whose_size_is_not_the_streams_is_dropped_as_damaged() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.run(0.1)
    decoder = sim.host.decoder
    before = decoder.errors[FrameErrorKind.BAD_LENGTH]
    # Seven analog values where the stream has six: what an inserted byte that passed the CRC
    # (1 in 65,536) would look like. Its readings would be one sensor off.
    forged = SensorReport(sim.board.ms(sim.now), 0, 0, False, False, False, 0, (200,) * 7)
    # (Led by a delimiter: a report of the stream may be half-way in; it is lost, bad_crc.)
    events = sim.host.receive(b"\x00" + encode_board_frame(forged), sim.now)
    assert not [e for e in events if isinstance(e, ReportArrived)]
    dropped = [e.detail for e in events if isinstance(e, FrameDropped)]
    assert "SensorReport with 7 analog values, the stream has 6" in dropped
    assert decoder.errors[FrameErrorKind.BAD_LENGTH] == before + 1
    # The stream's own reports still arrive.
    sim.run(0.1)
    assert sim.of(ReportArrived)[-1][0] > sim.now - 0.05
