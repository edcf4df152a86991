"""The link: protocol v1 over an asyncio byte transport, with handshake, acks, retransmits,
reset detection, reconnects and statistics.

One reader task turns bytes into events; one timer task resends what is overdue and notices a
silent board; callers submit commands and read reports. Nothing here knows about pilots or
courses: data goes up as reports, commands come down.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections import deque
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass

from ..protocol import (
    MAX_WIRE_FRAME,
    PROTOCOL_VERSION,
    Ack,
    BoardClock,
    Command,
    ConfigureReports,
    FrameError,
    HostEnd,
    Identify,
    Nak,
    NakCode,
    Outstanding,
    SensorReport,
    SetWatchdog,
    encode_host_frame,
    nak_consumes,
)
from ..transport import Transport, TransportClosed
from .errors import BoardNotResponding, CommandRejected, LinkClosed, LinkLost, VersionMismatch
from .ring import ReceiveRing
from .rtt import RttEstimator
from .settings import LinkSettings
from .stats import LinkStats

__all__ = ["Link", "Report"]

log = logging.getLogger("aksen_bridge.link")

Opener = Callable[[], Awaitable[Transport]]

# Settings that the board forgets at a reset and the link re-applies after each handshake.
_STICKY = (ConfigureReports, SetWatchdog)
_REPORT_QUEUE = 256


@dataclass(frozen=True, slots=True)
class Report:
    """A sensor report as the link hands it up: the board time unwrapped to a running count of
    milliseconds since the link first heard this board, and the analog values by channel."""

    board_time_ms: int
    analog: dict[int, int]
    digital: int
    dips: int
    watchdog_hold: bool
    estop_hold: bool
    board_rx_error: bool
    ack: int
    received_at: float  # host monotonic clock, for latency figures only


@dataclass(slots=True)
class _Pending:
    outstanding: Outstanding
    future: asyncio.Future[None]
    sent_at: float


class Link:
    """A connection to one board. Use ``async with Link(opener) as link:``."""

    def __init__(self, opener: Opener, settings: LinkSettings | None = None) -> None:
        self.settings = settings or LinkSettings()
        self.stats = LinkStats()
        self.identify: Identify | None = None
        self._opener = opener
        self._host = HostEnd()
        self._rtt = RttEstimator(self.settings.rto_floor_s, self.settings.rto_ceiling_s)
        self._transport: Transport | None = None
        self._pending: dict[int, _Pending] = {}
        self._queue: deque[tuple[Command, asyncio.Future[None]]] = deque()
        self._sticky: dict[type[Command], Command] = {}
        self._channels: tuple[int, ...] = ()
        self._reports: asyncio.Queue[Report | None] = asyncio.Queue(_REPORT_QUEUE)
        self._identified: asyncio.Event = asyncio.Event()
        self._ready = asyncio.Event()
        self._closing = False
        self._tasks: list[asyncio.Task[None]] = []
        self._last_rx = 0.0
        self._last_tx = 0.0
        self._clock = BoardClock()  # board time, continued across resets
        self._reset_listeners: list[Callable[[Identify], None]] = []
        self._stats_listeners: list[Callable[[LinkStats], None]] = []
        self._resync_task: asyncio.Task[None] | None = None
        self._ring = ReceiveRing(self.settings.window_bytes, None)
        self._pump_later: asyncio.TimerHandle | None = None
        self._gap_resent_at = 0.0
        self._last_raw_ms: int | None = None  # the board's own clock in the latest report
        self._last_raw_at = 0.0

    # --- lifecycle -------------------------------------------------------------------------

    async def __aenter__(self) -> Link:
        await self.open()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def open(self) -> Identify:
        """Open the transport and handshake; raises BoardNotResponding or VersionMismatch."""
        identify = await self._connect()
        self._tasks.append(asyncio.create_task(self._timers(), name="link-timers"))
        self._tasks.append(asyncio.create_task(self._stats_loop(), name="link-stats"))
        return identify

    async def close(self) -> None:
        self._closing = True
        self._ready.clear()
        tasks = [t for t in (*self._tasks, self._resync_task) if t is not None]
        for task in tasks:
            task.cancel()
        for task in tasks:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task
        self._tasks.clear()
        if self._pump_later is not None:
            self._pump_later.cancel()
        if self._transport is not None:
            self._transport.close()
        self._fail_all(LinkClosed("the link was closed"))
        with contextlib.suppress(asyncio.QueueFull):
            self._reports.put_nowait(None)

    @property
    def connected(self) -> bool:
        return self._ready.is_set()

    def on_reset(self, listener: Callable[[Identify], None]) -> None:
        """Call ``listener`` with the new Identify whenever the board has reset."""
        self._reset_listeners.append(listener)

    def on_stats(self, listener: Callable[[LinkStats], None]) -> None:
        """Call ``listener`` with the statistics every ``stats_interval_s``."""
        self._stats_listeners.append(listener)

    async def _connect(self) -> Identify:
        transport = await self._opener()
        self._transport = transport
        self._tasks = [t for t in self._tasks if not t.done()]
        self._tasks.append(asyncio.create_task(self._reader(transport), name="link-reader"))
        try:
            identify = await self._handshake()
        except BaseException:
            transport.close()
            raise
        self.stats.connected = True
        self._ready.set()
        self._pump()
        return identify

    async def _handshake(self) -> Identify:
        """IdentifyRequest until Identify, then check the version and re-apply the settings."""
        self._fail_all(LinkLost("handshake: earlier commands are void"), keep_queue=True)
        deadline = time.monotonic() + self.settings.handshake_timeout_s
        retry = self.settings.handshake_retry_s
        self._identified.clear()
        self._ready.clear()
        while True:
            self._write(self._host.handshake())
            self.stats.handshakes += 1
            try:
                timeout = min(retry, max(deadline - time.monotonic(), 0.001))
                await asyncio.wait_for(self._identified.wait(), timeout)
                break
            except TimeoutError:
                if time.monotonic() >= deadline:
                    raise BoardNotResponding(
                        f"no answer from the board within {self.settings.handshake_timeout_s} s: "
                        f"is it powered, flashed with the stub, and at "
                        f"{self.settings.baudrate} baud?"
                    ) from None
                retry *= 2
        identify = self.identify
        assert identify is not None
        if identify.protocol_version != PROTOCOL_VERSION:
            raise VersionMismatch(
                f"board speaks protocol {identify.protocol_version}, "
                f"this host speaks {PROTOCOL_VERSION}; flash the matching firmware_stub"
            )
        self._channels = ()
        for command in list(self._sticky.values()):
            await self._send_now(command)
        return identify

    # --- sending ---------------------------------------------------------------------------

    def motor_deadline(self, max_age_ms: int = 100) -> int:
        """The board time (mod 65536) until which a SetMotors decided now may be applied."""
        if self._last_raw_ms is None:
            return 0  # no report yet: only a stop can be applied
        elapsed = int((time.monotonic() - self._last_raw_at) * 1000)
        return (self._last_raw_ms + elapsed + max_age_ms) & 0xFFFF

    def submit(self, command: Command) -> asyncio.Future[None]:
        """Queue ``command``; the future resolves at its ack, or fails with CommandRejected,
        LinkLost or LinkClosed. Never raises itself once the link is open."""
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        future.add_done_callback(_consume_exception)
        if self._closing:
            future.set_exception(LinkClosed("the link is closed"))
            return future
        if not command.SEQUENCED:
            self._write(b"\x00" + encode_host_frame(command, 0))
            future.set_result(None)
            return future
        if isinstance(command, _STICKY):
            self._sticky[type(command)] = command
        self._queue.append((command, future))
        self._pump()
        return future

    async def send(self, command: Command) -> None:
        """Send ``command`` and wait for its ack."""
        await self.submit(command)

    async def _send_now(self, command: Command) -> None:
        """Send bypassing the ready gate (used inside the handshake)."""
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        future.add_done_callback(_consume_exception)
        self._transmit(command, future)
        await future

    def _pump(self) -> None:
        """Move queued commands onto the wire while the board's receive ring has room."""
        if not self._ready.is_set():
            return
        ring = self._ring
        ring.window = self.identify.rx_window if self.identify else self.settings.window_bytes
        ring.baudrate = getattr(self._transport, "baudrate", None)
        now = time.monotonic()
        while self._queue:
            command, future = self._queue[0]
            if future.done():
                self._queue.popleft()
                continue
            wait = ring.wait_s(len(command.pack()) + 6, now)
            if wait > 0:
                if self._pump_later is None:
                    self._pump_later = asyncio.get_running_loop().call_later(wait, self._repump)
                return
            self._queue.popleft()
            ring.fill(len(self._transmit(command, future).frame))

    def _repump(self) -> None:
        self._pump_later = None
        self._pump()

    def _transmit(self, command: Command, future: asyncio.Future[None]) -> Outstanding:
        outstanding = self._host.send(command)
        self._pending[outstanding.seq] = _Pending(outstanding, future, time.monotonic())
        self._write(outstanding.frame)
        return outstanding

    def _write(self, data: bytes) -> None:
        transport = self._transport
        if transport is None or transport.closed:
            return
        try:
            transport.write(data)
        except TransportClosed:
            return
        self._last_tx = time.monotonic()
        self.stats.frames_tx += data.count(0) - (1 if data.startswith(b"\x00") else 0)
        self.stats.bytes_tx += len(data)

    # --- receiving -------------------------------------------------------------------------

    async def _reader(self, transport: Transport) -> None:
        try:
            while True:
                data = await transport.read()
                self._last_rx = time.monotonic()
                self.stats.bytes_rx += len(data)
                for event in self._host.receive_data(data):
                    self._dispatch(event)
        except TransportClosed as exc:
            if not self._closing:
                self._lost(str(exc))

    def _dispatch(self, event: object) -> None:
        if isinstance(event, FrameError):
            self.stats.rx_errors[event.kind.value] += 1
            log.debug("dropped frame: %s: %s", event.kind.value, event.detail)
            return
        self.stats.frames_rx += 1
        if isinstance(event, SensorReport):
            self._acknowledge(event.ack)
            self._on_report(event)
        elif isinstance(event, Ack):
            self._acknowledge(event.seq)
        elif isinstance(event, Nak):
            self._on_nak(event)
        elif isinstance(event, Identify):
            self._on_identify(event)

    def _on_identify(self, identify: Identify) -> None:
        previous = self.identify
        self.identify = identify
        if previous is not None and previous.boot_id != identify.boot_id:
            self.stats.resets += 1
            self._clock.rebase()
            log.warning("board reset (boot id %04x -> %04x)", previous.boot_id, identify.boot_id)
            for listener in self._reset_listeners:
                listener(identify)
            if self._ready.is_set():
                self._resync("board reset")
                return
        if not self._ready.is_set() and self._host.is_handshake_answer(identify.last_seq):
            self._identified.set()

    def _on_nak(self, nak: Nak) -> None:
        self.stats.naks += 1
        if nak.code == NakCode.NOT_SYNCED:
            if self._ready.is_set():
                self._resync("board lost our handshake")
            return
        if nak.code == NakCode.SEQ_GAP:
            # Every frame behind a lost one earns a SEQ_GAP; one resend answers them all.
            now = time.monotonic()
            if now - self._gap_resent_at > (self._rtt.srtt_s or 0.02):
                self._gap_resent_at = now
                self._retransmit(now, everything=True)
            return
        if nak_consumes(nak.code):
            # v2: a refusal consumes nothing, so every later frame is void; fail the refused
            # one and handshake again to renumber.
            retired = self._host.retire(nak.seq)
            pending = self._pending.pop(nak.seq, None)
            if retired and pending and not pending.future.done():
                pending.future.set_exception(CommandRejected(retired.command, nak.code))
            self._resync("a command was refused")

    def _acknowledge(self, ack: int) -> None:
        done = self._host.acknowledge(ack)
        if not done:
            return
        now = time.monotonic()
        for outstanding in done:
            pending = self._pending.pop(outstanding.seq, None)
            if pending is None:
                continue
            if outstanding.sends == 1:
                self._rtt.sample(now - pending.sent_at)
            if isinstance(outstanding.command, ConfigureReports):
                self._channels = outstanding.command.channels
                self._set_rto_floor(outstanding.command.period_ms)
            if not pending.future.done():
                pending.future.set_result(None)
        self._pump()

    def _set_rto_floor(self, period_ms: int) -> None:
        """With the stream running, an ack waits for the next report: the timeout must cover a
        report period and two whole frames on the wire, or steady traffic looks lost."""
        frame_s = MAX_WIRE_FRAME * 10 / self.settings.baudrate
        self._rtt.floor_s = max(self.settings.rto_floor_s, period_ms / 1000 + 2 * frame_s)

    def _on_report(self, report: SensorReport) -> None:
        self._last_raw_ms = report.time_ms
        self._last_raw_at = time.monotonic()
        self.stats.reports += 1
        if report.rx_error:
            self.stats.board_rx_errors += 1
        board_time = self._clock.unwrap(report.time_ms)
        channels = self._channels
        analog = dict(zip(channels, report.analog, strict=False))
        item = Report(
            board_time, analog, report.digital, report.dips, report.watchdog_hold,
            report.estop_hold, report.rx_error, report.ack, time.monotonic(),
        )  # fmt: skip
        if self._reports.full():
            # A slow consumer gets the freshest reports: the oldest one is the least useful.
            self._reports.get_nowait()
        self._reports.put_nowait(item)

    async def reports(self) -> AsyncIterator[Report]:
        """Reports as they arrive, across resets and reconnects, until the link closes."""
        while True:
            item = await self._reports.get()
            if item is None:
                return
            yield item

    def latest_report_nowait(self) -> Report | None:
        """Drain queued reports and return the newest, or None if none is queued."""
        item: Report | None = None
        while not self._reports.empty():
            got = self._reports.get_nowait()
            if got is None:
                self._reports.put_nowait(None)
                break
            item = got
        return item

    # --- timers, loss and recovery ---------------------------------------------------------

    async def _timers(self) -> None:
        while True:
            await asyncio.sleep(0.005)
            now = time.monotonic()
            if not self._ready.is_set():
                continue
            oldest = next(iter(self._pending.values()), None)
            if oldest is not None and now - oldest.sent_at > self._rtt.rto_s:
                self._rtt.timed_out()
                self._retransmit(now)
            # Silence counts only after we spoke: in lockstep the board waits for us.
            silent = now - self._last_rx > self.settings.lost_after_s
            if silent and self._last_tx > self._last_rx and self._transport is not None:
                self._lost(f"no frame from the board for {self.settings.lost_after_s} s")

    def _retransmit(self, now: float, *, everything: bool = False) -> None:
        """Resend the oldest unacked command, or all of them after a SEQ_GAP.

        On a timeout the oldest is enough: if it was lost, the board refused the later ones with
        SEQ_GAP (and that NAK resends them all); if only its ack was lost, the board answers the
        repeat with a cumulative ack that covers everything behind it. Resending all on every
        timeout would flood a 9600-baud line exactly when it is already slow.
        """
        outstanding = self._host.outstanding()
        if not outstanding:
            return
        self._write(b"\x00")
        for item in outstanding if everything else outstanding[:1]:
            item.sends += 1
            self.stats.retransmits += 1
            self._write(item.frame)
        for pending in self._pending.values():
            pending.sent_at = now  # the next timeout counts from this resend

    def _resync(self, why: str) -> None:
        if self._resync_task is not None and not self._resync_task.done():
            return
        log.warning("re-handshaking: %s", why)

        async def run() -> None:
            try:
                await self._handshake()
            except (BoardNotResponding, VersionMismatch) as exc:
                self._lost(str(exc))
                return
            self._ready.set()
            self._pump()

        self._resync_task = asyncio.create_task(run(), name="link-resync")

    def _lost(self, why: str) -> None:
        """The transport is gone or mute: fail what is in flight and reconnect with backoff."""
        if self._transport is None:
            return
        log.warning("link lost: %s", why)
        self._transport.close()
        self._transport = None
        self._ready.clear()
        self.stats.connected = False
        self._fail_all(LinkLost(f"link lost: {why}"))
        if self.settings.reconnect and not self._closing:
            self._tasks.append(asyncio.create_task(self._reconnect(), name="link-reconnect"))

    async def _reconnect(self) -> None:
        delay = self.settings.reconnect_initial_s
        while not self._closing:
            await asyncio.sleep(delay)
            try:
                await self._connect()
            except (TransportClosed, BoardNotResponding, OSError) as exc:
                log.info("reconnect failed (%s); next try in %.1f s", exc, delay)
                delay = min(delay * 2, self.settings.reconnect_max_s)
                continue
            except VersionMismatch as exc:
                log.error("reconnect refused: %s", exc)
                return
            self.stats.reconnects += 1
            log.info("reconnected")
            return

    def _fail_all(self, error: Exception, keep_queue: bool = False) -> None:
        for pending in self._pending.values():
            if not pending.future.done():
                pending.future.set_exception(error)
        self._pending.clear()
        self._host.acknowledge((self._host.next_seq - 1) % 256)
        if not keep_queue:
            while self._queue:
                _, future = self._queue.popleft()
                if not future.done():
                    future.set_exception(error)

    async def _stats_loop(self) -> None:
        while True:
            await asyncio.sleep(self.settings.stats_interval_s)
            self.stats.rtt_ms = None if self._rtt.srtt_s is None else self._rtt.srtt_s * 1000
            self.stats.rto_ms = self._rtt.rto_s * 1000
            log.info("%s", self.stats.line())
            for listener in self._stats_listeners:
                listener(self.stats)


def _consume_exception(future: asyncio.Future[None]) -> None:
    # Fire-and-forget commands (motor updates superseded by the next cycle) must not spam
    # "exception was never retrieved" when the link drops them.
    if not future.cancelled():
        future.exception()
