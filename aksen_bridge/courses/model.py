"""The course: a grid of crossings, each free (``.``), blocked (``x``) or a station (``F``)."""

from __future__ import annotations

import re
from typing import Any, Self

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = ["BLOCKED", "FREE", "STATION", "TERMINATORS", "Course", "CourseError", "start_cell"]

BLOCKED = "x"
FREE = "."
STATION = "F"
_SYMBOLS = (BLOCKED, FREE, STATION)
_NOT_A_SYMBOL = re.compile(f"[^{re.escape(''.join(_SYMBOLS))}]")
# The seed's C code keeps the map in a 71-byte array; a text file adds a newline instead.
TERMINATORS = ("\0", "\n", "\r\n")


class CourseError(ValueError):
    """A course that cannot be used; the message names the problem."""


def start_cell(start: str | int, columns: int, rows: int) -> int:
    """The cell of a start given as ``A``, ``B`` or a cell index.

    A is column 1 and B column ``columns - 2`` of the last row: cells 64 and 68 on the seed's
    7 x 10 course.
    """
    if isinstance(start, int):
        return start
    token = start.strip()
    if token.upper() == "A":
        return (rows - 1) * columns + 1
    if token.upper() == "B":
        return (rows - 1) * columns + columns - 2
    if token.isdigit():
        return int(token)
    raise CourseError(f"start {start!r} is neither A, B nor a cell index")


def _strip_terminator(cells: str, expected: int) -> str:
    for end in TERMINATORS:
        if len(cells) == expected + len(end) and cells.endswith(end):
            return cells[: -len(end)]
    return cells


class Course(BaseModel):
    """A course of ``rows`` x ``columns`` crossings, row 0 first (the far side).

    Cell index = row * columns + column. The robot starts at ``start`` on the last row, facing
    row 0. ``stations`` is the job: the stations to serve, by default every ``F`` cell.
    ``cells`` may carry one trailing terminator (NUL or newline); ``start`` may be ``A``/``B``.
    Build courses with :meth:`build` to get a :class:`CourseError` rather than pydantic's error.
    """

    model_config = ConfigDict(frozen=True)

    name: str = "custom"
    cells: str
    columns: int = Field(default=7, ge=2)
    rows: int = Field(default=10, ge=2)
    start: int
    job: tuple[int, ...] | None = None

    @model_validator(mode="before")
    @classmethod
    def _normalise(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        data = dict(data)
        columns, rows = data.get("columns", 7), data.get("rows", 10)
        if isinstance(columns, int) and isinstance(rows, int):
            if isinstance(data.get("cells"), str):
                data["cells"] = _strip_terminator(data["cells"], rows * columns)
            if isinstance(data.get("start"), str):
                data["start"] = start_cell(data["start"], columns, rows)
        return data

    @model_validator(mode="after")
    def _validate(self) -> Self:
        expected = self.rows * self.columns
        if len(self.cells) != expected:
            raise CourseError(
                f"course has {len(self.cells)} cells, expected {expected} "
                f"({self.columns} columns x {self.rows} rows, optionally one trailing "
                "terminator or newline)"
            )
        # Regular expressions and str.find, not a loop over every cell: courses reach 10^6 cells.
        bad = _NOT_A_SYMBOL.search(self.cells)
        if bad is not None:
            index, char = bad.start(), bad.group()
            raise CourseError(
                f"unknown symbol {char!r} at cell {index} (row {index // self.columns}, "
                f"column {index % self.columns}); expected one of 'x', '.', 'F'"
            )
        if not 0 <= self.start < expected:
            raise CourseError(f"start cell {self.start} is outside the course (0..{expected - 1})")
        if self.cells[self.start] != FREE:
            what = "blocked" if self.cells[self.start] == BLOCKED else "a station"
            raise CourseError(
                f"start cell {self.start} is {what} ({self.cells[self.start]!r}), "
                "expected a free crossing '.'"
            )
        for index in self.stations:
            if self.station_side(index) is None:
                raise CourseError(
                    f"station at cell {index} (row {index // self.columns}, column "
                    f"{index % self.columns}) is not on the border: a station's line must end "
                    "at a wall outside the course"
                )
        seen: set[int] = set()
        for station in self.job or ():
            if not 0 <= station < expected or self.cells[station] != STATION:
                found = repr(self.cells[station]) if 0 <= station < expected else "outside"
                raise CourseError(
                    f"job names cell {station} as a station, but it is {found}, not 'F'"
                )
            if station in seen:
                raise CourseError(f"job names station {station} twice")
            seen.add(station)
        return self

    @classmethod
    def build(cls, **fields: Any) -> Course:
        """A validated course, or a :class:`CourseError` naming the first problem."""
        try:
            return cls(**fields)
        except CourseError:
            raise
        except ValidationError as exc:
            raise CourseError(_first_problem(exc)) from exc

    @classmethod
    def parse(
        cls,
        cells: str,
        start: str | int,
        *,
        columns: int = 7,
        rows: int = 10,
        name: str = "custom",
        job: tuple[int, ...] | None = None,
    ) -> Course:
        """A course from the AkSen map string (70 cells, or 71 with the terminator)."""
        return cls.build(name=name, cells=cells, start=start, columns=columns, rows=rows, job=job)

    def station_side(self, cell: int) -> str | None:
        """The border a station sits on, ``north`` (row 0), ``south`` (last row), ``west`` or
        ``east``: its line leaves the course that way and ends at a wall, so the robot can
        only enter it from the crossing on the other side. Rows win at corners; None inside."""
        row, column = divmod(cell, self.columns)
        if row == 0:
            return "north"
        if row == self.rows - 1:
            return "south"
        if column == 0:
            return "west"
        if column == self.columns - 1:
            return "east"
        return None

    @property
    def size(self) -> int:
        return self.rows * self.columns

    def row_col(self, cell: int) -> tuple[int, int]:
        return divmod(cell, self.columns)

    def cell(self, row: int, column: int) -> int:
        return row * self.columns + column

    def symbol(self, cell: int) -> str:
        return self.cells[cell]

    @property
    def stations(self) -> tuple[int, ...]:
        """Every station cell (``F``) on the course, ascending."""
        found, at = [], self.cells.find(STATION)
        while at >= 0:  # str.find, not a loop over every cell: courses reach 10^6 cells
            found.append(at)
            at = self.cells.find(STATION, at + 1)
        return tuple(found)

    @property
    def targets(self) -> tuple[int, ...]:
        """The stations this job asks for: ``job`` if given, else every station."""
        return self.job if self.job is not None else self.stations

    def neighbours(self, cell: int) -> list[int]:
        """The 4-neighbours inside the grid; left and right stop at the row's edges."""
        row, col = divmod(cell, self.columns)
        out = []
        if row > 0:
            out.append(cell - self.columns)
        if col < self.columns - 1:
            out.append(cell + 1)
        if row < self.rows - 1:
            out.append(cell + self.columns)
        if col > 0:
            out.append(cell - 1)
        return out


def _first_problem(exc: ValidationError) -> str:
    first = exc.errors()[0]
    error = first.get("ctx", {}).get("error")
    if isinstance(error, CourseError):
        return str(error)
    where = ".".join(str(p) for p in first["loc"])
    return f"{where}: {first['msg']}" if where else str(first["msg"])
