"""Jobs: a whole delivery, from the course to the result, on the emulator or a real robot."""

from .drive import DriveResult, StopRequest, drive_plan
from .job import drive_mission, run_direct, run_on_board, run_on_emulator
from .pilots import make_pilot, plans_and_start, plans_for, start_letter
from .progress import ProgressPrinter
from .recording import JobRecorder, decision_fields
from .result import JobResult

__all__ = [
    "DriveResult",
    "JobRecorder",
    "JobResult",
    "ProgressPrinter",
    "StopRequest",
    "decision_fields",
    "drive_mission",
    "drive_plan",
    "make_pilot",
    "plans_and_start",
    "plans_for",
    "run_direct",
    "run_on_board",
    "run_on_emulator",
    "start_letter",
]
