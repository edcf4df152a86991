"""The e-stop's discard, through real parts: a pty opened with pyserial as the host opens a USB
adapter, the emulator's wire behind it, and a Link on the emulated board in lockstep, with the
board side's audit. The host end's part alone: tests/test_host_end_estop_cut.py."""

from __future__ import annotations

import asyncio
import json
import os
import termios
import time
import tty
from pathlib import Path
from typing import Any

import pytest

from aksen_bridge.emulator import Scenario, emulate_on, run_virtual
from aksen_bridge.emulator.emulated_board import EmulatedBoard
from aksen_bridge.emulator.runner import emulate_on_pty
from aksen_bridge.job.recording import JobRecorder
from aksen_bridge.link import Link, LinkSettings
from aksen_bridge.link.errors import EStopActive
from aksen_bridge.protocol import (
    DELIMITER,
    Command,
    Direction,
    EmergencyStop,
    FrameDecoder,
    LcdText,
    Received,
    SetServo,
    encode_host_frame,
)
from aksen_bridge.transport import MemoryPort, PtyPort, open_serial

ESTOP = DELIMITER + encode_host_frame(EmergencyStop(), 0)


def test_a_pty_passes_bytes_on_at_once_so_tcflush_alone_discards_nothing() -> None:
    """Why the emulator's wire, not the pty, is what discards: a pty hands what the slave
    writes to the master's side within microseconds, where TCOFLUSH no longer reaches it."""
    master, slave = os.openpty()
    try:
        tty.setraw(master)
        tty.setraw(slave)
        os.write(slave, b"A" * 20)
        time.sleep(0.05)
        termios.tcflush(slave, termios.TCOFLUSH)
        os.write(slave, b"E")
        time.sleep(0.05)
        assert os.read(master, 100) == b"A" * 20 + b"E"
    finally:
        os.close(master)
        os.close(slave)


async def test_the_emulators_pty_end_hears_the_hosts_discard_in_its_place() -> None:
    port = PtyPort()
    board_side = port.open()
    seen: list[bytes | str] = []
    board_side.on_peer_discard = lambda: seen.append("discard")
    host = await open_serial(port.path, 9600)
    try:

        async def read_until(total: int) -> None:
            while sum(len(x) for x in seen if isinstance(x, bytes)) < total:
                seen.append(await asyncio.wait_for(board_side.read(), 2.0))

        await asyncio.sleep(0.05)  # pyserial's own flushes at opening are behind us
        seen.clear()
        host.write(b"before")
        await read_until(6)
        host.discard_output()
        host.write(b"after")
        await read_until(11)
        assert seen == [b"before", "discard", b"after"]
    finally:
        host.close()
        port.close()


class _Spy:
    """The emulated board, with a copy of every byte it receives."""

    def __init__(self, board: EmulatedBoard, received: bytearray) -> None:
        self._board = board
        self._received = received

    def receive(self, data: bytes, now_ms: int) -> None:
        self._received.extend(data)
        self._board.receive(data, now_ms)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._board, name)


async def test_bytes_discarded_never_reach_the_emulated_board_and_the_estop_does() -> None:
    """Real time, 9600 baud: 200 bytes take 208 ms on the emulator's wire; discarded after
    about 20 ms, most never reach the board, and the e-stop behind them is applied."""
    async with emulate_on_pty(Scenario(clock="realtime", lamp_on_ms=None)) as emulator:
        assert emulator.port is not None
        machine = emulator.machine
        received = bytearray()
        # In front of the board, not a patch of its method: the compiled build's classes take
        # no patches (aksen_bridge/_compiled.py), and the machine takes any board.
        machine.board = _Spy(machine.board, received)
        host = await open_serial(emulator.port.path, 9600)
        try:
            await asyncio.sleep(0.05)
            host.write(b"\x55" * 200)
            await asyncio.sleep(0.02)
            host.discard_output()
            host.write(ESTOP)
            board = machine.board.end
            deadline = time.monotonic() + 2.0
            while not board.estop and time.monotonic() < deadline:
                await asyncio.sleep(0.005)
            assert board.estop
            await asyncio.sleep(0.05)
        finally:
            host.close()
    assert received.endswith(ESTOP)
    assert 0 < received.count(0x55) < 150, received.count(0x55)
    assert machine.discarded_by_host == 200 - received.count(0x55)


def _accepted_commands(frames: list[bytes]) -> list[Command]:
    decoder = FrameDecoder(Direction.HOST_TO_BOARD)
    out = []
    for raw in frames:
        event = decoder.decode(raw)
        assert isinstance(event, Received)
        out.append(event.command)
    return out


