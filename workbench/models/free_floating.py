"""Free-floating spatial robots: a tree of revolute joints on a free base whose attitude
changes as the arm moves, the spatial form of (19) -> (21).

With no external forces the linear momentum is conserved (the system's centre of mass is
taken at rest at the origin) and so is the angular momentum L about it (inertial frame).
In the base frame, with d_i(theta) the centre of mass of body i relative to the system's
(all bodies, the base included), R_i its rotation and I_i its inertia about its centre,

    R^T L = H_b(theta) omega_b + H_bt(theta) theta',
    H_b  = sum_i  R_i I_i R_i^T + m_i [d_i]x^T [d_i]x,
    H_bt = sum_i  R_i I_i R_i^T J_w,i + m_i [d_i]x J_d,i,

J_w,i the base-frame Jacobian of body i's angular velocity relative to the base and
J_d,i = dd_i/dtheta.  So the associated system (2) with u = theta' is

    q_att' = 1/2 q_att (x) (0, omega_b),   omega_b = H_b^-1 (R(q_att)^T L - H_bt u),
    theta' = u,

a drift 1/2 Xi(q) H_b^-1 R^T L that vanishes for L = 0.  The state is the base attitude as
a unit quaternion (global, no singular chart; its norm is a first integral of the flow)
followed by the joint angles.  The base position follows from the fixed centre of mass,
r_b = -R p_bar, and is an output, as is the end effector.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import ControlAffineSystem, parameter_symbols, symbols
from .spatial import (attitude_angle, axis_angle, from_matrix, quaternion_matrix,
                      quaternion_product, quaternion_rate, skew)

QUATERNION = ("qw", "qx", "qy", "qz")


@dataclass(frozen=True)
class Body:
    """A rigid body: mass, centre of mass and inertia about it, both in the body's frame."""
    name: str
    mass: float
    com: np.ndarray              # (3,)
    inertia: np.ndarray          # (3, 3), symmetric positive semidefinite


@dataclass(frozen=True)
class Joint:
    """A revolute joint: the child's frame is the parent's moved by ``origin`` (4 x 4) and
    turned by the joint angle about ``axis`` (unit, in the joint frame)."""
    name: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray


def _inverse3(H: ca.SX) -> ca.SX:
    """The inverse of a symbolic 3 x 3 matrix by its adjugate (exact, small)."""
    c = [[H[(i + 1) % 3, (j + 1) % 3] * H[(i + 2) % 3, (j + 2) % 3]
          - H[(i + 1) % 3, (j + 2) % 3] * H[(i + 2) % 3, (j + 1) % 3] for i in range(3)]
         for j in range(3)]
    adj = ca.vertcat(*[ca.horzcat(*row) for row in c])
    det = H[0, 0] * c[0][0] + H[0, 1] * c[0][1] + H[0, 2] * c[0][2]
    return adj / det


