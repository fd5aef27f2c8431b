"""The look shared by every figure: one colour per planner, line styles, the axes of a
new figure, keep-out zones.  Imported by :mod:`.robot`, :mod:`.plots` and
:mod:`.animation`; imports none of them."""

from __future__ import annotations

import zlib

import matplotlib.pyplot as plt
import numpy as np

PLANNER_STYLES = {
    # colour-blind-safe colours (Okabe & Ito); a solid wide line drawn first, narrower
    # dashed and dotted ones on top, so that coinciding curves all stay visible
    "ipopt": {"color": "#D55E00", "linestyle": "-", "marker": "o", "linewidth": 3.0},
    "lji": {"color": "#0072B2", "linestyle": "--", "marker": "s", "linewidth": 2.2},
    "lji_energy": {"color": "#000000", "linestyle": ":", "marker": "^", "linewidth": 1.8},
    "sinusoid": {"color": "#009E73", "linestyle": "-.", "marker": "D", "linewidth": 2.0},
    "best": {"color": "#CC79A7", "linestyle": (0, (6, 2, 1, 2, 1, 2)), "marker": "v",
             "linewidth": 1.6},
}
_COLOURS = ["#E69F00", "#56B4E9", "#8C564B", "#7F7F7F", "#BCBD22", "#9467BD"]
_DASHES = [(0, (8, 3)), (0, (3, 1, 1, 1)), (0, (1, 3)), (0, (5, 1, 5, 3))]
_MARKERS = ["P", "X", "*", "h", "<", ">"]
STYLE = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
         "axes.grid": True, "grid.alpha": 0.3}


def planner_style(name: str) -> dict:
    """The line style of a planner (colour, linestyle, marker, linewidth, zorder), identical
    in every figure and report; a name without a declared style gets one derived from a
    checksum of the name, so it is the same in every run.  Wider lines get a lower zorder:
    drawn under the narrower ones."""
    if name in PLANNER_STYLES:
        out = dict(PLANNER_STYLES[name])
    else:
        k = zlib.crc32(name.encode())
        out = {"color": _COLOURS[k % len(_COLOURS)], "linestyle": _DASHES[k % len(_DASHES)],
               "marker": _MARKERS[k % len(_MARKERS)], "linewidth": 1.6}
    out["zorder"] = 5 - out["linewidth"]
    return out


def color(name: str) -> str:
    """The colour of a planner, identical in every figure of every report."""
    return planner_style(name)["color"]


def _label(result) -> str:
    return result.solver if result.success else f"{result.solver} ({result.status})"


def _line(result, markevery=0.1) -> dict:
    """Keyword arguments of ``ax.plot`` for a result: its planner's style and the label,
    with the status of a failed plan (drawn faded).  Markers: ``markevery`` a fraction of
    the axes (at an offset differing per planner, so that the markers of coinciding curves
    stay apart), ``"all"`` at every point, None none."""
    out = planner_style(result.solver)
    if markevery is None:
        del out["marker"]
    elif markevery != "all":
        out["markevery"] = (0.02 * (zlib.crc32(result.solver.encode()) % 5), markevery)
    out.update(label=_label(result), alpha=1.0 if result.success else 0.6, markersize=5)
    return out


def _plotted(results):
    return [r for r in results if r.verification is not None]


def _new(nrows=1, ncols=1, size=(6.4, 3.6)):
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained")
    return fig, axes.ravel()


def _results(results) -> list:
    """A list of results, from one result or several."""
    return list(results) if isinstance(results, (list, tuple)) else [results]


def _panel_axes(ax, count: int, ncols: int = 1, size=(6.4, 2.3)) -> list:
    """``count`` axes: the given ones (an Axes, or a sequence of ``count``), or those of a
    new figure of ``count`` panels in ``ncols`` columns, each of ``size`` inches."""
    if ax is None:
        ncols = max(1, min(ncols, count))
        nrows = -(-count // ncols)
        _, axes = _new(nrows, ncols, size=(size[0] * ncols, size[1] * nrows))
        for extra in axes[count:]:
            extra.set_visible(False)
        return list(axes[:count])
    axes = [ax] if hasattr(ax, "plot") else list(np.ravel(ax))
    if len(axes) != count:
        raise ValueError(f"ax: expected {count} axes, got {len(axes)}")
    return axes


BOUND_STYLE = {"color": "0.35", "linestyle": (0, (4, 3)), "linewidth": 1.0}
ZONE_STYLE = {"facecolor": "0.85", "edgecolor": "0.35", "hatch": "///", "linewidth": 1.0}


def keep_out_zones(ax, problem, of, angle: float = 0.0) -> None:
    """The problem's keep-out circles around the point ``of`` = (x name, y name) and the
    obstacles of its planar scene (each once, named), turned by ``angle`` about the origin
    (zones of a base frame, drawn in the inertial frame of a base at that attitude)."""
    from matplotlib.patches import Circle, Polygon
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    drawn = set()
    for c in problem.constraints.path:
        if c.circle is not None and tuple(c.circle[3]) == tuple(of):
            cx, cy, r, _ = c.circle
            ax.add_patch(Circle(turn @ [cx, cy], r, **ZONE_STYLE, label=f"keep out: {c.name}"))
        obstacle = c.obstacle
        if obstacle is None or obstacle.name in drawn or obstacle.kind == "sphere":
            continue
        label = None if drawn else "obstacles (scene)"
        drawn.add(obstacle.name)
        points = obstacle.points @ turn.T
        patch = (Circle(points[0], obstacle.radius, **ZONE_STYLE, label=label)
                 if obstacle.kind == "circle" else
                 Polygon(points, closed=True, **ZONE_STYLE, label=label))
        ax.add_patch(patch)
        ax.annotate(obstacle.name, points.mean(axis=0), ha="center", va="center",
                    fontsize=7, color="0.25", zorder=6)


def scene_points(problem, lo, hi) -> np.ndarray:
    """Points (2, k) of the planar scene's obstacles (corners, circles' bounding boxes),
    clipped to the box [lo, hi] widened by half its size on each side: what a figure's
    limits hold so that the obstacles near the motion are seen and far ones do not shrink
    it."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    out = [np.zeros((2, 0))]
    for c in problem.constraints.path:
        o = c.obstacle
        if o is not None and o.kind != "sphere":
            r = np.array([[-1, -1], [1, 1]]) * o.radius if o.kind == "circle" else 0.0
            out.append((o.points if o.kind == "polygon" else o.points + r).T)
    size = 0.5 * (hi - lo)
    return np.clip(np.hstack(out), (lo - size)[:, None], (hi + size)[:, None])
