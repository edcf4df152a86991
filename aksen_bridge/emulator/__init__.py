"""The emulator: a Python board that speaks the protocol, and a world that moves the robot over
the course. See docs/emulator.md.

Typical use (lockstep, in-process, on the virtual clock)::

    async def both():
        host, emu = emulate_in_memory(Scenario(course=..., seed=1))
        result, _ = await asyncio.gather(emu.run(max_ms=60_000), my_host(host))
        return result

    result = run_virtual(both)
    result.deliveries, result.collisions, result.events, result.audit
"""

from .audit import AppliedSetMotors, Audit
from .emulated_board import Actuators, EmulatedBoard, PythonEmulatedBoard, Tick
from .events import Event, EventKind
from .faultspec import FaultSpecError, parse_faults
from .geometry import CourseGeometry
from .machine import Machine, make_emulated_board
from .pictures import render_png, render_svg
from .record import RecordTarget, Replay, RunRecorder, emulator_header
from .runner import (
    Emulator,
    RunResult,
    emulate_in_memory,
    emulate_on,
    emulate_on_pty,
    wait_until_open,
)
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
from .stub_boards import Divergence, HostBuildEmulatedBoard, UcsimEmulatedBoard
from .vclock import VirtualEventLoop, run_virtual, run_virtual_in_thread
from .world import World

__all__ = [
    "SEED_CELLS",
    "Actuators",
    "AppliedSetMotors",
    "Audit",
    "BoardReset",
    "ByteFaults",
    "CablePull",
    "CourseGeometry",
    "Dips",
    "Divergence",
    "EmulatedBoard",
    "Emulator",
    "Event",
    "EventKind",
    "FaultPlan",
    "FaultSpecError",
    "HostBuildEmulatedBoard",
    "Layout",
    "Machine",
    "NoiseLevels",
    "PythonEmulatedBoard",
    "RecordTarget",
    "Replay",
    "RobotSpec",
    "RunRecorder",
    "RunResult",
    "Scenario",
    "Tick",
    "UcsimEmulatedBoard",
    "VirtualEventLoop",
    "World",
    "emulate_in_memory",
    "emulate_on",
    "emulate_on_pty",
    "emulator_header",
    "make_emulated_board",
    "parse_faults",
    "render_png",
    "render_svg",
    "run_virtual",
    "run_virtual_in_thread",
    "seed_course",
    "start_cell",
    "wait_until_open",
]
