from __future__ import annotations

import pytest
from conftest import SEED_CELLS

from aksen_bridge.courses import Course, catalogue
from aksen_bridge.planner import plan
from aksen_bridge.planner.checker import check_plan

pytestmark = pytest.mark.parallel_safe

CASES = [(n, s, st) for n in catalogue.names() for s in "AB" for st in ("seed", "fast")]


def _reachable(course: Course) -> set[int]:
    """An independent flood: free cells from the start, stations as dead ends."""
    seen, todo, stations = {course.start}, [course.start], set()
    while todo:
        cell = todo.pop()
        for n in course.neighbours(cell):
            if course.symbol(n) == "." and n not in seen:
                seen.add(n)
                todo.append(n)
            elif course.symbol(n) == "F":
                stations.add(n)
    return stations & set(course.targets)


@pytest.mark.parametrize(("name", "start", "strategy"), CASES)
def test_every_catalogue_plan_checks_out(name: str, start: str, strategy: str) -> None:
    course = catalogue.course(name, start)
    result = plan(course, strategy)
    reachable = _reachable(course)
    assert set(result.stations) == reachable
    check = check_plan(course, result.commands, reachable)
    assert check.ok, check.error
    assert check.served == result.stations
    assert check.trace == tuple((s.cell, s.heading) for s in result.steps)
    assert (check.cell, len(result.path)) == (
        course.start,
        1 + sum(c != "G" for c in result.commands),
    )


@pytest.fixture
def seed_a() -> Course:
    return Course.parse(SEED_CELLS, "A")


def test_a_plan_that_misses_a_station(seed_a: Course) -> None:
    result = plan(seed_a)
    check = check_plan(seed_a, result.commands)  # all six targets, three of them out of reach
    assert not check.ok
    assert check.error == "stations not served: 4, 20, 62"


@pytest.mark.parametrize(
    ("commands", "error"),
    [
        ("L", "command 0 ('L') at cell 64: drives onto blocked cell 63"),
        ("FFFFFFFFFF", "command 1 ('F') at cell 57: drives onto blocked cell 50"),
        ("FLF", "command 2 ('F') at cell 56: a station is a dead end, only W leaves it"),
        ("FLGWW", "W cannot follow W"),
        ("G", "command 0 ('G') at cell 64: G with the claw full"),
        ("FLGWRGG", "command 6 ('G') at cell 64: G with the claw full"),
        ("FLGWRGX", "command 6 ('X') at cell 64: unknown command"),
        ("FLGWRGWLG", "delivers to station 56 a second time"),
        ("R", "stations not served: 56"),
        ("FLGWRGL", "ends on cell 65, not on the depot 64"),
    ],
)
def test_checker_errors(seed_a: Course, commands: str, error: str) -> None:
    check = check_plan(seed_a, commands, [56])
    assert not check.ok
    assert check.error is not None and error in check.error


def test_checker_accepts_a_single_delivery(seed_a: Course) -> None:
    check = check_plan(seed_a, "FLGWR", [56])
    assert check.ok and check.served == (56,)
    assert check.trace[-1] == (64, "south")


def test_checker_refuses_to_back_into_a_station() -> None:
    course = Course.build(cells="x.x...xFx", columns=3, rows=3, start=4)
    assert "backs into station 7" in (check_plan(course, "WG").error or "")


def test_checker_refuses_to_drive_off_the_course() -> None:
    course = Course.build(cells="...F", columns=2, rows=2, start=2)
    assert "drives off the course" in (check_plan(course, "L").error or "")


def test_checker_refuses_a_station_not_in_the_targets(seed_a: Course) -> None:
    assert "not a target" in (check_plan(seed_a, "FLGWR", [2]).error or "")


def test_checker_starts_with_the_course_targets(seed_a: Course) -> None:
    assert check_plan(seed_a, "FLGWR").error == "stations not served: 2, 4, 14, 20, 62"


def test_a_station_entered_from_the_side_is_refused() -> None:
    # Station 65 sits on the south border: its line comes from 58; from 64 it is side-on.
    course = catalogue.course("beside-start", "A")
    result = check_plan(course, "RG", [65])
    assert not result.ok
    assert result.error is not None and "enters station 65 heading east" in result.error
