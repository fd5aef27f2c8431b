"""Model files: a robot as data, read into a :class:`ControlAffineSystem`.

Formulas are evaluated by :mod:`workbench.models.formulas`; declared feedbacks are read by
:mod:`workbench.models.feedback_files`.

A model file (YAML, formulas parsed by :mod:`workbench.inputs.expressions`, never ``eval``-ed)
declares the states, controls, parameters (with defaults and the signs proofs may
assume), named expressions, the dynamics in one of three forms, the domain where they are
defined, outputs and their roles, an optional drawing, collision bodies (``bodies:``, what
a problem's scene keeps out of its obstacles, :func:`collision_bodies`) and feedbacks to
other systems::

    name: unicycle
    states: [x, y, {name: theta, angle: true}]
    controls: [v, omega]
    affine:
      G: {v: [cos(theta), sin(theta), 0], omega: [0, 0, 1]}

The three forms of the dynamics:

``lagrangian``
    ``energy`` L(q, q') (velocities are the states' names with a ``d`` in front, and
    ``rate(x)`` is the time derivative (dx/dq) q' of an expression x of the states),
    ``momentum: {coordinate: c, value: p}`` (a cyclic coordinate, or a list of them) and
    the ``actuated`` coordinates.  The constraint is *derived*: dL/dc' = p, as (19) gives
    (21); it must be linear in the velocities.
``pfaffian``
    The rows of A(q), the right side b(q) (default 0) and the ``actuated`` coordinates:
    A(q) q' = b(q) of (1), solved for the unactuated velocities by
    :func:`~workbench.models.base.from_pfaffian` (2).
``affine``
    The drift ``f`` (default 0) and the columns of G, one per control: (2) directly.

``domain`` (optional) declares where the dynamics are defined, as the feedbacks' domains
do: ``{nonzero: cos(delta)}``, or lists, ``{nonzero: [cos(delta), x], positive: [d]}``
(formulas of the states and parameters; each must depend on the states).  Conditions are
also derived: det A_u != 0 for the lagrangian and pfaffian forms (by
:func:`~workbench.models.base.from_pfaffian`, unless det A_u is free of the states), and
for every form a denominator of the states in what the file writes (f and G, or A and b)
must be nonzero, as must cos(a) for each tan(a)
(:func:`~workbench.models.base.singular_denominators`).  Declared conditions come first;
one with the same expression as an earlier one is dropped.

``limits`` (optional) gives joint limits, ``{theta1: [-2.5, 2.5]}``: a problem bounds these
states by them unless it bounds them itself or says ``constraints: {joint_limits: false}``
(:mod:`workbench.problem.constraints`); a URDF's ``<limit>`` elements become them.
"""

from __future__ import annotations

import unicodedata
from pathlib import Path
from typing import Any, Callable, Mapping

import casadi as ca
import numpy as np

from ..inputs.errors import ModelError, ProblemError, shown_value
from ..inputs.reading import read_yaml
from ..inputs.validation import boolean, check_keys, choice, did_you_mean, number, vector
from .base import (ControlAffineSystem, DomainCondition, from_pfaffian, parameter_symbols,
                   sign_violation, singular_denominators, symbols)
from .feedback_files import declared_feedback
from .formulas import Scope
from .probes import probe_points

TOP_KEYS = ("name", "description", "states", "controls", "parameters", "named", "lagrangian",
            "pfaffian", "affine", "domain", "limits", "outputs", "roles", "drawing", "bodies",
            "feedbacks")
DYNAMICS = ("lagrangian", "pfaffian", "affine")
SIGNS = ("positive", "nonzero", "real")
ROLES = ("path", "orientation")
MAX_DIMENSION = 64
"""The most states (and controls) of a model."""


def load_model_file(path: str | Path, targets: Callable[[str], ControlAffineSystem]):
    """Read and validate a model file; ``targets`` builds the systems its feedbacks name."""
    path = Path(path)
    data = read_yaml(path)
    if data is None:
        raise ProblemError(f"{path}: the model file is empty")
    return model_from_dict(data, where=path.name, default_name=path.stem, source=str(path),
                           targets=targets)


