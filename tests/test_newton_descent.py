"""lji_energy's Newton step in the null space: the exact curvature of the collocated
end-point map (second-order adjoint), the step's KKT system, and what the step buys: a
minimum (not a saddle) in fewer steps."""

from pathlib import Path

import numpy as np
import pytest

from workbench import solve
from workbench.planners.lji.collocation import CollocatedSystem, scheme
from workbench.planners.lji.planner import EnergyLJIPlanner
from workbench.solve import load_problem

ROOT = Path(__file__).resolve().parents[1]
QUIET = {"verbose": False}


def _at(problem, N, degree, seed=1):
    cs = CollocatedSystem(problem.model, problem.T, N, scheme(degree))
    rng = np.random.default_rng(seed)
    U = cs.node_values(problem.initial_control) + 0.1 * rng.standard_normal(
        (N, degree, problem.model.m))
    return cs, U


def _linearise(cs, q0, U):
    x, Z = cs.simulate(q0, U)
    return x, cs.linearise(x, Z, U)


def _dense(cs, lin, L):
    """sum_k M_k^T L_k M_k with M_k = d(x_k, U_k)/dU: the stage curvatures assembled into
    the Hessian over every node value, by forward sensitivities written out here."""
    N, n = cs.N, cs.model.n
    dm = cs.scheme.degree * cs.model.m
    S, H = np.zeros((n, N * dm)), np.zeros((N * dm, N * dm))
    for k in range(N):
        M = np.zeros((n + dm, N * dm))
        M[:n], M[n:, k * dm:(k + 1) * dm] = S, np.eye(dm)
        H += M.T @ L[k] @ M
        S = lin["Ax"][k] @ S
        S[:, k * dm:(k + 1) * dm] += lin["Bu"][k]
    return H


@pytest.mark.parametrize("path, N, degree", [("problems/src_paper.yaml", 12, 3),
                                             ("problems/hard/car_parallel_parking.yaml", 10, 2)])
def test_stage_curvature_is_the_second_derivative_of_the_end_point_map(path, N, degree):
    """The assembled stage curvatures times a direction v against central differences of
    the gradient of mu^T x_N(U) (the discrete Jacobian's rows, from the linearisation):
    equal to 1e-6, on a 3-state model on Gauss nodes of degree 3 and on the 4-state car."""
    pb = load_problem(ROOT / path)
    cs, U = _at(pb, N, degree)
    rng = np.random.default_rng(2)
    mu, v = rng.standard_normal(pb.model.n), rng.standard_normal(U.shape)
    _, lin = _linearise(cs, pb.q0, U)
    H = _dense(cs, lin, cs.stage_curvature(lin, mu))

    def gradient(V):
        return np.einsum("a,akc->kc", mu, cs.jacobian_rows(_linearise(cs, pb.q0, V)[1])).ravel()

    eps = 1e-5
    fd = (gradient(U + eps * v) - gradient(U - eps * v)) / (2 * eps)
    assert np.linalg.norm(H @ v.ravel() - fd) <= 1e-6 * np.linalg.norm(fd)
    np.testing.assert_allclose(H, H.T, atol=1e-12 * np.abs(H).max())


