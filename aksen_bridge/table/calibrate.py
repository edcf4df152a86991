"""``aksen-bridge calibrate --port DEV``: the sensors' thresholds measured, not guessed.

Guided, one step at a time, each confirmed by Enter: the line and crossing sensors over white,
then over black (the black threshold midway, and the margin: the seed's robot lost the track on
a fixed 140); the light sensor with the start lamp off, then on (its threshold, and which way
the lamp moves the reading); then each wheel forward for a moment, confirmed y/n (when each
pulse turned the other wheel, the file swaps the motor ports). The values are written into the
``[wiring]`` section of the configuration file that ``run``, ``serve`` and ``check`` read with
``--config``.

The motors only turn in the direction check: each pulse is refreshed every 100 ms with the
board's watchdog at a short TTL, so the wheel stops within it even if this host dies, and the
session stops both motors on every way out.
"""

from __future__ import annotations

import asyncio
import datetime
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..config import RobotConfig
from ..link import Report
from ._config_file import write_wiring
from ._session import TableSession, open_session
from ._thresholds import LampProposal, LineProposal, NoThreshold, Spread, propose_lamp, propose_line

__all__ = ["CalibrationSettings", "calibrate"]

PULSE_TTL_MS = 250  # the board's watchdog during the session: a pulse outlives a dead host by this
_REFRESH_S = 0.1


Ask = Callable[[str], Awaitable[str]]


@dataclass(frozen=True)
class CalibrationSettings:
    config_path: Path
    samples: int = 25  # reports per step: half a second at the default 20 ms period
    motors: bool = True  # the direction check (needs someone to answer y/n)
    pulse_s: float = 0.6
    pulse_speed: int = 5


@dataclass
class _Found:
    line: LineProposal | None = None
    lamp: LampProposal | None = None
    wheels: dict[str, str] = field(default_factory=dict)  # wheel -> FORWARD, OTHER or NOT

    @property
    def swapped(self) -> bool:
        """Each pulse turned the other wheel forward: the motor plugs sit the other way round
        from what the wiring says, which the wiring can take instead of the plugs."""
        return len(self.wheels) == 2 and set(self.wheels.values()) == {OTHER}


FORWARD, OTHER, NOT = "forward", "the other wheel turned", "not confirmed"


class _Refused(Exception):
    """A step could not be calibrated and the person gave up (or nobody is there to retry)."""


async def calibrate(
    path: str,
    config: RobotConfig,
    settings: CalibrationSettings,
    ask: Ask | None,
    say: Callable[[str], None],
) -> int:
    """The whole calibration on the board at ``path``; ``ask`` None answers every Enter at
    once and skips the direction check (``--yes``). Returns the exit status: 0 written and
    every wheel confirmed, 1 refused (nothing written) or a wheel not confirmed."""
    async with open_session(path, config, watchdog_ms=PULSE_TTL_MS) as session:
        info = session.board.identify
        say(
            f"board     firmware {info.firmware_major}.{info.firmware_minor}, boot id "
            f"0x{info.boot_id:04x}; {settings.samples} reports per step"
        )
        steps = _Steps(session, settings, ask, say)
        try:
            found = await steps.run()
        except _Refused as exc:
            say(f"refused   {exc}; nothing written")
            return 1
    changes = _changes(found, config)
    written = write_wiring(settings.config_path, changes, _notes(found, info.boot_id))
    w = written.wiring
    ports = f", motor_left = {w.motor_left}, motor_right = {w.motor_right}" * found.swapped
    say(
        f"wrote     {settings.config_path}: [wiring] black_threshold = {w.black_threshold}, "
        f"counter_hysteresis = {w.counter_hysteresis}, light_threshold = {w.light_threshold}, "
        f"lamp_reads_low = {str(w.lamp_reads_low).lower()}{ports}"
    )
    if found.swapped:
        say(
            "motors    each pulse turned the other wheel: the wiring now swaps the motor "
            "ports (the plugs can stay); run calibrate again to see each wheel turn as named"
        )
    say(f"use it    aksen-bridge run --port {path} --config {settings.config_path} --start A")
    if found.swapped:
        return 0
    failed = [wheel for wheel, answer in found.wheels.items() if answer != FORWARD]
    for wheel in failed:
        say(f"motors    the {wheel} wheel did not turn forward: {_wheel_advice(config, wheel)}")
    return 1 if failed else 0


def _wheel_advice(config: RobotConfig, wheel: str) -> str:
    port = config.wiring.motor_left if wheel == "left" else config.wiring.motor_right
    flag = "AKSEN_FORWARD_LEFT" if port == 0 else "AKSEN_FORWARD_RIGHT"
    return (
        "if the other wheel turned at one pulse only, look for a loose plug; if it turned "
        f"backward, turn its plug around on motor port {port} (or build the stub with "
        f"AKSEN_DEFS=-D{flag}=1 and flash it again, docs/firmware.md); if nothing moved, check "
        "the battery and the plug. Then run calibrate again"
    )


def _changes(found: _Found, config: RobotConfig) -> dict[str, object]:
    changes: dict[str, object] = {}
    if found.swapped:
        changes["motor_left"] = config.wiring.motor_right
        changes["motor_right"] = config.wiring.motor_left
    if found.line is not None:
        changes["black_threshold"] = found.line.black_threshold
        changes["counter_hysteresis"] = found.line.counter_hysteresis
    if found.lamp is not None:
        changes["light_threshold"] = found.lamp.light_threshold
        changes["lamp_reads_low"] = found.lamp.lamp_reads_low
    return changes


