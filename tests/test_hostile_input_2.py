"""Hostile input (2), issue 26: run databases of every shape (as warm starts, appended to by
``sweep``, read by ``sweep-report``), URDF structure and numbers, huge numbers, Unicode
names, file contents kept out of messages, command-line arguments, and ``kill -9`` of a
pool sweep.  Each test failed before the fix of its class."""

import hashlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ROOT
from workbench import load_problem, problem_from_dict
from workbench.cli import main
from workbench.inputs.errors import InputError
from workbench.storage.run_database import (ADDED_IN_2, COLUMNS, SCHEMA, SCHEMA_V1,
                                             SCHEMA_VERSION, RunDatabase)

TASK = "model: unicycle\nhorizon: 10\nstart: [0, 0, 0]\ngoal: [1, 0.5, 0]\n"
NHPLAN = [sys.executable, "-m", "workbench"]


def _one_line(exc_info, *phrases):
    text = str(exc_info.value)
    assert "\n" not in text and len(text) < 700, text
    assert all(p in text for p in phrases), text
    return text


def _cli(argv, capsys):
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    return rc, err


def _clean_error(argv, capsys, *phrases):
    rc, err = _cli(argv, capsys)
    assert rc == 2, err
    assert err.startswith("nhplan: error: ") and "\n" not in err, err
    assert all(p in err for p in phrases), err
    return err


# -- run databases ---------------------------------------------------------------------
def _control():
    from workbench.dynamics import controls
    return controls.fourier(10.0, [0.1, 0.05]).to_dict()


def _row(**values):
    row = {c: 0 for c in COLUMNS}
    row.update(run_key="k", sweep="s", planner="ipopt", solver="ipopt", settings={},
               inputs={}, problem_hash="h", problem={}, status="solved", success=1,
               energy=0.1, message="", warnings=[], versions={}, worker="w", finished="now")
    row.update(values)
    return row


def _database(path: Path, *sql: str, control=None, row=None) -> Path:
    with RunDatabase(path) as db:
        db.insert(row or _row(), _control() if control is None else control)
        db.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    if sql:
        conn = sqlite3.connect(path)
        conn.executescript(";".join(sql))
        conn.commit()
        conn.close()
    return path


def _zero_page(path):
    data = bytearray(path.read_bytes())
    data[4096:8192] = bytes(4096)
    path.write_bytes(data)


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2 + 100])


def _not_utf8(path):                     # a byte flip inside the stored control's text
    conn = sqlite3.connect(path)
    conn.execute("UPDATE controls SET control = CAST(? AS TEXT)",
                 (b'{"kind": "\xff\xfe secret"}',))
    conn.commit()
    conn.close()


def _schema_not_utf8(path):             # a flipped byte in the schema's own text
    data = bytearray(path.read_bytes())
    at = data.index(b"runs_by_task")
    data[at + 2] = 0xF5
    path.write_bytes(data)


SHAPES = {
    "a missing column": (["DROP TABLE controls",
                          "CREATE TABLE controls (run_id INTEGER PRIMARY KEY, other TEXT)"],
                         None, "columns differ"),
    "a missing table": (["DROP TABLE sweeps"], None, "no sweeps table"),
    "an extra trigger": (["CREATE TRIGGER t BEFORE INSERT ON runs BEGIN SELECT RAISE(FAIL, "
                          "'no'); END"], None, "triggers"),
    "a control that is NULL": (["DROP TABLE controls", "CREATE TABLE controls (run_id INTEGER "
                                "PRIMARY KEY REFERENCES runs (id), control TEXT NOT NULL)",
                                "INSERT INTO controls VALUES (1, x'00ff')"], None, "a blob"),
    "a control that is a blob": (["UPDATE controls SET control = x'7b7d'"], None, "a blob"),
    "invalid control JSON": (["UPDATE controls SET control = '{secret'"], None,
                             "not valid JSON"),
    "control JSON 10,000 deep": (["UPDATE controls SET control = '" + "[" * 10000 +
                                  "]" * 10000 + "'"], None, "nests too deeply"),
    "a control that is a number": (["UPDATE controls SET control = '5'"], None,
                                   "not an object"),
    "a NaN breakpoint": (["UPDATE controls SET control = replace(control, '[0.0, 10.0]', "
                          "'[0.0, NaN]')"], None, "NaN"),
    "a zeroed page": ([], _zero_page, "damaged"),
    "a truncated file": ([], _truncate, "damaged"),
    "text that is not UTF-8": ([], _not_utf8, "not UTF-8"),
    "a schema that is not UTF-8": ([], _schema_not_utf8, "not UTF-8"),
}


