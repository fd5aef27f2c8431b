"""An independent re-simulation for the tests: scipy's DOP853 along a control, one solve per
segment of the control (its breakpoints are where it may jump or kink, so no step of the
integrator straddles a discontinuity), with dense output on [0, T]."""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp


def segment_rate(dynamics: ca.Function, control) -> ca.Function:
    """(t, q, p) -> q' = f(q, u(t; p)): the model's dynamics under the control's own segment
    function, one CasADi call per evaluation (``control(t)`` builds a map each call)."""
    t, p = ca.SX.sym("t"), ca.SX.sym("p", control.params.shape[1])
    q = ca.SX.sym("q", dynamics.size1_in(0))
    return ca.Function("rate", [t, q, p], [dynamics(q, control.function(t, p))])


class DenseMotion:
    """q(t) of ``q0`` under ``control`` by DOP853 segment by segment; call with times."""

    def __init__(self, dynamics, control, q0, rtol=1e-11, atol=1e-12, max_step=np.inf):
        rate = segment_rate(dynamics, control)
        self.control, self.pieces = control, []
        q = np.asarray(q0, float)
        for k, (a, b) in enumerate(zip(control.breakpoints[:-1], control.breakpoints[1:])):
            p = control.params[k]
            sol = solve_ivp(lambda t, x, p=p: np.array(rate(t, x, p)).ravel(), (a, b), q,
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
