"""A new e-stop cuts the frame in progress short: the host end has its driver discard what the
OS holds for the line, the pacing starts afresh from then, and a sequenced frame cut short goes
again with its number, so nothing is lost and nothing applied twice. Fake clock."""

from __future__ import annotations

import pytest

from aksen_bridge.protocol import DELIMITER, EmergencyStop, LcdText, SetServo, encode_host_frame
from aksen_bridge.protocol.host import (
    CommandAcked,
    CommandFailed,
    CommandSuperseded,
    FailReason,
)
from aksen_bridge.testing import FakeClockSim, acked, connected

pytestmark = pytest.mark.parallel_safe

BYTE_S = 10 / 9600
ESTOP_S = len(DELIMITER + encode_host_frame(EmergencyStop(), 0)) * BYTE_S
ROW = LcdText(0, 0, "a row of sixteen")  # a 27-byte frame: 28 ms on the line


def _estop_applied_at(sim: FakeClockSim) -> float:
    ((at, _),) = sim.applied(EmergencyStop)[:1]
    return at


def test_a_new_estop_discards_the_frame_in_progress_and_the_pacing_restarts() -> None:
    sim = connected(FakeClockSim())
    row = sim.submit(ROW)
    sim.run(0.010)  # the row is a third of the way out
    asked = sim.now
    sim.host.estop(asked)
    out = sim.host.poll(asked)
    assert sim.host.take_discard() and not sim.host.take_discard()  # asked once
    assert out == DELIMITER + encode_host_frame(EmergencyStop(), 0)
    assert sim.host.counters["line_cuts"] == 1
    # The line is the e-stop's alone from the flush: the cut row goes again right behind it.
    deadline = sim.host.next_deadline()
    assert deadline is not None and deadline == pytest.approx(asked + ESTOP_S, abs=1e-5)
    assert sim.up.discard(asked) > 10  # what the driver does with take_discard
    sim.up.send(out, asked)
    sim.run(0.2)
    assert _estop_applied_at(sim) <= asked + ESTOP_S + BYTE_S + 1e-9
    assert [c for _, c in sim.applied(LcdText)] == [ROW]  # resent, applied once
    assert acked(sim, row) and sim.host.counters["retransmits"] == 1


def test_an_estop_on_an_idle_line_discards_nothing() -> None:
    sim = connected(FakeClockSim())
    sim.submit(ROW)
    sim.run(0.1)  # the row has arrived
    sim.host.estop(sim.now)
    sim.host.poll(sim.now)
    assert not sim.host.take_discard() and sim.host.counters["line_cuts"] == 0


def test_a_repeated_estop_while_latched_does_not_cut_again() -> None:
    sim = connected(FakeClockSim())
    sim.estop()
    sim.run(0.1)
    sim.submit(ROW)  # the board holds the e-stop; the row goes out
    sim.run(0.005)
    assert sim.host.estop(sim.now).done  # held already: nothing is sent, nothing cut
    sim.host.poll(sim.now)
    assert not sim.host.take_discard()
    sim.run(0.2)
    assert [c for _, c in sim.applied(LcdText)] == [ROW]


@pytest.mark.parametrize("fifo", [0, 16, 64], ids=["no-fifo", "16550", "usb-adapter"])
@pytest.mark.parametrize("honoured", [True, False], ids=["discarded", "driver-ignores"])
def test_behind_a_queue_every_command_is_applied_once_or_failed(fifo: int, honoured: bool) -> None:
    """Whatever part of the cut frame still leaves (an adapter's FIFO may send it whole), or
    a driver that never discards: each command is applied once and acked, or failed by the
    e-stop (or superseded by a newer row) and never applied. With the discard honoured and
    no FIFO, the e-stop arrives within its own frame time and one byte of the request."""
    for offset in range(12):
        sim = connected(FakeClockSim(), period_ms=20)
        sim.host_fifo, sim.honour_discards = fifo, honoured
        commands: list[LcdText | SetServo] = []
        for n in range(30):
            commands += [SetServo(0, n), LcdText(n % 2, 0, f"queued frame {n:>3}")]
        handles = [sim.host.submit(c, sim.now) for c in commands]
        sim.run(0.1 + offset * 0.0029)
        asked = sim.now
        sim.estop()
        sim.run(1.0)
        if honoured and fifo == 0:
            assert _estop_applied_at(sim) <= asked + ESTOP_S + BYTE_S + 1e-9
        applied = [c for _, c in sim.board.applied if not isinstance(c, EmergencyStop)]
        outcome = {e.handle: e for _, e in sim.events if isinstance(e, CommandAcked)}
        failed = {
            e.handle for _, e in sim.events if isinstance(e, CommandFailed | CommandSuperseded)
        }
        for command, handle in zip(commands, handles, strict=True):
            if handle in outcome:
                assert applied.count(command) == 1, (offset, command)
            else:
                assert handle in failed and applied.count(command) == 0, (offset, command)
        assert all(
            e.reason is FailReason.ESTOP for _, e in sim.events if isinstance(e, CommandFailed)
        )
        assert sim.board.motors == (0, 0) and sim.board.end.estop


@pytest.mark.parametrize("fifo", [0, 64], ids=["no-fifo", "usb-adapter"])
def test_a_release_cut_by_a_new_estop_does_not_lift_it(fifo: int) -> None:
    """Release, then at once the e-stop again: the Release on the line is cut, and sent again
    behind the e-stop it would lift the board's hold; its number goes as a Ping instead (and
    if the FIFO sent the Release whole, the board took it before the e-stop)."""
    for offset in range(5):
        sim = connected(FakeClockSim(), period_ms=20)
        sim.host_fifo = fifo
        sim.estop()
        sim.run(0.1)
        assert sim.board.end.estop
        release = sim.release()
        sim.run(0.001 + offset * 0.0012)  # the 6-byte Release (6.25 ms) is on the line
        asked = sim.now
        sim.estop()
        assert sim.host.counters["line_cuts"] == 1
        held_after = []
        for _ in range(300):  # the board's hold, every ms once the new e-stop landed
            sim.run(0.001)
            if sim.applied(EmergencyStop)[-1][0] >= asked:
                held_after.append(sim.board.end.estop)
        assert held_after and all(held_after), offset  # never lifted once the e-stop landed
        assert sim.host.latched and sim.board.end.estop
        failed = [e for _, e in sim.events if isinstance(e, CommandFailed)]
        assert any(e.handle is release and e.reason is FailReason.ESTOP for e in failed)
        assert sim.host.in_flight == 0  # the Ping in the Release's place was acked
