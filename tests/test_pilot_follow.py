"""Line following in both profiles, crossing detection and its debounce, line-loss recovery."""

from __future__ import annotations

import pytest
from pilot_helpers import BLACK, GO, WHITE, snap

from aksen_bridge.pilot import LossyConfig, Phase, Pilot, PilotConfig, Profile

pytestmark = pytest.mark.parallel_safe

SEED = PilotConfig(profile=Profile.SEED)
# The snapshots here come when a test says, gaps of hundreds of ms and all: stop-and-go
# (docs/pilot.md) would take them for a lossy link and stop the pilot's clock between them.
SMOOTH = PilotConfig(profile=Profile.SMOOTH, lossy=LossyConfig(enabled=False))


def _driving(config: PilotConfig, plan: str = "F") -> Pilot:
    pilot = Pilot({"A": plan, "B": plan}, config)
    first = pilot.step(snap(0, middle=True, side=True, dips=GO))
    assert first.phase is Phase.DRIVING
    return pilot


def test_seed_follower_is_the_seeds_bang_bang() -> None:
    pilot = _driving(SEED)
    assert pilot.step(snap(20, middle=True)).motors == (10, 10)
    assert pilot.step(snap(40, left=True)).motors == (0, 10)  # left wheel stands: turn left
    assert pilot.step(snap(60)).motors == (0, 10)  # nothing seen: the last command stays
    assert pilot.step(snap(80, right=True)).motors == (10, 0)
    # The middle sensor wins over a side one: straight on.
    assert pilot.step(snap(100, right=True, middle=True)).motors == (10, 10)


def test_smooth_follower_steers_toward_the_side_sensor() -> None:
    pilot = _driving(SMOOTH)
    straight = pilot.step(snap(20, middle=True)).motors
    assert straight[0] == straight[1]
    left, right = pilot.step(snap(40, middle=BLACK, right=150)).motors
    assert left > right  # line right of centre: turn right
    left, right = pilot.step(snap(60, middle=120, left=BLACK)).motors
    assert left < right


def test_smooth_steering_is_proportional() -> None:
    slight = _driving(SMOOTH)
    slight.step(snap(20, middle=True))
    a, b = slight.step(snap(40, middle=BLACK, right=90)).motors
    hard = _driving(SMOOTH)
    hard.step(snap(20, middle=True))
    c, d = hard.step(snap(40, middle=90, right=BLACK)).motors
    assert 0 < a - b < c - d


def test_crossing_within_debounce_is_ignored_and_never_counted_twice() -> None:
    for config in (SEED, SMOOTH):
        pilot = _driving(config, "FF")
        # Still on the start crossing and within 500 ms: not the end of the first F.
        assert pilot.step(snap(200, middle=True, side=True)).progress.done == 0
        assert pilot.step(snap(400, middle=True)).progress.done == 0
        assert pilot.step(snap(480, middle=True, side=True)).progress.done == 0
        # 500 ms after the command began: counts, but only once.
        assert pilot.step(snap(520, middle=True, side=True)).progress.done == 1
        d = pilot.step(snap(540, middle=True, side=True))
        d = pilot.step(snap(1100, middle=True, side=True))
        assert d.progress.done == 1, config.profile  # never white since: the same crossing
        pilot.step(snap(1120, middle=True))
        d = pilot.step(snap(1140, middle=True, side=True))
        assert d.progress.done == 2 and d.phase is Phase.DONE


def test_smooth_searches_toward_the_side_the_line_was_last_seen_then_fails() -> None:
    config = SMOOTH
    s = config.smooth
    pilot = _driving(config)
    pilot.step(snap(20, middle=BLACK, right=BLACK))  # line drifting right
    t = 40
    pilot.step(snap(t))  # lost: grace, keeps going
    t += s.lost_grace_ms + 20
    left, right = pilot.step(snap(t)).motors
    assert left > 0 > right  # spinning right, where the line went
    t += s.search_ms
    left, right = pilot.step(snap(t)).motors
    assert left < 0 < right  # not there: sweeping back left
    d = pilot.step(snap(t + 2 * s.search_ms))
    assert d.phase is Phase.FAILED and d.motors == (0, 0)
    assert d.failure is not None and "line lost" in d.failure and "right" in d.failure
    assert "command 1 of 1" in d.failure


def test_a_line_under_the_middle_does_not_change_the_side_the_search_takes() -> None:
    """Only a line off the middle says where it went: a centred reading with a little noise
    on the other side (a spin overshooting onto it, a setpoint lost on the wire) must not turn
    the search away from the side the line was last off to."""
    config = SMOOTH
    s = config.smooth
    pilot = _driving(config)
    pilot.step(snap(20, middle=BLACK, right=BLACK))  # line drifting right
    pilot.step(snap(40, middle=BLACK, left=60))  # centred, a faint grey on the left
    pilot.step(snap(60))  # lost: grace, keeps going
    left, right = pilot.step(snap(60 + s.lost_grace_ms + 20)).motors
    assert left > 0 > right  # spinning right, where the line was last off to


def test_smooth_recovers_when_the_search_finds_the_line() -> None:
    pilot = _driving(SMOOTH)
    pilot.step(snap(20, middle=BLACK, left=BLACK))
    pilot.step(snap(40))
    spinning = pilot.step(snap(300)).motors
    assert spinning[0] < 0 < spinning[1]
    d = pilot.step(snap(320, middle=True))
    assert d.phase is Phase.DRIVING and d.motors[0] > 0 and d.motors[1] > 0


def test_white_floor_with_noise_is_not_a_line() -> None:
    pilot = _driving(SMOOTH)
    pilot.step(snap(20, middle=True))
    d = pilot.step(snap(40, left=WHITE + 40, middle=WHITE + 30, right=WHITE + 45))
    assert d.phase is Phase.DRIVING  # grace: not yet searching
    assert d.motors == (10, 10)
