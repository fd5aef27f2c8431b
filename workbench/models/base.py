"""Control-affine systems  q' = f(q) + G(q) u  (eq. (2)).

A :class:`ControlAffineSystem` holds CasADi SX expressions in symbolic
parameters, so that the same expressions serve numerical planning (parameters
substituted by their values) and symbolic proofs (parameters kept).  It can be
built directly or from an affine Pfaffian constraint A(q) q' = b(q) (eq. (1)) by
:func:`from_pfaffian`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Mapping, Sequence

import casadi as ca

from ..inputs.errors import ModelError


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
    units : dict
        Unit of a state, control or output by name (``rad``, ``m``, ``rad/s``); absent: none.
    angles : tuple of str
        The states that are angles.
    roles : dict
        What reports may draw: ``path`` (two outputs or states, a planar point drawn as a
        path, e.g. the end effector) and ``orientation`` (the base or body orientation).
    drawing : dict
        Name -> (points, closed): SX of shape (2, k), a polyline of the robot in q.
    feedbacks : dict
        Declared feedbacks to other systems by target name (``Feedback`` objects).
    source : str
        Where the model was defined (a model file's path, or "python").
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
        """Drift f(q) with numerical parameters, shape (n, 1)."""
        return self.substitute_parameters(self.f_sym)

    @cached_property
    def G(self) -> ca.SX:
        """Control matrix G(q) with numerical parameters, shape (n, m)."""
        return self.substitute_parameters(self.G_sym)

    @cached_property
    def rhs(self) -> ca.SX:
        """f(q) + G(q) u, shape (n, 1)."""
        return self.f + ca.mtimes(self.G, self.u)

    # -- compiled Functions ----------------------------------------------------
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
        names = list(self.drawing)
        exprs = [self.substitute_parameters(self.drawing[k][0]) for k in names]
        return ca.Function("drawing", [self.q], exprs, ["q"], names)

    def state_index(self, name: str) -> int:
        """Index of a named state coordinate."""
        return self.state_names.index(name)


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

    rows ordered as the coordinates.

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
    u = symbols(control_names)
    return ControlAffineSystem(
        name=name, q=q, u=u, f_sym=ca.simplify(f), G_sym=ca.simplify(G),
        state_names=tuple(state_names), control_names=tuple(control_names),
        params=params if params is not None else ca.SX(0, 1),
        parameter_values=dict(parameter_values or {}), description=description,
        outputs=dict(outputs or {}), named=dict(named or {}), **declarations)

