"""``nhplan bench``: build and solve times of every planner on one problem.

Each figure is the median over ``repeat`` fresh runs (a new planner, new CasADi
functions, every time).  Machines are shared and noisy: compare figures within one
run, not across runs.
"""

from __future__ import annotations

import statistics
import time

from ..planners import PLANNERS
from ..solve import solve
from ..solve import load_problem


def run(problem_path: str, repeat: int = 5, solvers: str | None = None) -> list[dict]:
    t0 = time.perf_counter()
    problem = load_problem(problem_path)
    load_time = time.perf_counter() - t0
    names = solvers.split(",") if solvers else sorted(PLANNERS)
    print(f"nhplan bench {problem_path}: model {problem.model.name}, median of {repeat} runs "
          f"(problem load incl. model derivation: {load_time:.3f} s)")
    print(f"  {'planner':<10}{'build [s]':>11}{'solve [s]':>11}{'build+solve':>13}"
          f"{'verify [s]':>12}{'iters':>7}  verified error")
    rows = []
    for name in names:
        runs = [solve(problem, solver=name) for _ in range(max(1, repeat))]
        med = {k: statistics.median(r.times.get(k, float("nan")) for r in runs)
               for k in ("build", "solve", "verify")}
        r = runs[-1]
        row = {"planner": name, **med, "iterations": r.iterations, "status": r.status,
               "error": r.endpoint_error}
        rows.append(row)
        err = "-" if r.endpoint_error is None else f"{r.endpoint_error:.2e}"
        print(f"  {name:<10}{med['build']:>11.4f}{med['solve']:>11.4f}"
              f"{med['build'] + med['solve']:>13.4f}{med['verify']:>12.4f}{r.iterations:>7}  "
              f"{err} ({r.status})")
    if "lji" in names:
        scaling(problem, repeat)
    return rows


def scaling(problem, repeat: int, grid=(100, 200, 400, 800)) -> None:
    """Solve time per LJI iteration as N grows; linear cost means ratio ~ N / 100."""
    print(f"  lji cost per iteration against N (median of {repeat}; linear would be N/100):")
    base = None
    for N in grid:
        per_it = []
        for _ in range(max(1, repeat)):
            r = solve(problem, solver="lji", settings={**problem.settings.get("lji", {}),
                                                       "N": N, "verbose": False})
            per_it.append(r.times["solve"] / max(1, r.iterations))
        t = statistics.median(per_it)
        base = base or t
        print(f"    N = {N:<5} {1e3 * t:8.2f} ms/iteration   x{t / base:5.2f}   "
              f"iterations {r.iterations}, verified error {r.endpoint_error:.2e}")
