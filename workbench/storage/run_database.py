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
  (``initial_control: {result: runs.sqlite#ID}``);
* ``draws`` (version 3): one row per draw and loop of a Monte-Carlo execution study
  (``nhplan track --db``): the study's key (the hash of the problem, the plan, the
  perturbation and the controller), the draw, open or closed loop, the end error, the
  control energy and the run's record (end state, states at the samples, the drawn and the
  estimated parameters) as JSON; (study_key, draw, loop) is unique, so a study run again
  does only the draws it does not hold.

Every run is committed in one transaction with its control (WAL journal): a process
killed at any moment leaves the database as it was after the last committed run.
"""

from __future__ import annotations

import json
import math
import os
import re
import sqlite3
from pathlib import Path

from ..inputs.errors import InputError, ProblemError
from ..inputs.reading import check_path, report_read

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
    finished TEXT NOT NULL,
    objective REAL,                  -- the problem's objective J (version 2)
    final_time REAL                  -- the plan's final time T (version 2)
);
CREATE INDEX IF NOT EXISTS runs_by_task ON runs (sweep, task, repeat);
CREATE TABLE IF NOT EXISTS controls (
    run_id INTEGER PRIMARY KEY REFERENCES runs (id), control TEXT NOT NULL
);
"""
SCHEMA_DRAWS = """
CREATE TABLE IF NOT EXISTS draws (
    id INTEGER PRIMARY KEY,
    study_key TEXT NOT NULL,
    study TEXT NOT NULL,             -- what the study ran: problem, perturbation
    draw INTEGER NOT NULL,
    loop TEXT NOT NULL,              -- open or closed
    end_error REAL NOT NULL,
    energy REAL NOT NULL,
    record TEXT NOT NULL,            -- JSON: end, states, drawn, estimated
    worker TEXT NOT NULL,
    finished TEXT NOT NULL,
    UNIQUE (study_key, draw, loop)
);
"""
SCHEMA_V2 = SCHEMA
SCHEMA = SCHEMA_V2 + SCHEMA_DRAWS

COLUMNS = ("run_key", "sweep", "task", "repeat", "planner", "solver", "settings", "inputs",
           "problem_hash", "problem", "status", "success", "message", "endpoint_error",
           "energy", "state_energy", "path_length", "min_margin", "iterations", "build_time",
           "solve_time", "verify_time", "warnings", "versions", "worker", "finished",
           "objective", "final_time")
ADDED_IN_2 = ("objective", "final_time")
"""The columns version 2 added to version 1's runs table (at its end: ALTER TABLE)."""
JSON_COLUMNS = {"settings": dict, "inputs": dict, "problem": dict, "warnings": list,
                "versions": dict}
"""The columns holding JSON, and the type of the value each holds."""
TEXT_COLUMNS = ("run_key", "sweep", "planner", "solver", "problem_hash", "status", "message",
                "worker", "finished")
INTEGER_COLUMNS = ("task", "repeat", "success")
REAL_COLUMNS = ("endpoint_error", "energy", "state_energy", "path_length", "min_margin",
                "build_time", "solve_time", "verify_time", "objective", "final_time")
NONNEGATIVE = ("endpoint_error", "energy", "state_energy", "path_length", "build_time",
               "solve_time", "verify_time")
SCHEMA_V1 = SCHEMA_V2.replace(""",
    objective REAL,                  -- the problem's objective J (version 2)
    final_time REAL                  -- the plan's final time T (version 2)
""", "\n")
APPLICATION_ID = 0x6E68706C
"""``PRAGMA application_id`` of nhplan's run databases ("nhpl")."""
SCHEMA_VERSION = 3
"""``PRAGMA user_version`` of the schema above.  A database without either stamp is taken
for one written before the stamps if its tables, columns, indexes are exactly nhplan's
(and then stamped when a sweep writes to it).  A version-1 database (without the objective
and final_time columns) or version-2 one (without the draws table) is read as it is (those
columns None, no draws) and upgraded in place when a sweep or study writes to it."""
DRAW_COLUMNS = ("study_key", "study", "draw", "loop", "end_error", "energy", "record",
                "worker", "finished")
