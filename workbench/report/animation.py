"""The robot moving: a GIF (matplotlib's Pillow writer) and a filmstrip PNG of one plan.

Frames are drawn from the model's declared ``drawing`` at instants of the verified
trajectory, in the inertial frame (:mod:`.robot`), with the trace of the ``path`` point,
the start and the goal, and the problem's keep-out zones; a model with a path point but no
drawing is shown as that point.  A model with a 3-D drawing (a spatial robot,
:mod:`.robot3d`) is drawn in 3-D, with the trace of its ``point`` in space and its keep-out
spheres, seen from ``view`` = (elevation, azimuth).  :func:`frames` is the one place the
content of a frame is computed, for the GIF, the filmstrip and the tests.  The plans of
one report share their axis limits (:func:`limits`), so that their animations can be
compared side by side.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .plots import path_point, series
from . import robot3d
from .robot import GOAL, angle, base_angle, plane_labels, polylines, turn
from .style import STYLE, _line, keep_out_zones, scene_points

SIZE = (960, 720)
"""Pixels (width, height) of a GIF frame: a slide's width."""
DPI = 100
FRAMES = 60
"""Frames of a GIF (4 s at 15 frames a second); :func:`save_animations` reads it when
called, so a caller (a test) may set fewer."""
SNAPSHOTS = 6
"""Snapshots of a filmstrip; read by :func:`save_animations` when called, like FRAMES."""


def can_animate(model) -> bool:
    return bool(model.drawing) or robot3d.is_spatial(model) or "path" in model.roles


def _traced(model) -> tuple | None:
    """The names of the point whose trace is drawn: the ``point`` in space of a 3-D
    drawing, else the planar ``path`` point (None: no trace)."""
    if robot3d.is_spatial(model):
        return model.roles.get("point")
    return model.roles.get("path")


def _robot(model, q) -> list:
    """The robot at ``q``: (points, kind) of its 3-D parts for a 3-D drawing, else
    (points, closed) of its planar polylines (empty: no drawing)."""
    if robot3d.is_spatial(model):
        return robot3d.parts(model, q)
    return polylines(model, q) if model.drawing else []


def frames(result, count: int) -> list[dict]:
    """``count`` instants from t = 0 to T: time, state, base angle, the robot's polylines
    (3-D parts for a 3-D drawing) and the traced point's trace up to that instant, in the
    inertial frame."""
    v, model = result.verification, result.problem.model
    index = np.linspace(0, len(v.t) - 1, count).round().astype(int)
    trace, names = None, _traced(model)
    if names:
        trace = np.vstack([series(result, n) for n in names])
        if base_angle(model):                       # the path point, in the base frame
            trace = turn(trace, v.q[:, model.state_index(base_angle(model))])
    return [{"t": float(v.t[i]), "q": v.q[i], "angle": angle(model, v.q[i]),
             "robot": _robot(model, v.q[i]),
             "trace": None if trace is None else trace[:, :i + 1]} for i in index]


def _ends(problem) -> dict:
    """The robot and the traced point at the start and at the goal."""
    model = problem.model
    names = _traced(model)
    out = {}
    for end, q in (("start", problem.q0), ("goal", problem.qd)):
        point = None
        if names and robot3d.is_spatial(model):
            values = model.output_function(q=q) if model.outputs else {}
            point = np.array([float(q[model.state_index(n)]) if n in model.state_names
                              else float(values[n]) for n in names])
        elif names:
            point = turn(np.reshape(path_point(model, q), (2, 1)), angle(model, q)).ravel()
        out[end] = {"robot": _robot(model, q), "point": point}
    return out


def limits(results, shots: list[list[dict]]) -> tuple:
    """(x limits, y limits) holding every frame of every result, the start and the goal,
    padded; (x, y, z limits) of a cube for a 3-D drawing."""
    pts = [p for ss in shots for s in ss for p, _ in s["robot"]]
    pts += [s["trace"] for ss in shots for s in ss if s["trace"] is not None]
    for end in _ends(results[0].problem).values():
        pts += [p for p, _ in end["robot"]] + ([end["point"].reshape(-1, 1)]
                                              if end["point"] is not None else [])
    if robot3d.is_spatial(results[0].problem.model):
        problem = results[0].problem
        spheres = robot3d.keep_out_spheres(problem, _traced(problem.model))
        return robot3d.cube_limits(pts + robot3d.sphere_extent(spheres))
    allp = np.hstack(pts)
    allp = np.hstack([allp, scene_points(results[0].problem, allp.min(axis=1), allp.max(axis=1))])
    lo, hi = allp.min(axis=1), allp.max(axis=1)
    pad = 0.08 * max(hi - lo) + 1e-3
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def fit(lims, aspect: float) -> tuple:
    """The limits widened about their centre to the ``aspect`` (height / width) of the
    axes, so that equal scales fill the axes (no blank bands)."""
    (x0, x1), (y0, y1) = lims
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    hx, hy = max(hx, hy / aspect), max(hy, hx * aspect)
    return (cx - hx, cx + hx), (cy - hy, cy + hy)


