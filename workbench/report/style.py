"""The look shared by every figure: one colour per planner, line styles, the axes of a
new figure, keep-out zones.  Imported by :mod:`.robot`, :mod:`.plots` and
:mod:`.animation`; imports none of them."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")          # headless: reports are written, not shown

import matplotlib.pyplot as plt  # noqa: E402

PALETTE = {"lji": "#1f77b4", "ipopt": "#d62728", "sinusoid": "#2ca02c"}
_EXTRA = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]
STYLE = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
         "axes.grid": True, "grid.alpha": 0.3}


def color(name: str) -> str:
    """The colour of a planner, identical in every figure of every report."""
    if name in PALETTE:
        return PALETTE[name]
    return _EXTRA[sum(map(ord, name)) % len(_EXTRA)]


def _label(result) -> str:
    return result.solver if result.success else f"{result.solver} ({result.status})"


def _line(result) -> dict:
    return {"color": color(result.solver), "label": _label(result),
            "linestyle": "-" if result.success else "--", "linewidth": 1.6}


def _plotted(results):
    return [r for r in results if r.verification is not None]


def _new(nrows=1, ncols=1, size=(6.4, 3.6)):
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained")
    return fig, axes.ravel()


def _axes(ax, size=(6.4, 3.6)):
    """The given axes and their figure, or a new single-panel figure."""
    if ax is not None:
        return ax.figure, ax
    fig, axes = _new(size=size)
    return fig, axes[0]


BOUND_STYLE = {"color": "0.35", "linestyle": (0, (4, 3)), "linewidth": 1.0}
ZONE_STYLE = {"facecolor": "0.85", "edgecolor": "0.35", "hatch": "///", "linewidth": 1.0}


def keep_out_zones(ax, problem, of) -> None:
    """The problem's keep-out circles around the point ``of`` = (x name, y name)."""
    from matplotlib.patches import Circle
    for c in problem.constraints.path:
        if c.circle is not None and tuple(c.circle[3]) == tuple(of):
            cx, cy, r, _ = c.circle
            ax.add_patch(Circle((cx, cy), r, **ZONE_STYLE, label=f"keep out: {c.name}"))
