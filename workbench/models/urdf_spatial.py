"""Spatial free-floating robots from URDF: ``model: {urdf: robot.urdf, spatial: true}``.

The URDF (read by :func:`workbench.models.urdf.parse`) must be a tree of links joined by
revolute or continuous joints with any axes and origins (xyz, rpy), rooted at the
free-floating base, plus fixed joints, which are merged into their parent (masses added,
centres and inertias combined by the parallel-axis theorem; their frames kept, so a tool
frame can be the end effector).  Refused, each with the joint named: prismatic, planar and
floating joints, mimic joints, links with two parents, links the base does not reach, a
second root, non-finite or negative masses and inertias that are not symmetric positive
semidefinite.  Inertias are rotated by the inertial origin's rpy.

Options: ``base`` (the root link, checked), ``end_effector`` (a link or merged frame;
default: the one leaf, whose frame origin is the tip), ``momentum`` (the angular momentum
[Lx, Ly, Lz] about the centre of mass, inertial frame, default 0).  The system is built by
:func:`workbench.models.free_floating.free_floating_system`: the state is the base
attitude (qw, qx, qy, qz) and the joint angles (named as the joints), the controls their
rates; the parameters are every nonzero number of the tree's dynamics (masses, centres,
inertias, joint translations; see :func:`~workbench.models.free_floating.free_floating_system`)
and ``Lx, Ly, Lz``; the revolute joints' ``<limit>`` become the model's ``limits`` (state
bounds of its problems).
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..inputs.errors import ProblemError
from ..inputs.reading import read_text
from ..inputs.validation import check_keys, vector
from .free_floating import Body, Joint, free_floating_system
from .urdf import end_effector, joint_limits, parse, tree

SPATIAL_OPTIONS = ("urdf", "spatial", "base", "end_effector", "momentum")


def _finite(values, what: str, at: str) -> np.ndarray:
    array = np.asarray(values, float)
    if not np.all(np.isfinite(array)):
        raise ProblemError(f"{at}: {what} is not finite; give numbers")
    return array


def _pose(origin, at: str) -> np.ndarray:
    pose = np.eye(4) if origin is None else _finite(origin, "the origin", at)
    if pose.shape != (4, 4):
        raise ProblemError(f"{at}: the origin is not a pose (xyz and rpy)")
    return pose


def _body(link, at: str) -> Body:
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return Body(link.name, 0.0, np.zeros(3), np.zeros((3, 3)))
    mass = float(inertial.mass)
    if not (math.isfinite(mass) and mass >= 0):
        raise ProblemError(f"{at}: mass {mass!r}; masses must be finite and >= 0")
    origin = _pose(inertial.origin, at)
    inertia = _finite(inertial.inertia if inertial.inertia is not None else np.zeros((3, 3)),
                      "the inertia", at)
    inertia = origin[:3, :3] @ inertia @ origin[:3, :3].T
    if not np.allclose(inertia, inertia.T, atol=1e-12) or \
            np.linalg.eigvalsh(0.5 * (inertia + inertia.T)).min() < -1e-12 * max(
                1.0, float(np.abs(inertia).max())):
        raise ProblemError(f"{at}: the inertia is not symmetric positive semidefinite")
    return Body(link.name, mass, origin[:3, 3].copy(), inertia)


def _merged(host: Body, body: Body, pose: np.ndarray) -> Body:
    """``body`` (at ``pose`` in the host's frame) added to ``host``: one rigid body."""
    if body.mass == 0:
        return host
    R, t = pose[:3, :3], pose[:3, 3]
    com = R @ body.com + t
    mass = host.mass + body.mass
    centre = (host.mass * host.com + body.mass * com) / mass

    def shifted(inertia, m, c):
        d = c - centre
        return inertia + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    inertia = shifted(host.inertia, host.mass, host.com) + \
        shifted(R @ body.inertia @ R.T, body.mass, com)
    return Body(host.name, mass, centre, inertia)


def load_spatial_urdf(path: str | Path, options: Mapping[str, Any], where: str = "model"):
    """The :class:`~workbench.models.base.ControlAffineSystem` of a spatial URDF."""
    check_keys(options, SPATIAL_OPTIONS, where, required=("urdf",))
    path = Path(path)
    at0 = f"{where}.urdf ({path.name})"
    robot = parse(read_text(path, f"{where}.urdf"), at0)
    links, children, _, root = tree(robot, options.get("base"), where, at0, "spatial")
    bodies = {n: _body(links[n], f"{at0}: link {n!r}") for n in links}
    base_box = _base_box(links[root], bodies[root])        # of the base link alone
    host = {root: (root, np.eye(4))}         # link -> (the body it is part of, its pose there)
    joints, order, seen = [], [root], {root}
    stack = list(reversed(children[root]))
    while stack:                   # depth first in the file's order: parents before children
        j = stack.pop()
        if j.child in seen:
            raise ProblemError(f"{at0}: joint {j.name!r} closes a loop; a URDF is a tree")
        seen.add(j.child)
        origin = _pose(j.origin, f"{at0}: joint {j.name!r}")
        owner, pose = host[j.parent]
        if j.type == "fixed":
            host[j.child] = (owner, pose @ origin)
            bodies[owner] = _merged(bodies[owner], bodies[j.child], pose @ origin)
        else:
            axis = _finite(j.axis if j.axis is not None else [1, 0, 0], "the axis",
                           f"{at0}: joint {j.name!r}")
            if axis.shape != (3,) or np.linalg.norm(axis) < 1e-12:
                raise ProblemError(f"{at0}: joint {j.name!r}: the axis must be a nonzero "
                                   f"3-vector")
            joints.append(Joint(_identifier(j.name), owner, j.child, pose @ origin,
                                axis / np.linalg.norm(axis)))
            host[j.child] = (j.child, np.eye(4))
            order.append(j.child)
        stack.extend(reversed(children[j.child]))
    if len(seen) != len(links):
        lost = sorted(set(links) - seen)
        raise ProblemError(f"{at0}: link {lost[0]!r} cannot be reached from the base; a URDF is "
                           f"one tree")
    if not joints:
        raise ProblemError(f"{at0}: no revolute joint; nothing to actuate")
    names_used = [j.name for j in joints]
    if len(set(names_used)) != len(names_used) or set(names_used) & {"qw", "qx", "qy", "qz"}:
        raise ProblemError(f"{at0}: joint names must be unique and not qw, qx, qy, qz")
    tip = end_effector(options.get("end_effector"), [n for n in links if not children[n]],
                       links, where)
    frames = {n: host[n] for n in links if host[n][0] != n}
    total = sum(bodies[n].mass for n in order)
    if not total > 0:
        raise ProblemError(f"{at0}: the robot has no mass")
    model = free_floating_system(
        str(robot.name or path.stem), bodies[root], {n: bodies[n] for n in order[1:]}, joints,
        (tip, np.zeros(3)), frames,
        description=f"free-floating spatial robot from {path.name} (base {root}, "
                    f"{len(joints)} joints, centre of mass at rest)", source=str(path),
        base_box=base_box)
    L = vector(options.get("momentum", [0, 0, 0]), 3, f"{where}.momentum", "[Lx, Ly, Lz]")
    limits = {_identifier(j.name): b for j in robot.joints if (b := joint_limits(j))}
    return replace(model, limits=limits).with_parameters({"Lx": L[0], "Ly": L[1], "Lz": L[2]})


def _identifier(name: str) -> str:
    out = re.sub(r"\W", "_", name)
    return out if out and not out[0].isdigit() else f"_{out}"


def _base_box(link, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """The box that draws the base, (edges (3,), pose (4 x 4) in the base frame): the base
    link's first box visual (its size and origin); otherwise the box of uniform density with
    the base's mass and inertia (principal moments I_1, I_2, I_3 about the centre of mass:
    edge a_i = sqrt(6 (I_j + I_k - I_i) / m)), along its principal axes at its centre of
    mass; a cube of 0.5 m edge at the origin for a base without mass or inertia."""
    for visual in getattr(link, "visuals", None) or []:
        box = getattr(getattr(visual, "geometry", None), "box", None)
        if box is not None and box.size is not None:
            pose = np.eye(4) if visual.origin is None else np.asarray(visual.origin, float)
            return np.asarray(box.size, float), pose
    moments, axes = np.linalg.eigh(0.5 * (body.inertia + body.inertia.T))
    edges = np.sqrt(np.maximum(6 * (moments.sum() - 2 * moments) / body.mass, 0.0)) \
        if body.mass > 0 else np.zeros(3)
    if not edges.max() > 0:
        return np.full(3, 0.5), np.eye(4)
    pose = np.eye(4)
    pose[:3, :3] = axes * np.sign(np.linalg.det(axes))          # a rotation
    pose[:3, 3] = body.com
    return np.maximum(edges, 0.02 * edges.max()), pose
