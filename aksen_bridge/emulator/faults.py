"""Seeded byte faults for one direction of the wire: drop, corrupt, duplicate, delay.

Each byte rolls the dice once, from an RNG of its own per direction, so the same seed damages
the same bytes however the stream is chunked.
"""

from __future__ import annotations

import random

from .scenario import ByteFaults

__all__ = ["ByteFaultInjector"]


class ByteFaultInjector:
    def __init__(self, faults: ByteFaults, rng: random.Random) -> None:
        self.faults = faults
        self.rng = rng
        self.counts = {"dropped": 0, "corrupted": 0, "duplicated": 0, "delayed": 0}

    def apply(self, data: bytes) -> list[tuple[float, bytes]]:
        """The bytes that go on the wire, as pieces each led by a stall in ms (0: none)."""
        f = self.faults
        if not f.active or not data:
            return [(0.0, data)]
        rnd = self.rng.random
        pieces: list[tuple[float, bytes]] = []
        current = bytearray()
        stall = 0.0
        for byte in data:
            if f.delay and rnd() < f.delay:
                pieces.append((stall, bytes(current)))
                current = bytearray()
                stall = float(f.delay_ms)
                self.counts["delayed"] += 1
            if f.drop and rnd() < f.drop:
                self.counts["dropped"] += 1
                continue
            if f.corrupt and rnd() < f.corrupt:
                byte ^= 1 << self.rng.randrange(8)
                self.counts["corrupted"] += 1
            current.append(byte)
            if f.duplicate and rnd() < f.duplicate:
                current.append(byte)
                self.counts["duplicated"] += 1
        pieces.append((stall, bytes(current)))
        return [p for p in pieces if p[1]]
