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

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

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
                + ("" if self.problem.objective.is_default or self.objective is None else
                   f"objective={self.objective:.6g}, ")
                + (f"T={self.problem.T:.6g}, " if self.problem.free_horizon else "")
                + f"iterations={self.iterations}, time={sum(self.times.values()):.3f} s, "
                f"warnings={len(self.warnings)})")

    @property
    def objective(self) -> float | None:
        """The problem's objective J of the verified motion (None without one)."""
        return None if self.verification is None else self.verification.objective

    @cached_property
    def trajectory(self) -> "Trajectory | None":
        """The verified motion as named arrays (None if there is no re-simulation); built
        once, so ``result[name]`` in a loop does not map the outputs over every sample again."""
        return None if self.verification is None else Trajectory.of(self)

    def keys(self) -> list[str]:
        """The names ``result[name]`` takes: those of :attr:`trajectory` ('t', the states,
        controls and outputs), none if the plan was not re-simulated."""
        return [] if self.verification is None else self.trajectory.keys()

    def __getitem__(self, name: str) -> np.ndarray:
        """``result["theta1"]`` is ``result.trajectory["theta1"]``."""
        return self._trajectory("result[...]")[name]

    def __contains__(self, name) -> bool:
        return name in self.keys()

    def __iter__(self):
        return iter(self.keys())

    def to_dataframe(self):
        """The verified trajectory as a pandas DataFrame (:meth:`Trajectory.to_dataframe`)."""
        return self._trajectory("to_dataframe").to_dataframe()

    def save(self, folder: str | Path) -> list[Path]:
        """Write result.json and trajectories.csv into ``folder`` (created if absent), each
        whole or not at all; :func:`load_result` reads the folder back.  Returns the files."""
        return save(self, folder)       # the module's save (a method is no enclosing scope)

    def _trajectory(self, what: str) -> "Trajectory":
        if self.verification is None:
            from .inputs.errors import InputError
            raise InputError(f"{what}: the result has no trajectory (status "
                             f"{self.status.value}: the planner returned no control)")
        return self.trajectory

    @property
    def endpoint_error(self) -> float | None:
        return None if self.verification is None else self.verification.endpoint_error

    @property
    def energy(self) -> float | None:
        return None if self.verification is None else self.verification.energy

    def metrics(self) -> dict:
        """The verified measures of the plan by name (None where there is no re-simulation):
        end-point errors, energies, path length, the problem's objective (its value and in
        words) and horizon, constraint margins, the energy yardstick and the problem's
        tolerance; as stored under ``metrics`` in result.json."""
        v = self.verification
        return {
            "verified_endpoint_error": None if v is None else v.endpoint_error,
            "verified_endpoint": None if v is None else v.endpoint.tolist(),
            "planner_endpoint_error": self.planner_endpoint_error,
            "control_energy": None if v is None else v.energy,
            "state_energy": None if v is None else v.state_energy,
            "path_length": None if v is None else v.path_length,
            "objective": self.objective,
            "objective_stated": self.problem.objective.describe(self.problem.model.control_names),
            "horizon": self.problem.T,
            "constraint_margins": None if v is None else v.margins,
            "energy_yardstick": None if self.yardstick is None else self.yardstick["energy"],
            "tolerance": self.problem.tolerance,
        }


def versions() -> dict:
    import casadi
    import yaml
    # matplotlib's version read from its metadata, not by importing it: a result written
    # without figures does not load matplotlib (tests/test_startup.py)
    return {"nhplan": installed_version("nhplan") or "unknown",
            "python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": np.__version__, "matplotlib": installed_version("matplotlib"),
            "pyyaml": yaml.__version__}


