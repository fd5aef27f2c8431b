"""Feedback transformations between control-affine systems (eqs. (3), (13)-(14)).

A :class:`Feedback` from Sigma (the *source*, state q, input u) to Sigma~ (the
*target*, state z, input v) is a change of coordinates z = phi(q) and an input
transformation u = alpha(q) + beta(q) v such that (14) holds:

    dphi/dq (f + G alpha) = f~(phi(q)),     dphi/dq G beta = G~(phi(q)).

It is valid on a domain: ``domain_q(q) != 0`` (or ``> 0``) in source coordinates, the
form proofs use, and ``domain_z(z, c) > 0`` in target coordinates, the form planners
check along a path (for (27): sin^2 theta2 = 1 - (z2 / 2F)^2 > 0).  Where phi is not
globally invertible its inverse is given per *chart*: the chart parameters
c = ``chart_q(q)`` of a point (e.g. the sign of sin theta2 and the period of theta2)
select the branch ``inverse(z, c)``.  Everything is a CasADi expression, so a feedback
declared in a model file and one built in Python are the same kind of object.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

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
    chart_q : casadi.SX, shape (c, 1)     the chart parameters of a point, in source.q
    domain_z : casadi.SX, scalar          > 0 exactly on the domain, in target.q and chart
    domain : str                          the domain in words, e.g. "sin(theta2) != 0"
    domain_q : casadi.SX, scalar          the domain condition in source.q (None: everywhere)
    domain_kind : str                     ``nonzero`` (domain_q != 0) or ``positive`` (> 0)
    """
    name: str
    source: ControlAffineSystem
    target: ControlAffineSystem
    phi: ca.SX
    alpha: ca.SX
    beta: ca.SX
    inverse: ca.SX | None
    chart: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    chart_q: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    domain_z: ca.SX = field(default_factory=lambda: ca.SX(1))
    domain: str = "everywhere"
    domain_q: ca.SX | None = None
    domain_kind: str = "nonzero"

    def numeric(self, expr: ca.SX) -> ca.SX:
        """``expr`` with the source model's parameter values substituted."""
        return self.source.substitute_parameters(expr)

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """Compiled maps: phi(q), inverse(z, c), alpha(q), beta(q), chart(q), domain(z, c)."""
        q, z, c = self.source.q, self.target.q, self.chart
        out = {
            "phi": ca.Function("phi", [q], [self.numeric(self.phi)]),
            "alpha": ca.Function("alpha", [q], [self.numeric(self.alpha)]),
            "beta": ca.Function("beta", [q], [self.numeric(self.beta)]),
            "chart": ca.Function("chart", [q], [self.numeric(self.chart_q)]),
            "domain": ca.Function("domain", [z, c], [self.numeric(self.domain_z)]),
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

    def chart_of(self, q) -> np.ndarray:
        """The chart parameters of the source point ``q``, shape (c,)."""
        return np.array(self.functions["chart"](q)).ravel()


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
    chart_q = ca.vertcat(first.chart_q, at(second.chart_q))
    domain_q = None if second.domain_q is None else at(second.domain_q)
    return Feedback(name or f"{second.name} o {first.name}", first.source, second.target, phi,
                    alpha, beta, inverse, chart, chart_q, second.domain_z, second.domain,
                    domain_q, second.domain_kind)


def identity(model: ControlAffineSystem) -> Feedback:
    """The trivial feedback of a model to itself."""
    return Feedback(f"identity of {model.name}", model, model, model.q, ca.SX.zeros(model.m, 1),
                    ca.SX.eye(model.m), model.q)
