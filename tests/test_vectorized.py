"""Replaying SX Functions with numpy gives CasADi's numbers."""

import casadi as ca
import numpy as np
import pytest

from workbench.planners.sinusoid.vectorized import NumpyFunction


def test_replay_matches_casadi_on_every_supported_operation():
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y")
    exprs = [x[0] + y, x[0] - y, x[0] * y, x[0] / y, -x[0], x[0] ** 2, 2 * x[0], 1 / y,
             ca.sqrt(y), ca.exp(x[0]), ca.log(y), ca.sin(x[0]), ca.cos(x[0]), ca.tan(x[1]),
             ca.asin(x[1] / 3), ca.acos(x[1] / 3), ca.atan(x[0]), ca.atan2(x[0], y),
             ca.sinh(x[0]), ca.cosh(x[0]), ca.tanh(x[0]), ca.fabs(x[0]), ca.sign(x[0]),
             y ** x[0], x[0] ** 3.5, ca.fmin(x[0], y), ca.fmax(x[0], y), ca.SX(2.5)]
    f = ca.Function("f", [x, y], [ca.vertcat(*exprs), ca.sumsqr(x) * y])
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (2, 500))
    Y = rng.uniform(0.5, 2, (1, 500))
    expected = [np.array(o) for o in f.map(500)(X, Y)]
    for got, want in zip(NumpyFunction(f)(X, Y), expected):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)


def test_unsupported_functions_are_refused():
    x = ca.SX.sym("x")
    with pytest.raises(ValueError, match="cannot be vectorised"):
        NumpyFunction(ca.Function("g", [x], [ca.if_else(x > 0, x, 0)]))
    m = ca.MX.sym("m")
    with pytest.raises(ValueError, match="only SX Functions"):
        NumpyFunction(ca.Function("h", [m], [2 * m]))