@pytest.mark.parametrize("rows", [None, 2])
def test_the_riccati_recursion_with_a_linear_term_and_terminal_weight_is_the_dense_kkt(
        src_paper, rows):
    """riccati.factor with ``linear`` and ``terminal_weight``: the minimiser of
    sum 1/2 y^T W_k y + g^T V + 1/2 xi_N^T P xi_N under the variational equations and
    E xi_N = w, against the same problem condensed (forward sensitivities) and solved
    densely by numpy; with E = I and with a residual of two rows."""
    from workbench.planners.lji import riccati
    cs, U = _at(src_paper, 8, 2)
    _, lin = _linearise(cs, src_paper.q0, U)
    N, n, dm = cs.N, 3, 4
    rng = np.random.default_rng(3)
    A = rng.standard_normal((N, n + dm, n + dm))
    W = np.einsum("kab,kcb->kac", A, A) + np.eye(n + dm)
    g, P = rng.standard_normal((N, dm)), np.diag([1.0, 2.0, 3.0])
    E = None if rows is None else rng.standard_normal((rows, n))
    w = rng.standard_normal(n if rows is None else rows)
    factor = riccati.factor(W, lin["Ax"], lin["Bu"], 0.0, E, terminal_weight=P, linear=g)
    V = factor.variation(w)[0].ravel()
    Jx = cs.jacobian_rows(lin).reshape(n, -1)              # xi_N = Jx V
    J = Jx if E is None else E @ Jx
    H = _dense(cs, lin, W) + Jx.T @ P @ Jx
    r = len(J)
    dense = np.block([[H, J.T], [J, np.zeros((r, r))]])
    expected = np.linalg.solve(dense, np.concatenate([-g.ravel(), w]))[:N * dm]
    np.testing.assert_allclose(V, expected, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("path, residual", [("problems/spatial/reorient_arm3.yaml", True),
                                            ("problems/src_paper.yaml", False)])
def test_the_newton_direction_solves_the_dense_kkt_system(path, residual):
    """The planner's Newton direction solves the dense KKT system whose Hessian is the
    energy's metric plus the second derivative of lambda^T r(x_N(U)) by central differences
    of its gradient, coordinate by coordinate: on the spatial reorientation (a quaternion
    goal: r(q) is nonlinear, E = dr/dq, fewer rows than states; the goal's own curvature
    included) and on the SRC's state goal (E = None)."""
    pb = load_problem(ROOT / path)
    planner = EnergyLJIPlanner(pb, EnergyLJIPlanner.schema.validate({"N": 3, "degree": 2}, "s"),
                               lambda line: None)
    planner.build()
    planner.cs, planner.inverse = planner._grid(3)
    cs = planner.cs
    U = cs.node_values(pb.initial_control) + 0.05 * np.random.default_rng(4).standard_normal(
        (3, 2, pb.model.m))
    x, lin = _linearise(cs, pb.q0, U)
    e, E = planner._end(x[-1])
    assert (E is not None) == residual
    E = pb.goal.jacobian(x[-1]) if E is None else E
    assert E.shape[0] < pb.model.n if residual else np.array_equal(E, np.eye(pb.model.n))
    w = cs.metric_weights()
    J = E @ cs.jacobian_rows(lin).reshape(pb.model.n, -1)
    lam = -np.linalg.solve((J / w) @ J.T, J @ U.ravel())

    def gradient(V):
        xv, lv = _linearise(cs, pb.q0, V)
        Jv = pb.goal.jacobian(xv[-1]) @ cs.jacobian_rows(lv).reshape(pb.model.n, -1)
        return Jv.T @ lam

    eps, size = 1e-6, U.size
    H = np.empty((size, size))
    for i in range(size):
        step = np.zeros(size)
        step[i] = eps
        H[:, i] = (gradient(U + step.reshape(U.shape)) - gradient(U - step.reshape(U.shape))) \
            / (2 * eps)
    H = 0.5 * (H + H.T) + np.diag(w)
    r = len(J)
    dense = np.block([[H, J.T], [J, np.zeros((r, r))]])
    expected = np.linalg.solve(dense, np.concatenate([-w * U.ravel(), np.zeros(r)]))[:size]
    d = planner._newton_direction(lin, E if residual else None)
    assert d is not None
    np.testing.assert_allclose(-d.ravel(), expected, atol=1e-5 * np.abs(expected).max())


def _reduced_hessian_eigenvalues(problem, result):
    """The eigenvalues of the energy's Lagrangian Hessian on the null space of the end
    point's Jacobian at the plan (W-scaled), from the stage curvatures (checked above)."""
    planner = EnergyLJIPlanner(problem, EnergyLJIPlanner.schema.validate({}, "s"),
                               lambda line: None)
    planner.build()
    cs, _ = planner._grid(result.extra["grids"][-1])
    U = cs.node_values(result.control)
    x, lin = _linearise(cs, problem.q0, U)
    w = cs.metric_weights()
    J = cs.jacobian_rows(lin).reshape(problem.model.n, -1)
    lam = -np.linalg.solve((J / w) @ J.T, J @ U.ravel())
    H = _dense(cs, lin, cs.stage_curvature(lin, lam)) + np.diag(w)
    root = np.sqrt(w)
    Q = np.linalg.qr((J / root).T, mode="complete")[0][:, len(J):]
    return np.linalg.eigvalsh(Q.T @ (H / np.outer(root, root)) @ Q)


def test_newtons_descent_stops_at_a_minimum_and_in_fewer_steps():
    """across_theta2_zero: Newton's step without the convexity test converges in 8 steps to
    a saddle of the energy on the end-point constraint (energy 1.529, a negative reduced
    Hessian eigenvalue, measured); with it, lji_energy's default reaches the minimum the
    L-BFGS descent finds (0.99171), its reduced Hessian positive definite (second-order
    sufficient condition), in fewer steps."""
    pb = load_problem(ROOT / "problems" / "hard" / "across_theta2_zero.yaml")
    exact = solve(pb, "lji_energy", QUIET, yardstick=False)
    lbfgs = solve(pb, "lji_energy", {**QUIET, "hessian": "lbfgs"}, yardstick=False)
    assert exact.success and lbfgs.success
    assert exact.verification.energy == pytest.approx(lbfgs.verification.energy, rel=1e-6)
    assert exact.iterations < lbfgs.iterations
    eigenvalues = _reduced_hessian_eigenvalues(pb, exact)
    assert eigenvalues[0] > 1e-3 * eigenvalues[-1]


def test_the_newton_descent_converges_quadratically():
    """goal_near_singular: once the stationarity |P u| / |u| stays below 1e-2, each
    descent step takes it from s to at most 100 s^2 (quadratic convergence; two such steps
    here)."""
    pb = load_problem(ROOT / "problems" / "hard" / "goal_near_singular.yaml")
    r = solve(pb, "lji_energy", QUIET, yardstick=False)
    assert r.success and len(r.extra["grids"]) == 1
    s = [h["stationarity"] for h in r.history if "stationarity" in h]
    start = max((i for i, value in enumerate(s) if value >= 1e-2), default=-1) + 1
    tail = list(zip(s[start:-1], s[start + 1:]))
    assert len(tail) >= 2 and all(b <= 100 * a * a for a, b in tail), s[-6:]


def test_no_energy_step_follows_a_shortened_homotopy_step():
    """Where the trust region or the halving shortened the homotopy's step, the end point is
    still far and the descent's correction could not keep |e| within its bound: no energy
    step is tried there (each failed trial costs two simulations), and the energy steps
    come once the steps are full (goal_near_singular: the first ten steps are shortened)."""
    pb = load_problem(ROOT / "problems" / "hard" / "goal_near_singular.yaml")
    r = solve(pb, "lji_energy", QUIET, yardstick=False)
    assert r.success
    steps = [h for h in r.history if "step" in h]
    assert any(h["step"] < 1 for h in steps)
    assert all("energy_step" not in h for h in steps if h["step"] < 1)
    assert any(h.get("energy_step", 0) > 0 for h in steps if h["step"] == 1)
