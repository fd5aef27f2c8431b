"""The ``nhplan`` command line.  No mathematics here: parse, dispatch, print, exit.

Exit codes: 0 solved and verified (or check passed), 1 planner failed or plan not
verified (or control singular, for ``singular``), 2 bad input, 3 an internal error (a
defect: reported in one line; ``NHPLAN_TRACEBACK=1`` shows the traceback).
"""

from __future__ import annotations

import argparse
import atexit
import os
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from .inputs.errors import InputError, one_line

EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


def _horizon_words(problem) -> str:
    """'T = 20', or 'T free in [1, 5]'."""
    free = problem.free_horizon
    return f"T = {problem.T:g}" if free is None else f"T free in [{free.lower:g}, {free.upper:g}]"


def _print_summary(result) -> None:
    m = result.metrics()
    err = m["verified_endpoint_error"]
    times = ", ".join(f"{k} {v:.3f} s" for k, v in result.times.items())
    rows = [("status", result.status + ("" if result.success else f" - {result.message}"))]
    if err is not None:
        what = "|q(T) - qd|" if result.problem.goal.kind == "state" else \
            f"to the pose goal {result.problem.goal.describe()}"
        rows.append(("verified error", f"{err:.3e}  ({what} by cvodes re-simulation; "
                                       f"tolerance {m['tolerance']:g})"))
        rows.append(("control energy", f"{m['control_energy']:.6e}  (int_0^T |u|^2 dt)"))
        if not result.problem.objective.is_default:
            rows.append(("objective", f"{m['objective']:.6e}  ({m['objective_stated']}, "
                                      f"of the re-simulated motion)"))
        if result.problem.free_horizon is not None:
            rows.append(("horizon", f"{m['horizon']:.6g}  (chosen in [{result.problem.free_horizon.lower:g}, "
                                    f"{result.problem.free_horizon.upper:g}])"))
        end = ", ".join(f"{x:.6f}" for x in m["verified_endpoint"])
        rows.append(("reached q(T)", f"({end})"))
    if result.yardstick is not None:
        rows.append(("yardstick", f"{result.yardstick['energy']:.6e}  (a quick "
                                  f"{result.yardstick['planner']} plan on a coarse grid: the "
                                  f"energy a motion nearly to the goal needs)"))
    for attempt in result.extra.get("portfolio", []):
        energy = "-" if attempt["energy"] is None else f"{attempt['energy']:.6g}"
        start = "-" if attempt["start"] is None else attempt["start"]
        rows.append(("attempt", f"{attempt['planner']} from start {start}: "
                                f"{attempt['status']}, energy {energy}"))
    from .planners import planner_class
    rows.append(("iterations", str(result.iterations) if planner_class(result.solver).iterative
                 else "– (closed form)"))
    if times:
        rows.append(("time", times))
    rows += [("warning", w) for w in result.warnings]
    for key, value in rows:
        print(f"  {key:<16}{value}")


def _check_out(out: str | None, flag: str = "--out") -> None:
    """An output folder the user named: not empty, not an existing file, writable."""
    if out is None:
        return
    if not out.strip():
        raise InputError(f"{flag}: give a folder name (got an empty string)")
    from .inputs.reading import check_path
    check_path(out, flag)                  # a name over 255 bytes: one line, not OSError
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(f"{flag}: {out} exists and is not a folder; name a folder")
    parent = path if path.exists() else next((p for p in path.parents if p.exists()), Path("."))
    import os
    if not os.access(parent, os.W_OK):
        raise InputError(f"{flag}: {parent} is not writable; name a folder you can write to")


def cmd_solve(args) -> int:
    from .solve import solve
    from .solve import load_problem
    if args.plot and not args.out:
        raise InputError("--plot: give --out DIR for the figures")
    if args.pdf and not args.plot:
        raise InputError("--pdf: figures are written only with --plot; add --plot")
    if args.animate and not args.out:
        raise InputError("--animate: give --out DIR for the animation")
    if args.gif_size and not args.animate:
        raise InputError("--gif-size: the size of --animate's GIF; add --animate")
    _check_out(args.out)
    problem = load_problem(args.problem)
    log = (lambda line: None) if args.quiet else (lambda line: print(f"  {line}"))
    name = args.solver or problem.solver
    if not name:
        from .planners import PLANNERS
        raise InputError(f"{args.problem}: the problem names no planner (no solver: key); add "
                         f"'solver: ipopt' to it or pass --solver NAME (one of "
                         f"{', '.join(sorted(PLANNERS))})")
    from .planners import planner_class
    planner_class(name)                           # an unknown name fails before any output
    print(f"nhplan solve {args.problem}: model {problem.model.name}, planner {name}, "
          + _horizon_words(problem) + ("" if problem.objective.is_default else
                                       f", objective {problem.objective.describe(problem.model.control_names)}"))
    result = solve(problem, solver=args.solver, log=log)
    _print_summary(result)
    if args.out:
        from .storage.writing import output_errors
        from .results import save
        out, companions = Path(args.out), []
        with output_errors():                 # save() removes a killed run's temporaries
            if args.plot:
                from .report import plots
                print("  writing figures ...", flush=True)
                figs = plots.save_figures(plots.figures([result]), out / "figures",
                                          _formats(args))
                companions += [p for f in figs.values() for p in f.values()]
                print(f"  wrote {len(figs)} figures to {out / 'figures'}")
            if args.animate:
                companions += [p for f in _animate([result], out / "animation",
                                                   size=args.gif_size).values()
                               for p in f.values()]
            for path in save(result, out, companions)[len(companions):]:   # result.json last
                print(f"  wrote {path}")
    return EXIT_OK if result.success else EXIT_FAILED


