"""``nhplan sweep-report runs.sqlite --out DIR``: what a sweep found, as HTML and Markdown.

For each sweep in the database: success rate per planner; the energy of each verified
plan relative to the best verified plan of the same task (1 = the best planner on that
task); how often, and by how much, each planner spends less energy than each other one
on the tasks both solved; solve-time distributions; and a map of the tasks over the
first two numerical axes (a grid: a heat map of the verified energy; random axes, or a
grid with further axes not drawn: a scatter whose coinciding tasks stand side by side),
failures marked.  A run whose planner does not apply to its task (``not_applicable``) is
no failure: it is counted, marked and stated apart, outside the success rate.  Every number is read from the database, i.e. from the
independent re-simulation of each run.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np

from ...storage.writing import staged_folder
from ...report import plots, style
from ...storage.writing import write_atomic
from ...storage.run_database import RunDatabase

MARKER = "sweep_report.md"
NOT_APPLICABLE = "not_applicable"
FAILED = {"marker": "x", "color": "#d62728", "linestyle": "none", "markersize": 5}
NA = {"marker": "o", "markerfacecolor": "none", "markeredgecolor": "0.55", "color": "0.55",
      "linestyle": "none", "markersize": 5}
TIE = 1e-3
"""Energies within this relative difference count as equal: the planners discretise the
control differently (RK4 shooting, collocation, closed forms), so the same minimum comes
out a few 1e-4 apart."""


def measure(rows: list[dict]) -> tuple[str, str]:
    """What the report compares: the control energy, or the objective the sweep's problem
    states (``objective:``, :mod:`workbench.problem.objective`) where it states another;
    (the run column, its name in words)."""
    stated = {str(r.get("problem", {}).get("objective")) for r in rows
              if r.get("problem", {}).get("objective") not in (None, "energy", {"energy": 1})}
    return ("objective", "objective J") if stated else ("energy", "energy")


def analyse(rows: list[dict], planners: list[str]) -> dict:
    """Per-planner statistics and pairwise comparisons of one sweep's runs, on the energy or
    the stated objective (:func:`measure`)."""
    what, label = measure(rows)
    best = {}
    for r in rows:
        if r["success"] and r[what] is not None:
            key = (r["task"], r["repeat"])
            best[key] = min(best.get(key, np.inf), r[what])
    ratio = {p: [] for p in planners}
    stats = {}
    for p in planners:
        rs = [r for r in rows if r["planner"] == p]
        ok = [r for r in rs if r["success"]]
        for r in ok:
            b = best[(r["task"], r["repeat"])]
            ratio[p].append(r[what] / b if b > 0 else 1.0)
        statuses = {}
        for r in rs:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        applicable = len(rs) - statuses.get(NOT_APPLICABLE, 0)
        stats[p] = {"runs": len(rs), "verified": len(ok), "applicable": applicable,
                    "not_applicable": len(rs) - applicable,
                    "rate": len(ok) / applicable if applicable else float("nan"),
                    "statuses": statuses,
                    "ratio_median": _q(ratio[p], 50), "ratio_p90": _q(ratio[p], 90),
                    "best_share": np.mean([x <= 1 + TIE for x in ratio[p]]) if ratio[p] else None,
                    "solve_median": _q([r["solve_time"] for r in ok], 50),
                    "energy_median": _q([r[what] for r in ok], 50)}
    energy = {(r["task"], r["repeat"], r["planner"]): r[what] for r in rows if r["success"]}
    pairs = {}
    for a in planners:
        for b in planners:
            if a == b:
                continue
            both = [(energy[k], energy[(k[0], k[1], b)]) for k in energy
                    if k[2] == a and (k[0], k[1], b) in energy]
            if both:
                ea, eb = np.array(both).T
                pairs[(a, b)] = {"tasks": len(both), "less": float(np.mean(ea < (1 - TIE) * eb)),
                                 "tie": float(np.mean(np.abs(ea - eb) <= TIE * eb)),
                                 "ratio_median": float(np.median(ea / np.maximum(eb, 1e-300)))}
    return {"stats": stats, "ratio": ratio, "pairs": pairs, "measure": what, "label": label}


def _q(values, q):
    values = [v for v in values if v is not None]
    return float(np.percentile(values, q)) if values else None


def figures(rows: list[dict], planners: list[str], spec: dict, found: dict) -> dict:
    """Matplotlib figures by file stem."""
    figs = {}
    fig, axes = style._new(1, 2, size=(10, 3.4))
    ax = axes[0]
    rates = [100 * np.nan_to_num(found["stats"][p]["rate"]) for p in planners]
    ax.barh(planners, rates, color=[style.color(_solver(rows, p)) for p in planners])
    for i, p in enumerate(planners):
        s = found["stats"][p]
        text = f"{s['verified']}/{s['applicable']} verified" if s["applicable"] else ""
        if s["not_applicable"]:
            text += f"{', ' if text else ''}{s['not_applicable']} not applicable"
        ax.text(101, i, text, va="center", fontsize=8,
                color="0.2" if s["applicable"] else NA["color"])
    ax.set_xlim(0, 100)
    ax.set_xlabel("verified plans of the applicable runs [%]")
    ax.set_title("success rate (not applicable runs apart)")
    ax.invert_yaxis()
    ax = axes[1]
    data = [found["ratio"][p] or [np.nan] for p in planners]
    ax.boxplot(data, orientation="horizontal", tick_labels=planners, showfliers=True)
    ax.set_xscale("log")
    label = found.get("label", "energy")
    ax.set_xlabel(f"{label} / best verified {label} of the task")
    ax.set_title(f"{'control ' if label == 'energy' else ''}{label} relative to the best "
                 f"planner")
    ax.invert_yaxis()
    figs["success_and_energy"] = fig
    figs["solve_time"] = solve_times(rows, planners)
    axes_2d = [a for a in spec.get("axes", []) if a["kind"] == "uniform" or (
        len(a["values"]) > 1 and all(isinstance(v, (int, float)) for v in a["values"]))]
    if len(axes_2d) >= 2:
        figs["task_map"] = task_map(rows, planners, axes_2d[0], axes_2d[1],
                                    found.get("measure", "energy"))
    return figs


def solve_times(rows, planners):
    """Solve time per planner: a box of the verified runs, and each failed run as a red
    cross beside it (runs that did not apply took no time: left out, and said so)."""
    fig, axes = style._new(size=(7.4, 0.9 + 0.6 * len(planners)))
    ax = axes[0]
    times = [[r["solve_time"] for r in rows if r["planner"] == p and r["success"]] or [np.nan]
             for p in planners]
    ax.boxplot(times, orientation="horizontal", tick_labels=planners)
    failed = [(r["solve_time"], i + 1) for i, p in enumerate(planners) for r in rows
              if r["planner"] == p and not r["success"] and r["status"] != NOT_APPLICABLE
              and r["solve_time"] is not None]
    if failed:
        t, y = np.array(failed).T
        ax.plot(t, y + 0.25 + _spread(len(t), 0.08), **FAILED,
                label=f"failed runs ({len(t)})")
        ax.legend(loc="best", fontsize=8)
    for i, p in enumerate(planners):
        na = sum(r["planner"] == p and r["status"] == NOT_APPLICABLE for r in rows)
        if na:
            ax.text(0.01, i + 1.3, f"{na} runs not applicable (no time)", fontsize=8,
                    color=NA["color"], transform=ax.get_yaxis_transform())
    ax.set_xscale("log")
    ax.set_xlabel("solve time [s]")
    ax.set_title("solve time: boxes of the verified runs, crosses of the failed ones")
    ax.invert_yaxis()
    return fig


def _spread(n: int, width: float) -> np.ndarray:
    """``n`` offsets evenly within +-width/2 (deterministic jitter)."""
    return (np.arange(n) % 5 / 4 - 0.5) * width if n else np.zeros(0)


def side_by_side(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, int]:
    """Offsets along the first axis that set apart the points sharing (a, b) (tasks that
    differ only in an axis not drawn), each group centred on its point, within 30 % of the
    smallest spacing of ``a``; and the largest group's size (1: nothing coincides)."""
    groups: dict = {}
    rank = np.zeros(len(a))
    for i, key in enumerate(zip(a.tolist(), b.tolist())):
        rank[i] = len(groups.setdefault(key, []))
        groups[key].append(i)
    size = np.array([len(groups[key]) for key in zip(a.tolist(), b.tolist())], int)
    most = int(size.max(initial=1))
    gaps = np.diff(np.unique(a))
    spacing = gaps.min() if len(gaps) else 1.0
    return (rank - (size - 1) / 2) * 0.3 * spacing / most, most


def task_map(rows, planners, ax_a, ax_b, key: str = "energy"):
    """Verified energy (or ``key``: the stated objective) over two axes, one panel per planner; failures as red crosses, runs
    that do not apply as grey rings; tasks that differ only in axes not drawn side by side."""
    import matplotlib.colors as mcolors
    cols = min(len(planners), 3)
    nrows = -(-len(planners) // cols)
    fig, axes = style._new(nrows, cols, size=(4.2 * cols, 3.4 * nrows))
    energies = [r[key] for r in rows if r["success"] and r[key]]
    norm = mcolors.LogNorm(min(energies), max(energies)) if energies else None
    grid = ax_a["kind"] != "uniform" and ax_b["kind"] != "uniform"
    for ax, p in zip(axes, planners):
        rs = [r for r in rows if r["planner"] == p and r["repeat"] == 0]   # repeats: timing
        a = np.array([r["inputs"][ax_a["path"]] for r in rs], float)
        b = np.array([r["inputs"][ax_b["path"]] for r in rs], float)
        e = np.array([r[key] if r["success"] else np.nan for r in rs], float)
        na = np.array([r["status"] == NOT_APPLICABLE for r in rs], bool)
        shift, stacked = side_by_side(a, b)
        if grid and stacked == 1:
            xa, xb = np.unique(a), np.unique(b)
            Z = np.full((len(xb), len(xa)), np.nan)
            Z[np.searchsorted(xb, b), np.searchsorted(xa, a)] = e
            mesh = ax.pcolormesh(xa, xb, Z, norm=norm, shading="nearest", cmap="viridis")
        else:
            ok = ~np.isnan(e)
            mesh = ax.scatter((a + shift)[ok], b[ok], c=e[ok], norm=norm, s=18, cmap="viridis")
        fail = np.isnan(e) & ~na
        for which, look, what in ((fail, FAILED, "not verified"), (na, NA, "not applicable")):
            if which.any():
                ax.plot((a + shift)[which], b[which], **look, label=f"{what} ({which.sum()})")
        hidden = sorted(set(rs[0]["inputs"]) - {ax_a["path"], ax_b["path"]}) if rs else []
        ax.set_title(p if stacked == 1 else f"{p}\n{stacked} tasks per point, side by side "
                     f"(differing in {', '.join(hidden) or 'repeat'})", fontsize=9)
        ax.set_xlabel(ax_a["path"])
        ax.set_ylabel(ax_b["path"])
        if fail.any() or na.any():
            ax.legend(loc="best", fontsize=8)
    for ax in axes[len(planners):]:
        ax.set_visible(False)
    if energies:
        fig.colorbar(mesh, ax=axes[:len(planners)].tolist(),
                     label="verified control energy" if key == "energy" else f"verified {key}")
    return fig


def _solver(rows, label):
    return next((r["solver"] for r in rows if r["planner"] == label), label)


def _fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    return f"{x:.{digits}g}"


def tables(name: str, spec: dict, rows: list[dict], found: dict, planners: list[str]) -> list:
    """(title, header, body rows) of the report's tables."""
    stats = found["stats"]
    per = [[p, stats[p]["runs"], stats[p]["not_applicable"], stats[p]["verified"],
            f"{100 * stats[p]['rate']:.1f} %" if stats[p]["applicable"] else "–",
            _fmt(stats[p]["energy_median"], 4), _fmt(stats[p]["ratio_median"]),
            _fmt(stats[p]["ratio_p90"]),
            "–" if stats[p]["best_share"] is None else f"{100 * stats[p]['best_share']:.0f} %",
            _fmt(stats[p]["solve_median"]),
            ", ".join(f"{k} {v}" for k, v in sorted(stats[p]["statuses"].items()))]
           for p in planners]
    pair = [[a, b, found["pairs"][(a, b)]["tasks"],
             f"{100 * found['pairs'][(a, b)]['less']:.1f} %",
             f"{100 * found['pairs'][(a, b)]['tie']:.1f} %",
             _fmt(found["pairs"][(a, b)]["ratio_median"], 4)]
            for a in planners for b in planners if (a, b) in found["pairs"]]
    label = found.get("label", "energy")
    return [("Per planner (success: verified of the runs the planner applies to)",
             ["planner", "runs", "not applicable", "verified", "success", f"median {label}",
              f"median {label} / best", f"p90 {label} / best", "best on task (within 0.1 %)",
              "median solve [s]", "statuses"], per),
            (f"Pairwise: {label} of A against B, on the tasks both verified",
             ["A", "B", "tasks", "A spends less (by > 0.1 %)", "within 0.1 %",
              "median E_A / E_B" if label == "energy" else "median J_A / J_B"], pair)]


def load_sweeps(db_path, sweep: str | None = None) -> tuple[dict, list, dict]:
    """The stored specs, the names of the sweeps asked for (``sweep`` or all) and their
    runs; an unknown sweep is refused in one line."""
    with RunDatabase(db_path, create=False) as db:
        specs = db.sweeps()
        names = [sweep] if sweep else list(specs)
        if sweep and sweep not in specs:
            from ...inputs.errors import InputError
            raise InputError(f"--sweep: {db_path} holds no sweep {sweep!r} (it holds: "
                             f"{', '.join(specs) or 'none'})")
        return specs, names, {n: db.runs(n) for n in names}


def write(db_path: str | Path, out: str | Path, sweep: str | None = None) -> list[Path]:
    """Write sweep_report.md, sweep_report.html and the figures into ``out``, whole."""
    specs, names, runs = load_sweeps(db_path, sweep)
    for n in names:
        _check_spec(db_path, n, specs[n], runs[n])
    sections = []
    with staged_folder(out, MARKER) as folder:
        for n in names:
            rows, spec = runs[n], specs[n]
            planners = [p["label"] for p in spec.get("planners", [])] or sorted(
                {r["planner"] for r in rows})
            planners = [p for p in planners if any(r["planner"] == p for r in rows)]
            if not rows:
                sections.append((n, spec, [], {}, []))
                continue
            found = analyse(rows, planners)
            figs = plots.save_figures(figures(rows, planners, spec, found),
                                      folder / "figures" / n, ("png",))
            sections.append((n, spec, tables(n, spec, rows, found, planners), figs, rows))
        write_atomic(folder / MARKER, markdown(db_path, sections, folder))
        write_atomic(folder / "sweep_report.html", html_page(db_path, sections))
        files = sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
    return [Path(out) / f for f in files]


def _check_spec(db_path, name: str, spec: dict, rows: list[dict]) -> None:
    """The stored sweep has the shape ``Sweep.to_dict`` writes, and every run holds a number
    for each numerical axis the task map draws (a damaged or hand-made database is refused
    in one line, before anything is written)."""
    from ...inputs.errors import InputError, shown_key

    def refuse(what: str):
        raise InputError(f"{db_path}: sweep {shown_key(name)}: {what}; the database is damaged "
                         f"or was not written by nhplan sweep")
    axes, planners = spec.get("axes", []), spec.get("planners", [])
    if not isinstance(axes, list) or not all(isinstance(a, dict) for a in axes):
        refuse("its axes are not a list of axes")
    for a in axes:
        if not isinstance(a.get("path"), str) or a.get("kind") not in ("values", "linspace",
                                                                        "uniform") \
                or not isinstance(a.get("values", []), list):
            refuse("an axis lacks its path, kind or values")
        a.setdefault("values", [])
    if not isinstance(planners, list) or not all(
            isinstance(p, dict) and isinstance(p.get("label"), str) for p in planners):
        refuse("its planners are not a list of labelled planners")
    if not isinstance(spec.get("description", ""), str):
        refuse("its description is not a text")
    drawn = [a for a in axes if a["kind"] == "uniform" or (
        len(a["values"]) > 1 and all(isinstance(v, (int, float)) for v in a["values"]))][:2]
    if len(drawn) < 2:
        return
    for r in rows:
        for a in drawn:
            value = r["inputs"].get(a["path"])
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not np.isfinite(value):
                refuse(f"run {r['id']} holds no number for the axis {shown_key(a['path'])}")


def _intro(spec: dict, rows: list[dict]) -> str:
    axes = ", ".join(f"{a['path']} ({a['kind']})" for a in spec.get("axes", [])) or "none"
    tasks = len({r["task"] for r in rows})
    stated = "" if not rows or measure(rows)[0] == "energy" else (
        f" Plans are compared by the objective the problem states, "
        f"{rows[0]['problem'].get('objective')}, from each run's re-simulation.")
    return (f"{len(rows)} runs on {tasks} tasks; axes: {axes}; seed {spec.get('seed')}, "
            f"repeat {spec.get('repeat')}; sweep file {spec.get('file')}.{stated}")


def markdown(db_path, sections, folder: Path) -> str:
    lines = [f"# Sweep report: {Path(db_path).name}", "",
             "Every number is read from the run database: energies and errors of the "
             "independent CVODES re-simulation of each run; only verified plans count as "
             "solved.", ""]
    for name, spec, tabs, figs, rows in sections:
        lines += [f"## {name}", "", spec.get("description", ""), "", _intro(spec, rows), ""]
        for title, head, body in tabs:
            lines += [f"### {title}", "", "| " + " | ".join(head) + " |",
                      "|" + "---|" * len(head)]
            lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |"
                      for r in body]
            lines.append("")
        for stem, paths in figs.items():
            lines.append(f"![{stem}]({paths['png'].relative_to(folder).as_posix()})")
        lines.append("")
    return "\n".join(lines)


def html_page(db_path, sections) -> str:
    esc = html.escape
    body = ""
    for name, spec, tabs, figs, rows in sections:
        body += f"<h2>{esc(name)}</h2><p>{esc(spec.get('description', ''))}</p>"
        body += f"<p>{esc(_intro(spec, rows))}</p>"
        for title, head, table in tabs:
            body += f"<h3>{esc(title)}</h3><div class='wide'><table><thead><tr>"
            body += "".join(f"<th>{esc(h)}</th>" for h in head) + "</tr></thead><tbody>"
            body += "".join("<tr>" + "".join(f"<td>{esc(str(c))}</td>" for c in r) + "</tr>"
                            for r in table)
            body += "</tbody></table></div>"
        for stem, paths in figs.items():
            data = base64.b64encode(paths["png"].read_bytes()).decode("ascii")
            body += (f"<figure><img alt='{esc(stem.replace('_', ' '))}' "
                     f"src='data:image/png;base64,{data}'></figure>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>nhplan sweep report: {esc(Path(db_path).name)}</title>
<style>
body {{ font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
.wide {{ overflow-x: auto; }}
table {{ border-collapse: collapse; font-size: 0.9em; margin-bottom: 1em; }}
th, td {{ border: 1px solid #ccc; padding: 4px 8px; text-align: right; }}
th {{ background: #f2f2f2; }} td:first-child, td:last-child {{ text-align: left; }}
figure {{ margin: 1em 0; }} img {{ max-width: 100%; }}
</style></head><body>
<h1>Sweep report: {esc(Path(db_path).name)}</h1>
<p>Every number is read from the run database: energies and errors of the independent
CVODES re-simulation of each run; only verified plans count as solved.</p>
{body}
</body></html>
"""
