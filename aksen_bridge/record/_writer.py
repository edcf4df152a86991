"""Writing a run record: a header, then lines as things happen, each flushed at once."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from ..protocol import DELIMITER, FrameSplitter

__all__ = ["RECORD_VERSION", "RecordWriter"]

# 2: the header may lack a scenario (a real robot has no world) and may carry the job's
# ``run``; ``frame`` lines carry ``board_ms``; ``report``, ``decision`` and ``result`` lines.
RECORD_VERSION = 2

DIRECTIONS = ("to_board", "to_host")


class RecordWriter:
    """One record file. Every line is an object with ``type`` and ``t`` (ms on the clock of
    whoever writes it: world time in the emulator, the host's loop time on a real port);
    ``header`` gives the first line's fields besides its type and version."""

    def __init__(self, path: str | Path, header: Mapping[str, Any]) -> None:
        self.path = Path(path)
        self._fh: IO[str] = self.path.open("w", encoding="utf-8")
        self._splitters = {d: FrameSplitter() for d in DIRECTIONS}
        self._write({"type": "header", "version": RECORD_VERSION, **header})

    @property
    def closed(self) -> bool:
        return self._fh.closed

    def _write(self, record: Mapping[str, Any]) -> None:
        if self._fh.closed:
            return
        self._fh.write(json.dumps(record, separators=(",", ":")) + "\n")
        self._fh.flush()  # a crashed or killed run still leaves everything up to the crash

    def write(self, kind: str, t_ms: float, fields: Mapping[str, Any]) -> None:
        """One line of ``kind`` at ``t_ms`` with ``fields``."""
        self._write({"type": kind, "t": round(t_ms), **fields})

    def bytes(self, direction: str, t_ms: float, data: bytes, board_ms: int | None) -> None:
        """Bytes as they arrive or leave; one ``frame`` line per delimiter-ended frame, with
        the frame up to and including its 0x00 in ``hex``."""
        for frame in self._splitters[direction].frames(data):
            line: dict[str, Any] = {"dir": direction, "hex": (frame + DELIMITER).hex()}
            if board_ms is not None:
                line["board_ms"] = board_ms
            self.write("frame", t_ms, line)

    def close(self) -> None:
        self._fh.close()
