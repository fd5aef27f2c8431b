"""A seeded mutator over nhplan's own input files, and the harness that runs nhplan on
each mutant and checks what a user may rely on (issue 14):

* exit code 2 with one line ``nhplan: error: ...`` naming what is wrong, or
* exit code 0 with a verified plan (result.json says success, its verified error within
  the tolerance), or exit code 1 with a planner failure (a status, no plan passed off), or
  for ``check``/``models`` their verdicts;
* never a traceback or internal error (exit 3), never a run over the time limit, never a
  file created or changed outside ``--out``, never a compiled library's own message on
  the terminal (:data:`LIBRARY_NOISE`, caught at the file descriptors).

Each case is a small tree (problems/, configs/, results/) with one file mutated by one to
three operations: a value replaced by a hostile one (huge or non-finite numbers, formulas
that overflow, deep nesting, long strings, control and zero-width characters, paths of
devices and system files, code), a key deleted or added, a type changed, bytes flipped,
the text truncated or re-encoded, YAML alias bombs.  Cases run in forked children
(``python -m workbench``-equivalent: :func:`workbench.cli.main` in-process), killed at the
time limit; some also as real command-line processes.  ``nhplan bench-fuzz`` runs many;
``tests/test_fuzz.py`` runs a few hundred in CI.
"""

from __future__ import annotations

import io
import json
import os
import random
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import yaml

from ..inputs.reading import parse_yaml

HOSTILE = [
    None, True, False, 0, -1, 1, 2.5, -0.0, 1e308, "1e400", 1e-320, "10**80", "9" * 400,
    "nan", "inf", "-inf", ".nan", "pi/0", "sqrt(-1)", "log(0)", "x" * 100_000,
    "\x1b[31mred\x1b[0m", "a\u200bb", "\u202egoal", "", [], {}, [1, 2, 3], {"a": 1},
    [[1]], "(" * 300 + "1" + ")" * 300, 10 ** 18, 2 ** 63, -10 ** 6, 20001,
    "__import__('os').system('true')", "open('/etc/passwd').read()", "/etc/passwd",
    "../../../../etc/passwd", "/dev/zero", "1" + "+1" * 3000, "lji", "ipopt", "unicycle",
    {"constant": [1e300, 1e300]}, {"result": "/dev/zero"}, {"result": "nowhere.json"},
    {"output_file": "x.txt"}, {"option_file_name": "/etc/passwd"}, {"max_iter": -1},
    "pi", "2*pi", [0, 0, 0], [0.1, 0.2, 0.3, 0.4], "\x00", "line\nbreak", "é✓", 1e6, -1e-9,
]
TEXT_OPERATIONS = ("flip", "truncate", "encode", "alias_bomb", "self_alias", "duplicate_line",
                   "control_key", "tab")
MESSAGE_LIMIT = 700
LIBRARY_NOISE = ("** On entry to", "WARNING(\"", "RuntimeWarning:")
"""What compiled libraries and numpy print on their own (LAPACK's complaint about its
arguments, CasADi's warnings, numpy's floating-point warnings): a user sees it beside
nhplan's status, which should say all there is to say."""


@dataclass
class Case:
    index: int
    kind: str
    target: str                     # the mutated file, relative to the case tree
    mutations: list
    files: dict                     # relative path -> bytes
    argv: list

    def describe(self) -> str:
        return f"case {self.index} ({self.kind}: {self.target}; {'; '.join(self.mutations)})"


@dataclass
class Outcome:
    case: Case
    verdict: str                    # verified, planner_failure, clean_error, accepted, or a defect
    seconds: float
    returncode: object
    stderr: str = ""
    defect: str = ""

    @property
    def is_defect(self) -> bool:
        return bool(self.defect)


@dataclass
class Corpus:
    """The files cases are made of: the repository's problems and configs, the library's
    model and equivalence files, and one result file made at start."""
    root: Path
    problems: list = field(default_factory=list)
    configs: dict = field(default_factory=dict)
    models: list = field(default_factory=list)
    equivalences: list = field(default_factory=list)
    result: bytes = b""
    database: bytes = b""           # a run database of one run (its control) and one sweep
    urdf: bytes = b""
    sweep: bytes = b""

    @classmethod
    def load(cls, root: str | Path, skip: tuple = ()) -> "Corpus":
        """The corpus of a checkout; ``skip`` names folders of problems/ left out (the CI run
        leaves out the spatial problems, whose valid mutants take a minute to plan)."""
        from ..models import LIBRARY
        root = Path(root)
        left_out = {"sweeps", "perturbations", *skip}
        problems = sorted(p for p in (root / "problems").rglob("*.yaml")
                          if not left_out & set(p.relative_to(root / "problems").parts[:-1]))
        if not problems:
            from ..inputs.errors import InputError
            raise InputError(f"--root: {root} has no problems/*.yaml; run from a checkout of nhplan")
        configs = {str(p.relative_to(root)): p.read_bytes() for p in (root / "configs").rglob("*")
                   if p.is_file()}
        corpus = cls(root, problems, configs, sorted(LIBRARY.glob("*.yaml")),
                     sorted((LIBRARY.parent / "equivalences").glob("*.yaml")))
        corpus.result = _a_result(root)
        corpus.database = _a_database(corpus.result)
        corpus.urdf = (root / "configs" / "robots" / "three_link.urdf").read_bytes()
        corpus.sweep = SWEEP.encode()
        return corpus


