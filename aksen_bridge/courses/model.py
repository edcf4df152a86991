"""The course: a grid of crossings, each free (``.``), blocked (``x``) or a station (``F``)."""

from __future__ import annotations

from typing import Self

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["BLOCKED", "FREE", "STATION", "Course", "CourseError"]

BLOCKED = "x"
FREE = "."
STATION = "F"
_SYMBOLS = (BLOCKED, FREE, STATION)


class CourseError(ValueError):
    """A course that cannot be used; the message names the problem."""


class Course(BaseModel):
    """A course of ``rows`` x ``columns`` crossings, row 0 first (the far side).

    Cell index = row * columns + column. The robot starts at ``start`` on the last row, facing
    row 0. ``stations`` is the job: the stations to serve, by default every ``F`` cell.
    """

    model_config = ConfigDict(frozen=True)

    name: str = "custom"
    cells: str
    columns: int = Field(default=7, ge=2)
    rows: int = Field(default=10, ge=2)
    start: int
    job: tuple[int, ...] | None = None

    @model_validator(mode="after")
    def _validate(self) -> Self:
        expected = self.rows * self.columns
        if len(self.cells) != expected:
            raise CourseError(
                f"course has {len(self.cells)} cells, expected {expected} "
                f"({self.columns} columns x {self.rows} rows)"
            )
        for index, char in enumerate(self.cells):
            if char not in _SYMBOLS:
                raise CourseError(
                    f"unknown symbol {char!r} at cell {index} (row {index // self.columns}, "
                    f"column {index % self.columns}); expected one of 'x', '.', 'F'"
                )
        if not 0 <= self.start < expected:
            raise CourseError(f"start cell {self.start} is outside the course (0..{expected - 1})")
        if self.cells[self.start] != FREE:
            raise CourseError(
                f"start cell {self.start} is {self.cells[self.start]!r}, expected a free crossing"
            )
        for station in self.job or ():
            if not 0 <= station < expected or self.cells[station] != STATION:
                found = self.cells[station] if 0 <= station < expected else "outside the course"
                raise CourseError(f"job names cell {station} as a station, but it is {found!r}")
        return self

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
        return tuple(i for i, c in enumerate(self.cells) if c == STATION)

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
