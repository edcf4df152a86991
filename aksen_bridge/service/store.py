"""Missions and their results in SQLite (stdlib sqlite3, WAL), so the queue and the history
outlive a crash. Every change is one small committed write; nothing is cached here."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from .models import EstopCause, Mission, MissionState

__all__ = ["MissionStore", "default_data_dir"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS missions (
    id TEXT PRIMARY KEY,
    number INTEGER NOT NULL UNIQUE,
    state TEXT NOT NULL,
    body TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS missions_state ON missions (state, number);
CREATE TABLE IF NOT EXISTS flags (name TEXT PRIMARY KEY, value INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS notes (name TEXT PRIMARY KEY, body TEXT NOT NULL);
"""


def default_data_dir() -> Path:
    """$XDG_DATA_HOME/aksen-bridge, else ~/.local/share/aksen-bridge."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "aksen-bridge"


class MissionStore:
    def __init__(self, path: str | Path) -> None:
        if str(path) != ":memory:":
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.path = str(path)
        self._db = sqlite3.connect(self.path, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        # NORMAL in WAL loses at most the last commits on power loss, never consistency;
        # a killed process loses nothing.
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        self._db.close()

    def recover(self, why: str) -> list[Mission]:
        """At start: a mission that was running is interrupted (never restarted by itself), a
        ready one goes back to the queue (the robot is not known to be prepared any more).
        Returns every mission, oldest first."""
        missions = self.all()
        for m in missions:
            if m.state is MissionState.RUNNING:
                m.state, m.failure = MissionState.INTERRUPTED, why
                self.save(m)
            elif m.state is MissionState.READY:
                m.state = MissionState.QUEUED
                self.save(m)
        return missions

    def save(self, mission: Mission) -> None:
        self._db.execute(
            "INSERT INTO missions (id, number, state, body) VALUES (?, ?, ?, ?) "
            "ON CONFLICT (id) DO UPDATE SET state = excluded.state, body = excluded.body",
            (mission.id, mission.number, mission.state.value, mission.model_dump_json()),
        )

    def delete(self, mission_id: str) -> None:
        self._db.execute("DELETE FROM missions WHERE id = ?", (mission_id,))

    def all(self) -> list[Mission]:
        rows = self._db.execute("SELECT body FROM missions ORDER BY number").fetchall()
        return [Mission.model_validate_json(body) for (body,) in rows]

    def estop_latched(self) -> bool:
        row = self._db.execute("SELECT value FROM flags WHERE name = 'estop'").fetchone()
        return bool(row and row[0])

    def set_estop_latched(self, latched: bool, cause: EstopCause | None = None) -> None:
        self._db.execute(
            "INSERT INTO flags (name, value) VALUES ('estop', ?) "
            "ON CONFLICT (name) DO UPDATE SET value = excluded.value",
            (int(latched),),
        )
        if cause is None:
            self._db.execute("DELETE FROM notes WHERE name = 'estop_cause'")
        else:
            self._db.execute(
                "INSERT INTO notes (name, body) VALUES ('estop_cause', ?) "
                "ON CONFLICT (name) DO UPDATE SET body = excluded.body",
                (cause.model_dump_json(),),
            )

    def estop_cause(self) -> EstopCause | None:
        row = self._db.execute("SELECT body FROM notes WHERE name = 'estop_cause'").fetchone()
        return EstopCause.model_validate_json(row[0]) if row else None

    def last_number(self) -> int:
        row = self._db.execute("SELECT MAX(number) FROM missions").fetchone()
        return int(row[0] or 0)
