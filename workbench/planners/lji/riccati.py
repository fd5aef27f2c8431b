"""The discrete inverse's KKT system solved by a Riccati recursion, O(N) small dense work.

The discrete inverse (:class:`workbench.planners.lji.inverses.DiscreteInverse`) minimises the
node quadrature of the Lagrange objective (15),

    1/2 sum_k y_k^T W_k y_k,   y_k = [xi_k; V_k],

subject to the discrete variational equations xi_{k+1} = Ax_k xi_k + Bu_k V_k, xi_0 = 0,
and the end-point condition E xi_N - mu nu = w (nu the end point's multiplier, mu the
damping).  For a fixed multiplier nu the problem is an unconstrained linear-quadratic one
with the terminal cost nu^T E xi_N; its cost to go is 1/2 xi^T P_k xi + xi^T Pi_k nu with

    H_k  = Wvv_k + Bu_k^T P_{k+1} Bu_k,          G_k = Wvx_k + Bu_k^T P_{k+1} Ax_k,
    V_k  = -H_k^-1 (G_k xi_k + Bu_k^T Pi_{k+1} nu),
    P_k  = Wxx_k + Ax_k^T P_{k+1} Ax_k - G_k^T H_k^-1 G_k,
    Pi_k = (Ax_k - Bu_k H_k^-1 G_k)^T Pi_{k+1},   P_N = 0,  Pi_N = E^T

(the discrete Riccati equation).  The solution is linear in nu: a forward pass with nu = I
gives the matrices xi_k = X_k nu and V_k = K_k nu, and the end-point condition becomes the
n_r x n_r system (E X_N - mu I) nu = w (E X_N is minus a weighted Gram matrix of the
discrete Jacobian).  So one factorisation -- a backward and a forward pass -- serves every
right-hand side w at the cost of one small matrix product: the energy-aware LJI's trial
steps reuse it.  H_k is positive definite where W_k is (P_k >= 0 by construction, with
P_N = 0); where some H_k is not, numerically (:data:`SPREAD`), the factorisation reports it
(None) and the caller falls back to the general sparse KKT solve.

:func:`factor` also takes a terminal weight P_N (then P_k need not be >= 0: all H_k > 0
is the test that the objective is convex over the controls) and a linear term sum g_k^T V_k,
carried as one more column of Pi_k with its multiplier fixed at 1: the Newton step of the
energy-aware LJI's descent.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...dynamics.arrays import ArrayFunction


@dataclass
class RiccatiFactor:
    """The discrete inverse as a linear map of the end-point variation w.

    Attributes
    ----------
    K : ndarray, shape (N, dm, n_r)   V_k = K_k nu
    X : ndarray, shape (N, n, n_r)    xi_k = X_k nu, k = 0..N-1
    M : ndarray, shape (n_r, n_r)     E xi_N = M nu
    damping : float                   mu of E xi_N - mu nu = w
    """
    K: np.ndarray
    X: np.ndarray
    M: np.ndarray
    damping: float
    affine: tuple | None = None
    """With a linear term g of the objective: (k, x, m), V_k = K_k nu + k_k,
    xi_k = X_k nu + x_k, E xi_N = M nu + m."""

    def multiplier(self, w: np.ndarray) -> np.ndarray:
        """nu with (E X_N - mu I) nu = w (minus the linear term's m)."""
        w = np.asarray(w, float) - (0.0 if self.affine is None else self.affine[2])
        return np.linalg.solve(self.M - self.damping * np.eye(len(self.M)), w)

    def variation(self, w: np.ndarray):
        """V (N, dm) and xi_0..xi_{N-1} (N, n) of the minimiser for the variation w."""
        nu = self.multiplier(w)
        if self.affine is None:
            return self.K @ nu, self.X @ nu
        return self.K @ nu + self.affine[0], self.X @ nu + self.affine[1]


def factor(W: np.ndarray, Ax: np.ndarray, Bu: np.ndarray, damping: float,
           E: np.ndarray | None = None, terminal_weight: np.ndarray | None = None,
           linear: np.ndarray | None = None) -> RiccatiFactor | None:
    """The Riccati recursion on the stage weights W (N, n + dm, n + dm) and the discrete
    variational equations Ax (N, n, n), Bu (N, n, dm); E (n_r, n) the residual's Jacobian
    (None: E = I); ``terminal_weight`` P_N, a cost 1/2 xi_N^T P_N xi_N (default 0);
    ``linear`` g (N, dm), a term sum_k g_k^T V_k of the objective.  The linear term is one
    more column of the cost to go, beside Pi_k, with its multiplier fixed at 1 (a term
    g^T V is what nu^T E xi_N becomes on the stages).  None where some H_k is not positive
    definite (:data:`SPREAD`): all H_k > 0 certifies the objective convex over the
    controls with xi_0 = 0.

    Both passes run in one CasADi function of the sizes (:func:`recursion`, built once
    per N, n, dm, n_r and reused), not in a Python loop over the intervals."""
    N, n, _ = Ax.shape
    dm = Bu.shape[2]
    terminal = np.eye(n) if E is None else np.asarray(E, float).T          # Pi_N = E^T
    rows = terminal.shape[1]
    order = np.r_[n:n + dm, 0:n]
    stage = W[:, order][:, :, order]                                        # [V; xi] order
    F = np.concatenate([Bu, Ax], axis=2)                                    # (N, n, dm + n)
    # CasADi stores column-major: stage k's matrix is column block k of a (rows, N cols) map
    weight = np.zeros((n, n)) if terminal_weight is None else np.asarray(terminal_weight, float)
    affine = linear is not None
    args = [_columns(stage[::-1]), _columns(F[::-1]), _columns(Ax), _columns(Bu),
            terminal.ravel(order="F"), weight.ravel(order="F")]
    if affine:
        args.append(np.ascontiguousarray(np.asarray(linear, float)[::-1].T))
    K, X, M, pivots = (np.asarray(r) for r in recursion(N, n, dm, rows, affine)(*args))
    if not np.all(np.isfinite(K)) or pivots.min() <= SPREAD:
        return None
    c = rows + affine
    K = K.reshape(c, dm, N, order="F").transpose(2, 1, 0)
    X = X.reshape(c, n, N, order="F").transpose(2, 1, 0)
    M = M.reshape(c, n, order="F").T
    M = M if E is None else np.asarray(E, float) @ M
    if not affine:
        return RiccatiFactor(K, X, M, damping)
    return RiccatiFactor(K[..., :rows], X[..., :rows], M[:, :rows], damping,
                         (K[..., rows], X[..., rows], M[:, rows]))


def _columns(A: np.ndarray) -> np.ndarray:
    """(N, a, b) -> (a b, N): matrix k, column-major, in column k (CasADi's layout)."""
    return np.ascontiguousarray(A.transpose(0, 2, 1).reshape(len(A), -1).T)


@functools.lru_cache(maxsize=None)
def recursion(N: int, n: int, dm: int, rows: int, affine: bool = False) -> ArrayFunction:
    """The backward pass (H_k, G_k, P_k, Pi_k; the gains [Kx_k, Kn_k]) and the forward pass
    with nu = I (X_k, K_k, xi_N), mapaccum'd over the intervals; with ``affine``, one more
    column (the linear term g_k, an input per stage, with its multiplier 1).  pivots: per
    stage, the smallest pivot of H_k's Cholesky factorisation squared over its largest
    diagonal."""
    c = rows + affine
    S = ca.SX.sym("S", n, n + c)                         # [P, Pi (, p)]
    stage = ca.SX.sym("W", (dm + n) ** 2)
    F = ca.SX.sym("F", n * (dm + n))
    linear = ca.SX.sym("g", dm if affine else 0)
    Fm = ca.reshape(F, n, dm + n)
    T = ca.mtimes(Fm.T, ca.horzcat(ca.mtimes(S[:, :n], Fm), S[:, n:])) \
        + ca.horzcat(ca.reshape(stage, dm + n, dm + n), ca.SX(dm + n, rows),
                     ca.vertcat(linear, ca.SX(n, 1)) if affine else ca.SX(dm + n, 0))
    H = T[:dm, :dm]
    L, pivots = _cholesky(H)
    gains = _back_substitute(L, _forward_substitute(L, T[:dm, dm:]))
    S_prev = T[dm:, dm:] - ca.mtimes(T[dm:, :dm], gains)
    scale = ca.mmax(ca.diag(H))
    extra = [linear] if affine else []
    back = ca.Function("riccati_stage", [S, stage, F] + extra,
                       [S_prev, ca.vec(gains), pivots / ca.fmax(scale, 1e-300)])
    backward = back.mapaccum("riccati_backward", N)     # S accumulated, gains and pivots mapped
    xi = ca.SX.sym("xi", n, c)
    g = ca.SX.sym("g", dm * (n + c))
    Ax, Bu = ca.SX.sym("Ax", n * n), ca.SX.sym("Bu", n * dm)
    gk = ca.reshape(g, dm, n + c)
    Kk = -(ca.mtimes(gk[:, :n], xi) + gk[:, n:])
    xi_next = ca.mtimes(ca.reshape(Ax, n, n), xi) + ca.mtimes(ca.reshape(Bu, n, dm), Kk)
    fwd = ca.Function("riccati_stage_forward", [xi, g, Ax, Bu],
                      [xi_next, ca.vec(Kk.T), ca.vec(xi.T)])
    forward = fwd.mapaccum("riccati_forward", N)
    stages = ca.MX.sym("stages", (dm + n) ** 2, N)
    Fs = ca.MX.sym("F", n * (dm + n), N)
    Axs, Bus = ca.MX.sym("Ax", n * n, N), ca.MX.sym("Bu", n * dm, N)
    terminal = ca.MX.sym("terminal", n * rows)            # Pi_N = E^T, column-major
    weight = ca.MX.sym("weight", n * n)                   # P_N, column-major
    linears = [ca.MX.sym("linear", dm, N)] if affine else []   # g_k, last stage first
    Pi_N = ca.reshape(terminal, n, rows)
    S_N = ca.horzcat(ca.reshape(weight, n, n), Pi_N, ca.MX(n, c - rows))
    _, gains_rev, piv = backward(S_N, stages, Fs, *linears)
    gains_all = gains_rev[:, list(range(N - 1, -1, -1))]    # stage k in column k
    xi_all, K_all, X_all = forward(ca.MX(n, c), gains_all, Axs, Bus)
    xi_N = xi_all[:, (N - 1) * c:]                       # the accumulator after the last step
    return ArrayFunction(ca.Function("riccati", [stages, Fs, Axs, Bus, terminal, weight]
                                     + linears,
                                     [K_all, X_all, ca.vec(xi_N.T), ca.mmin(piv)]))


def _cholesky(H):
    """H = L L^T for a small symbolic H, and the smallest pivot (the squared diagonal of L)."""
    k = H.shape[0]
    L = ca.SX(k, k)
    pivots = []
    for j in range(k):
        d = H[j, j] - sum(L[j, i] ** 2 for i in range(j)) if j else H[j, j]
        pivots.append(d)
        root = ca.sqrt(ca.fmax(d, 1e-300))
        L[j, j] = root
        for r in range(j + 1, k):
            v = H[r, j] - sum(L[r, i] * L[j, i] for i in range(j)) if j else H[r, j]
            L[r, j] = v / root
    return L, ca.mmin(ca.vertcat(*pivots))


def _forward_substitute(L, B):
    """L^-1 B for a lower-triangular symbolic L."""
    rows = []
    for i in range(L.shape[0]):
        r = B[i, :]
        for j in range(i):
            r = r - L[i, j] * rows[j]
        rows.append(r / L[i, i])
    return ca.vertcat(*rows)


def _back_substitute(L, B):
    """L^-T B for a lower-triangular symbolic L."""
    k = L.shape[0]
    rows = [None] * k
    for i in range(k - 1, -1, -1):
        r = B[i, :]
        for j in range(i + 1, k):
            r = r - L[j, i] * rows[j]
        rows[i] = r / L[i, i]
    return ca.vertcat(*rows)


SPREAD = 1e-12
"""A stage Hessian H_k whose smallest Cholesky pivot is at most SPREAD times its largest
diagonal entry counts as not positive definite (the recursion's gains would be
inaccurate): the caller falls back to the general sparse KKT solve."""
