"""The planner contract and the registry of planners.

Contract (:func:`workbench.solve.solve` runs it; a planner implements 2-4 only):

1. settings are validated at load against the planner's :class:`~workbench.inputs.validation.Schema`
   and its :meth:`Planner.check_settings` (bad input raises
   :class:`~workbench.inputs.errors.InputError` before any work);
2. :meth:`Planner.applies` says why the planner cannot plan a problem (the driver then
   returns :attr:`~workbench.planners.status.Status.NOT_APPLICABLE`, it does not raise);
3. ``build()`` constructs the CasADi functions and solvers (timed as ``build``); a planner
   whose built objects depend only on part of the problem says which in
   :meth:`Planner.build_key`, and the driver then reuses one built planner for every
   problem with that key (a sweep's start, goal, initial control);
4. ``plan()`` computes a control and returns a :class:`PlanOutcome` with a
   :class:`~workbench.planners.status.Status` (timed as ``solve``); a planner that fails returns
   a failure status, it does not raise;
5. the driver re-simulates the control with the independent integrator and checks the
   constraints and the plan's quality (timed together as ``verify``); a plan whose
   verified endpoint error exceeds the problem's tolerance, or that violates a
   constraint, is :attr:`~workbench.planners.status.Status.NOT_VERIFIED`, whatever the planner
   said.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, ClassVar

from ..dynamics.controls import Control
from ..inputs.errors import ProblemError
from ..problem.objective import refusal
from .status import Status
from ..inputs.validation import Schema, did_you_mean

if TYPE_CHECKING:
    from ..problem.task import Problem


class Registry(Mapping):
    """Planner classes by name, each module imported on first use: a solve with one
    planner does not import the others.  :func:`register` adds a class; a package declares
    which module registers a name (``declare``), and looking that name up imports it."""

    def __init__(self):
        self._classes: dict[str, type["Planner"]] = {}
        self._modules: dict[str, str] = {}

    def declare(self, name: str, module: str) -> None:
        self._modules[name] = module

    def add(self, name: str, cls: type["Planner"]) -> None:
        self._classes[name] = cls

    def __getitem__(self, name: str) -> type["Planner"]:
        if name not in self._classes and name in self._modules:
            importlib.import_module(self._modules[name])
        return self._classes[name]

    def __contains__(self, name) -> bool:
        return name in self._classes or name in self._modules

    def __iter__(self):
        return iter(sorted(set(self._classes) | set(self._modules)))

    def __len__(self) -> int:
        return len(set(self._classes) | set(self._modules))

    def pop(self, name: str) -> type["Planner"]:
        """Remove a planner (one a test registered for a while)."""
        self._modules.pop(name, None)
        return self._classes.pop(name)


PLANNERS = Registry()


def settings_key(settings: dict) -> str:
    """Validated settings as one canonical string, for :meth:`Planner.build_key`."""
    return json.dumps(settings, sort_keys=True, default=repr)


def register(name: str):
    """Class decorator: make a planner available as ``solver: name``."""
    def decorate(cls):
        cls.name = name
        PLANNERS.add(name, cls)
        return cls
    return decorate


def planner_class(name: str) -> type["Planner"]:
    if not isinstance(name, str) or name not in PLANNERS:
        raise ProblemError(f"solver: unknown planner {name!r} (known: {', '.join(sorted(PLANNERS))})"
                           f"{did_you_mean(name, PLANNERS)}")
    return PLANNERS[name]


@dataclass
class PlanOutcome:
    """What a planner's ``plan()`` returns before verification."""
    status: Status
    message: str
    control: Control | None
    iterations: int = 0
    history: list[dict] = field(default_factory=list)
    planner_endpoint_error: float | None = None
    extra: dict = field(default_factory=dict)
    horizon: float | None = None
    """The final time the planner chose (a free horizon); None: the problem's T."""

    @property
    def success(self) -> bool:
        return self.status.success


@dataclass
class Attempt:
    """What one consulted attempt found, verified by the driver (:meth:`Planner.consult_many`):
    the planner, its status and message, the control (None if it gave none), iterations,
    the verified energy, objective and end-point error (None unless verified), the planner's
    own end-point error, the final time T of its plan and the seconds it took."""
    planner: str
    status: Status
    message: str
    control: Control | None
    iterations: int
    energy: float | None
    objective: float | None
    endpoint_error: float | None
    planner_endpoint_error: float | None
    T: float
    seconds: float

    @property
    def success(self) -> bool:
        return self.status.success


