"""Problem files: YAML -> validated, frozen :class:`Problem`.

A problem names the model and its parameters, the horizon T, the start q0 and
goal qd (in the model's coordinates), the initial control u0 and the planner with
its settings.  Example (``problems/src_paper.yaml``)::

    model: {name: src_manipulator, parameters: {p: 0.02}}
    horizon: 20
    start: [0, 0, pi/8]
    goal: [-pi/10, pi/6, pi/2]
    initial_control: {constant: [pi/120, pi/64]}
    solver: {name: ipopt, settings: {N: 100}}

YAML is read with ``yaml.safe_load`` and numbers may be formulas (``pi/8``), parsed
by :mod:`workbench.inputs.expressions`.  A spatial robot's goal may instead be a mapping,
``{end_effector: {position, orientation}, attitude, joints}`` (:mod:`.goal`).  The start and the goal must lie in the model's
domain (:func:`workbench.models.base.outside_domain`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import constraints as constraint_files
from .goal import Goal, is_pose_goal, pose_goal, state_goal
from .objective import Horizon, Objective, horizon_from, objective_from
from ..dynamics import controls
from ..dynamics.control_files import default_initial_control, from_description
from ..inputs.errors import ModelError, ProblemError
from ..models import ControlAffineSystem, build_model, library, load_model
from ..models.base import outside_domain, sign_violation
from ..models.urdf import OPTIONS as PLANAR_URDF_OPTIONS
from ..models.urdf_spatial import SPATIAL_OPTIONS
from ..inputs.reading import read_yaml
from ..inputs.validation import check_keys, did_you_mean, number, positive_number, vector

TOP_KEYS = ("name", "description", "model", "horizon", "start", "goal", "initial_control",
            "tolerance", "rank_tolerance", "constraints", "scene", "objective", "solver",
            "planner_settings")
URDF_OPTIONS = tuple(dict.fromkeys(PLANAR_URDF_OPTIONS + SPATIAL_OPTIONS))
DEFAULT_TOLERANCE = 1e-8
DEFAULT_RANK_TOLERANCE = 1e-8


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated motion-planning task H_{q0,T}(u) = qd (§3).

    Attributes
    ----------
    model : ControlAffineSystem
    T : float
    q0, qd : ndarray, shape (n,)
        The start and the goal state; for a pose goal, qd is one state that meets it, the
        nearest to the start (:mod:`workbench.problem.goal`).
    goal : Goal
        What q(T) must meet: its residual, Jacobian and the error the tolerance bounds.
    initial_control : Control
    tolerance : float
        A plan is accepted when the verified ``goal.error(q(T))`` is at most this.
    rank_tolerance : float
        Relative singular-value threshold for the Gram-matrix rank verdict.
    solver : str
        Planner name from the problem file (``--solver`` may override it).
    settings : dict
        Planner name -> settings as written (validated by the planner's schema): the
        ``solver.settings`` of the named planner and the ``planner_settings`` of others.
    echo : dict
        The problem as read, for result files.
    constraints : Constraints
        Bounds and path constraints every planner honours and verification checks.
    objective : Objective
        What a plan is judged by (:mod:`workbench.problem.objective`; default int |u|^2 dt).
    free_horizon : Horizon or None
        With ``horizon: {min, max}``: T is chosen by the planner in [min, max] (T is then
        the initial horizon, or, in a result, the chosen one).
    """

    name: str
    description: str
    model: ControlAffineSystem
    T: float
    q0: np.ndarray
    qd: np.ndarray
    initial_control: controls.Control
    tolerance: float
    rank_tolerance: float
    solver: str | None
    settings: Mapping[str, Any]
    echo: Mapping[str, Any] = field(default_factory=dict)
    base_dir: Path = Path(".")
    constraints: constraint_files.Constraints = field(default_factory=constraint_files.Constraints)
    objective: Objective = field(default_factory=Objective)
    free_horizon: Horizon | None = None
    goal: Goal | None = None

    def __post_init__(self):
        if self.goal is None or (self.goal.kind == "state" and not np.array_equal(
                self.goal.state, self.qd)):      # built in Python, or replace(qd=...)
            object.__setattr__(self, "goal", state_goal(self.model, self.qd))
        elif self.goal.model is not self.model:  # dataclasses.replace with another model
            object.__setattr__(self, "goal", self.goal.on(self.model))

    @property
    def horizon(self) -> Horizon:
        """T fixed, or free within the problem's bounds."""
        return self.free_horizon or Horizon(self.T, self.T, self.T)

    def __repr__(self) -> str:
        T = (f"T={self.T:g}" if self.free_horizon is None else
             f"T free in [{self.free_horizon.lower:g}, {self.free_horizon.upper:g}]")
        cons = ", ".join(self.constraints.names()) if self.constraints else "none"
        cons = cons if len(cons) <= 60 else cons[:57] + "..."
        return (f"Problem({self.name!r}, model={self.model.name!r} (n={self.model.n}, "
                f"m={self.model.m}), {T}, q0={_short(self.q0)}, "
                + (f"qd={_short(self.qd)}, " if self.goal.kind == "state" else
                   f"goal={self.goal.describe()!r}, ") +
                f"objective={self.objective.describe(self.model.control_names)!r}, "
                f"constraints: {cons}, solver={self.solver!r})")


