"""The objective a plan is judged by, and a free final time (``objective:``, ``horizon:``).

    J(u, T) = w_E int_0^T u^T R u dt + w_T T + w_L L,

a weighted sum of the control energy with R = diag(r) by control name (the paper's
int |u|^2 dt is w_E = 1, R = I), the final time T (with a free horizon) and the length L of
the model's ``path`` point.  Problem file::

    objective: {energy: {weight: 1, R: {v: 1, omega: 0.25}}, time: 0.5, path_length: 2}
    horizon: {min: 1, max: 10, initial: 4}        # free final time; or a number: fixed

``objective: time`` is short for ``{time: 1}``, ``objective: energy`` the default.

A planner declares what it can minimise (:attr:`Planner.minimises`, the terms ``energy``,
``weighted_energy``, ``time``, ``path_length``; None for a planner that finds a plan but
minimises nothing) and whether it can choose T (:attr:`Planner.chooses_horizon`);
:func:`refusal` says why one cannot honour a problem's objective.  The value of J is
computed from the independent re-simulation (:mod:`workbench.verification.verify`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..inputs.errors import ProblemError
from ..inputs.validation import check_keys, nonnegative_number, positive_number

TERMS = ("energy", "time", "path_length")


@dataclass(frozen=True)
class Horizon:
    """T fixed (lower == upper) or free in [lower, upper], starting from ``initial``."""
    initial: float
    lower: float
    upper: float

    @property
    def free(self) -> bool:
        return self.upper > self.lower


@dataclass(frozen=True)
class Objective:
    """Weights of the terms of J and the control weights r (R = diag(r))."""
    energy: float = 1.0
    control_weights: tuple[float, ...] | None = None
    time: float = 0.0
    path_length: float = 0.0

    @property
    def is_default(self) -> bool:
        """The paper's int |u|^2 dt."""
        return (self.energy == 1.0 and self.control_weights is None and self.time == 0.0
                and self.path_length == 0.0)

    @property
    def terms(self) -> set[str]:
        """What a planner must minimise: ``energy`` or ``weighted_energy``, ``time``,
        ``path_length`` (those with a positive weight)."""
        out = set()
        if self.energy > 0:
            out.add("energy" if self.control_weights is None else "weighted_energy")
        if self.time > 0:
            out.add("time")
        if self.path_length > 0:
            out.add("path_length")
        return out

    def weights(self, m: int) -> np.ndarray:
        """r, shape (m,): the diagonal of R (ones by default)."""
        return np.ones(m) if self.control_weights is None else np.array(self.control_weights)

    def value(self, weighted_energy: float, T: float, length: float | None) -> float:
        """J from its parts (the energy already weighted by R)."""
        total = self.energy * weighted_energy + self.time * T
        if self.path_length > 0:
            total += self.path_length * (np.nan if length is None else length)
        return float(total)

    def describe(self, control_names=()) -> str:
        """J in words, e.g. '∫ uᵀRu dt (R = diag(v 1, omega 0.25)) + 0.5 T'."""
        parts = []
        if self.energy > 0:
            energy = "∫|u|² dt" if self.control_weights is None else "∫ uᵀRu dt"
            if self.control_weights is not None:
                energy += " (R = diag(" + ", ".join(
                    f"{n} {w:g}" for n, w in zip(control_names, self.control_weights)) + "))"
            parts.append(energy if self.energy == 1 else f"{self.energy:g} {energy}")
        if self.time > 0:
            parts.append("T" if self.time == 1 else f"{self.time:g} T")
        if self.path_length > 0:
            parts.append("path length" if self.path_length == 1
                         else f"{self.path_length:g} path length")
        return " + ".join(parts)


