"""Figures in the spirit of the paper's Fig. 2-3, one planner per line, overlaid.

For notebooks, the ``plot_*`` functions take one :class:`~workbench.results.PlanResult`
or a list (those without a verified trajectory are skipped), draw on the given ``ax=``
(an Axes, or a sequence of Axes for the figures of several panels) or on a new figure,
and return their axes.  The figures of a report (:func:`figures`) are built from them.
Each planner has one colour, line style and marker (:func:`.style.planner_style`), the
same in every figure; failed plans that still have a re-simulated trajectory are drawn
faded and labelled with their status.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .style import (BOUND_STYLE, _line, _panel_axes, _plotted, _results,  # noqa: E402
                    keep_out_zones)
from ..models.spatial import rotation_between  # noqa: E402
from . import robot3d  # noqa: E402
from .robot import plot_robot, snapshots  # noqa: E402

__all__ = ["plot_states", "plot_controls", "plot_orientation", "plot_attitude", "plot_path",
           "plot_energy_history", "plot_homotopy_error", "plot_robot", "figures",
           "save_figures", "series"]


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


def plot_orientation(results, ax=None):
    """The state or output the model declares as its ``orientation`` over time (for the
    SRC the base orientation phi, paper Fig. 2, top); returns the axes."""
    results = _results(results)
    ax, = _panel_axes(ax, 1, size=(6.4, 3.6))
    model = results[0].problem.model
    name = model.roles["orientation"]
    for r in _plotted(results):
        ax.plot(r.verification.t, series(r, name), **_line(r))
    ax.set(xlabel="time t [s]", ylabel=_axis_label(model, name),
           title=f"Orientation {name}")
    ax.legend(loc="best")
    return ax


GOAL_STYLE = {"color": "0.3", "linestyle": (0, (5, 3)), "linewidth": 1.2}
"""The goal's rotation from the start, in the attitude plot."""
AXIS_SHOWN = 1e-4
"""The rotation axis is not drawn where the angle is below this share of its largest value
(at the start it is undefined, and near it numerically meaningless)."""


def attitude_change(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, angle, axis) of the base's rotation from its start attitude along the verified
    trajectory of a model with a quaternion state: the angle in [0, pi] of the rotation
    from q(0) to q(t) and its unit axis (rows) in the start's base frame, NaN where the
    angle is below :data:`AXIS_SHOWN` of its largest."""
    model, v = result.problem.model, result.verification
    q = v.q[:, list(model.quaternion)]
    turns = [rotation_between(q[0], qk) for qk in q]
    angle = np.array([a for a, _ in turns])
    axis = np.array([x for _, x in turns])
    axis[angle <= AXIS_SHOWN * angle.max()] = np.nan
    return v.t, angle, axis


def plot_attitude(results, ax=None) -> list:
    """The base attitude of a spatial robot over time: the angle of its rotation from the
    start attitude (radians, degrees on the right) and the components of that rotation's
    unit axis in the start's base frame, one panel each (``ax``: 4 Axes); returns the axes."""
    results = _results(results)
    changes = {id(r): attitude_change(r) for r in _plotted(results)}
    names = ("angle", "axis x", "axis y", "axis z")
    axes = _panels(results, names, lambda r: np.column_stack(changes[id(r)][1:]),
                   lambda n: "rad" if n == names[0] else "",
                   "Base attitude: the rotation from its start (axis in the start's base "
                   "frame)", ax)
    axes[0].secondary_yaxis("right", functions=(np.degrees, np.radians)).set_ylabel("angle [deg]")
    problem = results[0].problem
    idx = list(problem.model.quaternion)
    goal = rotation_between(problem.q0[idx], problem.qd[idx])
    for a, level in zip(axes, [goal[0], *goal[1]] if goal[0] > 0 else [0.0]):
        a.axhline(level, **GOAL_STYLE, label="goal")
    for a in axes[1:]:
        a.set_ylim(-1.1, 1.1)
    axes[0].legend(loc="best")
    return axes