def installed_version(distribution: str) -> str | None:
    """The version of an installed distribution, from the name of its ``NAME-VERSION.dist-info``
    folder on ``sys.path`` (the first, as the import system finds packages); importlib.metadata
    where there is none.  Reading the folder's name spares a solve importlib.metadata's
    email parser (a tenth of a second of CPU, a third of ``import casadi``)."""
    import os
    import re
    import sys
    wanted = re.sub(r"[-_.]+", "_", distribution).lower()
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for name in names:
            found = re.fullmatch(r"(.+?)-([^-]+)\.dist-info", name)
            if found and re.sub(r"[-_.]+", "_", found[1]).lower() == wanted:
                return found[2]
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(distribution)
    except PackageNotFoundError:
        return None


@dataclass(frozen=True, repr=False)
class Trajectory(Mapping):
    """The re-simulated motion by name: ``traj["theta2"]``, ``traj.t``, ``traj.outputs``;
    a read-only mapping name -> array (``keys()``, ``in``, ``items()``, ``dict(traj)``).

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

    def keys(self) -> list[str]:
        """Every name it holds: 't', then the states, controls and outputs (the columns of
        trajectories.csv and of :meth:`to_dataframe`)."""
        return ["t", *self.states, *self.controls, *self.outputs]

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        for table in (self.states, self.controls, self.outputs):
            if name in table:
                return table[name]
        known = [*self.states, *self.controls, *self.outputs]
        raise KeyError(f"{name!r} is no state, control or output (known: {', '.join(known)})")

    def __iter__(self):
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def __repr__(self) -> str:
        t = self.t
        return (f"Trajectory({len(t)} samples, t in [{t[0]:g}, {t[-1]:g}] s, states: "
                f"{_names(self.states)}; controls: {_names(self.controls)}; outputs: "
                f"{_names(self.outputs)})")

    def to_dataframe(self):
        """A pandas DataFrame with one column per name of :meth:`keys`, one row per sample
        (pandas is optional: ``pip install 'nhplan[notebook]'``)."""
        from .storage.run_database import import_pandas
        return import_pandas().DataFrame({name: self[name] for name in self})


def _names(names, most: int = 6) -> str:
    """Names for a one-line repr: the first ``most`` and how many more."""
    names = [n[:24] for n in names]
    shown = ", ".join(names[:most]) or "none"
    return shown + (f", ... ({len(names) - most} more)" if len(names) > most else "")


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
                    "controls": list(model.control_names),
                    **({"pose_goal": pb.goal.description} if pb.goal.kind == "pose" else {})},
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
        "verification": {"integrator": "CasADi cvodes (Adams-Moulton; BDF where that fails), "
                                       "restarted at every breakpoint",
                         "abstol": DEFAULT_TOLERANCE, "reltol": DEFAULT_TOLERANCE},
        "versions": versions(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    })


def trajectories_csv(result: PlanResult) -> str:
    """The verified trajectory: t, states, controls and model outputs, one row per time."""
    trajectory = Trajectory.of(result)
    table = np.column_stack([trajectory[name] for name in trajectory])
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(trajectory.keys())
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


def load_result(path: str | Path, base_dir: str | Path | None = None) -> PlanResult:
    """A plan read back as a :class:`PlanResult`, from wherever nhplan keeps one:

    * a result.json written by :func:`save` (``nhplan solve --out``), or the folder
      holding it;
    * ``runs.sqlite#ID``: run ID of a sweep's run database (as ``initial_control:
      {result: runs.sqlite#ID}`` names it); the task's relative paths (model files) are
      resolved against ``base_dir``, by default the database's folder.

    The problem is rebuilt (from the echo in the file, relative paths resolved against the
    problem's folder recorded at save time; or from the run's task) and the stored control
    is re-simulated, so the trajectory and every metric are recomputed, not trusted.
    Anything else is refused with one line naming ``path`` (:class:`InputError`).
    """
    from .inputs.errors import InputError
    from .inputs.reading import check_path
    from .storage.run_database import split_run_reference
    check_path(path, "path")
    text = str(path)
    reference = None if Path(text).exists() else split_run_reference(text, "path")
    if reference:
        database = Path(reference[0])
        if not database.is_file():
            raise InputError(f"path: no run database {reference[0][:200]} (name the file "
                             f"that 'nhplan sweep --db' wrote, then #ID)")
        return _load_run(database, reference[1], Path(base_dir or database.parent))
    target = Path(text)
    if not target.exists():
        raise InputError(f"path: no file or folder {text[:200]} (give a result.json, the "
                         f"folder holding it, or runs.sqlite#ID)")
    if target.is_dir():
        if not (target / "result.json").is_file():
            raise InputError(f"path: the folder {text[:200]} holds no result.json (give the "
                             f"folder that 'nhplan solve --out' or result.save wrote)")
        target = target / "result.json"
    return _load_file(target)


def _load_file(path: Path) -> PlanResult:
    """A result.json read back (:func:`load_result`)."""
    from .inputs.errors import ProblemError
    from .problem.task import problem_from_dict
    from .inputs.reading import read_json
    data = read_json(path)
    try:
        info = data["problem"]
        base = Path(info.get("base_dir") or path.parent)
        problem = problem_from_dict(info["echo"], base_dir=base, default_name=info["name"])
        status = Status(data["status"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ProblemError(f"{path}: not a result file of nhplan ({exc})") from None
    stats = data.get("stats", {})
    return _result(problem, data.get("control"), str(path), status=status,
                   message=data.get("message", ""), solver=data.get("solver", ""),
                   settings=data.get("settings", {}),
                   iterations=int(stats.get("iterations", 0)),
                   times=dict(stats.get("times", {})), history=list(data.get("history", [])),
                   planner_endpoint_error=data.get("metrics", {}).get("planner_endpoint_error"),
                   extra=dict(data.get("extra", {})), warnings=list(data.get("warnings", [])))


def _load_run(path: Path, run_id: int, base_dir: Path) -> PlanResult:
    """Run ``run_id`` of the run database at ``path`` read back (:func:`load_result`)."""
    from .inputs.errors import InputError, one_line
    from .problem.task import problem_from_dict
    from .storage.run_database import RunDatabase
    with RunDatabase(path, create=False, where="path") as db:
        row = db.run(run_id)
        if row is None:
            count, low, high = db.run_ids()
            raise InputError(f"path: {path} has no run {run_id} (" + (
                f"its {count} runs have ids {low} to {high}" if count else "it holds no runs")
                + "; open_runs(path).to_dataframe() lists them)")
        control = db.control(run_id)
    if control is None:
        raise InputError(f"path: run {run_id} of {path} stored no plan (status "
                         f"{row['status']}: {one_line(row['message'], 160)})")
    problem = problem_from_dict(row["problem"], base_dir=base_dir, default_name="task")
    times = {k: row[f"{k}_time"] for k in ("build", "solve", "verify")
             if row[f"{k}_time"] is not None}
    extra = {"run": {"database": str(path), "id": run_id, "sweep": row["sweep"],
                     "task": row["task"], "repeat": row["repeat"], "planner": row["planner"],
                     "inputs": row["inputs"]}}
    return _result(problem, control, f"path: {path}#{run_id}", status=Status(row["status"]),
                   message=row["message"], solver=row["solver"], settings=row["settings"],
                   iterations=row["iterations"] or 0, times=times, history=[],
                   planner_endpoint_error=None, extra=extra, warnings=row["warnings"])


def _result(problem, control: dict | None, where: str, **fields) -> PlanResult:
    """A stored plan (``fields``: the rest of :class:`PlanResult`'s) with its control
    checked against the problem and re-simulated."""
    from dataclasses import replace
    from .dynamics.control_files import from_dict_checked
    from .verification.verify import verify
    if problem.free_horizon is not None and isinstance(control, dict) and \
            isinstance(control.get("breakpoints"), list) and control["breakpoints"]:
        problem = replace(problem, T=float(control["breakpoints"][-1]))   # the chosen T
    control = None if control is None else from_dict_checked(control, problem.model.m,
                                                             problem.T, where)
    verification = None if control is None else verify(problem, control)
    return PlanResult(problem=problem, control=control, verification=verification, **fields)
