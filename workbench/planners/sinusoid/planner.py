"""Sinusoid planner on a normal form (``solver: sinusoid``), §4.3-4.4.

1. map q0, qd through the model's declared feedback to a normal form this planner
   steers (:data:`STEERABLE`: the Pfaff-Darboux form (25), for the SRC manipulator by
   (22) then (27); the chained form of order 3, for the unicycle); start and goal must
   lie in one chart of the feedback;
2. steer the normal form by the closed-form sinusoids of :mod:`workbench.planners.sinusoid.closed_forms`:
   the endpoint is met exactly, for any choice of the free amplitude a, harmonic k and
   sign;
3. choose those free parameters to minimise int |u|^2 in the *original* controls
   u = alpha(q) + beta(q) v, among the sinusoids whose path keeps
   ``domain_z`` (for (27): sin^2 theta2) above ``margin`` for the whole horizon and
   meets the problem's constraints (checked on the search's quadrature nodes, then on
   the dense check grid); if none does, refuse and name the constraint that the
   least-energy admissible sinusoid violates;
4. return u(t) = alpha(q(t)) + beta(q(t)) v(t) with q(t) = phi^-1(z(t)) in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...dynamics import controls
from ...models import feedback_to
from .closed_forms import Sinusoid, amplitudes, endpoint_constraint, path
from ...inputs.validation import Field, Schema, int_between, positive_number
from .vectorized import NumpyFunction
from ..status import Status
from ..base import PlanOutcome, Planner, register

SCHEMA = Schema(
    Field("harmonics", int_between(1, 500), 24, "largest harmonic k tried (omega = 2 pi k / T): k "
          "loops of the normal-form path, each smaller, so larger motions stay in the chart"),
    Field("margin", positive_number, 1e-2,
          "smallest admissible value of the feedback's domain function along the path "
          "(for (27): sin^2 theta2)"),
    Field("samples", int_between(2, 1000), 24, "Gauss-Legendre points for the energy in the search"),
    Field("grid", int_between(1, 1000), 25, "amplitudes a tried per harmonic and sign (half-decade "
          "log grid, 12 decades by default) before the refinement"),
    Field("refinements", int_between(1, 60), 10, "halvings of the step in log|a| around the best "
          "admissible amplitude (it may lie on the domain boundary)"),
    Field("check_points", int_between(2, 1000000), 2001, "points of the final dense chart check"),
)


@dataclass(frozen=True)
class Steering:
    """How a normal form's state x and input u map onto the sinusoid family of
    :mod:`workbench.planners.sinusoid.closed_forms`: (z1, z2, z3) = x[states], (v1, v2) = u[inputs]."""
    drift: float
    states: tuple[int, int, int]
    inputs: tuple[int, int]

    def to_family(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x)[list(self.states)]

    def from_family(self, z, v):
        """Normal-form state and input from the family's (z, v) (tuples of expressions)."""
        x, u = [None] * 3, [None] * 2
        for k, i in enumerate(self.states):
            x[i] = z[k]
        for k, i in enumerate(self.inputs):
            u[i] = v[k]
        return x, u


STEERABLE = {
    "pfaff_darboux": Steering(1.0, (0, 1, 2), (0, 1)),     # (25) itself
    "chained_3": Steering(0.0, (2, 1, 0), (1, 0)),         # w = x3, z2 = x2, z3 = x1
}
"""The normal forms this planner steers, by library name."""


def steerable_feedback(model):
    """The first declared feedback of ``model`` to a normal form in :data:`STEERABLE`
    with an inverse (needed to map the planned path back), and its :class:`Steering`."""
    for name, steering in STEERABLE.items():
        fb = feedback_to(model, name)
        if fb is not None and fb.inverse is not None:
            return fb, steering
    return None, None


