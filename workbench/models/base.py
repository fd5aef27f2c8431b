"""Control-affine systems  q' = f(q) + G(q) u  (eq. (2)).

A :class:`ControlAffineSystem` holds CasADi SX expressions in symbolic
parameters, so that the same expressions serve numerical planning (parameters
substituted by their values) and symbolic proofs (parameters kept).  It can be
built directly or from an affine Pfaffian constraint A(q) q' = b(q) (eq. (1)) by
:func:`from_pfaffian`.

A model may be defined on part of the state space only (tan(delta) has a pole where
cos(delta) = 0; a Pfaffian constraint cannot be solved where det A_u = 0): its ``domain``
lists the conditions (:class:`DomainCondition`) and :func:`domain_margin` measures how close
states come to the set where one fails, and whether a trajectory crosses it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Mapping, NamedTuple, Sequence

import casadi as ca
import numpy as np

from ..inputs.errors import ModelError
from .probes import probe_points
from .spatial import attitude_angle, attitude_residual


DOMAIN_THRESHOLD = 1e-9
"""A state whose normalised condition (see :func:`domain_margin`) is at most this is on the
set where the model is not defined (a start or goal there is refused)."""


class DomainCondition(NamedTuple):
    """One condition of a model's domain: ``expr != 0`` (kind ``nonzero``) or ``expr > 0``
    (kind ``positive``), ``expr`` a scalar SX in the states and the symbolic parameters."""
    text: str
    expr: ca.SX
    kind: str = "nonzero"

    @property
    def statement(self) -> str:
        """The condition in words: ``cos(delta) != 0`` or ``x > 0``."""
        return f"{self.text} != 0" if self.kind == "nonzero" else f"{self.text} > 0"

    @property
    def failure(self) -> str:
        """Where it fails: ``cos(delta) = 0`` or ``x <= 0``."""
        return f"{self.text} = 0" if self.kind == "nonzero" else f"{self.text} <= 0"


@dataclass(frozen=True, eq=False)
class ControlAffineSystem:
    """The system q' = f(q) + G(q) u of eq. (2).

    Attributes
    ----------
    name : str
        Registry name of the model.
    q : casadi.SX, shape (n, 1)
        State symbols, named by ``state_names``.
    u : casadi.SX, shape (m, 1)
        Control symbols, named by ``control_names``.
    f_sym : casadi.SX, shape (n, 1)
        Drift, in the state and the symbolic parameters ``params``.
    G_sym : casadi.SX, shape (n, m)
        Control matrix, in the state and the symbolic parameters.
    params : casadi.SX, shape (k, 1)
        Parameter symbols, named by the keys of ``parameter_values`` (in order).
    parameter_values : dict
        Numerical parameter values used by :attr:`f`, :attr:`G` and the Functions.
    description : str
        One line for listings and reports.
    outputs : dict
        Named scalar expressions of the state and parameters worth reporting
        (e.g. the end-effector position ``x_e``), evaluated by :attr:`output_function`.
    named : dict
        Named expressions of the parameters that formulas may use (e.g. D, E, F of (20)).
    signs : dict
        What the proofs may assume of each parameter and named coefficient:
        ``positive``, ``nonzero`` or ``real`` (the default for anything not listed).
    undeclared_signs : frozenset of str
        The parameters whose sign is a model file's default (positive), not declared
        (:func:`sign_violation` words its message by it).
    limits : dict
        State name -> (lower, upper): joint limits the robot's description declares (a
        URDF's ``<limit>``); problems bound the states by them (:mod:`..problem.constraints`).
    units : dict
        Unit of a state, control or output by name (``rad``, ``m``, ``rad/s``); absent: none.
    angles : tuple of str
        The states that are angles.
    roles : dict
        What reports may draw: ``path`` (two outputs or states, a planar point drawn as a
        path, e.g. the end effector) and ``orientation`` (the base or body orientation).
    drawing : dict
        Name -> (points, closed): SX of shape (2, k), a polyline of the robot in q.
    drawing_3d : dict
        Name -> (points, kind): SX of shape (3, k) in the inertial frame, a part of a
        spatial robot in q; ``kind`` says how to draw it: ``chain`` (a polyline through
        joints), ``box`` (the 8 corners of a box, corner i at the signs of bits 0, 1, 2 of i
        along its edges) or ``frame`` (an origin and the tips of its x, y, z axes).
    feedbacks : dict
        Declared feedbacks to other systems by target name (``Feedback`` objects).
    bodies : dict
        Collision bodies by name (a model file's ``bodies:``, read by
        :func:`.files.collision_bodies`): what a scene's obstacles keep out.
    source : str
        Where the model was defined (a model file's path, or "python").
    domain : tuple of DomainCondition
        Where the model is defined: every condition holds (empty: everywhere).  Model
        files declare some (``domain:``) and derive others (see :mod:`.files`);
        :func:`from_pfaffian` adds det A_u != 0.  Evaluated by :attr:`domain_function`.
    quaternion : tuple of 4 int, optional
        The indices of the states (w, x, y, z) that form a unit quaternion (the attitude of
        a spatial base, :mod:`.free_floating`).  The goal is then met up to the sign of the
        quaternion, and the error is the angle between attitudes (:attr:`goal_residual`,
        :attr:`goal_error`).
    """

    name: str
    q: ca.SX
    u: ca.SX
    f_sym: ca.SX
    G_sym: ca.SX
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    params: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    parameter_values: Mapping[str, float] = field(default_factory=dict)
    description: str = ""
    outputs: Mapping[str, ca.SX] = field(default_factory=dict)
    named: Mapping[str, ca.SX] = field(default_factory=dict)
    signs: Mapping[str, str] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    angles: tuple[str, ...] = ()
    roles: Mapping[str, Any] = field(default_factory=dict)
    drawing: Mapping[str, tuple] = field(default_factory=dict)
    feedbacks: Mapping[str, Any] = field(default_factory=dict)
    source: str = "python"
    domain: tuple[DomainCondition, ...] = ()
    drawing_3d: Mapping[str, tuple] = field(default_factory=dict)
    quaternion: tuple[int, int, int, int] | None = None
    undeclared_signs: frozenset = frozenset()
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    bodies: Mapping[str, dict] = field(default_factory=dict)

    def __post_init__(self):
        n, m = self.q.numel(), self.u.numel()
        if self.f_sym.shape != (n, 1) or self.G_sym.shape != (n, m):
            raise ValueError(f"model {self.name}: f must be {n}x1 and G {n}x{m}, got "
                             f"{self.f_sym.shape} and {self.G_sym.shape}")
        if len(self.state_names) != n or len(self.control_names) != m:
            raise ValueError(f"model {self.name}: names do not match dimensions")
        if self.params.numel() != len(self.parameter_values):
            raise ValueError(f"model {self.name}: parameter symbols and values differ")

    # -- dimensions -------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of states."""
        return self.q.numel()

    @property
    def m(self) -> int:
        """Number of controls."""
        return self.u.numel()

    # -- numerical expressions ------------------------------------------------
    @cached_property
    def _param_vector(self) -> ca.DM:
        return ca.DM([float(v) for v in self.parameter_values.values()])

    def substitute_parameters(self, expr: ca.SX) -> ca.SX:
        """Replace the parameter symbols in ``expr`` by their numerical values."""
        if self.params.numel() == 0:
            return expr
        return ca.substitute(expr, self.params, self._param_vector)

    @cached_property
    def f(self) -> ca.SX:
        """Drift f(q) with numerical parameters, shape (n, 1) (common subexpressions shared,
        ``casadi.cse``: a spatial model's dynamics shrink to about a third)."""
        return ca.cse(self.substitute_parameters(self.f_sym))

    @cached_property
    def G(self) -> ca.SX:
        """Control matrix G(q) with numerical parameters, shape (n, m)."""
        return ca.cse(self.substitute_parameters(self.G_sym))

    @cached_property
    def rhs(self) -> ca.SX:
        """f(q) + G(q) u, shape (n, 1)."""
        return ca.cse(self.f + ca.mtimes(self.G, self.u))

    # -- compiled Functions ----------------------------------------------------
    @cached_property
    def parametric_dynamics(self) -> ca.Function:
        """Function (q, u, p) -> f(q, p) + G(q, p) u, the parameters an input (in the order
        of ``parameter_values``): one function for every parameter set of the model."""
        rhs = ca.cse(self.f_sym + ca.mtimes(self.G_sym, self.u))
        return ca.Function("dynamics_p", [self.q, self.u, self.params], [rhs],
                           ["q", "u", "p"], ["qdot"])

    @cached_property
    def structure(self) -> object:
        """A token shared by this model and its copies with other parameter values
        (:meth:`with_parameters`) and by no other model: what is built of the symbolic
        expressions with the parameters as inputs serves them all (a planner's build key)."""
        return object()

    @cached_property
    def dynamics(self) -> ca.Function:
        """Function (q, u) -> f(q) + G(q) u."""
        return ca.Function("dynamics", [self.q, self.u], [self.rhs], ["q", "u"], ["qdot"])

    @cached_property
    def linearization(self) -> ca.Function:
        """Function (q, u) -> (A, B) of eq. (7): A = d(f + G u)/dq, B = G(q)."""
        return ca.Function("linearization", [self.q, self.u],
                           [ca.jacobian(self.rhs, self.q), self.G], ["q", "u"], ["A", "B"])

    @cached_property
    def fields(self) -> ca.Function:
        """Function q -> (f(q), G(q))."""
        return ca.Function("fields", [self.q], [self.f, self.G], ["q"], ["f", "G"])

    @cached_property
    def goal_residual(self) -> ca.Function:
        """(q, qd) -> r, zero exactly where q meets the goal qd: q - qd, or, for a model with
        a quaternion, the other states' difference and the vector part of qd* (x) q (3
        rows; zero where q = +-qd, the same attitude).  Planners drive r to zero."""
        qd = ca.SX.sym("qd", self.n)
        return ca.Function("goal_residual", [self.q, qd], [self._residual(qd)], ["q", "qd"],
                           ["r"])

    @cached_property
    def goal_error(self) -> ca.Function:
        """(q, qd) -> the distance to the goal the tolerance bounds: |q - qd|, or, with a
        quaternion, sqrt(|other states' difference|^2 + angle^2), the angle of the rotation
        between the attitudes (the log map's norm on SO(3))."""
        qd = ca.SX.sym("qd", self.n)
        if self.quaternion is None:
            error = ca.norm_2(self.q - qd)
        else:
            idx = list(self.quaternion)
            rest = [i for i in range(self.n) if i not in idx]
            error = ca.sqrt(ca.sumsqr(self.q[rest] - qd[rest])
                            + attitude_angle(self.q[idx], qd[idx]) ** 2)
        return ca.Function("goal_error", [self.q, qd], [error], ["q", "qd"], ["error"])

    @cached_property
    def goal_tangent(self) -> ca.Function:
        """q -> E = dr/dq (q, q), shape (n_r, n): the end-point variations that change the goal
        residual, the identity without a quaternion.  With one, E drops the quaternion's
        normal (its norm is a first integral), so E W E^T is the Gram matrix (12) on the
        tangent space of the attitude and can have full rank n - 1."""
        qd = ca.SX.sym("qd", self.n)
        E = ca.substitute(ca.jacobian(self._residual(qd), self.q), qd, self.q)
        return ca.Function("goal_tangent", [self.q], [E], ["q"], ["E"])

    def _residual(self, qd: ca.SX) -> ca.SX:
        if self.quaternion is None:
            return self.q - qd
        idx = list(self.quaternion)
        rest = [i for i in range(self.n) if i not in idx]
        return ca.vertcat(self.q[rest] - qd[rest], attitude_residual(self.q[idx], qd[idx]))

    @cached_property
    def output_function(self) -> ca.Function:
        """Function q -> named outputs, one scalar each (numerical parameters)."""
        names = list(self.outputs)
        exprs = [self.substitute_parameters(self.outputs[k]) for k in names]
        return ca.Function("outputs", [self.q], exprs, ["q"], names)

    def with_parameters(self, overrides: Mapping[str, float]) -> "ControlAffineSystem":
        """A copy with some parameter values replaced (names are checked)."""
        unknown = [k for k in overrides if k not in self.parameter_values]
        if unknown:
            known = ", ".join(self.parameter_values) or "none"
            raise ModelError(f"model {self.name} has no parameter {unknown[0]!r} (known: {known})")
        values = dict(self.parameter_values)
        values.update({k: float(v) for k, v in overrides.items()})
        if values == dict(self.parameter_values):
            return self
        key = tuple(values.items())
        if key in self._variants:      # one object per parameter set, so that the functions
            return self._variants[key]  # built for it (planners, verification) are reused
        copy = replace(self, parameter_values=values)
        copy.__dict__["structure"] = self.structure     # the same symbolic model
        # declared feedbacks are symbolic in the parameters: rebind them to the copy
        object.__setattr__(copy, "feedbacks",
                           {k: replace(fb, source=copy) for k, fb in self.feedbacks.items()})
        if len(self._variants) >= 256:
            self._variants.pop(next(iter(self._variants)))
        self._variants[key] = copy
        return copy

    @cached_property
    def _variants(self) -> dict:
        """Parameter values -> the copy of this model with them (see with_parameters)."""
        return {}

    def unit(self, name: str) -> str:
        """The declared unit of a state, control or output ("" if none)."""
        return self.units.get(name, "")

    @cached_property
    def drawing_function(self) -> ca.Function | None:
        """Function q -> one (2, k) array of points per polyline of ``drawing``."""
        if not self.drawing:
            return None
        return self._points_function("drawing", self.drawing)

    @cached_property
    def drawing_3d_function(self) -> ca.Function | None:
        """Function q -> one (3, k) array of points per part of ``drawing_3d``."""
        return self._points_function("drawing_3d", self.drawing_3d) if self.drawing_3d else None

    def _points_function(self, name: str, parts: Mapping[str, tuple]) -> ca.Function:
        names = list(parts)
        exprs = [self.substitute_parameters(parts[k][0]) for k in names]
        return ca.Function(name, [self.q], exprs, ["q"], names)

    @cached_property
    def domain_function(self) -> ca.Function:
        """Function q -> the expressions of :attr:`domain`, shape (k, 1), numerical
        parameters (called with q of shape (n, K) it gives (k, K))."""
        exprs = [self.substitute_parameters(c.expr) for c in self.domain]
        return ca.Function("domain", [self.q], [ca.vertcat(*exprs) if exprs else ca.SX(0, 1)],
                           ["q"], ["values"])

    @cached_property
    def domain_scale(self) -> np.ndarray:
        """Scale of each domain expression, shape (k,): the median of its absolute value at
        64 seeded random states in [-3, 3]^n (1 if that is 0 or not finite)."""
        if not self.domain:
            return np.zeros(0)
        points = probe_points(0, 64, self.n, -3.0, 3.0)
        values = np.abs(np.array(self.domain_function(points)))
        # each row's median of its finite values (not np.median: it imports numpy.ma, some
        # 15 ms of every command; issue 22)
        finite = [np.sort(v[np.isfinite(v)]) for v in values]
        scale = np.array([0.0 if not len(s) else s[len(s) // 2] if len(s) % 2
                          else (s[len(s) // 2 - 1] + s[len(s) // 2]) / 2 for s in finite])
        return np.where((scale > 0) & np.isfinite(scale), scale, 1.0)

    def state_index(self, name: str) -> int:
        """Index of a named state coordinate."""
        return self.state_names.index(name)


def sign_violation(at: str, sign: str, value: float, declared: bool = True) -> str | None:
    """Why ``value`` is not allowed for a parameter of ``sign`` (``positive``, ``nonzero``,
    ``real``), naming ``at``; None if it is allowed.  ``declared``: whether the model
    declares the sign (else it is a model file's default, positive, and the message says
    how to allow the value)."""
    if sign == "real" or (sign == "positive" and value > 0) or (sign == "nonzero" and value != 0):
        return None
    if declared:
        return f"{at}: {value:g} is not allowed: the model declares it {sign}"
    return (f"{at}: {value:g} is not allowed: parameters are positive unless the model file "
            f"declares `sign: real|nonzero|positive`; declare sign: real to allow "
            f"{value:g}" + ("" if value == 0 else " (or sign: nonzero)"))


class DomainMargin(NamedTuple):
    """What :func:`domain_margin` finds along sampled states q_0, ..., q_{K-1}."""
    margin: float
    """The smallest normalised condition value: |c(q_k)| / scale for ``nonzero``,
    c(q_k) / scale for ``positive`` (inf for a model defined everywhere)."""
    index: int | None
    """The sample k where it is attained (None for a model defined everywhere)."""
    condition: str
    """That condition's statement, e.g. ``cos(delta) != 0`` ("" if none)."""
    crossing: int | None
    """The first sample k where a condition fails: a ``nonzero`` one is exactly 0 at q_k or
    has another sign than at q_{k-1}, a ``positive`` one is <= 0, or its value is not
    finite; None if there is none."""
    crossing_condition: str
    """The statement of the condition that fails there ("" if none); of several, the one
    closest to zero at q_{k-1} and q_k."""


def domain_margin(model: ControlAffineSystem, q_samples) -> DomainMargin:
    """How close the states ``q_samples`` (shape (K, n), e.g. a re-simulated trajectory,
    in time order) come to the set where ``model`` is not defined, and where they cross it.

    Each condition c of ``model.domain`` is divided by its ``model.domain_scale``.  A
    crossing between two samples is seen by the sign change of c, which assumes c is
    continuous (no pole) between them; a trajectory that crosses and comes back between two
    samples is not seen.
    """
    q = np.atleast_2d(np.asarray(q_samples, dtype=float))
    if not model.domain or q.shape[0] == 0:
        return DomainMargin(np.inf, None, "", None, "")
    values = np.array(model.domain_function(q.T)).reshape(len(model.domain), -1)
    values = values / model.domain_scale[:, None]
    finite = np.isfinite(values)
    nonzero = np.array([c.kind == "nonzero" for c in model.domain])
    normalised = np.where(nonzero[:, None], np.abs(values), values)
    normalised = np.where(finite, normalised, 0.0)
    row, index = np.unravel_index(int(np.argmin(normalised)), normalised.shape)
    failed = ~finite | (normalised <= 0)
    failed[:, 1:] |= nonzero[:, None] & (values[:, 1:] * values[:, :-1] < 0)
    crossing, crossed = None, ""
    if failed.any():
        crossing = int(np.argmax(failed.any(axis=0)))
        rows = np.flatnonzero(failed[:, crossing])
        near = normalised[rows, max(crossing - 1, 0):crossing + 1].min(axis=1)
        crossed = model.domain[int(rows[np.argmin(near)])].statement
    return DomainMargin(float(normalised[row, index]), int(index),
                        model.domain[row].statement, crossing, crossed)


def outside_domain(model: ControlAffineSystem, q,
                   threshold: float = DOMAIN_THRESHOLD) -> str | None:
    """Why ``model`` is not defined at the state ``q`` (a condition of its domain fails,
    or holds by at most ``threshold`` of its scale), e.g. ``the model is not defined where
    cos(delta) = 0 (cos(delta) = 6.12e-17 here)``; None if it is defined there."""
    if not model.domain:
        return None
    values = np.array(model.domain_function(np.asarray(q, dtype=float))).ravel()
    for c, value, scale in zip(model.domain, values, model.domain_scale):
        normalised = abs(value) / scale if c.kind == "nonzero" else value / scale
        if not normalised > threshold:
            return f"the model is not defined where {c.failure} ({c.text} = {value:.3g} here)"
    return None


def singular_denominators(expr: ca.SX, q: ca.SX, params: ca.SX) -> list[ca.SX]:
    """The expressions of the states ``q`` that ``expr`` divides by: the denominators of
    its divisions, bases raised to negative constant powers, and cos(a) for each tan(a);
    in ``q`` and ``params``, in the order CasADi evaluates them, each once (by its text)."""
    fn = ca.Function("walk", [q, params], [ca.vec(expr)])
    sx = fn.instructions_sx()
    slots, found = {}, {}
    for k in range(fn.n_instructions()):
        op, inputs = fn.instruction_id(k), fn.instruction_input(k)
        if op == ca.OP_OUTPUT:
            continue
        den = None
        if op == ca.OP_DIV:
            den = slots[inputs[1]]
        elif op == ca.OP_INV:
            den = slots[inputs[0]]
        elif op == ca.OP_TAN:
            den = ca.cos(slots[inputs[0]])
        elif op in (ca.OP_CONSTPOW, ca.OP_POW) and slots[inputs[1]].is_constant() \
                and float(slots[inputs[1]]) < 0:
            den = slots[inputs[0]]
        if den is not None and ca.depends_on(den, q):
            found.setdefault(str(den), den)
        slots[fn.instruction_output(k)[0]] = \
            (q, params)[inputs[0]][inputs[1]] if op == ca.OP_INPUT else sx[k]
    return list(found.values())


def symbols(names: Sequence[str]) -> ca.SX:
    """A column of SX symbols with the given names."""
    return ca.vertcat(*[ca.SX.sym(n) for n in names]) if names else ca.SX(0, 1)


_PARAMETER_SYMBOLS: dict[str, ca.SX] = {}


def parameter_symbols(names: Sequence[str]) -> ca.SX:
    """A column of *shared* parameter symbols: every model that names a parameter ``M``
    uses the same SX symbol for it, so expressions of two models (a model file and the
    Python derivation, a feedback's source and target) can be compared symbolically."""
    for n in names:
        _PARAMETER_SYMBOLS.setdefault(n, ca.SX.sym(n))
    return ca.vertcat(*[_PARAMETER_SYMBOLS[n] for n in names]) if names else ca.SX(0, 1)


def from_pfaffian(name: str, q: ca.SX, A: ca.SX, b: ca.SX, actuated: Sequence[int],
                  control_names: Sequence[str], state_names: Sequence[str],
                  params: ca.SX | None = None,
                  parameter_values: Mapping[str, float] | None = None,
                  description: str = "",
                  outputs: Mapping[str, ca.SX] | None = None,
                  named: Mapping[str, ca.SX] | None = None,
                  **declarations) -> ControlAffineSystem:
    """The associated control system of A(q) q' = b(q) (eqs. (1)-(2)).

    The actuated coordinates (indices ``actuated``, m = n - l of them) are driven
    directly: u = their velocities.  The remaining l velocities follow from the
    constraint, which requires the l x l block A_u of unactuated columns to be
    invertible.  This gives

        G = [ -A_u^{-1} A_a ; I ]     (columns span ker A),
        f = [  A_u^{-1} b   ; 0 ]     (f = A# b with the right inverse A# = [A_u^{-1}; 0]),

    rows ordered as the coordinates.  The system is defined where det A_u != 0: unless
    det A_u is free of the states, that condition is appended to the ``domain`` (its text
    det A_u itself when short, else ``det A_u (A_u: the columns of A at ...)``).

    Parameters
    ----------
    A : casadi.SX, shape (l, n)
    b : casadi.SX, shape (l, 1)
    actuated : sequence of int
        Indices of the actuated coordinates.
    declarations
        Further fields of :class:`ControlAffineSystem` (signs, units, roles, ...).
    """
    n = q.numel()
    l = A.shape[0]
    actuated = list(actuated)
    unactuated = [i for i in range(n) if i not in actuated]
    if A.shape != (l, n) or b.shape != (l, 1) or len(unactuated) != l:
        raise ValueError(f"{name}: a Pfaffian constraint of {l} rows needs {n - l} actuated "
                         f"coordinates, got {len(actuated)}")
    A_u = A[:, unactuated]
    A_a = A[:, actuated]
    A_u_inv = ca.inv(A_u) if l > 1 else 1 / A_u
    m = len(actuated)
    G = ca.SX.zeros(n, m)
    f = ca.SX.zeros(n, 1)
    G[unactuated, :] = -ca.mtimes(A_u_inv, A_a)
    f[unactuated, :] = ca.mtimes(A_u_inv, b)
    for col, i in enumerate(actuated):
        G[i, col] = 1
    det = ca.simplify(ca.det(A_u))
    if ca.depends_on(det, q):                 # one free of the states cannot be crossed
        text = str(det)
        if len(text) > 40 or "@" in text:
            names = ", ".join(str(state_names[i]) for i in unactuated)
            text = f"det A_u (A_u: the columns of A at {names})"
        declarations["domain"] = (*declarations.get("domain", ()), DomainCondition(text, det))
    u = symbols(control_names)
    return ControlAffineSystem(
        name=name, q=q, u=u, f_sym=ca.simplify(f), G_sym=ca.simplify(G),
        state_names=tuple(state_names), control_names=tuple(control_names),
        params=params if params is not None else ca.SX(0, 1),
        parameter_values=dict(parameter_values or {}), description=description,
        outputs=dict(outputs or {}), named=dict(named or {}), **declarations)

