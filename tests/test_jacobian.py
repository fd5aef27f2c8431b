"""Variational system, transition matrix and Gram matrix against closed forms."""

import numpy as np
import pytest

from workbench import controls
from workbench.dynamics.jacobian import gram_matrix, gram_verdict, jacobian_apply, transition_matrices
from workbench.models import build_model
from workbench.dynamics.simulate import simulate

T = 20.0
Q0_SRC = [0.0, 0.0, np.pi / 8]


def test_zero_control_is_singular_for_the_reduced_src_system_and_pfaff_darboux():
    for name, q0 in (("src_reduced", [0.1, 0.0, np.pi / 8]), ("pfaff_darboux", [0.0, 0.3, 0.0])):
        verdict = gram_verdict(build_model(name), controls.fourier(T, [0.0, 0.0]), q0)
        assert verdict.rank == 2 and not verdict.regular
        assert "singular control" in verdict.message


def test_generic_control_is_regular():
    u = controls.fourier(T, [0.02, 0.05], [[0.01], [-0.02]], [[0.03], [0.0]])
    for name, q0 in (("src_manipulator", Q0_SRC), ("src_reduced", [0.1, 0.0, np.pi / 8]),
                     ("pfaff_darboux", [0.0, 0.3, 0.0])):
        verdict = gram_verdict(build_model(name), u, q0)
        assert verdict.regular, (name, verdict.message)


def test_feedback_image_of_zero_is_singular_in_joint_coordinates():
    """v = 0 in (25) is u23 = 0 in (23), i.e. beta' = 0, theta2' = 0; in joint coordinates
    that is theta1' = -p/Ib, theta2' = 0 (so phi' = p/Ib).  Singular controls are preserved by
    feedback (§3.2), so this control must be singular, while u = 0 is regular there."""
    model = build_model("src_manipulator")
    p, Ib = model.parameter_values["p"], model.parameter_values["Ib"]
    singular = gram_verdict(model, controls.fourier(T, [-p / Ib, 0.0]), Q0_SRC)
    assert singular.rank == 2
    zero = gram_verdict(model, controls.fourier(T, [0.0, 0.0]), Q0_SRC)
    assert zero.regular


@pytest.mark.parametrize("c, z2", [(0.3, 0.5), (-1.0, 0.0)])
def test_gram_matrix_of_pfaff_darboux_in_closed_form(c, z2):
    """v = (0, c): Phi(T, t) B = [[c (T-t), z2], [1, 0], [0, 1]], so (12) integrates to
    [[c^2 T^3/3 + z2^2 T, c T^2/2, z2 T], [c T^2/2, T, 0], [z2 T, 0, T]]."""
    W = gram_matrix(build_model("pfaff_darboux"), controls.fourier(T, [0.0, c]), [0.0, z2, 0.0])
    expected = np.array([[c ** 2 * T ** 3 / 3 + z2 ** 2 * T, c * T ** 2 / 2, z2 * T],
                         [c * T ** 2 / 2, T, 0.0], [z2 * T, 0.0, T]])
    np.testing.assert_allclose(W, expected, rtol=1e-9, atol=1e-9)


def test_transition_matrix_of_pfaff_darboux_in_closed_form():
    c = 0.3
    t, _, Phi_T = transition_matrices(build_model("pfaff_darboux"),
                                      controls.piecewise_constant(np.linspace(0, T, 11),
                                                                  np.tile([0.0, c], (10, 1))),
                                      [0.0, 0.5, 0.0])
    for tk, P in zip(t, Phi_T):
        expected = np.eye(3)
        expected[0, 1] = c * (T - tk)
        np.testing.assert_allclose(P, expected, atol=1e-10)


def test_jacobian_is_the_derivative_of_the_end_point_map():
    """J v of (8) against a central difference of H(u + eps v), which is O(eps^2) accurate."""
    model = build_model("src_manipulator")
    u = controls.fourier(T, [0.03, 0.05], [[0.01], [0.02]])
    v = controls.fourier(T, [0.01, -0.02], None, [[0.02], [0.01]])
    Jv = jacobian_apply(model, u, Q0_SRC, v)

    def end_point(sign, eps):
        shifted = controls.fourier(T, [0.03 + sign * eps * 0.01, 0.05 - sign * eps * 0.02],
                                   [[0.01], [0.02]], [[sign * eps * 0.02], [sign * eps * 0.01]])
        return simulate(model.dynamics, shifted, Q0_SRC)[1][-1]

    errors = []
    for eps in (1e-1, 5e-2):
        fd = (end_point(1, eps) - end_point(-1, eps)) / (2 * eps)
        errors.append(np.linalg.norm(fd - Jv))
    assert errors[1] < 1e-5 * np.linalg.norm(Jv)
    order = np.log2(errors[0] / errors[1])
    assert 1.8 < order < 2.2          # the central difference converges to J v at order 2


def test_gram_matrix_is_the_integral_of_its_definition():
    """(12) by trapezoidal quadrature of Phi(T,t) B B^T Phi(T,t)^T against the Lyapunov ODE."""
    model = build_model("src_manipulator")
    u = controls.fourier(T, [0.03, 0.05], [[0.01], [0.02]])
    t, q, Phi_T = transition_matrices(model, controls.project(u, np.linspace(0, T, 201), 3), Q0_SRC,
                                      samples_per_segment=10)
    B = np.array([np.array(model.fields(qk)[1]) for qk in q])
    integrand = np.einsum("kij,kjl->kil", Phi_T, B)
    integrand = np.einsum("kij,klj->kil", integrand, integrand)
    quad = np.trapezoid(integrand, t, axis=0)
    W = gram_matrix(model, controls.project(u, np.linspace(0, T, 201), 3), Q0_SRC)
    np.testing.assert_allclose(quad, W, rtol=1e-5, atol=1e-7)


def test_variational_system_along_a_control():
    """A(t), B(t) of (7) along the trajectory, and Phi(T, t) solving (9) backwards:
    d/dt Phi(T, t) = -Phi(T, t) A(t), checked by central differences of the samples."""
    from workbench.dynamics.jacobian import variational_system
    model = build_model("src_manipulator")
    u = controls.fourier(T, [0.03, 0.05], [[0.01], [0.02]])
    d = variational_system(model, u, Q0_SRC)
    for k in (3, 100, 250):
        A, B = model.linearization(d["q"][k], d["u"][k])
        np.testing.assert_allclose(d["A"][k], np.array(A), rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose(d["B"][k], np.array(B), rtol=1e-14, atol=1e-16)
        dt = d["t"][k + 1] - d["t"][k - 1]
        dPhi = (d["Phi_T"][k + 1] - d["Phi_T"][k - 1]) / dt
        np.testing.assert_allclose(dPhi, -d["Phi_T"][k] @ d["A"][k], atol=1e-5)
    np.testing.assert_allclose(d["Phi_T"][-1], np.eye(3), atol=1e-12)


def test_the_verification_carries_the_gram_matrix_of_the_plan(src_paper):
    """The Gramian integrated with the verification equals the separate Lyapunov-ODE pass."""
    from workbench.verification.verify import verify
    control = src_paper.initial_control
    W = verify(src_paper, control).gramian
    assert np.allclose(W, gram_matrix(src_paper.model, control, src_paper.q0), rtol=1e-9, atol=1e-12)
    assert np.linalg.eigvalsh(W).min() > 0
