"""``aksen-bridge check --port DEV``: is a board there, is it this firmware, is it healthy?

It opens the port (telling apart: no such port, no permission, in use by another program),
asks for Identify (telling apart: nothing answers, bytes but no valid frame, another protocol
version), then for a few seconds streams reports and pings the board, printing the sensors as
the wiring names them, and ends with one line: the verdict. The motors are never set.
"""

from __future__ import annotations

import errno
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import serial

from ..protocol import (
    PROTOCOL_VERSION,
    Ack,
    BoardMessage,
    Command,
    ConfigureReports,
    Direction,
    FrameDecoder,
    Identify,
    IdentifyRequest,
    Nak,
    Ping,
    SensorReport,
    encode_board_frame,
    encode_host_frame,
)
from ..wiring import Wiring
from ._session import readings_line

__all__ = ["CheckReport", "PortProblem", "check_board", "open_port", "probe"]

_PROBE_S = 1.5  # how long Identify is asked for before "nothing answers"
_ASK_EVERY_S = 0.25
_PING_EVERY_S = 0.2
_SENSORS_EVERY_S = 1.0
_HEALTHY_RATE = 0.8  # of the reports the period and the wire allow
_HEALTHY_RTT_MS = 100.0


class PortProblem(Exception):
    """The port cannot be used (missing, no permission, in use): one line saying what to do."""


@dataclass
class CheckReport:
    """What the check found; ``verdict`` is the one line it ends with."""

    port: str
    verdict: str
    healthy: bool
    identify: Identify | None = None
    received_bytes: int = 0
    bad_frames: int = 0
    reports: int = 0
    seconds: float = 0.0
    expected_rate: float = 0.0
    rtt_ms: list[float] = field(default_factory=list)
    last_report: SensorReport | None = None


def _holders(path: str) -> list[str]:
    """Other processes that have ``path`` open, as "pid N (name)" (Linux /proc; best effort)."""
    try:
        target = os.path.realpath(path)
    except OSError:
        return []
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        if entry.name == str(os.getpid()):
            continue
        try:
            fds = list((entry / "fd").iterdir())
            name = (entry / "comm").read_text(encoding="ascii", errors="replace").strip()
        except OSError:
            continue
        for fd in fds:
            try:
                if os.readlink(fd) == target:
                    found.append(f"pid {entry.name} ({name})")
                    break
            except OSError:
                continue
    return found


def open_port(path: str, baud: int) -> serial.Serial:
    """The port, opened exclusively, or PortProblem saying why not and what to do."""
    try:
        return serial.serial_for_url(path, baudrate=baud, timeout=0, exclusive=True)
    except serial.SerialException as exc:
        code = exc.errno
        if code in (errno.EACCES, errno.EPERM):
            raise PortProblem(
                f"no permission to open {path}: add yourself to the 'dialout' group "
                "(sudo usermod -aG dialout $USER), then log out and in again"
            ) from None
        if code == errno.ENOENT:
            raise PortProblem(
                f"cannot open {path}: it does not exist: is the USB-serial adapter plugged in? "
                "(ls /dev/ttyUSB* /dev/ttyACM*)"
            ) from None
        if code in (errno.EBUSY, errno.EAGAIN) or "lock" in str(exc):
            who = ", ".join(_holders(path)) or "another program"
            raise PortProblem(
                f"{path} is in use by {who}: close it (a loader, a serial monitor, "
                "another aksen-bridge) and try again"
            ) from None
        raise PortProblem(f"cannot open {path}: {' '.join(str(exc).split())}") from None
    except ValueError as exc:  # a pyserial URL it does not know, a bad baud rate
        raise PortProblem(f"cannot open {path}: {exc}") from None


