"""nhplan: motion planning for non-holonomic robotic systems, built on CasADi.

The flow, one package per arrow (``docs/architecture.md``)::

    inputs -> models -> dynamics -> problem -> verification -> planners -> results
           -> solve (the driver) -> report -> study -> cli

>>> from workbench import load_problem, solve
>>> result = solve(load_problem("problems/src_paper.yaml"))        # doctest: +SKIP
>>> result.success, result.endpoint_error                          # doctest: +SKIP

In a notebook (``docs/notebook.md``): ``result.trajectory["theta1"]``, ``result.keys()``,
``result.to_dataframe()``, ``result.save(folder)``, ``load_result(folder)`` or
``load_result("runs.sqlite#17")``, ``open_runs("runs.sqlite").to_dataframe()``, and the
plot helpers ``plot_states(result, ax=None)``, ``plot_controls``, ``plot_path``,
``plot_robot``, ... (:mod:`workbench.report`; matplotlib is imported on first use, so
``import workbench`` stays quick and a notebook keeps its own backend).
"""

from .inputs.errors import InputError, ModelError, NhplanError, ProblemError
from .planners import PLANNERS
from .planners.status import Status
from .problem import Problem
from .results import PlanResult, Trajectory, load_result
from .solve import load_problem, problem_from_dict, solve
from .storage.run_database import RunDatabase, open_runs
from .dynamics import controls

PLOTS = ("plot_controls", "plot_energy_history", "plot_homotopy_error", "plot_orientation",
         "plot_path", "plot_robot", "plot_states")


def __getattr__(name):
    """The plot helpers of :mod:`workbench.report`, imported when first asked for."""
    if name in PLOTS:
        from . import report
        return getattr(report, name)
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")


__all__ = [*PLOTS, "InputError", "ModelError", "NhplanError", "ProblemError", "PLANNERS", "PlanResult",
           "Status", "Trajectory", "controls", "load_result", "solve", "Problem", "load_problem",
           "problem_from_dict", "RunDatabase", "open_runs"]
