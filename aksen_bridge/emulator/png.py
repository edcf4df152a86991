"""A tiny RGB rasterizer and PNG writer (zlib only), so pictures need no extra dependency."""

from __future__ import annotations

import math
import struct
import zlib

__all__ = ["Canvas"]

Colour = tuple[int, int, int]

# Digits 3 pixels wide and 5 high, one string of rows each ("#" on): enough for cell numbers.
_DIGITS = {
    "0": ("###", "#.#", "#.#", "#.#", "###"),
    "1": (".#.", "##.", ".#.", ".#.", "###"),
    "2": ("###", "..#", "###", "#..", "###"),
    "3": ("###", "..#", "###", "..#", "###"),
    "4": ("#.#", "#.#", "###", "..#", "..#"),
    "5": ("###", "#..", "###", "..#", "###"),
    "6": ("###", "#..", "###", "#.#", "###"),
    "7": ("###", "..#", "..#", "..#", "..#"),
    "8": ("###", "#.#", "###", "#.#", "###"),
    "9": ("###", "#.#", "###", "..#", "###"),
}


class Canvas:
    """``width`` x ``height`` pixels, origin top left."""

    def __init__(self, width: int, height: int, background: Colour = (255, 255, 255)) -> None:
        self.width, self.height = width, height
        self._rows = [bytearray(bytes(background) * width) for _ in range(height)]

    def rect(self, x0: float, y0: float, x1: float, y1: float, colour: Colour) -> None:
        c0, c1 = max(0, math.floor(min(x0, x1))), min(self.width, math.ceil(max(x0, x1)))
        r0, r1 = max(0, math.floor(min(y0, y1))), min(self.height, math.ceil(max(y0, y1)))
        if c0 >= c1:
            return
        run = bytes(colour) * (c1 - c0)
        for r in range(r0, r1):
            self._rows[r][c0 * 3 : c1 * 3] = run

    def disc(self, cx: float, cy: float, radius: float, colour: Colour) -> None:
        for r in range(max(0, math.floor(cy - radius)), min(self.height, math.ceil(cy + radius))):
            dy = r + 0.5 - cy
            if abs(dy) > radius:
                continue
            half = math.sqrt(radius * radius - dy * dy)
            self.rect(cx - half, r, cx + half, r + 1, colour)

    def line(
        self, x0: float, y0: float, x1: float, y1: float, width: float, colour: Colour
    ) -> None:
        """A thick segment, stamped as discs along it (fine for trajectories)."""
        steps = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / max(width / 3, 0.5)))
        for i in range(steps + 1):
            t = i / steps
            self.disc(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, width / 2, colour)

    def number(self, cx: float, cy: float, value: int, colour: Colour, size: int = 2) -> None:
        """``value`` in digits ``size`` pixels a dot, centred on (cx, cy)."""
        text = str(value)
        width = (len(text) * 4 - 1) * size
        x0, y0 = round(cx - width / 2), round(cy - 5 * size / 2)
        for i, digit in enumerate(text):
            for row, dots in enumerate(_DIGITS.get(digit, ("...",) * 5)):
                for col, dot in enumerate(dots):
                    if dot == "#":
                        x = x0 + (i * 4 + col) * size
                        self.rect(x, y0 + row * size, x + size, y0 + (row + 1) * size, colour)

    def png(self) -> bytes:
        raw = b"".join(b"\x00" + bytes(row) for row in self._rows)  # filter 0 on every row

        def chunk(tag: bytes, data: bytes) -> bytes:
            body = tag + data
            return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

        header = struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0)
        return (
            b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(raw, 9))
            + chunk(b"IEND", b"")
        )
