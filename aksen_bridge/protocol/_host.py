"""The host's side of the conversation as a pure state machine: sequence numbers, the frames
still awaiting their ack, and decoding of what the board sends. Timers live in the link."""

from __future__ import annotations

from dataclasses import dataclass, field

from ._constants import PROTOCOL_VERSION, SEQ_MODULO, NakCode
from ._errors import FrameError
from ._framing import DELIMITER, Direction, FrameDecoder, encode_host_frame
from ._messages import BoardMessage, Command, IdentifyRequest

__all__ = ["HostEnd", "Outstanding", "nak_consumes"]


def nak_consumes(code: int) -> bool:
    """True when a NAK with ``code`` means the board consumed the sequence number (the command
    was refused for good); False when the host must resend (gap) or handshake again."""
    return code not in (NakCode.SEQ_GAP, NakCode.NOT_SYNCED)


@dataclass(slots=True)
class Outstanding:
    """A sent command whose ack has not arrived: what to resend, and how often it was sent."""

    seq: int
    command: Command
    frame: bytes
    sends: int = 1


@dataclass
class HostEnd:
    """Host-side protocol state. ``send`` numbers and encodes a command; ``receive_data`` decodes
    board frames; ``acknowledge`` retires everything a cumulative ack covers."""

    next_seq: int = 2
    _unacked: dict[int, Outstanding] = field(default_factory=dict)
    _decoder: FrameDecoder = field(default_factory=lambda: FrameDecoder(Direction.BOARD_TO_HOST))

    @property
    def decoder(self) -> FrameDecoder:
        return self._decoder

    def is_handshake_answer(self, last_seq: int) -> bool:
        """True when an Identify with ``last_seq`` answers our latest handshake."""
        return last_seq == (self.next_seq - 1) % SEQ_MODULO and not self._unacked

    def handshake(self) -> bytes:
        """IdentifyRequest that makes the board expect ``next_seq``; led by a delimiter so a
        board parser left mid-frame by earlier noise is back in step. Forgets unacked frames:
        after a handshake their sequence numbers mean nothing to the board."""
        self._unacked.clear()
        if self.next_seq == 1:
            # A board fresh from reset announces last_seq 0; asking for 1 would make its
            # unasked boot Identify look like the answer to this request.
            self.next_seq = 2
        request = IdentifyRequest(PROTOCOL_VERSION, self.next_seq)
        return DELIMITER + encode_host_frame(request, 0)

    def send(self, command: Command) -> Outstanding:
        if not command.SEQUENCED:
            raise ValueError(f"{type(command).__name__} is not sequenced; use handshake()")
        seq = self.next_seq
        self.next_seq = (seq + 1) % SEQ_MODULO
        pending = Outstanding(seq, command, encode_host_frame(command, seq))
        self._unacked[seq] = pending
        return pending

    def receive_data(self, data: bytes) -> list[BoardMessage | FrameError]:
        events = self._decoder.feed(data)
        return events  # type: ignore[return-value]  # a BOARD_TO_HOST decoder yields no Received

    def acknowledge(self, ack: int) -> list[Outstanding]:
        """Retire every outstanding command up to and including ``ack`` (modulo 256)."""
        done = [p for seq, p in self._unacked.items() if (ack - seq) % SEQ_MODULO < SEQ_MODULO // 2]
        for p in done:
            del self._unacked[p.seq]
        return done

    def retire(self, seq: int) -> Outstanding | None:
        """Retire one command (after a NAK that consumed it)."""
        return self._unacked.pop(seq, None)

    def outstanding(self) -> list[Outstanding]:
        """Unacked commands, oldest first: the order in which to resend them."""
        return list(self._unacked.values())
