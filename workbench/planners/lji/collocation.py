"""Collocated end-point map and its linearisation on a grid of N intervals.

On interval k (length h = T/N, local time tau in [0, 1]) the state is the polynomial
of degree d through x_k = X_{k,0} and the stage states X_{k,1..d} at the collocation
nodes tau_1..tau_d (Gauss-Legendre or Radau), and the control is the polynomial of
degree d - 1 through its node values u_{k,1..d}.  The collocation equations

    sum_r C[r, j] X_{k,r} = h (f(X_{k,j}) + G(X_{k,j}) u_{k,j}),   j = 1..d,
    x_{k+1} = sum_r D[r] X_{k,r},

define the discrete end-point map U -> x_N (eq. (4)).  Its exact derivative (the
discrete counterpart of (6)-(8)) follows from the implicit-function theorem on each
interval, so one iteration costs O(N): nothing of size N x N is ever formed.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...dynamics import controls
from ...dynamics.arrays import ArrayFunction
from ...models import ControlAffineSystem


@dataclass(frozen=True)
class Scheme:
    """Collocation coefficients on [0, 1] for ``degree`` nodes of family ``nodes``.

    Attributes
    ----------
    tau : ndarray, shape (d,)          collocation nodes
    C : ndarray, shape (d + 1, d)      C[r, j] = l_r'(tau_j), l_r Lagrange basis on (0, tau_1..tau_d)
    D : ndarray, shape (d + 1,)        D[r] = l_r(1)
    weights : ndarray, shape (d,)      quadrature weights of the nodes, sum = 1
    to_monomial : ndarray, shape (d, d) node values of a degree d-1 polynomial -> monomial coefficients
    order : int                        classical order of the scheme (2d Gauss, 2d-1 Radau)
    """
    degree: int
    nodes: str
    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    weights: np.ndarray
    to_monomial: np.ndarray
    order: int


def scheme(degree: int, nodes: str = "legendre") -> Scheme:
    tau = np.array(ca.collocation_points(degree, nodes))
    C, D, weights = (np.array(a) for a in ca.collocation_coeff(list(tau)))
    d = degree
    V = tau[:, None] ** np.arange(d)[None, :]
    order = 2 * d if nodes == "legendre" else 2 * d - 1
    return Scheme(d, nodes, tau, C, D.ravel(), weights.ravel(), np.linalg.inv(V), order)


class CollocatedSystem:
    """The collocated end-point map of a model on a uniform grid."""

    def __init__(self, model: ControlAffineSystem, T: float, N: int, sch: Scheme,
                 control_weights=None):
        self.model, self.T, self.N, self.scheme = model, float(T), int(N), sch
        self.r = np.ones(model.m) if control_weights is None else np.asarray(control_weights,
                                                                              float)
        """r: the energy int u^T R u dt, R = diag(r), of the energy metric."""
        self.h = self.T / self.N
        self.grid = np.linspace(0.0, self.T, self.N + 1)
        self.node_times = (self.grid[:-1, None] + self.h * sch.tau[None, :])   # (N, d)
        n, m, d = model.n, model.m, sch.degree
        x = ca.SX.sym("x", n)
        U = ca.SX.sym("U", m * d)
        Z = ca.SX.sym("Z", n * d)
        X = [x] + [Z[j * n:(j + 1) * n] for j in range(d)]
        res = []
        A_nodes, B_nodes = [], []
        for j in range(d):
            xp = sum(sch.C[r, j] * X[r] for r in range(d + 1))
            uj = U[j * m:(j + 1) * m]
            res.append(xp - self.h * model.dynamics(X[j + 1], uj))
            A, B = model.linearization(X[j + 1], uj)
            A_nodes.append(ca.vec(A))
            B_nodes.append(ca.vec(B))
        R = ca.vertcat(*res)
        x_next = sum(sch.D[r] * X[r] for r in range(d + 1))
        residual = ca.Function("residual", [Z, ca.vertcat(x, U)], [R])
        solver = ca.rootfinder("collocation", "fast_newton", residual,
                               {"abstol": 1e-14, "abstolStep": 1e-16, "max_iter": 20,
                                "error_on_fail": False})
        xs, Us = ca.MX.sym("x", n), ca.MX.sym("U", m * d)
        Zs = solver(ca.repmat(xs, d, 1), ca.vertcat(xs, Us))
        x_next_fn = ca.Function("x_next", [x, Z], [x_next])
        step = ca.Function("interval", [xs, Us], [x_next_fn(xs, Zs), Zs], ["x", "U"], ["x_next", "Z"])
        self._simulate = ArrayFunction(step.mapaccum("collocated", self.N))
        lin = ca.Function("linearisation", [x, U, Z],
                          [ca.jacobian(R, Z), ca.jacobian(R, ca.vertcat(x, U)),
                           ca.horzcat(*A_nodes), ca.horzcat(*B_nodes)])
        self._linearise = ArrayFunction(lin.map(self.N))
        self._residual = (R, x, U, Z)            # for the Hessian, built when first asked
        self._second = None

    # -- controls on the grid ---------------------------------------------------
    def node_values(self, control: controls.Control) -> np.ndarray:
        """The control's values at the collocation nodes, shape (N, d, m)."""
        t = self.node_times.ravel()
        return control(t).reshape(self.N, self.scheme.degree, self.model.m)

    def control(self, U: np.ndarray) -> controls.Control:
        """The piecewise polynomial of degree d-1 through node values U, shape (N, d, m)."""
        coeffs = np.einsum("rj,kjm->krm", self.scheme.to_monomial, U)
        return controls.piecewise_polynomial(self.grid, coeffs)

    def energy(self, U: np.ndarray) -> float:
        """int u^T R u dt (R = diag(r), default I), exact for the degree d-1 control by the
        node quadrature (degree >= 2d-2)."""
        return float(self.h * np.einsum("j,m,kjm->", self.scheme.weights, self.r, U ** 2))

    def metric_weights(self) -> np.ndarray:
        """The diagonal of the energy metric over the flat node values (order interval,
        node, control): h w_j r_c, so that energy(U) = sum of these times U^2."""
        return np.tile(np.outer(self.h * self.scheme.weights, self.r).ravel(), self.N)

    def inner(self, a: np.ndarray, b: np.ndarray) -> float:
        """<a, b> in the energy metric: the node quadrature of int a^T R b dt."""
        return float(self.h * np.einsum("j,m,kjm,kjm->", self.scheme.weights, self.r, a, b))

    # -- the map and its derivative --------------------------------------------
    def simulate(self, q0, U: np.ndarray):
        """States x_0..x_N, shape (N+1, n), and stage states Z, shape (N, d, n)."""
        n, d = self.model.n, self.scheme.degree
        xs, Z = self._simulate(q0, U.reshape(self.N, -1).T)
        x = np.vstack([np.asarray(q0, float)[None, :], np.array(xs).T])
        return x, np.array(Z).T.reshape(self.N, d, n)

    def linearise(self, x: np.ndarray, Z: np.ndarray, U: np.ndarray) -> dict:
        """Per-interval sensitivities of the collocation equations.

        Returns arrays over k = 0..N-1:
        ``Ax`` (N, n, n) = dx_{k+1}/dx_k;  ``Bu`` (N, n, d m) = dx_{k+1}/dU_k;
        ``Zx`` (N, d, n, n), ``Zu`` (N, d, n, d m): stage-state sensitivities;
        ``A`` (N, d, n, n), ``B`` (N, d, n, m): the matrices (7) at the nodes.
        """
        N, n, m, d = self.N, self.model.n, self.model.m, self.scheme.degree
        JZ, Jp, A, B = self._linearise(x[:-1].T, U.reshape(N, -1).T, Z.reshape(N, -1).T)
        # Mapped outputs are concatenated horizontally: column block k is interval k.
        JZ = np.array(JZ).reshape(n * d, N, n * d).transpose(1, 0, 2)
        Jp = np.array(Jp).reshape(n * d, N, n + m * d).transpose(1, 0, 2)
        dZ = -np.linalg.solve(JZ, Jp)                           # (N, n d, n + d m)
        dZ = dZ.reshape(N, d, n, n + m * d)
        Dx = self.scheme.D
        dx_next = np.einsum("j,kjab->kab", Dx[1:], dZ)
        dx_next[:, :, :n] += Dx[0] * np.eye(n)
        # Each node's matrix arrives as a column-major vec: unstack, then transpose.
        A = np.array(A).reshape(n * n, N, d).transpose(1, 2, 0).reshape(N, d, n, n)
        B = np.array(B).reshape(n * m, N, d).transpose(1, 2, 0).reshape(N, d, m, n)
        A, B = np.swapaxes(A, -1, -2), np.swapaxes(B, -1, -2)
        return {"Ax": dx_next[:, :, :n], "Bu": dx_next[:, :, n:], "Zx": dZ[..., :n],
                "Zu": dZ[..., n:], "A": A, "B": B, "JZ": JZ, "_at": (x, Z, U)}

    def jacobian_rows(self, lin: dict) -> np.ndarray:
        """The discrete Jacobian dx_N/dU, shape (n, N, d m): Phi(N, k+1) Bu_k, built backwards
        once per linearisation (kept in ``lin``)."""
        if "_jacobian" in lin:
            return lin["_jacobian"]
        N, n = self.N, self.model.n
        J = np.empty((n, N, lin["Bu"].shape[2]))
        P = np.eye(n)
        for k in range(N - 1, -1, -1):
            J[:, k] = P @ lin["Bu"][k]
            P = P @ lin["Ax"][k]
        lin["_jacobian"] = J
        return J

    def prepare_curvature(self) -> None:
        """Build the collocation equations' second derivatives (for :meth:`stage_curvature`)
        now, once per grid."""
        if self._second is None:
            R, x, U, Z = self._residual
            nu = ca.SX.sym("nu", R.numel())
            self._second = ArrayFunction(ca.Function(
                "residual_hessian", [x, U, Z, nu],
                [ca.hessian(ca.dot(nu, R), ca.vertcat(x, U, Z))[0]]).map(self.N))

    def stage_curvature(self, lin: dict, mu: np.ndarray) -> np.ndarray:
        """The second derivatives L_k of mu_{k+1}^T x_{k+1} over p_k = (x_k, U_k), shape
        (N, n + d m, n + d m), mu_{k+1} the adjoint of mu^T x_N (the stage Hessians of the
        Lagrangian of the collocated end-point map (4) in the direction mu: its second
        derivative over U is sum_k M_k^T L_k M_k, M_k = dp_k/dU, the second-order adjoint
        method).

        Interval k maps p_k to x_{k+1} = D_0 x_k + sum_j D_j Z_j with the stage states
        Z(p_k) defined by the collocation equations R(Z, p) = 0.  With the adjoint
        mu_N = mu, mu_k = (dx_{k+1}/dx_k)^T mu_{k+1}, L_k = T_k^T grad^2_(p, Z) (nu_k^T R) T_k,
        T_k = [I; dZ/dp] and nu_k = -R_Z^-T c_k, c_k = (D_j mu_{k+1})_j: the implicit
        function's second derivative (x_{k+1} is linear in (x_k, Z))."""
        N, n, m, d = self.N, self.model.n, self.model.m, self.scheme.degree
        p, nz = n + d * m, n * d
        self.prepare_curvature()
        xs, Zs, Us = lin["_at"]
        adjoint = np.empty((N + 1, n))
        adjoint[N] = mu
        for k in range(N - 1, -1, -1):
            adjoint[k] = lin["Ax"][k].T @ adjoint[k + 1]
        c = self.scheme.D[1:, None] * adjoint[1:, None, :]                  # (N, d, n)
        nu = -np.linalg.solve(np.swapaxes(lin["JZ"], 1, 2), c.reshape(N, nz, 1))[..., 0]
        full = np.array(self._second(xs[:-1].T, Us.reshape(N, -1).T, Zs.reshape(N, -1).T,
                                     nu.T)).reshape(p + nz, N, p + nz).transpose(1, 0, 2)
        dZ = np.concatenate([lin["Zx"], lin["Zu"]], axis=-1).reshape(N, nz, p)
        T = np.concatenate([np.broadcast_to(np.eye(p), (N, p, p)), dZ], axis=1)
        L = np.swapaxes(T, 1, 2) @ full @ T
        return 0.5 * (L + np.swapaxes(L, 1, 2))
