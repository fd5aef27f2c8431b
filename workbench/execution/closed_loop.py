"""A plan executed on a perturbed plant, open loop and under sampled TV-LQR, Monte-Carlo.

The plant is the model with the drawn parameters, started at q0 plus the drawn offset.  The
command is the plan's control u*(t) plus a correction held over each sample interval
[t_k, t_k+1) (zero-order hold): v_k = -K(t_k) (x(t_k) - q*(t_k)) plus the drawn noise; with
a ``delay`` d the correction computed at t_k acts from t_k + d (latency, d below the sample
period).  Saturation clips the sum.  Open loop is the same plant with v = 0.  Everything is
integrated by CVODES, segment by segment, the parameters, the correction and the limits
being inputs of one integrator per model and plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..dynamics.controls import Control, refine
from ..inputs.errors import InputError
from .lqr import tracking_gains
from .perturbation import Perturbation

BIG = 1e30


@lru_cache(maxsize=16)
def _plant_segment(model, control_fn: ca.Function, tol: float):
    """[q; E] over one segment, s in [0, 1], t = t0 + s h, u = clip(u*(t) + v, -s, s),
    E' = |u|^2; inputs t0, h, the plan's segment parameters, v, the limits, the model's
    parameters."""
    n, m = model.n, model.m
    x = ca.SX.sym("x", n + 1)
    s, t0, h = ca.SX.sym("s"), ca.SX.sym("t0"), ca.SX.sym("h")
    pu = ca.SX.sym("pu", control_fn.size1_in(1))
    v, limit = ca.SX.sym("v", m), ca.SX.sym("limit", m)
    u = ca.fmin(ca.fmax(control_fn(t0 + s * h, pu) + v, -limit), limit)
    rhs = model.f_sym + ca.mtimes(model.G_sym, model.u)
    rhs = ca.substitute(ca.substitute(rhs, model.u, u), model.q, x[:n])
    dae = {"x": x, "t": s, "p": ca.vertcat(t0, h, pu, v, limit, model.params),
           "ode": h * ca.vertcat(rhs, ca.sumsqr(u))}
    return ca.integrator("plant", "cvodes", dae, 0.0, 1.0,
                         {"abstol": tol, "reltol": tol, "max_num_steps": 100000,
                          "disable_internal_warnings": True})


@dataclass
class Run:
    """One execution: the end state, its error to the goal, the control energy, and the
    states at the sample times (for funnels)."""
    end: np.ndarray
    error: float
    energy: float
    t: np.ndarray
    q: np.ndarray


@dataclass
class _Plan:
    """The plan the controller follows from ``start`` on: its control (local time), the
    gains and nominal states of the samples from ``first`` on."""
    control: Control
    start: float
    first: int
    K: np.ndarray
    q_nominal: np.ndarray


class Tracker:
    """The plan, its gains and the plant's integrator, shared by every draw.

    With ``replan_every`` = k > 0 and a ``replanner`` (a planner name), the closed loop also
    re-plans every k samples from the measured state to the goal on the nominal model (the
    rest of the current plan as its initial control), and follows the new plan with its own
    gains: a receding horizon that corrects what the linearisation cannot.
    """

    def __init__(self, problem, control: Control, rate: float, Q=None, R=None, Qf=None,
                 tol: float = 1e-10, replan_every: int = 0, replanner: str | None = None):
        if not (rate > 0 and problem.T * rate <= 100000):
            raise InputError(f"--rate: give the controller's sample rate in Hz, > 0 and at "
                             f"most {100000 / problem.T:g} (100 000 samples over the horizon)")
        if replan_every < 0 or (replan_every and not replanner):
            raise InputError("--replan-every: a whole number >= 0, with --replan PLANNER")
        self.problem, self.tol = problem, tol
        self.weights = (Q, R, Qf)
        count = max(1, int(round(problem.T * rate)))
        self.times = np.linspace(0.0, problem.T, count + 1)[:-1]
        self.period = problem.T / count
        self.K, self.q_nominal, self.P0 = tracking_gains(problem, control, self.times, Q, R, Qf,
                                                         tol)
        self.control = control
        self.replan_every, self.replanner = replan_every, replanner
        self.replans = self.replan_failures = 0

    def run(self, perturbation: Perturbation, k: int | None, closed: bool) -> Run:
        """Draw k of the perturbation (None: the nominal plant), open or closed loop."""
        pb, model = self.problem, self.problem.model
        if perturbation.delay >= self.period:
            raise InputError(f"delay: {perturbation.delay:g} s is not below the sample period "
                             f"{self.period:g} s; raise --rate or lower the delay")
        if k is None:
            values, offset, rng = dict(model.parameter_values), np.zeros(model.n), None
        else:
            draw = perturbation.draw(k, model)
            values = {**model.parameter_values, **draw.parameters}
            offset, rng = draw.initial_offset, draw.rng
        params = np.array([values[n] for n in model.parameter_values])
        limit = np.array([perturbation.saturation.get(n, BIG) for n in model.control_names])
        d = perturbation.delay
        count = len(self.times)
        step = self.replan_every if (closed and self.replan_every) else count
        plan = _Plan(self.control, 0.0, 0, self.K, self.q_nominal)
        x = np.concatenate([pb.q0 + offset, [0.0]])
        v_now = v_next = np.zeros(model.m)
        states = []
        for a in range(0, count, step):
            b = min(a + step, count)
            t_end = pb.T if b == count else self.times[b]
            local = self.times[a:b] - plan.start
            acts = np.r_[local, local + d] if d > 0 else local
            fine = refine(plan.control, np.r_[acts, t_end - plan.start])
            F = _plant_segment(model, fine.function, self.tol)
            sample = a
            for j in range(fine.segments):
                t0, t1 = fine.breakpoints[j], fine.breakpoints[j + 1]
                if t0 < local[0] - 1e-12 or t1 > t_end - plan.start + 1e-12:
                    continue
                if sample < b and abs(t0 - local[sample - a]) < 1e-12:
                    states.append(x[:model.n].copy())
                    v_next = np.zeros(model.m)
                    if closed:
                        i = sample - plan.first
                        v_next = -plan.K[i] @ (x[:model.n] - plan.q_nominal[i])
                    if rng is not None and perturbation.control_noise is not None:
                        v_next = v_next + perturbation.control_noise.draw(rng, size=model.m)
                    if d == 0:
                        v_now = v_next
                    sample += 1
                elif d > 0 and sample > a and abs(t0 - (local[sample - a - 1] + d)) < 1e-12:
                    v_now = v_next
                p = np.concatenate([[t0, t1 - t0], fine.params[j], v_now, limit, params])
                x = np.array(F(x0=x, p=p)["xf"]).ravel()
            if b < count and step < count:
                plan = self._replan(x[:model.n], b, plan) or plan
        end = x[:model.n]
        return Run(end, float(model.goal_error(end, pb.qd)), float(x[-1]), self.times,
                   np.array(states))

    def _replan(self, x: np.ndarray, b: int, plan: _Plan) -> _Plan | None:
        """A plan from the measured state x at sample b to the goal, on the nominal model;
        None (keep the current plan) where the planner gives no verified plan."""
        from dataclasses import replace
        from ..dynamics import controls
        from ..solve import solve
        pb, t_b = self.problem, self.times[b]
        rest = self.times[b:] - t_b
        mid = self.times[b:] + 0.5 * self.period - plan.start
        warm = controls.piecewise_constant(np.r_[rest, pb.T - t_b], plan.control(mid))
        sub = replace(pb, q0=np.asarray(x, float), T=pb.T - t_b, initial_control=warm)
        self.replans += 1
        result = solve(sub, self.replanner, yardstick=False)
        if not result.success:
            self.replan_failures += 1
            return None
        K, q_nominal, _ = tracking_gains(sub, result.control, rest, *self.weights, self.tol)
        return _Plan(result.control, t_b, b, K, q_nominal)


def monte_carlo(tracker: Tracker, perturbation: Perturbation, draws: int | None = None) -> dict:
    """Every draw open and closed loop: the statistics of the end error and the added energy.

    Returns a mapping with ``open`` and ``closed`` (lists of Run), and ``table``: per mode the
    median, p95 and largest end error, the share of runs within the task's tolerance and the
    median control energy added to the plan's."""
    count = perturbation.draws if draws is None else draws
    nominal_energy = tracker.control.energy()
    out = {"open": [], "closed": []}
    for k in range(count):
        out["open"].append(tracker.run(perturbation, k, closed=False))
        out["closed"].append(tracker.run(perturbation, k, closed=True))
    table = {}
    for mode, runs in out.items():
        errors = np.array([r.error for r in runs])
        table[mode] = {"median": float(np.median(errors)),
                       "p95": float(np.percentile(errors, 95)),
                       "max": float(errors.max()),
                       "within_tolerance": float(np.mean(errors <= tracker.problem.tolerance)),
                       "added_energy": float(np.median([r.energy - nominal_energy
                                                        for r in runs]))}
    out["table"] = table
    return out