@register("sinusoid")
class SinusoidPlanner(Planner):
    """Closed-form sinusoids on a normal form, mapped back through the model's feedback."""

    schema = SCHEMA
    iterative = False

    @classmethod
    def applies(cls, problem) -> str | None:
        if steerable_feedback(problem.model)[0] is None:
            return (f"model {problem.model.name!r} declares no feedback (with an inverse) to "
                    f"a normal form this planner steers ({', '.join(STEERABLE)})")
        return None

    def build(self) -> None:
        pb, st = self.problem, self.settings
        self.fb, self.steering = fb, steering = steerable_feedback(pb.model)
        t = ca.SX.sym("t")
        theta = ca.SX.sym("theta", 5)
        z0 = ca.SX.sym("z0", 3)
        zf, vf = path(t, theta, z0, drift=steering.drift)
        z, v = (ca.vertcat(*e) for e in steering.from_family(zf, vf))
        q = ca.substitute(fb.numeric(fb.inverse), fb.target.q, z)
        u = ca.substitute(fb.numeric(fb.alpha) + ca.mtimes(fb.numeric(fb.beta), v),
                          fb.source.q, q)
        domain = ca.substitute(fb.numeric(fb.domain_z), fb.target.q, z)
        params = ca.vertcat(theta, z0, fb.chart)
        self.signal = ca.Function("sinusoid_u", [t, params], [u], ["t", "p"], ["u"])
        self.density = _batched(ca.Function("energy_density", [t, params],
                                            [ca.sumsqr(u), domain]))
        self.chart_check = _batched(fb.functions["domain"])
        self.sampled = _batched(ca.Function("path", [t, params], [z, v, q]))
        cons = pb.constraints
        self.constraint_g = (_batched(ca.Function("g", [t, params], [cons.g(pb.model, q, u)]))
                             if cons.states or cons.controls or cons.path else None)
        x, w = np.polynomial.legendre.leggauss(st["samples"])
        self.nodes, self.weights = pb.T * (x + 1) / 2, pb.T * w / 2

    def _energies(self, log_a, k, sign, z0, zd, fixed, constrained):
        """int |u|^2 by Gauss-Legendre for candidate amplitudes a = sign 10^log_a, shape
        (series, points); inf where the path leaves the domain (margin) on the nodes, or,
        if ``constrained``, violates a constraint there."""
        T, S = self.problem.T, len(self.nodes)
        a = sign * 10.0 ** log_a
        a0, b0, b, om = amplitudes(z0, zd, T, k, a, self.steering.drift)
        theta = np.stack([np.full_like(a, a0), a, np.full_like(a, b0), b, om + 0 * a])
        P = np.concatenate([theta, np.broadcast_to(fixed[:, None, None], (len(fixed),) + a.shape)])
        P = np.repeat(P.reshape(P.shape[0], -1), S, axis=1)
        tt = np.tile(self.nodes, a.size)
        usq, dom = (np.asarray(r).reshape(a.shape + (S,)) for r in self.density(tt, P))
        energy = usq @ self.weights
        dom = np.where(np.isfinite(dom), dom, -np.inf).min(axis=-1)
        bad = ~np.isfinite(energy) | (dom < self.settings["margin"])
        if constrained and self.constraint_g is not None:
            g = np.asarray(self.constraint_g(tt, P)[0])
            g = np.where(np.isfinite(g), g, -np.inf).min(axis=0).reshape(a.shape + (S,))
            bad |= g.min(axis=-1) < 0
        return np.where(bad, np.inf, energy)

    def _search(self, z0, zd, fixed, constrained=True):
        """Minimise the energy over k, the sign of a and log|a|: a half-decade grid, then
        parabolic steps in log|a|, all harmonics and signs in one batch."""
        st, T = self.settings, self.problem.T
        K = st["harmonics"]
        k = np.repeat(np.arange(1, K + 1), 2)[:, None].astype(float)
        sign = np.tile([1.0, -1.0], K)[:, None]
        _, _, c = endpoint_constraint(z0, zd, T, self.steering.drift)
        centre = 0.5 * np.log10(max(abs(c) * 2 * np.pi / T ** 2, 1e-12))
        half = (st["grid"] - 1) / 4
        log_a = centre + np.linspace(-half, half, st["grid"])[None, :] + 0 * k
        J = self._energies(log_a, k, sign, z0, zd, fixed, constrained)
        rows = np.arange(len(k))
        i = np.argmin(J, axis=1)
        x, fx, h = log_a[rows, i], J[rows, i], np.full(len(k), 0.5)
        for _ in range(st["refinements"]):
            # The best admissible amplitude is often on the boundary of the domain (a smaller
            # amplitude of v2 means a larger excursion of z2): a 3-point step that keeps the
            # best admissible point converges to an interior minimum or to that boundary.
            h = h / 2
            trial = x[:, None] + h[:, None] * np.array([-1.0, 1.0])
            Jt = self._energies(trial, k, sign, z0, zd, fixed, constrained)
            j = np.argmin(Jt, axis=1)
            better = Jt[rows, j] < fx
            x = np.where(better, trial[rows, j], x)
            fx = np.where(better, Jt[rows, j], fx)
        order = np.argsort(fx)
        for r in order:
            if not np.isfinite(fx[r]):
                break
            a0, b0, b, om = amplitudes(z0, zd, T, int(k[r, 0]), sign[r, 0] * 10.0 ** x[r],
                                       self.steering.drift)
            cand = Sinusoid(a0, float(sign[r, 0] * 10.0 ** x[r]), b0, float(b), om)
            if self._dense_check(cand, z0, fixed[3:]) and (
                    not constrained or self._worst_constraint(cand, fixed)[0] >= 0):
                return cand, int(k[r, 0]), float(fx[r])
        return None

    def _worst_constraint(self, sinusoid: Sinusoid, fixed):
        """(smallest g, constraint name, time) on the dense check grid; (inf, '', 0) when
        the problem has no constraints."""
        if self.constraint_g is None:
            return np.inf, "", 0.0
        t = np.linspace(0.0, self.problem.T, self.settings["check_points"])
        params = np.concatenate([sinusoid.as_vector(), fixed])
        g = np.asarray(self.constraint_g(t[None, :], np.repeat(params[:, None], len(t), 1))[0])
        g = np.where(np.isfinite(g), g, -np.inf)
        i, j = np.unravel_index(np.argmin(g), g.shape)
        return float(g[i, j]), self.problem.constraints.names()[i], float(t[j])

    def _dense_check(self, sinusoid: Sinusoid, z0, chart) -> bool:
        """The domain function on a dense grid, z(t) evaluated in closed form by numpy."""
        t = np.linspace(0.0, self.problem.T, self.settings["check_points"])
        zf, vf = path(t, sinusoid.as_vector(), z0, lib=np, drift=self.steering.drift)
        x, _ = self.steering.from_family(zf, vf)
        dom = np.asarray(self.chart_check(np.vstack(x), chart[:, None])[0]).ravel()
        return bool(np.all(np.isfinite(dom)) and dom.min() >= self.settings["margin"])

    def plan(self) -> PlanOutcome:
        pb, s, fb = self.problem, self.settings, self.fb
        f = fb.functions
        x0 = np.array(f["phi"](pb.q0)).ravel()
        xd = np.array(f["phi"](pb.qd)).ravel()
        z0, zd = self.steering.to_family(x0), self.steering.to_family(xd)
        c0, cd = fb.chart_of(pb.q0), fb.chart_of(pb.qd)
        dom0, domd = float(f["domain"](x0, c0)), float(f["domain"](xd, cd))
        if not np.array_equal(c0, cd) or min(dom0, domd) <= 0:
            return self._refuse(f"the start and the goal lie on different sides of the set "
                                f"where the feedback {fb.name} is undefined (it needs "
                                f"{fb.domain}): every path from one to the other crosses it. "
                                f"What may help: split the task there, or plan with lji or "
                                f"ipopt, which do not use the normal form")
        if min(dom0, domd) < s["margin"]:
            which = "start" if dom0 < s["margin"] else "goal"
            return self._refuse(f"the {which} lies within the margin of the set where "
                                f"{fb.domain} fails (domain function {min(dom0, domd):.3g} < "
                                f"margin = {s['margin']:g}). What may help: lower 'margin'")
        fixed = np.concatenate([z0, c0])
        best = self._search(z0, zd, fixed)
        free = self._search(z0, zd, fixed, constrained=False) \
            if best is None and self.constraint_g is not None else None
        if free is not None:
            g, name, when = self._worst_constraint(free[0], fixed)
            self.log("sinusoid: no admissible sinusoid meets the constraints")
            how = (f"violates {name} by {-g:.3g}" if np.isfinite(g) else
                   f"makes {name} not a number (it cannot be evaluated there)")
            return PlanOutcome(Status.INFEASIBLE, f"every sinusoid that stays in the chart "
                               f"violates a constraint: the least-energy one (harmonic "
                               f"{free[1]}) {how} at t = {when:.3g}. "
                               f"What may help: loosen {name}, or plan with ipopt", None)
        if best is None:
            return self._refuse(f"every sinusoid tried (harmonics 1 to {s['harmonics']}, "
                                f"{s['grid']} amplitudes per harmonic) comes within the margin "
                                f"{s['margin']:g} of the set where {fb.domain} fails, where "
                                f"the feedback is undefined: this family cannot reach the goal "
                                f"inside the chart. What may help: raise 'harmonics' or "
                                f"'grid', lower 'margin', or plan with lji or ipopt")
        sinusoid, k, energy = best
        params = np.concatenate([sinusoid.as_vector(), fixed])
        control = controls.Control(np.array([0.0, pb.T]), params[None, :], self.signal,
                                   "sinusoid")
        tt = np.linspace(0.0, pb.T, 401)
        z, v, q = (np.asarray(a) for a in self.sampled(tt[None, :], np.repeat(params[:, None], 401,
                                                                            axis=1)))
        dom = np.asarray(self.chart_check(z, c0[:, None])[0]).ravel()
        self.log(f"sinusoid: {k} loop(s) of the normal form (harmonic k = {k}), planned "
                 f"energy {energy:.6e}; closest to the chart boundary: domain function "
                 f"{dom.min():.3g} (margin {s['margin']:g}); parameters in result.json "
                 f"(extra.sinusoid)")
        extra = {"normal_form": fb.target.name, "feedback": fb.name, "harmonic": k,
                 "sinusoid": dict(zip(("a0", "a", "b0", "b", "omega"),
                                      sinusoid.as_vector().tolist())),
                 "z_start": x0.tolist(), "z_goal": xd.tolist(),
                 "min_domain_along_path": float(dom.min()),
                 "planned": {"t": tt.tolist(), "z": z.T.tolist(), "v": v.T.tolist(),
                             "q": q.T.tolist()}}
        return PlanOutcome(Status.SOLVED, f"closed-form sinusoid, harmonic {k}", control, 0,
                           [{"iteration": 0, "planned_energy": energy}],
                           float(np.linalg.norm(q[:, -1] - pb.qd)), extra)

    def _refuse(self, message: str) -> PlanOutcome:
        self.log("sinusoid: no admissible sinusoid (chart_boundary)")
        return PlanOutcome(Status.CHART_BOUNDARY, message, None)


def _batched(f: ca.Function):
    """``f`` on many points at once: replayed with numpy where possible (several times
    faster than CasADi's point-by-point virtual machine), else ``f.map``."""
    try:
        return NumpyFunction(f)
    except ValueError:
        def mapped(*args):
            points = max(np.atleast_2d(a).shape[1] for a in args)
            out = f.map(points)(*args)
            return [np.array(o) for o in (out if isinstance(out, tuple) else [out])]
        return mapped
