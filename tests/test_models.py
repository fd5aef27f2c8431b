"""The SRC model is derived from its Lagrangian; (22) must carry it into (23)."""

import casadi as ca
import numpy as np
import pytest

from workbench.models import build_model, from_pfaffian
from workbench.models import src_manipulator as src
from workbench.models.base import symbols

rng = np.random.default_rng(7)


def coefficients():
    """D, E, F of (20) at the default parameters, computed in plain floats."""
    v = src.DEFAULT_PARAMETERS
    mc = v["M"] + v["m1"] + v["m2"]
    D = (v["m1"] * v["m2"] * (v["l1"] - v["d1"]) ** 2 + v["M"] * (v["m1"] * v["d1"] ** 2
                                                                 + v["m2"] * v["l1"] ** 2)) / mc
    E = (v["M"] + v["m1"]) * v["m2"] * v["d2"] ** 2 / mc
    F = (v["m1"] * v["m2"] * (v["l1"] - v["d1"]) * v["d2"] + v["M"] * v["m2"] * v["l1"] * v["d2"]) / mc
    return D, E, F


def test_momentum_constraint_is_dL_dphidot():
    P = src.SYMBOLS
    A, b, q = src.momentum_constraint(P)
    fA = ca.Function("A", [q, P.vector], [A])
    D, E, F = coefficients()
    Ib = src.DEFAULT_PARAMETERS["Ib"]
    for th2 in rng.uniform(-np.pi, np.pi, 5):
        c = np.cos(th2)
        expected = [Ib + D + E + 2 * F * c, D + E + 2 * F * c, E + F * c]
        got = np.array(fA([0.3, -0.2, th2], list(src.DEFAULT_PARAMETERS.values()))).ravel()
        np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_associated_system_satisfies_the_constraint():
    """A(q) G(q) = 0 and A(q) f(q) = p at random states (eqs. (1)-(2))."""
    P = src.SYMBOLS
    A, b, q = src.momentum_constraint(P)
    model = src.joint_model(P)
    check = ca.Function("c", [model.q], [model.substitute_parameters(
        ca.substitute(ca.horzcat(ca.mtimes(A, model.f_sym) - b, ca.mtimes(A, model.G_sym)), q,
                      model.q))])
    for _ in range(10):
        res = np.array(check(rng.uniform(-3, 3, 3)))
        assert np.max(np.abs(res)) < 1e-15


def _pushforward_residual(model, reduced):
    """max |dphi22/dq (f + G u) - (f23 + G23 u23)| with u23 = (beta', theta2'), random points."""
    qdot = model.rhs
    J = ca.jacobian(model.substitute_parameters(src.to_reduced(model.q)), model.q)
    pushed = ca.mtimes(J, qdot)
    u23 = ca.vertcat(qdot[0] + qdot[1], qdot[2])
    z = model.substitute_parameters(src.to_reduced(model.q))
    target = ca.substitute(reduced.rhs, ca.vertcat(reduced.q, reduced.u), ca.vertcat(z, u23))
    fn = ca.Function("r", [model.q, model.u], [pushed - target])
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 3)
        u = rng.uniform(-1, 1, 2)
        worst = max(worst, float(np.max(np.abs(np.array(fn(q, u))))))
    return worst


def test_change_of_coordinates_22_carries_the_derived_constraint_into_23():
    worst = _pushforward_residual(build_model("src_manipulator"), build_model("src_reduced"))
    assert worst < 1e-13


def test_the_printed_constraint_21_does_not_give_23():
    P = src.SYMBOLS
    q = symbols(src.JOINT_STATES)
    A = src.printed_momentum_constraint(q)
    printed = from_pfaffian("printed", q, A, ca.SX(P.p), [1, 2], ("dtheta1", "dtheta2"),
                            src.JOINT_STATES, P.vector, src.DEFAULT_PARAMETERS)
    worst = _pushforward_residual(printed, build_model("src_reduced"))
    assert worst > 1e-2


def test_coordinate_change_22_is_inverted():
    q = symbols(src.JOINT_STATES)
    model = build_model("src_manipulator")
    fn = ca.Function("id", [q], [model.substitute_parameters(src.to_joint(src.to_reduced(q)))])
    for _ in range(20):
        x = rng.uniform(-4, 4, 3)
        np.testing.assert_allclose(np.array(fn(x)).ravel(), x, atol=1e-13)


def test_end_effector_position():
    model = build_model("src_manipulator")
    out = model.output_function(q=[0.1, 0.0, 0.0])
    assert float(out["x_e"]) == pytest.approx(0.619 + 0.6, rel=1e-15)
    out = model.output_function(q=[0.1, np.pi / 2, -np.pi / 2])
    assert float(out["x_e"]) == pytest.approx(0.6, abs=1e-15)
    assert float(out["y_e"]) == pytest.approx(0.619, rel=1e-15)


def test_parameter_overrides_change_the_model():
    heavy = build_model("src_manipulator", {"p": 0.0})
    assert float(heavy.dynamics([0, 0, 1.0], [0, 0])[0]) == 0.0
    with pytest.raises(ValueError, match="no parameter 'q'"):
        build_model("src_manipulator", {"q": 1.0})


def test_normal_forms_are_the_printed_systems():
    pd, mt = build_model("pfaff_darboux"), build_model("martinet")
    z, v = [0.3, -0.7, 2.0], [0.5, 1.5]
    np.testing.assert_allclose(np.array(pd.dynamics(z, v)).ravel(), [1 - 0.7 * 1.5, 0.5, 1.5])
    np.testing.assert_allclose(np.array(mt.dynamics(z, v)).ravel(), [1 + 0.49 * 1.5, 0.5, 1.5])
