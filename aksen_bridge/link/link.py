"""The link: the sans-I/O host end (protocol/_host.py) driven over an asyncio byte transport.

Everything the protocol decides (handshake, retransmits, pacing, deadlines, the e-stop, resets,
silence, giving up) happens in HostEnd; this driver only moves bytes and time to it and turns
its events into futures, reports and log lines. One task reads the transport (and reopens it
with backoff when the host end says the link is down); one timer handle (``loop.call_at``)
wakes the host end at its next deadline. Time is the event loop's clock, never the wall clock,
so a virtual-clock loop (the emulator's) runs the link unchanged.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator, Awaitable, Callable

from ..protocol import Command, EmergencyStop, Identify, Release
from ..protocol.host import (
    BoardReset,
    CommandAcked,
    CommandExpired,
    CommandFailed,
    CommandRefused,
    CommandSuperseded,
    Connected,
    EstopConfirmed,
    FailReason,
    FrameDropped,
    GaveUp,
    Handle,
    HostEnd,
    HostEvent,
    HostPhase,
    LinkDown,
    NoAnswer,
    ReportArrived,
    VersionRefused,
)
from ..transport import Transport, TransportClosed
from . import errors
from .report import Report, report_of
from .settings import LinkSettings
from .stats import LinkStats

__all__ = ["ByteListener", "Link", "Report", "host_stats", "report_of"]

log = logging.getLogger("aksen_bridge.link")

Opener = Callable[[], Awaitable[Transport]]
# (direction "to_board" or "to_host", the bytes, the loop's time): the wire as the host sees it.
ByteListener = Callable[[str, bytes, float], None]
_REPORT_QUEUE = 256
_FAILURES: dict[FailReason, type[errors.LinkError]] = {
    FailReason.ESTOP: errors.EStopActive,
    FailReason.LOST: errors.LinkLost,
    FailReason.GAVE_UP: errors.GaveUp,
    FailReason.CLOSED: errors.LinkClosed,
    FailReason.VERSION: errors.VersionMismatch,
}


class Link:
    """A connection to one board. Use ``async with Link(opener) as link:``."""

    def __init__(self, opener: Opener, settings: LinkSettings | None = None) -> None:
        self.settings = settings or LinkSettings()
        self.identify: Identify | None = None
        self.last_reset: BoardReset | None = None
        self._opener = opener
        self._host = HostEnd(self.settings.host_settings())
        self._stats = LinkStats()
        self._futures: dict[Handle, asyncio.Future[None]] = {}
        self._reports: asyncio.Queue[Report | None] = asyncio.Queue(_REPORT_QUEUE)
        self._newest = (0, 0.0)  # (board ms, arrival) of the newest report handed up
        self._transport: Transport | None = None
        self._supervisor: asyncio.Task[None] | None = None
        self._timer: asyncio.TimerHandle | None = None
        self._stats_timer: asyncio.TimerHandle | None = None
        self._first: asyncio.Future[Identify] | None = None
        self._ended: errors.LinkError | None = None
        self._closing = False
        self._reset_listeners: list[Callable[[Identify], None]] = []
        self._stats_listeners: list[Callable[[LinkStats], None]] = []
        self._byte_listeners: list[ByteListener] = []
        self._reset_waiting = False  # a reset seen before its Identify: tell at the handshake
        self._connections = 0

    # --- lifecycle -------------------------------------------------------------------------

    async def __aenter__(self) -> Link:
        await self.open()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def open(self) -> Identify:
        """Open the transport and handshake; raises BoardNotResponding, VersionMismatch or
        TransportClosed (the port cannot be opened)."""
        loop = asyncio.get_running_loop()
        self._first = loop.create_future()
        self._supervisor = asyncio.create_task(self._supervise(), name="link")
        self._stats_timer = loop.call_later(self.settings.stats_interval_s, self._stats_tick)
        try:
            return await self._first
        except BaseException:
            await self.close()
            raise

    async def close(self) -> None:
        """Fail what waits (LinkClosed), end reports(), and cancel and await the one task."""
        self._closing = True
        self._host.close(self._now_or_zero())
        self._handle(self._host.events())
        for timer in (self._timer, self._stats_timer):
            if timer is not None:
                timer.cancel()
        self._drop_transport()
        task, self._supervisor = self._supervisor, None
        if task is not None and task is not asyncio.current_task():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task
        self._end_reports()

    @property
    def connected(self) -> bool:
        return self._host.connected

    @property
    def host(self) -> HostEnd:
        """The protocol state machine, for looking (tests, benchmarks); drive it via the link."""
        return self._host

    @property
    def stats(self) -> LinkStats:
        return host_stats(self._stats, self._host)

    def on_reset(self, listener: Callable[[Identify], None]) -> None:
        """Call ``listener`` with the new Identify whenever the board has reset."""
        self._reset_listeners.append(listener)

    def on_bytes(self, listener: ByteListener) -> None:
        """Call ``listener`` with every chunk read from or written to the transport (a run
        record's frames on a real port): direction ``to_host`` or ``to_board``, or
        ``discarded`` (no bytes) when an e-stop dropped the output not sent yet, so what was
        written before may have reached the board in part or not at all."""
        self._byte_listeners.append(listener)

    def _tell_bytes(self, direction: str, data: bytes, now: float) -> None:
        for listener in self._byte_listeners:
            listener(direction, data, now)

    def on_stats(self, listener: Callable[[LinkStats], None]) -> None:
        """Call ``listener`` with the statistics every ``stats_interval_s``."""
        self._stats_listeners.append(listener)

    # --- commands --------------------------------------------------------------------------

    def submit(self, command: Command) -> asyncio.Future[None]:
        """Hand ``command`` to the host end. The future resolves at its ack (or, for a SetMotors
        superseded by a newer one before it went out, with None as well); it fails with
        CommandRejected, CommandExpired, EStopActive, LinkLost, GaveUp or LinkClosed. An
        EmergencyStop resolves once a report confirms it. Never raises itself."""
        loop = asyncio.get_running_loop()
        future: asyncio.Future[None] = loop.create_future()
        future.add_done_callback(_consume_exception)
        if self._closing or self._ended is not None:
            future.set_exception(self._ended or errors.LinkClosed("the link is closed"))
            return future
        handle = self._host.submit(command, loop.time())
        self._futures[handle] = future
        self._kick()
        return future

    async def send(self, command: Command) -> None:
        """Send ``command`` and wait for its ack."""
        await self.submit(command)

    async def estop(self) -> None:
        """Latch the e-stop; returns once a report shows the board holding it."""
        await self.submit(EmergencyStop())

    async def release(self) -> None:
        """Release the e-stop; returns once the board acknowledged the Release."""
        await self.submit(Release())

    # --- reports ---------------------------------------------------------------------------

    def report_age_s(self, report: Report) -> float:
        """How old ``report`` is now: the time since the newest report arrived plus how much
        earlier the board took this one (board milliseconds, a difference: a board clock at
        another rate than the host's, as a simulator's, does not skew it). A control loop that
        fell behind sees the reports queued in the link, and a batch the OS held while the host
        was busy, as old as they are."""
        board_ms, at = self._newest
        return asyncio.get_running_loop().time() - at + (board_ms - report.board_time_ms) / 1000

    async def reports(self) -> AsyncIterator[Report]:
        """Reports as they arrive, across resets and reconnects, until the link ends."""
        while True:
            item = await self._reports.get()
            if item is None:
                self._reports.put_nowait(None)  # every later reader ends too
                return
            yield item

    # --- the task: open, read, reopen ------------------------------------------------------

    async def _supervise(self) -> None:
        delay = self.settings.reconnect_initial_s
        while not self._closing and self._host.phase is not HostPhase.ENDED:
            try:
                transport = await self._opener()
            except (TransportClosed, OSError) as exc:
                if self._first is not None and not self._first.done():
                    failure = exc if isinstance(exc, TransportClosed) else TransportClosed(str(exc))
                    self._first.set_exception(failure)
                    return
                log.info("reopening the port failed (%s); next try in %.1f s", exc, delay)
                await asyncio.sleep(delay)
                delay = min(delay * 2, self.settings.reconnect_max_s)
                continue
            before = self._connections
            await self._serve(transport)
            if self._first is not None and not self._first.done():
                return  # the first handshake failed: open() raises, nothing reconnects
            if not self.settings.reconnect or self._closing:
                return
            if self._connections > before:
                delay = self.settings.reconnect_initial_s
            await asyncio.sleep(delay)
            delay = min(delay * 2, self.settings.reconnect_max_s)

    async def _serve(self, transport: Transport) -> None:
        """Handshake and read until the transport closes (the host end or the far side)."""
        loop = asyncio.get_running_loop()
        self._transport = transport
        self._host.connect(loop.time(), getattr(transport, "baudrate", None))
        self._kick()
        try:
            while self._transport is transport:
                data = await transport.read()
                self._stats.bytes_rx += len(data)
                self._tell_bytes("to_host", data, loop.time())
                self._handle(self._host.receive(data, loop.time()))
                self._kick()
        except TransportClosed as exc:
            if self._transport is transport:
                self._host.transport_lost(loop.time(), str(exc))
                self._kick()
        finally:
            transport.close()
            if self._transport is transport:
                self._transport = None

    def _drop_transport(self) -> None:
        """Close the transport; the pending read fails and the task goes on to reopen it."""
        transport = self._transport
        self._transport = None
        if transport is not None:
            transport.close()

    # --- the host end's clock and output ---------------------------------------------------

    def _kick(self) -> None:
        """Write what the host end wants written now, act on its events, re-arm the timer."""
        loop = asyncio.get_running_loop()
        for _ in range(8):  # events may ask for more output (a reset, a refusal); settles fast
            now = loop.time()
            data = self._host.poll(now)
            transport = self._transport
            if data and transport is not None and not transport.closed:
                try:
                    if self._host.take_discard():  # a new e-stop cuts the frame in progress
                        transport.discard_output()
                        self._tell_bytes("discarded", b"", now)
                    transport.write(data)
                    self._tell_bytes("to_board", data, now)
                except TransportClosed as exc:
                    self._host.transport_lost(now, str(exc))
            events = self._host.events()
            if not events:
                break
            self._handle(events)
        deadline = self._host.next_deadline()
        if deadline is not None and not self._closing:
            when = max(deadline, loop.time())
            timer = self._timer
            if timer is not None and timer.when() == when:
                return  # armed for that time already: a new handle would cost as much again
            if timer is not None:
                timer.cancel()
            self._timer = loop.call_at(when, self._on_timer)
        elif self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _on_timer(self) -> None:
        self._timer = None
        self._kick()

    def _now_or_zero(self) -> float:
        try:
            return asyncio.get_running_loop().time()
        except RuntimeError:
            return 0.0

    # --- events ----------------------------------------------------------------------------

    def _handle(self, events: list[HostEvent]) -> None:
        for event in events:
            if isinstance(event, ReportArrived):
                self._on_report(event)
            elif isinstance(event, CommandAcked | CommandSuperseded):
                self._settle(event.handle, None)
            elif isinstance(event, CommandRefused):
                self._settle(event.handle, errors.CommandRejected(event.handle.command, event.code))
            elif isinstance(event, CommandExpired):
                why = f"{event.handle.command!r} waited past its deadline and was not sent"
                self._settle(event.handle, errors.CommandExpired(why))
            elif isinstance(event, CommandFailed):
                self._settle(event.handle, _FAILURES[event.reason](event.why))
            elif isinstance(event, FrameDropped):
                self._stats.rx_errors[event.kind] = self._stats.rx_errors.get(event.kind, 0) + 1
                log.debug("dropped frame: %s: %s", event.kind, event.detail)
            else:
                self._on_state(event)

    def _on_state(self, event: HostEvent) -> None:
        if isinstance(event, Connected):
            self.identify = event.identify
            self._connections += 1
            if self._connections > 1:
                self._stats.reconnects += 1
                log.info("reconnected (boot id %04x)", event.identify.boot_id)
            if self._first is not None and not self._first.done():
                self._first.set_result(event.identify)
            if self._reset_waiting:
                self._reset_waiting = False
                self._tell_reset(event.identify)
        elif isinstance(event, BoardReset):
            self.last_reset = event
            log.warning("board reset: %s", event.why)
            if event.identify is not None:
                self.identify = event.identify
                self._tell_reset(event.identify)
            else:
                self._reset_waiting = True
        elif isinstance(event, LinkDown):
            log.warning("link lost: %s", event.why)
            self._drop_transport()
        elif isinstance(event, NoAnswer):
            self._fail_first(errors.BoardNotResponding(event.why))
            log.warning("handshake failed: %s", event.why)
            self._drop_transport()
        elif isinstance(event, VersionRefused | GaveUp):
            kind = errors.VersionMismatch if isinstance(event, VersionRefused) else errors.GaveUp
            self._ended = kind(event.why)
            self._fail_first(self._ended)
            log.error("link ended: %s", event.why)
            self._drop_transport()
            self._end_reports()
        elif isinstance(event, EstopConfirmed):
            log.info("e-stop confirmed by the board")

    def _tell_reset(self, identify: Identify) -> None:
        for listener in self._reset_listeners:
            listener(identify)

    def _fail_first(self, error: Exception) -> None:
        if self._first is not None and not self._first.done():
            self._first.set_exception(error)

    def _settle(self, handle: Handle, error: Exception | None) -> None:
        future = self._futures.pop(handle, None)
        if future is None or future.done():
            return
        if error is None:
            future.set_result(None)
        else:
            future.set_exception(error)

    def _on_report(self, event: ReportArrived) -> None:
        item = report_of(event, asyncio.get_running_loop().time())
        if item is None:
            return
        self._newest = (item.board_time_ms, item.received_at)
        if self._reports.full():
            # A slow consumer gets the freshest reports: the oldest one is the least useful.
            self._reports.get_nowait()
        self._reports.put_nowait(item)

    def _end_reports(self) -> None:
        if self._reports.full():
            self._reports.get_nowait()
        self._reports.put_nowait(None)

    def _stats_tick(self) -> None:
        loop = asyncio.get_running_loop()
        self._stats_timer = loop.call_later(self.settings.stats_interval_s, self._stats_tick)
        stats = self.stats
        log.info("%s", stats.line())
        for listener in self._stats_listeners:
            listener(stats)


def host_stats(stats: LinkStats, host: HostEnd) -> LinkStats:
    """``stats`` (the driver's own byte and error counts) with the host end's counters, round
    trip and state copied in: what ``Link.stats`` shows."""
    c, rtt = host.counters, host.rtt
    for name, count in c.items():  # the link's statistics name the host end's counters
        setattr(stats, name, count)
    stats.rtt_ms = None if rtt.srtt_s is None else rtt.srtt_s * 1000
    stats.rto_ms = rtt.rto_s * 1000
    stats.connected = host.connected
    return stats


def _consume_exception(future: asyncio.Future[None]) -> None:
    # Fire-and-forget commands (motor updates superseded by the next cycle) must not spam
    # "exception was never retrieved" when the link drops them.
    if not future.cancelled():
        future.exception()
