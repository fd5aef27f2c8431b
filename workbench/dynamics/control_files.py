"""Controls described in problem files, and the default initial control.

Forms of a control description (``initial_control`` in a problem file, an LJI setting):
``{constant: [..m..]}``, ``{fourier: {constant, cosines, sines}}`` and
``{result: path/to/result.json}`` (a previous plan, a warm start).

Without a description the initial control u0 is :func:`default_initial_control`: the
control that follows the straight line from q0 to qd as closely as the constraints
allow, made regular by a small sinusoid where it is singular.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import controls
from ..inputs.errors import ProblemError
from ..inputs.reading import read_json
from ..inputs.validation import MAX_MAGNITUDE, check_keys, matrix, vector

DEFAULT_SEGMENTS = 40
MAX_SEGMENTS = 100_000
"""The most segments of a stored control (a warm start)."""
MAX_HARMONICS = 1000
"""The most harmonics of a ``fourier`` control."""


def from_description(data: Any, m: int, T: float, base_dir: Path,
                    where: str = "initial_control") -> controls.Control:
    """The initial control u0 from its description.

    Forms: ``{constant: [..m..]}``; ``{fourier: {constant: [..], cosines: [[..K..]*m],
    sines: [[..]*m]}}`` (u_i = a0_i + sum_k a_ik cos(2 pi k t/T) + b_ik sin(2 pi k t/T));
    ``{result: path/to/result.json}`` (a previous plan, warm start).
    """
    if data is None:
        raise ProblemError(f"{where}: missing; give e.g. {{constant: [{', '.join(['0.01'] * m)}]}}")
    check_keys(data, ("constant", "fourier", "result"), where)
    if len(data) != 1:
        raise ProblemError(f"{where}: give exactly one of constant, fourier, result")
    kind, spec = next(iter(data.items()))
    if kind == "constant":
        return controls.fourier(T, vector(spec, m, f"{where}.constant", "(one per control)"))
    if kind == "fourier":
        check_keys(spec, ("constant", "cosines", "sines"), f"{where}.fourier", required=("constant",))
        a0 = vector(spec["constant"], m, f"{where}.fourier.constant", "(one per control)")
        for key in ("cosines", "sines"):
            rows = spec.get(key)
            if isinstance(rows, list) and any(isinstance(r, list) and len(r) > MAX_HARMONICS
                                              for r in rows):
                raise ProblemError(f"{where}.fourier.{key}: more than {MAX_HARMONICS} "
                                   f"harmonics; no planner's grid resolves them")
        cos = matrix(spec["cosines"], m, None, f"{where}.fourier.cosines") if "cosines" in spec else None
        sin = matrix(spec["sines"], m, None, f"{where}.fourier.sines") if "sines" in spec else None
        return controls.fourier(T, a0, cos, sin)
    return from_result(spec, m, T, base_dir, f"{where}.result")


def from_dict_checked(data: Any, m: int, T: float, where: str) -> controls.Control:
    """A control as stored in a result file, checked against the problem's m and T."""
    try:
        control = controls.from_dict(data)
    except (ValueError, KeyError, TypeError, AttributeError, OverflowError) as exc:
        raise ProblemError(f"{where} holds no readable control ({str(exc)[:120]})") from None
    except RecursionError:
        raise ProblemError(f"{where} holds no readable control (it nests too deeply)") from None
    values = np.asarray(control.params, float)
    if values.size and np.max(np.abs(values)) > MAX_MAGNITUDE:
        raise ProblemError(f"{where}: the control reaches {np.max(np.abs(values)):.3g}; "
                           f"controls are limited to {MAX_MAGNITUDE:g} in size (no robot "
                           f"moves at such rates)")
    if control.breakpoints.size > MAX_SEGMENTS + 1:
        raise ProblemError(f"{where}: the control has {control.breakpoints.size - 1} "
                           f"segments; at most {MAX_SEGMENTS} are read")
    if control.m != m or abs(control.T - T) > 1e-12 * max(1.0, T):
        raise ProblemError(f"{where}: the control has {control.m} inputs on [0, "
                           f"{control.T:g}], the problem needs {m} on [0, {T:g}]")
    return control


def from_result(spec: Any, m: int, T: float, base_dir: Path, where: str) -> controls.Control:
    """The control of a result.json written by ``nhplan solve --out``, or of run ID of a
    sweep's run database, ``runs.sqlite#ID``."""
    if not isinstance(spec, str):
        raise ProblemError(f"{where}: expected the path of a result.json or runs.sqlite#ID")
    from ..storage.run_database import read_control, split_run_reference   # sqlite3 on use
    reference = split_run_reference(spec, where)
    if reference is not None:
        name, run = reference
        path = Path(name) if Path(name).is_absolute() else base_dir / name
        return from_dict_checked(read_control(path, run, where), m, T,
                                 f"{where}: {path}#{run}")
    path = Path(spec) if Path(spec).is_absolute() else base_dir / spec
    data = read_json(path, where)
    if not isinstance(data, dict) or "control" not in data:
        raise ProblemError(f"{where}: {path} holds no control (not a result file of nhplan)")
    return from_dict_checked(data["control"], m, T, f"{where}: {path}")


def default_initial_control(model, q0, qd, T: float, rank_tolerance: float = 1e-8):
    """A mild, regular u0 for the task q0 -> qd in time T.

    On each of 40 intervals, u is the least-squares solution of
    G(q) u = (qd - q0)/T - f(q) at the interval's midpoint on the straight line
    q(t) = q0 + (t/T)(qd - q0): the velocity of the straight line, projected onto what
    the constraints allow (for the SRC: the constant joint velocities of the straight
    joint motion).  If the Gram matrix (12) of that control is singular (a driftless
    system asked to move sideways gets u = 0), a sinusoid of amplitude
    max(|qd - q0|/T, 0.05) is added to every input, with harmonic i for input i.
    """
    from .jacobian import gram_verdict
    q0, qd = np.asarray(q0, float), np.asarray(qd, float)
    grid = np.linspace(0.0, T, DEFAULT_SEGMENTS + 1)
    mid = 0.5 * (grid[:-1] + grid[1:])
    velocity = (qd - q0) / T
    f, G = (np.array(a, float) for a in model.fields(q0))
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(G))):
        raise ProblemError(f"model: its dynamics f(q), G(q) are not a number at the start "
                           f"(a division by zero in the model's formulas, such as "
                           f"1/(x - x)?); fix the model or move the start")
    values = []
    for t in mid:
        f, G = (np.array(a, float) for a in model.fields(q0 + t / T * (qd - q0)))
        u = np.zeros(model.m)
        if np.all(np.isfinite(f)) and np.all(np.isfinite(G)):
            try:
                u, *_ = np.linalg.lstsq(G, velocity - f.ravel(), rcond=None)
            except np.linalg.LinAlgError:      # SVD did not converge: keep u = 0 there
                u = np.zeros(model.m)
        values.append(u if np.all(np.isfinite(u)) else np.zeros(model.m))
    values = np.array(values)
    u0 = controls.piecewise_constant(grid, values)
    try:
        if gram_verdict(model, u0, q0, rank_tolerance).regular:
            return u0
    except (RuntimeError, ArithmeticError, np.linalg.LinAlgError):   # CVODES or the SVD gives up:
        return u0                 # the planners will say what goes wrong from there
    amplitude = max(float(np.linalg.norm(velocity)), 0.05)
    wiggle = np.column_stack([amplitude * np.sin(2 * np.pi * (i + 1) * mid / T)
                              for i in range(model.m)])
    return controls.piecewise_constant(grid, values + wiggle)
