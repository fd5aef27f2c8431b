"""The Jacobian of the end-point map and the Gram-matrix singularity test.

For a control u(.) with trajectory q(t) (eq. (4)):

* the variational system (6)-(7): xi' = A(t) xi + B(t) v, A = d(f + G u)/dq, B = G(q);
* the transition matrix (9): Phi(T, t) = Phi(T, 0) Phi(t, 0)^{-1};
* the Jacobian (8) applied to a variation v: J v = xi(T), xi(0) = 0;
* the Gram matrix (12): W(T) = int_0^T Phi(T,t) B B^T Phi(T,t)^T dt, computed as the
  solution of the Lyapunov ODE  W' = A W + W A^T + B B^T, W(0) = 0, whose value at T
  equals (12) (differentiate (12) with respect to its upper limit).

All integrals run through the adaptive integrator of :mod:`workbench.dynamics.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .controls import Control, refine, stack
from ..models import ControlAffineSystem
from .simulate import simulate


def lyapunov_rate(model: ControlAffineSystem, W: ca.SX) -> ca.SX:
    """W' = A W + W A^T + B B^T along the motion (A, B of (7)): W(T) is the Gramian (12)."""
    A, B = ca.jacobian(model.rhs, model.q), model.G
    return ca.mtimes(A, W) + ca.mtimes(W, A.T) + ca.mtimes(B, B.T)


@lru_cache(maxsize=32)
def _gram_rhs(model: ControlAffineSystem) -> ca.Function:
    W = ca.SX.sym("W", model.n, model.n)
    x = ca.vertcat(model.q, ca.vec(W))
    return ca.Function("gram_rhs", [x, model.u],
                       [ca.vertcat(model.rhs, ca.vec(lyapunov_rate(model, W)))])


@lru_cache(maxsize=32)
def _transition_rhs(model: ControlAffineSystem) -> ca.Function:
    n = model.n
    Phi = ca.SX.sym("Phi", n, n)
    A = ca.jacobian(model.rhs, model.q)
    x = ca.vertcat(model.q, ca.vec(Phi))
    return ca.Function("transition_rhs", [x, model.u],
                       [ca.vertcat(model.rhs, ca.vec(ca.mtimes(A, Phi)))])


@lru_cache(maxsize=32)
def _variation_rhs(model: ControlAffineSystem) -> ca.Function:
    xi = ca.SX.sym("xi", model.n)
    v = ca.SX.sym("v", model.m)
    A, B = ca.jacobian(model.rhs, model.q), model.G
    x = ca.vertcat(model.q, xi)
    return ca.Function("variation_rhs", [x, ca.vertcat(model.u, v)],
                       [ca.vertcat(model.rhs, ca.mtimes(A, xi) + ca.mtimes(B, v))])


def gram_matrix(model: ControlAffineSystem, control: Control, q0) -> np.ndarray:
    """The Gram matrix (12) of ``control`` from ``q0``, shape (n, n)."""
    n = model.n
    x0 = np.concatenate([np.asarray(q0, float), np.zeros(n * n)])
    _, x = simulate(_gram_rhs(model), control, x0)
    W = x[-1, n:].reshape(n, n, order="F")
    return 0.5 * (W + W.T)


def transition_matrices(model: ControlAffineSystem, control: Control, q0,
                        samples_per_segment: int = 1):
    """Times t, states q(t) and transition matrices Phi(T, t) of (9).

    Returns ``t`` (K,), ``q`` (K, n), ``Phi_T`` (K, n, n) with Phi_T[k] = Phi(T, t_k).
    """
    n = model.n
    x0 = np.concatenate([np.asarray(q0, float), np.eye(n).reshape(-1, order="F")])
    t, x = simulate(_transition_rhs(model), control, x0, samples_per_segment)
    Phi = x[:, n:].reshape(len(t), n, n, order="F")   # Phi(t_k, 0)
    Phi_T = np.einsum("ij,kjl->kil", Phi[-1], np.linalg.inv(Phi))
    return t, x[:, :n], Phi_T


