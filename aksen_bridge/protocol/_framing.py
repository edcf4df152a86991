"""Frames on the wire: COBS(body) + 0x00, body = header + payload + CRC-16 (big-endian).

A sequenced host frame's header is (type, seq); an unsequenced host frame's and a board frame's
is (type) alone. There is no length byte (v3): COBS delimits the frame, the CRC checks it, and
the type fixes the payload's size (a report's follows from the channels the host configured,
which the host end checks), so an insertion, deletion or truncation must pass the CRC and still
leave a size the type allows. The streaming decoder has the same three answers as the board's
C parser: keep collecting, a frame ended (decode it), or discard until the next delimiter
(oversize).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ._cobs import CobsError, cobs_decode, cobs_encode
from ._constants import (
    BOARD_HEADER_SIZE,
    CRC_SIZE,
    HOST_HEADER_SIZE,
    MAX_BODY_SIZE,
    MAX_WIRE_FRAME,
)
from ._crc import crc16
from ._errors import FrameError, FrameErrorKind, PayloadError
from ._legacy import v1_board_version, v2_board_version
from ._messages import BOARD_MESSAGES, HOST_MESSAGES, BoardMessage, Command
from ._quick_init import quick_init

__all__ = [
    "DELIMITER",
    "Direction",
    "FrameDecoder",
    "Received",
    "encode_board_frame",
    "encode_host_frame",
    "host_frame_crc",
]

DELIMITER = b"\x00"


class Direction(Enum):
    """Which way the frames being decoded travel; it fixes the header layout and type table."""

    HOST_TO_BOARD = "host_to_board"
    BOARD_TO_HOST = "board_to_host"


@quick_init
@dataclass(frozen=True, slots=True)
class Received:
    """A host frame as the board sees it: the command, its sequence number and its CRC (a NAK
    names the refused frame by it)."""

    seq: int
    command: Command
    crc: int = 0


def _host_body(command: Command, seq: int) -> bytes:
    if not 0 <= seq <= 255:
        raise ValueError(f"seq must be in 0..255, got {seq}")
    if command.SEQUENCED:
        return bytes((command.TYPE, seq)) + command.pack()
    return bytes((command.TYPE,)) + command.pack()


def _seal(body: bytes) -> bytes:
    if len(body) + CRC_SIZE > MAX_BODY_SIZE:
        raise ValueError(f"frame body of {len(body) + CRC_SIZE} bytes exceeds {MAX_BODY_SIZE}")
    crc = crc16(body)
    return cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + DELIMITER


def encode_host_frame(command: Command, seq: int) -> bytes:
    """The wire bytes of ``command`` with sequence number ``seq`` (host to board); an unsequenced
    command's frame carries none (pass 0)."""
    return _seal(_host_body(command, seq))


def host_frame_crc(command: Command, seq: int) -> int:
    """The CRC that the frame of ``command`` with ``seq`` carries (what a NAK for it names)."""
    return crc16(_host_body(command, seq))


def encode_board_frame(message: BoardMessage) -> bytes:
    """The wire bytes of ``message`` (board to host)."""
    return _seal(bytes((message.TYPE,)) + message.pack())


# In the emulator every host frame is decoded twice, by the audit as the host writes it and by
# the board as it arrives, a few milliseconds apart. Decoding is a function of the bytes alone
# (the results are frozen), so the last few host frames' results are kept: (result, whether it
# reached the CRC check).
_RECENT_MAX = 64
_RECENT_HOST_FRAMES: dict[bytes, tuple[BoardMessage | Received | FrameError, int]] = {}


