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

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..dynamics.controls import Control, refine
from ..inputs.errors import InputError
from .estimation import Estimator
from .lqr import Gains, tracking_gains
from .plant import BIG, plant_segment
from .perturbation import Perturbation



@dataclass
class Run:
    """One execution: the end state, its error to the goal, the control energy, the states
    at the sample times (for funnels), and the parameters the closed loop estimated (name
    -> value at T; empty without an estimate); a run whose plant the integrator could not
    follow (it blew up) has ``diverged``, error and energy inf; ``replans``: the re-plans it
    made and how many of them gave no verified plan."""
    end: np.ndarray
    error: float
    energy: float
    t: np.ndarray
    q: np.ndarray
    estimated: dict = field(default_factory=dict)
    commands: list = field(default_factory=list)
    diverged: bool = False
    replans: tuple[int, int] = (0, 0)


@dataclass
class _Plan:
    """The plan the controller follows from ``start`` on: its control (local time) and the
    gains along it of the samples from ``first`` on."""
    control: Control
    start: float
    first: int
    gains: Gains
    offset: np.ndarray


class Tracker:
    """The plan, its gains and the plant's integrator, shared by every draw.

    With ``estimate`` (parameter names), the closed loop also estimates the error of those
    parameters from the measured states (:mod:`.estimation`) and adds the feedforward
    -Kp dp_hat that cancels its effect to first order (:func:`.lqr.tracking_gains`).

    With ``replan_every`` = k > 0 and a ``replanner`` (a planner name), the closed loop also
    re-plans every k samples from the measured state to the goal on the model with the
    estimated parameters (the nominal model without ``estimate``; the rest of the current
    plan as its initial control), and follows the new plan with its own gains: a receding
    horizon that corrects what the linearisation cannot.
    """

    def __init__(self, problem, control: Control, rate: float, Q=None, R=None, Qf=None,
                 tol: float = 1e-10, replan_every: int = 0, replanner: str | None = None,
                 estimate: tuple[str, ...] = ()):
        if not (rate > 0 and problem.T * rate <= 100000):
            raise InputError(f"--rate: give the controller's sample rate in Hz, > 0 and at "
                             f"most {100000 / problem.T:g} (100 000 samples over the horizon)")
        if replan_every < 0 or (replan_every and not replanner):
            raise InputError("--replan-every: a whole number >= 0, with --replan PLANNER")
        self.problem, self.tol, self.rate = problem, tol, rate
        self.weights = (Q, R, Qf)
        unknown = [name for name in estimate if name not in problem.model.parameter_values]
        if unknown:
            raise InputError(f"--estimate: {', '.join(unknown)} is not a parameter of "
                             f"{problem.model.name}; give some of "
                             f"{', '.join(problem.model.parameter_values) or '(none)'}")
        self.estimate = tuple(estimate)
        count = max(1, int(round(problem.T * rate)))
        self.times = np.linspace(0.0, problem.T, count + 1)[:-1]
        self.period = problem.T / count
        self.gains = tracking_gains(problem, control, self.times, Q, R, Qf, tol, self.estimate)
        self.control = control
        self.replan_every, self.replanner = replan_every, replanner
        self.replans = self.replan_failures = 0

    @property
    def K(self) -> np.ndarray:
        """The plan's state-error gains at the sample times, shape (N, m, n)."""
        return self.gains.K

    @property
    def q_nominal(self) -> np.ndarray:
        """The plan's states at the sample times and at T, shape (N + 1, n)."""
        return self.gains.q_nominal

    def run(self, perturbation: Perturbation, k: int | None, closed: bool,
            record: bool = False) -> Run:
        """Draw k of the perturbation (None: the nominal plant), open or closed loop; with
        ``record``, the run's ``commands`` list what the plant was sent, piece by piece:
        (t0, t1, plan control, its start time, held correction), u = plan(t - start) + v
        before the actuators' limits (for an independent re-simulation)."""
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
        plan = _Plan(self.control, 0.0, 0, self.gains, np.zeros(len(self.estimate)))
        x = np.concatenate([pb.q0 + offset, [0.0]])
        v_now = v_next = np.zeros(model.m)
        states, commands = [], []
        before = (self.replans, self.replan_failures)
        estimate = Estimator(model, self.estimate, self.gains.scale, self.tol)
        estimating = closed and bool(self.estimate)
        command = np.zeros(model.m)
        for a in range(0, count, step):
            b = min(a + step, count)
            t_end = pb.T if b == count else self.times[b]
            local = self.times[a:b] - plan.start
            acts = np.r_[local, local + d] if d > 0 else local
            fine = refine(plan.control, np.r_[acts, t_end - plan.start])
            F = plant_segment(model, fine.function, self.tol)
            sample = a
            for j in range(fine.segments):
                t0, t1 = fine.breakpoints[j], fine.breakpoints[j + 1]
                if t0 < local[0] - 1e-12 or t1 > t_end - plan.start + 1e-12:
                    continue
                if sample < b and abs(t0 - local[sample - a]) < 1e-12:
                    states.append(x[:model.n].copy())
                    v_next = np.zeros(model.m)
                    if closed:
                        i, gains = sample - plan.first, plan.gains
                        if estimating:
                            estimate.measure(x[:model.n])
                        v_next = (-gains.K[i] @ (x[:model.n] - gains.q_nominal[i])
                                  - gains.Kp[i] @ (estimate.value - plan.offset))
                        command = v_next
                    if rng is not None and perturbation.control_noise is not None:
                        v_next = v_next + perturbation.control_noise.draw(rng, size=model.m)
                    if d == 0:
                        v_now = v_next
                    sample += 1
                elif d > 0 and sample > a and abs(t0 - (local[sample - a - 1] + d)) < 1e-12:
                    v_now = v_next
                p = np.concatenate([[t0, t1 - t0], fine.params[j], v_now, limit, params])
                try:
                    if estimating:
                        estimate.predict(fine.function, t0, t1 - t0, fine.params[j], command)
                    x = np.array(F(x0=x, p=p)["xf"]).ravel()
                except RuntimeError:          # CVODES gave up: the plant left every bound
                    return Run(np.full(model.n, np.nan), np.inf, np.inf, self.times,
                               np.array(states), {}, commands, True, self._since(before))
                if record:
                    commands.append((t0 + plan.start, t1 + plan.start, plan.control,
                                     plan.start, v_now.copy()))
            if b < count and step < count:
                plan = self._replan(x[:model.n], b, plan, estimate.value) or plan
        end = x[:model.n]
        believed = estimate.parameters() if estimating else None
        return Run(end, pb.goal.on(model).error(end), float(x[-1]), self.times,
                   np.array(states), {} if believed is None else
                   {name: float(believed[i]) for name, i in zip(self.estimate,
                                                                estimate.chosen)},
                   commands, False, self._since(before))

    def _since(self, before: tuple[int, int]) -> tuple[int, int]:
        return self.replans - before[0], self.replan_failures - before[1]

    def _replan(self, x: np.ndarray, b: int, plan: _Plan, estimate: np.ndarray) -> _Plan | None:
        """A plan from the measured state x at sample b to the goal, on the model with the
        estimated parameters (certainty equivalence; the nominal model without
        ``estimate``); None (keep the current plan) where the planner gives no verified
        plan."""
        from dataclasses import replace
        from ..dynamics import controls
        from ..solve import solve
        pb, t_b = self.problem, self.times[b]
        rest = self.times[b:] - t_b
        mid = self.times[b:] + 0.5 * self.period - plan.start
        warm = controls.piecewise_constant(np.r_[rest, pb.T - t_b], plan.control(mid))
        model, scale = pb.model, self.gains.scale
        model = model.with_parameters({name: model.parameter_values[name] + d
                                       for name, d in zip(self.estimate, estimate * scale)})
        sub = replace(pb, model=model, q0=np.asarray(x, float), T=pb.T - t_b,
                      initial_control=warm)
        self.replans += 1
        result = solve(sub, self.replanner, yardstick=False)
        if not result.success:
            self.replan_failures += 1
            return None
        gains = tracking_gains(sub, result.control, rest, *self.weights, self.tol,
                               self.estimate, scale)
        return _Plan(result.control, t_b, b, gains, estimate.copy())