def _draw(ax, result, shot, lims, title, legend=True) -> None:
    """One frame: keep-out zones, the goal (grey band, star) and the start (ring), the path
    point's trace in the planner's style, and the robot in black."""
    style = _line(result, markevery=None)
    model = result.problem.model
    ax.clear()
    if "path" in model.roles:
        keep_out_zones(ax, result.problem, model.roles["path"], shot["angle"])
    ends = _ends(result.problem)
    for k, (points, closed) in enumerate(ends["goal"]["robot"]):
        ax.plot(*_closed(points, closed), **{**GOAL, "label": "robot at goal" if k == 0
                                             else None})
    for end, look in (("start", {"marker": "o", "markerfacecolor": "none"}),
                      ("goal", {"marker": "*", "markersize": 13})):
        if ends[end]["point"] is not None:
            ax.plot(*ends[end]["point"], **{"color": "black", "markersize": 8, **look,
                                            "linestyle": "none", "label": end})
    if shot["trace"] is not None:
        ax.plot(*shot["trace"], **{**style, "linewidth": 1.4,
                                   "label": "path of ({}, {})".format(*model.roles["path"])})
        ax.plot(*shot["trace"][:, -1], "o", color=style["color"], markersize=5)
    for points, closed in shot["robot"]:
        ax.plot(*_closed(points, closed), color="black", linewidth=2.0)
    xlabel, ylabel = plane_labels(model)
    ax.set(xlim=lims[0], ylim=lims[1], title=title, xlabel=xlabel, ylabel=ylabel)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="upper right")


def _draw_3d(ax, result, shot, lims, title, legend=True, view=robot3d.VIEW) -> None:
    """One frame of a 3-D drawing: the goal (grey band, star), the start (ring), the traced
    point's trace in the planner's style, the robot in black with its base box and frame."""
    style = _line(result, markevery=None)
    model = result.problem.model
    ax.clear()
    robot3d.draw_spheres(ax, robot3d.keep_out_spheres(result.problem, _traced(model)))
    ends = _ends(result.problem)
    robot3d.draw(ax, model, result.problem.qd, color=GOAL["color"],
                 linewidth=GOAL["linewidth"], alpha=GOAL["alpha"], label="robot at goal",
                 frame=False, faces=False)
    for end, look in (("start", {"marker": "o", "markerfacecolor": "none"}),
                      ("goal", {"marker": "*", "markersize": 13})):
        if ends[end]["point"] is not None:
            ax.plot(*ends[end]["point"].reshape(3, 1), **{"color": "black", "markersize": 8,
                                                          **look, "linestyle": "none",
                                                          "label": end})
    if shot["trace"] is not None:
        ax.plot(*shot["trace"], **{**style, "linewidth": 1.4, "label": "path of ({})".format(
            ", ".join(_traced(model)))})
        ax.plot(*shot["trace"][:, -1:], "o", color=style["color"], markersize=5)
    robot3d.draw(ax, model, shot["q"], color="black", linewidth=2.0)
    robot3d.setup(ax, model, lims, title, view)
    if legend:
        robot3d.frame_legend(ax)
        ax.legend(loc="upper left", fontsize="small")


def _closed(points, closed):
    return np.hstack([points, points[:, :1]]) if closed else points


