"""The LJI step under constraints: the minimum-norm control variation that meets the
linearised end point *and* the linearised constraints (an active-set projection of the
Jacobian inverse, solved as a quadratic programme).

On the collocation grid of :mod:`workbench.collocation`, a step dU solves

    min  1/2 dU^T W dU
    s.t. J dU = -gamma e                                   (the homotopy (18))
         g_i(U) + dg_i/dU dU >= delta - relax v_i           (every constraint near activity)

W the node quadrature of int |v|^2 dt (with no constraint near, the step is the
Moore-Penrose inverse's), J the discrete Jacobian (8), v_i the present shortfall of g_i
below the margin delta, relax = 1 - gamma (the step removes the fraction gamma of every
violation as of the error).  The rows: state and path constraints at the collocation nodes
and the interval ends, their derivatives through the forward sensitivities of the
collocated states; control bounds at the interval ends (a control of degree <= 1 is
bounded on its interval where it is at both ends).  Only rows a trust-region step can
reach enter.  Solved by DAQP (a dual active-set method, through CasADi's conic interface;
qpOASES, OSQP and HiGHS were slower by 50x or failed on these programmes).  The driver's
dense re-simulation decides whether the margin was enough between the check points.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .collocation import CollocatedSystem

class ConstrainedStep:
    """Builds and solves the step's quadratic programme on one grid."""

    def __init__(self, cs: CollocatedSystem, constraints, model, margin: float):
        self.cs, self.cons, self.model, self.margin = cs, constraints, model, margin
        n, m, d, N = model.n, model.m, cs.scheme.degree, cs.N
        q = ca.SX.sym("q", n)
        gq = constraints.state_g(model, q)
        self.n_state = gq.numel()
        self.state_g = ca.Function("gq", [q], [gq, ca.jacobian(gq, q)]) if gq.numel() else None
        u = ca.SX.sym("u", m)
        gu = constraints.control_g(model, u)
        self.n_control = gu.numel()
        # control bounds are linear in u: rows C u + c >= 0
        self.Cu = np.array(ca.Function("C", [u], [ca.jacobian(gu, u)])(np.zeros(m))) \
            if gu.numel() else np.zeros((0, m))
        self.cu = np.array(ca.Function("c", [u], [gu])(np.zeros(m))).ravel() \
            if gu.numel() else np.zeros(0)
        # the node values' Lagrange basis at the interval ends: a control of degree <= 1
        # is bounded on the whole interval where it is bounded at both ends
        taus = np.array([0.0, 1.0])
        V = cs.scheme.to_monomial                        # node values -> monomial coeffs
        self.basis = np.array([[tau ** p for p in range(d)] for tau in taus]) @ V  # (P, d)
        self.nu = N * d * m
        self.weights = np.repeat(cs.h * cs.scheme.weights, m)   # per (j, i) of one interval
        self._solver = None

    # -- the rows ---------------------------------------------------------------------
    def state_rows(self, x, Z, lin):
        """g and dg/dU of the state constraints at the nodes and interval ends."""
        if self.state_g is None:
            return np.zeros(0), np.zeros((0, self.nu))
        N, d, n = self.cs.N, self.cs.scheme.degree, self.model.n
        dm = d * self.model.m
        S = np.zeros((n, self.nu))                      # dx_k / dU
        points, sens = [], []
        for k in range(N):
            cols = slice(k * dm, (k + 1) * dm)
            points.append(x[k])
            sens.append(S.copy())
            for j in range(d):
                Sj = lin["Zx"][k, j] @ S
                Sj[:, cols] += lin["Zu"][k, j]
                points.append(Z[k, j])
                sens.append(Sj)
            S_next = lin["Ax"][k] @ S
            S_next[:, cols] += lin["Bu"][k]
            S = S_next
        points.append(x[N])
        sens.append(S)
        P = np.array(points)
        g, dg = self.state_g.map(len(P))(P.T)
        g = np.array(g).T                                # (P, ng)
        dg = np.array(dg).reshape(self.n_state, len(P), n).transpose(1, 0, 2)  # (P, ng, n)
        rows = np.einsum("pgn,pnu->pgu", dg, np.array(sens))
        return g.ravel(), rows.reshape(-1, self.nu)

    def control_rows(self, U):
        """g and dg/dU of the control bounds at 2d + 1 points of every interval."""
        if not self.n_control:
            return np.zeros(0), np.zeros((0, self.nu))
        N, d, m = self.cs.N, self.cs.scheme.degree, self.model.m
        P = self.basis.shape[0]
        values = np.einsum("pj,kjm->kpm", self.basis, U)          # (N, P, m)
        g = np.einsum("gm,kpm->kpg", self.Cu, values) + self.cu   # (N, P, ng)
        rows = np.zeros((N, P, self.n_control, N, d, m))
        for k in range(N):
            rows[k, :, :, k] = np.einsum("gm,pj->pgjm", self.Cu, self.basis)
        return g.ravel(), rows.reshape(N * P * self.n_control, self.nu)

    # -- the programme ----------------------------------------------------------------
    def start(self, U, x, Z, lin) -> None:
        """Remember how far each constraint is violated at U (the bounds of the next step
        are relaxed by a fraction of it)."""
        gs, _ = self.state_rows(x, Z, lin)
        gc, _ = self.control_rows(U)
        self.v_state = np.maximum(0.0, self.margin - gs)
        self.v_control = np.maximum(0.0, self.margin - gc)

    def __call__(self, U, x, Z, lin, J, e, step: float, radius: float, relax: float = 0.0):
        """The variation dU (shape of U), whether the programme was solved, and the number of
        constraint rows in it: those a step of energy norm ``radius`` could make active,
        g_i - floor_i <= |dg_i/dU|_(W^-1) radius (the others cannot be reached within the
        trust region; leaving them out keeps the programme small)."""
        gs, Gs = self.state_rows(x, Z, lin)
        gc, Gc = self.control_rows(U)
        g, G = np.concatenate([gs, gc]), np.vstack([Gs, Gc])
        floor = self.margin - relax * np.concatenate([self.v_state, self.v_control])
        w = np.tile(self.weights, self.cs.N)
        reach = np.sqrt(np.einsum("ru,u,ru->r", G, 1.0 / w, G)) * radius
        keep = g - floor <= reach
        g, G, floor = g[keep], G[keep], floor[keep]
        n = self.model.n
        A = np.vstack([J.reshape(n, -1), G])
        lba = np.concatenate([-step * e, floor - g])
        uba = np.concatenate([-step * e, np.full(len(g), np.inf)])
        qp = ca.conic("step", "daqp", {"h": ca.Sparsity.dense(self.nu, self.nu),
                                       "a": ca.Sparsity.dense(*A.shape)},
                      {"error_on_fail": False})
        sol = qp(h=np.diag(w), g=np.zeros(self.nu), a=A, lba=lba, uba=uba)
        ok = bool(qp.stats().get("success", False))
        return np.array(sol["x"]).ravel().reshape(U.shape), ok, int(keep.sum())

    def violation(self, U, x, Z, lin) -> float:
        """The largest shortfall of any constraint at the check points below half the
        margin (the steps aim at the margin; half of it counts as met)."""
        gs, _ = self.state_rows(x, Z, lin) if self.state_g is not None else (np.zeros(0), None)
        gc, _ = self.control_rows(U)
        g = np.concatenate([gs, gc])
        return float(max(0.0, 0.5 * self.margin - g.min())) if g.size else 0.0
