"""The evaluation archive: `DIR/evaluations.sqlite`, one row per finished evaluation, committed the
moment it finishes (WAL mode, so a killed process loses nothing that was committed).

A design is identified by the config hash and its exact design vector (the hex of each float), so a
design already evaluated is looked up, not simulated again.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path
from typing import Any, Iterable

from orchestrator.errors import InputError

SCHEMA = """
CREATE TABLE IF NOT EXISTS evaluations (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    config_hash TEXT NOT NULL,
    design_key TEXT NOT NULL,
    generation INTEGER NOT NULL,
    x TEXT NOT NULL,
    objectives TEXT,
    constraints TEXT,
    status TEXT NOT NULL CHECK (status IN ('ok', 'failed', 'infeasible')),
    reason TEXT,
    slope TEXT,
    wall_time REAL,
    worker TEXT,
    finished REAL NOT NULL,
    UNIQUE (config_hash, design_key)
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


def design_key(x: Iterable[float]) -> str:
    """Exact identity of a design vector (bit patterns, not rounded decimals)."""
    return ",".join(float(v).hex() for v in x)


class Archive:
    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        try:
            self.connection = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
            self.connection.execute("PRAGMA journal_mode=WAL")
            self.connection.execute("PRAGMA synchronous=NORMAL")
            self.connection.executescript(SCHEMA)
            self.connection.execute("SELECT COUNT(*) FROM evaluations").fetchone()
        except sqlite3.DatabaseError as e:
            raise InputError(f"{self.path}: not an evaluation archive of cosim ({e}); it is left as it is") from None

    @classmethod
    def open_existing(cls, path: Path) -> "Archive":
        """An existing archive, read-only (a folder to resume is checked before anything is written)."""
        archive = cls.__new__(cls)
        archive.path = Path(path)
        try:
            archive.connection = sqlite3.connect(f"file:{archive.path.resolve()}?mode=ro", uri=True, timeout=30.0)
            tables = {r[0] for r in archive.connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as e:
            raise InputError(f"{path}: not an evaluation archive of cosim ({e}); it is left as it is") from None
        if "evaluations" not in tables:
            archive.close()
            raise InputError(f"{path}: holds no evaluations table; not an evaluation archive of cosim")
        return archive

    def lookup(self, config_hash: str, x: Iterable[float]) -> dict[str, Any] | None:
        row = self.connection.execute(
            "SELECT x, objectives, constraints, status, reason, slope, wall_time, worker, generation "
            "FROM evaluations WHERE config_hash = ? AND design_key = ?", (config_hash, design_key(x))).fetchone()
        if row is None:
            return None
        x, objectives, constraints, slope = self._decoded(row[0], row[1], row[2], row[5])
        return {"x": x, "objectives": objectives, "constraints": constraints, "status": row[3], "reason": row[4],
                "slope": slope, "wall_time": row[6], "worker": row[7], "generation": row[8], "cached": True}

    def _decoded(self, x: str, objectives: str | None, constraints: str | None, slope: str | None) -> tuple:
        """A row's JSON columns as data; InputError when one is not what cosim writes (the archive
        was changed by hand or damaged)."""
        try:
            values = (json.loads(x), json.loads(objectives) if objectives else None,
                      json.loads(constraints) if constraints else None, json.loads(slope) if slope else {})
            if not (isinstance(values[0], list) and all(v is None or isinstance(v, list) for v in values[1:3])
                    and isinstance(values[3], dict)):
                raise ValueError("a column has the wrong type")
            float_lists = [values[0], *(v for v in values[1:3] if v is not None)]
            if not all(isinstance(n, (int, float)) and not isinstance(n, bool) for v in float_lists for n in v):
                raise ValueError("a number list holds something else")
        except (ValueError, TypeError) as e:
            raise InputError(f"{self.path}: an evaluation row is damaged ({e}); the archive is left as it is "
                             "(restore it, or start a new folder)") from None
        return values

    def add(self, config_hash: str, generation: int, record: dict[str, Any]) -> None:
        """Commit one finished evaluation (a repeat of an archived design is ignored)."""
        self.connection.execute(
            "INSERT OR IGNORE INTO evaluations (config_hash, design_key, generation, x, objectives, constraints, "
            "status, reason, slope, wall_time, worker, finished) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (config_hash, design_key(record["x"]), generation, json.dumps(record["x"]),
             json.dumps(record["objectives"]) if record.get("objectives") is not None else None,
             json.dumps(record["constraints"]) if record.get("constraints") is not None else None,
             record["status"], record.get("reason"), json.dumps(record.get("slope") or {}),
             record.get("wall_time"), record.get("worker"), time.time()))

    def rows(self, config_hash: str) -> list[dict[str, Any]]:
        cursor = self.connection.execute(
            "SELECT generation, x, objectives, constraints, status, reason, slope, wall_time, worker FROM evaluations "
            "WHERE config_hash = ? ORDER BY id", (config_hash,))
        rows = []
        for g, x, f, c, s, r, sl, w, wk in cursor:
            x, f, c, sl = self._decoded(x, f, c, sl)
            rows.append({"generation": g, "x": x, "objectives": f, "constraints": c, "status": s, "reason": r,
                         "slope": sl, "wall_time": w, "worker": wk})
        return rows

    def keys_of(self, config_hash: str, generation: int) -> list[str]:
        """The design keys archived as evaluated in `generation`."""
        cursor = self.connection.execute("SELECT design_key FROM evaluations WHERE config_hash = ? AND generation = ?",
                                         (config_hash, generation))
        return [key for (key,) in cursor]

    def count(self, config_hash: str) -> int:
        return self.connection.execute("SELECT COUNT(*) FROM evaluations WHERE config_hash = ?",
                                       (config_hash,)).fetchone()[0]

    def set_meta(self, key: str, value: Any) -> None:
        self.connection.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, json.dumps(value)))

    def close(self) -> None:
        self.connection.close()
