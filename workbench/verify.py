"""Independent verification of a plan and the metrics every result carries.

The planner's control is re-simulated by CVODES at tolerance 1e-13 (see
:mod:`workbench.simulate`); the endpoint error, control energy and trajectories in
a result come from this re-simulation, never from the planner's own scheme.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controls import Control
from .problem import Problem
from .simulate import simulate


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
        |q(T) - qd|, Euclidean norm.
    energy : float
        int_0^T |u|^2 dt.
    """
    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    endpoint_error: float
    energy: float

    @property
    def endpoint(self) -> np.ndarray:
        return self.q[-1]


def verify(problem: Problem, control: Control, samples: int | None = None) -> Verification:
    """Re-simulate ``control`` from q0 and measure it against the goal.

    ``samples`` output points per control segment; by default enough for about
    400 points over the horizon.
    """
    if samples is None:
        samples = max(1, int(np.ceil(400 / control.segments)))
    t, q = simulate(problem.model.dynamics, control, problem.q0, samples)
    u = control(t)
    err = float(np.linalg.norm(q[-1] - problem.qd))
    return Verification(t, q, u, err, control.energy())
