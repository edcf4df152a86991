"""The C host build gives the same bytes out as the Python BoardEnd for the same bytes in: the
golden conversations of tests/vectors/, every host-to-board frame and error case of the vectors
played after a handshake, and seeded random conversations."""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Any

import pytest
from firmware_support import host_build, lockstep_board

from aksen_bridge.firmware import HostBuildProcess
from aksen_bridge.protocol import (
    DEADLINE_MODULO,
    HOST_MESSAGES,
    Command,
    ConfigureReports,
    EmergencyStop,
    IdentifyRequest,
    LcdClear,
    LcdText,
    Ping,
    Release,
    SetLeds,
    SetMotors,
    SetServo,
    SetWatchdog,
    encode_host_frame,
)
from aksen_bridge.testing import SENSORS, c_steps, events_for, host_frame, python_steps

pytestmark = pytest.mark.parallel_safe

__all__ = ["host_build", "lockstep_board"]  # fixtures, imported so pytest finds them

VECTORS = Path(__file__).resolve().parent / "vectors"
_BY_NAME = {cls.__name__: cls for cls in HOST_MESSAGES.values()}
SYNC = "00" + encode_host_frame(IdentifyRequest(3, 1), 0).hex()


def _load(name: str) -> dict[str, Any]:
    path = VECTORS / name
    if not path.exists():
        pytest.fail(f"{path} is missing: the golden vectors come from tests/vectors/generate.py")
    data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return data


def _command(fields: dict[str, Any]) -> Command:
    args = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items() if k != "type"}
    command: Command = _BY_NAME[fields["type"]](**args)
    return command


def _conversation_names() -> list[str]:
    path = VECTORS / "conversations.json"
    if not path.exists():
        return ["<conversations.json missing>"]
    return [c["name"] for c in json.loads(path.read_text(encoding="utf-8"))["conversations"]]


@pytest.mark.parametrize("name", _conversation_names())
def test_golden_conversation(lockstep_board: HostBuildProcess, name: str) -> None:
    data = _load("conversations.json")
    assert data["board"]["boot_id"] == lockstep_board.boot_id
    steps = next(c["steps"] for c in data["conversations"] if c["name"] == name)
    got = c_steps(lockstep_board, steps)
    for i, (step, result) in enumerate(zip(steps, got, strict=True)):
        assert result["tx"] == step["tx"], f"step {i} (t={step.get('t')}): bytes out differ"
        if not step.get("boot"):
            applied = [_command(c) for c in step["applied"]]
            expected = events_for(applied, step["watchdog_trip"])
            assert result["events"] == expected, f"step {i}: actuators differ"


def _host_cases() -> list[tuple[str, str]]:
    """(name, wire hex) of every host-to-board frame and error case in the vectors."""
    cases = []
    for name, key in (("frames.json", "frames"), ("errors.json", "errors")):
        path = VECTORS / name
        if path.exists():
            for case in json.loads(path.read_text(encoding="utf-8"))[key]:
                if case["direction"] == "host_to_board":
                    cases.append((case["name"], case["wire"]))
    return cases or [("<frames.json missing>", "")]


@pytest.mark.parametrize(("name", "wire"), _host_cases())
def test_vector_frame_after_handshake(
    lockstep_board: HostBuildProcess, name: str, wire: str
) -> None:
    """Each vector frame, sent once, then again (a duplicate), then after a 5 ms pause."""
    _load("frames.json")
    steps = [
        {"boot": True},
        {"t": 0, "rx": SYNC},
        {"t": 1, "rx": wire},
        {"t": 2, "rx": wire},
        {"t": 7, "rx": ""},
    ]
    assert c_steps(lockstep_board, steps) == python_steps(steps), name


# --- random conversations ----------------------------------------------------------------


