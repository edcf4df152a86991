"""Courses of the seed's kind made from a number, named ``generated-N``: the ones the pace and
calibration figures are measured on beside the catalogue (docs/pilot.md); some of their plans
pick up at the depot and turn out of it from a standstill, which no delivering catalogue course
does."""

from __future__ import annotations

import random

from . import catalogue
from .files import CourseTemplate
from .model import Course, CourseError

__all__ = [
    "course_named",
    "generated_course",
    "generated_name",
    "generated_number",
    "template_named",
]

_PREFIX = "generated-"


def generated_name(seed: int) -> str:
    """The name of generated course ``seed``."""
    return f"{_PREFIX}{seed}"


def generated_number(name: str) -> int | None:
    """N for ``generated-N``, else None (a catalogue name, or no course at all)."""
    number = name.removeprefix(_PREFIX)
    return int(number) if number != name and number.isdigit() else None


def generated_course(seed: int) -> Course:
    """A 7 x 10 course of the seed's kind: a fifth of the inner crossings blocked, three to
    five stations on the border, start A; its unreachable stations are the planner's to say."""
    rng = random.Random(seed)
    columns, rows = 7, 10
    cells = []
    for row in range(rows):
        for col in range(columns):
            border = row == 0 or col in (0, columns - 1)
            inner = not border and row < rows - 1
            cells.append("x" if border or (inner and rng.random() < 0.2) else ".")
    start = (rows - 1) * columns + 1
    cells[start - columns] = "."
    border_cells = [c for c in range(1, columns - 1)] + [
        row * columns + col for row in range(1, rows - 1) for col in (0, columns - 1)
    ]
    for cell in rng.sample(border_cells, rng.randint(3, 5)):
        cells[cell] = "F"
    return Course(name=generated_name(seed), cells="".join(cells), start=start)


def template_named(name: str) -> CourseTemplate:
    """The catalogue course ``name``, or generated course N for ``generated-N``, before its
    start is chosen; an unknown name is a :class:`CourseError`."""
    number = generated_number(name)
    if number is None:
        if name not in catalogue.names():
            known = ", ".join(catalogue.names())
            raise CourseError(f"no course named {name!r}; known: {known}, or generated-N")
        return catalogue.template(name)
    made = generated_course(number)
    return CourseTemplate(name=made.name, cells=made.cells, columns=made.columns, rows=made.rows)


def course_named(name: str, start: str | int) -> Course:
    """The catalogue course ``name``, or generated course N for ``generated-N``, driven from
    ``start`` (``A``, ``B`` or a cell); an unknown name is a :class:`CourseError`."""
    return template_named(name).course(start)
