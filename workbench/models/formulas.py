"""Formulas of a model file: the functions they may call and the names they may use.

A :class:`Scope` collects the names one model file defines (parameters, states, their
velocities, named expressions, outputs) and evaluates formulas against them through the
safe parser of :mod:`workbench.inputs.expressions` (never ``eval``), as CasADi expressions.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import casadi as ca

from ..inputs.errors import ProblemError
from ..inputs.expressions import MATH_CONSTANTS, evaluate

CASADI_FUNCTIONS: dict[str, Callable] = {
    **{name: getattr(ca, name) for name in ("sin", "cos", "tan", "asin", "acos", "atan",
                                             "atan2", "sinh", "cosh", "tanh", "exp", "log",
                                             "sqrt", "sign", "floor")},
    "abs": ca.fabs,
}
"""Functions a model formula may call."""

RESERVED = set(MATH_CONSTANTS) | set(CASADI_FUNCTIONS) | {"rate"}
"""``rate(x)``: the time derivative of x along the motion, (dx/dq) q' (see :meth:`Scope.motion`)."""


def as_sx(value: Any, where: str) -> ca.SX:
    """A formula's value as SX: a number that is no float (an integer of hundreds of
    digits) is an error naming ``where``, not a CasADi overload failure."""
    if isinstance(value, ca.SX):
        return value
    try:
        return ca.SX(float(value))
    except (OverflowError, TypeError, ValueError):
        raise ProblemError(f"{where}: the formula's value {str(value)[:20]}... is not a "
                           f"finite number") from None


class Scope:
    """The names formulas of one model file may use, and the file name for messages."""

    def __init__(self, where: str):
        self.where = where
        self.table: dict[str, ca.SX] = {}
        self.kind: dict[str, str] = {}
        self.functions: dict[str, Callable] = dict(CASADI_FUNCTIONS)

    def motion(self, q: ca.SX, dq: ca.SX) -> None:
        """Make ``rate(x)`` = (dx/dq) q' available: velocities of points and angles written
        as the rates of their positions (the chain rule, done by CasADi)."""
        self.functions["rate"] = lambda x: ca.jtimes(ca.SX(x), q, dq)

    def add(self, name: str, value: ca.SX, kind: str, at: str) -> None:
        if not isinstance(name, str) or not name.isidentifier():
            raise ProblemError(f"{self.where}: {at}: {name!r} is not a valid name (letters, "
                               f"digits and _; not starting with a digit)")
        if name in RESERVED:
            raise ProblemError(f"{self.where}: {at}: {name!r} is reserved for a constant or "
                               f"function; choose another name")
        if name in self.table:
            raise ProblemError(f"{self.where}: {at}: {name!r} is already a {self.kind[name]}")
        self.table[name] = value
        self.kind[name] = kind

    def formula(self, text: Any, at: str, extra: Mapping[str, ca.SX] | None = None) -> ca.SX:
        if isinstance(text, bool) or not isinstance(text, (str, int, float)):
            raise ProblemError(f"{self.where}: {at}: expected a formula, got "
                               f"{type(text).__name__}")
        names = dict(self.table)
        names.update(extra or {})
        try:
            value = evaluate(str(text), names, self.functions, f"{self.where}: {at}")
        except (TypeError, RuntimeError) as exc:       # e.g. a function called with 3 arguments
            raise ProblemError(f"{self.where}: {at}: cannot evaluate {text!r}: "
                               f"{str(exc).splitlines()[0][:120]}") from None
        except ValueError as exc:
            raise ProblemError(str(exc)) from None
        return as_sx(value, f"{self.where}: {at}")

    def formulas(self, items: Any, length: int, at: str, what: str) -> list[ca.SX]:
        if not isinstance(items, list) or len(items) != length:
            raise ProblemError(f"{self.where}: {at}: expected a list of {length} formulas "
                               f"({what})")
        return [self.formula(x, f"{at}[{i}]") for i, x in enumerate(items)]