MAX_RUN_ID = 2 ** 63 - 1
TABLE_COLUMNS = ("id", "sweep", "task", "repeat", "planner", "solver", "status", "success",
                 "endpoint_error", "energy", "state_energy", "path_length", "objective",
                 "final_time", "min_margin", "iterations", "build_time", "solve_time",
                 "verify_time", "message")
"""The columns of :meth:`RunDatabase.to_dataframe` before the sweep's axes."""
FIX = "name a run database written by 'nhplan sweep', or a new file"


def _reference_schema(version: int = SCHEMA_VERSION) -> dict:
    """The shape of nhplan's schema of ``version`` (1: without the columns 2 added; 2:
    without the draws table of 3)."""
    conn = sqlite3.connect(":memory:")
    try:
        conn.executescript({1: SCHEMA_V1, 2: SCHEMA_V2}.get(version, SCHEMA))
        return _schema_of(conn)
    finally:
        conn.close()


def _schema_of(conn) -> dict:
    """The shape of a database: its objects (type, name, table) and every table's columns
    (name, declared type, not null, default, primary key)."""
    objects = sorted(conn.execute("SELECT type, name, tbl_name FROM sqlite_master"))
    columns = {}
    for kind, name, _ in objects:
        if kind == "table":
            columns[name] = [tuple(c[1:]) for c in conn.execute(f"PRAGMA table_info(\"{name}\")")]
    return {"objects": objects, "columns": columns}


def _reason(exc: BaseException) -> str:
    """What SQLite said, without any content of the file (SQLite quotes the text it cannot
    decode)."""
    text = str(exc)
    if "decode" in text.lower():
        return "a text that is not UTF-8"
    if "not a database" in text:
        return "not an SQLite database"
    if "malformed" in text or "corrupt" in text.lower():
        return "the file is damaged (SQLite: database disk image is malformed)"
    return "SQLite cannot read it (" + re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", text)[:80] + ")"


