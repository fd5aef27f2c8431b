"""Sweeps: the task set, the run database, resumption after kill -9, the executors (a real
Dask LocalCluster on loopback), warm starts from a database and the sweep report."""

import os
import signal
import sqlite3
import time

import numpy as np
import pytest

from _t1_dask import local_cluster
from _t3_fork import Forked
from conftest import ROOT
from helpers import run_here
from workbench.cli import main
from workbench.inputs.errors import InputError
from workbench import problem_from_dict
from workbench.solve import BuildCache, solve
from workbench.storage.run_database import RunDatabase
from workbench.study.sweep.report import analyse
from workbench.study.sweep.runner import jobs, run_sweep
from workbench.study.sweep.spec import inline_settings, load_sweep

SRC = ROOT / "problems" / "src_paper.yaml"
CHAINED = ROOT / "problems" / "library" / "chained_3.yaml"


def sweep_file(tmp_path, body: str, name="sweep.yaml", problem=SRC):
    path = tmp_path / name
    path.write_text(f"problem: {problem}\n" + body)
    return path


RANDOM8 = """name: random8
seed: 7
samples: 4
axes:
  goal.x2: {uniform: [-0.3, 0.3]}
  goal.x3: {uniform: [0.3, 0.7]}
planners: [{name: lji, settings: {N: 10}}, {name: sinusoid, label: sin}]
"""
"""Eight runs on the chained form (tens of milliseconds each): what these tests check is the
sweep machinery, not the planners."""


def random8(tmp_path, samples: int = 4, planners: str | None = None, name="sweep.yaml"):
    body = RANDOM8.replace("samples: 4", f"samples: {samples}")
    if planners:
        body = body.replace(body[body.index("planners:"):], f"planners: {planners}\n")
    return sweep_file(tmp_path, body, name, CHAINED)


def test_tasks_are_the_grid_product_times_the_seeded_draws(tmp_path):
    path = sweep_file(tmp_path, """seed: 3
samples: 4
axes:
  horizon: {values: [10, 20]}
  model.parameters.p: {linspace: [0, 0.04, 3]}
  goal.theta1: {uniform: [0.2, 0.4]}
planners: [lji]
""")
    sweep = load_sweep(path)
    tasks = sweep.tasks()
    assert len(tasks) == 2 * 3 * 4
    combos = {(t.inputs["horizon"], t.inputs["model.parameters.p"]) for t in tasks}
    assert combos == {(T, p) for T in (10.0, 20.0) for p in (0.0, 0.02, 0.04)}
    draws = [t.inputs["goal.theta1"] for t in tasks[:4]]
    rng = np.random.default_rng(3)
    assert draws == [rng.uniform(0.2, 0.4) for _ in range(4)]       # seeded, in order
    assert [t.inputs["goal.theta1"] for t in tasks[4:8]] == draws   # same draws per grid point
    pb = problem_from_dict(tasks[5].problem, sweep.base_dir)
    assert pb.T == tasks[5].inputs["horizon"]
    assert pb.model.parameter_values["p"] == tasks[5].inputs["model.parameters.p"]
    assert pb.qd[1] == tasks[5].inputs["goal.theta1"]
    assert pb.qd[0] == pytest.approx(-np.pi / 10) and pb.qd[2] == pytest.approx(np.pi / 2)
    assert load_sweep(path).tasks()[7].problem == tasks[7].problem     # reproducible


@pytest.mark.parametrize("body, message", [
    ("axes: {goal.theta3: {values: [1]}}\nplanners: [lji]", "no state 'theta3'"),
    ("axes: {model.parameters.q: {values: [1]}}\nplanners: [lji]", "model.parameters.p"),
    ("axes: {horizn: {values: [1]}}\nplanners: [lji]", "did you mean 'horizon'"),
    ("axes: {horizon: {values: [1]}}\nsamples: 3\nplanners: [lji]", "samples: the sweep has no random axis"),
    ("axes: {goal.phi: {uniform: [0, 1]}}\nplanners: [lji]", "samples: required"),
    ("axes: {goal.phi: {uniform: [1, 0]}}\nsamples: 2\nplanners: [lji]", "low 1 is above high 0"),
    ("axes: {goal: {linspace: [0, 1, 3]}}\nplanners: [lji]", "list its values"),
    ("planners: [lji, lji]", "used twice"),
    ("planners: [ljj]", "did you mean 'lji'"),
    ("planners: [{name: lji, settings: {N: 0}}]", "planners[0].settings.N"),
    ("axes: {horizon: {linspace: [1, 2, 1000001]}}\nplanners: [lji]", "linspace[2]"),
])
def test_bad_sweep_files_name_the_key(tmp_path, body, message):
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_sweep(sweep_file(tmp_path, body))


def _rows(db_path):
    with RunDatabase(db_path, create=False) as db:
        return {(r["task"], r["planner"]): r for r in db.runs()}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k]["status"] == b[k]["status"], k
        assert a[k]["run_key"] == b[k]["run_key"]
        if a[k]["energy"] is not None:
            assert abs(a[k]["energy"] - b[k]["energy"]) <= 1e-9 * max(1, a[k]["energy"]), k


