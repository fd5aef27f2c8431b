"""The result of a planning attempt, and its files: result.json and the trajectories,
each file whole or not at all.

Every file is written to a temporary name in the target folder and moved into
place with :func:`os.replace`, which is atomic on POSIX file systems: a reader
never sees half a file, and an interrupted run leaves the previous file intact.
"""

from __future__ import annotations

import csv
import io
import json
import platform
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from dataclasses import dataclass, field

from .dynamics.controls import Control
from .dynamics.simulate import DEFAULT_TOLERANCE
from .planners.status import Status
from .storage.writing import remove_stale_temporaries, write_atomic
from .verification.verify import Verification


@dataclass
class PlanResult:
    """A verified plan (or a failed attempt) with the shared vocabulary.

    ``success`` is true only if the planner converged *and* the independent
    re-simulation reaches the goal within the problem's tolerance.
    """
    status: Status
    message: str
    problem: "Problem"   # noqa: F821 (workbench.problem.Problem)
    solver: str
    settings: dict
    control: Control | None
    verification: Verification | None
    iterations: int
    times: dict
    history: list[dict]
    planner_endpoint_error: float | None
    extra: dict
    warnings: list[str] = field(default_factory=list)
    yardstick: dict | None = None
    """A quick estimate of the minimum energy (:func:`workbench.solve.energy_yardstick`)."""

    @property
    def success(self) -> bool:
        return self.status.success

    def __repr__(self) -> str:
        err, energy = self.endpoint_error, self.energy
        return (f"PlanResult(solver={self.solver!r}, status={self.status.value!r}, "
                f"verified_error={'None' if err is None else f'{err:.2e}'}, "
                f"energy={'None' if energy is None else f'{energy:.6g}'}, "
                f"iterations={self.iterations}, time={sum(self.times.values()):.3f} s, "
                f"warnings={len(self.warnings)})")

    @property
    def trajectory(self) -> "Trajectory | None":
        """The verified motion as named arrays (None if there is no re-simulation)."""
        return None if self.verification is None else Trajectory.of(self)

    @property
    def endpoint_error(self) -> float | None:
        return None if self.verification is None else self.verification.endpoint_error

    @property
    def energy(self) -> float | None:
        return None if self.verification is None else self.verification.energy

    def metrics(self) -> dict:
        v = self.verification
        return {
            "verified_endpoint_error": None if v is None else v.endpoint_error,
            "verified_endpoint": None if v is None else v.endpoint.tolist(),
            "planner_endpoint_error": self.planner_endpoint_error,
            "control_energy": None if v is None else v.energy,
            "state_energy": None if v is None else v.state_energy,
            "path_length": None if v is None else v.path_length,
            "constraint_margins": None if v is None else v.margins,
            "energy_yardstick": None if self.yardstick is None else self.yardstick["energy"],
            "tolerance": self.problem.tolerance,
        }


def versions() -> dict:
    import casadi
    import matplotlib
    import yaml
    from importlib.metadata import PackageNotFoundError, version
    try:
        own = version("nhplan")
    except PackageNotFoundError:
        own = "unknown"
    return {"nhplan": own, "python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": np.__version__, "matplotlib": matplotlib.__version__, "pyyaml": yaml.__version__}


@dataclass(frozen=True)
class Trajectory:
    """The re-simulated motion by name: ``traj["theta2"]``, ``traj.t``, ``traj.outputs``.

    Attributes
    ----------
    t : ndarray, shape (K,)
    states, controls, outputs : dict of name -> ndarray, shape (K,)
    """
    t: np.ndarray
    states: dict
    controls: dict
    outputs: dict

    @classmethod
    def of(cls, result: "PlanResult") -> "Trajectory":
        v, model = result.verification, result.problem.model
        outputs = {}
        if model.outputs:
            values = model.output_function.map(len(v.t))(v.q.T)
            values = [values] if len(model.outputs) == 1 else list(values)
            outputs = {k: np.array(o).ravel() for k, o in zip(model.outputs, values)}
        return cls(v.t, {n: v.q[:, i] for i, n in enumerate(model.state_names)},
                   {n: v.u[:, i] for i, n in enumerate(model.control_names)}, outputs)

    def __getitem__(self, name: str) -> np.ndarray:
        for table in (self.states, self.controls, self.outputs):
            if name in table:
                return table[name]
        known = [*self.states, *self.controls, *self.outputs]
        raise KeyError(f"{name!r} is no state, control or output (known: {', '.join(known)})")