class RunDatabase:
    """An SQLite run database (created if absent).

    An existing file is checked before anything is written to it or read from it: an
    SQLite database stamped as nhplan's (``application_id``, ``user_version``), with
    exactly nhplan's tables, columns and indexes (no triggers, no views), passing SQLite's
    ``quick_check``.  Anything else (another program's database, a damaged file, a schema
    changed by hand) is refused with one line, and nothing is written.  Every value read
    back is checked for its type (a damaged row is refused, naming the run and column).
    """

    def __init__(self, path: str | Path, create: bool = True, where: str = "--db",
                 empty_ok: bool = False):
        check_path(path, where)
        self.path = Path(path)
        self.where = where
        if str(path).endswith(("/", os.sep)):
            raise InputError(f"{where}: {str(path)[:200]} ends with '/', which names a folder; "
                             f"give a file name such as runs.sqlite")
        try:
            exists, is_file = self.path.exists(), self.path.is_file()
        except OSError as exc:
            raise InputError(f"{where}: cannot use {self.path}: {exc.strerror}") from None
        if not create and not is_file:
            raise InputError(f"{self.path}: no such run database (run 'nhplan sweep ... "
                             f"--db {self.path}' first)")
        if exists and not is_file:
            raise InputError(f"{where}: {self.path} is not a regular file (a folder, pipe or "
                             f"device); give the name of a run database file")
        self.conn = None
        try:
            if create:
                self.conn = sqlite3.connect(str(self.path), timeout=30)
            elif os.access(self.path, os.W_OK) and os.access(self.path.parent, os.W_OK):
                # reading: the file is not changed (query_only), and closing removes the
                # -wal and -shm files SQLite makes beside a WAL database (mode=ro leaves them)
                self.conn = sqlite3.connect(str(self.path), timeout=30)
                self.conn.execute("PRAGMA query_only = ON")
            else:                          # a file or folder we may not write: read-only
                self.conn = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro",
                                            uri=True, timeout=30)
            self._check(create, empty_ok)
            if create:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
        except InputError:
            self.close()
            raise
        except (sqlite3.Error, ValueError) as exc:      # ValueError: text that is not UTF-8
            self.close()
            raise InputError(f"{self.path}: not a run database of nhplan ({_reason(exc)}); "
                             f"{FIX}") from None
        except BaseException:
            self.close()
            raise

    def _refuse(self, why: str) -> None:
        raise InputError(f"{self.path}: not a run database of nhplan ({why}); nothing was "
                         f"written to it; {FIX}")

    def _check(self, create: bool, empty_ok: bool = False) -> None:
        conn = self.conn
        app = conn.execute("PRAGMA application_id").fetchone()[0]
        self.version = SCHEMA_VERSION
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        shape = _schema_of(conn)
        if not shape["objects"] and app == 0 and version == 0:
            if empty_ok and not create:
                return
            if not create:
                self._refuse("an empty database: it holds no tables")
            with conn:                                   # a new database, stamped at once
                conn.execute("BEGIN IMMEDIATE")
                for statement in SCHEMA.split(";"):
                    if statement.strip():
                        conn.execute(statement)
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            return
        if app not in (0, APPLICATION_ID):
            self._refuse(f"its application id is {app}, not nhplan's")
        self.version = 1 if version == 0 else version   # unstamped: written by version 1
        if app == APPLICATION_ID and not 1 <= version <= SCHEMA_VERSION:
            self._refuse(f"schema version {version}; this nhplan reads versions 1 to "
                         f"{SCHEMA_VERSION}" + ("; a newer nhplan wrote it" if version >
                                                SCHEMA_VERSION else ""))
        if app == 0 and version != 0:
            self._refuse(f"user_version {version} without nhplan's application id")
        reference = _reference_schema(self.version)
        kinds = {k for k, _, _ in shape["objects"]}
        if kinds - {"table", "index"}:
            self._refuse(f"it has {' and '.join(sorted(kinds - {'table', 'index'}))}s, which "
                         f"nhplan's schema has not")
        if shape != reference:
            tables = set(shape["columns"])
            missing = sorted(set(reference["columns"]) - tables)
            if missing:
                self._refuse(f"no {', '.join(missing)} table")
            extra = sorted(tables - set(reference["columns"]))
            if extra:
                self._refuse(f"{len(extra)} table(s) nhplan's schema has not")
            for t in reference["columns"]:
                if shape["columns"][t] != reference["columns"][t]:
                    self._refuse(f"the {t} table's columns differ from nhplan's")
            self._refuse("its indexes differ from nhplan's")
        found = conn.execute("PRAGMA quick_check(1)").fetchone()[0]
        if found != "ok":
            self._refuse("the file is damaged (SQLite's quick_check fails)")
        if create:               # a new run would take the id of a deleted one with a control
            orphans = len(conn.execute("PRAGMA foreign_key_check(controls)").fetchall())
            if orphans:
                raise InputError(
                    f"{self.path}: the controls table holds {orphans} control(s) of runs the "
                    f"runs table has not (runs deleted by hand?); nothing was written to it; "
                    f"delete those controls too (DELETE FROM controls WHERE run_id NOT IN "
                    f"(SELECT id FROM runs)), or name a new file")
        if create and app == 0:                          # written before the stamps
            with conn:
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                conn.execute("PRAGMA user_version = 1")
        if create and self.version < SCHEMA_VERSION:     # upgraded in place, in one step
            with conn:
                conn.execute("BEGIN IMMEDIATE")
                if self.version == 1:
                    for column in ADDED_IN_2:
                        conn.execute(f"ALTER TABLE runs ADD COLUMN {column} REAL")
                for statement in SCHEMA_DRAWS.split(";"):
                    if statement.strip():
                        conn.execute(statement)
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            self.version = SCHEMA_VERSION

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _query(self, query: str, args=()) -> list:
        try:
            return self.conn.execute(query, args).fetchall()
        except (sqlite3.Error, ValueError) as exc:      # ValueError: text that is not UTF-8
            raise InputError(f"{self.path}: cannot read the run database ({_reason(exc)}); "
                             f"{FIX}") from None

    def register_sweep(self, name: str, spec: dict, created: str) -> None:
        with self.conn:
            self.conn.execute("INSERT INTO sweeps (name, spec, created) VALUES (?, ?, ?) "
                              "ON CONFLICT (name) DO UPDATE SET spec = excluded.spec",
                              (name, json.dumps(spec), created))

    def finished_keys(self) -> set[str]:
        return {k for (k,) in self._query("SELECT run_key FROM runs")}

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

    def finished_draws(self, study_key: str) -> set[tuple[int, str]]:
        """(draw, loop) of every draw the database holds for the study."""
        if self.version < 3:
            return set()
        return {(d, loop) for d, loop in self._query(
            "SELECT draw, loop FROM draws WHERE study_key = ?", (study_key,))}

    def insert_draws(self, rows: list[dict]) -> None:
        """Draws of a study (the open and the closed loop of one draw), in one transaction."""
        with self.conn:
            self.conn.executemany(
                f"INSERT INTO draws ({', '.join(DRAW_COLUMNS)}) VALUES "
                f"({', '.join('?' * len(DRAW_COLUMNS))})",
                [[json.dumps(row[c]) if c == "record" else row[c] for c in DRAW_COLUMNS]
                 for row in rows])

    def draws(self, study_key: str) -> list[dict]:
        """Every draw of a study, by draw and loop, the record decoded; a row whose values
        are not what nhplan writes is refused (:class:`InputError`)."""
        if self.version < 3:
            return []
        out = []
        for values in self._query(f"SELECT id, {', '.join(DRAW_COLUMNS)} FROM draws WHERE "
                                  f"study_key = ? ORDER BY draw, loop", (study_key,)):
            row = dict(zip(("id",) + DRAW_COLUMNS, values))
            where = f"draw row {row['id']}"
            for c in ("study_key", "study", "loop", "worker", "finished"):
                if not isinstance(row[c], str):
                    self._damaged(where, c, f"holds {_kind(row[c])}, not a text")
            if isinstance(row["draw"], bool) or not isinstance(row["draw"], int) or \
                    row["draw"] < 0 or row["loop"] not in ("open", "closed"):
                self._damaged(where, "draw", "is not a whole number >= 0 with loop open or "
                                             "closed")
            for c in ("end_error", "energy"):
                value = row[c]
                if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                        not math.isfinite(value) or value < 0:
                    self._damaged(where, c, f"holds {_kind(value)}, not a finite number >= 0")
            row["record"] = self._json(row["record"], where, "record", dict)
            out.append(row)
        return out

    def __repr__(self) -> str:
        if self.conn is None:
            return f"RunDatabase({str(self.path)[:200]!r}, closed)"
        counts = self._query("SELECT status, count(*) FROM runs GROUP BY status "
                             "ORDER BY count(*) DESC, status")
        total = sum(n for _, n in counts)
        statuses = ", ".join(f"{n} {status}" for status, n in counts)
        if len(statuses) > 120:
            statuses = statuses[:115].rsplit(", ", 1)[0] + ", ..."
        return (f"RunDatabase({str(self.path)[:120]!r}, {total} runs"
                + (f": {statuses})" if counts else ")"))

    def runs(self, sweep: str | None = None) -> list[dict]:
        """Every run (of one sweep), as dictionaries with the JSON columns decoded; a row
        whose values are not what nhplan writes is refused (:class:`InputError`)."""
        if sweep is None:
            return self._select("", ())
        return self._select("WHERE sweep = ?", (sweep,))

    def run(self, run_id: int) -> dict | None:
        """Run ``run_id`` as :meth:`runs` gives it, or None if there is no such run."""
        found = self._select("WHERE id = ?", (self._check_id(run_id),))
        return found[0] if found else None

    def run_ids(self) -> tuple[int, int, int]:
        """How many runs the database holds, its smallest and its largest run id."""
        return tuple(self._query("SELECT count(*), min(id), max(id) FROM runs")[0])

    def _select(self, condition: str, args: tuple) -> list[dict]:
        columns = COLUMNS if self.version != 1 else tuple(c for c in COLUMNS
                                                           if c not in ADDED_IN_2)
        query = f"SELECT id, {', '.join(columns)} FROM runs {condition} ORDER BY id"
        return [self._row({**dict.fromkeys(ADDED_IN_2), **dict(zip(("id",) + columns, values))})
                for values in self._query(query, args)]

    def to_dataframe(self, sweep: str | None = None):
        """The runs (of one sweep) as a pandas DataFrame indexed by run id, one row per run:
        :data:`TABLE_COLUMNS` then one column per sweep axis (its path, e.g.
        ``goal.theta1``) holding the task's value.  ``df.loc[17]`` is the run that
        ``load_result("runs.sqlite#17")`` loads."""
        pandas = import_pandas()
        rows = [{**{c: row[c] for c in TABLE_COLUMNS},
                 **{k: v for k, v in row["inputs"].items() if k not in TABLE_COLUMNS}}
                for row in self.runs(sweep)]
        frame = pandas.DataFrame(rows) if rows else pandas.DataFrame(columns=TABLE_COLUMNS)
        return frame.set_index("id")

    def _damaged(self, run, column: str, what: str):
        raise InputError(f"{self.path}: run {run}: {column} {what}; the database is damaged "
                         f"or was not written by nhplan; {FIX}")

    def _row(self, row: dict) -> dict:
        run = row["id"]
        for c in TEXT_COLUMNS:
            if not isinstance(row[c], str):
                self._damaged(run, c, f"holds {_kind(row[c])}, not a text")
        for c in INTEGER_COLUMNS + ("iterations",):
            value = row[c]
            if value is None and c == "iterations":
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                self._damaged(run, c, f"holds {_kind(value)}, not a whole number >= 0")
        if row["success"] not in (0, 1):
            self._damaged(run, "success", "is neither 0 nor 1")
        for c in REAL_COLUMNS:
            value = row[c]
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or (c in NONNEGATIVE and value < 0):
                self._damaged(run, c, f"holds {_kind(value)}, not a finite number"
                              + (" >= 0" if c in NONNEGATIVE else ""))
        for c, kind in JSON_COLUMNS.items():
            row[c] = self._json(row[c], run, c, kind)
        if row["success"] and row["energy"] is None:
            self._damaged(run, "energy", "is missing for a verified run")
        return row

    def _json(self, text, run, column: str, kind: type):
        if not isinstance(text, str):
            self._damaged(run, column, f"holds {_kind(text)}, not JSON text")
        value = parse_json(text, lambda why: self._damaged(run, column, why))
        if not isinstance(value, kind):
            self._damaged(run, column, f"holds JSON {_kind(value)}, not {_kind(kind())}")
        return value

    def sweeps(self) -> dict[str, dict]:
        """Sweep name -> the sweep as stored (its ``spec``: a mapping)."""
        out = {}
        for name, spec in self._query("SELECT name, spec FROM sweeps ORDER BY created"):
            if not isinstance(name, str):
                self._damaged("-", "a sweep's name", f"is {_kind(name)}, not a text")
            out[name] = self._json(spec, f"- (sweep {name[:40]!r})", "spec", dict)
        return out

    def control(self, run_id: int) -> dict | None:
        """The control JSON of a run, or None if it has no control."""
        text = self.control_text(run_id)
        if text is None:
            return None
        return self._json(text, run_id, "control", dict)

    def control_text(self, run_id: int) -> str | None:
        """The control of a run as stored (JSON text), or None if it has no control."""
        found = self._query("SELECT control FROM controls WHERE run_id = ?",
                            (self._check_id(run_id),))
        if not found:
            return None
        text = found[0][0]
        if not isinstance(text, str):
            self._damaged(run_id, "control", f"holds {_kind(text)}, not the JSON text of a "
                                             f"control")
        return text

    def _check_id(self, run_id) -> int:
        if isinstance(run_id, bool) or not isinstance(run_id, int) or \
                not 0 <= run_id <= MAX_RUN_ID:
            raise InputError(f"{self.path}: run ids are whole numbers from 1 to {MAX_RUN_ID}")
        return run_id