def _a_result(root: Path) -> bytes:
    """result.json of the sinusoid's plan of the paper's task (a warm start to mutate)."""
    from ..solve import load_problem
    from ..results import result_dict
    from ..solve import solve
    result = solve(load_problem(root / "problems" / "src_paper.yaml"), "sinusoid")
    return json.dumps(result_dict(result), indent=1).encode()


SWEEP = """name: tiny
description: two draws of the chained form's goal, two horizons
problem: ../problems/library/chained_3.yaml
seed: 3
samples: 2
axes:
  goal.x1: {uniform: [0.5, 1.0]}
  horizon: {values: [5, 10]}
planners: [sinusoid, {name: sinusoid, label: again, settings: {refinements: 2}}]
"""
"""The sweep file of sweep cases: eight closed-form runs of a few milliseconds each."""


def _a_database(result: bytes) -> bytes:
    """A run database as ``nhplan sweep`` writes it: one sweep, two runs, one control (that of
    the result file, a warm start for the paper's task)."""
    from ..storage.run_database import COLUMNS, RunDatabase
    control = json.loads(result)["control"]
    with tempfile.TemporaryDirectory(prefix="nhplan-fuzz-db-") as folder:
        path = Path(folder) / "runs.sqlite"
        with RunDatabase(path) as db:
            db.register_sweep("tiny", {"name": "tiny", "description": "", "file": "tiny.yaml",
                                       "seed": 3, "samples": 2, "repeat": 1,
                                       "axes": [{"path": "goal.x1", "kind": "uniform",
                                                 "values": [], "low": 0.5, "high": 1.0},
                                                {"path": "horizon", "kind": "values",
                                                 "values": [5.0, 10.0], "low": 0, "high": 0}],
                                       "planners": [{"label": "sinusoid", "name": "sinusoid",
                                                     "settings": {}}]}, "2026-01-01T00:00:00")
            for i, energy in enumerate((0.9, None)):
                row = {c: None for c in COLUMNS}
                row.update(run_key=f"k{i}", sweep="tiny", task=i, repeat=0, planner="sinusoid",
                           solver="sinusoid", settings={}, inputs={"goal.x1": 0.6 + i / 10,
                                                                   "horizon": 5.0},
                           problem_hash="h", problem={}, status="solved" if i == 0 else
                           "infeasible", success=1 - i, message="", energy=energy,
                           endpoint_error=1e-12 if i == 0 else None, solve_time=0.01,
                           warnings=[], versions={}, worker="w:1",
                           finished="2026-01-01T00:00:01")
                db.insert(row, control if i == 0 else None)
            db.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        return path.read_bytes()


DATABASE_SQL = [
    "DROP TABLE controls", "DROP TABLE sweeps", "ALTER TABLE runs DROP COLUMN energy",
    "ALTER TABLE runs ADD COLUMN secret TEXT", "CREATE TABLE other (x)", "CREATE VIEW v AS SELECT 1",
    "CREATE INDEX extra ON runs (energy)",
    "CREATE TRIGGER t BEFORE INSERT ON runs BEGIN SELECT RAISE(FAIL, 'no'); END",
    "CREATE TRIGGER t AFTER INSERT ON runs BEGIN DELETE FROM sweeps; END",
    "UPDATE controls SET control = x'00ff'", "UPDATE controls SET control = '{bad'",
    "UPDATE controls SET control = '" + "[" * 10000 + "]" * 10000 + "'",
    "UPDATE controls SET control = 'null'", "UPDATE controls SET control = '5'",
    "UPDATE controls SET control = '[]'", "UPDATE controls SET control = CAST(x'7bff22' AS TEXT)",
    "UPDATE controls SET control = replace(control, '0.0, ', 'NaN, ')",
    "UPDATE controls SET control = replace(control, '0.0, ', '1e999, ')",
    "UPDATE controls SET control = replace(control, 'breakpoints', 'x')",
    "UPDATE controls SET control = replace(control, ']', '], \"extra\": 1e400', 1)",
    "UPDATE runs SET energy = 'lots'", "UPDATE runs SET energy = 9e999",
    "UPDATE runs SET energy = -1", "UPDATE runs SET inputs = '[1]'",
    "UPDATE runs SET inputs = '{}'", "UPDATE runs SET success = 7",
    "UPDATE runs SET status = x'00'", "UPDATE runs SET warnings = 'null'",
    "UPDATE runs SET task = 'two'", "UPDATE runs SET solve_time = -5",
    "UPDATE runs SET settings = '" + "{\"a\":" * 5000 + "1" + "}" * 5000 + "'",
    "UPDATE sweeps SET spec = '{\"axes\": 5}'",
    "UPDATE sweeps SET spec = '{\"planners\": [{\"label\": 3}]}'",
    "UPDATE sweeps SET spec = '[]'", "UPDATE sweeps SET name = x'01'",
    "PRAGMA user_version = 7", "PRAGMA application_id = 42", "PRAGMA user_version = 0",
    "DELETE FROM controls", "DELETE FROM runs", "DELETE FROM sweeps",
    "UPDATE runs SET id = 9223372036854775807 WHERE id = 1",
]
"""Changes of a run database: another schema, a trigger, damaged values of every column."""
RUN_IDS = ["1", "1", "2", "3", "²", " 1", "1 ", "", "10^30", "1" + "0" * 30, "0", "-1", "1.0",
           "\u0661", "9223372036854775807", "9223372036854775808", "0x1", "#1"]
