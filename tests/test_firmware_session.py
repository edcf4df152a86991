"""What starts a host session on the C host build and what orders its setpoints, asserted on
the board's actuators and answers (the vector tests compare with BoardEnd; these say what the
board must do): the last motor deadline orders setpoints only until it has passed, so a fresh
setpoint after a long pause is applied; an IdentifyRequest that does not start 00 02 is refused
and synchronises nothing."""

from __future__ import annotations

from typing import Any

import pytest
from firmware_support import host_build, lockstep_board

from aksen_bridge.firmware import HostBuildProcess, MotorsEvent
from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    Ack,
    IdentifyRequest,
    Nak,
    NakCode,
    Ping,
    SetMotors,
    encode_board_frame,
    encode_host_frame,
)
from aksen_bridge.testing import c_steps, host_frame, python_steps, wire_crc

pytestmark = pytest.mark.parallel_safe

__all__ = ["host_build", "lockstep_board"]  # fixtures, imported so pytest finds them

SYNC = "00" + encode_host_frame(IdentifyRequest(3, 1), 0).hex()


def _motors(left: int, right: int, deadline_ms: int) -> str:
    return encode_host_frame(SetMotors(left, right, deadline_ms % DEADLINE_MODULO), 0).hex()


def _ping(seq: int) -> str:
    return encode_host_frame(Ping(), seq).hex()


def _run(board: HostBuildProcess, steps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The steps on the C board, checked against the Python reference too."""
    got = c_steps(board, steps)
    assert got == python_steps(steps)
    return got


def test_a_fresh_setpoint_after_a_long_pause_is_applied(lockstep_board: HostBuildProcess) -> None:
    """A setpoint taken, then none for 9 s of board time (Pings feed the watchdog), then a fresh
    one: 9 s is past half the 16,384 ms deadline window, so by the 14-bit arithmetic alone the
    fresh deadline would look older than the last one taken, and the board would ignore it."""
    steps: list[dict[str, Any]] = [
        {"boot": True},
        {"t": 0, "rx": SYNC},
        {"t": 10, "rx": _motors(5, -5, 110)},
        {"t": 20, "rx": _motors(2, 2, 105)},  # older than the last one, which has not passed
    ]
    seq = 1
    for t in range(200, 9001, 200):  # the watchdog's TTL is 300 ms
        steps.append({"t": t, "rx": _ping(seq)})
        seq += 1
    fresh = 9010 + 100
    assert not 0 < (fresh - 110) % DEADLINE_MODULO < DEADLINE_MODULO // 2  # looks older
    steps.append({"t": 9010, "rx": _motors(4, 4, fresh)})
    got = _run(lockstep_board, steps)
    assert got[2]["events"] == [MotorsEvent(5, -5)]
    assert got[3]["events"] == []
    pings = got[4:-1]
    assert all(s["events"] == [] for s in pings)  # fed: no watchdog stop during the pause
    assert pings[-1]["tx"] == encode_board_frame(Ack(seq - 1)).hex()
    assert got[-1]["events"] == [MotorsEvent(4, 4)]


def test_the_last_deadline_orders_setpoints_until_it_has_passed(
    lockstep_board: HostBuildProcess,
) -> None:
    """At its deadline's millisecond the last setpoint still orders the next ones; one
    millisecond later it orders nothing. The probe is 8192 ms ahead each time: in time, and
    not newer than the last deadline (half the window away)."""
    half = DEADLINE_MODULO // 2
    steps: list[dict[str, Any]] = [
        {"boot": True},
        {"t": 0, "rx": SYNC},
        {"t": 1, "rx": _motors(3, 3, 100)},
        {"t": 100, "rx": _motors(6, 6, 100 + half)},  # ignored: 100 has not passed
        {"t": 101, "rx": _motors(7, 7, 101 + half)},  # taken: 100 has passed, it orders nothing
        {"t": 102, "rx": _motors(8, 8, 101 + half)},  # a repeat of the last one taken: ignored
    ]
    got = _run(lockstep_board, steps)
    assert [s["events"] for s in got[2:]] == [[MotorsEvent(3, 3)], [], [MotorsEvent(7, 7)], []]


@pytest.mark.parametrize("first_two", [(0, 3), (1, 2), (2, 0), (0, 0)])
def test_identify_request_without_00_02_is_refused(
    lockstep_board: HostBuildProcess, first_two: tuple[int, int]
) -> None:
    """Refused out_of_range (NAK seq 0: it has no seq byte), and nothing is synchronised: a
    Ping is still not_synced, and after a good IdentifyRequest the next seq is the good one's
    (1), not the refused one's (200: seq 1 would be a gap)."""
    bad = host_frame(0x01, None, bytes((*first_two, 3, 200)))
    good = encode_host_frame(IdentifyRequest(3, 1), 0).hex()
    steps: list[dict[str, Any]] = [
        {"boot": True},
        {"t": 0, "rx": "00" + bad},
        {"t": 1, "rx": _ping(200)},
        {"t": 2, "rx": good + bad},
        {"t": 3, "rx": _ping(1)},
    ]
    got = _run(lockstep_board, steps)
    nak = encode_board_frame(Nak(0, NakCode.OUT_OF_RANGE, wire_crc(bad))).hex()
    assert got[1]["tx"] == nak
    not_synced = Nak(200, NakCode.NOT_SYNCED, wire_crc(_ping(200)))
    assert got[2]["tx"] == encode_board_frame(not_synced).hex()
    assert got[3]["tx"].endswith(nak)  # after the good one's Identify
    assert got[4]["tx"] == encode_board_frame(Ack(1)).hex()
