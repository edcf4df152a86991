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
        out = bytearray()
        for piece in data.split(b"\x00"):
            out.append(len(piece) + 1)
            out += piece
        return bytes(out)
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
    n = len(data)
    if 0xFF not in data:
        # Every block ends in a zero but the last (only a 254-byte one, code 0xFF, has none):
        # the blocks joined by zeros. Every frame of the protocol, several a control cycle.
        blocks: list[bytes] = []
        i = 0
        while i < n:
            end = i + data[i]
            if end > n:
                raise _past_end(data, i)
            blocks.append(data[i + 1 : end])
            i = end
        return b"\x00".join(blocks)
    out = bytearray()
    i = 0
    while i < n:
        code = data[i]
        end = i + code
        if end > n:
            raise _past_end(data, i)
        out += data[i + 1 : end]
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def _past_end(data: bytes, i: int) -> CobsError:
    n = len(data)
    return CobsError(f"code byte {data[i]} at offset {i} runs past the frame end ({n} bytes)")
