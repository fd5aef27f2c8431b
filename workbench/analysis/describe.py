"""``nhplan models NAME``: one model's equations in readable form (the library's listing is
:mod:`workbench.analysis.listing`).

The equations are the model's own CasADi expressions, converted to SymPy
(:mod:`workbench.analysis.symbolic`) with the named coefficients (e.g. D, E, F of (20)) kept
as symbols, simplified where small within a time budget, with common subexpressions named
where large, and printed as q' = f(q) + G(q) u (2), the whole within a bound.
"""

from __future__ import annotations

import math
import re
import time

import sympy as sp

from .equivalence import sympy_symbols
from ..models import ControlAffineSystem
from .symbolic import to_sympy


SIMPLE = 250
"""The most SymPy operations (counted as a tree) of a formula that is simplified (a few
seconds at most at this size); larger ones are printed with their common subexpressions
named (``x0 = ...``) instead: simplifying them takes minutes and can still leave them
megabytes long."""

SECONDS = 3.0
"""The time a description spends simplifying; a formula is never interrupted (no signals
or threads), but none is started after it."""

MAX_LINES, MAX_CHARS = 120, 16000
"""The bound on a description: longer ones are cut, saying so (``nhplan models --all``
prints everything)."""


def _size(expr: sp.Expr) -> int:
    """The operations of ``expr`` written out as a tree, counted on its shared graph (in
    time linear in the graph; the tree can be exponentially larger)."""
    sizes: dict = {}
    stack = [expr]
    while stack:
        e = stack[-1]
        todo = [a for a in e.args if a not in sizes]
        if todo:
            stack += todo
            continue
        sizes[stack.pop()] = 1 + sum(sizes[a] for a in e.args) if e.args else 0
    return sizes[expr]


def _simplified(expr: sp.Expr, collect=(), deadline: float = math.inf) -> sp.Expr:
    """``expr`` simplified if it is small (:data:`SIMPLE`) and the ``deadline`` (of
    ``time.monotonic``) has not passed: ``trigsimp``, or if time is left the shorter of it
    and ``simplify`` then ``trigsimp`` (each finds identities the other misses), its
    numerator grouped by the symbols ``collect``; else as it is."""
    if _size(expr) > SIMPLE or time.monotonic() > deadline:
        return expr
    out = sp.trigsimp(expr)
    if time.monotonic() < deadline:
        out = min((out, sp.trigsimp(sp.simplify(expr))), key=_size)
    if not collect:
        return out
    numerator, denominator = sp.fraction(out)
    return sp.collect(sp.expand(numerator), collect) / denominator


def formulas(names, exprs, collect=(), deadline: float = math.inf) -> list[str]:
    """Lines ``name = formula``: small formulas simplified (until the ``deadline``), large
    ones after the lines ``x0 = ...`` of their common subexpressions (:func:`sympy.cse`),
    so the text grows with the expression graph, not with its tree."""
    exprs = [sp.sympify(e) for e in exprs]
    large = [i for i, e in enumerate(exprs) if _size(e) > SIMPLE]
    shown = {i: _simplified(e, collect, deadline) for i, e in enumerate(exprs) if i not in large}
    lines = []
    if large:
        taken = {str(s) for e in exprs for s in e.free_symbols}
        prefix = next(p for p in ("x", "w", "c_", "_x") if not any(
            re.fullmatch(rf"{re.escape(p)}\d+", t) for t in taken))
        common, reduced = sp.cse([exprs[i] for i in large], sp.numbered_symbols(prefix))
        lines += [f"{s} = {sp.sstr(_simplified(e, (), deadline))}" for s, e in common]
        shown.update({i: _simplified(e, collect, deadline) for i, e in zip(large, reduced)})
    width = max(len(n) for n in names)
    return lines + [f"{n:<{width}} = {sp.sstr(shown[i])}" for i, n in enumerate(names)]


PRINTABLE = 300
"""The most CasADi operations an expression may take to be printed as a formula: converting a
shared expression graph to a SymPy tree can grow it exponentially (a spatial robot's
dynamics take thousands of operations)."""


def _operations(*exprs) -> int:
    import casadi as ca
    free = ca.symvar(ca.vertcat(*[ca.vec(e) for e in exprs]))
    return ca.Function("size", free, [ca.densify(e) for e in exprs]).n_instructions()


def equations(model: ControlAffineSystem, deadline: float = math.inf) -> list[str]:
    """The lines q_i' = f_i + sum_j G_ij u_j, simplified where small, with named common
    subexpressions where large (one line saying how large they are where they are too
    large to convert)."""
    size = _operations(model.f_sym, model.G_sym)
    if size > PRINTABLE:
        return [f"(f and G take {size} operations in CasADi, too many to print as formulas; "
                f"the model is built from {model.source})"]
    symbols = sympy_symbols(model, model.u)
    f = to_sympy(model.f_sym, symbols, model.named)
    G = to_sympy(model.G_sym, symbols, model.named)
    u = [symbols[n] for n in model.control_names]
    rhs = [f[i] + sum(G[i, j] * u[j] for j in range(model.m)) for i in range(model.n)]
    return formulas([n + "'" for n in model.state_names], rhs, u, deadline)


def _bounded(lines: list[str], name: str) -> list[str]:
    """The first lines within :data:`MAX_LINES` and :data:`MAX_CHARS`, and one saying what
    was left out and how to see it."""
    total = 0
    for k, line in enumerate(lines):
        total += len(line) + 1
        if k >= MAX_LINES or total > MAX_CHARS:
            rest = lines[k:]
            return lines[:k] + [f"... {len(rest)} more lines ({sum(map(len, rest))} "
                                f"characters) not shown; nhplan models {name} --all prints "
                                f"them"]
    return lines


def describe(model: ControlAffineSystem, everything: bool = False,
             argument: str | None = None, seconds: float = SECONDS) -> str:
    """Everything a user needs to write a problem for ``model``; at most :data:`MAX_LINES`
    lines unless ``everything`` (``argument``: how ``nhplan models`` names the model).
    Formulas are simplified for ``seconds``, the equations first; the rest is printed as
    it is (with named common subexpressions)."""
    deadline = time.monotonic() + seconds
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
    lines += ["", "  q' = f(q) + G(q) u  (2):"] + [f"    {e}" for e in equations(model, deadline)]
    if model.outputs:
        symbols = sympy_symbols(model)
        small = {k + unit(k): e for k, e in model.outputs.items() if _operations(e) <= PRINTABLE}
        lines += ["", "  outputs:"] + [f"    {e}" for e in formulas(
            list(small), [to_sympy(e, symbols, model.named)[0] for e in small.values()],
            deadline=deadline)] + [
            f"    {k}{unit(k)}: {_operations(e)} operations, too many to print"
            for k, e in model.outputs.items() if k + unit(k) not in small]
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
        uv = to_sympy(fb.alpha + fb.beta @ fb.target.u, symbols, model.named)
        lines += [f"    {e}" for e in formulas(
            [*fb.target.state_names, *model.control_names], [*z, *uv], deadline=deadline)]
    return "\n".join(lines if everything else _bounded(lines, argument or model.name))