def free_floating_system(name: str, base: Body, bodies: dict[str, Body], joints: list[Joint],
                         end_effector: tuple[str, np.ndarray], frames: dict | None = None,
                         description: str = "", source: str = "python",
                         base_box: tuple | None = None) -> ControlAffineSystem:
    """The associated system of a free-floating tree (see the module docstring).

    Parameters
    ----------
    base : Body
        The free-floating base.
    bodies : dict
        Link name -> Body of every other link (fixed joints merged beforehand).
    joints : list of Joint
        The revolute joints, parents before children (each child is one of ``bodies``).
    end_effector : (link, point)
        The end effector: a point (3,) in the frame of a link (or of a merged frame: see
        ``frames``).
    frames : dict, optional
        Frame name -> (link, 4 x 4 pose in that link): frames merged into links (tool
        frames of fixed joints), so ``end_effector`` may name them.
    base_box : (edges, pose), optional
        The box that draws the base: its edges (3,) and its pose (4 x 4) in the base frame
        (default: a cube of 0.5 m edge at the base frame's origin).

    Parameters of the model, every nonzero number of the tree's dynamics: ``m_LINK`` for
    every mass (base included); ``cx_LINK, cy_LINK, cz_LINK``, the centre of mass in the
    link's frame; ``Ixx_LINK, Iyy_LINK, Izz_LINK, Ixy_LINK, Ixz_LINK, Iyz_LINK``, the
    inertia about it in the link's frame (after the inertial origin's rpy); ``x_JOINT,
    y_JOINT, z_JOINT``, the joint origin's translation in its parent's frame; and ``Lx, Ly,
    Lz``, the angular momentum about the centre of mass in the inertial frame (default 0).
    Numbers that are zero stay zero (the structure of the tree), and the rotations (the
    origins' rpy, the axes) stay numbers.
    """
    k = len(joints)
    names = [j.name for j in joints]
    state_names = (*QUATERNION, *names)
    q = symbols(state_names)
    att, theta = q[:4], q[4:]
    u = symbols([f"d{n}" for n in names])
    links = [base.name] + [j.child for j in joints]
    every = {base.name: base, **bodies}
    massive = [n for n in links if every[n].mass > 0]
    masses = {n: f"m_{n}" for n in massive}
    values = {masses[n]: float(every[n].mass) for n in massive}
    values.update(_geometry(links, every, joints))
    values.update({"Lx": 0.0, "Ly": 0.0, "Lz": 0.0})
    params = parameter_symbols(list(values))
    p = {key: params[i] for i, key in enumerate(values)}
    mass = {n: p[masses[n]] if n in masses else 0 for n in links}
    L = ca.vertcat(p["Lx"], p["Ly"], p["Lz"])
    com = {n: _vector(p, [f"c{c}_{n}" for c in "xyz"]) for n in links}
    inertia = {n: _inertia(p, n) for n in links}
    offset = {j.name: _vector(p, [f"{c}_{j.name}" for c in "xyz"]) for j in joints}

    # kinematics in the base frame
    R = {base.name: ca.SX.eye(3)}
    turn = {base.name: ca.DM([1, 0, 0, 0])}  # each link's attitude in the base, a quaternion
    pos = {base.name: ca.SX.zeros(3)}
    Jw = {base.name: ca.SX.zeros(3, k)}
    joint_at = {}
    for i, j in enumerate(joints):
        Rp = R[j.parent]
        R0 = ca.DM(j.origin[:3, :3])
        axis = ca.DM(j.axis)
        joint_at[j.child] = pos[j.parent] + ca.mtimes(Rp, offset[j.name])
        pos[j.child] = joint_at[j.child]
        R[j.child] = ca.mtimes(ca.mtimes(Rp, R0), axis_angle(axis, theta[i]))
        half = ca.vertcat(ca.cos(theta[i] / 2), ca.sin(theta[i] / 2) * axis)
        turn[j.child] = quaternion_product(
            quaternion_product(turn[j.parent], ca.DM(from_matrix(j.origin[:3, :3]))), half)
        Jw[j.child] = ca.horzcat(Jw[j.parent][:, :i], ca.mtimes(ca.mtimes(Rp, R0), axis),
                                 Jw[j.parent][:, i + 1:])
    total = sum(mass[n] for n in links)
    centre = {n: pos[n] + ca.mtimes(R[n], com[n]) for n in links}
    pbar = sum(mass[n] * centre[n] for n in links) / total
    Hb, Hbt = ca.SX.zeros(3, 3), ca.SX.zeros(3, k)
    for n in links:
        d = centre[n] - pbar
        Jd = ca.jacobian(d, theta)
        Ib = ca.mtimes([R[n], inertia[n], R[n].T])
        D = skew(d)
        Hb += Ib + mass[n] * ca.mtimes(D.T, D)
        Hbt += ca.mtimes(Ib, Jw[n]) + mass[n] * ca.mtimes(D, Jd)
    Hinv = _inverse3(Hb)
    Ra = quaternion_matrix(att)
    omega_drift = ca.mtimes(Hinv, ca.mtimes(Ra.T, L))
    omega_gain = -ca.mtimes(Hinv, Hbt)                   # omega_b = drift + gain u
    f = ca.vertcat(quaternion_rate(att, omega_drift), ca.SX.zeros(k))
    G = ca.vertcat(ca.mtimes(_xi(att), omega_gain), ca.SX.eye(k))

    # outputs in the inertial frame, the centre of mass at the origin
    frames = dict(frames or {})
    ee_link, ee_point = end_effector
    ee_turn = ca.DM([1, 0, 0, 0])
    if ee_link in frames:
        host, pose = frames[ee_link]
        ee_point = pose[:3, :3] @ np.asarray(ee_point, float) + pose[:3, 3]
        ee_link, ee_turn = host, ca.DM(from_matrix(pose[:3, :3]))
    tip = pos[ee_link] + ca.mtimes(R[ee_link], ca.DM(np.asarray(ee_point, float)))
    r_base = -ca.mtimes(Ra, pbar)
    r_tip = ca.mtimes(Ra, tip - pbar)
    identity = ca.DM([1, 0, 0, 0])
    outputs = {"x_e": r_tip[0], "y_e": r_tip[1], "z_e": r_tip[2],
               "x_b": r_base[0], "y_b": r_base[1], "z_b": r_base[2],
               "attitude": attitude_angle(att, identity)}
    edges, box_pose = base_box if base_box is not None else (np.full(3, 0.5), np.eye(4))
    default = ca.DM(list(values.values()))
    parts = _parts(pos, joint_at, joints, tip, ee_link, np.asarray(edges, float),
                   np.asarray(box_pose, float),
                   lambda e: np.array(ca.evalf(ca.substitute(e, params, default)), float))
    drawing = _side_view(Ra, pbar, parts)
    drawing_3d = _drawing_3d(Ra, pbar, parts)
    units = {n: "rad" for n in names}
    units.update({f"d{n}": "rad/s" for n in names})
    units.update({k_: "m" for k_ in ("x_e", "y_e", "z_e", "x_b", "y_b", "z_b")})
    units["attitude"] = "rad"
    return ControlAffineSystem(
        name=name, q=q, u=u, f_sym=f, G_sym=G, state_names=state_names,
        control_names=tuple(f"d{n}" for n in names), params=params,
        parameter_values=values, description=description, outputs=outputs,
        signs={masses[n]: "positive" for n in massive}, units=units, angles=tuple(names),
        roles={"path": ("x_e", "z_e"), "orientation": "attitude",
               "point": ("x_e", "y_e", "z_e"),
               "tip_orientation": quaternion_product(att, quaternion_product(turn[ee_link],
                                                                             ee_turn))},
        drawing=drawing, drawing_3d=drawing_3d,
        source=source, quaternion=(0, 1, 2, 3))


