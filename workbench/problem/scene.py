"""Scenes: several obstacles that a problem names, kept away from the robot's bodies.

A scene file (``problems/scenes/NAME.yaml``), named by a problem as ``scene:
../scenes/NAME.yaml`` (relative to the problem file) or written inline as a mapping::

    name: parallel parking
    obstacles:
      - {name: kerb, polygon: [[-3, -0.9], [3, -0.9], [3, -0.6], [-3, -0.6]]}   # convex
      - {name: bollard, circle: {center: [1.5, 0.6], radius: 0.1}}
      - {name: lamp, sphere: {center: [0.3, 0.2, 0.9], radius: 0.1}}          # arms in space
    bodies: [car]                 # optional: the model's bodies to keep out (default all)
    self_collision: [[link1, link3]]    # optional, planar: pairs of bodies kept apart

Planar scenes have circles and convex polygons, spatial ones spheres.  Every pair (obstacle,
body) becomes one path constraint ``OBSTACLE/BODY`` of the task: its smooth, conservative
clearance (:func:`.geometry.smooth_clearance`) is what planners enforce, its exact clearance
(:func:`.geometry.exact_clearance`) what verification checks along the re-simulated motion.
``self_collision`` adds ``BODY/BODY`` for each pair of the model's planar bodies it
names (an arm's links as capsules), the same two forms (obstacles may then be empty).
The bodies are the model file's ``bodies:`` (circles, capsules, boxes, spheres as formulas of
the states, :func:`workbench.models.files.collision_bodies`); a model without bodies is kept
out by its path point (planar) or its point in space, as a point.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import casadi as ca
import numpy as np

from .geometry import Hull, exact_clearance, smooth_clearance
from ..inputs.errors import ProblemError
from ..inputs.reading import read_yaml
from ..inputs.validation import check_keys, positive_number, vector

SCENE_KEYS = ("name", "description", "obstacles", "bodies", "self_collision")
OBSTACLES = {"circle": 2, "polygon": 2, "sphere": 3}      # kind -> its dimension
MAX_OBSTACLES = 200


@dataclass(frozen=True)
class Obstacle:
    """A convex obstacle: ``points`` (k, d) its centre (circle, sphere) or corners in
    counter-clockwise order (polygon), ``radius`` 0 for a polygon."""
    name: str
    kind: str
    points: np.ndarray
    radius: float = 0.0

    @property
    def hull(self) -> Hull:
        """Its :class:`~.geometry.Hull`, a polygon's edge normals once per direction."""
        normals = None
        if self.kind == "polygon":
            edges = np.roll(self.points, -1, axis=0) - self.points
            normals = []
            for e in edges:
                n = np.array([-e[1], e[0]]) / np.hypot(*e)
                if all(abs(float(n @ m)) < 1 - 1e-12 for m in normals):
                    normals.append(n)
            normals = tuple(ca.DM(n) for n in normals)
        return Hull(tuple(ca.DM(p) for p in self.points), self.radius, normals)


@dataclass(frozen=True)
class Scene:
    name: str
    obstacles: tuple[Obstacle, ...]
    bodies: tuple[str, ...] | None = None
    self_collision: tuple[tuple[str, str], ...] = ()

    @property
    def dimension(self) -> int:
        return OBSTACLES[self.obstacles[0].kind] if self.obstacles else 2


def read_scene(value: Any, base_dir: Path, where: str = "scene") -> Scene:
    """``scene:`` of a problem: the path of a scene file (relative to the problem file) or
    the scene inline."""
    if isinstance(value, str):
        if not value:
            raise ProblemError(f"{where}: expected the path of a scene file or a mapping")
        path = Path(value) if Path(value).is_absolute() else base_dir / value
        data = read_yaml(path, where)
        label = str(path)
        if data is None:
            raise ProblemError(f"{label}: the scene file is empty; give obstacles: [...]")
    else:
        data, label = value, where
    check_keys(data, SCENE_KEYS, label, required=("obstacles",))
    pairs = _pairs(data.get("self_collision"), f"{label}: self_collision")
    items = data["obstacles"]
    if not isinstance(items, list) or not (items or pairs):
        raise ProblemError(f"{label}: obstacles: expected a list of obstacles, e.g. "
                           f"- {{name: rock, circle: {{center: [1, 0], radius: 0.2}}}}")
    if len(items) > MAX_OBSTACLES:
        raise ProblemError(f"{label}: obstacles: {len(items)} obstacles, at most "
                           f"{MAX_OBSTACLES}; merge some")
    obstacles = tuple(_obstacle(o, f"{label}: obstacles[{i}]", i) for i, o in enumerate(items))
    names = [o.name for o in obstacles]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ProblemError(f"{label}: obstacles: the name {twice[0]!r} is used twice; name "
                           f"the obstacles apart")
    dims = {OBSTACLES[o.kind] for o in obstacles}
    if len(dims) > 1:
        raise ProblemError(f"{label}: obstacles: circles and polygons (planar) mixed with "
                           f"spheres (in space); a scene is one or the other")
    bodies = data.get("bodies")
    if bodies is not None and (not isinstance(bodies, list) or not bodies or
                               not all(isinstance(b, str) for b in bodies)):
        raise ProblemError(f"{label}: bodies: expected a list of the model's body names")
    return Scene(str(data.get("name", Path(label).stem)), obstacles,
                 None if bodies is None else tuple(bodies), pairs)