@pytest.mark.parametrize("fifo", [0, 16, 64], ids=["no-fifo", "16550", "usb-adapter"])
def test_a_sequenced_frame_cut_by_the_estop_is_resent_and_applied_once(fifo: int) -> None:
    """Lockstep at 9600 baud over the emulator's wire: behind a queue of sequenced frames the
    e-stop cuts the one in progress; whatever part of it still leaves (the host's FIFO), each
    command is applied once and acked, or failed by the e-stop and never applied."""

    async def once(offset_s: float) -> tuple[int, int, int]:
        port = MemoryPort(9600)
        scenario = Scenario(lamp_on_ms=None, seed=3, boot_nonce=1)
        async with emulate_on(port, scenario) as emulator:
            machine = emulator.machine
            machine.host_fifo_bytes = fifo
            frames: list[bytes] = []
            note = machine.board.on_frame  # type: ignore[attr-defined]

            def accepted(raw: bytes, world_ms: int, board_ms: int) -> None:
                frames.append(raw)
                note(raw, world_ms, board_ms)

            machine.board.on_frame = accepted  # type: ignore[attr-defined]
            async with Link(port.connect, LinkSettings(reconnect=False)) as link:
                commands = []
                for n in range(18):  # texts that do not cover each other: none superseded
                    commands += [SetServo(0, 10 + n), LcdText(n % 2, n // 2, f"frame{n:>3}")]
                futures = [link.submit(c) for c in commands]
                await asyncio.sleep(0.25 + offset_s)  # LCD texts on the line
                await link.estop()
                await asyncio.sleep(0.5)
                cuts = link.host.counters["line_cuts"]
        audit = machine.audit
        assert audit.applied_twice == 0 and audit.forged_accepted == 0
        applied = _accepted_commands(frames)
        for command, future in zip(commands, futures, strict=True):
            assert future.done()
            if future.exception() is None:
                assert applied.count(command) == 1, (offset_s, command)
            else:
                assert isinstance(future.exception(), EStopActive)
                assert applied.count(command) == 0, (offset_s, command)
        return cuts, machine.discarded_by_host, link.host.counters["retransmits"]

    async def main() -> list[tuple[int, int, int]]:
        return [await once(i * 0.0031) for i in range(8)]

    runs = run_virtual(main)
    assert all(cuts == 1 for cuts, _, _ in runs)  # the line was busy at every e-stop
    dropped = [d for _, d, _ in runs]
    if fifo == 0:  # none only when the cut frame was on its last byte
        assert sum(d > 0 for d in dropped) >= 6, dropped
    elif fifo == 64:
        assert dropped == [0] * 8  # the adapter holds the whole frame: it all goes out
    assert all(retransmits > 0 for _, _, retransmits in runs)  # the cut frame went again


@pytest.mark.parametrize("busy", [True, False], ids=["line-busy", "line-idle"])
def test_a_run_record_on_a_real_port_notes_where_the_estop_cut_the_output(
    tmp_path: Path, busy: bool
) -> None:
    """The host's record holds the frames as the link wrote them; a cut frame was written
    whole, so the record says where the e-stop dropped the rest, and only then."""
    path = tmp_path / "run.jsonl"

    async def main() -> int:
        port = MemoryPort(9600)
        async with emulate_on(port, Scenario(lamp_on_ms=None, seed=3, boot_nonce=1)):
            recorder = JobRecorder.open(path, {"source": "robot"}, {})
            async with Link(port.connect, LinkSettings(reconnect=False)) as link:
                link.on_bytes(recorder.bytes)
                if busy:
                    for n in range(6):
                        link.submit(LcdText(n % 2, 0, f"text number {n}"))
                    await asyncio.sleep(0.03)  # the first text on the line
                else:
                    await asyncio.sleep(0.3)
                await link.estop()
                await asyncio.sleep(0.2)
                cuts = int(link.host.counters["line_cuts"])
            recorder.writer.close()
        return cuts

    cuts = run_virtual(main)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    marks = [i for i, line in enumerate(lines) if line.get("kind") == "output_cut"]
    assert cuts == (1 if busy else 0)
    assert len(marks) == cuts
    sent = [i for i, line in enumerate(lines) if line.get("dir") == "to_board"]
    estops = [i for i in sent if lines[i]["hex"] == ESTOP[1:].hex()]
    assert estops  # the e-stop frame itself is in the record either way
    if busy:
        (mark,) = marks
        assert lines[mark]["by"] == "host" and "e-stop" in lines[mark]["detail"]
        assert max(i for i in sent if i < mark) < mark < estops[0]  # after the cut frame
