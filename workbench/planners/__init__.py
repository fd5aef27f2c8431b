"""Planners, registered by the name a problem file gives under ``solver.name``.

Each planner is a module or a package of its own holding its mathematics:
:mod:`.ipopt` (multiple shooting), :mod:`.lji` (the homotopy (18) and its collocation,
inverses and constrained step), :mod:`.sinusoid` (closed forms on a normal form) and
:mod:`.portfolio` (``best``: the least-objective verified plan of the others from seeded starts).
"""

from .base import PLANNERS, PlanOutcome, Planner, planner_class, register
from . import ipopt, lji, portfolio, sinusoid  # noqa: F401  (register ipopt, lji, lji_energy, best, sinusoid)

__all__ = ["PLANNERS", "PlanOutcome", "Planner", "planner_class", "register"]
