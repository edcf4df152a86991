"""Recognising a board that speaks protocol v1, so the host can say so instead of timing out.

A v1 board cannot read v2 frames (another check, no length byte), and a v2 decoder sees its
frames as CRC errors. These two functions are all that is left of v1: the bytes of a v1
IdentifyRequest, which a v1 board answers, and a check whether a body that failed v2 is a valid
v1 Identify or SensorReport.
"""

from __future__ import annotations

from ._cobs import cobs_encode
from ._crc import crc16_ccitt

__all__ = ["v1_board_version", "v1_identify_request"]

_V1_IDENTIFY = 0x80
_V1_REPORT = 0x81
_V1_IDENTIFY_PAYLOAD = 17
_V1_IDENTIFY_REQUEST = 0x01


def v1_identify_request(next_seq: int) -> bytes:
    """A v1 IdentifyRequest (host version 1), led by a delimiter as v1 hosts sent it."""
    body = bytes((_V1_IDENTIFY_REQUEST, 0, 1, next_seq & 0xFF))
    crc = crc16_ccitt(body)
    return b"\x00" + cobs_encode(body + bytes((crc >> 8, crc & 0xFF))) + b"\x00"


def v1_board_version(body: bytes) -> int | None:
    """The protocol version a decoded body proves, if it is a valid v1 board frame; else None."""
    if len(body) < 3 or crc16_ccitt(body[:-2]) != (body[-2] << 8 | body[-1]):
        return None
    payload = body[1:-2]
    if body[0] == _V1_IDENTIFY and len(payload) == _V1_IDENTIFY_PAYLOAD:
        return payload[0]
    if body[0] == _V1_REPORT and 5 <= len(payload) <= 21:
        return 1
    return None
