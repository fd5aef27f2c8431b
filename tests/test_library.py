"""The model library: every model's problem is planned and verified, and each model has
a property checked against a closed form or an independent computation."""

import casadi as ca
import numpy as np
import pytest

from workbench import controls, load_problem, solve
from workbench.analysis.equivalence import check_equivalence, declared
from workbench.models import build_model, library
from workbench.planners.sinusoid.planner import SinusoidPlanner
from workbench.dynamics.simulate import simulate

from conftest import ROOT

PROBLEMS = sorted((ROOT / "problems" / "library").glob("*.yaml"))


def test_every_library_model_has_a_problem_file():
    checked_elsewhere = {"src_manipulator", "src_reduced", "src_printed_21",   # src_paper.yaml
                         "space_arm3", "space_iiwa14"}                        # problems/spatial
    assert {p.stem for p in PROBLEMS} == set(library()) - checked_elsewhere


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_library_problem_is_planned_and_verified(path):
    """ipopt on 40 intervals: its default 100 costs three_link 3x the time (exact Hessian,
    50 iterations) and every file verifies on 40.  No energy yardstick (a coarse ipopt run
    after every plan of the other planners: 0.75 s of the LJI's, against 0.3 s without, on
    three_link)."""
    pb = load_problem(path)
    planners = ["ipopt", "lji"] + (["sinusoid"] if SinusoidPlanner.applies(pb) is None else [])
    for name in planners:
        r = solve(pb, solver=name, settings={"N": 40} if name == "ipopt" else None,
                  yardstick=False)
        assert r.success, (name, r.status, r.message)
        assert r.endpoint_error <= pb.tolerance


def test_brockett_minimum_energy_is_the_circle():
    """From 0 to (0, 0, a) in time T the least int |u|^2 is 2 pi |a| / T: a circle of area
    |a|/2 in the (x, y) plane.  The sinusoid family contains it (k = 1), IPOPT approaches it
    with piecewise-constant controls at O(h^2)."""
    pb = load_problem(ROOT / "problems" / "library" / "brockett.yaml")
    a, T = pb.qd[2], pb.T
    best = 2 * np.pi * abs(a) / T
    assert solve(pb, solver="sinusoid", yardstick=False).energy == pytest.approx(best,
                                                                                rel=1e-6)
    ipopt = solve(pb, solver="ipopt").energy
    assert best <= ipopt <= best * (1 + 1e-3)


def _bracket(model, i, j):
    """The Lie bracket [g_i, g_j] = dg_j/dq g_i - dg_i/dq g_j, numerical parameters."""
    G = model.G
    gi, gj = G[:, i], G[:, j]
    return ca.mtimes(ca.jacobian(gj, model.q), gi) - ca.mtimes(ca.jacobian(gi, model.q), gj)


def test_unicycle_bracket_is_the_sideways_direction():
    model = build_model("unicycle")
    f = ca.Function("b", [model.q], [_bracket(model, 0, 1)])
    for theta in np.linspace(-3, 3, 7):
        np.testing.assert_allclose(np.array(f([0.4, -1.0, theta])).ravel(),
                                   [np.sin(theta), -np.cos(theta), 0.0], atol=1e-15)


def test_chained_4_brackets_span_the_state_space():
    """Growth vector (2, 3, 4): g1, g2, [g1, g2], [g1, [g1, g2]] are independent at 0."""
    model = build_model("chained_4")
    G = model.G
    b12 = _bracket(model, 0, 1)
    b112 = ca.mtimes(ca.jacobian(b12, model.q), G[:, 0]) - ca.mtimes(ca.jacobian(G[:, 0], model.q), b12)
    M = np.array(ca.Function("M", [model.q], [ca.horzcat(G, b12, b112)])(np.zeros(4)))
    assert np.linalg.matrix_rank(M) == 4
    assert np.linalg.matrix_rank(M[:, :3]) == 3


def test_trailer_angle_follows_its_closed_form():
    """Driving straight at speed v, the trailer aligns as
    theta1(t) = theta0 + 2 atan(tan((theta1(0) - theta0)/2) exp(-v t / d))."""
    model = build_model("car_trailer")
    v, d, T = 0.4, model.parameter_values["d"], 6.0
    t, q = simulate(model.dynamics, controls.fourier(T, [v, 0.0]), np.array([0, 0, 0.2, 1.1]),
                    samples_per_segment=60)
    expected = 0.2 + 2 * np.arctan(np.tan((1.1 - 0.2) / 2) * np.exp(-v * t / d))
    np.testing.assert_allclose(q[:, 3], expected, atol=1e-9)


