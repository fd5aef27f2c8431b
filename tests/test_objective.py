"""The objective a researcher states (issue 25): a weighted energy int u^T R u dt, a free final
time, minimum time, the path length, weighted sums; honoured where a planner can, a clear
not_applicable where it cannot, and the value always from the independent re-simulation.

Closed forms: Brockett's integrator x' = u1, y' = u2, z' = x u2 - y u1 from 0 to (0, 0, z) in
T costs at least 2 pi |z| / T; with R = diag(r1, r2) the scaling x~ = sqrt(r1) x,
y~ = sqrt(r2) y, z~ = sqrt(r1 r2) z makes it Brockett's again, so the least int u^T R u dt is
2 pi sqrt(r1 r2) |z| / T, reached with r1 int u1^2 = r2 int u2^2.  With J = E + w T the best
T is sqrt(2 pi |z| / w) and J = 2 sqrt(2 pi |z| w).
"""

import math

import numpy as np
import pytest
import yaml

from workbench import ProblemError, Status, load_result, solve
from workbench.solve import problem_from_dict

from conftest import ROOT


def brockett(objective, horizon=1.0, z=1.0, N=60):
    return problem_from_dict({"model": "brockett", "horizon": horizon, "start": [0, 0, 0],
                              "goal": [0, 0, z], "objective": objective,
                              "solver": {"name": "ipopt", "settings": {"N": N}}})


def unicycle(objective, horizon, goal, constraints=None, u0=(0.1, 0.0), N=60):
    data = {"model": "unicycle", "horizon": horizon, "start": [0, 0, 0], "goal": goal,
            "objective": objective, "initial_control": {"constant": list(u0)},
            "solver": {"name": "ipopt", "settings": {"N": N, "retry_from": []}}}
    if constraints:
        data["constraints"] = constraints
    return problem_from_dict(data)


def per_control_energy(result):
    """int u_i^2 dt of each control, by the trapezoid on a fine sampling of the control
    (independent of the verification's Gauss quadrature)."""
    t = np.linspace(0.0, result.problem.T, 20001)
    u = result.control(t)
    return np.trapezoid(u ** 2, t, axis=0)


@pytest.mark.parametrize("planner, rel", [("ipopt", 2e-3), ("lji_energy", 1e-7)])
def test_weighted_energy_meets_the_closed_form(planner, rel):
    r1, r2, z, T = 1.0, 4.0, 1.0, 1.0
    result = solve(brockett({"energy": {"R": {"u2": r2}}}, T, z), planner)
    assert result.success, result.message
    least = 2 * math.pi * math.sqrt(r1 * r2) * abs(z) / T
    assert result.objective == pytest.approx(least, rel=rel)
    assert result.objective >= least * (1 - 1e-9)          # no plan beats the minimum
    e1, e2 = per_control_energy(result)
    assert r1 * e1 + r2 * e2 == pytest.approx(result.objective, rel=1e-6)
    assert r1 * e1 == pytest.approx(r2 * e2, rel=1e-2)   # the optimum balances them
    assert result.energy == pytest.approx(e1 + e2, rel=1e-6)


def test_unweighted_energy_differs_from_weighted():
    """The weight changes the plan: the plain-energy minimiser spends more of the weighted
    energy than the weighted minimiser."""
    plain = solve(brockett("energy"), "lji_energy")
    weighted = solve(brockett({"energy": {"R": {"u2": 4.0}}}), "lji_energy")
    e1, e2 = per_control_energy(plain)
    assert e1 == pytest.approx(e2, rel=1e-3)
    assert e1 + 4 * e2 > weighted.objective * 1.2


def test_free_final_time_meets_the_closed_form():
    w, z = 2 * math.pi, 1.0
    problem = brockett({"energy": 1, "time": w}, {"min": 0.2, "max": 5, "initial": 3}, z)
    result = solve(problem)
    assert result.success, result.message
    assert result.problem.T == pytest.approx(math.sqrt(2 * math.pi * z / w), rel=2e-3)
    assert result.objective == pytest.approx(2 * math.sqrt(2 * math.pi * z * w), rel=2e-3)
    assert result.objective == pytest.approx(result.energy + w * result.problem.T, rel=1e-12)
    assert result.control.breakpoints[-1] == pytest.approx(result.problem.T, rel=1e-12)


