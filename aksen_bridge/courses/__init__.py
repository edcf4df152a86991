"""Courses: the grid model, the shipped catalogue and the course file format."""

from .model import BLOCKED, FREE, STATION, Course, CourseError

__all__ = ["BLOCKED", "FREE", "STATION", "Course", "CourseError"]
