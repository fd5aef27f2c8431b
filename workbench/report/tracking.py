"""Figures of executed plans: the funnel of perturbed motions around the plan, and the
distribution of end errors, open against closed loop (``nhplan track --out``)."""

from __future__ import annotations

import numpy as np

from .style import _new


def funnel(tracker, study: dict):
    """Every state over time at the sample times: the perturbed runs open loop (red) and
    closed loop (blue) around the plan (black); returns the figure."""
    model = tracker.problem.model
    names = list(model.state_names)
    fig, axes = _new(len(names), 1, size=(7.0, 1.9 * len(names) + 0.6))
    t = np.r_[tracker.times, tracker.problem.T]
    for i, (ax, name) in enumerate(zip(axes, names)):
        for mode, colour in (("open", "#d62728"), ("closed", "#1f77b4")):
            for k, run in enumerate(study[mode]):
                ax.plot(t, np.r_[run.q[:, i], run.end[i]], color=colour, alpha=0.25,
                        linewidth=0.8, label=f"{mode} loop" if k == 0 else None)
        ax.plot(t, tracker.q_nominal[:, i], color="black", linewidth=1.4, label="plan")
        unit = model.unit(name)
        ax.set_ylabel(f"{name} [{unit}]" if unit else name)
    axes[-1].set_xlabel("time t [s]")
    axes[0].set_title(f"{len(study['open'])} perturbed runs around the plan")
    axes[0].legend(loc="best", fontsize=8)
    return fig


def end_errors(study: dict, tolerance: float):
    """Histograms of the end error (log scale), open and closed loop, the tolerance marked."""
    fig, axes = _new(size=(6.4, 3.4))
    ax = axes[0]
    errors = {mode: np.array([r.error for r in study[mode]]) for mode in ("open", "closed")}
    low = max(min(e.min() for e in errors.values()), 1e-16)
    high = max(e.max() for e in errors.values())
    bins = np.logspace(np.log10(low), np.log10(high) + 1e-9, 30)
    for mode, colour in (("open", "#d62728"), ("closed", "#1f77b4")):
        ax.hist(np.maximum(errors[mode], low), bins=bins, color=colour, alpha=0.6,
                label=f"{mode} loop (p95 {np.percentile(errors[mode], 95):.2e})")
    ax.axvline(tolerance, color="0.3", linestyle="--", label=f"tolerance {tolerance:g}")
    ax.set(xscale="log", xlabel="end error to the goal", ylabel="runs",
           title="End error of the perturbed runs")
    ax.legend(loc="best", fontsize=8)
    return fig
