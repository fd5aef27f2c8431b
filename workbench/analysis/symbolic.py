"""CasADi SX -> SymPy, for computer-algebra proofs of identities.

The models are written once, in CasADi, with symbolic parameters; this module walks
an SX expression graph and rebuilds it in SymPy, so a proof is about the very
expressions the planners use.  Numbers become exact rationals where the float is
one (0.5 -> 1/2) and multiples of pi where they are (6.283... -> 2 pi).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Mapping

import casadi as ca
import sympy as sp

_UNARY = {
    ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a ** 2, ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_INV: lambda a: 1 / a, ca.OP_SQRT: sp.sqrt, ca.OP_EXP: sp.exp, ca.OP_LOG: sp.log,
    ca.OP_SIN: sp.sin, ca.OP_COS: sp.cos, ca.OP_TAN: sp.tan, ca.OP_ASIN: sp.asin,
    ca.OP_ACOS: sp.acos, ca.OP_ATAN: sp.atan, ca.OP_SINH: sp.sinh, ca.OP_COSH: sp.cosh,
    ca.OP_TANH: sp.tanh, ca.OP_FABS: sp.Abs, ca.OP_SIGN: sp.sign,
}
_BINARY = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: lambda a, b: a / b,
    ca.OP_POW: lambda a, b: a ** b, ca.OP_CONSTPOW: lambda a, b: a ** b,
    ca.OP_ATAN2: sp.atan2,
}


def exact_number(value: float) -> sp.Expr:
    """The simplest exact number equal to ``value`` in double precision, else a Float."""
    if float(value).is_integer():
        return sp.Integer(int(value))
    guess = sp.nsimplify(value, [sp.pi], tolerance=1e-15, rational=False)
    if float(guess) == value:
        return guess
    return sp.Float(value, 17)


def to_sympy(expr: ca.SX, symbols: Mapping[str, sp.Symbol],
             named: Mapping[str, ca.SX] | None = None) -> sp.Matrix:
    """Rebuild the SX matrix ``expr`` in SymPy; SX symbols are looked up by name.

    ``named`` maps names to SX sub-expressions (e.g. F of (20)) that become the SymPy
    symbols of the same name wherever the expression graph contains them: shorter
    formulas, and a proof for independent D, E, F holds for their actual values too.
    """
    cache: dict[int, sp.Expr] = {}
    for name, node in (named or {}).items():
        cache[node.element_hash()] = symbols[name]

    def walk(e: ca.SX) -> sp.Expr:
        key = e.element_hash()
        if key in cache:
            return cache[key]
        if e.is_symbolic():
            name = e.name()
            if name not in symbols:
                raise KeyError(f"no SymPy symbol for the CasADi symbol {name!r}")
            out = symbols[name]
        elif e.is_constant():
            out = exact_number(float(e))
        else:
            op = e.op()
            if op in _UNARY:
                out = _UNARY[op](walk(e.dep(0)))
            elif op in _BINARY:
                out = _BINARY[op](walk(e.dep(0)), walk(e.dep(1)))
            else:
                raise ValueError(f"CasADi operation {op} has no SymPy counterpart here")
        cache[key] = out
        return out

    rows, cols = expr.shape
    return sp.Matrix([[walk(expr[i, j]) if not expr[i, j].is_zero() else sp.Integer(0)
                       for j in range(cols)] for i in range(rows)])


class OutOfTime(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: float):
    """Interrupt SymPy after ``seconds`` (main thread only; elsewhere no limit)."""
    if seconds <= 0 or threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise OutOfTime

    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def is_zero(expr: sp.Expr, seconds: float = 20.0) -> bool:
    """True if SymPy shows within ``seconds`` that ``expr`` vanishes identically.

    False is not a disproof: the caller falls back to numerical evidence.
    """
    if expr == 0:
        return True
    # cheapest first: rational cancellation, then trigonometric identities, then everything
    steps = (sp.cancel, lambda e: sp.trigsimp(sp.cancel(e)), sp.simplify)
    try:
        with time_limit(seconds):
            for step in steps:
                try:
                    if step(expr) == 0:
                        return True
                except (TypeError, ValueError, NotImplementedError):
                    continue
    except OutOfTime:
        return False
    return False