INERTIA = (("xx", 0, 0), ("yy", 1, 1), ("zz", 2, 2), ("xy", 0, 1), ("xz", 0, 2), ("yz", 1, 2))


def _geometry(links: list[str], every: dict, joints: list) -> dict[str, float]:
    """The nonzero numbers of the tree's geometry and inertias by parameter name (see
    :func:`free_floating_system`)."""
    out = {}
    for n in links:
        body = every[n]
        out.update({f"c{c}_{n}": float(v) for c, v in zip("xyz", body.com) if v != 0})
        out.update({f"I{ij}_{n}": float(body.inertia[a, b]) for ij, a, b in INERTIA
                    if body.inertia[a, b] != 0})
    for j in joints:
        out.update({f"{c}_{j.name}": float(v) for c, v in zip("xyz", j.origin[:3, 3])
                    if v != 0})
    return out


def _vector(p: dict, names: list[str]) -> ca.SX:
    """A 3-vector of parameters, zero where the tree has no parameter."""
    return ca.vertcat(*[p.get(name, 0) for name in names])


def _inertia(p: dict, link: str) -> ca.SX:
    """The symmetric inertia of ``link`` from its parameters ``I.._LINK``."""
    out = ca.SX.zeros(3, 3)
    for ij, a, b in INERTIA:
        value = p.get(f"I{ij}_{link}", 0)
        out[a, b] = out[b, a] = value
    return out


