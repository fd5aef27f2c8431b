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

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..dynamics.controls import Control, refine
from ..dynamics.jacobian import gram_verdict
from ..dynamics.simulate import DEFAULT_TOLERANCE, advance, simulate
from ..inputs.errors import InputError


@lru_cache(maxsize=16)
def _sampled_rhs(model, estimated: tuple[str, ...] = ()) -> ca.Function:
    """(q, Phi, Gamma, Psi)' = (f + G u, A Phi, A Gamma + B, A Psi + d(f + G u)/dp): over a
    sample interval from (q*, I, 0, 0), the sampled-data linearisation e_k+1 = Phi_k e_k +
    Gamma_k v_k + Psi_k dp of a correction v_k held constant (zero-order hold) and an error
    dp of the ``estimated`` parameters (Psi empty without them)."""
    n, m = model.n, model.m
    Phi, Gam = ca.SX.sym("Phi", n, n), ca.SX.sym("Gamma", n, m)
    Psi = ca.SX.sym("Psi", n, len(estimated))
    A, B = ca.jacobian(model.rhs, model.q), model.G
    names = list(model.parameter_values)
    chosen = ca.vertcat(*[model.params[names.index(name)] for name in estimated])
    dfdp = model.substitute_parameters(ca.jacobian(
        model.f_sym + ca.mtimes(model.G_sym, model.u), chosen)) if estimated else ca.SX(n, 0)
    x = ca.vertcat(model.q, ca.vec(Phi), ca.vec(Gam), ca.vec(Psi))
    return ca.Function("sampled", [x, model.u], [ca.vertcat(
        model.rhs, ca.vec(ca.mtimes(A, Phi)), ca.vec(ca.mtimes(A, Gam) + B),
        ca.vec(ca.mtimes(A, Psi) + dfdp))])


@dataclass
class Gains:
    """The sampled-data TV-LQR along a plan (:func:`tracking_gains`).

    K : ndarray, shape (N, m, n)
        The state-error gains at the N sample times.
    q_nominal : ndarray, shape (N + 1, n)
        q* at the sample times and at T.
    P0 : ndarray, shape (n, n)
        The Riccati solution at t = 0.
    estimated : tuple of str
        The parameters whose error the controller estimates (empty: none).
    scale : ndarray, shape (k,)
        Their units: the estimate is dp / scale (|p| where p != 0, else 1).
    Kp : ndarray, shape (N, m, k)
        The feedforward gains on the estimated error dp / scale.
    Phi, Gamma, Psi : ndarray, shapes (N, n, n), (N, n, m), (N, n, k)
        The sampled linearisation (Psi in the units of ``scale``).
    model : ControlAffineSystem
        The model the gains were computed on.
    """
    K: np.ndarray
    q_nominal: np.ndarray
    P0: np.ndarray
    estimated: tuple[str, ...]
    scale: np.ndarray
    Kp: np.ndarray
    Phi: np.ndarray
    Gamma: np.ndarray
    Psi: np.ndarray
    model: object


def tracking_gains(problem, control: Control, times, Q=None, R=None, Qf=None,
                   tol: float = 1e-10, estimated: tuple[str, ...] = (), scale=None) -> Gains:
    """The sampled-data TV-LQR gains along the plan, with a feedforward on estimated
    parameter errors.

    The linearisation is sampled exactly for a held correction: e_k+1 = Phi_k e_k +
    Gamma_k v_k + Psi_k dp, Phi_k the transition matrix (9) over [t_k, t_k+1], Gamma_k =
    int Phi(t_k+1, s) B(s) ds and Psi_k = int Phi(t_k+1, s) df/dp(s) ds the response to a
    parameter error dp (a constant state of the augmented system z = (e, dp)).  The
    discrete Riccati recursion of z from P_K = diag(Q_f, 0),

        [K_k, Kp_k] = (R + Gamma^T P_ee Gamma)^-1 Gamma^T [P_ee Phi, P_ee Psi + P_ep],

    is the LQR of the sampled system (stable at any sample rate the linearisation holds
    for; the continuous Riccati equation's gains are not, once K dt is large), and its
    state-error part K_k is that of the plain LQR; Kp_k cancels, to first order, what dp
    does to the end state.  Q, R weigh a sample interval (default I and I, Q_f = 100 I);
    dp is in units of ``scale`` (default: |p| where p != 0, else 1).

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
    estimated = tuple(estimated)
    k = len(estimated)
    if scale is None:
        scale = np.array([abs(model.parameter_values[name]) or 1.0 for name in estimated])
    times = np.asarray(times, float)
    ends = np.r_[times[1:], problem.T]
    fine = refine(control, np.r_[times, problem.T])
    rhs = _sampled_rhs(model, estimated)
    reset = np.concatenate([np.eye(n).ravel(order="F"), np.zeros(n * (m + k))])
    blocks = {"Phi": [], "Gamma": [], "Psi": []}
    q_at, i = [np.asarray(problem.q0, float)], 0
    x = np.concatenate([q_at[0], reset])
    for j in range(fine.segments):
        x = advance(rhs, fine, j, x, tol)
        if i < len(ends) and abs(fine.breakpoints[j + 1] - ends[i]) < 1e-12:
            parts = np.split(x[n:], [n * n, n * (n + m)])
            for (name, cols), part in zip((("Phi", n), ("Gamma", m), ("Psi", k)), parts):
                blocks[name].append(part.reshape(n, cols, order="F"))
            q_at.append(x[:n].copy())
            x = np.concatenate([x[:n], reset])
            i += 1
    Phi, Gam = np.array(blocks["Phi"]), np.array(blocks["Gamma"])
    Psi = np.array(blocks["Psi"]).reshape(len(times), n, k) * scale
    P = np.zeros((n + k, n + k))
    P[:n, :n] = Qf
    Qz = np.zeros_like(P)
    Qz[:n, :n] = Q
    K, Kp = np.zeros((len(times), m, n)), np.zeros((len(times), m, k))
    for i in range(len(times) - 1, -1, -1):
        Az = np.block([[Phi[i], Psi[i]], [np.zeros((k, n)), np.eye(k)]])
        Bz = np.vstack([Gam[i], np.zeros((k, m))])
        Kz = np.linalg.solve(R + Bz.T @ P @ Bz, Bz.T @ P @ Az)
        K[i], Kp[i] = Kz[:, :n], Kz[:, n:]
        P = Qz + Az.T @ P @ (Az - Bz @ Kz)
        P = 0.5 * (P + P.T)
    return Gains(K, np.vstack(q_at), P[:n, :n], estimated, scale, Kp, Phi, Gam, Psi, model)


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
