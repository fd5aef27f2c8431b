"""Free-floating planar robots from URDF: the momentum constraint of a robot description.

``model: {urdf: robot.urdf, base: base_link, momentum: 0.02, plane: xy}`` in a problem
file (or :func:`load_urdf_model`).  The URDF (read by ``yourdfpy``, optional extra
``nhplan[urdf]``) must describe a tree of rigid links joined by revolute (or continuous)
joints whose axes are normal to the plane, rooted at the free-floating base, plus any
fixed joints (tool frames, rigidly attached masses).  From it this module writes a
``lagrangian`` model file (:mod:`workbench.models.files`) in memory:

* states: the base orientation ``phi`` and one angle per revolute joint (the joint's
  name), all actuated but ``phi``; controls: their rates;
* parameters: every nonzero number of the description that enters the dynamics, with the
  URDF's value as default (``m_LINK`` mass, ``I_LINK`` inertia about the plane's normal
  through the centre of mass, ``cx_LINK``/``cy_LINK`` centre of mass in the link frame,
  ``x_JOINT``/``y_JOINT``/``yaw_JOINT`` joint origins in the parent frame) and ``p``, the
  conserved angular momentum; numbers that are exactly 0 in the URDF stay 0;
* the kinetic energy of the planar motion with the system's centre of mass at rest
  (zero linear momentum, as for the paper's SRC): by Koenig's theorem
  T = sum_i (m_i |v_i|^2 + I_i w_i^2)/2 - M |v_c|^2 / 2, the velocities relative to the
  base's origin and v_c that of the centre of mass.  Positions g_i(theta) are written in
  the base frame, which turns at phi', so v_i = (g_x' - phi' g_y, g_y' + phi' g_x) and
  w_i = phi' + (the joint rates below link i); g' by ``rate()`` (the chain rule in
  CasADi).  phi does not appear, so it is cyclic and dT/dphi' = p is the constraint, as
  (19) gives (21);
* outputs ``x_e, y_e``: the end effector (the ``end_effector`` link's origin, default:
  the one leaf of the tree; fixed joints up to it included), in the base frame, and the
  drawing of the links;
* ``limits``: the ``<limit>`` of each revolute joint, which problems turn into state
  bounds (:mod:`workbench.problem.constraints`).
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..inputs.errors import ProblemError, key_name, shown_key
from ..inputs.reading import read_text
from ..inputs.validation import MAX_MAGNITUDE, check_keys, choice, did_you_mean, number
from .formulas import RESERVED

PLANES = {"xy": (0, 1, 2), "yz": (1, 2, 0), "zx": (2, 0, 1)}
"""Plane -> (first in-plane axis, second in-plane axis, normal), so (a, b, n) is right-handed."""
OPTIONS = ("urdf", "base", "momentum", "plane", "end_effector")
ZERO = 1e-12
MAX_JOINTS = 32
"""The most joints of a URDF nhplan reads."""


def _quantity(value: float) -> bool:
    return abs(value) > ZERO


def _identifier(name: str, taken: set, prefix: str = "") -> str:
    out = re.sub(r"\W", "_", f"{prefix}{name}")
    if not out or out[0].isdigit():
        out = f"_{out}"
    base, k = out, 2
    while out in taken or out in RESERVED or out in ("p", "phi", "dphi"):
        out, k = f"{base}_{k}", k + 1
    taken.add(out)
    return out


def _planar(transform: np.ndarray, plane: tuple, what: str, where: str):
    """(a, b, yaw) of a homogeneous transform whose rotation is about the plane's normal."""
    a, b, n = plane
    R = np.asarray(transform, float)[:3, :3]
    normal = np.zeros(3)
    normal[n] = 1.0
    if not np.allclose(R @ normal, normal, atol=1e-9):
        raise ProblemError(f"{where}: {what} rotates out of the plane (its rotation moves the "
                           f"normal {'xyz'[n]} axis); planar robots turn about "
                           f"{'xyz'[n]} only")
    yaw = float(np.arctan2(R[b, a], R[a, a]))
    return float(transform[a, 3]), float(transform[b, 3]), yaw


def _named(kind: str, name) -> str:
    return f"{kind} {name!r}" if key_name(name) is not None else f"a {kind} (its name is no plain identifier)"


