"""Planners, registered by the name a problem file gives under ``solver.name``.

Each planner is a module or a package of its own holding its mathematics:
:mod:`.ipopt` (multiple shooting), :mod:`.lji` (the homotopy (18) and its collocation,
inverses and constrained step), :mod:`.sinusoid` (closed forms on a normal form) and
:mod:`.portfolio` (``best``: the least-objective verified plan of the others from seeded starts)
and :mod:`.ompl_seed` (OMPL's geometric path as the seed of a local planner).
"""

from .base import PLANNERS, PlanOutcome, Planner, planner_class, register
from . import ipopt, lji, ompl_seed, portfolio, sinusoid  # noqa: F401  (register them all)

__all__ = ["PLANNERS", "PlanOutcome", "Planner", "planner_class", "register"]
