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

import sys
import types
from importlib import import_module

EXPORTS = {
    "InputError": "inputs.errors", "ModelError": "inputs.errors", "NhplanError": "inputs.errors",
    "ProblemError": "inputs.errors", "PLANNERS": "planners", "Status": "planners.status",
    "Problem": "problem", "PlanResult": "results", "Trajectory": "results",
    "load_result": "results", "load_problem": "solve", "problem_from_dict": "solve",
    "RunDatabase": "storage.run_database", "open_runs": "storage.run_database",
}
"""Each public name and the module (under ``workbench``) it comes from, imported when first
asked for: ``import workbench.cli`` costs little more than Python itself, and each command
imports only what it uses (issue 22; ``tests/test_startup.py``).  ``controls`` (the module
:mod:`workbench.dynamics.controls`) and ``solve`` (the function) are handled apart."""

PLOTS = ("plot_controls", "plot_energy_history", "plot_homotopy_error", "plot_orientation",
         "plot_path", "plot_robot", "plot_states")


def __getattr__(name):
    """The public names, each imported from its module when first asked for; the plot
    helpers of :mod:`workbench.report` (matplotlib) likewise."""
    if name in EXPORTS:
        value = getattr(import_module(f".{EXPORTS[name]}", __name__), name)
    elif name == "controls":
        value = import_module(".dynamics.controls", __name__)
    elif name in PLOTS:
        value = getattr(import_module(".report", __name__), name)
    else:
        raise AttributeError(f"module 'workbench' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *EXPORTS, *PLOTS, "controls", "solve"})


class _Package(types.ModuleType):
    """``workbench.solve`` is the function :func:`workbench.solve.solve`, as when this package
    imported it eagerly: importing the submodule binds the module to the package's attribute,
    which this property sets aside (a value assigned by hand, as a test's monkeypatch does,
    is kept and returned)."""

    @property
    def solve(self):
        if "_solve" in self.__dict__:
            return self.__dict__["_solve"]
        return import_module(".solve", self.__name__).solve

    @solve.setter
    def solve(self, value):
        if isinstance(value, types.ModuleType) and value.__name__ == f"{self.__name__}.solve":
            return                      # the import system binding the submodule
        self.__dict__["_solve"] = value

    @solve.deleter
    def solve(self):
        self.__dict__.pop("_solve", None)


sys.modules[__name__].__class__ = _Package


__all__ = [*PLOTS, "InputError", "ModelError", "NhplanError", "ProblemError", "PLANNERS", "PlanResult",
           "Status", "Trajectory", "controls", "load_result", "solve", "Problem", "load_problem",
           "problem_from_dict", "RunDatabase", "open_runs"]
