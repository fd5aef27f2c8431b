"""The planner contract, the registry and the result every planner returns.

Contract (:func:`solve` runs it; a planner implements steps 2-3 only):

1. validate the planner's settings against its :class:`~workbench.validation.Schema`
   (bad input raises :class:`~workbench.errors.InputError` before any work);
2. ``build()``: construct the CasADi functions and solvers (timed as ``build``);
3. ``plan()``: compute a control and return a :class:`PlanOutcome` with the planner's
   own status (timed as ``solve``); a planner that fails returns ``success=False``,
   it does not raise;
4. verify: re-simulate the control with the independent integrator (timed as
   ``verify``); a plan whose verified endpoint error exceeds the problem's tolerance
   gets status ``not_verified`` and ``success=False``, whatever the planner said.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, ClassVar

import numpy as np

from ..controls import Control
from ..errors import InputError, ProblemError
from ..problem import Problem
from ..validation import Schema, did_you_mean
from ..verify import Verification, verify

PLANNERS: dict[str, type["Planner"]] = {}


def register(name: str):
    """Class decorator: make a planner available as ``solver: name``."""
    def decorate(cls):
        cls.name = name
        PLANNERS[name] = cls
        return cls
    return decorate


def planner_class(name: str) -> type["Planner"]:
    if name not in PLANNERS:
        raise ProblemError(f"solver: unknown planner {name!r} (known: {', '.join(sorted(PLANNERS))})"
                           f"{did_you_mean(name, PLANNERS)}")
    return PLANNERS[name]


@dataclass
class PlanOutcome:
    """What a planner's ``plan()`` returns before verification."""
    success: bool
    status: str
    message: str
    control: Control | None
    iterations: int = 0
    history: list[dict] = field(default_factory=list)
    planner_endpoint_error: float | None = None
    extra: dict = field(default_factory=dict)


class Planner:
    """Base class of planners; see the module docstring for the contract."""

    name: ClassVar[str] = ""
    schema: ClassVar[Schema] = Schema()
    refine_hint: ClassVar[str] = "refine the planner's discretisation"

    def __init__(self, problem: Problem, settings: dict, log: Callable[[str], None]):
        self.problem = problem
        self.settings = settings
        self.log = log

    @classmethod
    def applies(cls, problem: Problem) -> str | None:
        """Why this planner cannot plan ``problem`` (None: it can)."""
        return None

    def build(self) -> None:
        """Construct CasADi functions and solvers."""

    def plan(self) -> PlanOutcome:
        raise NotImplementedError


@dataclass
class PlanResult:
    """A verified plan (or a failed attempt) with the shared vocabulary.

    ``success`` is true only if the planner converged *and* the independent
    re-simulation reaches the goal within the problem's tolerance.
    """
    success: bool
    status: str
    message: str
    problem: Problem
    solver: str
    settings: dict
    control: Control | None
    verification: Verification | None
    iterations: int
    times: dict
    history: list[dict]
    planner_endpoint_error: float | None
    extra: dict

    @property
    def endpoint_error(self) -> float | None:
        return None if self.verification is None else self.verification.endpoint_error

    @property
    def energy(self) -> float | None:
        return None if self.verification is None else self.verification.energy

    def metrics(self) -> dict:
        v = self.verification
        return {
            "verified_endpoint_error": None if v is None else v.endpoint_error,
            "verified_endpoint": None if v is None else v.endpoint.tolist(),
            "planner_endpoint_error": self.planner_endpoint_error,
            "control_energy": None if v is None else v.energy,
            "state_energy": None if v is None else v.state_energy,
            "path_length": None if v is None else v.path_length,
            "tolerance": self.problem.tolerance,
        }


def solve(problem: Problem, solver: str | None = None, settings: dict | None = None,
          log: Callable[[str], None] | None = None) -> PlanResult:
    """Plan a motion for ``problem`` and verify it (the contract above).

    Parameters
    ----------
    solver : str, optional
        Planner name; defaults to the problem's ``solver.name``.
    settings : dict, optional
        Planner settings; default: the problem's settings for that planner
        (``solver.settings`` or ``planner_settings``), else the planner's defaults.
    log : callable, optional
        Receives progress lines; silent by default.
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
    planner = cls(problem, checked, log)
    times = {}
    t0 = time.perf_counter()
    planner.build()
    times["build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    outcome = planner.plan()
    times["solve"] = time.perf_counter() - t0
    verification = None
    success, status, message = outcome.success, outcome.status, outcome.message
    if outcome.control is not None:
        t0 = time.perf_counter()
        try:
            verification = verify(problem, outcome.control)
        except RuntimeError as exc:          # CVODES gives up on a control that blows up
            verification = None
            if success:
                success, status = False, "not_verified"
            message += f" (re-simulation failed: {str(exc).splitlines()[-1][:200]})"
        times["verify"] = time.perf_counter() - t0
        err = np.inf if verification is None else verification.endpoint_error
        if success and not err <= problem.tolerance:
            success, status = False, "not_verified"
            message = (f"the planner reported convergence but the independent re-simulation "
                       f"ends {err:.3e} from the goal (tolerance {problem.tolerance:g}); "
                       f"{cls.refine_hint}, or loosen 'tolerance'")
    return PlanResult(success, status, message, problem, name, checked, outcome.control,
                      verification, outcome.iterations, times, outcome.history,
                      outcome.planner_endpoint_error, outcome.extra)
