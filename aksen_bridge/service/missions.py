"""From a request to a course and a plan: pure, so a bad request is refused before anything
reaches the robot, with the failing field named."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

from ..config import RobotConfig
from ..courses import (
    Course,
    CourseError,
    CourseTemplate,
    catalogue,
    generated_number,
    template_named,
)
from ..link import Report
from ..planner import Plan, PlanError, plan
from ..wiring import Wiring
from .errors import Invalid
from .models import PlanRequest

__all__ = ["Prepared", "board_says_go", "decode_sensors", "prepare", "with_course"]

R = TypeVar("R", bound=PlanRequest)


@dataclass(frozen=True)
class Prepared:
    course: Course
    plan: Plan

    def to_dict(self) -> dict[str, Any]:
        """The plan as `plan --json`, with the course's map: a client can draw a catalogue
        course it has never seen."""
        return {**self.plan.to_dict(), "map": self.course.cells}


def prepare(request: PlanRequest, default: Course, config: RobotConfig) -> Prepared:
    """The course (the catalogue's, the map's, or the service's own) from the start asked
    for, and its plan. Raises Invalid naming the field."""
    if request.course is not None and request.map is not None:
        raise Invalid("give a course or a map, not both", field="map")
    source = "map" if request.map is not None else "course"
    if request.map is not None:
        fields = {"name": "custom", "cells": request.map, "columns": 7, "rows": 10, "job": None}
    else:
        base: Course | CourseTemplate = default
        if request.course is not None:
            try:
                base = template_named(request.course)
            except CourseError as exc:
                raise Invalid(_one_line(exc), field="course") from None
        job = base.job if isinstance(base, Course) else base.stations
        fields = {"name": base.name, "cells": base.cells, "columns": base.columns,
                  "rows": base.rows, "job": job}  # fmt: skip
    if request.stations is not None:
        fields["job"] = tuple(request.stations)
    try:
        course = Course.build(**fields, start=request.start)
    except CourseError as exc:
        problem = _one_line(exc)
        if problem.startswith("start"):
            source = "start"
        elif "station" in problem or "job" in problem:
            source = "stations" if request.stations is not None else source
        raise Invalid(problem, field=source) from None
    try:
        chosen = plan(course, request.strategy, config.costs, time_budget_s=request.time_budget_s)
        return Prepared(course, chosen)
    except PlanError as exc:
        raise Invalid(_one_line(exc), field="strategy") from None


def with_course(request: R, own: Course) -> R:
    """A request naming no course gets the service's own written in, so the mission keeps its
    meaning when the service restarts with another --course."""
    if request.course is not None or request.map is not None:
        return request
    named = own.name in catalogue.names() or generated_number(own.name) is not None
    return request.model_copy(update={"course": own.name} if named else {"map": own.cells})


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def decode_sensors(report: Report, wiring: Wiring) -> dict[str, object]:
    """The last report as the wiring reads it."""
    a = report.analog
    dips = report.dips

    def black(channel: int) -> bool | None:
        value = a.get(channel)
        return None if value is None else wiring.is_black(value)

    light = a.get(wiring.light)
    return {
        "board_time_ms": report.board_time_ms,
        "analog": {str(ch): v for ch, v in sorted(a.items())},
        # The readings by sensor and the thresholds they are judged by: a client can show how
        # near a line the robot is, not only the verdict.
        "levels": {
            "left": a.get(wiring.line_left),
            "middle": a.get(wiring.line_middle),
            "right": a.get(wiring.line_right),
            "cross_left": a.get(wiring.cross_left),
            "cross_right": a.get(wiring.cross_right),
        },
        "thresholds": {"black": wiring.black_threshold, "light": wiring.light_threshold},
        "line": {
            "left": black(wiring.line_left),
            "middle": black(wiring.line_middle),
            "right": black(wiring.line_right),
        },
        "crossing": {"left": black(wiring.cross_left), "right": black(wiring.cross_right)},
        "light": light,
        "lamp": None if light is None else wiring.lamp_seen(light),
        "button": bool(report.digital >> wiring.claw_button & 1),
        "dips": {
            "start_b": bool(dips >> wiring.dip_start_b & 1),
            "show_plan": bool(dips >> wiring.dip_show_plan & 1),
            "no_lamp": bool(dips >> wiring.dip_no_lamp & 1),
            "armed": bool(dips >> wiring.dip_arm & 1),
        },
        "estop_hold": report.estop_hold,
        "watchdog_hold": report.watchdog_hold,
    }


def board_says_go(report: Report, wiring: Wiring) -> bool:
    """The seed's start on the board itself: DIP 2, or armed and the lamp seen (the pilot's
    own rule, for a ready mission the service has not started yet)."""
    light = report.analog.get(wiring.light, 255 if wiring.lamp_reads_low else 0)
    armed = bool(report.dips >> wiring.dip_arm & 1)
    no_lamp = bool(report.dips >> wiring.dip_no_lamp & 1)
    return no_lamp or (armed and wiring.lamp_seen(light))