def _notes(found: _Found, boot_id: int) -> list[str]:
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    notes = [
        f"Calibrated by aksen-bridge calibrate on {when} (board boot id 0x{boot_id:04x}).",
        "Running calibrate again rewrites this file; its other settings are kept.",
    ]
    if found.line is not None:
        line = found.line
        notes.append(f"white: {', '.join(map(str, line.white))}")
        notes.append(f"black: {', '.join(map(str, line.black))}")
        notes.append(f"black threshold {line.black_threshold}, margin {line.margin} counts")
    if found.lamp is not None:
        lamp = found.lamp
        notes.append(f"{lamp.off}, {lamp.on}: threshold {lamp.light_threshold}, margin "
                     f"{lamp.margin} counts")  # fmt: skip
    for wheel, answer in found.wheels.items():
        notes.append(f"{wheel} wheel pulse: {'confirmed forward' if answer == FORWARD else answer}")
    return notes


class _Steps:
    def __init__(
        self,
        session: TableSession,
        settings: CalibrationSettings,
        ask: Ask | None,
        say: Callable[[str], None],
    ) -> None:
        self.session = session
        self.settings = settings
        self.ask = ask
        self.say = say
        w = session.wiring
        self.line_sensors = {
            "line left": w.line_left, "line middle": w.line_middle, "line right": w.line_right,
            "cross left": w.cross_left, "cross right": w.cross_right,
        }  # fmt: skip

    async def run(self) -> _Found:
        found = _Found()
        found.line = await self._line()
        found.lamp = await self._lamp()
        if self.settings.motors and self.ask is not None:
            for wheel in ("left", "right"):
                found.wheels[wheel] = await self._wheel(wheel)
        else:
            self.say("motors    direction check skipped (nobody to confirm it)")
        return found

    async def _enter(self, what: str) -> None:
        if self.ask is None:
            self.say(f"step      {what}")
            return
        answer = await self.ask(f"step      {what}, then press Enter (q: give up)")
        if answer.lower() == "q":
            raise _Refused("given up")

    async def _sample(self, channels: dict[str, int]) -> dict[str, list[int]]:
        reports: list[Report] = await self.session.sample(self.settings.samples, 5.0)
        values = {name: [r.analog[ch] for r in reports] for name, ch in channels.items()}
        spreads = "  ".join(str(Spread.of(name, v)) for name, v in values.items())
        self.say(f"sampled   {spreads}")
        return values

    async def _again(self, refusal: NoThreshold) -> None:
        self.say(f"refused   {refusal}")
        if self.ask is None:
            raise _Refused("the samples overlap")
        answer = await self.ask("again?    Enter: sample both again, q: give up")
        if answer.lower() == "q":
            raise _Refused("given up")

    async def _line(self) -> LineProposal:
        was = self.session.wiring.black_threshold
        while True:
            await self._enter("WHITE: put the robot on the white floor, all five line and "
                              "crossing sensors away from the tape")  # fmt: skip
            white = await self._sample(self.line_sensors)
            await self._enter("BLACK: turn the robot so its sensor row lies along a line of "
                              "tape, all five sensors on the tape")  # fmt: skip
            black = await self._sample(self.line_sensors)
            try:
                line = propose_line(white, black)
            except NoThreshold as exc:
                await self._again(exc)
                continue
            self.say(
                f"line      black threshold {line.black_threshold} (was {was}), margin "
                f"{line.margin} counts; the edge counters re-arm {line.counter_hysteresis} "
                "below it" + (" -- a SMALL margin: check the sensors' height" * line.small)
            )
            return line

    async def _lamp(self) -> LampProposal:
        light = {"light": self.session.wiring.light}
        was = self.session.wiring.light_threshold
        while True:
            await self._enter("LAMP OFF: put the robot at the start, the start lamp off")
            off = (await self._sample(light))["light"]
            await self._enter("LAMP ON: switch the start lamp on")
            on = (await self._sample(light))["light"]
            try:
                lamp = propose_lamp(off, on)
            except NoThreshold as exc:
                await self._again(exc)
                continue
            side = "below" if lamp.lamp_reads_low else "above"
            self.say(
                f"lamp      light threshold {lamp.light_threshold} (was {was}): the lamp is on "
                f"{side} it; margin {lamp.margin} counts"
                + (" -- a SMALL margin: shade the sensor from the room" * lamp.small)
            )
            return lamp

    async def _wheel(self, wheel: str) -> str:
        s = self.settings
        await self._enter(
            f"MOTOR {wheel.upper()}: give the robot room (or lift it); on Enter the {wheel} "
            f"wheel turns forward for {s.pulse_s:g} s"
        )
        wheels = (s.pulse_speed, 0) if wheel == "left" else (0, s.pulse_speed)
        try:
            end = asyncio.get_running_loop().time() + s.pulse_s
            while asyncio.get_running_loop().time() < end:
                self.session.drive(*wheels)
                await asyncio.sleep(_REFRESH_S)
        finally:
            await self.session.stop()
        if await self._yes(f"confirm   did the {wheel} wheel turn forward? [y/n]"):
            return FORWARD
        other = "right" if wheel == "left" else "left"
        if await self._yes(f"confirm   did the {other} wheel turn forward instead? [y/n]"):
            return OTHER
        return NOT

    async def _yes(self, question: str) -> bool:
        assert self.ask is not None
        while True:
            answer = (await self.ask(question)).lower()
            if answer in ("y", "yes", "n", "no"):
                return answer.startswith("y")
