"""``nhplan compare``: every planner on one problem, one table, one set of figures.

A planner that does not apply, is given bad settings, or fails does not stop the
report: its row shows the status and the message, and the others still run.
"""

from __future__ import annotations

import base64
import html
import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..inputs.errors import InputError
from ..planners import PLANNERS, planner_class
from ..results import PlanResult
from ..solve import solve
from ..planners.status import Status
from ..problem.task import Problem
from ..verification.quality import relative_warnings
from ..results import jsonable, save, versions
from ..storage.writing import write_atomic
from . import plots, style


@dataclass
class Entry:
    """One planner's row: a result, or why there is none."""
    solver: str
    result: PlanResult | None
    status: str
    message: str


def run(problem: Problem, solvers: list[str] | None = None, log=print) -> list[Entry]:
    """Run the named planners (default: all registered that apply) on ``problem``."""
    names = solvers or sorted(PLANNERS)
    for name in names:
        planner_class(name)                           # unknown names fail before any work
    entries = []
    for name in names:
        try:
            result = solve(problem, solver=name)
        except InputError as exc:
            log(f"  {name}: bad input - {exc}")
            entries.append(Entry(name, None, "bad_input", str(exc)))
            continue
        if result.status is Status.NOT_APPLICABLE:         # a row, but no result files
            log(f"  {name}: not applicable - {result.message}")
            entries.append(Entry(name, None, result.status, result.message))
            continue
        err = result.endpoint_error
        log(f"  {name}: {result.status}, verified error "
            f"{'-' if err is None else f'{err:.2e}'}, energy "
            f"{'-' if result.energy is None else f'{result.energy:.4e}'}")
        entries.append(Entry(name, result, result.status, result.message))
    for name, extra in relative_warnings([e.result for e in entries]).items():
        entry = next(e for e in entries if e.solver == name)
        entry.result.warnings += extra
    for e in entries:
        for w in (e.result.warnings if e.result is not None else []):
            log(f"  {e.solver}: warning - {w}")
    return entries


def columns(model, constrained=False, problem=None) -> list[tuple[str, str]]:
    """(key, label) of the table's columns; the orientation and path columns appear for
    models that declare those roles, labelled with the model's own names; the objective
    and the chosen T where ``problem`` states another objective or a free horizon."""
    pose = problem is not None and problem.goal.kind == "pose"
    cols = [("planner", "planner"), ("status", "status"),
            ("verified_endpoint_error", "verified error to the pose" if pose
             else "verified |q(T) − qd|"),
            ("control_energy", "control energy ∫|u|² dt"),
            ("state_energy", "state energy ∫|q̇|² dt")]
    if problem is not None and not problem.objective.is_default:
        cols.append(("objective", f"objective J = {problem.objective.describe(model.control_names)}"))
    if problem is not None and problem.free_horizon is not None:
        cols.append(("horizon", "chosen T"))
    if "orientation" in model.roles:
        name = model.roles["orientation"]
        unit = model.unit(name)
        cols.append(("max_orientation", f"largest |{name}|" + (f" [{unit}]" if unit else "")))
    if "path" in model.roles:
        x, y = model.roles["path"]
        unit = model.unit(x)
        cols.append(("path_length", f"path of ({x}, {y})" + (f" [{unit}]" if unit else "")))
    if constrained:
        cols.append(("constraint_margin", "smallest constraint margin"))
    return cols + [("iterations", "iterations"), ("time_build", "build [s]"),
                   ("time_solve", "solve [s]"), ("time_verify", "verify [s]")]


def row(entry: Entry, model) -> dict:
    """The table row of an entry (None where a metric does not exist)."""
    out = {key: None for key, _ in columns(model, True)}
    out.update(objective=None, horizon=None)
    out.update(planner=entry.solver, status=entry.status)
    r = entry.result
    if r is None:
        return out
    m = r.metrics()
    out.update({k: m[k] for k in ("verified_endpoint_error", "control_energy", "state_energy",
                                  "path_length", "objective", "horizon")})
    out["iterations"] = r.iterations if planner_class(r.solver).iterative else None
    for phase in ("build", "solve", "verify"):
        out[f"time_{phase}"] = r.times.get(phase)
    if r.verification is not None and r.verification.margins:
        worst = min(r.verification.margins, key=lambda m: m["margin"])
        out["constraint_margin"] = f"{worst['margin']:.3g} ({worst['constraint']})"
    if r.verification is not None and "orientation" in model.roles:
        out["max_orientation"] = float(np.max(np.abs(plots.series(r, model.roles["orientation"]))))
    return out


def _fmt(key: str, value) -> str:
    if value is None:
        return "–"
    if isinstance(value, str):
        return value
    if key == "iterations":
        return str(value)
    if key.startswith("time_"):
        return f"{value:.3f}"
    return f"{value:.4e}" if key in ("verified_endpoint_error",) else f"{value:.6g}"


def command(problem_path: str, solvers: list[str], out_dir: str, animate: bool = False) -> str:
    """The command that rebuilds the report, with absolute paths: it works from any folder."""
    return (f"nhplan compare {shlex.quote(str(Path(problem_path).resolve()))} --solvers "
            f"{','.join(solvers)} --out {shlex.quote(str(Path(out_dir).resolve()))}"
            + (" --animate" if animate else ""))


BODY_WIDTH = 1100
"""Width of the HTML report's page in pixels: the table's headers wrap to fit it (and a
table still wider scrolls within it)."""

WIDE = {"robot"}
"""Figures of one panel per planner: the whole width of the page, not half."""

MARKER = "report.md"
"""The file that marks a folder as a comparison report (which a new one may replace)."""


def write(problem: Problem, entries: list[Entry], out_dir: str | Path, problem_path: str,
          formats=("png", "svg"), animations: dict | None = None,
          shown_as: str | Path | None = None) -> list[Path]:
    """Write result files, figures, report.md and report.html into ``out_dir`` (a fresh
    folder: ``nhplan compare`` stages it and renames it to ``shown_as`` at the end)."""
    out = Path(out_dir)
    written = []
    for e in entries:
        if e.result is not None:
            written += save(e.result, out / e.solver)
    results = [e.result for e in entries if e.result is not None]
    figs = plots.save_figures(plots.figures(results), out / "figures", formats) if results else {}
    rows = [row(e, problem.model) for e in entries]
    cmd = command(problem_path, [e.solver for e in entries], str(shown_as or out_dir),
                  bool(animations))
    write_atomic(out / "report.md", markdown(problem, entries, rows, figs, cmd, out))
    write_atomic(out / "report.html", html_report(problem, entries, rows, figs, cmd,
                                                  animations or {}))
    return written + [out / "report.md", out / "report.html"] + [
        p for f in figs.values() for p in f.values()]


def _md(text: str) -> str:
    """A table cell of Markdown: a literal | must be escaped, or it splits the cell."""
    return text.replace("|", "\\|")


def markdown_table(rows: list[dict], model, constrained=False, escape=True,
                   problem=None) -> str:
    """The comparison table in Markdown (``escape=False``: for a terminal, where the
    escapes a Markdown renderer needs would show as backslashes)."""
    cols = columns(model, constrained, problem)
    cell = _md if escape else str
    head = "| " + " | ".join(cell(label) for _, label in cols) + " |"
    rule = "|" + "---|" * len(cols)
    body = ["| " + " | ".join(cell(_fmt(k, r[k])) for k, _ in cols) + " |" for r in rows]
    return "\n".join([head, rule, *body])


def markdown(problem, entries, rows, figs, cmd, out: Path) -> str:
    lines = [f"# Planner comparison: {problem.name}", "", problem.description, "",
             f"Reproduce: `{cmd}`", "", markdown_table(rows, problem.model,
                                                      bool(problem.constraints),
                                                      problem=problem), ""]
    for e in entries:
        if not _succeeded(e):
            lines.append(f"- **{e.solver}** ({e.status}): {e.message}")
        for w in (e.result.warnings if e.result is not None else []):
            lines.append(f"- **{e.solver}** warning: {w}")
    lines += ["", "Every number comes from re-simulating the planner's control with CVODES "
              "(tolerance 1e-13); energies are integrated with the state.", ""]
    for stem, paths in figs.items():
        lines.append(f"![{stem}]({paths['png'].relative_to(out).as_posix()})")
    lines += ["", "## Problem", "", "```yaml", yaml.safe_dump(_plain(problem.echo),
                                                               sort_keys=False).rstrip(), "```",
              "", "## Settings", ""]
    for e in entries:
        if e.result is not None:
            lines += [f"### {e.solver}", "", "```yaml", _yaml(e.result.settings).rstrip(), "```", ""]
    lines += ["", "## Versions", "", f"`{versions()}`", ""]
    return "\n".join(lines)


def html_report(problem, entries, rows, figs, cmd, animations=None) -> str:
    esc = html.escape
    cols = columns(problem.model, bool(problem.constraints), problem)
    head = "".join(f"<th>{esc(label)}</th>" for _, label in cols)
    body = ""
    for r in rows:
        cells = "".join(f"<td>{esc(_fmt(k, r[k]))}</td>" for k, _ in cols)
        body += f"<tr style='border-left: 6px solid {style.color(r['planner'])}'>{cells}</tr>"
    notes = "".join(f"<li><b>{esc(e.solver)}</b> ({esc(e.status)}): {esc(e.message)}</li>"
                    for e in entries if not _succeeded(e))
    notes += "".join(f"<li><b>{esc(e.solver)}</b> warning: {esc(w)}</li>" for e in entries
                     if e.result is not None for w in e.result.warnings)
    images = ""
    for stem, paths in figs.items():
        data = base64.b64encode(paths["png"].read_bytes()).decode("ascii")
        span = " class='span'" if stem in WIDE else ""
        images += (f"<figure{span}><img alt='{esc(stem.replace('_', ' '))}' "
                   f"src='data:image/png;base64,{data}'></figure>")
    settings = "".join(
        f"<h3>{esc(e.solver)}</h3><pre>{esc(_yaml(e.result.settings))}</pre>"
        for e in entries if e.result is not None)
    notes = f"<ul>{notes}</ul>" if notes else ""
    movies = "".join(
        f"<figure><img alt='{esc(name)} animation' src='data:image/gif;base64,"
        f"{base64.b64encode(files['gif'].read_bytes()).decode('ascii')}'></figure>"
        for name, files in (animations or {}).items())
    movies = f"<h2>The robot moving</h2><div class='grid'>{movies}</div>" if movies else ""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>nhplan comparison: {esc(problem.name)}</title>
<style>
body {{ font-family: sans-serif; max-width: {BODY_WIDTH}px; margin: 2em auto; color: #222; }}
.wide {{ overflow-x: auto; max-width: 100%; }}
table {{ border-collapse: collapse; font-size: 0.9em; width: 100%; }}
th, td {{ border: 1px solid #ccc; padding: 4px 6px; text-align: right; }}
th {{ background: #f2f2f2; vertical-align: bottom; }} td:nth-child(-n+2) {{ text-align: left; }}
.grid {{ display: grid; grid-template-columns: 1fr 1fr; gap: 1em; }}
figure {{ margin: 0; }} img {{ width: 100%; }} figure.span {{ grid-column: 1 / -1; }}
pre, code {{ background: #f7f7f7; }} pre {{ padding: 0.5em; }}
</style></head><body>
<h1>Planner comparison: {esc(problem.name)}</h1>
<p>{esc(problem.description)}</p>
<p>Reproduce: <code>{esc(cmd)}</code></p>
<div class="wide"><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>
{notes}
<p>Every number comes from re-simulating the planner's control with CVODES (tolerance 1e-13);
energies are integrated with the state.</p>
<div class="grid">{images}</div>
{movies}
<h2>Problem</h2><pre>{esc(yaml.safe_dump(_plain(problem.echo), sort_keys=False))}</pre>
<h2>Settings</h2>{settings}
<h2>Versions</h2><pre>{esc(str(versions()))}</pre>
</body></html>
"""


def _yaml(value) -> str:
    return yaml.safe_dump(_plain(value), sort_keys=False, default_flow_style=None)


def _succeeded(entry: Entry) -> bool:
    return entry.result is not None and entry.result.success


_plain = jsonable
