"""Feedbacks declared in a model file (``feedbacks:``), read into :class:`Feedback` objects.

A declaration gives z = phi(q) (``coordinates``), u = alpha(q) + beta(q) v (``inputs`` as
formulas, or ``induced`` to derive them from phi), the ``domain`` where it holds, and for
planners an ``inverse`` q(z, c) with the ``charts`` c(q) that select its branch; the inverse
is checked at random points of the domain when the file is read.  Whether (14) holds is
what ``nhplan check`` decides.
"""

from __future__ import annotations

from typing import Any, Mapping

import casadi as ca
import numpy as np

from ..inputs.errors import ProblemError
from ..inputs.expressions import evaluate
from ..inputs.validation import check_keys
from .base import ControlAffineSystem, symbols
from .feedback import Feedback, induced_inputs
from .formulas import CASADI_FUNCTIONS, Scope, as_sx
from .probes import probe_points

ALLCLOSE_RTOL = 1e-5
"""The relative part of the inverse's test, np.allclose's default (its absolute part: 1e-8
of the point's size)."""
FEEDBACK_KEYS = ("description", "coordinates", "inputs", "domain", "inverse", "charts", "expect")


def declared_feedback(spec: Any, model: ControlAffineSystem, target: ControlAffineSystem,
              scope: Scope, at: str) -> Feedback:
    """A declared feedback z = phi(q), u = alpha + beta v to ``target`` ((3), (14))."""
    where = scope.where
    check_keys(spec, FEEDBACK_KEYS, f"{where}: {at}", required=("coordinates", "inputs"))
    coords = check_keys(spec["coordinates"], target.state_names, f"{where}: {at}.coordinates",
                        required=target.state_names)
    phi = ca.vertcat(*[scope.formula(coords[z], f"{at}.coordinates.{z}")
                       for z in target.state_names])
    if spec["inputs"] == "induced":
        alpha, beta = induced_inputs(model, target, phi)
    else:
        v = {n: target.u[i] for i, n in enumerate(target.control_names)}
        clash = set(v) & set(scope.table)
        if clash:
            raise ProblemError(f"{where}: {at}.inputs: the input {sorted(clash)[0]!r} of "
                               f"{target.name} is also a name of this model")
        inputs = check_keys(spec["inputs"], model.control_names, f"{where}: {at}.inputs",
                            required=model.control_names)
        u_of_v = ca.vertcat(*[scope.formula(inputs[c], f"{at}.inputs.{c}", v)
                              for c in model.control_names])
        beta = ca.jacobian(u_of_v, target.u)
        if ca.depends_on(beta, target.u):
            raise ProblemError(f"{where}: {at}.inputs: u must be affine in the inputs of "
                               f"{target.name} ({', '.join(target.control_names)})")
        alpha = ca.substitute(u_of_v, target.u, ca.DM.zeros(target.m))
    domain = spec.get("domain") or {}
    check_keys(domain, ("nonzero", "positive"), f"{where}: {at}.domain")
    if len(domain) > 1:
        raise ProblemError(f"{where}: {at}.domain: give one of nonzero, positive")
    kind, text = next(iter(domain.items())) if domain else ("nonzero", None)
    domain_q = None if text is None else scope.formula(text, f"{at}.domain.{kind}")
    domain_text = "everywhere" if text is None else (f"{text} != 0" if kind == "nonzero"
                                                       else f"{text} > 0")
    charts = spec.get("charts") or {}
    if not isinstance(charts, Mapping):
        raise ProblemError(f"{where}: {at}.charts: expected a mapping name -> formula of the "
                           f"states")
    chart = symbols([str(c) for c in charts])
    chart_q = ca.vertcat(*[scope.formula(f, f"{at}.charts.{c}") for c, f in charts.items()]) \
        if charts else ca.SX(0, 1)
    inverse = None
    if "inverse" in spec:
        inverse = _inverse(spec["inverse"], model, target, chart, scope, at)
    if inverse is None or domain_q is None:
        domain_z = ca.SX(1)
    else:
        back = ca.substitute(domain_q, model.q, inverse)
        domain_z = back ** 2 if kind == "nonzero" else back
    fb = Feedback(f"{model.name} -> {target.name}", model, target, phi, alpha, beta, inverse,
                  chart, chart_q, domain_z, domain_text, domain_q, kind)
    if inverse is not None:
        _check_inverse(fb, f"{where}: {at}.inverse")
    return fb


def _inverse(value, model, target, chart, scope: Scope, at) -> ca.SX:
    """q as formulas of z and the chart parameters; an entry may use the ones before it."""
    where = scope.where
    check_keys(value, model.state_names, f"{where}: {at}.inverse", required=model.state_names)
    names = {n: target.q[i] for i, n in enumerate(target.state_names)}
    names.update({chart[i].name(): chart[i] for i in range(chart.numel())})
    names.update({k: v for k, v in scope.table.items() if scope.kind[k] in ("parameter",)})
    names.update({k: v for k, v in scope.table.items()
                  if scope.kind[k] == "named expression" and not ca.depends_on(v, model.q)})
    solved = {}
    for state, text in value.items():
        inner = dict(names)
        inner.update(solved)
        try:
            expr = evaluate(str(text), inner, CASADI_FUNCTIONS, f"{where}: {at}.inverse.{state}")
        except ValueError as exc:
            raise ProblemError(str(exc)) from None
        solved[state] = as_sx(expr, f"{where}: {at}.inverse.{state}")
    return ca.vertcat(*[solved[n] for n in model.state_names])


def _check_inverse(fb: Feedback, at: str) -> None:
    """inverse(phi(q), chart(q)) = q at 20 random points of the domain (of 200 drawn, the
    first 20 not within 1e-2 of its boundary)."""
    f = fb.functions
    q = probe_points(4, 200, fb.source.n, -2.5, 2.5)
    if fb.domain_q is not None:
        dom = ca.Function("d", [fb.source.q], [fb.numeric(fb.domain_q)])
        q = q[:, ~(np.abs(np.array(dom(q))).ravel() < 1e-2)]    # NaN: tried
    q = q[:, :20]
    if not q.shape[1]:
        return
    back = np.array(f["inverse"](f["phi"](q), f["chart"](q)))
    atol = 1e-8 * np.maximum(1.0, np.abs(q).max(axis=0))
    wrong = ~np.all(np.abs(back - q) <= atol + ALLCLOSE_RTOL * np.abs(q), axis=0)
    if wrong.any():
        k = int(np.argmax(wrong))
        raise ProblemError(f"{at}: does not invert the coordinates: at q = "
                           f"{np.round(q[:, k], 4).tolist()} it gives "
                           f"{np.round(back[:, k], 4).tolist()}; check the formulas and the "
                           f"charts")