def _gif_size(text: str) -> tuple[int, int]:
    """``--gif-size WxH``: pixels, each from 160 to 3840."""
    import re
    found = re.fullmatch(r"\s*(\d{1,4})\s*[xX]\s*(\d{1,4})\s*", text)
    if not found or not all(160 <= int(v) <= 3840 for v in found.groups()):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, each from 160 to "
                                         f"3840, e.g. 1280x720; got {text!r}")
    return int(found[1]), int(found[2])


def _animation_options(p, what: str) -> None:
    p.add_argument("--animate", action="store_true", help=what)
    p.add_argument("--gif-size", type=_gif_size, default=None, metavar="WxH",
                   help="with --animate: the GIFs' size in pixels (default 960x720)")


def _animate(results, folder: Path, shown_as: Path | None = None,
             size: tuple[int, int] | None = None) -> dict:
    """Animations of ``results`` written into ``folder`` (GIFs of ``size`` pixels); the paths
    printed as in ``shown_as`` (the final folder, where ``folder`` is a staging one renamed
    into place)."""
    from .report.animation import can_animate, save_animations
    if not can_animate(results[0].problem.model):
        print(f"  no animation: model {results[0].problem.model.name} declares neither a "
              f"drawing nor a path point")
        return {}
    print("  writing animations ...", flush=True)
    written = save_animations(results, folder, *([size] if size else []))
    shown_as = Path(shown_as or folder)
    for files in written.values():
        print(f"  wrote {shown_as / Path(files['gif']).relative_to(folder)} and "
              f"{Path(files['filmstrip']).name}")
    return written


def _formats(args) -> tuple:
    return ("png", "svg", "pdf") if args.pdf else ("png", "svg")


def cmd_compare(args) -> int:
    from .solve import load_problem
    from .report import compare
    _check_out(args.out)
    if args.gif_size and not args.animate:
        raise InputError("--gif-size: the size of --animate's GIFs; add --animate")
    problem = load_problem(args.problem)
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()] if args.solvers else None
    print(f"nhplan compare {args.problem}: model {problem.model.name}, {_horizon_words(problem)}")
    from .storage.writing import check_replaceable, output_errors, staged_folder
    check_replaceable(Path(args.out), compare.MARKER)
    entries = compare.run(problem, solvers, log=print)
    with output_errors(), staged_folder(args.out, compare.MARKER) as folder:
        animations = (_animate([e.result for e in entries if e.result is not None],
                               folder / "animation", Path(args.out) / "animation",
                               args.gif_size)
                      if args.animate else {})
        paths = compare.write(problem, entries, folder, args.problem, _formats(args),
                              animations, shown_as=args.out)
    print(compare.markdown_table([compare.row(e, problem.model) for e in entries],
                                problem.model, bool(problem.constraints), escape=False,
                                problem=problem))
    print(f"  wrote {len(paths)} files to {args.out} (report.html, report.md, figures/, one "
          f"folder per planner)")
    solvers = [e.solver for e in entries]
    print(f"  reproduce: {compare.command(args.problem, solvers, args.out, args.animate)}")
    ok = all(e.result is not None and e.result.success for e in entries
             if e.status != "not_applicable")
    return EXIT_OK if ok else EXIT_FAILED


def cmd_singular(args) -> int:
    from .dynamics.jacobian import gram_verdict
    from .dynamics.control_files import from_result
    from .solve import load_problem
    problem = load_problem(args.problem)
    if args.control:
        control = from_result(args.control, problem.model.m, problem.T, Path("."),
                                      "--control")
        source = args.control
    else:
        control = problem.initial_control
        source = "the problem's initial control"
    verdict = gram_verdict(problem.model, control, problem.q0, problem.rank_tolerance)
    print(f"nhplan singular {args.problem}: controllability Gramian (12) of {source}, model "
          f"{problem.model.name}, T = {problem.T:g}")
    print(f"  {verdict.message}")
    return EXIT_OK if verdict.regular else EXIT_FAILED


