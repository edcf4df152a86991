"""How the pilot learns its robot's speed for the timed parts of brisk (docs/pilot.md, brisk:
"Timed for one robot, adapted to another"): only from straight runs driven at cruise all the
way. A run the lossy-link cap slowed is the pilot's own doing, not the robot's."""

from __future__ import annotations

import pytest
from pilot_helpers import straight_run

from aksen_bridge.pilot import PilotConfig, Profile
from aksen_bridge.pilot._commands import speed_scale
from aksen_bridge.pilot._steps import Context
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

BRISK = PilotConfig(profile=Profile.BRISK)


def test_a_straight_run_at_cruise_tells_the_robots_speed() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    assert speed_scale(ctx) is None  # nothing known yet: the timings as they stand
    straight_run(ctx, 1545)
    assert speed_scale(ctx) == 1.0
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    straight_run(ctx, 2008)  # a robot 30 % slower
    assert speed_scale(ctx) == 2008 / 1545


def test_a_run_the_lossy_cap_slowed_does_not_count_as_a_slow_robot() -> None:
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    ctx.report_gap_ms = 60.0  # reports twice as far apart as sensing needs: the cap drives slower
    ctx.fastest_gap_ms = 60  # (at that period: no reports lost, so the pilot measures)
    straight_run(ctx, 2008)
    assert ctx.segment_ms is not None  # the smooth profile's approach still learns it
    assert speed_scale(ctx) is None


def test_while_reports_are_lost_the_timings_stand() -> None:
    """Every time the pilot measures reads late under lost reports: no adaptation then."""
    ctx = Context(config=BRISK, wiring=Wiring(), smooth=True)
    straight_run(ctx, 2008)
    ctx.fastest_gap_ms, ctx.report_gap_ms = 20, 20.0
    assert speed_scale(ctx) == 2008 / 1545
    ctx.report_gap_ms = 24.0  # about one report in six lost
    assert speed_scale(ctx) == 1.0
