"""OMPL interop: sampling-based seeds (ompl_seed), OMPL's control planners re-simulated by
nhplan, and a sweep written as OMPL's benchmark database."""

import sqlite3
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from conftest import ROOT
from workbench.solve import load_problem, solve
from workbench.planners.ompl_seed.path import path_space_index, plan_path
from workbench.study.ompl_control import plan_control

CLUTTER = ROOT / "problems" / "parking" / "unicycle_clutter.yaml"
CUP = ROOT / "problems" / "parking" / "unicycle_cup.yaml"
FAST_IPOPT = {"N": 40, "expand": True}


def clutter():
    pb = load_problem(CLUTTER)
    return replace(pb, settings={**pb.settings, "ipopt": FAST_IPOPT})


def path(pb, seed=1, space="reeds_shepp"):
    return plan_path(pb, space, 0.3, "RRTConnect", seed, 20000, 0.02, 0.01, 30.0, 200)


def disc_clearance(centre, radius, obstacle):
    """Closed form: a disc's distance to a circle, or to a convex polygon (the nearest
    point of its edges; negative inside)."""
    if obstacle.kind == "circle":
        return np.linalg.norm(centre - obstacle.points[0]) - obstacle.radius - radius
    corners = obstacle.points
    best = np.inf
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        t = np.clip(np.dot(centre - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, np.linalg.norm(centre - (a + t * (b - a))))
    turns = [(b - a)[0] * (centre - a)[1] - (b - a)[1] * (centre - a)[0]
             for a, b in zip(corners, np.roll(corners, -1, axis=0))]
    inside = all(t > 0 for t in turns)
    return (-best if inside else best) - radius


def test_the_seed_path_is_collision_free_and_joins_start_to_goal():
    pb = clutter()
    found = path(pb)
    assert found.solved, found.message
    index = path_space_index(pb.model)
    np.testing.assert_allclose(found.poses[0], pb.q0[index.indices], atol=1e-12)
    np.testing.assert_allclose(found.poses[-1, :2], pb.qd[:2], atol=1e-9)
    obstacles = {c.obstacle.name: c.obstacle for c in pb.constraints.path}
    assert len(obstacles) == 4
    for pose in found.poses:            # the unicycle's body: a disc of 0.16 m at (x, y)
        for o in obstacles.values():
            assert disc_clearance(pose[:2], 0.16, o) >= 0.02 - 1e-9, (pose, o.name)
    exact = ca.Function("exact", [pb.model.q], [ca.vertcat(*[c.checked for c in
                                                              pb.constraints.path])])
    for pose in found.poses:            # and by the exact clearance verification checks
        q = np.array(pb.q0, float)
        q[index.indices] = pose
        assert float(np.min(exact(q).full())) >= 0.02 - 1e-9


def test_same_seed_same_path_other_seed_other_path():
    pb = clutter()
    a, b, c = path(pb, 5), path(pb, 5), path(pb, 6)
    np.testing.assert_array_equal(a.poses, b.poses)
    assert a.checks == b.checks
    assert a.poses.shape != c.poses.shape or not np.array_equal(a.poses, c.poses)


def test_the_seeded_ipopt_solves_the_cup_verified():
    """problems/parking/unicycle_cup.yaml: ipopt from its default start is infeasible there
    (52 s, measured, not repeated here); from OMPL's seed it is solved (ipopt on 30
    intervals: the file's 50 take 1.6x the time)."""
    pb = load_problem(CUP)
    assert pb.solver == "ompl_seed"
    pb = replace(pb, settings={**pb.settings, "ipopt": {"N": 30, "expand": True}})
    r = solve(pb, yardstick=False)
    assert r.success, r.message
    assert r.verification.endpoint_error <= pb.tolerance
    assert min(m["margin"] for m in r.verification.margins) >= 0
    obstacles = [c.obstacle for c in pb.constraints.path]
    for q in r.verification.q:          # the verified motion, by the closed forms
        assert min(disc_clearance(q[:2], 0.16, o) for o in obstacles) >= -1e-9
    assert r.extra["ompl"]["local"] == {"planner": "ipopt", "status": "solved"}
    assert len(r.extra["ompl"]["path"]) == 200


def test_an_ompl_control_plan_resimulated_by_nhplan_ends_where_ompl_says():
    pb = clutter()
    run = plan_control(pb, "RRT", seed=0, propagations=20000, goal_radius=0.1)
    again = plan_control(pb, "RRT", seed=0, propagations=20000, goal_radius=0.1)
    assert run.solved
    np.testing.assert_array_equal(again.control.params, run.control.params)   # repeatable
    np.testing.assert_allclose(run.simulated_end, run.ompl_end, atol=1e-6)
    assert np.linalg.norm(run.ompl_end - pb.qd) <= 0.1
    assert run.min_clearance >= 0
    durations = np.diff(run.control.breakpoints)
    u = np.array([np.array(run.control.function(t, p)).ravel() for t, p in
                  zip(run.control.breakpoints[:-1] + durations / 2, run.control.params)])
    assert run.energy == pytest.approx(np.sum(durations * np.sum(u ** 2, axis=1)), rel=1e-12)


def test_a_sweep_as_ompls_benchmark_database(tmp_path):
    from ompl import _benchmark_statistics as statistics
    from workbench.storage.run_database import RunDatabase
    from workbench.study.sweep.runner import run_sweep
    from workbench.study.sweep.spec import load_sweep
    spec = tmp_path / "sweep.yaml"
    spec.write_text(f"problem: {ROOT / 'problems' / 'src_paper.yaml'}\nname: tiny\nseed: 3\n"
                    "samples: 2\naxes:\n  goal.theta1: {uniform: [0.3, 0.7]}\n"
                    "planners: [sinusoid, lji]\n")
    db = tmp_path / "runs.sqlite"
    run_sweep(load_sweep(spec), db, workers=1, log=lambda s: None)
    from workbench.cli import main
    out = tmp_path / "ompl.db"
    assert main(["sweep-report", str(db), "--ompl-db", str(out)]) == 0
    reference = tmp_path / "reference.db"
    statistics.readBenchmarkLog(str(reference), [], False)       # the script's own tables

    def columns(path):
        conn = sqlite3.connect(path)
        tables = [t for (t,) in conn.execute("SELECT name FROM sqlite_master WHERE "
                                             "type='table' AND name NOT LIKE 'sqlite%'")]
        found = {t: [(c[1], c[2]) for c in conn.execute(f"PRAGMA table_info({t})")]
                 for t in tables}
        conn.close()
        return found
    ours, theirs = columns(out), columns(reference)
    assert set(ours) == set(theirs) == {"experiments", "plannerConfigs", "enums", "runs",
                                        "progress"}
    for table, cols in theirs.items():
        assert ours[table][:len(cols)] == cols, table
    statistics.computeViews(str(out), False)                     # Planner Arena's views
    conn = sqlite3.connect(out)
    best = conn.execute("SELECT count(*) FROM bestPlannerConfigs").fetchone()[0]
    exported = conn.execute(
        "SELECT plannerConfigs.name, runs.task, runs.time, runs.solved, runs.energy, "
        "runs.solution_length, enums.description FROM runs JOIN plannerConfigs ON "
        "plannerConfigs.id = runs.plannerid JOIN enums ON enums.name = 'status' AND "
        "enums.value = runs.status ORDER BY runs.id").fetchall()
    experiment = conn.execute("SELECT name, runcount FROM experiments").fetchall()
    conn.close()
    with RunDatabase(db, create=False) as source:
        rows = source.runs()
    assert best == 2 and experiment == [("tiny", 2)]
    assert exported == [(r["planner"], r["task"], r["solve_time"], r["success"], r["energy"],
                         r["path_length"], r["status"]) for r in rows]
    assert len(rows) == 4 and any(r["success"] for r in rows)


def test_bad_input_is_one_line_naming_the_key(tmp_path, capsys):
    from workbench.cli import main
    from workbench.inputs.errors import ProblemError
    src = str(ROOT / "problems" / "src_paper.yaml")
    assert main(["bench-ompl", src]) == 2
    assert "declares no path point and orientation" in capsys.readouterr().err
    assert main(["bench-ompl", str(CLUTTER), "--goal-radius", "0"]) == 2
    assert "--goal-radius" in capsys.readouterr().err
    db = tmp_path / "runs.sqlite"
    assert main(["sweep-report", str(db)]) == 2          # no such database
    capsys.readouterr()
    with pytest.raises(ProblemError, match=r"solver.settings.local: 'bogus' is not another"):
        solve(clutter(), solver="ompl_seed", settings={"local": "bogus"})
    r = solve(load_problem(src), solver="ompl_seed")
    assert r.status.value == "not_applicable" and "path point and orientation" in r.message