def cmd_simulate(args) -> int:
    """Re-simulate a control without planning: what does this motion do to the robot?"""
    from types import SimpleNamespace
    import numpy as np
    from .dynamics.control_files import from_result
    from .results import trajectories_csv
    from .solve import load_problem
    from .storage.writing import output_errors, write_atomic
    from .verification.verify import verify
    _check_out(args.out)
    problem = load_problem(args.problem)
    model = problem.model
    if args.control:
        control = from_result(args.control, model.m, problem.T, Path("."), "--control")
        source = args.control
    else:
        control, source = problem.initial_control, "the problem's initial control"
    print(f"nhplan simulate {args.problem}: {source}, model {model.name}, T = {problem.T:g}")
    try:
        v = verify(problem, control)
    except RuntimeError as exc:
        print(f"  the re-simulation failed: {str(exc).splitlines()[-1][:200]}")
        return EXIT_FAILED
    end = ", ".join(f"{n} {x:.6g}" for n, x in zip(model.state_names, v.endpoint))
    rows = [("reached q(T)", end), ("to the goal", f"{v.endpoint_error:.3e}"),
            ("control energy", f"{v.energy:.6e}  (int_0^T |u|^2 dt)")]
    if model.quaternion is not None:
        from .models.spatial import rotation_between
        idx = list(model.quaternion)
        angle, axis = rotation_between(v.q[0, idx], v.q[-1, idx])
        rows.append(("base rotation", f"{angle:.9g} rad ({np.degrees(angle):.6g} deg) about "
                                      f"({', '.join(f'{a:.6f}' for a in axis)}), start's base "
                                      f"frame"))
    for name, value in model.output_function(q=v.endpoint).items():
        rows.append((f"{name}(T)", f"{float(value):.6g}"))
    rows += [("margin", f"{m['constraint']}: {m['margin']:.3e} at t = {m['time']:.4g}")
             for m in v.margins]
    for key, value in rows:
        print(f"  {key:<16}{value}")
    if args.out:
        with output_errors():
            path = Path(args.out) / "trajectories.csv"
            write_atomic(path, trajectories_csv(SimpleNamespace(verification=v, problem=problem)))
            print(f"  wrote {path}")
    return EXIT_OK


def cmd_track(args) -> int:
    """The plan on a perturbed plant, open and closed loop (sampled TV-LQR), Monte-Carlo."""
    import numpy as np
    from .dynamics.control_files import from_result
    from .execution.closed_loop import Tracker, monte_carlo
    from .execution.lqr import parameter_sensitivity
    from .execution.perturbation import Perturbation, load_perturbation
    from .solve import load_problem, solve
    _check_out(args.out)
    if args.draws is not None and not 1 <= args.draws <= 100000:
        raise InputError("--draws: a whole number from 1 to 100000")
    from .inputs.reading import read_yaml, record_reads
    if args.db:
        _check_executors(args)
    elif args.workers is not None or args.scheduler:
        raise InputError("--workers/--scheduler: they run the draws of a study in a run "
                         "database; give --db FILE too")
    with record_reads() as reads:
        problem = load_problem(args.problem)
    model = problem.model
    raw = (read_yaml(Path(args.perturb)) or {}) if args.perturb else {}
    perturbation = load_perturbation(args.perturb, model) if args.perturb else Perturbation()
    estimate = _estimated(args.estimate, model, perturbation)
    if args.plan and problem.free_horizon is not None:   # the plan's own, chosen T
        from .results import load_result
        control, source = load_result(args.plan).control, args.plan
        if control is None:
            raise InputError(f"--plan: {args.plan} holds no plan")
        problem = replace(problem, T=float(control.T))
    elif args.plan:
        control = from_result(args.plan, model.m, problem.T, Path("."), "--plan")
        source = args.plan
    else:
        result = solve(problem)
        if not result.success:
            print(f"nhplan track {args.problem}: {result.solver} gave no verified plan "
                  f"({result.status}: {result.message})")
            return EXIT_FAILED
        control, source = result.control, f"a verified {result.solver} plan"
        problem = result.problem                      # on the chosen T of a free horizon
    n, m = model.n, model.m
    if args.replan is not None:
        from .planners import planner_class
        planner_class(args.replan)                      # an unknown name fails here
    tracker = Tracker(problem, control, args.rate, args.q * np.eye(n), args.r * np.eye(m),
                      args.qf * np.eye(n), replan_every=args.replan_every if args.replan else 0,
                      replanner=args.replan, estimate=estimate)
    draws = args.draws or perturbation.draws
    print(f"nhplan track {args.problem}: {source}, {draws} draws of "
          f"{args.perturb or 'no perturbation'}, TV-LQR at {args.rate:g} Hz (Q = {args.q:g} I, "
          f"R = {args.r:g} I, Q_f = {args.qf:g} I)" + (
              f", estimating {', '.join(estimate)}" if estimate else ""))
    if args.db:
        from .study.tracking import run_study
        name = f"{Path(args.problem).stem} / {Path(args.perturb).stem if args.perturb else '-'}"
        study = run_study(tracker, str(Path(args.problem).resolve()), reads,
                          control.to_dict(), raw, draws, args.db, name, args.workers,
                          args.scheduler)
    else:
        study = monte_carlo(tracker, perturbation, draws)
    print(f"  {'':<7}{'median':>11}{'p95':>11}{'max':>11}{'within tol':>12}{'added energy':>14}")
    for mode in ("open", "closed"):
        row = study["table"][mode]
        print(f"  {mode:<7}{row['median']:>11.3e}{row['p95']:>11.3e}{row['max']:>11.3e}"
              f"{100 * row['within_tolerance']:>11.0f}%{row['added_energy']:>14.3e}")
    ratio = study["table"]["open"]["p95"] / max(study["table"]["closed"]["p95"], 1e-300)
    replans = [sum(r.replans[i] for r in study["closed"]) for i in (0, 1)]
    diverged = {mode: sum(r.diverged for r in study[mode]) for mode in ("open", "closed")}
    print(f"  closed loop lowers the p95 end error {ratio:.1f} times" + (
        f"; {replans[0]} re-plans with {args.replan}, {replans[1]} without a verified plan "
        f"(the current one kept)" if args.replan else "") + "".join(
        f"; {count} {mode}-loop runs diverged (error inf)" for mode, count in diverged.items()
        if count))
    sensitivity = parameter_sensitivity(problem, control)
    ranked = sorted(((k, float(np.linalg.norm(v) * abs(model.parameter_values[k])))
                     for k, v in sensitivity.items()), key=lambda kv: -kv[1])
    print("  sensitivity |dq(T)/dp| * |p| (the end point's change for a 100 % change of p): " +
          ", ".join(f"{k} {v:.3g}" for k, v in ranked[:6]))
    if args.out:
        data = {"problem": str(args.problem), "plan": source, "draws": draws,
                "rate": args.rate, "weights": {"Q": args.q, "R": args.r, "Q_f": args.qf},
                "estimate": list(estimate), "replan": args.replan,
                "replan_every": args.replan_every if args.replan else 0,
                "table": study["table"], "p95_ratio": ratio, "replans": replans,
                "diverged": diverged,
                "sensitivity": {k: v.tolist() for k, v in sensitivity.items()},
                "end_errors": {mode: [r.error for r in study[mode]] for mode in ("open", "closed")},
                "estimated": [r.estimated for r in study["closed"]] if estimate else []}
        _write_track(args, tracker, study, data, ranked, source)
    return EXIT_OK


