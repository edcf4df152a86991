"""The virtual-clock event loop: time jumps to the next timer, real fds are still served."""

from __future__ import annotations

import asyncio
import socket
import threading
import time

from aksen_bridge.emulator.vclock import VirtualEventLoop, run_virtual, run_virtual_in_thread


def test_a_long_sleep_takes_no_wall_time_and_timers_keep_their_order() -> None:
    order: list[tuple[str, float]] = []

    async def main() -> float:
        loop = asyncio.get_running_loop()
        assert isinstance(loop, VirtualEventLoop)

        async def at(name: str, delay: float) -> None:
            await asyncio.sleep(delay)
            order.append((name, loop.time()))

        await asyncio.gather(at("b", 3600.0), at("a", 0.020), at("c", 86_400.0 * 3))
        return loop.time()

    started = time.perf_counter()
    end = run_virtual(main)
    assert time.perf_counter() - started < 30.0  # three virtual days, not three real ones
    assert [n for n, _ in order] == ["a", "b", "c"]
    assert abs(order[0][1] - 0.020) < 1e-9 and abs(order[1][1] - 3600.0) < 1e-6
    assert abs(end - 3 * 86_400.0) < 1e-3


def test_timeouts_run_on_virtual_time() -> None:
    async def main() -> bool:
        try:
            await asyncio.wait_for(asyncio.Event().wait(), 30.0)
        except TimeoutError:
            return abs(asyncio.get_running_loop().time() - 30.0) < 1e-9
        return False

    assert run_virtual(main)


def test_a_ready_real_fd_is_served_before_time_jumps() -> None:
    ours, theirs = socket.socketpair()

    async def main() -> float:
        loop = asyncio.get_running_loop()
        got: asyncio.Future[float] = loop.create_future()
        loop.add_reader(ours.fileno(), lambda: got.done() or got.set_result(loop.time()))
        ticker = asyncio.create_task(asyncio.sleep(10.0))  # a timer that could be jumped to
        theirs.send(b"x")
        when = await got
        loop.remove_reader(ours.fileno())
        ticker.cancel()
        return when

    try:
        assert run_virtual(main) == 0.0
    finally:
        ours.close()
        theirs.close()


def test_a_thread_wakes_a_loop_with_no_timers() -> None:
    async def main() -> str:
        loop = asyncio.get_running_loop()
        done: asyncio.Future[str] = loop.create_future()

        def later() -> None:
            time.sleep(0.05)
            loop.call_soon_threadsafe(done.set_result, "woken")

        threading.Thread(target=later).start()
        return await done

    assert run_virtual(main) == "woken"


async def test_run_virtual_in_thread_keeps_the_callers_clock() -> None:
    outer = asyncio.get_running_loop()
    before = outer.time()

    async def main() -> float:
        await asyncio.sleep(500.0)
        return asyncio.get_running_loop().time()

    assert await run_virtual_in_thread(main) == 500.0
    assert outer.time() - before < 5.0
