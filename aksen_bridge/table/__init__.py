"""Tools for the table where a team meets its real robot: ``check`` (is the board there, and
healthy?), ``calibrate`` (the sensors' thresholds measured, the wheels' directions confirmed,
written into a configuration file) and ``drive`` (by hand, from the terminal). They talk to a
serial port directly and say what they found in words a student can act on."""

from ._prompt import Aborted, LineReader, run_guarded
from ._session import TableError
from .calibrate import CalibrationSettings, calibrate
from .check import CheckReport, PortProblem, check_board, open_port, probe
from .drive import DriveSettings, drive_by_hand

__all__ = [
    "Aborted",
    "CalibrationSettings",
    "CheckReport",
    "DriveSettings",
    "LineReader",
    "PortProblem",
    "TableError",
    "calibrate",
    "check_board",
    "drive_by_hand",
    "open_port",
    "probe",
    "run_guarded",
]