"""What follows ``runs.sqlite#`` in a warm start (only 1 has a control)."""


def mutate_database(rng: random.Random, data: bytes):
    """One or two changes of a run database's file: SQL on it (:data:`DATABASE_SQL`) or its
    bytes (a page zeroed, the file truncated, bytes flipped, the header overwritten)."""
    import sqlite3
    done = []
    for _ in range(rng.randint(1, 2)):
        op = rng.choice(["sql"] * 6 + ["zero", "truncate", "flip", "header"])
        if op == "sql":
            statement = rng.choice(DATABASE_SQL)
            with tempfile.TemporaryDirectory(prefix="nhplan-fuzz-db-") as folder:
                path = Path(folder) / "runs.sqlite"
                path.write_bytes(data)
                conn = sqlite3.connect(path)
                try:
                    conn.execute("PRAGMA journal_mode=DELETE")
                    conn.executescript(statement)
                    conn.commit()
                    conn.execute("PRAGMA journal_mode=WAL")
                    conn.close()
                    data = path.read_bytes()
                    done.append(f"sql {statement[:60]}")
                except (sqlite3.Error, ValueError) as exc:       # a damaged file: as it is
                    conn.close()
                    done.append(f"sql {statement[:40]} (refused by SQLite: {str(exc)[:40]})")
        elif op == "zero" and len(data) > 4096:
            page = rng.randrange(len(data) // 4096)
            data = data[:page * 4096] + bytes(4096) + data[(page + 1) * 4096:]
            done.append(f"page {page + 1} zeroed")
        elif op == "truncate" and data:
            data = data[:rng.randrange(len(data))]
            done.append("truncated")
        elif op == "flip" and data:
            buf = bytearray(data)
            for _ in range(rng.randint(1, 40)):
                buf[rng.randrange(len(buf))] = rng.randrange(256)
            data = bytes(buf)
            done.append("bytes flipped")
        else:
            data = b"SQLite format 2\x00" + data[16:] if rng.random() < 0.5 else \
                bytes(100) + data[100:]
            done.append("header overwritten")
    return data, done


URDF_VALUES = ["nan", "inf", "-inf", "1e308", "1e400", "1 2 3 4", "", "abc", "1e-320", "-1", "0",
               "0.5 0", "NaN NaN NaN", "0 0 0", "1e9 0 0", "\u0661 0 0", "0x1 0 0"]
"""Hostile values of a URDF's numeric attributes (xyz, rpy, mass, inertia)."""


def _urdf_chain(n: int) -> bytes:
    link = ('<link name="l{i}"><inertial><origin xyz="0.25 0 0" rpy="0 0 0"/><mass value="3"/>'
            '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.06"/></inertial></link>')
    joint = ('<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>'
             '<origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>')
    body = "".join(link.format(i=i) + (joint.format(i=i, p=i - 1) if i else "")
                   for i in range(n + 1))
    return f'<?xml version="1.0"?><robot name="chain">{body}</robot>'.encode()


def mutate_urdf(rng: random.Random, data: bytes):
    """One or two structural changes of a URDF (a duplicate link, a cycle, a bad number, an
    element removed, a dangling joint, another joint type, a chain of many links) or, at
    times, of its text."""
    import xml.etree.ElementTree as ElementTree
    done = []
    for _ in range(rng.randint(1, 2)):
        try:
            root = ElementTree.fromstring(data)
        except ElementTree.ParseError:
            root = None
        op = rng.choice(["duplicate", "cycle", "number", "number", "number", "delete",
                         "dangling", "type", "chain", "name", "text"])
        if root is None or op == "text":
            data, what = textual(rng, data)
            done.append(what)
            continue
        links, joints = root.findall("link"), root.findall("joint")
        if op == "duplicate" and links:
            copy = ElementTree.fromstring(ElementTree.tostring(rng.choice(links)))
            root.append(copy)
            done.append(f"link {copy.get('name')!r} twice")
        elif op == "cycle":
            for name in ("ca", "cb"):
                root.append(ElementTree.fromstring(
                    f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" '
                    f'ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'))
            for name, a, b in (("jab", "ca", "cb"), ("jba", "cb", "ca")):
                root.append(ElementTree.fromstring(
                    f'<joint name="{name}" type="revolute"><parent link="{a}"/><child '
                    f'link="{b}"/><axis xyz="0 0 1"/></joint>'))
            done.append("an unreachable cycle")
        elif op == "number":
            elements = [e for e in root.iter() if set(e.attrib) & {"xyz", "rpy", "value", "ixx",
                                                                  "izz", "iyy"}]
            if elements:
                e = rng.choice(elements)
                key = rng.choice(sorted(set(e.attrib) & {"xyz", "rpy", "value", "ixx", "izz",
                                                         "iyy"}))
                e.set(key, rng.choice(URDF_VALUES))
                done.append(f"<{e.tag}> {key} = {e.get(key)!r}")
        elif op == "delete":
            parents = [(p, c) for p in root.iter() for c in p]
            p, c = rng.choice(parents)
            p.remove(c)
            done.append(f"<{c.tag}> removed")
        elif op == "dangling" and joints:
            j = rng.choice(joints)
            j.find(rng.choice(["parent", "child"])).set("link", rng.choice(["nowhere", ""]))
            done.append(f"joint {j.get('name')!r} dangling")
        elif op == "type" and joints:
            j = rng.choice(joints)
            j.set("type", rng.choice(["prismatic", "floating", "planar", "spherical", ""]))
            done.append(f"joint {j.get('name')!r} of type {j.get('type')!r}")
        elif op == "chain":
            n = rng.choice([5, 33, 1100])
            data = _urdf_chain(n)
            done.append(f"a chain of {n} links")
            continue
        elif op == "name" and links:
            e = rng.choice(links + joints)
            e.set("name", rng.choice(["ｌｉｎｋ", "a\u200bb", "x" * 300, "", "base link"]))
            done.append(f"a {e.tag} renamed")
        data = ElementTree.tostring(root)
    return data, done


# -- mutations -------------------------------------------------------------------------
def _paths(data, prefix=()):
    """Every key path of a parsed YAML document."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


def _get(data, path):
    for k in path:
        data = data[k]
    return data


def structured(rng: random.Random, data, hostile=HOSTILE):
    """One change of a parsed document; returns (data, description)."""
    paths = [p for p in _paths(data) if p]
    if not paths or not isinstance(data, (dict, list)):
        return rng.choice(hostile), "the whole document replaced"
    path = rng.choice(paths)
    parent, key = _get(data, path[:-1]), path[-1]
    where = ".".join(map(str, path))
    op = rng.choice(("value", "value", "value", "delete", "add", "wrap", "type"))
    if op == "value":
        value = rng.choice(hostile)
        parent[key] = value
        return data, f"{where} = {str(value)[:40]!r}"
    if op == "delete":
        del parent[key]
        return data, f"{where} deleted"
    if op == "add" and isinstance(parent, dict):
        name = rng.choice(["extra", "N", "tol", "tolerance", "\x1b[2Jkey", "ke\u200by", "Model",
                           "solver", "x" * 300, "parameters"])
        parent[name] = rng.choice(hostile)
        return data, f"{where[:60]}: key {name[:20]!r} added"
    if op == "wrap":
        parent[key] = [parent[key]] if rng.random() < 0.5 else {"value": parent[key]}
        return data, f"{where} wrapped"
    value = parent[key]
    parent[key] = str(value) if not isinstance(value, str) else len(value)
    return data, f"{where} type changed"


def textual(rng: random.Random, text: bytes):
    op = rng.choice(TEXT_OPERATIONS)
    if op == "flip" and text:
        data = bytearray(text)
        for _ in range(rng.randint(1, 5)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data), "bytes flipped"
    if op == "truncate" and text:
        return text[:rng.randrange(len(text))], "truncated"
    if op == "encode":
        encoding = rng.choice(["utf-16", "utf-32", "cp1252", "latin-1"])
        return ("# é\n" + text.decode("utf-8", "replace")).encode(encoding, "replace"), \
            f"encoded as {encoding}"
    if op == "alias_bomb":
        bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
            for p, c in zip("abcdefgh", "bcdefghi"))
        return bomb.encode() + text, "alias bomb"
    if op == "self_alias":
        return b"loop: &loop [*loop]\n" + text, "self-referencing alias"
    if op == "duplicate_line" and text.strip():
        lines = text.splitlines(keepends=True)
        i = rng.randrange(len(lines))
        return b"".join(lines[:i + 1] + [lines[i]] + lines[i + 1:]), "a line duplicated"
    if op == "control_key":
        return b"\x1b]0;title\x07key\x1b[31m: 1\n" + text, "control characters in a key"
    return text.replace(b"  ", b"\t", 1), "a tab for indentation"


def mutate(rng: random.Random, original: bytes, json_file: bool = False, hostile=HOSTILE):
    """One to three mutations of a file's bytes; returns (bytes, descriptions)."""
    done, data = [], original
    for _ in range(rng.randint(1, 3)):
        if rng.random() < 0.65:
            try:
                doc = json.loads(data) if json_file else parse_yaml(data.decode(), "mutant")
                json.dumps(doc, default=str)      # not recursive (a self-alias), not too deep
            except Exception:                     # noqa: BLE001 - already broken: mutate text
                doc = None
            if doc is not None:
                doc, what = structured(rng, doc, hostile)
                try:
                    data = (json.dumps(doc) if json_file else
                            yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)).encode()
                    done.append(what)
                    continue
                except (ValueError, TypeError, yaml.YAMLError):
                    pass
        data, what = textual(rng, data)
        done.append(what)
    return data, done


