"""Reading a run record back, line by line, with one clear error for a file that is none."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ._writer import RECORD_VERSION

__all__ = ["RecordError", "RunRecord"]

READABLE_VERSIONS = (1, RECORD_VERSION)


class RecordError(ValueError):
    """The file is missing, or not a run record this version reads; the message says which."""


class RunRecord:
    """A run record: its header, and its lines by type in the order they were written. A last
    line cut short (the run was killed while writing it) is left out."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            with self.path.open(encoding="utf-8") as fh:
                first = fh.readline()
        except OSError as exc:
            raise RecordError(f"{path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            first = ""
        header = _decode(first)
        if header is None or header.get("type") != "header":
            raise RecordError(f"{path}: not a run record (no header line)")
        if header.get("version") not in READABLE_VERSIONS:
            raise RecordError(
                f"{path}: a version {header.get('version')} run record; this reads versions "
                + " and ".join(map(str, READABLE_VERSIONS))
            )
        self.header: dict[str, Any] = header

    @property
    def run(self) -> dict[str, Any] | None:
        """What the job wrote about itself (course, plans, configuration), if a job ran."""
        run = self.header.get("run")
        return run if isinstance(run, dict) else None

    def records(self) -> Iterator[dict[str, Any]]:
        with self.path.open(encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue
            record = _decode(line)
            if record is None:
                if number == len(lines):
                    return  # cut short by a crash
                raise RecordError(f"{self.path}:{number}: not a JSON object")
            yield record

    def of(self, kind: str) -> Iterator[dict[str, Any]]:
        return (r for r in self.records() if r.get("type") == kind)

    def summary(self) -> dict[str, Any] | None:
        """The emulator's summary (its ``end`` line), if it wrote one."""
        ends = list(self.of("end"))
        return ends[-1]["summary"] if ends else None

    def result(self) -> dict[str, Any] | None:
        """The job's result (its ``result`` line), if the job finished."""
        results = list(self.of("result"))
        return results[-1]["result"] if results else None


def _decode(line: str) -> dict[str, Any] | None:
    try:
        value = json.loads(line)
    except ValueError:
        return None
    return value if isinstance(value, dict) else None
