"""The robot as its model draws it: the polylines of the model file's ``drawing``,
evaluated at configurations of a verified trajectory, in the inertial frame.

A drawing that does not move with the model's ``orientation`` state (the SRC's and the
URDF robots': arm links in the base frame, phi nowhere in it) is in the base frame; it is
turned by that state about the origin, so that the base rotation shows.  A drawing that
depends on it (the unicycle's body at heading theta) already is in the inertial frame.
A model with a 3-D drawing (``drawing_3d``, spatial robots) is drawn in 3-D by
:mod:`.robot3d`, its parts already in the inertial frame.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import robot3d
from ..problem.scene import body_outlines
from .style import _line, _panel_axes, _plotted, _results, keep_out_zones


GOAL = {"color": "0.5", "linestyle": "-", "linewidth": 5.0, "alpha": 0.35, "zorder": 1,
        "label": "goal"}
"""The robot at its goal: a wide translucent grey band, under the planners' lines."""


def base_angle(model) -> str | None:
    """The state that turns the drawing from the base frame into the inertial frame: the
    declared ``orientation`` when it is an angle state the drawing does not depend on;
    None when the drawing is already inertial (or there is no such state)."""
    name = model.roles.get("orientation")
    if not model.drawing or name not in model.state_names or name not in model.angles:
        return None
    angle = model.q[model.state_index(name)]
    if any(ca.depends_on(ca.vec(ca.SX(points)), angle) for points, _ in model.drawing.values()):
        return None
    return name


def angle(model, q) -> float:
    """The base attitude at ``q`` that turns the drawing (0 for an inertial drawing)."""
    name = base_angle(model)
    return 0.0 if name is None else float(np.asarray(q).ravel()[model.state_index(name)])


def turn(points, by) -> np.ndarray:
    """Points of shape (2, k) turned about the origin by the angle(s) ``by`` (a number, or
    one angle per point)."""
    x, y = np.asarray(points, float)
    c, s = np.cos(by), np.sin(by)
    return np.array([c * x - s * y, s * x + c * y])


def polylines(model, q, inertial: bool = True) -> list[tuple[np.ndarray, bool]]:
    """(points of shape (2, k), closed) for each polyline of the drawing at ``q``, in the
    inertial frame (``inertial=False``: as the model declares them)."""
    out = model.drawing_function(q)
    out = [out] if len(model.drawing) == 1 else list(out)
    by = angle(model, q) if inertial else 0.0
    drawn = [(turn(np.array(o), by), model.drawing[name][1]) for o, name in zip(out, model.drawing)]
    return drawn + [(turn(o, by), o.shape[1] > 2) for o in body_outlines(model, q)]   # bodies


def plane_labels(model) -> tuple[str, str]:
    """Axis labels of the drawing's plane, with the unit of the declared path point (the
    drawing is in the plane of that point)."""
    unit = model.unit(model.roles["path"][0]) if "path" in model.roles else ""
    return tuple(f"{a} [{unit}]" if unit else a for a in ("x", "y"))


def draw(ax, model, q, label=None, **style) -> None:
    """Draw the robot at configuration ``q`` on ``ax`` (``label`` on its first polyline)."""
    for k, (points, closed) in enumerate(polylines(model, q)):
        if closed:
            points = np.hstack([points, points[:, :1]])
        ax.plot(points[0], points[1], label=label if k == 0 else None, **style)