def gif(result, count: int = FRAMES, fps: int = 15, size: tuple = SIZE, lims=None,
        view=robot3d.VIEW) -> bytes:
    """The animation as GIF bytes: ``count`` frames of ``size`` = (width, height) pixels;
    ``lims`` (x limits, y limits), e.g. shared with other plans, or those of this plan;
    a 3-D drawing in 3-D, seen from ``view`` = (elevation, azimuth) in degrees."""
    import tempfile
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter
    shots = frames(result, count)
    scale = size[0] / SIZE[0]                      # fonts grow with the frame
    look = {**STYLE, "font.size": 13 * scale, "axes.titlesize": 15 * scale,
            "axes.labelsize": 13 * scale, "legend.fontsize": 11 * scale}
    with plt.rc_context(look):
        fig = plt.figure(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI)
    if robot3d.is_spatial(result.problem.model):
        ax = fig.add_axes((-0.02, -0.02, 0.8, 1.0), projection="3d")
        lims = lims or limits([result], [shots])

        def draw(k):
            _draw_3d(ax, result, shots[k], lims, f"{result.solver}   t = {shots[k]['t']:.2f} s",
                     view=view)
            ax.legend(loc="upper left", bbox_to_anchor=(0.98, 0.9))
    else:
        box = (0.1, 0.09, 0.88, 0.85)              # left, bottom, width, height: no bands
        ax = fig.add_axes(box)
        lims = fit(lims or limits([result], [shots]), box[3] * size[1] / (box[2] * size[0]))

        def draw(k):
            _draw(ax, result, shots[k], lims, f"{result.solver}   t = {shots[k]['t']:.2f} s")
    writer = PillowWriter(fps=fps)
    with tempfile.TemporaryDirectory() as folder, plt.rc_context(look):   # a file name
        target = Path(folder) / "a.gif"
        with writer.saving(fig, target, DPI):     # each frame rendered once, by the writer
            for k in range(count):                # (FuncAnimation.save renders it twice)
                draw(k)
                writer.grab_frame()
        data = target.read_bytes()
    plt.close(fig)
    return data


def filmstrip_figure(result, count: int = SNAPSHOTS, lims=None, view=robot3d.VIEW):
    """``count`` snapshots side by side with the same limits ``lims`` (default: this
    plan's), as a figure; a 3-D drawing in 3-D, seen from ``view``."""
    import matplotlib.pyplot as plt
    shots = frames(result, count)
    if robot3d.is_spatial(result.problem.model):
        lims = lims or limits([result], [shots])
        axes = robot3d.axes_3d(None, count, ncols=3, size=(3.8, 3.6))
        for k, (ax, shot) in enumerate(zip(axes, shots)):
            _draw_3d(ax, result, shot, lims, f"t = {shot['t']:.2f} s", legend=False,
                     view=view)
        fig = axes[0].figure
        robot3d.frame_legend(axes[0])
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4))
        fig.suptitle(f"{result.solver}: {result.problem.name} (inertial frame, centre of "
                     f"mass at the origin)")
        return fig
    (x0, x1), (y0, y1) = lims = lims or limits([result], [shots])
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, count, figsize=(2.6 * count, 2.6 * (y1 - y0) / (x1 - x0)
                                                    + 1.0), layout="constrained")
        for k, (ax, shot) in enumerate(zip(np.atleast_1d(axes), shots)):
            _draw(ax, result, shot, lims, f"t = {shot['t']:.2f} s", legend=k == 0)
    fig.suptitle(f"{result.solver}: {result.problem.name}")
    return fig


def filmstrip(result, count: int = SNAPSHOTS, lims=None, view=robot3d.VIEW) -> bytes:
    """:func:`filmstrip_figure` as PNG bytes."""
    import matplotlib.pyplot as plt
    fig = filmstrip_figure(result, count, lims, view)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def save_animations(results, folder, size: tuple = SIZE) -> dict:
    """``<planner>.gif`` (``size`` pixels) and ``<planner>_filmstrip.png`` for each
    verified plan, all with the same limits, written atomically; returns
    {planner: {"gif": path, "filmstrip": path}}."""
    from ..storage.writing import write_atomic_bytes
    folder = Path(folder)
    shown = [r for r in results if r.verification is not None and can_animate(r.problem.model)]
    if not shown:
        return {}
    lims = limits(shown, [frames(r, FRAMES) for r in shown])
    written = {}
    for r in shown:
        gif_path, strip_path = folder / f"{r.solver}.gif", folder / f"{r.solver}_filmstrip.png"
        write_atomic_bytes(gif_path, gif(r, FRAMES, size=size, lims=lims))
        write_atomic_bytes(strip_path, filmstrip(r, SNAPSHOTS, lims=lims))
        written[r.solver] = {"gif": gif_path, "filmstrip": strip_path}
    return written