@pytest.mark.parametrize("shape", SHAPES)
def test_warm_starts_from_run_databases_of_every_shape(tmp_path, shape):
    sql, damage, phrase = SHAPES[shape]
    db = _database(tmp_path / "runs.sqlite", *sql)
    if damage:
        damage(db)
    (tmp_path / "p.yaml").write_text(TASK + "initial_control: {result: runs.sqlite#1}\n")
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    text = _one_line(info, "runs.sqlite")
    assert phrase.lower() in text.lower() and "secret" not in text
    assert not list(tmp_path.glob("runs.sqlite-*"))      # no -wal or -shm left beside it


@pytest.mark.parametrize("run_id", ["²", " 1", "", "1" + "0" * 30, "-1", "0", "1.0"])
def test_run_ids_that_are_no_run_number(tmp_path, run_id):
    _database(tmp_path / "runs.sqlite")
    (tmp_path / "p.yaml").write_text(TASK + f"initial_control: {{result: 'runs.sqlite#{run_id}'}}\n")
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, "initial_control.result", "run number")


def test_a_good_database_still_warm_starts(tmp_path):
    _database(tmp_path / "runs.sqlite")
    (tmp_path / "p.yaml").write_text(TASK + "initial_control: {result: runs.sqlite#1}\n")
    assert load_problem(tmp_path / "p.yaml").initial_control.m == 2


def _legacy(path: Path) -> Path:
    """A database as nhplan wrote it before the schema stamps (application_id, user_version):
    version 1's tables."""
    conn = sqlite3.connect(path)
    conn.executescript(SCHEMA_V1)
    old = [c for c in COLUMNS if c not in ADDED_IN_2]
    conn.execute(f"INSERT INTO runs ({', '.join(old)}) VALUES "
                 f"({', '.join('?' * len(old))})",
                 [json.dumps(v) if c in ("settings", "inputs", "problem", "warnings", "versions")
                  else v for c, v in _row().items() if c in old])
    conn.execute("INSERT INTO controls VALUES (1, ?)", (json.dumps(_control()),))
    conn.execute("INSERT INTO sweeps VALUES ('s', '{}', 'now')")
    conn.commit()
    conn.close()
    return path


def test_a_database_written_before_the_stamps_is_read_and_stamped(tmp_path):
    db = _legacy(tmp_path / "runs.sqlite")
    with RunDatabase(db, create=False) as conn:
        assert len(conn.runs()) == 1
    with RunDatabase(db) as conn:                  # stamped, and upgraded to the new columns
        assert conn.conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert len(conn.runs()) == 1 and conn.runs()[0]["objective"] is None


SWEEP = """name: tiny
problem: {problem}
planners: [sinusoid]
"""


