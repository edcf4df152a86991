"""Consistent Overhead Byte Stuffing: removes every 0x00 so that 0x00 can delimit frames."""

from __future__ import annotations

__all__ = ["CobsError", "cobs_decode", "cobs_encode"]


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding (a code byte points past the end, or a zero)."""


def cobs_encode(data: bytes) -> bytes:
    """Encode ``data``; the result holds no 0x00 and is at most ``len(data) // 254 + 1`` longer."""
    if len(data) < 254:
        # Every frame of the protocol: no block can reach 254 bytes, so each zero-free piece
        # is simply prefixed with its length + 1.
        return b"".join(bytes((len(piece) + 1,)) + piece for piece in data.split(b"\x00"))
    out = bytearray()
    start = 0
    n = len(data)
    while True:
        zero = data.find(0, start, min(start + 254, n))
        if zero < 0:
            end = min(start + 254, n)
            out.append(end - start + 1)
            out += data[start:end]
            if end >= n:
                # A full 254-byte block at the very end needs no trailing empty block.
                if end - start == 254 and end == n:
                    out.append(1)
                return bytes(out)
            start = end
            continue
        out.append(zero - start + 1)
        out += data[start:zero]
        start = zero + 1


def cobs_decode(data: bytes) -> bytes:
    """Decode one COBS block sequence (without the 0x00 delimiter)."""
    if 0 in data:
        raise CobsError(f"zero byte inside a frame at offset {data.index(0)}")
    out = bytearray()
    i = 0
    n = len(data)
    while i < n:
        code = data[i]
        end = i + code
        if end > n:
            raise CobsError(f"code byte {code} at offset {i} runs past the frame end ({n} bytes)")
        out += data[i + 1 : end]
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)
