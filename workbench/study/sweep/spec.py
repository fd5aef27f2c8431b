"""Sweep files: a base problem, axes over its inputs, and the planners to run on each task.

::

    name: paper_claim
    problem: ../src_paper.yaml            # relative to the sweep file
    seed: 2026                            # random axes are reproducible
    samples: 200                          # draws of the random axes
    axes:
      goal.theta1: {uniform: [pi/6 - 0.3, pi/6 + 0.3]}
      goal.theta2: {uniform: [pi/2 - 0.3, pi/2 + 0.3]}
      horizon: {values: [15, 20]}         # grid axes: every combination
      model.parameters.p: {linspace: [0, 0.04, 5]}
    planners: [lji, lji_energy, {name: ipopt, label: ipopt_fine, settings: {N: 200}}, sinusoid]
    repeat: 1                             # runs of each (task, planner), for timing noise

The tasks are the product of the grid axes (``values``, ``linspace``) with ``samples``
draws of the random axes (``uniform``), drawn from one generator seeded by ``seed``, in
the order the file gives them.  Axis paths: ``horizon``, ``tolerance``, ``start`` and
``goal`` (whole vectors with ``values``) or ``start.NAME`` / ``goal.NAME`` (one state),
``model.parameters.NAME`` and ``initial_control`` (``values``: a list of descriptions).

A task's problem is the base problem file with the axes' values written in and its
settings files read in, so that a task is one self-contained mapping.  The files it still
names (a model file or URDF, a result file or run database as initial control, in the
problem or in planner settings) are read where the task is loaded; their contents, learnt
by :func:`task_reads`, join the mapping in the key of a run in the database, so a run is
done again when one of them changes.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...inputs.errors import ProblemError
from ...planners import PLANNERS, planner_class
from ...problem import Problem
from ...solve import load_problem, problem_from_dict
from ...inputs.reading import read_yaml, record_reads
from ...inputs.validation import check_keys, did_you_mean, int_between, number

TOP_KEYS = ("name", "description", "problem", "seed", "samples", "axes", "planners", "repeat")
KINDS = ("values", "linspace", "uniform")
MAX_RUNS = 1_000_000
"""The most runs one sweep may hold (tasks x planners x repeat)."""


@dataclass(frozen=True)
class Axis:
    path: str
    kind: str                      # values | linspace | uniform
    values: tuple = ()             # grid axes
    low: float = 0.0               # uniform
    high: float = 0.0

    @property
    def random(self) -> bool:
        return self.kind == "uniform"


@dataclass(frozen=True)
class PlannerEntry:
    label: str                     # unique in the sweep: the column of reports
    name: str                      # the registered planner
    settings: dict


@dataclass(frozen=True)
class Task:
    index: int
    inputs: dict                   # axis path -> value
    problem: dict                  # the base problem with the inputs written in


@dataclass(frozen=True)
class Sweep:
    name: str
    description: str
    path: Path
    base: dict                     # the base problem, settings files read in
    base_dir: Path
    axes: tuple
    samples: int
    seed: int
    planners: tuple
    repeat: int
    problem: Problem               # the base problem, validated

    def tasks(self) -> list[Task]:
        grid = [a for a in self.axes if not a.random]
        rand = [a for a in self.axes if a.random]
        rng = np.random.default_rng(self.seed)
        draws = [{a.path: float(rng.uniform(a.low, a.high)) for a in rand}
                 for _ in range(self.samples if rand else 1)]
        out = []
        for combo in itertools.product(*[a.values for a in grid]):
            for draw in draws:
                inputs = {**{a.path: v for a, v in zip(grid, combo)}, **draw}
                out.append(Task(len(out), inputs, apply(self.base, inputs, self.problem)))
        return out

    def to_dict(self) -> dict:
        """The sweep as stored in the database (for reports)."""
        return {"name": self.name, "description": self.description, "file": str(self.path),
                "seed": self.seed, "samples": self.samples, "repeat": self.repeat,
                "axes": [{"path": a.path, "kind": a.kind, "values": list(a.values),
                          "low": a.low, "high": a.high} for a in self.axes],
                "planners": [{"label": p.label, "name": p.name, "settings": p.settings}
                             for p in self.planners]}


def content_hash(value: Any) -> str:
    """SHA-256 of the canonical JSON of ``value`` (sorted keys)."""
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file (the base problem and every axis, at load)."""
    path = Path(path)
    data = read_yaml(path)
    if data is None:
        raise ProblemError(f"{path}: the file is empty")
    check_keys(data, TOP_KEYS, "", required=("problem", "planners"))
    if not isinstance(data["problem"], str):
        raise ProblemError("problem: expected the path of a problem file")
    problem_path = Path(data["problem"])
    if not problem_path.is_absolute():
        problem_path = path.parent / problem_path
    problem = load_problem(problem_path)
    base = inline_settings(problem)
    axes = tuple(_axis(k, v, problem) for k, v in _mapping(data.get("axes") or {}, "axes").items())
    random_axes = any(a.random for a in axes)
    if "samples" in data and not random_axes:
        raise ProblemError("samples: the sweep has no random axis (uniform) to draw; "
                           "remove samples or add a uniform axis")
    if random_axes and "samples" not in data:
        raise ProblemError("samples: required with random axes (uniform): how many draws")
    samples = int_between(1, MAX_RUNS)(data.get("samples", 1), "samples")
    seed = int_between(0, 2 ** 63 - 1)(data.get("seed", 0), "seed")
    repeat = int_between(1, 1000)(data.get("repeat", 1), "repeat")
    planners = _planners(data["planners"], problem)
    tasks = samples if random_axes else 1
    for a in axes:
        tasks *= 1 if a.random else len(a.values)
    runs = tasks * len(planners) * repeat
    if runs > MAX_RUNS:
        raise ProblemError(f"axes: {tasks} tasks x {len(planners)} planners x {repeat} "
                           f"repeats = {runs} runs, more than {MAX_RUNS}; split the sweep")
    return Sweep(str(data.get("name", path.stem)), str(data.get("description", "")), path,
                 base, problem.base_dir, axes, samples, seed, planners, repeat, problem)