def _sweep(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(SWEEP.format(problem=ROOT / "problems" / "library" / "chained_3.yaml"))
    return str(path)


def _digest(path: Path) -> str:
    return "".join(hashlib.sha256(p.read_bytes()).hexdigest() for p in
                   sorted(path.parent.glob(path.name + "*")))


@pytest.mark.parametrize("foreign", [
    "CREATE TABLE runs (id INTEGER PRIMARY KEY, x TEXT)",                    # another program
    SCHEMA + "; CREATE TRIGGER t AFTER INSERT ON runs BEGIN DELETE FROM sweeps; END",
    SCHEMA.replace("worker TEXT NOT NULL,", "worker TEXT NOT NULL, secret TEXT,"),
    SCHEMA + "; PRAGMA application_id = 42",
])
def test_a_sweep_refuses_a_foreign_database_before_writing(tmp_path, capsys, foreign):
    db = tmp_path / "runs.sqlite"
    conn = sqlite3.connect(db)
    conn.executescript(foreign)
    conn.commit()
    conn.close()
    before = _digest(db)
    _clean_error(["sweep", _sweep(tmp_path), "--db", str(db), "--workers", "1",
                  "--no-progress"], capsys, "not a run database of nhplan")
    assert _digest(db) == before                       # not a byte written


def test_a_sweep_refuses_a_database_whose_runs_were_deleted_but_not_their_controls(
        tmp_path, capsys):
    """The next run would take a deleted run's id, which its control still holds (found by
    ``nhplan bench-fuzz --seed 8``: an internal error, UNIQUE constraint failed)."""
    db = _database(tmp_path / "runs.sqlite", "DELETE FROM runs")
    before = _digest(db)
    _clean_error(["sweep", _sweep(tmp_path), "--db", str(db), "--workers", "1",
                  "--no-progress"], capsys, "holds 1 control(s) of runs the runs table has not",
                 "DELETE FROM controls WHERE run_id NOT IN (SELECT id FROM runs)")
    assert _digest(db) == before                       # not a byte written
    conn = sqlite3.connect(db)
    conn.execute("DELETE FROM controls WHERE run_id NOT IN (SELECT id FROM runs)")
    conn.commit()
    conn.close()
    assert _cli(["sweep", _sweep(tmp_path), "--db", str(db), "--workers", "1",
                 "--no-progress"], capsys)[0] == 0


@pytest.mark.parametrize("damage", ["foreign", "text energy", "inf energy", "bad spec",
                                    "zeroed page"])
def test_sweep_report_refuses_foreign_and_damaged_databases(tmp_path, capsys, damage):
    db = tmp_path / "runs.sqlite"
    if damage == "foreign":
        sqlite3.connect(db).executescript("CREATE TABLE sweeps (name TEXT, spec TEXT, created "
                                          "TEXT); CREATE TABLE runs (id INTEGER PRIMARY KEY);"
                                          "CREATE TABLE controls (run_id INTEGER, control "
                                          "TEXT)")
    else:
        _database(db)
        conn = sqlite3.connect(db)
        conn.execute("INSERT INTO sweeps VALUES ('s', '{\"axes\": []}', 'now')")
        conn.commit()
        conn.close()
        if damage == "zeroed page":
            _zero_page(db)
        else:
            sql = {"text energy": "UPDATE runs SET energy = 'lots'",
                   "inf energy": "UPDATE runs SET energy = 9e999",
                   "bad spec": "UPDATE sweeps SET spec = '{\"axes\": [{\"kind\": 3}]}'"}[damage]
            conn = sqlite3.connect(db)
            conn.execute(sql)
            conn.commit()
            conn.close()
    _clean_error(["sweep-report", str(db), "--out", str(tmp_path / "report")], capsys,
                 "runs.sqlite")
    assert not (tmp_path / "report").exists()


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
def test_outputs_in_a_folder_that_takes_no_files_are_one_line(tmp_path, capsys):
    """A report folder, an OMPL database and the paper report named in /proc, where no
    file can be created even by root (found by ``nhplan bench-fuzz --seed 14``: an internal
    error, FileNotFoundError of the staging folder): one line naming the user's path."""
    db = tmp_path / "runs.sqlite"
    assert _cli(["sweep", _sweep(tmp_path), "--db", str(db), "--workers", "1",
                 "--no-progress"], capsys)[0] == 0
    _clean_error(["sweep-report", str(db), "--out", "/proc/nhplan-out"], capsys,
                 "--out: cannot write /proc/nhplan-out: ", "nothing is left half written")
    _clean_error(["sweep-report", str(db), "--ompl-db", "/proc/nhplan.db"], capsys,
                 "--ompl-db: cannot write /proc/nhplan.db: ", "nothing is left half written")
    _clean_error(["check", "--paper", "--out", "/proc/nhplan.md"], capsys,
                 "--out: cannot write /proc/nhplan.md: ")
    assert not any(p.name.startswith((".nhplan", "nhplan")) for p in Path("/proc").iterdir())


def test_db_naming_a_folder_or_an_overlong_name(tmp_path, capsys):
    sweep = _sweep(tmp_path)
    _clean_error(["sweep", sweep, "--db", str(tmp_path / "runs.sqlite") + "/"], capsys,
                 "ends with '/'")
    assert not (tmp_path / "runs.sqlite").exists()
    _clean_error(["sweep", sweep, "--db", str(tmp_path / ("r" * 300))], capsys, "255")
    _clean_error(["sweep-report", "r" * 300, "--out", str(tmp_path / "o")], capsys, "255")


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_a_pool_sweep_leaves_no_process(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(f"name: pool\nproblem: {ROOT / 'problems' / 'src_paper.yaml'}\nseed: 1\n"
                    f"samples: 40\naxes:\n  goal.theta1: {{uniform: [0.3, 0.7]}}\n"
                    f"planners: [sinusoid]\n")
    db = tmp_path / "runs.sqlite"
    proc = subprocess.Popen(NHPLAN + ["sweep", str(path), "--db", str(db), "--workers", "2",
                                      "--no-progress"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, cwd=tmp_path)
    deadline, kids = time.time() + 120, []
    while time.time() < deadline:             # both workers (and the resource tracker) up
        kids = _children(proc.pid)
        if len(kids) >= 3:
            break
        time.sleep(0.1)
    assert len(kids) >= 3, kids
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 15
    while time.time() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.1)
    survivors = [k for k in kids if _alive(k)]
    for k in survivors:                       # do not leave them to the next test
        os.kill(k, signal.SIGKILL)
    assert not survivors, f"processes alive after kill -9 of the sweep: {survivors}"


# -- URDF structure and numbers ----------------------------------------------------------
LINK = ('<link name="{name}"><inertial><origin xyz="{com} 0 0" rpy="0 0 0"/><mass '
        'value="{mass}"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" '
        'izz="{izz}"/></inertial></link>')
JOINT = ('<joint name="{name}" type="revolute"><parent link="{parent}"/><child '
         'link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/></joint>')


def _chain(n=2, mass="3", izz="0.06", com="0.25", xyz="0.5 0 0", rpy="0 0 0", axis="0 0 1",
           links="", joints=""):
    text = [LINK.format(name="base", com="0", mass="60", izz="2.4")]
    for i in range(1, n + 1):
        first = i == 1
        text.append(LINK.format(name=f"l{i}", com=com if first else "0.25",
                                mass=mass if first else "3", izz=izz if first else "0.06"))
        text.append(JOINT.format(name=f"j{i}", parent="base" if first else f"l{i - 1}",
                                 child=f"l{i}", xyz=xyz if first else "0.5 0 0",
                                 rpy=rpy if first else "0 0 0", axis=axis if first else "0 0 1"))
    return f'<?xml version="1.0"?><robot name="chain">{"".join(text)}{links}{joints}</robot>'


CYCLE = (LINK.format(name="a", com="0", mass="1", izz="0.1")
         + LINK.format(name="b", com="0", mass="1", izz="0.1"),
         JOINT.format(name="ab", parent="a", child="b", xyz="1 0 0", rpy="0 0 0", axis="0 0 1")
         + JOINT.format(name="ba", parent="b", child="a", xyz="1 0 0", rpy="0 0 0",
                        axis="0 0 1"))


@pytest.mark.parametrize("urdf, phrase", [
    (_chain(links=LINK.format(name="l2", com="0", mass="1", izz="0.1")), "two links are named"),
    (_chain(links=CYCLE[0], joints=CYCLE[1]), "cycle"),
    (_chain(mass="nan"), "not a finite number"),
    (_chain(izz="nan"), "not a finite number"),
    (_chain(com="nan"), "not a finite number"),
    (_chain(rpy="0 0 nan"), "not a finite number"),
    (_chain(xyz="0.5 0 0 7"), "expected 3 numbers, got 4"),
    (_chain(axis="0 0 1 0"), "expected 3 numbers, got 4"),
    (_chain(xyz="1e308 0 0"), "limited to"),
    (_chain(n=1100), "at most 32 joints"),
    (_chain().replace('<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.06"/>', "", 1),
     "no <inertia>"),
])
def test_urdf_that_is_no_tree_or_has_bad_numbers(tmp_path, urdf, phrase):
    (tmp_path / "r.urdf").write_text(urdf)
    t0 = time.perf_counter()
    with pytest.raises(InputError) as info:
        problem_from_dict({"model": {"urdf": "r.urdf"}, "horizon": 10, "start": [0, 0, 0],
                           "goal": [0, 0.2, 0.1]}, tmp_path)
    _one_line(info, "r.urdf", phrase)
    assert time.perf_counter() - t0 < 20


def test_a_good_urdf_chain_still_loads(tmp_path):
    (tmp_path / "r.urdf").write_text(_chain(n=2))
    pb = problem_from_dict({"model": {"urdf": "r.urdf"}, "horizon": 10, "start": [0, 0, 0],
                            "goal": [0, 0.2, 0.1]}, tmp_path)
    assert pb.model.state_names == ("phi", "j1", "j2")


# -- huge numbers -----------------------------------------------------------------------
@pytest.mark.parametrize("text, phrase", [
    (TASK.replace("horizon: 10", "horizon: " + "9" * 5000), "4300 digits"),
    (TASK.replace("start: [0, 0, 0]", "start: [1e20, 0, 0]"), "limited to"),
    (TASK.replace("start: [0, 0, 0]", f"start: [{10 ** 19}, 0, 0]"), "limited to"),
    (TASK + "initial_control: {constant: [1e20, 0]}\n", "limited to"),
    (TASK + "constraints: {path: [{circle: {center: [0.4, 1.0], radius: 1e308}, of: [x, y]}]}\n",
     "limited to"),
])
def test_huge_numbers_are_refused_quickly(tmp_path, text, phrase):
    (tmp_path / "p.yaml").write_text(text)
    t0 = time.perf_counter()
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, phrase)
    assert time.perf_counter() - t0 < 5


def test_a_huge_model_parameter_is_refused(tmp_path):
    text = (ROOT / "problems" / "src_paper.yaml").read_text().replace(
        "../configs/", f"{ROOT / 'configs'}/").replace("p: 0.02", "p: 1e20")
    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, "model.parameters.p", "limited to")


