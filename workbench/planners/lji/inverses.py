"""Lagrangian Jacobian inverses on the collocation grid (eqs. (15)-(17)).

Given the linearisation of the collocated end-point map and an end-point variation
w, each function returns the control variation v (node values, shape (N, d, m))
that reaches xi(T) = w while minimising the Lagrange objective (15)

    1/2 int [xi; v]^T [[Q, S], [S^T, R]] [xi; v] dt

in the variational system (6)-(7).  With a goal residual r (a pose, an attitude
quaternion: :mod:`workbench.problem.goal`) the end-point condition is E xi(T) = w instead,
E = dr/dq at q(T) (n_r x n) and w in the residual's Lie-algebra coordinates, so the
Jacobian E dq(T)/du has full rank n_r at a regular control where dq(T)/du itself has
rank n - 1 on the quaternion's sphere; E = None is E = I, the same numbers as before.
Two formulations:

* :class:`DiscreteInverse`: the exact minimiser of the discretised objective (node
  quadrature) subject to the discrete variational equations, the solution of the banded
  KKT system by a Riccati recursion (:mod:`workbench.planners.lji.riccati`; the general
  sparse solve where a stage Hessian is not positive definite) -- a weighted right
  inverse of the discrete Jacobian;
* :class:`PmpInverse`: the closed form (16) with the 2n x 2n Hamiltonian system (17)
  integrated by the same collocation scheme along the current trajectory.
  (17) is used as derived from the maximum principle, lower-left block
  Q - S R^-1 S^T included: the paper's claim that it vanishes for the specific
  choice Q = A^T A, S = A^T B, R = B^T B is false in general (it equals
  A^T (I - B (B^T B)^-1 B^T) A, see ``nhplan check``).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import riccati
from .collocation import CollocatedSystem

INVERSES = ("slji", "moore-penrose", "custom")


@dataclass
class Variation:
    """A control variation and what it cost to compute."""
    V: np.ndarray                 # (N, d, m) node values
    objective: float              # the Lagrange objective (15) of (xi, v)
    singular_values: np.ndarray   # of the (discrete) Gram matrix or of phi12(T)
    condition: float


def weights(inverse: str, A: np.ndarray, B: np.ndarray, custom: dict | None = None):
    """Q, S, R of (15) at the nodes, shapes (N, d, n, n), (N, d, n, m), (N, d, m, m)."""
    N, d, n, m = B.shape
    if inverse == "slji":                          # minimum energy of the state variation
        At = np.swapaxes(A, -1, -2)
        return At @ A, At @ B, np.swapaxes(B, -1, -2) @ B
    if inverse == "moore-penrose":                 # minimum norm of the control variation
        return (np.zeros((N, d, n, n)), np.zeros((N, d, n, m)),
                np.broadcast_to(np.eye(m), (N, d, m, m)))
    Q, S, R = (np.broadcast_to(np.asarray(custom[k], float), shape) for k, shape in
               (("Q", (N, d, n, n)), ("S", (N, d, n, m)), ("R", (N, d, m, m))))
    return Q, S, R


def _omega(Q, S, R):
    top = np.concatenate([Q, S], axis=-1)
    bottom = np.concatenate([np.swapaxes(S, -1, -2), R], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def residual_rows(J: np.ndarray, E: np.ndarray | None) -> np.ndarray:
    """The discrete Jacobian in residual coordinates, E J (shape (n_r, N, d m)); J itself
    for E = None."""
    return J if E is None else np.einsum("ra,akc->rkc", E, J)


def discrete_gram(cs: CollocatedSystem, J: np.ndarray) -> np.ndarray:
    """Gram matrix of the discrete Jacobian, J W^-1 J^T with W the node quadrature;
    it converges to (12) as N grows."""
    n, N, dm = J.shape
    m = cs.model.m
    w = np.repeat(cs.h * cs.scheme.weights, m)        # per node value, order (j, i)
    return np.einsum("akc,c,bkc->ab", J, 1.0 / w, J)


class DiscreteKKT:
    """The banded KKT system of the discrete inverse; its pattern is built once per grid.

    Unknowns per interval k: V_k (d m), lambda_{k+1} (n), xi_{k+1} (n); then the terminal
    multiplier nu (n_r rows of the end-point condition, n without a residual).
    Stationarity and the discrete variational equations give

        W_k [xi_k; V_k] - [Ax_k^T; Bu_k^T] lambda_{k+1} + [lambda_k; 0] = 0,
        xi_{k+1} = Ax_k xi_k + Bu_k V_k,   xi_0 = 0,   E xi_N - mu nu = w,
        lambda_N = E^T nu,

    with W_k the node-quadrature weight of (15) on interval k and mu the damping (the
    Levenberg-Marquardt form of a damped inverse; mu = 0 is the exact inverse).
    """

    def __init__(self, N: int, n: int, dm: int, rows: int | None = None):
        self.N, self.n, self.dm = N, n, dm
        self.rows = n if rows is None else rows
        self.blk = dm + 2 * n
        self.size = N * self.blk + self.rows
        k = np.arange(N)
        v, lam, xi_next = k * self.blk, k * self.blk + dm, k * self.blk + dm + n
        xi = xi_next[:-1]                       # xi_k for k = 1..N-1 sits in block k-1
        nu = np.array([N * self.blk])
        # (row offsets, column offsets, block shape, mirrored?) in the order values are given
        self.blocks = [
            (v, v, (dm, dm), False),                    # W_vv
            (v, lam, (dm, n), True),                    # -Bu^T
            (lam, xi_next, (n, n), True),               # I
            (xi, xi, (n, n), False),                    # W_xx, k >= 1
            (v[1:], xi, (dm, n), True),                 # W_vx, k >= 1
            (xi, lam[1:], (n, n), True),                # -Ax^T, k >= 1
            (xi_next[-1:], nu, (n, self.rows), True),   # E^T (I)
            (nu, nu, (self.rows, self.rows), False),    # -mu I
        ]
        rows, cols = [], []
        for r0, c0, (a, b), mirror in self.blocks:
            shape = (len(r0), a, b)
            r = np.broadcast_to(r0[:, None, None] + np.arange(a)[None, :, None], shape).ravel()
            c = np.broadcast_to(c0[:, None, None] + np.arange(b)[None, None, :], shape).ravel()
            rows.append(r), cols.append(c)
            if mirror:                  # the transposed block, values in the same order
                rows.append(c), cols.append(r)
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        probe = ca.DM.triplet(rows.tolist(), cols.tolist(),
                              (np.arange(rows.size) + 1.0).tolist(), self.size, self.size)
        self.sparsity = probe.sparsity()
        self.order = np.array(probe.nonzeros(), dtype=int) - 1   # triplet index of each nonzero
        self.linsol = ca.Linsol("kkt", "csparse", self.sparsity)
        self.linsol.sfact(probe)             # the symbolic analysis depends on the pattern only

    def solve(self, W: np.ndarray, Ax: np.ndarray, Bu: np.ndarray, w: np.ndarray,
              damping: float, E: np.ndarray | None = None) -> np.ndarray:
        n, k = self.n, self.rows
        terminal = np.eye(n) if E is None else np.asarray(E, float).T       # (n, n_r)
        eye = np.broadcast_to(np.eye(n), (self.N, n, n))
        values = [W[:, n:, n:], -np.swapaxes(Bu, 1, 2), eye, W[1:, :n, :n], W[1:, n:, :n],
                  -np.swapaxes(Ax[1:], 1, 2), terminal[None], -damping * np.eye(k)[None]]
        parts = []
        for (_, _, _, mirror), M in zip(self.blocks, values):
            parts += [M.ravel()] * (2 if mirror else 1)
        nz = np.concatenate(parts)[self.order]
        K = ca.DM(self.sparsity, nz)
        rhs = np.zeros(self.size)
        rhs[-k:] = w
        self.linsol.nfact(K)
        return np.array(self.linsol.solve(K, ca.DM(rhs))).ravel()


class DiscreteInverse:
    """Exact minimiser of the discretised (15) s.t. the discrete variational system, xi_N = w.

    Solved by the Riccati recursion of :mod:`workbench.planners.lji.riccati` (O(N) small
    dense work, one factorisation per linearisation, weights and damping, reused for every
    right-hand side w: it is cached in ``lin``); the general sparse KKT system
    (:class:`DiscreteKKT`) where a stage Hessian of the recursion is not positive definite."""

    def __init__(self, cs: CollocatedSystem):
        self.cs = cs
        self.kkts = {}                       # rows of the end-point condition -> KKT

    def prepare(self, rows: int) -> None:
        """Build the Riccati recursion's CasADi function for an end-point condition of
        ``rows`` rows now (at the planner's build), not at the first step."""
        cs = self.cs
        riccati.recursion(cs.N, cs.model.n, cs.scheme.degree * cs.model.m, rows)

    def kkt(self, rows: int | None) -> DiscreteKKT:
        if rows not in self.kkts:
            cs = self.cs
            self.kkts[rows] = DiscreteKKT(cs.N, cs.model.n, cs.scheme.degree * cs.model.m, rows)
        return self.kkts[rows]

    def __call__(self, lin: dict, Qn, Sn, Rn, w: np.ndarray, damping: float = 0.0,
                 E: np.ndarray | None = None) -> Variation:
        return _discrete(self.cs, self, lin, Qn, Sn, Rn, w, damping, E)


def _stage_weights(cs, lin, Qn, Sn, Rn) -> np.ndarray:
    """W_k: the node quadrature of (15) on interval k over y_k = [xi_k; V_k]."""
    N, d, n, m = cs.N, cs.scheme.degree, cs.model.n, cs.model.m
    dm = d * m
    Om = _omega(Qn, Sn, Rn)                                        # (N, d, n+m, n+m)
    L = np.zeros((N, d, n + m, n + dm))
    L[:, :, :n, :n] = lin["Zx"]
    L[:, :, :n, n:] = lin["Zu"]
    for j in range(d):
        L[:, j, n:, n + j * m:n + (j + 1) * m] = np.eye(m)
    Lt = np.swapaxes(L, -1, -2)
    return np.einsum("j,kjab->kab", cs.h * cs.scheme.weights, Lt @ Om @ L)


def _factored(cs, lin, Qn, Sn, Rn, damping, E):
    """(W, Riccati factor or None, singular values of the discrete Gram matrix) for these
    weights (the same objects), damping and E, computed once and kept in ``lin``."""
    cache = lin.setdefault("_inverse_factors", [])
    for key, value in cache:
        if key[0] is Qn and key[1] is Sn and key[2] is Rn and key[3] == damping and (
                (E is None and key[4] is None)
                or (E is not None and key[4] is not None and np.array_equal(E, key[4]))):
            return value
    W = _stage_weights(cs, lin, Qn, Sn, Rn)
    J = residual_rows(cs.jacobian_rows(lin), E)
    s = np.linalg.svd(discrete_gram(cs, J), compute_uv=False)
    value = (W, riccati.factor(W, lin["Ax"], lin["Bu"], damping, E), s)
    cache.append(((Qn, Sn, Rn, damping, None if E is None else np.array(E)), value))
    return value


def _discrete(cs, inverse, lin, Qn, Sn, Rn, w, damping, E=None) -> Variation:
    N, d, n, m = cs.N, cs.scheme.degree, cs.model.n, cs.model.m
    dm = d * m
    W, fac, s = _factored(cs, lin, Qn, Sn, Rn, damping, E)
    if fac is not None:
        V, xi = fac.variation(np.asarray(w, float))
    else:
        kkt = inverse.kkt(None if E is None else E.shape[0])
        z = kkt.solve(W, lin["Ax"], lin["Bu"], w, damping, E)
        sol = z[:N * kkt.blk].reshape(N, kkt.blk)
        V = sol[:, :dm]
        xi = np.vstack([np.zeros(n), sol[:-1, dm + n:]])           # xi_0..xi_{N-1}
    y = np.concatenate([xi, V], axis=1)
    objective = 0.5 * float(np.einsum("ka,kab,kb->", y, W, y))
    return Variation(V.reshape(N, d, m), objective, s, _condition(s))


class PmpInverse:
    """The closed form (16) with (17) collocated on the planner's grid."""

    def __init__(self, cs: CollocatedSystem):
        self.cs = cs

    def prepare(self, rows: int) -> None:
        """Nothing to build ahead: (16)-(17) are numpy on the linearisation."""

    def __call__(self, lin: dict, Qn, Sn, Rn, w: np.ndarray, damping: float = 0.0,
                 E: np.ndarray | None = None) -> Variation:
        return _pmp(self.cs, lin, Qn, Sn, Rn, w, damping, E)


def _pmp(cs, lin, Qn, Sn, Rn, w, damping, E=None) -> Variation:
    """(16) with psi0 from phi12(T) psi0 = w (a goal residual, E, is refused by the
    planner's settings check: on the quaternion's sphere phi12(T) has rank n - 1)."""
    if E is not None:
        raise ValueError("the pmp formulation takes state goals of models without a quaternion")
    N, d, n = cs.N, cs.scheme.degree, cs.model.n
    A, B = lin["A"], lin["B"]
    Rinv = np.linalg.inv(Rn)
    Bt, St = np.swapaxes(B, -1, -2), np.swapaxes(Sn, -1, -2)
    H = np.zeros((N, d, 2 * n, 2 * n))
    H[..., :n, :n] = A - B @ Rinv @ St
    H[..., :n, n:] = B @ Rinv @ Bt
    H[..., n:, :n] = Qn - Sn @ Rinv @ St
    H[..., n:, n:] = -np.swapaxes(A, -1, -2) + Sn @ Rinv @ Bt
    # Stage transitions of the linear ODE Y' = H Y: sum_r C[r,j] Y_r = h H_j Y_j.
    C, D = cs.scheme.C, cs.scheme.D
    p = 2 * n
    M = np.zeros((N, d * p, d * p))
    for j in range(d):
        for r in range(1, d + 1):
            M[:, j * p:(j + 1) * p, (r - 1) * p:r * p] = C[r, j] * np.eye(p)
        M[:, j * p:(j + 1) * p, j * p:(j + 1) * p] -= cs.h * H[:, j]
    rhs = np.concatenate([-C[0, j] * np.eye(p) for j in range(d)], axis=0)
    stages = np.linalg.solve(M, np.broadcast_to(rhs, (N, d * p, p))).reshape(N, d, p, p)
    step = D[0] * np.eye(p) + np.einsum("j,kjab->kab", D[1:], stages)
    Y = np.empty((N, d, p, p))                     # phi at the nodes
    Yk = np.eye(p)
    for k in range(N):
        Y[k] = stages[k] @ Yk
        Yk = step[k] @ Yk
    phi12_T = Yk[:n, n:]
    s = np.linalg.svd(phi12_T, compute_uv=False)
    psi0 = np.linalg.solve(phi12_T + damping * np.eye(n), w)
    xi = Y[..., :n, n:] @ psi0                       # xi(t) = phi12(t) psi0
    psi = Y[..., n:, n:] @ psi0                      # psi(t) = phi22(t) psi0
    V = np.einsum("kjab,kjb->kja", Rinv, np.einsum("kjab,kjb->kja", Bt, psi)
                  - np.einsum("kjab,kjb->kja", St, xi))
    y = np.concatenate([xi, V], axis=-1)
    objective = 0.5 * cs.h * float(np.einsum("j,kja,kjab,kjb->", cs.scheme.weights, y,
                                             _omega(Qn, Sn, Rn), y))
    return Variation(V, objective, s, _condition(s))


def _condition(s: np.ndarray) -> float:
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


FORMULATIONS = {"discrete": DiscreteInverse, "pmp": PmpInverse}