def plot_robot(results, count: int = 6, ax=None, view=None) -> list:
    """Each verified plan's robot at ``count`` evenly spaced instants, one panel per plan
    (fading in with time, in the planner's colour and line style), the goal configuration
    as a grey band, in the inertial frame, with the same limits in every panel.  A model
    with a 3-D drawing (:mod:`.robot3d`) is drawn in 3-D, seen from ``view`` = (elevation,
    azimuth) in degrees (default :data:`.robot3d.VIEW`).

    ``results``: one :class:`~workbench.results.PlanResult` or a list; ``ax``: an Axes
    (one plan) or a sequence of one Axes per verified plan (3-D axes for a 3-D drawing),
    or None for a new figure.  Returns the list of axes."""
    shown = _plotted(_results(results))
    if shown and robot3d.is_spatial(shown[0].problem.model):
        return _plot_robot_3d(shown, count, ax, view or robot3d.VIEW)
    axes = _panel_axes(ax, len(shown), ncols=3, size=(4.2, 4.0))
    if not shown:
        return axes
    problem = shown[0].problem
    model = problem.model
    xlabel, ylabel = plane_labels(model)
    for a, r in zip(axes, shown):
        style = _line(r, markevery=None)
        style.pop("alpha")
        v = r.verification
        for k, i in enumerate(np.linspace(0, len(v.t) - 1, count).round().astype(int)):
            draw(a, model, v.q[i], **{**style, "linewidth": 1.6, "label": None},
                 alpha=min(1.0, 0.2 + 0.8 * k / max(1, count - 1)))
        a.plot([], [], **style)                  # the legend entry: the planner's style
        draw(a, model, problem.qd, **GOAL)
        if "path" in model.roles:
            keep_out_zones(a, problem, model.roles["path"], angle(model, problem.qd))
        a.set(title=style["label"], xlabel=xlabel, ylabel=ylabel)
        a.set_aspect("equal")
        a.legend(loc="best", fontsize=8)
    _share_limits(axes)
    frame = "inertial frame" + (f", base turned by {base_angle(model)}"
                                if base_angle(model) else "")
    axes[0].figure.suptitle(f"The robot at {count} instants\n(faint: t = 0, solid: t = T; "
                            f"{frame})", fontsize=10)
    return axes


def _plot_robot_3d(shown, count, ax, view) -> list:
    """:func:`plot_robot` for a 3-D drawing: the base box and frame at the last instant."""
    axes = robot3d.axes_3d(ax, len(shown))
    problem = shown[0].problem
    model = problem.model
    points = [p for q in (problem.q0, problem.qd) for p, _ in robot3d.parts(model, q)]
    spheres = robot3d.keep_out_spheres(problem, model.roles.get("point"))
    for a, r in zip(axes, shown):
        style = _line(r, markevery=None)
        v = r.verification
        index = np.linspace(0, len(v.t) - 1, count).round().astype(int)
        for k, i in enumerate(index):
            last = k == count - 1
            robot3d.draw(a, model, v.q[i], color=style["color"], linewidth=1.8,
                         alpha=min(1.0, 0.2 + 0.8 * k / max(1, count - 1)),
                         label=style["label"] if last else None, frame=last, faces=last,
                         box=k in (0, count - 1))
            points += [p for p, _ in robot3d.parts(model, v.q[i])]
        robot3d.draw(a, model, problem.qd, color=GOAL["color"], linewidth=GOAL["linewidth"],
                     alpha=GOAL["alpha"], label="goal", frame=False, faces=False)
        robot3d.draw_spheres(a, spheres)
        robot3d.frame_legend(a)
        a.legend(loc="upper left", fontsize=8)
    lims = robot3d.cube_limits(points + robot3d.sphere_extent(spheres))
    for a, r in zip(axes, shown):
        robot3d.setup(a, model, lims, _line(r)["label"], view)
    axes[0].figure.suptitle(f"The robot at {count} instants (faint: t = 0, solid: t = T)\n"
                            f"inertial frame, centre of mass at the origin", fontsize=10)
    return axes


def _share_limits(axes) -> None:
    """The union of the axes' data limits, set on each of them."""
    boxes = [a.dataLim for a in axes]
    lo = np.min([[b.x0, b.y0] for b in boxes], axis=0)
    hi = np.max([[b.x1, b.y1] for b in boxes], axis=0)
    pad = 0.06 * max(hi - lo)
    for a in axes:
        a.set(xlim=(lo[0] - pad, hi[0] + pad), ylim=(lo[1] - pad, hi[1] + pad))


def snapshots(results, count: int = 6, view=None):
    """The figure of :func:`plot_robot`."""
    return plot_robot(results, count, view=view)[0].figure
