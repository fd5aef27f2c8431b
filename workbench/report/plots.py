"""Figures in the spirit of the paper's Fig. 2-3, one planner per line, overlaid.

Every function takes a list of :class:`~workbench.results.PlanResult` (those without a
verified trajectory are skipped), draws on given axes or a new figure, and returns the
figure, so results can be overlaid and saved by the caller.  Colours are fixed per
planner name (:func:`color`), the same in every figure.  Failed plans that still have a
re-simulated trajectory are drawn dashed and labelled with their status.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")          # headless: reports are written, not shown

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .style import BOUND_STYLE, _axes, _line, _new, _plotted, keep_out_zones  # noqa: E402
from .robot import snapshots  # noqa: E402

def series(result, name: str):
    """A state or model output of the verified trajectory, by name (e.g. phi, x_e)."""
    model, v = result.problem.model, result.verification
    if name in model.state_names:
        return v.q[:, model.state_index(name)]
    out = model.output_function.map(len(v.t))(v.q.T)
    out = [out] if len(model.outputs) == 1 else list(out)
    return np.array(out[list(model.outputs).index(name)]).ravel()


def _axis_label(model, name: str) -> str:
    unit = model.unit(name)
    return f"{name} [{unit}]" if unit else name


def orientation(results, ax=None):
    """The state or output the model declares as its ``orientation`` (for the SRC the
    base orientation phi, paper Fig. 2, top)."""
    fig, ax = _axes(ax)
    model = results[0].problem.model
    name = model.roles["orientation"]
    for r in _plotted(results):
        ax.plot(r.verification.t, series(r, name), **_line(r))
    ax.set(xlabel="time t [s]", ylabel=_axis_label(model, name),
           title=f"Orientation {name}")
    ax.legend(loc="best")
    return fig


def planar_path(results, ax=None):
    """The planar point the model declares as its ``path`` (for the SRC the end effector
    (x_e, y_e) in the base frame, paper Fig. 2, middle), start and goal marked."""
    fig, ax = _axes(ax, size=(5.2, 4.6))
    model = results[0].problem.model
    xn, yn = model.roles["path"]
    shown = _plotted(results)
    for r in shown:
        x, y = series(r, xn), series(r, yn)
        ax.plot(x, y, **_line(r))
        _time_marks(ax, r.verification.t, x, y, _line(r)["color"])
    if shown:
        r = shown[0]
        goal = _point(model, r.problem.qd)
        ax.plot(series(r, xn)[0], series(r, yn)[0], "ko", markersize=6, label="start")
        ax.plot(goal[0], goal[1], "k*", markersize=11, label="goal")
    keep_out_zones(ax, results[0].problem, (xn, yn))
    ax.set(xlabel=_axis_label(model, xn), ylabel=_axis_label(model, yn),
           title=f"Path of ({xn}, {yn})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig


def _time_marks(ax, t, x, y, color) -> None:
    """Arrows along the path at a quarter, half and three quarters of the horizon."""
    for frac in (0.25, 0.5, 0.75):
        i = int(np.searchsorted(t, frac * t[-1]))
        j = min(i + 1, len(t) - 1)
        if i < j and (x[j] != x[i] or y[j] != y[i]):
            ax.annotate("", xy=(x[j], y[j]), xytext=(x[i], y[i]),
                        arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2})
            ax.annotate(f"t={t[i]:.3g}", (x[i], y[i]), textcoords="offset points",
                        xytext=(4, 4), fontsize=7, color=color)


def _point(model, q) -> tuple[float, float]:
    """The ``path`` point of the configuration q."""
    out = model.output_function(q=q) if model.outputs else {}
    values = [float(q[model.state_index(n)]) if n in model.state_names else float(out[n])
              for n in model.roles["path"]]
    return values[0], values[1]


def _panels(results, names, values, unit, title, axes=None, staircase=lambda r: False,
            bounds=None):
    """One panel per name, ``values(result)[:, i]`` over time for every plotted result;
    ``bounds`` (name -> (lo, hi)) drawn as dashed grey lines."""
    shown = _plotted(results)
    if axes is None:
        _, axes = _new(len(names), 1, size=(6.4, 2.3 * len(names)))
    for i, (ax, name) in enumerate(zip(axes, names)):
        for r in shown:
            ax.plot(r.verification.t, values(r)[:, i], **_line(r),
                    drawstyle="steps-post" if staircase(r) else "default")
        if bounds and name in bounds:
            for k, level in enumerate(bounds[name]):
                ax.axhline(level, **BOUND_STYLE, label="bound" if k == 0 else None)
        ax.set(ylabel=f"{name} [{unit(name)}]" if unit(name) else name)
    axes[-1].set(xlabel="time t [s]")
    axes[0].set_title(title)
    axes[0].legend(loc="best")
    return axes[0].figure


def states(results, axes=None):
    """Every state coordinate over time, one panel each."""
    model = results[0].problem.model
    return _panels(results, model.state_names, lambda r: r.verification.q, model.unit,
                   "States over time", axes, bounds=results[0].problem.constraints.states)


def control_signals(results, axes=None):
    """Every control over time, one panel each; piecewise-constant controls as staircases."""
    model = results[0].problem.model

    def piecewise_constant(r):
        return (r.control is not None and r.control.kind == "piecewise_polynomial"
                and r.control.params.shape[1] == 2 + model.m)

    return _panels(results, model.control_names, lambda r: r.verification.u, model.unit,
                   "Controls over time", axes, piecewise_constant,
                   bounds=results[0].problem.constraints.controls)


FEASIBLE = 1e-6
"""Iterates of an NLP solver with a larger constraint violation are not plans: not drawn."""


def _energy_unit(model) -> str:
    units = {model.unit(n) for n in model.control_names}
    return f" [({units.pop()})² s]" if len(units) == 1 and "" not in units else ""


def energy_history(results, ax=None):
    """Control energy int |u|^2 at consecutive iterations (paper Fig. 3): the LJI's
    iterates, IPOPT's objective at its feasible iterates (infeasibility <= 1e-6); a level
    line at the verified energy for a closed-form plan (the sinusoid)."""
    from ..planners import planner_class
    fig, ax = _axes(ax)
    for r in results:
        style = _line(r)
        if not planner_class(r.solver).iterative:
            if r.energy is not None:
                ax.axhline(r.energy, color=style["color"], linestyle=":", linewidth=1.4,
                           label=f"{style['label']} (closed form)")
            continue
        points = [(h["iteration"], h.get("control_energy", h.get("objective")))
                  for h in r.history if h.get("infeasibility", 0.0) <= FEASIBLE]
        points = [(i, e) for i, e in points if e is not None]
        if points:
            ax.plot(*zip(*points), marker="o", markersize=3.5, **style)
    ax.set(xlabel="iteration", ylabel="control energy ∫|u|² dt" +
           _energy_unit(results[0].problem.model),
           title="Control energy at consecutive iterations", yscale="log")
    ax.legend(loc="best")
    return fig


def homotopy_error(results, ax=None):
    """|e| = |H(u) - qd| of the collocated end-point map at each iteration (log scale): how
    the homotopy (18) converges, (11) predicting the factor (1 - step) per step."""
    fig, ax = _axes(ax)
    shown = False
    for r in results:
        points = [(h["iteration"], h["error"]) for h in r.history
                  if "error" in h and h["error"] > 0]
        if points:
            ax.plot(*zip(*points), marker="o", markersize=3.5, **_line(r))
            shown = True
    ax.set(xlabel="iteration", ylabel="end-point error |H(u) − qd|",
           title="End-point error of the homotopy", yscale="log")
    if shown:
        ax.legend(loc="best")
    return fig


def figures(results) -> dict:
    """All figures that apply to the results' model, by file stem."""
    model = results[0].problem.model
    out = {}
    if "orientation" in model.roles and model.roles["orientation"] not in model.state_names:
        out["orientation"] = orientation(results)          # a state is in the states figure
    if "path" in model.roles:
        out["path"] = planar_path(results)
    if model.drawing:
        out["robot"] = snapshots(results)
    out["states"] = states(results)
    out["controls"] = control_signals(results)
    out["energy_history"] = energy_history(results)
    if any("error" in h for r in results for h in r.history):
        out["homotopy_error"] = homotopy_error(results)
    return out


def save_figures(figs: dict, folder, formats=("png", "svg")) -> dict:
    """Write each figure in each format, atomically; returns {stem: {format: path}}."""
    import io
    from pathlib import Path
    from ..storage.writing import write_atomic_bytes
    folder = Path(folder)
    written = {}
    for stem, fig in figs.items():
        written[stem] = {}
        for fmt in formats:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, dpi=150)
            path = folder / f"{stem}.{fmt}"
            write_atomic_bytes(path, buf.getvalue())
            written[stem][fmt] = path
        plt.close(fig)
    return written