def _numbers(element, attribute: str, count: int, what: str, where: str) -> list[float]:
    """The ``count`` finite numbers of an attribute (``xyz="0.3 0 0"``), each at most
    MAX_MAGNITUDE in size; a NaN, a fourth component or a word is refused."""
    text = element.get(attribute)
    if text is None:
        return []
    parts = text.split()
    if len(parts) != count:
        raise ProblemError(f"{where}: {what} {attribute}: expected {count} number"
                           f"{'s' if count > 1 else ''}, got {len(parts)}")
    out = []
    for part in parts:
        try:
            x = float(part)
        except ValueError:
            raise ProblemError(f"{where}: {what} {attribute}: a value that is not a "
                               f"number") from None
        if not math.isfinite(x):
            raise ProblemError(f"{where}: {what} {attribute}: a value that is not a finite "
                               f"number (NaN or infinity); give the robot's real value")
        if abs(x) > MAX_MAGNITUDE:
            raise ProblemError(f"{where}: {what} {attribute}: {x:.3g} is beyond any robot's "
                               f"size or mass; values are limited to {MAX_MAGNITUDE:g}")
        out.append(x)
    return out


def check_structure(root, where: str) -> None:
    """The numbers and names of a URDF's XML, before any reader sees them (yourdfpy reads
    "nan" as a number, takes four-component vectors and keeps the last of two links of one
    name): at most :data:`MAX_JOINTS` joints, names unique, every ``xyz``/``rpy`` three
    finite numbers, every mass and inertia finite."""
    links, joints = root.findall("link"), root.findall("joint")
    if len(joints) > MAX_JOINTS or len(links) > MAX_JOINTS + 1:
        raise ProblemError(f"{where}: {len(links)} links and {len(joints)} joints; nhplan "
                           f"reads robots of at most {MAX_JOINTS} joints (the derivation of "
                           f"the momentum constraint and its Jacobians grow with the cube of "
                           f"the chain's length)")
    for kind, elements in (("link", links), ("joint", joints)):
        seen = set()
        for e in elements:
            name = e.get("name")
            if name is None:
                raise ProblemError(f"{where}: a <{kind}> without a name")
            if name in seen:
                raise ProblemError(f"{where}: two {kind}s are named {name!r}; a URDF names each "
                                   f"{kind} once" if key_name(name) is not None else
                                   f"{where}: two {kind}s have one name; a URDF names each "
                                   f"{kind} once")
            seen.add(name)
    for link in links:
        at = f"{where}: {_named('link', link.get('name'))}"
        for inertial in link.findall("inertial"):
            for origin in inertial.findall("origin"):
                _numbers(origin, "xyz", 3, "inertial origin", at)
                _numbers(origin, "rpy", 3, "inertial origin", at)
            for mass in inertial.findall("mass"):
                _numbers(mass, "value", 1, "mass", at)
            for inertia in inertial.findall("inertia"):
                for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                    _numbers(inertia, key, 1, "inertia", at)
    for joint in joints:
        at = f"{where}: {_named('joint', joint.get('name'))}"
        for origin in joint.findall("origin"):
            _numbers(origin, "xyz", 3, "origin", at)
            _numbers(origin, "rpy", 3, "origin", at)
        for axis in joint.findall("axis"):
            if not any(_numbers(axis, "xyz", 3, "axis", at) or [1.0]):
                raise ProblemError(f"{at}: axis xyz: the zero vector is no axis")


def parse(text: str, where: str):
    """The robot of a URDF text (yourdfpy), meshes not loaded, entities refused."""
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise ProblemError(f"{where}: a URDF with a DOCTYPE or ENTITY declaration is refused "
                           f"(entity expansion); remove it")
    import xml.etree.ElementTree as ElementTree
    try:                      # strict first: yourdfpy would recover from broken XML silently
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as exc:
        raise ProblemError(f"{where}: not a readable URDF (not well-formed XML: {exc})") from None
    if root.tag != "robot":
        raise ProblemError(f"{where}: not a URDF (its root element is <{shown_key(root.tag)}>, "
                           f"not <robot>)")
    check_structure(root, where)
    try:
        import yourdfpy
    except ImportError:
        raise ProblemError(f"{where}: reading URDF needs yourdfpy; pip install "
                           f"'nhplan[urdf]'") from None
    import logging
    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)      # its errors become ours
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(text.encode("utf-8")), build_scene_graph=False,
                                  load_meshes=False, build_collision_scene_graph=False,
                                  load_collision_meshes=False)
    except Exception as exc:                       # noqa: BLE001 - lxml and yourdfpy errors
        raise ProblemError(f"{where}: not a readable URDF ({type(exc).__name__}: "
                           f"{str(exc).splitlines()[0][:160] if str(exc) else 'no detail'})") from None
    return urdf.robot