KINDS = {"problem": 44, "settings": 9, "model": 8, "equivalence": 5, "result": 7,
         "database": 12, "urdf": 7, "sweep": 4, "cli": 4}
"""The kinds of case and their weights: which input is mutated."""
SWEEP_HOSTILE = [v for v in HOSTILE if v != 20001] + [3]
"""Hostile values for sweep files: 20001 samples would be a valid sweep of 80,000 runs."""
SWEEP_ARGS = ["--workers", "1", "--no-progress"]


def make_case(corpus: Corpus, seed: int, index: int, kinds: dict | None = None) -> Case:
    """The case ``index`` of the run seeded ``seed`` (reproducible from the two and
    ``kinds``, the weights of the kinds of case: default :data:`KINDS`)."""
    rng = random.Random(f"{seed}:{index}")
    files = dict(corpus.configs)
    weights = KINDS if kinds is None else kinds
    kind = rng.choices(list(weights), list(weights.values()))[0]
    out = ["--out", "out"]
    if kind == "problem":
        path = rng.choice(corpus.problems)
        target = str(path.relative_to(corpus.root))
        files[target], mutations = mutate(rng, path.read_bytes())
        argv = ["solve", target, *out, "--quiet"]
        if rng.random() < 0.3:
            argv += ["--solver", rng.choice(["ipopt", "lji", "lji_energy", "sinusoid"])]
    elif kind == "settings":
        target = rng.choice(["configs/ipopt.yaml", "configs/lji.yaml"])
        files[target], mutations = mutate(rng, corpus.configs[target])
        files["problems/src_paper.yaml"] = (corpus.root / "problems/src_paper.yaml").read_bytes()
        argv = ["solve", "problems/src_paper.yaml", *out, "--quiet", "--solver",
                "ipopt" if "ipopt" in target else "lji"]
    elif kind == "model":
        path = rng.choice(corpus.models)
        target = f"configs/models/{path.name}"
        files[target], mutations = mutate(rng, path.read_bytes())
        if rng.random() < 0.5:
            argv = ["models", target]
        else:
            files["problems/m.yaml"] = _task_for(corpus, path, target)
            argv = ["solve", "problems/m.yaml", *out, "--quiet"]
    elif kind == "equivalence":
        path = rng.choice(corpus.equivalences)
        target = f"equivalences/{path.name}"
        files[target], mutations = mutate(rng, path.read_bytes())
        argv = ["check", target]
    elif kind == "database":
        use = rng.choice(["warm", "warm", "report", "sweep"])
        target = "out/runs.sqlite" if use == "sweep" else "db/runs.sqlite"
        files[target], mutations = mutate_database(rng, corpus.database)
        if use == "warm":
            run_id = rng.choice(RUN_IDS)
            mutations.append(f"warm start from #{run_id[:12]!r}")
            warm = yaml.safe_load((corpus.root / "problems/src_paper.yaml").read_text())
            warm["initial_control"] = {"result": f"../db/runs.sqlite#{run_id}"}
            files["problems/warm.yaml"] = yaml.safe_dump(warm).encode()
            argv = ["solve", "problems/warm.yaml", *out, "--quiet", "--solver",
                    rng.choice(["lji", "ipopt"])]
        elif use == "report":
            argv = ["sweep-report", target, "--out", "out/report"]
        else:
            files["sweeps/tiny.yaml"] = corpus.sweep
            files["problems/library/chained_3.yaml"] = (
                corpus.root / "problems/library/chained_3.yaml").read_bytes()
            files["out/.keep"] = b""
            argv = ["sweep", "sweeps/tiny.yaml", "--db", target, *SWEEP_ARGS]
    elif kind == "urdf":
        target = "configs/robots/r.urdf"
        files[target], mutations = mutate_urdf(rng, corpus.urdf)
        task = yaml.safe_load((corpus.root / "problems/urdf_three_link.yaml").read_text())
        task["model"]["urdf"] = "../configs/robots/r.urdf"
        files["problems/u.yaml"] = yaml.safe_dump(task).encode()
        argv = (["singular", "problems/u.yaml"] if rng.random() < 0.7 else
                ["solve", "problems/u.yaml", *out, "--quiet", "--solver", "ipopt"])
    elif kind == "sweep":
        target = "sweeps/tiny.yaml"
        files[target], mutations = mutate(rng, corpus.sweep, hostile=SWEEP_HOSTILE)
        files["problems/library/chained_3.yaml"] = (
            corpus.root / "problems/library/chained_3.yaml").read_bytes()
        files["out/.keep"] = b""
        argv = ["sweep", target, "--db", "out/runs.sqlite", *SWEEP_ARGS]
    elif kind == "cli":
        target = "(arguments)"
        files["sweeps/tiny.yaml"] = corpus.sweep
        files["problems/library/chained_3.yaml"] = (
            corpus.root / "problems/library/chained_3.yaml").read_bytes()
        files["db/runs.sqlite"] = files["out/good.sqlite"] = corpus.database
        files["db/foreign.sqlite"] = b"SQLite format 3\x00" + bytes(84) + b"not nhplan's"
        files["out/.keep"] = b""
        argv = _hostile_arguments(rng)
        mutations = [" ".join(a[:30] for a in argv)[:120]]
    else:
        target = "results/r.json"
        files[target], mutations = mutate(rng, corpus.result, json_file=True)
        warm = yaml.safe_load((corpus.root / "problems/src_paper.yaml").read_text())
        warm["initial_control"] = {"result": "../results/r.json"}
        files["problems/warm.yaml"] = yaml.safe_dump(warm).encode()
        argv = ["solve", "problems/warm.yaml", *out, "--quiet", "--solver",
                rng.choice(["lji", "ipopt"])]
    return Case(index, kind, target, mutations, files, argv)