def test_a_fourier_control_of_thousands_of_harmonics(tmp_path):
    rows = ", ".join(["[" + ", ".join(["0.01"] * 6000) + "]"] * 2)
    (tmp_path / "p.yaml").write_text(TASK + f"initial_control: {{fourier: {{constant: [0.1, 0], "
                                            f"cosines: [{rows}]}}}}\n")
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, "harmonics")


def test_a_model_whose_dynamics_are_nan_at_the_start(tmp_path):
    (tmp_path / "m.yaml").write_text("states: [x, y, theta]\npfaffian: {A: [['sin(theta)/(theta "
                                     "- theta)', '-cos(theta)', 0]], actuated: [x, theta]}\n")
    (tmp_path / "p.yaml").write_text("model: {file: m.yaml}\nhorizon: 1\nstart: [0, 0, 0]\n"
                                     "goal: [1, 0, 0]\n")
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, "not a number at the start")


# -- Unicode and duplicate names ---------------------------------------------------------
UNICYCLE = ("states: [{states}]\ncontrols: [{controls}]\naffine: {{G: {{v: [cos(theta), "
            "sin(theta), 0], omega: [0, 0, 1]}}{f}}}\n")


@pytest.mark.parametrize("model, phrase", [
    (UNICYCLE.format(states="ｘ, y, theta", controls="v, omega", f=""), "NFKC"),
    (UNICYCLE.format(states="x, y, theta", controls="v, omega", f=", f: ['ｘ', 0, 0]"), "NFKC"),
    (UNICYCLE.format(states="x, y, theta", controls="v, omega", f=", f: ['x²', 0, 0]"), "NFKC"),
    (UNICYCLE.format(states="x, y, theta", controls="v, v", f="").replace(
        ", omega: [0, 0, 1]", ""), "listed twice"),
    ("states: [x, y]\ncontrols: [u]\nparameters: {ａ: 1}\naffine: {G: {u: [1, a]}}\n", "NFKC"),
])
def test_names_that_unicode_would_merge_and_duplicate_controls(tmp_path, model, phrase):
    (tmp_path / "m.yaml").write_text(model)
    (tmp_path / "p.yaml").write_text("model: {file: m.yaml}\nhorizon: 10\nstart: [0, 0, 0]\n"
                                     "goal: [1, 0.5, 0]\n")
    with pytest.raises(InputError) as info:
        load_problem(tmp_path / "p.yaml")
    _one_line(info, "m.yaml", phrase)


