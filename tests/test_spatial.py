"""Spatial free-floating robots (issue 20): the momentum balance checked by Pinocchio along
re-simulated motions of random trees, base rotations of joint loops against an independent
integration of Pinocchio's centroidal map (scipy), plans verified, bad URDFs refused."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from workbench import ProblemError, Status, load_problem, problem_from_dict, solve
from workbench.cli import main
from workbench.dynamics import controls
from workbench.models import build_model, library, load_model
from workbench.models.spatial import rotation_between
from workbench.verification.verify import verify

from conftest import ROOT
from _t4_problems import loaded

pin = pytest.importorskip("pinocchio")
ROBOTS = ROOT / "workbench" / "library" / "robots"


def random_tree(rng, links: int) -> str:
    """A URDF of a random tree: random parents, origins (xyz, rpy), axes, masses, centres,
    inertias (rotated by random rpy) and a fixed tool frame."""
    def vec(a, b, k=3):
        return " ".join(f"{x:.6f}" for x in rng.uniform(a, b, k))

    def inertial():
        A = rng.normal(size=(3, 3))
        I = A @ A.T + 0.05 * np.eye(3)
        return (f"<inertial><origin xyz='{vec(-0.2, 0.2)}' rpy='{vec(-3, 3)}'/>"
                f"<mass value='{rng.uniform(0.5, 5):.4f}'/><inertia ixx='{I[0, 0]:.6f}' "
                f"ixy='{I[0, 1]:.6f}' ixz='{I[0, 2]:.6f}' iyy='{I[1, 1]:.6f}' "
                f"iyz='{I[1, 2]:.6f}' izz='{I[2, 2]:.6f}'/></inertial>")
    parts = [f"<robot name='tree'><link name='base'>{inertial()}</link>"]
    for i in range(1, links + 1):
        parent = "base" if i == 1 else f"l{rng.integers(0, i - 1) if i > 2 else 1}"
        parent = parent if parent != "l0" else "base"
        axis = rng.normal(size=3)
        parts.append(f"<joint name='j{i}' type='revolute'><parent link='{parent}'/>"
                     f"<child link='l{i}'/><origin xyz='{vec(-0.5, 0.5)}' rpy='{vec(-3, 3)}'/>"
                     f"<axis xyz='{' '.join(f'{a:.6f}' for a in axis / np.linalg.norm(axis))}'/>"
                     f"<limit lower='-3' upper='3' effort='1' velocity='1'/></joint>"
                     f"<link name='l{i}'>{inertial()}</link>")
    parts.append(f"<joint name='tool' type='fixed'><parent link='l{links}'/><child link='tip'/>"
                 f"<origin xyz='{vec(-0.3, 0.3)}' rpy='{vec(-1, 1)}'/></joint><link name='tip'>"
                 f"{inertial()}</link></robot>")
    return "".join(parts)


def pinocchio_state(model, q, qdot, rb_rate):
    """Pinocchio's free-flyer configuration and velocity of an nhplan state."""
    w, x, y, z = q[:4]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    a, b = np.array([w, -x, -y, -z]), qdot[:4]
    omega = 2 * (a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:]))     # body frame
    out = model.output_function(q=q)
    pos = np.array([float(out[k]) for k in ("x_b", "y_b", "z_b")])
    return np.r_[pos, x, y, z, w, q[4:]], np.r_[R.T @ rb_rate, omega, qdot[4:]]


