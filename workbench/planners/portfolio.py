"""The best plan of several planners from several starts (``solver: best``).

The problems are not convex: a local planner returns a local minimum of the energy that
depends on where it starts.  The portfolio runs every listed planner that applies from the
problem's initial control and from ``starts`` seeded random controls (a constant and two
harmonics per input, of the order of the average rate |qd - q0| / T, inside the control
bounds), each through the driver, so every attempt is verified independently, and returns
the verified plan of least objective (the problem's, by default the control energy;
:mod:`workbench.problem.objective`) with a table of what every attempt found (planner,
start, status, energy, objective, verified error, seconds) in ``extra.portfolio``.  A
planner that cannot honour the objective or a free horizon is skipped as not applicable.

The work is fixed by the settings (planners x starts), so the same input gives the same
plan; ``time_limit`` is only a safety net that ends the search with the best plan so far.
"""

from __future__ import annotations

import time

import numpy as np

from ..dynamics import controls
from ..inputs.errors import ProblemError
from ..inputs.validation import Field, Schema, int_between, positive_number
from .base import PLANNERS, PlanOutcome, Planner, register
from .status import Status


def _planner_list(value, where):
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ProblemError(f"{where}: expected a list of planner names, e.g. [ipopt, lji_energy]")
    return list(value)


SCHEMA = Schema(
    Field("planners", _planner_list, ["ipopt", "lji_energy", "lji", "sinusoid"],
          "the planners to run (those that do not apply are skipped)"),
    Field("starts", int_between(0, 100), 4, "seeded random initial controls per planner, "
          "after the problem's initial control (closed-form planners run once)"),
    Field("seed", int_between(0, 2 ** 32 - 1), 0, "the seed of the random starts"),
    Field("time_limit", positive_number, 900.0, "a safety net, in seconds: the search ends "
          "with the best plan so far (status time_limit if there is none)"),
)


@register("best")
class PortfolioPlanner(Planner):
    """The least-objective verified plan over planners and seeded starts."""

    schema = SCHEMA
    chooses_horizon = True           # where one of its planners does

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        for name in settings["planners"]:
            if name not in PLANNERS or name == cls.name:
                raise ProblemError(f"{where}.planners: {name!r} is not another planner "
                                   f"(known: {', '.join(n for n in sorted(PLANNERS) if n != cls.name)})")

    def _starts(self) -> list:
        """The problem's initial control (None) and the seeded random ones."""
        pb, s = self.problem, self.settings
        rng = np.random.default_rng(s["seed"])
        scale = 2 * max(float(np.linalg.norm(pb.qd - pb.q0)) / pb.T, 0.01)
        limits = np.full(pb.model.m, np.inf)
        for name, (lo, hi) in pb.constraints.controls.items():
            limits[pb.model.control_names.index(name)] = 0.9 * min(abs(lo), abs(hi))
        return [None] + [controls.random_fourier(rng, pb.T, scale, limits)
                         for _ in range(s["starts"])]

    def plan(self) -> PlanOutcome:
        s = self.settings
        deadline = time.perf_counter() + s["time_limit"]
        starts = self._starts()
        rows, best, iterations, stopped = [], None, 0, False
        for name in s["planners"]:
            reason = self.consult_applies(name)
            if reason:
                rows.append({"planner": name, "start": None, "status": "not_applicable",
                             "energy": None, "objective": None, "verified_error": None,
                             "seconds": 0.0, "reason": reason})
                continue
            once = not PLANNERS[name].iterative
            for k, u0 in enumerate(starts[:1] if once else starts):
                if time.perf_counter() > deadline:
                    stopped = True
                    break
                t0 = time.perf_counter()
                result = self.consult(name, u0)
                iterations += result.iterations
                value = result.verification.objective if result.success else None
                rows.append({"planner": name, "start": k, "status": result.status.value,
                             "energy": result.energy if result.success else None,
                             "objective": value, "verified_error": result.endpoint_error,
                             "seconds": time.perf_counter() - t0})
                self.log(f"best: {name} from start {k}: {result.status}"
                         + (f", objective {value:.6g}" if result.success else ""))
                if result.success and (best is None or value < best[2]):
                    best = (result, k, value)
            if stopped:
                break
        tried = sum(1 for r in rows if r["start"] is not None)
        extra = {"portfolio": rows}
        if best is None:
            status = Status.TIME_LIMIT if stopped else Status.NOT_VERIFIED
            return PlanOutcome(status, f"no verified plan in {tried} attempts of "
                               f"{', '.join(s['planners'])}" + (
                                   f" (the safety net time_limit = {s['time_limit']:g} s "
                                   f"ended the search)" if stopped else
                                   "; add starts or planners"), None, iterations, [], None,
                               extra)
        result, k, _ = best
        extra.update(chosen={"planner": result.solver, "start": k})
        message = (f"the least-objective verified plan of {tried} attempts: {result.solver} from "
                   f"{'the initial control' if k == 0 else f'random start {k}'}")
        if stopped:
            message += f" (the safety net time_limit = {s['time_limit']:g} s ended the search)"
        return PlanOutcome(Status.TIME_LIMIT if stopped else Status.SOLVED, message,
                           result.control, iterations, [], result.planner_endpoint_error,
                           extra, result.problem.T if self.problem.free_horizon else None)
