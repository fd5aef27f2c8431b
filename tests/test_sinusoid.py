"""The sinusoid planner on the Pfaff-Darboux form (25) and the feedback (27) o (22)."""

import casadi as ca
import numpy as np
import pytest

from workbench import controls, problem_from_dict, solve
from workbench.models import build_model, feedback_to
from workbench.dynamics.simulate import simulate
from workbench.planners.sinusoid.closed_forms import amplitudes, path

rng = np.random.default_rng(3)


def test_closed_form_path_reaches_the_goal_and_solves_25():
    """path(T) = zd for any free amplitude and harmonic, and path(t) is the solution of
    (25) under v(t), re-integrated by CVODES."""
    pd = build_model("pfaff_darboux")
    T = 7.0
    for _ in range(5):
        z0, zd = rng.normal(size=3), rng.normal(size=3)
        k, a = int(rng.integers(1, 4)), float(rng.uniform(0.3, 3) * rng.choice([-1, 1]))
        theta = np.array(amplitudes(z0, zd, T, k, a))
        theta = np.array([theta[0], a, theta[1], theta[2], theta[3]])
        z_end, _ = path(T, theta, z0, lib=np)
        np.testing.assert_allclose(z_end, zd, atol=1e-12)
        t = ca.SX.sym("t")
        _, v = path(t, theta, z0)
        u = controls.closed_form(T, t, ca.vertcat(*v))
        times, z = simulate(pd.dynamics, u, z0, samples_per_segment=50)
        expected = np.array(path(times, theta, z0, lib=np)[0]).T
        np.testing.assert_allclose(z, expected, atol=1e-9)


@pytest.mark.parametrize("name", ["src_reduced", "src_manipulator"])
def test_feedback_is_invertible_and_satisfies_14_on_its_domain(name):
    model = build_model(name)
    fb = feedback_to(model, "pfaff_darboux")
    f = fb.functions
    r1, r2 = fb.residuals()
    residual = ca.Function("r", [model.q], [model.substitute_parameters(
        ca.vertcat(ca.vec(r1), ca.vec(r2)))])
    jac = ca.Function("J", [model.q], [fb.numeric(ca.jacobian(fb.phi, model.q))])
    for _ in range(50):
        q = rng.uniform(-4, 4, 3)
        if abs(np.sin(q[2])) < 0.05:
            continue
        z = np.array(f["phi"](q)).ravel()
        np.testing.assert_allclose(np.array(f["inverse"](z, fb.chart_of(q))).ravel(), q,
                                   atol=1e-12)
        assert abs(np.linalg.det(np.array(jac(q)))) > 1e-6
        assert abs(np.linalg.det(np.array(f["beta"](q)))) > 1e-6
        assert float(f["domain"](z, fb.chart_of(q))) == pytest.approx(np.sin(q[2]) ** 2, rel=1e-9)
        assert np.abs(np.array(residual(q))).max() < 1e-10 * max(1.0, np.abs(z).max())
    # ... and beta degenerates on the boundary sin(theta2) = 0, where (27) is not defined
    assert not np.all(np.isfinite(np.array(f["beta"]([0.1, 0.2, 0.0]))))


def test_paper_task_is_reached_and_the_plan_is_tracked(src_paper):
    r = solve(src_paper, solver="sinusoid")
    assert r.success, r.message
    assert r.endpoint_error <= 1e-8
    assert r.planner_endpoint_error <= 1e-12          # the closed-form endpoint
    planned = np.array(r.extra["planned"]["q"])
    times = np.array(r.extra["planned"]["t"])          # a subset of the verification's samples
    at = np.searchsorted(r.verification.t, times - 1e-12)
    np.testing.assert_allclose(r.verification.t[at], times, rtol=1e-15, atol=1e-13)
    assert np.abs(planned - r.verification.q[at]).max() < 1e-8
    assert np.sin(r.verification.q[:, 2]).min() ** 2 >= 0.01 * (1 - 1e-6)
    # the energy the planner minimised (24-point quadrature) is that of the verified control
    assert r.history[0]["planned_energy"] == pytest.approx(r.energy, rel=2e-3)


def test_a_tighter_margin_is_respected_and_costs_energy(src_paper):
    free = solve(src_paper, solver="sinusoid")
    tight = solve(src_paper, solver="sinusoid", settings={"margin": 0.1})
    assert free.success and tight.success
    assert free.extra["min_domain_along_path"] < 0.1
    assert np.sin(tight.verification.q[:, 2]).min() ** 2 >= 0.1 * (1 - 1e-6)
    assert tight.energy > free.energy


def _task(goal, model="src_manipulator", start=(0, 0, "pi/8")):
    return problem_from_dict({"model": model, "horizon": 20, "start": list(start),
                              "goal": list(goal), "initial_control": {"constant": [0.01, 0.01]}})


def test_a_goal_across_sin_theta2_0_is_refused():
    r = solve(_task(["-pi/10", "pi/6", "-pi/2"]), solver="sinusoid")
    assert not r.success and r.status == "chart_boundary"
    assert "sin(theta2) != 0" in r.message and r.control is None


def test_a_start_inside_the_margin_is_refused(src_paper):
    r = solve(src_paper, solver="sinusoid", settings={"margin": 0.9})
    assert not r.success and r.status == "chart_boundary" and "margin" in r.message


@pytest.mark.parametrize("model, start, goal", [
    ("src_reduced", (0.1, 0.0, 0.7), (-0.2, 0.4, 2.4)),
    ("pfaff_darboux", (0.0, 0.3, 0.0), (25.0, -0.2, 1.0)),
    ("src_manipulator", (0.0, 0.0, -2.0), (0.3, -0.5, -1.0)),
])
def test_other_models_and_charts(model, start, goal):
    r = solve(_task(goal, model, start), solver="sinusoid")
    assert r.success, r.message
    assert r.endpoint_error <= 1e-8


def test_a_model_without_feedback_is_a_status_not_an_exception():
    r = solve(_task([0, 0, 0.1], "martinet", (0, 0.1, 0)), solver="sinusoid")
    assert r.status == "not_applicable" and not r.success and r.control is None
    assert "declares no feedback" in r.message
