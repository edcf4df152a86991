"""The board's side of protocol v3 as a pure state machine, mirrored by firmware_stub/.

It owns what the protocol decides: sequence numbers and at-most-once delivery, acks and NAKs,
the watchdog, the e-stop hold and the report schedule. It touches no hardware: it returns the
commands to apply, and the caller (the emulator, or a test) applies them. Time comes in as the
board's millisecond clock on every call.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ._constants import (
    COUNTER_MODULO,
    COUNTERS,
    DEADLINE_MODULO,
    DEFAULT_WATCHDOG_TTL_MS,
    MAX_ANALOG_CHANNELS,
    MIN_REPORT_PERIOD_MS,
    PROTOCOL_VERSION,
    SEQ_MODULO,
    NakCode,
)
from ._errors import FrameError, FrameErrorKind
from ._framing import DELIMITER, Direction, FrameDecoder, Received, encode_board_frame
from ._messages import (
    Ack,
    Command,
    ConfigureCounters,
    ConfigureReports,
    EdgeCounter,
    EmergencyStop,
    Identify,
    IdentifyRequest,
    Nak,
    Ping,
    Release,
    SensorReport,
    SetLeds,
    SetMotors,
    SetServo,
    SetWatchdog,
    deadline_after,
)
from ._split import seq_after

__all__ = ["BoardEnd", "BoardInfo", "WatchdogTrip"]

_UNSEQUENCED = frozenset(c.TYPE for c in (IdentifyRequest, EmergencyStop, SetMotors))
_NAK_FOR_ERROR = {
    FrameErrorKind.UNKNOWN_TYPE: NakCode.UNKNOWN_TYPE,
    FrameErrorKind.BAD_LENGTH: NakCode.BAD_LENGTH,
    FrameErrorKind.OUT_OF_RANGE: NakCode.OUT_OF_RANGE,
}


@dataclass(frozen=True, slots=True)
class BoardInfo:
    """What a board is: announced in Identify. Defaults are the AkSen stub's."""

    firmware_major: int = 1
    firmware_minor: int = 0
    analog_channels: int = 16
    digital_inputs: int = 8
    dip_switches: int = 4
    motors: int = 2
    servos: int = 1
    leds: int = 4
    watchdog_ttl_ms: int = DEFAULT_WATCHDOG_TTL_MS
    min_report_period_ms: int = MIN_REPORT_PERIOD_MS
    max_report_channels: int = MAX_ANALOG_CHANNELS
    rx_window: int = 32


@dataclass(frozen=True, slots=True)
class WatchdogTrip:
    """The watchdog fired at ``time_ms``: the caller must stop the motors."""

    time_ms: int


