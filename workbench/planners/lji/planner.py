"""Collocated Lagrangian-Jacobian-inverse homotopy (``solver: lji``), eqs. (10), (15)-(18).

The homotopy (18), du/dtheta = -gamma J#(u) (H(u) - qd), is followed by Euler steps
of length gamma * dtheta = ``step`` (1: a Newton-like step) on the collocated
end-point map of :mod:`workbench.planners.lji.collocation`, with J# a Lagrangian Jacobian inverse
from :mod:`workbench.planners.lji.inverses`.  The error then decays as e <- (1 - step) e up to
second-order terms, the discrete picture of (11).

The end-point error e is the goal's residual r(q(T)) (:mod:`workbench.problem.goal`):
H(u) - qd for a state goal of a model without quaternion (the paper's (13), the same
numbers), else the joints' difference and the vector part of qd* (x) q -- Lie-algebra
coordinates of the attitude error -- or a pose's position and orientation residual.  The
Jacobian is then E dq(T)/du with E = dr/dq at q(T), of full rank n_r at a regular control
(dq(T)/du itself has rank n - 1 on the quaternion's sphere), and the inverse meets
E xi(T) = w (:mod:`workbench.planners.lji.inverses`).

Three safeguards and one variant, all settings:

* a trust region: a step that changes u by more than ``trust`` times
  max(|u|, |qd - q0| / sqrt(T)) (energy norm) is shortened, and with ``adaptive`` a
  step that does not reduce |e| is halved, so the homotopy cannot jump to a far, violent
  control;
* grid refinement (``refine``): a plan that meets the collocated map but misses the
  goal in the independent re-simulation is continued on a grid twice as fine, up to
  ``max_N``;
* the energy-aware variant (``energy_step`` = eta > 0, registered as ``lji_energy``):
  each step also removes eta times the part P u of the control that the end point does
  not see, P = I - J+ J the projector onto the null space of the discrete Jacobian in
  the energy metric (J+ its minimum-norm right inverse).  Since J P = 0 the error still
  follows (11); a fixed point has e = 0 and P u = 0, i.e. u in the range of J+ : the
  first-order condition of minimum energy int |u|^2 subject to the end point (with the
  problem's weighted energy int u^T R u dt, the metric and the projector are R's).  So
  the LJI saves control energy by design.  The descent's direction is Newton's step on
  the Lagrangian (the exact curvature of the collocated end-point map, an O(N) Riccati
  recursion; quadratic convergence) where its model is convex on the end-point
  constraint, else L-BFGS (``hessian``).

With constraints (the problem's ``constraints:``), each step is instead the projection of
:mod:`workbench.planners.lji.constrained_step`, tried from the initial control and then from
``starts`` seeded random controls, since a Jacobian homotopy is local and can stop where the
linearised end point and constraints exclude each other; the starts are screened on a coarse
grid first (:meth:`LJIPlanner._screened`).  With energy_step > 0, a feasible
plan is then improved by steps of sequential quadratic programming for minimum energy under
the same linearised end point and constraints (:meth:`LJIPlanner._constrained_energy`), and
the result says how that descent ended.
"""

from __future__ import annotations

import time

import numpy as np

from . import riccati
from .collocation import CollocatedSystem, scheme
from .constrained_step import ConstrainedStep
from ...inputs.errors import ProblemError
from .inverses import FORMULATIONS, INVERSES, residual_rows, weights
from ...dynamics import controls
from ...dynamics.control_files import from_description
from ...verification.verify import violations
from ..status import Status
from ...inputs.validation import (Field, Schema, boolean, choice, int_between, nonnegative_number,
                          positive_number)
from ..base import PlanOutcome, Planner, register, settings_key


def _finite(lin: dict) -> bool:
    """Whether the linearisation (the matrices (7) at the nodes and the interval maps) is
    finite and below LARGEST: a model whose values overflow at the control gives inf or
    NaN, or entries whose products in the weights of (15) do, on which no step of (18) is
    defined (and LAPACK prints its complaints to the terminal)."""
    return all(np.isfinite(lin[key]).all() and np.abs(lin[key]).max(initial=0) < LARGEST
               for key in ("A", "B", "Ax", "Bu"))


LARGEST = 1e100
"""The largest entry of a linearisation the LJI steps on: a first guard, under which the
products of two entries in the weights of (15) stay finite (the Gramian multiplies many
interval maps and can still grow past the floating-point range; the inverse then reports
a singular Gramian: a coefficient of 1e60 in a model gives status singular_control)."""
NOT_FINITE = ("the linearisation (7) is not finite, or too large to step on, at this "
              "control (the model's values overflow); check the model's coefficients, or "
              "start from another initial control")


def _any(value, where):
    return value


