"""Test doubles shipped with the package, as aiohttp ships ``test_utils`` and python-can its
virtual bus: boards, fault injectors and harnesses for tests of this project and of code built
on it. Nothing in the product imports this package (tests/test_layering.py checks it).

- ``BoardDouble``, ``PtyBoardDouble``: the Python BoardEnd in real time on a transport or a pty,
  with ``FrameFaults`` placed by hand (frames dropped, a mute board, a version lie).
- ``FakeClockSim``: HostEnd against BoardEnd over a simulated serial line on a fake clock, the
  line damaged by the emulator's seeded ``ByteFaultInjector``.
- ``drive``, ``quiet``, ``place``, ``EmulatorThread``, ``read_messages``: emulator runs;
  ``place_row_over`` and ``set_lamp`` set the scene for ``calibrate``.
- ``Talk``, ``SideChannel``, ``python_steps``, ``c_steps``: talking to the C stub's builds.
"""

from .board_double import BoardDouble, PtyBoardDouble
from .emulator_runs import (
    EmulatorThread,
    drive,
    place,
    place_row_over,
    quiet,
    read_messages,
    set_lamp,
)
from .fake_clock import FakeClockBoard, FakeClockSim, Line, acked, connected
from .faults import FrameFaults, patch_version
from .stub_talk import (
    BOOT_ID,
    FAR_DEADLINE,
    SENSORS,
    SideChannel,
    Talk,
    c_steps,
    events_for,
    host_frame,
    is_ack,
    is_nak,
    motors,
    python_steps,
    wait_event,
    wire_crc,
)

__all__ = [
    "BOOT_ID",
    "FAR_DEADLINE",
    "SENSORS",
    "BoardDouble",
    "EmulatorThread",
    "FakeClockBoard",
    "FakeClockSim",
    "FrameFaults",
    "Line",
    "PtyBoardDouble",
    "SideChannel",
    "Talk",
    "acked",
    "c_steps",
    "connected",
    "drive",
    "events_for",
    "host_frame",
    "is_ack",
    "is_nak",
    "motors",
    "patch_version",
    "place",
    "place_row_over",
    "python_steps",
    "quiet",
    "read_messages",
    "set_lamp",
    "wait_event",
    "wire_crc",
]
