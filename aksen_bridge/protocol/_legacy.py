"""Recognising a board that speaks protocol v1 or v2, so the host can say so instead of timing out.

A v1 board cannot read later frames (another check), and a v3 decoder sees its frames as CRC
errors; all that is left of v1 is the bytes of a v1 IdentifyRequest, which a v1 board answers,
and a check whether a body that failed the CRC is a valid v1 Identify or SensorReport. A v2
board reads v3's IdentifyRequest as its own (its payload starts with what v2 took for seq 0 and
length 2) and answers with a v2 Identify: the same CRC, but a length byte before the payload.
"""

from __future__ import annotations

from ._cobs import cobs_encode
from ._crc import crc16_ccitt

__all__ = ["v1_board_version", "v1_identify_request", "v2_board_version"]

_IDENTIFY = 0x80  # type and payload size the same in v1 and v2
_IDENTIFY_PAYLOAD = 17
_V1_REPORT = 0x81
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
    if body[0] == _IDENTIFY and len(payload) == _IDENTIFY_PAYLOAD:
        return payload[0]
    if body[0] == _V1_REPORT and 5 <= len(payload) <= 21:
        return 1
    return None


def v2_board_version(body: bytes) -> int | None:
    """The protocol version of a CRC-valid body that is a v2 Identify (type, length 17, then
    the 17-byte payload whose first byte is the version); else None."""
    v2_header, crc = 2, 2
    if len(body) != v2_header + _IDENTIFY_PAYLOAD + crc or body[0] != _IDENTIFY:
        return None
    return body[2] if body[1] == _IDENTIFY_PAYLOAD else None
