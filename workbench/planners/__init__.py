"""Planners, registered by the name a problem file gives under ``solver.name``.

Each planner is a module or a package of its own holding its mathematics:
:mod:`.ipopt` (multiple shooting), :mod:`.lji` (the homotopy (18) and its collocation,
inverses and constrained step), :mod:`.sinusoid` (closed forms on a normal form) and
:mod:`.portfolio` (``best``: the least-objective verified plan of the others from seeded starts)
and :mod:`.ompl_seed` (OMPL's geometric path as the seed of a local planner).  Each is
imported when its name is first looked up (``PLANNERS[name]``).
"""

from .base import PLANNERS, PlanOutcome, Planner, planner_class, register

for _name, _module in {"ipopt": "ipopt", "lji": "lji", "lji_energy": "lji",
                       "sinusoid": "sinusoid", "best": "portfolio",
                       "ompl_seed": "ompl_seed"}.items():
    PLANNERS.declare(_name, f"{__name__}.{_module}")

__all__ = ["PLANNERS", "PlanOutcome", "Planner", "planner_class", "register"]
