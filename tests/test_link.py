"""The link against the real protocol state machine: handshake, acks, retransmits, NAKs,
resets, reconnects, statistics; over the in-process pipe and over a real pty with pyserial."""

from __future__ import annotations

import asyncio
import contextlib

import pytest

from aksen_bridge.board import Board
from aksen_bridge.link import (
    BoardNotResponding,
    CommandRejected,
    EStopActive,
    Link,
    LinkSettings,
    VersionMismatch,
)
from aksen_bridge.protocol import ConfigureReports, EmergencyStop, Ping, SetMotors, SetServo
from aksen_bridge.testing import BoardDouble, FrameFaults, PtyBoardDouble
from aksen_bridge.transport import Transport, memory_pipe

FAST = LinkSettings(handshake_timeout_s=1.0, handshake_retry_s=0.05, reconnect_initial_s=0.02)


class Bench:
    """A BoardDouble served over a fresh memory pipe each time the link opens."""

    def __init__(self, board: BoardDouble) -> None:
        self.board = board
        self.tasks: list[asyncio.Task[None]] = []
        self.board_side: Transport | None = None
        self.opens = 0

    async def opener(self) -> Transport:
        host, board = memory_pipe()
        self.board_side = board
        self.opens += 1
        self.tasks.append(asyncio.create_task(self.board.serve(board)))
        return host

    async def stop(self) -> None:
        for task in self.tasks:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task


async def _until(predicate, timeout: float = 3.0) -> None:  # type: ignore[no-untyped-def]
    async def wait() -> None:
        while not predicate():
            await asyncio.sleep(0.005)

    await asyncio.wait_for(wait(), timeout)


async def test_handshake_reads_identify_and_commands_apply_once() -> None:
    bench = Bench(BoardDouble(boot_id=0xABCD))
    async with Link(bench.opener, FAST) as link:
        assert link.identify is not None and link.identify.boot_id == 0xABCD
        await link.send(SetMotors(4, -4, 0))
        await link.send(Ping())
        assert bench.board.motors == (4, -4)
        assert [type(c).__name__ for c in bench.board.applied] == ["SetMotors"]
    await bench.stop()


async def test_reports_stream_with_channels_and_unwrapped_time() -> None:
    bench = Bench(BoardDouble())
    async with Link(bench.opener, FAST) as link:
        await link.send(ConfigureReports(10, (0, 2, 4)))
        reports = []
        async for report in link.reports():
            reports.append(report)
            if len(reports) == 5:
                break
        assert all(r.analog == {0: 0, 2: 20, 4: 40} for r in reports)
        times = [r.board_time_ms for r in reports]
        assert times == sorted(times) and times[-1] > times[0]
    await bench.stop()


async def test_lost_command_is_retransmitted_and_applied_once() -> None:
    board = BoardDouble()
    bench = Bench(board)
    async with Link(bench.opener, FAST) as link:
        await link.send(Ping())
        board.faults.drop_host_frames = 1
        await asyncio.wait_for(link.send(SetServo(0, 33)), 2.0)
        assert link.stats.retransmits >= 1
        assert sum(isinstance(c, SetServo) and c.angle == 33 for c in board.applied) == 1
    await bench.stop()


async def test_a_lost_set_motors_is_repeated_once_in_time_never_retransmitted() -> None:
    # SetMotors is a setpoint: never retransmitted (a resend would arrive late), but sent once
    # more 30 ms later when no newer one came, with the same deadline, so the board takes at
    # most one of the two.
    board = BoardDouble()
    bench = Bench(board)
    async with Link(bench.opener, FAST) as link:
        await link.send(ConfigureReports(10, (0,)))  # the host end reads the board's clock
        await link.send(SetMotors(1, 1, 0))
        await _until(lambda: board.motors == (1, 1))
        board.faults.drop_host_frames = 1
        await link.send(SetMotors(3, 3, 0))  # lost on the way; its repeat is not
        await _until(lambda: board.motors == (3, 3))
        await asyncio.sleep(0.1)
        assert sum(isinstance(c, SetMotors) and c.left == 3 for c in board.applied) == 1
        assert link.stats.setpoint_repeats >= 1
        assert link.stats.retransmits == 0
    await bench.stop()


async def test_without_repeats_a_lost_set_motors_waits_for_the_next_setpoint() -> None:
    board = BoardDouble()
    bench = Bench(board)
    settings = FAST.model_copy(update={"setpoint_repeat_s": 0.0})
    async with Link(bench.opener, settings) as link:
        await link.send(ConfigureReports(10, (0,)))
        await link.send(SetMotors(1, 1, 0))
        await _until(lambda: board.motors == (1, 1))
        board.faults.drop_host_frames = 1
        await link.send(SetMotors(3, 3, 0))  # lost on the way
        await asyncio.sleep(0.1)
        await link.send(SetMotors(4, 4, 0))
        await _until(lambda: board.motors == (4, 4))
        assert not any(isinstance(c, SetMotors) and c.left == 3 for c in board.applied)
        assert link.stats.retransmits == 0 and link.stats.setpoint_repeats == 0
    await bench.stop()


