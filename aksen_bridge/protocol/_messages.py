"""The messages of protocol v3: one frozen dataclass per frame type, with its payload layout.

Multi-byte fields are little-endian. Each class packs only its payload; the frame header (type,
and for host frames the sequence number) and the CRC are added by the framing layer.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import ClassVar, Self

from ._constants import (
    BOARD_HEADER_SIZE,
    COUNTER_MODULO,
    COUNTERS,
    CRC_SIZE,
    DEADLINE_MODULO,
    LCD_COLUMNS,
    LCD_ROWS,
    MAX_ANALOG_CHANNELS,
    MAX_MOTOR_SPEED,
    MAX_REPORT_PERIOD_MS,
    MAX_SERVO_ANGLE,
    MAX_WATCHDOG_TTL_MS,
    MIN_REPORT_PERIOD_MS,
    MIN_WATCHDOG_TTL_MS,
    BoardType,
    HostType,
)
from ._errors import FrameErrorKind, PayloadError
from ._quick_init import quick_init

__all__ = [
    "BOARD_MESSAGES",
    "HOST_MESSAGES",
    "Ack",
    "BoardMessage",
    "Command",
    "ConfigureCounters",
    "ConfigureReports",
    "EdgeCounter",
    "EmergencyStop",
    "Identify",
    "IdentifyRequest",
    "LcdClear",
    "LcdText",
    "Message",
    "Nak",
    "Ping",
    "Release",
    "SensorReport",
    "SetLeds",
    "SetMotors",
    "SetServo",
    "SetWatchdog",
    "deadline_after",
]


def _check(name: str, value: int, low: int, high: int) -> None:
    if not low <= value <= high:
        raise ValueError(f"{name} must be in {low}..{high}, got {value}")


def _check_channels(name: str, channels: tuple[int, ...]) -> None:
    """Analog channel numbers as a mask carries them: each in range, ascending, no repeats."""
    for ch in channels:
        _check(name, ch, 0, MAX_ANALOG_CHANNELS - 1)
    if list(channels) != sorted(set(channels)):
        raise ValueError(f"{name}s must be ascending and unique, got {list(channels)}")


def _channels(mask: int) -> tuple[int, ...]:
    return tuple(ch for ch in range(MAX_ANALOG_CHANNELS) if mask >> ch & 1)


def _mask(channels: tuple[int, ...]) -> int:
    mask = 0
    for ch in channels:
        mask |= 1 << ch
    return mask


class Message:
    """Base of every message. ``TYPE`` is the frame type byte; ``SIZE`` the fixed payload size,
    or None when the size varies (then ``unpack`` checks it)."""

    __slots__ = ()
    TYPE: ClassVar[int]
    SIZE: ClassVar[int | None] = 0

    def pack(self) -> bytes:
        return b""

    @classmethod
    def unpack(cls, payload: bytes) -> Self:
        cls._check_size(payload)
        return cls._build(payload)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls()

    @classmethod
    def _check_size(cls, payload: bytes) -> None:
        if cls.SIZE is not None and len(payload) != cls.SIZE:
            raise PayloadError(
                FrameErrorKind.BAD_LENGTH,
                f"{cls.__name__} payload must be {cls.SIZE} bytes, got {len(payload)}",
            )

    @classmethod
    def _construct(cls, *args: object) -> Self:
        """Build from wire fields; a range violation becomes an OUT_OF_RANGE payload error."""
        try:
            return cls(*args)
        except ValueError as exc:
            raise PayloadError(FrameErrorKind.OUT_OF_RANGE, f"{cls.__name__}: {exc}") from None


class Command(Message):
    """A host-to-board message. All but IdentifyRequest are sequenced and acknowledged."""

    __slots__ = ()
    SEQUENCED: ClassVar[bool] = True


class BoardMessage(Message):
    """A board-to-host message."""

    __slots__ = ()


# --- host to board -------------------------------------------------------------------------------


# What a v2 board reads as its header's seq and length byte: so a v2 board answers a v3
# IdentifyRequest with its own Identify, and the host can say which protocol it speaks.
_V2_READABLE = bytes((0, 2))


@dataclass(frozen=True, slots=True)
class IdentifyRequest(Command):
    """Asks for Identify and (re)synchronises the sequence numbers: the board takes
    ``next_seq`` as the next command it will apply. Not itself sequenced.

    Wire: 0x00 0x02 (fixed: a v2 board's seq and length byte), host_version u8, next_seq u8.
    """

    TYPE: ClassVar[int] = HostType.IDENTIFY_REQUEST
    SIZE: ClassVar[int | None] = 4
    SEQUENCED: ClassVar[bool] = False
    host_version: int
    next_seq: int

    def __post_init__(self) -> None:
        _check("host_version", self.host_version, 0, 255)
        _check("next_seq", self.next_seq, 0, 255)

    def pack(self) -> bytes:
        return _V2_READABLE + bytes((self.host_version, self.next_seq))

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        if payload[:2] != _V2_READABLE:
            raise PayloadError(
                FrameErrorKind.OUT_OF_RANGE,
                f"IdentifyRequest must start with 00 02, got {payload[:2].hex(' ')}",
            )
        return cls._construct(payload[2], payload[3])


@dataclass(frozen=True, slots=True)
class Ping(Command):
    """Always answered at once with an Ack frame: the host measures round trips with it."""

    TYPE: ClassVar[int] = HostType.PING


_MOTOR_SPEED_BITS = 4
_MOTOR_SPEED_MASK = 0x0F
_LEFT_BACKWARD = 0x100
_RIGHT_BACKWARD = 0x200
_DEADLINE_SHIFT = 10


def deadline_after(deadline: int, other: int) -> bool:
    """True when board time ``deadline`` comes after ``other``: 1 to 8191 ms ahead, modulo
    16384. Half the window or more ahead counts as behind: a deadline passed, or an older one."""
    return 0 < (deadline - other) % DEADLINE_MODULO < DEADLINE_MODULO // 2


@quick_init
@dataclass(frozen=True, slots=True)
class SetMotors(Command):
    """Both wheels in one frame, so they change together. Speed -10..10; negative is backward.

    ``deadline_ms`` is the board time (mod 16384) after which the command is stale: the board
    does not apply a SetMotors that arrives late (a late stop still stops), so a command queued
    behind noise never moves the robot on old sensor data.

    Not sequenced: a setpoint, the newest wins. The board takes one only if its deadline is
    newer than the last one taken (while that one has not passed), so a lost SetMotors never
    holds back the next (in order delivery would make every one behind a lost frame late) and a
    repeat is never applied twice.

    Wire: 3 bytes, a u24 little-endian: left speed in bits 0..3, right speed in 4..7, left
    backward bit 8, right backward bit 9, the deadline in bits 10..23. Every bit is used, so
    only a speed over 10 is out of range; packing it into 3 bytes (v2: 4) is a millisecond off
    every control cycle's latency at 9600 baud.
    """

    TYPE: ClassVar[int] = HostType.SET_MOTORS
    SIZE: ClassVar[int | None] = 3
    SEQUENCED: ClassVar[bool] = False
    left: int
    right: int
    deadline_ms: int

    def __post_init__(self) -> None:
        m = MAX_MOTOR_SPEED
        top = DEADLINE_MODULO - 1
        if -m <= self.left <= m and -m <= self.right <= m and 0 <= self.deadline_ms <= top:
            return  # all in range: the checks below would pass (the common case, every cycle)
        _check("left", self.left, -m, m)
        _check("right", self.right, -m, m)
        _check("deadline_ms", self.deadline_ms, 0, top)

    def pack(self) -> bytes:
        left, right = self.left, self.right
        v = (
            abs(left)
            | abs(right) << _MOTOR_SPEED_BITS
            | (_LEFT_BACKWARD if left < 0 else 0)
            | (_RIGHT_BACKWARD if right < 0 else 0)
            | self.deadline_ms << _DEADLINE_SHIFT
        )
        return bytes((v & 0xFF, v >> 8 & 0xFF, v >> 16))

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        v = payload[0] | payload[1] << 8 | payload[2] << 16
        left = v & _MOTOR_SPEED_MASK
        right = v >> _MOTOR_SPEED_BITS & _MOTOR_SPEED_MASK
        for name, speed in (("left", left), ("right", right)):
            if speed > MAX_MOTOR_SPEED:
                raise PayloadError(
                    FrameErrorKind.OUT_OF_RANGE,
                    f"SetMotors: {name} speed must be in 0..{MAX_MOTOR_SPEED}, got {speed}",
                )
        return cls(
            -left if v & _LEFT_BACKWARD else left,
            -right if v & _RIGHT_BACKWARD else right,
            v >> _DEADLINE_SHIFT,
        )

    @property
    def stops(self) -> bool:
        return self.left == 0 and self.right == 0


@dataclass(frozen=True, slots=True)
class SetServo(Command):
    """Servo ``port`` to ``angle`` degrees (0..180; the board refuses ports it does not have)."""

    TYPE: ClassVar[int] = HostType.SET_SERVO
    SIZE: ClassVar[int | None] = 2
    port: int
    angle: int

    def __post_init__(self) -> None:
        _check("port", self.port, 0, 7)
        _check("angle", self.angle, 0, MAX_SERVO_ANGLE)

    def pack(self) -> bytes:
        return bytes((self.port, self.angle))

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls._construct(payload[0], payload[1])


@dataclass(frozen=True, slots=True)
class SetLeds(Command):
    """Sets the LEDs whose bit is in ``mask`` to the matching bit of ``values``; others stay."""

    TYPE: ClassVar[int] = HostType.SET_LEDS
    SIZE: ClassVar[int | None] = 2
    mask: int
    values: int

    def __post_init__(self) -> None:
        _check("mask", self.mask, 0, 255)
        _check("values", self.values, 0, 255)

    def pack(self) -> bytes:
        return bytes((self.mask, self.values))

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls._construct(payload[0], payload[1])


@dataclass(frozen=True, slots=True)
class LcdText(Command):
    """Writes ``text`` (printable ASCII, 1..16 characters) at ``row``, ``column`` of the 2 x 16 LCD;
    the text must end on the row."""

    TYPE: ClassVar[int] = HostType.LCD_TEXT
    SIZE: ClassVar[int | None] = None
    row: int
    column: int
    text: str

    def __post_init__(self) -> None:
        _check("row", self.row, 0, LCD_ROWS - 1)
        _check("column", self.column, 0, LCD_COLUMNS - 1)
        _check("text length", len(self.text), 1, LCD_COLUMNS - self.column)
        bad = [c for c in self.text if not " " <= c <= "~"]
        if bad:
            raise ValueError(f"text must be printable ASCII, got {bad[0]!r}")

    def pack(self) -> bytes:
        return bytes((self.row, self.column)) + self.text.encode("ascii")

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        if not 3 <= len(payload) <= 2 + LCD_COLUMNS:
            raise PayloadError(
                FrameErrorKind.BAD_LENGTH,
                f"LcdText payload must be 3..{2 + LCD_COLUMNS} bytes, got {len(payload)}",
            )
        return cls._construct(payload[0], payload[1], payload[2:].decode("latin-1"))


@dataclass(frozen=True, slots=True)
class LcdClear(Command):
    TYPE: ClassVar[int] = HostType.LCD_CLEAR


@dataclass(frozen=True, slots=True)
class ConfigureReports(Command):
    """Streams a SensorReport every ``period_ms`` (0 stops the stream) with the analog
    ``channels`` in ascending order. Wire: period u16, channel bit mask u16."""

    TYPE: ClassVar[int] = HostType.CONFIGURE_REPORTS
    SIZE: ClassVar[int | None] = 4
    period_ms: int
    channels: tuple[int, ...]

    def __post_init__(self) -> None:
        if self.period_ms != 0:
            _check("period_ms", self.period_ms, MIN_REPORT_PERIOD_MS, MAX_REPORT_PERIOD_MS)
        _check_channels("channel", self.channels)

    @property
    def mask(self) -> int:
        return _mask(self.channels)

    def pack(self) -> bytes:
        return struct.pack("<HH", self.period_ms, self.mask)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        period, mask = struct.unpack("<HH", payload)
        return cls._construct(period, _channels(mask))


@dataclass(frozen=True, slots=True)
class EdgeCounter:
    """One board-side edge counter: it counts each time any of the analog ``channels`` rises
    above ``on``, and re-arms once all of them are below ``off``. No channels: the counter is
    off. The board samples on every pass of its main loop, far faster than it reports, so an
    event the host needs (a crossing passed, a line met in a turn) survives the loss of the
    reports that would have shown it."""

    channels: tuple[int, ...] = ()
    on: int = 255
    off: int = 0

    def __post_init__(self) -> None:
        _check_channels("counter channel", self.channels)
        _check("counter on", self.on, 0, 255)
        _check("counter off", self.off, 0, 255)
        if self.channels and self.off > self.on:
            raise ValueError(f"counter off ({self.off}) must not be above on ({self.on})")

    @property
    def mask(self) -> int:
        return _mask(self.channels)


@dataclass(frozen=True, slots=True)
class ConfigureCounters(Command):
    """Sets the board's ``COUNTERS`` edge counters and clears their counts. Wire per counter:
    channel bit mask u16, on u8, off u8 (a zero mask switches the counter off)."""

    TYPE: ClassVar[int] = HostType.CONFIGURE_COUNTERS
    SIZE: ClassVar[int | None] = 4 * COUNTERS
    counters: tuple[EdgeCounter, ...]

    def __post_init__(self) -> None:
        if len(self.counters) != COUNTERS:
            raise ValueError(f"needs {COUNTERS} counters, got {len(self.counters)}")

    def pack(self) -> bytes:
        return b"".join(struct.pack("<HBB", c.mask, c.on, c.off) for c in self.counters)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        fields = [struct.unpack_from("<HBB", payload, 4 * i) for i in range(COUNTERS)]
        try:
            counters = tuple(EdgeCounter(_channels(mask), on, off) for mask, on, off in fields)
        except ValueError as exc:
            raise PayloadError(FrameErrorKind.OUT_OF_RANGE, f"ConfigureCounters: {exc}") from None
        return cls._construct(counters)


@dataclass(frozen=True, slots=True)
class SetWatchdog(Command):
    """Motors stop when no valid frame has arrived for ``ttl_ms`` (50..10000)."""

    TYPE: ClassVar[int] = HostType.SET_WATCHDOG
    SIZE: ClassVar[int | None] = 2
    ttl_ms: int

    def __post_init__(self) -> None:
        _check("ttl_ms", self.ttl_ms, MIN_WATCHDOG_TTL_MS, MAX_WATCHDOG_TTL_MS)

    def pack(self) -> bytes:
        return struct.pack("<H", self.ttl_ms)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls._construct(struct.unpack("<H", payload)[0])


@dataclass(frozen=True, slots=True)
class EmergencyStop(Command):
    """Motors off at once and held off (nonzero SetMotors refused) until Release.

    Not sequenced: it is applied whenever it arrives, synced or not, even behind a lost frame,
    and answered at once with a SensorReport whose e-stop bit confirms it."""

    TYPE: ClassVar[int] = HostType.EMERGENCY_STOP
    SEQUENCED: ClassVar[bool] = False


@dataclass(frozen=True, slots=True)
class Release(Command):
    TYPE: ClassVar[int] = HostType.RELEASE


# --- board to host -------------------------------------------------------------------------------

_IDENTIFY = struct.Struct("<BBBHBBBBBBBHBBB")


@dataclass(frozen=True, slots=True)
class Identify(BoardMessage):
    """Sent at boot (unasked) and in answer to IdentifyRequest. A new ``boot_id`` means a reset."""

    TYPE: ClassVar[int] = BoardType.IDENTIFY
    SIZE: ClassVar[int | None] = _IDENTIFY.size
    protocol_version: int
    firmware_major: int
    firmware_minor: int
    boot_id: int
    last_seq: int
    analog_channels: int
    digital_inputs: int
    dip_switches: int
    motors: int
    servos: int
    leds: int
    watchdog_ttl_ms: int
    min_report_period_ms: int
    max_report_channels: int
    rx_window: int

    def pack(self) -> bytes:
        return _IDENTIFY.pack(
            self.protocol_version,
            self.firmware_major,
            self.firmware_minor,
            self.boot_id,
            self.last_seq,
            self.analog_channels,
            self.digital_inputs,
            self.dip_switches,
            self.motors,
            self.servos,
            self.leds,
            self.watchdog_ttl_ms,
            self.min_report_period_ms,
            self.max_report_channels,
            self.rx_window,
        )

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls(*_IDENTIFY.unpack(payload))


_STATUS_DIPS = 0x0F
_STATUS_WATCHDOG = 0x10
_STATUS_ESTOP = 0x20
_STATUS_RX_ERROR = 0x40
_STATUS_STALE = 0x80


_REPORT_HEAD = 6  # time, ack, status, digital, edge counts
_REPORT = struct.Struct("<HBBBB")


@quick_init
@dataclass(frozen=True, slots=True)
class SensorReport(BoardMessage):
    """Streamed at the configured period. Wire: time u16 (board ms, wraps at 65536), ack u8,
    status u8 (bits 0..3 DIPs, 4 watchdog hold, 5 e-stop hold, 6 receive error since the last
    report, 7 a SetMotors arrived after its deadline since the last report), digital inputs u8,
    edge counts u8 (counter 0 in bits 0..3, counter 1 in bits 4..7, each mod 16), then one byte
    per configured analog channel."""

    TYPE: ClassVar[int] = BoardType.REPORT
    SIZE: ClassVar[int | None] = None
    time_ms: int
    ack: int
    dips: int
    watchdog_hold: bool
    estop_hold: bool
    rx_error: bool
    digital: int
    analog: tuple[int, ...]
    stale: bool = False
    counts: tuple[int, ...] = (0,) * COUNTERS

    @staticmethod
    def wire_size(channels: int) -> int:
        """Bytes on the wire of a report with ``channels`` analog values: header, payload, CRC,
        the COBS code byte and the delimiter."""
        return BOARD_HEADER_SIZE + _REPORT_HEAD + channels + CRC_SIZE + 2

    def pack(self) -> bytes:
        status = (
            (self.dips & _STATUS_DIPS)
            | (_STATUS_WATCHDOG if self.watchdog_hold else 0)
            | (_STATUS_ESTOP if self.estop_hold else 0)
            | (_STATUS_RX_ERROR if self.rx_error else 0)
            | (_STATUS_STALE if self.stale else 0)
        )
        counts = (self.counts[0] % COUNTER_MODULO) | (self.counts[1] % COUNTER_MODULO) << 4
        head = _REPORT.pack(self.time_ms, self.ack, status, self.digital, counts)
        return head + bytes(self.analog)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        if not _REPORT_HEAD <= len(payload) <= _REPORT_HEAD + MAX_ANALOG_CHANNELS:
            raise PayloadError(
                FrameErrorKind.BAD_LENGTH,
                f"SensorReport payload must be {_REPORT_HEAD}..{_REPORT_HEAD + MAX_ANALOG_CHANNELS}"
                f" bytes, got {len(payload)}",
            )
        time_ms, ack, status, digital, counts = _REPORT.unpack_from(payload)
        return cls(
            time_ms,
            ack,
            status & _STATUS_DIPS,
            bool(status & _STATUS_WATCHDOG),
            bool(status & _STATUS_ESTOP),
            bool(status & _STATUS_RX_ERROR),
            digital,
            tuple(payload[_REPORT_HEAD:]),
            bool(status & _STATUS_STALE),
            (counts & 0x0F, counts >> 4),
        )


@dataclass(frozen=True, slots=True)
class Ack(BoardMessage):
    """Every command up to and including ``seq`` has been applied (or was a duplicate)."""

    TYPE: ClassVar[int] = BoardType.ACK
    SIZE: ClassVar[int | None] = 1
    seq: int

    def pack(self) -> bytes:
        return bytes((self.seq,))

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls(payload[0])


@dataclass(frozen=True, slots=True)
class Nak(BoardMessage):
    """Command ``seq`` was refused for ``code`` (a NakCode): not applied, and its sequence number
    not consumed. ``crc`` is the refused frame's own CRC, so the host can tell which of its
    frames is meant (a late NAK for a frame it has renumbered since matches nothing)."""

    TYPE: ClassVar[int] = BoardType.NAK
    SIZE: ClassVar[int | None] = 4
    seq: int
    code: int
    crc: int

    def pack(self) -> bytes:
        return struct.pack("<BBH", self.seq, self.code, self.crc)

    @classmethod
    def _build(cls, payload: bytes) -> Self:
        return cls(*struct.unpack("<BBH", payload))


HOST_MESSAGES: dict[int, type[Command]] = {
    cls.TYPE: cls
    for cls in (
        IdentifyRequest,
        Ping,
        SetMotors,
        SetServo,
        SetLeds,
        LcdText,
        LcdClear,
        ConfigureReports,
        SetWatchdog,
        EmergencyStop,
        Release,
        ConfigureCounters,
    )
}
BOARD_MESSAGES: dict[int, type[BoardMessage]] = {
    cls.TYPE: cls for cls in (Identify, SensorReport, Ack, Nak)
}