def open_runs(path: str | Path) -> RunDatabase:
    """An existing run database opened for reading (never created, so a mistyped name is
    refused): ``open_runs("runs.sqlite").to_dataframe()``; close it, or use ``with``."""
    return RunDatabase(path, create=False, where="path")


def import_pandas():
    """pandas, which ``to_dataframe`` needs and nhplan does not require."""
    try:
        import pandas
    except ImportError:
        raise InputError("to_dataframe needs pandas: pip install 'nhplan[notebook]'") from None
    return pandas


def split_run_reference(spec: str, where: str) -> tuple[str, int] | None:
    """``runs.sqlite#ID`` as (the database's name, the run id); None for a text without
    '#' (the name of a file).  A malformed reference is refused naming ``where``."""
    if "#" not in spec:
        return None
    name, run = spec.rsplit("#", 1)
    if not re.fullmatch(r"[0-9]{1,19}", run) or not 1 <= int(run) <= MAX_RUN_ID:
        raise ProblemError(f"{where}: expected runs.sqlite#ID with ID a run number (digits "
                           f"0-9 only, from 1 to {MAX_RUN_ID}), got {ascii(spec[:80])}")
    if not name:
        raise ProblemError(f"{where}: expected runs.sqlite#ID: the run database's name is "
                           f"missing before '#'")
    check_path(name, where)
    return name, int(run)


