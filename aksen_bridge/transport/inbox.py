"""What a transport has received, in order, with the marks the far end can leave in the stream:
its end, and a discard (the far end threw away bytes it had written but not yet sent)."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from enum import Enum

from .base import TransportClosed

__all__ = ["Inbox"]


class _Mark(Enum):
    END = "end"
    DISCARD = "discard"


class Inbox:
    def __init__(self) -> None:
        self._items: asyncio.Queue[bytes | _Mark] = asyncio.Queue()
        self._discard_next = False  # a discard right behind the bytes ``take`` returned last

    def put(self, data: bytes) -> None:
        if data:
            self._items.put_nowait(data)

    def end(self) -> None:
        self._items.put_nowait(_Mark.END)

    def discard(self) -> None:
        self._items.put_nowait(_Mark.DISCARD)

    def drop_unread(self) -> None:
        """Forget the bytes not taken yet (the marks stay, in their order)."""
        marks = []
        while not self._items.empty():
            item = self._items.get_nowait()
            if isinstance(item, _Mark):
                marks.append(item)
        for mark in marks:
            self._items.put_nowait(mark)

    async def take(self, ended: str, on_discard: Callable[[], None] | None) -> bytes:
        """Every byte queued up to the next mark, waiting for at least one. A discard reaches
        ``on_discard`` in its place: once the bytes before it were taken and handled (the
        caller handles what one ``take`` returns before the next). Raises TransportClosed
        with ``ended`` at the end, and at every later call."""
        while True:
            if self._discard_next:
                self._discard_next = False
                if on_discard is not None:
                    on_discard()
            item = await self._items.get()
            if item is _Mark.END:
                self._items.put_nowait(item)
                raise TransportClosed(ended)
            if item is _Mark.DISCARD:
                self._discard_next = True
                continue
            # Hand over everything already queued at once, as a serial driver would.
            parts = [item]
            while not self._items.empty():
                more = self._items.get_nowait()
                if more is _Mark.END:
                    self._items.put_nowait(more)
                    break
                if more is _Mark.DISCARD:
                    self._discard_next = True
                    break
                parts.append(more)
            return b"".join(parts)