def read_problem(path: str | Path) -> Problem:
    """Read and validate a problem file (the planners' settings are checked by
    :func:`workbench.solve.load_problem`, which calls this)."""
    path = Path(path)
    data = read_yaml(path)
    if data is None:
        raise ProblemError(f"{path}: the file is empty")
    return problem_from_dict(data, base_dir=path.parent, default_name=path.stem)


def _model(data: Any, base_dir: Path) -> ControlAffineSystem:
    """``model: NAME``, ``{name: NAME, parameters: {...}}`` (the library) or
    ``{file: path/to/model.yaml, parameters: {...}}`` (relative to the problem file)."""
    if isinstance(data, str):
        data = {"name": data}
    check_keys(data, ("name", "file", "parameters", *URDF_OPTIONS), "model")
    if sum(k in data for k in ("name", "file", "urdf")) != 1:
        raise ProblemError("model: give one of name (a library model: "
                           f"{', '.join(library())}), file (a model file) or urdf (a URDF)")
    extra = [k for k in data if k in URDF_OPTIONS and k != "urdf"]
    if extra and "urdf" not in data:
        raise ProblemError(f"model.{extra[0]}: an option of URDF models; give model.urdf too")
    try:
        if "name" in data:
            name = data["name"]
            if not isinstance(name, str) or name not in library():
                raise ProblemError(f"model.name: unknown model {name!r} (known: "
                                   f"{', '.join(library())}){did_you_mean(name, library())}"
                                   f"; or give model.file")
            model = build_model(name)
        else:
            key = "file" if "file" in data else "urdf"
            if not isinstance(data[key], str) or not data[key]:
                raise ProblemError(f"model.{key}: expected the path of a "
                                   f"{'model file' if key == 'file' else 'URDF'}")
            path = Path(data[key])
            path = path if path.is_absolute() else base_dir / path
            options = {k: data[k] for k in URDF_OPTIONS if k in data and k != "urdf"}
            model = load_model(path, options if key == "urdf" else None)
    except ModelError as exc:
        raise ProblemError(f"model: {exc}") from None
    params = data.get("parameters", {})
    if params is None:
        params = {}
    if not isinstance(params, Mapping):
        raise ProblemError(f"model.parameters: expected a mapping parameter -> value (known: "
                           f"{', '.join(model.parameter_values) or 'none'}), got {params!r}")
    check_keys(params, model.parameter_values, "model.parameters")
    values = {k: number(v, f"model.parameters.{k}") for k, v in params.items()}
    for k, v in values.items():
        reason = sign_violation(f"model.parameters.{k}", model.signs.get(k, "real"), v,
                                declared=k not in model.undeclared_signs)
        if reason:
            raise ProblemError(reason)
    try:
        return model.with_parameters(values)
    except ModelError as exc:
        raise ProblemError(f"model.parameters: {exc}") from None


