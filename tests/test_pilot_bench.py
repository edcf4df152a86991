"""The pilot benchmark's course table counts a course's runs at the default noise over the
course seeds only: the seed course from A also has the 100-seed runs, harsh ones among them;
where the time over the bound went is the mean over the same runs."""

from __future__ import annotations

from typing import Any

import pytest

from aksen_bridge.benchmarks.pilot import HARSH, Job, _courses, _delivery, _robustness

pytestmark = pytest.mark.parallel_safe


def _run(mission_s: float, turns_over_s: float = 1.0) -> dict[str, Any]:
    rows = [
        {"commands": "F", "count": 20, "over_s": 0.5},
        {"commands": "L", "count": 9, "over_s": turns_over_s},
    ]
    return {
        "success": True,
        "mission_s": mission_s,
        "bound_s": 70.0,
        "over_bound": mission_s / 70,
        "over_bound_rows": rows,
    }


def test_the_course_table_leaves_out_harsh_and_extra_seeds() -> None:
    harsh = tuple(HARSH.items())
    rows: dict[Job, dict[str, Any]] = {
        ("seed", "A", "seed", "seed", 0, ()): _run(88.0),
        ("seed", "A", "seed", "seed", 1, ()): _run(87.0),
        ("seed", "A", "brisk", "fast", 0, ()): _run(78.0, turns_over_s=0.2),
        ("seed", "A", "brisk", "fast", 1, ()): _run(79.0, turns_over_s=0.6),
        ("seed", "A", "brisk", "fast", 0, harsh): _run(90.0),  # the 100-seed harsh runs
        ("seed", "A", "brisk", "fast", 7, ()): _run(95.0),  # beyond the course seeds
    }
    row = _courses(rows, [("seed", "A")], range(2))["seed A"]
    assert row["brisk_fast_s"] == 78.5 and row["brisk_success"] == "2/2"
    assert row["seed_seed_s"] == 87.5
    assert row["brisk_over_seed_seed"] == round(78.5 / 87.5, 3)
    # Where brisk's time over the bound went: the mean over the same runs, the most first.
    assert row["brisk_over_bound_by_command"] == {
        "F": {"count": 20, "over_s": 0.5},
        "L": {"count": 9, "over_s": 0.4},
    }


def test_the_catalogue_robustness_counts_each_course_start_and_noise_apart() -> None:
    harsh = tuple(HARSH.items())
    ok = {"success": True, "collisions": 0, "failure": None}
    rows: dict[Job, dict[str, Any]] = {
        ("maze", "B", "brisk", "fast", 0, ()): ok,
        ("maze", "B", "brisk", "fast", 1, ()): ok,
        ("maze", "B", "brisk", "fast", 0, harsh): {
            "success": False, "collisions": 2, "failure": "stopped: line lost"},
        ("maze", "B", "brisk", "fast", 1, harsh): ok,
        ("open", "A", "brisk", "fast", 0, ()): {"success": True, "collisions": 1, "failure": None},
    }  # fmt: skip
    figures = _robustness(rows)
    assert figures["courses"]["maze B"] == {
        "default": "2/2",
        "harsh": "1/2",
        "failures": {"harsh 0": "stopped: line lost"},
    }
    # A delivery that touched a wall is listed, though it delivered.
    assert figures["courses"]["open A"]["failures"] == {"default 0": "1 collisions"}
    assert figures["total"] == {"default": "3/3", "harsh": "1/2", "collisions": 3}


def test_a_catalogue_robustness_run_is_the_real_delivery() -> None:
    row = _delivery(("seed-job", "B", "brisk", "fast", 0, tuple(HARSH.items())))
    assert row == {"success": True, "collisions": 0, "failure": None}
