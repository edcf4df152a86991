"""Frames on the wire: COBS(body) + 0x00, body = header + payload + CRC-16 (big-endian).

A host frame's header is (type, seq, len); a board frame's header is (type, len); ``len`` is the
payload's size. The length byte makes every insertion, deletion and truncation a structural
error unless the damage also rewrites the length byte consistently and passes the CRC. The
streaming decoder has the same three answers as the board's C parser: keep collecting, a frame
ended (decode it), or discard until the next delimiter (oversize).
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
from ._legacy import v1_board_version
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
    payload = command.pack()
    return bytes((command.TYPE, seq, len(payload))) + payload


def _seal(body: bytes) -> bytes:
    if len(body) + CRC_SIZE > MAX_BODY_SIZE:
        raise ValueError(f"frame body of {len(body) + CRC_SIZE} bytes exceeds {MAX_BODY_SIZE}")
    crc = crc16(body)
    return cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + DELIMITER


def encode_host_frame(command: Command, seq: int) -> bytes:
    """The wire bytes of ``command`` with sequence number ``seq`` (host to board); unsequenced
    commands go with seq 0."""
    return _seal(_host_body(command, seq))


def host_frame_crc(command: Command, seq: int) -> int:
    """The CRC that the frame of ``command`` with ``seq`` carries (what a NAK for it names)."""
    return crc16(_host_body(command, seq))


def encode_board_frame(message: BoardMessage) -> bytes:
    """The wire bytes of ``message`` (board to host)."""
    payload = message.pack()
    return _seal(bytes((message.TYPE, len(payload))) + payload)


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
        header = HOST_HEADER_SIZE if host else BOARD_HEADER_SIZE
        if len(body) < header + CRC_SIZE:
            return FrameError(
                FrameErrorKind.BAD_LENGTH,
                f"frame of {len(body)} bytes is shorter than header and CRC ({header + CRC_SIZE})",
            )
        self.checked += 1
        crc = crc16(body[:-CRC_SIZE])
        got = body[-2] << 8 | body[-1]
        if crc != got:
            if not host:
                version = v1_board_version(body)
                if version is not None:
                    return FrameError(
                        FrameErrorKind.LEGACY,
                        f"a frame of protocol {version}: the board speaks protocol {version}",
                    )
            return FrameError(
                FrameErrorKind.BAD_CRC, f"CRC 0x{got:04x} does not match computed 0x{crc:04x}"
            )
        payload = body[header:-CRC_SIZE]
        if body[header - 1] != len(payload):
            return FrameError(
                FrameErrorKind.BAD_LENGTH,
                f"length byte says {body[header - 1]} payload bytes, the frame has {len(payload)}",
            )
        frame_type = body[0]
        seq = body[1] if host else None
        table: dict[int, type[Command]] | dict[int, type[BoardMessage]]
        table = HOST_MESSAGES if host else BOARD_MESSAGES
        cls = table.get(frame_type)
        if cls is None:
            return FrameError(
                FrameErrorKind.UNKNOWN_TYPE,
                f"unknown frame type 0x{frame_type:02x} for {self.direction.value}",
                frame_type,
                seq,
                got,
            )
        try:
            message = cls.unpack(payload)
        except PayloadError as error:  # not ``exc`` again: mypyc gives it the first one's type
            return FrameError(error.kind, error.detail, frame_type, seq, got)
        if seq is not None:
            assert isinstance(message, Command)
            return Received(seq, message, got)
        assert isinstance(message, BoardMessage)
        return message
