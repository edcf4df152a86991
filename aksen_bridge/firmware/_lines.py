"""Line reading with deadlines from a file descriptor: the side channels of both builds."""

from __future__ import annotations

import os
import select
import time

__all__ = ["LineReader"]


class LineReader:
    """Splits what arrives on ``fd`` into text lines; ``read_line`` waits up to a deadline."""

    def __init__(self, fd: int) -> None:
        self._fd = fd
        self._buffer = bytearray()

    def read_line(self, timeout: float) -> str | None:
        """The next complete line, or None when none arrived within ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        polled = False
        while True:
            newline = self._buffer.find(b"\n")
            if newline >= 0:
                line = bytes(self._buffer[:newline])
                del self._buffer[: newline + 1]
                return line.decode("ascii", errors="replace")
            left = deadline - time.monotonic()
            # Look at the fd at least once: a zero timeout means "what has come", not "nothing".
            if left < 0 and polled:
                return None
            polled = True
            ready, _, _ = select.select([self._fd], [], [], max(left, 0.0))
            if not ready:
                continue
            try:
                chunk = os.read(self._fd, 4096)
            except BlockingIOError:
                continue
            if not chunk:
                raise EOFError("the firmware's side channel closed (did the process end?)")
            self._buffer += chunk
