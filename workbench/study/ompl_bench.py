"""nhplan's planners against OMPL's control planners on the same problems
(``nhplan bench-ompl``): solved, seconds, path length, control energy.

nhplan's rows are verified results (the driver's re-simulation; seconds = build + solve);
OMPL's rows are its control planners' results re-simulated by nhplan's integrator and
counted solved only within the goal radius and clear of every obstacle
(:mod:`.ompl_control`; seconds = OMPL's planning time).  Path length is the length of the
path point's curve; energy int |u|^2 dt of the controls (OMPL's motions last their own
time, nhplan's the problem's horizon).
"""

from __future__ import annotations

import time
from pathlib import Path

from .ompl_control import CONTROL_PLANNERS, plan_control

NHPLAN_PLANNERS = ("ipopt", "ompl_seed")
COLUMNS = ("problem", "planner", "solved", "seconds", "duration", "path length", "energy")


def rows_for(problem, nhplan_planners=NHPLAN_PLANNERS, control_planners=CONTROL_PLANNERS,
             seed: int = 0, propagations: int = 20000, goal_radius: float = 0.1) -> list[dict]:
    """One row per planner on ``problem``."""
    from ..solve import solve
    rows = []
    for name in nhplan_planners:
        t0 = time.perf_counter()
        r = solve(problem, solver=name, yardstick=False)
        seconds = time.perf_counter() - t0
        ok = r.success
        rows.append({"problem": problem.name, "planner": f"nhplan {name}", "solved": ok,
                     "seconds": seconds, "duration": problem.T,
                     "path length": r.verification.path_length if ok else None,
                     "energy": r.energy if ok else None})
    for name in control_planners:
        run = plan_control(problem, name, seed, propagations, goal_radius)
        rows.append({"problem": problem.name, "planner": f"OMPL control {name}",
                     "solved": run.solved, "seconds": run.seconds, "duration": run.duration,
                     "path length": run.length if run.solved else None,
                     "energy": run.energy if run.solved else None})
    return rows


def markdown(rows: list[dict]) -> str:
    """The rows as a Markdown table."""
    def cell(v):
        if v is None:
            return "–"
        if isinstance(v, bool):
            return "yes" if v else "no"
        return f"{v:.3g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(cell(r[c]) for c in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


def run(paths, seed: int = 0, propagations: int = 20000, goal_radius: float = 0.1,
        nhplan_planners=NHPLAN_PLANNERS, control_planners=CONTROL_PLANNERS) -> list[dict]:
    """Every problem file of ``paths``; prints the table."""
    from ..solve import load_problem
    rows = []
    for path in paths:
        rows += rows_for(load_problem(Path(path)), nhplan_planners, control_planners, seed,
                         propagations, goal_radius)
    print(f"goal region: |q(end) - qd| <= {goal_radius:g}; OMPL budget {propagations} "
          f"propagations, seed {seed}")
    print(markdown(rows))
    return rows


__all__ = ["markdown", "rows_for", "run"]
