"""nhplan: motion planning for non-holonomic robotic systems, built on CasADi.

The flow, one package per arrow (``docs/architecture.md``)::

    inputs -> models -> dynamics -> problem -> verification -> planners -> results
           -> solve (the driver) -> report -> study -> cli

>>> from workbench import load_problem, solve
>>> result = solve(load_problem("problems/src_paper.yaml"))        # doctest: +SKIP
>>> result.success, result.endpoint_error                          # doctest: +SKIP

In a notebook (``docs/notebook.md``): ``result.trajectory["theta1"]``, ``result.keys()``,
``result.to_dataframe()``, ``result.save(folder)``, ``load_result(folder)`` or
``load_result("runs.sqlite#17")``, ``open_runs("runs.sqlite").to_dataframe()``.
"""

from .inputs.errors import InputError, ModelError, NhplanError, ProblemError
from .planners import PLANNERS
from .planners.status import Status
from .problem import Problem
from .results import PlanResult, Trajectory, load_result
from .solve import load_problem, problem_from_dict, solve
from .storage.run_database import RunDatabase, open_runs
from .dynamics import controls

__all__ = ["InputError", "ModelError", "NhplanError", "ProblemError", "PLANNERS", "PlanResult",
           "Status", "Trajectory", "controls", "load_result", "solve", "Problem", "load_problem",
           "problem_from_dict", "RunDatabase", "open_runs"]
