"""One direction of a serial wire: bytes leave one at a time, 10 bits each (8N1).

Time is world milliseconds as a float. A byte written at t while the line is idle has arrived
completely at t + 10 / baud s; bytes written while the line is busy queue behind it. A stall
(the delay fault) holds the line idle before a byte. With ``baud`` None the line takes no time
(lockstep), but stalls still hold bytes back.
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["PacedLine"]


class PacedLine:
    def __init__(self, baud: int | None) -> None:
        self.byte_ms = 0.0 if baud is None else 10_000.0 / baud
        # (time the first byte starts, bytes), oldest first; empty while the line is idle.
        self.chunks: deque[tuple[float, bytes]] = deque()
        self._sent = 0  # bytes of the head chunk already handed over
        self._free_at = 0.0
        # Before this ``pop`` has nothing to hand over (None: not known): most calls come while
        # the head frame is still on its way and return at once.
        self._nothing_before: float | None = None
        self._whole = False  # the mode that time was worked out for
        # next_due's answer for the head chunk as it stands (asked at every wake-up), by mode.
        self._due: tuple[bool, float] | None = None
        self._queued = 0  # bytes in ``chunks``, the head's handed-over ones included

    def push(self, data: bytes, now_ms: float, stall_ms: float = 0.0) -> None:
        if not data:
            return
        begin = max(self._free_at, now_ms) + stall_ms
        new_head = not self.chunks
        self.chunks.append((begin, data))
        self._free_at = begin + len(data) * self.byte_ms
        self._queued += len(data)
        if new_head:
            # Worked out now for the mode of the last pop, as pop would (the next one,
            # often at this very instant, then returns at once).
            self._due = None
            self._nothing_before = self._first_arrival(self._whole)

    def pop(self, now_ms: float, whole_frames: bool = False) -> bytes:
        """Every byte that has fully arrived by ``now_ms``; with ``whole_frames``, only up to
        the last delimiter among them (the rest comes with its frame's end)."""
        chunks = self.chunks
        ready = self._nothing_before
        if ready is not None and now_ms < ready and whole_frames is self._whole:
            return b""
        out: list[bytes] = []
        byte_ms, sent = self.byte_ms, self._sent
        while chunks:
            begin, data = chunks[0]
            if begin > now_ms:
                break
            size = done = len(data)
            if byte_ms:
                arrived = int((now_ms - begin) / byte_ms + 1e-9)
                if arrived < size:
                    done = arrived
            if whole_frames and done < size:
                done = data.rfind(0, sent, done) + 1 or sent
            if done > sent:
                out.append(data[sent:done])
                sent = done
            if done < size:
                break
            chunks.popleft()
            self._queued -= size
            sent = 0
        self._sent = sent
        self._due = None
        self._nothing_before = self._first_arrival(whole_frames) if chunks else None
        self._whole = whole_frames
        return b"".join(out)

    def _first_arrival(self, whole_frames: bool) -> float:
        """A time safely before the head chunk's next byte (or frame end) has arrived, so
        ``pop`` before it would return nothing either way: a margin far above the rounding
        that ``pop`` allows."""
        begin, data = self.chunks[0]
        last = self._sent
        if whole_frames:
            zero = data.find(0, last)
            last = zero if zero >= 0 else len(data) - 1
        return begin + (last + 1) * self.byte_ms - 1e-6

    def next_due(self, whole_frames: bool) -> float | None:
        """When ``pop`` next has something: the next byte's arrival, or with ``whole_frames``
        the arrival of the next frame's delimiter (or of the head chunk's last byte), so a
        clock that sleeps until then wakes once a frame, not once a byte. None when idle."""
        if not self.chunks:
            return None
        due = self._due
        if due is not None and due[0] is whole_frames:
            return due[1]
        begin, data = self.chunks[0]
        if not whole_frames:
            at = begin + (self._sent + 1) * self.byte_ms
        else:
            first = self._sent
            while first < len(data) and data[first] == 0:
                first += 1  # a leading delimiter travels with the frame behind it
            zero = data.find(0, first)
            last = zero if zero >= 0 else len(data) - 1
            at = begin + (last + 1) * self.byte_ms
        self._due = (whole_frames, at)
        return at

    def discard(self, now_ms: float, fifo: int = 0) -> int:
        """The sender discarded what it had not sent (tcflush): the byte on the line at
        ``now_ms`` still arrives, and ``fifo`` bytes more (what a UART's or adapter's own FIFO
        holds); the rest never leaves. Returns how many bytes were dropped."""
        kept: deque[tuple[float, bytes]] = deque()
        budget = fifo
        dropped = 0
        for begin, data in self.chunks:
            started = len(data)
            if self.byte_ms and now_ms < begin + len(data) * self.byte_ms:
                started = max(0, math.ceil((now_ms - begin) / self.byte_ms - 1e-9))
            take = min(len(data), started + budget)
            budget -= take - started
            dropped += len(data) - take
            if take:
                kept.append((begin, data[:take]))
        self.chunks = kept
        self._queued = sum(len(data) for _, data in kept)
        self._nothing_before = self._due = None  # worked out for the bytes that were there
        if kept:
            begin, data = kept[-1]
            self._free_at = begin + len(data) * self.byte_ms
        else:
            self._free_at = min(self._free_at, now_ms)
            self._sent = 0
        return dropped

    def backlog(self) -> int:
        """Bytes written but not yet arrived."""
        return self._queued - self._sent

    def clear(self) -> None:
        """Lose everything on the wire (cable pulled, board reset)."""
        self.chunks.clear()
        self._queued = self._sent = 0
        self._nothing_before = self._due = None

    @property
    def idle(self) -> bool:
        return not self.chunks
