"""``nhplan bench-sweep``: plans per second per core of each planner in a sweep, and how
the throughput scales with local workers and on a Dask LocalCluster.

Rates are counted from the first finished run to the last (the seconds a pool or cluster
needs to start its processes are left out).  "planning only" divides the runs by the sum
of their build and solve times, without the verification; "verified" is the rate of the
whole job as a sweep runs it (problem set-up, plan, re-simulation, checks, database
row).  Machines are shared: compare the ratios within one run.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import replace
from pathlib import Path

from ...storage.run_database import RunDatabase
from .runner import run_sweep
from .spec import load_sweep


def _run(sweep, db, **kw) -> tuple[float, list[dict]]:
    counts = run_sweep(sweep, db, progress=False, log=lambda s: None, **kw)
    with RunDatabase(db, create=False) as conn:
        rows = conn.runs()
    return (counts["written"] - 1) / max(counts["steady_seconds"], 1e-9), rows


def run(sweep_path: str, tasks: int = 60, scaling_planner: str = "lji",
        dask: bool = True) -> dict:
    sweep = load_sweep(sweep_path)
    if not any(a.random for a in sweep.axes):
        from ...inputs.errors import InputError
        raise InputError(f"{sweep_path}: bench-sweep needs a sweep with random axes "
                         f"(samples sets the number of tasks)")
    sized = replace(sweep, samples=tasks, repeat=1)
    out = {"planners": {}, "scaling": {}}
    print(f"nhplan bench-sweep {sweep_path}: {tasks} tasks per planner, model "
          f"{sweep.problem.model.name}, {os.cpu_count()} cores")
    print(f"  {'planner':<12}{'verified plans/s/core':>23}{'planning only':>15}"
          f"{'verified':>10}")
    with tempfile.TemporaryDirectory() as tmp:
        for entry in sweep.planners:
            one = replace(sized, planners=(entry,))
            rate, rows = _run(one, Path(tmp) / f"serial_{entry.label}.sqlite", workers=1)
            planning = len(rows) / sum(r["build_time"] + r["solve_time"] for r in rows
                                       if r["solve_time"] is not None)
            ok = sum(r["success"] for r in rows)
            out["planners"][entry.label] = {"verified_rate": rate, "planning_rate": planning,
                                            "verified": ok, "runs": len(rows)}
            print(f"  {entry.label:<12}{rate:>23.1f}{planning:>15.1f}{ok:>6}/{len(rows)}")
        entry = next((p for p in sweep.planners if p.label == scaling_planner), sweep.planners[0])
        many = replace(sized, samples=4 * tasks, planners=(entry,))
        print(f"  scaling, {entry.label} on {4 * tasks} tasks (runs/s, steady state):")
        rates = {}
        rates["1 process"], _ = _run(many, Path(tmp) / "serial.sqlite", workers=1)
        rates["pool 2"], _ = _run(many, Path(tmp) / "pool2.sqlite", workers=2)
        try:
            from distributed import LocalCluster
        except ImportError:
            dask = False
            print("    (no LocalCluster run: Dask is not installed; pip install 'nhplan[dask]')")
        if dask:
            with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                              dashboard_address=None, processes=True) as cluster:
                rates["LocalCluster 2"], _ = _run(many, Path(tmp) / "dask.sqlite",
                                                  scheduler=cluster.scheduler_address)
        base = rates["1 process"]
        for k, v in rates.items():
            print(f"    {k:<16}{v:8.1f} runs/s   x{v / base:5.2f} of one worker"
                  + (f"   {100 * (v / rates['pool 2'] - 1):+.1f} % against the pool of 2"
                     if k.startswith("LocalCluster") else ""))
        out["scaling"] = rates
    return out