def momentum_along(path, options, seed, T=4.0):
    """The largest |linear momentum| and |angular momentum - L| that Pinocchio computes
    along nhplan's re-simulated motion, and the largest | |q_att| - 1 |."""
    import casadi as ca
    rng = np.random.default_rng(seed)
    L = np.asarray(options.get("momentum", [0, 0, 0]), float)
    model = load_model(path, {"spatial": True, **options})
    # no joint limits, a given initial control: neither margins nor a Gramian to compute
    problem_data = {"model": {"urdf": str(path), "spatial": True, **options}, "horizon": T,
                    "constraints": {"joint_limits": False},
                    "initial_control": {"constant": [0.0] * model.m}}
    q0 = np.r_[1, 0, 0, 0, rng.uniform(-1, 1, model.m)]
    problem = problem_from_dict({**problem_data, "start": q0.tolist(), "goal": q0.tolist()})
    model = problem.model
    u = controls.fourier(T, rng.uniform(-0.4, 0.4, model.m), rng.uniform(-0.4, 0.4, (model.m, 2)),
                         rng.uniform(-0.4, 0.4, (model.m, 2)))
    v = verify(problem, u)
    rb = ca.vertcat(*[model.substitute_parameters(model.outputs[k]) for k in ("x_b", "y_b", "z_b")])
    rb_rate = ca.Function("rb", [model.q, model.u], [ca.mtimes(ca.jacobian(rb, model.q), model.rhs)])
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data = pm.createData()
    assert list(pm.names[2:]) == list(model.state_names[4:])
    worst = np.zeros(3)
    for t, q in zip(v.t[::7], v.q[::7]):
        ut = u(t)
        qdot = np.array(model.dynamics(q, ut)).ravel()
        qp, vp = pinocchio_state(model, q, qdot, np.array(rb_rate(q, ut)).ravel())
        h = pin.computeCentroidalMomentum(pm, data, qp, vp)
        worst = np.maximum(worst, [np.abs(h.linear).max(), np.abs(h.angular - L).max(),
                                   abs(np.linalg.norm(q[:4]) - 1)])
    return worst


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_trees_conserve_momentum_as_pinocchio_computes_it(tmp_path, seed):
    rng = np.random.default_rng(seed)
    path = tmp_path / "tree.urdf"
    path.write_text(random_tree(rng, links=3 + seed % 3))
    L = rng.uniform(-0.3, 0.3, 3).tolist() if seed != 1 else [0, 0, 0]
    linear, angular, unit = momentum_along(path, {"momentum": L, "end_effector": "tip"}, seed)
    assert linear < 1e-10 and angular < 1e-10 and unit < 1e-10


@pytest.mark.parametrize("name", ["space_arm3", "space_iiwa14"])
def test_library_robots_conserve_momentum(name):
    linear, angular, unit = momentum_along(ROBOTS / f"{name}.urdf", {"momentum": [0.05, -0.1, 0.02]}, 7)
    assert linear < 1e-10 and angular < 1e-10 and unit < 1e-10


def pinocchio_attitude(path, q0, control, T):
    """The base attitude at T by an integration independent of nhplan's model: the base
    velocity from Pinocchio's centroidal map with zero momentum, scipy's DOP853, one
    integration per segment of the control (smooth there: no step straddles a jump)."""
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data = pm.createData()
    k = pm.nv - 6

    def rate(s, thetadot):
        pos, quat, theta = s[:3], s[3:7] / np.linalg.norm(s[3:7]), s[7:]
        qp = np.r_[pos, quat[1:], quat[0], theta]
        A = pin.computeCentroidalMap(pm, data, qp)
        vb = np.linalg.solve(A[:, :6], -A[:, 6:] @ thetadot)
        R = pin.Quaternion(quat[0], *quat[1:]).toRotationMatrix()
        w = vb[3:]
        qw, qv = quat[0], quat[1:]
        qdot = 0.5 * np.r_[-qv @ w, qw * w + np.cross(qv, w)]
        return np.r_[R @ vb[:3], qdot, thetadot]
    end = np.r_[np.zeros(3), q0[:4], q0[4:]]
    assert k == len(q0) - 4 and control.T == pytest.approx(T, rel=1e-12)
    for a, b in zip(control.breakpoints[:-1], control.breakpoints[1:]):
        inside = np.nextafter(b, a)               # u(b) is the next segment's value
        sol = solve_ivp(lambda t, s: rate(s, control(min(t, inside))), (a, b), end,
                        method="DOP853", rtol=1e-11, atol=1e-12)
        end = sol.y[:, -1]
    return end[3:7] / np.linalg.norm(end[3:7])


