"""Independent verification of a plan and the metrics every result carries.

The planner's control is re-simulated by CVODES at tolerance 1e-13 (see
:mod:`workbench.dynamics.simulate`); the endpoint error, control energy and trajectories in
a result come from this re-simulation, never from the planner's own scheme.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..models import ControlAffineSystem
from ..models.base import DomainMargin, domain_margin
from ..dynamics.controls import Control
from ..dynamics.jacobian import lyapunov_rate
from ..dynamics.simulate import simulate
from .margins import constraint_margins

if TYPE_CHECKING:
    from ..problem.task import Problem


@dataclass(frozen=True)
class Verification:
    """Re-simulated trajectory and metrics of a control.

    Attributes
    ----------
    t : ndarray, shape (K,)
    q : ndarray, shape (K, n)
    u : ndarray, shape (K, m)
        The control sampled at ``t`` (right limits at breakpoints).
    endpoint_error : float
        The distance of q(T) to the goal, the model's ``goal_error``: |q(T) - qd|, or with
        an attitude quaternion the joints' distance and the angle between the attitudes.
    energy : float
        int_0^T |u|^2 dt.
    state_energy : float
        int_0^T |q'|^2 dt, the energy of the state trajectory.
    path_length : float or None
        Length int |(x', y')| dt of the planar point the model declares as its ``path``
        role (for the SRC the end effector (x_e, y_e)); None if it declares none.
    margins : list of dict
        Per constraint of the problem: the smallest g >= 0 over the whole motion and when,
        found by :mod:`workbench.verification.margins` independently of the planner's grid
        (``path_length`` for a length budget: budget - length).
    gramian : ndarray, shape (n, n)
        The Gram matrix (12) of the plan, W' = A W + W A^T + B B^T integrated with the
        state (see :mod:`workbench.dynamics.jacobian`).
    domain : DomainMargin or None
        How close the motion comes to where the model is not defined, and where it
        crosses it (:func:`workbench.models.base.domain_margin`).
    objective : float or None
        The problem's objective J (:mod:`workbench.problem.objective`) of the re-simulated
        motion: its weighted energy, T and path length.
    """
    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    endpoint_error: float
    energy: float
    state_energy: float
    path_length: float | None
    margins: list = field(default_factory=list)
    gramian: np.ndarray | None = None
    domain: DomainMargin | None = None
    objective: float | None = None

    @property
    def endpoint(self) -> np.ndarray:
        return self.q[-1]


def verify(problem: "Problem", control: Control, samples: int | None = None) -> Verification:
    """Re-simulate ``control`` from q0 and measure it against the goal.

    ``samples`` output points per control segment; by default at least 8, and enough for
    about 800 points over the horizon.  Constraint margins are searched between them
    (:func:`~workbench.verification.margins.constraint_margins`).
    """
    if samples is None:
        samples = max(8, int(np.ceil(800 / control.segments)))
    model, n = problem.model, problem.model.n
    x0 = np.concatenate([problem.q0, [0.0, 0.0], np.zeros(n * n)])
    t, x = simulate(_augmented(model), control, x0, samples)
    q = x[:, :n]
    W = x[-1, n + 2:].reshape(n, n, order="F")
    u = control(t)
    err = problem.goal.error(q[-1])
    length = float(x[-1, model.n + 1]) if "path" in model.roles else None
    cons = problem.constraints
    found = constraint_margins(cons, model, control, t, q, samples, cons.tolerance)
    if cons.path_length is not None:
        found.append({"constraint": f"path length <= {cons.path_length:g}",
                      "margin": cons.path_length - length, "time": float(t[-1])})
    energy, objective = control.energy(), problem.objective
    weighted = energy if objective.control_weights is None else \
        control.energy(weights=objective.weights(model.m))
    return Verification(t, q, u, err, energy, float(x[-1, n]), length, found,
                        0.5 * (W + W.T), domain_margin(model, q),
                        objective.value(weighted, float(t[-1]), length))


def violations(problem: "Problem", verification: Verification) -> list[dict]:
    """The constraints the verified trajectory violates by more than their tolerance, or
    that cannot be evaluated somewhere on it (margin NaN)."""
    tol = problem.constraints.tolerance
    return [m for m in verification.margins if not m["margin"] >= -tol]


def worst_violation(broken: list[dict]) -> dict:
    """The violation to report first: one that cannot be evaluated, else the deepest."""
    return min(broken, key=lambda m: -np.inf if np.isnan(m["margin"]) else m["margin"])


def describe_violation(m: dict) -> str:
    """One violation in words: 'keep_out by 3.4e-04 at t = 4.12'."""
    if np.isnan(m["margin"]):
        return f"{m['constraint']} is not a number at t = {m['time']:.4g} ({m['note']})"
    return f"{m['constraint']} by {-m['margin']:.3e} at t = {m['time']:.4g}"


def named_expression(model: ControlAffineSystem, name: str) -> ca.SX:
    """A state or output of the model by name, with numerical parameters."""
    if name in model.state_names:
        return model.q[model.state_index(name)]
    return model.substitute_parameters(model.outputs[name])


@lru_cache(maxsize=32)
def _augmented(model: ControlAffineSystem) -> ca.Function:
    """(q, E, L, W)' = (f + G u, |q'|^2, |(x', y')|, A W + W A^T + B B^T): metrics and the
    Gram matrix (12) integrated with the state, (x, y) the point the model declares as
    its ``path``.  One CVODES pass for all of them: its cost is mostly per segment."""
    qdot = model.rhs
    rate = ca.SX(0)
    if "path" in model.roles:
        point = ca.vertcat(*[named_expression(model, k) for k in model.roles["path"]])
        v = ca.mtimes(ca.jacobian(point, model.q), qdot)
        rate = ca.sqrt(ca.sumsqr(v) + 1e-24)        # smooth where the point stops
    W = ca.SX.sym("W", model.n, model.n)
    x = ca.vertcat(model.q, ca.SX.sym("E"), ca.SX.sym("L"), ca.vec(W))
    return ca.Function("verify_rhs", [x, model.u],
                       [ca.vertcat(qdot, ca.sumsqr(qdot), rate, ca.vec(lyapunov_rate(model, W)))])