def _kind(value) -> str:
    """What a value is, in words (never the value itself)."""
    if value is None:
        return "nothing (NULL)"
    if isinstance(value, (bytes, bytearray, memoryview)):
        return "a blob"
    return {bool: "a boolean", int: "a whole number", float: "a number", str: "a text",
            dict: "an object", list: "a list"}.get(type(value), type(value).__name__)


def parse_json(text: str, refuse) -> object:
    """JSON text as stored in a run database: NaN, Infinity and deep nesting refused
    (``refuse(why)`` raises)."""
    def constant(name):
        refuse(f"holds {name}, which nhplan never writes")
    try:
        return json.loads(text, parse_constant=constant)
    except InputError:
        raise
    except RecursionError:
        refuse("nests too deeply to be read")
    except ValueError as exc:
        refuse(f"is not valid JSON ({str(exc).split(':')[0][:80]})")


def check_database(path: str | Path, where: str = "--db") -> None:
    """Refuse, without creating or changing anything, a path that cannot be a run database:
    a folder, a name ending in '/', an over-long name, an existing file that is not one of
    nhplan's run databases (checked as :class:`RunDatabase` checks it, and every run and
    sweep in it read back as :meth:`RunDatabase.runs` checks them)."""
    check_path(path, where)
    if str(path).endswith(("/", os.sep)):
        raise InputError(f"{where}: {str(path)[:200]} ends with '/', which names a folder; "
                         f"give a file name such as runs.sqlite")
    target = Path(path)
    try:
        exists = target.exists()
    except OSError as exc:
        raise InputError(f"{where}: cannot use {target}: {exc.strerror}") from None
    if exists:
        with RunDatabase(target, create=False, where=where, empty_ok=True) as db:
            if db.conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]:
                db.sweeps()              # every stored value readable: a damaged row is
                db.runs()                # refused before a sweep appends to the database


def read_control(path: Path, run_id: int, where: str) -> dict:
    """The control of run ``run_id`` in the database at ``path`` (for warm starts).

    The control's stored JSON text is reported to the active
    :func:`~workbench.inputs.reading.record_reads` as ``ABSOLUTE_PATH#ID``: the run, not
    the database file, which grows while a sweep writes to it.  The database is checked as
    :class:`RunDatabase` checks it; the control must be a JSON object (no NaN).
    """
    check_path(path, where)
    try:
        is_file = path.is_file()
    except OSError as exc:
        raise InputError(f"{where}: cannot use {path}: {exc.strerror}") from None
    if not is_file:
        raise InputError(f"{where}: no run database {path}")
    db = RunDatabase(path, create=False, where=where)
    try:
        text = db.control_text(run_id)
        if text is None:
            raise InputError(f"{where}: run {run_id} of {path} has no control (it failed "
                             f"before planning, or there is no such run)")
        control = db._json(text, run_id, "control", dict)
    finally:
        db.close()
    report_read(f"{os.path.abspath(path)}#{run_id}", text)
    return control
