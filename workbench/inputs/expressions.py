"""Safe parsing of numbers and formulas written in problem files.

``"pi/8"``, ``"-pi/10"``, ``"2*sin(theta2)"``: a formula is parsed with :mod:`ast`
and walked node by node; only numbers, the names given, the constants ``pi``
and ``e``, the operators ``+ - * / ** ^`` and a fixed table of functions are
accepted.  Nothing is ever passed to ``eval``.  The same walker builds floats
(``evaluate_number``) or CasADi/SymPy expressions (``evaluate``, with the
symbol table and function table of the caller).
"""

from __future__ import annotations

import ast
import difflib
import math
import operator
import unicodedata
from typing import Any, Callable, Mapping

from .errors import ExpressionError, shown_value

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: lambda a, b: _power(a, b),
}


def _power(base: Any, exponent: Any) -> Any:
    # Integer powers like 10**10**10 would run for ever: numbers are raised as floats.
    if isinstance(base, (int, float)) and isinstance(exponent, (int, float)):
        return math.pow(float(base), float(exponent))
    return base ** exponent
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}

MATH_FUNCTIONS: dict[str, Callable[..., Any]] = {
    name: getattr(math, name)
    for name in ("sin", "cos", "tan", "asin", "acos", "atan", "atan2",
                 "sinh", "cosh", "tanh", "exp", "log", "sqrt")
}
MATH_CONSTANTS = {"pi": math.pi, "e": math.e}
MAX_LENGTH = 2000
"""The longest formula accepted (a problem file's formulas are a line each)."""


def evaluate(text: str, names: Mapping[str, Any] | None = None,
             functions: Mapping[str, Callable[..., Any]] | None = None,
             where: str = "expression") -> Any:
    """Evaluate the formula ``text`` with the given symbol and function tables.

    Parameters
    ----------
    text : str
        The formula, e.g. ``"alpha/p"``.
    names : mapping, optional
        Values of the free names (numbers, CasADi or SymPy symbols).  ``pi`` and
        ``e`` are always known unless ``names`` overrides them.
    functions : mapping, optional
        Callables allowed in calls; defaults to :data:`MATH_FUNCTIONS`.
    where : str
        Key path used in error messages.
    """
    table = dict(MATH_CONSTANTS)
    table.update(names or {})
    funcs = MATH_FUNCTIONS if functions is None else functions
    if len(str(text)) > MAX_LENGTH:
        raise ExpressionError(f"{where}: a formula of {len(str(text))} characters; formulas "
                              f"are limited to {MAX_LENGTH}")
    if not unicodedata.is_normalized("NFKC", str(text)):
        raise ExpressionError(f"{where}: the formula has characters that Python's parser reads "
                              f"as others (a fullwidth 'ｘ' as 'x', '²' as '2': Unicode NFKC); "
                              f"write names and digits in their plain form")
    try:
        # "^" means a power, as in the paper; replacing it keeps the precedence of "**".
        tree = ast.parse(str(text).strip().replace("^", "**"), mode="eval")
    except (SyntaxError, RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"{where}: cannot parse {shown_value(text)} as a formula") from None

    def walk(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.Name):
            if node.id in table:
                return table[node.id]
            known = ", ".join(sorted(table)) or "none"
            hint = difflib.get_close_matches(node.id, list(table), n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ExpressionError(f"{where}: unknown name {shown_value(node.id)} in {shown_value(str(text))} "
                                  f"(known: {known}){tip}")
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](walk(node.operand))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            if node.func.id not in funcs:
                known = ", ".join(sorted(funcs))
                raise ExpressionError(
                    f"{where}: unknown function {shown_value(node.func.id)} in {shown_value(text)} (known: {known})")
            return funcs[node.func.id](*[walk(a) for a in node.args])
        raise ExpressionError(f"{where}: {shown_value(text)} is not an arithmetic formula "
                              f"(only numbers, names, + - * / ** and functions are allowed)")

    try:
        return walk(tree)
    except RecursionError:
        raise ExpressionError(f"{where}: the formula nests too deeply") from None
    except ZeroDivisionError:
        raise ExpressionError(f"{where}: division by zero in {shown_value(text)}") from None
    except (OverflowError, ValueError, TypeError) as exc:
        if isinstance(exc, ExpressionError):
            raise
        raise ExpressionError(f"{where}: cannot evaluate {shown_value(text)}: {exc}") from None


def evaluate_number(value: Any, where: str) -> float:
    """Turn a YAML scalar (number or formula string) into a finite float."""
    if isinstance(value, bool):
        raise ExpressionError(f"{where}: expected a number, got {shown_value(value)}")
    if isinstance(value, (int, float)):
        try:
            result = float(value)
        except OverflowError:             # a YAML integer of hundreds of digits
            raise ExpressionError(f"{where}: the number {str(value)[:20]}... is too large") from None
    elif isinstance(value, str):
        result = evaluate(value, where=where)
        if not isinstance(result, (int, float)):
            raise ExpressionError(f"{where}: {shown_value(value)} is not a number")
        try:
            result = float(result)
        except OverflowError:
            raise ExpressionError(f"{where}: {shown_value(value[:20])}... is too large a number") from None
    else:
        raise ExpressionError(f"{where}: expected a number or a formula like 'pi/8', "
                              f"got {type(value).__name__}")
    if not math.isfinite(result):
        raise ExpressionError(f"{where}: expected a finite number, got {shown_value(value)}")
    return result
