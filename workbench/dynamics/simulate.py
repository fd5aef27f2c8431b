"""Adaptive re-simulation of ODEs driven by a :class:`~workbench.dynamics.controls.Control`.

This is the workbench's independent integrator: CasADi's CVODES at tight tolerances
(1e-13), restarted at every control breakpoint.  A segment is integrated by variable-order
Adams-Moulton, the multistep method for non-stiff equations (on src_paper's plan 15 steps
per segment against BDF's 40, and a smaller end-point error), and again by BDF where
Adams-Moulton fails (a stiff segment: it stops after ADAMS_STEPS).  Planners use their own
fixed discretisations (RK4, collocation, closed forms); every plan is checked here, never
by the planner's own scheme.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .controls import Control

DEFAULT_TOLERANCE = 1e-13
ADAMS_STEPS = 20000
"""Steps of Adams-Moulton from one output point to the next before BDF takes the segment
over (CVODES's max_num_steps; a segment of src_paper's plan takes 15 in all, the stiff
x' = -1e6 (x - cos t) 17,301 per unit of time against BDF's 186)."""
BDF_STEPS = 100000
_CACHE: dict = {}
_CACHE_SIZE = 64
_STIFF: dict = {}
"""(rhs, control function, tolerance) where Adams-Moulton gave up once: BDF from then on
(the margin search integrates thousands of short pieces of one plan); the values keep the
keyed objects alive, so that no other takes their ids."""


def _segment(rhs: ca.Function, control: Control, samples: int, tol: float, x, p) -> np.ndarray:
    """The states at the ``samples`` points of one segment, shape (nx, samples), from x at
    its start (p: the segment's start, length and control parameters): Adams-Moulton, and
    BDF where that fails."""
    stiff = (id(rhs), id(control.function), tol)
    if stiff not in _STIFF:
        try:
            F = _segment_integrator(rhs, control, samples, tol, "adams")
            return np.array(F(x0=x, p=p)["xf"])
        except RuntimeError:
            _STIFF[stiff] = (rhs, control.function)
    F = _segment_integrator(rhs, control, samples, tol, "bdf")
    return np.array(F(x0=x, p=p)["xf"])


def _segment_integrator(rhs: ca.Function, control: Control, samples: int, tol: float,
                        method: str):
    """Integrator over one segment in normalised time s in [0, 1], t = t_k + s h_k."""
    key = (id(rhs), id(control.function), samples, tol, method)
    if key in _CACHE:
        _CACHE[key] = _CACHE.pop(key)                 # most recently used last
        return _CACHE[key][0]
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    nx = rhs.size1_in(0)
    x = ca.SX.sym("x", nx)
    s = ca.SX.sym("s")
    t0, h = ca.SX.sym("t0"), ca.SX.sym("h")
    p = ca.SX.sym("p", control.function.size1_in(1))
    u = control.function(t0 + s * h, p)
    dae = {"x": x, "t": s, "p": ca.vertcat(t0, h, p), "ode": h * rhs(x, u)}
    grid = list(np.linspace(0.0, 1.0, samples + 1)[1:])
    opts = {"abstol": tol, "reltol": tol, "linear_multistep_method": method,
            "max_num_steps": ADAMS_STEPS if method == "adams" else BDF_STEPS,
            "disable_internal_warnings": True, "show_eval_warnings": False}
    # (a right-hand side that overflows is CVODES' error, which the caller reports: not
    # also CasADi's warning on the terminal)
    F = ca.integrator("segment", "cvodes", dae, 0.0, grid, opts)
    _CACHE[key] = (F, rhs, control.function)   # keep the keyed objects alive
    return F


def simulate(rhs: ca.Function, control: Control, x0, samples_per_segment: int = 1,
             tol: float = DEFAULT_TOLERANCE):
    """Integrate x' = rhs(x, u(t)) from x(0) = x0 over the control's horizon.

    Parameters
    ----------
    rhs : casadi.Function
        (x, u) -> x', x of shape (nx, 1), u of shape (m, 1).
    control : Control
    x0 : array, shape (nx,)
    samples_per_segment : int
        Output points per control segment (evenly spaced in time).
    tol : float
        Absolute and relative tolerance of CVODES.

    Returns
    -------
    t : ndarray, shape (S * samples + 1,)
    x : ndarray, shape (S * samples + 1, nx)
    """
    bp = control.breakpoints
    xs = [np.asarray(x0, float).reshape(-1)]
    ts = [np.array([bp[0]])]
    xk = xs[0]
    frac = np.linspace(0.0, 1.0, samples_per_segment + 1)[1:]
    for k in range(control.segments):
        h = bp[k + 1] - bp[k]
        out = _segment(rhs, control, samples_per_segment, tol, xk,
                       np.concatenate([[bp[k], h], control.params[k]]))
        xs.append(out.T)
        ts.append(bp[k] + h * frac)
        xk = out[:, -1]
    return np.concatenate(ts), np.vstack(xs)


def state_at(rhs: ca.Function, control: Control, segment: int, t_a: float, x_a, t: float,
             tol: float = DEFAULT_TOLERANCE) -> np.ndarray:
    """x(t) from x(t_a) = x_a, both times inside control segment ``segment`` (t >= t_a):
    the same CVODES integration as :func:`simulate`, over [t_a, t] alone."""
    p = np.concatenate([[t_a, t - t_a], control.params[segment]])
    return _segment(rhs, control, 1, tol, np.asarray(x_a, float), p).ravel()


def advance(rhs: ca.Function, control: Control, segment: int, x, tol: float = DEFAULT_TOLERANCE
            ) -> np.ndarray:
    """x at the end of control segment ``segment`` from x at its start (the integration of
    :func:`simulate`, one segment at a time, for loops that act between segments)."""
    bp = control.breakpoints
    p = np.concatenate([[bp[segment], bp[segment + 1] - bp[segment]], control.params[segment]])
    return _segment(rhs, control, 1, tol, np.asarray(x, float), p).ravel()