class _Conversation:
    """Frames to the board in sequence, messages from it, and every byte counted."""

    def __init__(self, port: serial.Serial) -> None:
        self.port = port
        self.decoder = FrameDecoder(Direction.BOARD_TO_HOST)
        self.received = 0
        self._errors_before_sync: int | None = None  # damage seen before the first good frame
        self.next_seq = 1

    def send(self, command: Command) -> int:
        """Send ``command`` (sequenced commands get the next seq); returns the seq used."""
        if not command.SEQUENCED:
            self.port.write(encode_host_frame(command, 0))
            return 0
        seq = self.next_seq
        self.next_seq = seq % 255 + 1
        self.port.write(encode_host_frame(command, seq))
        return seq

    def read(self, timeout: float) -> list[BoardMessage]:
        """The messages that arrive within ``timeout`` seconds (all of them, waiting the
        whole time: the caller's loop decides when it is done)."""
        deadline = time.monotonic() + timeout
        messages: list[BoardMessage] = []
        while True:
            self.port.timeout = max(0.0, min(0.02, deadline - time.monotonic()))
            data = self.port.read(4096)
            if data:
                self.received += len(data)
                for event in self.decoder.feed(data):
                    if isinstance(event, BoardMessage):
                        messages.append(event)
                        if self._errors_before_sync is None:
                            self._errors_before_sync = sum(self.decoder.errors.values())
            if time.monotonic() >= deadline:
                return messages

    @property
    def bad_frames(self) -> int:
        """Damaged frames after the first good one: a port opened while the board was
        mid-frame sees that frame's tail as damage, which says nothing about the line."""
        total = sum(self.decoder.errors.values())
        return total - (self._errors_before_sync or 0)


def probe(path: str, baud: int) -> Identify:
    """The board's Identify, asked for once as ``check`` does; PortProblem when the port cannot
    be opened, nothing answers, or what answers is not this firmware (``run --port`` asks
    first, so that a wrong port is one line, not a link retrying)."""
    port = open_port(path, baud)
    try:
        talk = _Conversation(port)
        info = _identify(talk)
    finally:
        port.close()
    if info is None:
        raise PortProblem(_silence(path, baud, talk.received))
    if info.protocol_version != PROTOCOL_VERSION:
        raise PortProblem(_other_version(info))
    return info


def _silence(path: str, baud: int, received: int) -> str:
    if received == 0:
        return (
            f"nothing answers on {path} within {_PROBE_S} s: is the board powered, "
            "flashed with the stub (docs/firmware.md) and the cable in?"
        )
    return (
        f"bytes arrive on {path} but no valid frame ({received} bytes in {_PROBE_S} s): "
        f"the wrong baud rate (this host: {baud}) or not this firmware"
    )


def _other_version(info: Identify) -> str:
    return (
        f"the board speaks protocol v{info.protocol_version}, this host v{PROTOCOL_VERSION}: "
        "flash firmware_stub/ of this checkout"
    )


def _identify(talk: _Conversation) -> Identify | None:
    """Ask for Identify until one comes or the probe time is over."""
    deadline = time.monotonic() + _PROBE_S
    while time.monotonic() < deadline:
        talk.send(IdentifyRequest(PROTOCOL_VERSION, talk.next_seq))
        for message in talk.read(_ASK_EVERY_S):
            if isinstance(message, Identify):
                return message
    return None


def _limits(info: Identify) -> str:
    return (
        f"{info.analog_channels} analog, {info.digital_inputs} digital, {info.dip_switches} DIP, "
        f"{info.motors} motors, {info.servos} servos, {info.leds} LEDs; watchdog "
        f"{info.watchdog_ttl_ms} ms; reports every >= {info.min_report_period_ms} ms with "
        f"<= {info.max_report_channels} channels; receive window {info.rx_window} bytes"
    )


def sensor_line(wiring: Wiring, channels: tuple[int, ...], report: SensorReport) -> str:
    """The report's readings under the wiring's names (# = black by its threshold)."""
    holds = ("  WATCHDOG HOLD" if report.watchdog_hold else "") + (
        "  E-STOP HOLD" if report.estop_hold else ""
    )
    value = dict(zip(channels, report.analog, strict=True))
    return readings_line(wiring, value, report.digital, report.dips, holds)


def _wire_rate(channels: tuple[int, ...], baud: int) -> float:
    """Reports per second the wire carries at most (8N1: ten bits a byte)."""
    sample = SensorReport(0, 0, 0, False, False, False, 0, tuple(1 for _ in channels))
    return baud / 10 / len(encode_board_frame(sample))


def check_board(
    path: str,
    *,
    baud: int = 9600,
    wiring: Wiring | None = None,
    seconds: float = 3.0,
    period_ms: int = 20,
    out: Callable[[str], None] | None = None,
) -> CheckReport:
    """Run the check on ``path``; ``out`` gets each line as it is found (default: print).
    Raises PortProblem when the port cannot be opened."""
    setup = _Setup(path, baud, wiring or Wiring(), seconds, period_ms, out or print)
    port = open_port(path, baud)
    try:
        return _check(_Conversation(port), setup)
    finally:
        port.close()