def inline_settings(problem: Problem) -> dict:
    """The problem as read, with settings given by file path replaced by their content."""
    data = copy.deepcopy(dict(problem.echo))
    data.pop("solver", None)
    others = {k: dict(v) for k, v in problem.settings.items() if k != problem.solver}
    if problem.solver:
        data["solver"] = {"name": problem.solver,
                          "settings": dict(problem.settings.get(problem.solver, {}))}
    data["planner_settings"] = others
    return data


def apply(base: dict, inputs: dict, problem: Problem) -> dict:
    """The base problem with the axis values ``inputs`` written in."""
    data = copy.deepcopy(base)
    names = problem.model.state_names
    for path, value in inputs.items():
        head, _, rest = path.partition(".")
        if head in ("start", "goal") and rest:
            vec = list(data[head]) if isinstance(data[head], list) else list(
                getattr(problem, "q0" if head == "start" else "qd"))
            vec[names.index(rest)] = value
            data[head] = vec
        elif head == "model":
            model = data["model"] if isinstance(data["model"], dict) else {"name": data["model"]}
            model = dict(model)
            model["parameters"] = {**(model.get("parameters") or {}), rest.split(".", 1)[1]: value}
            data["model"] = model
        else:
            data[path] = value
    return data


def task_problem(task_data: dict, base_dir: str | Path) -> Problem:
    return problem_from_dict(task_data, base_dir=base_dir, default_name="task")


def task_reads(sweep: Sweep, tasks: list[Task]) -> list[dict[str, dict[str, str]]]:
    """What each run of the sweep reads, by content: the part of its run key that the task
    mapping does not hold.

    Parameters
    ----------
    sweep : Sweep
    tasks : list of Task
        ``sweep.tasks()``.

    Returns
    -------
    list of dict
        One per task, in the order of ``tasks``: planner label -> {label: SHA-256 hex}, the
        inputs recorded by :func:`workbench.inputs.reading.record_reads` while the task's
        problem is loaded (as a worker loads it) and that planner's settings are checked
        against it: model files and URDFs (with the library models their feedbacks name),
        result files and runs of run databases (``runs.sqlite#ID``), wherever the task or
        the settings name them.  Labels are relative to the base problem's folder, so a
        sweep folder moved elsewhere keeps its keys.

    Notes
    -----
    Each distinct task mapping is loaded once, in this process.  A task that is not a valid
    problem (or whose settings do not fit it) keeps what was read before the error: its run
    is a row of status ``invalid_input``, run again once a file it read changes.  Models
    served from ``workbench.models``' memo report the files of the load that filled it.
    """
    base_dir = sweep.base_dir.resolve()
    by_mapping, out = {}, []
    for task in tasks:
        key = content_hash(task.problem)
        if key not in by_mapping:
            by_mapping[key] = _reads(task.problem, sweep.planners, base_dir)
        out.append(by_mapping[key])
    return out


def _reads(data: dict, planners: tuple, base_dir: Path) -> dict[str, dict[str, str]]:
    """Planner label -> the inputs that loading ``data`` and checking that planner's
    settings read (labels relative to ``base_dir``)."""
    problem = None
    with record_reads() as loading:
        try:
            problem = task_problem(data, base_dir)
        except Exception:                 # noqa: BLE001 - the worker reports it in the row
            pass
    out = {}
    for entry in planners:
        reads = dict(loading)
        if problem is not None:
            where = f"planners.{entry.label}.settings"
            cls = planner_class(entry.name)
            with record_reads() as checking:
                try:
                    cls.check_settings(cls.schema.validate(entry.settings, where), problem, where)
                except Exception:         # noqa: BLE001 - likewise
                    pass
            reads.update(checking)
        out[entry.label] = {_relative(k, base_dir): v for k, v in reads.items()}
    return out