def _write_track(args, tracker, study: dict, data: dict, ranked: list, source: str) -> None:
    """track --out: track.json, the funnel and the end-error histograms (PNG, SVG) and
    report.html, written whole or not at all."""
    import json
    import sys
    from .report import tracking
    from .report.plots import save_figures
    from .storage.writing import output_errors, staged_folder, write_atomic
    with output_errors(), staged_folder(args.out, "track.json") as folder:
        saved = save_figures({"funnel": tracking.funnel(tracker, study),
                              "end_errors": tracking.end_errors(study,
                                                                tracker.problem.tolerance)},
                             folder / "figures", ("png", "svg"))
        write_atomic(folder / "track.json", json.dumps(data, indent=2, allow_nan=True) + "\n")
        lines = [f"{data['draws']} draws of {args.perturb or 'no perturbation'} on "
                 f"{args.problem}, executing {source}: open loop, and closed loop under the "
                 f"sampled TV-LQR at {args.rate:g} Hz (Q = {args.q:g} I, R = {args.r:g} I, "
                 f"Q_f = {args.qf:g} I)"
                 + (f", estimating {', '.join(data['estimate'])}" if data["estimate"] else "")
                 + (f", re-planning with {args.replan} every {args.replan_every} samples"
                    if args.replan else "") + ".",
                 f"The closed loop lowers the p95 end error {data['p95_ratio']:.1f} times. "
                 f"Every run is integrated by CVODES on the perturbed plant."]
        pngs = {stem: paths["png"] for stem, paths in saved.items()}
        command = "nhplan " + " ".join(sys.argv[1:]) if sys.argv[1:] else "nhplan track"
        write_atomic(folder / "report.html", tracking.html_page(
            str(args.problem), lines, data["table"], ranked, pngs, command))
    print(f"  wrote {args.out} (track.json, report.html, figures/funnel.png, "
          f"figures/end_errors.png)")


def _estimated(given: str | None, model, perturbation) -> tuple[str, ...]:
    """--estimate: parameter names (comma-separated), ``perturbed`` (those the perturbation
    file draws) or ``all``; none without it."""
    if not given:
        return ()
    if given == "all":
        return tuple(model.parameter_values)
    if given == "perturbed":
        if not perturbation.parameters:
            raise InputError("--estimate perturbed: the perturbation file draws no parameter; "
                             "name the parameters to estimate")
        return tuple(perturbation.parameters)
    names = tuple(name.strip() for name in given.split(",") if name.strip())
    unknown = [name for name in names if name not in model.parameter_values]
    if unknown or not names:
        named = ", ".join(unknown) or repr(given)
        raise InputError(f"--estimate: {named}: not parameters of "
                         f"{model.name}; give some of "
                         f"{', '.join(model.parameter_values) or '(none)'}, perturbed or all")
    return names


def cmd_settings(args) -> int:
    from .planners import planner_class
    cls = planner_class(args.planner)
    print(f"# settings of the {args.planner} planner, with their defaults")
    print(cls.schema.template(), end="")
    return EXIT_OK


def _model_from_argument(text: str, urdf_options: dict | None = None):
    """A library model name or the path of a model file (or of a URDF, read with
    ``urdf_options``)."""
    from .models import build_model, library, load_model
    if text in library():
        if urdf_options:
            raise InputError(f"--end-effector: an option of URDF files; {text} is a library "
                             f"model with its end effector chosen")
        return build_model(text)
    from .inputs.reading import check_path
    check_path(text, "models")
    path = Path(text)
    if not path.is_file():
        from .inputs.validation import did_you_mean
        raise InputError(f"models: {text!r} is neither a library model ({', '.join(library())})"
                         f"{did_you_mean(text, library())} nor a model file")
    if urdf_options and path.suffix.lower() != ".urdf":
        raise InputError(f"--end-effector: an option of URDF models; {text} is a model file")
    return load_model(path, urdf_options if path.suffix.lower() == ".urdf" else None)


def cmd_models(args) -> int:
    if args.model is None:
        from .analysis.listing import listing          # without SymPy
        print(listing())
    else:
        from .analysis.describe import describe
        options = {"end_effector": args.end_effector} if args.end_effector else None
        print(describe(_model_from_argument(args.model, options), args.all, args.model))
    return EXIT_OK