def test_serial_pool_and_dask_localcluster_give_the_same_rows(tmp_path):
    sweep = load_sweep(random8(tmp_path))
    assert len(jobs(sweep)) == 8
    run_sweep(sweep, tmp_path / "serial.sqlite", workers=1, log=lambda s: None)
    run_sweep(sweep, tmp_path / "pool.sqlite", workers=2, log=lambda s: None)
    with local_cluster() as address:
        run_sweep(sweep, tmp_path / "dask.sqlite", scheduler=address, log=lambda s: None)
    workers = {r["worker"] for r in _rows(tmp_path / "dask.sqlite").values()}
    serial_rows = _rows(tmp_path / "serial.sqlite")
    _same(serial_rows, _rows(tmp_path / "pool.sqlite"))
    _same(serial_rows, _rows(tmp_path / "dask.sqlite"))
    assert workers and str(os.getpid()) not in {w.split(":")[1] for w in workers}  # off-process
    assert sum(r["success"] for r in serial_rows.values()) >= 6        # not a sweep of failures
    for r in serial_rows.values():                                      # verified means verified
        if r["success"]:
            assert r["endpoint_error"] <= 1e-8


def test_a_second_run_skips_finished_runs_and_a_grown_sweep_runs_only_the_new(tmp_path):
    db = tmp_path / "runs.sqlite"
    sweep = load_sweep(random8(tmp_path))
    first = run_sweep(sweep, db, workers=1, log=lambda s: None)
    again = run_sweep(sweep, db, workers=1, log=lambda s: None)
    assert (first["written"], again["written"], again["skipped"]) == (8, 0, 8)
    grown = load_sweep(random8(tmp_path, samples=6))
    third = run_sweep(grown, db, workers=1, log=lambda s: None)
    assert (third["written"], third["skipped"]) == (4, 8)        # the same seed, 2 new draws


def _count_rows(db) -> int:
    if not db.exists():
        return 0
    try:
        conn = sqlite3.connect(f"{db.as_uri()}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT count(*) FROM runs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:                                    # its schema not yet written
        return 0


def test_kill_9_loses_at_most_the_runs_in_flight(tmp_path, capsys):
    """Killed when the database holds 2 of its 16 rows (the first process, its schema just
    written), then 7 (a resumed process; closed-form and IPOPT runs of tens of milliseconds
    on the chained form): every row seen before the kill is there, whole, and the resumed
    sweep (here, in this process: what it resumes from is the killed processes' database)
    runs only the rest and gives the rows of a sweep never killed.  The killed processes are
    forked children of this one (tests/_t3_fork.py)."""
    path = random8(tmp_path, samples=8, planners="[sinusoid, {name: ipopt, settings: {N: 20}}]")
    db = tmp_path / "runs.sqlite"
    argv = ["sweep", str(path), "--db", str(db), "--workers", "1", "--no-progress"]
    for wait_rows in (2, 7):
        proc = Forked(argv, tmp_path)
        deadline = time.time() + 120
        while _count_rows(db) < wait_rows and proc.poll() is None and time.time() < deadline:
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait() == -signal.SIGKILL           # killed in the middle of the sweep
        with sqlite3.connect(db) as conn:
            assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            n, distinct = conn.execute("SELECT count(*), count(DISTINCT run_key) FROM runs").fetchone()
            assert n == distinct and n >= wait_rows
            orphans = conn.execute("SELECT count(*) FROM controls WHERE run_id NOT IN "
                                   "(SELECT id FROM runs)").fetchone()[0]
            assert orphans == 0
    done = run_here(capsys, *argv)
    assert done.returncode == 0, done.stderr
    assert f"{n} already in {db}, {16 - n} to run" in done.stdout      # only what was lost
    resumed = _rows(db)
    assert len(resumed) == 16
    clean = tmp_path / "clean.sqlite"
    run_sweep(load_sweep(path), clean, workers=1, log=lambda s: None)
    _same(_rows(clean), resumed)


def test_a_run_in_the_database_is_a_warm_start(tmp_path):
    """Two LJI runs in the database (the warm start reads one)."""
    db = tmp_path / "runs.sqlite"
    sweep = load_sweep(random8(tmp_path, samples=2, planners="[{name: lji, settings: {N: 10}}]"))
    run_sweep(sweep, db, workers=1, log=lambda s: None)
    with RunDatabase(db, create=False) as conn:
        run = next(r for r in conn.runs() if r["planner"] == "lji" and r["success"])
    settings = {**run["settings"], "verbose": False}
    data = dict(run["problem"])
    data["initial_control"] = {"result": f"{db}#{run['id']}"}
    warm = problem_from_dict(data, sweep.base_dir)
    t = np.linspace(0, warm.T, 57)
    lji = solve(problem_from_dict(run["problem"], sweep.base_dir), "lji", settings)
    assert np.allclose(warm.initial_control(t), lji.control(t), atol=1e-12)   # the stored plan
    again = solve(warm, "lji", settings)
    assert again.success and again.iterations == 0          # it already meets the goal
    assert again.energy == pytest.approx(run["energy"], rel=1e-12)
    data["initial_control"] = {"result": f"{db}#99999"}
    with pytest.raises(InputError, match="run 99999 .* has no control"):
        problem_from_dict(data, sweep.base_dir)


def test_invalid_tasks_are_rows_not_crashes(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, """axes:
  horizon: {values: [-1, 20]}
planners: [sinusoid]
"""))
    run_sweep(sweep, tmp_path / "runs.sqlite", workers=1, log=lambda s: None)
    rows = sorted(_rows(tmp_path / "runs.sqlite").values(), key=lambda r: r["task"])
    assert rows[0]["status"] == "invalid_input" and "horizon" in rows[0]["message"]
    assert rows[1]["status"] == "solved"


