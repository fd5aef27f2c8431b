"""The collocated Lagrangian-Jacobian-inverse homotopy (eqs. (10), (15)-(18))."""

import json

import numpy as np
import pytest

from workbench import controls, problem_from_dict, solve
from workbench.planners.lji.collocation import CollocatedSystem, scheme
from workbench.inputs.errors import ProblemError
from workbench.planners.lji.inverses import DiscreteInverse, PmpInverse, weights
from workbench.dynamics.jacobian import minimum_norm_variation

QUIET = {"verbose": False}


@pytest.mark.parametrize("formulation", ["discrete", "pmp"])
@pytest.mark.parametrize("inverse", ["slji", "moore-penrose"])
def test_paper_task_converges(src_paper, formulation, inverse):
    r = solve(src_paper, solver="lji", settings={**QUIET, "formulation": formulation,
                                                 "inverse": inverse})
    assert r.success and r.status == "converged", r.message
    assert r.iterations <= 10
    assert r.endpoint_error <= 1e-8
    assert r.planner_endpoint_error <= 1e-10
    errors = [h["error"] for h in r.history]
    assert errors[-1] <= 1e-10 and len(errors) == r.iterations + 1


def _linearised(problem, N, degree, nodes, inverse):
    cs = CollocatedSystem(problem.model, problem.T, N, scheme(degree, nodes))
    U = cs.node_values(problem.initial_control)
    x, Z = cs.simulate(problem.q0, U)
    lin = cs.linearise(x, Z, U)
    return cs, lin, weights(inverse, lin["A"], lin["B"]), x[-1] - problem.qd


@pytest.mark.parametrize("degree", [1, 3, 4])
def test_formulations_converge_to_each_other_at_the_stage_order_on_radau_nodes(src_paper, degree):
    gaps = []
    for N in (10, 20, 40):
        cs, lin, (Q, S, R), e = _linearised(src_paper, N, degree, "radau", "slji")
        a, b = DiscreteInverse(cs)(lin, Q, S, R, e), PmpInverse(cs)(lin, Q, S, R, e)
        gaps.append(np.sqrt(cs.energy(a.V - b.V)))          # L2 distance of the variations
    orders = np.log2(np.array(gaps[:-1]) / np.array(gaps[1:]))
    np.testing.assert_allclose(orders, degree, atol=0.1)


@pytest.mark.parametrize("inverse", ["slji", "moore-penrose"])
def test_formulations_coincide_on_gauss_nodes(src_paper, inverse):
    """Gauss collocation is symplectic, so discretise-then-optimise and optimise-then-
    discretise give the same variation (to round-off) on every grid, not only in the limit."""
    for N, degree in ((10, 1), (20, 2), (40, 3)):
        cs, lin, (Q, S, R), e = _linearised(src_paper, N, degree, "legendre", inverse)
        a, b = DiscreteInverse(cs)(lin, Q, S, R, e), PmpInverse(cs)(lin, Q, S, R, e)
        assert np.sqrt(cs.energy(a.V - b.V)) <= 1e-8 * np.sqrt(cs.energy(a.V))


