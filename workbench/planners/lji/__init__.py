"""The Lagrangian Jacobian inverse homotopy (18): the planner (:mod:`.planner`), the
collocated end-point map (:mod:`.collocation`), the inverses (15)-(17) (:mod:`.inverses`)
and the step under constraints (:mod:`.constrained_step`)."""

from .planner import EnergyLJIPlanner, LJIPlanner

__all__ = ["EnergyLJIPlanner", "LJIPlanner"]
