"""The board's edge counters in the pilot: a crossing or a line met between two reports that
arrived (the ones between lost on the wire) still counts, once, and only where a level would."""

from __future__ import annotations

import pytest
from pilot_helpers import GO, WIRING, snap

from aksen_bridge.pilot import (
    COUNTER_CROSSING,
    COUNTER_MIDDLE,
    LossyConfig,
    Phase,
    Pilot,
    PilotConfig,
    Profile,
    edge_counters,
)

pytestmark = pytest.mark.parallel_safe

SEED = PilotConfig(profile=Profile.SEED)
# The snapshots here come when a test says, gaps of hundreds of ms and all: stop-and-go
# (docs/pilot.md) would take them for a lossy link and stop the pilot's clock between them.
SMOOTH = PilotConfig(profile=Profile.SMOOTH, lossy=LossyConfig(enabled=False))


def _driving(config: PilotConfig, plan: str) -> Pilot:
    pilot = Pilot({"A": plan, "B": plan}, config)
    first = pilot.step(snap(0, middle=True, side=True, dips=GO, counts=(0, 0)))
    assert first.phase is Phase.DRIVING
    return pilot


def test_the_counters_watch_the_crossing_sensors_and_the_middle_one() -> None:
    crossing, middle = (edge_counters(WIRING)[i] for i in (COUNTER_CROSSING, COUNTER_MIDDLE))
    assert crossing.channels == (WIRING.cross_left, WIRING.cross_right)
    assert middle.channels == (WIRING.line_middle,)
    assert crossing.on == WIRING.black_threshold
    assert crossing.off == WIRING.black_threshold - WIRING.counter_hysteresis


def test_a_crossing_no_report_showed_ends_the_follow() -> None:
    for config in (SEED, SMOOTH):
        pilot = _driving(config, "FF")
        assert pilot.step(snap(600, middle=True, counts=(0, 0))).progress.done == 0
        # The side sensor was on black only between these two reports: the count moved.
        assert pilot.step(snap(700, middle=True, counts=(1, 0))).progress.done == 1
        # The same count again is no new crossing.
        assert pilot.step(snap(1300, middle=True, counts=(1, 0))).progress.done == 1
        assert pilot.step(snap(1400, middle=True, counts=(2, 0))).progress.done == 2


def test_black_without_a_new_edge_is_the_crossing_already_counted() -> None:
    pilot = _driving(SMOOTH, "FF")
    assert pilot.step(snap(700, middle=True, side=True, counts=(1, 0))).progress.done == 1
    # Still black 600 ms later (the robot stood on it): the board saw no white, no edge.
    assert pilot.step(snap(1300, middle=True, side=True, counts=(1, 0))).progress.done == 1


def test_edges_within_the_debounce_are_spent_not_saved() -> None:
    pilot = _driving(SMOOTH, "FF")
    assert pilot.step(snap(200, middle=True, counts=(1, 0))).progress.done == 0
    assert pilot.step(snap(600, middle=True, counts=(1, 0))).progress.done == 0


def test_a_crossing_passed_while_the_watchdog_held_still_counts() -> None:
    pilot = _driving(SMOOTH, "FF")
    pilot.step(snap(600, middle=True, counts=(0, 0)))
    pilot.step(snap(650, middle=True, watchdog=True, counts=(1, 0)))  # held: not driving
    assert pilot.step(snap(700, middle=True, counts=(1, 0))).progress.done == 1


def test_counts_wrap_at_sixteen() -> None:
    pilot = Pilot({"A": "FF", "B": "FF"}, SMOOTH)
    pilot.step(snap(0, middle=True, side=True, dips=GO, counts=(15, 0)))
    assert pilot.step(snap(700, middle=True, counts=(0, 0))).progress.done == 1


def test_a_turn_ends_when_the_middle_sensor_met_the_line_between_reports() -> None:
    # A smooth L: advance (560 ms), then spin left, blind for 350 ms; the new line passes under
    # the middle sensor between two reports and is right of the row by the next one.
    pilot = _driving(SMOOTH, "L")
    pilot.step(snap(20, middle=True, counts=(0, 0)))
    t = 700
    decision = pilot.step(snap(t, counts=(0, 0)))
    assert decision.progress.step.startswith("turn")
    spinning = decision.motors
    assert spinning[0] < 0 < spinning[1]
    t += 400  # past the blind time
    assert pilot.step(snap(t, counts=(0, 0))).motors == spinning
    decision = pilot.step(snap(t + 60, right=True, counts=(0, 1)))
    # The turn is over (the line is behind it): the follow after it steers back right.
    assert decision.progress.step == "follow"
    left, right = decision.motors
    assert left > right