LONG = "n" * 300
DB_ARGS = ["out/r.sqlite/", f"out/{LONG}", f"out/{LONG}/r.sqlite", "/dev/null", "out", "db",
           "/proc/nhplan.sqlite", "db/foreign.sqlite", "out/good.sqlite", "", "out/\x1b[2J",
           "problems/library/chained_3.yaml"]
OUT_ARGS = ["out/" + LONG, "/proc/nhplan-out", "problems/library/chained_3.yaml", "",
            f"out/{LONG}/x", "/dev/null"]
REPORT_ARGS = ["out", "out/", "db", "out/" + LONG, "/proc/nhplan-out/v.md", "", "/dev/null",
               "/dev", f"out/{LONG}/v.md", "nowhere/v.md"]
"""--out of check --paper: never a file the case has (overwriting it is what --out asks)."""
SCHEDULERS = ["ucx://127.0.0.1:8786", "tls://127.0.0.1:8786", "inproc://x", "tcp://",
              "tcp://127.0.0.1:99999", "ws://127.0.0.1:1", "", "\x1b[31m", "tcp://:1",
              "tcp://127.0.0.1:notaport", "127.0.0.1"]
CONTROLS = ["db/runs.sqlite#1", "db/runs.sqlite#²", "db/runs.sqlite#", "#1",
            "db/runs.sqlite#" + "9" * 30, "db/foreign.sqlite#1", f"db/{LONG}#1",
            "db/runs.sqlite/#1", "/etc/shadow", "/dev/zero"]


