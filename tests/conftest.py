"""Shared test helpers: the golden vectors, the seed course string and random valid courses."""

from __future__ import annotations

import json
import random
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import strategies as st

from aksen_bridge.courses import Course
from aksen_bridge.protocol import SensorReport

ROOT = Path(__file__).resolve().parent.parent
VECTORS = ROOT / "tests" / "vectors"
sys.path.insert(0, str(VECTORS))

SEED_CELLS = "xxFxFxxx..x..xF.x.x.Fx.x...xx.x..xxx..x..xx...x.xxx..x.xF..x..Fx..x..x"


def load_vectors(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((VECTORS / name).read_text(encoding="utf-8"))
    return data


@st.composite
def courses(draw: st.DrawFn, max_side: int = 7) -> Course:
    """A valid course of any size up to ``max_side``, with a start on a free crossing."""
    columns = draw(st.integers(2, max_side))
    rows = draw(st.integers(2, max_side))
    cells = draw(
        st.lists(st.sampled_from("x...FF"), min_size=columns * rows, max_size=columns * rows)
    )
    for i, ch in enumerate(cells):  # stations sit on the border
        row, col = divmod(i, columns)
        if ch == "F" and 0 < row < rows - 1 and 0 < col < columns - 1:
            cells[i] = "."
    start = draw(st.integers(0, columns * rows - 1))
    cells[start] = "."
    return Course(cells="".join(cells), columns=columns, rows=rows, start=start)


def random_report(rng: random.Random) -> SensorReport:
    """A valid sensor report of six channels with random values and no flags set."""
    # getrandbits and randbytes draw the same uniform values as randrange would for these
    # power-of-two ranges, at a fraction of its cost: the damage campaigns make millions.
    return SensorReport(
        time_ms=rng.getrandbits(16),
        ack=rng.getrandbits(8),
        dips=rng.getrandbits(4),
        watchdog_hold=False,
        estop_hold=False,
        rx_error=False,
        digital=rng.getrandbits(8),
        analog=tuple(rng.randbytes(6)),
    )


# The fast tier (`make test-fast`, ``-m "not slow"``) is for the edit-test loop and must stay
# under a minute. These tests are not slow one by one, but each took 0.7 s or more of that
# tier on this 2-core machine (``pytest -m "not slow" --durations=90``; the later ones 1.2 s or
# more on 2026-12-17's slower machine), together over 130 s of it: mostly real ptys, real
# processes, real time and whole lockstep deliveries. They run in `make test` (CI) as before.
# A name here that no longer matches a test fails the collection, so the list cannot rot.
FAST_TIER_EVICTED = {
    "tests/test_cli_check.py::test_a_silent_port_is_nothing_answers",
    "tests/test_cli_check.py::test_check_against_the_c_stub_host_build",
    "tests/test_cli_check.py::test_check_against_the_emulator_behind_a_pty",
    "tests/test_cli_check.py::test_garbage_is_bytes_but_no_valid_frame",
    "tests/test_cli_check.py::test_no_permission_names_the_dialout_group",
    "tests/test_cli_plan.py::test_console_script_runs_in_a_subprocess",
    "tests/test_cli_usage.py::test_a_pyserial_url_that_is_not_a_board",
    "tests/test_cli_usage.py::test_a_second_emulator_on_one_link_is_refused",
    "tests/test_contract.py::test_the_watchdog_stops_the_motors_when_the_host_falls_silent",
    "tests/test_dashboard.py::test_off_loopback_the_page_asks_for_the_token_once_then_calls_with_it",
    "tests/test_emulator_bench.py::test_emulator_benchmark_quick",
    "tests/test_emulator_pty.py::test_board_to_host_pacing_is_the_baud_rate",
    "tests/test_emulator_pty.py::test_host_to_board_pacing_is_the_baud_rate",
    "tests/test_emulator_pty.py::test_pulled_cable_closes_the_pty_and_it_comes_back_at_the_link",
    "tests/test_emulator_pty.py::test_pyserial_opens_the_pty_and_gets_reports",
    "tests/test_emulator_stub_boards.py::test_emulate_serves_the_c_board_on_a_pty",
    "tests/test_emulator_stub_boards.py::test_ucsim_board_drives_start_crossing_turn_in_real_time",
    "tests/test_firmware_build.py::test_a_build_waits_while_another_holds_its_tree_then_builds",
    "tests/test_firmware_host_pty.py::test_conversation_over_pty",
    "tests/test_firmware_link_order.py::test_a_library_whose_own_table_covers_0x0023_is_refused",
    "tests/test_firmware_link_order.py::test_the_library_build_links_and_rebuilds_when_aksen_lib_changes",
    "tests/test_firmware_ucsim.py::test_conversation_in_s51",
    "tests/test_firmware_ucsim.py::test_watchdog_stops_the_motors_while_the_main_loop_stalls",
    "tests/test_host_end_noise.py::test_no_stale_duplicate_or_forged_motor_command_is_applied",
    "tests/test_job.py::test_a_lockstep_job_is_deterministic",
    "tests/test_job.py::test_a_signal_stops_the_robot_first_then_prints_the_partial_result",
    "tests/test_job.py::test_bad_input_is_one_line_and_exit_2",
    "tests/test_job.py::test_noise_on_the_wire_is_retransmitted_and_the_job_still_succeeds",
    "tests/test_job.py::test_progress_lines_name_commands_and_deliveries",
    "tests/test_job.py::test_run_json_has_the_documented_keys_and_exit_0",
    "tests/test_job.py::test_run_on_a_course_with_nothing_reachable_succeeds_with_an_empty_job",
    "tests/test_job.py::test_the_link_reconnects_when_the_cable_is_pulled_and_plugged_back",
    "tests/test_job.py::test_the_real_robot_path_over_a_pty_against_the_emulator_in_lockstep",
    "tests/test_job.py::test_where_the_time_over_the_bound_goes_names_the_commands_that_took_it",
    "tests/test_link.py::test_a_healthy_board_with_reports_off_is_never_lost",
    "tests/test_link.py::test_a_hundred_failed_handshakes_leak_no_task_on_a_pty",
    "tests/test_link.py::test_a_hundred_failed_handshakes_leak_no_task_on_the_pipe",
    "tests/test_pilot_reverse.py::test_a_w_before_f_still_spins_round_at_the_wall",
    "tests/test_pilot_trim.py::test_a_robot_with_a_30_percent_weaker_wheel_backs_out_straight_and_delivers",
    "tests/test_pilot_trim.py::test_before_its_first_straight_run_a_30_percent_weaker_wheel_backs_out_trimmed",
    "tests/test_pilot_trim.py::test_the_robot_the_timings_were_tuned_on_backs_out_untrimmed",
    "tests/test_protocol_properties.py::test_100k_corrupted_frames_accepted_only_as_crc_strength_allows",
    "tests/test_reliability.py::test_a_delivery_under_one_percent_noise_succeeds",
    "tests/test_reliability.py::test_under_byte_noise_nothing_stale_twice_or_forged_reaches_the_motors",
    "tests/test_run_all.py::test_a_failure_in_any_phase_fails_the_run",
    "tests/test_run_all.py::test_a_phase_that_collected_nothing_fails_the_run",
    "tests/test_run_all.py::test_each_test_runs_once_in_its_phase_and_the_parallel_output_comes_last",
    "tests/test_service_api.py::test_a_token_is_needed_off_loopback",
    "tests/test_service_api.py::test_the_docs_page_renders_the_document_in_a_browser",
    "tests/test_service_missions.py::test_an_estop_racing_a_drive_wins",
    "tests/test_service_missions.py::test_estop_during_a_mission_stops_the_board_and_latches",
    "tests/test_service_missions.py::test_manual_driving_stops_at_its_ttl_without_a_resend",
    "tests/test_service_process.py::test_bad_command_lines_are_one_line_and_exit_2",
    "tests/test_service_process.py::test_off_loopback_a_token_is_made_once_stored_0600_and_required",
    "tests/test_service_process.py::test_on_a_serial_port_the_boards_own_start_starts_a_ready_mission",
    "tests/test_service_process.py::test_queue_and_history_survive_sigkill_and_a_running_mission_is_interrupted",
    "tests/test_service_process.py::test_sigterm_stops_the_motors_interrupts_and_closes_sockets",
    "tests/test_service_ws.py::test_a_slow_client_is_cut_off_and_nothing_else_slows",
    "tests/test_ucsim_delivery.py::test_the_ucsim_board_keeps_to_the_wall_clock",
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    seen: set[str] = set()
    for item in items:
        name = item.nodeid.split("[", 1)[0]
        if name in FAST_TIER_EVICTED:
            item.add_marker(pytest.mark.slow)
            seen.add(name)
    selected_files = {item.nodeid.split("::", 1)[0] for item in items}
    missing = sorted(n for n in FAST_TIER_EVICTED - seen if n.split("::", 1)[0] in selected_files)
    if missing:
        raise pytest.UsageError(f"conftest FAST_TIER_EVICTED names no test: {missing}")
