"""``nhplan bench``: build and solve times of every planner on one problem, then the speed
ratios of issue 22 measured in the same run (:func:`ratios`).

Each figure is the median over ``repeat`` fresh runs (a new planner, new CasADi
functions, every time).  Machines are shared and noisy: compare figures within one
run, not across runs.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from ..planners import PLANNERS
from ..solve import solve
from ..solve import load_problem


def run(problem_path: str, repeat: int = 5, solvers: str | None = None) -> list[dict]:
    t0 = time.perf_counter()
    problem = load_problem(problem_path)
    load_time = time.perf_counter() - t0
    names = solvers.split(",") if solvers else sorted(PLANNERS)
    print(f"nhplan bench {problem_path}: model {problem.model.name}, median of {repeat} runs "
          f"(problem load incl. model derivation: {load_time:.3f} s)")
    print(f"  {'planner':<10}{'build [s]':>11}{'solve [s]':>11}{'build+solve':>13}"
          f"{'verify [s]':>12}{'iters':>7}  verified error")
    rows = []
    for name in names:
        runs = [solve(problem, solver=name) for _ in range(max(1, repeat))]
        med = {k: statistics.median(r.times.get(k, float("nan")) for r in runs)
               for k in ("build", "solve", "verify")}
        r = runs[-1]
        row = {"planner": name, **med, "iterations": r.iterations, "status": r.status,
               "error": r.endpoint_error}
        rows.append(row)
        err = "-" if r.endpoint_error is None else f"{r.endpoint_error:.2e}"
        print(f"  {name:<10}{med['build']:>11.4f}{med['solve']:>11.4f}"
              f"{med['build'] + med['solve']:>13.4f}{med['verify']:>12.4f}{r.iterations:>7}  "
              f"{err} ({r.status})")
    if "lji" in names:
        scaling(problem, repeat)
    if solvers is None:
        ratios(Path(problem_path).parent, repeat)
    return rows


def scaling(problem, repeat: int, grid=(100, 200, 400, 800)) -> None:
    """Solve time per LJI iteration as N grows; linear cost means ratio ~ N / 100."""
    print(f"  lji cost per iteration against N (median of {repeat}; linear would be N/100):")
    base = None
    for N in grid:
        per_it = []
        for _ in range(max(1, repeat)):
            r = solve(problem, solver="lji", settings={**problem.settings.get("lji", {}),
                                                       "N": N, "verbose": False})
            per_it.append(r.times["solve"] / max(1, r.iterations))
        t = statistics.median(per_it)
        base = base or t
        print(f"    N = {N:<5} {1e3 * t:8.2f} ms/iteration   x{t / base:5.2f}   "
              f"iterations {r.iterations}, verified error {r.endpoint_error:.2e}")


def _median_solve(problem, name, settings, repeat):
    runs = [solve(problem, solver=name, settings=settings, yardstick=False)
            for _ in range(max(1, repeat))]
    return statistics.median(r.times["solve"] for r in runs), runs[-1]


def ratios(folder: Path, repeat: int = 3) -> dict:
    """The ratios of issue 22, each from runs in this one call (medians of ``repeat``; the
    constrained LJI, lji_energy and ipopt seeded by the LJI once): fatrop/ipopt solve time
    on src_paper and src_constrained, lji_energy/ipopt on src_paper and on the hard suite
    (:func:`hard_suite_ratios`), the constrained LJI/ipopt on src_constrained (with each
    ``step_length``) and lji_energy/ipopt there, ipopt/plain Opti script per iteration on
    src_constrained and its iterations (from the straight line, and from the LJI's
    verified plan, ``initial_guess: {planner: lji}``), the CPU of ``nhplan solve
    src_paper.yaml`` over that of ``python -c 'import casadi'``, and compiled/plain
    (:func:`compiled_ratios`)."""
    paper, constrained = folder / "src_paper.yaml", folder / "src_constrained.yaml"
    if not (paper.exists() and constrained.exists()):
        print(f"  ratios: need src_paper.yaml and src_constrained.yaml in {folder}; skipped")
        return {}
    out = {}
    print(f"  ratios (medians of {repeat}; solve times, verification excluded):")
    pb, pc = load_problem(paper), load_problem(constrained)
    for label, problem in (("src_paper", pb), ("src_constrained", pc)):
        base = dict(problem.settings.get("ipopt", {}))
        for expand in (False, True):
            t_i, r_i = _median_solve(problem, "ipopt", {**base, "expand": expand}, repeat)
            t_f, r_f = _median_solve(problem, "ipopt", {**base, "expand": expand,
                                                        "solver": "fatrop"}, repeat)
            key = f"fatrop/ipopt {label}" + (" expanded" if expand else "")
            out[key] = t_f / t_i
            print(f"    {key:<38} {out[key]:6.2f}   ({t_f:.3f} s, {r_f.iterations} it, "
                  f"energy {r_f.energy:.9g} / {t_i:.3f} s, {r_i.iterations} it, energy "
                  f"{r_i.energy:.9g})")
    t_i, _ = _median_solve(pb, "ipopt", None, repeat)
    t_e, r_e = _median_solve(pb, "lji_energy", None, repeat)
    out["lji_energy/ipopt src_paper"] = t_e / t_i
    print(f"    {'lji_energy/ipopt src_paper':<38} {t_e / t_i:6.2f}   ({t_e:.3f} s, "
          f"{r_e.iterations} it / {t_i:.3f} s)")
    out.update(hard_suite_ratios(folder / "hard"))
    t_ci, r_ci = _median_solve(pc, "ipopt", None, repeat)
    t_cl, r_cl = _median_solve(pc, "lji", None, 1)
    out["constrained lji/ipopt src_constrained"] = t_cl / t_ci
    print(f"    {'constrained lji/ipopt src_constrained':<38} {t_cl / t_ci:6.2f}   ({t_cl:.1f} s, "
          f"{r_cl.status.value}, start {r_cl.extra.get('start')}, {r_cl.iterations} it / "
          f"{t_ci:.2f} s; one LJI run)")
    t_ce, r_ce = _median_solve(pc, "lji_energy", None, 1)
    key = "constrained lji_energy/ipopt"
    out[key] = t_ce / t_ci
    print(f"    {key:<38} {t_ce / t_ci:6.2f}   ({t_ce:.1f} s, {r_ce.status.value}, start "
          f"{r_ce.extra.get('start')}, {r_ce.iterations} it, energy {r_ce.energy:.7g} / "
          f"{t_ci:.2f} s, energy {r_ci.energy:.7g}; one run)")
    halving = {**pc.settings.get("lji", {}), "step_length": "halving"}
    t_cg, r_cg = _median_solve(pc, "lji", halving, 1)
    key = "constrained lji halving/ipopt"
    out[key] = t_cg / t_ci
    print(f"    {key:<38} {t_cg / t_ci:6.2f}   ({t_cg:.1f} s, {r_cg.status.value}, start "
          f"{r_cg.extra.get('start')}, {r_cg.iterations} it / {t_ci:.2f} s; one LJI run)")
    per_it = t_ci / max(1, r_ci.iterations)
    plain = [plain_opti(pc) for _ in range(max(1, repeat))]
    t_p = statistics.median(t / max(1, k) for t, k, _ in plain)
    out["ipopt/plain Opti per iteration"] = per_it / t_p
    print(f"    {'ipopt/plain Opti per iteration':<38} {per_it / t_p:6.2f}   "
          f"({1e3 * per_it:.2f} ms x {r_ci.iterations} it, expanded: "
          f"{r_ci.extra.get('expanded')} / {1e3 * t_p:.2f} ms x {plain[-1][1]} it)")
    out["ipopt/plain Opti iterations"] = r_ci.iterations / max(1, plain[-1][1])
    print(f"    {'ipopt/plain Opti iterations':<38} {out['ipopt/plain Opti iterations']:6.2f}   "
          f"({r_ci.iterations} it, states from {r_ci.extra.get('initial_states')}, energy "
          f"{r_ci.energy:.12g} / {plain[-1][1]} it from the straight line, energy "
          f"{plain[-1][2]:.12g})")
    seeded = {**pc.settings.get("ipopt", {}), "initial_guess": {"planner": "lji"}}
    t_cs, r_cs = _median_solve(pc, "ipopt", seeded, 1)
    key = "ipopt from the lji plan/plain iterations"
    out[key] = r_cs.iterations / max(1, plain[-1][1])
    print(f"    {key:<38} {out[key]:6.2f}   ({r_cs.iterations} it, energy {r_cs.energy:.12g}; "
          f"{t_cs:.2f} s with the lji's search, against {t_ci:.2f} s from the straight line; "
          f"one run)")
    out.update(parameter_sweep(pb))
    out.update(startup(paper, repeat))
    out.update(compiled_ratios(folder, repeat))
    return out


def hard_suite_ratios(folder: Path) -> dict:
    """lji_energy's solve time over ipopt's on every task of the hard suite, one run each,
    with each ``hessian`` (Newton's step, the default, and L-BFGS): per task, then the
    median and the worst over the tasks both planners verified (a ratio to a plan that
    failed its check compares nothing)."""
    paths = sorted(folder.glob("*.yaml"))
    if not paths:
        return {}
    print(f"    lji_energy/ipopt per task of {folder} (solve times, one run each):")
    verified = {"exact": [], "lbfgs": []}
    for path in paths:
        problem = load_problem(path)
        t_i, r_i = _median_solve(problem, "ipopt", None, 1)
        cells = []
        for hessian in verified:
            t_e, r_e = _median_solve(problem, "lji_energy",
                                     {"hessian": hessian, "verbose": False}, 1)
            if r_i.success and r_e.success:
                verified[hessian].append((t_e / t_i, path.stem))
            cells.append(f"{hessian} {t_e:.2f} s, {r_e.iterations} it, "
                         + (f"{r_e.energy:.6g}, ratio {t_e / t_i:.2f}" if r_e.success
                            else r_e.status.value))
        ipopt = f"{r_i.energy:.6g}" if r_i.success else r_i.status.value
        print(f"      {path.stem:<30} ipopt {t_i:.2f} s ({ipopt}) | " + " | ".join(cells))
    out = {}
    for hessian, values in verified.items():
        if values:
            worst = max(values)
            out[f"lji_energy {hessian}/ipopt hard suite median"] = statistics.median(
                v for v, _ in values)
            out[f"lji_energy {hessian}/ipopt hard suite worst"] = worst[0]
            print(f"    {'lji_energy ' + hessian + '/ipopt hard suite':<38} "
                  f"{out[f'lji_energy {hessian}/ipopt hard suite median']:6.2f}   (median of "
                  f"{len(values)}; worst {worst[0]:.2f}, {worst[1]})")
    return out


def compiled_ratios(folder: Path, repeat: int = 3) -> dict:
    """compiled/plain: ipopt's solve time with compiled functions (cache warm) over the plain
    solve time, medians of ``repeat`` on src_paper and of one run on
    spatial/reorient_arm3 (30 s plain); the one-time compile cost apart, measured in a fresh
    cache folder (the first compiled build's generation, hashing and compile, less a warm
    build's generation and hashing, which every build pays).  Each line says whether both
    runs took the same iterations and how far apart the energies are."""
    cases = [("src_paper", folder / "src_paper.yaml", repeat),
             ("reorient_arm3", folder / "spatial" / "reorient_arm3.yaml", 1)]
    out = {}
    saved = os.environ.get("NHPLAN_CACHE")
    with tempfile.TemporaryDirectory(prefix="nhplan-bench-compiled-") as cache:
        os.environ["NHPLAN_CACHE"] = cache
        try:
            for label, path, times in cases:
                if not path.exists():
                    print(f"    compiled/plain {label}: {path} not found; skipped")
                    continue
                problem = load_problem(path)
                base = dict(problem.settings.get("ipopt", {}))
                cold = solve(problem, "ipopt", {**base, "compiled": True}, yardstick=False)
                t_c, r_c = _median_solve(problem, "ipopt", {**base, "compiled": True}, times)
                t_p, r_p = _median_solve(problem, "ipopt", {**base, "compiled": False}, times)
                first, warm = cold.extra.get("compiled", {}), r_c.extra.get("compiled", {})
                key = f"compiled/plain {label}"
                if not warm.get("compiled") or not first.get("built"):
                    print(f"    {key:<38} not built: {warm.get('warning') or first.get('warning')}")
                    continue
                out[key] = t_c / t_p
                out[f"compile once {label} [s]"] = first["seconds"] - warm["seconds"]
                same = "same" if r_c.iterations == r_p.iterations else "DIFFERENT"
                gap = "-" if r_c.energy is None or r_p.energy is None else \
                    f"{abs(r_c.energy - r_p.energy) / abs(r_p.energy):.0e}"
                print(f"    {key:<38} {t_c / t_p:6.2f}   ({t_c:.3f} s / {t_p:.3f} s, "
                      f"{r_c.iterations} / {r_p.iterations} it ({same}), energies "
                      f"{gap} apart, {r_c.status.value} / {r_p.status.value})")
                once = out[f"compile once {label} [s]"]
                print(f"    {'  compile once, ' + label:<38} {once:6.1f} s (then every build: "
                      f"{warm['seconds']:.2f} s to generate and hash the C; build "
                      f"{r_c.times['build']:.2f} s / {r_p.times['build']:.2f} s plain)")
        finally:
            if saved is None:
                os.environ.pop("NHPLAN_CACHE", None)
            else:
                os.environ["NHPLAN_CACHE"] = saved
    return out


def startup(problem: Path, repeat: int = 3) -> dict:
    """CPU (user + system) of ``nhplan solve PROBLEM`` over that of ``python -c 'import
    casadi'``, and of the imports alone, medians of ``repeat`` fresh interpreters each;
    bytecode cached in a temporary folder (as after an install), whatever
    PYTHONDONTWRITEBYTECODE says.

    Both commands run in a fresh shell's environment: no thread count set (``*_NUM_THREADS``,
    one the command line set for this process removed), so ``import casadi`` starts OpenBLAS's
    threads as a user's does, and ``nhplan`` picks one thread itself (``cli._one_blas_thread``).
    The same ratio with one thread for both is printed beside it: what is left is nhplan's
    own work (reading and checking the problem, build, plan, verification, which a solve
    cannot skip), apart from the imports, whose ratio is printed for the command line alone
    (``import workbench.cli``) and for the solve path's modules (``import workbench.solve``).
    """
    with tempfile.TemporaryDirectory() as cache:
        env = {k: v for k, v in os.environ.items()
               if k != "PYTHONDONTWRITEBYTECODE" and not k.endswith("_NUM_THREADS")}
        base = [sys.executable, "-X", f"pycache_prefix={cache}"]

        def cpu(args, extra=None):
            before = os.times()
            subprocess.run(base + args, env={**env, **(extra or {})}, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, check=False)
            after = os.times()
            return (after.children_user - before.children_user
                    + after.children_system - before.children_system)

        def median(args, extra=None):
            return statistics.median(cpu(args, extra) for _ in range(max(1, repeat)))

        solve_cmd = ["-m", "workbench", "solve", str(problem)]
        cpu(solve_cmd)                                       # fills the bytecode cache
        one = {"OPENBLAS_NUM_THREADS": "1"}
        bare, full = median(["-c", "import casadi"]), median(solve_cmd)
        bare_one, full_one = median(["-c", "import casadi"], one), median(solve_cmd, one)
        cli = median(["-c", "import workbench.cli"])
        path = median(["-c", "import workbench.solve"])
    out = {"startup/import casadi": full / bare,
           "startup/import casadi, 1 BLAS thread": full_one / bare_one,
           "import workbench.cli/import casadi": cli / bare,
           "import workbench.solve/import casadi": path / bare}
    notes = [f"nhplan solve {problem.name}: {full:.2f} s CPU / import casadi {bare:.2f} s",
             f"{full_one:.2f} s / {bare_one:.2f} s", f"{cli:.2f} s / {bare:.2f} s",
             f"{path:.2f} s / {bare:.2f} s"]
    for (key, ratio), note in zip(out.items(), notes):
        print(f"    {key:<38} {ratio:6.2f}   ({note})")
    return out


def parameter_sweep(problem, values=(0.01, 0.015, 0.02, 0.025, 0.03)) -> dict:
    """ipopt over five values of the model parameter ``p`` (src_paper's momentum) with one
    build reused through a :class:`~workbench.solve.BuildCache` (the values are inputs of
    the built NLP), against a fresh build for each value: the ratio of the total build and
    solve times, and whether the plans agree (iterations, energies to 1e-9)."""
    from ..solve import BuildCache, problem_from_dict
    tasks = []
    for value in values:
        data = dict(problem.echo)
        data["model"] = {**data["model"], "parameters": {
            **(data["model"].get("parameters") or {}), "p": value}}
        tasks.append(problem_from_dict(data, problem.base_dir, problem.name))

    def sweep(cache):
        runs = [solve(task, "ipopt", cache=cache, yardstick=False) for task in tasks]
        return (sum(r.times["build"] + r.times["solve"] for r in runs),
                sum(r.times["build"] for r in runs), runs)

    cache = BuildCache()
    t_reused, b_reused, reused = sweep(cache)
    t_fresh, b_fresh, fresh = sweep(None)
    same = all(a.iterations == b.iterations and a.energy is not None and b.energy is not None
               and abs(a.energy - b.energy) <= 1e-9 * abs(b.energy)
               for a, b in zip(reused, fresh))
    key = f"ipopt sweep of {len(values)} p, reused/fresh builds"
    print(f"    {key:<38} {t_reused / t_fresh:6.2f}   ({t_reused:.2f} s, {cache.misses} "
          f"build(s) of {b_reused:.2f} s / {t_fresh:.2f} s, {len(values)} builds of "
          f"{b_fresh:.2f} s; plans {'the same' if same else 'DIFFERENT'})")
    return {key: t_reused / t_fresh}


def plain_opti(problem, N: int = 100, M: int = 4, margin: float = 1e-4):
    """The issue's yardstick: a plain Opti script of ipopt's transcription (piecewise-constant
    controls, M RK4 sub-steps, the constraints at the nodes and sub-steps with the margin),
    from the straight line; returns (solve seconds, iterations, energy)."""
    model, cons = problem.model, problem.constraints
    n, m, h = model.n, model.m, problem.T / N
    opti = ca.Opti()
    X, U = opti.variable(n, N + 1), opti.variable(m, N)
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
    gx, gc = cons.state_g(model, x), cons.control_g(model, u)
    gq, gu = ca.Function("gq", [x], [gx]), ca.Function("gu", [u], [gc])
    f = model.dynamics
    opti.minimize(h * ca.sumsqr(U))
    opti.subject_to(X[:, 0] == problem.q0)
    opti.subject_to(X[:, -1] == problem.qd)
    dt = h / M
    for k in range(N):
        xk, uk = X[:, k], U[:, k]
        for s in range(M):
            k1 = f(xk, uk)
            k2 = f(xk + dt / 2 * k1, uk)
            k3 = f(xk + dt / 2 * k2, uk)
            k4 = f(xk + dt * k3, uk)
            xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if s < M - 1 and gx.numel():
                opti.subject_to(gq(xk) >= margin)
        opti.subject_to(X[:, k + 1] == xk)
        if 0 < k and gx.numel():
            opti.subject_to(gq(X[:, k]) >= margin)
        if gc.numel():
            opti.subject_to(gu(uk) >= 0)
    opti.set_initial(X, np.linspace(problem.q0, problem.qd, N + 1).T)
    opti.set_initial(U, np.asarray(problem.initial_control(h * (np.arange(N) + 0.5))).reshape(N, m).T)
    opti.solver("ipopt", {"print_time": False, "expand": True}, {"print_level": 0, "sb": "yes", "tol": 1e-10,
                                                  "constr_viol_tol": 1e-12})
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        energy = float(sol.value(opti.f))
    except RuntimeError:
        energy = float("nan")
    seconds = time.perf_counter() - t0
    return seconds, int(opti.stats().get("iter_count", 0)), energy