def _hostile_arguments(rng: random.Random) -> list[str]:
    """A command line with hostile arguments: run databases that are folders, over-long
    names, devices or foreign files; transports other than tcp://; worker counts; output
    folders that cannot be; warm starts by odd ids; names of models and planners."""
    task, sweep = "problems/library/chained_3.yaml", "sweeps/tiny.yaml"
    choice = rng.randrange(9)
    if choice == 0:
        return ["sweep", sweep, "--db", rng.choice(DB_ARGS), *SWEEP_ARGS]
    if choice == 1:
        return ["sweep", sweep, "--db", "out/r.sqlite", "--scheduler", rng.choice(SCHEDULERS)]
    if choice == 2:
        return ["sweep", sweep, "--db", "out/r.sqlite", "--no-progress", "--workers",
                rng.choice(["0", "-1", "100000", "abc", "1e3", "", "2" * 40])]
    if choice == 3:
        return ["sweep-report", rng.choice(DB_ARGS), "--out", rng.choice(["out/rep"] + OUT_ARGS)]
    if choice == 4:
        return ["check", "--paper", "--out", rng.choice(REPORT_ARGS)]
    if choice == 5:
        return ["solve", task, "--out", rng.choice(OUT_ARGS), "--quiet", "--solver", "sinusoid"]
    if choice == 6:
        return ["models", rng.choice([LONG, "\x1b[2J", "ｕnicycle", "", "/dev/zero",
                                      "/etc/shadow", "db/runs.sqlite", f"{LONG}/x", "unicycle"])]
    if choice == 7:
        return ["singular", task, "--control", rng.choice(CONTROLS)]
    return [rng.choice(["settings", "solve", "sweep-report", "compare"]),
            rng.choice([LONG, "\x1b[31m", "", "ｌｊｉ", "-", "--", "db/runs.sqlite"])]


def _task_for(corpus: Corpus, model_path: Path, target: str) -> bytes:
    """A problem on the model file ``target``: the library problem of that model, if any."""
    for p in corpus.problems:
        try:
            data = yaml.safe_load(p.read_text())
        except yaml.YAMLError:
            continue
        model = data.get("model")
        name = model if isinstance(model, str) else (model or {}).get("name")
        if name == model_path.stem:
            data["model"] = {"file": f"../{target}"}
            for key in ("solver", "planner_settings"):
                data.pop(key, None)
            data["solver"] = "ipopt"
            return yaml.safe_dump(data).encode()
    return (f"model: {{file: ../{target}}}\nhorizon: 5\nstart: [0, 0, 0]\ngoal: [0.1, 0.1, 0.1]\n"
            f"solver: ipopt\n").encode()


# -- running -----------------------------------------------------------------------------
def _snapshot(folder: Path) -> dict:
    out = {}
    for p in folder.rglob("*"):
        rel = p.relative_to(folder)
        if rel.parts and rel.parts[0] == "out":
            continue
        try:
            info = p.lstat()
        except OSError:
            continue
        # a folder by its existence only: reading a WAL database makes and removes its -wal
        # and -shm files beside it (the folder's time changes, nothing is left)
        out[str(rel)] = "folder" if stat.S_ISDIR(info.st_mode) else (info.st_size,
                                                                     info.st_mtime_ns)
    return out


MEMORY_LIMIT = 3 * 2 ** 30
"""Address space of a case (a memory bomb then fails with MemoryError, a finding, instead of
exhausting the machine)."""


def _limit_memory() -> None:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _child(main, argv, folder, conn) -> None:
    """Run one case: Python's output caught in buffers, and what compiled libraries write
    to the process's standard output and error (LAPACK's or CasADi's messages, which a
    user of the command line sees as well) caught at file descriptors 1 and 2 and judged
    with it."""
    _limit_memory()
    os.chdir(folder)
    out, err = io.StringIO(), io.StringIO()
    native = [tempfile.TemporaryFile() for _ in range(2)]
    for fd, stream in zip((1, 2), native):
        os.dup2(stream.fileno(), fd)
    try:
        with redirect_stdout(out), redirect_stderr(err):
            rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    except BaseException as exc:                 # noqa: BLE001 - a traceback is the finding
        rc = f"exception {type(exc).__name__}: {str(exc)[:200]}"
    _flush_native_streams()
    for stream in native:
        stream.seek(0)
    outputs = out.getvalue() + native[0].read().decode("utf-8", "replace")
    errors = err.getvalue() + native[1].read().decode("utf-8", "replace")
    conn.send((rc, outputs[-20000:], errors[-20000:]))
    conn.close()
    os._exit(0)                        # no atexit handlers of the parent in the child