def jsonable(value):
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        x = float(value)
        return x if np.isfinite(x) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if value is None or isinstance(value, (str, int, bool)):
        return value
    return str(value)     # e.g. a date that yaml.safe_load produced


def result_dict(result: PlanResult) -> dict:
    """Everything about a result that JSON can hold (the trajectories go to the CSV)."""
    pb = result.problem
    model = pb.model
    return jsonable({
        "problem": {"name": pb.name, "echo": pb.echo, "base_dir": str(pb.base_dir.resolve()),
                    "model": model.name,
                    "parameters": dict(model.parameter_values), "horizon": pb.T,
                    "start": pb.q0, "goal": pb.qd, "states": list(model.state_names),
                    "controls": list(model.control_names)},
        "solver": result.solver,
        "settings": result.settings,
        "success": result.success,
        "status": result.status.value,
        "message": result.message,
        "warnings": result.warnings,
        "metrics": result.metrics(),
        "stats": {"iterations": result.iterations, "times": result.times},
        "history": result.history,
        "extra": result.extra,
        "control": None if result.control is None else result.control.to_dict(),
        "verification": {"integrator": "CasADi cvodes (BDF), restarted at every breakpoint",
                         "abstol": DEFAULT_TOLERANCE, "reltol": DEFAULT_TOLERANCE},
        "versions": versions(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    })


def trajectories_csv(result: PlanResult) -> str:
    """The verified trajectory: t, states, controls and model outputs, one row per time."""
    v = result.verification
    model = result.problem.model
    outputs = model.output_function
    names = list(model.outputs)
    cols = [v.t[:, None], v.q, v.u]
    if names:
        out = outputs.map(len(v.t))(v.q.T)
        out = [out] if len(names) == 1 else list(out)
        cols.append(np.column_stack([np.array(o).ravel() for o in out]))
    table = np.hstack(cols)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["t", *model.state_names, *model.control_names, *names])
    for row in table:
        writer.writerow([repr(float(x)) for x in row])
    return buf.getvalue()


def save(result: PlanResult, out_dir: str | Path, companions: list[Path] = ()) -> list[Path]:
    """Write trajectories.csv (if the plan was simulated) and then result.json into
    ``out_dir``, each atomically.  result.json comes last and lists the files written with
    it (``companions``: figures, animations written before), so a result.json on disk means
    its set is complete; temporary files of a killed earlier run are removed first."""
    out = Path(out_dir)
    remove_stale_temporaries(out)
    written = list(companions)
    if result.verification is not None:
        write_atomic(out / "trajectories.csv", trajectories_csv(result))
        written.append(out / "trajectories.csv")
    data = result_dict(result)
    data["files"] = sorted(str(p.relative_to(out)) if p.is_relative_to(out) else str(p)
                           for p in written)
    write_atomic(out / "result.json", json.dumps(data, indent=2) + "\n")
    return written + [out / "result.json"]


def load_result(path: str | Path) -> PlanResult:
    """A result file written by ``save`` read back as a :class:`PlanResult`.

    The problem is rebuilt from the echo in the file (relative paths resolved against the
    problem's folder recorded at save time) and the stored control is re-simulated, so the
    trajectory and every metric are recomputed, not trusted from the file.
    """
    from .dynamics.control_files import from_dict_checked
    from .inputs.errors import ProblemError
    from .problem.task import problem_from_dict
    from .verification.verify import verify
    from .inputs.reading import read_json
    path = Path(path)
    data = read_json(path)
    try:
        info = data["problem"]
        base = Path(info.get("base_dir") or path.parent)
        problem = problem_from_dict(info["echo"], base_dir=base, default_name=info["name"])
        status = Status(data["status"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ProblemError(f"{path}: not a result file of nhplan ({exc})") from None
    control = None if data.get("control") is None else from_dict_checked(
        data["control"], problem.model.m, problem.T, str(path))
    verification = None if control is None else verify(problem, control)
    stats = data.get("stats", {})
    return PlanResult(status, data.get("message", ""), problem, data.get("solver", ""),
                      data.get("settings", {}), control, verification,
                      int(stats.get("iterations", 0)), dict(stats.get("times", {})),
                      list(data.get("history", [])),
                      data.get("metrics", {}).get("planner_endpoint_error"),
                      dict(data.get("extra", {})), list(data.get("warnings", [])))
