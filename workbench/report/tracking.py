"""Figures of executed plans: the funnel of perturbed motions around the plan, and the
distribution of end errors, open against closed loop, and the study's HTML page
(``nhplan track --out``)."""

from __future__ import annotations

import numpy as np

from .style import _new


def funnel(tracker, study: dict):
    """The funnel of perturbed motions around the plan: for every state, the distance
    |q_i(t) - q*_i(t)| of each run to the plan at the sample times and at T, open loop (red)
    and closed loop (blue), on a log scale (the two differ by orders of magnitude; a linear
    plot of the states hides both under the plan's line; distances below 1e-12, such as
    those of the joints an open loop drives exactly, are left out); returns the figure."""
    model = tracker.problem.model
    names = list(model.state_names)
    fig, axes = _new(len(names), 1, size=(7.0, 1.9 * len(names) + 0.6))
    t = np.r_[tracker.times, tracker.problem.T]
    floor = 1e-12
    for i, (ax, name) in enumerate(zip(axes, names)):
        for mode, colour in (("open", "#d62728"), ("closed", "#1f77b4")):
            for k, run in enumerate(study[mode]):
                q = np.r_[run.q[:, i], run.end[i]] if len(run.q) == len(t) - 1 else run.q[:, i]
                gap = np.abs(q - tracker.q_nominal[:len(q), i])
                ax.plot(t[:len(q)], np.where(gap > floor, gap, np.nan), color=colour,
                        alpha=0.3, linewidth=0.8, label=f"{mode} loop" if k == 0 else None)
        unit = model.unit(name)
        ax.set_yscale("log")
        ax.set_ylabel(f"|{name} - plan|" + (f" [{unit}]" if unit else ""))
    axes[-1].set_xlabel("time t [s]")
    axes[0].set_title(f"{len(study['open'])} perturbed runs: distance to the plan")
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


def html_page(title: str, lines: list[str], table: dict, sensitivity: list[tuple[str, float]],
              figures: dict, command: str) -> str:
    """The study as one self-contained HTML page: what ran, the open- against closed-loop
    table, the sensitivities, and the figures (PNG files, embedded)."""
    import base64
    import html
    esc = html.escape
    head = "".join(f"<th>{h}</th>" for h in ("loop", "median", "p95", "max", "within tolerance",
                                             "added energy"))
    body = "".join(
        f"<tr><td>{mode}</td><td>{row['median']:.3e}</td><td>{row['p95']:.3e}</td>"
        f"<td>{row['max']:.3e}</td><td>{100 * row['within_tolerance']:.0f} %</td>"
        f"<td>{row['added_energy']:.3e}</td></tr>" for mode, row in table.items())
    ranked = "".join(f"<tr><td>{esc(name)}</td><td>{value:.3g}</td></tr>"
                     for name, value in sensitivity)
    images = "".join(
        f"<figure><img alt='{esc(stem.replace('_', ' '))}' src='data:image/png;base64,"
        f"{base64.b64encode(path.read_bytes()).decode('ascii')}'></figure>"
        for stem, path in figures.items())
    text = "".join(f"<p>{esc(line)}</p>" for line in lines)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>nhplan track: {esc(title)}</title>
<style>
body {{ font-family: sans-serif; max-width: 1000px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; font-size: 0.9em; margin-bottom: 1em; }}
th, td {{ border: 1px solid #ccc; padding: 4px 8px; text-align: right; }}
th {{ background: #f2f2f2; }} td:first-child {{ text-align: left; }}
figure {{ margin: 1em 0; }} img {{ max-width: 100%; }} code {{ background: #f7f7f7; }}
</style></head><body>
<h1>Executing the plan: {esc(title)}</h1>
{text}
<p>Reproduce: <code>{esc(command)}</code></p>
<h2>End error to the goal, open against closed loop</h2>
<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>
<h2>Sensitivity of the end point, |dq(T)/dp| &middot; |p|</h2>
<table><thead><tr><th>parameter</th><th>change of q(T) for a 100 % change of p</th></tr></thead>
<tbody>{ranked}</tbody></table>
{images}
</body></html>
"""
