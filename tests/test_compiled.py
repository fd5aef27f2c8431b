"""Compiled functions (workbench/dynamics/compiled.py) and ipopt's ``compiled`` setting:
the same iterates as plain evaluation, a cache keyed by content that is hit without the
compiler, damaged files rebuilt, an unwritable cache a warning and a plain solve."""

from __future__ import annotations

import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from workbench import load_problem, solve
from workbench.dynamics import compiled
from workbench.planners.ipopt import IpoptPlanner

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "problems" / "src_paper.yaml"
UNICYCLE = ROOT / "problems" / "library" / "unicycle.yaml"


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache folder for the module, so each library is compiled once."""
    return tmp_path_factory.mktemp("compiled_cache")


def small_nlp(scale: float = 1.0):
    """A Rosenbrock problem with one constraint and a parameter: compiles in a fraction of a
    second."""
    x, p = ca.MX.sym("x", 2), ca.MX.sym("p")
    nlp = {"x": x, "p": p, "f": (x[0] - 1) ** 2 + 100 * scale * (x[1] - x[0] ** 2) ** 2,
           "g": x[0] + x[1] - p}
    options = {"ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12}, "print_time": False}
    return ca.nlpsol("small", "ipopt", nlp, options), options


def solve_pair(path: Path, settings: dict, cache: Path, monkeypatch):
    monkeypatch.setenv("NHPLAN_CACHE", str(cache))
    problem = load_problem(path)
    base = {**problem.settings.get("ipopt", {}), **settings}
    plain = solve(problem, "ipopt", {**base, "compiled": False}, yardstick=False)
    fast = solve(problem, "ipopt", {**base, "compiled": True}, yardstick=False)
    return plain, fast


def test_source_is_what_generate_dependencies_writes(tmp_path, monkeypatch):
    solver, _ = small_nlp()
    monkeypatch.chdir(tmp_path)
    solver.generate_dependencies("small.c")           # CasADi's documented route, into cwd
    assert compiled.generated_source(solver, "small") == (tmp_path / "small.c").read_text()


@pytest.mark.parametrize("back_end", ["ipopt", "fatrop"])
def test_compiled_solve_equals_plain_on_the_paper_task(back_end, cache, monkeypatch):
    plain, fast = solve_pair(PAPER, {"N": 30, "solver": back_end}, cache, monkeypatch)
    assert plain.success and fast.success
    assert fast.extra["compiled"]["compiled"] is True and "compiled" not in plain.extra
    assert Path(fast.extra["compiled"]["library"]).is_file()
    assert fast.iterations == plain.iterations
    assert fast.energy == pytest.approx(plain.energy, rel=1e-10)
    np.testing.assert_allclose(fast.control.params, plain.control.params, rtol=0, atol=1e-9)
    assert not fast.warnings


def test_compiled_solve_equals_plain_on_a_library_model(cache, monkeypatch):
    plain, fast = solve_pair(UNICYCLE, {"N": 20}, cache, monkeypatch)
    assert plain.success and fast.success and fast.extra["compiled"]["compiled"]
    assert fast.iterations == plain.iterations
    assert fast.energy == pytest.approx(plain.energy, rel=1e-10)


def test_a_second_build_hits_the_cache_without_the_compiler(tmp_path, monkeypatch):
    solver, options = small_nlp()
    first = compiled.shared_library(solver, "small", folder=tmp_path)
    assert first.compiled and first.path.is_file() and first.warning is None
    assert first.path.name == f"small-{first.key}.so"
    stamp = first.path.stat().st_mtime_ns
    calls = []
    real_run = compiled.subprocess.run
    monkeypatch.setattr(compiled.subprocess, "run",
                        lambda *a, **k: calls.append(a) or real_run(*a, **k))
    again = compiled.shared_library(small_nlp()[0], "small", folder=tmp_path)  # a new build
    assert not again.compiled and again.path == first.path and again.key == first.key
    assert calls == [] and first.path.stat().st_mtime_ns == stamp
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.path.name,
                                                          first.path.name + ".sha256"]
    loaded = ca.nlpsol("small", "ipopt", str(again.path), options)
    x = np.array(loaded(x0=[0, 0], lbg=0, ubg=0, p=1)["x"]).ravel()
    reference = np.array(solver(x0=[0, 0], lbg=0, ubg=0, p=1)["x"]).ravel()
    np.testing.assert_allclose(x, reference, rtol=0, atol=1e-12)


def test_the_key_follows_the_content():
    a = compiled.content_key(compiled.generated_source(small_nlp(1.0)[0], "small"), ["cc"])
    b = compiled.content_key(compiled.generated_source(small_nlp(2.0)[0], "small"), ["cc"])
    c = compiled.content_key(compiled.generated_source(small_nlp(1.0)[0], "small"),
                             ["cc", "-O2"])
    assert len({a, b, c}) == 3


def planner_key(problem, **settings) -> str:
    checked = IpoptPlanner.schema.validate({"N": 10, **settings}, "s")
    planner = IpoptPlanner(problem, checked, lambda line: None)
    planner.build()
    return compiled.content_key(compiled.generated_source(planner.solver, "ms"),
                                compiled.compiler_command())


def test_another_grid_gives_another_key_another_horizon_or_parameter_the_same():
    """The fixed horizon and the model's parameter values are inputs of the built NLP
    (a57dbf5): one compiled library serves a sweep over them; another grid is another
    NLP, another library."""
    import yaml
    from dataclasses import replace
    from workbench.solve import problem_from_dict
    data = yaml.safe_load(PAPER.read_text())
    data["solver"] = {"name": "ipopt"}
    problem = problem_from_dict(data, PAPER.parent)
    base = planner_key(problem)
    assert planner_key(problem_from_dict(data, PAPER.parent)) == base    # deterministic
    assert planner_key(problem, N=11) != base
    assert planner_key(replace(problem, T=2 * problem.T)) == base
    data["model"]["parameters"]["p"] = 0.03
    assert planner_key(problem_from_dict(data, PAPER.parent)) == base


@pytest.mark.parametrize("damage", ["truncate", "flip", "other key"])
def test_a_damaged_library_is_compiled_again_not_loaded(damage, tmp_path):
    solver, options = small_nlp()
    first = compiled.shared_library(solver, "small", folder=tmp_path)
    data = first.path.read_bytes()
    if damage == "truncate":
        first.path.write_bytes(data[:len(data) // 2])
    elif damage == "flip":
        first.path.write_bytes(data[:-9] + bytes([data[-9] ^ 0xFF]) + data[-8:])
    else:                                # a valid library of another key under this name
        other = compiled.shared_library(small_nlp(2.0)[0], "small", folder=tmp_path)
        os.replace(other.path, first.path)
        os.replace(other.path.with_name(other.path.name + ".sha256"),
                   first.path.with_name(first.path.name + ".sha256"))
    again = compiled.shared_library(solver, "small", folder=tmp_path)
    assert again.compiled and again.path == first.path
    assert again.path.read_bytes() == data
    loaded = ca.nlpsol("small", "ipopt", str(again.path), options)
    assert float(loaded(x0=[0, 0], lbg=0, ubg=0, p=1)["f"]) == \
        pytest.approx(float(solver(x0=[0, 0], lbg=0, ubg=0, p=1)["f"]), rel=1e-12)


def test_an_unwritable_cache_falls_back_to_plain_with_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("NHPLAN_CACHE", str(blocker / "compiled"))
    problem = load_problem(UNICYCLE)
    plain = solve(problem, "ipopt", {"N": 20}, yardstick=False)
    result = solve(problem, "ipopt", {"N": 20, "compiled": True}, yardstick=False)
    assert result.success and result.extra["compiled"]["compiled"] is False
    assert result.iterations == plain.iterations and result.energy == plain.energy
    assert len(result.warnings) == 1 and "cannot be written" in result.warnings[0]
    assert "NHPLAN_CACHE" in result.warnings[0] and "\n" not in result.warnings[0]


def test_a_missing_compiler_falls_back_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no_such_cc"))
    library = compiled.shared_library(small_nlp()[0], "small", folder=tmp_path / "cache")
    assert library.path is None and not library.compiled
    assert "cannot be run" in library.warning and "CC" in library.warning
    assert not any(p.suffix == ".so" for p in (tmp_path / "cache").iterdir())


def test_cache_folder_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("NHPLAN_CACHE", str(tmp_path))
    assert compiled.cache_folder() == tmp_path
    monkeypatch.delenv("NHPLAN_CACHE")
    assert compiled.cache_folder() == Path.home() / ".cache" / "nhplan" / "compiled"


def _compile_in_a_child(folder: str) -> tuple[str, bool]:
    library = compiled.shared_library(small_nlp()[0], "small", folder=Path(folder))
    return str(library.path), library.compiled


def test_two_processes_compiling_one_library_leave_one_whole_file(tmp_path):
    import multiprocessing
    with multiprocessing.get_context("fork").Pool(2) as pool:
        results = pool.map(_compile_in_a_child, [str(tmp_path)] * 2)
    paths = {path for path, _ in results}
    assert len(paths) == 1 and any(built for _, built in results)
    library = Path(paths.pop())
    assert sorted(p.name for p in tmp_path.iterdir()) == [library.name, library.name + ".sha256"]
    again = compiled.shared_library(small_nlp()[0], "small", folder=tmp_path)
    assert not again.compiled and again.path == library           # the digest matches


def test_a_failed_compile_falls_back_with_the_compilers_error(tmp_path, monkeypatch):
    monkeypatch.setattr(compiled, "generated_source", lambda function, name: "not C;\n")
    library = compiled.shared_library(small_nlp()[0], "small", folder=tmp_path)
    assert library.path is None and "failed" in library.warning and "error" in library.warning
    assert list(tmp_path.iterdir()) == []                    # no partial file left


def test_compiled_cvodes_intervals_are_refused_at_load():
    from workbench.inputs.errors import ProblemError
    problem = load_problem(UNICYCLE)
    with pytest.raises(ProblemError, match=r"solver.settings.compiled: .*integrator: rk4"):
        solve(problem, "ipopt", {"integrator": "cvodes", "compiled": True})


def test_a_killed_compiles_temporary_file_is_removed_a_day_later(tmp_path):
    old, fresh = tmp_path / ".small-x.so.abc.tmp", tmp_path / ".small-y.so.def.tmp"
    for partial in (old, fresh):
        partial.write_bytes(b"half a library")
    a_day_ago = old.stat().st_mtime - compiled.STALE_SECONDS - 10
    os.utime(old, (a_day_ago, a_day_ago))
    compiled.shared_library(small_nlp()[0], "small", folder=tmp_path)
    assert not old.exists() and fresh.exists()      # a compile still running keeps its file


def test_a_plain_function_compiles_to_a_library_that_evaluates_it(tmp_path):
    x = ca.SX.sym("x", 3)
    function = ca.Function("twist", [x], [ca.vertcat(ca.sin(x[0]) * x[1], ca.exp(x[2]))])
    library = compiled.shared_library(function, "twist", folder=tmp_path)
    loaded = ca.external("twist", str(library.path))
    point = np.array([0.3, -1.2, 0.7])
    expected = [np.sin(0.3) * -1.2, np.exp(0.7)]                 # the closed form
    np.testing.assert_allclose(np.array(loaded(point)).ravel(), expected, rtol=1e-15)


def test_the_bench_measures_compiled_over_plain_in_one_run(tmp_path, capsys):
    from workbench.study.benchmark import compiled_ratios
    text = PAPER.read_text().replace("settings: ../configs/ipopt.yaml", "settings: {N: 20}")
    text = text.replace("lji: ../configs/lji.yaml", "lji: {}")
    (tmp_path / "src_paper.yaml").write_text(text)
    before = os.environ.get("NHPLAN_CACHE")
    out = compiled_ratios(tmp_path, repeat=1)
    assert os.environ.get("NHPLAN_CACHE") == before              # restored
    assert 0 < out["compiled/plain src_paper"] < 10 and out["compile once src_paper [s]"] > 0
    printed = capsys.readouterr().out
    assert "(same)" in printed and "reorient_arm3" in printed and "skipped" in printed
