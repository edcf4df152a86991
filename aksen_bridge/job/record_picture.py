"""A run record drawn over its course (the emulator's pictures): with the emulator's world in
the record, the path the robot drove and the world's events; from a real robot, which has no
world, the pilot's belief: the crossings it counted, joined in order, and the drops it finished."""

from __future__ import annotations

from pathlib import Path

from ..courses import Course
from ..emulator import (
    CourseGeometry,
    Event,
    EventKind,
    Layout,
    Replay,
    render_png,
    render_svg,
)
from ..record import RecordError, RunRecord

__all__ = ["draw_record"]

Trail = list[tuple[int, float, float]]


def _believed(record: RunRecord, geometry: CourseGeometry) -> tuple[Trail, list[Event]]:
    """The crossings the pilot counted, from the start, and its finished drops as deliveries."""
    x, y = geometry.crossing(geometry.course.start)
    trail: Trail = [(0, x, y)]
    events: list[Event] = []
    for line in record.of("event"):
        if line.get("by") != "host" or line["kind"] not in ("crossing", "delivered"):
            continue
        x, y = geometry.crossing(line["cell"])
        trail.append((line["t"], x, y))
        if line["kind"] == "delivered":
            events.append(Event(EventKind.DELIVERY, line["t"], line["cell"], x, y, "the pilot's"))
    return trail, events


def draw_record(record: RunRecord, out: str | Path) -> str:
    """Write the picture to ``out`` (SVG or PNG by its suffix); returns what it drew."""
    suffix = Path(out).suffix.lower()
    if suffix not in (".svg", ".png"):
        raise RecordError(f"--out {out}: the picture is .svg or .png")
    if "scenario" in record.header:
        replay = Replay(record.path)
        scenario = replay.scenario
        geometry = CourseGeometry(scenario.course, scenario.layout)
        trail, events = replay.trajectory(), replay.event_objects()
        what = "the path driven in the emulator's world"
    elif record.run is not None:
        course = Course.model_validate(record.run["course"])
        geometry = CourseGeometry(course, Layout())  # the mat's true sizes are not recorded
        trail, events = _believed(record, geometry)
        what = "the pilot's belief: the crossings it counted (no world on a real robot)"
    else:
        raise RecordError(f"{record.path}: neither a world nor a job in this record")
    if suffix == ".svg":
        Path(out).write_text(render_svg(geometry, trail, events), encoding="utf-8")
    else:
        Path(out).write_bytes(render_png(geometry, trail, events))
    return what
