"""How the pilot learns its robot's speed for the timed parts of brisk (docs/pilot.md, brisk:
"Timed for one robot, adapted to another"): only from straight runs driven at cruise all the
way. A run the lossy-link cap slowed is the pilot's own doing, not the robot's."""

from __future__ import annotations

from aksen_bridge.pilot import PilotConfig, Profile
from aksen_bridge.pilot._commands import speed_scale
from aksen_bridge.pilot._steps import Context, End, Follow
from aksen_bridge.pilot._view import View
from aksen_bridge.wiring import Wiring

BRISK = PilotConfig(profile=Profile.BRISK)


def _view(now: int, *, side: bool = False) -> View:
    return View(now=now, left=False, middle=True, right=False, side=side, button=False,
                seen=True, position=0.0)  # fmt: skip


def _segment(ctx: Context, took_ms: int, period_ms: int = 20) -> None:
    """A straight F from one crossing to the next, ``took_ms`` long."""
    ctx.ended_by = End.CROSSING
    ctx.debounce_from = 0
    follow = Follow(learn=True)
    follow.begin(ctx, _view(0))
    for now in range(period_ms, took_ms, period_ms):
        assert not follow.tick(ctx, _view(now))
    assert follow.tick(ctx, _view(took_ms, side=True))


def test_a_straight_run_at_cruise_tells_the_robots_speed() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    assert speed_scale(ctx) is None  # nothing known yet: the timings as they stand
    _segment(ctx, 1545)
    assert speed_scale(ctx) == 1.0
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    _segment(ctx, 2008)  # a robot 30 % slower
    assert speed_scale(ctx) == 2008 / 1545


def test_a_run_the_lossy_cap_slowed_does_not_count_as_a_slow_robot() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    ctx.report_gap_ms = 60.0  # reports twice as far apart as sensing needs: the cap drives slower
    ctx.fastest_gap_ms = 60  # (at that period: no reports lost, so the pilot measures)
    _segment(ctx, 2008)
    assert ctx.segment_ms is not None  # the smooth profile's approach still learns it
    assert speed_scale(ctx) is None


def test_while_reports_are_lost_the_timings_stand() -> None:
    """Every time the pilot measures reads late under lost reports: no adaptation then."""
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    _segment(ctx, 2008)
    ctx.fastest_gap_ms, ctx.report_gap_ms = 20, 20.0
    assert speed_scale(ctx) == 2008 / 1545
    ctx.report_gap_ms = 24.0  # about one report in six lost
    assert speed_scale(ctx) == 1.0