# -- file contents never in messages -----------------------------------------------------
SECRET = "s3cr3tHASHvalue"


@pytest.mark.parametrize("content", [
    f"root:$6${SECRET}$abcdef:19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n",
    f"password={SECRET}: 1\n",
    f"N: 10\n'{SECRET} x': 1\n",
    f"N: {SECRET}$\n",
    f"degree: 'x {SECRET}'\n",
    f"N: 1\nN: 2\n{SECRET}: [unclosed\n",
    f"'{SECRET}\\q': 1\n",
])
def test_a_file_named_as_settings_is_never_quoted(tmp_path, capsys, content):
    (tmp_path / "shadow").write_text(content)
    (tmp_path / "p.yaml").write_text(TASK + "planner_settings: {lji_energy: shadow}\n")
    err = _clean_error(["solve", str(tmp_path / "p.yaml")], capsys)
    assert SECRET not in err and "$6$" not in err and "daemon" not in err, err


@pytest.mark.skipif(not os.access("/etc/shadow", os.R_OK), reason="needs /etc/shadow readable")
def test_etc_shadow_as_planner_settings_prints_none_of_its_bytes(tmp_path, capsys):
    (tmp_path / "p.yaml").write_text(TASK + "planner_settings: {lji_energy: /etc/shadow}\n")
    err = _clean_error(["solve", str(tmp_path / "p.yaml")], capsys)
    message = err.split("planner_settings.lji_energy", 1)[-1]
    for line in Path("/etc/shadow").read_text(errors="replace").splitlines():
        for field in line.split(":"):
            if len(field) >= 4:
                assert field not in message, "a field of /etc/shadow was printed"


