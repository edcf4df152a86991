"""Courses: the grid model, the shipped catalogue and the course file format."""

from . import catalogue
from .files import CourseTemplate, load_course_file, parse_course_text
from .generated import (
    course_named,
    generated_course,
    generated_name,
    generated_number,
    template_named,
)
from .model import BLOCKED, FREE, STATION, Course, CourseError, start_cell

__all__ = [
    "BLOCKED",
    "FREE",
    "STATION",
    "Course",
    "CourseError",
    "CourseTemplate",
    "catalogue",
    "course_named",
    "generated_course",
    "generated_name",
    "generated_number",
    "load_course_file",
    "parse_course_text",
    "start_cell",
    "template_named",
]
