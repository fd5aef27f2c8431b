"""Monte-Carlo execution studies through the sweep engine (``nhplan track --db``).

Each draw of a perturbation is a job (plain data: the problem file, the plan's control, the
perturbation and the controller's settings), run by the sweep's executors (this process, a
local process pool, or a Dask cluster, :mod:`.sweep.runner`); its open- and closed-loop
runs come back as two rows of the run database's ``draws`` table, written by this process
in one transaction per draw.  The study's key is the hash of everything the draws compute
from (the bytes of every file the problem reads, the plan, the perturbation, the
controller), so a study run again does only the draws the database does not hold, and an
edited model or plan starts a new study instead of mixing with the old one.  Every worker
builds the plan's gains once per study (:data:`_TRACKERS`).
"""

from __future__ import annotations

import os
import socket
from dataclasses import asdict, replace
from datetime import datetime, timezone
from typing import Callable

import numpy as np

from ..dynamics import controls
from ..execution.closed_loop import Run, Tracker, statistics
from ..execution.perturbation import perturbation_from_dict
from ..storage.run_database import RunDatabase, check_database
from ..workers import check_scheduler, executor
from .sweep.spec import content_hash

_TRACKERS: dict[str, Tracker] = {}


def study_key(reads: dict[str, str], control: dict, T: float, perturbation, settings: dict
              ) -> str:
    """The hash of what a study's draws compute from: the files the problem read (label ->
    SHA-256), the plan's control, its horizon, the perturbation, the controller."""
    return content_hash({"reads": sorted(reads.items()), "control": control, "T": T,
                         "perturbation": asdict(perturbation), "settings": settings})


def tracker_of(job: dict) -> Tracker:
    """The job's Tracker, built once per study in each process."""
    key = job["study_key"]
    if key not in _TRACKERS:
        from ..solve import load_problem
        problem = replace(load_problem(job["problem"]), T=job["T"])
        s = job["settings"]
        n, m = problem.model.n, problem.model.m
        if len(_TRACKERS) >= 4:
            _TRACKERS.pop(next(iter(_TRACKERS)))
        _TRACKERS[key] = Tracker(problem, controls.from_dict(job["control"]), s["rate"],
                                 s["q"] * np.eye(n), s["r"] * np.eye(m), s["qf"] * np.eye(n),
                                 replan_every=s["replan_every"], replanner=s["replan"],
                                 estimate=tuple(s["estimate"]))
    return _TRACKERS[key]


def run_draw(job: dict) -> list[dict]:
    """One draw, open and closed loop: two rows of the ``draws`` table."""
    tracker = tracker_of(job)
    model = tracker.problem.model
    perturbation = perturbation_from_dict(job["perturbation"], model)
    drawn = perturbation.draw(job["draw"], model).parameters
    rows = []
    for loop in ("open", "closed"):
        run = tracker.run(perturbation, job["draw"], closed=loop == "closed")
        rows.append({"study_key": job["study_key"], "study": job["study"], "draw": job["draw"],
                     "loop": loop, "end_error": run.error, "energy": run.energy,
                     "record": {"end": run.end.tolist(), "states": run.q.tolist(),
                                "drawn": drawn, "estimated": run.estimated,
                                "diverged": run.diverged, "replans": list(run.replans)},
                     "worker": f"{socket.gethostname()}:{os.getpid()}",
                     "finished": datetime.now(timezone.utc).isoformat(timespec="seconds")})
    return rows


def run_from_row(row: dict, times: np.ndarray) -> Run:
    """A stored draw as the Run it was (end, error, energy, states, estimate)."""
    record = row["record"]
    end = np.array(record["end"], dtype=float) if not record.get("diverged") else \
        np.full(len(record["end"]), np.nan)
    return Run(end, float(row["end_error"]), float(row["energy"]), times,
               np.array(record["states"], dtype=float), dict(record.get("estimated") or {}),
               diverged=bool(record.get("diverged")),
               replans=tuple(int(k) for k in record.get("replans", (0, 0))))


def run_study(tracker: Tracker, problem_file: str, reads: dict[str, str], control: dict,
              perturbation_data: dict, draws: int, db_path: str, name: str,
              workers: int | None = None, scheduler: str | None = None,
              log: Callable[[str], None] = print) -> dict:
    """The draws 0 .. draws-1 of a study, those the database holds taken from it, the
    others run and written; returns what :func:`~workbench.execution.closed_loop.monte_carlo`
    returns (``open``, ``closed``, ``table``) and ``study_key``, ``written``, ``skipped``."""
    if scheduler is not None:
        check_scheduler(scheduler)
    check_database(db_path)
    model = tracker.problem.model
    perturbation = perturbation_from_dict(perturbation_data, model)
    Q, R, Qf = tracker.weights
    settings = {"rate": tracker.rate,
                "q": float(Q[0, 0]), "r": float(R[0, 0]), "qf": float(Qf[0, 0]),
                "replan": tracker.replanner, "replan_every": tracker.replan_every,
                "estimate": list(tracker.estimate)}
    key = study_key(reads, control, tracker.problem.T, perturbation, settings)
    _TRACKERS.setdefault(key, tracker)
    with RunDatabase(db_path) as db:
        done = db.finished_draws(key)
        todo = [{"study_key": key, "study": name, "problem": str(problem_file),
                 "T": tracker.problem.T, "control": control, "perturbation": perturbation_data,
                 "settings": settings, "draw": k} for k in range(draws)
                if not {(k, "open"), (k, "closed")} <= done]
        where, results = executor(todo, run_draw, workers, scheduler)
        log(f"  {draws - len(todo)} draws already in {db_path}, {len(todo)} to run on {where}")
        written = 0
        for rows in results:
            db.insert_draws([r for r in rows if (r["draw"], r["loop"]) not in done])
            written += 1
        stored = [r for r in db.draws(key) if r["draw"] < draws]
    out = {"open": [], "closed": []}
    for row in stored:
        out[row["loop"]].append(run_from_row(row, tracker.times))
    out["table"] = statistics(out, tracker.problem.tolerance, tracker.control.energy())
    out.update(study_key=key, written=written, skipped=draws - len(todo))
    return out
