"""The plan checker: runs a command string on the grid, sharing no code with the planner.

The discrete semantics (docs/planner.md, "Command semantics"): the robot stands on a cell with a
heading. ``F`` moves one cell ahead; ``L``/``R`` turn a quarter left/right, then move one cell;
``W`` reverses the heading and moves one cell, driven backward, so it must land on a free
crossing; ``G`` toggles the claw. A station is a dead end: the only moves out are ``G`` and
``W``. A station is entered only heading out of the course over its border (its line ends at a
wall there). ``W`` may not follow ``W``. ``G`` drops the pizza on a station (claw closed to
open) and takes the next one on the depot (open to closed); anywhere else it is an error.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ..courses.model import Course

__all__ = ["CheckResult", "check_plan"]

_NAMES = ("north", "east", "south", "west")
_TURN = {"F": 0, "R": 1, "W": 2, "L": 3}


@dataclass(frozen=True, slots=True)
class CheckResult:
    """The outcome: ``ok`` when every target is served once and the run ends on the depot."""

    ok: bool
    error: str | None
    served: tuple[int, ...]
    cell: int
    heading: str
    trace: tuple[tuple[int, str], ...]  # cell and heading after each command


def _ahead(course: Course, cell: int, heading: int) -> int | None:
    row, col = divmod(cell, course.columns)
    row += (-1, 0, 1, 0)[heading]
    col += (0, 1, 0, -1)[heading]
    if 0 <= row < course.rows and 0 <= col < course.columns:
        return row * course.columns + col
    return None


def check_plan(course: Course, commands: str, targets: Iterable[int] | None = None) -> CheckResult:
    """Run ``commands`` from the course's start, facing north, with a pizza in the claw."""
    wanted = set(course.targets if targets is None else targets)
    cell, heading, carrying = course.start, 0, True
    served: list[int] = []
    trace: list[tuple[int, str]] = []

    def result(error: str | None) -> CheckResult:
        return CheckResult(error is None, error, tuple(served), cell, _NAMES[heading], tuple(trace))

    previous = ""
    for index, command in enumerate(commands):
        where = f"command {index} ({command!r}) at cell {cell}"
        here = course.cells[cell]
        if command == "G":
            if here == "F" and carrying:
                if cell not in wanted:
                    return result(f"{where}: delivers to station {cell}, which is not a target")
                if cell in served:
                    return result(f"{where}: delivers to station {cell} a second time")
                served.append(cell)
                carrying = False
            elif cell == course.start and not carrying:
                carrying = True
            else:
                return result(f"{where}: G with the claw {'full' if carrying else 'empty'}")
        elif command in _TURN:
            if command == "W" and previous == "W":
                return result(f"{where}: W cannot follow W")
            if here == "F" and command != "W":
                return result(f"{where}: a station is a dead end, only W leaves it")
            heading = (heading + _TURN[command]) % 4
            target = _ahead(course, cell, heading)
            if target is None:
                return result(f"{where}: drives off the course")
            if course.cells[target] == "x":
                return result(f"{where}: drives onto blocked cell {target}")
            if command == "W" and course.cells[target] != ".":
                return result(f"{where}: backs into station {target}; W must end on a crossing")
            side = course.station_side(target)
            if course.cells[target] == "F" and _NAMES[heading] != side:
                return result(
                    f"{where}: enters station {target} heading {_NAMES[heading]}; its line runs "
                    f"{side} to the wall, so it is entered heading {side}"
                )
            cell = target
        else:
            return result(f"{where}: unknown command")
        trace.append((cell, _NAMES[heading]))
        previous = command
    missing = sorted(wanted - set(served))
    if missing:
        return result(f"stations not served: {', '.join(map(str, missing))}")
    if cell != course.start:
        return result(f"ends on cell {cell}, not on the depot {course.start}")
    return result(None)