SCHEMA = Schema(
    Field("N", int_between(1, 20000, "larger grids exceed memory and time"), 100,
          "number of control intervals"),
    Field("degree", int_between(1, 9, "CasADi's collocation nodes go up to 9"), 3,
          "collocation nodes per interval (controls of degree - 1)"),
    Field("nodes", choice(["legendre", "radau"]), "legendre", "collocation node family"),
    Field("inverse", choice(INVERSES), "slji",
          "slji (Q = A^T A, S = A^T B, R = B^T B), moore-penrose (Q = S = 0, R = I) or custom"),
    Field("Q", _any, None, "custom inverse: constant n x n matrix, Q >= 0"),
    Field("S", _any, None, "custom inverse: constant n x m matrix"),
    Field("R", _any, None, "custom inverse: constant m x m matrix, R > 0, Q - S R^-1 S^T >= 0"),
    Field("formulation", choice(list(FORMULATIONS)), "discrete",
          "discrete (exact inverse of the discrete Jacobian) or pmp (closed form (16)-(17))"),
    Field("step", positive_number, 1.0, "Euler step gamma * dtheta of the homotopy (1: Newton-like)"),
    Field("adaptive", boolean, True, "halve the step while the error does not decrease"),
    Field("trust", positive_number, 2.0, "largest change of u in one step, relative to "
          "max(|u|, |qd - q0|/sqrt(T)) in the energy norm; longer steps are shortened"),
    Field("energy_step", nonnegative_number, 0.0, "eta: each step also removes eta P u, the "
          "part of u the end point does not see (0: the paper's homotopy; 1: converge to a "
          "minimum-energy plan)"),
    Field("hessian", choice(["exact", "lbfgs"]), "exact", "with energy_step > 0, the "
          "curvature of the null-space descent: exact (Newton's step on the Lagrangian, with "
          "the second derivatives of the collocation equations, where its model is convex) "
          "or lbfgs (quasi-Newton from the curvature pairs of the last few steps)"),
    Field("stationarity_tol", positive_number, 1e-4, "with energy_step > 0, stop only when "
          "also |P u| <= stationarity_tol |u|"),
    Field("refine", boolean, True, "when the plan misses the goal in the independent "
          "re-simulation, double N and continue"),
    Field("max_N", int_between(1, 20000), 1600, "the finest grid refine may use"),
    Field("tol", positive_number, 1e-10, "stop when |e| = |H(u) - qd| <= tol"),
    Field("max_iter", int_between(1, 100000), 50,
          "maximal homotopy steps (on all grids together; with constraints, per start on "
          "the screening's grid and per attempt on N)"),
    Field("damping", nonnegative_number, 0.0,
          "mu > 0: damped inverse (J J^T + mu I)^-1 style, to pass through singular controls"),
    Field("constraint_margin", nonnegative_number, 1e-4, "with constraints: each must hold "
          "with this margin at the check points (nodes, interval ends), for what happens "
          "between them"),
    Field("time_limit", positive_number, 300.0, "with constraints: a safety net, in seconds "
          "of wall-clock time, for the search over starts (then status time_limit with the "
          "best plan found); the work is bounded by starts and max_iter, so the same input "
          "gives the same plan on a busy machine or a quiet one"),
    Field("starts", int_between(0, 100), 8, "with constraints: seeded random initial "
          "controls to try after the initial control, where the homotopy stops short"),
    Field("seed", int_between(0, 2 ** 32 - 1), 0, "with constraints: the seed of the random "
          "starts"),
    Field("screen", int_between(1, 64), 4, "with constraints: each start is first run on a "
          "grid of N / screen intervals (only where that is at least 16; 1: no screening), "
          "where a step costs a small fraction of one on N, and the grid of N continues from "
          "the screened plans: at once from one that reaches the goal there, else nearest to "
          "the goal first"),
    Field("step_length", choice(["halving", "largest"]), "largest", "with constraints, where "
          "the linearised constraints admit no step of the length gamma asked for: largest "
          "(0.99 of the largest they admit, found by one linear programme: fewer steps where "
          "constraints bind, greedier paths along them) or halving (gamma / 2, until they do)"),
    Field("initial_control", _any, None,
          "u0 as in the problem file ({constant: ..}, {fourier: ..}, {result: ..}); "
          "default: the problem's initial_control"),
    Field("verbose", boolean, True, "print one line per iteration"),
)


def _check_custom(settings: dict, n: int, m: int, where: str) -> dict:
    """Validate the constant Q, S, R of a custom inverse against the conditions under (15)."""
    from ...inputs.validation import matrix
    missing = [k for k in ("Q", "S", "R") if settings[k] is None]
    if missing:
        raise ProblemError(f"{where}.{missing[0]}: required by inverse: custom "
                           f"(Q is {n}x{n}, S {n}x{m}, R {m}x{m})")
    Q = np.array(matrix(settings["Q"], n, n, f"{where}.Q"))
    S = np.array(matrix(settings["S"], n, m, f"{where}.S"))
    R = np.array(matrix(settings["R"], m, m, f"{where}.R"))
    for name, M in (("Q", Q), ("R", R)):
        if not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max())):
            raise ProblemError(f"{where}.{name}: must be symmetric")
    eig = np.linalg.eigvalsh
    scale = max(1.0, np.abs(Q).max(), np.abs(R).max())
    if eig(Q).min() < -1e-12 * scale:
        raise ProblemError(f"{where}.Q: must be positive semidefinite (smallest eigenvalue "
                           f"{eig(Q).min():.3g})")
    if eig(R).min() <= 1e-12 * scale:
        raise ProblemError(f"{where}.R: must be positive definite (smallest eigenvalue "
                           f"{eig(R).min():.3g})")
    schur = Q - S @ np.linalg.solve(R, S.T)
    if eig(0.5 * (schur + schur.T)).min() < -1e-12 * scale:
        raise ProblemError(f"{where}: Q - S R^-1 S^T must be positive semidefinite (smallest "
                           f"eigenvalue {eig(0.5 * (schur + schur.T)).min():.3g}); "
                           f"reduce S or enlarge Q")
    return {"Q": Q, "S": S, "R": R}


POLISH = 10
"""Steps at the end of the iteration budget without the energy step."""
MEMORY = 5
"""Curvature pairs the null-space L-BFGS keeps."""
ETA_MIN = 1 / 64
"""The shortest energy step (a fraction of the descent direction) tried."""
PENALTY = 1e2
"""The end-point penalty of Newton's step's convexity test, relative to the least energy
that moves the end point (1 / lambda_min of the Gram matrix)."""
STALL_STEPS, STALL_DECREASE = 5, 0.01
"""A constrained start has stalled when |e| + 10 violation fell by less than 1 % in 5 steps
(a Newton-like step that works removes most of the error in one)."""
MIN_SCREEN_N = 16
"""The coarsest grid on which starts are screened (a coarser one would not tell them apart)."""
GAMMA_MIN = 1e-4
"""The shortest step of (18) a constrained start tries before it stops."""
BACKOFF = 0.99
"""Where the linearised constraints admit no step of the length asked for, the step is this
fraction of the largest they admit (at the largest itself the feasible set can be one point)."""