def _pairs(value: Any, where: str) -> tuple:
    if value is None:
        return ()
    if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(b, str) for b in p)
            and p[0] != p[1] for p in value):
        raise ProblemError(f"{where}: expected a list of pairs of two different body names, "
                           f"e.g. [[link1, link3]]")
    return tuple(tuple(p) for p in value)


def _obstacle(spec: Any, where: str, index: int) -> Obstacle:
    check_keys(spec, ("name", *OBSTACLES), where)
    kinds = [k for k in OBSTACLES if k in spec]
    if len(kinds) != 1:
        raise ProblemError(f"{where}: give exactly one of circle, polygon (planar) or sphere "
                           f"(in space)")
    kind = kinds[0]
    name = str(spec.get("name", f"obstacle{index}"))
    if "/" in name:
        raise ProblemError(f"{where}.name: {name!r} contains '/'; choose a name without it")
    if kind == "polygon":
        corners = spec[kind]
        if not isinstance(corners, list) or len(corners) < 3:
            raise ProblemError(f"{where}.polygon: expected at least three corners [x, y]")
        points = np.array([vector(c, 2, f"{where}.polygon[{i}]", "[x, y]")
                           for i, c in enumerate(corners)])
        return Obstacle(name, kind, _convex(points, f"{where}.polygon"))
    dim = OBSTACLES[kind]
    shape = check_keys(spec[kind], ("center", "radius"), f"{where}.{kind}",
                       required=("center", "radius"))
    centre = vector(shape["center"], dim, f"{where}.{kind}.center",
                    "[x, y]" if dim == 2 else "[x, y, z]")
    return Obstacle(name, kind, np.array([centre]),
                    positive_number(shape["radius"], f"{where}.{kind}.radius"))


def _convex(points: np.ndarray, where: str) -> np.ndarray:
    """The corners in counter-clockwise order; refused unless they go round a convex
    polygon of positive area."""
    edges = np.roll(points, -1, axis=0) - points
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - \
        edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    scale = max(float(np.max(np.abs(edges))), 1e-300) ** 2
    if np.any(np.linalg.norm(edges, axis=1) == 0.0):
        raise ProblemError(f"{where}: two consecutive corners coincide; remove one")
    if not (np.all(turns > 1e-12 * scale) or np.all(turns < -1e-12 * scale)):
        k = int(np.argmin(turns * np.sign(np.sum(turns)))) + 1
        raise ProblemError(f"{where}: not a convex polygon with its corners in order "
                           f"(it turns the other way, or not at all, at corner "
                           f"{k % len(points)}); split it into convex polygons")
    area = 0.5 * float(np.sum(points[:, 0] * np.roll(points[:, 1], -1) -
                              np.roll(points[:, 0], -1) * points[:, 1]))
    return points if area > 0 else points[::-1].copy()


def body_hulls(model, dimension: int, where: str) -> dict[str, Hull]:
    """The model's collision bodies as hulls in its states (parameters substituted); a
    model without bodies: its path point (planar) or point in space, as a point."""
    if not model.bodies:
        role = "path" if dimension == 2 else "point"
        names = model.roles.get(role)
        if names is None:
            what = "path point" if dimension == 2 else "point in space"
            raise ProblemError(f"{where}: model {model.name} declares neither bodies (a model "
                               f"file's bodies:) nor a {what} (roles.{role}) to keep out of "
                               f"the obstacles")
        symbols = {n: model.q[i] for i, n in enumerate(model.state_names)}
        symbols.update(model.outputs)
        point = ca.vertcat(*[model.substitute_parameters(ca.SX(symbols[n])) for n in names])
        return {"/".join(names): Hull((point,), 0.0)}
    out = {}
    for name, body in model.bodies.items():
        body = {k: model.substitute_parameters(v) if isinstance(v, ca.SX) else v
                for k, v in body.items()}
        size = {"circle": 2, "sphere": 3, "box": 2}.get(body["kind"])
        size = size or body["points"].shape[0]
        if size != dimension:
            kinds = {2: "planar", 3: "in space"}
            raise ProblemError(f"{where}: the model's body {name} is {kinds[size]}, the "
                               f"scene's obstacles are not; give "
                               f"{'circles or polygons' if size == 2 else 'spheres'}")
        out[name] = _hull(body, model, f"{where}: the model's body {name}")
    return out