def _entries(value: Any, where: str, at: str, allow_angle: bool) -> list[dict]:
    """States or controls: names, or mappings {name, unit, angle}."""
    if not isinstance(value, list) or not value:
        raise ProblemError(f"{where}: {at}: expected a non-empty list of names")
    out = []
    for i, item in enumerate(value):
        if isinstance(item, str):
            item = {"name": item}
        keys = ("name", "unit", "angle") if allow_angle else ("name", "unit")
        check_keys(item, keys, f"{where}: {at}[{i}]", required=("name",))
        angle = boolean(item.get("angle", False), f"{where}: {at}[{i}].angle")
        unit = item.get("unit", "rad" if angle else "")
        if not isinstance(unit, str):
            raise ProblemError(f"{where}: {at}[{i}].unit: expected a text such as 'm' or 'rad'")
        check_name(item["name"], f"{where}: {at}[{i}].name")
        if any(o["name"] == item["name"] for o in out):
            raise ProblemError(f"{where}: {at}[{i}].name: {item['name']!r} is listed twice; "
                               f"give each of the {at} its own name")
        out.append({"name": item["name"], "unit": unit, "angle": angle})
    if len(out) > MAX_DIMENSION:
        raise ProblemError(f"{where}: {at}: {len(out)} entries; nhplan takes at most "
                           f"{MAX_DIMENSION} {at} (its Jacobians, Gram matrices and symbolic "
                           f"derivations grow as the square and cube of the dimension)")
    return out


def check_name(name: Any, at: str) -> str:
    """A name of a state, control, parameter or named expression: a Python identifier that
    Unicode normalisation (NFKC, which Python's parser applies to every name in a formula)
    leaves as it is, so that a fullwidth 'ｘ' is refused instead of read as the state x."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ProblemError(f"{at}: {shown_value(name)} is not a valid name (letters, digits "
                           f"and _; not starting with a digit)")
    if not unicodedata.is_normalized("NFKC", name):
        raise ProblemError(f"{at}: the name {ascii(name)[:60]} is not in Unicode normal form "
                           f"NFKC: formulas would read it as "
                           f"{ascii(unicodedata.normalize('NFKC', name))[:60]}; write it in "
                           f"plain letters")
    return name


def _parameters(value: Any, where: str) -> tuple[dict, dict, dict, frozenset]:
    """name -> default value, sign, unit; the names whose sign is not declared."""
    if value is None:
        return {}, {}, {}, frozenset()
    if not isinstance(value, Mapping):
        raise ProblemError(f"{where}: parameters: expected a mapping name -> default value")
    values, signs, units, declared = {}, {}, {}, set()
    for name, spec in value.items():
        check_name(name, f"{where}: parameters")
        at = f"{where}: parameters.{name}"
        if not isinstance(spec, Mapping):
            spec = {"value": spec}
        check_keys(spec, ("value", "sign", "unit", "description"), at, required=("value",))
        values[name] = number(spec["value"], at)
        signs[name] = choice(SIGNS)(spec.get("sign", "positive"), f"{at}.sign")
        declared.update([name] if "sign" in spec else [])
        units[name] = str(spec.get("unit", ""))
        _check_sign(values[name], signs[name], f"{at} (its default)", "sign" in spec)
    return values, signs, units, frozenset(n for n in values if n not in declared)


def bounds(value: Any, names, where: str, what: str) -> dict:
    """Bounds by name, ``{theta1: [lo, hi]}`` -> {name: (lo, hi)}: known ``names`` (of a
    ``what``: state, control), lo <= hi; for model files' ``limits`` and problems'
    ``constraints.states``/``controls``."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ProblemError(f"{where}: expected a mapping {what} name -> [lo, hi]")
    out = {}
    for k, b in value.items():
        if k not in names:
            raise ProblemError(f"{where}.{k}: unknown {what} (known: {', '.join(names)})"
                               f"{did_you_mean(str(k), names)}")
        lo, hi = vector(b, 2, f"{where}.{k}", "[lo, hi]")
        if lo > hi:
            raise ProblemError(f"{where}.{k}: the lower bound {lo:g} is above the upper "
                               f"bound {hi:g}")
        out[k] = (lo, hi)
    return out


def _check_sign(value: float, sign: str, at: str, declared: bool = True) -> None:
    reason = sign_violation(at, sign, value, declared)
    if reason:
        raise ProblemError(reason)


