"""A noisy line is not a silent one (protocol/_noise.py): damaged frames keep a link alive up
to give_up_s, true silence still ends it after lost_after_s; a keepalive behind a lost frame
resends that frame instead of filling the window with Pings the board refuses."""

from __future__ import annotations

import random

import pytest

from aksen_bridge.protocol import LcdText
from aksen_bridge.protocol.host import LinkDown
from aksen_bridge.testing import FakeClockSim, acked, connected
from aksen_bridge.testing.fake_clock import Line

pytestmark = pytest.mark.parallel_safe


def _noisy_down_line(sim: FakeClockSim, damage: float) -> None:
    """From now on the board's frames arrive with ``damage`` per byte (reports are off: only
    keepalive answers come)."""
    sim.down = Line(9600, damage, random.Random(7))


def test_damaged_frames_keep_a_connected_link_until_give_up_and_say_the_line_is_noisy() -> None:
    sim = connected(FakeClockSim())
    _noisy_down_line(sim, 0.7)  # a 6-byte ack survives about one time in 1,400
    start = sim.now
    sim.run(3.0)
    assert not sim.of(LinkDown)  # 3 s without a good frame, but damaged ones keep coming
    sim.run(7.5)
    downs = sim.of(LinkDown)
    assert downs, "never lost"
    t, event = downs[0]
    why = event.why  # type: ignore[attr-defined]
    assert why.startswith("no good frame from the board for ")
    assert "damaged frames arrived meanwhile, the line is too noisy" in why
    assert 3.0 < t - start <= 10.2


def test_true_silence_still_loses_the_link_after_one_second() -> None:
    sim = connected(FakeClockSim())
    sim.down.cut = True
    start = sim.now
    sim.run(2.0)
    ((t, event),) = sim.of(LinkDown)
    assert event.why == "no frame from the board for 1 s"  # type: ignore[attr-defined]
    assert t - start <= 1.1


def test_a_keepalive_behind_a_lost_frame_resends_it_and_the_window_stays_small() -> None:
    sim = connected(FakeClockSim())
    sim.up.cut = True  # the command is lost on its way
    handle = sim.submit(LcdText(0, 0, "hi"))
    sim.run(0.05)
    sim.up.cut = False
    most = 0
    for _ in range(150):
        sim.run(0.01)
        most = max(most, sim.host.in_flight)
    assert acked(sim, handle)
    # Pings behind the lost frame would each have taken a place in the window, refused.
    assert most == 1
    assert not sim.of(LinkDown)
