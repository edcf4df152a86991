"""The frame check: CRC-16/GENIBUS (poly 0x1021, init 0xFFFF, no reflection, final xor 0xFFFF).

Protocol v1 used CRC-16/CCITT-FALSE, the same CRC without the final xor. Its residue is zero:
a frame followed by any number of zero bytes still checks, and a 0x01 inserted before the
delimiter decodes (COBS) as exactly such a trailing zero, so one inserted byte passed every time.
With the final xor the residue is 0x1D0F and trailing zeros fail like any other damage.
"""

from __future__ import annotations

from binascii import crc_hqx

__all__ = ["CRC_INIT", "CRC_XOROUT", "crc16", "crc16_ccitt"]

CRC_INIT = 0xFFFF
CRC_XOROUT = 0xFFFF


def crc16_ccitt(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (v1's check, kept to recognise v1 boards); pass a
    previous result as ``crc`` to continue over several pieces.

    binascii's CRC-HQX is this very CRC (same polynomial, MSB first, no final xor) computed in C.
    """
    return crc_hqx(data, crc)


def crc16(data: bytes) -> int:
    """The frame check of ``data``: CRC-16/GENIBUS (check value of b"123456789": 0xD64E)."""
    return crc_hqx(data, CRC_INIT) ^ CRC_XOROUT
