"""The firmware tests' own pieces: the builds as session fixtures (made by the tests themselves,
so a clean clone works) and the end-to-end conversation both the host build and uCsim hold.
The doubles they use live in aksen_bridge.testing."""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from aksen_bridge.firmware import HostBuildProcess, MotorsEvent, build
from aksen_bridge.protocol import (
    Ack,
    ConfigureReports,
    Identify,
    Nak,
    Release,
    SensorReport,
    SetWatchdog,
)
from aksen_bridge.testing import (
    BOOT_ID,
    FAR_DEADLINE,
    SideChannel,
    Talk,
    is_ack,
    motors,
    wait_event,
)


@pytest.fixture(scope="session")
def host_build() -> Path:
    """The host build, made by the tests themselves so that a clean clone works."""
    return build("host") / "aksen-host"


@pytest.fixture(scope="session")
def fuzz_build(host_build: Path) -> Path:
    """The decoder-only entry point of the damage campaign, built with the host build."""
    return host_build.parent / "aksen-fuzz"


@pytest.fixture
def lockstep_board(host_build: Path) -> Iterator[HostBuildProcess]:
    with HostBuildProcess(
        lockstep=True, boot_id=BOOT_ID, uart="socket", executable=host_build
    ) as b:
        yield b


def conversation(
    talk: Talk, board: SideChannel, boot_id: int, slack: float, real_clock: bool = True
) -> None:
    """Identify, the report stream, a motor command, the watchdog and the e-stop, end to end.
    ``slack`` scales every real-time wait; ``real_clock`` is False for the simulator, whose
    board time runs faster or slower than the wall clock (the vector tests time it exactly)."""
    boot = talk.expect(lambda m: isinstance(m, Identify), 2.0 * slack)
    assert isinstance(boot, Identify) and boot.boot_id == boot_id and boot.last_seq == 0

    talk.handshake()
    ident = talk.expect(lambda m: isinstance(m, Identify), 1.0 * slack)
    assert isinstance(ident, Identify) and ident.last_seq == talk.host.next_seq - 1
    assert ident.protocol_version == 3 and ident.rx_window == 32

    # The stream at the configured period, with the values the world set.
    analog = [7 * i + 3 for i in range(16)]
    board.set_analog(analog)
    board.set_digital(0b101)
    board.set_dips(0b0110)
    seq = talk.send(ConfigureReports(20, (0, 2, 4, 6, 8, 10)))
    first = talk.expect(lambda m: isinstance(m, SensorReport), 1.0 * slack)
    assert isinstance(first, SensorReport) and first.ack == seq
    reports = [m for m in talk.collect(0.5 * slack) if isinstance(m, SensorReport)]
    assert len(reports) >= 10
    # Board time: a pass that runs late sends late, and the next keeps the 20 ms cadence.
    gaps = [(b.time_ms - a.time_ms) % 65536 for a, b in itertools.pairwise(reports)]
    # A busy machine delays a pass of the host build's loop now and then. The schedule keeps
    # its cadence (a late report does not shift the ones after it), so the report after a late
    # one may follow it closely (36 ms, then 4): single gaps vary, the grid and the mean not.
    assert all(1 <= g <= 60 for g in gaps), f"report spacing in board time: {gaps}"
    assert abs(sum(gaps) / len(gaps) - 20) <= 1.0, f"report spacing in board time: {gaps}"
    # The grid's phase is the one most reports keep: the first reports may run a few ms late
    # (on the 8051 a v2 report of 17 bytes plus its build time nearly fills the 20 ms period).
    phase = max(range(20), key=lambda p: sum((r.time_ms - p) % 20 == 0 for r in reports))
    on_grid = [((r.time_ms - phase) % 20 + 1) % 20 <= 2 for r in reports]
    assert sum(on_grid) >= 0.8 * len(on_grid), f"reports off the 20 ms grid: {gaps}"
    last = reports[-1]
    assert last.analog == tuple(analog[c] for c in (0, 2, 4, 6, 8, 10))
    assert (last.digital, last.dips, last.estop_hold) == (0b101, 0b0110, False)
    talk.send(ConfigureReports(0, ()))
    talk.collect(0.1 * slack)

    # A motor setpoint (unsequenced, never answered), taken. Its deadline is far ahead of the
    # board time of the last report, so it is in time; each next one's is 1 ms later (newer).
    now = last.time_ms
    board.events()
    talk.setpoint(motors(5, -3, now))
    wait_event(board, MotorsEvent(5, -3), 1.0 * slack)
    # A repeat (the same deadline) and an older setpoint are ignored, and nothing answers them.
    talk.setpoint(motors(5, -3, now))
    talk.setpoint(motors(2, 2, now, FAR_DEADLINE - 1))
    answers = talk.barrier(1.0 * slack)
    assert not any(isinstance(m, Ack | Nak) for m in answers), answers
    ignored = board.events(timeout=0.1 * slack)  # (a watchdog stop may be among them)
    assert not {MotorsEvent(5, -3), MotorsEvent(2, 2)} & set(ignored), ignored

    # The watchdog stops the motors once the host goes quiet for its TTL.
    seq = talk.send(SetWatchdog(100))
    talk.expect(is_ack(seq), 1.0 * slack)
    talk.setpoint(motors(4, 4, now + 1))
    started = time.monotonic()
    wait_event(board, MotorsEvent(4, 4), 1.0 * slack)
    wait_event(board, MotorsEvent(0, 0), 1.0 * slack)
    if real_clock:
        assert time.monotonic() - started >= 0.08

    # E-stop (unsequenced, confirmed by a report) holds the motors until Release: a nonzero
    # setpoint meanwhile is ignored (no NAK: the reports' e-stop bit says why), a stop is taken.
    seq = talk.send(SetWatchdog(2000))
    talk.expect(is_ack(seq), 1.0 * slack)
    talk.setpoint(motors(6, 6, now + 2))
    wait_event(board, MotorsEvent(6, 6), 1.0 * slack)
    talk.emergency_stop()
    talk.expect(lambda m: isinstance(m, SensorReport) and m.estop_hold, 1.0 * slack)
    wait_event(board, MotorsEvent(0, 0), 1.0 * slack)
    talk.setpoint(motors(6, 6, now + 3))
    talk.setpoint(motors(0, 0, now + 4))
    wait_event(board, MotorsEvent(0, 0), 1.0 * slack)
    talk.barrier(1.0 * slack)
    assert MotorsEvent(6, 6) not in board.events(timeout=0.1 * slack)
    seq = talk.send(Release())
    talk.expect(is_ack(seq), 1.0 * slack)
    talk.setpoint(motors(6, 6, now + 5))
    wait_event(board, MotorsEvent(6, 6), 1.0 * slack)
