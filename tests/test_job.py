"""Whole delivery jobs through the real stack: planner -> pilot -> Board API -> link -> bytes ->
emulator, and back. The acceptance runs of issue 6 live here."""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from typing import Any

import pytest

from aksen_bridge.courses import catalogue
from aksen_bridge.emulator import BoardReset, ByteFaults, FaultPlan
from aksen_bridge.job import JobResult, run_direct, run_on_emulator

PROFILES = ("brisk", "smooth", "seed")
# The seed profile, faithful to the seed document, backs with its bang-bang follow and its
# sensor row trailing, which is unstable (docs/pilot.md, `seed`): its rate is a figure, like
# its noisy seeds' below, so it has a test of its own.
CASES = [(c, s, p) for c in catalogue.names() for s in "AB" for p in PROFILES if p != "seed"]
# 20 noise seeds per profile here; the 100-seed figures are the pilot benchmark's
# (docs/benchmarks.md), so no test comes near its timeout.
SEEDS = range(20)


def _run(course: str, start: str, profile: str, seed: int = 0) -> dict[str, Any]:
    """One delivery on the direct lockstep driver: the same runs as the asyncio lockstep's (the
    host end, the control loop and the emulator are the same objects; tests/test_lockstep_direct.py
    holds the two equal), in about two thirds of the time. Every run of this module is its own
    test, or one of a small group, so the parallel workers of `make test` share them out; and
    every run is held to the physical limit (docs/pilot.md), whatever else its test asks."""
    result, _ = run_direct(catalogue.course(course, start), profile=profile, seed=seed)
    run = result.to_dict()
    _assert_within_the_bound(run, (course, start, profile, seed))
    return run


def _assert_within_the_bound(run: dict[str, Any], case: tuple[str, str, str, int]) -> None:
    """No finished mission beats the bound of its plan, and where the time over it went covers
    the whole mission and the whole bound, every command of the plan once."""
    if run["mission_time_s"] is None:
        return
    assert run["bound_s"] is not None, case
    assert run["mission_time_s"] >= run["bound_s"], (case, run["mission_time_s"], run["bound"])
    # No ratio where the plan is empty (sealed: no station to drive to, a zero bound).
    assert run["time_over_bound"] is None or run["time_over_bound"] >= 1.0, case
    rows = run["over_bound"]
    assert sum(row["time_s"] for row in rows) == pytest.approx(run["mission_time_s"], abs=0.01)
    assert sum(row["bound_s"] for row in rows) == pytest.approx(run["bound_s"], abs=0.01)
    letters = "".join(row["commands"] * row["count"] for row in rows)
    assert sorted(letters) == sorted(run["commands"]), case


def _why(run: dict[str, Any]) -> str:
    return (
        f"{run['failure']}; delivered {run['delivered']}, missed {run['missed']}, "
        f"collisions {run['collisions'][:2]}"
    )


def _reachable(course: str, start: str, run: dict[str, Any]) -> set[int]:
    targets = set(catalogue.course(course, start).targets)
    return targets - {u["station"] for u in run["unreachable"]}


@pytest.mark.parallel_safe
@pytest.mark.slow
@pytest.mark.parametrize(("course", "start", "profile"), CASES)
def test_every_catalogue_course_both_starts_both_profiles(
    course: str, start: str, profile: str
) -> None:
    run = _run(course, start, profile)
    assert run["success"], _why(run)
    assert set(run["delivered"]) == _reachable(course, start, run)
    assert run["collisions"] == []


@pytest.mark.parallel_safe
@pytest.mark.slow
def test_the_seed_profile_delivers_all_but_at_most_one_catalogue_course_start() -> None:
    runs = {(c, s): _run(c, s, "seed") for c in catalogue.names() for s in "AB"}
    failed = {case: _why(r) for case, r in runs.items() if not r["success"]}
    assert len(failed) <= 1, failed
    for (course, start), run in runs.items():
        assert run["collisions"] == [], (course, start)
        if run["success"]:
            assert set(run["delivered"]) == _reachable(course, start, run), (course, start)
        else:  # a robot that lost its way stopped: it did not claim a delivery it missed
            assert "stopped" in run["failure"], run["failure"]


@pytest.mark.parallel_safe
@pytest.mark.slow
def test_smooth_succeeds_on_at_least_19_of_20_noisy_seeds() -> None:
    runs = {s: _run("seed", "A", "smooth", s) for s in SEEDS}
    failed = {s: _why(r) for s, r in runs.items() if not r["success"]}
    assert len(failed) <= 1, failed


