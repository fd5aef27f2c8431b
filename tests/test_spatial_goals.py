"""End-effector pose goals of spatial robots (issue 20): the reached tip pose checked by
Pinocchio's forward kinematics of the same URDF, the schema's refusals, the state goal
written by parts equal to the list, and a pose goal through ``nhplan solve`` and
``nhplan compare``."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from workbench import ProblemError, problem_from_dict, solve
from workbench.cli import main
from workbench.models.spatial import from_axis_angle

from conftest import ROOT
from _t4_problems import loaded
from _t2_reports import fewer_figures
from test_spatial import random_tree

pin = pytest.importorskip("pinocchio")
ROBOTS = ROOT / "workbench" / "library" / "robots"
EE_POSE = ROOT / "problems" / "spatial" / "ee_pose_arm3.yaml"


def pinocchio_tip(pm, data, q, frame):
    """Pinocchio's pose (position, rotation) of ``frame`` in the inertial frame at the nhplan
    state q: the free flyer at the attitude q[:4] and the joints q[4:], its position such
    that the centre of mass is at the origin (Pinocchio's centerOfMass)."""
    w, x, y, z = q[:4]
    qp = np.r_[0, 0, 0, x, y, z, w, q[4:]]
    qp[:3] = -pin.centerOfMass(pm, data, qp)
    pin.framesForwardKinematics(pm, data, qp)
    pose = data.oMf[pm.getFrameId(frame)]
    return pose.translation.copy(), pose.rotation.copy()


def rotation_angle(R_a, R_b) -> float:
    return float(np.linalg.norm(pin.log3(R_a.T @ R_b)))


def test_the_arm_puts_its_tip_where_pinocchio_says_within_the_attitude_bound():
    """ee_pose_arm3 (the tip at a point, the base within 8 degrees): ipopt and lji_energy
    plan it; Pinocchio's forward kinematics of the end states reach the point within the
    tolerance, the base stays within the bound, the quaternion stays unit, and the LJI's
    minimum energy is ipopt's within 2 % (both on 4 intervals: 0.0378139 and 0.0378137)."""
    pb = loaded(EE_POSE)
    pm = pin.buildModelFromUrdf(str(ROBOTS / "space_arm3.urdf"), pin.JointModelFreeFlyer())
    data = pm.createData()
    wanted = np.array(pb.echo["goal"]["end_effector"]["position"], float)
    energies = {}
    for name, settings in (("ipopt", {"N": 4, "ipopt": {"hessian_approximation":
                                                         "limited-memory"}}),
                           ("lji_energy", {"N": 4, "verbose": False})):
        r = solve(pb, name, settings, yardstick=False)
        assert r.success, r.message
        q = r.verification.q
        position, _ = pinocchio_tip(pm, data, q[-1], "tool")
        assert np.linalg.norm(position - wanted) <= pb.tolerance
        angle = 2 * np.arccos(np.clip(np.abs(q[:, 0]) / np.linalg.norm(q[:, :4], axis=1), -1, 1))
        assert angle.max() <= np.radians(8) + 1e-6
        assert np.abs(np.linalg.norm(q[:, :4], axis=1) - 1).max() < 1e-10
        energies[name] = r.verification.energy
    assert energies["lji_energy"] == pytest.approx(energies["ipopt"], rel=0.02)


def test_a_full_pose_of_a_tree_that_is_not_planar_is_reached_as_pinocchio_says(tmp_path):
    """A random 3-joint tree (not planar: every pose near its configurations is reachable
    with the base's rotation): the wanted tip pose is Pinocchio's at a target state; the LJI
    plans to it, and Pinocchio's pose at the verified end state is the wanted one within the
    tolerance (position distance and rotation angle combined, as the goal error)."""
    rng = np.random.default_rng(2)
    path = tmp_path / "tree.urdf"
    path.write_text(random_tree(rng, 3))
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data = pm.createData()
    theta0 = rng.uniform(-1, 1, 3)
    target = np.r_[from_axis_angle(rng.normal(size=3), 0.1), theta0 + rng.uniform(-0.4, 0.4, 3)]
    position, R = pinocchio_tip(pm, data, target, "tip")
    quat = pin.Quaternion(R)
    pb = problem_from_dict({
        "model": {"urdf": str(path), "spatial": True, "end_effector": "tip"}, "horizon": 4,
        "start": [1, 0, 0, 0, *theta0], "constraints": {"joint_limits": False},
        "goal": {"end_effector": {"position": position.tolist(),
                                  "orientation": {"quaternion": [quat.w, quat.x, quat.y,
                                                                 quat.z]}}},
        "initial_control": {"fourier": {"constant": [0, 0, 0], "cosines": [[0.3], [0], [-0.3]],
                                        "sines": [[0], [0.3], [0.3]]}}})
    assert pb.goal.kind == "pose" and pb.goal.size == 6
    r = solve(pb, "lji", {"N": 20, "verbose": False}, yardstick=False)
    assert r.success, r.message
    reached, R_reached = pinocchio_tip(pm, data, r.verification.q[-1], "tip")
    gap = np.hypot(np.linalg.norm(reached - position), rotation_angle(R, R_reached))
    assert gap <= pb.tolerance
    assert r.endpoint_error == pytest.approx(gap, abs=1e-9)


def test_attitude_and_every_joint_by_parts_is_the_state_goal():
    base = {"model": {"name": "space_arm3"}, "horizon": 5, "start": [1, 0, 0, 0, 0, 0.5, 1]}
    listed = problem_from_dict({**base, "goal": [np.cos(0.1), np.sin(0.1), 0, 0, 0.2, 0.5, 1]})
    parts = problem_from_dict({**base, "goal": {
        "attitude": {"axis_angle": [1, 0, 0, 0.2]},
        "joints": {"yaw": 0.2, "shoulder": 0.5, "elbow": 1}}})
    assert parts.goal.kind == "state"
    np.testing.assert_allclose(parts.qd, listed.qd, rtol=0, atol=1e-15)
    q = np.r_[from_axis_angle([0, 1, 1], 0.3), 0.1, 0.4, 0.9]
    assert parts.goal.error(q) == pytest.approx(listed.goal.error(q), rel=1e-14)


def test_a_pose_goal_is_met_exactly_at_its_state_and_its_error_is_distance_and_angle():
    pb = loaded(EE_POSE)
    assert pb.goal.error(pb.qd) < 1e-12
    out = pb.model.output_function(q=pb.q0)
    tip = np.array([float(out[k]) for k in ("x_e", "y_e", "z_e")])
    wanted = np.array(pb.goal.parts["position"])
    assert pb.goal.error(pb.q0) == pytest.approx(np.linalg.norm(tip - wanted), rel=1e-12)


BAD_GOALS = {
    "unknown key": ({"end_efector": {"position": [0.5, 0.2, 1.3]}},
                    r"^goal\.end_efector: unknown key.*end_effector"),
    "unknown part": ({"end_effector": {"positon": [0.5, 0.2, 1.3]}},
                     r"^goal\.end_effector\.positon: unknown key.*position"),
    "position length": ({"end_effector": {"position": [0.5, 0.2]}},
                        r"^goal\.end_effector\.position: expected 3 numbers \[x, y, z\], got 2"),
    "zero axis": ({"end_effector": {"orientation": {"axis_angle": [0, 0, 0, 1]}}},
                  r"^goal\.end_effector\.orientation\.axis_angle: the axis \[0, 0, 0\] is zero"),
    "two forms": ({"attitude": {"rpy": [0, 0, 0], "quaternion": [1, 0, 0, 0]}},
                  r"^goal\.attitude: give one of axis_angle, quaternion, rpy"),
    "quaternion norm": ({"attitude": {"quaternion": [1, 0.1, 0, 0]}},
                        r"^goal\.attitude\.quaternion: a quaternion of unit norm, got 1\.00499"),
    "joint name": ({"joints": {"wrist": 0.3}}, r"^goal\.joints\.wrist: unknown key"),
    "empty": ({}, r"^goal: give at least one of end_effector, attitude, joints"),
    "out of reach": ({"end_effector": {"position": [5, 0, 0]}},
                     r"^goal: no configuration of the robot meets it .*; move the goal within"),
}


@pytest.mark.parametrize("case", sorted(BAD_GOALS))
def test_bad_pose_goals_are_refused_by_key(case):
    goal, message = BAD_GOALS[case]
    with pytest.raises(ProblemError, match=message):
        problem_from_dict({"model": {"name": "space_arm3"}, "horizon": 5,
                           "start": [1, 0, 0, 0, 0, 0.5, 1], "goal": goal})


def test_a_pose_goal_of_a_planar_model_is_refused():
    with pytest.raises(ProblemError, match=r"^goal: a mapping .* is a goal of a spatial robot"):
        problem_from_dict({"model": {"name": "src_manipulator"}, "horizon": 5,
                           "start": [0, 0, 0], "goal": {"joints": {"theta1": 0}}})


def test_a_pose_goal_through_solve_and_compare(tmp_path, capsys, monkeypatch):
    """nhplan solve writes the pose goal and a goal state meeting it; nhplan compare plans
    it with every planner that applies (the sinusoid says why not).  ipopt on few
    intervals: it is its own energy yardstick (no second, coarse run)."""
    fewer_figures(monkeypatch, "path")         # the figures: tests/test_spatial_figures.py
    data = yaml.safe_load(EE_POSE.read_text())
    data["solver"] = {"name": "ipopt", "settings": {
        "N": 4, "ipopt": {"hessian_approximation": "limited-memory"}}}
    path = tmp_path / "ee.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["solve", str(path), "--out", str(tmp_path / "solve"), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "to the pose goal end_effector.position [0.5, 0.25, 1.36]" in printed
    result = json.loads((tmp_path / "solve" / "result.json").read_text())
    assert result["success"] and result["problem"]["pose_goal"] == {
        "end_effector": {"position": [0.5, 0.25, 1.36]}}
    pb = problem_from_dict(data)
    assert pb.goal.error(result["problem"]["goal"]) < 1e-12
    assert main(["compare", str(path), "--solvers", "ipopt,sinusoid", "--out",
                 str(tmp_path / "report")]) == 0
    report = capsys.readouterr().out
    assert "| planner | status | verified error to the pose |" in report
    assert "| sinusoid | not_applicable |" in report
    planned = json.loads((tmp_path / "report" / "ipopt" / "result.json").read_text())
    assert planned["success"]
    assert pb.goal.error(planned["metrics"]["verified_endpoint"]) <= pb.tolerance
    assert (tmp_path / "report" / "figures" / "path.png").stat().st_size > 0


def test_a_pose_goal_follows_the_model_of_a_replaced_problem():
    """dataclasses.replace with other masses (the closed loop's estimated model): the tip
    position moves with the centre of mass, and the goal's error is measured on the new
    model's outputs."""
    from dataclasses import replace
    pb = loaded(EE_POSE)
    heavier = pb.model.with_parameters({"m_bus": 150.0})
    moved = replace(pb, model=heavier)
    assert moved.goal.model is heavier and pb.goal.model is pb.model
    out = heavier.output_function(q=pb.qd)
    tip = np.array([float(out[k]) for k in ("x_e", "y_e", "z_e")])
    wanted = np.array(pb.goal.parts["position"])
    assert moved.goal.error(pb.qd) == pytest.approx(np.linalg.norm(tip - wanted), rel=1e-12)
    assert moved.goal.error(pb.qd) > 1e-3