def load_urdf_model(path: str | Path, options: Mapping[str, Any] | None = None,
                    where: str = "model"):
    """The :class:`~workbench.models.base.ControlAffineSystem` of a URDF (see the module)."""
    from . import build_model
    from .files import model_from_dict
    data = urdf_model_dict(path, {"urdf": str(path), **(options or {})}, where)
    return model_from_dict(data, where=f"{where} (from {Path(path).name})",
                           default_name=Path(path).stem, source=str(path), targets=build_model)


def tree(robot, base, where: str, at: str, kind: str):
    """The URDF's links as one tree hanging from the free-floating base: (links by name,
    the joints below each link, the joint above each link, the base), with what a
    free-floating ``kind`` ("planar", "spatial") model cannot take refused: joints between
    undefined links, a link with two parents, joints other than revolute, continuous and
    fixed, mimic joints, duplicate link names, several roots, a ``base`` that is not the
    root, links the base does not reach (a cycle)."""
    links = {link.name: link for link in robot.links}
    children: dict[str, list] = {name: [] for name in links}
    parent_of = {}
    for j in robot.joints:
        joint_at = f"{at}: joint {j.name!r}"
        if j.parent not in links or j.child not in links:
            raise ProblemError(f"{joint_at}: links {j.parent!r} -> {j.child!r} are not both "
                               f"defined")
        if j.child in parent_of:
            raise ProblemError(f"{joint_at}: link {j.child!r} has two parents; a URDF is a tree")
        if j.type not in ("revolute", "continuous", "fixed"):
            raise ProblemError(f"{joint_at}: a {j.type} joint cannot be represented; the {kind} "
                               f"free-floating model takes revolute, continuous and fixed "
                               f"joints (the base itself floats)")
        if j.mimic is not None:
            raise ProblemError(f"{joint_at}: mimic joints are not supported; give the joint its "
                               f"own angle")
        children[j.parent].append(j)
        parent_of[j.child] = j
    if len(links) != len(robot.links):
        raise ProblemError(f"{at}: two links have one name; a URDF names each link once")
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise ProblemError(f"{at}: the links form {len(roots)} trees (roots "
                           f"{', '.join(roots) or 'none: a cycle'}); join them into one")
    base = roots[0] if base is None else base
    if base != roots[0]:
        raise ProblemError(f"{where}.base: {base!r} is not the root of the URDF's tree (its "
                           f"root is {roots[0]!r}){did_you_mean(str(base), links)}; the base "
                           f"is the link every other hangs from")
    reached, stack = set(), [base]
    while stack:
        name = stack.pop()
        reached.add(name)
        stack += [j.child for j in children[name] if j.child not in reached]
    if len(reached) != len(links):
        lost = [n for n in links if n not in reached]
        shown = ", ".join(repr(n) for n in lost[:5] if key_name(n) is not None)
        raise ProblemError(f"{at}: {len(lost)} link(s) {'(' + shown + ') ' if shown else ''}"
                           f"cannot be reached from the base {base!r}: their joints form a "
                           f"cycle; a URDF is a tree")
    return links, children, parent_of, base


def joint_limits(joint) -> tuple[float, float] | None:
    """(lower, upper) of a revolute joint's ``<limit>``; None for a continuous joint or a
    limit without both bounds."""
    limit = joint.limit if joint.type == "revolute" else None
    if limit is None or limit.lower is None or limit.upper is None:
        return None
    return float(limit.lower), float(limit.upper)


def end_effector(named, leaves: list, links, where: str) -> str:
    """The link at the tip: the one named (``end_effector``), or the tree's only leaf."""
    if named is None:
        if len(leaves) != 1:
            raise ProblemError(
                f"{where}.end_effector: the tree has {len(leaves)} tips (links "
                f"{', '.join(map(repr, leaves))}); name the end effector's link with the "
                f"option end_effector, e.g. model: {{urdf: ..., end_effector: {leaves[0]}}} "
                f"in a problem file or nhplan models FILE --end-effector {leaves[0]}")
        return leaves[0]
    if named not in links:
        raise ProblemError(f"{where}.end_effector: no link {named!r} in the URDF"
                           f"{did_you_mean(str(named), links)}")
    return named


