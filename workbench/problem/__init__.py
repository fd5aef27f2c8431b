"""A task: model, start, goal, horizon, initial control and constraints (:mod:`.task`,
:mod:`.constraints`).  No planner is imported here; the driver checks planner names and
settings where they are used (:func:`workbench.solve.load_problem`)."""

from .constraints import Constraints, PathConstraint
from .task import Problem, read_problem, problem_from_dict

__all__ = ["Constraints", "PathConstraint", "Problem", "problem_from_dict", "read_problem"]
