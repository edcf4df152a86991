"""The plans a job may drive and the pilot that drives them, built the same way for a run, a
mission of the service and a record replayed offline."""

from __future__ import annotations

from collections.abc import Mapping

from ..config import RobotConfig
from ..courses import Course, CourseError
from ..courses.model import start_cell
from ..pilot import Pilot, PilotConfig, Profile
from ..planner import Plan, plan

__all__ = ["make_pilot", "plan_commands", "plans_and_start", "plans_for", "start_letter"]


def plans_for(course: Course, strategy: str, config: RobotConfig) -> dict[str, Plan]:
    """A plan for each start letter the course allows (DIP 0 picks one on the board)."""
    plans: dict[str, Plan] = {}
    for letter in "AB":
        try:
            other = Course.build(
                name=course.name,
                cells=course.cells,
                columns=course.columns,
                rows=course.rows,
                start=letter,
                job=course.job,
            )
        except CourseError:
            continue  # that start is blocked on this course
        plans[letter] = plan(other, strategy, config.costs)
    return plans


def start_letter(course: Course) -> str | None:
    """The start letter whose cell the course starts on; None for a start by any other cell."""
    for letter in "AB":
        if start_cell(letter, course.columns, course.rows) == course.start:
            return letter
    return None


def plans_and_start(
    course: Course, strategy: str, config: RobotConfig, start: str | None
) -> tuple[dict[str, Plan], str | None]:
    """The plans the pilot may drive and the start letter fixed for it (None: DIP 0 picks).
    A start by cell index has one plan, driven as "A", and DIP 0 has no say."""
    if start_letter(course) is None:
        return {"A": plan(course, strategy, config.costs)}, "A"
    return plans_for(course, strategy, config), start


def make_pilot(
    plans: Mapping[str, str], config: RobotConfig, profile: str, *, track: str = "",
    start: str | None = None, wait_for_start: bool = True,
) -> Pilot:  # fmt: skip
    """The job's pilot: ``plans`` the command strings by start letter; a letter without one
    fails the start in words (that start is blocked on this course)."""
    pilot_config = PilotConfig(**{**config.pilot.model_dump(), "profile": Profile(profile)})

    def commands(letter: str) -> str:
        if letter not in plans:
            raise CourseError(f"no plan for start {letter}: that start is blocked on this course")
        return plans[letter]

    return Pilot(
        commands, pilot_config, wiring=config.wiring, track=track, start=start,
        wait_for_start=wait_for_start,
    )  # fmt: skip


def plan_commands(plans: Mapping[str, Plan]) -> dict[str, str]:
    return {letter: p.commands for letter, p in plans.items()}
