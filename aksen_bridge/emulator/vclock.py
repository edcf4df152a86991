"""A virtual-clock asyncio event loop: ``loop.time()`` is simulated time, and when nothing is
ready the loop jumps to its next timer instead of sleeping.

Host and emulator share one such loop in lockstep, so every timer (the host's retransmits and
reconnects, the board's watchdog and reports, the wire's byte times) runs in simulated time, as
fast as the machine allows and deterministically. Real file descriptors are still served: the
selector always looks at them first (``select(0)``), and while any are registered it gives the
kernel ``grace_s`` of real time to deliver before time jumps (bytes written to a pty by a host in
this process are not readable at the other end at the same instant). Waiting on a thread
(``to_thread``) while timers are pending lets virtual time run ahead of it: do not.
"""

from __future__ import annotations

import asyncio
import selectors
from collections.abc import Awaitable, Callable, Mapping
from typing import Any, TypeVar

__all__ = ["VirtualEventLoop", "run_virtual", "run_virtual_in_thread"]

T = TypeVar("T")

_GRACE_S = 0.002


class _VirtualSelector(selectors.BaseSelector):
    """The loop's real selector, except that a wait with nothing ready moves virtual time."""

    def __init__(self, loop: VirtualEventLoop, grace_s: float) -> None:
        self._loop = loop
        self._real = selectors.DefaultSelector()
        self._grace = grace_s
        self._own: frozenset[object] = frozenset()  # the loop's self-pipe: not a real source

    def settle(self) -> None:
        """Everything registered so far is the loop's own plumbing."""
        self._own = frozenset(self._real.get_map())

    def register(self, fileobj: Any, events: int, data: Any = None) -> selectors.SelectorKey:
        return self._real.register(fileobj, events, data)

    def unregister(self, fileobj: Any) -> selectors.SelectorKey:
        return self._real.unregister(fileobj)

    def modify(self, fileobj: Any, events: int, data: Any = None) -> selectors.SelectorKey:
        return self._real.modify(fileobj, events, data)

    def get_map(self) -> Mapping[Any, selectors.SelectorKey]:
        return self._real.get_map()

    def close(self) -> None:
        self._real.close()

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        real = self._real
        if len(real.get_map()) == len(self._own) and timeout is not None:
            # Only the self-pipe is watched: a thread's wake-up byte can wait (its callback
            # is queued already), the system call is not worth it. On a loaded machine a call
            # costs more than the call: it is a chance to lose the core.
            self._loop.advance(timeout)
            return []
        ready = real.select(0)
        if ready or timeout == 0:
            return ready
        if timeout is None:
            # No timer at all: only a real fd or another thread (the self-pipe) can wake us.
            return real.select(None)
        if self._grace and len(real.get_map()) > len(self._own):
            ready = real.select(min(self._grace, timeout))
            if ready:
                return ready
        self._loop.advance(timeout)
        return []


class VirtualEventLoop(asyncio.SelectorEventLoop):
    """An event loop on simulated time, starting at 0.0 s."""

    def __init__(self, grace_s: float = _GRACE_S) -> None:
        self._virtual_now = 0.0
        selector = _VirtualSelector(self, grace_s)
        super().__init__(selector)
        selector.settle()

    def time(self) -> float:
        return self._virtual_now

    def advance(self, seconds: float) -> None:
        """Move virtual time on (the selector does, when nothing is ready)."""
        if seconds > 0:
            self._virtual_now += seconds


async def _call(main: Callable[[], Awaitable[T]]) -> T:
    return await main()


def run_virtual(main: Callable[[], Awaitable[T]], *, grace_s: float = _GRACE_S) -> T:
    """Run ``main()`` on a fresh virtual loop from sync code and return its result.
    ``main`` is a factory so the awaitable is created on that loop."""
    with asyncio.Runner(loop_factory=lambda: VirtualEventLoop(grace_s)) as runner:
        return runner.run(_call(main))


async def run_virtual_in_thread(
    main: Callable[[], Awaitable[T]], *, grace_s: float = _GRACE_S
) -> T:
    """``run_virtual`` from async code: a fresh virtual loop on a thread of its own, awaited
    here (the caller's loop keeps its own clock)."""
    return await asyncio.to_thread(run_virtual, main, grace_s=grace_s)
