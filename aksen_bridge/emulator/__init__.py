"""The emulator: a Python board that speaks protocol v1, and a world that moves the robot over the
course. See docs/emulator.md.

Typical use (lockstep, in-process)::

    host, emu = emulate_in_memory(Scenario(course=..., seed=1))
    result, _ = await asyncio.gather(emu.run(max_ms=60_000), my_host(host))
    result.deliveries, result.collisions, result.events
"""

from .board import Actuators, Board, PythonBoard, Tick
from .cboard import CBoard, Divergence, UcsimCBoard
from .events import Event, EventKind
from .geometry import CourseGeometry
from .machine import Machine, make_board
from .pictures import render_png, render_svg
from .pty import PtyPort, PtyTransport
from .record import Replay, RunRecorder
from .runner import Emulator, RunResult, emulate_in_memory, emulate_on_pty, wait_until_open
from .scenario import (
    SEED_CELLS,
    BoardReset,
    ByteFaults,
    CablePull,
    Dips,
    FaultPlan,
    Layout,
    NoiseLevels,
    RobotSpec,
    Scenario,
    seed_course,
    start_cell,
)
from .world import World

__all__ = [
    "SEED_CELLS",
    "Actuators",
    "Board",
    "BoardReset",
    "ByteFaults",
    "CBoard",
    "CablePull",
    "CourseGeometry",
    "Dips",
    "Divergence",
    "Emulator",
    "Event",
    "EventKind",
    "FaultPlan",
    "Layout",
    "Machine",
    "NoiseLevels",
    "PtyPort",
    "PtyTransport",
    "PythonBoard",
    "Replay",
    "RobotSpec",
    "RunRecorder",
    "RunResult",
    "Scenario",
    "Tick",
    "UcsimCBoard",
    "World",
    "emulate_in_memory",
    "emulate_on_pty",
    "make_board",
    "render_png",
    "render_svg",
    "seed_course",
    "start_cell",
    "wait_until_open",
]
