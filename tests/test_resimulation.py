"""The re-simulation that verifies every plan (``workbench.dynamics.simulate``) against
closed forms: the unicycle's circular arcs under piecewise-constant (v, omega), at every
sample; the samples of a horizon equal the same integration segment by segment
(``advance``, ``state_at``: the same CVODES restarts, other output grids); a stiff
segment, where Adams-Moulton gives up, integrated by BDF.
"""

import casadi as ca
import numpy as np
import pytest

from workbench.dynamics import controls
from workbench.dynamics.simulate import (DEFAULT_TOLERANCE, _segment_integrator, advance,
                                         simulate, state_at)
from workbench.models import build_model

BREAKPOINTS = np.array([0.0, 0.4, 1.1, 1.5, 2.6, 3.0, 3.9, 4.2, 5.0])
VALUES = np.array([[1.0, 0.7], [0.5, -1.3], [-0.8, 2.0], [1.2, 0.3], [0.9, -0.6],
                   [-0.4, 1.1], [1.5, -2.2], [0.6, 0.9]])          # (v, omega) by segment
Q0 = np.array([0.3, -0.2, 0.5])


def unicycle_arc(q, v, omega, dt):
    """The unicycle's exact motion for constant v and omega != 0 over dt."""
    x, y, theta = q
    end = theta + omega * dt
    return np.array([x + v / omega * (np.sin(end) - np.sin(theta)),
                     y - v / omega * (np.cos(end) - np.cos(theta)), end])


@pytest.fixture(scope="module")
def unicycle():
    model = build_model("unicycle")
    return model, model.dynamics, controls.piecewise_constant(BREAKPOINTS, VALUES)


def test_every_sample_lies_on_the_unicycles_arcs(unicycle):
    _, rhs, control = unicycle
    samples = 5
    t, q = simulate(rhs, control, Q0, samples)
    assert t.shape == (len(VALUES) * samples + 1,) and q.shape == (t.size, 3)
    expected_t = [0.0]
    expected_q = [Q0]
    start = Q0
    for k, (v, omega) in enumerate(VALUES):
        a, b = BREAKPOINTS[k], BREAKPOINTS[k + 1]
        for tau in np.linspace(a, b, samples + 1)[1:]:
            expected_t.append(tau)
            expected_q.append(unicycle_arc(start, v, omega, tau - a))
        start = expected_q[-1]
    np.testing.assert_allclose(t, expected_t, rtol=0, atol=1e-15)
    assert np.abs(q - np.array(expected_q)).max() < 1e-11


def test_the_horizons_samples_equal_the_segments_integrated_one_by_one(unicycle):
    _, rhs, control = unicycle
    t, q = simulate(rhs, control, Q0, 3)
    x = Q0
    for k in range(control.segments):
        a, b = BREAKPOINTS[k], BREAKPOINTS[k + 1]
        inside = [state_at(rhs, control, k, a, x, tau) for tau in np.linspace(a, b, 4)[1:-1]]
        np.testing.assert_allclose(q[3 * k + 1:3 * k + 3], inside, rtol=0, atol=1e-12)
        x = advance(rhs, control, k, x)
        np.testing.assert_allclose(q[3 * k + 3], x, rtol=0, atol=1e-12)


def test_a_stiff_segment_is_integrated_by_bdf_where_adams_gives_up():
    """x' = -lam (x - cos t), x(0) = 1: x = (lam^2 cos t + lam sin t + e^(-lam t)) /
    (lam^2 + 1)."""
    lam = 1e6
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    rhs = ca.Function("stiff", [x, u], [-lam * (x - u)])
    t = ca.SX.sym("t")
    control = controls.closed_form(5.0, t, ca.cos(t))      # one segment, t in [0, 5]
    adams = _segment_integrator(rhs, control, 2, DEFAULT_TOLERANCE, "adams")
    with pytest.raises(RuntimeError, match="CV_TOO_MUCH_WORK"):
        adams(x0=1.0, p=[0.0, 5.0])
    times, states = simulate(rhs, control, [1.0], 2)
    exact = (lam ** 2 * np.cos(times) + lam * np.sin(times) + np.exp(-lam * times)) \
        / (lam ** 2 + 1)
    np.testing.assert_allclose(states[:, 0], exact, rtol=0, atol=1e-10)