def test_a_joint_loop_turns_the_base_as_pinocchio_says(tmp_path, capsys):
    """nhplan simulate's base rotation of a joint loop equals an independent integration to
    1e-6 relative (and the joints come back)."""
    problem = tmp_path / "loop.yaml"
    problem.write_text("model: {name: space_arm3}\nhorizon: 10\nstart: [1, 0, 0, 0, 0, 0.5, 1.0]\n"
                       "goal: [1, 0, 0, 0, 0, 0.5, 1.0]\ninitial_control: {fourier: {constant: "
                       "[0, 0, 0], cosines: [[0.3], [0], [0.4]], sines: [[0], [0.5], [0]]}}\n")
    assert main(["simulate", str(problem), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "base rotation" in printed and (tmp_path / "out" / "trajectories.csv").is_file()
    pb = load_problem(problem)
    v = verify(pb, pb.initial_control)
    ours = rotation_between(v.q[0, :4], v.q[-1, :4])
    theirs = rotation_between(v.q[0, :4], pinocchio_attitude(ROBOTS / "space_arm3.urdf", pb.q0,
                                                            pb.initial_control, pb.T))
    assert ours[0] > 1e-3                                   # the loop does turn the base
    assert ours[0] == pytest.approx(theirs[0], rel=1e-6)
    np.testing.assert_allclose(ours[1], theirs[1], atol=1e-6)
    assert f"{ours[0]:.9g}" in printed
    np.testing.assert_allclose(v.q[-1, 4:], pb.q0[4:], atol=1e-10)


IPOPT_SPATIAL = {"N": 15, "ipopt": {"hessian_approximation": "limited-memory"}}
"""ipopt on the spatial tasks: few intervals (the properties hold on any grid), the
quasi-Newton Hessian of the shipped problems."""


@pytest.fixture(scope="module")
def ipopt_reorientation():
    """ipopt's plan of reorient_arm3 (only read by the tests)."""
    pb = loaded(ROOT / "problems" / "spatial" / "reorient_arm3.yaml")
    return pb, solve(pb, "ipopt", IPOPT_SPATIAL)


def test_ipopt_reorients_the_spacecraft_with_the_joints_back(ipopt_reorientation):
    """10 degrees about x by joint cycles: verified to the attitude angle, and an independent
    integration of the plan's joint rates reaches the goal attitude."""
    pb, r = ipopt_reorientation
    assert r.success, r.message
    assert r.endpoint_error <= pb.tolerance
    reached = pinocchio_attitude(ROBOTS / "space_arm3.urdf", pb.q0, r.control, pb.T)
    angle, _ = rotation_between(pb.qd[:4], reached)
    assert angle < 1e-6
    assert not any("Gramian" in w for w in r.warnings)     # (12) on the attitude's tangent


def test_the_sinusoid_says_it_does_not_apply():
    pb = loaded(ROOT / "problems" / "spatial" / "reorient_arm3.yaml")
    r = solve(pb, "sinusoid")
    assert r.status is Status.NOT_APPLICABLE and "declares no feedback" in r.message


def test_the_lji_reorients_the_spacecraft_in_the_lie_algebra():
    """The LJI on the goal residual (joints, vec(qd* (x) q)): reorient_arm3 (its joint
    limits as constraints) verified by the driver; an integration of the plan's joint rates
    independent of nhplan's model reaches the goal attitude, the joints come back, the
    quaternion stays unit, and each step's Gramian E W E^T had full rank n - 1."""
    pb = loaded(ROOT / "problems" / "spatial" / "reorient_arm3.yaml")
    r = solve(pb, "lji", {"N": 20, "verbose": False}, yardstick=False)
    assert r.success and r.endpoint_error <= pb.tolerance, r.message
    reached = pinocchio_attitude(ROBOTS / "space_arm3.urdf", pb.q0, r.control, pb.T)
    angle, _ = rotation_between(pb.qd[:4], reached)
    assert angle < 1e-6
    q = r.verification.q
    np.testing.assert_allclose(q[-1, 4:], pb.q0[4:], atol=1e-8)
    assert np.abs(np.linalg.norm(q[:, :4], axis=1) - 1).max() < 1e-10
    assert not any("Gramian" in w for w in r.warnings)


def test_lji_energy_finds_ipopts_minimum_energy_reorientation(ipopt_reorientation):
    """Without joint limits (the LJI's free homotopy and its null-space energy descent),
    lji_energy's verified energy is ipopt's on the same task within 2 %: ipopt's plan under
    the joint limits, which it keeps by 0.28 rad and more (inactive inequalities: the
    constrained minimum is a local minimum without them, the same 1.18336 measured)."""
    data = yaml.safe_load((ROOT / "problems" / "spatial" / "reorient_arm3.yaml").read_text())
    pb = problem_from_dict({**data, "constraints": {"joint_limits": False}})
    lji = solve(pb, "lji_energy", {"N": 20, "verbose": False}, yardstick=False)
    # ipopt's piecewise-constant controls: its energy exceeds the minimum by O(1/N^2),
    # 1.1 % at N = 15 (0.4 % at N = 25)
    _, ipopt = ipopt_reorientation
    assert min(m["margin"] for m in ipopt.verification.margins) > 0.1
    assert lji.success and ipopt.success, (lji.message, ipopt.message)
    assert lji.verification.energy == pytest.approx(ipopt.verification.energy, rel=0.02)
    assert np.abs(np.linalg.norm(lji.verification.q[:, :4], axis=1) - 1).max() < 1e-10


def test_a_start_quaternion_off_the_unit_sphere_is_refused():
    with pytest.raises(ProblemError, match=r"^start: the attitude quaternion \(qw, qx, qy, qz\) must have unit norm"):
        problem_from_dict({"model": {"name": "space_arm3"}, "horizon": 5,
                           "start": [1, 0.1, 0, 0, 0, 0, 0], "goal": [1, 0, 0, 0, 0, 0, 0]})


def test_q_and_minus_q_are_the_same_goal():
    pb = problem_from_dict({"model": {"name": "space_arm3"}, "horizon": 5,
                            "start": [1, 0, 0, 0, 0, 0.5, 1], "goal": [-1, 0, 0, 0, 0, 0.5, 1]})
    v = verify(pb, controls.fourier(5.0, [0, 0, 0]))
    assert v.endpoint_error == pytest.approx(0.0, abs=1e-12)


BAD = {
    "prismatic": ("<joint name='j' type='prismatic'><parent link='b'/><child link='c'/>"
                  "<axis xyz='1 0 0'/><limit lower='0' upper='1' effort='1' velocity='1'/></joint>",
                  "a prismatic joint cannot be represented; the spatial"),
    "two roots": ("<link name='d'><inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' "
                  "iyy='1' iyz='0' izz='1'/></inertial></link>"
                  "<joint name='j' type='revolute'><parent link='b'/><child link='c'/><axis "
                  "xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>",
                  "trees"),
    "mimic": ("<joint name='j' type='revolute'><parent link='b'/><child link='c'/><axis "
              "xyz='0 0 1'/><mimic joint='j'/><limit lower='-1' upper='1' effort='1' "
              "velocity='1'/></joint>", "mimic"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_urdfs_the_spatial_model_cannot_take_are_refused_by_name(tmp_path, case):
    joint, message = BAD[case]
    body = ("<inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' "
            "izz='1'/></inertial>")
    path = tmp_path / "robot.urdf"
    path.write_text(f"<robot name='r'><link name='b'>{body}</link><link name='c'>{body}</link>"
                    f"{joint}</robot>")
    with pytest.raises(ProblemError, match=message):
        problem_from_dict({"model": {"urdf": str(path), "spatial": True}, "horizon": 1,
                           "start": [1, 0, 0, 0, 0], "goal": [1, 0, 0, 0, 0]})


def test_the_library_lists_the_spatial_robots():
    assert {"space_arm3", "space_iiwa14"} <= set(library())
    model = build_model("space_iiwa14")
    assert model.n == 11 and model.m == 7 and model.quaternion == (0, 1, 2, 3)
    assert sum(v for k, v in model.parameter_values.items() if k.startswith("m_")) == \
        pytest.approx(400 + 6.404 + 7.89 + 2.54 + 4.82 + 1.76 + 2.5 + 0.42)


def test_an_end_effector_keep_out_sphere_is_honoured(ipopt_reorientation):
    """The sphere sits where the unconstrained plan's tool passes; the constrained plan,
    started from that plan, goes around it, and the verification's margin is the true
    distance (squared) outside."""
    from dataclasses import replace
    pb = loaded(ROOT / "problems" / "spatial" / "keep_out_arm3.yaml")
    _, unconstrained = ipopt_reorientation
    (inside,) = [m for m in verify(pb, unconstrained.control).margins
                 if m["constraint"] == "antenna"]     # the URDF's joint limits are the rest
    assert inside["margin"] < -0.005
    # at the margin 1e-3 at once (from 1e-4 the verification finds the tool inside between
    # the points and ipopt solves again at 1e-3)
    r = solve(replace(pb, initial_control=unconstrained.control), "ipopt",
              {**IPOPT_SPATIAL, "constraint_margin": 1e-3})
    assert r.success, r.message
    (m,) = [m for m in r.verification.margins if m["constraint"] == "antenna"]
    tr = r.trajectory
    c = np.array([0.456, 0.006, -0.064])
    dense = ((tr["x_e"] - c[0]) ** 2 + (tr["y_e"] - c[1]) ** 2 + (tr["z_e"] - c[2]) ** 2
             - 0.1 ** 2)
    assert m["margin"] >= -pb.constraints.tolerance and m["margin"] <= dense.min() + 1e-12


def _two_link_urdf(values: dict) -> str:
    """A base and two links, the numbers of their geometry and inertias from ``values``."""
    v = values
    return (f"<robot name='two'><link name='base'><inertial><origin xyz='0 0 0'/>"
            f"<mass value='50'/><inertia ixx='8' ixy='0' ixz='0' iyy='9' iyz='0' izz='10'/>"
            f"</inertial></link>"
            f"<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
            f"<origin xyz='0 0 {v['z_j1']}'/><axis xyz='0 0 1'/></joint>"
            f"<link name='l1'><inertial><origin xyz='0 0 {v['cz_l1']}'/><mass value='3'/>"
            f"<inertia ixx='{v['Ixx_l1']}' ixy='{v['Ixy_l1']}' ixz='0' iyy='0.2' iyz='0' "
            f"izz='0.1'/></inertial></link>"
            f"<joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/>"
            f"<origin xyz='{v['x_j2']} 0 0.4'/><axis xyz='0 1 0'/></joint>"
            f"<link name='l2'><inertial><origin xyz='{v['cx_l2']} 0 0'/><mass value='2'/>"
            f"<inertia ixx='0.05' ixy='0' ixz='0' iyy='0.3' iyz='0' izz='0.3'/></inertial>"
            f"</link></robot>")


def test_the_urdfs_geometry_and_inertias_are_parameters(tmp_path):
    """Every nonzero number of the tree is a parameter: the model of one URDF with some of
    them changed has the dynamics of the model of the URDF that has the changed numbers."""
    first = {"z_j1": 0.6, "cz_l1": 0.25, "Ixx_l1": 0.2, "Ixy_l1": 0.01, "x_j2": 0.3,
             "cx_l2": 0.35}
    other = {"z_j1": 0.7, "cz_l1": 0.2, "Ixx_l1": 0.25, "Ixy_l1": -0.02, "x_j2": 0.45,
             "cx_l2": 0.3}
    paths = []
    for k, values in enumerate((first, other)):
        paths.append(tmp_path / f"two_{k}.urdf")
        paths[-1].write_text(_two_link_urdf(values))
    a = load_model(paths[0], {"spatial": True})
    assert set(first) | {"m_base", "m_l1", "m_l2", "z_j2", "Ixx_base"} <= set(a.parameter_values)
    assert "y_j2" not in a.parameter_values and "cx_l1" not in a.parameter_values   # zeros
    changed = a.with_parameters(other)
    b = load_model(paths[1], {"spatial": True})
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = np.r_[rng.normal(size=4), rng.uniform(-2, 2, 2)]
        q[:4] /= np.linalg.norm(q[:4])
        for x, y in zip(changed.fields(q), b.fields(q)):
            np.testing.assert_allclose(np.array(x), np.array(y), rtol=1e-12, atol=1e-14)
        assert np.abs(np.array(a.fields(q)[1]) - np.array(b.fields(q)[1])).max() > 1e-3