@pytest.mark.parallel_safe
@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_brisk_succeeds_on_every_one_of_20_noisy_seeds(seed: int) -> None:
    run = _run("seed", "A", "brisk", seed)
    assert run["success"], _why(run)


@pytest.mark.parallel_safe
@pytest.mark.slow
def test_seed_profile_rate_on_the_same_seeds_is_measured() -> None:
    # Its rate is a figure (docs/pilot.md, the pilot benchmark), not a promise; the floor only
    # catches a regression that breaks it outright.
    ok = sum(_run("seed", "A", "seed", s)["success"] for s in SEEDS)
    assert ok >= 14, ok


@pytest.mark.parallel_safe
def test_a_planted_run_faster_than_its_bound_is_caught() -> None:
    """The bound check every run above passes fails on a run that beats its bound, and on one
    whose time over the bound leaves a command out."""
    run = _run("seed-job", "B", "brisk")
    fast = dict(run, mission_time_s=run["bound_s"] * 0.99)
    with pytest.raises(AssertionError):
        _assert_within_the_bound(fast, ("seed-job", "B", "brisk", 0))
    short = dict(run, over_bound=run["over_bound"][1:])
    with pytest.raises(AssertionError):
        _assert_within_the_bound(short, ("seed-job", "B", "brisk", 0))


@pytest.mark.parallel_safe
def test_where_the_time_over_the_bound_goes_names_the_commands_that_took_it() -> None:
    """A second more at the claw shows on the station's G, not spread over the drive."""
    from aksen_bridge.config import RobotConfig
    from aksen_bridge.pilot import PilotConfig
    from aksen_bridge.pilot.config import BRISK

    course = catalogue.course("seed-job", "A")
    slow = RobotConfig(pilot=PilotConfig(brisk=BRISK.model_copy(update={"claw_stop_ms": 1075})))
    runs = [
        asyncio.run(run_on_emulator(course, config=config, seed=1, direct=True))[0]
        for config in (None, slow)
    ]
    assert all(run.success and run.over_bound for run in runs)
    quick, held = ({row["commands"]: row for row in run.over_bound or []} for run in runs)
    assert quick.keys() == held.keys() and "LG" in quick  # the one station, driven into
    assert held["LG"]["over_s"] - quick["LG"]["over_s"] == pytest.approx(1.0, abs=0.05)
    assert held["LG"]["bound_s"] == quick["LG"]["bound_s"]
    # The rest of the drive is the same but for where the noise falls after the longer stop.
    others = [key for key in quick if key != "LG"]
    assert sum(abs(held[k]["over_s"] - quick[k]["over_s"]) for k in others) < 0.5
    assert runs[1].summary().count("most over the limit: LG x1 ") == 1


@pytest.mark.parallel_safe
def test_a_lockstep_job_is_deterministic() -> None:
    course = catalogue.course("seed-job", "A")
    a, _ = asyncio.run(run_on_emulator(course, seed=5))
    b, _ = asyncio.run(run_on_emulator(course, seed=5))
    assert a.success, a.failure
    host_side = ("wall_time_s", "cycle_cpu_us", "link")  # wall clock and CPU, not the run
    assert {k: v for k, v in a.to_dict().items() if k not in host_side} == {
        k: v for k, v in b.to_dict().items() if k not in host_side
    }
    assert a.link["frames_rx"] == b.link["frames_rx"]


@pytest.mark.parallel_safe
def test_noise_on_the_wire_is_retransmitted_and_the_job_still_succeeds() -> None:
    noisy = ByteFaults(drop=0.002, corrupt=0.002)
    faults = FaultPlan(to_board=noisy, to_host=noisy)
    result, _ = asyncio.run(
        run_on_emulator(catalogue.course("seed-job", "A"), seed=2, faults=faults)
    )
    assert result.success, result.failure
    assert result.link["rx_errors_total"] > 0
    assert result.link["retransmits"] > 0 or result.link["board_rx_errors"] > 0


