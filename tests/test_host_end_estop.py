"""The latched e-stop of the host end: first on the wire, resent until a report confirms it,
re-applied after a reset, and released only by an acknowledged Release. Fake clock."""

from __future__ import annotations

import pytest

from aksen_bridge.protocol import (
    ConfigureReports,
    EmergencyStop,
    LcdText,
    Release,
    SetLeds,
    SetMotors,
    SetServo,
)
from aksen_bridge.protocol.host import (
    CommandFailed,
    CommandSuperseded,
    EstopConfirmed,
    FailReason,
    LinkDown,
    NoAnswer,
    ReportArrived,
)
from aksen_bridge.testing import FakeClockSim, acked, connected

pytestmark = pytest.mark.parallel_safe

FRAME_S = 32 * 10 / 9600  # one maximal frame at 9600 baud


def driving(sim: FakeClockSim) -> None:
    """A control loop: a SetMotors for every report, and a long LCD row now and then; a link
    that went down is reopened, as the Link does."""
    count = [0]

    def on_event(sim: FakeClockSim, event: object) -> None:
        if isinstance(event, LinkDown | NoAnswer):
            sim.host.connect(sim.now, 9600)  # the driver reopens the transport, as the Link does
        elif isinstance(event, ReportArrived) and event.configured:
            count[0] += 1
            if not sim.host.latched:
                sim.host.submit(SetMotors(5, 5, 0), sim.now)
                if count[0] % 3 == 0:
                    sim.host.submit(LcdText(count[0] % 2, 0, "w" * 16), sim.now)

    sim.on_event = on_event


def test_estop_goes_first_and_is_applied_within_one_frame_time_and_5_ms() -> None:
    worst = 0.0
    for offset in range(40):
        sim = connected(FakeClockSim(), period_ms=20)
        driving(sim)
        sim.run(0.5 + offset * 0.00073)
        asked = sim.now
        sim.estop()
        sim.run(0.2)
        ((applied_at, _),) = sim.applied(EmergencyStop)[:1]
        worst = max(worst, applied_at - asked)
        assert sim.board.motors == (0, 0) and sim.board.end.estop
    assert worst <= FRAME_S + 0.005, f"worst e-stop latency {worst * 1000:.1f} ms"


def test_an_estop_behind_a_long_queue_cuts_the_frame_in_progress() -> None:
    """The host hands over one frame at a time and has the frame in progress discarded: the
    e-stop waits behind no frame of the queue, only behind the byte on the line (the cut
    frame's last byte: then that frame is applied first). Whole without the discard:
    tests/test_host_end_estop_cut.py."""
    ahead = set()
    for offset in range(15):
        sim = connected(FakeClockSim(), period_ms=20)
        for n in range(60):
            sim.host.submit(SetServo(0, 10 + n % 30), sim.now)
            # (not LCD texts: a newer one supersedes an unsent one it overwrites)
            sim.host.submit(SetLeds(0xFF, n & 0xFF), sim.now)
        sim.run(0.1 + offset * 0.0013)
        assert sim.host.waiting > 90
        before = len(sim.board.applied)
        asked = sim.now
        sim.estop()
        sim.run(0.1)
        arrived = [type(c) for _, c in sim.board.applied[before:]]
        ahead.add(arrived.index(EmergencyStop))
        ((applied_at, _),) = sim.applied(EmergencyStop)[:1]
        assert applied_at - asked <= 9 * 10 / 9600 + 1e-6  # its own 8 bytes and one more
        assert sim.board.motors == (0, 0) and sim.host.waiting == 0
    assert 0 in ahead and ahead <= {0, 1}  # never two frames first