def _equivalences(files: list[str]):
    """Equivalence files and model files (their declared feedbacks); none given: the
    built-in equivalence files and every library model's feedbacks."""
    from .analysis.equivalence import (builtin_equivalence_files, declared, library_declared,
                              load_equivalence)
    from .inputs.reading import read_yaml
    if not files:
        return [load_equivalence(f) for f in builtin_equivalence_files()] + library_declared()
    out = []
    for f in files:
        data = read_yaml(f)
        if isinstance(data, dict) and "states" in data:
            model = _model_from_argument(f)
            out += declared(model)
            if not model.feedbacks:
                print(f"model {model.name} ({f}) declares no feedback equivalences; nothing to "
                      f"check (declare them under feedbacks: README.md#your-own-robot)")
        else:
            out.append(load_equivalence(f))
    return out


def _check_report_file(out: str) -> None:
    """--out of check --paper: a file that may be written (not a folder)."""
    from .inputs.reading import check_path
    if not out.strip():
        raise InputError("--out: give a file name such as verdicts.md")
    check_path(out, "--out")
    path = Path(out)
    if path.is_dir() or out.endswith(("/", os.sep)):
        raise InputError(f"--out: {out} is a folder; name the report file, e.g. "
                         f"{Path(out) / 'verdicts.md'}")
    if path.exists() and not path.is_file():     # /dev/null would be replaced by a file
        raise InputError(f"--out: {out} is not a regular file (a device or pipe); name a "
                         f"file such as verdicts.md")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--out: the folder {parent} does not exist; create it or name "
                         f"another file")
    if not os.access(parent, os.W_OK):
        raise InputError(f"--out: {parent} is not writable; name a file you can write")


def cmd_check(args) -> int:
    from .analysis.equivalence import check_equivalence
    if args.out and not args.paper:
        raise InputError("--out: only the --paper report is written to a file; add --paper")
    if args.paper and args.files:
        raise InputError("--paper: the paper report takes no files; check them without --paper")
    if args.paper:
        from .analysis import paper
        if args.out:                       # before the proofs: a folder is no report file
            _check_report_file(args.out)
        rows = paper.rows()
        text = paper.markdown(rows)
        if args.out:
            from .storage.writing import output_errors, write_atomic
            with output_errors(path=args.out):
                write_atomic(Path(args.out), text)
            print(f"nhplan check --paper: {len(rows)} items, wrote {args.out}")
        else:
            print(text, end="")
        bad = [r for r in rows if not r.as_expected]
        for r in bad:
            print(f"nhplan: unexpected verdict on {r.item}: {r.verdict.verdict} "
                  f"(was {r.expected})", file=sys.stderr)
        return EXIT_FAILED if bad else EXIT_OK
    equivalences = _equivalences(args.files)          # validate all before work
    unexpected = 0
    if not args.files:                  # the built-in identities: (19) -> (21)
        from .analysis.paper import momentum_rows
        for row in momentum_rows():
            print(f"lagrangian_to_21: {row.claim}: {row.verdict.verdict} - {row.verdict.evidence}")
            unexpected += not row.as_expected
    for eq in equivalences:
        report = check_equivalence(eq)
        print(report.line())
        unexpected += not report.as_expected
    return EXIT_FAILED if unexpected else EXIT_OK


def cmd_bench(args) -> int:
    from .study.benchmark import run
    from .planners import planner_class
    if args.repeat < 1:
        raise InputError(f"--repeat: expected a number of runs >= 1, got {args.repeat}")
    for name in (args.solvers or "").split(","):
        if name.strip():
            planner_class(name.strip())             # unknown names fail before any output
    run(args.problem, args.repeat, args.solvers)
    return EXIT_OK


def cmd_suite(args) -> int:
    from .study import suite
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()] if args.solvers else None
    rows = suite.run(args.problems, solvers)
    solved = {r["problem"] for r in rows if r["success"]}
    problems = {r["problem"] for r in rows}
    print(f"  {len(solved)} of {len(problems)} problems solved and verified by at least one "
          f"planner")
    return EXIT_OK if solved == problems else EXIT_FAILED


def _check_executors(args) -> None:
    """--workers and --scheduler (and the --db they write to), before any work."""
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers: expected a whole number >= 1")
    if args.workers is not None and args.workers > 4 * (os.cpu_count() or 1):
        raise InputError(f"--workers: at most {4 * (os.cpu_count() or 1)} (4 per core); more "
                         f"processes than cores only compete for them")
    if args.workers is not None and args.scheduler:
        raise InputError("--workers: the Dask scheduler decides the workers; give one of "
                         "--workers and --scheduler")
    from .workers import check_scheduler
    from .storage.run_database import check_database
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    check_database(args.db)


