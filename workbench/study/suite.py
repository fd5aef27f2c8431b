"""``nhplan suite``: every planner on every problem of a set, one table.

Per problem and planner: status, verified endpoint error, control energy and its ratio
to the least energy any planner reached *with a verified plan* on that problem,
iterations and wall time (build + solve + verify).  A planner that does not apply gets
a row saying so.  Used for the model library (``problems/library``) and the hard-task
suite.
"""

from __future__ import annotations

from pathlib import Path

from ..inputs.errors import InputError
from ..planners import PLANNERS, planner_class
from ..solve import solve
from ..planners.status import Status
from ..solve import load_problem
from ..verification.quality import relative_warnings


def problem_files(paths: list[str]) -> list[Path]:
    """Files as given; a folder stands for its ``*.yaml`` files."""
    out = []
    for p in map(Path, paths):
        out += sorted(p.glob("*.yaml")) if p.is_dir() else [p]
    if not out:
        raise InputError("suite: no problem files found in " + ", ".join(paths))
    return out


def run(paths: list[str], solvers: list[str] | None = None, log=print) -> list[dict]:
    names = solvers or sorted(PLANNERS)
    for n in names:
        planner_class(n)
    problems = [(p, load_problem(p)) for p in problem_files(paths)]     # all inputs first
    rows = []
    for path, pb in problems:
        task, results = [], []
        for name in names:
            row = {"problem": path.stem, "model": pb.model.name, "planner": name}
            r = solve(pb, solver=name)
            results.append(r)
            if r.status is Status.NOT_APPLICABLE:
                task.append({**row, "status": r.status, "success": False})
                continue
            task.append({**row, "status": r.status, "success": r.success,
                         "error": r.endpoint_error, "energy": r.energy,
                         "iterations": r.iterations if planner_class(name).iterative else None,
                         "time": sum(r.times.values()),
                         "warnings": r.warnings})
        for name, extra in relative_warnings(results).items():
            next(t for t in task if t["planner"] == name)["warnings"] += extra
        best = min((t["energy"] for t in task if t["success"]), default=None)
        for t in task:
            if best and t.get("energy") is not None and t["success"]:
                t["ratio"] = t["energy"] / best
        rows += task
        log(table(task, header=not rows[:-len(task)]))
    return rows


def _cell(row: dict, key: str) -> str:
    value = row.get(key)
    if value is None:
        return "–"
    if key == "error":
        return f"{value:.1e}"
    if key in ("energy",):
        return f"{value:.6g}"
    if key == "ratio":
        return f"{value:.3f}"
    if key == "time":
        return f"{value:.2f}"
    if key == "warnings":
        return str(len(value)) if value else ""
    return str(value)


COLUMNS = [("problem", "problem"), ("planner", "planner"), ("status", "status"),
           ("error", "verified error"), ("energy", "∫|u|² dt"), ("ratio", "energy / best"),
           ("iterations", "iterations"), ("time", "time [s]"), ("warnings", "warnings")]


def table(rows: list[dict], header: bool = True) -> str:
    lines = []
    if header:
        lines += ["| " + " | ".join(label for _, label in COLUMNS) + " |",
                  "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(_cell(r, k) for k, _ in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)
