"""A tiny host over HostEnd, for benchmarks, demos and tests: handshake, ConfigureReports, then
one answer per report (extra commands queued by the policy, then SetMotors), as the lockstep
rule wants. It does not retransmit: it is a driver, not the link."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..protocol import (
    DEADLINE_MODULO,
    Ack,
    Command,
    ConfigureReports,
    FrameError,
    HostEnd,
    Identify,
    Nak,
    SensorReport,
    SetMotors,
    encode_host_frame,
)
from ..transport import Transport, TransportClosed
from ..wiring import Wiring

__all__ = ["Policy", "ScriptedHost", "line_follower", "open_loop"]


@dataclass
class ScriptedHost:
    """``policy(host, report)`` returns the (left, right) PWM for this report (None: answer
    nothing); it may call ``host.queue`` to send more commands first. ``t_ms`` is board time,
    unwrapped. A new boot id in an Identify (a reset) makes it handshake and configure again."""

    transport: Transport
    policy: Policy
    wiring: Wiring = field(default_factory=Wiring)
    period_ms: int = 20
    end: HostEnd = field(default_factory=HostEnd)
    t_ms: int = 0
    reports: list[SensorReport] = field(default_factory=list)
    identifies: list[Identify] = field(default_factory=list)
    naks: list[Nak] = field(default_factory=list)
    errors: list[FrameError] = field(default_factory=list)
    keep_reports: bool = True
    busy_s: float = 0.0  # time spent deciding, so a benchmark can tell host cost from the rest
    _queued: list[Command] = field(default_factory=list)
    _last_raw: int | None = None
    _done: bool = False
    _boot_id: int | None = None

    def queue(self, command: Command) -> None:
        self._queued.append(command)

    def finish(self) -> None:
        """End the run after this report: motors off, then close the transport."""
        self._done = True

    def _send(self, command: Command) -> None:
        if not command.SEQUENCED:  # EmergencyStop is unsequenced: no seq byte, unacked
            self.transport.write(encode_host_frame(command, 0))
            return
        self.transport.write(self.end.send(command).frame)

    def _clock(self, raw: int) -> None:
        if self._last_raw is not None:
            self.t_ms += (raw - self._last_raw) % 0x10000
        self._last_raw = raw

    async def run(self, until_ms: int | None = None) -> None:
        try:
            await self._run(until_ms)
        except TransportClosed:
            pass
        finally:
            self.transport.close()

    async def _run(self, until_ms: int | None) -> None:
        self.transport.write(self.end.handshake())
        while True:
            data = await self.transport.read()
            started = time.perf_counter()
            try:
                if self._handle(data, until_ms):
                    return
            finally:
                self.busy_s += time.perf_counter() - started

    def _handle(self, data: bytes, until_ms: int | None) -> bool:
        """Act on received bytes; True when the run is over."""
        for event in self.end.receive_data(data):
            if isinstance(event, Identify):
                self.identifies.append(event)
                if event.boot_id != self._boot_id:
                    # A new boot (the first, or a reset): sync and start the stream again.
                    if self._boot_id is not None:
                        self.transport.write(self.end.handshake())
                    self._boot_id = event.boot_id
                    self._last_raw = None  # board time restarts at 0: carry on from here
                    self._send(ConfigureReports(self.period_ms, self.wiring.analog_channels))
            elif isinstance(event, SensorReport):
                self._clock(event.time_ms)
                self.end.acknowledge(event.ack)
                if self.keep_reports:
                    self.reports.append(event)
                # The report's own board time: the answer is decided now.
                deadline = (event.time_ms + MOTOR_MAX_AGE_MS) % DEADLINE_MODULO
                if self._done or (until_ms is not None and self.t_ms >= until_ms):
                    self._send(SetMotors(0, 0, deadline))
                    return True
                wheels = self.policy(self, event)
                for command in self._queued:
                    self._send(command)
                self._queued.clear()
                if wheels is not None:  # None: stay silent (a hung host, for tests)
                    self._send(SetMotors(*wheels, deadline))
            elif isinstance(event, Ack):
                self.end.acknowledge(event.seq)
            elif isinstance(event, Nak):
                self.naks.append(event)
            elif isinstance(event, FrameError):
                self.errors.append(event)
        return False


MOTOR_MAX_AGE_MS = 100

Policy = Callable[[ScriptedHost, SensorReport], tuple[int, int] | None]


def open_loop(pattern: list[tuple[int, int, int]]) -> Policy:
    """Drive (ms, left, right) steps in turn, repeating the pattern."""
    total = sum(ms for ms, _, _ in pattern)

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        t = host.t_ms % total
        for ms, left, right in pattern:
            if t < ms:
                return left, right
            t -= ms
        return 0, 0

    return policy


def line_follower(
    speed: int = 6, steer: int = 3, stop_at_crossing: bool = True, ignore_ms: int = 400
) -> Policy:
    """Bang-bang follower of the seed: middle black = straight, left black = steer left, right
    black = steer right; stops at the first crossing seen after ``ignore_ms``."""

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int] | None:
        w = host.wiring
        channels = w.analog_channels
        value = dict(zip(channels, report.analog, strict=True))
        black = w.is_black
        if (
            stop_at_crossing
            and host.t_ms >= ignore_ms
            and (black(value[w.cross_left]) or black(value[w.cross_right]))
        ):
            host.finish()
            return 0, 0
        if black(value[w.line_left]) and not black(value[w.line_right]):
            return steer, speed
        if black(value[w.line_right]) and not black(value[w.line_left]):
            return speed, steer
        return speed, speed

    return policy