async def test_refused_command_raises_and_changes_nothing() -> None:
    board = BoardDouble()
    bench = Bench(board)
    async with Board.open(opener=bench.opener, settings=FAST) as api:
        await api.estop()
        assert board.end.estop  # estop() returns once a report showed it
        with pytest.raises(EStopActive, match="latched"):
            await api.set_motors(5, 5)  # refused before it reaches the wire
        with pytest.raises(CommandRejected, match="OUT_OF_RANGE"):
            await api.set_servo(40, port=3)  # the stub has one servo
        assert board.motors == (0, 0)
        await api.release()
        await api.set_motors(5, 5)
        await _until(lambda: board.motors == (5, 5))
        assert any(isinstance(c, EmergencyStop) for c in board.applied)
    await bench.stop()


async def test_board_reset_is_seen_and_settings_reapplied() -> None:
    board = BoardDouble(boot_id=1)
    bench = Bench(board)
    resets: list[int] = []
    async with Link(bench.opener, FAST) as link:
        link.on_reset(lambda ident: resets.append(ident.boot_id))
        await link.send(ConfigureReports(10, (0, 1)))
        board.reset(boot_id=2)
        await _until(lambda: board.end.synced and board.end.period_ms == 10)
        assert resets == [2]
        assert link.stats.resets == 1
        await link.send(SetMotors(2, 2, 0))  # a setpoint is never acked: wait for the board
        await _until(lambda: board.motors == (2, 2))
    await bench.stop()


async def test_silent_board_is_reported_clearly() -> None:
    bench = Bench(BoardDouble(faults=FrameFaults(mute=True)))
    link = Link(bench.opener, LinkSettings(handshake_timeout_s=0.3, handshake_retry_s=0.05))
    with pytest.raises(BoardNotResponding, match="no answer from the board"):
        await link.open()
    await link.close()
    await bench.stop()


async def test_wrong_protocol_version_is_refused() -> None:
    bench = Bench(BoardDouble(faults=FrameFaults(protocol_version=9)))
    link = Link(bench.opener, FAST)
    with pytest.raises(VersionMismatch, match="board speaks protocol 9, this host speaks 3"):
        await link.open()
    await link.close()
    await bench.stop()


async def test_reconnects_after_the_cable_is_pulled() -> None:
    board = BoardDouble()
    bench = Bench(board)
    async with Link(bench.opener, FAST) as link:
        await link.send(ConfigureReports(10, (0,)))
        assert bench.board_side is not None
        bench.board_side.close()  # the cable
        await _until(lambda: bench.opens == 2 and link.connected)
        await link.send(SetMotors(1, 1, 0))
        await _until(lambda: board.motors == (1, 1))
        assert link.stats.reconnects == 1
    await bench.stop()


async def test_over_a_real_pty_with_pyserial() -> None:
    pty = PtyBoardDouble(BoardDouble(boot_id=0x5151))
    await pty.start()
    try:
        async with Board.open(pty.path, settings=FAST) as api:
            assert api.identify.boot_id == 0x5151
            await api.configure_reports(10, (0, 2, 4, 6, 8, 10))
            await api.set_motors(-7, 7)
            async for report in api.reports():
                assert report.analog == {0: 0, 2: 20, 4: 40, 6: 60, 8: 80, 10: 100}
                break
            await _until(lambda: pty.board.motors == (-7, 7))
            assert api.stats.frames_rx > 0 and api.stats.bytes_tx > 0
    finally:
        await pty.stop()


async def test_garbage_on_the_line_is_counted_and_the_stream_goes_on() -> None:
    bench = Bench(BoardDouble())
    async with Link(bench.opener, FAST) as link:
        await link.send(ConfigureReports(10, (0,)))
        assert bench.board_side is not None
        bench.board_side.write(b"\x00\x13\x37\xff\xfe\x00" + b"\x01" * 40)
        await _until(lambda: sum(link.stats.rx_errors.values()) >= 2)
        before = link.stats.reports
        await _until(lambda: link.stats.reports >= before + 3)
        assert link.stats.rx_errors["garbage"] >= 1
        assert link.stats.rx_errors["oversize"] == 1
        await link.send(SetMotors(1, 2, 0))
    await bench.stop()


async def test_ping_measures_the_round_trip() -> None:
    bench = Bench(BoardDouble())
    async with Link(bench.opener, LinkSettings(stats_interval_s=0.05)) as link:
        seen = []
        link.on_stats(seen.append)
        for _ in range(5):
            await link.send(Ping())
        await _until(lambda: bool(seen) and seen[-1].rtt_ms is not None)
        assert 0 < (seen[-1].rtt_ms or 0) < 1000
        assert "rtt" in link.stats.line()
    await bench.stop()


async def test_a_missing_port_is_named_in_the_error() -> None:
    from aksen_bridge.transport import TransportClosed

    with pytest.raises(TransportClosed, match="cannot open /dev/no-such-aksen"):
        async with Board.open("/dev/no-such-aksen"):
            pass