def problem_from_dict(data: Any, base_dir: str | Path = ".", default_name: str = "problem") -> Problem:
    """Validate a problem given as a mapping (the parsed YAML); the settings of each planner
    are kept as written, for :func:`workbench.solve.check_planner_settings`."""
    base_dir = Path(base_dir)
    check_keys(data, TOP_KEYS, "", required=("model", "horizon", "start", "goal"))
    model = _model(data["model"], base_dir)
    horizon = horizon_from(data["horizon"])
    T = horizon.initial
    q0 = np.array(vector(data["start"], model.n, "start", f"({', '.join(model.state_names)})"))
    if model.quaternion is not None:
        q0 = _unit_attitude(q0, model, "start")
    if is_pose_goal(data["goal"]):
        goal = pose_goal(data["goal"], model, q0)
    else:
        pose = "" if model.quaternion is None else ", or a mapping (end_effector, attitude, joints)"
        qd = np.array(vector(data["goal"], model.n, "goal",
                             f"({', '.join(model.state_names)}){pose}"))
        if model.quaternion is not None:
            qd = _unit_attitude(qd, model, "goal")
        goal = state_goal(model, qd)
    qd = goal.state
    for key, q in (("start", q0), ("goal", qd)):      # before anything simulates from them
        reason = outside_domain(model, q)
        if reason:
            raise ProblemError(f"{key}: {reason}; move the {key} away from it")
    tol = positive_number(data.get("tolerance", DEFAULT_TOLERANCE), "tolerance")
    rank_tol = positive_number(data.get("rank_tolerance", DEFAULT_RANK_TOLERANCE), "rank_tolerance")
    u0 = from_description(data.get("initial_control"), model.m, T, base_dir) \
        if "initial_control" in data else default_initial_control(model, q0, qd, T, rank_tol)
    solver, settings = _solver(data.get("solver"), base_dir)
    per_planner = _planner_settings(data.get("planner_settings"), base_dir)
    if solver is not None:
        if solver in per_planner:
            raise ProblemError(f"planner_settings.{solver}: the settings of {solver} are given "
                               f"in solver.settings already; keep one of them")
        per_planner[solver] = settings
    cons = constraint_files.from_dict(data.get("constraints"), model, scene=data.get("scene"),
                                      base_dir=base_dir)
    objective = objective_from(data.get("objective"), model, horizon)
    return Problem(str(data.get("name", default_name)), str(data.get("description", "")),
                   model, T, q0, qd, u0, tol, rank_tol, solver, per_planner, dict(data),
                   base_dir, cons, objective, horizon if horizon.free else None, goal)


def _short(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v[:8]) + (", ..." if v.size > 8 else "") + "]"


def _unit_attitude(q: np.ndarray, model, where: str) -> np.ndarray:
    """The state with its attitude quaternion normalised; one further than 1e-6 from unit
    norm is refused (a typo, not rounding)."""
    idx = list(model.quaternion)
    norm = float(np.linalg.norm(q[idx]))
    names = ", ".join(model.state_names[i] for i in idx)
    if not abs(norm - 1.0) <= 1e-6:
        raise ProblemError(f"{where}: the attitude quaternion ({names}) must have unit norm, "
                           f"got {norm:.6g}; e.g. [1, 0, 0, 0] for the identity")
    out = q.copy()
    out[idx] = q[idx] / norm
    return out


def _settings(value: Any, base_dir: Path, where: str) -> dict:
    """Settings inline, or the path of a YAML file (relative to the problem file)."""
    if value is None:
        return {}
    if isinstance(value, str):
        path = Path(value) if Path(value).is_absolute() else base_dir / value
        value = read_yaml(path, where) or {}
    if not isinstance(value, Mapping):
        raise ProblemError(f"{where}: expected a mapping or the path of a settings file")
    return dict(value)


def _solver(data: Any, base_dir: Path) -> tuple[str | None, dict]:
    if data is None:
        return None, {}
    if isinstance(data, str):
        return data, {}
    check_keys(data, ("name", "settings"), "solver", required=("name",))
    return str(data["name"]), _settings(data.get("settings"), base_dir, "solver.settings")


def _planner_settings(data: Any, base_dir: Path) -> dict:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ProblemError("planner_settings: expected a mapping planner name -> settings")
    return {str(k): _settings(v, base_dir, f"planner_settings.{k}") for k, v in data.items()}
