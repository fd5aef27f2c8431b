"""An independent re-simulation for the tests: scipy's DOP853 along a control, one solve per
segment of the control (its breakpoints are where it may jump or kink, so no step of the
integrator straddles a discontinuity), with dense output on [0, T]."""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp


def segment_rate(dynamics: ca.Function, control, limit=None) -> ca.Function:
    """(t, q, p, v) -> q' = f(q, sat(u(t; p) + v)): the model's dynamics under the control's
    own segment function (parameters p of one segment) plus a held correction v, clipped to
    [-limit, limit] where a limit is given; one CasADi call per evaluation (``control(t)``
    builds a map each call)."""
    t, p = ca.SX.sym("t"), ca.SX.sym("p", control.params.shape[1])
    q, v = ca.SX.sym("q", dynamics.size1_in(0)), ca.SX.sym("v", control.m)
    u = control.function(t, p) + v
    if limit is not None:
        u = ca.fmin(ca.fmax(u, -limit), limit)
    return ca.Function("rate", [t, q, p, v], [dynamics(q, u)])


def stacked(function: ca.Function) -> ca.Function:
    """``function`` of one vector, its inputs one after the other: one argument to convert
    per call, half the time of a call from Python on a small model."""
    x = ca.SX.sym("x", sum(function.numel_in(i) for i in range(function.n_in())))
    cuts = np.cumsum([0] + [function.numel_in(i) for i in range(function.n_in())])
    return ca.Function(function.name(), [x], [function(*[x[a:b] for a, b in
                                                        zip(cuts[:-1], cuts[1:])])])


def segment_params(control, a: float, b: float) -> np.ndarray:
    """The parameters of the control's segment that holds [a, b] (an interval that crosses a
    breakpoint is an error of the caller)."""
    k = int(control.segment_of(0.5 * (a + b)))
    lo, hi = control.breakpoints[k], control.breakpoints[k + 1]
    assert lo - 1e-12 <= a and b <= hi + 1e-12, (a, b, lo, hi)
    return control.params[k]


class DenseMotion:
    """q(t) of ``q0`` under ``control`` by DOP853 segment by segment; call with times."""

    def __init__(self, dynamics, control, q0, rtol=1e-11, atol=1e-12, max_step=np.inf):
        rate = stacked(segment_rate(dynamics, control))
        self.control, self.pieces = control, []
        q, zero = np.asarray(q0, float), np.zeros(control.m)
        for k, (a, b) in enumerate(zip(control.breakpoints[:-1], control.breakpoints[1:])):
            p = control.params[k]
            sol = solve_ivp(lambda t, x, p=p: rate(np.concatenate(([t], x, p, zero))).full()
                            .ravel(), (a, b), q,
                            method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                            max_step=max_step)
            self.pieces.append(sol.sol)
            q = sol.y[:, -1]
        self.end = q

    def __call__(self, t) -> np.ndarray:
        """States at the times ``t``, shape (n, len(t))."""
        t = np.atleast_1d(np.asarray(t, float))
        seg = self.control.segment_of(t)
        out = np.empty((self.end.size, t.size))
        for k in np.unique(seg):
            out[:, seg == k] = self.pieces[k](t[seg == k])
        return out