@dataclass
class BoardEnd:
    """Board-side protocol state. Feed received bytes with ``receive_data``, call ``poll`` from
    the main loop, and send what ``data_to_send`` returns."""

    info: BoardInfo
    boot_id: int
    synced: bool = False
    last_seq: int = 0
    estop: bool = False
    watchdog_hold: bool = False
    ttl_ms: int = 0
    period_ms: int = 0
    channels: tuple[int, ...] = ()
    rx_error: bool = False
    stale: bool = False  # a SetMotors arrived after its deadline since the last report
    motor_deadline_ms: int | None = None  # the deadline of the last SetMotors taken
    # When that deadline passes, on the board's full clock: from then on it orders nothing
    # (after a pause of half the deadline window, 8.2 s, it would look newer than any new one).
    motor_deadline_until_ms: int = 0
    counters: tuple[EdgeCounter, ...] = (EdgeCounter(),) * COUNTERS
    counts: list[int] = field(default_factory=lambda: [0] * COUNTERS)
    # A counter counts only after a sample with every channel below ``off``: a line already
    # under the sensors when it was configured is not an edge.
    _armed: list[bool] = field(default_factory=lambda: [False] * COUNTERS)
    _report_asap: bool = False
    # True while an edge counter is configured: the caller should ``sample`` often. Set here
    # (read-only outside); a plain attribute, as an emulated board asks several times a tick.
    counting: bool = field(default=False, init=False)
    _last_rx_ms: int = 0
    _next_report_ms: int = 0
    _out: bytearray = field(default_factory=bytearray)
    _decoder: FrameDecoder = field(default_factory=lambda: FrameDecoder(Direction.HOST_TO_BOARD))

    def __post_init__(self) -> None:
        self.ttl_ms = self.ttl_ms or self.info.watchdog_ttl_ms
        self.counting = any(c.channels for c in self.counters)

    # --- output ----------------------------------------------------------------------------

    def boot(self) -> None:
        """Queue the unasked Identify of a fresh boot, led by a delimiter to resynchronise."""
        self._out += DELIMITER + encode_board_frame(self.identify())

    def identify(self) -> Identify:
        i = self.info
        return Identify(
            PROTOCOL_VERSION,
            i.firmware_major,
            i.firmware_minor,
            self.boot_id & 0xFFFF,
            self.last_seq,
            i.analog_channels,
            i.digital_inputs,
            i.dip_switches,
            i.motors,
            i.servos,
            i.leds,
            self.ttl_ms,
            i.min_report_period_ms,
            i.max_report_channels,
            i.rx_window,
        )

    def data_to_send(self) -> bytes:
        if not self._out:
            return b""  # asked at every tick of the emulator's board
        out = bytes(self._out)
        self._out.clear()
        return out

    @property
    def decoder(self) -> FrameDecoder:
        return self._decoder

    # --- input -----------------------------------------------------------------------------

    def receive_data(self, data: bytes, now_ms: int) -> list[Command]:
        """Take received bytes; returns the commands the board must now apply, in order."""
        apply: list[Command] = []
        for event in self._decoder.feed(data):
            if isinstance(event, FrameError):
                self._on_error(event, now_ms)
            elif isinstance(event, Received):
                self._on_frame(event, now_ms, apply)
        return apply

    def _refresh(self, now_ms: int) -> None:
        self._last_rx_ms = now_ms
        self.watchdog_hold = False

    def _on_error(self, error: FrameError, now_ms: int) -> None:
        self.rx_error = True
        if error.seq is None or error.crc is None:
            return  # structural damage: nothing in it can be trusted, nothing is answered
        unsequenced = error.frame_type in _UNSEQUENCED
        if unsequenced or self._judge(error.seq, error.crc) == "new":
            # Refused: the sequence number is not consumed, so the host's retransmission (or
            # its renumbered successor) is judged afresh.
            self._nak(error.seq, _NAK_FOR_ERROR[error.kind], error.crc)

    def _nak(self, seq: int, code: NakCode, crc: int) -> None:
        self._out += encode_board_frame(Nak(seq, code, crc))

    def _judge(self, seq: int, crc: int) -> str | None:
        """Decide on a sequenced frame's number: 'new' (the next one), 'dup' (already consumed),
        or None when it was refused with a NAK (not synced, or a frame lost before it)."""
        if not self.synced:
            self._nak(seq, NakCode.NOT_SYNCED, crc)
            return None
        delta = (seq - self.last_seq) % SEQ_MODULO
        if delta == 1:
            return "new"
        if not seq_after(seq, self.last_seq):
            return "dup"
        self._nak(seq, NakCode.SEQ_GAP, crc)
        return None

    def _on_frame(self, frame: Received, now_ms: int, apply: list[Command]) -> None:
        command = frame.command
        if isinstance(command, IdentifyRequest):
            self._refresh(now_ms)
            self.last_seq = (command.next_seq - 1) % SEQ_MODULO
            self.synced = True
            self.motor_deadline_ms = None  # a new host session: its own clock estimate
            self._out += encode_board_frame(self.identify())
            return
        if isinstance(command, EmergencyStop):
            self._refresh(now_ms)
            self.estop = True
            self._report_asap = True  # the report's e-stop bit is the host's confirmation
            apply.append(command)
            return
        if isinstance(command, SetMotors):
            self._on_motors(command, now_ms, apply)
            return
        verdict = self._judge(frame.seq, frame.crc)
        if verdict is None:
            return
        if verdict == "dup":
            # A retransmission: not applied again, and no proof that the host is still deciding,
            # so it does not feed the watchdog (old repeats must not keep a robot moving).
            self._ack(frame.seq, immediate=isinstance(command, Ping))
            return
        refusal = self._refusal(command)
        if refusal is not None:
            self._nak(frame.seq, refusal, frame.crc)
            return
        self.last_seq = frame.seq
        self._refresh(now_ms)
        if isinstance(command, ConfigureReports):
            self.period_ms = command.period_ms
            self.channels = command.channels
            self._next_report_ms = now_ms
        elif isinstance(command, ConfigureCounters):
            self.counters = command.counters
            self.counting = any(c.channels for c in command.counters)
            self.counts = [0] * COUNTERS
            self._armed = [False] * COUNTERS
        elif isinstance(command, SetWatchdog):
            self.ttl_ms = command.ttl_ms
        elif isinstance(command, Release):
            self.estop = False
            apply.append(command)
        elif not isinstance(command, Ping):
            apply.append(command)
        self._ack(frame.seq, immediate=isinstance(command, Ping))

    def _on_motors(self, command: SetMotors, now_ms: int, apply: list[Command]) -> None:
        """A setpoint: taken only when fresh and newer than the last one taken; never answered
        (the reports show what the motors do)."""
        if not self.synced or (self.estop and not command.stops):
            return
        late = self._stale(command, now_ms)
        if late:
            self.stale = True
        last = self.motor_deadline_ms
        if last is not None and now_ms > self.motor_deadline_until_ms:
            last = self.motor_deadline_ms = None  # passed: whatever is fresh now is newer
        repeat = last is not None and not deadline_after(command.deadline_ms, last)
        # A late setpoint moves nothing, and only a stop is worth taking late (it is never
        # harmful); early or late, one not newer than the last taken (a repeat) is ignored.
        if (late and not command.stops) or repeat:
            return
        self.motor_deadline_ms = command.deadline_ms
        ahead = 0 if late else (command.deadline_ms - now_ms) % DEADLINE_MODULO
        self.motor_deadline_until_ms = now_ms + ahead
        if not late:
            self._refresh(now_ms)
        apply.append(command)

    @staticmethod
    def _stale(command: SetMotors, now_ms: int) -> bool:
        """Past its deadline: now is 1..8191 ms after it (mod 16384)."""
        return deadline_after(now_ms, command.deadline_ms)

    def _refusal(self, command: Command) -> NakCode | None:
        """Board-specific limits that the codec alone cannot know."""
        i = self.info
        if isinstance(command, SetServo):
            if command.port >= i.servos:
                return NakCode.OUT_OF_RANGE
        elif isinstance(command, SetLeds):
            if command.mask >> i.leds:
                return NakCode.OUT_OF_RANGE
        elif isinstance(command, ConfigureReports):
            too_many = len(command.channels) > i.max_report_channels
            absent = any(ch >= i.analog_channels for ch in command.channels)
            too_fast = 0 < command.period_ms < i.min_report_period_ms
            if too_many or absent or too_fast:
                return NakCode.OUT_OF_RANGE
        elif isinstance(command, ConfigureCounters):
            channels = (ch for counter in command.counters for ch in counter.channels)
            if any(ch >= i.analog_channels for ch in channels):
                return NakCode.OUT_OF_RANGE
        return None

    def _ack(self, seq: int, immediate: bool) -> None:
        # With the stream running the ack rides on the next report; a ping is always answered
        # at once because the host times round trips with it.
        if immediate or self.period_ms == 0:
            self._out += encode_board_frame(Ack(seq))

    # --- time ------------------------------------------------------------------------------

    def poll(self, now_ms: int) -> WatchdogTrip | None:
        """Run the watchdog; returns a trip when the motors must stop now."""
        if not self.watchdog_hold and now_ms - self._last_rx_ms >= self.ttl_ms:
            self.watchdog_hold = True
            return WatchdogTrip(now_ms)
        return None

    @property
    def next_report_ms(self) -> int | None:
        """When the next report falls due (board ms), or None while the stream is off. An
        e-stop's answer is due at once (the caller's next pass sends it)."""
        if self._report_asap:
            return self._last_rx_ms
        return self._next_report_ms if self.period_ms > 0 else None

    @property
    def watchdog_deadline_ms(self) -> int | None:
        """When the watchdog fires unless a valid frame arrives first; None while it holds."""
        return None if self.watchdog_hold else self._last_rx_ms + self.ttl_ms

    def next_due_ms(self) -> int | None:
        """The sooner of ``next_report_ms`` and ``watchdog_deadline_ms`` (None: neither): when
        an emulated board's clock must tick it next."""
        due, watchdog = self.next_report_ms, self.watchdog_deadline_ms
        if due is None or (watchdog is not None and watchdog < due):
            return watchdog
        return due

    def report_due(self, now_ms: int) -> bool:
        return self._report_asap or (self.period_ms > 0 and now_ms >= self._next_report_ms)

    def sample(self, analog: Sequence[int]) -> None:
        """Run the edge counters over one set of readings (indexed by channel). The C stub does
        this on every main-loop pass; the emulator every few milliseconds."""
        armed = self._armed
        for i, counter in enumerate(self.counters):
            channels = counter.channels
            if not channels:
                continue
            # Loops, not any()/all() over generators: this runs twice a report.
            if armed[i]:
                on = counter.on
                for ch in channels:
                    if analog[ch] > on:
                        self.counts[i] = (self.counts[i] + 1) % COUNTER_MODULO
                        armed[i] = False
                        break
            else:
                off = counter.off
                for ch in channels:
                    if analog[ch] >= off:
                        break
                else:
                    armed[i] = True

    def report(self, now_ms: int, digital: int, dips: int, analog: list[int]) -> SensorReport:
        """Build the report for ``now_ms`` from all analog readings (indexed by channel), and
        schedule the next one. A late report does not make the next ones come faster; an
        e-stop's answer out of turn leaves the schedule alone."""
        scheduled = self.period_ms > 0 and now_ms >= self._next_report_ms
        self._report_asap = False
        self.sample(analog)
        if scheduled:
            self._next_report_ms = max(self._next_report_ms + self.period_ms, now_ms)
            if self._next_report_ms <= now_ms:
                self._next_report_ms = now_ms + self.period_ms
        message = SensorReport(
            now_ms & 0xFFFF,
            self.last_seq,
            dips & 0x0F,
            self.watchdog_hold,
            self.estop,
            self.rx_error,
            digital & 0xFF,
            tuple([analog[ch] & 0xFF for ch in self.channels]),
            self.stale,
            tuple(self.counts),
        )
        self.rx_error = False
        self.stale = False
        return message

    def send_report(self, now_ms: int, digital: int, dips: int, analog: list[int]) -> None:
        self._out += encode_board_frame(self.report(now_ms, digital, dips, analog))
