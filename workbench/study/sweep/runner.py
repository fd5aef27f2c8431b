"""Running a sweep: jobs to workers (in-process, a local process pool, or a Dask cluster),
rows back to the one process that owns the database.

A job is plain data (the task's problem as a mapping, the planner and its settings), so it
pickles to any worker; :func:`run_job` turns it into one database row.  Each worker keeps
a :class:`~workbench.solve.BuildCache`, so the CasADi functions and solvers are built
once per model, horizon and settings and reused across the tasks it receives.
"""

from __future__ import annotations

import os
import socket
import sys
import time
from datetime import datetime, timezone
from typing import Callable, Iterable

import numpy as np

from ...inputs.errors import InputError
from ...results import versions
from ...solve import BuildCache, solve
from ...storage.run_database import RunDatabase, check_database
from .spec import Sweep, content_hash, task_problem, task_reads
from ...workers import check_scheduler, executor

_CACHE = BuildCache(16)
_VERSIONS: dict = {}


def run_key(problem: dict, planner: str, settings: dict, repeat: int,
            reads: dict[str, str]) -> str:
    """The key of a run in the database: what the run computes from.

    The SHA-256 (:func:`~workbench.study.sweep.spec.content_hash`) of the task's problem
    mapping, the registered planner, its settings, the repeat number and ``reads``, the
    inputs the run reads by content (label -> SHA-256, from
    :func:`~workbench.study.sweep.spec.task_reads`) as sorted pairs.  An edited model file,
    URDF or result file, or another control under a run database's ``#ID``, gives another
    key, so the run is done again instead of being taken as already in the database.

    Keys written before ``reads`` joined the key hold no file contents; a database written
    then matches none of its runs, and the sweep runs them all once more.
    """
    return content_hash({"problem": problem, "planner": planner, "settings": settings,
                         "repeat": repeat, "reads": sorted(reads.items())})


def jobs(sweep: Sweep) -> list[dict]:
    """Every run of the sweep as a job, in task order (duplicates dropped), keyed by
    :func:`run_key`; each distinct task is loaded once here to learn what it reads."""
    out, seen = [], set()
    tasks = sweep.tasks()
    for task, reads in zip(tasks, task_reads(sweep, tasks)):
        problem_hash = content_hash(task.problem)
        for entry in sweep.planners:
            for r in range(sweep.repeat):
                key = run_key(task.problem, entry.name, entry.settings, r, reads[entry.label])
                if key in seen:
                    continue
                seen.add(key)
                out.append({"run_key": key, "sweep": sweep.name, "task": task.index,
                            "repeat": r, "planner": entry.label, "solver": entry.name,
                            "settings": entry.settings, "inputs": task.inputs,
                            "problem": task.problem, "problem_hash": problem_hash,
                            "base_dir": str(sweep.base_dir.resolve())})
    return out


