"""Small models with closed-form answers, built the same way as the shipped ones."""

import casadi as ca
import numpy as np

from workbench import controls
from workbench.models.base import ControlAffineSystem, symbols
from workbench.problem.task import Problem


def double_integrator() -> ControlAffineSystem:
    """x' = v, v' = u: the minimum of int u^2 from (0, 0) to (1, 0) in T = 1 is 12."""
    q = symbols(("x", "v"))
    u = symbols(("a",))
    return ControlAffineSystem("double_integrator", q, u, ca.vertcat(q[1], 0),
                               ca.SX(np.array([[0.0], [1.0]])), ("x", "v"), ("a",))


def problem_for(model, q0, qd, T, u0, solver="ipopt", settings=None, tolerance=1e-8):
    return Problem(model.name, "", model, float(T), np.asarray(q0, float), np.asarray(qd, float),
                   controls.fourier(T, u0), tolerance, 1e-8, solver, {solver: settings or {}})