def test_minimum_time_under_control_bounds():
    """|v| <= 0.5, |omega| <= 1: a metre straight ahead takes 2 s, half a turn on the spot
    pi s, both at the bound throughout (which is then not warned of)."""
    bounds = {"controls": {"v": [-0.5, 0.5], "omega": [-1, 1]}}
    ahead = solve(unicycle("time", {"min": 0.5, "max": 10}, [1, 0, 0], bounds))
    assert ahead.success, ahead.message
    assert ahead.problem.T == pytest.approx(2.0, rel=1e-6)
    assert not any("bound" in w for w in ahead.warnings)
    turn = solve(unicycle("time", {"min": 0.5, "max": 10}, [0, 0, math.pi], bounds,
                          u0=(0.0, 0.2)))
    assert turn.success, turn.message
    assert turn.problem.T == pytest.approx(math.pi, rel=1e-6)


def test_path_length_is_shortened_towards_its_lower_bound():
    """From (0, 0, 0) to (0, 1, 0): no path is shorter than the straight metre; with the length
    in the objective the verified path is within 1 % of it, where the least-energy plan
    swings out to twice that."""
    shortest = solve(unicycle({"energy": 0.1, "path_length": 1}, 2, [0, 1, 0], N=80))
    least_energy = solve(unicycle("energy", 2, [0, 1, 0], N=80))
    assert shortest.success and least_energy.success
    length = shortest.verification.path_length
    assert 1.0 - 1e-9 <= length <= 1.01
    assert least_energy.verification.path_length > 1.5
    assert shortest.objective == pytest.approx(0.1 * shortest.energy + length, rel=1e-12)
    # independent of the verification's quadrature: the polyline of the sampled path
    t = shortest.verification.t
    x, y = shortest.trajectory["x"], shortest.trajectory["y"]
    assert np.sum(np.hypot(np.diff(x), np.diff(y))) == pytest.approx(length, rel=1e-3)
    assert t[-1] == 2


def test_a_weighted_sum_on_the_paper_task_beats_the_least_energy_plan_on_its_objective():
    data = yaml.safe_load((ROOT / "problems" / "src_paper.yaml").read_text())
    data.pop("solver")
    energy_plan = solve(problem_from_dict(data, ROOT / "problems"), "ipopt")
    data["objective"] = {"energy": 1, "path_length": 1}
    problem = problem_from_dict(data, ROOT / "problems")
    both = solve(problem, "ipopt")
    assert both.success, both.message
    stated = energy_plan.energy + energy_plan.verification.path_length
    assert both.objective < stated - 0.1
    assert both.verification.path_length < energy_plan.verification.path_length


def test_planners_that_cannot_honour_it_say_so():
    free = brockett({"energy": 1, "time": 1}, {"min": 0.5, "max": 4})
    for name in ("lji", "lji_energy", "sinusoid"):
        r = solve(free, name)
        assert r.status is Status.NOT_APPLICABLE
        assert "fixed horizon" in r.message and "[0.5, 4]" in r.message
    length = unicycle({"energy": 1, "path_length": 1}, 2, [0, 1, 0])
    r = solve(length, "lji_energy")
    assert r.status is Status.NOT_APPLICABLE and "path_length" in r.message


def test_a_planner_that_minimises_nothing_reports_the_stated_objective():
    """The sinusoid finds a plan and minimises nothing: its plan is judged by the objective
    (its weighted energy, computed independently here), and is no better than the minimum."""
    problem = brockett({"energy": {"R": {"u2": 4.0}}})
    r = solve(problem, "sinusoid")
    assert r.success
    e1, e2 = per_control_energy(r)
    assert r.objective == pytest.approx(e1 + 4 * e2, rel=1e-6)
    assert r.objective >= 4 * math.pi * (1 - 1e-9)


def test_the_portfolio_returns_the_least_objective():
    problem = brockett({"energy": {"R": {"u2": 4.0}}})
    r = solve(problem, "best", {"planners": ["sinusoid", "lji_energy"], "starts": 1})
    assert r.success
    rows = [row for row in r.extra["portfolio"] if row["objective"] is not None]
    assert r.objective == pytest.approx(min(row["objective"] for row in rows), rel=1e-12)
    assert r.extra["chosen"]["planner"] == "lji_energy"