def run_job(job: dict) -> tuple[dict, dict | None]:
    """Plan and verify one job; the row for the database and the control (or None).

    A task whose values make an invalid problem (a negative horizon drawn, say) is a row
    with status ``invalid_input``; an unexpected exception is a row with status
    ``crashed`` (a defect of nhplan, reported with its type): neither stops the sweep.
    """
    if not _VERSIONS:
        _VERSIONS.update(versions())
    row = {k: job[k] for k in ("run_key", "sweep", "task", "repeat", "planner", "solver",
                               "settings", "inputs", "problem_hash", "problem")}
    row.update(endpoint_error=None, energy=None, state_energy=None, path_length=None,
               objective=None, final_time=None, min_margin=None, iterations=None, build_time=None, solve_time=None,
               verify_time=None, warnings=[], versions=_VERSIONS,
               worker=f"{socket.gethostname()}:{os.getpid()}")
    control = None
    try:
        problem = task_problem(job["problem"], job["base_dir"])
        result = solve(problem, job["solver"], job["settings"], cache=_CACHE)
    except InputError as exc:
        row.update(status="invalid_input", success=0, message=str(exc))
    except Exception as exc:                              # noqa: BLE001 - recorded, not lost
        row.update(status="crashed", success=0, message=f"{type(exc).__name__}: {exc}"[:2000])
    else:
        v = result.verification
        row.update(status=result.status.value, success=int(result.success),
                   message=result.message, iterations=result.iterations,
                   build_time=result.times.get("build"), solve_time=result.times.get("solve"),
                   verify_time=result.times.get("verify"), warnings=list(result.warnings))
        if v is not None:
            row.update(endpoint_error=v.endpoint_error, energy=v.energy,
                       state_energy=v.state_energy, path_length=v.path_length,
                       objective=v.objective, final_time=result.problem.T,
                       min_margin=min((m["margin"] for m in v.margins), default=None))
        if result.control is not None:
            control = result.control.to_dict()
    row["finished"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    for k in ("endpoint_error", "energy", "state_energy", "path_length", "objective",
              "min_margin"):
        if row[k] is not None and not np.isfinite(row[k]):
            row[k] = None
    return row, control


# -- the writer ---------------------------------------------------------------
def run_sweep(sweep: Sweep, db_path: str, workers: int | None = None,
              scheduler: str | None = None, progress: bool | None = None,
              log: Callable[[str], None] = print) -> dict:
    """Run every job of ``sweep`` that the database does not hold yet; return counts.

    ``workers``: processes of the local pool (default: the core count; 1 runs in this
    process); ``scheduler``: the address of a Dask scheduler instead.  ``progress``: a
    progress bar on stderr (default: when stderr is a terminal).
    """
    if scheduler is not None:
        check_scheduler(scheduler)
    check_database(db_path)          # a foreign or damaged file: refused before any work
    every = jobs(sweep)
    with RunDatabase(db_path) as db:
        db.register_sweep(sweep.name, sweep.to_dict(),
                          datetime.now(timezone.utc).isoformat(timespec="seconds"))
        done = db.finished_keys()
        todo = [j for j in every if j["run_key"] not in done]
        where, results = executor(todo, run_job, workers, scheduler)
        log(f"nhplan sweep {sweep.path}: {len(every)} runs ({len(sweep.planners)} planners), "
            f"{len(every) - len(todo)} already in {db_path}, {len(todo)} to run on {where}")
        counts = {"runs": len(every), "skipped": len(every) - len(todo), "written": 0,
                  "verified": 0}
        t0 = time.perf_counter()
        first = None
        bar = _progress(len(todo), progress)
        try:
            for row, control in results:
                first = first or time.perf_counter()
                db.insert(row, control)
                counts["written"] += 1
                counts["verified"] += row["success"]
                bar.update(1)
        except KeyboardInterrupt:
            bar.close()
            log(f"interrupted: {counts['written']} runs written to {db_path}; run the same "
                f"command again to resume")
            raise
        bar.close()
        end = time.perf_counter()
        counts["seconds"] = end - t0
        counts["steady_seconds"] = end - first if first else 0.0   # after the workers started
    return counts


def _progress(total: int, enabled: bool | None):
    from tqdm import tqdm
    return tqdm(total=total, unit="run", file=sys.stderr, dynamic_ncols=True, smoothing=0.1,
                disable=(not sys.stderr.isatty()) if enabled is None else not enabled)


def summary_rows(rows: Iterable[dict]) -> list[dict]:
    """Per planner label: runs, verified, median energy and solve time of verified runs."""
    by = {}
    for r in rows:
        by.setdefault(r["planner"], []).append(r)
    out = []
    for label, rs in by.items():
        ok = [r for r in rs if r["success"]]
        out.append({"planner": label, "runs": len(rs), "verified": len(ok),
                    "median_energy": float(np.median([r["energy"] for r in ok])) if ok else None,
                    "median_solve_time": float(np.median([r["solve_time"] for r in ok]))
                    if ok else None})
    return out


__all__ = ["check_scheduler", "jobs", "run_job", "run_key", "run_sweep", "summary_rows"]
