"""What can be wrong with received bytes: each damaged frame becomes one of these, never an
exception."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

__all__ = ["FrameError", "FrameErrorKind", "PayloadError"]


class FrameErrorKind(StrEnum):
    """The reason a frame was dropped; the value is the name used in logs, stats and vectors."""

    GARBAGE = "garbage"  # not a valid COBS encoding
    OVERSIZE = "oversize"  # more than MAX_WIRE_FRAME bytes before a delimiter
    BAD_CRC = "bad_crc"
    BAD_LENGTH = "bad_length"  # too short, no seq byte, or a size wrong for its type
    UNKNOWN_TYPE = "unknown_type"
    OUT_OF_RANGE = "out_of_range"  # well formed, but a field is outside its documented range
    LEGACY = "legacy"  # a valid frame of protocol v1 or v2: the peer speaks an old version


@dataclass(frozen=True, slots=True)
class FrameError:
    """A dropped frame: what was wrong, in words, and what could still be read of it.

    ``seq``, ``frame_type`` and ``crc`` are set once the CRC has passed (and a sequenced frame
    had its seq byte), so the board can still answer a well-framed but invalid command with a NAK
    that names the frame.
    """

    kind: FrameErrorKind
    detail: str
    frame_type: int | None = None
    seq: int | None = None
    crc: int | None = None

    @property
    def structural(self) -> bool:
        """True when nothing in the frame can be trusted (it is dropped without an answer)."""
        return self.crc is None


class PayloadError(ValueError):
    """Raised by a message's ``unpack`` for a payload that does not fit its type."""

    def __init__(self, kind: FrameErrorKind, detail: str) -> None:
        super().__init__(detail)
        self.kind = kind
        self.detail = detail
