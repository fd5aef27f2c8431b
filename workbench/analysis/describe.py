"""``nhplan models``: the model library, and one model's equations in readable form.

The equations are the model's own CasADi expressions, converted to SymPy
(:mod:`workbench.analysis.symbolic`) with the named coefficients (e.g. D, E, F of (20)) kept
as symbols, lightly simplified under a time limit, and printed as q' = f(q) + G(q) u (2).
"""

from __future__ import annotations

import sympy as sp

from .equivalence import sympy_symbols
from ..models import ControlAffineSystem, build_model, library
from .symbolic import OutOfTime, time_limit, to_sympy


def listing() -> str:
    """One block per library model: name, description, states, controls, parameters."""
    lines = []
    for name in library():
        m = build_model(name)
        params = ", ".join(f"{k} = {v:g}" for k, v in m.parameter_values.items()) or "none"
        lines += [f"{name}: {m.description}",
                  f"    states ({m.n}): {', '.join(m.state_names)}",
                  f"    controls ({m.m}): {', '.join(m.control_names)}",
                  f"    parameters: {params}"]
    return "\n".join(lines)


def _readable(expr: sp.Expr, seconds: float) -> sp.Expr:
    try:
        with time_limit(seconds):
            return sp.simplify(expr)
    except OutOfTime:
        return expr


PRINTABLE = 300
"""The most CasADi operations an expression may take to be printed as a formula: converting a
shared expression graph to a SymPy tree can grow it exponentially (a spatial robot's
dynamics take thousands of operations)."""


def _operations(*exprs) -> int:
    import casadi as ca
    free = ca.symvar(ca.vertcat(*[ca.vec(e) for e in exprs]))
    return ca.Function("size", free, [ca.densify(e) for e in exprs]).n_instructions()


def equations(model: ControlAffineSystem, seconds: float = 5.0) -> list[str]:
    """The lines q_i' = f_i + sum_j G_ij u_j, simplified where SymPy manages in time (one
    line saying how large they are where they are too large to print)."""
    size = _operations(model.f_sym, model.G_sym)
    if size > PRINTABLE:
        return [f"(f and G take {size} operations in CasADi, too many to print as formulas; "
                f"the model is built from {model.source})"]
    symbols = sympy_symbols(model, model.u)
    f = to_sympy(model.f_sym, symbols, model.named)
    G = to_sympy(model.G_sym, symbols, model.named)
    u = [symbols[n] for n in model.control_names]
    width = max(len(n) for n in model.state_names)
    lines = []
    for i, name in enumerate(model.state_names):
        rhs = _readable(f[i] + sum(G[i, j] * u[j] for j in range(model.m)), seconds)
        lines.append(f"{name + chr(39):<{width + 1}} = {sp.sstr(sp.collect(sp.expand(rhs), u) if rhs.is_Add else rhs)}")
    return lines


def describe(model: ControlAffineSystem) -> str:
    """Everything a user needs to write a problem for ``model``."""
    unit = lambda n: f" [{model.unit(n)}]" if model.unit(n) else ""  # noqa: E731
    lines = [f"{model.name}: {model.description}", f"  defined in {model.source}", "",
             "  states:   " + ", ".join(n + unit(n) for n in model.state_names),
             "  controls: " + ", ".join(n + unit(n) for n in model.control_names)]
    if model.parameter_values:
        lines.append("  parameters: " + ", ".join(
            f"{k} = {v:g}" + (f" ({model.signs[k]})" if k in model.signs else "")
            for k, v in model.parameter_values.items()))
    if model.named:
        symbols = sympy_symbols(model)
        lines.append("  named coefficients: " + "; ".join(
            f"{k} = {sp.sstr(to_sympy(e, symbols)[0])}" for k, e in model.named.items()))
    lines += ["", "  q' = f(q) + G(q) u  (2):"] + [f"    {e}" for e in equations(model)]
    if model.outputs:
        symbols = sympy_symbols(model)
        lines += ["", "  outputs:"] + [
            f"    {k}{unit(k)} = {sp.sstr(to_sympy(e, symbols, model.named)[0])}"
            if _operations(e) <= PRINTABLE else
            f"    {k}{unit(k)}: {_operations(e)} operations, too many to print"
            for k, e in model.outputs.items()]
    if model.roles:
        lines.append("  roles: " + ", ".join(
            f"{k} = {'(' + ', '.join(v) + ')' if isinstance(v, tuple) else v}"
            for k, v in model.roles.items()))
    if model.drawing:
        lines.append(f"  drawing: {', '.join(model.drawing)}")
    for target, fb in model.feedbacks.items():
        lines += ["", f"  feedback to {target} (valid where {fb.domain}; "
                  f"check it with: nhplan check {model.source}):"]
        symbols = sympy_symbols(model, fb.target.u)
        z = to_sympy(fb.phi, symbols, model.named)
        lines += [f"    {n} = {sp.sstr(z[i])}" for i, n in enumerate(fb.target.state_names)]
        uv = to_sympy(fb.alpha + fb.beta @ fb.target.u, symbols, model.named)
        lines += [f"    {n} = {sp.sstr(_readable(uv[i], 2.0))}"
                  for i, n in enumerate(model.control_names)]
    return "\n".join(lines)