def _relative(label: str, base_dir: Path) -> str:
    """A recorded label relative to ``base_dir`` (absolute where it cannot be: another
    drive)."""
    try:
        return Path(os.path.relpath(label, base_dir)).as_posix()
    except ValueError:
        return label


def _mapping(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise ProblemError(f"{where}: expected a mapping")
    return value


def _axis(path: Any, spec: Any, problem: Problem) -> Axis:
    where = f"axes.{path}"
    model = problem.model
    head, _, rest = str(path).partition(".")
    if head in ("start", "goal") and rest:
        if rest not in model.state_names:
            raise ProblemError(f"{where}: the model has no state {rest!r} (states: "
                               f"{', '.join(model.state_names)}){did_you_mean(rest, model.state_names)}")
        scalar = True
    elif head == "model":
        name = rest.partition(".")[2]
        if not rest.startswith("parameters.") or name not in model.parameter_values:
            known = ", ".join(f"model.parameters.{k}" for k in model.parameter_values) or "none"
            raise ProblemError(f"{where}: expected model.parameters.NAME (known: {known})"
                               f"{did_you_mean(name, model.parameter_values)}")
        scalar = True
    elif path in ("horizon", "tolerance"):
        scalar = True
    elif path in ("start", "goal", "initial_control"):
        scalar = False
    else:
        options = ["horizon", "tolerance", "start", "goal", "initial_control",
                   *(f"{h}.{s}" for h in ("start", "goal") for s in model.state_names),
                   *(f"model.parameters.{k}" for k in model.parameter_values)]
        raise ProblemError(f"{where}: not an axis (axes: {', '.join(options)})"
                           f"{did_you_mean(path, options)}")
    spec = _mapping(spec, where)
    check_keys(spec, KINDS, where)
    if len(spec) != 1:
        raise ProblemError(f"{where}: give exactly one of {', '.join(KINDS)}")
    kind, value = next(iter(spec.items()))
    if kind != "values" and not scalar:
        raise ProblemError(f"{where}.{kind}: {path} is not a number; list its values with "
                           f"'values: [...]'")
    if kind == "values":
        if not isinstance(value, list) or not value:
            raise ProblemError(f"{where}.values: expected a non-empty list")
        values = tuple(number(v, f"{where}.values[{i}]") if scalar else v
                       for i, v in enumerate(value))
        return Axis(str(path), kind, values)
    if not isinstance(value, list) or len(value) != (3 if kind == "linspace" else 2):
        form = "[low, high, count]" if kind == "linspace" else "[low, high]"
        raise ProblemError(f"{where}.{kind}: expected {form}")
    low, high = number(value[0], f"{where}.{kind}[0]"), number(value[1], f"{where}.{kind}[1]")
    if not low <= high:
        raise ProblemError(f"{where}.{kind}: low {low:g} is above high {high:g}")
    if kind == "uniform":
        return Axis(str(path), kind, (), low, high)
    count = int_between(1, MAX_RUNS)(value[2], f"{where}.linspace[2]")
    return Axis(str(path), kind, tuple(float(x) for x in np.linspace(low, high, count)))


def _planners(value: Any, problem: Problem) -> tuple:
    if not isinstance(value, list) or not value:
        raise ProblemError(f"planners: expected a list of planner names or {{name, label, "
                           f"settings}} (known: {', '.join(sorted(PLANNERS))})")
    out, labels = [], set()
    for i, item in enumerate(value):
        where = f"planners[{i}]"
        if isinstance(item, str):
            item = {"name": item}
        check_keys(item, ("name", "label", "settings"), where, required=("name",))
        name = item["name"]
        if not isinstance(name, str) or name not in PLANNERS:
            raise ProblemError(f"{where}.name: unknown planner {name!r} (known: "
                               f"{', '.join(sorted(PLANNERS))}){did_you_mean(name, PLANNERS)}")
        label = str(item.get("label", name))
        if label in labels:
            raise ProblemError(f"{where}.label: {label!r} is used twice; give each entry its "
                               f"own label")
        labels.add(label)
        settings = dict(problem.settings.get(name, {}))
        settings.update(_mapping(item.get("settings") or {}, f"{where}.settings"))
        cls = planner_class(name)
        cls.check_settings(cls.schema.validate(settings, f"{where}.settings"), problem,
                           f"{where}.settings")
        out.append(PlannerEntry(label, name, settings))
    return tuple(out)
