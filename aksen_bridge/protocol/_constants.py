"""Numbers of wire protocol v3 that both ends must agree on (docs/protocol.md is the spec)."""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "BOARD_HEADER_SIZE",
    "COUNTERS",
    "COUNTER_MODULO",
    "CRC_SIZE",
    "DEADLINE_MODULO",
    "DEFAULT_WATCHDOG_TTL_MS",
    "HOST_HEADER_SIZE",
    "LCD_COLUMNS",
    "LCD_ROWS",
    "MAX_ANALOG_CHANNELS",
    "MAX_BODY_SIZE",
    "MAX_MOTOR_SPEED",
    "MAX_REPORT_PERIOD_MS",
    "MAX_SERVO_ANGLE",
    "MAX_WATCHDOG_TTL_MS",
    "MAX_WIRE_FRAME",
    "MIN_REPORT_PERIOD_MS",
    "MIN_WATCHDOG_TTL_MS",
    "PROTOCOL_VERSION",
    "SEQ_MODULO",
    "BoardType",
    "HostType",
    "NakCode",
]

PROTOCOL_VERSION = 3

# A wire frame is COBS(body) + 0x00. A body of 30 bytes encodes to 31, so 32 bytes on the wire is
# the largest frame; the board's receive and transmit buffers hold one such frame each (64 bytes).
MAX_WIRE_FRAME = 32
MAX_BODY_SIZE = 30
CRC_SIZE = 2
# No length byte (v3): COBS delimits a frame, and its type fixes the payload's size (a report's
# follows from the channels the host configured). Unsequenced host frames carry no seq either.
HOST_HEADER_SIZE = 2  # type, seq (sequenced commands)
BOARD_HEADER_SIZE = 1  # type; also the header of an unsequenced host frame
# SetMotors' deadline is 14 bits of board time: half the window (8.2 s) is far beyond any
# deadline the host sets (decision + 100 ms), and it packs the setpoint into 3 bytes.
DEADLINE_MODULO = 16384

SEQ_MODULO = 256
MAX_MOTOR_SPEED = 10
MAX_SERVO_ANGLE = 180
LCD_ROWS = 2
LCD_COLUMNS = 16
MAX_ANALOG_CHANNELS = 16
MIN_REPORT_PERIOD_MS = 1
MAX_REPORT_PERIOD_MS = 60_000
DEFAULT_WATCHDOG_TTL_MS = 300
MIN_WATCHDOG_TTL_MS = 50
MAX_WATCHDOG_TTL_MS = 10_000
# Edge counters on the board (ConfigureCounters); each reports its count mod 16 in one nibble.
COUNTERS = 2
COUNTER_MODULO = 16


class HostType(IntEnum):
    """Frame types the host sends (the board receives)."""

    IDENTIFY_REQUEST = 0x01
    PING = 0x02
    SET_MOTORS = 0x03
    SET_SERVO = 0x04
    SET_LEDS = 0x05
    LCD_TEXT = 0x06
    LCD_CLEAR = 0x07
    CONFIGURE_REPORTS = 0x08
    SET_WATCHDOG = 0x09
    EMERGENCY_STOP = 0x0A
    RELEASE = 0x0B
    CONFIGURE_COUNTERS = 0x0C


class BoardType(IntEnum):
    """Frame types the board sends (the host receives)."""

    IDENTIFY = 0x80
    REPORT = 0x81
    ACK = 0x82
    NAK = 0x83


class NakCode(IntEnum):
    """Why the board refused a command (the NAK frame's code byte)."""

    UNKNOWN_TYPE = 1
    BAD_LENGTH = 2
    OUT_OF_RANGE = 3
    SEQ_GAP = 4
    ESTOP_ACTIVE = 5
    NOT_SYNCED = 6