def _random_command(rng: random.Random, t: int) -> Command:
    kind = rng.randrange(12)
    if kind == 0:
        return Ping()
    if kind in (1, 2):
        # Mostly in time, some stale (just or long past), some on the wrap edges of the rule
        # (late 8191 is stale, 8192 is in time: 8192 ahead).
        ahead = rng.choice((40, 200, 5000, 0, -1, -30, -8191, -8192, 8191))
        left = rng.randint(-10, 10)
        right = rng.randint(-10, 10) if kind == 1 else rng.choice((0, 0, left))
        return SetMotors(left, right, (t + ahead) % DEADLINE_MODULO)
    if kind == 3:
        return SetServo(rng.randint(0, 1), rng.randint(0, 180))
    if kind == 4:
        return SetLeds(rng.randrange(32), rng.randrange(256))
    if kind == 5:
        column = rng.randrange(16)
        text = "".join(chr(rng.randint(32, 126)) for _ in range(rng.randint(1, 16 - column)))
        return LcdText(rng.randrange(2), column, text)
    if kind == 6:
        return LcdClear()
    if kind == 7:
        period = rng.choice((0, 10, 20, 35, 100))
        channels = tuple(sorted(rng.sample(range(16), rng.randint(0, 16))))
        return ConfigureReports(period, channels)
    if kind == 8:
        return SetWatchdog(rng.choice((50, 120, 300, 10_000)))
    if kind == 9:
        return EmergencyStop()
    if kind == 10:
        return Release()
    return IdentifyRequest(3, rng.randrange(256))


def _random_rx(rng: random.Random, next_seq: list[int], t: int) -> str:
    """A few frames: mostly in sequence, some duplicates, gaps, damage and raw junk. The host
    numbering here ignores refusals (a refused seq is not consumed), so later frames of a step
    after a refusal are gaps: the board must NAK them so, as BoardEnd does."""
    parts = []
    for _ in range(rng.choice((0, 0, 1, 1, 1, 2, 3))):
        roll = rng.random()
        command = _random_command(rng, t)
        if not command.SEQUENCED:
            if isinstance(command, IdentifyRequest):
                next_seq[0] = command.next_seq
            parts.append(encode_host_frame(command, 0).hex())
            continue
        if roll < 0.7:
            seq = next_seq[0]
            next_seq[0] = (seq + 1) % 256
        elif roll < 0.8:
            seq = (next_seq[0] - rng.randint(1, 3)) % 256  # a duplicate
        else:
            seq = (next_seq[0] + rng.randint(1, 4)) % 256  # a gap
        wire = bytearray(encode_host_frame(command, seq))
        damage = rng.random()
        if damage < 0.05:
            wire[rng.randrange(len(wire) - 1)] ^= 1 << rng.randrange(8)
        elif damage < 0.1:
            wire = bytearray(rng.randbytes(rng.randint(1, 45)))
        elif damage < 0.15:  # any type, with or without a seq byte, any payload
            payload = rng.randbytes(rng.randint(0, 20))
            frame_seq = seq if rng.random() < 0.5 else None
            wire = bytearray(bytes.fromhex(host_frame(rng.randrange(256), frame_seq, payload)))
        parts.append(wire.hex())
    return "".join(parts)


@pytest.mark.parametrize("seed", range(40))
def test_random_conversation(lockstep_board: HostBuildProcess, seed: int) -> None:
    rng = random.Random(seed)
    next_seq = [1]
    steps: list[dict[str, Any]] = [{"boot": True}]
    if seed % 3:
        steps.append({"t": 0, "rx": SYNC})
    t = 0
    for _ in range(60):
        # Now and then a pause past half the deadline window: the last deadline has passed.
        t += rng.choice((0, 1, 3, 7, 10, 20, 50, 120)) if rng.random() < 0.97 else 9000
        sensors = (
            SENSORS
            if rng.random() < 0.8
            else {
                "analog": [rng.randrange(256) for _ in range(16)],
                "digital": rng.randrange(256),
                "dips": rng.randrange(16),
            }
        )
        steps.append({"t": t, "rx": _random_rx(rng, next_seq, t), "sensors": sensors})
    c = c_steps(lockstep_board, steps)
    py = python_steps(steps)
    for i, (a, b) in enumerate(zip(c, py, strict=True)):
        assert a == b, f"seed {seed} step {i}: {steps[i]}"
