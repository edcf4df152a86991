"""The codec against the shared golden vectors (the C stub's tests read the same files)."""

from __future__ import annotations

from typing import Any

import pytest
from conftest import load_vectors
from conversation import run_steps

from aksen_bridge.protocol import (
    BOARD_MESSAGES,
    HOST_MESSAGES,
    Direction,
    EdgeCounter,
    FrameDecoder,
    FrameError,
    Received,
    encode_board_frame,
    encode_host_frame,
)

pytestmark = pytest.mark.parallel_safe

FRAMES = load_vectors("frames.json")["frames"]
ERRORS = load_vectors("errors.json")["errors"]
CONVERSATIONS = load_vectors("conversations.json")

_BY_NAME = {cls.__name__: cls for cls in (*HOST_MESSAGES.values(), *BOARD_MESSAGES.values())}


def _message(case: dict[str, Any]) -> Any:
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in case["fields"].items()}
    if case["type"] == "ConfigureCounters":  # the one message with nested fields
        fields["counters"] = tuple(
            EdgeCounter(tuple(c["channels"]), c["on"], c["off"]) for c in fields["counters"]
        )
    return _BY_NAME[case["type"]](**fields)


@pytest.mark.parametrize("case", FRAMES, ids=[c["name"] for c in FRAMES])
def test_message_encodes_to_golden_bytes(case: dict[str, Any]) -> None:
    message = _message(case)
    if case["direction"] == "host_to_board":
        wire = encode_host_frame(message, case["seq"])
    else:
        wire = encode_board_frame(message)
    assert wire.hex() == case["wire"]


@pytest.mark.parametrize("case", FRAMES, ids=[c["name"] for c in FRAMES])
def test_golden_bytes_decode_to_message(case: dict[str, Any]) -> None:
    decoder = FrameDecoder(Direction(case["direction"]))
    events = decoder.feed(bytes.fromhex(case["wire"]))
    expected = _message(case)
    if case["direction"] == "host_to_board":
        assert events == [Received(case["seq"], expected, case["crc"])]
    else:
        assert events == [expected]


@pytest.mark.parametrize("case", ERRORS, ids=[c["name"] for c in ERRORS])
def test_bad_bytes_give_the_named_error(case: dict[str, Any]) -> None:
    decoder = FrameDecoder(Direction(case["direction"]))
    events = decoder.feed(bytes.fromhex(case["wire"]))
    assert len(events) == 1
    (event,) = events
    assert isinstance(event, FrameError)
    assert event.kind.value == case["error"]
    assert event.frame_type == case["frame_type"]
    assert event.seq == case["seq"]
    assert event.crc == case["crc"]  # a NAK names the refused frame by it
    assert event.structural == (case["crc"] is None)
    assert event.detail  # every error says what was wrong
    assert decoder.errors[event.kind] == 1


@pytest.mark.parametrize(
    "talk", CONVERSATIONS["conversations"], ids=[c["name"] for c in CONVERSATIONS["conversations"]]
)
def test_board_conversation_matches_vectors(talk: dict[str, Any]) -> None:
    steps = [
        {k: v for k, v in s.items() if k in ("boot", "t", "rx", "sensors")} for s in talk["steps"]
    ]
    assert run_steps(CONVERSATIONS["board"], steps) == talk["steps"]


def test_vectors_cover_every_message_type() -> None:
    covered = {c["type"] for c in FRAMES}
    assert covered == set(_BY_NAME)