def monte_carlo(tracker: Tracker, perturbation: Perturbation, draws: int | None = None) -> dict:
    """Every draw open and closed loop: the statistics of the end error and the added energy.

    Returns a mapping with ``open`` and ``closed`` (lists of Run), and ``table``
    (:func:`statistics`)."""
    count = perturbation.draws if draws is None else draws
    out = {"open": [], "closed": []}
    for k in range(count):
        out["open"].append(tracker.run(perturbation, k, closed=False))
        out["closed"].append(tracker.run(perturbation, k, closed=True))
    out["table"] = statistics(out, tracker.problem.tolerance, tracker.control.energy())
    return out


def statistics(runs: dict, tolerance: float, nominal_energy: float) -> dict:
    """Per loop (``open``, ``closed``: lists of Run): the median, p95 and largest end error,
    the share of runs within ``tolerance`` and the median control energy added to the
    plan's.  A run that diverged (error inf) counts as inf: the p95 is then the smallest
    error at or above 95 % of the runs."""
    table = {}
    for mode, found in runs.items():
        if mode not in ("open", "closed"):
            continue
        errors = np.array([r.error for r in found])
        method = "linear" if np.all(np.isfinite(errors)) else "inverted_cdf"
        table[mode] = {"median": float(np.percentile(errors, 50, method=method)),
                       "p95": float(np.percentile(errors, 95, method=method)),
                       "max": float(errors.max()),
                       "within_tolerance": float(np.mean(errors <= tolerance)),
                       "added_energy": float(np.percentile(
                           [r.energy - nominal_energy for r in found], 50, method=method))}
    return table