@dataclass
class FrameDecoder:
    """Turns byte chunks of any size into messages and FrameError events.

    Nothing it is fed raises: every damaged frame is one FrameError naming its reason, and the
    decoder is back in step at the first frame after the next 0x00 delimiter.
    """

    direction: Direction
    frames: int = 0
    checked: int = 0  # frames that reached the CRC check (the damage figures' denominator)
    errors: dict[FrameErrorKind, int] = field(
        default_factory=lambda: dict.fromkeys(FrameErrorKind, 0)
    )
    _buffer: bytearray = field(default_factory=bytearray)
    _discarding: bool = False
    # Host frames (the board's side)? Asked per frame; an enum member's lookup is dear on 3.11.
    _host: bool = field(init=False, default=False)

    def __post_init__(self) -> None:
        self._host = self.direction is Direction.HOST_TO_BOARD

    def feed(self, data: bytes) -> list[BoardMessage | Received | FrameError]:
        events: list[BoardMessage | Received | FrameError] = []
        start = 0
        while True:
            zero = data.find(0, start)
            if zero < 0:
                self._collect(data[start:], events)
                return events
            if self._buffer or self._discarding or zero - start > MAX_WIRE_FRAME - 1:
                self._collect(data[start:zero], events)
                self._end_frame(events)
            elif zero > start:  # a whole frame in this chunk (the usual): not via the buffer
                self._frame(bytes(data[start:zero]), events)
            start = zero + 1

    def _collect(self, chunk: bytes, events: list[BoardMessage | Received | FrameError]) -> None:
        if self._discarding or not chunk:
            return
        self._buffer += chunk
        if len(self._buffer) > MAX_WIRE_FRAME - 1:
            self._error(
                events,
                FrameError(
                    FrameErrorKind.OVERSIZE,
                    f"no delimiter within {MAX_WIRE_FRAME} bytes; discarding to the next 0x00",
                ),
            )
            self._buffer.clear()
            self._discarding = True

    def _end_frame(self, events: list[BoardMessage | Received | FrameError]) -> None:
        if self._discarding:
            self._discarding = False
            return
        if not self._buffer:
            return  # an idle or resynchronising delimiter, not a frame
        encoded = bytes(self._buffer)
        self._buffer.clear()
        self._frame(encoded, events)

    def _frame(self, encoded: bytes, events: list[BoardMessage | Received | FrameError]) -> None:
        event = self.decode(encoded)
        if isinstance(event, FrameError):
            self._error(events, event)
        else:
            self.frames += 1
            events.append(event)

    def recount_as_damaged(self, kind: FrameErrorKind) -> None:
        """A frame this decoder yielded that a check above it refused (the host end's report
        of another size than its stream's): counted as that error, not as a frame."""
        self.frames -= 1
        self.errors[kind] += 1

    def _error(self, events: list[BoardMessage | Received | FrameError], error: FrameError) -> None:
        self.errors[error.kind] += 1
        events.append(error)

    def decode(self, encoded: bytes) -> BoardMessage | Received | FrameError:
        """Decode one COBS-encoded frame without its delimiter."""
        if not self._host:
            return self._decode(encoded)
        hit = _RECENT_HOST_FRAMES.get(encoded)
        if hit is not None:
            result, checked = hit
            self.checked += checked
            return result
        before = self.checked
        result = self._decode(encoded)
        if len(_RECENT_HOST_FRAMES) >= _RECENT_MAX:
            _RECENT_HOST_FRAMES.clear()
        _RECENT_HOST_FRAMES[encoded] = (result, self.checked - before)
        return result

    def _decode(self, encoded: bytes) -> BoardMessage | Received | FrameError:
        try:
            body = cobs_decode(encoded)
        except CobsError as exc:
            return FrameError(FrameErrorKind.GARBAGE, str(exc))
        host = self._host
        if len(body) < BOARD_HEADER_SIZE + CRC_SIZE:
            return FrameError(
                FrameErrorKind.BAD_LENGTH,
                f"frame of {len(body)} bytes is shorter than type and CRC "
                f"({BOARD_HEADER_SIZE + CRC_SIZE})",
            )
        self.checked += 1
        crc = crc16(body[:-CRC_SIZE])
        got = body[-2] << 8 | body[-1]
        if crc != got:
            version = None if host else v1_board_version(body)
            if version is not None:
                return _legacy(version)
            return FrameError(
                FrameErrorKind.BAD_CRC, f"CRC 0x{got:04x} does not match computed 0x{crc:04x}"
            )
        frame_type = body[0]
        cls: type[Command] | type[BoardMessage] | None
        seq = 0 if host else None  # an unsequenced host frame has none: a NAK names it with 0
        header = BOARD_HEADER_SIZE
        sequenced = False
        if host:
            command_cls = cls = HOST_MESSAGES.get(frame_type)
            sequenced = command_cls is None or command_cls.SEQUENCED  # unknown: read with a seq
        else:
            cls = BOARD_MESSAGES.get(frame_type)
        if sequenced:
            if len(body) < HOST_HEADER_SIZE + CRC_SIZE:
                return FrameError(
                    FrameErrorKind.BAD_LENGTH,
                    f"frame of {len(body)} bytes has no seq byte for type 0x{frame_type:02x}",
                )
            seq, header = body[1], HOST_HEADER_SIZE
        if cls is None:
            return FrameError(
                FrameErrorKind.UNKNOWN_TYPE,
                f"unknown frame type 0x{frame_type:02x} for {self.direction.value}",
                frame_type,
                seq,
                got,
            )
        payload = body[header:-CRC_SIZE]
        try:
            message = cls.unpack(payload)
        except PayloadError as error:  # not ``exc`` again: mypyc gives it the first one's type
            if not host:
                version = v2_board_version(body)
                if version is not None:
                    return _legacy(version)
            return FrameError(error.kind, error.detail, frame_type, seq, got)
        if host:
            assert isinstance(message, Command) and seq is not None
            return Received(seq, message, got)
        assert isinstance(message, BoardMessage)
        return message


def _legacy(version: int) -> FrameError:
    return FrameError(
        FrameErrorKind.LEGACY, f"a frame of protocol {version}: the board speaks protocol {version}"
    )