def _xi(att) -> ca.SX:
    """Xi(q) with q (x) (0, w) / 2 = Xi(q) w: the quaternion rate is linear in w."""
    w, x, y, z = att[0], att[1], att[2], att[3]
    return 0.5 * ca.vertcat(ca.horzcat(-x, -y, -z),
                            ca.horzcat(w, -z, y),
                            ca.horzcat(z, w, -x),
                            ca.horzcat(-y, x, w))


def _parts(pos, joint_at, joints, tip, ee_link, edges, box_pose, numeric) -> dict:
    """The robot's parts in the base frame, name -> (list of points, kind): the base box's
    8 corners (corner i at the signs of bits 0, 1, 2 of i along the box's edges), its body
    frame (origin and axis tips, each axis 0.4 of the box's largest edge: seen through the
    box's faces, clear of an arm mounted on a face) and, for each leaf, the chain of links
    from where it leaves the box (:func:`_mount`, at the parameters' values: ``numeric``
    evaluates an expression there) through its joints (the end effector's chain ending at
    the tip)."""
    corners = [ca.DM(box_pose[:3, :3] @ (0.5 * edges * [(-1, 1)[(i >> a) & 1] for a in range(3)])
                     + box_pose[:3, 3]) for i in range(8)]
    size = 0.4 * float(np.max(edges))
    parts = {"base": (corners, "box"),
             "base_frame": ([ca.DM.zeros(3)] + [ca.DM(size * np.eye(3)[:, a]) for a in range(3)],
                            "frame")}
    children = {j.parent for j in joints}
    parents = {j.child: j.parent for j in joints}
    for j in joints:
        if j.child in children and j.child != ee_link:
            continue                                  # an inner link: drawn by its leaf's chain
        chain, link = [], j.child
        while link in joint_at:
            chain.append(joint_at[link])
            link = parents[link]
        chain = list(reversed(chain))
        first = numeric(chain[0]).ravel()                     # a fixed point of the base
        mount = _mount(first, edges, box_pose)
        points = ([] if np.allclose(mount, first) else [ca.DM(mount)]) + chain + \
            ([tip] if j.child == ee_link else [])
        parts[f"arm_{j.child}"] = (points, "chain")
    return parts


def _mount(joint: np.ndarray, edges: np.ndarray, box_pose: np.ndarray) -> np.ndarray:
    """Where the segment from the base frame's origin to an arm's first joint leaves the
    base box (the joint itself if it is inside; the origin if the origin is outside)."""
    R, c = box_pose[:3, :3], box_pose[:3, 3]
    start, step = R.T @ -c, R.T @ joint                  # box coordinates of origin + s joint
    half = 0.5 * edges
    if np.any(np.abs(start) > half + 1e-12):
        return np.zeros(3)
    exits = [(np.sign(d) * h - s0) / d for s0, d, h in zip(start, step, half) if d != 0]
    return min([1.0] + exits) * joint


def _drawing_3d(Ra, pbar, parts) -> dict:
    """The parts in the inertial frame, the centre of mass at the origin: name -> (SX of
    shape (3, k), kind), the model's ``drawing_3d``."""
    return {name: (ca.horzcat(*[ca.mtimes(Ra, p - pbar) for p in points]), kind)
            for name, (points, kind) in parts.items()}


def _side_view(Ra, pbar, parts) -> dict:
    """Side view (x, z) of the robot in the inertial frame: the base as the outline of its
    box's section through its centre parallel to the box's x-z faces, each chain of links
    as a polyline through its joints."""
    drawing = {}
    for name, (points, kind) in _drawing_3d(Ra, pbar, parts).items():
        if kind == "box":
            section = 0.5 * (points[:, [0, 1, 5, 4]] + points[:, [2, 3, 7, 6]])
            drawing[name] = (section[[0, 2], :], True)
        elif kind == "chain":
            drawing[name] = (points[[0, 2], :], False)
    return drawing
