"""Constraints of a task, declared once in the problem file and honoured by every planner.

::

    constraints:
      states: {theta1: [-0.5, 1.6]}                 # bounds by name
      controls: {dtheta1: [-0.2, 0.2], dtheta2: [-0.2, 0.2]}
      path:                                          # g(q) >= 0 along the whole motion
        - {name: keep_out, circle: {center: [0.45, 1.05], radius: 0.12}}   # the path point
        - {name: above_base, formula: y_e + 0.3}     # a formula of states and outputs
      path_length: 5.0                               # budget for the path point's length
      tolerance: 1e-6                                # accepted violation in verification
      joint_limits: false                            # the model's joint limits not as bounds

A problem's ``scene:`` (:mod:`.scene`) adds one path constraint per pair of an obstacle and
a body of the robot, ``OBSTACLE/BODY``: planners enforce its smooth conservative clearance,
verification its exact clearance (:mod:`.geometry`).

The model's joint limits (a URDF's ``<limit>``, a model file's ``limits``) are state
bounds unless ``joint_limits: false``; a bound given under ``states`` replaces the limit.

Every constraint is a scalar g >= 0: a state or control bound gives two (q_i - lo,
hi - q_i); a circle around (c_x, c_y) of radius r for the model's ``path`` point (x, y)
gives (x - c_x)^2 + (y - c_y)^2 - r^2.  Formulas go through the safe parser.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import casadi as ca
import numpy as np

from .scene import read_scene, scene_constraints
from ..inputs.errors import ProblemError
from ..inputs.expressions import evaluate
from ..models.files import bounds
from ..models.formulas import CASADI_FUNCTIONS, as_sx
from ..inputs.validation import (boolean, check_keys, nonnegative_number, positive_number,
                                 vector)

DEFAULT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class PathConstraint:
    """g(q) >= 0; ``circle`` = (c_x, c_y, r, (x name, y name)) where it is a keep-out circle;
    ``exact`` the g verification checks where planners enforce a conservative ``expr`` (a
    scene's clearance between a body and ``obstacle``)."""
    name: str
    expr: ca.SX                # in model.q, numerical parameters
    text: str
    circle: tuple | None = None
    exact: ca.SX | None = None
    obstacle: Any = None
    sphere: tuple | None = None
    """(c_x, c_y, c_z, r, (x, y, z names)) where it is a keep-out sphere."""

    @property
    def checked(self) -> ca.SX:
        """The g verification checks: the exact one where there is one."""
        return self.expr if self.exact is None else self.exact


@dataclass(frozen=True)
class Constraints:
    """The constraints of a task (all optional)."""
    states: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    controls: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    path: tuple[PathConstraint, ...] = ()
    path_length: float | None = None
    tolerance: float = DEFAULT_TOLERANCE

    def __bool__(self) -> bool:
        return bool(self.states or self.controls or self.path or self.path_length is not None)

    def names(self) -> list[str]:
        """One name per scalar g of :meth:`g`, in order."""
        out = []
        for n in self.states:
            out += [f"{n} >= {self.states[n][0]:g}", f"{n} <= {self.states[n][1]:g}"]
        for n in self.controls:
            out += [f"{n} >= {self.controls[n][0]:g}", f"{n} <= {self.controls[n][1]:g}"]
        return out + [c.name for c in self.path]

    def _bound_rows(self, bounds, names, x) -> list:
        rows = []
        for n, (lo, hi) in bounds.items():
            v = x[names.index(n)]
            rows += [v - lo, hi - v]
        return rows

    def state_g(self, model, q) -> ca.SX:
        """The constraints on the state (bounds, then path constraints) as g(q) >= 0."""
        rows = self._bound_rows(self.states, list(model.state_names), q)
        rows += [ca.substitute(c.expr, model.q, q) for c in self.path]
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def control_g(self, model, u) -> ca.SX:
        """The control bounds as g(u) >= 0."""
        rows = self._bound_rows(self.controls, list(model.control_names), u)
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def g(self, model, q, u, exact: bool = False) -> ca.SX:
        """All constraints as one column g(q, u) >= 0, in the order of :meth:`names`: state
        bounds, control bounds, path constraints (with ``exact``, the exact clearances of a
        scene where planners see conservative ones: what verification checks)."""
        rows = self._bound_rows(self.states, list(model.state_names), q)
        rows += self._bound_rows(self.controls, list(model.control_names), u)
        rows += [ca.substitute(c.checked if exact else c.expr, model.q, q) for c in self.path]
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def function(self, model) -> ca.Function:
        """(q, u) -> g, the constraints as a CasADi Function."""
        return ca.Function("constraints", [model.q, model.u], [self.g(model, model.q, model.u)],
                           ["q", "u"], ["g"])


def out_of_reach(constraints: Constraints, model, q0, qd, T: float) -> str | None:
    """Why the goal cannot be reached within the control bounds, where a simple bound proves
    it (None otherwise): a state whose rate is a constant combination of the controls,
    q_i' = sum_j G_ij u_j with no drift, moves by at most T sum_j |G_ij| max(|lo_j|, |hi_j|)."""
    if not constraints.controls:
        return None
    G = ca.Function("G", [model.q], [model.G])
    rate = ca.Function("f", [model.q], [model.f])
    for i, name in enumerate(model.state_names):
        row, drift = model.G[i, :], model.f[i]
        if ca.depends_on(row, model.q) or ca.depends_on(drift, model.q) or \
                float(rate(q0)[i]) != 0.0:
            continue
        coeffs = np.array(G(q0))[i]
        speed = 0.0
        for j, c in enumerate(coeffs):
            if c == 0.0:
                continue
            bounds = constraints.controls.get(model.control_names[j])
            if bounds is None:
                speed = np.inf
                break
            speed += abs(c) * max(abs(bounds[0]), abs(bounds[1]))
        need = abs(float(qd[i] - q0[i]))
        if need > T * speed * (1 + 1e-12):
            limits = ", ".join(f"{model.control_names[j]} in [{constraints.controls[model.control_names[j]][0]:g}, "
                               f"{constraints.controls[model.control_names[j]][1]:g}]"
                               for j, c in enumerate(coeffs) if c != 0.0)
            return (f"the goal is out of reach within the control bounds: {name} must change "
                    f"by {need:.4g}, but with {limits} it changes by at most "
                    f"{T * speed:.4g} in T = {T:g}; loosen the bounds or lengthen the horizon")
    return None


def endpoint_violation(constraints: Constraints, model, states: dict) -> str | None:
    """Why no motion can start or end where ``states`` (label -> state) says: the first
    state bound or path constraint (its exact form) that a state violates by more than the
    tolerance (None: none does)."""
    if not constraints.states and not constraints.path:
        return None
    names = [n for n in constraints.names()
             if not any(n.startswith(f"{c} ") for c in constraints.controls)]
    rows = [ca.substitute(c.checked, model.q, model.q) for c in constraints.path]
    g = ca.Function("endpoint_g", [model.q], [ca.vertcat(*constraints._bound_rows(
        constraints.states, list(model.state_names), model.q), *rows)])
    for label, q in states.items():
        values = np.array(g(q)).ravel()
        worst = int(np.argmin(values)) if len(values) else 0
        if len(values) and values[worst] < -constraints.tolerance:
            return (f"the {label} violates {names[worst]} by {-values[worst]:.3g} (tolerance "
                    f"{constraints.tolerance:g}): no motion can {'start' if label == 'start' else 'end'} "
                    f"there; move the {label} or loosen the constraint")
    return None


def from_dict(data: Any, model, where: str = "constraints", scene: Any = None,
              base_dir: Path = Path(".")) -> Constraints:
    """Validate the ``constraints`` section of a problem file, and its ``scene`` (a scene
    file's path relative to ``base_dir``, or a mapping; :mod:`.scene`).  The model's joint
    limits (``model.limits``, e.g. a URDF's) bound the states they name, unless the section
    bounds that state itself or says ``joint_limits: false``."""
    data = {} if data is None else data
    check_keys(data, ("states", "controls", "path", "path_length", "tolerance",
                      "joint_limits"), where)
    states = bounds(data.get("states"), model.state_names, f"{where}.states", "state")
    if boolean(data.get("joint_limits", True), f"{where}.joint_limits"):
        states = {**model.limits, **states}
    controls = bounds(data.get("controls"), model.control_names, f"{where}.controls", "control")
    path = tuple(_path(c, model, f"{where}.path[{i}]", i)
                 for i, c in enumerate(_list(data.get("path"), f"{where}.path")))
    if scene is not None:
        path += tuple(PathConstraint(name, smooth, f"{name}: clear of the obstacle", None,
                                     exact, obstacle)
                      for name, smooth, exact, obstacle in
                      scene_constraints(read_scene(scene, base_dir), model))
    names = [c.name for c in path]
    if len(set(names)) != len(names):
        raise ProblemError(f"{where}.path: two constraints share a name; name them apart "
                           f"(a scene's are named OBSTACLE/BODY)")
    length = data.get("path_length")
    if length is not None:
        if "path" not in model.roles:
            raise ProblemError(f"{where}.path_length: model {model.name} declares no path "
                               f"point (roles.path) whose length could be bounded")
        length = positive_number(length, f"{where}.path_length")
    tol = nonnegative_number(data.get("tolerance", DEFAULT_TOLERANCE), f"{where}.tolerance")
    return Constraints(states, controls, path, length, tol)


def _list(value: Any, where: str) -> list:
    if value is None:
        return []
    if not isinstance(value, list):
        raise ProblemError(f"{where}: expected a list of constraints")
    return value


def _symbols(model) -> dict:
    names = {n: model.q[i] for i, n in enumerate(model.state_names)}
    names.update({k: model.substitute_parameters(v) for k, v in model.outputs.items()})
    names.update({n: ca.SX(v) for n, v in model.parameter_values.items()})
    names.update({k: model.substitute_parameters(v) for k, v in model.named.items()})
    return names


def _path(spec: Any, model, where: str, index: int) -> PathConstraint:
    if isinstance(spec, str):
        spec = {"formula": spec}
    check_keys(spec, ("name", "formula", "circle", "sphere", "of"), where)
    kinds = [k for k in ("formula", "circle", "sphere") if k in spec]
    if len(kinds) != 1:
        raise ProblemError(f"{where}: give exactly one of formula (g >= 0), circle (a "
                           f"keep-out circle) or sphere (a keep-out sphere)")
    name = str(spec.get("name", f"path[{index}]"))
    if "formula" in spec:
        if "of" in spec:
            raise ProblemError(f"{where}.of: only a circle names the point it keeps out")
        text = spec["formula"]
        if isinstance(text, bool) or not isinstance(text, (str, int, float)):
            raise ProblemError(f"{where}.formula: expected a formula of the states and outputs")
        try:
            expr = evaluate(str(text), _symbols(model), CASADI_FUNCTIONS, f"{where}.formula")
        except (ValueError, TypeError, RuntimeError) as exc:
            raise ProblemError(str(exc).splitlines()[0]) from None
        expr = as_sx(expr, f"{where}.formula")
        if not ca.depends_on(expr, model.q):
            raise ProblemError(f"{where}.formula: {text!r} does not depend on the state")
        return PathConstraint(name, expr, f"{text} >= 0")
    return _keep_out(spec, model, where, name, "sphere" if "sphere" in spec else "circle")


KEEP_OUTS = {   # kind -> (dimension, the role of its default point, what the role is, example)
    "circle": (2, "path", "path point", "[x, y]"),
    "sphere": (3, "point", "point in space", "[x_e, y_e, z_e]"),
}


def _keep_out(spec, model, where: str, name: str, kind: str) -> PathConstraint:
    """A keep-out circle (a planar point, by default the model's ``path`` role) or sphere (a
    point in space, by default its ``point`` role, a spatial robot's end effector) around a
    centre c of radius r: g = |p - c|^2 - r^2 >= 0."""
    dim, role, what, example = KEEP_OUTS[kind]
    words = {2: "two", 3: "three"}[dim]
    shape = check_keys(spec[kind], ("center", "radius"), f"{where}.{kind}",
                       required=("center", "radius"))
    centre = vector(shape["center"], dim, f"{where}.{kind}.center",
                    "[x, y]" if dim == 2 else "[x, y, z]")
    r = positive_number(shape["radius"], f"{where}.{kind}.radius")
    of = spec.get("of", model.roles.get(role))
    if of is None:
        raise ProblemError(f"{where}.of: model {model.name} declares no {what}; name the "
                           f"{words} states or outputs the {kind} keeps out, e.g. of: {example}")
    if not isinstance(of, (list, tuple)) or len(of) != dim:
        raise ProblemError(f"{where}.of: expected {words} names of states or outputs")
    symbols = _symbols(model)
    for n in of:
        if n not in symbols or n in model.parameter_values:
            raise ProblemError(f"{where}.of: {n!r} is neither a state nor an output")
    expr = sum((symbols[n] - c) ** 2 for n, c in zip(of, centre)) - r ** 2
    text = (f"({', '.join(of)}) outside the {kind} of radius {r:g} around "
            f"({', '.join(f'{c:g}' for c in centre)})")
    shape = (*centre, r, tuple(of))
    return PathConstraint(name, expr, text, shape if dim == 2 else None,
                          sphere=shape if dim == 3 else None)


__all__ = ["Constraints", "PathConstraint", "from_dict", "out_of_reach"]