def test_reused_builds_give_the_plans_of_fresh_builds(src_paper):
    """A built planner reused on another goal (after a grid refinement on the first: the
    LJI's grid goes from 25 to 50 intervals there) must give exactly what a fresh planner
    gives.  Without the energy yardstick (a coarse IPOPT run after each verified LJI plan,
    half this test's time; the plans do not depend on it)."""
    cache, refined = BuildCache(), False
    base = inline_settings(src_paper)
    goals = ([-0.4, 0.3, 1.7], [-0.3, 0.5, 1.6], [-0.2, 0.7, 1.4])
    for name, settings in (("lji", {"N": 25, "verbose": False}), ("ipopt", {"N": 20}),
                           ("lji_energy", {"N": 25, "verbose": False})):
        for goal in goals:
            pb = problem_from_dict({**base, "goal": goal}, src_paper.base_dir)
            reused = solve(pb, name, settings, cache=cache, yardstick=False)
            fresh = solve(pb, name, settings, yardstick=False)
            assert reused.status == fresh.status and reused.iterations == fresh.iterations
            assert reused.energy == pytest.approx(fresh.energy, rel=1e-12, abs=1e-14)
            assert reused.extra.get("grids") == fresh.extra.get("grids")
            refined |= goal != goals[-1] and len(reused.extra.get("grids") or ()) > 1
    assert refined and cache.hits >= 6             # a build was reused after a refinement


def test_analysis_of_known_rows():
    rows = [{"task": 0, "repeat": 0, "planner": "a", "success": 1, "energy": 2.0, "solve_time": 1, "status": "ok"},
            {"task": 0, "repeat": 0, "planner": "b", "success": 1, "energy": 1.0, "solve_time": 2, "status": "ok"},
            {"task": 1, "repeat": 0, "planner": "a", "success": 1, "energy": 3.0, "solve_time": 1, "status": "ok"},
            {"task": 1, "repeat": 0, "planner": "b", "success": 0, "energy": None, "solve_time": 2, "status": "stalled"}]
    found = analyse(rows, ["a", "b"])
    assert sorted(found["ratio"]["a"]) == [1.0, 2.0] and found["ratio"]["b"] == [1.0]
    assert found["stats"]["b"]["rate"] == 0.5 and found["stats"]["b"]["statuses"] == {"ok": 1, "stalled": 1}
    assert found["pairs"][("a", "b")] == {"tasks": 1, "less": 0.0, "tie": 0.0, "ratio_median": 2.0}
    rows[1]["energy"] = 2.001                     # within 0.1 %: a tie, and both are best
    found = analyse(rows, ["a", "b"])
    assert found["pairs"][("a", "b")]["tie"] == 1.0 and found["stats"]["a"]["best_share"] == 1.0


def test_sweep_and_report_from_the_command_line(tmp_path, capsys):
    path = sweep_file(tmp_path, """name: grid
axes:
  goal.x2: {linspace: [-0.2, 0.2, 2]}
  goal.x3: {linspace: [0.3, 0.6, 2]}
planners: [{name: lji, settings: {N: 10}}, sinusoid]
""", problem=CHAINED)
    db, out = tmp_path / "runs.sqlite", tmp_path / "report"

    def run(*argv):
        code = main(list(map(str, argv)))
        return code, *capsys.readouterr()
    code, stdout, _ = run("sweep", path, "--db", db, "--workers", "1", "--no-progress")
    assert code == 0 and "8 runs written" in stdout
    code, _, err = run("sweep-report", db, "--out", out)
    assert code == 0, err
    md = (out / "sweep_report.md").read_text()
    rows = list(_rows(db).values())
    verified = sum(r["success"] for r in rows if r["planner"] == "lji")
    assert f"| lji | 4 | 0 | {verified} |" in md          # runs, not applicable, verified
    for stem in ("success_and_energy", "solve_time", "task_map"):
        assert (out / "figures" / "grid" / f"{stem}.png").stat().st_size > 1000
    assert "data:image/png;base64" in (out / "sweep_report.html").read_text()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    code, _, err = run("sweep-report", db, "--out", tmp_path / "mine")
    assert code == 2 and "holds other files" in err and err.count("\n") == 1
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"
    code, _, err = run("sweep-report", tmp_path / "absent.sqlite", "--out", out)
    assert code == 2 and "no such run database" in err
    assert not (tmp_path / "absent.sqlite").exists()