@pytest.mark.parallel_safe
def test_a_board_reset_mid_run_fails_the_mission_and_claims_nothing_after_it() -> None:
    # After a reset the robot's position is unknown to the host: the mission must end, say
    # where, and count only what the world saw delivered before the reset.
    faults = FaultPlan(resets=(BoardReset(at_ms=8_000),))
    result, emulator = asyncio.run(
        run_on_emulator(catalogue.course("seed-job", "A"), seed=1, faults=faults)
    )
    assert result.link["resets"] == 1
    assert not result.success
    assert result.failure is not None
    assert result.failure.startswith("board reset at command ")
    assert result.failure.endswith("; position unknown")
    done, total = result.failure.split("command ")[1].split(";")[0].split(" of ")
    assert int(total) == result.commands_total and int(done) == result.commands_done + 1
    before = [e.cell for e in emulator.world.deliveries if e.t_ms < 8_000]
    assert result.delivered == before
    assert emulator.world.collisions == []


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "aksen_bridge.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parallel_safe
def test_run_json_has_the_documented_keys_and_exit_0() -> None:
    proc = _cli("run", "--course", "single", "--start", "A", "--lockstep", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    for key in (
        "success",
        "delivered",
        "missed",
        "collisions",
        "sim_time_s",
        "wall_time_s",
        "commands_done",
    ):
        assert key in data
    assert data["success"] is True
    assert data["delivered"] == list(catalogue.course("single", "A").targets)
    assert "commands" in proc.stderr  # progress goes to stderr


@pytest.mark.parallel_safe
def test_run_on_a_course_with_nothing_reachable_succeeds_with_an_empty_job() -> None:
    proc = _cli("run", "--course", "sealed", "--start", "A", "--lockstep", "--json", "--quiet")
    data = json.loads(proc.stdout)
    assert proc.returncode == 0 and data["delivered"] == [] and data["unreachable"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--map", "xx", "--start", "A", "--lockstep"], "course has 2 cells, expected 70"),
        (
            ["--course", "seed", "--start", "A", "--port", "/dev/no-such-tty"],
            "cannot open /dev/no-such-tty",
        ),
        (["--course", "nope", "--start", "A"], "no course named 'nope'"),
        (
            ["--course", "seed", "--start", "A", "--port", "/dev/x", "--lockstep"],
            "need the emulator",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], message: str) -> None:
    proc = _cli("run", *args)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parallel_safe
def test_job_result_summary_names_what_was_missed() -> None:
    result = JobResult(
        success=False,
        delivered=[2],
        missed=[14],
        unreachable=[],
        collisions=[],
        sim_time_s=1.0,
        wall_time_s=0.1,
        commands_done=3,
        commands_total=9,
        commands="FLG",
        start="A",
        profile="smooth",
        strategy="fast",
        board="emulator",
        failure="line lost at cell 8",
    )
    text = result.summary()
    assert "FAILED" in text and "missed: [14]" in text and "line lost at cell 8" in text


@pytest.mark.slow
def test_whole_deliveries_in_real_time_over_a_pty_at_9600_baud_clean_and_at_1pct_noise() -> None:
    # Slow by nature (the robot needs ~110 s of real time), but the runs that put pyserial, the
    # pty and the wire pacing under a whole job. They wait on the wire, not the CPU, so the noisy
    # one runs beside the clean one in a process of its own: one run's time for both.
    from concurrent.futures import ProcessPoolExecutor

    from aksen_bridge.benchmarks.faults import run_case

    with ProcessPoolExecutor(max_workers=1) as pool:
        noisy = pool.submit(run_case, ("seed", 0.01, 0, False))
        result, _ = asyncio.run(run_on_emulator(catalogue.course("seed", "A"), lockstep=False))
        at_1pct = noisy.result(timeout=600)
    assert result.success, result.failure
    assert result.delivered == [56, 2, 14] or sorted(result.delivered) == [2, 14, 56]
    assert "pty" in result.board
    assert result.link["reports"] > 0.9 * result.sim_time_s * 50  # 50 Hz, a few lost at most
    # 1 % of the bytes dropped and 1 % corrupted, both ways (issue 9's real-time case).
    assert at_1pct["success"], at_1pct["failure"]
    assert at_1pct["collisions"] == 0
    assert at_1pct["forged_accepted"] == 0 and at_1pct["applied_twice"] == 0
    assert at_1pct["max_command_age_ms"] is not None and at_1pct["max_command_age_ms"] <= 100
    assert at_1pct["retransmits"]  # the noise really hit the commands


async def test_the_link_reconnects_when_the_cable_is_pulled_and_plugged_back(tmp_path) -> None:  # type: ignore[no-untyped-def]
    # The emulator closes the pty (reads fail as when a USB adapter is unplugged) and makes a
    # new one at the same symlink 400 ms later; the link must find it again by itself.
    from aksen_bridge.board import Board
    from aksen_bridge.emulator import CablePull, Scenario, emulate_on_pty
    from aksen_bridge.link import LinkSettings

    plan = FaultPlan(cable_pulls=(CablePull(at_ms=1000, duration_ms=400),))
    scenario = Scenario(course=catalogue.course("seed", "A"), clock="realtime", faults=plan)
    settings = LinkSettings(reconnect_initial_s=0.05, reconnect_max_s=0.4)
    link = tmp_path / "aksen_tty"
    async with (
        emulate_on_pty(scenario, link=link, max_ms=20_000),
        Board.open(str(link), settings=settings) as board,
    ):
        await board.configure_reports(20, (0, 2, 4))
        seen_gap = False
        async for report in board.reports():
            board.drive(0, 0)
            if board.stats.reconnects >= 1:
                seen_gap = True
            if seen_gap and report.analog:
                break
        await board.set_motors(2, 2)
        assert board.stats.reconnects >= 1
        assert board.stats.handshakes >= 2


@pytest.mark.parallel_safe
def test_deliveries_done_counts_the_drop_gs_behind_the_robot() -> None:
    from aksen_bridge.job.progress import deliveries_done
    from aksen_bridge.planner import plan

    p = plan(catalogue.course("seed", "A"))
    first_g = p.commands.index("G")
    assert deliveries_done(p, first_g) == []
    assert deliveries_done(p, first_g + 1) == [p.stations[0]]
    assert deliveries_done(p, len(p.commands)) == list(p.stations)


def test_progress_lines_name_commands_and_deliveries() -> None:
    import io

    from aksen_bridge.job import ProgressPrinter

    out = io.StringIO()
    result, _ = asyncio.run(
        run_on_emulator(catalogue.course("single", "A"), on_progress=ProgressPrinter(stream=out))
    )
    assert result.success
    text = out.getvalue()
    assert "waiting, start A" in text and "driving" in text and "done" in text
    assert f"commands {result.commands_total - 1}/{result.commands_total}" in text


async def test_the_real_robot_path_over_a_pty_against_the_emulator_in_lockstep() -> None:
    # run_on_board is what `run --port` does with a robot; the emulator, in lockstep behind a
    # pty, stands in for it so the whole job takes a second instead of the robot's 41.
    from aksen_bridge.emulator import Emulator, Scenario, emulate_on_pty, run_virtual_in_thread
    from aksen_bridge.job import run_on_board

    course = catalogue.course("single", "A")

    async def job() -> tuple[JobResult, Emulator, str]:  # lockstep: on the virtual clock
        scenario = Scenario(course=course, clock="lockstep")
        async with emulate_on_pty(scenario, max_ms=120_000) as emu:
            assert emu.port is not None
            path = emu.port.path
            return await run_on_board(path, course, start="A", progress=False), emu, path

    result, emu, path = await run_virtual_in_thread(job)
    assert emu.result is not None
    assert result.success, result.failure
    assert result.board == path
    assert result.delivered == [3] == [e.cell for e in emu.result.deliveries]
    assert result.link["reports"] > 1000


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT", "SIGHUP"])
def test_a_signal_stops_the_robot_first_then_prints_the_partial_result(sig: str) -> None:
    import signal
    import time

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "aksen_bridge.cli",
            "run",
            "--course",
            "seed",
            "--start",
            "A",
            "--json",
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4.0)  # real time over the pty: the robot is driving by now
    proc.send_signal(getattr(signal, sig))
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + getattr(signal, sig), err
    result = json.loads(out)
    assert result["success"] is False
    assert result["failure"] == f"stopped by {sig}"
    assert result["collisions"] == []
    assert 0 < result["sim_time_s"] < 30


@pytest.mark.parallel_safe
def test_a_robot_wired_with_its_motors_swapped_delivers_when_the_wiring_says_so() -> None:
    # The pilot thinks in wheels, the board in ports: the drive maps one to the other by the
    # wiring, as the emulator's world applies them (a robot with the plugs the other way round).
    from aksen_bridge.config import RobotConfig
    from aksen_bridge.wiring import Wiring

    swapped = RobotConfig(wiring=Wiring(motor_left=1, motor_right=0))
    result, _ = asyncio.run(run_on_emulator(catalogue.course("single", "A"), config=swapped))
    assert result.success, result.failure


@pytest.mark.parallel_safe
def test_one_port_for_both_motors_is_refused_by_name() -> None:
    from pydantic import ValidationError

    from aksen_bridge.wiring import Wiring

    with pytest.raises(ValidationError, match="motor_left and motor_right are both port 1"):
        Wiring(motor_left=1, motor_right=1)
