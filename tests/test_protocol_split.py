"""The frame splitter cuts a stream at its delimiters however it is chunked; sequence numbers
compare modulo 256 within half a wrap."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from aksen_bridge.protocol import DELIMITER, FrameSplitter, seq_after

pytestmark = pytest.mark.parallel_safe

frames = st.lists(st.binary(max_size=40).map(lambda b: b.replace(b"\x00", b"\x01")), max_size=8)


@given(frames, st.lists(st.integers(0, 400), max_size=6))
def test_frames_come_out_whole_however_the_stream_is_cut(
    parts: list[bytes], cuts: list[int]
) -> None:
    stream = b"".join(p + DELIMITER for p in parts) + b"tail"
    splitter = FrameSplitter()
    got: list[bytes] = []
    pieces: list[bytes] = []
    start = 0
    for cut in [*sorted(c % (len(stream) + 1) for c in cuts), len(stream)]:
        for piece, frame in splitter.pieces(stream[start:cut]):
            pieces.append(piece)
            if frame is not None:
                got.append(frame)
        start = max(start, cut)
    assert got == parts
    assert b"".join(pieces) == stream  # every byte is handed on, once, in order


def test_a_run_without_a_delimiter_is_forgotten_past_the_limit() -> None:
    splitter = FrameSplitter(max_partial=4)
    assert splitter.frames(b"12345") == []  # five bytes, no delimiter: dropped
    assert splitter.frames(b"ab\x00") == [b"ab"]


@given(st.integers(0, 255), st.integers(0, 255))
def test_seq_after_is_one_way_within_half_a_wrap(a: int, b: int) -> None:
    distance = (a - b) % 256
    assert seq_after(a, b) == (0 < distance < 128)
    if a != b and distance != 128:
        assert seq_after(a, b) != seq_after(b, a)
    assert not seq_after(a, a)