def test_discrete_inverse_is_the_weighted_minimum_norm_right_inverse(src_paper):
    """Moore-Penrose: V = W^-1 J^T (J W^-1 J^T)^-1 w with W the node quadrature weights."""
    cs, lin, (Q, S, R), e = _linearised(src_paper, 8, 2, "legendre", "moore-penrose")
    V = DiscreteInverse(cs)(lin, Q, S, R, e).V.reshape(cs.N, -1)
    J = cs.jacobian_rows(lin).reshape(3, -1)
    w = np.tile(np.repeat(cs.h * cs.scheme.weights, 2), cs.N)
    expected = (J / w).T @ np.linalg.solve((J / w) @ J.T, e)
    np.testing.assert_allclose(V.ravel(), expected, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(J @ V.ravel(), e, atol=1e-12)


def test_pmp_moore_penrose_is_the_gramian_formula(src_paper):
    """With Q = S = 0, R = I, (16)-(17) reduce to v(t) = B^T Phi(T,t)^T G^-1 w, G of (12);
    compare with the adaptive-integrator Gram and transition matrices of workbench.dynamics.jacobian."""
    cs, lin, (Q, S, R), e = _linearised(src_paper, 50, 3, "legendre", "moore-penrose")
    V = PmpInverse(cs)(lin, Q, S, R, e).V
    control = cs.control(cs.node_values(src_paper.initial_control))
    nodes = cs.node_times.ravel()
    bp = controls.refine(control, nodes).breakpoints      # the integrator stops at the nodes
    np.testing.assert_allclose(bp[np.searchsorted(bp, nodes)], nodes, rtol=1e-15)
    expected = minimum_norm_variation(src_paper.model, control, src_paper.q0, e, nodes)
    np.testing.assert_allclose(V.reshape(-1, 2), expected, rtol=1e-6, atol=1e-8)


def test_error_decays_exponentially_with_small_steps(src_paper):
    """(11): de/dtheta = -gamma e; an Euler step s multiplies e by (1 - s) near the solution."""
    r = solve(src_paper, solver="lji", settings={**QUIET, "step": 0.25, "max_iter": 200})
    assert r.success
    e = np.array([h["error"] for h in r.history])
    ratios = e[1:] / e[:-1]
    assert np.all(ratios < 0.8)
    np.testing.assert_allclose(ratios[-10:], 0.75, atol=1e-3)


def reduced_problem(u0):
    return problem_from_dict({"model": "src_reduced", "horizon": 20, "start": [0, 0, 0.4],
                              "goal": [0.3, 0.2, 1.2], "initial_control": {"constant": u0}})


@pytest.mark.parametrize("formulation, what", [("discrete", "Gramian of the discrete Jacobian"), ("pmp", "phi12(T)")])
def test_singular_start_is_refused(formulation, what):
    r = solve(reduced_problem([0, 0]), solver="lji", settings={**QUIET, "formulation": formulation})
    assert not r.success and r.status == "singular_control"
    assert what in r.message and "damping" in r.message


def test_damping_passes_through_a_singular_start():
    r = solve(reduced_problem([0, 0]), solver="lji", settings={**QUIET, "damping": 1e-6})
    assert r.success and r.endpoint_error <= 1e-8


def test_custom_inverse_equal_to_moore_penrose(src_paper):
    custom = {"inverse": "custom", "Q": np.zeros((3, 3)).tolist(), "S": np.zeros((3, 2)).tolist(),
              "R": np.eye(2).tolist()}
    a = solve(src_paper, solver="lji", settings={**QUIET, **custom})
    b = solve(src_paper, solver="lji", settings={**QUIET, "inverse": "moore-penrose"})
    assert a.success and b.success
    assert a.energy == pytest.approx(b.energy, rel=1e-12)


@pytest.mark.parametrize("Q, S, R, message", [
    (np.eye(3), np.zeros((3, 2)), -np.eye(2), "R: must be positive definite"),
    (-np.eye(3), np.zeros((3, 2)), np.eye(2), "Q: must be positive semidefinite"),
    (np.eye(3), 2 * np.ones((3, 2)), np.eye(2), "Q - S R^-1 S^T must be positive semidefinite"),
    (np.triu(np.ones((3, 3))), np.zeros((3, 2)), np.eye(2), "Q: must be symmetric"),
    (np.eye(3), np.zeros((2, 2)), np.eye(2), "solver.settings.S: expected a list of 3 rows"),
])
def test_custom_matrices_are_validated(src_paper, Q, S, R, message):
    settings = {"inverse": "custom", "Q": Q.tolist(), "S": S.tolist(), "R": R.tolist()}
    with pytest.raises(ProblemError) as info:
        solve(src_paper, solver="lji", settings=settings)
    assert message in str(info.value)


def test_custom_needs_its_matrices(src_paper):
    with pytest.raises(ProblemError, match="solver.settings.Q: required by inverse: custom"):
        solve(src_paper, solver="lji", settings={"inverse": "custom"})


def test_history_is_written_to_result_json(src_paper, tmp_path):
    from workbench.results import save
    r = solve(src_paper, solver="lji", settings=QUIET)
    save(r, tmp_path)
    data = json.loads((tmp_path / "result.json").read_text())
    assert [h["iteration"] for h in data["history"]] == list(range(r.iterations + 1))
    assert data["history"][0]["control_energy"] == pytest.approx(r.history[0]["control_energy"])
    assert data["status"] == "converged"


LARGE_MOTION = {"model": "src_manipulator", "horizon": 20, "start": [0, 0, "pi/8"],
                "goal": [1.5, "-pi/2", 0.5], "initial_control": {"constant": [0.01, 0.02]}}


def test_a_coarse_grid_is_caught_by_the_verification():
    """A large motion: without refinement the collocated map is met to 1e-10 on N = 8, but
    the independent re-simulation misses the goal; the status says so and how to refine."""
    pb = problem_from_dict(LARGE_MOTION)
    coarse = solve(pb, solver="lji", settings={**QUIET, "N": 8, "degree": 2, "refine": False})
    assert coarse.planner_endpoint_error <= 1e-10
    assert coarse.status == "not_verified" and coarse.endpoint_error > 1e-8
    assert "raise N or degree" in coarse.message


def test_the_grid_is_refined_until_the_re_simulation_reaches_the_goal():
    pb = problem_from_dict(LARGE_MOTION)
    r = solve(pb, solver="lji", settings={**QUIET, "N": 8, "degree": 2})
    assert r.success and r.endpoint_error <= 1e-8
    grids = r.extra["grids"]
    assert grids[0] == 8 and len(grids) > 1
    assert grids == [8 * 2 ** k for k in range(len(grids))]
    assert {h["N"] for h in r.history} == set(grids)


def test_adaptive_steps_converge_and_report_their_length(src_paper):
    """A step of 2.5 overshoots (|1 - 2.5| > 1 would let e grow): the adaptive rule halves it."""
    r = solve(src_paper, solver="lji", settings={**QUIET, "step": 2.5, "adaptive": True,
                                                 "trust": 1e6})
    assert r.success and r.endpoint_error <= 1e-8
    steps = np.array([h["step"] for h in r.history if "step" in h])
    halvings = np.log2(2.5 / steps)
    np.testing.assert_allclose(halvings, np.round(halvings), atol=1e-12)   # 2.5 / 2^k
    assert halvings.max() >= 1
    errors = np.array([h["error"] for h in r.history])
    assert np.all(np.diff(errors) < 0)          # adaptive steps never let the error grow
    assert r.extra["initial_control"]["kind"] == "fourier"


@pytest.mark.parametrize("inverse", ["slji", "moore-penrose"])
@pytest.mark.parametrize("damping, rows", [(0.0, None), (1e-2, None), (0.0, 2), (1e-3, 2)])
def test_riccati_recursion_solves_the_sparse_kkt_system(src_paper, inverse, damping, rows):
    """The discrete inverse's Riccati recursion against the general sparse LU of the same
    banded KKT system (csparse): the same variation, with damping and with a goal residual
    of fewer rows than states (E, n_r x n)."""
    from workbench.planners.lji import riccati
    from workbench.planners.lji.inverses import DiscreteKKT, _stage_weights
    cs, lin, (Q, S, R), e = _linearised(src_paper, 30, 3, "legendre", inverse)
    E = None if rows is None else np.random.default_rng(1).normal(size=(rows, 3))
    w = e if E is None else E @ e
    W = _stage_weights(cs, lin, Q, S, R)
    factor = riccati.factor(W, lin["Ax"], lin["Bu"], damping, E)
    assert factor is not None
    V, _ = factor.variation(w)
    kkt = DiscreteKKT(cs.N, 3, 6, rows)
    z = kkt.solve(W, lin["Ax"], lin["Bu"], w, damping, E)
    expected = z[:cs.N * kkt.blk].reshape(cs.N, kkt.blk)[:, :6]
    np.testing.assert_allclose(V, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    via_planner = DiscreteInverse(cs)(lin, Q, S, R, w, damping, E).V.reshape(cs.N, -1)
    np.testing.assert_array_equal(via_planner, V)


def test_a_stage_hessian_that_is_not_positive_definite_falls_back_to_the_sparse_kkt(src_paper):
    """Weights with R < 0 on one interval leave its H_k indefinite: the recursion declines,
    and the inverse is the stationary point of the sparse KKT system, which still meets the
    end point (J V = w)."""
    from workbench.planners.lji import riccati
    from workbench.planners.lji.inverses import DiscreteKKT, _stage_weights
    cs, lin, (Q, S, R), e = _linearised(src_paper, 20, 2, "legendre", "moore-penrose")
    R = R.copy()
    R[0] = -0.5 * np.eye(2)
    W = _stage_weights(cs, lin, Q, S, R)
    assert riccati.factor(W, lin["Ax"], lin["Bu"], 0.0) is None
    V = DiscreteInverse(cs)(lin, Q, S, R, e).V
    kkt = DiscreteKKT(cs.N, 3, 4)
    z = kkt.solve(W, lin["Ax"], lin["Bu"], e, 0.0)
    np.testing.assert_array_equal(V.reshape(cs.N, -1), z[:cs.N * kkt.blk].reshape(cs.N, kkt.blk)[:, :4])
    np.testing.assert_allclose(cs.jacobian_rows(lin).reshape(3, -1) @ V.ravel(), e, atol=1e-10)


def test_the_energy_null_part_is_the_projector_onto_the_jacobians_null_space():
    """P U = U - J+ J U in the energy metric (closed form): J P U = 0, P P U = P U, and the
    removed part J+ J U is orthogonal to the null space in that metric (<P U, U - P U> = 0),
    with a weighted energy (R = diag(2, 0.5)) so the metric is not the identity; the metric's
    diagonal is the node quadrature of the energy (energy(U) = sum of w U^2)."""
    from workbench.planners.lji.planner import EnergyLJIPlanner
    from workbench.solve import load_problem
    from pathlib import Path
    problem = load_problem(Path(__file__).resolve().parents[1] / "problems" / "src_paper.yaml")
    planner = EnergyLJIPlanner(problem, EnergyLJIPlanner.schema.validate({"N": 12}, "s"),
                               lambda line: None)
    planner.build()
    planner.cs = CollocatedSystem(problem.model, problem.T, 12, scheme(3, "legendre"),
                                  np.array([2.0, 0.5]))
    cs = planner.cs
    U = cs.node_values(problem.initial_control) + 0.01 * np.random.default_rng(0).normal(
        size=(12, 3, 2))
    x, Z = cs.simulate(problem.q0, U)
    lin = cs.linearise(x, Z, U)
    assert cs.energy(U) == pytest.approx(float(cs.metric_weights() @ U.ravel() ** 2), rel=1e-13)
    PU = planner._null_part(lin, U)
    J = cs.jacobian_rows(lin).reshape(3, -1)
    assert np.abs(J @ PU.ravel()).max() <= 1e-12 * np.abs(J).max() * np.abs(U).max()
    np.testing.assert_allclose(planner._null_part(lin, PU), PU, atol=1e-12)
    assert abs(cs.inner(PU, U - PU)) <= 1e-12 * cs.energy(U)