def urdf_model_dict(path: str | Path, options: Mapping[str, Any], where: str = "model") -> dict:
    """The model file (as a mapping) of the free-floating planar robot in a URDF."""
    check_keys(options, OPTIONS, where, required=("urdf",))
    path = Path(path)
    robot = parse(read_text(path, f"{where}.urdf"), f"{where}.urdf ({path.name})")
    plane_name = choice(list(PLANES))(options.get("plane", "xy"), f"{where}.plane")
    plane = PLANES[plane_name]
    momentum = number(options.get("momentum", 0.0), f"{where}.momentum")
    links, children, parent_of, base = tree(robot, options.get("base"), where,
                                            f"{where}.urdf ({path.name})", "planar")
    taken: set = set()
    names = {name: _identifier(name, set(), "") for name in links}      # for parameter names
    params, signs = {}, {}

    def parameter(kind: str, owner: str, value: float, sign: str = "real") -> str:
        """A parameter for a nonzero number of the URDF, or the literal 0."""
        if not _quantity(value):
            return "0"
        key = _identifier(f"{kind}_{names.get(owner, owner)}", taken)
        params[key] = float(value)
        signs[key] = sign
        return key

    states, named, energy_terms, mass_terms, limits = [], {}, [], [], {}
    actuated, drawing_paths = [], []
    angle = {base: "0"}          # link angles and positions in the base frame
    pos = {base: ("0", "0")}
    a_ax, b_ax, n_ax = plane
    total_mass = []

    def add_link(name: str) -> None:
        link = links[name]
        at = f"{where}.urdf ({path.name}): link {name!r}"
        moving = name != base
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            if name == base or any(j.type != "fixed" for j in children[name]) or (
                    moving and parent_of[name].type != "fixed"):
                raise ProblemError(f"{at}: no <inertial> (mass, inertia); every body that "
                                   f"moves needs one (a massless tool frame may be attached by "
                                   f"a fixed joint)")
            return
        if inertial.inertia is None or np.shape(inertial.inertia) != (3, 3):
            raise ProblemError(f"{at}: its <inertial> has no <inertia> (ixx ... izz); every "
                               f"body with a mass needs one")
        mass = float(inertial.mass)
        if not mass > 0:
            raise ProblemError(f"{at}: mass {mass:g}; masses must be positive")
        origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
        R = origin[:3, :3]
        inertia = R @ np.asarray(inertial.inertia, float) @ R.T
        izz = float(inertia[n_ax, n_ax])
        if izz < -ZERO:
            raise ProblemError(f"{at}: inertia about {'xyz'[n_ax]} is {izz:g} < 0")
        m = parameter("m", name, mass, "positive")
        inertia_name = parameter("I", name, izz, "positive")
        cx = parameter("cx", name, float(origin[a_ax, 3]))
        cy = parameter("cy", name, float(origin[b_ax, 3]))
        a, (px, py) = angle[name], pos[name]
        key = names[name]
        gx = _sum(px, _mul(f"cos({a})", cx), _neg(_mul(f"sin({a})", cy)))
        gy = _sum(py, _mul(f"sin({a})", cx), _mul(f"cos({a})", cy))
        gx, gy = _name(named, f"gx_{key}", gx), _name(named, f"gy_{key}", gy)
        # in the base frame, turning at dphi: v = (g' - dphi g_y, g_y' + dphi g_x)
        energy_terms.append(
            f"{m}*((rate({gx}) - dphi*{_wrap(gy)})^2 + (rate({gy}) + dphi*{_wrap(gx)})^2)/2"
            + ("" if inertia_name == "0" else f" + {inertia_name}*(dphi + rate({a}))^2/2"))
        mass_terms.append((m, gx, gy))
        total_mass.append(m)

    def visit(name: str, trail: list) -> list:
        """Link ``name`` and its joints; returns the children to visit, in order (a loop,
        not a recursion: a chain of a thousand links would exhaust Python's stack)."""
        add_link(name)
        if not children[name]:
            drawing_paths.append(trail + [name])
        todo = []
        for j in children[name]:
            at = f"{where}.urdf ({path.name}): joint {j.name!r}"
            origin = np.eye(4) if j.origin is None else np.asarray(j.origin, float)
            x, y, yaw = _planar(origin, plane, "its origin", at)
            jx, jy = parameter("x", j.name, x), parameter("y", j.name, y)
            jyaw = parameter("yaw", j.name, yaw)
            a, (px, py) = angle[name], pos[name]
            child_angle = _sum(a, jyaw)
            if j.type != "fixed":
                axis = np.asarray(j.axis if j.axis is not None else [1, 0, 0], float)
                axis = axis / np.linalg.norm(axis)
                if not np.allclose(np.abs(axis[n_ax]), 1.0, atol=1e-9):
                    raise ProblemError(f"{at}: its axis {axis.round(6).tolist()} is not normal "
                                       f"to the plane {plane_name}; planar joints turn about "
                                       f"{'xyz'[n_ax]}")
                state = _identifier(j.name, taken)
                states.append({"name": state, "angle": True})
                limits.update({state: bounds} if (bounds := joint_limits(j)) else {})
                actuated.append(state)
                child_angle = _sum(child_angle, state if axis[n_ax] > 0 else f"-{state}")
            key = names[j.child]
            angle[j.child] = _name(named, f"a_{key}", child_angle)
            pos[j.child] = (
                _name(named, f"px_{key}", _sum(px, _mul(f"cos({a})", jx), _neg(_mul(f"sin({a})", jy)))),
                _name(named, f"py_{key}", _sum(py, _mul(f"sin({a})", jx), _mul(f"cos({a})", jy))))
            todo.append((j.child, trail + [name]))
        return todo

    pending = [(base, [])]
    while pending:                   # depth first, children in the URDF's order
        name, trail = pending.pop()
        pending += reversed(visit(name, trail))
    if not actuated:
        raise ProblemError(f"{where}.urdf ({path.name}): no revolute joint; nothing to actuate")
    mt = " + ".join(total_mass)
    named = {"mt": {"formula": mt, "sign": "positive"}, **named}
    named["gx_c"] = "(" + _sum(*(_mul(m, _wrap(x)) for m, x, _ in mass_terms)) + ")/mt"
    named["gy_c"] = "(" + _sum(*(_mul(m, _wrap(y)) for m, _, y in mass_terms)) + ")/mt"
    for i, term in enumerate(energy_terms):
        named[f"T_{i}"] = term
    energy = " + ".join(f"T_{i}" for i in range(len(energy_terms))) + \
        " - mt*((rate(gx_c) - dphi*gy_c)^2 + (rate(gy_c) + dphi*gx_c)^2)/2"
    tip = end_effector(options.get("end_effector"), [trail[-1] for trail in drawing_paths],
                       links, where)
    params["p"], signs["p"] = momentum, ("nonzero" if momentum != 0 else "real")
    parameters = {k: {"value": v, "sign": signs[k]} for k, v in params.items()}
    tx, ty = pos[tip]
    drawing = {"base": {"points": _base_square(links[base], plane), "closed": True}}
    for i, trail in enumerate(drawing_paths):        # from the first joint to the leaf
        drawing[f"arm{i + 1}" if len(drawing_paths) > 1 else "arm"] = {"points": [
            list(pos[n]) for n in trail[1:]]}
    return {
        "name": str(robot.name or path.stem),
        "description": f"free-floating planar robot from {path.name} (base {base}, plane "
                       f"{plane_name}, centre of mass at rest)",
        "states": [{"name": "phi", "angle": True}] + states,
        "controls": [{"name": f"d{s}", "unit": "rad/s"} for s in actuated],
        "parameters": parameters,
        "named": named,
        "lagrangian": {"energy": energy, "momentum": {"coordinate": "phi", "value": "p"},
                       "actuated": actuated},
        "limits": limits,
        "outputs": {"x_e": {"formula": tx, "unit": "m"}, "y_e": {"formula": ty, "unit": "m"}},
        "roles": {"path": ["x_e", "y_e"], "orientation": "phi"},
        "drawing": {k: v for k, v in drawing.items() if len(v["points"]) >= 2},
    }


