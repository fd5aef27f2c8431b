"""The LJI step under constraints: the minimum-norm control variation that meets the
linearised end point *and* the linearised constraints (an active-set projection of the
Jacobian inverse, solved as a quadratic programme).

On the collocation grid of :mod:`workbench.planners.lji.collocation`, a step dU solves

    min  1/2 dU^T W dU
    s.t. J dU = -gamma e                                   (the homotopy (18))
         g_i(U) + dg_i/dU dU >= delta - relax v_i           (every constraint near activity)

W the node quadrature of int |v|^2 dt (with no constraint near, the step is the
Moore-Penrose inverse's), J the discrete Jacobian (8), v_i the present shortfall of g_i
below the margin delta, relax = 1 - gamma (the step removes the fraction gamma of every
violation as of the error).  The rows: state and path constraints at the collocation nodes
and the interval ends, their derivatives through the forward sensitivities of the
collocated states; control bounds on the Bernstein coefficients of each interval's
polynomial (:func:`~workbench.dynamics.controls.bernstein_matrix`), which bound the whole
polynomial, not only its values at the check points.  Only rows a trust-region step can
reach enter, and those lazily: the programme is solved with the local minima in time of
each constraint's slack (and the rows already short), then again with every left-out row
its step violates, until none is (row generation: the same step as with all rows, with a
few dozen rows where there are hundreds; src_constrained's LJI 1.75 times faster).

The step length: where the linearised constraints admit no step of the gamma asked for,
:meth:`ConstrainedStep.largest_gamma` finds the largest they admit, gamma*, by one linear
programme in (dU, gamma) (the relaxed rows are linear in gamma, the admitted lengths the
interval [0, gamma*]), so with ``step_length: largest`` the homotopy steps at nearly
gamma* instead of halving through the programmes above it (on src_constrained, halving,
250 of the 464 programmes had no solution, 30 of the solve's 56 s).

Solved by DAQP (a dual active-set method, through CasADi's conic interface; on one of these
programmes qpOASES took 26 s and OSQP 12 s against DAQP's 0.2 s; ProxQP and PIQP are faster
on feasible programmes but slow to give up on infeasible ones, which the homotopy meets
when it shortens its step: PIQP made src_constrained's LJI 6 times slower, and once called
a feasible programme infeasible).  The energy steps' programmes are solved first with the
bounds the last one ended on held (:meth:`ConstrainedStep._solve_bounded`: the same
solution, in a programme of the free unknowns; src_constrained's lji_energy 3 times
faster).  The driver's dense re-simulation decides whether the
margin was enough between the check points.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import NamedTuple

import casadi as ca
import numpy as np

from ...dynamics.arrays import ArrayFunction
from ...dynamics.controls import bernstein_matrix
from .collocation import CollocatedSystem


class ConstrainedStep:
    """Builds and solves the step's quadratic programme on one grid."""

    def __init__(self, cs: CollocatedSystem, constraints, model, margin: float):
        self.cs, self.model, self.margin = cs, model, margin
        n, m, d, N = model.n, model.m, cs.scheme.degree, cs.N
        q = ca.SX.sym("q", n)
        gq = constraints.state_g(model, q)
        self.n_state = gq.numel()
        self.state_g = ca.Function("gq", [q], [gq, ca.jacobian(gq, q)]) if gq.numel() else None
        self._state_maps, self._solvers = {}, OrderedDict()
        self._needed = None            # the rows the last programme ended with
        self._at_bound = None          # its bounds on z held: -1 lower, +1 upper, 0 neither
        u = ca.SX.sym("u", m)
        gu = constraints.control_g(model, u)
        self.n_control = gu.numel()
        # control bounds are linear in u: rows C u + c >= 0
        self.Cu = np.array(ca.Function("C", [u], [ca.jacobian(gu, u)])(np.zeros(m))) \
            if gu.numel() else np.zeros((0, m))
        self.cu = np.array(ca.Function("c", [u], [gu])(np.zeros(m))).ravel() \
            if gu.numel() else np.zeros(0)
        # node values -> Bernstein coefficients of the interval's polynomial (degree d - 1):
        # bounds on them bound the polynomial on the whole interval
        self.basis = bernstein_matrix(d - 1) @ cs.scheme.to_monomial          # (d, d)
        self.nu = N * d * m
        self.w = cs.metric_weights()                                          # W, per node value
        # With control bounds, the programme's unknowns are the Bernstein coefficients z of
        # dU (z_k = basis dU_k per control): the bounds, rows +-u_i + c >= 0, are then
        # simple bounds on z, which DAQP keeps out of its constraint matrix.  Without, they
        # are the node values dU themselves, in which H = W is diagonal: DAQP factorises a
        # diagonal H at the cost of its diagonal (N = 200: 15 ms, the (d, d) blocks 313 ms)
        self.box = self.n_control and all(np.count_nonzero(r) == 1 and abs(r).max() == 1
                                          for r in self.Cu)
        self._T_inv = np.linalg.inv(self.basis) if self.box else np.eye(d)   # dU_k = T_inv z_k
        block = self._T_inv.T @ np.diag(cs.h * cs.scheme.weights) @ self._T_inv   # (d, d)
        # H = T_inv^T W T_inv: one (d, d) block per interval and control
        k, c, p, q = np.meshgrid(np.arange(N), np.arange(m), np.arange(d), np.arange(d),
                                 indexing="ij")
        rows_, cols_ = ((k * d + p) * m + c).ravel(), ((k * d + q) * m + c).ravel()
        values = block[None, None] * cs.r[None, :, None, None]      # r_c: R = diag(r)
        self.H = ca.DM(ca.Sparsity.triplet(self.nu, self.nu, rows_.tolist(), cols_.tolist()),
                       np.broadcast_to(values, k.shape).ravel()[np.lexsort((rows_, cols_))])
        self._block = block
        # which of z each control row bounds (+1: from below, -1: from above)
        rows = np.zeros((N, d, self.n_control), dtype=int)
        side = np.zeros_like(rows)
        if self.box:
            for r, c in enumerate(self.Cu):
                i = int(np.flatnonzero(c)[0])
                rows[:, :, r] = (np.arange(N)[:, None] * d + np.arange(d)[None, :]) * m + i
                side[:, :, r] = int(np.sign(c[i]))
        self._z_of_row, self._side_of_row = rows.ravel(), side.ravel()

    # -- the constraints at the check points --------------------------------------------
    @staticmethod
    def _points(x, Z) -> np.ndarray:
        """The check points: x_k, then the stage states of interval k, ..., then x_N."""
        N, d, n = Z.shape
        return np.vstack([np.hstack([x[:-1, None, :], Z]).reshape(N * (d + 1), n), x[-1:]])

    def _state_g(self, P):
        if len(P) not in self._state_maps:            # the check points' count, per grid
            self._state_maps[len(P)] = ArrayFunction(self.state_g.map(len(P)))
        g, dg = self._state_maps[len(P)](P.T)
        return g.T, dg                                           # (P, ng), (ng, P n)

    def values(self, U, x, Z) -> np.ndarray:
        """Every constraint g >= 0 at the check points (state, then control)."""
        gs = self._state_g(self._points(x, Z))[0].ravel() if self.state_g is not None \
            else np.zeros(0)
        return np.concatenate([gs, self._control_g(U)])

    def rows(self, U, x, Z, lin):
        """g and dg/dU of every constraint at the check points: the state constraints'
        through the forward sensitivities of the collocated states."""
        gc, Gc = self._control_g(U), self._control_rows()
        if self.state_g is None:
            return gc, Gc
        N, d, n = self.cs.N, self.cs.scheme.degree, self.model.n
        dm = d * self.model.m
        S = np.zeros((n, self.nu))                      # dx_k / dU
        sens = []
        for k in range(N):
            cols = slice(k * dm, (k + 1) * dm)
            sens.append(S.copy())
            for j in range(d):
                Sj = lin["Zx"][k, j] @ S
                Sj[:, cols] += lin["Zu"][k, j]
                sens.append(Sj)
            S_next = lin["Ax"][k] @ S
            S_next[:, cols] += lin["Bu"][k]
            S = S_next
        sens.append(S)
        P = self._points(x, Z)
        g, dg = self._state_g(P)
        dg = dg.reshape(self.n_state, len(P), n).transpose(1, 0, 2)          # (P, ng, n)
        Gs = np.einsum("pgn,pnu->pgu", dg, np.array(sens)).reshape(-1, self.nu)
        return np.concatenate([g.ravel(), gc]), np.vstack([Gs, Gc])

    def _control_g(self, U) -> np.ndarray:
        """The control bounds on the Bernstein coefficients of every interval."""
        if not self.n_control:
            return np.zeros(0)
        values = np.einsum("pj,kjm->kpm", self.basis, U)          # (N, d, m)
        return (np.einsum("gm,kpm->kpg", self.Cu, values) + self.cu).ravel()

    def _control_rows(self) -> np.ndarray:
        """d(control bounds)/dU: constant, block diagonal over the intervals."""
        N, d, m = self.cs.N, self.cs.scheme.degree, self.model.m
        P = self.basis.shape[0]
        rows = np.zeros((N, P, self.n_control, N, d, m))
        for k in range(N):
            rows[k, :, :, k] = np.einsum("gm,pj->pgjm", self.Cu, self.basis)
        return rows.reshape(N * P * self.n_control, self.nu)

    # -- the programme ----------------------------------------------------------------
    def __call__(self, g, G, J, e, gamma: float, radius: float, U=None) -> "Step":
        """The variation dU (flat), whether the programme was solved, the number of
        constraint rows in it and the multipliers of the end-point rows.  The rows (g, G
        from :meth:`rows`) are relaxed to (1 - gamma) times their present shortfall below
        the margin; only those a step of energy norm ``radius`` could make active enter,
        g_i - floor_i <= |dg_i/dU|_(W^-1) radius (the others cannot be reached within the
        trust region; leaving them out keeps the programme small).

        With ``U`` given, the objective is the energy after the step, 1/2 |U + dU|_W^2,
        instead of the step's: a step of sequential quadratic programming for minimum
        energy under the linearised end point and constraints (the LJI's energy variant
        under constraints)."""
        rows, lbx, ubx, shortfall, keep = self._layout(g, G, gamma, radius, False)
        linear = np.zeros(self.nu) if U is None else \
            self._to_z((self.w * np.ravel(U))[None])[0]
        n = len(e)

        def solve(chosen):
            A = self._to_z(np.vstack([J.reshape(n, -1), G[chosen]]))
            floor = self.margin - (1.0 - gamma) * shortfall[chosen]
            lba = np.concatenate([-gamma * e, floor - g[chosen]])
            uba = np.concatenate([-gamma * e, np.full(len(floor), np.inf)])
            z, lam, solved = self._solve_bounded(linear, A, lba, uba, lbx, ubx,
                                                 hold=U is not None)
            return z, gamma, solved, lam[:n]

        dU, solved, lam = self._generate(solve, g, G, rows, shortfall, gamma)
        return Step(dU, solved, int(keep.sum()), lam)

    def _solve_bounded(self, linear, A, lba, uba, lbx, ubx, hold: bool):
        """The step's programme, min 1/2 z^T H z + linear^T z subject to lba <= A z <= uba
        and lbx <= z <= ubx, by DAQP.  With ``hold`` (the energy steps, whose solutions
        change little from one to the next), first with the bounds the last programme ended
        on held fixed: a programme in the other unknowns only (where the controls saturate,
        as in minimum-energy plans under actuator limits, half of them or more; DAQP's work
        grows with the cube of its unknowns and with the active set it builds), then with
        every held bound whose multiplier has the wrong sign released, until none has: the
        KKT conditions of the whole programme then hold, and, H being positive definite,
        its solution is the unique one.  Each round releases a held bound or ends, so at
        most (held bounds + 2) programmes are solved.  Where the programme with held bounds
        has no solution, the whole one is solved.  Only finite bounds of a proper interval
        (lbx <= ubx) are held.  (The homotopy's steps, whose step lengths and active bounds
        change from one programme to the next, solve the whole one.)  Returns z, the rows'
        multipliers and whether it was solved; keeps the bounds the solution ends on."""
        held = np.zeros(self.nu, dtype=int) if self._at_bound is None or not hold else \
            self._at_bound.copy()
        held[((held < 0) & ~np.isfinite(lbx)) | ((held > 0) & ~np.isfinite(ubx))
             | (lbx > ubx)] = 0
        while True:
            free = held == 0
            if free.all() or not free.any():
                qp = self._solver("daqp", len(A))
                sol = qp.named(h=self.H.nonzeros(), g=linear, a=A, lba=lba, uba=uba,
                               lbx=lbx, ubx=ubx)
                z, lam, bound = sol["x"].ravel(), sol["lam_a"].ravel(), sol["lam_x"].ravel()
                solved = bool(qp.stats().get("success", False))
                self._at_bound = np.sign(bound).astype(int)
                return z, lam, solved
            fixed = np.where(held < 0, lbx, np.where(held > 0, ubx, 0.0))
            qp = self._solver("daqp", len(A), int(free.sum()))
            shift = A @ fixed
            sol = qp.named(h=self._hessian_part(free).ravel(order="F"),
                           g=(linear + self._times_H(fixed))[free], a=A[:, free],
                           lba=lba - shift, uba=uba - shift, lbx=lbx[free], ubx=ubx[free])
            if not qp.stats().get("success", False) or not np.all(np.isfinite(sol["x"])):
                held[:] = 0
                continue
            z = fixed.copy()
            z[free] = sol["x"].ravel()
            lam = sol["lam_a"].ravel()
            # the held bounds' multipliers: H z + linear + A^T lam + lam_x = 0
            terms = (self._times_H(z), linear, A.T @ lam)
            bound = -sum(terms)
            bound[free] = sol["lam_x"].ravel()
            tol = RELEASE_TOLERANCE * max(max(np.abs(t).max() for t in terms), 1e-300)
            wrong = ((held < 0) & (bound > tol)) | ((held > 0) & (bound < -tol))
            if not wrong.any():
                self._at_bound = np.where(free, np.sign(bound).astype(int), held)
                return z, lam, True
            held[wrong] = 0

    def _times_H(self, z: np.ndarray) -> np.ndarray:
        """H z, H block diagonal: one (d, d) block per interval and control, times r_c."""
        N, m = self.cs.N, self.model.m
        Z = z.reshape(N, -1, m)
        return (np.einsum("pq,kqc->kpc", self._block, Z) * self.cs.r).ravel()

    def _hessian_part(self, free: np.ndarray) -> np.ndarray:
        """H's rows and columns of the unknowns ``free`` (a mask), dense."""
        d, m = self.cs.scheme.degree, self.model.m
        f = np.flatnonzero(free)
        k, p, c = f // (d * m), (f // m) % d, f % m
        same = (k[:, None] == k[None, :]) & (c[:, None] == c[None, :])
        return np.where(same, self._block[p[:, None], p[None, :]] * self.cs.r[c][:, None], 0.0)

    def largest_gamma(self, g, G, J, e, gamma: float, radius: float) -> float:
        """The largest step length gamma' <= gamma for which the programme of
        :meth:`__call__` has a solution: a linear programme in (dU, gamma'),

            max gamma'  s.t.  J dU + gamma' e = 0,  G dU - gamma' v >= margin - v - g,
                              0 <= gamma' <= gamma,

        v the rows' shortfall below the margin (the relaxed rows are linear in gamma'),
        over the same rows, generated the same way.  The feasible step lengths are the
        interval [0, gamma*] (dU = 0 meets gamma' = 0, and the set is convex), so the
        homotopy can take gamma* at once where halving would try every power of two above
        it (solved by HiGHS's simplex: a vertex, exact; NaN if it fails)."""
        rows, lbx, ubx, shortfall, _ = self._layout(g, G, gamma, radius, True)
        lbx, ubx = np.append(lbx, 0.0), np.append(ubx, gamma)
        n, objective = len(e), np.append(np.zeros(self.nu), -1.0)

        def solve(chosen):
            A = np.hstack([self._to_z(np.vstack([J.reshape(n, -1), G[chosen]])),
                           np.concatenate([e, -shortfall[chosen]])[:, None]])
            lba = np.concatenate([np.zeros(n), (self.margin - shortfall - g)[chosen]])
            uba = np.concatenate([np.zeros(n), np.full(int(chosen.sum()), np.inf)])
            lp = self._solver("highs", len(A))
            x = lp.named(g=objective, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)["x"].ravel()
            return x[:-1], float(x[-1]), bool(lp.stats().get("success", False)), None

        _, solved, length = self._generate(solve, g, G, rows, shortfall, gamma, length=True)
        return min(max(length, 0.0), gamma) if solved else float("nan")

    def _solver(self, name: str, rows: int, free: int | None = None) -> ArrayFunction:
        """DAQP for the step's programme (unknowns z, or ``free`` of them with a dense
        Hessian), HiGHS for the step length's (z and gamma), one per size, called through
        numpy buffers (:class:`ArrayFunction`); the SOLVERS most recently used are kept
        (each holds a dense rows x unknowns buffer)."""
        key = (name, rows, free)
        if key not in self._solvers:
            nz = self.nu + (name == "highs") if free is None else free
            if free is not None:
                h = ca.Sparsity.dense(nz, nz)
            else:
                h = self.H.sparsity() if name == "daqp" else ca.Sparsity(nz, nz)
            options = {"error_on_fail": False}
            if name == "highs":
                options["highs"] = {"output_flag": False}
            self._solvers[key] = ArrayFunction(ca.conic(
                name, name, {"h": h, "a": ca.Sparsity.dense(rows, nz)}, options))
            while len(self._solvers) > SOLVERS:
                self._solvers.popitem(last=False)
        self._solvers.move_to_end(key)
        return self._solvers[key]

    def _layout(self, g, G, gamma, radius, variable):
        """The rows that enter (``keep``: within reach of the trust region, at the highest
        floor the step length allows) and the control rows as bounds on z; with a
        ``variable`` step length, a control row whose floor moves with it (a shortfall)
        stays a row."""
        shortfall = np.maximum(0.0, self.margin - g)
        floor = self.margin - (1.0 - gamma) * shortfall
        reach = np.sqrt(np.einsum("ru,u,ru->r", G, 1.0 / self.w, G)) * radius
        keep = g - floor <= reach
        lbx, ubx = np.full(self.nu, -np.inf), np.full(self.nu, np.inf)
        general = np.ones(len(g), dtype=bool)
        if self.box:             # the control rows as bounds on z (the last rows of g, G)
            control = slice(len(g) - len(self._z_of_row), len(g))
            general[control] = variable & (shortfall[control] > 0)
            bound = (floor - g)[control]
            z, side, kept = self._z_of_row, self._side_of_row, keep[control] & ~general[control]
            lo, hi = kept & (side > 0), kept & (side < 0)
            np.maximum.at(lbx, z[lo], bound[lo])
            np.minimum.at(ubx, z[hi], -bound[hi])
        return keep & general, lbx, ubx, shortfall, keep

    def _generate(self, solve, g, G, rows, shortfall, gamma, length=False):
        """Row generation: the local minima in time of each state constraint's slack first,
        with the rows the last programme needed (the halved steps of one linearisation, and
        the next steps, meet the same), then every row the solution's linearisation
        violates, until none does; the programme's solution is then that of all the rows
        (the others hold at it).  Returns dU, whether solved, and the multipliers (or the
        step length, with ``length``)."""
        chosen = rows & self._first_rows(g - (self.margin - (1.0 - gamma) * shortfall))
        if self._needed is not None and len(self._needed) == len(rows):
            chosen |= rows & self._needed
        for _ in range(MAX_ROUNDS):
            z, gamma_now, solved, lam = solve(chosen)
            dU = np.einsum("jp,kpc->kjc", self._T_inv,
                           z.reshape(self.cs.N, -1, self.model.m)).ravel()
            rest = rows & ~chosen
            floor = self.margin - (1.0 - gamma_now) * shortfall[rest]
            slack = G[rest] @ dU + g[rest] - floor
            broken = slack < -ROW_TOLERANCE * (1.0 + np.abs(floor))
            if not solved or not broken.any():
                break
            chosen[np.flatnonzero(rest)[broken]] = True
        self._needed = chosen
        return dU, solved, (gamma_now if length else lam)

    def _first_rows(self, slack: np.ndarray) -> np.ndarray:
        """The rows a step's programme starts from: of each state constraint, the check
        points where its slack g - floor is a local minimum in time or negative; every
        other row (control bounds that are no simple bounds)."""
        first = np.ones(len(slack), dtype=bool)
        if self.state_g is None:
            return first
        P = self.cs.N * (self.cs.scheme.degree + 1) + 1           # the check points
        s = slack[:P * self.n_state].reshape(P, self.n_state)
        before = np.vstack([np.full((1, s.shape[1]), np.inf), s[:-1]])
        after = np.vstack([s[1:], np.full((1, s.shape[1]), np.inf)])
        first[:s.size] = ((s <= before) & (s <= after) | (s <= 0)).ravel()
        return first

    def _to_z(self, A: np.ndarray) -> np.ndarray:
        """Rows A over dU as rows over z: A T_inv, interval by interval (A itself where the
        unknowns are the node values)."""
        if not self.box:
            return A
        N, m = self.cs.N, self.model.m
        return np.einsum("rkjc,jp->rkpc", A.reshape(len(A), N, -1, m),
                         self._T_inv).reshape(len(A), -1)

    def violation(self, U, x, Z) -> float:
        """The largest shortfall of any constraint at the check points below half the
        margin (the steps aim at the margin; half of it counts as met)."""
        g = self.values(U, x, Z)
        return float(max(0.0, 0.5 * self.margin - g.min())) if g.size else 0.0


class Step(NamedTuple):
    """A step's programme solved: the variation, whether it was solved, its rows and the
    end-point multipliers."""
    dU: np.ndarray
    solved: bool
    rows: int
    multipliers: np.ndarray


RELEASE_TOLERANCE = 1e-9
"""A held bound is released when its multiplier has the wrong sign by more than this,
relative to the largest term of the stationarity condition (H z, the linear term, A^T lam)."""
SOLVERS = 16
"""Solvers (one per programme size) a step keeps built."""
MAX_ROUNDS = 50
"""Rounds of row generation in a step's programme (each adds the rows it violated)."""
ROW_TOLERANCE = 1e-9
"""A row left out is violated when the step's linearisation misses it by more than this
(relative to 1 + |floor|); the rows in the programme hold to DAQP's own feasibility
tolerance (its primal_tol, 1e-6), which is coarser."""