# -- command-line arguments --------------------------------------------------------------
def test_overlong_path_components_are_one_line(tmp_path, capsys):
    task = ROOT / "problems" / "library" / "unicycle.yaml"
    _clean_error(["solve", str(task), "--out", str(tmp_path / ("a" * 300)), "--quiet"], capsys,
                 "--out", "255")
    _clean_error(["models", "b" * 300], capsys, "models", "255")
    _clean_error(["solve", "c" * 300 + ".yaml"], capsys, "255")


@pytest.mark.parametrize("address", ["ucx://127.0.0.1:8786", "tls://127.0.0.1:8786",
                                     "inproc://x", "tcp://", "tcp://host:99999"])
def test_schedulers_other_than_tcp_are_refused(tmp_path, capsys, address):
    _clean_error(["sweep", _sweep(tmp_path), "--db", str(tmp_path / "r.sqlite"), "--scheduler",
                  address], capsys, "--scheduler")
    assert not (tmp_path / "r.sqlite").exists()


def test_check_paper_out_naming_a_folder(tmp_path, capsys):
    t0 = time.perf_counter()
    _clean_error(["check", "--paper", "--out", str(tmp_path)], capsys, "--out", "is a folder")
    assert time.perf_counter() - t0 < 5                 # refused before the proofs


