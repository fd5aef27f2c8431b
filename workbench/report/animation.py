"""The robot moving: a GIF (matplotlib's Pillow writer) and a filmstrip PNG of one plan.

Frames are drawn from the model's declared ``drawing`` at instants of the verified
trajectory, with the trace of the ``path`` point and the problem's keep-out zones; a model
with a path point but no drawing is shown as that point.  :func:`frames` is the one place
the content of a frame is computed, for the GIF, the filmstrip and the tests.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .plots import series
from .style import STYLE, _line, keep_out_zones
from .robot import polylines


def can_animate(model) -> bool:
    return bool(model.drawing) or "path" in model.roles


def frames(result, count: int) -> list[dict]:
    """``count`` instants from t = 0 to T: time, state, the robot's polylines and the path
    point's trace up to that instant."""
    v, model = result.verification, result.problem.model
    index = np.linspace(0, len(v.t) - 1, count).round().astype(int)
    trace = None
    if "path" in model.roles:
        x, y = (series(result, n) for n in model.roles["path"])
        trace = np.vstack([x, y])
    out = []
    for i in index:
        out.append({"t": float(v.t[i]), "q": v.q[i],
                    "robot": polylines(model, v.q[i]) if model.drawing else [],
                    "trace": None if trace is None else trace[:, :i + 1]})
    return out


def _limits(result, shots) -> tuple:
    pts = [p for s in shots for p, _ in s["robot"]] + [s["trace"] for s in shots
                                                        if s["trace"] is not None]
    allp = np.hstack(pts)
    lo, hi = allp.min(axis=1), allp.max(axis=1)
    pad = 0.08 * max(hi - lo) + 1e-3
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def _draw(ax, result, shot, limits) -> None:
    style = _line(result)
    model = result.problem.model
    ax.clear()
    if "path" in model.roles:
        keep_out_zones(ax, result.problem, model.roles["path"])
    if shot["trace"] is not None:
        ax.plot(*shot["trace"], color=style["color"], linewidth=1.0, alpha=0.6)
        ax.plot(*shot["trace"][:, -1], "o", color=style["color"], markersize=4)
    for points, closed in shot["robot"]:
        if closed:
            points = np.hstack([points, points[:, :1]])
        ax.plot(points[0], points[1], color="black", linewidth=2.0)
    ax.set(xlim=limits[0], ylim=limits[1], title=f"{result.solver}   t = {shot['t']:.2f}")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)


def gif(result, count: int = 60, fps: int = 15) -> bytes:
    """The animation as GIF bytes (``count`` frames)."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    shots = frames(result, count)
    limits = _limits(result, shots)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(4, 4), layout="constrained")
    anim = FuncAnimation(fig, lambda k: _draw(ax, result, shots[k], limits), frames=count)
    import tempfile
    with tempfile.TemporaryDirectory() as folder:      # the writer needs a file name
        target = Path(folder) / "a.gif"
        anim.save(target, writer=PillowWriter(fps=fps), dpi=72)
        data = target.read_bytes()
    plt.close(fig)
    return data


def filmstrip(result, count: int = 6) -> bytes:
    """``count`` snapshots side by side, as PNG bytes."""
    import matplotlib.pyplot as plt
    shots = frames(result, count)
    limits = _limits(result, shots)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, count, figsize=(2.4 * count, 2.6), layout="constrained")
    for ax, shot in zip(np.atleast_1d(axes), shots):
        _draw(ax, result, shot, limits)
        ax.set_title(f"t = {shot['t']:.2f}")
    fig.suptitle(f"{result.solver}: {result.problem.name}")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def save_animations(results, folder) -> dict:
    """``<planner>.gif`` and ``<planner>_filmstrip.png`` for each verified plan, written
    atomically; returns {planner: {"gif": path, "filmstrip": path}}."""
    from ..storage.writing import write_atomic_bytes
    folder = Path(folder)
    written = {}
    for r in results:
        if r.verification is None or not can_animate(r.problem.model):
            continue
        gif_path, strip_path = folder / f"{r.solver}.gif", folder / f"{r.solver}_filmstrip.png"
        write_atomic_bytes(gif_path, gif(r))
        write_atomic_bytes(strip_path, filmstrip(r))
        written[r.solver] = {"gif": gif_path, "filmstrip": strip_path}
    return written