def cmd_sweep(args) -> int:
    from .study.sweep.runner import run_sweep, summary_rows
    from .study.sweep.spec import load_sweep
    from .storage.run_database import RunDatabase
    _check_executors(args)               # before the sweep's tasks are loaded
    sweep = load_sweep(args.sweep)
    counts = run_sweep(sweep, args.db, args.workers, args.scheduler,
                       progress=False if args.no_progress else None)
    rate = counts["written"] / counts["seconds"] if counts["written"] else 0.0
    print(f"  {counts['written']} runs written in {counts['seconds']:.1f} s ({rate:.1f} runs/s), "
          f"{counts['verified']} verified; {counts['skipped']} were already in {args.db}")
    with RunDatabase(args.db, create=False) as db:
        rows = db.runs(sweep.name)
    print(f"  {'planner':<14}{'runs':>6}{'verified':>10}{'median energy':>15}{'median solve [s]':>18}")
    for r in summary_rows(rows):
        energy = "-" if r["median_energy"] is None else f"{r['median_energy']:.5g}"
        solve = "-" if r["median_solve_time"] is None else f"{r['median_solve_time']:.4f}"
        print(f"  {r['planner']:<14}{r['runs']:>6}{r['verified']:>10}{energy:>15}{solve:>18}")
    print(f"  report: nhplan sweep-report {args.db} --out DIR")
    return EXIT_OK


def cmd_sweep_report(args) -> int:
    from .study.sweep import report
    from .inputs.reading import check_path
    check_path(args.db, "sweep-report")
    if args.ompl_db:
        from .study import ompl_export
        print(f"  wrote {ompl_export.write(args.db, args.ompl_db, args.sweep)} (OMPL's format)")
    if args.out is None:
        if not args.ompl_db:
            raise InputError("sweep-report: give --out DIR (the report) or --ompl-db FILE")
        return EXIT_OK
    _check_out(args.out)
    from .storage.writing import output_errors
    with output_errors(path=args.out):
        files = report.write(args.db, args.out, args.sweep)
    for f in files:
        if f.suffix in (".md", ".html"):
            print(f"  wrote {f}")
    print(f"  and {sum(f.suffix == '.png' for f in files)} figures in {Path(args.out) / 'figures'}")
    return EXIT_OK


def cmd_bench_ompl(args) -> int:
    from .study import ompl_bench
    if args.propagations < 1 or not args.goal_radius > 0:
        raise InputError("--propagations: a whole number >= 1; --goal-radius: a number > 0")
    ompl_bench.run(args.problems, args.seed, args.propagations, args.goal_radius,
                   figures=args.figures)
    return EXIT_OK


def cmd_bench_sweep(args) -> int:
    from .study.sweep import benchmark
    if args.tasks < 2:
        raise InputError("--tasks: expected a whole number >= 2")
    benchmark.run(args.sweep, args.tasks, args.planner, dask=not args.no_dask)
    return EXIT_OK


