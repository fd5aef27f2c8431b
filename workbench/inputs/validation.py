"""Checks for user input: every message names the key path and what would fix it.

:class:`Schema` is the one place planner settings are declared: it validates a
mapping (unknown keys get a "did you mean"), fills defaults, and prints a
commented YAML template (``nhplan settings NAME``).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

from .errors import ProblemError, key_name, shown_value
from .expressions import evaluate_number


def did_you_mean(word: Any, options: Iterable[str]) -> str:
    """"; did you mean 'x'?" for the closest option (case-insensitive), or ""."""
    options = [str(o) for o in options]
    lowered = {o.lower(): o for o in options}
    hint = difflib.get_close_matches(str(word).lower(), list(lowered), n=1)
    return f"; did you mean {lowered[hint[0]]!r}?" if hint else ""


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def check_keys(data: Any, allowed: Iterable[str], where: str,
               required: Iterable[str] = ()) -> Mapping:
    """``data`` must be a mapping whose keys are among ``allowed`` and include ``required``."""
    if not isinstance(data, Mapping):
        raise ProblemError(f"{where or 'problem'}: expected a mapping of keys, "
                           f"got {type(data).__name__}")
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            name = key_name(key)         # a key that is no identifier is not shown: it may be
            tip = did_you_mean(name, allowed) if name else ""      # a line of another file
            tip = tip or f" (allowed: {', '.join(allowed)})"
            if name is None:
                raise ProblemError(f"{where or 'problem'}: a key that is not one of nhplan's "
                                   f"(not shown: it is no plain name){tip}")
            raise ProblemError(f"{_join(where, name)}: unknown key{tip}")
    for key in required:
        if key not in data:
            raise ProblemError(f"{_join(where, key)}: missing (required)")
    return data


MAX_MAGNITUDE = 1e9
"""The largest magnitude of a number in a task, a model's parameters or planner settings.
A robot's lengths, masses, angles, times and rates are far below it (10^9 m is three times
the distance to the Moon; sin and cos of an angle of 10^16 rad have no correct digit
left), and integrating or optimising from numbers beyond it only spends minutes before
failing."""


def number(value: Any, where: str, limit: float = MAX_MAGNITUDE) -> float:
    """A finite float of magnitude at most ``limit``, from a number or a formula like
    ``pi/8``."""
    try:
        x = evaluate_number(value, where)
    except ProblemError:
        raise
    except ValueError as exc:          # ExpressionError is a ValueError too
        raise ProblemError(str(exc)) from None
    if abs(x) > limit:
        raise ProblemError(f"{where}: {x:.6g} is beyond the magnitude of any quantity of a robot "
                           f"task; numbers are limited to {limit:g} in size (metres, radians, "
                           f"kilograms, seconds: sin and cos of huge angles are noise, and "
                           f"the integrators would spend minutes on them)")
    return x


def positive_number(value: Any, where: str) -> float:
    x = number(value, where)
    if x <= 0:
        raise ProblemError(f"{where}: expected a positive number, got {shown_value(value)}")
    return x


def nonnegative_number(value: Any, where: str) -> float:
    x = number(value, where)
    if x < 0:
        raise ProblemError(f"{where}: expected a number >= 0, got {shown_value(value)}")
    return x


def int_between(lo: int, hi: int, why: str = ""):
    """A checker for whole numbers in [lo, hi]; ``why`` explains the upper bound."""
    def check(value: Any, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ProblemError(f"{where}: expected a whole number from {lo} to {hi}"
                               f"{' (' + why + ')' if why else ''}, got {shown_value(value)}")
        return value
    return check


def boolean(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise ProblemError(f"{where}: expected true or false, got {shown_value(value)}")
    return value


def vector(value: Any, length: int | None, where: str, what: str = "") -> list[float]:
    """A list of finite numbers (formulas allowed), of the given length if not None."""
    if not isinstance(value, (list, tuple)):
        raise ProblemError(f"{where}: expected a list of {length or ''} numbers"
                           f"{' ' + what if what else ''}, got {type(value).__name__}")
    if length is not None and len(value) != length:
        raise ProblemError(f"{where}: expected {length} numbers{' ' + what if what else ''}, "
                           f"got {len(value)}")
    return [number(v, f"{where}[{i}]") for i, v in enumerate(value)]


def matrix(value: Any, rows: int, cols: int | None, where: str) -> list[list[float]]:
    """A list of ``rows`` lists of numbers, all of one length (``cols`` if given)."""
    if not isinstance(value, (list, tuple)) or len(value) != rows:
        raise ProblemError(f"{where}: expected a list of {rows} rows")
    out = [vector(r, cols, f"{where}[{i}]") for i, r in enumerate(value)]
    if len({len(r) for r in out}) > 1:
        raise ProblemError(f"{where}: rows have different lengths")
    return out


def choice(options: Iterable[str]) -> Callable[[Any, str], str]:
    options = list(options)

    def check(value: Any, where: str) -> str:
        if value not in options:
            tip = did_you_mean(value, options)
            raise ProblemError(f"{where}: expected one of {', '.join(options)}, got {shown_value(value)}{tip}")
        return value
    return check


def scalar_mapping(value: Any, where: str) -> dict:
    """A mapping of option names to numbers, strings or booleans (solver pass-through)."""
    if not isinstance(value, Mapping):
        raise ProblemError(f"{where}: expected a mapping of option names to values")
    for k, v in value.items():
        if not isinstance(v, (int, float, str, bool)) or (isinstance(v, float) and
                                                           not math.isfinite(v)):
            raise ProblemError(f"{where}.{k}: expected a number, string or boolean")
    return dict(value)


@dataclass(frozen=True)
class Field:
    """One setting: its checker, default (None: optional and absent) and documentation."""
    name: str
    check: Callable[[Any, str], Any]
    default: Any
    doc: str


class Schema:
    """The settings of one planner (or one section of a problem)."""

    def __init__(self, *fields: Field, moved: Mapping[str, str] | None = None):
        self.fields = {f.name: f for f in fields}
        self.moved = dict(moved or {})

    def validate(self, data: Mapping | None, where: str) -> dict:
        data = {} if data is None else data
        for key, place in self.moved.items():
            if isinstance(data, Mapping) and key in data:
                raise ProblemError(f"{_join(where, key)}: moved to the problem file's "
                                   f"'{place}', where every planner honours it and the "
                                   f"verification checks it")
        check_keys(data, self.fields, where)
        out = {}
        for name, fld in self.fields.items():
            if name in data and data[name] is not None:
                out[name] = fld.check(data[name], _join(where, name))
            else:
                out[name] = fld.default
        return out

    def with_defaults(self, **defaults) -> "Schema":
        """The same settings with other defaults (a variant of a planner)."""
        from dataclasses import replace
        unknown = set(defaults) - set(self.fields)
        if unknown:
            raise KeyError(f"no such settings: {sorted(unknown)}")
        return Schema(*[replace(f, default=defaults.get(f.name, f.default))
                        for f in self.fields.values()], moved=self.moved)

    def template(self) -> str:
        """A YAML template with every setting, its default and its meaning."""
        import yaml
        lines = []
        for fld in self.fields.values():
            lines.append(f"# {fld.doc}")
            dumped = yaml.safe_dump({fld.name: fld.default}, default_flow_style=True,
                                    sort_keys=False).strip()
            lines.append(dumped[1:-1] if dumped.startswith("{") else dumped)
        return "\n".join(lines) + "\n"