def plot_path(results, ax=None):
    """The planar point the model declares as its ``path`` (for the SRC the end effector
    (x_e, y_e) in the base frame, paper Fig. 2, middle), start and goal marked; returns
    the axes."""
    results = _results(results)
    ax, = _panel_axes(ax, 1, size=(5.2, 4.6))
    model = results[0].problem.model
    xn, yn = model.roles["path"]
    shown = _plotted(results)
    for r in shown:
        x, y = series(r, xn), series(r, yn)
        ax.plot(x, y, **_line(r))
        _time_marks(ax, r.verification.t, x, y, _line(r)["color"])
    if shown:
        r = shown[0]
        goal = path_point(model, r.problem.qd)
        ax.plot(series(r, xn)[0], series(r, yn)[0], "ko", markersize=6, label="start")
        ax.plot(goal[0], goal[1], "k*", markersize=11, label="goal")
    keep_out_zones(ax, results[0].problem, (xn, yn))
    ax.set(xlabel=_axis_label(model, xn), ylabel=_axis_label(model, yn),
           title=f"Path of ({xn}, {yn})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return ax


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


def path_point(model, q) -> tuple[float, float]:
    """The ``path`` point of the configuration q."""
    out = model.output_function(q=q) if model.outputs else {}
    values = [float(q[model.state_index(n)]) if n in model.state_names else float(out[n])
              for n in model.roles["path"]]
    return values[0], values[1]


def _panels(results, names, values, unit, title, axes=None, staircase=lambda r: False,
            bounds=None) -> list:
    """One panel per name, ``values(result)[:, i]`` over time for every plotted result;
    ``bounds`` (name -> (lo, hi)) drawn as dashed grey lines; returns the axes."""
    shown = _plotted(results)
    axes = _panel_axes(axes, len(names))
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
    return axes


def plot_states(results, ax=None) -> list:
    """Every state coordinate over time, one panel each (``ax``: one Axes per state);
    returns the axes."""
    results = _results(results)
    model = results[0].problem.model
    return _panels(results, model.state_names, lambda r: r.verification.q, model.unit,
                   "States over time", ax, bounds=results[0].problem.constraints.states)


def plot_controls(results, ax=None) -> list:
    """Every control over time, one panel each (``ax``: one Axes per control);
    piecewise-constant controls as staircases; returns the axes."""
    results = _results(results)
    model = results[0].problem.model

    def piecewise_constant(r):
        return (r.control is not None and r.control.kind == "piecewise_polynomial"
                and r.control.params.shape[1] == 2 + model.m)

    return _panels(results, model.control_names, lambda r: r.verification.u, model.unit,
                   "Controls over time", ax, piecewise_constant,
                   bounds=results[0].problem.constraints.controls)


FEASIBLE = 1e-6
"""Iterates of an NLP solver with a larger constraint violation are not plans: not drawn."""


def _energy_unit(model) -> str:
    units = {model.unit(n) for n in model.control_names}
    return f" [({units.pop()})² s]" if len(units) == 1 and "" not in units else ""


def history_line(history, value) -> tuple[list, list]:
    """(iterations, values) of an iteration history, ``value(row)`` None where a row is not
    drawn; a NaN pair where the iteration counter goes back (a restarted solver, whose
    histories were concatenated), so that the line breaks there instead of joining."""
    xs, ys, run, last, drawn = [], [], 0, None, None
    for h in history:
        run += last is not None and h["iteration"] <= last
        last = h["iteration"]
        v = value(h)
        if v is None:
            continue
        if drawn is not None and drawn != run:
            xs.append(np.nan)
            ys.append(np.nan)
        xs.append(h["iteration"])
        ys.append(v)
        drawn = run
    return xs, ys


def plot_energy_history(results, ax=None):
    """Control energy int |u|^2 at consecutive iterations (paper Fig. 3): the LJI's
    iterates, IPOPT's objective at its feasible iterates (infeasibility <= 1e-6), a break
    where a restart begins the count again; a level line at the verified energy for a
    closed-form plan (the sinusoid).  Returns the axes."""
    from ..planners import planner_class
    results = _results(results)
    ax, = _panel_axes(ax, 1, size=(6.4, 3.6))
    for r in results:
        style = _line(r, markevery="all")
        if not planner_class(r.solver).iterative:
            if r.energy is not None:
                ax.axhline(r.energy, **{**style, "marker": None,
                                        "label": f"{style['label']} (closed form)"})
            continue
        xs, ys = history_line(r.history, lambda h: h.get("control_energy", h.get(
            "objective")) if h.get("infeasibility", 0.0) <= FEASIBLE else None)
        if xs:
            ax.plot(xs, ys, **style)
    ax.set(xlabel="iteration (a restart begins again at 0)", ylabel="control energy ∫|u|² dt"
           + _energy_unit(results[0].problem.model),
           title="Control energy at consecutive iterations", yscale="log")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best")
    return ax


def plot_homotopy_error(results, ax=None):
    """|e| = |H(u) - qd| of the collocated end-point map at each iteration (log scale): how
    the homotopy (18) converges, (11) predicting the factor (1 - step) per step.  Returns
    the axes."""
    results = _results(results)
    ax, = _panel_axes(ax, 1, size=(6.4, 3.6))
    shown = False
    for r in results:
        xs, ys = history_line(r.history, lambda h: h["error"] if h.get("error", 0) > 0
                              else None)
        if xs:
            ax.plot(xs, ys, **_line(r, markevery="all"))
            shown = True
    ax.set(xlabel="iteration", ylabel="end-point error |H(u) − qd|",
           title="End-point error of the homotopy", yscale="log")
    if shown:
        ax.legend(loc="best")
    return ax


def _figure(plot):
    """A figure function of a ``plot_*`` function (a report's figures are whole figures)."""
    def figure(results, ax=None):
        axes = plot(results, ax)
        return (axes if hasattr(axes, "figure") else axes[0]).figure
    figure.__doc__ = f"The figure of :func:`{plot.__name__}`."
    return figure


orientation, planar_path = _figure(plot_orientation), _figure(plot_path)
attitude = _figure(plot_attitude)
states, control_signals = _figure(plot_states), _figure(plot_controls)
energy_history, homotopy_error = _figure(plot_energy_history), _figure(plot_homotopy_error)


def figures(results, only=None) -> dict:
    """All figures that apply to the results' model, by file stem (``only``: a collection
    of stems, the others not drawn)."""
    model = results[0].problem.model
    applies = {
        "orientation": "orientation" in model.roles
        and model.roles["orientation"] not in model.state_names,   # a state: in "states"
        "attitude": model.quaternion is not None,
        "path": "path" in model.roles,
        "robot": bool(model.drawing) or robot3d.is_spatial(model),
        "states": True, "controls": True, "energy_history": True,
        "homotopy_error": any("error" in h for r in results for h in r.history)}
    draw = {"orientation": orientation, "attitude": attitude, "path": planar_path,
            "robot": snapshots, "states": states, "controls": control_signals,
            "energy_history": energy_history, "homotopy_error": homotopy_error}
    return {stem: draw[stem](results) for stem, yes in applies.items()
            if yes and (only is None or stem in only)}


def save_figures(figs: dict, folder, formats=("png", "svg")) -> dict:
    """Write each figure in each format, atomically; returns {stem: {format: path}}.  The
    layout (constrained) is computed for the first format and kept for the others (each
    would otherwise lay the figure out again: a third of an SVG's time)."""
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
            fig.set_layout_engine("none")            # the axes stay where the first put them
            path = folder / f"{stem}.{fmt}"
            write_atomic_bytes(path, buf.getvalue())
            written[stem][fmt] = path
        plt.close(fig)
    return written
