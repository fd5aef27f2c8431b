"""Spatial algebra for the free-floating models: rotations and unit quaternions in CasADi.

Every function works on CasADi SX (symbolic) and DM / numpy arrays (numbers) alike.
Conventions: a quaternion is (w, x, y, z) with w the scalar part; R(q) maps body
coordinates to inertial ones; URDF's rpy is R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def skew(v) -> ca.SX:
    """[v]x with [v]x w = v x w."""
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]),
                      ca.horzcat(v[2], 0, -v[0]),
                      ca.horzcat(-v[1], v[0], 0))


def axis_angle(axis, angle) -> ca.SX:
    """The rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    K = skew(axis)
    return ca.SX.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * ca.mtimes(K, K)


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's rpy as a rotation matrix, Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def quaternion_matrix(q) -> ca.SX:
    """R(q) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def quaternion_product(a, b):
    """a (x) b, the quaternion of the rotation R(a) R(b)."""
    aw, av = a[0], ca.vertcat(a[1], a[2], a[3])
    bw, bv = b[0], ca.vertcat(b[1], b[2], b[3])
    return ca.vertcat(aw * bw - ca.dot(av, bv), aw * bv + bw * av + ca.cross(av, bv))


def conjugate(q):
    return ca.vertcat(q[0], -q[1], -q[2], -q[3])


def quaternion_rate(q, omega_body):
    """q' = q (x) (0, omega) / 2, omega the angular velocity in body coordinates."""
    return 0.5 * quaternion_product(q, ca.vertcat(0, omega_body))


def attitude_residual(q, q_goal):
    """The vector part of q_goal* (x) q: zero exactly where q = +-q_goal (the same attitude),
    smooth, and of norm sin(angle / 2) for a rotation by ``angle`` between them."""
    e = quaternion_product(conjugate(q_goal), q)
    return ca.vertcat(e[1], e[2], e[3])


def attitude_angle(q, q_goal):
    """The angle of the rotation from q_goal to q, in [0, pi] (the log map's norm; q and -q
    give the same angle)."""
    e = quaternion_product(conjugate(q_goal), q)
    return 2 * ca.atan2(ca.norm_2(ca.vertcat(e[1], e[2], e[3])), ca.fabs(e[0]))


def rotation_between(q_a, q_b) -> tuple[float, np.ndarray]:
    """(angle in [0, pi], unit axis) of the rotation from attitude q_a to q_b, the axis in
    q_a's body frame: q_b = q_a (x) (cos(angle/2), sin(angle/2) axis)."""
    e = np.array(ca.DM(quaternion_product(conjugate(ca.DM(q_a)), ca.DM(q_b)))).ravel()
    if e[0] < 0:
        e = -e                                    # q and -q are the same attitude
    norm = float(np.linalg.norm(e[1:]))
    angle = 2 * float(np.arctan2(norm, e[0]))
    return angle, (e[1:] / norm if norm > 0 else np.array([1.0, 0.0, 0.0]))


def from_axis_angle(axis, angle: float) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation by ``angle`` about ``axis``."""
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of URDF's rpy."""
    def half(axis, a):
        return from_axis_angle(axis, a)
    q = np.array(ca.DM(quaternion_product(half([0, 0, 1], yaw), quaternion_product(
        half([0, 1, 0], pitch), half([1, 0, 0], roll))))).ravel()
    return q


def from_matrix(R) -> np.ndarray:
    """The unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (Shepperd's method:
    from the largest of the four squared components, so it is accurate for every angle)."""
    R = np.asarray(R, float)
    squares = np.array([1 + np.trace(R), 1 + R[0, 0] - R[1, 1] - R[2, 2],
                        1 - R[0, 0] + R[1, 1] - R[2, 2], 1 - R[0, 0] - R[1, 1] + R[2, 2]])
    k = int(np.argmax(squares))
    s = 2 * np.sqrt(squares[k])
    cross = (R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    if k == 0:
        q = np.array([s / 4, cross[0] / s, cross[1] / s, cross[2] / s])
    elif k == 1:
        q = np.array([cross[0] / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif k == 2:
        q = np.array([cross[1] / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s])
    else:
        q = np.array([cross[2] / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4])
    return q if q[0] >= 0 else -q