def horizon_from(value: Any) -> Horizon:
    """``horizon: 20`` (fixed) or ``{min: 5, max: 40, initial: 20}`` (free; initial: the
    midpoint by default)."""
    if not isinstance(value, Mapping):
        T = positive_number(value, "horizon")
        return Horizon(T, T, T)
    check_keys(value, ("min", "max", "initial"), "horizon", required=("min", "max"))
    lower = positive_number(value["min"], "horizon.min")
    upper = positive_number(value["max"], "horizon.max")
    if not upper > lower:
        raise ProblemError(f"horizon: max ({upper:g}) must exceed min ({lower:g}); for a "
                           f"fixed horizon give one number, e.g. horizon: {lower:g}")
    initial = positive_number(value.get("initial", 0.5 * (lower + upper)), "horizon.initial")
    if not lower <= initial <= upper:
        raise ProblemError(f"horizon.initial: {initial:g} lies outside [min, max] = "
                           f"[{lower:g}, {upper:g}]")
    return Horizon(initial, lower, upper)


def objective_from(value: Any, model, horizon: Horizon) -> Objective:
    """Validate ``objective:`` against the model (control names, its ``path`` point) and
    the horizon (a time term needs a free one)."""
    if value is None:
        return Objective()
    if isinstance(value, str):
        if value not in TERMS:
            raise ProblemError(f"objective: unknown term {value!r} (known: {', '.join(TERMS)});"
                               f" or a mapping of weights, e.g. {{energy: 1, time: 0.5}}")
        value = {value: 1.0}
    if not isinstance(value, Mapping):
        raise ProblemError("objective: expected a term (energy, time, path_length) or a "
                           "mapping term -> weight, e.g. {energy: 1, time: 0.5}")
    check_keys(value, TERMS, "objective")
    weights = {"energy": 0.0, "time": 0.0, "path_length": 0.0}
    control_weights = None
    for term, w in value.items():
        if term == "energy" and isinstance(w, Mapping):
            check_keys(w, ("weight", "R"), "objective.energy")
            control_weights = _control_weights(w.get("R"), model)
            w = w.get("weight", 1.0)
        weights[term] = nonnegative_number(w, f"objective.{term}")
    if not any(v > 0 for v in weights.values()):
        raise ProblemError("objective: every weight is 0; give at least one term a positive "
                           "weight")
    if weights["time"] > 0 and not horizon.free:
        raise ProblemError(f"objective.time: the horizon is fixed ({horizon.initial:g}); give "
                           f"horizon: {{min: .., max: ..}} to let the planner choose T")
    if weights["path_length"] > 0 and "path" not in model.roles:
        raise ProblemError(f"objective.path_length: model {model.name} declares no path point "
                           f"(roles: {{path: [x, y]}}) whose length could be measured")
    return Objective(weights["energy"], control_weights, weights["time"],
                     weights["path_length"])


def _control_weights(value: Any, model) -> tuple[float, ...] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ProblemError(f"objective.energy.R: expected a mapping control -> positive weight "
                           f"(controls: {', '.join(model.control_names)}), got {value!r}")
    check_keys(value, model.control_names, "objective.energy.R")
    return tuple(positive_number(value[n], f"objective.energy.R.{n}") if n in value else 1.0
                 for n in model.control_names)


def refusal(objective: Objective, horizon: Horizon, minimises, chooses_horizon: bool,
            planner: str) -> str | None:
    """Why a planner that minimises ``minimises`` (None: nothing, a feasibility planner)
    cannot honour the objective and horizon (None: it can)."""
    if horizon.free and not chooses_horizon:
        return (f"{planner} plans on a fixed horizon and the problem leaves T free in "
                f"[{horizon.lower:g}, {horizon.upper:g}]; fix the horizon or use a planner "
                f"that chooses T")
    if minimises is None:
        return None
    missing = sorted(objective.terms - set(minimises))
    if missing:
        return (f"{planner} does not minimise {', '.join(missing)} (it minimises "
                f"{', '.join(sorted(minimises))}); the objective asks for "
                f"{objective.describe()}")
    return None
