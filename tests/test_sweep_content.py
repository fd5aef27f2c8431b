"""Sweeps and the files their tasks read: a run's key holds the content of every file the
task reads (model files, URDFs, result files, runs of a run database), so an edited file
makes ``nhplan sweep`` run the task again instead of keeping what the old file gave."""

import json
import re
import shutil
import sqlite3

import pytest

from conftest import ROOT
from workbench import controls
from workbench.cli import main
from workbench.storage.run_database import RunDatabase

DIFF_DRIVE = """name: robot_task
model: {file: robot.yaml}
horizon: 10
start: [0, 0, 0]
goal: [1, 0.3, 0]
initial_control: {fourier: {constant: [2, 2], sines: [[1], [-1]]}}
"""

THREE_LINK = """name: urdf_task
model: {urdf: robot.urdf, base: base_link, momentum: 0.02, plane: xy}
horizon: 20
start: [0, 0.3, 0.6, 0.4]
goal: [-0.3, 0.9, 0.2, 1.0]
"""


def sweep(tmp_path, problem: str, body: str, name: str = "sweep.yaml"):
    """A sweep file in tmp_path over the problem text ``problem`` (written beside it, with
    the diff-drive model file as robot.yaml)."""
    if not (tmp_path / "robot.yaml").exists():
        shutil.copy(ROOT / "configs" / "models" / "diff_drive.yaml", tmp_path / "robot.yaml")
    (tmp_path / f"{name}.problem.yaml").write_text(problem)
    path = tmp_path / name
    path.write_text(f"problem: {name}.problem.yaml\n" + body)
    return path


def run(path, db, capsys) -> tuple[int, int]:
    """``nhplan sweep PATH --db DB --workers 1``; (runs already in the database, runs run)."""
    assert main(["sweep", str(path), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    found = re.search(r"(\d+) already in .*, (\d+) to run", out)
    assert found, out
    return int(found[1]), int(found[2])


def energies(db, after: int = 0) -> dict:
    """(task, planner) -> energy of the runs with id above ``after``, all verified."""
    with RunDatabase(db, create=False) as conn:
        rows = [r for r in conn.runs() if r["id"] > after]
    assert rows and all(r["success"] for r in rows), [r["message"] for r in rows]
    return {(r["task"], r["planner"]): r["energy"] for r in rows}


def last_id(db) -> int:
    with sqlite3.connect(db) as conn:
        return conn.execute("SELECT max(id) FROM runs").fetchone()[0]


def assert_rerun_gives_new_energies(path, db, edit, capsys):
    """Run, edit, run again (every run done again, other energies), run a third time
    (nothing to do)."""
    assert run(path, db, capsys) == (0, 2)
    before, first = energies(db), last_id(db)
    edit()
    assert run(path, db, capsys) == (0, 2)           # not "2 already in the database"
    after = energies(db, first)
    assert after.keys() == before.keys()
    for k in before:
        assert after[k] != pytest.approx(before[k], rel=1e-6), k
    assert run(path, db, capsys) == (2, 0)


@pytest.mark.parametrize("old, new", [
    ("parameters: {r: 0.05, b: 0.3}", "parameters: {r: 0.07, b: 0.3}"),    # a default
    ("w_left: [r/2*cos(theta), r/2*sin(theta), -r/b]",                       # a row of G
     "w_left: [r/2*cos(theta), r/2*sin(theta), -r/(2*b)]"),
])
def test_an_edited_model_file_runs_its_tasks_again(tmp_path, capsys, old, new):
    path = sweep(tmp_path, DIFF_DRIVE, """axes:
  goal.x: {values: [1.0, 0.8]}
planners: [{name: ipopt, settings: {N: 20}}]
""")
    model = tmp_path / "robot.yaml"
    assert old in model.read_text()
    assert_rerun_gives_new_energies(
        path, tmp_path / "runs.sqlite",
        lambda: model.write_text(model.read_text().replace(old, new)), capsys)


def test_an_edited_urdf_runs_its_tasks_again(tmp_path, capsys):
    urdf = tmp_path / "robot.urdf"
    shutil.copy(ROOT / "configs" / "robots" / "three_link.urdf", urdf)
    mass = '<origin xyz="0.25 0 0" rpy="0 0 0"/>\n      <mass value="3"/>'   # link1
    assert urdf.read_text().count(mass) == 1
    path = sweep(tmp_path, THREE_LINK, """axes:
  goal.theta1: {values: [0.9, 0.8]}
planners: [{name: ipopt, settings: {N: 10, M: 6}}]
""")
    assert_rerun_gives_new_energies(
        path, tmp_path / "runs.sqlite",
        lambda: urdf.write_text(urdf.read_text().replace(mass, mass.replace('"3"', '"4"'))),
        capsys)


def _write_result(path, constant):
    """A result file whose control is the constant ``constant`` on [0, 10]."""
    path.write_text(json.dumps({"control": controls.fourier(10.0, constant).to_dict()}))


@pytest.mark.parametrize("where", ["problem", "settings"])
def test_an_edited_result_file_runs_its_tasks_again(tmp_path, capsys, where):
    """The initial control from a result file, named by the problem or by the planner's
    settings in the sweep: another stored control, another run."""
    result = tmp_path / "start.json"
    _write_result(result, [2.0, 1.5])
    problem = DIFF_DRIVE.replace("initial_control: {fourier: {constant: [2, 2], "
                                 "sines: [[1], [-1]]}}", "")
    if where == "problem":
        problem += "initial_control: {result: start.json}\n"
        planner = "{name: lji, settings: {N: 20}}"
    else:
        planner = "{name: lji, settings: {N: 20, initial_control: {result: start.json}}}"
    path = sweep(tmp_path, problem, f"""axes:
  goal.x: {{values: [1.0, 0.8]}}
planners: [{planner}]
""")
    assert_rerun_gives_new_energies(path, tmp_path / "runs.sqlite",
                                    lambda: _write_result(result, [1.0, 2.5]), capsys)


def test_a_warm_start_from_the_database_reruns_when_its_run_changes(tmp_path, capsys):
    """Warm starts from run 1 of the very database the sweep writes to: the rows the
    sweep adds do not change the key (nothing to run the second time), another control
    under run 1 does."""
    db = tmp_path / "runs.sqlite"
    first = sweep(tmp_path, DIFF_DRIVE, "name: first\nplanners: [{name: ipopt, settings: "
                  "{N: 20}}]\n", "first.yaml")
    assert run(first, db, capsys) == (0, 1)
    warm = sweep(tmp_path, DIFF_DRIVE.replace("initial_control: {fourier: {constant: [2, 2], "
                                              "sines: [[1], [-1]]}}",
                                              "initial_control: {result: runs.sqlite#1}"),
                 """name: warm
axes:
  goal.x: {values: [1.0, 0.8]}
planners: [{name: lji, settings: {N: 20}}]
""", "warm.yaml")
    assert run(warm, db, capsys) == (0, 2)
    assert run(warm, db, capsys) == (2, 0)           # the database grew; run 1 did not change
    other = json.dumps(controls.fourier(10.0, [1.0, 2.5]).to_dict())
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE controls SET control = ? WHERE run_id = 1", (other,))
    assert run(warm, db, capsys) == (0, 2)
    assert run(warm, db, capsys) == (2, 0)
