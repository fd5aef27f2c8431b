"""The IPOPT minimum-energy planner against closed forms and the paper task."""

import numpy as np
import pytest

from workbench import solve
from helpers import double_integrator, problem_for


def discrete_minimum_energy(N: int) -> float:
    """Least-norm piecewise-constant u on N intervals driving x'' = u from (0,0) to (1,0), T = 1.

    x(1) = sum_k h u_k (1 - t_{k+1/2}) and v(1) = sum_k h u_k are exact for such u, so the
    minimum of h |u|^2 subject to A u = b is h b^T (A A^T)^{-1} b.
    """
    h = 1.0 / N
    mid = (np.arange(N) + 0.5) * h
    A = np.vstack([h * (1 - mid), h * np.ones(N)])
    b = np.array([1.0, 0.0])
    return float(h * b @ np.linalg.solve(A @ A.T, b))


def test_minimum_energy_of_the_double_integrator():
    energies = []
    for N in (10, 20, 40):
        pb = problem_for(double_integrator(), [0, 0], [1, 0], 1.0, [0.1], settings={"N": N, "M": 1})
        r = solve(pb)
        assert r.success, r.message
        assert r.energy == pytest.approx(discrete_minimum_energy(N), rel=1e-9)
        energies.append(r.energy)
    # ... and the discrete optimum converges to the continuous one, 12, at order 2 in h.
    errors = np.abs(np.array(energies) - 12.0)
    orders = np.log2(errors[:-1] / errors[1:])
    np.testing.assert_allclose(orders, 2.0, atol=0.05)


def test_paper_task_converges_in_a_handful_of_iterations(src_paper):
    r = solve(src_paper, solver="ipopt")
    assert r.success and r.status == "solved"
    assert r.iterations <= 15
    assert r.endpoint_error <= 1e-8
    assert r.planner_endpoint_error <= 1e-10
    # The energy in the result is the integral of the returned control, which equals
    # the objective IPOPT minimised (exact quadrature of the piecewise-constant control).
    assert r.energy == pytest.approx(r.control.energy(), rel=1e-12)
    assert r.energy == pytest.approx(r.history[-1]["objective"], rel=1e-9)


def test_richer_controls_do_not_cost_more_energy(src_paper):
    constant = solve(src_paper, settings={"N": 50})
    quadratic = solve(src_paper, settings={"N": 50, "degree": 2})
    assert constant.success and quadratic.success
    assert quadratic.energy <= constant.energy + 1e-9


def test_cvodes_and_rk4_transcriptions_agree(src_paper):
    rk4 = solve(src_paper, settings={"N": 10, "M": 20})
    cvodes = solve(src_paper, settings={"N": 10, "integrator": "cvodes"})
    assert rk4.success and cvodes.success
    assert rk4.energy == pytest.approx(cvodes.energy, rel=1e-8)


def test_a_coarse_plan_is_not_verified(src_paper):
    """RK4 with one step on 4 intervals meets the goal in its own arithmetic only."""
    r = solve(src_paper, settings={"N": 4, "M": 1})
    assert r.planner_endpoint_error < 1e-12
    assert r.endpoint_error > src_paper.tolerance
    assert not r.success and r.status == "not_verified"
    assert "re-simulation" in r.message




@pytest.mark.parametrize("settings", [{"N": 40, "M": 1}, {"N": 40, "M": 2, "degree": 2}])
def test_fatrop_finds_ipopts_minimum_on_the_double_integrator(settings):
    """The same NLP handed to fatrop stage by stage: the discrete minimum energy, also with
    polynomial controls (more unknowns per stage)."""
    pb = problem_for(double_integrator(), [0, 0], [1, 0], 1.0, [0.1], settings=settings)
    a = solve(pb)
    b = solve(pb, settings={**settings, "solver": "fatrop"})
    assert a.success and b.success, b.message
    assert b.energy == pytest.approx(a.energy, rel=1e-8)
    if settings.get("degree", 0) == 0:
        assert b.energy == pytest.approx(discrete_minimum_energy(40), rel=1e-9)


