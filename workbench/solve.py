"""The driver: validate -> applies? -> build -> plan -> verify -> :class:`PlanResult`.

:func:`load_problem` reads a task (:mod:`workbench.problem`) and checks the settings of
every planner it names against the registry; :func:`solve` runs the contract of
:mod:`workbench.planners.base` for any registered planner and times each phase.  Every number in the result comes from
the independent re-simulation (:mod:`workbench.verification.verify`), never from the planner.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from .inputs.errors import InputError, ProblemError
from .inputs.validation import did_you_mean
from .planners import PLANNERS, planner_class
from .planners.base import Attempt
from .problem import Problem
from .problem.constraints import endpoint_violation, out_of_reach
from .problem.task import problem_from_dict as read_problem_dict, read_problem
from .verification.quality import plan_warnings
from .results import PlanResult
from .planners.status import Status
from .verification.verify import describe_violation, verify, violations, worst_violation


NUMERICAL_FAILURES = (RuntimeError, ArithmeticError, np.linalg.LinAlgError)
"""What a planner's numerics may raise (CasADi reports its failures as RuntimeError): the
driver turns them into a ``solver_error`` result, never a traceback."""


def load_problem(path) -> Problem:
    """Read and validate a problem file, the settings of every planner it names included."""
    return check_planner_settings(read_problem(path))


def problem_from_dict(data, base_dir=".", default_name: str = "problem") -> Problem:
    """Validate a problem given as a mapping (the parsed YAML), planner settings included."""
    return check_planner_settings(read_problem_dict(data, base_dir, default_name))


def check_planner_settings(problem: Problem) -> Problem:
    """Every planner the problem names exists and its settings pass its schema and checks
    (bad input raises before any work)."""
    for name, values in problem.settings.items():
        where = "solver.settings" if name == problem.solver else f"planner_settings.{name}"
        if name not in PLANNERS:
            raise ProblemError(f"{where}: unknown planner {name!r} (known: "
                               f"{', '.join(sorted(PLANNERS))}){did_you_mean(name, PLANNERS)}")
        cls = planner_class(name)
        cls.check_settings(cls.schema.validate(values, where), problem, where)
    return problem


class BuildCache:
    """Built planners by (planner, :meth:`~workbench.planners.base.Planner.build_key`), the
    least recently used dropped beyond ``size``: a sweep worker keeps one and builds the
    CasADi functions once per key (ipopt's: the model's structure and the settings, its
    NLP taking the horizon and the parameter values as inputs, so a sweep over them reuses
    one build; the LJI's: per model, horizon and settings).  ``misses`` counts the builds."""

    def __init__(self, size: int = 16):
        self.size, self._built = size, OrderedDict()
        self.hits = self.misses = 0

    def get(self, key):
        planner = self._built.get(key)
        if planner is None:
            self.misses += 1
            return None
        self.hits += 1
        self._built.move_to_end(key)
        return planner

    def put(self, key, planner) -> None:
        self._built[key] = planner
        while len(self._built) > self.size:
            self._built.popitem(last=False)


class _Verifier:
    """The driver's re-simulation, remembered per control object: a planner that checks its
    plan (to refine its grid) and the driver's final check share one CVODES run."""

    def __init__(self, problem: Problem):
        self.problem, self._done, self.seconds = problem, {}, 0.0

    def __call__(self, control):
        if id(control) not in self._done:
            t0 = time.perf_counter()
            try:
                found = verify(self.problem, control), None
            except RuntimeError as exc:      # CVODES gives up on a control that blows up
                found = None, str(exc).splitlines()[-1][:200]
            self._done[id(control)] = (control, *found)   # the control kept alive: ids stay unique
            self.seconds += time.perf_counter() - t0
        return self._done[id(control)][1]

    def failure(self, control) -> str | None:
        return self._done[id(control)][2]


def solve(problem: Problem, solver: str | None = None, settings: dict | None = None,
          log: Callable[[str], None] | None = None,
          cache: BuildCache | None = None, yardstick: bool = True) -> PlanResult:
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
    cache : BuildCache, optional
        Reuse planners built for an earlier problem with the same build key.
    yardstick : bool
        Measure a verified plan against a quick estimate of the minimum energy
        (:func:`energy_yardstick`); False skips it.  A planner that declares the yardstick
        (it minimises the energy itself) is not measured against a coarse run of itself, and
        a problem with another objective or a free horizon has none (the yardstick
        estimates the least int |u|^2 dt on the fixed T).

    Bad input raises :class:`~workbench.inputs.errors.InputError` before any work; every other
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
    reason = cls.refuses(problem)
    if reason:
        return PlanResult(Status.NOT_APPLICABLE, reason, problem, name, checked, None, None,
                          0, {}, [], None, {})
    ends = {"start": problem.q0, **({"goal": problem.qd} if problem.goal.kind == "state"
                                    else {})}   # a pose goal has other states than qd
    unreachable = endpoint_violation(problem.constraints, problem.model, ends) or \
        out_of_reach(problem.constraints, problem.model, problem.q0, problem.qd,
                     problem.horizon.upper)
    if unreachable:
        return PlanResult(Status.INFEASIBLE, unreachable, problem, name, checked, None, None,
                          0, {}, [], None, {})
    verifier = _Verifier(problem)
    hooks = (log, _Consultant(problem, cache), verifier)
    times = {}
    t0 = time.perf_counter()
    try:
        key = cls.build_key(problem, checked)
        key = None if key is None or cache is None else (name, key)
        planner = cache.get(key) if key is not None else None
        if planner is None:
            planner = cls(problem, checked, *hooks)
            planner.build()
            if key is not None:
                cache.put(key, planner)
        else:
            planner.rebind(problem, *hooks)
        times["build"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        outcome = planner.plan()
    except NUMERICAL_FAILURES as exc:       # CasADi's integrators and root finders give up
        return PlanResult(Status.SOLVER_ERROR, f"{name} failed numerically: "
                          f"{type(exc).__name__}: {str(exc).splitlines()[-1][:200]} - "
                          f"{Status.SOLVER_ERROR.remedy}", problem, name, checked, None, None,
                          0, times, [], None, {})
    times["solve"] = time.perf_counter() - t0 - verifier.seconds   # its checks are verify time
    verification = None
    status, message = outcome.status, outcome.message
    if outcome.control is not None:
        verification = verifier(outcome.control)
        if verification is None:
            if status.success:
                status = Status.NOT_VERIFIED
            message += f" (re-simulation failed: {verifier.failure(outcome.control)})"
        times["verify"] = verifier.seconds
        err = np.inf if verification is None else verification.endpoint_error
        if status.success and not err <= problem.tolerance:
            status = Status.NOT_VERIFIED
            message = (f"the planner reported convergence but the independent re-simulation "
                       f"ends {err:.3e} from the goal (tolerance {problem.tolerance:g}); "
                       f"{cls.refine_hint}, or loosen 'tolerance'")
        broken = violations(problem, verification) if verification is not None else []
        if status.success and broken:
            status = Status.NOT_VERIFIED
            message = (f"the re-simulated motion violates {len(broken)} constraint(s): "
                       f"{describe_violation(worst_violation(broken))} (tolerance "
                       f"{problem.constraints.tolerance:g})")
        near = None if verification is None else verification.domain
        if near is not None and near.crossing is not None:   # the motion leaves the model
            left = (f"the re-simulated motion leaves the model's domain: "
                    f"{near.crossing_condition} fails by t = "
                    f"{verification.t[near.crossing]:.3g}; keep the motion away from it")
            if status.success:
                status, message = Status.NOT_VERIFIED, left
            else:
                message += f" ({left})"
    if outcome.horizon is not None:           # a free horizon: the result is on the chosen T
        problem = replace(problem, T=float(outcome.horizon))
    result = PlanResult(status, message, problem, name, checked, outcome.control, verification,
                        outcome.iterations, times, outcome.history,
                        outcome.planner_endpoint_error, outcome.extra)
    result.warnings = list(outcome.extra.get("warnings", []))   # the planner's own (fallbacks)
    if status.success:                   # the quality checks count as verification time
        t0 = time.perf_counter()
        if yardstick and cls.yardstick_settings is None and problem.objective.is_default \
                and problem.free_horizon is None:     # not against a coarse run of itself
            result.yardstick = energy_yardstick(problem, cache)
        result.warnings += plan_warnings(result)
        times["verify"] += time.perf_counter() - t0
    return result


class _Consultant:
    """How a planner consults others (:meth:`~workbench.planners.base.Planner.consult`,
    :meth:`~workbench.planners.base.Planner.consult_many`): each attempt runs through this
    driver, so it is verified like any plan; many attempts can run on a local process pool
    or a Dask cluster, each worker rebuilding the problem from its file's mapping."""

    def __init__(self, problem: Problem, cache: BuildCache | None):
        self.problem, self.cache = problem, cache

    def __call__(self, other: str, initial_control=None) -> PlanResult:
        task = self.problem if initial_control is None else replace(
            self.problem, initial_control=initial_control)
        return solve(task, solver=other, cache=self.cache, yardstick=False)

    def many(self, attempts: list, workers: int = 1, scheduler: str | None = None,
             deadline: float | None = None) -> list:
        if (workers > 1 or scheduler) and len(attempts) > 1 and self._rebuilt_alike():
            return self._elsewhere(attempts, workers, scheduler, deadline)
        out = []
        for name, start in attempts:
            if deadline is not None and time.perf_counter() > deadline:
                out.append(None)
                continue
            t0 = time.perf_counter()
            out.append(_attempt(self(name, start), time.perf_counter() - t0))
        return out

    def _rebuilt_alike(self) -> bool:
        """Whether a worker rebuilding the problem from its mapping (``echo``) gets this
        problem: not so for one changed in code (a start, a goal or a model replaced), which
        then runs its attempts in this process."""
        pb = self.problem
        try:
            again = problem_from_dict(dict(pb.echo), pb.base_dir, pb.name)
        except (InputError, OSError):
            return False
        return (again.model.name == pb.model.name and np.array_equal(again.q0, pb.q0)
                and np.array_equal(again.qd, pb.qd) and again.T == pb.T
                and dict(again.model.parameter_values) == dict(pb.model.parameter_values)
                and again.tolerance == pb.tolerance and again.settings == pb.settings)

    def _elsewhere(self, attempts, workers, scheduler, deadline) -> list:
        from .workers import dask_cluster, local_pool
        pb = self.problem
        jobs = [{"index": i, "problem": dict(pb.echo), "base_dir": str(Path(pb.base_dir)
                                                                          .resolve()),
                 "name": pb.name, "planner": name, "T": pb.T,
                 "control": (start if start is not None else pb.initial_control).to_dict()}
                for i, (name, start) in enumerate(attempts)]
        found = [None] * len(jobs)
        results = (dask_cluster(jobs, scheduler, run_attempt) if scheduler else
                   local_pool(jobs, min(workers, len(jobs)), run_attempt))
        for row in results:
            found[row["index"]] = _attempt_from_row(row)
            if deadline is not None and time.perf_counter() > deadline:
                results.close()          # the attempts in flight finish; no more start
                break
        return found


_ATTEMPTS = BuildCache(16)


def run_attempt(job: dict) -> dict:
    """One attempt of :meth:`_Consultant.many` on a worker: the problem rebuilt from its
    mapping, on the job's T, from the job's initial control, planned and verified by this
    driver; plain data back (:func:`_attempt_from_row`)."""
    from .dynamics.controls import from_dict
    problem = replace(problem_from_dict(job["problem"], job["base_dir"], job["name"]),
                      T=job["T"], initial_control=from_dict(job["control"]))
    t0 = time.perf_counter()
    r = solve(problem, job["planner"], cache=_ATTEMPTS, yardstick=False)
    a = _attempt(r, time.perf_counter() - t0)
    return {"index": job["index"], "planner": a.planner, "status": a.status.value,
            "message": a.message, "control": None if a.control is None else a.control.to_dict(),
            "iterations": a.iterations, "energy": a.energy, "objective": a.objective,
            "endpoint_error": a.endpoint_error, "planner_endpoint_error":
                a.planner_endpoint_error, "T": a.T, "seconds": a.seconds}


def _attempt(r: PlanResult, seconds: float) -> Attempt:
    ok = r.success
    return Attempt(r.solver, r.status, r.message, r.control, r.iterations,
                   r.energy if ok else None, r.verification.objective if ok else None,
                   r.endpoint_error, r.planner_endpoint_error, float(r.problem.T), seconds)


def _attempt_from_row(row: dict) -> Attempt:
    from .dynamics.controls import from_dict
    return Attempt(row["planner"], Status(row["status"]), row["message"],
                   None if row["control"] is None else from_dict(row["control"]),
                   row["iterations"], row["energy"], row["objective"], row["endpoint_error"],
                   row["planner_endpoint_error"], row["T"], row["seconds"])


YARDSTICK_REACH = 1e-3
"""A yardstick plan counts when its re-simulation ends within this fraction of
max(1, |qd - q0|) from the goal and violates no constraint by more than this."""


def energy_yardstick(problem: Problem, cache: BuildCache | None = None) -> dict | None:
    """A quick estimate of the minimum control energy of the task, needing no second planner
    in the run: the coarse run that a planner declares as its ``yardstick_settings`` (the
    first that declares one and applies), re-simulated like every plan.  Its control is a
    motion that nearly reaches the goal (within YARDSTICK_REACH), so a plan that spends ten
    times its energy is wasteful whatever the true minimum is.  None where no declared
    yardstick applies or its plan does not nearly reach the goal."""
    reach = YARDSTICK_REACH * max(1.0, float(np.linalg.norm(problem.qd - problem.q0)))
    for name in sorted(PLANNERS):
        cls = PLANNERS[name]
        if cls.yardstick_settings is None or cls.refuses(problem):
            continue
        quick = solve(problem, name, dict(cls.yardstick_settings), cache=cache,
                      yardstick=False)
        v = quick.verification
        if v is None or not v.endpoint_error <= reach or any(
                not m["margin"] >= -reach for m in v.margins):
            return None
        return {"planner": name, "settings": dict(cls.yardstick_settings),
                "energy": v.energy, "endpoint_error": v.endpoint_error}
    return None
