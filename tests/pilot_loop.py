"""Closed loop for the pilot tests: plan -> pilot -> the emulator, in-process and in lockstep,
over the real protocol (the emulator's tiny scripted host, not the link)."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass

from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import Emulator, EventKind, RunResult, Scenario
from aksen_bridge.emulator.scripted import ScriptedHost
from aksen_bridge.pilot import (
    BoardClock,
    Decision,
    Pilot,
    PilotConfig,
    Profile,
    sensors_from_report,
)
from aksen_bridge.planner import plan
from aksen_bridge.protocol import LcdText, SensorReport, SetServo
from aksen_bridge.transport import memory_pipe

__all__ = ["Outcome", "deliver"]


@dataclass
class Outcome:
    decision: Decision
    result: RunResult
    stations: tuple[int, ...]  # what the plan serves
    commands: str

    @property
    def delivered(self) -> list[int]:
        return [e.cell for e in self.result.events if e.kind is EventKind.DELIVERY]

    @property
    def success(self) -> bool:
        return (
            self.decision.failure is None
            and self.decision.finished
            and sorted(self.delivered) == sorted(self.stations)
            and not self.result.collisions
        )

    def explain(self) -> str:
        events = [f"{e.t_ms} {e.kind} {e.cell} {e.detail}" for e in self.result.events]
        return (
            f"failure={self.decision.failure} progress={self.decision.progress} "
            f"delivered={self.delivered} want={sorted(self.stations)} events={events}"
        )


def deliver(
    course: str,
    start: str,
    profile: Profile | str = Profile.SMOOTH,
    *,
    seed: int = 0,
    period_ms: int = 20,
    config: PilotConfig | None = None,
    limit_ms: int = 900_000,
) -> Outcome:
    """One whole job: the scenario's DIP 0 tells the pilot the start, the lamp starts it."""
    template = catalogue.template(course)
    plans = {letter: plan(template.course(letter)) for letter in "AB"}
    scenario = Scenario(course=template.course(start), seed=seed)
    wiring = scenario.wiring
    config = config or PilotConfig(profile=Profile(profile))
    pilot = Pilot(lambda letter: plans[letter].commands, config, wiring=wiring, track=course)
    clock = BoardClock()
    channels = wiring.analog_channels
    last: list[Decision] = []

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int]:
        decision = pilot.step(sensors_from_report(report, channels, clock))
        last[:] = [decision]
        if decision.servo is not None:
            host.queue(SetServo(wiring.claw_servo, decision.servo))
        if decision.lcd is not None:
            for row, text in enumerate(decision.lcd):
                host.queue(LcdText(row, 0, text))
        if decision.finished:
            host.finish()
        return decision.motors

    host_end, board_end = memory_pipe()
    emulator = Emulator(scenario, board_end)
    host = ScriptedHost(host_end, policy, wiring=wiring, period_ms=period_ms, keep_reports=False)

    async def both() -> RunResult:
        result, _ = await asyncio.gather(
            emulator.run(max_ms=limit_ms), host.run(until_ms=limit_ms)
        )
        return result

    result = asyncio.run(both())
    chosen = plans[start]
    return Outcome(last[0], result, chosen.stations, chosen.commands)
