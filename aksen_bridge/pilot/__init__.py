"""The pilot: the seed's driving behaviour on the host, as pure logic.

Each control cycle the caller turns a sensor report into a ``Sensors`` snapshot (board time
unwrapped by the link), calls ``Pilot.step`` and sends what the ``Decision`` says:
motors every cycle, the servo and the LCD when they are given. Nothing here does I/O or reads a
clock; docs/pilot.md describes the behaviour, the profiles and the configuration.
"""

from ._bound import SERVO_DEG_PER_S, Kinematics, MissionBound, command_shares, mission_bound
from ._commands import COMMANDS, CommandError
from ._pilot import Pilot, PlanSource
from ._types import Decision, Phase, Progress, Sensors
from ._view import COUNTER_CROSSING, COUNTER_MIDDLE, edge_counters
from .config import BRISK, LossyConfig, PilotConfig, Profile, SmoothConfig

__all__ = [
    "BRISK",
    "COMMANDS",
    "COUNTER_CROSSING",
    "COUNTER_MIDDLE",
    "SERVO_DEG_PER_S",
    "CommandError",
    "Decision",
    "Kinematics",
    "LossyConfig",
    "MissionBound",
    "Phase",
    "Pilot",
    "PilotConfig",
    "PlanSource",
    "Profile",
    "Progress",
    "Sensors",
    "SmoothConfig",
    "command_shares",
    "edge_counters",
    "mission_bound",
]