def test_a_free_horizon_result_loads_back_on_its_chosen_horizon(tmp_path):
    problem = unicycle("time", {"min": 0.5, "max": 10}, [1, 0, 0],
                       {"controls": {"v": [-0.5, 0.5], "omega": [-1, 1]}})
    result = solve(problem)
    result.save(tmp_path / "run")
    back = load_result(tmp_path / "run")
    assert back.problem.T == pytest.approx(result.problem.T, rel=1e-12)
    assert back.objective == pytest.approx(result.objective, rel=1e-9)
    assert back.metrics()["objective_stated"] == "T"


@pytest.mark.parametrize("objective, horizon, message", [
    ({"time": 1}, 2, "objective.time: the horizon is fixed"),
    ({"speed": 1}, 2, "objective.speed: unknown key"),
    ("fuel", 2, "objective: unknown term 'fuel'"),
    ({"energy": {"R": {"omegaa": 2}}}, 2, "did you mean 'omega'"),
    ({"energy": {"R": {"omega": -1}}}, 2, "objective.energy.R.omega"),
    ({"energy": 0}, 2, "every weight is 0"),
    ({"energy": 1}, {"min": 3, "max": 2}, "horizon: max (2) must exceed min (3)"),
    ({"energy": 1}, {"min": 1, "max": 2, "initial": 5}, "horizon.initial: 5 lies outside"),
    ({"energy": 1}, {"max": 2}, "horizon"),
])
def test_bad_objectives_are_refused_by_name(objective, horizon, message):
    with pytest.raises(ProblemError) as err:
        unicycle(objective, horizon, [1, 0, 0])
    assert message in str(err.value)


def test_a_path_length_objective_needs_a_path_point():
    with pytest.raises(ProblemError, match="objective.path_length: model chained_3 declares "
                                           "no path point"):
        problem_from_dict({"model": "chained_3", "horizon": 1, "start": [0, 0, 0],
                           "goal": [1, 0, 0], "objective": "path_length"})


def test_fatrop_refuses_a_free_horizon_at_load():
    with pytest.raises(ProblemError, match="solver.settings.solver: .*free final time"):
        problem_from_dict({"model": "brockett", "horizon": {"min": 1, "max": 2},
                           "start": [0, 0, 0], "goal": [0, 0, 1],
                           "objective": {"energy": 1, "time": 1},
                           "solver": {"name": "ipopt", "settings": {"solver": "fatrop"}}})


def test_a_sweep_stores_and_reports_the_stated_objective(tmp_path):
    from workbench.storage.run_database import RunDatabase
    from workbench.study.sweep import report
    from workbench.study.sweep.runner import run_sweep
    from workbench.study.sweep.spec import load_sweep
    (tmp_path / "task.yaml").write_text(yaml.safe_dump({
        "model": "brockett", "horizon": 1, "start": [0, 0, 0], "goal": [0, 0, 1],
        "objective": {"energy": {"R": {"u2": 4.0}}}}))
    (tmp_path / "sweep.yaml").write_text(
        "problem: task.yaml\naxes:\n  goal.z: {values: [0.5, 1.0]}\n"
        "planners: [lji_energy, sinusoid]\n")
    db = tmp_path / "runs.sqlite"
    run_sweep(load_sweep(tmp_path / "sweep.yaml"), db, workers=1, log=lambda s: None)
    with RunDatabase(db, create=False) as runs:
        rows = runs.runs()
    assert len(rows) == 4 and all(r["success"] for r in rows)
    for r in rows:
        z = r["inputs"]["goal.z"]
        if r["planner"] == "lji_energy":                 # the closed-form minimum
            assert r["objective"] == pytest.approx(4 * math.pi * z, rel=1e-7)
        assert r["objective"] > r["energy"]              # the weight 4 on u2 counts
        assert r["final_time"] == 1.0
    report.write(db, tmp_path / "report")
    md = (tmp_path / "report" / "sweep_report.md").read_text()
    assert "median objective J" in md and "median energy" not in md
    assert "compared by the objective the problem states" in md


