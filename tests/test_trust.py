"""Issue 19: every verified plan meets its constraints everywhere, the same input gives the same
answer, and every plan has a yardstick.  The oracle is an independent dense re-simulation:
scipy's DOP853 at rtol 1e-11 with dense output, segment by segment of the control
(tests/_scipy_oracle.py), the constraint minimised by scipy between 20 000 samples, off
every planner's grid."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize_scalar

from workbench import Status, load_problem, problem_from_dict, solve
from workbench.planners.lji import planner as lji_module

from _scipy_oracle import DenseMotion
from conftest import ROOT

UNICYCLE_KEEP_OUT = {
    "model": "unicycle", "horizon": 10, "start": [0, 0, 0], "goal": [1, 0.5, 0],
    "initial_control": {"fourier": {"constant": [0.1, 0.0], "sines": [[0.0], [0.1]]}},
    "constraints": {"path": [{"name": "keep_out",
                              "circle": {"center": [0.5, 0.1], "radius": 0.15}}]},
}


def dense_motion(problem, control) -> DenseMotion:
    return DenseMotion(problem.model.dynamics, control, problem.q0, max_step=problem.T / 400)


def oracle_minimum(problem, control, g, samples=20000, motion=None):
    """min over t of g(q(t), u(t)) along the control, by scipy alone: (value, time).  ``g``
    takes states of shape (n, K) and controls of shape (K, m) and returns K values;
    ``motion``: the control's dense_motion, if the caller has it already."""
    motion = motion or dense_motion(problem, control)
    t = np.linspace(0.0, problem.T, samples)
    values = g(motion(t), control(t))
    k = int(np.argmin(values))
    lo, hi = t[max(k - 1, 0)], t[min(k + 1, samples - 1)]

    def at(s):
        return float(g(motion(np.array([s])), control(np.array([s])))[0])
    best = minimize_scalar(at, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    return min((values[k], t[k]), (best.fun, best.x))


def keep_out(cx, cy, r):
    return lambda q, u: (q[0] - cx) ** 2 + (q[1] - cy) ** 2 - r ** 2


def test_a_path_constraint_without_state_bounds_is_checked():
    """Item 1: with a keep-out circle and no state bound, the margin is the circle's own (on
    0.2 it carried a neighbour's value, 0.0 at t = 0, and the plan passed)."""
    data = dict(UNICYCLE_KEEP_OUT, solver={"name": "ipopt",
                                          "settings": {"N": 10, "constraint_margin": 0}})
    r = solve(problem_from_dict(data))
    assert r.status is Status.NOT_VERIFIED and "keep_out" in r.message
    (m,) = r.verification.margins
    value, when = oracle_minimum(r.problem, r.control, keep_out(0.5, 0.1, 0.15))
    assert value < -1e-4
    assert m["constraint"] == "keep_out" and m["margin"] == pytest.approx(value, abs=1e-8)
    assert m["time"] == pytest.approx(when, abs=1e-3)


def test_a_planner_that_passes_passes_the_independent_check_too():
    """Item 2: ipopt's default back-off and its tenfold raise give a plan whose true minimum,
    found by scipy between samples, is inside the tolerance."""
    data = dict(UNICYCLE_KEEP_OUT, solver={"name": "ipopt", "settings": {"N": 10}})
    r = solve(problem_from_dict(data))
    assert r.success, r.message
    value, _ = oracle_minimum(r.problem, r.control, keep_out(0.5, 0.1, 0.15))
    assert value >= -r.problem.constraints.tolerance
    assert r.verification.margins[0]["margin"] == pytest.approx(value, abs=1e-8)


def test_a_violation_between_rk4_sub_steps_is_found():
    """Item 2: the constrained SRC task solved by ipopt with no back-off meets the keep-out
    circle at its nodes and RK4 sub-steps but enters it between them (0.2 reported +1.5e-13
    there); the verification finds the depth and the time that scipy finds.  The task with
    its joint limit and keep-out circle, without the actuator limits (with them ipopt needs
    542 iterations, 4.2 s; without, 77, 0.7 s), on N = 40 (it goes in by 4.2e-3 at
    t = 17.56, half-way between two sub-steps)."""
    data = yaml.safe_load((ROOT / "problems" / "src_constrained.yaml").read_text())
    data["constraints"].pop("controls")
    problem = problem_from_dict(data, base_dir=ROOT / "problems")
    N, M = 40, 4
    r = solve(problem, "ipopt", {"constraint_margin": 0, "N": N, "M": M})
    assert r.status is Status.NOT_VERIFIED
    found = {m["constraint"]: m for m in r.verification.margins}["keep_out"]
    model = problem.model
    xy = model.output_function
    cx, cy, rad, _ = problem.constraints.path[0].circle

    def g(q, u):
        out = xy.map(q.shape[1])(q=q)
        x, y = np.array(out["x_e"]).ravel(), np.array(out["y_e"]).ravel()
        return (x - cx) ** 2 + (y - cy) ** 2 - rad ** 2
    motion = dense_motion(problem, r.control)
    value, when = oracle_minimum(problem, r.control, g, motion=motion)
    assert value < -1e-5
    assert found["margin"] == pytest.approx(value, rel=1e-4)
    assert found["time"] == pytest.approx(when, abs=1e-3)
    # met where ipopt imposed it: at the nodes and sub-steps, by the same oracle
    grid = np.linspace(0.0, problem.T, N * M + 1)
    assert g(motion(grid), r.control(grid)).min() >= -problem.constraints.tolerance


def test_control_bounds_hold_on_the_whole_polynomial():
    """Item 3: the LJI's controls of degree 2 (degree: 3 nodes) are bounded through their
    Bernstein coefficients, so the bound holds between the interval ends, where 0.2's plan
    left it; the verification's margin is the control's true extreme."""
    data = {"model": "unicycle", "horizon": 10, "start": [0, 0, 0], "goal": [1, 0.5, 0],
            "initial_control": {"fourier": {"constant": [0.1, 0.0], "sines": [[0.0], [0.1]]}},
            "constraints": {"controls": {"omega": [-0.12, 0.12]}}}
    r = solve(problem_from_dict(data), "lji", {"N": 20, "degree": 3, "verbose": False},
              yardstick=False)
    assert r.success, r.message
    c = r.control                  # each segment's polynomial on its closed interval
    tau = np.linspace(0.0, 1.0, 2001)
    omega = np.concatenate([np.array(c.function.map(tau.size)(
        c.breakpoints[k] + tau * (c.breakpoints[k + 1] - c.breakpoints[k]),
        np.repeat(c.params[k:k + 1], tau.size, axis=0).T))[1] for k in range(c.segments)])
    assert np.abs(omega).max() <= 0.12 + 1e-9
    margins = {m["constraint"]: m["margin"] for m in r.verification.margins}
    assert margins["omega <= 0.12"] == pytest.approx(0.12 - omega.max(), abs=1e-7)
    assert margins["omega >= -0.12"] == pytest.approx(omega.min() + 0.12, abs=1e-7)


def test_a_goal_out_of_reach_of_the_control_bounds_says_so():
    """Item 3: a joint that must turn 1.18 rad at |rate| <= 0.01 for 20 s (0.2 rad at most)
    is refused before planning, naming the state, the bound and the reach."""
    data = yaml.safe_load((ROOT / "problems" / "src_paper.yaml").read_text())
    data["constraints"] = {"controls": {"dtheta2": [-0.01, 0.01]}}
    problem = problem_from_dict(data, base_dir=ROOT / "problems")
    for name in ("lji", "ipopt"):
        r = solve(problem, name)
        assert r.status is Status.INFEASIBLE and r.control is None
        assert "theta2" in r.message and "0.2" in r.message and "dtheta2" in r.message


def test_same_input_same_plan_for_every_planner():
    """Item 4: two runs give the same plan to the last bit (the plan: no yardstick)."""
    problem = problem_from_dict(dict(UNICYCLE_KEEP_OUT))
    for name in ("ipopt", "lji", "lji_energy"):
        settings = {"N": 10} if name == "ipopt" else {"N": 10, "verbose": False, "max_iter": 30}
        a, b = (solve(problem, name, settings, yardstick=False) for _ in range(2))
        assert a.status == b.status and a.iterations == b.iterations, name
        if a.control is not None:
            assert np.array_equal(a.control.params, b.control.params), name


def test_at_the_safety_net_the_lji_returns_its_best_start(monkeypatch):
    """Item 4: the wall clock only stops the search; what stops it returns the start that came
    nearest (0.2 returned the last one, e.g. an energy of 3.2e7), with every start's
    shortfall in the result."""
    class Clock:
        calls = 0

        @classmethod
        def perf_counter(cls):
            cls.calls += 1
            return 0.0 if cls.calls <= 3 else 1e9       # the limit passes after two starts
    monkeypatch.setattr(lji_module, "time", Clock)
    problem = load_problem(ROOT / "problems" / "src_constrained.yaml")
    r = solve(problem, "lji", {"N": 40, "max_iter": 2, "starts": 5, "verbose": False})
    assert r.status is Status.TIME_LIMIT and not r.success
    tried = r.extra["starts"]
    assert 2 <= len(tried) < 6
    assert r.extra["start"] == min(tried, key=lambda s: s["shortfall"])["start"]


def test_lji_energy_descends_under_constraints():
    """Item 6: under a steering bound the energy variant no longer equals the plain LJI: it
    reaches ipopt's minimum within 1 % and says how its descent ended."""
    data = {"model": {"name": "kinematic_car", "parameters": {"L": 0.5}}, "horizon": 10,
            "start": [0, 0, 0, 0], "goal": [0.6, 0.5, 0, 0],
            "initial_control": {"fourier": {"constant": [0.06, 0.0], "sines": [[0.0], [0.1]]}},
            "constraints": {"states": {"delta": [-0.4, 0.4]}}}
    problem = problem_from_dict(data)
    plain = solve(problem, "lji", {"N": 20, "verbose": False}, yardstick=False)
    energy = solve(problem, "lji_energy", {"N": 20, "verbose": False}, yardstick=False)
    best = solve(problem, "ipopt", {"N": 80})
    assert plain.success and energy.success and best.success
    assert energy.energy < 0.9 * plain.energy
    assert energy.energy <= 1.01 * best.energy
    assert "energy descent" in energy.message and "energy_descent" in energy.extra


def test_every_plan_has_a_yardstick():
    """Item 7: the sinusoid's verified plan of a base rotation by pi / 2 spends hundreds of
    times the minimum (430x); a yardstick that needs no second planner says so (by 3 pi / 4,
    490x, its coarse run takes 1.6 s against 0.5 s)."""
    data = {"model": {"name": "src_manipulator", "parameters": {"p": 0.02}}, "horizon": 20,
            "start": [0, 0, "pi/8"], "goal": ["-pi/2", 0, "pi/8"]}
    problem = problem_from_dict(data)
    r = solve(problem, "sinusoid")
    assert r.success and r.yardstick is not None
    assert r.energy >= 100 * r.yardstick["energy"]
    assert any("yardstick" in w for w in r.warnings)
    fine = solve(problem, "ipopt")
    assert fine.success and not any("yardstick" in w for w in fine.warnings)
    assert fine.energy <= r.yardstick["energy"] <= 1.1 * fine.energy
    assert r.metrics()["energy_yardstick"] == r.yardstick["energy"]


def test_a_plan_near_the_models_singular_set_is_warned():
    """Item 8: a car steered to 0.006 rad from tan's pole (cos(delta) = 0) is verified but
    warned; 0.2 said nothing."""
    problem = problem_from_dict({"model": {"name": "kinematic_car"}, "horizon": 10,
                                 "start": [0, 0, 0, 0], "goal": [1, 0, 0, 1.565]})
    r = solve(problem, "lji", {"verbose": False}, yardstick=False)   # not about the energy
    assert r.success
    assert any("not defined (it needs cos(delta) != 0)" in w for w in r.warnings)
    calm = solve(problem_from_dict({"model": {"name": "kinematic_car"}, "horizon": 10,
                                    "start": [0, 0, 0, 0], "goal": [1, 0, 0, 0.5]}), "lji",
                 {"verbose": False}, yardstick=False)
    assert calm.success and not any("not defined" in w for w in calm.warnings)