def model_from_dict(data: Any, where: str, default_name: str, source: str,
                    targets: Callable[[str], ControlAffineSystem]) -> ControlAffineSystem:
    """Build the system a model file describes (see the module docstring)."""
    check_keys(data, TOP_KEYS, where, required=("states",))
    forms = [k for k in DYNAMICS if k in data]
    if len(forms) != 1:
        raise ProblemError(f"{where}: give the dynamics in exactly one of "
                           f"{', '.join(DYNAMICS)} (found {', '.join(forms) or 'none'})")
    form = forms[0]
    name = str(data.get("name", default_name))
    scope = Scope(where)
    states = _entries(data["states"], where, "states", allow_angle=True)
    state_names = [s["name"] for s in states]
    q = symbols(state_names)
    dq = symbols([f"d{n}" for n in state_names])
    values, signs, units, undeclared = _parameters(data.get("parameters"), where)
    params = parameter_symbols(list(values))
    for i, p in enumerate(values):
        scope.add(p, params[i], "parameter", f"parameters.{p}")
    for i, n in enumerate(state_names):
        scope.add(n, q[i], "state", f"states[{i}]")
    for i, n in enumerate(state_names):
        scope.add(f"d{n}", dq[i], "velocity", f"states[{i}] (its velocity d{n})")
    scope.motion(q, dq)
    named = _named(data.get("named"), scope, params, values, signs)
    domain = _domain(data.get("domain"), scope, q, dq)

    if form == "affine":
        controls = _entries(data.get("controls"), where, "controls", allow_angle=False)
        f, G = _affine(data["affine"], scope, [c["name"] for c in controls], len(states))
        written = {"affine.f": f, "affine.G": G}
        model = ControlAffineSystem(
            name=name, q=q, u=symbols([c["name"] for c in controls]), f_sym=f, G_sym=G,
            state_names=tuple(state_names), control_names=tuple(c["name"] for c in controls),
            params=params, parameter_values=values)
    else:
        if form == "lagrangian":
            A, b, actuated = _lagrangian(data["lagrangian"], scope, q, dq, state_names)
        else:
            A, b, actuated = _pfaffian(data["pfaffian"], scope, state_names)
        written = {f"{form} (A)": A, f"{form} (b)": b}
        controls = (_entries(data["controls"], where, "controls", allow_angle=False)
                    if "controls" in data else
                    [{"name": f"d{state_names[i]}", "unit": ""} for i in actuated])
        if len(controls) != len(actuated):
            raise ProblemError(f"{where}: controls: expected {len(actuated)} names, one per "
                               f"actuated coordinate, got {len(controls)}")
        actuated = _matched_by_name([c["name"] for c in controls], actuated, state_names,
                                    where, form)
        _check_solvable(A, actuated, q, params, values, state_names, where, form)
        model = from_pfaffian(name, q, A, b, actuated, [c["name"] for c in controls],
                              state_names, params, values)
    control_names = [c["name"] for c in controls]
    for c in controls:            # a control may be the velocity of its coordinate (dtheta1)
        if c["name"] in scope.table and scope.kind[c["name"]] != "velocity":
            raise ProblemError(f"{where}: controls: {c['name']!r} is already a "
                               f"{scope.kind[c['name']]}")
    outputs, out_units = _outputs(data.get("outputs"), scope)
    unit_of = {s["name"]: s["unit"] for s in states if s["unit"]}
    unit_of.update({c["name"]: c["unit"] for c in controls if c["unit"]})
    unit_of.update(out_units)
    roles = _roles(data.get("roles"), where, state_names, outputs)
    drawing = _drawing(data.get("drawing"), scope)
    bodies = collision_bodies(data.get("bodies"), scope)
    _no_velocities(where, dq, {"the dynamics": ca.vertcat(model.f_sym, ca.vec(model.G_sym)),
                               **{f"outputs.{k}": v for k, v in outputs.items()},
                               **{f"drawing.{k}": v[0] for k, v in drawing.items()},
                               **{f"bodies.{k}": ca.vertcat(*[ca.vec(x) for x in v.values()
                                                              if isinstance(x, ca.SX)])
                                  for k, v in bodies.items()}})
    domain += model.domain
    for at, expr in written.items():
        for den in singular_denominators(expr, q, params):
            text = str(den)
            domain.append(DomainCondition(text if len(text) <= 40 and "@" not in text
                                          else f"a denominator in {at}", den))
    unique: dict[str, DomainCondition] = {}
    for c in domain:                         # the first of the same expression
        unique.setdefault(str(c.expr), c)
    model = ControlAffineSystem(
        name=name, q=model.q, u=model.u, f_sym=model.f_sym, G_sym=model.G_sym,
        state_names=model.state_names, control_names=tuple(control_names), params=params,
        parameter_values=values, description=str(data.get("description", "")),
        outputs=outputs, named=named, signs=signs, units=unit_of,
        angles=tuple(s["name"] for s in states if s["angle"]), roles=roles, drawing=drawing,
        source=source, domain=tuple(unique.values()), undeclared_signs=undeclared,
        limits=bounds(data.get("limits"), state_names, f"{where}: limits", "state"),
        bodies=bodies)
    feedbacks = {}
    specs = data.get("feedbacks") or {}
    if not isinstance(specs, Mapping):
        raise ProblemError(f"{where}: feedbacks: expected a mapping target system -> feedback")
    for target_name, spec in specs.items():
        at = f"feedbacks.{target_name}"
        try:
            target = targets(str(target_name))
        except ModelError as exc:
            raise ProblemError(f"{where}: {at}: {exc}") from None
        feedbacks[str(target_name)] = declared_feedback(spec, model, target, scope, at)
    object.__setattr__(model, "feedbacks", feedbacks)
    return model


