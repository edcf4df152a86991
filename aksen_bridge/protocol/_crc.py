"""CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor), the frame check."""

from __future__ import annotations

from binascii import crc_hqx

__all__ = ["CRC_INIT", "crc16_ccitt"]

CRC_INIT = 0xFFFF


def crc16_ccitt(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC of ``data``; pass a previous result as ``crc`` to continue over several pieces.

    binascii's CRC-HQX is this very CRC (same polynomial, MSB first, no final xor) computed in
    C; seeded with 0xFFFF it gives CCITT-FALSE. It is a third of the codec's cost otherwise.
    """
    return crc_hqx(data, crc)