def _tasks() -> int:
    return len([t for t in asyncio.all_tasks() if not t.done()])


CHURN = LinkSettings(
    handshake_timeout_s=0.02,
    handshake_retry_s=0.005,
    lost_after_s=0.05,
    give_up_s=60.0,
    reconnect_initial_s=0.001,
    reconnect_max_s=0.001,
)


async def test_a_hundred_failed_handshakes_leak_no_task_on_the_pipe() -> None:
    board = BoardDouble()
    bench = Bench(board)
    async with Link(bench.opener, CHURN) as link:
        await link.send(Ping())
        await asyncio.sleep(0.01)
        before = _tasks()
        board.faults.mute = True  # the board goes silent: link lost, then failed handshakes
        await _until(lambda: bench.opens >= 101, timeout=30.0)
        assert link.stats.handshakes >= 100 and not link.connected
        await asyncio.sleep(0.01)
        assert _tasks() <= before
        board.faults.mute = False
        await _until(lambda: link.connected)
        await link.send(SetMotors(1, 1, 0))
    await bench.stop()


async def test_a_hundred_failed_handshakes_leak_no_task_on_a_pty() -> None:
    pty = PtyBoardDouble(BoardDouble())
    await pty.start()
    opens = 0

    async def opener() -> Transport:
        nonlocal opens
        opens += 1
        from aksen_bridge.transport import open_serial

        return await open_serial(pty.path, 9600)

    try:
        async with Link(opener, CHURN) as link:
            await link.send(Ping())
            before = _tasks()
            pty.board.faults.mute = True
            await _until(lambda: opens >= 101, timeout=60.0)
            await asyncio.sleep(0.01)
            assert _tasks() <= before
        await asyncio.sleep(0.05)  # pyserial-asyncio's own connection_lost call finishing
        assert _tasks() <= before - 1  # closing awaited the link's one task
    finally:
        await pty.stop()


async def test_a_healthy_board_with_reports_off_is_never_lost() -> None:
    bench = Bench(BoardDouble())
    async with Board.open(opener=bench.opener, settings=FAST) as api:
        await api.set_motors(2, 2)
        await asyncio.sleep(2.0)
        await api.set_motors(3, 3)
        await _until(lambda: bench.board.motors == (3, 3))
        assert api.stats.reconnects == 0 and api.stats.keepalives >= 10
        assert bench.opens == 1
    await bench.stop()


async def test_a_board_gone_for_good_ends_the_link_and_its_reports() -> None:
    from aksen_bridge.link import GaveUp

    board = BoardDouble()
    bench = Bench(board)
    settings = LinkSettings(
        handshake_timeout_s=0.1,
        handshake_retry_s=0.02,
        lost_after_s=0.2,
        give_up_s=0.6,
        reconnect_initial_s=0.02,
        reconnect_max_s=0.05,
    )
    async with Link(bench.opener, settings) as link:
        await link.send(ConfigureReports(10, (0,)))
        board.faults.mute = True
        await _until(lambda: not link.connected)
        pending = link.submit(SetServo(0, 10))  # waits in the host end for a reconnect
        started = asyncio.get_running_loop().time()
        async for _ in link.reports():
            pass  # ends when the link gives up
        waited = asyncio.get_running_loop().time() - started
        assert 0.2 < waited < 2.0  # give_up_s after the last frame, 0.2 s of it before started
        with pytest.raises(GaveUp, match="giving up"):
            await pending
        with pytest.raises(GaveUp):
            await link.send(Ping())
    await bench.stop()


async def test_estop_over_a_pty_is_confirmed_and_survives_a_reset() -> None:
    pty = PtyBoardDouble(BoardDouble(boot_id=0x0E57))
    await pty.start()
    try:
        async with Board.open(pty.path, settings=FAST) as api:
            await api.configure_reports(20, (0, 2))
            await api.set_motors(4, 4)
            asked = asyncio.get_running_loop().time()
            await api.estop()
            took = asyncio.get_running_loop().time() - asked
            assert pty.board.end.estop and pty.board.motors == (0, 0)
            assert took < 0.2
            with pytest.raises(EStopActive):
                await api.set_motors(1, 1)
            pty.board.reset(boot_id=0x0E58)
            await _until(lambda: pty.board.end.estop and pty.board.end.period_ms == 20)
            assert api.link.last_reset is not None
            await api.release()
            await api.set_motors(2, 2)
            await _until(lambda: pty.board.motors == (2, 2))
    finally:
        await pty.stop()


async def test_closing_stops_the_motors_and_awaits_every_task() -> None:
    before = _tasks()
    bench = Bench(BoardDouble())
    async with Board.open(opener=bench.opener, settings=FAST) as api:
        await api.set_motors(5, 5)
        assert bench.board.motors == (5, 5)
    assert bench.board.motors == (0, 0)
    await bench.stop()
    assert _tasks() <= before