def _hull(body: Mapping, model, where: str) -> Hull:
    for key in ("radius", "length", "width"):
        if key in body and not ca.depends_on(body[key], model.q):
            value = float(ca.evalf(body[key]))
            if not value > 0 and not (key == "radius" and value == 0):
                raise ProblemError(f"{where}: {key} is {value:g}; give a positive {key}")
    if body["kind"] in ("circle", "sphere"):
        return Hull((body["center"],), body["radius"])
    if body["kind"] == "capsule":
        return Hull((body["points"][:, 0], body["points"][:, 1]), body["radius"])
    c, h = body["center"], body["heading"]
    along = ca.vertcat(ca.cos(h), ca.sin(h)) * body["length"] / 2
    across = ca.vertcat(-ca.sin(h), ca.cos(h)) * body["width"] / 2
    return Hull((c + along + across, c - along + across, c - along - across,
                 c + along - across), 0.0,
                (ca.vertcat(ca.cos(h), ca.sin(h)), ca.vertcat(-ca.sin(h), ca.cos(h))))


OUTLINE_POINTS = 24
"""Points of a circle's outline in a drawing."""


@lru_cache(maxsize=32)
def outline_function(model) -> ca.Function | None:
    """q -> the outline (2, k) of each planar body of the model (a box's corners, a circle
    as a polygon, a capsule's segment), for drawings; None without planar bodies."""
    outlines = []
    for name, body in model.bodies.items():
        hull = _hull({k: model.substitute_parameters(v) if isinstance(v, ca.SX) else v
                      for k, v in body.items()}, model, name)
        if hull.dimension != 2:
            continue
        if len(hull.points) == 1:
            turns = np.linspace(0, 2 * np.pi, OUTLINE_POINTS, endpoint=False)
            ring = np.vstack([np.cos(turns), np.sin(turns)])
            outlines.append(ca.repmat(hull.points[0], 1, OUTLINE_POINTS) + hull.radius * ring)
        else:
            outlines.append(ca.horzcat(*hull.points))
    return ca.Function("outlines", [model.q], outlines) if outlines else None


def body_outlines(model, q) -> list[np.ndarray]:
    """The outlines of :func:`outline_function` at ``q``."""
    fn = outline_function(model) if model.bodies else None
    if fn is None:
        return []
    out = fn(q)
    return [np.array(o) for o in (out if isinstance(out, tuple) else [out])]


def scene_constraints(scene: Scene, model, where: str = "scene") -> list[tuple]:
    """One (name, smooth g, exact g, obstacle) per pair of bodies kept apart (``BODY/BODY``,
    obstacle None), then per pair of an obstacle and a body (``OBSTACLE/BODY``); g in the
    model's states."""
    hulls = body_hulls(model, scene.dimension, where)
    out = []
    for a, b in scene.self_collision:
        for name in (a, b):
            if name not in model.bodies:
                raise ProblemError(f"{where}: self_collision: the model {model.name} has no "
                                   f"body {name!r} (it has: {', '.join(model.bodies) or 'none'})")
        out.append((f"{a}/{b}", ca.SX(smooth_clearance(hulls[a], hulls[b])),
                    ca.SX(exact_clearance(hulls[a], hulls[b])), None))
    if scene.bodies is not None:
        for b in scene.bodies:
            if b not in hulls:
                raise ProblemError(f"{where}: bodies: the model {model.name} has no body "
                                   f"{b!r} (it has: {', '.join(hulls)})")
        hulls = {b: hulls[b] for b in scene.bodies}
    for obstacle in scene.obstacles:
        for body, hull in hulls.items():
            out.append((f"{obstacle.name}/{body}", ca.SX(smooth_clearance(hull, obstacle.hull)),
                        ca.SX(exact_clearance(hull, obstacle.hull)), obstacle))
    return out


__all__ = ["Obstacle", "Scene", "body_hulls", "body_outlines", "read_scene",
           "scene_constraints"]