def cmd_bench_fuzz(args) -> int:
    from .study import fuzzing
    if args.cases < 0 or args.cli < 0 or args.jobs < 1:
        raise InputError("--cases, --cli: whole numbers >= 0; --jobs: >= 1")
    corpus = fuzzing.Corpus.load(args.root)
    print(f"nhplan bench-fuzz: {args.cases} in-process cases and {args.cli} command-line runs, "
          f"seed {args.seed}, {args.jobs} at a time, time limit {args.time_limit:g} s")
    t0 = time.perf_counter()
    outcomes = fuzzing.run(corpus, args.cases, args.seed, args.jobs, args.cli, args.time_limit,
                           main=main)
    found = fuzzing.summary(outcomes)
    print(f"  {found['cases']} cases in {time.perf_counter() - t0:.0f} s: " + ", ".join(
        f"{k} {v}" for k, v in sorted(found["counts"].items())))
    print(f"  time per case: median {found['median_seconds']:.3f} s, largest "
          f"{found['max_seconds']:.1f} s, {found['slow']} over 5 s")
    for o in found["defects"]:
        print(f"  DEFECT {o.case.describe()[:160]}: {one_line(o.defect, 300)}")
    print(f"  defects: {len(found['defects'])} (tracebacks, hangs, writes outside --out, "
          f"library noise, unclear errors, unverified plans passed as verified)")
    return EXIT_OK if not found["defects"] else EXIT_FAILED


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (``nhplan: error: ...``, exit 2), as every other
    error of bad input; ``--help`` still prints the usage."""

    def error(self, message):
        print(f"nhplan: error: {one_line(message, 400)} (see: {self.prog} --help)",
              file=sys.stderr)
        sys.exit(EXIT_INPUT)


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked for (importlib.metadata
    scans the installed packages: tens of milliseconds every command would pay)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"nhplan {_version()}")
        parser.exit()


def parser() -> argparse.ArgumentParser:
    from .planners import PLANNERS
    ap = _Parser(prog="nhplan", description="Motion planning for non-holonomic "
                 "robotic systems (Tchon & Ratajczak), built on CasADi.")
    ap.add_argument("--version", action=_VersionAction)
    sub = ap.add_subparsers(dest="command", required=True)
    planners = ", ".join(sorted(PLANNERS))
    p = sub.add_parser("solve", help="plan a motion and verify it")
    p.add_argument("problem", help="problem file (YAML)")
    p.add_argument("--solver", help=f"planner to use instead of the problem's ({planners})")
    p.add_argument("--out", help="folder for result.json and trajectories.csv")
    p.add_argument("--quiet", action="store_true", help="no progress log")
    p.add_argument("--plot", action="store_true", help="also write the figures to OUT/figures")
    p.add_argument("--pdf", action="store_true", help="with --plot: figures also as PDF")
    _animation_options(p, "write a GIF and a filmstrip of the robot to OUT/animation")
    p.set_defaults(run=cmd_solve)
    p = sub.add_parser("compare", help="run several planners on one problem and write a report")
    p.add_argument("problem")
    p.add_argument("--solvers", help="comma-separated planners (default: all that apply)")
    p.add_argument("--out", default="report", help="report folder (default: report)")
    p.add_argument("--pdf", action="store_true", help="figures also as PDF")
    _animation_options(p, "animations of every plan, side by side in report.html")
    p.set_defaults(run=cmd_compare)
    p = sub.add_parser("singular", help="Gram-matrix singularity test (12) of a control")
    p.add_argument("problem")
    p.add_argument("--control", help="result.json whose control to test "
                   "(default: the problem's initial control)")
    p.set_defaults(run=cmd_singular)
    p = sub.add_parser("simulate", help="re-simulate a control without planning (reached "
                       "state, base rotation, outputs, constraint margins)")
    p.add_argument("problem")
    p.add_argument("--control", help="a result file or runs.sqlite#ID (default: the problem's "
                   "initial control)")
    p.add_argument("--out", help="write trajectories.csv into this folder")
    p.set_defaults(run=cmd_simulate)
    p = sub.add_parser("track", help="a plan on a perturbed plant, open and closed loop "
                       "(sampled TV-LQR), Monte-Carlo; sensitivities")
    p.add_argument("problem")
    p.add_argument("--plan", help="a result file or runs.sqlite#ID (default: plan now with the "
                   "problem's planner)")
    p.add_argument("--perturb", help="a perturbation file (masses, initial state, noise, "
                   "saturation, delay); default: none")
    p.add_argument("--draws", type=int, help="Monte-Carlo runs (default: the file's draws)")
    p.add_argument("--rate", type=float, default=10.0, help="controller sample rate [Hz]")
    p.add_argument("--q", type=float, default=1.0, help="state weight Q = q I per sample")
    p.add_argument("--r", type=float, default=1e-4, help="control weight R = r I")
    p.add_argument("--qf", type=float, default=1e6, help="terminal weight Q_f = qf I")
    p.add_argument("--replan", help="receding horizon: re-plan with this planner from the "
                   "measured state (default: none)")
    p.add_argument("--replan-every", type=int, default=20, help="samples between re-plans")
    p.add_argument("--estimate", help="estimate these parameters' errors from the measured "
                   "states (comma-separated names, 'perturbed' or 'all'): a feedforward on the "
                   "estimate, and re-plans on the estimated model")
    p.add_argument("--db", help="a run database (SQLite): every draw a row, a study run again "
                   "does only the draws it lacks")
    p.add_argument("--workers", type=int, help="with --db: local processes (default: the "
                   "core count)")
    p.add_argument("--scheduler", help="with --db: run the draws on this Dask scheduler "
                   "(tcp://HOST:PORT)")
    p.add_argument("--out", help="write track.json, report.html and the funnel and error "
                   "figures here")
    p.set_defaults(run=cmd_track)
    p = sub.add_parser("settings", help="print a planner's settings template")
    p.add_argument("planner", help=planners)
    p.set_defaults(run=cmd_settings)
    p = sub.add_parser("check", help="prove or refute feedback equivalences (14); "
                       "--paper: a verdict on every checkable equation of the paper")
    p.add_argument("files", nargs="*", help="equivalence files or model files (default: the "
                   "built-in equivalence files and the library models' feedbacks)")
    p.add_argument("--paper", action="store_true", help="the Markdown report on the paper")
    p.add_argument("--out", help="with --paper: write the report to this file")
    p.set_defaults(run=cmd_check)
    p = sub.add_parser("suite", help="every planner on a set of problems: one table (status, "
                       "verified error, energy and its ratio to the best, time)")
    p.add_argument("problems", nargs="+", help="problem files or folders of them")
    p.add_argument("--solvers", help="comma-separated planners (default: all)")
    p.set_defaults(run=cmd_suite)
    p = sub.add_parser("models", help="list the model library, or show one model's equations")
    p.add_argument("model", nargs="?", help="a library model name, a model file or a URDF")
    p.add_argument("--all", action="store_true", help="print every line (default: a bounded "
                   "listing, saying what it leaves out)")
    p.add_argument("--end-effector", "--tip", dest="end_effector", metavar="LINK",
                   help="of a URDF with several tips: the link that is the end effector")
    p.set_defaults(run=cmd_models)
    p = sub.add_parser("sweep", help="run planners over many tasks (grids, seeded samples) "
                       "into an SQLite run database; resumable")
    p.add_argument("sweep", help="sweep file (YAML)")
    p.add_argument("--db", required=True, help="run database (SQLite; created if absent)")
    p.add_argument("--workers", type=int, help="local worker processes (default: the core "
                   "count; 1: in this process)")
    p.add_argument("--scheduler", help="address of a Dask scheduler (tcp://HOST:PORT) to run on "
                   "instead of local processes; needs nhplan[dask]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_sweep)
    p = sub.add_parser("sweep-report", help="success rates, energy ratios, times and task maps "
                       "of the sweeps in a run database, as HTML and Markdown")
    p.add_argument("db", help="run database written by nhplan sweep")
    p.add_argument("--out", help="report folder (replaced whole)")
    p.add_argument("--ompl-db", help="also write OMPL's benchmark database (Planner Arena)")
    p.add_argument("--sweep", help="one sweep of the database (default: all)")
    p.set_defaults(run=cmd_sweep_report)
    p = sub.add_parser("bench-sweep", help="benchmark sweep throughput: plans/s/core per "
                       "planner, local workers and a Dask LocalCluster")
    p.add_argument("sweep", nargs="?", default="problems/sweeps/paper_claim.yaml")
    p.add_argument("--tasks", type=int, default=60, help="tasks per planner (default 60)")
    p.add_argument("--planner", default="lji", help="the planner of the scaling runs")
    p.add_argument("--no-dask", action="store_true", help="skip the LocalCluster run")
    p.set_defaults(run=cmd_bench_sweep)
    p = sub.add_parser("bench-ompl", help="nhplan's planners against OMPL's control planners")
    p.add_argument("problems", nargs="+", help="problem files with scenes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--propagations", type=int, default=20000, help="OMPL's work budget")
    p.add_argument("--goal-radius", type=float, default=0.1, help="|q - qd| of success")
    p.add_argument("--figures", help="a folder: ompl_PROBLEM.png of each seeded plan")
    p.set_defaults(run=cmd_bench_ompl)
    p = sub.add_parser("bench-fuzz", help="fuzz nhplan with mutated problem, settings, model, "
                       "equivalence and result files; count the outcomes and the defects")
    p.add_argument("--cases", type=int, default=10000, help="in-process cases (default 10000)")
    p.add_argument("--cli", type=int, default=380, help="real command-line runs (default 380)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=2, help="cases at a time (default 2)")
    p.add_argument("--time-limit", type=float, default=1260.0, help="seconds before a case "
                   "counts as a hang (default 1260: above the planners' safety nets, the LJI's "
                   "300 s and ipopt's, whose own solves end within twice its 600 s, with a "
                   "minute to verify)")
    p.add_argument("--root", default=".", help="a checkout of nhplan (its problems/, configs/)")
    p.set_defaults(run=cmd_bench_fuzz)
    p = sub.add_parser("bench", help="benchmark build and solve times")
    p.add_argument("problem", nargs="?", default="problems/src_paper.yaml")
    p.add_argument("--repeat", type=int, default=5, help="runs per figure (median is printed)")
    p.add_argument("--solvers", default=None, help="comma-separated planners (default: all)")
    p.set_defaults(run=cmd_bench)
    return ap


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("nhplan")
    except PackageNotFoundError:
        return "unknown"


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _one_blas_thread() -> None:
    """One OpenBLAS thread per nhplan process unless the user chose a number (any of
    :data:`BLAS_THREAD_VARIABLES`).  nhplan's matrices are small; OpenBLAS's extra threads
    do no work on them but spin when idle, about half the CPU of ``nhplan solve
    problems/src_paper.yaml`` (0.6 s -> 0.4 s, the same result to the last digit; issue 22).
    Set before numpy loads OpenBLAS, so only when nhplan runs as a command, not when a
    program that already imported numpy calls :func:`main`."""
    if "numpy" not in sys.modules and not any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"


def main(argv=None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")     # reports are written, not shown
    _one_blas_thread()
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as exc:
        print(f"nhplan: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("nhplan: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:            # the reader went away (e.g. | head): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except Exception as exc:           # noqa: BLE001 - a defect: one line, not a traceback
        if os.environ.get("NHPLAN_TRACEBACK"):
            raise
        print(f"nhplan: internal error: {one_line(f'{type(exc).__name__}: {exc}')} (a defect "
              f"of nhplan {_version()}; NHPLAN_TRACEBACK=1 shows where)", file=sys.stderr)
        return EXIT_INTERNAL


def _nothing_waits_for_the_end() -> bool:
    """Whether nothing in the process acts after the program returns: no other thread, no
    interactive prompt to follow (``python -i``), no debugger, profiler or tracer (which
    report when the program ends: ``python -m pdb``, ``python -m cProfile``, through
    ``sys.monitoring`` from Python 3.12)."""
    if threading.active_count() > 1 or sys.getprofile() or sys.gettrace():
        return False
    if sys.flags.inspect or os.environ.get("PYTHONINSPECT") or "bdb" in sys.modules:
        return False
    monitoring = getattr(sys, "monitoring", None)
    return monitoring is None or all(monitoring.get_tool(i) is None for i in range(6))


def command() -> None:
    """The ``nhplan`` executable and ``python -m workbench``: :func:`main`, then, where
    nothing waits for the end of the program (:func:`_nothing_waits_for_the_end`), the end
    of the process without the interpreter's teardown: ``atexit``'s handlers run, the
    output is flushed, and ``os._exit``.  The teardown would free what the operating system
    frees anyway, CasADi's functions and numpy's arrays: some 30 ms of ``nhplan solve
    problems/src_paper.yaml`` (issue 22).  Every file nhplan writes is written whole and
    closed before :func:`main` returns (``storage.writing``)."""
    code = main()
    if not _nothing_waits_for_the_end():
        sys.exit(code)
    # what the interpreter's own exit does first (a private function of atexit's, the one
    # that exit calls), then the flush
    atexit._run_exitfuncs()
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:     # None: its descriptor was closed (nhplan ... >&-)
                stream.flush()
    except BrokenPipeError:            # the reader went away (| head): stop quietly
        pass
    except (OSError, ValueError):      # as the interpreter would report it
        sys.exit(code)
    os._exit(code)


if __name__ == "__main__":
    command()
