"""Feedback transformations between control-affine systems (eqs. (3), (13)-(14)).

A :class:`Feedback` from Sigma (the *source*, state q, input u) to Sigma~ (the
*target*, state z, input v) is a change of coordinates z = phi(q) and an input
transformation u = alpha(q) + beta(q) v such that (14) holds:

    dphi/dq (f + G alpha) = f~(phi(q)),     dphi/dq G beta = G~(phi(q)).

It is valid on a domain, here described by a scalar ``domain_z(z) > 0`` in target
coordinates (for (27): sin^2 theta2 = 1 - (z2 / 2F)^2 > 0) and a text for messages.
Where phi is not globally invertible its inverse is given per *chart*: numeric
chart parameters c of a point (``chart_of``) select the branch ``inverse(z, c)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import casadi as ca
import numpy as np

from .base import ControlAffineSystem


@dataclass(frozen=True, eq=False)
class Feedback:
    """z = phi(q), u = alpha(q) + beta(q) v, from ``source`` to ``target``.

    Attributes
    ----------
    phi : casadi.SX, shape (n, 1)         in source.q and the source parameters
    alpha : casadi.SX, shape (m, 1)       in source.q
    beta : casadi.SX, shape (m, m)        in source.q
    inverse : casadi.SX, shape (n, 1)     q as a function of target.q and ``chart``;
                                          None where none is declared (equivalence files)
    chart : casadi.SX, shape (c, 1)       chart parameters (branch of the inverse)
    chart_of : callable                   q (ndarray) -> chart parameters (ndarray)
    domain_z : casadi.SX, scalar          > 0 exactly on the domain, in target.q
    domain : str                          the domain in words, e.g. "sin(theta2) != 0"
    """
    name: str
    source: ControlAffineSystem
    target: ControlAffineSystem
    phi: ca.SX
    alpha: ca.SX
    beta: ca.SX
    inverse: ca.SX | None
    chart: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    chart_of: Callable[[np.ndarray], np.ndarray] = lambda q: np.zeros(0)
    domain_z: ca.SX = field(default_factory=lambda: ca.SX(1))
    domain: str = "everywhere"

    def numeric(self, expr: ca.SX) -> ca.SX:
        """``expr`` with the source model's parameter values substituted."""
        return self.source.substitute_parameters(expr)

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """Compiled maps: phi(q), inverse(z, c), alpha(q), beta(q), domain(z)."""
        q, z, c = self.source.q, self.target.q, self.chart
        out = {
            "phi": ca.Function("phi", [q], [self.numeric(self.phi)]),
            "alpha": ca.Function("alpha", [q], [self.numeric(self.alpha)]),
            "beta": ca.Function("beta", [q], [self.numeric(self.beta)]),
            "domain": ca.Function("domain", [z], [self.numeric(self.domain_z)]),
        }
        if self.inverse is not None:
            out["inverse"] = ca.Function("inverse", [z, c], [self.numeric(self.inverse)])
        return out

    def residuals(self) -> tuple[ca.SX, ca.SX]:
        """The two residuals of (14), symbolic in q and the parameters."""
        J = ca.jacobian(self.phi, self.source.q)
        f, G = self.source.f_sym, self.source.G_sym
        at_phi = lambda e: ca.substitute(e, self.target.q, self.phi)  # noqa: E731
        r1 = ca.mtimes(J, f + ca.mtimes(G, self.alpha)) - at_phi(self.target.f_sym)
        r2 = ca.mtimes(J, ca.mtimes(G, self.beta)) - at_phi(self.target.G_sym)
        return r1, r2


def induced_inputs(source: ControlAffineSystem, target: ControlAffineSystem, phi: ca.SX):
    """alpha, beta of the input transformation that a coordinate change z = phi(q) induces.

    If phi carries Sigma into Sigma~, then dphi/dq (f + G u) = f~ + G~ v with
    v = a(q) + b(q) u, where a = G~^+ (dphi/dq f - f~), b = G~^+ dphi/dq G and
    G~^+ = (G~^T G~)^-1 G~^T; hence u = alpha + beta v with beta = b^-1, alpha = -b^-1 a.
    Whether phi does carry Sigma into Sigma~ is what (14) (``Feedback.residuals``) checks.
    """
    J = ca.jacobian(phi, source.q)
    Gt = ca.substitute(target.G_sym, target.q, phi)
    ft = ca.substitute(target.f_sym, target.q, phi)
    left = ca.mtimes(ca.inv(ca.mtimes(Gt.T, Gt)), Gt.T)
    a = ca.mtimes(left, ca.mtimes(J, source.f_sym) - ft)
    b = ca.mtimes(left, ca.mtimes(J, source.G_sym))
    beta = ca.simplify(ca.inv(b))
    return ca.simplify(-ca.mtimes(beta, a)), beta


def compose(first: Feedback, second: Feedback, name: str | None = None) -> Feedback:
    """``second`` after ``first``: Sigma1 -> Sigma2 -> Sigma3 (second.source is first.target)."""
    z = first.target.q
    at = lambda e: ca.substitute(e, z, first.phi)  # noqa: E731
    phi = at(second.phi)
    alpha = first.alpha + ca.mtimes(first.beta, at(second.alpha))
    beta = ca.mtimes(first.beta, at(second.beta))
    inverse = (None if first.inverse is None or second.inverse is None
               else ca.substitute(first.inverse, z, second.inverse))
    chart = ca.vertcat(first.chart, second.chart)
    phi1 = first.functions["phi"]

    def chart_of(q):
        zq = np.array(phi1(q)).ravel()
        return np.concatenate([first.chart_of(q), second.chart_of(zq)])

    return Feedback(name or f"{second.name} o {first.name}", first.source, second.target, phi,
                    alpha, beta, inverse, chart, chart_of, second.domain_z, second.domain)


def identity(model: ControlAffineSystem) -> Feedback:
    """The trivial feedback of a model to itself."""
    return Feedback(f"identity of {model.name}", model, model, model.q, ca.SX.zeros(model.m, 1),
                    ca.SX.eye(model.m), model.q)
