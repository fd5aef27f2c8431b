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
steps reuse it.  H_k is positive definite where W_k is (P_k >= 0 by construction); where some
H_k is not, numerically (:data:`SPREAD`), the factorisation reports it (None) and the caller
falls back to the general sparse KKT solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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

    def multiplier(self, w: np.ndarray) -> np.ndarray:
        """nu with (E X_N - mu I) nu = w."""
        return np.linalg.solve(self.M - self.damping * np.eye(len(self.M)), w)

    def variation(self, w: np.ndarray):
        """V (N, dm) and xi_0..xi_{N-1} (N, n) of the minimiser for the variation w."""
        nu = self.multiplier(w)
        return self.K @ nu, self.X @ nu


def factor(W: np.ndarray, Ax: np.ndarray, Bu: np.ndarray, damping: float,
           E: np.ndarray | None = None) -> RiccatiFactor | None:
    """The Riccati recursion on the stage weights W (N, n + dm, n + dm) and the discrete
    variational equations Ax (N, n, n), Bu (N, n, dm); E (n_r, n) the residual's Jacobian
    (None: E = I).  None where some H_k is not positive definite.

    Each backward step is one product with F_k = [Bu_k, Ax_k]: F_k^T [P F_k, Pi] plus the
    stage weights (ordered [V; xi]) holds H_k, G_k, Ax^T P Ax, Bu^T Pi and Ax^T Pi at once."""
    N, n, _ = Ax.shape
    dm = Bu.shape[2]
    terminal = np.eye(n) if E is None else np.asarray(E, float).T          # Pi_N = E^T
    rows = terminal.shape[1]
    F = np.concatenate([Bu, Ax], axis=2)                                     # (N, n, dm + n)
    Ft = np.swapaxes(F, 1, 2)
    order = np.r_[n:n + dm, 0:n]
    stage = np.zeros((N, dm + n, dm + n + rows))
    stage[:, :, :dm + n] = W[:, order][:, :, order]                         # [V; xi] order
    gains = np.empty((N, dm, n + rows))                                     # [Kx_k, Kn_k]
    P_Pi = np.concatenate([np.zeros((n, n)), terminal], axis=1)             # [P, Pi]
    PF = np.empty((n, dm + n + rows))
    H = np.empty((N, dm, dm))
    for k in range(N - 1, -1, -1):
        PF[:, :dm + n] = P_Pi[:, :n] @ F[k]
        PF[:, dm + n:] = P_Pi[:, n:]
        T = Ft[k] @ PF + stage[k]
        H[k] = T[:dm, :dm]
        try:
            gains[k] = np.linalg.solve(H[k], T[:dm, dm:])
        except np.linalg.LinAlgError:
            return None
        P_Pi = T[dm:, dm:] - T[dm:, :dm] @ gains[k]
    eig = np.linalg.eigvalsh(0.5 * (H + np.swapaxes(H, 1, 2)))              # (N, dm), ascending
    if not np.all(np.isfinite(gains)) or np.any(eig[:, 0] <= SPREAD * eig[:, -1]):
        return None
    xi = np.zeros((n, rows))
    X, K = np.empty((N, n, rows)), np.empty((N, dm, rows))
    for k in range(N):
        X[k] = xi
        K[k] = -(gains[k, :, :n] @ xi + gains[k, :, n:])
        xi = Ax[k] @ xi + Bu[k] @ K[k]
    M = xi if E is None else np.asarray(E, float) @ xi
    return RiccatiFactor(K, X, M, damping)


SPREAD = 1e-12
"""A stage Hessian H_k whose smallest eigenvalue is at most SPREAD times its largest counts
as not positive definite (the recursion's gains would be inaccurate): the caller falls
back to the general sparse KKT solve."""