def _named(value: Any, scope: Scope, params: ca.SX, values: dict, signs: dict) -> dict:
    """Named expressions, in order; those of the parameters alone are the model's named
    coefficients (symbols of their own in proofs, like D, E, F of (20))."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ProblemError(f"{scope.where}: named: expected a mapping name -> formula")
    coefficients = {}
    numeric = ca.Function("p", [params], [params]) if params.numel() else None
    for name, spec in value.items():
        check_name(name, f"{scope.where}: named")
        at = f"named.{name}"
        if not isinstance(spec, Mapping):
            spec = {"formula": spec}
        check_keys(spec, ("formula", "sign"), f"{scope.where}: {at}", required=("formula",))
        expr = scope.formula(spec["formula"], at)
        scope.add(str(name), expr, "named expression", at)
        free = {s.name() for s in ca.symvar(expr)}
        if free <= set(values):
            coefficients[str(name)] = expr
            sign = choice(SIGNS)(spec.get("sign", "real"), f"{scope.where}: {at}.sign")
            signs[str(name)] = sign
            default = float(ca.Function("v", [params], [expr])(list(values.values()))) \
                if numeric is not None else float(ca.DM(expr))
            _check_sign(default, sign, f"{scope.where}: {at} (its value at the defaults)")
        elif "sign" in spec:
            raise ProblemError(f"{scope.where}: {at}.sign: only expressions of the parameters "
                               f"alone carry a sign")
    return coefficients


def _domain(value: Any, scope: Scope, q: ca.SX, dq: ca.SX) -> list[DomainCondition]:
    """``domain: {nonzero: formula or list, positive: formula or list}``."""
    where = scope.where
    if value is None:
        return []
    check_keys(value, ("nonzero", "positive"), f"{where}: domain")
    out = []
    for kind, items in value.items():
        many = isinstance(items, list)
        if many and not items:
            raise ProblemError(f"{where}: domain.{kind}: expected a formula or a non-empty "
                               f"list of formulas of the states")
        for i, text in enumerate(items if many else [items]):
            at = f"domain.{kind}[{i}]" if many else f"domain.{kind}"
            expr = scope.formula(text, at)
            if ca.depends_on(expr, dq):
                raise ProblemError(f"{where}: {at}: uses a velocity (d<state>); a domain is "
                                   f"a condition on the states")
            if expr.is_zero() or (ca.depends_on(expr, q) and _vanishes(expr)):
                raise ProblemError(f"{where}: {at}: {text!r} is zero everywhere, so the "
                                   f"model would be defined nowhere; fix the formula")
            if not ca.depends_on(expr, q):
                raise ProblemError(f"{where}: {at}: {text!r} does not depend on the states; "
                                   f"declare what a parameter must be by its sign in "
                                   f"parameters")
            out.append(DomainCondition(str(text), expr, kind))
    return out


def _affine(spec: Any, scope: Scope, control_names: list[str], n: int):
    where = scope.where
    check_keys(spec, ("f", "G"), f"{where}: affine", required=("G",))
    f = ca.vertcat(*scope.formulas(spec["f"], n, "affine.f", "one per state")) \
        if "f" in spec else ca.SX.zeros(n, 1)
    cols = check_keys(spec["G"], control_names, f"{where}: affine.G", required=control_names)
    G = ca.horzcat(*[ca.vertcat(*scope.formulas(cols[c], n, f"affine.G.{c}",
                                                 "the column of this control, one per state"))
                     for c in control_names])
    return f, G


def _state_list(value: Any, state_names: list[str], at: str, where: str) -> list[int]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise ProblemError(f"{where}: {at}: expected a list of state names")
    out = []
    for v in value:
        if v not in state_names:
            raise ProblemError(f"{where}: {at}: {v!r} is not a state (states: "
                               f"{', '.join(state_names)}){did_you_mean(v, state_names)}")
        out.append(state_names.index(v))
    if len(set(out)) != len(out):
        raise ProblemError(f"{where}: {at}: a state is listed twice")
    return out


def _lagrangian(spec: Any, scope: Scope, q: ca.SX, dq: ca.SX, state_names: list[str]):
    """A(q) q' = b(q) from dL/dc' = p for each cyclic coordinate c ((19) -> (21))."""
    where = scope.where
    check_keys(spec, ("energy", "momentum", "actuated"), f"{where}: lagrangian",
               required=("energy", "momentum", "actuated"))
    L = scope.formula(spec["energy"], "lagrangian.energy")
    momenta = spec["momentum"] if isinstance(spec["momentum"], list) else [spec["momentum"]]
    rows, rhs = [], []
    for k, m in enumerate(momenta):
        at = f"lagrangian.momentum[{k}]" if isinstance(spec["momentum"], list) \
            else "lagrangian.momentum"
        check_keys(m, ("coordinate", "value"), f"{where}: {at}", required=("coordinate", "value"))
        (c,) = _state_list(m["coordinate"], state_names, f"{at}.coordinate", where)
        if not _vanishes(ca.gradient(L, q[c])):
            raise ProblemError(f"{where}: {at}.coordinate: the energy depends on "
                               f"{state_names[c]}, so {state_names[c]} is not cyclic and "
                               f"its momentum is not conserved; choose a coordinate the "
                               f"energy does not contain")
        momentum = ca.gradient(L, dq[c])
        row = ca.jacobian(momentum, dq)
        if not _vanishes(ca.jacobian(row, dq)):
            raise ProblemError(f"{where}: {at}: dL/d(d{state_names[c]}) is not linear in the "
                               f"velocities; the energy must be quadratic in them")
        value = scope.formula(m["value"], f"{at}.value")
        rows.append(ca.simplify(ca.substitute(row, dq, ca.DM.zeros(dq.numel()))))
        rhs.append(value - ca.substitute(momentum, dq, ca.DM.zeros(dq.numel())))
    actuated = _state_list(spec["actuated"], state_names, "lagrangian.actuated", where)
    return ca.vertcat(*rows), ca.simplify(ca.vertcat(*rhs)), actuated


def _vanishes(expr: ca.SX) -> bool:
    """Whether ``expr`` is zero at random values of its symbols (states, velocities,
    parameters): a structural test would count cos(a - a) as a dependence on a."""
    if expr.is_zero():
        return True
    syms = ca.vertcat(*ca.symvar(expr))
    fn = ca.Function("e", [syms], [ca.vec(expr)])
    values = np.abs(np.array(fn(probe_points(3, 20, syms.numel(), 0.2, 2.0))))
    return bool(np.all(values <= 1e-12 * np.maximum(1.0, values.max(axis=0, initial=0))))


def _pfaffian(spec: Any, scope: Scope, state_names: list[str]):
    where, n = scope.where, len(state_names)
    check_keys(spec, ("A", "b", "actuated"), f"{where}: pfaffian", required=("A", "actuated"))
    rows = spec["A"]
    if not isinstance(rows, list) or not rows or not isinstance(rows[0], list):
        raise ProblemError(f"{where}: pfaffian.A: expected a list of rows, each a list of "
                           f"{n} formulas")
    A = ca.vertcat(*[ca.horzcat(*scope.formulas(r, n, f"pfaffian.A[{i}]", "one per state"))
                     for i, r in enumerate(rows)])
    b = ca.vertcat(*scope.formulas(spec["b"], len(rows), "pfaffian.b", "one per row of A")) \
        if "b" in spec else ca.SX.zeros(len(rows), 1)
    actuated = _state_list(spec["actuated"], state_names, "pfaffian.actuated", where)
    return A, b, actuated


def _matched_by_name(controls: list, actuated: list, state_names: list, where: str,
                     form: str) -> list:
    """The actuated coordinates in the order of the controls: a control named as the rate
    of an actuated coordinate (``dphi`` for ``phi``) drives that coordinate, whatever the
    order of ``actuated``; other names are matched by position, and a name that is the rate
    of a coordinate it would not drive is refused."""
    rate_of = {f"d{state_names[i]}": i for i in actuated}
    if set(controls) == set(rate_of):
        return [rate_of[c] for c in controls]
    for k, c in enumerate(controls):
        named = {f"d{n}": i for i, n in enumerate(state_names)}.get(c)
        if named is not None and named != actuated[k]:
            raise ProblemError(f"{where}: controls: {c!r} is named as the rate of "
                               f"{state_names[named]}, but by position it drives "
                               f"{state_names[actuated[k]]} ({form}.actuated lists "
                               f"{', '.join(state_names[i] for i in actuated)}); name the "
                               f"controls d<coordinate> for every actuated coordinate, or in "
                               f"the order of actuated")
    return actuated


def _check_solvable(A, actuated, q, params, values, state_names, where, form) -> None:
    """A_u (the columns of the unactuated velocities) must be invertible somewhere."""
    n, rows = len(state_names), A.shape[0]
    unactuated = [i for i in range(n) if i not in actuated]
    if len(unactuated) != rows:
        raise ProblemError(f"{where}: {form}.actuated: {rows} constraint(s) on {n} states "
                           f"leave {n - rows} velocities free: name {n - rows} actuated "
                           f"coordinates, got {len(actuated)}")
    A_u = ca.substitute(A[:, unactuated], params, ca.DM(list(values.values()))) \
        if params.numel() else A[:, unactuated]
    det = ca.Function("det", [q], [ca.det(A_u)])
    points = np.hstack([np.zeros((n, 1)), probe_points(1, 20, n, -3.0, 3.0)])
    dets = np.abs(np.array(det(points))).ravel()
    dets = dets[~np.isnan(dets)]                  # points where A_u is not defined
    if dets.size and dets.max() <= 1e-12:
        names = ", ".join(state_names[i] for i in unactuated)
        raise ProblemError(f"{where}: {form}: the constraint cannot be solved for the "
                           f"velocities of the unactuated coordinates ({names}): their block "
                           f"A_u of A(q) is singular at every point tried, e.g. q = "
                           f"{np.round(points[:, 0], 3).tolist()}; actuate other coordinates")


def _outputs(value: Any, scope: Scope) -> tuple[dict, dict]:
    if value is None:
        return {}, {}
    if not isinstance(value, Mapping):
        raise ProblemError(f"{scope.where}: outputs: expected a mapping name -> formula")
    outputs, units = {}, {}
    for name, spec in value.items():
        at = f"outputs.{name}"
        if not isinstance(spec, Mapping):
            spec = {"formula": spec}
        check_keys(spec, ("formula", "unit"), f"{scope.where}: {at}", required=("formula",))
        outputs[str(name)] = scope.formula(spec["formula"], at)
        scope.add(str(name), outputs[str(name)], "output", at)
        if spec.get("unit"):
            units[str(name)] = str(spec["unit"])
    return outputs, units


def _roles(value: Any, where: str, state_names: list[str], outputs: dict) -> dict:
    if value is None:
        return {}
    check_keys(value, ROLES, f"{where}: roles")
    known = list(state_names) + list(outputs)
    roles = {}
    for role, names in value.items():
        names = [names] if isinstance(names, str) else names
        size = 2 if role == "path" else 1
        if not isinstance(names, list) or len(names) != size:
            raise ProblemError(f"{where}: roles.{role}: expected {size} name(s) of states or "
                               f"outputs")
        for n in names:
            if n not in known:
                raise ProblemError(f"{where}: roles.{role}: {n!r} is neither a state nor an "
                                   f"output{did_you_mean(n, known)}")
        roles[role] = tuple(names) if role == "path" else names[0]
    return roles


def _drawing(value: Any, scope: Scope) -> dict:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ProblemError(f"{scope.where}: drawing: expected a mapping name -> "
                           f"{{points: [[x, y], ...], closed: false}}")
    out = {}
    for name, spec in value.items():
        at = f"drawing.{name}"
        check_keys(spec, ("points", "closed"), f"{scope.where}: {at}", required=("points",))
        pts = spec["points"]
        if not isinstance(pts, list) or len(pts) < 2:
            raise ProblemError(f"{scope.where}: {at}.points: expected at least two [x, y] points")
        cols = [ca.vertcat(*scope.formulas(p, 2, f"{at}.points[{i}]", "x and y"))
                for i, p in enumerate(pts)]
        out[str(name)] = (ca.horzcat(*cols), boolean(spec.get("closed", False),
                                                     f"{scope.where}: {at}.closed"))
    return out


BODY_KINDS = {   # kind -> its keys (all required), and an example for messages
    "circle": (("center", "radius"), "{circle: {center: [x, y], radius: 0.2}}"),
    "sphere": (("center", "radius"), "{sphere: {center: [x, y, z], radius: 0.1}}"),
    "capsule": (("points", "radius"),
                "{capsule: {points: [[0, 0], [l1*cos(theta1), l1*sin(theta1)]], radius: 0.05}}"),
    "box": (("center", "heading", "length", "width"),
            "{box: {center: [x, y], heading: theta, length: 0.8, width: 0.4}}"),
}


def collision_bodies(value: Any, scope: Scope) -> dict:
    """``bodies:`` of a model file: name -> {kind: shape}, the robot's collision bodies as
    formulas of the states (and parameters, outputs, named expressions).

    Read into name -> dict with ``kind`` and SX entries: ``circle`` (``center`` 2, ``radius``),
    ``sphere`` (``center`` 3, ``radius``), ``capsule`` (``points``: a (d, 2) SX, the two
    ends of its segment in 2 or 3 dimensions, ``radius``), ``box`` (``center`` 2, ``heading``,
    ``length`` along the heading, ``width`` across it).  Scenes
    (:mod:`workbench.problem.scene`) keep these bodies out of their obstacles."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not value:
        raise ProblemError(f"{scope.where}: bodies: expected a mapping name -> shape, e.g. "
                           f"car: {BODY_KINDS['box'][1]}")
    out = {}
    for name, spec in value.items():
        at = f"bodies.{name}"
        kinds = list(spec) if isinstance(spec, Mapping) else []
        if len(kinds) != 1 or kinds[0] not in BODY_KINDS:
            raise ProblemError(f"{scope.where}: {at}: expected one of "
                               f"{', '.join(BODY_KINDS)}, e.g. {name}: {BODY_KINDS['box'][1]}")
        kind = kinds[0]
        keys, example = BODY_KINDS[kind]
        shape = check_keys(spec[kind], keys, f"{scope.where}: {at}.{kind}", required=keys)
        body: dict = {"kind": kind}
        for key in keys:
            where = f"{at}.{kind}.{key}"
            if key == "center":
                size = 3 if kind == "sphere" else 2
                body[key] = ca.vertcat(*scope.formulas(shape[key], size, where,
                                                        "x, y, z" if size == 3 else "x and y"))
            elif key == "points":
                ends = shape[key]
                if not isinstance(ends, list) or len(ends) != 2 or \
                        not all(isinstance(p, list) and len(p) in (2, 3) for p in ends) or \
                        len(ends[0]) != len(ends[1]):
                    raise ProblemError(f"{scope.where}: {where}: expected the two ends of the "
                                       f"segment, [[x, y], [x, y]] or [[x, y, z], [x, y, z]]")
                body[key] = ca.horzcat(*[ca.vertcat(*scope.formulas(p, len(p), f"{where}[{i}]",
                                                                     "coordinates"))
                                         for i, p in enumerate(ends)])
            else:
                body[key] = scope.formula(shape[key], where)
        out[str(name)] = body
    return out


def _no_velocities(where: str, dq: ca.SX, exprs: dict) -> None:
    for what, e in exprs.items():
        if ca.depends_on(e, dq):
            raise ProblemError(f"{where}: {what} uses a velocity (d<state>); velocities may "
                               f"appear only in lagrangian.energy")
