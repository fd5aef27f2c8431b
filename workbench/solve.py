"""The driver: validate -> applies? -> build -> plan -> verify -> :class:`PlanResult`.

One function, :func:`solve`, runs the contract of :mod:`workbench.planners.base` for
any registered planner and times each phase.  Every number in the result comes from
the independent re-simulation (:mod:`workbench.verify`), never from the planner.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from .errors import InputError
from .planners import PLANNERS, planner_class
from .problem import Problem
from .quality import plan_warnings
from .results import PlanResult
from .status import Status
from .verify import verify, violations


def solve(problem: Problem, solver: str | None = None, settings: dict | None = None,
          log: Callable[[str], None] | None = None) -> PlanResult:
    """Plan a motion for ``problem`` and verify it.

    Parameters
    ----------
    solver : str, optional
        Planner name; defaults to the problem's ``solver.name``.
    settings : dict, optional
        Planner settings; default: the problem's settings for that planner
        (``solver.settings`` or ``planner_settings``), else the planner's defaults.
    log : callable, optional
        Receives progress lines; silent by default.

    Bad input raises :class:`~workbench.errors.InputError` before any work; every other
    outcome, a planner that does not apply included, is a result with a status.
    """
    log = log or (lambda line: None)
    name = solver or problem.solver
    if not name:
        raise InputError("solver: the problem names no planner; add 'solver: {name: ipopt}' "
                         f"or pass --solver (known: {', '.join(sorted(PLANNERS))})")
    cls = planner_class(name)
    if settings is None:
        settings = dict(problem.settings.get(name, {}))
    checked = cls.schema.validate(settings, "solver.settings")
    cls.check_settings(checked, problem, "solver.settings")
    reason = cls.applies(problem)
    if reason:
        return PlanResult(Status.NOT_APPLICABLE, reason, problem, name, checked, None, None,
                          0, {}, [], None, {})
    planner = cls(problem, checked, log, lambda other: solve(problem, solver=other))
    times = {}
    t0 = time.perf_counter()
    planner.build()
    times["build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    outcome = planner.plan()
    times["solve"] = time.perf_counter() - t0
    verification = None
    status, message = outcome.status, outcome.message
    if outcome.control is not None:
        t0 = time.perf_counter()
        try:
            verification = verify(problem, outcome.control)
        except RuntimeError as exc:          # CVODES gives up on a control that blows up
            verification = None
            if status.success:
                status = Status.NOT_VERIFIED
            message += f" (re-simulation failed: {str(exc).splitlines()[-1][:200]})"
        times["verify"] = time.perf_counter() - t0
        err = np.inf if verification is None else verification.endpoint_error
        if status.success and not err <= problem.tolerance:
            status = Status.NOT_VERIFIED
            message = (f"the planner reported convergence but the independent re-simulation "
                       f"ends {err:.3e} from the goal (tolerance {problem.tolerance:g}); "
                       f"{cls.refine_hint}, or loosen 'tolerance'")
        broken = violations(problem, verification) if verification is not None else []
        if status.success and broken:
            status = Status.NOT_VERIFIED
            worst = min(broken, key=lambda m: m["margin"])
            message = (f"the re-simulated motion violates {len(broken)} constraint(s): "
                       f"{worst['constraint']} by {-worst['margin']:.3e} at t = "
                       f"{worst['time']:.3g} (tolerance {problem.constraints.tolerance:g})")
    result = PlanResult(status, message, problem, name, checked, outcome.control, verification,
                        outcome.iterations, times, outcome.history,
                        outcome.planner_endpoint_error, outcome.extra)
    if status.success:                   # the quality checks count as verification time
        t0 = time.perf_counter()
        result.warnings = plan_warnings(result)
        times["verify"] += time.perf_counter() - t0
    return result