@dataclass(frozen=True, slots=True)
class _Setup:
    path: str
    baud: int
    wiring: Wiring
    seconds: float
    period_ms: int
    say: Callable[[str], None]


def _check(talk: _Conversation, setup: _Setup) -> CheckReport:
    path, baud, say = setup.path, setup.baud, setup.say
    say(f"port      {path} at {baud} baud")
    info = _identify(talk)
    if info is None:
        verdict = _silence(path, baud, talk.received)
        return CheckReport(path, verdict, False, None, talk.received, talk.bad_frames)
    say(
        f"board     firmware {info.firmware_major}.{info.firmware_minor}, protocol "
        f"v{info.protocol_version}, boot id 0x{info.boot_id:04x}"
    )
    if info.protocol_version != PROTOCOL_VERSION:
        verdict = _other_version(info)
        return CheckReport(path, verdict, False, info, talk.received, talk.bad_frames)
    say(f"limits    {_limits(info)}")
    return _measure(talk, setup, info)


def _measure(talk: _Conversation, setup: _Setup, info: Identify) -> CheckReport:
    wiring, say = setup.wiring, setup.say
    channels = tuple(c for c in wiring.analog_channels if c < info.analog_channels)
    channels = channels[: info.max_report_channels]
    period = max(setup.period_ms, info.min_report_period_ms)
    report = CheckReport(setup.path, "", False, info)
    report.expected_rate = min(1000 / period, _wire_rate(channels, setup.baud))
    refused: list[str] = []
    pings: dict[int, float] = {}
    talk.send(ConfigureReports(period, channels))
    started = last_ping = last_line = time.monotonic()
    first: SensorReport | None = None
    while time.monotonic() - started < setup.seconds:
        now = time.monotonic()
        if now - last_ping >= _PING_EVERY_S:
            pings[talk.send(Ping())] = now
            last_ping = now
        for message in talk.read(0.02):
            arrived = time.monotonic()
            if isinstance(message, SensorReport):
                first = first or message
                report.reports += 1
                report.last_report = message
            elif isinstance(message, Ack):
                for seq in [s for s in pings if _acked(s, message.seq)]:
                    report.rtt_ms.append((arrived - pings.pop(seq)) * 1000.0)
            elif isinstance(message, Nak):
                refused.append(f"seq {message.seq} code {message.code}")
            elif isinstance(message, Identify) and message.boot_id != info.boot_id:
                refused.append(f"the board reset (boot id 0x{message.boot_id:04x})")
        if report.last_report is not None and time.monotonic() - last_line >= _SENSORS_EVERY_S:
            say(f"sensors   {sensor_line(wiring, channels, report.last_report)}")
            last_line = time.monotonic()
    talk.send(ConfigureReports(0, ()))
    talk.read(0.1)
    if first is not None and report.last_report is not None:
        span_ms = (report.last_report.time_ms - first.time_ms) % 65536
        report.seconds = span_ms / 1000.0
    report.received_bytes, report.bad_frames = talk.received, talk.bad_frames
    report.verdict, report.healthy = _verdict(report, period, refused)
    return report


def _acked(seq: int, ack: int) -> bool:
    """``ack`` covers ``seq`` (sequence numbers 1..255 wrap; an Ack covers the 127 before it)."""
    return 0 <= (ack - seq) % 255 < 127


def _verdict(report: CheckReport, period: int, problems: list[str]) -> tuple[str, bool]:
    # Reports per second of board time, from the first to the last: n - 1 periods.
    rate = (report.reports - 1) / report.seconds if report.seconds > 0 else 0.0
    rtt = statistics.median(report.rtt_ms) if report.rtt_ms else None
    figures = (
        f"{rate:.1f} reports/s of {report.expected_rate:.1f} (every {period} ms), round trip "
        + (f"{rtt:.0f} ms" if rtt is not None else "not measured")
        + f", {report.bad_frames} bad frames"
    )
    if report.reports == 0:
        problems.append("no reports came")
    elif rate < _HEALTHY_RATE * report.expected_rate:
        problems.append(f"too few reports ({rate:.1f}/s)")
    if rtt is None:
        problems.append("no Ping was answered")
    elif rtt > _HEALTHY_RTT_MS:
        problems.append(f"slow round trip ({rtt:.0f} ms)")
    if report.bad_frames:
        problems.append(f"{report.bad_frames} damaged frames (a loose cable, noise, baud)")
    if problems:
        return f"NOT healthy: {'; '.join(problems)} ({figures})", False
    return f"healthy: {figures}", True