def _flush_native_streams() -> None:
    """Python's and C's buffered standard streams written out: C's stdout into a file is
    fully buffered (OpenBLAS prints LAPACK's complaints with printf), and the child ends
    with os._exit, which would drop what is still in the buffer."""
    import ctypes
    sys.__stdout__.flush()
    sys.__stderr__.flush()
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):           # no C library to ask: nothing buffered there
        pass


class _Running:
    """One case in flight: its folder, and a forked child or a real process."""

    def __init__(self, case: Case, cli: bool, time_limit: float, main):
        self.case, self.cli = case, cli
        self.folder = Path(tempfile.mkdtemp(prefix="nhplan-fuzz-"))
        for rel, data in case.files.items():
            (self.folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (self.folder / rel).write_bytes(data)
        self.before = _snapshot(self.folder)
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + time_limit
        if cli:
            self.logs = tempfile.TemporaryDirectory(prefix="nhplan-fuzz-logs-")
            self.out = open(Path(self.logs.name) / "out", "w+")
            self.err = open(Path(self.logs.name) / "err", "w+")
            self.proc = subprocess.Popen([sys.executable, "-m", "workbench", *case.argv],
                                         cwd=self.folder, stdout=self.out, stderr=self.err,
                                         preexec_fn=_limit_memory)
            self.events = [_exit_event(self.proc.pid)]
        else:
            ctx = get_context("fork")
            self.conn, send = ctx.Pipe(duplex=False)
            self.proc = ctx.Process(target=_child, args=(main, case.argv, self.folder, send),
                                    daemon=True)
            self.proc.start()
            send.close()
            self.events = [self.conn, self.proc.sentinel]

    def done(self) -> bool:
        if time.perf_counter() > self.deadline:
            return True
        return self.proc.poll() is not None if self.cli else (
            self.conn.poll() or not self.proc.is_alive())

    def finish(self) -> Outcome:
        seconds = time.perf_counter() - self.t0
        timed_out = time.perf_counter() > self.deadline
        try:
            if self.cli:
                if timed_out:
                    self.proc.kill()
                rc = "timeout" if timed_out else self.proc.wait()
                self.out.seek(0), self.err.seek(0)
                stdout, stderr = self.out.read()[-20000:], self.err.read()[-20000:]
                self.out.close(), self.err.close(), self.logs.cleanup()
                if self.events[0] is not None:
                    os.close(self.events[0])
            else:
                if self.conn.poll():
                    try:
                        rc, stdout, stderr = self.conn.recv()
                    except EOFError:
                        rc, stdout, stderr = f"died ({self.proc.exitcode})", "", ""
                elif timed_out:
                    rc, stdout, stderr = "timeout", "", ""
                else:
                    rc, stdout, stderr = f"died ({self.proc.exitcode})", "", ""
                self.proc.kill()
                self.proc.join(5)
            return _judge(self.case, rc, stdout, stderr, seconds, self.folder, self.before)
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)


