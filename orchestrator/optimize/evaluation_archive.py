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
        """An existing archive, read-only (a folder to resume is checked before anything is written);
        InputError unless it is an SQLite file holding exactly the tables cosim creates (no trigger,
        view or other table, `user_version` 0), whole."""
        archive = cls.__new__(cls)
        archive.path = Path(path)
        try:
            # Without a write-ahead log every row is in the file itself: opened immutable, SQLite
            # creates no -wal and -shm files beside it, so a refused resume leaves the folder as it was.
            immutable = "" if Path(f"{archive.path}-wal").exists() else "&immutable=1"
            archive.connection = sqlite3.connect(f"file:{archive.path.resolve()}?mode=ro{immutable}", uri=True,
                                                 timeout=30.0)
            archive.connection.execute("PRAGMA trusted_schema = OFF")
            found = archive._schema()
            problem = archive._structure_problem(found)
        except sqlite3.DatabaseError as e:
            problem = f"not an evaluation archive of cosim ({e})"
        if problem:
            if hasattr(archive, "connection"):
                archive.close()
            raise InputError(f"{path}: {problem}; it is left as it is (restore it, or start a new folder)")
        return archive

    def _schema(self) -> list[tuple]:
        return sorted(self.connection.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"),
                      key=lambda r: (r[0], r[1]))

    def _structure_problem(self, found: list[tuple]) -> str | None:
        """What makes the open file other than an archive cosim wrote, or None."""
        names = {r[1] for r in found}
        if "evaluations" not in names:
            return "holds no evaluations table; not an evaluation archive of cosim"
        expected = sqlite3.connect(":memory:")
        expected.executescript(SCHEMA)
        wanted = sorted(expected.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"),
                        key=lambda r: (r[0], r[1]))
        expected.close()
        if found != wanted:
            extra = sorted({f"{r[0]} {r[1]}" for r in found} - {f"{r[0]} {r[1]}" for r in wanted})
            what = f"holds {', '.join(extra)}, which cosim never creates" if extra else \
                "its tables are not the ones cosim creates"
            return f"{what}; not an evaluation archive as cosim writes it"
        version = self.connection.execute("PRAGMA user_version").fetchone()[0]
        if version != 0:
            return f"its user_version is {version}, cosim writes 0; not an evaluation archive as cosim writes it"
        check = self.connection.execute("PRAGMA quick_check").fetchone()[0]
        if check != "ok":
            return f"damaged ({str(check)[:200]})"
        return None

    def meta(self) -> dict[str, str]:
        """The meta table as written (JSON text by key)."""
        return dict(self.connection.execute("SELECT key, value FROM meta"))

    def every_row(self) -> list[tuple]:
        """(config_hash, design_key, generation, row as `rows` gives it) of every row, in order."""
        cursor = self.connection.execute(
            "SELECT config_hash, design_key, generation, x, objectives, constraints, status FROM evaluations ORDER BY id")
        found = []
        for chash, key, g, x, f, c, s in cursor:
            x, f, c, _ = self._decoded(x, f, c, None)
            found.append((chash, key, g, {"x": x, "objectives": f, "constraints": c, "status": s}))
        return found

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