def test_the_sinusoid_with_empty_state_bounds(tmp_path):
    from workbench import solve
    pb = problem_from_dict({"model": "chained_3", "horizon": 10, "start": [0, 0, 0],
                            "goal": [1, 0.5, 0.2], "constraints": {"states": {}}})
    result = solve(pb, "sinusoid")
    assert result.success, result.message


def test_a_path_formula_that_overflows_is_named_not_a_number():
    from workbench.dynamics import controls
    from workbench.verification.verify import (describe_violation, verify, violations,
                                               worst_violation)
    pb = problem_from_dict({"model": "unicycle", "horizon": 10, "start": [0, 0, 0],
                            "goal": [1, 0.5, 0],
                            "constraints": {"path": [{"formula": "x*1e308*1e308"}]}})
    v = verify(pb, controls.fourier(10.0, [0.1, 0.05]))
    assert "not a number" in describe_violation(worst_violation(violations(pb, v)))


def test_the_sinusoid_names_a_path_formula_that_overflows():
    pb = problem_from_dict({"model": "unicycle", "horizon": 10, "start": [0, 0, 0],
                            "goal": [1, 0.5, 0],
                            "constraints": {"path": [{"formula": "x*1e308*1e308"}]}})
    from workbench import solve
    r = solve(pb, "sinusoid")
    assert not r.success and "not a number" in r.message and "by inf" not in r.message


@pytest.mark.parametrize("box", [5, [1, 2], {"zz": [0, 1]}, {"theta1": "wide"}])
def test_a_malformed_box_in_an_equivalence_file_is_one_line(tmp_path, capsys, box):
    import yaml
    data = yaml.safe_load((ROOT / "workbench" / "library" / "equivalences" /
                           "23_to_pfaff_darboux.yaml").read_text())
    data["box"] = box
    path = tmp_path / "equivalence.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("nhplan: error: ") and ".box" in err[0]


def test_a_model_whose_values_overflow_gives_a_status_and_no_library_noise(tmp_path):
    """A model file with a coefficient of 1e308 (a valid number; the dynamics overflow at
    the first step): each planner ends with a status (exit 1), and the terminal shows only
    nhplan's lines -- no LAPACK complaint about NaN ("DLASCL ... illegal value", printed by
    the compiled library to standard output), no CasADi warning ("Inf detected"), no
    numpy RuntimeWarning (the LJI stops at a linearisation it cannot step on, the
    re-simulation's integrator fails quietly and says so in the status)."""
    from workbench.models import LIBRARY
    model = (LIBRARY / "unicycle.yaml").read_text()
    data = yaml.safe_load(model)
    data["affine"]["G"]["omega"][0] = 1e308
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "task.yaml").write_text(
        "model: {file: m.yaml}\nhorizon: 10\nstart: [0, 0, 0]\ngoal: [0, 0, pi]\n")
    for planner in ("lji", "ipopt"):
        run = subprocess.run(NHPLAN + ["solve", "task.yaml", "--solver", planner, "--quiet",
                                       "--out", "out"], cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
        assert run.returncode == 1, (planner, run.stdout, run.stderr)
        assert run.stderr == "", (planner, run.stderr)
        assert "DLASCL" not in run.stdout and "illegal value" not in run.stdout, run.stdout
        status = next(line for line in run.stdout.splitlines() if "status" in line)
        assert "diverged" in status if planner == "lji" else "solver_error" in status