def test_a_seed_back_up_does_not_count_the_crossing_it_rolled_past() -> None:
    # The host's latency let the row roll past the crossing the F stopped on; backing, the row
    # comes onto it again at once: that edge is the same crossing, not the one behind.
    pilot = _driving(SEED, "FWL")
    assert pilot.step(snap(600, middle=True, side=True, counts=(1, 0))).progress.done == 1
    assert pilot.step(snap(620, middle=True, counts=(1, 0))).progress.step == "back"
    again = pilot.step(snap(660, middle=True, side=True, counts=(2, 0)))
    assert again.progress.step == "back" and again.progress.done == 1
    assert pilot.step(snap(720, middle=True, counts=(2, 0))).progress.step == "back"
    # The crossing behind, well after the window.
    behind = pilot.step(snap(1900, middle=True, side=True, counts=(3, 0)))
    assert behind.progress.done == 2 and behind.progress.step == "undo-latency"


def test_a_late_arc_turn_does_not_count_the_line_it_leaves_as_the_next_crossing() -> None:
    """Under lost reports an arc quarter turn can end half a second after it began, still
    askew, its side sensors yet to sweep over the line it is leaving: the crossing debounce
    runs from the turn's end (maze, seed 8 at 1 % byte noise took that line for the next
    crossing, ran the plan a cell ahead of the robot and met a barrier)."""
    brisk = PilotConfig(profile=Profile.BRISK, lossy=LossyConfig(enabled=False))
    pilot = _driving(brisk, "FLF")
    t = 20
    while pilot.step(snap(t, middle=True, counts=(0, 0))).progress.done == 0 and t < 600:
        t += 20
    d = pilot.step(snap(t, middle=True, side=True, counts=(1, 0)))
    assert (d.progress.done, d.progress.step) == (1, "turn-left")
    began = t
    for t in range(began + 20, began + 460, 20):  # blind, off the old line, then the new one
        d = pilot.step(snap(t, middle=t > began + 360, counts=(1, 1 if t > began + 360 else 0)))
    assert d.progress.step == "follow"
    ended = t
    # Past the debounce counted from the turn's start, within the one from its end: the old
    # line under a side sensor is no crossing.
    d = pilot.step(snap(began + 520, middle=True, side=True, counts=(2, 1)))
    assert d.progress.done == 1
    d = pilot.step(snap(ended + 520, middle=True, side=True, counts=(3, 1)))
    assert d.progress.done == 2


def test_an_arc_turn_is_begun_only_from_a_follow_at_full_speed() -> None:
    """A follow slowed for a thinning stream rolls on less past the crossing it sees, and an
    arc begun there swings the sensor row round 6 cm beside the new line and on past it (the
    1 % fault sweep's seed course, seed 8, turned 204 degrees and took the line behind): then
    the quarter turn drives on onto the crossing and spins, as on a lossy link."""
    steps = {}
    for gap in (20, 35):  # reports as sent; about one in three lost (stop-and-go from 40)
        pilot = _driving(PilotConfig(profile=Profile.BRISK), "FLF")
        t, d = 0, None
        for _ in range(60):
            t += gap
            d = pilot.step(snap(t, middle=True, counts=(0, 0)))
        assert d is not None and d.progress.done == 0
        d = pilot.step(snap(t + gap, middle=True, side=True, counts=(1, 0)))
        steps[gap] = (d.progress.done, d.progress.step)
    assert steps == {20: (1, "turn-left"), 35: (1, "advance")}


def test_a_spin_on_a_thinning_stream_does_not_count_the_line_it_leaves() -> None:
    """The turn that replaces the arc there spins on past the new line (130 degrees instead of
    90 on wide, seed 1 at 1 %), a side sensor over the line it is leaving: the crossing
    debounce runs from the turn's end, not its start."""
    gap = 35
    pilot = _driving(PilotConfig(profile=Profile.BRISK), "FRF")
    t = 0
    for _ in range(60):
        t += gap
        pilot.step(snap(t, middle=True, counts=(0, 0)))
    t += gap
    d = pilot.step(snap(t, middle=True, side=True, counts=(1, 0)))
    assert d.progress.step == "advance"
    while d.progress.step == "advance":
        t += gap
        d = pilot.step(snap(t, middle=True, counts=(1, 0)))
    assert d.progress.step == "turn-right"
    began = t
    while d.progress.step == "turn-right" and t < began + 2000:  # off the old line, onto the new
        t += gap
        on = t > began + 600
        d = pilot.step(snap(t, middle=on, counts=(1, 1 if on else 0)))
    assert (d.progress.done, d.progress.step) == (1, "follow")
    ended = t
    assert ended - began > 500  # the debounce counted from the turn's start is over
    for t in range(ended + gap, ended + 600, gap):  # the stream goes on at its gap
        side = ended + 140 <= t < ended + 210 or t >= ended + 560
        edges = 1 + (t >= ended + 140) + (t >= ended + 560)
        d = pilot.step(snap(t, middle=True, side=side, counts=(edges, 1)))
        if t < ended + 560:
            assert d.progress.done == 1, t  # the line it leaves, not the next crossing
    assert d.progress.done == 2  # the next crossing, past the debounce from the turn's end
