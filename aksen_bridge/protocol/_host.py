"""The host's side of protocol v3 as a pure state machine that owns its timing, like BoardEnd.

The driver (link/) feeds received bytes with ``receive(data, now)``, writes what
``poll(now)`` returns (first discarding what the OS still holds for the line when
``take_discard()`` says so), calls ``poll`` again at ``next_deadline()``, and acts on the events.
Everything the protocol decides lives here: the handshake and its retries, sequence numbers,
the in-flight window, pacing to the line (one frame at a time), retransmits (RFC 6298 with Karn's
rule), priorities (motors first, and no frame that would hold up the next cycle's motors),
supersession of motor commands and LCD texts, the motors' deadlines, the latched e-stop (which
cuts the frame in progress short),
reset detection with the settings put back, silence, keepalive and giving up. ``now`` is the
caller's clock in seconds (the asyncio loop's, or a test's fake one); nothing here reads a clock.
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass, field
from enum import StrEnum

from ._clock import BoardClock
from ._constants import (
    DEADLINE_MODULO,
    MAX_WIRE_FRAME,
    PROTOCOL_VERSION,
    SEQ_MODULO,
    NakCode,
)
from ._cycle import ControlCycle
from ._errors import FrameError, FrameErrorKind
from ._framing import DELIMITER, Direction, FrameDecoder, encode_host_frame, host_frame_crc
from ._host_types import (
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
    HostEvent,
    HostSettings,
    LinkDown,
    NoAnswer,
    ReportArrived,
    VersionRefused,
)
from ._legacy import v1_identify_request
from ._messages import (
    Ack,
    BoardMessage,
    Command,
    ConfigureReports,
    EmergencyStop,
    Identify,
    IdentifyRequest,
    LcdClear,
    LcdText,
    Nak,
    Ping,
    Release,
    SensorReport,
    SetLeds,
    SetMotors,
    deadline_after,
)
from ._noise import LineNoise
from ._pacing import WirePacer
from ._replay import BoardState
from ._rtt import RttEstimator
from ._split import seq_after

__all__ = ["HostEnd", "HostPhase", "Outstanding", "nak_consumes"]

_ESTOP_FRAME = DELIMITER + encode_host_frame(EmergencyStop(), 0)
# With reports off the board's clock is unknown: a stream of empty reports, switched off again
# once the first has arrived, gives the host a reading of it. Slow, so it costs little; not too
# slow, because a lost report (or a repeated probe) is acked only by the next one.
_CLOCK_PROBE = ConfigureReports(250, ())
_DEADLINE_FORGET_S = 1.0  # after the last deadline's expiry: the board has forgotten it
_BACKWARDS_MS = 5  # board time stepping back further than this is a restarted clock
_DRIFT_MS_PER_S = 0.2  # how far two crystals may part: 200 ppm
_DISPLAY = (LcdText, LcdClear, SetLeds)
# Reports missing for the watchdog's TTL and this long with frames unacked: a new Ping (see
# _nudge). Long enough that a noisy line, which loses reports by the handful, does not fill the
# window with pings.
_NUDGE_AFTER_S = 0.05


def _frame_size(handle: Handle) -> int:
    command = handle.command
    size = command.SIZE  # a fixed payload size: no need to pack (asked at every poll)
    return (len(command.pack()) if size is None else size) + 7  # header 3, CRC 2, COBS, 0x00


def _overwrites(new: LcdText | LcdClear, old: Command) -> bool:
    """``new`` leaves nothing of ``old`` on the display (LcdClear wipes every text)."""
    if isinstance(new, LcdClear):
        return isinstance(old, LcdText | LcdClear)
    if not isinstance(old, LcdText) or old.row != new.row:
        return False
    return new.column <= old.column and old.column + len(old.text) <= new.column + len(new.text)


def nak_consumes(code: int) -> bool:
    """Since protocol v2 no NAK consumes its sequence number (kept for v1-era callers)."""
    return False


class HostPhase(StrEnum):
    IDLE = "idle"  # no transport yet
    HANDSHAKING = "handshaking"
    CONNECTED = "connected"
    DOWN = "down"  # the transport is to be reopened; then connect() again
    ENDED = "ended"  # gave up, wrong version or closed: for good


# The phases as plain names: a member's lookup on its enum class costs about 70 ns on Python
# 3.11, and poll and next_deadline read them several times an instant.
_IDLE, _HANDSHAKING, _CONNECTED = HostPhase.IDLE, HostPhase.HANDSHAKING, HostPhase.CONNECTED
_DOWN, _ENDED = HostPhase.DOWN, HostPhase.ENDED


@dataclass(slots=True)
class Outstanding:
    """A sequenced frame on the wire whose ack has not arrived."""

    seq: int
    command: Command
    frame: bytes
    sends: int = 1
    handle: Handle | None = None
    crc: int = 0
    sent_at: float = 0.0  # of the first send, for the round-trip sample
    resend: bool = False  # due to go (again) as soon as pacing allows
    renumbered: bool = False


@dataclass(slots=True)
class _Handshake:
    next_seq: int
    started: float
    next_at: float
    retry_s: float
    tries: int = 0
    damaged: int = 0  # frames that arrived broken meanwhile: a noisy line, or a wrong baud rate


@dataclass(slots=True)
class _Estop:
    latched: bool = False
    confirmed: bool = False
    due_at: float | None = None
    cut: bool = False  # a new e-stop: the frame on the line is cut short before it goes
    releasing: Handle | None = None
    waiters: list[Handle] = field(default_factory=list)


class HostEnd:
    """Host-side protocol state with its own timers (see the module doc for the driving loop).

    The lower half (``handshake``, ``send``, ``receive_data``, ``acknowledge``) is a manual mode
    for scripted tools that run the conversation themselves; do not mix it with ``submit``.
    """

    def __init__(self, settings: HostSettings | None = None) -> None:
        self.settings = settings or HostSettings()
        self.phase = _IDLE
        self.identify: Identify | None = None
        self.next_seq = 2
        self.rtt = RttEstimator(self.settings.rto_floor_s, self.settings.rto_ceiling_s)
        self.state = BoardState()
        self.counters: dict[str, int] = dict.fromkeys(
            (
                "frames_rx",
                "frames_tx",
                "bytes_tx",
                "reports",
                "retransmits",
                "naks",
                "handshakes",
                "resets",
                "board_rx_errors",
                "stale_reports",
                "expired",
                "superseded",
                "estops_sent",
                "keepalives",
                "setpoint_repeats",
                "line_cuts",
            ),
            0,
        )
        self._decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        self._events: list[HostEvent] = []
        self._pacer = WirePacer(None)
        self._inflight: list[Outstanding] = []
        self._motors: Handle | None = None
        # The last setpoint sent, for its one repeat: (frame, when to repeat, when too late).
        self._repeat: tuple[bytes, float, float] | None = None
        self._front: deque[Handle] = deque()  # the host end's own: replays and the clock probe
        self._queue: deque[Handle] = deque()
        self._display: deque[Handle] = deque()  # LCD and LEDs: last, and never in the way
        self._stream: ConfigureReports | None = None  # what the board acked last
        self._clock = BoardClock()
        self._ref: tuple[int, float] | None = None  # (raw board ms, host time) of a report
        # The last SetMotors' deadline (board ms, mod 16384) and its expiry in host time.
        self._last_deadline: tuple[int, float] | None = None
        self._last_raw: int | None = None
        self._estop = _Estop()
        self._hs: _Handshake | None = None
        self._answered_seq: int | None = None
        self._last_report_at = 0.0
        self._nudged_at = float("-inf")
        self._reset_seen = False
        self._connected_once = False
        self._last_rx: float | None = None
        self._noise = LineNoise()  # damaged frames since the last good one
        self._last_tx = 0.0
        self._timer_at: float | None = None  # the retransmit timer's start
        self._gap_at = float("-inf")
        self._blocked = False  # a frame waits for the line to be free
        self._discard = False  # the driver is to discard what the OS holds (take_discard)
        # The last sequenced frame handed over and when the line will have carried it.
        self._on_line: tuple[Outstanding, float] | None = None
        self._held_until: float | None = None  # a frame held for the motors, at most until
        self._cycle = ControlCycle()
        self._end_reason = FailReason.CLOSED
        self._end_why = "the link is closed"
        self._manual: dict[int, Outstanding] = {}

    # --- driving ---------------------------------------------------------------------------

    def connect(self, now: float, baudrate: int | None = None) -> None:
        """A (re)opened transport: handshake on it. ``baudrate`` None means no pacing."""
        if self.phase is _ENDED:
            return
        self._decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        self._pacer = WirePacer(baudrate, at=now)
        self._discard, self._on_line = False, None  # a new transport holds nothing of ours
        self._last_tx = now
        if self._last_rx is None:
            self._last_rx = now  # giving up counts from the first try
        self._start_handshake(now)

    def transport_lost(self, now: float, why: str) -> None:
        if self._live():
            self._down(now, why)

    def _live(self) -> bool:
        return self.phase in (_HANDSHAKING, _CONNECTED)

    def close(self, now: float) -> None:
        self._end(None, FailReason.CLOSED, "the link is closed")

    def events(self) -> list[HostEvent]:
        out, self._events = self._events, []
        return out

    def receive(self, data: bytes, now: float) -> list[HostEvent]:
        """Take bytes from the board; returns every event since the last call."""
        if self._live():
            for event in self._decoder.feed(data):
                if not self._live():
                    break
                if isinstance(event, FrameError):
                    self._on_error(event, now)
                else:
                    assert isinstance(event, BoardMessage)
                    self._on_message(event, now)
        return self.events()

    def poll(self, now: float) -> bytes:
        """Run the timers; the bytes to write now (events wait in ``events()``)."""
        self._blocked = False
        self._held_until = None
        phase = self.phase
        if phase is _IDLE or phase is _ENDED:
            return b""
        if self._motors is not None:
            self._expire_motors(now)
        if phase is not _CONNECTED and (self._gone(now) or self.phase is _DOWN):
            return b""
        out = bytearray()
        e = self._estop
        if e.latched and e.releasing is None and e.due_at is not None and now >= e.due_at:
            # Ahead of everything and past the pacing: it is the one frame that must not wait.
            if e.cut:
                e.cut = False
                self._cut_line(now)
            self._write(out, _ESTOP_FRAME, now)
            self.counters["estops_sent"] += 1
            e.due_at = now + self.settings.estop_resend_s
        if self.phase is _HANDSHAKING:
            self._handshake_tick(now, out)
        elif self._last_rx is not None and now >= self._silent_at(self._last_rx):
            quiet_s = self.settings.lost_after_s
            self._down(now, self._noise.why(quiet_s, now - self._last_rx))
        else:
            if self._inflight:  # nothing to time out or nudge for without frames in flight
                self._retransmit_tick(now)
                self._nudge(now)
            self._send_due(now, out)
            # The same sum as next_deadline's: 0.79 + 0.1 is due at 0.89, where 0.89 - 0.79 < 0.1
            # would wait forever on a virtual clock that stops there.
            if now >= self._last_tx + self.settings.keepalive_s:
                self._keepalive(now, out)
        return bytes(out)

    def next_deadline(self) -> float | None:
        """When ``poll`` must run next (None: only new input or a submit changes anything)."""
        if self.phase in (_IDLE, _ENDED):
            return None
        s = self.settings
        times: list[float] = []
        if self._motors is not None and self._motors.expires_at is not None:
            times.append(self._motors.expires_at - self._send_time(self._motors))
        if self._connected_once and self.phase is not _CONNECTED and self._last_rx:
            times.append(self._last_rx + s.give_up_s)
        if self.phase is _DOWN:
            return min(times, default=None)
        e = self._estop
        if e.latched and e.releasing is None and e.due_at is not None:
            times.append(e.due_at)
        if self._hs is not None and self.phase is _HANDSHAKING:
            times += [self._hs.next_at, self._hs.started + self._handshake_s(self._hs)]
        if self.phase is _CONNECTED:
            if self._last_rx is not None:
                times.append(self._silent_at(self._last_rx))
            if self._repeat is not None and not self._blocked:
                # (a blocked line: the pacer's time above covers the repeat too)
                times.append(self._repeat[1])
            if self._inflight and self._timer_at is not None:
                times.append(self._timer_at + self.rtt.rto_s)
            if self._blocked:
                times.append(self._pacer.ready_at(self._pacer.at))
            if self._held_until is not None:
                times.append(self._held_until)
            if self._keepalive_possible():
                times.append(self._last_tx + s.keepalive_s)
            nudge_at = self._nudge_at() if self._inflight else None
            if nudge_at is not None:
                times.append(nudge_at)
        return min(times, default=None)

    # --- commands --------------------------------------------------------------------------

    def submit(self, command: Command, now: float) -> Handle:
        """Take a command to send; its outcome comes as an event naming the returned handle."""
        if isinstance(command, EmergencyStop):
            return self.estop(now)
        if isinstance(command, Release):
            return self.release(now)
        if isinstance(command, IdentifyRequest):
            raise ValueError("the host end handshakes by itself; IdentifyRequest is not submitted")
        handle = Handle(command, now)
        if self.phase is _ENDED:
            self._fail(handle, self._end_reason, self._end_why)
        elif isinstance(command, SetMotors):
            if self._estop.latched and not command.stops:
                self._fail(handle, FailReason.ESTOP, "the e-stop is latched: release it first")
                return handle
            handle.expires_at = now + self.settings.max_command_age_ms / 1000
            if self._motors is not None:
                self._supersede(self._motors)
            self._motors = handle
            self._repeat = None  # a newer decision: the old one is not worth repeating
        elif isinstance(command, _DISPLAY):
            self.state.note(command)
            self._supersede_display(command)
            self._display.append(handle)
        else:
            self.state.note(command)
            self._queue.append(handle)
        return handle

    def _supersede_display(self, command: Command) -> None:
        """Drop the unsent LCD frames ``command`` overwrites whole: only the latest text of a
        place on the display is worth the line (what the display ends up showing is the same)."""
        if not isinstance(command, LcdText | LcdClear):
            return
        kept: deque[Handle] = deque()
        for queued in self._display:
            if _overwrites(command, queued.command):
                self._supersede(queued)
            else:
                kept.append(queued)
        self._display = kept

    def estop(self, now: float) -> Handle:
        """Latch the e-stop: flush what waits, send EmergencyStop ahead of everything and again
        until a report shows it held, and re-apply it after every reset. The handle resolves
        (CommandAcked) once a report confirms it."""
        handle = Handle(EmergencyStop(), now)
        if self.phase is _ENDED:
            self._fail(handle, self._end_reason, self._end_why)
            return handle
        e = self._estop
        if not e.latched or e.releasing is not None:
            e.latched, e.confirmed, e.releasing = True, False, None
        if self._motors is not None:
            self._supersede(self._motors)
            self._motors = None
        self._repeat = None
        waiting = [*self._queue, *self._display]
        self._queue, self._display = deque(), deque()
        for queued in waiting:
            self._fail(queued, FailReason.ESTOP, "flushed by the e-stop")
        if e.confirmed:
            self._resolve(handle, CommandAcked(handle))
        else:
            e.waiters.append(handle)
            e.due_at, e.cut = now, True
        return handle

    def take_discard(self) -> bool:
        """True once after a ``poll`` that cut the line short: before writing what that poll
        returned (the e-stop), the driver discards what the OS still holds for the line
        (``Transport.discard_output``). What of the cut frame still leaves (a USB adapter's
        FIFO) ends at the e-stop's leading delimiter, and the board drops it as damaged."""
        discard, self._discard = self._discard, False
        return discard

    def release(self, now: float) -> Handle:
        """Send Release (sequenced); the e-stop unlatches when it is acked."""
        handle = Handle(Release(), now)
        if self.phase is _ENDED:
            self._fail(handle, self._end_reason, self._end_why)
            return handle
        if self._estop.latched:
            # Resending EmergencyStop now could land after the Release and hold the board again.
            self._estop.releasing = handle
        self._queue.appendleft(handle)
        return handle

    @property
    def latched(self) -> bool:
        return self._estop.latched

    @property
    def connected(self) -> bool:
        return self.phase is _CONNECTED

    @property
    def in_flight(self) -> int:
        return len(self._inflight)

    @property
    def waiting(self) -> int:
        return len(self._queue) + len(self._display) + len(self._front) + (self._motors is not None)

    @property
    def decoder(self) -> FrameDecoder:
        return self._decoder

    def board_time_ms(self, now: float) -> int | None:
        """The board's clock now (mod 65536), from the latest report; None before one."""
        if self._ref is None:
            return None
        raw, at = self._ref
        return (raw + int((now - at) * 1000)) % 65536

    # --- receiving -------------------------------------------------------------------------

    def _on_error(self, error: FrameError, now: float) -> None:
        self._emit(FrameDropped(error.kind.value, error.detail))
        self._noise.damaged_frame(now)
        if self._hs is not None:
            self._hs.damaged += 1
        if error.kind is FrameErrorKind.LEGACY and self.phase is _HANDSHAKING:
            found = re.search(r"protocol (\d+)", error.detail)
            self._refuse_version(int(found.group(1)) if found else 1)

    def _on_message(self, message: BoardMessage, now: float) -> None:
        self.counters["frames_rx"] += 1
        self._last_rx = now
        self._noise.good_frame()
        if isinstance(message, SensorReport):
            if self._report_fits(message, now):
                self._on_report(message, now)
        elif isinstance(message, Ack):
            if self.phase is _CONNECTED:
                self._acknowledge(message.seq, now)
        elif isinstance(message, Nak):
            if self.phase is _CONNECTED:
                self._on_nak(message, now)
        elif isinstance(message, Identify):
            self._on_identify(message, now)

    def _on_identify(self, identify: Identify, now: float) -> None:
        if identify.protocol_version != PROTOCOL_VERSION:
            self._refuse_version(identify.protocol_version)
            return
        # While connected, the request last answered still counts: a repeated request (or a
        # boot Identify taken for the answer) is answered once more.
        asked = self._hs.next_seq if self._hs is not None else self._answered_seq
        answer = asked is not None and identify.last_seq == (asked - 1) % SEQ_MODULO
        same_boot = self.identify is not None and self.identify.boot_id == identify.boot_id
        if self.phase is _CONNECTED:
            if answer and same_boot:
                return  # a second answer to a repeated request
            self._reset(now, identify, "new boot id" if not same_boot else "unasked Identify")
            return
        if not answer:
            return  # the boot Identify of a board we are handshaking anyway
        if self.identify is not None and not same_boot and not self._reset_seen:
            self.counters["resets"] += 1
            self._forget_board_clock()
            self._emit(BoardReset(identify, "new boot id"))
        self._connected(identify, now)

    def _connected(self, identify: Identify, now: float) -> None:
        self.identify = identify
        self.phase = _CONNECTED
        self._connected_once = True
        self._reset_seen = False
        hs = self._hs
        if hs is not None:
            self._answered_seq = hs.next_seq
            if hs.tries == 1 and self.rtt.srtt_s is None:
                self.rtt.sample(now - hs.started)  # answered at the first try: no ambiguity
        self._hs = None
        self._timer_at = None
        self._emit(Connected(identify))
        replay = self.state.replay()
        self._front.extendleft(Handle(c, now, internal=True) for c in reversed(replay))

    def _report_fits(self, report: SensorReport, now: float) -> bool:
        """Whether the report carries as many analog values as the stream the board runs, or
        one it is being asked for. There is no length byte (v3): this check is what makes an
        insertion or deletion in a report that passed the CRC (1 in 65,536) a damaged frame,
        as it is for every fixed-size frame, and not a report with a shifted sensor row."""
        stream = self._stream
        count = len(report.analog)
        if stream is None or count == len(stream.channels):
            return True
        if any(
            isinstance(f.command, ConfigureReports) and len(f.command.channels) == count
            for f in self._inflight
        ):
            return True
        self._decoder.recount_as_damaged(FrameErrorKind.BAD_LENGTH)
        self._on_error(
            FrameError(
                FrameErrorKind.BAD_LENGTH,
                f"SensorReport with {count} analog values, the stream has {len(stream.channels)}",
            ),
            now,
        )
        return False

    def _on_report(self, report: SensorReport, now: float) -> None:
        c = self.counters
        c["reports"] += 1
        c["board_rx_errors"] += report.rx_error
        c["stale_reports"] += report.stale
        if self._last_raw is not None:
            step = (report.time_ms - self._last_raw + 32768) % 65536 - 32768
            if step < -_BACKWARDS_MS:
                self._reset(now, None, "board time went backwards")
        self._last_raw = report.time_ms
        self._last_report_at = now
        wire_s = self._report_wire_s(report)
        self._note_board_clock(report, now, wire_s)
        self._cycle.reported(now, self._report_due_at(report, wire_s))
        if self.phase is _CONNECTED:
            self._acknowledge(report.ack, now)
        e = self._estop
        if e.latched and e.releasing is None:
            if report.estop_hold and not e.confirmed:
                e.confirmed, e.due_at = True, None
                self._emit(EstopConfirmed())
                waiters, e.waiters = e.waiters, []
                for handle in waiters:
                    self._resolve(handle, CommandAcked(handle))
            elif not report.estop_hold and e.confirmed:
                e.confirmed, e.due_at = False, now  # the board dropped it (a reset): again
        stream = self._stream
        wanted = self.state.reports
        configured = (
            wanted is not None and wanted.period_ms > 0 and (stream is wanted or stream == wanted)
        )
        channels = stream.channels if stream is not None else ()
        self._emit(ReportArrived(report, self._clock.unwrap(report.time_ms), channels, configured))

    def _note_board_clock(self, report: SensorReport, now: float, wire_s: float) -> None:
        """Keep the report that arrived soonest after the board stamped it as the reference.

        The board stamps a report as it starts sending it, so at least the report's own wire
        time has passed when it arrives, and more when it queued behind other frames: every
        reading lags, none runs ahead. The least lagging one is kept (as NTP keeps the sample
        with the least delay), so a congested line does not make deadlines fall in the past;
        the tolerance grows slowly with the reference's age to follow the crystals' drift.
        """
        at = now - wire_s  # the report's own time on the line
        if self._ref is not None:
            raw, ref_at = self._ref
            predicted = raw + (at - ref_at) * 1000
            ahead = (report.time_ms - predicted + 32768) % 65536 - 32768
            if ahead < -_DRIFT_MS_PER_S * (at - ref_at):
                return
        self._ref = (report.time_ms, at)

    def _acknowledge(self, ack: int, now: float) -> None:
        if not self._inflight:
            return
        covered = (ack - self._inflight[0].seq) % SEQ_MODULO + 1
        if covered > len(self._inflight):
            return  # an ack older than everything in flight
        done = self._inflight[:covered]
        del self._inflight[:covered]
        if done[-1].sends == 1:
            self.rtt.sample(now - done[-1].sent_at)
        else:
            # No sample (Karn), but progress: the line carries frames at the present timeout,
            # so it need not stay doubled (a lossy line would otherwise sit at the ceiling,
            # where every frame is resent and no sample ever comes).
            self.rtt.backoff = 1
        for frame in done:
            self._acked(frame, now)
        self._timer_at = now if self._inflight else None

    def _acked(self, frame: Outstanding, now: float) -> None:
        command = frame.command
        if isinstance(command, ConfigureReports):
            self._stream = command
            self._set_rto_floor()
            wanted = self.state.reports
            if command is _CLOCK_PROBE and (wanted is None or wanted.period_ms == 0):
                # Only now: switched off in the same breath, its report might never be sent.
                self._front.appendleft(Handle(wanted or ConfigureReports(0, ()), now, True))
        handle = frame.handle
        if handle is None:
            return
        if handle is self._estop.releasing:
            self._estop = _Estop()
        self._resolve(handle, CommandAcked(handle))

    def _on_nak(self, nak: Nak, now: float) -> None:
        self.counters["naks"] += 1
        index = next(
            (i for i, f in enumerate(self._inflight) if f.seq == nak.seq and f.crc == nak.crc),
            None,
        )
        if index is None:
            return  # stale: about a frame since renumbered or already settled
        if nak.code == NakCode.SEQ_GAP:
            # Every frame behind a lost one earns a SEQ_GAP; one resend answers them all.
            if now - self._gap_at >= (self.rtt.srtt_s or self.rtt.floor_s):
                self._gap_at = now
                for frame in self._inflight:
                    frame.resend = True
            return
        if nak.code == NakCode.NOT_SYNCED:
            self._reset(now, None, "the board is not synced: it reset unseen")
            return
        # A refusal consumes nothing: the board's last_seq is nak.seq - 1.
        before, refused, later = (
            self._inflight[:index],
            self._inflight[index],
            self._inflight[index + 1 :],
        )
        self._inflight = []
        for frame in before:
            self._acked(frame, now)
        if refused.handle is not None:
            self._resolve(refused.handle, CommandRefused(refused.handle, nak.code))
        self._release_failed(refused.handle, now)
        seq = refused.seq
        for frame in later:
            fresh = self._outstanding(frame.command, frame.handle, seq)
            fresh.resend = fresh.renumbered = True
            self._inflight.append(fresh)
            seq = (seq + 1) % SEQ_MODULO
        self.next_seq = seq
        self._timer_at = now if self._inflight else None

    # --- sending ---------------------------------------------------------------------------

    def _handshake_tick(self, now: float, out: bytearray) -> None:
        hs = self._hs
        assert hs is not None
        if now >= hs.started + self._handshake_s(hs):
            self.phase = _DOWN
            self._hs = None
            rate = self._pacer.baudrate or self.settings.baudrate
            baud = f"{rate} baud" if rate else "its baud rate"
            why = f"no answer from the board within {self._handshake_s(hs):g} s: "
            if hs.damaged:
                why += (
                    f"{hs.damaged} damaged frames arrived, no good one: the line is noisy, "
                    f"or not at {baud}"
                )
            else:
                why += f"is it powered, flashed with the stub, and at {baud}?"
            self._emit(NoAnswer(why))
            return
        if now < hs.next_at:
            return
        request = IdentifyRequest(PROTOCOL_VERSION, hs.next_seq)
        self._write(out, DELIMITER + encode_host_frame(request, 0), now)
        if hs.tries >= 1:
            self._write(out, v1_identify_request(hs.next_seq), now)  # a v1 board answers this
        hs.tries += 1
        self.counters["handshakes"] += 1
        hs.next_at = now + hs.retry_s
        # Doubling, but not past the cap: on a noisy line each try gets through with some
        # chance (at 3 % byte damage about one in eight), so tries, not patience, decide; once
        # damaged frames show the board is there, at the first pace (protocol/_noise.py).
        doubled = min(hs.retry_s * 2, self.settings.handshake_retry_max_s)
        hs.retry_s = self.settings.handshake_retry_s if hs.damaged else doubled

    def _handshake_s(self, hs: _Handshake) -> float:
        """How long a handshake tries: longer, up to ``give_up_s``, once damaged frames have
        shown the board is there on a noisy line."""
        s = self.settings
        return max(s.handshake_timeout_s, s.give_up_s) if hs.damaged else s.handshake_timeout_s

    def _silent_at(self, last_rx: float) -> float:
        """When the connected link counts as lost: ``lost_after_s`` without a frame, or, while
        damaged ones keep coming, up to ``give_up_s`` without a good one."""
        s = self.settings
        noise = self._noise
        if noise.last_at is None:  # nothing damaged since: what silent_after gives then
            return last_rx + s.lost_after_s
        return noise.silent_after(last_rx, s.lost_after_s, max(s.lost_after_s, s.give_up_s))

    def _retransmit_tick(self, now: float) -> None:
        timer = self._timer_at
        if self._inflight and timer is not None and now >= timer + self.rtt.rto_s:
            # The oldest alone: if it was lost the board NAKs the rest with SEQ_GAP (and that
            # resends them all); if its ack was lost the repeat earns a cumulative one.
            self.rtt.timed_out()
            self._inflight[0].resend = True
            self._timer_at = now

    def _send_due(self, now: float, out: bytearray) -> None:
        if self._motors is not None:
            if self._ref is None:
                self._probe_board_clock(now)
            elif not self._send_motors(self._motors, now, out):
                return  # the line is full: nothing may go ahead of the motors
        led = False
        for frame in self._inflight:
            if not frame.resend:
                continue
            data = frame.frame if led else DELIMITER + frame.frame
            if not self._pacer.free(now):
                self._blocked = True
                return
            led = True
            self._write(out, data, now, frame)
            frame.resend = False
            if frame.sends or frame.renumbered:
                self.counters["retransmits"] += 1
            frame.sends += 1
            if frame.sends == 1:
                frame.sent_at = now
        # A full window holds back sequenced frames, never the motors (above): SetMotors is an
        # unsequenced setpoint, sent once and never resent (the next cycle brings a newer).
        window = self.settings.window
        while (self._front or self._queue or self._display) and len(self._inflight) < window:
            handle = self._next_to_send(now)
            if handle is None:
                break
            command = handle.command
            encoded = encode_host_frame(command, self.next_seq)
            if not self._pacer.free(now):
                self._blocked = True
                return
            self._take(handle)
            self._cycle.gap_used = True
            outstanding = self._outstanding(command, handle, self.next_seq)
            outstanding.sent_at, outstanding.sends = now, 1
            self._inflight.append(outstanding)
            self.next_seq = (self.next_seq + 1) % SEQ_MODULO
            if self._timer_at is None:
                self._timer_at = now
            self._write(out, encoded, now, outstanding)
        self._send_repeat(now, out)

    def _send_motors(self, handle: Handle, now: float, out: bytearray) -> bool:
        """SetMotors ahead of every other frame (resends included): the wheels must not wait
        for the claw, the display or a settings frame. False when pacing holds it back."""
        assert isinstance(handle.command, SetMotors)
        command = self._stamp(handle.command, handle)
        encoded = encode_host_frame(command, 0)
        if not self._pacer.free(now):
            self._blocked = True
            return False
        self._motors = None
        self._cycle.motors_sent(now)
        assert handle.expires_at is not None
        self._last_deadline = (command.deadline_ms, handle.expires_at)
        self._write(out, encoded, now)
        self._resolve(handle, CommandAcked(handle))  # sent: the reports tell the rest
        repeat_s = self.settings.setpoint_repeat_s
        if repeat_s > 0 and handle.expires_at is not None:
            late = handle.expires_at - self._pacer.byte_time_s(len(encoded))
            self._repeat = (encoded, now + repeat_s, late)
        return True

    def _send_repeat(self, now: float, out: bytearray) -> None:
        """The last setpoint once more, when nothing newer came and it can still arrive in time
        (a board that took the first ignores it: its deadline is not newer)."""
        repeat = self._repeat
        if repeat is None or now < repeat[1]:
            return
        frame, _, late = repeat
        if now >= late:
            self._repeat = None
            return
        if not self._pacer.free(now):
            self._blocked = True
            return
        self._repeat = None
        self.counters["setpoint_repeats"] += 1
        self._write(out, frame, now)

    def _probe_board_clock(self, now: float) -> None:
        """A SetMotors needs the board's clock for its deadline, and no report has told it:
        with reports off, ask for one (reports on: the next report will do)."""
        wanted = self.state.reports
        if wanted is not None and wanted.period_ms > 0:
            return
        pending = [f.command for f in self._inflight] + [h.command for h in self._front]
        if not any(c is _CLOCK_PROBE for c in pending):
            self._front.appendleft(Handle(_CLOCK_PROBE, now, internal=True))

    def _next_to_send(self, now: float) -> Handle | None:
        """After the motors (``_send_due``): the host end's own frames, then the commands in
        the order submitted, then the display (LCD, LEDs); while a control loop runs, only
        what does not hold up the next cycle's motors (``ControlCycle``)."""
        if self._front:
            return self._front[0]
        queue = self._queue or self._display
        if not queue:
            return None
        handle = queue[0]
        period_s = self._loop_period_s(now)
        if period_s is None:
            return handle
        done_at = self._pacer.drained_at(now) + self._pacer.byte_time_s(_frame_size(handle))
        go, self._held_until = self._cycle.choose(handle, now, period_s, done_at)
        return handle if go else None

    def _loop_period_s(self, now: float) -> float | None:
        """The report period while a control loop runs on a paced line (reports flowing,
        answered with SetMotors); None otherwise."""
        if not self._pacer.baudrate or not self._reports_flow():
            return None
        assert self._stream is not None
        period_s = self._stream.period_ms / 1000
        return period_s if self._cycle.running(now, period_s) else None

    def _report_due_at(self, report: SensorReport, wire_s: float) -> float:
        """The host time at which the report after ``report`` arrives at the earliest."""
        assert self._ref is not None
        raw, at = self._ref
        stamped = at + ((report.time_ms - raw + 32768) % 65536 - 32768) / 1000
        stream = self._stream
        period_s = stream.period_ms / 1000 if stream is not None else 0.0
        return stamped + period_s + wire_s

    def _report_wire_s(self, report: SensorReport) -> float:
        # Type, payload, CRC and the COBS code byte: the delimiter left out, as it always was.
        return self._pacer.byte_time_s(SensorReport.wire_size(len(report.analog)) - 1)

    def _take(self, handle: Handle) -> None:
        if self._front and handle is self._front[0]:
            self._front.popleft()
        elif self._queue and handle is self._queue[0]:
            self._queue.popleft()
        else:
            self._display.popleft()

    def _stamp(self, command: SetMotors, handle: Handle) -> SetMotors:
        """The deadline in board time: the board's clock at the decision plus the max age."""
        assert self._ref is not None and handle.expires_at is not None
        raw, at = self._ref
        deadline = (raw + int((handle.expires_at - at) * 1000)) % DEADLINE_MODULO
        last = self._last_deadline
        # The board forgets its last deadline once it has passed; a second after that the
        # host does too (its clock estimate trails the board's by milliseconds): within half
        # the window (8.2 s) the modular comparison is exact, and after a longer pause any
        # comparison would be meaningless.
        recent = last is not None and handle.expires_at - last[1] < _DEADLINE_FORGET_S
        if last is not None and recent and not deadline_after(deadline, last[0]):
            # The board takes a setpoint only if it is newer than the last: strictly
            # increasing (a better clock estimate may not move a deadline back).
            deadline = (last[0] + 1) % DEADLINE_MODULO
        return SetMotors(command.left, command.right, deadline)

    def _keepalive(self, now: float, out: bytearray) -> None:
        """A keepalive, now that one is due (poll asks): with reports off nothing else proves
        the board alive, and the watchdog wants feeding."""
        if self._keepalive_possible():
            self.counters["keepalives"] += 1
            if self._inflight:
                # Behind an unacked frame a new Ping is refused (SEQ_GAP) when that frame was
                # lost, and a noisy line fills the window with them: the oldest once more
                # earns an answer either way (an ack, new or repeated).
                self._inflight[0].resend = True
            else:
                self._front.append(Handle(Ping(), now, internal=True))
            self._send_due(now, out)

    def _nudge_at(self) -> float | None:
        window_open = len(self._inflight) < self.settings.window
        if not self._inflight or not window_open or not self._reports_flow():
            return None
        assert self._stream is not None
        ttl_ms = self.state.watchdog.ttl_ms if self.state.watchdog else None
        if ttl_ms is None:
            ttl_ms = self.identify.watchdog_ttl_ms if self.identify else 300
        # Longer than the watchdog's TTL: a real board whose reports stopped still stops.
        wait = max(4 * self._stream.period_ms / 1000, ttl_ms / 1000 + _NUDGE_AFTER_S)
        return max(self._last_report_at, self._nudged_at) + wait

    def _nudge(self, now: float) -> None:
        """Reports stopped while frames wait for their acks: a new Ping. A lockstep board (the
        emulator's) sends its next report only after a new frame, not after resends; a real
        board is heading for LinkDown anyway. Seldom, since a new frame feeds the watchdog,
        which must still stop a robot whose commands nobody renews."""
        nudge_at = self._nudge_at()
        if nudge_at is not None and now >= nudge_at and len(self._inflight) < self.settings.window:
            self._nudged_at = now
            self._front.append(Handle(Ping(), now, internal=True))

    def _keepalive_possible(self) -> bool:
        return not self._reports_flow() and self.waiting == 0

    def _write(
        self, out: bytearray, data: bytes, now: float, frame: Outstanding | None = None
    ) -> None:
        out += data
        self._pacer.put(len(data), now)
        if frame is not None:
            self._on_line = (frame, self._pacer.drained_at(now))
        self._last_tx = now
        self.counters["frames_tx"] += data.count(0) - data.startswith(DELIMITER)
        self.counters["bytes_tx"] += len(data)

    def _cut_line(self, now: float) -> None:
        """A new e-stop while the line still carries a frame: the driver discards the rest
        (``take_discard``) and the pacing starts afresh. A sequenced frame cut short goes again
        (its number unchanged: a board that got it whole after all, through an adapter's FIFO,
        acks the repeat without applying it); the cut one cannot have been acked yet."""
        if self._pacer.free(now):
            return  # the line is idle: nothing to discard
        self._discard = True
        self.counters["line_cuts"] += 1
        on_line, self._on_line = self._on_line, None
        if on_line is not None and on_line[1] > now:
            index = next((i for i, f in enumerate(self._inflight) if f is on_line[0]), None)
            if index is not None:
                self._inflight[index].resend = True
                if isinstance(on_line[0].command, Release):
                    self._void_release(index)
        self._pacer.restart(now)

    def _void_release(self, index: int) -> None:
        """A Release cut short by a new e-stop, sent again behind it, would lift it: its number
        goes as a Ping instead (a board that got the Release whole took it before the e-stop)."""
        cut = self._inflight[index]
        ping = self._outstanding(Ping(), None, cut.seq)
        ping.sends, ping.sent_at, ping.resend = cut.sends, cut.sent_at, True
        self._inflight[index] = ping
        if cut.handle is not None:
            self._fail(cut.handle, FailReason.ESTOP, "the e-stop latched again before it went out")

    # --- state changes ---------------------------------------------------------------------

    def _start_handshake(self, now: float) -> None:
        if self.next_seq == 1:
            # A board fresh from reset announces last_seq 0; asking for 1 would make its
            # unasked boot Identify look like the answer to this request.
            self.next_seq = 2
        self.phase = _HANDSHAKING
        self._hs = _Handshake(self.next_seq, now, now, self.settings.handshake_retry_s)
        self._stream = None if self._reset_seen else self._stream
        e = self._estop
        if e.latched and e.releasing is None:
            e.confirmed, e.due_at = False, now  # first thing on the wire, before the handshake

    def _reset(self, now: float, identify: Identify | None, why: str) -> None:
        self.counters["resets"] += 1
        if identify is not None:
            self.identify = identify
        self._forget_board_clock()
        self._reset_seen = True
        self._emit(BoardReset(identify, why))
        self._fail_inflight(f"board reset ({why})", now)
        self._start_handshake(now)

    def _forget_board_clock(self) -> None:
        self._clock.rebase()
        self._ref = None
        self._last_deadline = None
        self._last_raw = None
        self._stream = None
        self._set_rto_floor()

    def _down(self, now: float, why: str) -> None:
        self.phase = _DOWN
        self._hs = None
        self._emit(LinkDown(why))
        self._fail_inflight(f"link lost: {why}", now)

    def _gone(self, now: float) -> bool:
        s = self.settings
        if not self._connected_once or self.phase is _CONNECTED or self._last_rx is None:
            return False
        if now < self._last_rx + s.give_up_s:
            return False
        why = f"{self._noise.why(s.give_up_s, now - self._last_rx)}: giving up"
        self._end(GaveUp(why), FailReason.GAVE_UP, why)
        return True

    def _refuse_version(self, version: int) -> None:
        why = (
            f"board speaks protocol {version}, this host speaks {PROTOCOL_VERSION}; "
            "flash the matching firmware_stub"
        )
        self._end(VersionRefused(version, why), FailReason.VERSION, why)

    def _end(self, event: HostEvent | None, reason: FailReason, why: str) -> None:
        if self.phase is _ENDED:
            return
        self.phase = _ENDED
        self._end_reason, self._end_why = reason, why
        if event is not None:
            self._emit(event)
        pending = [f.handle for f in self._inflight if f.handle is not None]
        pending += [*self._front, *self._queue, *self._display, *self._estop.waiters]
        if self._motors is not None:
            pending.append(self._motors)
        self._inflight, self._front, self._motors = [], deque(), None
        self._repeat = None
        self._queue, self._display = deque(), deque()
        self._estop.waiters = []
        for handle in pending:
            self._fail(handle, reason, why)

    def _fail_inflight(self, why: str, now: float) -> None:
        inflight, self._inflight = self._inflight, []
        self._timer_at = None
        for frame in inflight:
            if frame.handle is not None:
                self._fail(frame.handle, FailReason.LOST, why)
                self._release_failed(frame.handle, now)

    def _release_failed(self, handle: Handle | None, now: float) -> None:
        e = self._estop
        if handle is not None and handle is e.releasing:
            e.releasing, e.confirmed, e.due_at = None, False, now  # still latched: hold it

    def _expire_motors(self, now: float) -> None:
        handle = self._motors
        expires = handle.expires_at if handle is not None else None
        if handle is not None and expires is not None and now + self._send_time(handle) >= expires:
            self._motors = None
            self.counters["expired"] += 1
            self._resolve(handle, CommandExpired(handle))

    def _send_time(self, handle: Handle) -> float:
        # A frame that cannot reach the board before its deadline is not worth the line.
        return self._pacer.byte_time_s(_frame_size(handle))

    def _supersede(self, handle: Handle) -> None:
        self.counters["superseded"] += 1
        self._resolve(handle, CommandSuperseded(handle))

    def _fail(self, handle: Handle, reason: FailReason, why: str) -> None:
        self._resolve(handle, CommandFailed(handle, reason, why))

    def _resolve(self, handle: Handle, event: HostEvent) -> None:
        if not handle.done:
            handle.done = True
            self._emit(event)

    def _emit(self, event: HostEvent) -> None:
        self._events.append(event)

    @staticmethod
    def _outstanding(command: Command, handle: Handle | None, seq: int) -> Outstanding:
        frame = encode_host_frame(command, seq)
        return Outstanding(seq, command, frame, 0, handle, host_frame_crc(command, seq))

    def _reports_flow(self) -> bool:
        return self._stream is not None and self._stream.period_ms > 0

    def _set_rto_floor(self) -> None:
        """With the stream running an ack waits for the next report: the timeout must cover a
        report period and two whole frames on the wire, or steady traffic looks lost."""
        floor = self.settings.rto_floor_s
        if self._reports_flow():
            assert self._stream is not None
            frames = 2 * self._pacer.byte_time_s(MAX_WIRE_FRAME)
            floor = max(floor, self._stream.period_ms / 1000 + frames)
        self.rtt.floor_s = floor

    # --- manual mode (scripted tools) ------------------------------------------------------

    def handshake(self) -> bytes:
        """IdentifyRequest that makes the board expect ``next_seq``, led by a delimiter."""
        self._manual.clear()
        if self.next_seq == 1:
            self.next_seq = 2
        return DELIMITER + encode_host_frame(IdentifyRequest(PROTOCOL_VERSION, self.next_seq), 0)

    def send(self, command: Command) -> Outstanding:
        """Number and encode ``command`` (unsequenced ones go with seq 0 and are not kept)."""
        if not command.SEQUENCED:
            return Outstanding(0, command, encode_host_frame(command, 0))
        seq = self.next_seq
        self.next_seq = (seq + 1) % SEQ_MODULO
        pending = Outstanding(seq, command, encode_host_frame(command, seq))
        pending.crc = host_frame_crc(command, seq)
        self._manual[seq] = pending
        return pending

    def receive_data(self, data: bytes) -> list[BoardMessage | FrameError]:
        return self._decoder.feed(data)  # type: ignore[return-value]  # board frames only

    def acknowledge(self, ack: int) -> list[Outstanding]:
        """Retire every manual-mode command up to and including ``ack`` (modulo 256)."""
        done = [p for seq, p in self._manual.items() if not seq_after(seq, ack)]
        for p in done:
            del self._manual[p.seq]
        return done

    def retire(self, seq: int) -> Outstanding | None:
        return self._manual.pop(seq, None)

    def outstanding(self) -> list[Outstanding]:
        return list(self._manual.values())
