"""The drive's judge of a report stream too thin to drive on."""

from __future__ import annotations

import re

import pytest

from aksen_bridge.job.link_health import ReportLoss

pytestmark = pytest.mark.parallel_safe


def _feed(loss: ReportLoss, every_ms: int, until_ms: int, start: int = 0) -> str | None:
    verdict = None
    for t in range(start, until_ms, every_ms):
        verdict = loss.note(t, t // every_ms) or verdict
    return verdict


def test_a_full_stream_and_a_lossy_one_drive_on() -> None:
    assert _feed(ReportLoss(20), 20, 20_000) is None
    assert _feed(ReportLoss(20), 60, 20_000) is None  # a third arrives: 3 % byte damage
    # One in five: the worst 4 s a 3 % delivery showed (21 %) still drives, in bursts.
    assert _feed(ReportLoss(20), 100, 20_000) is None


def test_a_stream_that_thins_out_below_the_floor_stops_the_drive() -> None:
    loss = ReportLoss(20)
    assert _feed(loss, 20, 5000) is None
    verdict = None
    arrived = 250
    for t in range(5000, 12_000, 140):  # one report in seven (10 % damage: one in fifty)
        arrived += 1
        verdict = verdict or loss.note(t, arrived)
    # It stops as soon as the window holds too few, before it has thinned to one in seven.
    assert verdict is not None
    pattern = r"link too noisy: 1[0-4]% of the reports arrived over the last 4 s"
    assert re.match(pattern, verdict)
    assert "at least 15% needed" in verdict


def test_no_verdict_before_a_whole_window() -> None:
    loss = ReportLoss(20)
    assert loss.note(0, 1) is None
    assert loss.note(3000, 2) is None  # two reports in 3 s, but the window is 4 s


def test_reports_the_loop_missed_but_the_link_received_count() -> None:
    # The loop took one report in seven (it fell behind), the link received them all.
    loss = ReportLoss(20)
    verdict = None
    for t in range(0, 12_000, 140):
        verdict = verdict or loss.note(t, t // 20)
    assert verdict is None
