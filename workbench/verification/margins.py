"""Constraint margins of a re-simulated motion, found wherever they are.

The re-simulation (:mod:`workbench.dynamics.simulate`) gives the state at S + 1 evenly spaced
points of every control segment.  On each segment every constraint g(q(t), u(t)) >= 0 of
the task is sampled there with that segment's control, so the left limit of a control at the
end of its segment counts as well as the right limit at its start.  Then every sampled local
minimum that could hide a violation between its neighbours (g_k - max |g_k - g_k+-1| <=
tolerance), and the lowest sample of each constraint, is minimised over its bracket
[t_k-1, t_k+1] by golden-section search, the state at each trial time integrated by CVODES
from the sample before it.  The points where a planner enforced its constraints (nodes,
RK4 sub-steps, collocation points) play no part: a margin is the minimum of g over the
whole motion to the search's precision, with the time where it is attained.

A scene's clearances are checked in their exact form (the distance between the body's and
the obstacle's true shapes, :func:`workbench.problem.geometry.exact_clearance`), not the
conservative smooth one planners enforce.

A constraint that evaluates to NaN anywhere (a formula that overflows, a state outside the
model's domain) has margin NaN and the time of the first NaN; :func:`violations` counts it
as violated, and says so.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics.controls import Control
from ..dynamics.simulate import DEFAULT_TOLERANCE, state_at

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
SEARCH_STEPS = 24
"""Golden-section steps per bracket: it shrinks by 0.618^24 ~ 1e-5; near its minimum g is flat,
so its value is found to the order of the square of that."""
MAX_CANDIDATES = 12
"""Brackets searched per constraint (the most suspicious first)."""

_FUNCTIONS: dict = {}


def _constraint_function(constraints, model) -> tuple[ca.Function, list[bool]]:
    """(q, u) -> g, and which rows depend on the state (those need integration)."""
    key = (id(constraints), id(model))
    if key not in _FUNCTIONS:
        if len(_FUNCTIONS) > 64:
            _FUNCTIONS.clear()
        g = constraints.g(model, model.q, model.u, exact=True)    # a scene's true geometry
        fn = ca.Function("g", [model.q, model.u], [g])
        on_q = [bool(ca.depends_on(g[i], model.q)) for i in range(g.numel())]
        _FUNCTIONS[key] = (fn, on_q, constraints, model)      # keyed objects kept alive
    return _FUNCTIONS[key][:2]


def constraint_margins(constraints, model, control: Control, t: np.ndarray, q: np.ndarray,
                       samples: int, tolerance: float) -> list[dict]:
    """Per constraint: the smallest g over the motion and when (negative: violated).

    Parameters
    ----------
    constraints : Constraints
    model : ControlAffineSystem
    control : Control
    t : ndarray, shape (S * segments + 1,)
    q : ndarray, shape (S * segments + 1, n)
        The re-simulated states, ``samples`` = S points per control segment after its start.
    tolerance : float
        The task's constraint tolerance (which sampled minima are worth a search).

    Returns
    -------
    list of dict
        ``constraint`` (name), ``margin`` (min g, NaN if g is NaN somewhere), ``time``.
    """
    if not constraints:
        return []
    fn, on_q = _constraint_function(constraints, model)
    S, J, n = samples, control.segments, model.n
    idx = np.arange(J)[:, None] * S + np.arange(S + 1)[None, :]            # (J, S + 1)
    tt, qq = t[idx], q[idx]
    points = J * (S + 1)
    params = np.repeat(control.params, S + 1, axis=0)
    uu = np.array(control.function.map(points)(tt.reshape(1, -1), params.T))
    with np.errstate(all="ignore"):
        G = np.array(fn.map(points)(qq.reshape(-1, n).T, uu)).reshape(-1, J, S + 1)
    out = []
    for i, name in enumerate(constraints.names()):
        Gi = G[i]
        bad = ~np.isfinite(Gi)
        if bad.any():
            first = np.unravel_index(np.argmax(bad), Gi.shape)
            out.append({"constraint": name, "margin": float("nan"), "time": float(tt[first]),
                        "note": "not a number: the constraint cannot be evaluated there"})
            continue
        best_j, best_s = np.unravel_index(np.argmin(Gi), Gi.shape)
        best = (float(Gi[best_j, best_s]), float(tt[best_j, best_s]))
        for j, s in _candidates(Gi, tolerance, (best_j, best_s)):
            lo, hi = max(s - 1, 0), min(s + 1, S)
            found = _search(lambda time: _g_at(fn, i, on_q[i], model, control, j,
                                               tt[j, lo], qq[j, lo], time),
                            tt[j, lo], tt[j, hi])
            if found[0] < best[0]:
                best = found
        if best[0] == -np.inf:
            out.append({"constraint": name, "margin": float("nan"), "time": best[1],
                        "note": "not a number: the constraint cannot be evaluated there"})
            continue
        out.append({"constraint": name, "margin": best[0], "time": best[1]})
    return out


def _candidates(Gi: np.ndarray, tolerance: float, lowest) -> list[tuple[int, int]]:
    """Sampled local minima (per segment) whose neighbours leave room for a violation
    between samples, the most suspicious first, and the lowest sample."""
    prev = np.concatenate([Gi[:, :1], Gi[:, :-1]], axis=1)
    nxt = np.concatenate([Gi[:, 1:], Gi[:, -1:]], axis=1)
    dip = np.maximum(np.abs(prev - Gi), np.abs(nxt - Gi))
    room = Gi - dip
    local = (Gi <= prev) & (Gi <= nxt) & (room <= tolerance)
    js, ss = np.nonzero(local)
    order = np.argsort(room[js, ss])[:MAX_CANDIDATES]
    found = [(int(js[k]), int(ss[k])) for k in order]
    lowest = (int(lowest[0]), int(lowest[1]))
    return found if lowest in found else [lowest] + found


def _g_at(fn, row, on_q, model, control, segment, t_a, q_a, time) -> float:
    """g_row at ``time`` in ``segment``: the state integrated from (t_a, q_a)."""
    q = state_at(model.dynamics, control, segment, t_a, q_a, time) if on_q and time > t_a \
        else q_a
    u = control.function(time, control.params[segment])
    with np.errstate(all="ignore"):
        value = float(np.array(fn(q, u))[row, 0])
    return value if np.isfinite(value) else -np.inf


def _search(phi, a: float, b: float) -> tuple[float, float]:
    """Golden-section minimisation of phi on [a, b]: (smallest value seen, its time)."""
    best = min(((phi(a), a), (phi(b), b)))
    x1, x2 = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    f1, f2 = phi(x1), phi(x2)
    for _ in range(SEARCH_STEPS):
        best = min(best, (f1, x1), (f2, x2))
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - GOLDEN * (b - a)
            f1 = phi(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + GOLDEN * (b - a)
            f2 = phi(x2)
    value, time = min(best, (f1, x1), (f2, x2))
    return float(value), float(time)


__all__ = ["constraint_margins", "DEFAULT_TOLERANCE"]
