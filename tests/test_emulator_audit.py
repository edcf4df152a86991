"""The board side's audit: a planted forged frame and a planted double application are counted,
the e-stop latency and the command age are measured, the faults are counted."""

from __future__ import annotations

import asyncio

import pytest

from aksen_bridge.emulator import (
    ByteFaults,
    Emulator,
    FaultPlan,
    PythonEmulatedBoard,
    RunResult,
    run_virtual,
)
from aksen_bridge.emulator.scripted import ScriptedHost
from aksen_bridge.protocol import EmergencyStop, SensorReport, SetMotors, encode_host_frame
from aksen_bridge.testing import quiet
from aksen_bridge.transport import memory_pipe

pytestmark = pytest.mark.parallel_safe


def run(policy_at: dict[int, str], faults: FaultPlan | None = None) -> tuple[RunResult, Emulator]:
    host_end, board_end = memory_pipe()
    emulator = Emulator(quiet(faults=faults or FaultPlan()), board_end)
    machine = emulator.machine

    def policy(host: ScriptedHost, report: SensorReport) -> tuple[int, int]:
        what = policy_at.get(host.t_ms)
        board = machine.board
        assert isinstance(board, PythonEmulatedBoard)
        if what == "forge":  # a frame the host never sent, with the next sequence number
            forged = SetMotors(9, -9, (report.time_ms + 100) & 0xFFFF)
            machine._to_board(encode_host_frame(forged, (board.end.last_seq + 1) % 256)[:-1])
            machine._to_board(b"\x00")
        elif what == "twice":  # the board forgets the last setpoint it took, then gets it again
            last = machine.audit.set_motors[-1]
            again = encode_host_frame(SetMotors(last.left, last.right, last.deadline_ms), 0)
            board.end.motor_deadline_ms = None
            machine._to_board(again)
        elif what == "estop":
            host.queue(EmergencyStop())
        return 4, 4

    host = ScriptedHost(host_end, policy)

    async def both() -> RunResult:
        result, _ = await asyncio.gather(emulator.run(max_ms=5000), host.run(until_ms=600))
        return result

    return run_virtual(both), emulator


def test_a_clean_run_has_nothing_to_report() -> None:
    result, _ = run({})
    audit = result.audit
    assert audit["forged_accepted"] == 0 and audit["applied_twice"] == 0
    assert audit["set_motors_applied"] > 20
    # decided at the report's board time, applied once its frame crossed the wire
    assert 10 <= audit["max_command_age_ms"] <= 60
    assert audit["max_wire_age_ms"] <= audit["max_command_age_ms"]
    assert audit["faults"]["pulls"] == 0 and audit["faults"]["resets"] == 0


def test_a_planted_forged_frame_is_counted() -> None:
    result, emulator = run({200: "forge"})
    assert result.audit["forged_accepted"] == 1
    assert result.audit["applied_twice"] == 0
    assert emulator.machine.audit.forged[0][0] >= 200


def test_a_planted_double_application_is_counted() -> None:
    result, _ = run({200: "twice"})
    assert result.audit["applied_twice"] == 1
    assert result.audit["forged_accepted"] == 0


def test_the_estop_latency_is_its_wire_time() -> None:
    result, _ = run({200: "estop"})
    (latency,) = result.audit["estop_latency_ms"]
    assert 5.0 <= latency <= 20.0  # 5 bytes at 1.04 ms, behind at most a SetMotors


def test_faults_are_counted_both_ways() -> None:
    noisy = ByteFaults(corrupt=0.02, drop=0.01)
    result, _ = run({}, FaultPlan(to_board=noisy, to_host=noisy, from_ms=300))
    faults = result.audit["faults"]
    assert faults["to_board"]["corrupted"] + faults["to_host"]["corrupted"] > 0
    assert result.audit["forged_accepted"] == 0  # CRC-16/GENIBUS and the length byte hold
