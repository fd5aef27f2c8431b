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

import numpy as np

from ..planners.ompl_seed.path import path_space_index
from .ompl_control import CONTROL_PLANNERS, check_planar, plan_control

NHPLAN_PLANNERS = ("ipopt", "ompl_seed")
COLUMNS = ("problem", "planner", "solved", "seconds", "duration", "path length", "energy")


def rows_for(problem, nhplan_planners=NHPLAN_PLANNERS, control_planners=CONTROL_PLANNERS,
             seed: int = 0, propagations: int = 20000, goal_radius: float = 0.1,
             results: dict | None = None) -> list[dict]:
    """One row per planner on ``problem``; nhplan's results also into ``results``."""
    from ..solve import solve
    check_planar(problem)
    rows = []
    for name in nhplan_planners:
        t0 = time.perf_counter()
        r = solve(problem, solver=name, yardstick=False)
        seconds = time.perf_counter() - t0
        if results is not None:
            results[name] = r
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


def seed_figure(result):
    """OMPL's path, the seed's motion and the repaired plan of an ``ompl_seed`` result,
    drawn with the scene and the plan's collision bodies at six instants."""
    from ..dynamics.controls import from_dict
    from ..dynamics.simulate import simulate
    from ..problem.scene import body_outlines
    import matplotlib.pyplot as plt
    from ..report.style import keep_out_zones
    pb, info = result.problem, result.extra["ompl"]
    index = path_space_index(pb.model)
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    path = np.array(info["path"])
    ax.plot(path[:, 0], path[:, 1], "--", color="tab:orange", label="OMPL's path")
    _, seeded = simulate(pb.model.dynamics, from_dict(info["seed_control"]), pb.q0, 4)
    ax.plot(seeded[:, index.x], seeded[:, index.y], ":", color="tab:green",
            label="the seed's motion")
    q = result.verification.q
    ax.plot(q[:, index.x], q[:, index.y], "-", color="tab:blue",
            label=f"repaired ({info['local']['planner']}, verified)")
    for k, i in enumerate(np.linspace(0, len(q) - 1, 6).round().astype(int)):
        for outline in body_outlines(pb.model, q[i]):
            ax.fill(outline[0], outline[1], fill=False, color="tab:blue",
                    alpha=0.25 + 0.75 * k / 5, linewidth=1.0)
    keep_out_zones(ax, pb, pb.model.roles["path"])
    ax.plot(*pb.q0[[index.x, index.y]], "ko", label="start")
    ax.plot(*pb.qd[[index.x, index.y]], "k*", markersize=11, label="goal")
    ax.set(title=f"{pb.name}: OMPL's path repaired by {info['local']['planner']} "
                 f"(energy {result.energy:.3g})", xlabel="x [m]", ylabel="y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=7)
    return fig


def run(paths, seed: int = 0, propagations: int = 20000, goal_radius: float = 0.1,
        nhplan_planners=NHPLAN_PLANNERS, control_planners=CONTROL_PLANNERS,
        figures: str | None = None) -> list[dict]:
    """Every problem file of ``paths``; prints the table; with ``figures`` a folder, each
    verified ``ompl_seed`` plan drawn by :func:`seed_figure` as ``ompl_PROBLEM.png``."""
    from ..solve import load_problem
    rows = []
    for path in paths:
        found = {}
        rows += rows_for(load_problem(Path(path)), nhplan_planners, control_planners, seed,
                         propagations, goal_radius, found)
        seeded = found.get("ompl_seed")
        if figures and seeded is not None and seeded.success:
            out = Path(figures) / f"ompl_{seeded.problem.name}.png"
            out.parent.mkdir(parents=True, exist_ok=True)
            seed_figure(seeded).savefig(out, dpi=110, bbox_inches="tight")
            print(f"  wrote {out}")
    print(f"goal region: |q(end) - qd| <= {goal_radius:g}; OMPL budget {propagations} "
          f"propagations, seed {seed}")
    print(markdown(rows))
    return rows


__all__ = ["markdown", "rows_for", "run", "seed_figure"]