class Planner:
    """Base class of planners; see the module docstring for the contract."""

    name: ClassVar[str] = ""
    schema: ClassVar[Schema] = Schema()
    refine_hint: ClassVar[str] = "refine the planner's discretisation"
    iterative: ClassVar[bool] = True          # False: a closed form, no iterations to count
    minimises: ClassVar[frozenset[str] | None] = None
    """The objective terms (:mod:`workbench.problem.objective`) this planner minimises; None:
    it finds a plan and minimises nothing (its plans' objective is reported, not claimed
    minimal).  A problem asking for another term is not applicable."""
    chooses_horizon: ClassVar[bool] = False
    """Whether it can choose T in a free horizon."""
    yardstick_settings: ClassVar[dict | None] = None
    """Settings of a quick, coarse run of this planner that estimates the minimum energy of a
    task: the yardstick every verified plan is measured against (None: it offers none)."""

    def __init__(self, problem: "Problem", settings: dict, log: Callable[[str], None],
                 consult: Callable[[str], object] | None = None,
                 verify: Callable[[Control], object] | None = None):
        self.problem = problem
        self.settings = settings
        self.log = log
        self._consult = consult
        self._verify = verify

    def rebind(self, problem: "Problem", log: Callable[[str], None],
               consult: Callable[[str], object] | None = None,
               verify: Callable[[Control], object] | None = None) -> None:
        """Point a built planner at another problem of the same :meth:`build_key`."""
        self.problem, self.log, self._consult, self._verify = problem, log, consult, verify

    def verified_error(self, control: Control) -> float:
        """|q(T) - qd| of ``control`` in the driver's independent re-simulation (inf where it
        fails); the driver keeps the verification, so the final check does not repeat it."""
        verification = self._verify(control) if self._verify is not None else None
        return float("inf") if verification is None else verification.endpoint_error

    def consult(self, planner: str, initial_control: Control | None = None):
        """Another planner's verified result on the same problem (a warm start), from the
        problem's initial control or from ``initial_control``; given by the driver, so that
        planners never import it."""
        if self._consult is None:
            raise RuntimeError("this planner was built without a driver to consult")
        return self._consult(planner) if initial_control is None else \
            self._consult(planner, initial_control)

    def consult_many(self, attempts: list, workers: int = 1, scheduler: str | None = None,
                     deadline: float | None = None) -> list:
        """Several attempts [(planner, initial control or None), ...] on the same problem,
        run by the driver in this process, on a local pool of ``workers`` processes or on
        the Dask scheduler at ``scheduler``; the :class:`Attempt` of each, in the order
        given (None for attempts not started before ``deadline``, a
        ``time.perf_counter()`` value)."""
        if self._consult is None:
            raise RuntimeError("this planner was built without a driver to consult")
        return self._consult.many(attempts, workers, scheduler, deadline)

    def consult_applies(self, planner: str) -> str | None:
        """Why another planner does not apply to this problem (None: it does)."""
        return planner_class(planner).refuses(self.problem)

    @classmethod
    def check_settings(cls, settings: dict, problem: "Problem", where: str) -> None:
        """Checks that need the problem (dimensions, state names); raise InputError."""

    @classmethod
    def build_key(cls, problem: "Problem", settings: dict):
        """What ``build()`` reads of the problem and settings, hashable (None: build anew
        for every problem).  Two problems with equal keys may share one built planner."""
        return None

    @classmethod
    def applies(cls, problem: "Problem") -> str | None:
        """Why this planner cannot plan ``problem`` (None: it can); a planner's own limits
        (the objective and a free horizon are checked by :meth:`refuses`)."""
        return None

    @classmethod
    def refuses(cls, problem: "Problem") -> str | None:
        """Why this planner cannot plan ``problem``: an objective term it does not minimise
        or a free horizon it cannot choose (:func:`~workbench.problem.objective.refusal`),
        else :meth:`applies`.  The driver and the planners that consult others ask this."""
        return refusal(problem.objective, problem.horizon, cls.minimises,
                       cls.chooses_horizon, cls.name) or cls.applies(problem)

    def build(self) -> None:
        """Construct CasADi functions and solvers."""

    def plan(self) -> PlanOutcome:
        raise NotImplementedError