def _three_link_momentum(P, q, qdot):
    """Angular momentum about the system's centre of mass from the bodies' positions and
    velocities, computed from the geometry alone (no Lagrangian)."""
    phi, t1, t2, t3 = q
    a = [phi, phi + t1, phi + t1 + t2, phi + t1 + t2 + t3]
    w = np.cumsum(qdot)
    e = lambda x: np.array([np.cos(x), np.sin(x)])               # noqa: E731
    de = lambda x, r: r * np.array([-np.sin(x), np.cos(x)])       # noqa: E731
    joint = P["r0"] * e(a[0])
    djoint = P["r0"] * de(a[0], w[0])
    pos, vel = [np.zeros(2)], [np.zeros(2)]
    for i, (l, dc) in enumerate(((P["l1"], P["d1"]), (P["l2"], P["d2"]), (P["l3"], P["d3"]))):
        pos.append(joint + dc * e(a[i + 1]))
        vel.append(djoint + dc * de(a[i + 1], w[i + 1]))
        joint, djoint = joint + l * e(a[i + 1]), djoint + l * de(a[i + 1], w[i + 1])
    m = np.array([P["M"], P["m1"], P["m2"], P["m3"]])
    inertia = np.array([P["Ib"], P["I1"], P["I2"], P["I3"]])
    rc = sum(mi * p for mi, p in zip(m, pos)) / m.sum()
    vc = sum(mi * v for mi, v in zip(m, vel)) / m.sum()
    cross = lambda r, v: r[0] * v[1] - r[1] * v[0]              # noqa: E731
    return float(inertia @ w + sum(mi * cross(p - rc, v - vc) for mi, p, v in zip(m, pos, vel)))


def test_three_link_conserves_its_angular_momentum_along_a_plan():
    """Along a random control the re-simulated motion has the model's momentum p, computed
    independently from the bodies (velocities from the model's own q' only)."""
    model = build_model("three_link", {"p": 0.05})
    rng = np.random.default_rng(2)
    u = controls.fourier(10.0, rng.normal(size=3) * 0.1, rng.normal(size=(3, 2)) * 0.1,
                         rng.normal(size=(3, 2)) * 0.1)
    t, q = simulate(model.dynamics, u, np.array([0.1, 0.4, -0.3, 0.8]), samples_per_segment=40)
    for k in range(0, len(t), 17):
        qdot = np.array(model.dynamics(q[k], u(t[k]))).ravel()
        assert _three_link_momentum(model.parameter_values, q[k], qdot) == \
            pytest.approx(0.05, abs=1e-12)


def test_three_link_with_a_massless_third_link_is_the_src_arm():
    """With r0 = 0, point-mass links and m3 = 0 the constraint coefficients of phi', theta1',
    theta2' are the SRC's K, M, N of (21) (derived), and theta3' drops out."""
    src = build_model("src_manipulator")
    P = {k: v for k, v in src.parameter_values.items()}
    three = build_model("three_link", {**{k: P[k] for k in ("M", "m1", "m2", "l1", "l2", "d1",
                                                            "d2", "Ib", "p")},
                                       "r0": 0.0, "m3": 0.0, "I1": 0.0, "I2": 0.0, "I3": 0.0})
    for q in np.random.default_rng(3).uniform(-3, 3, (5, 3)):
        G3 = np.array(three.fields(np.append(q, 0.7))[1])
        G2 = np.array(src.fields(q)[1])
        np.testing.assert_allclose(G3[0, :2], G2[0], rtol=1e-12)
        assert abs(G3[0, 2]) < 1e-15
        assert float(three.fields(np.append(q, 0.7))[0][0]) == pytest.approx(
            float(src.fields(q)[0][0]), rel=1e-12)


def _declaring_feedbacks() -> list[str]:
    """The library models whose files declare feedbacks (only a model file can: the robots'
    URDFs cannot), read from the files: building every model at collection took 1.0 s (0.85
    of it space_arm3's) in every process that collects the suite."""
    import yaml
    return [name for name, path in library().items()
            if path.suffix == ".yaml" and yaml.safe_load(path.read_text()).get("feedbacks")]


@pytest.mark.parametrize("name", _declaring_feedbacks())
def test_declared_feedbacks_are_proved(name):
    assert build_model(name).feedbacks
    for eq in declared(build_model(name)):
        report = check_equivalence(eq, points=50)
        assert report.residual.verdict == "proved", report.line()