def test_a_version_1_run_database_is_read_and_upgraded_in_place(tmp_path):
    """A database an earlier nhplan wrote (no objective, final_time columns): read as it is,
    upgraded when a sweep writes to it, its runs kept."""
    import sqlite3
    from workbench.storage import run_database as rdb
    path = tmp_path / "old.sqlite"
    conn = sqlite3.connect(path)
    conn.executescript(rdb.SCHEMA_V1)
    old = [c for c in rdb.COLUMNS if c not in rdb.ADDED_IN_2]
    values = {c: "{}" if c in ("settings", "inputs", "problem", "versions") else "x"
              for c in old}
    values.update(task=0, repeat=0, success=1, warnings="[]", energy=2.5, iterations=3,
                  endpoint_error=1e-12, state_energy=1.0, path_length=None, min_margin=None,
                  build_time=0.1, solve_time=0.2, verify_time=0.3, status="solved")
    conn.execute(f"INSERT INTO runs ({', '.join(old)}) VALUES ({', '.join('?' * len(old))})",
                 [values[c] for c in old])
    conn.execute(f"PRAGMA application_id = {rdb.APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.commit()
    conn.close()
    with rdb.RunDatabase(path, create=False) as db:
        (row,) = db.runs()
        assert row["energy"] == 2.5 and row["objective"] is None
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == 1     # reading changed nothing
    conn.close()
    with rdb.RunDatabase(path) as db:                  # a sweep opens it to write
        (row,) = db.runs()
        assert row["energy"] == 2.5 and row["objective"] is None
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == rdb.SCHEMA_VERSION == 3
    assert [c[1] for c in conn.execute("PRAGMA table_info(runs)")][-2:] == ["objective",
                                                                             "final_time"]
    conn.close()


def test_solve_and_compare_state_the_objective(tmp_path, capsys, monkeypatch):
    from workbench.cli import main
    from _t2_reports import fewer_figures
    fewer_figures(monkeypatch)         # the figures: tests/test_report.py
    path = tmp_path / "free.yaml"
    path.write_text(yaml.safe_dump({
        "model": "brockett", "horizon": {"min": 0.2, "max": 5}, "start": [0, 0, 0],
        "goal": [0, 0, 1], "objective": {"energy": {"R": {"u2": 4}}, "time": 1},
        "solver": {"name": "ipopt", "settings": {"N": 30}}}))
    assert main(["solve", str(path)]) == 0
    printed = capsys.readouterr().out
    assert "T free in [0.2, 5], objective ∫ uᵀRu dt (R = diag(u1 1, u2 4)) + T" in printed
    assert "  objective " in printed and "  horizon " in printed
    assert main(["compare", str(path), "--solvers", "ipopt,sinusoid", "--out",
                 str(tmp_path / "cmp")]) == 0
    md = (tmp_path / "cmp" / "report.md").read_text()
    assert "objective J = ∫ uᵀRu dt (R = diag(u1 1, u2 4)) + T" in md and "chosen T" in md
    assert "| sinusoid | not_applicable |" in md


def test_a_free_horizon_plan_is_tracked_on_its_chosen_horizon(tmp_path, capsys):
    from workbench.cli import main
    path = tmp_path / "fastest.yaml"
    path.write_text(yaml.safe_dump({
        "model": "unicycle", "horizon": {"min": 0.5, "max": 10}, "start": [0, 0, 0],
        "goal": [1, 0, 0], "objective": "time", "initial_control": {"constant": [0.1, 0]},
        "constraints": {"controls": {"v": [-0.5, 0.5], "omega": [-1, 1]}},
        "solver": {"name": "ipopt", "settings": {"N": 40}}}))
    assert main(["solve", str(path), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    for extra in ([], ["--plan", str(tmp_path / "run" / "result.json")]):
        assert main(["track", str(path), "--draws", "3", *extra]) == 0
        assert "within tol" in capsys.readouterr().out


def test_the_portfolio_skips_the_planners_that_cannot_choose_t():
    problem = brockett({"energy": 1, "time": 2 * math.pi}, {"min": 0.2, "max": 5})
    r = solve(problem, "best", {"starts": 1})
    assert r.success and r.problem.T == pytest.approx(1.0, rel=2e-3)
    skipped = [row for row in r.extra["portfolio"] if row["status"] == "not_applicable"]
    assert {row["planner"] for row in skipped} == {"lji", "lji_energy", "sinusoid"}
    assert all(row["start"] is None and "fixed horizon" in row["reason"] for row in skipped)
    assert "of 2 attempts" in r.message