def _base_square(link, plane) -> list:
    """A square of the base's mass and inertia (side sqrt(6 I / m)) around its centre of mass."""
    inertial = link.inertial
    a, b, n = plane
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
    R = origin[:3, :3]
    izz = float((R @ np.asarray(inertial.inertia, float) @ R.T)[n, n])
    half = max(0.5 * np.sqrt(6 * max(izz, 0.0) / float(inertial.mass)), 0.05)
    cx, cy = float(origin[a, 3]), float(origin[b, 3])
    corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
    return [[f"{cx + u:.12g}", f"{cy + v:.12g}"] for u, v in corners]   # in the base frame


def _name(named: dict, name: str, formula: str) -> str:
    """A named expression for ``formula`` (returned: its name), or "0" itself."""
    if formula == "0":
        return "0"
    named[name] = formula
    return name


def _wrap(a: str) -> str:
    return a if re.fullmatch(r"[\w.]+", a) else f"({a})"


def _mul(a: str, b: str) -> str:
    return "0" if b == "0" or a == "0" else f"{a}*{b}"


def _neg(a: str) -> str:
    return "0" if a == "0" else f"-{a}"


def _sum(*terms: str) -> str:
    kept = [t for t in terms if t != "0"]
    if not kept:
        return "0"
    out = kept[0]
    for t in kept[1:]:
        out += f" - {t[1:]}" if t.startswith("-") else f" + {t}"
    return out
