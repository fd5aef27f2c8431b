"""nhplan: motion planning for non-holonomic robotic systems, built on CasADi.

The flow:  problem file -> :class:`~workbench.problem.Problem` -> model -> planner ->
:class:`~workbench.results.PlanResult` -> independent verification -> files.

>>> from workbench import load_problem, solve
>>> result = solve(load_problem("problems/src_paper.yaml"))        # doctest: +SKIP
>>> result.success, result.endpoint_error                          # doctest: +SKIP
"""

from .errors import InputError, ModelError, NhplanError, ProblemError
from .planners import PLANNERS
from .problem import Problem, load_problem, problem_from_dict
from .results import PlanResult, Trajectory, load_result
from .solve import solve
from .status import Status

__all__ = ["InputError", "ModelError", "NhplanError", "ProblemError", "PLANNERS", "PlanResult",
           "Status", "Trajectory", "load_result", "solve", "Problem", "load_problem",
           "problem_from_dict"]