def _exit_event(pid: int) -> int | None:
    """A file descriptor that becomes readable when process ``pid`` ends (a pidfd, Linux),
    or None where the platform has none (the case is then polled)."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return None


POLL = 0.005
"""Seconds between looks at a case that gives no event to wait on (a real process where
there is no pidfd)."""


def _wait_for_any(running: list) -> None:
    """Sleep until a case in flight may have ended (its pipe or its process's end, waited
    on as events) or its time limit passes."""
    from multiprocessing.connection import wait
    events = [e for r in running for e in r.events]
    timeout = max(0.0, min(r.deadline for r in running) - time.perf_counter())
    if None in events:
        events, timeout = [e for e in events if e is not None], min(timeout, POLL)
    wait(events, timeout)


def _judge(case, rc, stdout, stderr, seconds, folder, before) -> Outcome:
    def outcome(verdict, defect=""):
        return Outcome(case, verdict, seconds, rc, stderr[-600:], defect)
    after = _snapshot(folder)
    touched = sorted(k for k in after if before.get(k) != after[k])
    if touched:
        return outcome("defect", f"wrote outside --out: {', '.join(touched)[:200]}")
    if rc == "timeout":
        return outcome("defect", f"no answer within the time limit ({seconds:.0f} s)")
    if isinstance(rc, str) or rc not in (0, 1, 2):
        return outcome("defect", f"exit {rc}: {stderr.strip()[-300:]}")
    if "Traceback" in stderr:
        return outcome("defect", "a traceback on stderr")
    noise = next((n for n in LIBRARY_NOISE if n in stdout or n in stderr), None)
    if noise is not None:
        return outcome("defect", f"a library's own message on the terminal ({noise!r})")
    if rc == 2 and case.argv[0] == "sweep" and "--db" in case.argv:
        db = case.argv[case.argv.index("--db") + 1]
        if db in case.files and (folder / db).is_file() and \
                (folder / db).read_bytes() != case.files[db]:
            return outcome("defect", f"a refused sweep changed its database {db}")
    if rc == 2:
        lines = stderr.strip().splitlines()
        if len(lines) != 1 or not lines[0].startswith("nhplan: error: "):
            return outcome("defect", f"an error of {len(lines)} lines: {stderr[:200]!r}")
        if len(lines[0]) > MESSAGE_LIMIT or any(ord(c) < 32 or c == "\x7f" for c in lines[0]):
            return outcome("defect", f"an error line of {len(lines[0])} characters or with "
                                     f"control characters: {lines[0][:120]!r}")
        return outcome("clean_error")
    if case.argv[0] == "sweep" and "--db" in case.argv:
        db = case.argv[case.argv.index("--db") + 1]
        if db in case.files and (folder / db).is_file():
            torn = _torn(folder / db, case.files[db], rc)
            if torn:
                return outcome("defect", torn)
    if case.argv[0] != "solve":
        return outcome("accepted" if rc == 0 else "refuted")
    out = case.argv[case.argv.index("--out") + 1] if "--out" in case.argv else "out"
    result = folder / out / "result.json"
    if not result.is_file():
        return outcome("defect", f"exit {rc} without out/result.json")
    data = json.loads(result.read_text())
    err, tol = data["metrics"]["verified_endpoint_error"], data["metrics"]["tolerance"]
    if rc == 0:
        if not (data["success"] and err is not None and err <= tol):
            return outcome("defect", "exit 0 without a verified plan")
        return outcome("verified")
    if data["success"]:
        return outcome("defect", "exit 1 with a successful result")
    return outcome("planner_failure")


def _torn(path: Path, before: bytes, rc) -> str:
    """A run database after a sweep that wrote to it: whole (integrity_check ok, every
    control belonging to a run), or the defect found."""
    import sqlite3
    if rc != 0:
        return ""
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        try:
            if conn.execute("PRAGMA integrity_check").fetchone()[0] != "ok":
                return f"the sweep left {path.name} damaged"
            orphans = conn.execute("SELECT count(*) FROM controls WHERE run_id NOT IN "
                                   "(SELECT id FROM runs)").fetchone()[0]
            if orphans and orphans != _orphans(before):
                return f"the sweep left {orphans} controls without their run"
        finally:
            conn.close()
    except sqlite3.Error as exc:
        return f"the sweep's database cannot be read afterwards ({str(exc)[:80]})"
    return ""


def _orphans(data: bytes) -> int:
    import sqlite3
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "r.sqlite"
        path.write_bytes(data)
        try:
            conn = sqlite3.connect(path)
            try:
                return conn.execute("SELECT count(*) FROM controls WHERE run_id NOT IN "
                                    "(SELECT id FROM runs)").fetchone()[0]
            finally:
                conn.close()
        except sqlite3.Error:
            return -1


SHARED_MODULES = ("yourdfpy", "sympy", "matplotlib.pyplot", "workbench.models.urdf",
                  "workbench.analysis.describe", "workbench.analysis.equivalence",
                  "workbench.analysis.paper", "workbench.study.sweep.report")
"""Modules the commands of the cases import on first use (URDF reading, SymPy, the figures):
imported once in the parent, before any child is forked, instead of once in every forked
child that needs them (2.3 s for yourdfpy, 1 s for pyplot).  The children run the same code;
the real command-line processes of a run still import everything themselves."""


def _import_shared_modules() -> None:
    import importlib
    for name in SHARED_MODULES:
        try:
            importlib.import_module(name)
        except ImportError:                 # an optional extra not installed: the case says so
            pass


def run(corpus: Corpus, cases: int, seed: int = 0, jobs: int = 2, cli_cases: int = 0,
        time_limit: float = 60.0, progress=None, *, main, kinds: dict | None = None,
        first: int = 0) -> list[Outcome]:
    """``cases`` in-process cases and ``cli_cases`` real processes, ``jobs`` at a time (one
    thread: children are forked from a process that runs nothing else meanwhile).

    ``main`` is the command line's entry point (argv -> exit code), run in the forked child
    of each in-process case; the command line passes its own, so that this module does not
    import the layer above it."""
    if cases:
        _import_shared_modules()
    todo = [(make_case(corpus, seed, first + i, kinds), False) for i in range(cases)]
    todo += [(make_case(corpus, seed, first + cases + i, kinds), True) for i in range(cli_cases)]
    todo.reverse()
    running, outcomes = [], []
    while todo or running:
        while todo and len(running) < jobs:
            case, cli = todo.pop()
            running.append(_Running(case, cli, time_limit, main))
        finished = [r for r in running if r.done()]
        if not finished:
            _wait_for_any(running)
            continue
        for r in finished:
            running.remove(r)
            outcomes.append(r.finish())
            if progress:
                progress(outcomes[-1])
    return sorted(outcomes, key=lambda o: o.case.index)


def summary(outcomes: list[Outcome], slow: float = 5.0) -> dict:
    counts = {}
    for o in outcomes:
        counts[o.verdict] = counts.get(o.verdict, 0) + 1
    times = sorted(o.seconds for o in outcomes)
    return {"cases": len(outcomes), "counts": counts,
            "defects": [o for o in outcomes if o.is_defect],
            "slow": sum(t > slow for t in times),
            "median_seconds": times[len(times) // 2] if times else 0.0,
            "max_seconds": times[-1] if times else 0.0}
