"""The robot in 3-D: the parts of a spatial model's ``drawing_3d`` (inertial frame) on
matplotlib's 3-D axes (``mpl_toolkits.mplot3d``), with equal scales on x, y and z.

A part's kind says how it is drawn: ``chain`` a polyline through the joints (joints as
dots), ``box`` a translucent box with its 12 edges, ``frame`` three short axes (x red,
y green, z blue).  Keep-out spheres are grey balls.  Nothing here names a robot: a model
that declares a ``drawing_3d`` is drawn by it.
"""

from __future__ import annotations

import numpy as np

VIEW = (22.0, -60.0)
"""The default view (elevation, azimuth) in degrees: from the front right, a little above;
``view=`` of :func:`~workbench.report.robot.plot_robot` and of the animations changes it."""

AXIS_COLOURS = ("#C0392B", "#1E8449", "#2E5FA3")
"""The base frame's x, y, z axes."""
BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
"""The faces of a box by its corners (corner i at the signs of bits 0, 1, 2 of i)."""
BOX_EDGES = tuple((i, i | 1 << a) for i in range(8) for a in range(3) if not i >> a & 1)
"""Its 12 edges: corners that differ in one bit."""


def is_spatial(model) -> bool:
    """Whether the model declares a 3-D drawing."""
    return bool(getattr(model, "drawing_3d", None))


def parts(model, q) -> list[tuple[np.ndarray, str]]:
    """(points of shape (3, k), kind) for each part of the 3-D drawing at ``q``."""
    out = model.drawing_3d_function(q)
    out = [out] if len(model.drawing_3d) == 1 else list(out)
    return [(np.array(o, float).reshape(3, -1), model.drawing_3d[name][1])
            for o, name in zip(out, model.drawing_3d)]


def point_labels(model) -> tuple[str, str, str]:
    """Axis labels x, y, z with the unit of the declared ``point`` (the end effector)."""
    unit = model.unit(model.roles["point"][0]) if "point" in model.roles else ""
    return tuple(f"{a} [{unit}]" if unit else a for a in "xyz")


def draw(ax, model, q, color="black", linewidth=2.0, alpha=1.0, label=None,
         frame=True, faces=True, box=True) -> list:
    """Draw the robot at ``q`` on the 3-D axes ``ax``: its chains in ``color`` (``label``
    on the first), with ``box`` the base box (translucent faces unless ``faces=False``,
    edges in ``color``) and with ``frame`` the base's body frame.  Returns the chains'
    lines."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    lines = []
    for points, kind in parts(model, q):
        if kind == "box" and box:
            if faces:
                ax.add_collection3d(Poly3DCollection(
                    [points.T[list(f)] for f in BOX_FACES], facecolor="0.75",
                    edgecolor="none", alpha=0.25 * alpha))
            for i, j in BOX_EDGES:
                ax.plot(*points[:, [i, j]], color=color, linewidth=0.8, alpha=alpha)
        elif kind == "frame" and frame:
            for a in range(3):
                ax.plot(*points[:, [0, a + 1]], color=AXIS_COLOURS[a], linewidth=1.6,
                        alpha=alpha)
        elif kind == "chain":
            lines += ax.plot(*points, color=color, linewidth=linewidth, alpha=alpha,
                             marker="o", markersize=3.0, label=None if lines else label)
    return lines


def keep_out_spheres(problem, of) -> list[tuple[str, np.ndarray, float]]:
    """(name, centre, radius) of the problem's keep-out spheres around the point ``of``
    (x, y, z names) and of the spheres of its scene."""
    out = []
    for c in problem.constraints.path:
        if c.sphere is not None and tuple(c.sphere[4]) == tuple(of or ()):
            out.append((c.name, np.array(c.sphere[:3], float), float(c.sphere[3])))
        obstacle = c.obstacle
        if obstacle is not None and obstacle.kind == "sphere" and \
                obstacle.name not in [name for name, _, _ in out]:
            out.append((obstacle.name, np.asarray(obstacle.points, float).reshape(3),
                        float(obstacle.radius)))
    return out


def draw_spheres(ax, spheres) -> None:
    """Keep-out spheres as translucent grey surfaces, one legend entry each."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    for name, centre, r in spheres:
        ax.plot_surface(centre[0] + r * np.cos(u) * np.sin(v), centre[1] + r * np.sin(u) *
                        np.sin(v), centre[2] + r * np.cos(v), color="0.45", alpha=0.35,
                        linewidth=0)
        ax.plot([], [], "o", color="0.45", alpha=0.6, markersize=9, label=f"keep out: {name}")


def sphere_extent(spheres) -> list[np.ndarray]:
    """The corners of the spheres' bounding boxes, (3, 2) each, for the limits."""
    return [np.column_stack([c - r, c + r]) for _, c, r in spheres]


def frame_legend(ax) -> None:
    """Legend entries of the base frame's axes (no data)."""
    for a, name in enumerate("xyz"):
        ax.plot([], [], color=AXIS_COLOURS[a], linewidth=1.6, label=f"base {name} axis")


def cube_limits(points) -> tuple:
    """(x, y, z limits): a cube around the points (a list of (3, k) arrays), padded, so
    that equal scales fill the axes."""
    allp = np.hstack(points)
    lo, hi = allp.min(axis=1), allp.max(axis=1)
    centre, half = (lo + hi) / 2, 0.54 * max(hi - lo) + 1e-3
    return tuple((c - half, c + half) for c in centre)


def setup(ax, model, lims, title=None, view=VIEW) -> None:
    """Limits, equal scales, labels with units, the view (elevation, azimuth)."""
    xlabel, ylabel, zlabel = point_labels(model)
    ax.set(xlim=lims[0], ylim=lims[1], zlim=lims[2], xlabel=xlabel, ylabel=ylabel,
           zlabel=zlabel)
    if title is not None:
        ax.set_title(title)
    ax.set_box_aspect((1, 1, 1), zoom=0.86)                  # the labels inside
    from matplotlib.ticker import MaxNLocator
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.tick_params(labelsize="small")
    ax.view_init(elev=view[0], azim=view[1])


def axes_3d(ax, count: int, ncols: int = 3, size=(4.6, 4.4)) -> list:
    """``count`` 3-D axes: the given ones (a 3-D Axes or a sequence of ``count``), or those
    of a new figure in ``ncols`` columns of ``size`` inches each."""
    import matplotlib.pyplot as plt
    from .style import STYLE
    if ax is None:
        ncols = max(1, min(ncols, count))
        nrows = -(-count // ncols)
        with plt.rc_context(STYLE):
            fig = plt.figure(figsize=(size[0] * ncols, size[1] * nrows + 0.6),
                             layout="constrained")
            return [fig.add_subplot(nrows, ncols, k + 1, projection="3d")
                    for k in range(count)]
    axes = [ax] if hasattr(ax, "plot") else list(np.ravel(ax))
    if len(axes) != count or any(a.name != "3d" for a in axes):
        raise ValueError(f"ax: expected {count} 3-D axes (projection='3d'), got "
                         f"{len(axes)} axes of kind {sorted({a.name for a in axes})}")
    return axes
