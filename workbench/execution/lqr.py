"""Time-varying LQR along a plan, and the plan's sensitivity to the model's parameters.

Along the nominal motion (q*(t), u*(t)) the error e = q - q* obeys, to first order, the
variational system (6)-(7), e' = A(t) e + B(t) v.  The controller acts at sample times and
holds its correction, so the gains are those of the finite-horizon LQR of the *sampled*
linearisation (the discrete Riccati recursion, :func:`tracking_gains`), the sampled-data
form of -P' = A^T P + P A - P B R^-1 B^T P + Q, P(T) = Q_f.  Where the plan is a regular
control (the Gram matrix (12) has full rank) the linearisation is controllable on [0, T]
and P stays bounded; at a singular control some directions are not controllable, and P
grows without bound as Q_f does: nhplan refuses such a plan and names (12).

:func:`parameter_sensitivity` integrates S' = A S + df/dp, S(0) = 0, along the plan: the
derivative dq(T)/dp of the end point with respect to every model parameter.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..dynamics.controls import Control, refine
from ..dynamics.jacobian import gram_verdict
from ..dynamics.simulate import DEFAULT_TOLERANCE, advance, simulate
from ..inputs.errors import InputError


@lru_cache(maxsize=16)
def _sampled_rhs(model) -> ca.Function:
    """(q, Phi, Gamma)' = (f + G u, A Phi, A Gamma + B): over a sample interval from
    (q*, I, 0), the sampled-data linearisation e_k+1 = Phi_k e_k + Gamma_k v_k of a
    correction v_k held constant (zero-order hold)."""
    n, m = model.n, model.m
    Phi, Gam = ca.SX.sym("Phi", n, n), ca.SX.sym("Gamma", n, m)
    A, B = ca.jacobian(model.rhs, model.q), model.G
    x = ca.vertcat(model.q, ca.vec(Phi), ca.vec(Gam))
    return ca.Function("sampled", [x, model.u], [ca.vertcat(
        model.rhs, ca.vec(ca.mtimes(A, Phi)), ca.vec(ca.mtimes(A, Gam) + B))])


def tracking_gains(problem, control: Control, times, Q=None, R=None, Qf=None,
                   tol: float = 1e-10):
    """The sampled-data TV-LQR gains K_k and nominal states q*(t_k) at the sample times.

    The linearisation is sampled exactly for a held correction: e_k+1 = Phi_k e_k +
    Gamma_k v_k, Phi_k the transition matrix (9) over [t_k, t_k+1] and Gamma_k =
    int Phi(t_k+1, s) B(s) ds; the discrete Riccati recursion from P_K = Q_f,

        K_k = (R + Gamma^T P_k+1 Gamma)^-1 Gamma^T P_k+1 Phi,
        P_k = Q + Phi^T P_k+1 (Phi - Gamma K_k),

    is the LQR of the sampled system (stable at any sample rate the linearisation holds
    for; the continuous Riccati equation's gains are not, once K dt is large).  Q, R weigh a
    sample interval (default I and I, Q_f = 100 I).

    Returns
    -------
    K : ndarray, shape (len(times), m, n)
    q_nominal : ndarray, shape (len(times) + 1, n)
        q* at the sample times and at T.
    P0 : ndarray, shape (n, n)

    Raises InputError for a singular plan: its Gramian (12) loses rank, so no feedback
    holds the robot on it.
    """
    model, n, m = problem.model, problem.model.n, problem.model.m
    verdict = gram_verdict(model, control, problem.q0, problem.rank_tolerance)
    if not verdict.regular:
        raise InputError(
            f"--plan: the plan is a singular control: its controllability Gramian (12) has "
            f"rank {verdict.rank} < {verdict.n}, so the linearisation along it is not "
            f"controllable and no feedback can hold the robot on it in every direction (the "
            f"Riccati solution grows without bound with the terminal weight); plan again "
            f"from another initial control")
    Q = np.eye(n) if Q is None else np.asarray(Q, float)
    R = np.eye(m) if R is None else np.asarray(R, float)
    Qf = 100 * np.eye(n) if Qf is None else np.asarray(Qf, float)
    times = np.asarray(times, float)
    ends = np.r_[times[1:], problem.T]
    fine = refine(control, np.r_[times, problem.T])
    rhs = _sampled_rhs(model)
    reset = np.concatenate([np.eye(n).ravel(order="F"), np.zeros(n * m)])
    q, Phis, Gams, q_at = np.asarray(problem.q0, float), [], [], []
    k = 0
    x = np.concatenate([q, reset])
    q_at.append(q.copy())
    for j in range(fine.segments):
        x = advance(rhs, fine, j, x, tol)
        if k < len(ends) and abs(fine.breakpoints[j + 1] - ends[k]) < 1e-12:
            Phis.append(x[n:n + n * n].reshape(n, n, order="F"))
            Gams.append(x[n + n * n:].reshape(n, m, order="F"))
            q_at.append(x[:n].copy())
            x = np.concatenate([x[:n], reset])
            k += 1
    P, K = Qf, [None] * len(times)
    for k in range(len(times) - 1, -1, -1):
        Phi, Gam = Phis[k], Gams[k]
        K[k] = np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)
        P = Q + Phi.T @ P @ (Phi - Gam @ K[k])
        P = 0.5 * (P + P.T)
    return np.array(K), np.vstack(q_at), P


def parameter_sensitivity(problem, control: Control) -> dict[str, np.ndarray]:
    """dq(T)/dp for every model parameter p, by the forward sensitivity equations along the
    plan (integrated by the workbench's CVODES re-simulation)."""
    model = problem.model
    names = list(model.parameter_values)
    if not names:
        return {}
    n, k = model.n, len(names)
    S = ca.SX.sym("S", n, k)
    rhs = model.f_sym + ca.mtimes(model.G_sym, model.u)
    A = ca.jacobian(rhs, model.q)
    dfdp = ca.jacobian(rhs, model.params)
    Sdot = model.substitute_parameters(ca.mtimes(A, S) + dfdp)
    x = ca.vertcat(model.q, ca.vec(S))
    fn = ca.Function("sensitivity", [x, model.u], [ca.vertcat(model.rhs, ca.vec(Sdot))])
    _, out = simulate(fn, control, np.concatenate([problem.q0, np.zeros(n * k)]), 1,
                      DEFAULT_TOLERANCE)
    S_T = out[-1, n:].reshape(n, k, order="F")
    return {name: S_T[:, j] for j, name in enumerate(names)}
