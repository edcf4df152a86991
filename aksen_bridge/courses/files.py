"""The course file format (TOML): a grid without a start, turned into a :class:`Course` later.

A file names the grid either as ``cells`` (the AkSen string, row 0 first; ``columns`` and
``rows`` default to 7 x 10) or as ``grid`` (a list of rows, which gives both sizes)::

    name = "seed"
    description = "The seed's figure 1"
    grid = ["xxFxFxx", "x..x..x", ...]
    stations = [2, 4]          # optional job; default every F

The start is not part of the file: the same course is driven from A or B.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Self

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .model import Course, CourseError

__all__ = ["CourseTemplate", "load_course_file", "parse_course_text"]


class CourseTemplate(BaseModel):
    """A course waiting for its start: what a course file or a catalogue entry holds."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "custom"
    description: str = ""
    cells: str
    columns: int = Field(default=7, ge=2)
    rows: int = Field(default=10, ge=2)
    stations: tuple[int, ...] | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_grid(cls, data: Any) -> Any:
        if not isinstance(data, dict) or "grid" not in data:
            return data
        data = dict(data)
        grid = data.pop("grid")
        if "cells" in data:
            raise CourseError("give either 'cells' or 'grid', not both")
        if not isinstance(grid, list) or not grid or not all(isinstance(r, str) for r in grid):
            raise CourseError("'grid' must be a non-empty list of strings, one per row")
        width = len(grid[0])
        for number, row in enumerate(grid):
            if len(row) != width:
                raise CourseError(f"grid row {number} has {len(row)} cells, expected {width}")
        data.update(cells="".join(grid), columns=width, rows=len(grid))
        return data

    @model_validator(mode="after")
    def _check(self) -> Self:
        # Validate the grid now, with a start that cannot fail, so a bad file fails on loading.
        self.course(self._any_free())
        return self

    def _any_free(self) -> int:
        free = self.cells.find(".")
        return free if free >= 0 else 0

    def course(self, start: str | int) -> Course:
        """The course driven from ``start`` (``A``, ``B`` or a cell index)."""
        return Course.build(
            name=self.name,
            cells=self.cells,
            columns=self.columns,
            rows=self.rows,
            start=start,
            job=self.stations,
        )


def _template(data: dict[str, Any], origin: str) -> CourseTemplate:
    try:
        return CourseTemplate(**data)
    except CourseError as exc:
        raise CourseError(f"{origin}: {exc}") from exc
    except ValidationError as exc:
        first = exc.errors()[0]
        error = first.get("ctx", {}).get("error")
        if isinstance(error, CourseError):
            raise CourseError(f"{origin}: {error}") from exc
        where = ".".join(str(p) for p in first["loc"]) or "file"
        raise CourseError(f"{origin}: {where}: {first['msg']}") from exc


def parse_course_text(text: str, origin: str = "course file") -> CourseTemplate:
    """A template from the text of a TOML course file; errors name ``origin``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CourseError(f"{origin}: not valid TOML: {exc}") from exc
    return _template(data, origin)


def load_course_file(path: str | Path) -> CourseTemplate:
    """A template from a TOML course file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise CourseError(f"cannot read course file {path}: {exc.strerror or exc}") from exc
    return parse_course_text(text, str(path))
