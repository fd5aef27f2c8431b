"""The notebook API (docs/notebook.md runs), the run database from Python (its repr, its
DataFrame) and load_result of a run database's row, on a real sweep."""

import os
import sys

import numpy as np
import pytest

from conftest import ROOT
from helpers import run_doc
from workbench import InputError, load_result, open_runs, problem_from_dict, solve
from workbench.study.sweep.runner import run_sweep
from workbench.study.sweep.spec import load_sweep



def test_the_notebook_walkthrough_runs(tmp_path, capsys):
    namespace = run_doc("notebook.md", tmp_path)
    printed = capsys.readouterr().out
    assert "True 801" in printed and "RunDatabase('runs.sqlite', 4 runs: 4 solved)" in printed
    assert "['t', 'phi', 'theta1', 'theta2', 'dtheta1', 'dtheta2', 'x_e', 'y_e', 'alpha', " \
           "'beta']" in printed and "Trajectory(801 samples, t in [0, 20] s" in printed
    result, traj, df = namespace["result"], namespace["traj"], namespace["df"]
    for name in traj:
        np.testing.assert_array_equal(df[name].to_numpy(), traj[name])
    assert (tmp_path / "run" / "result.json").exists()
    assert namespace["again"].energy == pytest.approx(result.energy, rel=1e-12)
    table, plan = namespace["table"], namespace["plan"]
    assert plan.energy == pytest.approx(table.energy.min(), rel=1e-12)
    assert namespace["figs"]["states"].axes and namespace["ax"].get_lines()


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    """A real sweep: a task with a negative horizon (no plan) and one that plans, by two
    planners."""
    folder = tmp_path_factory.mktemp("sweep")
    path = folder / "sweep.yaml"
    path.write_text(f"problem: {ROOT / 'problems' / 'src_paper.yaml'}\nname: small\n"
                    "axes:\n  horizon: {values: [-1, 20]}\n"
                    "planners: [sinusoid, {name: ipopt, label: ip, settings: {N: 10}}]\n")
    db = folder / "runs.sqlite"
    run_sweep(load_sweep(path), db, workers=1, log=lambda s: None)
    return db


def test_the_database_prints_its_path_and_statuses(database):
    with open_runs(database) as runs:
        text = repr(runs)
    assert text == f"RunDatabase({str(database)!r}, 4 runs: 2 invalid_input, 2 solved)"
    assert repr(runs) == f"RunDatabase({str(database)!r}, closed)"


def test_the_database_table_holds_every_run(database):
    with open_runs(database) as runs:
        rows, table = runs.runs(), runs.to_dataframe()
    assert list(table.index) == [r["id"] for r in rows]
    assert list(table.columns[:6]) == ["sweep", "task", "repeat", "planner", "solver", "status"]
    for r in rows:
        line = table.loc[r["id"]]
        assert (line.planner, line.status, line.horizon) == (r["planner"], r["status"],
                                                             r["inputs"]["horizon"])
        assert line.energy == r["energy"] or (r["energy"] is None and np.isnan(line.energy))


def test_a_run_loads_as_the_result_it_stored(database):
    with open_runs(database) as runs:
        row = next(r for r in runs.runs() if r["planner"] == "ip" and r["success"])
        stored = runs.control(row["id"])
    plan = load_result(f"{database}#{row['id']}")
    assert plan.status.value == "solved" and plan.solver == "ipopt"
    assert plan.settings == row["settings"] and plan.iterations == row["iterations"]
    assert plan.energy == pytest.approx(row["energy"], rel=1e-12)
    assert plan.endpoint_error == pytest.approx(row["endpoint_error"], rel=1e-6, abs=1e-13)
    assert plan.extra["run"]["id"] == row["id"] and plan.extra["run"]["inputs"] == row["inputs"]
    from workbench.dynamics.controls import from_dict
    t = np.linspace(0, plan.problem.T, 301)
    np.testing.assert_array_equal(plan.control(t), from_dict(stored)(t))
    fresh = solve(problem_from_dict(row["problem"], database.parent), "ipopt", row["settings"])
    np.testing.assert_allclose(plan.control(t), fresh.control(t), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, message", [
    ("{db}#99", r"^path: \S+runs.sqlite has no run 99 \(its 4 runs have ids 1 to 4"),
    ("{db}#1", r"^path: run 1 of \S+ stored no plan \(status invalid_input: horizon"),
    ("{db}#x", r"^path: expected runs.sqlite#ID with ID a run number"),
    ("{folder}/none.sqlite#3", r"^path: no run database \S+none.sqlite"),
    ("{folder}/none", r"^path: no file or folder \S+none \(give a result.json"),
    ("{folder}", r"^path: the folder \S+ holds no result.json"),
])
def test_what_cannot_be_loaded_is_one_line_naming_the_argument(database, name, message):
    with pytest.raises(InputError, match=message) as caught:
        load_result(name.format(db=database, folder=database.parent))
    assert "\n" not in str(caught.value)


def test_without_pandas_the_dataframe_says_how_to_get_it(database, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)          # import pandas fails
    with open_runs(database) as runs, \
            pytest.raises(InputError, match=r"pip install 'nhplan\[notebook\]'"):
        runs.to_dataframe()


def test_a_missing_database_is_not_created(tmp_path):
    with pytest.raises(InputError, match="no such run database"):
        open_runs(tmp_path / "runs.sqlite")
    assert not (tmp_path / "runs.sqlite").exists()


def test_a_problem_prints_in_one_short_line(src_paper):
    text = repr(src_paper)
    assert "\n" not in text and len(text) < 300
    for part in ("'src_manipulator' (n=3, m=2)", "T=20", "objective='∫|u|² dt'",
                 "solver='ipopt'", "q0=[0, 0, 0.3927]"):
        assert part in text, part


def test_the_plot_helpers_come_from_the_package_and_matplotlib_only_when_asked():
    import subprocess
    import sys
    code = ("import sys, workbench; assert 'matplotlib' not in sys.modules; "
            "from workbench import plot_states; import workbench.report as r; "
            "assert plot_states is r.plot_states; assert 'matplotlib' in sys.modules; "
            "import matplotlib; print(matplotlib.get_backend())")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    import workbench
    with pytest.raises(AttributeError, match="no attribute 'plot_everything'"):
        workbench.plot_everything
