"""The emulator's side of the run record (the format: aksen_bridge/record), and ``Replay``,
an emulator's record read back with its scenario.

The emulator writes, besides the header's ``scenario`` (the Scenario as JSON):
- ``frame``: ``t`` (world ms when its last byte arrived), ``board_ms``, ``dir`` (``to_board`` or
  ``to_host``: the bytes as the receiver got them, faults included), ``hex``;
- ``state``: ``t``, ``board_ms``, the world's state (World.state) and the board's actuators, at
  every report the board sends;
- ``event``: ``t`` and an Event;
- ``end``: ``t`` and the run's summary.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..record import RECORD_VERSION, RecordWriter, RunRecord
from .emulated_board import Actuators
from .events import Event, EventKind
from .scenario import Scenario

__all__ = ["RECORD_VERSION", "RecordTarget", "Replay", "RunRecorder", "emulator_header"]

# A file of the emulator's own, or a record a job opened and shares.
RecordTarget = str | Path | RecordWriter


def emulator_header(scenario: Scenario) -> dict[str, Any]:
    """The header fields of a record with this emulator behind it."""
    return {"source": "emulator", "scenario": scenario.model_dump(mode="json")}


class RunRecorder:
    """Writes the emulator's lines into a record: a file of its own (``target`` a path), or one
    a job opened and shares (a RecordWriter whose header already holds the scenario; the job
    closes it after its own last line)."""

    def __init__(self, target: RecordTarget, scenario: Scenario) -> None:
        self._owned = not isinstance(target, RecordWriter)
        self.writer = (
            target if isinstance(target, RecordWriter)
            else RecordWriter(target, emulator_header(scenario))
        )  # fmt: skip
        self.path = self.writer.path

    def bytes(self, direction: str, t_ms: int, board_ms: int, data: bytes) -> None:
        self.writer.bytes(direction, t_ms, data, board_ms)

    def state(self, t_ms: int, board_ms: int, world: dict[str, Any], act: Actuators) -> None:
        self.writer.write("state", t_ms, {
            "board_ms": board_ms, **world, "motors": list(act.motors),
            "servos": list(act.servos), "leds": act.leds, "lcd": list(act.lcd),
        })  # fmt: skip

    def event(self, event: Event) -> None:
        self.writer.write("event", event.t_ms, event.to_json())

    def close(self, t_ms: int, summary: dict[str, Any]) -> None:
        self.writer.write("end", t_ms, {"summary": summary})
        if self._owned:
            self.writer.close()


class Replay(RunRecord):
    """An emulator's run record read back: its scenario, and its lines by type."""

    def __init__(self, path: str | Path) -> None:
        super().__init__(path)
        if "scenario" not in self.header:
            raise ValueError(f"{self.path} holds no emulator scenario (a real robot's record)")
        self.scenario = Scenario.model_validate(self.header["scenario"])

    def states(self) -> Iterator[dict[str, Any]]:
        return self.of("state")

    def frames(self) -> Iterator[dict[str, Any]]:
        return self.of("frame")

    def events(self) -> Iterator[dict[str, Any]]:
        return self.of("event")

    def event_objects(self) -> list[Event]:
        """The events as Event objects (for pictures of a recorded run)."""
        fields = ("t_ms", "cell", "x", "y", "detail")
        return [
            Event(EventKind(r["kind"]), *(r[f] for f in fields))
            for r in self.events()
            if "by" not in r  # the world's events, not the host's (a job's record has both)
        ]

    def trajectory(self) -> list[tuple[int, float, float]]:
        return [(s["t"], s["x"], s["y"]) for s in self.states()]
