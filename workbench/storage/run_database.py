"""The run database of sweeps: one SQLite file, one row per run, written by one process.

Tables:

* ``sweeps``: one row per sweep file run into the database (its name, the sweep as JSON);
* ``runs``: one row per (task, planner, repeat): the task's inputs, the content hash of
  the full task problem, the planner and its settings, status, verified metrics, times,
  warnings, versions and where it ran; ``run_key`` (the hash of problem, planner,
  settings, repeat and the content of the files the run reads:
  :func:`workbench.study.sweep.runner.run_key`) is unique, so a sweep that is run again
  skips what is done, and does again what an edited file changes;
* ``controls``: the verified-or-not control of each run that produced one, as the JSON
  of a result file's ``control``, so any run can be re-verified or used as a warm start
  (``initial_control: {result: runs.sqlite#ID}``).

Every run is committed in one transaction with its control (WAL journal): a process
killed at any moment leaves the database as it was after the last committed run.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

from ..inputs.errors import InputError
from ..inputs.reading import report_read

SCHEMA = """
CREATE TABLE IF NOT EXISTS sweeps (
    name TEXT PRIMARY KEY, spec TEXT NOT NULL, created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    run_key TEXT NOT NULL UNIQUE,
    sweep TEXT NOT NULL,
    task INTEGER NOT NULL,
    repeat INTEGER NOT NULL,
    planner TEXT NOT NULL,           -- the sweep's label
    solver TEXT NOT NULL,            -- the registered planner
    settings TEXT NOT NULL,
    inputs TEXT NOT NULL,            -- axis path -> value, JSON
    problem_hash TEXT NOT NULL,
    problem TEXT NOT NULL,           -- the task problem, JSON
    status TEXT NOT NULL,
    success INTEGER NOT NULL,
    message TEXT NOT NULL,
    endpoint_error REAL,
    energy REAL,
    state_energy REAL,
    path_length REAL,
    min_margin REAL,
    iterations INTEGER,
    build_time REAL,
    solve_time REAL,
    verify_time REAL,
    warnings TEXT NOT NULL,
    versions TEXT NOT NULL,
    worker TEXT NOT NULL,
    finished TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS runs_by_task ON runs (sweep, task, repeat);
CREATE TABLE IF NOT EXISTS controls (
    run_id INTEGER PRIMARY KEY REFERENCES runs (id), control TEXT NOT NULL
);
"""

COLUMNS = ("run_key", "sweep", "task", "repeat", "planner", "solver", "settings", "inputs",
           "problem_hash", "problem", "status", "success", "message", "endpoint_error",
           "energy", "state_energy", "path_length", "min_margin", "iterations", "build_time",
           "solve_time", "verify_time", "warnings", "versions", "worker", "finished")
JSON_COLUMNS = ("settings", "inputs", "problem", "warnings", "versions")


class RunDatabase:
    """An SQLite run database (created if absent)."""

    def __init__(self, path: str | Path, create: bool = True):
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise InputError(f"{self.path}: no such run database (run 'nhplan sweep ... "
                             f"--db {self.path}' first)")
        if self.path.exists() and not self.path.is_file():
            raise InputError(f"--db: {self.path} is not a regular file")
        try:
            if create:
                self.conn = sqlite3.connect(str(self.path), timeout=30)
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self.conn.executescript(SCHEMA)
            else:                          # reading: the file is not changed
                self.conn = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro",
                                            uri=True, timeout=30)
            tables = {t for (t,) in self.conn.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            if not {"sweeps", "runs", "controls"} <= tables:
                raise sqlite3.DatabaseError("it has no runs table")
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a run database of nhplan ({exc})") from None

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def register_sweep(self, name: str, spec: dict, created: str) -> None:
        with self.conn:
            self.conn.execute("INSERT INTO sweeps (name, spec, created) VALUES (?, ?, ?) "
                              "ON CONFLICT (name) DO UPDATE SET spec = excluded.spec",
                              (name, json.dumps(spec), created))

    def finished_keys(self) -> set[str]:
        return {k for (k,) in self.conn.execute("SELECT run_key FROM runs")}

    def insert(self, row: dict, control: dict | None) -> int:
        """One run and its control, in one transaction."""
        values = [json.dumps(row[c]) if c in JSON_COLUMNS else row[c] for c in COLUMNS]
        with self.conn:
            cur = self.conn.execute(
                f"INSERT INTO runs ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})",
                values)
            if control is not None:
                self.conn.execute("INSERT INTO controls (run_id, control) VALUES (?, ?)",
                                  (cur.lastrowid, json.dumps(control)))
        return cur.lastrowid

    def runs(self, sweep: str | None = None) -> list[dict]:
        """Every run (of one sweep), as dictionaries with the JSON columns decoded."""
        query = "SELECT id, " + ", ".join(COLUMNS) + " FROM runs"
        args = ()
        if sweep is not None:
            query, args = query + " WHERE sweep = ?", (sweep,)
        out = []
        for values in self.conn.execute(query + " ORDER BY id", args):
            row = dict(zip(("id",) + COLUMNS, values))
            for c in JSON_COLUMNS:
                row[c] = json.loads(row[c])
            out.append(row)
        return out

    def sweeps(self) -> dict[str, dict]:
        return {name: json.loads(spec) for name, spec in
                self.conn.execute("SELECT name, spec FROM sweeps ORDER BY created")}

    def control(self, run_id: int) -> dict | None:
        """The control JSON of a run, or None if it has no control."""
        text = self.control_text(run_id)
        return None if text is None else json.loads(text)

    def control_text(self, run_id: int) -> str | None:
        """The control of a run as stored (JSON text), or None if it has no control."""
        found = self.conn.execute("SELECT control FROM controls WHERE run_id = ?",
                                  (run_id,)).fetchone()
        return None if found is None else found[0]


def read_control(path: Path, run_id: int, where: str) -> dict:
    """The control of run ``run_id`` in the database at ``path`` (for warm starts).

    The control's stored JSON text is reported to the active
    :func:`~workbench.inputs.reading.record_reads` as ``ABSOLUTE_PATH#ID``: the run, not
    the database file, which grows while a sweep writes to it.
    """
    if not path.is_file():
        raise InputError(f"{where}: no run database {path}")
    db = RunDatabase(path, create=False)
    try:
        text = db.control_text(run_id)
    finally:
        db.close()
    if text is None:
        raise InputError(f"{where}: run {run_id} of {path} has no control (it failed "
                         f"before planning, or there is no such run)")
    report_read(f"{os.path.abspath(path)}#{run_id}", text)
    return json.loads(text)
