"""Stop-and-go on a lossy link (pilot/_lossy.py, job/bursts.py): only when reports come far
apart, the robot moves in bursts and the pilot's clock counts only the moving."""

from __future__ import annotations

import asyncio

import pytest
from pilot_helpers import GO, snap

from aksen_bridge.benchmarks.faults import _course, noise, run_case
from aksen_bridge.emulator import run_virtual
from aksen_bridge.job import run_on_emulator
from aksen_bridge.job.bursts import BurstStops
from aksen_bridge.pilot import LossyConfig, Pilot, PilotConfig, Profile
from aksen_bridge.protocol import SetMotors, encode_host_frame
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

BRISK = PilotConfig()


def _driving(config: PilotConfig, plan: str = "FF") -> Pilot:
    pilot = Pilot({"A": plan}, config)
    pilot.step(snap(0, dips=GO, middle=True, counts=(0, 0)))
    return pilot


def test_a_clean_stream_never_drives_in_bursts() -> None:
    pilot = _driving(BRISK)
    for t in range(20, 4000, 20):
        decision = pilot.step(snap(t, middle=True, counts=(0, 0)))
        assert decision.burst_ms is None
    # Every third report lost (27 ms apart on average; the 1 % link's 29) is no lossy link.
    t = 4000
    for gap in [20, 20, 40] * 60:
        t += gap
        assert pilot.step(snap(t, middle=True, counts=(0, 0))).burst_ms is None


def test_sparse_reports_switch_bursts_on_and_a_clean_stream_off_again() -> None:
    pilot = _driving(BRISK)
    t, bursts = 0, []
    for _ in range(40):  # a report every 60 ms: 3 % byte damage
        t += 60
        bursts.append(pilot.step(snap(t, middle=True, counts=(0, 0))).burst_ms)
    assert bursts[-1] == BRISK.lossy.burst_ms
    for _ in range(60):
        t += 20
        last = pilot.step(snap(t, middle=True, counts=(0, 0))).burst_ms
    assert last is None


def test_in_bursts_the_pilots_clock_counts_only_the_moving() -> None:
    # Reports 100 ms apart: the robot moves a 40 ms burst after each, so by board time 700 it
    # has moved about 280 ms, inside the crossing debounce (500 ms): the crossing the
    # counters show there is too early. With stop-and-go off it is 700 ms, past the debounce.
    results = {}
    for enabled in (True, False):
        config = PilotConfig(lossy=LossyConfig(enabled=enabled))
        pilot = _driving(config)
        for t in range(100, 700, 100):
            pilot.step(snap(t, middle=True, counts=(0, 0)))
        results[enabled] = pilot.step(snap(700, middle=True, counts=(1, 0))).progress.done
    assert results == {True: 0, False: 1}


def test_a_stop_in_bursts_is_marked_for_repeating() -> None:
    pilot = _driving(BRISK, "G")
    for t in range(60, 3000, 60):
        decision = pilot.step(snap(t, middle=True, counts=(0, 0)))
        if decision.motors == (0, 0) and decision.burst_ms is not None:
            assert decision.burst_ms == 0
            return
    pytest.fail("no stop decision in bursts")


def test_the_smooth_profile_bursts_too_and_the_seed_profile_never() -> None:
    for profile, expected in ((Profile.SMOOTH, 40), (Profile.SEED, None)):
        pilot = _driving(PilotConfig(profile=profile))
        for t in range(60, 3000, 60):
            last = pilot.step(snap(t, middle=True, counts=(0, 0)))
        assert last.burst_ms == expected, profile


class _Board:
    """Records what the burst machinery sends, with the loop's time."""

    def __init__(self) -> None:
        self.sent: list[tuple[float, tuple[int, int]]] = []

    def drive(self, left: int, right: int) -> None:
        self.sent.append((asyncio.get_running_loop().time(), (left, right)))


def test_a_burst_is_sent_again_while_it_lasts_then_stopped_until_the_next_decision() -> None:
    async def main() -> list[tuple[float, tuple[int, int]]]:
        board = _Board()
        bursts = BurstStops(board, Wiring(), 9600)  # type: ignore[arg-type]
        bursts.decided((7, 9), 40)
        await asyncio.sleep(0.12)
        bursts.decided((5, 5), None)  # a decision that holds: nothing more is sent
        await asyncio.sleep(0.1)
        return board.sent

    sent = run_virtual(main)
    frame = len(encode_host_frame(SetMotors(0, 0, 0), 0)) * 10 / 9600  # 8.3 ms
    times = [round(t, 4) for t, _ in sent]
    motors = [m for _, m in sent]
    # The decision again one, two and three frame times on (a fourth would end past the
    # burst), the stop at 40 ms and twice more a frame time apart, then every other frame time.
    assert motors[:3] == [(7, 9)] * 3
    assert times[:3] == [round(k * frame, 4) for k in (1, 2, 3)]
    assert all(m == (0, 0) for m in motors[3:])
    assert times[3:6] == [0.04, round(0.04 + frame, 4), round(0.04 + 2 * frame, 4)]
    assert times[6] == round(0.04 + 4 * frame, 4)
    assert max(times) < 0.12


def test_setups_that_were_lost_in_noise_at_3pct_now_reach_the_drive() -> None:
    # Seeds 0 and 2 lost the link while reports were still off (keepalives behind a lost
    # frame filled the window, then 1 s without a good frame), seed 8 its handshake (5 s of
    # damaged answers): every catalogue course failed alike. A short time limit ends each
    # run once it drives.
    for seed in (0, 2, 8):
        result, _ = asyncio.run(
            run_on_emulator(_course("seed-job"), seed=seed, faults=noise(0.03), time_limit_ms=300)
        )
        assert result.failure is not None and result.failure.startswith("time limit"), seed


@pytest.mark.slow
def test_a_whole_delivery_at_3pct_that_collided_before_now_delivers() -> None:
    # The single course, noise seed 6, 3 % of the bytes dropped and 3 % corrupted both ways:
    # before stop-and-go it hit barriers four times and a command ran 30 s.
    run = run_case(("single", 0.03, 6, True))
    assert run["success"], run["failure"]
    assert run["collisions"] == 0
    assert run["forged_accepted"] == 0 and run["applied_twice"] == 0
    assert run["max_command_age_ms"] is not None and run["max_command_age_ms"] <= 100
