"""A geometric path as an initial control: timed over the horizon, then tracked.

Timing: the path's arc length s (the path point's distance, plus ``HEADING_LENGTH`` metres
per radian of heading so that turning on the spot takes time) is run through
s(t) = S (1 - cos(pi t / T)) / 2, at rest at both ends; p_ref(t) is the pose at s(t).

Tracking: a path in SE(2) fixes the path point and heading, not the model's other states
(a car's steering angle, a trailer's hitch angle) nor its controls.  The seed is the
piecewise-constant control of N intervals whose motion from the start follows the path in
least squares, by multiple shooting with RK4 (``STEPS`` steps an interval):

    minimise  sum_k h |p(x_k) - p_ref(t_k)|^2 + W |x_N - qd|^2 + rho sum_k h |u_k|^2
    s.t.      x_0 = q0,  x_{k+1} = RK4(x_k, u_k, h),  the problem's state and control bounds.

For a car this gives v = ds/dt and the steering angle of the path's curvature
(tan(delta) / L = dtheta/ds, reached by the steering rate); for a trailer, the hitch
angle its motion along the path induces.  The obstacles are not in this problem: the local
planner that repairs the seed keeps them clear.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...dynamics import controls

HEADING_LENGTH = 0.1
"""Metres of arc length per radian of heading, in the timing."""
STEPS = 4
TERMINAL_WEIGHT = 10.0
CONTROL_WEIGHT = 1e-3


def timed_reference(poses: np.ndarray, T: float, times: np.ndarray) -> np.ndarray:
    """The poses (k, 3) at ``times``: arc length through s(t) = S (1 - cos(pi t/T)) / 2."""
    steps = np.diff(poses, axis=0)
    ds = np.sqrt(steps[:, 0] ** 2 + steps[:, 1] ** 2 + (HEADING_LENGTH * steps[:, 2]) ** 2)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    if s[-1] <= 0:
        return np.repeat(poses[:1], len(times), axis=0)
    target = s[-1] * (1 - np.cos(np.pi * np.asarray(times) / T)) / 2
    return np.column_stack([np.interp(target, s, poses[:, j]) for j in range(3)])


def rk4_function(model, steps: int = STEPS) -> ca.Function:
    """(q, u, dt) -> q after dt under the constant control u: ``steps`` RK4 steps of the
    model's q' = f(q) + G(q) u."""
    x, u, dt = ca.SX.sym("x", model.n), ca.SX.sym("u", model.m), ca.SX.sym("dt")
    f, h, xk = model.dynamics, dt / steps, x
    for _ in range(steps):
        k1 = f(xk, u)
        k2 = f(xk + h / 2 * k1, u)
        k3 = f(xk + h / 2 * k2, u)
        k4 = f(xk + h * k3, u)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4", [x, u, dt], [xk])


def tracking_control(problem, poses: np.ndarray, indices: list[int], intervals: int,
                     max_iter: int = 300) -> controls.Control:
    """The piecewise-constant control whose motion follows ``poses`` (see the module
    docstring); ``indices`` the states of x, y and the heading."""
    model, T, N = problem.model, problem.T, intervals
    h = T / N
    times = np.linspace(0, T, N + 1)
    ref = timed_reference(poses, T, times)
    F = rk4_function(model)
    X = ca.SX.sym("X", model.n, N)
    U = ca.SX.sym("U", model.m, N)
    q0, qd = np.asarray(problem.q0, float), np.asarray(problem.qd, float)
    cost, gaps, x = 0, [], ca.DM(q0)
    for k in range(N):
        gaps.append(X[:, k] - F(x, U[:, k], h))
        x = X[:, k]
        e = x[indices] - ref[k + 1]
        cost += h * ca.sumsqr(e) + CONTROL_WEIGHT * h * ca.sumsqr(U[:, k])
    cost += TERMINAL_WEIGHT * ca.sumsqr(X[:, N - 1] - qd)
    lo_x, hi_x = np.full(model.n, -np.inf), np.full(model.n, np.inf)
    for name, (lo, hi) in problem.constraints.states.items():
        lo_x[model.state_names.index(name)], hi_x[model.state_names.index(name)] = lo, hi
    lo_u, hi_u = np.full(model.m, -np.inf), np.full(model.m, np.inf)
    for name, (lo, hi) in problem.constraints.controls.items():
        lo_u[model.control_names.index(name)], hi_u[model.control_names.index(name)] = lo, hi
    guess_x = np.tile(q0[:, None], (1, N)) + np.outer(qd - q0, times[1:] / T)
    guess_x[indices] = ref[1:].T
    solver = ca.nlpsol("seed", "ipopt", {"x": ca.veccat(X, U), "f": cost,
                                         "g": ca.vertcat(*gaps)},
                       {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter},
                        "print_time": False, "show_eval_warnings": False})
    sol = solver(x0=np.concatenate([guess_x.ravel(order="F"), np.zeros(model.m * N)]),
                 lbx=np.concatenate([np.tile(lo_x, N), np.tile(lo_u, N)]),
                 ubx=np.concatenate([np.tile(hi_x, N), np.tile(hi_u, N)]), lbg=0, ubg=0)
    values = np.array(sol["x"]).ravel()[model.n * N:].reshape(N, model.m)
    return controls.piecewise_constant(times, values)


__all__ = ["rk4_function", "timed_reference", "tracking_control"]
