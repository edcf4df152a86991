"""The shipped catalogue of named courses: one TOML course file per name in this package."""

from __future__ import annotations

from functools import cache
from importlib import resources

from ..files import CourseTemplate, parse_course_text
from ..model import Course, CourseError

__all__ = ["course", "names", "template"]


@cache
def names() -> tuple[str, ...]:
    """The catalogue's course names, ``seed`` first, then alphabetically."""
    found = sorted(
        entry.name.removesuffix(".toml")
        for entry in resources.files(__name__).iterdir()
        if entry.name.endswith(".toml")
    )
    return tuple(sorted(found, key=lambda n: (n != "seed", n)))


@cache
def template(name: str) -> CourseTemplate:
    """The catalogue entry ``name``; an unknown name is a :class:`CourseError`."""
    if name not in names():
        raise CourseError(f"no course named {name!r}; known: {', '.join(names())}")
    text = resources.files(__name__).joinpath(f"{name}.toml").read_text(encoding="utf-8")
    return parse_course_text(text, f"catalogue course {name!r}")


def course(name: str, start: str | int) -> Course:
    """The catalogue course ``name`` driven from ``start``."""
    return template(name).course(start)
