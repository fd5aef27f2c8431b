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

The attempts are independent, so they can run at once: ``workers`` processes of a local
pool, or the workers of the Dask scheduler at ``scheduler`` (each attempt is verified by
the driver where it runs; the chosen plan is verified again by this run's driver).  The
work is fixed by the settings (planners x starts), and the table keeps the order of the
attempts, so the same input gives the same plan however the attempts are spread;
``time_limit`` is only a safety net that ends the search with the best plan so far.

``seeded_by`` names planners whose plans become one more start of every iterative planner
(e.g. the closed-form sinusoid's plan as a start of ipopt and the LJI).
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


def _seed_list(value, where):
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ProblemError(f"{where}: expected a list of planner names, e.g. [sinusoid]")
    return list(value)


def _scheduler(value, where):
    if value is not None and (not isinstance(value, str) or not value.strip()):
        raise ProblemError(f"{where}: expected the address of a Dask scheduler, "
                           f"tcp://HOST:PORT")
    return value


SCHEMA = Schema(
    Field("planners", _planner_list, ["ipopt", "lji_energy", "lji", "sinusoid"],
          "the planners to run (those that do not apply are skipped)"),
    Field("starts", int_between(0, 100), 4, "seeded random initial controls per planner, "
          "after the problem's initial control (closed-form planners run once)"),
    Field("seed", int_between(0, 2 ** 32 - 1), 0, "the seed of the random starts"),
    Field("time_limit", positive_number, 900.0, "a safety net, in seconds: the search ends "
          "with the best plan so far (status time_limit if there is none)"),
    Field("seeded_by", _seed_list, [], "planners whose plans start every iterative planner "
          "once more (e.g. [sinusoid])"),
    Field("workers", int_between(1, 256), 1, "attempts at once on a local process pool "
          "(1: one after another in this process)"),
    Field("scheduler", _scheduler, None, "run the attempts on this Dask scheduler "
          "(tcp://HOST:PORT) instead"),
)


@register("best")
class PortfolioPlanner(Planner):
    """The least-objective verified plan over planners and seeded starts."""

    schema = SCHEMA
    chooses_horizon = True           # where one of its planners does

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        if settings["workers"] > 1 and settings["scheduler"]:
            raise ProblemError(f"{where}.workers: the Dask scheduler decides the workers; give "
                               f"one of workers and scheduler")
        for name in settings["planners"] + settings["seeded_by"]:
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

    def _seeds(self, rows: list, first: int) -> list:
        """The plans of the ``seeded_by`` planners as starts (numbered from ``first``);
        a seed planner that does not apply or gives no control is a row of the table."""
        out = []
        for name in self.settings["seeded_by"]:
            reason = self.consult_applies(name)
            result = None if reason else self.consult(name)
            if result is None or result.control is None:
                rows.append({"planner": name, "start": None, "seed": "seed",
                             "status": "not_applicable" if reason else result.status.value,
                             "energy": None, "objective": None, "verified_error": None,
                             "seconds": 0.0, "reason": reason or result.message})
                continue
            out.append((first + len(out), name, result.control))
        return out

    def plan(self) -> PlanOutcome:
        s = self.settings
        deadline = time.perf_counter() + s["time_limit"]
        starts = [(k, "initial" if k == 0 else "random", u0)
                  for k, u0 in enumerate(self._starts())]
        rows, attempts = [], []
        seeds = self._seeds(rows, len(starts))
        for name in s["planners"]:
            reason = self.consult_applies(name)
            if reason:
                rows.append({"planner": name, "start": None, "seed": None,
                             "status": "not_applicable", "energy": None, "objective": None,
                             "verified_error": None, "seconds": 0.0, "reason": reason})
                continue
            once = not PLANNERS[name].iterative
            for k, kind, u0 in (starts[:1] if once else starts + seeds):
                attempts.append((name, k, kind, u0))
        found = self.consult_many([(name, u0) for name, _, _, u0 in attempts], s["workers"],
                                  s["scheduler"], deadline)
        best, iterations, stopped = None, 0, False
        for (name, k, kind, _), result in zip(attempts, found):
            if result is None:               # not started before the safety net
                stopped = True
                continue
            iterations += result.iterations
            rows.append({"planner": name, "start": k, "seed": kind,
                         "status": result.status.value, "energy": result.energy,
                         "objective": result.objective, "verified_error": result.endpoint_error,
                         "seconds": result.seconds})
            self.log(f"best: {name} from start {k} ({kind}): {result.status}"
                     + (f", objective {result.objective:.6g}" if result.success else ""))
            if result.success and (best is None or result.objective < best[2]):
                best = (result, k, result.objective, kind)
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
        result, k, _, kind = best
        extra.update(chosen={"planner": result.planner, "start": k, "seed": kind})
        origin = {"initial": "the initial control", "random": f"random start {k}"}.get(
            kind, f"{kind}'s plan")
        message = (f"the least-objective verified plan of {tried} attempts: {result.planner} "
                   f"from {origin}")
        if stopped:
            message += f" (the safety net time_limit = {s['time_limit']:g} s ended the search)"
        return PlanOutcome(Status.TIME_LIMIT if stopped else Status.SOLVED, message,
                           result.control, iterations, [], result.planner_endpoint_error,
                           extra, result.T if self.problem.free_horizon else None)
