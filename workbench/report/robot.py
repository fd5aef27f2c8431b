"""The robot as its model draws it: the polylines of the model file's ``drawing``,
evaluated at configurations of a verified trajectory."""

from __future__ import annotations

import numpy as np

from .style import _axes, _line, _plotted, keep_out_zones


def polylines(model, q) -> list[tuple[np.ndarray, bool]]:
    """(points of shape (2, k), closed) for each polyline of the drawing at ``q``."""
    out = model.drawing_function(q)
    out = [out] if len(model.drawing) == 1 else list(out)
    return [(np.array(o), model.drawing[name][1]) for o, name in zip(out, model.drawing)]


def draw(ax, model, q, label=None, **style) -> None:
    """Draw the robot at configuration ``q`` on ``ax`` (``label`` on its first polyline)."""
    for k, (points, closed) in enumerate(polylines(model, q)):
        if closed:
            points = np.hstack([points, points[:, :1]])
        ax.plot(points[0], points[1], label=label if k == 0 else None, **style)


def snapshots(results, count: int = 6, ax=None):
    """Each verified plan's robot at ``count`` evenly spaced instants (fading in with
    time, in the planner's colour), and the goal configuration in black."""
    fig, ax = _axes(ax, size=(5.6, 4.8))
    shown = _plotted(results)
    model = results[0].problem.model
    for r in shown:
        style = _line(r)
        v = r.verification
        for k, i in enumerate(np.linspace(0, len(v.t) - 1, count).round().astype(int)):
            draw(ax, model, v.q[i], color=style["color"], linestyle=style["linestyle"],
                 alpha=0.25 + 0.75 * k / max(1, count - 1), linewidth=1.4,
                 label=style["label"] if k == count - 1 else None)
    draw(ax, model, results[0].problem.qd, color="black", linestyle=":", linewidth=1.2,
         label="goal")
    if "path" in model.roles:
        keep_out_zones(ax, results[0].problem, model.roles["path"])
    ax.set(title=f"The robot at {count} instants", xlabel="x", ylabel="y")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig
