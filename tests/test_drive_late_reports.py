"""A report read late (the host was busy) never moves the robot: the drive stops it instead."""

from __future__ import annotations

import time

from aksen_bridge.board import Board
from aksen_bridge.job.drive import LateReports
from aksen_bridge.link import LinkSettings
from aksen_bridge.testing import EmulatorThread, quiet


def test_a_report_past_the_age_stops_the_motors_and_a_fresh_one_does_not() -> None:
    guard = LateReports(80)
    assert guard.motors(0.02, (6, 6)) == (6, 6)
    assert guard.motors(0.2, (6, 6)) == (0, 0)
    assert guard.motors(0.2, (0, 0)) == (0, 0)  # a stop is no late motion
    assert guard.count == 1


async def test_a_stalled_host_sees_the_true_age_of_the_reports_queued_behind_it() -> None:
    # Real time over a pty: the host blocks its loop for 250 ms (a busy laptop) while the
    # board goes on reporting every 20 ms. The reports read after the stall come in one batch;
    # their board times say how old each is against the newest, not the moment the link
    # happened to read them.
    with EmulatorThread(quiet(clock="realtime")) as bg:
        async with Board.open(bg.port.path, settings=LinkSettings()) as board:
            await board.configure_reports(20, (0, 1, 2))
            guard = LateReports(board.link.settings.max_report_age_ms)
            ages: list[float] = []
            wanted: list[tuple[int, int]] = []
            stalled_at: int | None = None
            async for report in board.reports():
                ages.append(board.link.report_age_s(report))
                wanted.append(guard.motors(ages[-1], (3, 3)))
                if len(ages) == 15:
                    stalled_at = len(ages)
                    time.sleep(0.25)
                if len(ages) == 40:
                    break
    assert stalled_at is not None
    before, after = ages[5:stalled_at], ages[stalled_at : stalled_at + 5]
    assert max(before) < 0.08, before  # a healthy loop reads them within the age
    assert max(after) > 0.15, after  # the first ones read after the stall are that old
    assert wanted[stalled_at] == (0, 0)  # and move nothing
    assert wanted[-1] == (3, 3)  # until the loop has caught up with fresh ones
    assert 1 <= guard.count <= 20