def test_estop_flushes_what_waits_and_refuses_motors_while_latched() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.host.submit(LcdText(0, 0, "x" * 16), sim.now)
    servo = sim.host.submit(SetServo(0, 30), sim.now)
    motors = sim.host.submit(SetMotors(4, 4, 0), sim.now)
    sim.host.estop(sim.now)
    events = sim.host.events()
    assert any(isinstance(e, CommandSuperseded) and e.handle is motors for e in events)
    failed = [e for e in events if isinstance(e, CommandFailed)]
    assert any(e.handle is servo and e.reason is FailReason.ESTOP for e in failed)
    refused = sim.host.submit(SetMotors(1, 0, 0), sim.now)
    stop = sim.host.submit(SetMotors(0, 0, 0), sim.now)
    events = sim.host.events()
    assert any(isinstance(e, CommandFailed) and e.handle is refused for e in events)
    sim._host_turn()
    sim.run(0.3)
    assert acked(sim, stop) and sim.board.motors == (0, 0)


def test_estop_is_resent_until_a_report_confirms_it() -> None:
    sim = connected(FakeClockSim())  # reports off: the board answers an e-stop with a report anyway
    sim.up.cut = True
    handle = sim.estop()
    sim.run(0.1)
    assert sim.host.counters["estops_sent"] >= 3  # every 30 ms while unconfirmed
    sim.up.cut = False
    sim.run(0.1)
    assert sim.of(EstopConfirmed) and acked(sim, handle)
    sent = sim.host.counters["estops_sent"]
    sim.run(0.5)
    assert sim.host.counters["estops_sent"] == sent  # confirmed: no more resends


def test_estop_is_reapplied_first_after_a_reset_then_the_settings() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.submit(SetServo(0, 40))
    sim.run(0.1)
    sim.estop()
    sim.run(0.2)
    sim.reset_board(0x7777)
    reset_at = sim.now
    sim.run(1.0)
    assert sim.board.end.estop
    after = [c for t, c in sim.board.applied if t > reset_at]
    assert isinstance(after[0], EmergencyStop)
    assert SetServo(0, 40) in after
    assert sim.board.end.period_ms == 20
    assert len(sim.of(EstopConfirmed)) >= 2


def test_release_unlatches_once_acked() -> None:
    sim = connected(FakeClockSim(), period_ms=20)
    sim.estop()
    sim.run(0.2)
    handle = sim.release()
    assert sim.host.latched  # until the ack
    sim.run(0.2)
    assert acked(sim, handle) and not sim.host.latched and not sim.board.end.estop
    moving = sim.submit(SetMotors(3, 3, 0))
    sim.run(0.1)
    assert acked(sim, moving) and sim.board.motors == (3, 3)
    assert any(isinstance(c, Release) for _, c in sim.board.applied)


def test_estop_before_the_handshake_works_on_an_unsynced_board() -> None:
    sim = FakeClockSim()
    sim.host.estop(0.0)
    sim.connect()
    sim.run(0.5)
    assert sim.board.end.estop and sim.of(EstopConfirmed)
    sim.submit(ConfigureReports(20, (0,)))
    sim.run(0.2)
    assert sim.host.latched and sim.board.end.period_ms == 20


@pytest.mark.parametrize(
    ("damage", "applied_s", "confirmed_s"), [(0.01, 0.1, 0.3), (0.1, 0.25, 2.0)]
)
def test_estop_gets_through_byte_damage(
    damage: float, applied_s: float, confirmed_s: float
) -> None:
    for seed in range(10):
        sim = FakeClockSim(damage=damage, seed=seed)
        asked = estop_while_driving(sim)
        applied = sim.applied(EmergencyStop)
        assert applied and applied[0][0] - asked <= applied_s
        assert sim.of(EstopConfirmed)[0][0] - asked <= confirmed_s


def estop_while_driving(sim: FakeClockSim) -> float:
    sim.connect()
    sim.run(3.0, until=lambda: sim.host.connected)
    sim.submit(ConfigureReports(20, (0, 2, 4, 6, 8, 10)))
    driving(sim)
    sim.run(1.0)
    asked = sim.now
    sim.estop()
    sim.run(3.0, until=lambda: bool(sim.of(EstopConfirmed)))
    return asked