def _src_paper_constrained():
    """The paper's task with a joint limit, actuator limits and a keep-out circle."""
    import yaml
    from conftest import ROOT
    from workbench import problem_from_dict
    data = yaml.safe_load((ROOT / "problems" / "src_paper.yaml").read_text())
    data["constraints"] = {"states": {"theta1": [-0.5, 2.0]},
                           "controls": {"dtheta1": [-0.6, 0.6], "dtheta2": [-0.6, 0.6]},
                           "path": [{"name": "keep_out",
                                     "circle": {"center": [0.4, 1.0], "radius": 0.15}}]}
    return problem_from_dict(data, base_dir=ROOT / "problems")


def test_fatrop_meets_the_constraints_like_ipopt(src_paper):
    """A joint limit, actuator limits and a keep-out circle (rows at nodes and sub-steps,
    Bernstein rows) sorted into fatrop's stages: the same minimum as IPOPT's, verified, by
    the same margin search.  N = 60 with 2 RK4 steps per interval: both widen the margin
    once, to 1e-3 (197 and 335 iterations, 2.8 s for the two; with 4 steps, the smallest
    grid tried (40, 50, 60, 70, 80, 100) whose plans verify at the first margin, 333 and
    422, 5.0 s); expanded, as the shipped settings' ``expand: auto`` does under
    constraints."""
    pb = _src_paper_constrained()
    settings = {"N": 60, "M": 2, "retry_from": [], "expand": True}
    a = solve(pb, solver="ipopt", settings=settings)
    b = solve(pb, solver="ipopt", settings={**settings, "solver": "fatrop"})
    assert a.success and b.success, (a.message, b.message)
    assert min(m["margin"] for m in b.verification.margins) >= -pb.constraints.tolerance
    assert a.extra["constraint_margin"] == b.extra["constraint_margin"] == 1e-3
    assert b.energy == pytest.approx(a.energy, rel=1e-6)
    assert b.message.startswith("fatrop from")


def test_no_solve_starts_after_time_limit(src_paper, monkeypatch):
    """``time_limit`` bounds the planner's solves in all: the task of the test above, whose
    plan at the first margin violates a constraint between the nodes (the planner then
    solves again with a margin ten times wider), with the clock past the time limit once
    the first solve is done: no second solve, the margin left at its first value, and the
    driver's verification does not pass the plan."""
    import types
    import workbench.planners.ipopt as module
    pb = _src_paper_constrained()
    clock = iter([0.0])                          # the start; then far past any time limit
    monkeypatch.setattr(module, "time",
                        types.SimpleNamespace(perf_counter=lambda: next(clock, 1e12)))
    starts, solve_from = [], module.IpoptPlanner._solve_from
    monkeypatch.setattr(module.IpoptPlanner, "_solve_from",
                        lambda self, *args: starts.append(args[1]) or solve_from(self, *args))
    lines = []
    r = solve(pb, solver="ipopt", settings={"N": 60, "M": 2, "retry_from": [],
                                            "expand": True}, log=lines.append)
    assert len(starts) == 1
    assert r.extra["constraint_margin"] == 1e-4
    assert any("time_limit has passed" in line for line in lines)
    assert not r.success


def test_fatrop_refuses_a_path_length_budget(src_paper):
    import yaml
    from conftest import ROOT
    from workbench import problem_from_dict
    from workbench.inputs.errors import ProblemError
    data = yaml.safe_load((ROOT / "problems" / "src_paper.yaml").read_text())
    data["constraints"] = {"path_length": 3.0}
    pb = problem_from_dict(data, base_dir=ROOT / "problems")
    with pytest.raises(ProblemError, match="solver: fatrop takes the NLP stage by stage"):
        solve(pb, solver="ipopt", settings={"solver": "fatrop"})
