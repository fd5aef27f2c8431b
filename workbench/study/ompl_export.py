"""A study in OMPL's benchmark database format (``nhplan sweep-report DB --ompl-db OUT``),
for Planner Arena and ``ompl_benchmark_statistics.py``.

OMPL's format is an SQLite database of five tables (as the statistics script creates them):
``experiments`` (one per experiment: name, total time, time and memory limits, run count,
version, host, CPU, date, seed, setup), ``plannerConfigs`` (a planner's name and settings),
``enums`` (the values of enumerated run properties), ``runs`` (one per run: its experiment
and planner, then one column per measured property) and ``progress`` (a run's measurements
over time).  Here:

* one experiment per sweep: its name, the sum of its runs' times (``totaltime``), the
  sweep's tasks times repeats (``runcount``), ``nhplan VERSION``, the spec as ``setup``;
* one planner configuration per sweep label: its name, and its solver and settings as JSON;
* one run per nhplan run: ``solved`` and ``correct_solution`` = verified, ``time`` = the
  solve time, ``status`` the nhplan status (an enum), ``solution_length`` the verified path
  length, ``solution_clearance`` the least constraint margin, and nhplan's own columns
  (``energy``, ``endpoint_error``, ``iterations``, ``build_time``, ``verify_time``,
  ``objective``, ``task``, ``repeat``); ``progress`` stays empty (nhplan records none).
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
from pathlib import Path

from ..inputs.errors import InputError
from ..planners.status import Status
from .sweep.report import load_sweeps

BASE_SCHEMA = """
CREATE TABLE experiments (
    id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL,
    timelimit REAL, memorylimit REAL, runcount INTEGER, version VARCHAR(128),
    hostname VARCHAR(1024), cpuinfo TEXT, date DATETIME, seed VARCHAR(24), setup TEXT);
CREATE TABLE plannerConfigs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE enums (
    name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE progress (
    runid INTEGER, time REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""
"""OMPL's five tables; the run properties are columns added to ``runs`` (as the script does)."""

RUN_PROPERTIES = (   # (OMPL column, its type, the nhplan run's value)
    ("time", "REAL", lambda r: r["solve_time"]),
    ("solved", "BOOLEAN", lambda r: int(r["success"])),
    ("correct_solution", "BOOLEAN", lambda r: int(r["success"])),
    ("approximate_solution", "BOOLEAN", lambda r: 0),
    ("status", "ENUM", lambda r: STATUSES.index(r["status"]) if r["status"] in STATUSES
     else None),
    ("solution_length", "REAL", lambda r: r["path_length"]),
    ("solution_clearance", "REAL", lambda r: r["min_margin"]),
    ("energy", "REAL", lambda r: r["energy"]),
    ("endpoint_error", "REAL", lambda r: r["endpoint_error"]),
    ("objective", "REAL", lambda r: r["objective"]),
    ("iterations", "INTEGER", lambda r: r["iterations"]),
    ("build_time", "REAL", lambda r: r["build_time"]),
    ("verify_time", "REAL", lambda r: r["verify_time"]),
    ("task", "INTEGER", lambda r: r["task"]),
    ("repeat", "INTEGER", lambda r: r["repeat"]),
)
STATUSES = [s.value for s in Status]


def write(db_path: str | Path, out: str | Path, sweep: str | None = None) -> Path:
    """Write the sweeps of the run database ``db_path`` (or one) as OMPL's database
    ``out`` (replaced whole)."""
    specs, names, runs = load_sweeps(db_path, sweep)
    out = Path(out)
    if not out.parent.is_dir() or out.is_dir():
        raise InputError(f"--ompl-db: {out} is a folder or its folder does not exist; name a "
                         f"file in an existing folder")
    partial = out.with_name(out.name + ".partial")
    try:
        partial.unlink(missing_ok=True)
        conn = sqlite3.connect(partial)
        try:
            with conn:
                conn.executescript(BASE_SCHEMA)
                for column, kind, _ in RUN_PROPERTIES:
                    conn.execute(f"ALTER TABLE runs ADD {column} {kind}")
                conn.executemany("INSERT INTO enums VALUES (?, ?, ?)",
                                 [("status", k, s) for k, s in enumerate(STATUSES)])
                for n in names:
                    _experiment(conn, n, specs[n], runs[n])
        finally:
            conn.close()
        partial.replace(out)
    except (OSError, sqlite3.Error) as exc:     # a folder one cannot create files in
        with contextlib.suppress(OSError):
            partial.unlink(missing_ok=True)
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(f"--ompl-db: cannot write {out}: {reason}; nothing is left half "
                         f"written") from None
    return out


def _experiment(conn, name: str, spec: dict, rows: list[dict]) -> None:
    total = sum(r["build_time"] + r["solve_time"] + r["verify_time"] for r in rows
                if r["solve_time"] is not None)
    hosts = sorted({r["worker"] for r in rows})
    dates = sorted(r["finished"] for r in rows)
    labels = sorted({r["planner"] for r in rows})
    ran_by = sorted({str(r["versions"].get("nhplan", "unknown")) for r in rows}) or ["unknown"]
    per_planner = max((sum(r["planner"] == p for r in rows) for p in labels), default=0)
    cur = conn.execute(
        "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, "
        "version, hostname, cpuinfo, date, seed, setup) VALUES (?, ?, ?, ?, ?, ?, ?, ?, "
        "?, ?, ?)", (name, total, None, None, per_planner, "nhplan " + ", ".join(ran_by),
                     ", ".join(hosts), None, dates[0] if dates else None,
                     str(spec.get("seed", "")), json.dumps(spec, sort_keys=True)))
    experiment = cur.lastrowid
    planner_ids = {}
    for label in labels:
        first = next(r for r in rows if r["planner"] == label)
        settings = json.dumps({"solver": first["solver"], "settings": first["settings"]},
                              sort_keys=True)
        planner_ids[label] = conn.execute(
            "INSERT INTO plannerConfigs (name, settings) VALUES (?, ?)",
            (label, settings)).lastrowid
    columns = ["experimentid", "plannerid"] + [c for c, _, _ in RUN_PROPERTIES]
    conn.executemany(
        f"INSERT INTO runs ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})",
        [(experiment, planner_ids[r["planner"]], *[value(r) for _, _, value in RUN_PROPERTIES])
         for r in rows])


__all__ = ["BASE_SCHEMA", "RUN_PROPERTIES", "write"]