def variational_system(model: ControlAffineSystem, control: Control, q0,
                       samples_per_segment: int | None = None) -> dict:
    """Everything (6)-(9) needs along a control: t, q(t), u(t), A(t), B(t) and Phi(T, t).

    Returns arrays over K sample times: ``t`` (K,), ``q`` (K, n), ``u`` (K, m),
    ``A`` (K, n, n), ``B`` (K, n, m), ``Phi_T`` (K, n, n).
    """
    if samples_per_segment is None:
        samples_per_segment = max(1, int(np.ceil(400 / control.segments)))
    t, q, Phi_T = transition_matrices(model, control, q0, samples_per_segment)
    u = control(t)
    lin = model.linearization.map(len(t))(q.T, u.T)   # blocks side by side, one per time
    A = np.array(lin[0]).reshape(model.n, len(t), model.n).transpose(1, 0, 2)
    B = np.array(lin[1]).reshape(model.n, len(t), model.m).transpose(1, 0, 2)
    return {"t": t, "q": q, "u": u, "A": A, "B": B, "Phi_T": Phi_T}


def jacobian_apply(model: ControlAffineSystem, control: Control, q0, variation: Control) -> np.ndarray:
    """J_{q0,T}(u) v of eq. (8): the end value xi(T) of the variational system (6)."""
    n = model.n
    x0 = np.concatenate([np.asarray(q0, float), np.zeros(n)])
    _, x = simulate(_variation_rhs(model), stack(control, variation), x0)
    return x[-1, n:]


def minimum_norm_variation(model: ControlAffineSystem, control: Control, q0, w,
                           times) -> np.ndarray:
    """The minimum-norm control variation v(t) = B^T(t) Phi(T,t)^T G^-1 w with J v = w,
    G the Gram matrix (12), at ``times``: shape (len(times), m).  The integrator stops
    exactly at ``times`` (they become breakpoints)."""
    times = np.asarray(times, float)
    G = gram_matrix(model, control, q0)
    t, q, Phi_T = transition_matrices(model, refine(control, times), q0)
    at = np.searchsorted(t, times)
    B = np.array([np.array(model.fields(qk)[1]) for qk in q[at]])
    return np.einsum("kba,kcb,c->ka", B, Phi_T[at], np.linalg.solve(G, np.asarray(w, float)))


@dataclass(frozen=True)
class GramVerdict:
    """Rank verdict of the Gram matrix (12): regular (full rank) or singular control."""
    matrix: np.ndarray
    singular_values: np.ndarray
    rank: int
    n: int
    rank_tolerance: float

    @property
    def regular(self) -> bool:
        return self.rank == self.n

    @property
    def condition(self) -> float:
        s = self.singular_values
        return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")

    @property
    def message(self) -> str:
        s = ", ".join(f"{x:.3e}" for x in self.singular_values)
        if self.regular:
            return (f"regular control: the controllability Gramian of the linearisation (12) "
                    f"has full rank {self.n} "
                    f"(singular values {s}; condition {self.condition:.3e})")
        return (f"singular control: the controllability Gramian of the linearisation (12) "
                f"has rank {self.rank} < {self.n} "
                f"(singular values {s}; rank counts values above {self.rank_tolerance:g} x the "
                f"largest) - the Jacobian is not onto; start from another control")

    def to_dict(self) -> dict:
        return {"regular": self.regular, "rank": self.rank, "n": self.n,
                "singular_values": self.singular_values.tolist(),
                "rank_tolerance": self.rank_tolerance, "condition": self.condition,
                "gram_matrix": self.matrix.tolist()}


def gram_verdict(model: ControlAffineSystem, control: Control, q0,
                 rank_tolerance: float = 1e-8) -> GramVerdict:
    """Singular values and rank of the Gram matrix (12).

    The rank counts singular values above ``rank_tolerance`` times the largest; the
    integrator's tolerance (1e-13) bounds the error of each entry, so thresholds below
    about 1e-10 relative would count integration noise.
    """
    W = tangent_gramian(model, gram_matrix(model, control, q0), control, q0)
    s = np.linalg.svd(W, compute_uv=False)
    rank = int(np.sum(s > rank_tolerance * s[0])) if s[0] > 0 else 0
    return GramVerdict(W, s, rank, W.shape[0], rank_tolerance)


def tangent_gramian(model: ControlAffineSystem, W: np.ndarray, control: Control = None, q0=None,
                    qT=None) -> np.ndarray:
    """E W E^T with E = ``model.goal_tangent`` at q(T): the Gram matrix (12) on the variations
    that move the goal residual (W itself for a model without an attitude quaternion, whose
    unit norm would otherwise make W singular by construction)."""
    if model.quaternion is None:
        return W
    if qT is None:
        qT = simulate(model.dynamics, control, np.asarray(q0, float))[1][-1]
    E = np.array(model.goal_tangent(qT))
    return E @ W @ E.T
