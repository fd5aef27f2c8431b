"""Monte-Carlo execution studies through the sweep engine (issue 21): every draw a row of a
real SQLite run database, resumable, the same rows from this process, a local process pool
and a Dask LocalCluster on loopback, and the same numbers as the in-process Monte-Carlo."""

from __future__ import annotations

import os

import numpy as np
import pytest

from workbench import load_problem, solve
from workbench.cli import main
from workbench.execution.closed_loop import Tracker, monte_carlo
from workbench.execution.perturbation import perturbation_from_dict
from workbench.inputs.reading import record_reads
from workbench.storage.run_database import RunDatabase
from workbench.study.tracking import run_study

from _t1_dask import local_cluster
from conftest import ROOT

PROBLEM = ROOT / "problems" / "src_paper.yaml"
SPEC = {"seed": 7, "parameters": {"m1": {"uniform": 0.05, "relative": True},
                                  "m2": {"uniform": 0.05, "relative": True}},
        "initial_state": {"normal": 1e-3}}


@pytest.fixture(scope="module")
def setup():
    with record_reads() as reads:
        problem = load_problem(PROBLEM)
    plan = solve(problem, "ipopt")
    assert plan.success
    tracker = Tracker(problem, plan.control, 2.0, Q=np.eye(3), R=1e-4 * np.eye(2),
                      Qf=1e6 * np.eye(3))
    return problem, plan.control, tracker, dict(reads)


def _study(setup, db, draws, **executor):
    problem, control, tracker, reads = setup
    return run_study(tracker, str(PROBLEM), reads, control.to_dict(), SPEC, draws, str(db),
                     "paper / masses", log=lambda s: None, **executor)


def _rows(db):
    with RunDatabase(db, create=False) as d:
        key = {k for (k,) in d.conn.execute("SELECT DISTINCT study_key FROM draws")}
        assert len(key) == 1
        return {(r["draw"], r["loop"]): (r["end_error"], r["record"]["end"])
                for r in d.draws(key.pop())}


def test_a_study_is_resumed_and_equals_the_in_process_monte_carlo(setup, tmp_path):
    problem, control, tracker, _ = setup
    db = tmp_path / "runs.sqlite"
    first = _study(setup, db, 3, workers=1)
    again = _study(setup, db, 5, workers=1)
    assert (first["written"], first["skipped"]) == (3, 0)
    assert (again["written"], again["skipped"]) == (2, 3)
    direct = monte_carlo(tracker, perturbation_from_dict(SPEC, problem.model), draws=5)
    for loop in ("open", "closed"):
        np.testing.assert_allclose([r.error for r in again[loop]],
                                   [r.error for r in direct[loop]], rtol=1e-12)
        np.testing.assert_allclose(again[loop][4].q, direct[loop][4].q, rtol=1e-12)
    for loop in ("open", "closed"):
        assert again["table"][loop] == pytest.approx(direct["table"][loop], rel=1e-12)
    assert len(_rows(db)) == 10


def test_pool_and_dask_write_the_rows_this_process_writes(setup, tmp_path):
    _study(setup, tmp_path / "serial.sqlite", 4, workers=1)
    _study(setup, tmp_path / "pool.sqlite", 4, workers=2)
    with local_cluster() as address:
        _study(setup, tmp_path / "dask.sqlite", 4, scheduler=address)
    serial = _rows(tmp_path / "serial.sqlite")
    for other in ("pool", "dask"):
        rows = _rows(tmp_path / f"{other}.sqlite")
        assert rows.keys() == serial.keys()
        for k, (error, end) in serial.items():
            assert rows[k][0] == pytest.approx(error, rel=1e-12)
            np.testing.assert_allclose(rows[k][1], end, rtol=1e-12)
    with RunDatabase(tmp_path / "pool.sqlite", create=False) as d:
        workers = {w for (w,) in d.conn.execute("SELECT worker FROM draws")}
    assert str(os.getpid()) not in {w.split(":")[1] for w in workers}


def test_another_plan_is_another_study(setup, tmp_path):
    problem, control, tracker, reads = setup
    db = tmp_path / "runs.sqlite"
    a = _study(setup, db, 2, workers=1)
    other = solve(problem, "lji").control
    b = run_study(Tracker(problem, other, 2.0, Q=np.eye(3), R=1e-4 * np.eye(2),
                          Qf=1e6 * np.eye(3)), str(PROBLEM), reads, other.to_dict(), SPEC, 2,
                  str(db), "paper / masses", workers=1, log=lambda s: None)
    assert a["study_key"] != b["study_key"] and b["skipped"] == 0


def test_track_db_on_the_command_line(tmp_path, capsys):
    db, spec = tmp_path / "runs.sqlite", tmp_path / "pert.yaml"
    spec.write_text("seed: 1\nparameters: {m1: {uniform: 0.05, relative: true}}\n")
    args = ["track", str(PROBLEM), "--perturb", str(spec), "--draws", "2", "--rate", "2",
            "--db", str(db), "--workers", "1"]
    assert main(args) == 0
    assert "0 draws already in" in capsys.readouterr().out
    assert main(args) == 0
    assert "2 draws already in" in capsys.readouterr().out
    assert main(["track", str(PROBLEM), "--workers", "2"]) == 2
    assert "give --db FILE too" in capsys.readouterr().err
    (tmp_path / "foreign.sqlite").write_text("not a database")
    assert main(["track", str(PROBLEM), "--db", str(tmp_path / "foreign.sqlite")]) == 2
    assert (tmp_path / "foreign.sqlite").read_text() == "not a database"