@register("lji")
class LJIPlanner(Planner):
    """Lagrangian Jacobian inverse homotopy on a collocation grid."""

    schema = SCHEMA
    refine_hint = "raise N or degree (the collocation grid)"

    @classmethod
    def applies(cls, problem) -> str | None:
        if problem.constraints.path_length is not None:
            return ("the LJI does not honour a path-length budget (an integral constraint); "
                    "plan with ipopt")
        return None

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        cls._initial_control(settings, problem, where)
        if settings["formulation"] == "pmp" and not problem.goal.identity:
            raise ProblemError(f"{where}.formulation: pmp solves phi12(T) psi0 = w in the "
                               f"state's coordinates, and this goal is a residual (an attitude "
                               f"quaternion or a pose); use formulation: discrete")
        if settings["inverse"] == "custom":
            _check_custom(settings, problem.model.n, problem.model.m, where)
        elif any(settings[k] is not None for k in ("Q", "S", "R")):
            raise ProblemError(f"{where}: Q, S, R are used only with inverse: custom")

    @staticmethod
    def _initial_control(settings: dict, problem, where: str):
        if settings["initial_control"] is None:
            return problem.initial_control
        return from_description(settings["initial_control"], problem.model.m, problem.T,
                                problem.base_dir, f"{where}.initial_control")

    @classmethod
    def build_key(cls, problem, settings):
        """The grids depend on the model, T and the settings, not on start, goal or u0."""
        return (problem.model, problem.T, settings_key(settings),
                problem.objective.control_weights if cls.minimises else None)

    def build(self) -> None:
        s, pb = self.settings, self.problem
        n, m = pb.model.n, pb.model.m
        self.custom = (_check_custom(s, n, m, "solver.settings") if s["inverse"] == "custom"
                       else None)
        self._grids = {}
        self._grid(s["N"])                  # the first grid; refine adds finer ones

    def _grid(self, N: int):
        """The collocated system on N intervals and its inverse, built once per N."""
        if N not in self._grids:
            s, pb = self.settings, self.problem
            weights_ = pb.objective.control_weights if self.minimises else None
            cs = CollocatedSystem(pb.model, pb.T, N, scheme(s["degree"], s["nodes"]), weights_)
            inverse = FORMULATIONS[s["formulation"]](cs)
            rows = len(self._end(pb.q0)[0])
            inverse.prepare(rows)          # its functions built with the grid, and Newton's
            if s["energy_step"] and s["hessian"] == "exact" and not pb.constraints:
                cs.prepare_curvature()
                riccati.recursion(N, pb.model.n, cs.scheme.degree * pb.model.m, rows, True)
            self._grids[N] = (cs, inverse)
        return self._grids[N]

    def _variation(self, lin, e, E=None):
        """The control variation of (18) that moves the end point's residual by e (E its
        Jacobian dr/dq at q(T), None for r = q - qd)."""
        Q, S, R = self._weights(lin, self.settings["inverse"])
        return self.inverse(lin, Q, S, R, e, self.settings["damping"], E)

    def _weights(self, lin, inverse: str):
        """Q, S, R of (15) at the nodes for ``inverse``, once per linearisation: kept in
        ``lin``, so the inverse's factorisation, cached there too, serves every step from
        it (the energy variant's trial steps)."""
        key = ("_weights", inverse)
        if key not in lin:
            lin[key] = weights(inverse, lin["A"], lin["B"], self.custom)
        return lin[key]

    def _end(self, x_end):
        """The end point's error e and the residual's Jacobian E at q(T): e = q(T) - qd and
        E = None for a state goal of a model without quaternion (the paper's (13)); else
        e = r(q(T)), the goal residual in Lie-algebra coordinates, and E = dr/dq."""
        goal = self.problem.goal
        if goal.identity:
            return x_end - self.problem.qd, None
        return goal.residual(x_end), goal.jacobian(x_end)

    def _reference(self) -> float:
        """|r(q0)|: how far the start is from the goal (|qd - q0| for a state goal)."""
        return float(np.linalg.norm(self._end(self.problem.q0)[0]))

    def _null_part(self, lin, U, E=None):
        """P U = U - J+ J U, J+ = W^-1 J^T (J W^-1 J^T)^-1 the minimum-norm right inverse of
        the discrete Jacobian in the energy metric W (the node quadrature of int u^T R u dt,
        R = diag(r) of the objective for the energy variant; the moore-penrose discrete
        inverse).  W is diagonal, so P is the orthogonal projector I - Q Q^T in the scaled
        coordinates W^(1/2) U, Q an orthonormal basis of the range of W^(-1/2) J^T (a thin
        QR factorisation: no normal equations, whose condition is the Jacobian's squared).
        For the control itself, P u is the gradient of int u^T R u / 2 along the end-point
        constraint, in that metric."""
        root = np.sqrt(self.cs.metric_weights())
        J = residual_rows(self.cs.jacobian_rows(lin), E).reshape(-1, U.size)
        Q = np.linalg.qr((J / root).T)[0]
        v = root * U.ravel()
        return ((v - Q @ (Q.T @ v)) / root).reshape(U.shape)

    def _norm(self, U) -> float:
        return float(np.sqrt(self.cs.energy(U)))

    def _inner(self, a, b) -> float:
        """<a, b> in the energy metric (the node quadrature of int a^T R b dt)."""
        return self.cs.inner(a, b)

    def _descent(self, lin, gradient, E=None):
        """The descent direction in the null space: Newton's (:meth:`_newton_direction`)
        where ``hessian: exact`` and the Newton model is convex, else quasi-Newton: L-BFGS
        (two-loop recursion, energy metric) on the pairs of the last steps, projected by P;
        plain P u without pairs."""
        if self.settings["hessian"] == "exact":
            direction = self._newton_direction(lin, E)
            if direction is not None:
                return direction
        q, alphas = gradient.copy(), []
        for s_k, y_k in reversed(self._pairs):
            a = self._inner(s_k, q) / self._inner(y_k, s_k)
            alphas.append(a)
            q = q - a * y_k
        if self._pairs:
            s_k, y_k = self._pairs[-1]
            q = q * self._inner(s_k, y_k) / self._inner(y_k, y_k)
        for (s_k, y_k), a in zip(self._pairs, reversed(alphas)):
            b = self._inner(y_k, q) / self._inner(y_k, s_k)
            q = q + (a - b) * s_k
        return self._null_part(lin, q, E) if self._pairs else q

    def _newton_direction(self, lin, E=None):
        """d with U - d Newton's step for min 1/2 U^T W U subject to the linearised end
        point held (J d = 0):

            min  sum_k 1/2 y_k^T (L_k + [0 0; 0 W_k]) y_k + (W_k U_k)^T V_k + 1/2 xi_N^T P xi_N
            s.t. xi_{k+1} = Ax_k xi_k + Bu_k V_k,  xi_0 = 0,  E xi_N = 0,  y_k = [xi_k; V_k],

        the stage Hessians L_k of lambda^T r(x_N(U)) (:meth:`CollocatedSystem.stage_curvature`),
        lambda = -(J W^-1 J^T)^-1 J U the least-squares multipliers of the end point
        (W U + J^T lambda = 0 at a minimum), P = d^2 (lambda^T r)/dq^2 the goal residual's
        own curvature plus the penalty PENALTY / lambda_min(J W^-1 J^T) E^T E, which leaves
        the step as it is (E xi_N = 0 at it) and makes the Riccati recursion's test a test
        of the model's convexity on the end-point constraint (for a large enough penalty
        the reduced Hessian is positive definite if and only if every stage Hessian of the
        recursion is, Finsler's lemma; a smaller one errs on the safe side).  Solved by the
        recursion with the linear term (:func:`riccati.factor`), O(N).  The step converges
        quadratically near a minimum where the L-BFGS pairs converge linearly.  None where
        the test fails (the step could lead to a saddle: the caller falls back to L-BFGS)."""
        cs, pb = self.cs, self.problem
        N, n, dm = cs.N, pb.model.n, cs.scheme.degree * pb.model.m
        x, _, U = lin["_at"]
        w = cs.metric_weights()
        J = residual_rows(cs.jacobian_rows(lin), E).reshape(-1, U.size)
        gram = (J / w) @ J.T
        smallest = np.linalg.eigvalsh(gram)[0]
        if not smallest > 0:
            return None
        lam = -np.linalg.solve(gram, J @ U.ravel())
        L = cs.stage_curvature(lin, lam if E is None else E.T @ lam)
        L[:, n:, n:] += np.einsum("ka,ab->kab", w.reshape(N, dm), np.eye(dm))
        Er = np.eye(n) if E is None else E
        P = PENALTY / smallest * Er.T @ Er
        if E is not None:
            P += pb.goal.hessian(x[-1], lam)
        gradient = (w * U.ravel()).reshape(N, dm)
        factor = riccati.factor(L, lin["Ax"], lin["Bu"], 0.0, E, terminal_weight=P,
                                linear=gradient)
        if factor is None:
            return None
        V = factor.variation(np.zeros(len(J)))[0]
        if not np.all(np.isfinite(V)) or np.sum(gradient * V) >= 0:
            return None
        return -V.reshape(U.shape)

    def _remember(self, U, gradient) -> None:
        """Store (s, y) = (change of u, change of the reduced gradient) when curvature > 0."""
        if self._last is not None:
            s_k, y_k = U - self._last[0], gradient - self._last[1]
            if self._inner(s_k, y_k) > 1e-12 * self._norm(s_k) * self._norm(y_k):
                self._pairs = (self._pairs + [(s_k, y_k)])[-MEMORY:]
        self._last = (U, gradient)

    def plan(self) -> PlanOutcome:
        s, pb = self.settings, self.problem
        log = self.log if s["verbose"] else (lambda line: None)
        self.u0 = self._initial_control(s, pb, "solver.settings")
        self.cs, self.inverse = self._grid(s["N"])
        U = self.cs.node_values(self.u0)
        plan = None
        history, used, grids = [], 0, [s["N"]]
        log(f"{'iter':>4} {'|e|':>10} {'int|u|^2':>12} {'J-inverse objective (15)':>24} "
            f"{'cond(Gramian)':>13} {'step':>6}" + ("  |Pu|/|u|" if s["energy_step"] else ""))
        if pb.constraints:
            return self._plan_constrained(log)
        while True:
            status, message, U, used, err = self._homotopy(U, history, used, log)
            if status is not Status.CONVERGED or not s["refine"]:
                break
            plan = self.cs.control(U)
            verified = self.verified_error(plan)
            if verified <= pb.tolerance:
                break
            if 2 * self.cs.N > s["max_N"]:
                message += (f"; the re-simulation misses the goal by {verified:.2e} and N = "
                            f"{self.cs.N} cannot be doubled within max_N = {s['max_N']}")
                break
            self.cs, self.inverse = self._grid(2 * self.cs.N)
            U, plan = self.cs.node_values(plan), None
            grids.append(self.cs.N)
            log(f"  the re-simulation misses the goal by {verified:.2e} > tolerance "
                f"{pb.tolerance:g}: continuing on N = {self.cs.N}")
        return PlanOutcome(status, message, plan or self.cs.control(U), used, history, err,
                           {"initial_control": self.u0.to_dict(), "grids": grids})

    def _homotopy(self, U, history, used, log):
        """Steps of (18) on the current grid until |e| <= tol (and, for the energy variant,
        |P u| <= stationarity_tol |u|), a failure, or the iteration budget."""
        s, pb, cs = self.settings, self.problem, self.cs
        self._pairs, self._last = [], None          # quasi-Newton memory, per grid
        x, Z = cs.simulate(pb.q0, U)
        e, E = self._end(x[-1])
        err0 = max(float(np.linalg.norm(e)), 1e-300)
        reference = self._reference() / np.sqrt(pb.T)
        status, message = Status.MAX_ITERATIONS, (
            f"|e| still above tol = {s['tol']:g} after {s['max_iter']} steps; raise max_iter")
        while True:
            err = float(np.linalg.norm(e))
            row = {"iteration": used, "N": cs.N, "error": err, "control_energy": cs.energy(U)}
            if not np.isfinite(err) or err > 1e6 * err0:
                history.append(row)
                return (Status.DIVERGED, f"the end-point error grew to {err:.3e}; use a smaller "
                        f"step, or another initial control", U, used, err)
            lin = cs.linearise(x, Z, U)
            if not _finite(lin):
                history.append(row)
                return Status.DIVERGED, NOT_FINITE, U, used, err
            null = self._null_part(lin, U, E) if s["energy_step"] else None
            # the last POLISH steps of the budget only drive the error down
            descending = null is not None and used < s["max_iter"] - POLISH
            if null is not None:
                self._remember(U, null)
                row["stationarity"] = self._norm(null) / max(self._norm(U), 1e-300)
            stationary = null is None or row["stationarity"] <= s["stationarity_tol"]
            if err <= s["tol"] and (stationary or not descending):
                history.append(row)
                log(f"{used:>4} {err:>10.3e} {row['control_energy']:>12.6e}")
                message = f"|e| = {err:.3e} <= tol = {s['tol']:g}"
                if not stationary:
                    message += (f"; the energy descent ran out of steps at |Pu|/|u| = "
                                f"{row['stationarity']:.1e} > stationarity_tol = "
                                f"{s['stationarity_tol']:g}: a verified plan, not yet a "
                                f"minimum of the energy (raise max_iter)")
                return Status.CONVERGED, message, U, used, err
            if used >= s["max_iter"]:
                history.append(row)
                return status, message, U, used, err
            var = self._variation(lin, e, E)
            row.update(objective=var.objective, condition=var.condition)
            if s["damping"] == 0 and var.singular_values[-1] <= pb.rank_tolerance * var.singular_values[0]:
                history.append(row)
                what = ("Gramian of the discrete Jacobian (the discrete (12))"
                        if s["formulation"] == "discrete"
                        else "phi12(T) of (16)")
                return (Status.SINGULAR_CONTROL,
                        f"singular control: the {what} has lost rank (singular values "
                        f"{', '.join(f'{v:.2e}' for v in var.singular_values)}; condition "
                        f"{var.condition:.2e} > 1/rank_tolerance) - start from another "
                        f"initial_control, or set damping > 0 to pass through", U, used, err)
            step = s["step"]
            limit = s["trust"] * max(self._norm(U), reference)
            length = self._norm(var.V)
            if step * length > limit:
                step = limit / length
            while True:
                U_new = U - step * var.V
                x_new, Z_new = cs.simulate(pb.q0, U_new)
                e_new, E_new = self._end(x_new[-1])
                better = np.linalg.norm(e_new) < err
                if not s["adaptive"] or better or step < 1e-6 or err <= s["tol"]:
                    break
                step /= 2
            row["step"] = step
            if s["adaptive"] and not better and err > s["tol"]:
                history.append(row)
                log(f"{used:>4} {err:>10.3e} {row['control_energy']:>12.6e}")
                return (Status.STALLED, f"no step down to {step:.1e} reduces |e| = {err:.3e}; "
                        f"try another initial_control or damping", U, used + 1, err)
            # after a shortened step the end point is far: the descent's correction would
            # not keep |e| within its bound (each failed trial costs two simulations)
            if descending and step >= s["step"]:
                U_new, x_new, Z_new, e_new, E_new, row["energy_step"] = self._energy_step(
                    U_new, x_new, Z_new, e_new, E_new, self._descent(lin, null, E), err, lin, E)
            history.append(row)
            extra = (f"  {row['stationarity']:.2e} (eta {row.get('energy_step', 0):.3g})"
                     if null is not None else "")
            log(f"{used:>4} {err:>10.3e} {row['control_energy']:>12.6e} {var.objective:>24.6e} "
                f"{var.condition:>13.3e} {step:>6.3g}{extra}")
            used += 1
            U, x, Z, e, E = U_new, x_new, Z_new, e_new, E_new

    def _plan_constrained(self, log) -> PlanOutcome:
        """The constrained homotopy (:meth:`_constrained`) from the initial control and then,
        where it stops short (a local infeasibility: the linearised end point and constraints
        cannot both be met), from ``starts`` seeded random controls; a plan that meets the
        constraints at the check points but not in the dense re-simulation is continued
        with a margin ten times larger (up to 1e-2).  With screening, the grid of N
        continues from the starts' plans on a coarse grid instead (:meth:`_screened`)."""
        s, pb = self.settings, self.problem
        history, total = [], 0
        deadline = time.perf_counter() + s["time_limit"]
        best, tried = None, []            # the failed start nearest to the goal so far
        self._energy_note, self._screen_steps, self._screening = None, 0, []
        starts = [self.u0] + self._random_starts(s["starts"], s["seed"])
        coarse = s["N"] // s["screen"]
        candidates = (self._screened(starts, coarse, history, log, deadline)
                      if s["screen"] > 1 and coarse >= MIN_SCREEN_N else
                      ((k, u0, None, False) for k, u0 in enumerate(starts)))
        for attempt, (k, u0, screen, continued) in enumerate(candidates):
            if attempt and time.perf_counter() > deadline:
                best.status = Status.TIME_LIMIT
                best.message = (f"the safety net time_limit = {s['time_limit']:g} s was "
                                f"reached after {attempt} attempts from {len(starts)} "
                                f"starts; the best (start {best.extra['start']}): "
                                f"{best.message}")
                best.iterations = total + self._screen_steps
                return best
            self.cs, self.inverse = self._grid(s["N"])
            cs = self.cs
            U, margin, used = cs.node_values(u0), s["constraint_margin"], 0   # max_iter per start
            entry = {"start": k} if screen is None else \
                {"start": k, "screen": screen, "from": "coarse plan" if continued else "start"}
            while True:
                status, message, U, steps, err = self._constrained(U, history, used, log,
                                                                   margin)
                total, used = total + steps - used, steps
                plan = cs.control(U)
                if status is not Status.CONVERGED:
                    break
                verification = self._verify(plan) if self._verify is not None else None
                broken = [] if verification is None else violations(pb, verification)
                if verification is not None and verification.endpoint_error <= pb.tolerance \
                        and not broken:
                    where = "the initial control" if k == 0 else f"random start {k}"
                    if continued:
                        where += f", continued from its plan on N = {screen['N']}"
                    extra = {"initial_control": starts[k].to_dict(), "start": k,
                             "margin": margin,
                             "starts": tried + [{**entry, "status": status.value,
                                                 "shortfall": 0.0, "iterations": used}],
                             "screened": self._screening}
                    if self._energy_note:
                        message += f"; energy descent: {self._energy_note}"
                        extra["energy_descent"] = self._energy_note
                    return PlanOutcome(status, f"{message} (from {where}, margin {margin:g})",
                                       plan, total + self._screen_steps, history, err, extra)
                if not broken and verification is not None and s["refine"] and \
                        2 * cs.N <= s["max_N"]:
                    log(f"  the re-simulation misses the goal by "
                        f"{verification.endpoint_error:.2e}: continuing on N = {2 * cs.N}")
                    self.cs, self.inverse = self._grid(2 * cs.N)
                    U, cs = self.cs.node_values(plan), self.cs
                    continue
                if margin >= 1e-2 or not broken:
                    miss = f"violates {broken[0]['constraint']}" if broken else "misses the goal"
                    hint = ("raise constraint_margin or N" if broken else
                            "raise max_N" if s["refine"] else
                            "refine is off: set refine: true or raise N")
                    status, message = Status.NOT_VERIFIED, (
                        f"the plan meets the constraints at the check points but the "
                        f"re-simulation {miss}; {hint}")
                    break
                margin *= 10
                log(f"  between the check points {broken[0]['constraint']} is violated by "
                    f"{-broken[0]['margin']:.2e}: margin {margin:g}")
            outcome = PlanOutcome(status, message, plan, total, history, err,
                                  {"initial_control": starts[k].to_dict(), "start": k,
                                   "shortfall": history[-1]["error"] + history[-1]["violation"]})
            tried.append({**entry, "status": status.value,
                          "shortfall": outcome.extra["shortfall"], "iterations": used})
            if best is None or outcome.extra["shortfall"] < best.extra["shortfall"]:
                best = outcome
            best.iterations, best.history = total + self._screen_steps, history
            best.extra.update(starts=tried, screened=self._screening)
            log(f"  start {k}: {status.value} - {message}")
        best.message = (f"no start of {len(starts)} reached the goal within the "
                        f"constraints ({attempt + 1} attempts); the nearest (start "
                        f"{best.extra['start']}): "
                        f"{best.message}")
        best.iterations = total + self._screen_steps
        return best

    def _screened(self, starts, N: int, history, log, deadline):
        """The fine grid's starts, screened on a coarse grid of N intervals, where a step's
        programme is a fraction of the size: each start's homotopy (:meth:`_constrained`,
        without the energy descent) runs there first.  Yields (k, control, what the
        screening found, whether the control is the coarse plan):

        0. a start that meets the goal and the constraints on the fine grid already (a
           warm start from a plan), as it is, unscreened;
        1. a coarse plan that reaches the goal, at once (the fine grid continues from it,
           usually a few steps);
        2. once every start is screened, the coarse plan nearest to the goal (|e| +
           violation; unless its homotopy took no step): on the coarse grid, whose controls
           are less flexible and whose control bounds (on longer intervals' Bernstein
           coefficients) more conservative, the homotopy can crawl or stop where the fine
           grid goes on;
        3. then the starts themselves, nearest to the goal on the coarse grid first (the
           coarse run predicts the fine one's: the same continuous problem).

        So the fine grid meets at most every start once more than without screening, and
        usually a start near the goal first.  The coarse steps count in the plan's
        iterations (``_screen_steps``); each screening is listed in ``_screening``."""
        s, ranked = self.settings, []
        fine = self._grid(s["N"])[0]
        check = ConstrainedStep(fine, self.problem.constraints, self.problem.model,
                                s["constraint_margin"])
        for k, u0 in enumerate(starts):
            if k and time.perf_counter() > deadline:
                break
            U = fine.node_values(u0)
            x, Z = fine.simulate(self.problem.q0, U)
            if np.linalg.norm(self._end(x[-1])[0]) <= s["tol"] and \
                    check.violation(U, x, Z) == 0.0:         # a warm start from a plan
                yield k, u0, {"skipped": f"meets the goal and the constraints on N = "
                                         f"{s['N']} already"}, False
                continue
            self.cs, self.inverse = self._grid(N)
            log(f"  screening start {k} on N = {N}")
            status, message, U, steps, _ = self._constrained(
                self.cs.node_values(u0), history, 0, log, s["constraint_margin"], energy=False)
            self._screen_steps, plan = self._screen_steps + steps, self.cs.control(U)
            screen = {"N": N, "status": status.value, "iterations": steps,
                      "shortfall": history[-1]["error"] + history[-1]["violation"]}
            self._screening.append({"start": k, **screen})
            log(f"  start {k} on N = {N}: {status.value} - {message}")
            if status is Status.CONVERGED:
                yield k, plan, screen, True          # (the caller moves self.cs on)
            ranked.append((0.0 if status is Status.CONVERGED else screen["shortfall"], k,
                           plan, screen, status is Status.CONVERGED))
        ranked.sort(key=lambda r: r[:2])
        nearest = next((r for r in ranked if not r[4]), None)
        if nearest is not None and nearest[3]["iterations"]:    # (else it is the start)
            yield nearest[1], nearest[2], nearest[3], True
        for _, k, _, screen, _ in ranked:
            yield k, starts[k], screen, False

    def _random_starts(self, count: int, seed: int) -> list:
        """Seeded random controls: a constant and two harmonics per input, amplitudes of the
        order of the average rate |qd - q0| / T, kept inside 90 % of the control bounds."""
        pb = self.problem
        rng = np.random.default_rng(seed)
        scale = 2 * max(self._reference() / pb.T, 0.01)
        limit = np.full(pb.model.m, np.inf)
        for name, (lo, hi) in pb.constraints.controls.items():
            limit[pb.model.control_names.index(name)] = 0.9 * min(abs(lo), abs(hi))
        out = []
        for _ in range(count):
            a0 = rng.uniform(-scale, scale, pb.model.m)
            cos, sin = (rng.uniform(-scale, scale, (pb.model.m, 2)) for _ in range(2))
            total = np.abs(a0) + np.abs(cos).sum(1) + np.abs(sin).sum(1)
            shrink = np.minimum(1.0, limit / total)[:, None]
            out.append(controls.fourier(pb.T, a0 * shrink[:, 0], cos * shrink, sin * shrink))
        return out

    def _constrained(self, U, history, used, log, margin, energy=True, stepper=None):
        """From U, steps of (18) that also take a fraction of every constraint's violation
        away: the step dU meets J dU = -gamma e and each linearised constraint relaxed to
        (1 - gamma) times its present violation (:mod:`workbench.planners.lji.constrained_step`).
        gamma = 1 is a Newton-like step for both; where the programme has no solution, the
        step is BACKOFF gamma*, gamma* the largest length the linearised constraints admit
        (:meth:`ConstrainedStep.largest_gamma`, one linear programme; ``step_length:
        halving`` halves gamma instead, until it has); gamma is halved while the step
        raises |e| + violation, and doubled again after a good step.  A start
        whose |e| + 10 violation falls by less than STALL_DECREASE in STALL_STEPS steps has
        stalled at a local minimum of the error under the constraints, and the driver tries
        the next.  Without ``energy`` (a screening run) no energy descent follows.  After
        the descent (lji_energy), its control is brought back to the goal and the
        constraints by the same steps; where that fails or ends at more energy than the
        plan the descent started from, that plan is the answer."""
        s, pb, cs = self.settings, self.problem, self.cs
        stepper = stepper or ConstrainedStep(cs, pb.constraints, pb.model, margin)
        x, Z = cs.simulate(pb.q0, U)
        gamma = 1.0
        reference = self._reference() / np.sqrt(pb.T)
        viol = stepper.violation(U, x, Z)
        merits = []
        while True:
            e, E = self._end(x[-1])
            err = float(np.linalg.norm(e))
            row = {"iteration": used, "N": cs.N, "error": err, "control_energy": cs.energy(U),
                   "violation": viol, "gamma": gamma}
            history.append(row)
            log(f"{used:>4} {err:>10.3e} {row['control_energy']:>12.6e} violation "
                f"{viol:.2e}")
            if err <= s["tol"] and viol == 0.0:
                message = (f"|e| = {err:.3e} <= tol = {s['tol']:g}, every constraint met at "
                           f"the check points")
                if energy and s["energy_step"]:
                    U_new, steps, note = self._constrained_energy(stepper, U, x, Z, used,
                                                                   history, log)
                    self._energy_note = note
                    if U_new is U:
                        return Status.CONVERGED, message, U, steps, err
                    # the feasibility steps from the descended control, without a descent
                    back = self._constrained(U_new, history, steps, log, margin, energy=False,
                                             stepper=stepper)
                    if back[0] is Status.CONVERGED and cs.energy(back[2]) < cs.energy(U):
                        return back
                    self._energy_note = (
                        f"{note}; from its control the homotopy did not return to the goal "
                        f"within the constraints ({back[0].value}): kept the feasible plan "
                        f"it started from" if back[0] is not Status.CONVERGED else
                        f"{note}; the homotopy's return to the goal within the constraints "
                        f"ended at more energy ({cs.energy(back[2]):.6g}) than the feasible "
                        f"plan it started from: kept that plan")
                    history.append({**row, "iteration": back[3]})
                    return Status.CONVERGED, message, U, back[3], err
                return Status.CONVERGED, message, U, used, err
            if used >= s["max_iter"]:
                return (Status.MAX_ITERATIONS, f"|e| = {err:.3e}, violation {viol:.2e} after "
                        f"{used} steps; raise max_iter", U, used, err)
            merits.append(err + 10 * viol)
            if len(merits) > STALL_STEPS and \
                    merits[-1] > (1 - STALL_DECREASE) * merits[-1 - STALL_STEPS]:
                return (Status.STALLED, f"|e| + 10 violation fell by less than "
                        f"{STALL_DECREASE:.0%} in {STALL_STEPS} steps (|e| = {err:.2e}, "
                        f"violation {viol:.2e}): a local minimum of the end-point error "
                        f"under the constraints", U, used, err)
            radius = s["trust"] * max(self._norm(U), reference)
            lin = cs.linearise(x, Z, U)
            if not (np.isfinite(err) and np.isfinite(viol) and _finite(lin)):
                return Status.DIVERGED, NOT_FINITE, U, used, err
            J, (g, G) = residual_rows(cs.jacobian_rows(lin), E), stepper.rows(U, x, Z, lin)
            while True:
                step = stepper(g, G, J, e, gamma, radius)
                if not step.solved and s["step_length"] == "largest":
                    largest = stepper.largest_gamma(g, G, J, e, gamma, radius)
                    if largest < GAMMA_MIN:                   # (NaN: halving goes on)
                        return (Status.INFEASIBLE,
                                f"the linearised constraints admit steps of (18) up to gamma "
                                f"= {largest:.1e} only (|e| = {err:.2e}, violation "
                                f"{viol:.2e}): the constraints may exclude every motion to "
                                f"the goal", U, used, err)
                    if largest >= GAMMA_MIN:
                        gamma = BACKOFF * largest
                        step = stepper(g, G, J, e, gamma, radius)
                ok = step.solved
                if ok:
                    U_new = U + step.dU.reshape(U.shape)
                    x_new, Z_new = cs.simulate(pb.q0, U_new)
                    err_new = float(np.linalg.norm(self._end(x_new[-1])[0]))
                    viol_new = stepper.violation(U_new, x_new, Z_new)
                    if err_new + 10 * viol_new < err + 10 * viol:
                        break
                if gamma < GAMMA_MIN:
                    return (Status.STALLED if ok else Status.INFEASIBLE,
                            f"no step of (18) down to gamma = {gamma:.1e} reduces "
                            f"|e| = {err:.2e} and the violation {viol:.2e} together: the "
                            f"constraints may exclude every motion to the goal", U, used, err)
                gamma /= 2
            U, x, Z, viol = U_new, x_new, Z_new, viol_new
            gamma = min(1.0, 2 * gamma)
            used += 1

    def _constrained_energy(self, stepper, U, x, Z, used, history, log):
        """From a feasible U, steps of sequential quadratic programming for minimum energy:
        each dU minimises 1/2 |U + dU|_W^2 subject to the linearised end point J dU = -e
        and the linearised constraints (:class:`ConstrainedStep` with the energy
        objective), shortened by halving until the exact penalty function
        E(U) + mu (|e| + violation), mu = 2 |lambda| + 1 from the end-point multipliers,
        falls.  Stops when |dU| <= stationarity_tol |U| (a first-order point of minimum
        energy under the constraints), when no step lowers the penalty function, or when
        the budget leaves POLISH steps for the feasibility steps that follow.

        Returns the control, the steps used and a note on how the descent ended."""
        s, pb, cs = self.settings, self.problem, self.cs
        mu, start_energy = 1.0, cs.energy(U)
        reference = self._reference() / np.sqrt(pb.T)
        note = f"the energy descent ran out of steps (max_iter = {s['max_iter']})"
        while used < s["max_iter"] - POLISH:
            e, E = self._end(x[-1])
            err, viol, energy = float(np.linalg.norm(e)), stepper.violation(U, x, Z), cs.energy(U)
            lin = cs.linearise(x, Z, U)
            if not _finite(lin):
                note = f"{NOT_FINITE}; kept the last control"
                break
            J, (g, G) = residual_rows(cs.jacobian_rows(lin), E), stepper.rows(U, x, Z, lin)
            radius = s["trust"] * max(self._norm(U), reference)
            dU, ok, rows, lam = stepper(g, G, J, e, 1.0, radius, U=U)
            if not ok:
                note = "the energy step's quadratic programme failed; kept the last control"
                break
            dU = dU.reshape(U.shape)
            if self._norm(dU) <= s["stationarity_tol"] * max(self._norm(U), 1e-300):
                note = (f"|dU|/|U| = {self._norm(dU) / max(self._norm(U), 1e-300):.1e} <= "
                        f"stationarity_tol: a first-order point of minimum energy under the "
                        f"constraints")
                break
            if self._norm(dU) > radius:
                dU = dU * radius / self._norm(dU)
            mu = max(mu, 2 * float(np.linalg.norm(lam)) + 1)
            merit = energy + mu * (err + viol)
            alpha = 1.0
            while alpha >= 1 / 64:
                U_new = U + alpha * dU
                x_new, Z_new = cs.simulate(pb.q0, U_new)
                err_new = float(np.linalg.norm(self._end(x_new[-1])[0]))
                viol_new = stepper.violation(U_new, x_new, Z_new)
                if cs.energy(U_new) + mu * (err_new + viol_new) < merit:
                    break
                alpha /= 2
            else:
                note = "no energy step lowers the penalty function: a local minimum"
                break
            used += 1
            U, x, Z = U_new, x_new, Z_new
            history.append({"iteration": used, "N": cs.N, "error": err_new,
                            "control_energy": cs.energy(U), "violation": viol_new,
                            "energy_step": alpha})
            log(f"{used:>4} {err_new:>10.3e} {cs.energy(U):>12.6e} violation {viol_new:.2e} "
                f"energy step {alpha:.3g}")
        return U, used, (f"{note}; energy {start_energy:.6g} -> {cs.energy(U):.6g}")

    def _energy_step(self, U, x, Z, e, E_end, null, err_before, lin, E):
        """U - eta d (d the descent direction, P u without curvature pairs) followed by a
        second-order correction (one step of (18) with the current Jacobian, which returns
        to the end-point constraint), eta halved until the energy falls and |e| stays below
        the middle of the homotopy step's decrease, or within 1e-3 max(1, |qd - q0|), where
        the next Newton-like step removes it quadratically; from ``energy_step`` down to
        ETA_MIN (else eta = 0, no energy step)."""
        s, pb, cs = self.settings, self.problem, self.cs
        err_after = float(np.linalg.norm(e))
        newton_region = 1e-3 * max(1.0, self._reference())
        allowed = max(0.5 * (err_before + err_after), newton_region)
        energy = cs.energy(U)
        eta = s["energy_step"]
        while eta >= ETA_MIN:
            U_new = U - eta * null
            x_new, _ = cs.simulate(pb.q0, U_new)
            U_new = U_new - self._variation(lin, self._end(x_new[-1])[0], E).V
            x_new, Z_new = cs.simulate(pb.q0, U_new)
            e_new, E_new = self._end(x_new[-1])
            if cs.energy(U_new) < energy and np.linalg.norm(e_new) <= allowed:
                return U_new, x_new, Z_new, e_new, E_new, eta
            eta /= 2
        return U, x, Z, e, E_end, 0.0


@register("lji_energy")
class EnergyLJIPlanner(LJIPlanner):
    """The LJI homotopy with the null-space energy descent (energy_step = 1)."""

    schema = SCHEMA.with_defaults(energy_step=1.0, max_iter=150)
    minimises = frozenset({"energy", "weighted_energy"})
