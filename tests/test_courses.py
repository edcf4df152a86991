from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import SEED_CELLS

from aksen_bridge.courses import (
    Course,
    CourseError,
    catalogue,
    load_course_file,
    parse_course_text,
    start_cell,
)

pytestmark = pytest.mark.parallel_safe


@pytest.mark.parametrize("end", ["", "\0", "\n", "\r\n"])
def test_parses_the_seed_string_with_or_without_terminator(end: str) -> None:
    course = Course.parse(SEED_CELLS + end, "A")
    assert course.cells == SEED_CELLS
    assert course.stations == (2, 4, 14, 20, 56, 62)


def test_starts_a_and_b_on_the_seed_course() -> None:
    assert Course.parse(SEED_CELLS, "A").start == 64
    assert Course.parse(SEED_CELLS, "b").start == 68
    assert Course.parse(SEED_CELLS, "65").start == 65
    assert Course.parse(SEED_CELLS, 67).start == 67


def test_starts_on_other_sizes() -> None:
    assert start_cell("A", 9, 5) == 37
    assert start_cell("B", 9, 5) == 43


@pytest.mark.parametrize(
    ("cells", "start", "message"),
    [
        (SEED_CELLS[:-1], "A", "course has 69 cells, expected 70"),
        (SEED_CELLS + "xx", "A", "course has 72 cells, expected 70"),
        (SEED_CELLS + ".", "A", "course has 71 cells, expected 70"),
        (
            SEED_CELLS[:8] + "?" + SEED_CELLS[9:],
            "A",
            "unknown symbol '?' at cell 8 (row 1, column 1)",
        ),
        (SEED_CELLS, "0", "start cell 0 is blocked ('x')"),
        (SEED_CELLS, "2", "start cell 2 is a station ('F')"),
        (SEED_CELLS, "70", "start cell 70 is outside the course (0..69)"),
        (SEED_CELLS, "C", "start 'C' is neither A, B nor a cell index"),
    ],
)
def test_refuses_bad_courses_naming_the_problem(cells: str, start: str, message: str) -> None:
    with pytest.raises(CourseError, match=re.escape(message)):
        Course.parse(cells, start)


def test_refuses_a_job_station_that_is_no_f() -> None:
    with pytest.raises(CourseError, match="job names cell 3 as a station, but it is 'x', not 'F'"):
        Course.parse(SEED_CELLS, "A", job=(2, 3))
    with pytest.raises(CourseError, match="job names station 2 twice"):
        Course.parse(SEED_CELLS, "A", job=(2, 2))
    with pytest.raises(CourseError, match="outside"):
        Course.parse(SEED_CELLS, "A", job=(99,))


def test_build_turns_pydantic_errors_into_one_line() -> None:
    with pytest.raises(CourseError, match="columns: Input should be greater than or equal to 2"):
        Course.build(cells="..", columns=1, rows=2, start=0)


def test_neighbours_do_not_wrap_across_rows() -> None:
    course = Course.parse(SEED_CELLS, "A")
    assert sorted(course.neighbours(6)) == [5, 13]
    assert sorted(course.neighbours(7)) == [0, 8, 14]
    assert sorted(course.neighbours(69)) == [62, 68]


def test_catalogue_has_the_seed_and_the_edge_cases() -> None:
    names = catalogue.names()
    assert names[0] == "seed"
    assert {"split", "single", "sealed", "maze", "beside-start"} <= set(names)
    assert catalogue.template("seed").cells == SEED_CELLS
    for name in names:
        for start in "AB":
            assert catalogue.course(name, start).name == name


def test_catalogue_refuses_an_unknown_name() -> None:
    with pytest.raises(CourseError, match="no course named 'nope'; known: seed"):
        catalogue.course("nope", "A")


def test_course_file_with_grid_and_job(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text('name = "mine"\nstations = [1]\ngrid = ["xFx", "...", "x.x"]\n')
    course = load_course_file(path).course("A")
    assert (course.name, course.columns, course.rows) == ("mine", 3, 3)
    assert course.start == 7
    assert course.targets == (1,)


def test_course_file_with_cells() -> None:
    template = parse_course_text(f'cells = "{SEED_CELLS}"')
    assert template.course("B").start == 68


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('grid = ["xFx", "..", "x.x"]', "grid row 1 has 2 cells, expected 3"),
        ('grid = ["x.x"]\ncells = "x.x"', "either 'cells' or 'grid'"),
        (
            'cells = "x.."\ncolumns = 3\nrows = 1',
            "rows: Input should be greater than or equal to 2",
        ),
        ('grid = ["xFx", "x?x", "x.x"]', "unknown symbol '?' at cell 4"),
        ('grid = ["xFx", "x.x"]\nstations = [0]', "job names cell 0"),
        ('grid = ["xFx", "x.x"]\nspeed = 3', "speed: Extra inputs are not permitted"),
        ("grid = [", "not valid TOML"),
        ('name = "x"', "cells: Field required"),
    ],
)
def test_course_file_errors(text: str, message: str) -> None:
    with pytest.raises(CourseError, match=re.escape(message)) as info:
        parse_course_text(text, "my.toml")
    assert str(info.value).startswith("my.toml: ")
    assert "\n" not in str(info.value)


def test_missing_course_file(tmp_path: Path) -> None:
    with pytest.raises(CourseError, match="cannot read course file"):
        load_course_file(tmp_path / "absent.toml")


def test_a_station_inside_the_course_is_refused_by_position() -> None:
    cells = "." * 7 * 4 + "...F..." + "." * 7 * 5
    with pytest.raises(CourseError, match=r"station at cell 31 \(row 4, column 3\) is not on the"):
        Course.parse(cells, "A")


def test_station_side_is_the_border_it_sits_on() -> None:
    course = Course.parse(SEED_CELLS, "A")
    sides = {s: course.station_side(s) for s in course.stations}
    assert sides == {2: "north", 4: "north", 14: "west", 20: "east", 56: "west", 62: "east"}
