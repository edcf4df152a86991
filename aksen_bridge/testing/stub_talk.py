"""Talking to the C stub as its host does, and replaying steps on both boards.

``Talk`` is the host's protocol end over a byte stream (a pty to the host build or to uCsim);
``SideChannel`` is what a conversation needs of a C board's side channel. ``python_steps`` and
``c_steps`` replay the same steps on the Python BoardEnd and on a lockstep host build, and
``events_for`` says which actuator events the C board must show for what BoardEnd applied.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from ..firmware import (
    ActuatorEvent,
    HostBuildProcess,
    LcdClearEvent,
    LcdTextEvent,
    LedEvent,
    MotorsEvent,
    ServoEvent,
    drain_socket,
)
from ..protocol import (
    DEADLINE_MODULO,
    Ack,
    BoardEnd,
    BoardInfo,
    BoardMessage,
    Command,
    Direction,
    EmergencyStop,
    FrameDecoder,
    FrameError,
    HostEnd,
    LcdClear,
    LcdText,
    Nak,
    Ping,
    Received,
    SetLeds,
    SetMotors,
    SetServo,
    cobs_decode,
    cobs_encode,
    crc16,
    encode_host_frame,
)

__all__ = [
    "BOOT_ID",
    "FAR_DEADLINE",
    "SENSORS",
    "SideChannel",
    "Talk",
    "c_steps",
    "events_for",
    "host_frame",
    "is_ack",
    "is_nak",
    "motors",
    "python_steps",
    "wait_event",
    "wire_crc",
]

BOOT_ID = 0x1234
FAR_DEADLINE = 8_000  # ms ahead of board time: in time (under half the 16,384 ms window)
SENSORS: dict[str, Any] = {"analog": [10 * i for i in range(16)], "digital": 1, "dips": 0b0100}


def host_frame(frame_type: int, seq: int | None, payload: bytes) -> str:
    """The wire hex of a hand-made host frame; ``seq`` None leaves the seq byte out (as an
    unsequenced type's frame has none)."""
    body = bytes((frame_type,) if seq is None else (frame_type, seq)) + payload
    crc = crc16(body)
    return (cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00").hex()


def wire_crc(wire_hex: str) -> int:
    """The CRC a frame carries (what a NAK for it names), from its wire hex."""
    body = cobs_decode(bytes.fromhex(wire_hex).rstrip(b"\x00"))
    return body[-2] << 8 | body[-1]


def motors(left: int, right: int, now_ms: int = 0, ahead: int = FAR_DEADLINE) -> SetMotors:
    """SetMotors whose deadline is ``ahead`` ms after board time ``now_ms``."""
    return SetMotors(left, right, (now_ms + ahead) % DEADLINE_MODULO)


def events_for(applied: list[Command], watchdog_trip: bool) -> list[ActuatorEvent]:
    """The actuator events the C board must show for what BoardEnd said to apply."""
    events: list[ActuatorEvent] = []
    for c in applied:
        if isinstance(c, SetMotors):
            events.append(MotorsEvent(c.left, c.right))
        elif isinstance(c, EmergencyStop):
            events.append(MotorsEvent(0, 0))
        elif isinstance(c, SetServo):
            events.append(ServoEvent(c.port, c.angle))
        elif isinstance(c, SetLeds):
            events += [LedEvent(i, bool(c.values >> i & 1)) for i in range(4) if c.mask >> i & 1]
        elif isinstance(c, LcdText):
            events.append(LcdTextEvent(c.row, c.column, c.text))
        elif isinstance(c, LcdClear):
            events.append(LcdClearEvent())
    if watchdog_trip:
        events.append(MotorsEvent(0, 0))
    return events


def python_steps(steps: list[dict[str, Any]], boot_id: int = BOOT_ID) -> list[dict[str, Any]]:
    """Each step's tx (hex) and events from a fresh Python BoardEnd (as tests/vectors does)."""
    end = BoardEnd(BoardInfo(), boot_id)
    results: list[dict[str, Any]] = []
    for step in steps:
        if step.get("boot"):
            end.boot()
            results.append({"tx": end.data_to_send().hex(), "events": []})
            continue
        t = step["t"]
        applied = end.receive_data(bytes.fromhex(step.get("rx", "")), t)
        trip = end.poll(t) is not None
        if end.report_due(t):
            s = step.get("sensors", SENSORS)
            end.send_report(t, s["digital"], s["dips"], s["analog"])
        results.append({"tx": end.data_to_send().hex(), "events": events_for(applied, trip)})
    return results


def c_steps(board: HostBuildProcess, steps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The same steps on a lockstep host build whose UART is a socket."""
    assert board.uart is not None
    results: list[dict[str, Any]] = []
    sensors: dict[str, Any] | None = None
    for step in steps:
        if step.get("boot"):
            board.state()  # a barrier: the boot output has been written before the answer
            results.append({"tx": drain_socket(board.uart).hex(), "events": board.events()})
            continue
        s = step.get("sensors", SENSORS)
        if s != sensors:
            board.set_analog(s["analog"])
            board.set_digital(s["digital"])
            board.set_dips(s["dips"])
            sensors = s
        board.uart.sendall(bytes.fromhex(step.get("rx", "")))
        events = board.step(step["t"])
        results.append({"tx": drain_socket(board.uart).hex(), "events": events})
    return results


class Talk:
    """The host's protocol end over a byte stream: sends commands, waits for board messages."""

    def __init__(self, write: Callable[[bytes], None], read: Callable[[float], bytes]) -> None:
        self._write = write
        self._read = read
        self.host = HostEnd()
        self.decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        self._seen: list[BoardMessage] = []

    def handshake(self) -> None:
        self._write(self.host.handshake())

    def send(self, command: Command) -> int:
        sent = self.host.send(command)
        self._write(sent.frame)
        return sent.seq

    def raw(self, data: bytes) -> None:
        self._write(data)

    def refused(self, seq: int) -> None:
        """A refusal NAK for ``seq``: the board consumes nothing, so ``seq`` is sent again
        next."""
        self.host.retire(seq)
        self.host.next_seq = seq

    def emergency_stop(self) -> None:
        """EmergencyStop is unsequenced (no seq byte); the board answers with a report."""
        self._write(encode_host_frame(EmergencyStop(), 0))

    def setpoint(self, command: SetMotors) -> None:
        """SetMotors is unsequenced (no seq byte) and never answered: the board takes it only
        when it is in time and its deadline is newer than the last one taken (while that one has
        not passed)."""
        self._write(encode_host_frame(command, 0))

    def barrier(self, timeout: float) -> list[BoardMessage]:
        """A Ping acked: every byte written before it has been through the board's core.
        Returns the messages that came before the Ping's ack."""
        seq = self.send(Ping())
        seen: list[BoardMessage] = []

        def acked(message: BoardMessage) -> bool:
            seen.append(message)
            return is_ack(seq)(message)

        self.expect(acked, timeout)
        return seen[:-1]

    def _pull(self, timeout: float) -> None:
        for event in self.decoder.feed(self._read(timeout)):
            assert not isinstance(event, FrameError), f"the board sent a bad frame: {event}"
            assert not isinstance(event, Received)
            self._seen.append(event)

    def expect(
        self, predicate: Callable[[BoardMessage], bool], timeout: float = 2.0
    ) -> BoardMessage:
        """The first message (old ones first) that ``predicate`` accepts; earlier ones are
        dropped."""
        deadline = time.monotonic() + timeout
        while True:
            while self._seen:
                message = self._seen.pop(0)
                if predicate(message):
                    return message
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError("the board did not send the expected message in time")
            self._pull(min(left, 0.05))

    def collect(self, seconds: float) -> list[BoardMessage]:
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            self._pull(min(left, 0.05))
        out, self._seen = self._seen, []
        return out


class SideChannel(Protocol):
    """What the conversation needs of a simulated board (HostBuildProcess or UcsimProcess)."""

    def set_analog(self, values: Sequence[int]) -> None: ...
    def set_digital(self, bits: int) -> None: ...
    def set_dips(self, bits: int) -> None: ...
    def events(self, timeout: float = 0.0) -> list[ActuatorEvent]: ...


def wait_event(board: SideChannel, wanted: ActuatorEvent, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    seen: list[ActuatorEvent] = []
    while time.monotonic() < deadline:
        events = board.events(timeout=0.05)
        seen += events
        if wanted in events:
            return
    raise AssertionError(f"no {wanted} from the board within {timeout} s; saw {seen}")


def is_ack(seq: int) -> Callable[[BoardMessage], bool]:
    return lambda m: isinstance(m, Ack) and m.seq == seq


def is_nak(seq: int, code: int) -> Callable[[BoardMessage], bool]:
    return lambda m: isinstance(m, Nak) and m.seq == seq and m.code == code
