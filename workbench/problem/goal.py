"""The goal of a task: a residual r(q) that is zero exactly where the end state meets it.

Two kinds, one interface (:class:`Goal`), used by every planner, the verification and the
closed-loop execution:

* a **state goal** qd (``goal: [...]``, a list in the model's coordinates): r(q) = q - qd,
  or, for a model with an attitude quaternion, the other states' difference and the vector
  part of qd* (x) q (the model's ``goal_residual``); the error is the model's
  ``goal_error`` (|q - qd|, or sqrt(|theta - theta_d|^2 + angle^2));
* a **pose goal** of a spatial robot (``goal: {end_effector: {position, orientation},
  attitude, joints}``, every part optional but one): the tip's position p(q) and
  orientation (a unit quaternion q_e(q), the role ``tip_orientation``) in the inertial
  frame, optionally the base attitude and some joints.  The residual stacks p - p_d,
  vec(q_e,d* (x) q_e), vec(q_d* (x) q_att) and theta_J - theta_J,d (Lie-algebra
  coordinates of the rotations: half the rotation vector to first order, zero exactly at
  q = +-q_d); the error the tolerance bounds is
  sqrt(|p - p_d|^2 + angle_e^2 + angle_att^2 + |theta_J - theta_J,d|^2), the angles those
  of the rotations between reached and wanted orientation (metres and radians added as
  numbers, as the state goal adds joints and attitude).

A pose goal has no single goal state; its ``state`` is one state that meets it, near the
start (Levenberg-Marquardt on the residual from q0, then |q - q0| least on the goal set by
IPOPT): the initial control aims at it, and reports draw it and write it as ``goal``.
A pose no configuration meets (the steps stall short of it) is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Mapping

import casadi as ca
import numpy as np

from ..inputs.errors import ProblemError
from ..inputs.validation import check_keys, number, vector
from ..models.spatial import attitude_angle, attitude_residual, from_axis_angle, from_rpy, skew

ORIENTATION_FORMS = ("axis_angle", "quaternion", "rpy")
POSE_KEYS = ("end_effector", "attitude", "joints")
MAX_STEPS = 200
"""Levenberg-Marquardt steps of the search for a goal state."""


@dataclass(frozen=True, eq=False)
class Goal:
    """What a plan's end state must meet.

    Attributes
    ----------
    kind : str
        ``state`` or ``pose``.
    state : ndarray, shape (n,)
        The goal state (a state goal), or one state that meets the goal, the nearest to
        the start (a pose goal).
    parameters : ndarray
        The numbers of the goal that ``residual_function`` takes (qd for a state goal).
    structure : tuple
        What the residual is made of besides the numbers (hashable: planners build once
        per structure and model).
    residual_function : casadi.Function
        (q, p) -> r, zero exactly where q meets the goal with numbers p.
    error_function : casadi.Function
        (q, p) -> the distance to the goal that ``tolerance`` bounds.
    description : dict
        The goal in the problem file's form, numbers resolved and orientations as
        quaternions (for results and reports; a problem file may use it as its goal).
    """

    kind: str
    state: np.ndarray
    parameters: np.ndarray
    structure: tuple
    residual_function: ca.Function
    error_function: ca.Function
    description: Mapping[str, Any] = field(default_factory=dict)
    identity: bool = False
    """True for a state goal of a model without quaternion: r = q - qd, dr/dq = I."""
    tangent_function: ca.Function | None = None
    """q -> E of a state goal (the model's ``goal_tangent``); None for a pose goal."""
    parts: Mapping[str, Any] = field(default_factory=dict)
    """A pose goal's wanted numbers by part (position, orientation, attitude, joints)."""
    model: Any = None
    """The model whose functions the residual and error are built of."""

    def on(self, model) -> "Goal":
        """The same goal on ``model`` (other parameter values: a tip position depends on
        the masses through the fixed centre of mass); itself if built on it."""
        if model is self.model:
            return self
        if self.kind == "state":
            return state_goal(model, self.state)
        return _pose(self.parts, model, self.state)

    @property
    def size(self) -> int:
        """Number of rows of the residual."""
        return int(self.residual_function.size1_out(0))

    def residual(self, q) -> np.ndarray:
        """r(q), shape (size,)."""
        return np.array(self.residual_function(np.asarray(q, float), self.parameters)).ravel()

    def error(self, q) -> float:
        """The distance of the state q to the goal that the tolerance bounds."""
        return float(self.error_function(np.asarray(q, float), self.parameters))

    def jacobian(self, q) -> np.ndarray:
        """dr/dq at q, shape (size, n): the end-point map's Jacobian in residual
        coordinates is this times dq(T)/du (for a state goal without quaternion, I)."""
        return np.array(self._jacobian(np.asarray(q, float), self.parameters))

    def tangent(self, q) -> np.ndarray:
        """E at the end state q: the variations of q(T) that move the residual, so that
        E W E^T is the Gram matrix (12) of the goal (for a state goal the model's
        ``goal_tangent``, dr/dq at q = qd; for a pose goal dr/dq at q)."""
        if self.tangent_function is not None:
            return np.array(self.tangent_function(np.asarray(q, float)))
        return self.jacobian(q)

    def hessian(self, q, weights) -> np.ndarray:
        """The second derivative of weights^T r(q) at q, shape (n, n) (the goal's part of
        a Lagrangian's Hessian; zero for a state goal without quaternion)."""
        return np.array(self._hessian(np.asarray(q, float), np.asarray(weights, float),
                                      self.parameters))

    @cached_property
    def _hessian(self) -> ca.Function:
        q = ca.SX.sym("q", self.residual_function.size1_in(0))
        p = ca.SX.sym("p", self.residual_function.size1_in(1))
        w = ca.SX.sym("w", self.residual_function.size1_out(0))
        return ca.Function("goal_hessian", [q, w, p],
                           [ca.hessian(ca.dot(w, self.residual_function(q, p)), q)[0]])

    @cached_property
    def _jacobian(self) -> ca.Function:
        q = ca.SX.sym("q", self.residual_function.size1_in(0))
        p = ca.SX.sym("p", self.residual_function.size1_in(1))
        return ca.Function("goal_jacobian", [q, p],
                           [ca.jacobian(self.residual_function(q, p), q)])

    def describe(self) -> str:
        """One line: the goal state, or the parts of a pose goal."""
        if self.kind == "state":
            return "[" + ", ".join(f"{x:.4g}" for x in self.state) + "]"

        def flat(prefix, value):
            if isinstance(value, Mapping) and not prefix.endswith("joints"):
                return [part for k, v in value.items()
                        for part in flat(f"{prefix}.{k}" if prefix else k, v)]
            return [f"{prefix} {value}"]
        return "; ".join(flat("", self.description))


def state_goal(model, qd: np.ndarray) -> Goal:
    """The goal q(T) = qd (up to the quaternion's sign), with the model's residual and
    error (same numbers as ``model.goal_residual`` and ``model.goal_error``)."""
    return Goal("state", np.asarray(qd, float), np.asarray(qd, float), ("state",),
                model.goal_residual, model.goal_error, {"state": list(map(float, qd))},
                identity=model.quaternion is None, tangent_function=model.goal_tangent,
                model=model)


def is_pose_goal(data: Any) -> bool:
    """Whether the problem file's ``goal`` is a mapping (a pose goal) rather than a state."""
    return isinstance(data, Mapping)


def orientation(data: Any, where: str) -> np.ndarray:
    """A unit quaternion (w, x, y, z) from ``{axis_angle: [ax, ay, az, angle]}``,
    ``{quaternion: [w, x, y, z]}`` (unit norm within 1e-6) or ``{rpy: [r, p, y]}``
    (URDF's convention, fixed axes)."""
    check_keys(data, ORIENTATION_FORMS, where)
    if len(data) != 1:
        raise ProblemError(f"{where}: give one of {', '.join(ORIENTATION_FORMS)}")
    (form, value), = data.items()
    at = f"{where}.{form}"
    if form == "axis_angle":
        ax, ay, az, angle = vector(value, 4, at, "[ax, ay, az, angle]")
        axis = np.array([ax, ay, az])
        if not np.linalg.norm(axis) > 1e-12:
            raise ProblemError(f"{at}: the axis [{ax:g}, {ay:g}, {az:g}] is zero; give a "
                               f"nonzero axis, e.g. [1, 0, 0, pi/2]")
        return from_axis_angle(axis, angle)
    if form == "rpy":
        return from_rpy(*vector(value, 3, at, "[roll, pitch, yaw]"))
    q = np.array(vector(value, 4, at, "[w, x, y, z]"))
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= 1e-6:
        raise ProblemError(f"{at}: a quaternion of unit norm, got {norm:.6g}; e.g. "
                           f"[1, 0, 0, 0] for the identity")
    return q / norm


def pose_goal(data: Mapping, model, q0: np.ndarray) -> Goal:
    """The goal of a mapping ``{end_effector: {position: [x, y, z], orientation: {...}},
    attitude: {...}, joints: {NAME: angle, ...}}`` (see the module docstring); every part
    is optional but one.  Attitude and every joint without end_effector is a state goal."""
    check_keys(data, POSE_KEYS, "goal")
    if model.quaternion is None or "tip_orientation" not in model.roles:
        raise ProblemError("goal: a mapping (end_effector, attitude, joints) is a goal of a "
                           "spatial robot; for this model give the goal state as a list")
    parts = {}
    if "end_effector" in data:
        ee = check_keys(data["end_effector"], ("position", "orientation"), "goal.end_effector")
        if not ee:
            raise ProblemError("goal.end_effector: give position and/or orientation")
        if "position" in ee:
            parts["position"] = np.array(vector(ee["position"], 3, "goal.end_effector.position",
                                                "[x, y, z]"))
        if "orientation" in ee:
            parts["orientation"] = orientation(ee["orientation"], "goal.end_effector.orientation")
    if "attitude" in data:
        parts["attitude"] = orientation(data["attitude"], "goal.attitude")
    idx = list(model.quaternion)
    joints = [model.state_names[i] for i in range(model.n) if i not in idx]
    named = {}
    if "joints" in data:
        given = check_keys(data["joints"], joints, "goal.joints")
        named = {k: number(v, f"goal.joints.{k}") for k, v in given.items()}
        if named:
            parts["joints"] = named
    if not parts:
        raise ProblemError(f"goal: give at least one of {', '.join(POSE_KEYS)}")
    if set(parts) == {"attitude", "joints"} and len(named) == len(joints):
        qd = np.empty(model.n)
        qd[idx] = parts["attitude"]
        for k, v in named.items():
            qd[model.state_index(k)] = v
        return state_goal(model, qd)
    goal = _pose(parts, model, None)
    return _pose(parts, model, _nearest_state(model, goal.residual_function, goal.parameters,
                                              q0))


def _pose(parts: Mapping[str, Any], model, state) -> Goal:
    """The pose goal of ``parts`` (position, orientation, attitude, joints: the numbers)
    on ``model``, with ``state`` as its goal state."""
    q, idx = model.q, list(model.quaternion)
    rows, squares, symbols, numbers, described = [], [], [], [], {}

    def wanted(name, values):
        sym = ca.SX.sym(name, len(values))
        symbols.append(sym)
        numbers.append(np.asarray(values, float))
        return sym

    if "position" in parts:
        pd = wanted("p_e", parts["position"])
        p = ca.vertcat(*[model.substitute_parameters(model.outputs[k])
                         for k in model.roles["point"]])
        rows.append(p - pd)
        squares.append(ca.sumsqr(p - pd))
        described.setdefault("end_effector", {})["position"] = _list(parts["position"])
    if "orientation" in parts:
        qe_d = wanted("q_e", parts["orientation"])
        qe = model.substitute_parameters(model.roles["tip_orientation"])
        rows.append(attitude_residual(qe, qe_d))
        squares.append(attitude_angle(qe, qe_d) ** 2)
        described.setdefault("end_effector", {})["orientation"] = {
            "quaternion": _list(parts["orientation"])}
    if "attitude" in parts:
        att_d = wanted("q_att", parts["attitude"])
        rows.append(attitude_residual(q[idx], att_d))
        squares.append(attitude_angle(q[idx], att_d) ** 2)
        described["attitude"] = {"quaternion": _list(parts["attitude"])}
    if "joints" in parts:
        named = parts["joints"]
        sel = [model.state_index(k) for k in named]
        theta_d = wanted("theta_d", list(named.values()))
        rows.append(q[sel] - theta_d)
        squares.append(ca.sumsqr(q[sel] - theta_d))
        described["joints"] = {k: float(v) for k, v in named.items()}
    p_sym = ca.vertcat(*symbols)
    residual = ca.Function("goal_residual", [q, p_sym], [ca.vertcat(*rows)], ["q", "p"], ["r"])
    error = ca.Function("goal_error", [q, p_sym], [ca.sqrt(sum(squares))], ["q", "p"],
                        ["error"])
    structure = tuple(k if k != "joints" else ("joints", tuple(parts[k])) for k in parts)
    return Goal("pose", state, np.concatenate(numbers), structure, residual, error, described,
                parts=dict(parts), model=model)


def _list(values) -> list:
    return [float(f"{v:.12g}") for v in values]


def _nearest_state(model, residual: ca.Function, parameters: np.ndarray,
                   q0: np.ndarray) -> np.ndarray:
    """A state meeting the goal, the nearest to q0: Levenberg-Marquardt steps on r(q) from
    q0, the quaternion moved along its sphere (refused, with the residual left, where they
    stall short of zero), then min |q - q0|^2 s.t. r(q) = 0 by IPOPT from there, where the
    goal leaves freedom."""
    idx = list(model.quaternion)
    x = ca.SX.sym("x", model.n)
    r = residual(x, parameters)
    rate = ca.SX.zeros(model.n, model.n - 1)        # the tangent space of the sphere x joints
    w, v = x[idx[0]], x[idx[1:]]
    rate[idx, :3] = 0.5 * ca.vertcat(-v.T, w * ca.SX.eye(3) + skew(v))
    rest = [i for i in range(model.n) if i not in idx]
    for col, i in enumerate(rest):
        rate[i, 3 + col] = 1
    step = ca.Function("goal_step", [x], [r, ca.mtimes(ca.jacobian(r, x), rate), rate])
    state, damping = np.asarray(q0, float).copy(), 1e-3
    value, J, T = (np.array(a) for a in step(state))
    for _ in range(MAX_STEPS):
        if np.linalg.norm(value) <= 1e-13:
            break
        g = J.T @ value.ravel()
        trial = state + T @ np.linalg.solve(J.T @ J + damping * np.eye(J.shape[1]), -g)
        trial[idx] = trial[idx] / np.linalg.norm(trial[idx])
        new = [np.array(a) for a in step(trial)]
        if np.linalg.norm(new[0]) < np.linalg.norm(value):
            state, (value, J, T), damping = trial, new, max(damping / 10, 1e-12)
        elif damping > 1e8:
            break
        else:
            damping *= 10
    left = float(np.linalg.norm(value))
    if not left <= 1e-9:
        raise ProblemError(f"goal: no configuration of the robot meets it (the nearest found "
                           f"leaves a residual of {left:.3g}); move the goal within the "
                           f"robot's reach")
    if r.numel() + 1 < model.n:            # a goal set of positive dimension: its nearest
        solver = ca.nlpsol("goal_state", "ipopt", {"x": x, "f": ca.sumsqr(x - q0),
                                                   "g": ca.vertcat(r, ca.sumsqr(x[idx]) - 1)},
                           {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})
        nearest = np.array(solver(x0=state, lbg=0, ubg=0)["x"]).ravel()
        nearest[idx] = nearest[idx] / np.linalg.norm(nearest[idx])
        if np.linalg.norm(np.array(residual(nearest, parameters)).ravel()) <= 1e-9:
            state = nearest
    return state
