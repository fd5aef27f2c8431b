"""Exit codes, summaries and result files of the command line."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from _t2_reports import fewer_figures
from conftest import ROOT, SRC_PAPER, paper_text
from helpers import run_here
from workbench.cli import main


def run(*args):
    """The CLI as a user runs it, in a fresh interpreter, its output to pipes buffered as
    in a user's shell (no PYTHONUNBUFFERED: what the process leaves unflushed is lost)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    return subprocess.run([sys.executable, "-m", "workbench", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300, env=env)


def test_solve_writes_verified_results(tmp_path, capsys):
    proc = run_here(capsys, "solve", SRC_PAPER, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert "verified error" in proc.stdout and "solved" in proc.stdout
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert data["success"] and data["status"] == "solved"
    assert data["metrics"]["verified_endpoint_error"] <= 1e-8
    assert data["problem"]["echo"]["goal"] == ["-pi/10", "pi/6", "pi/2"]
    assert data["versions"]["casadi"]
    with open(tmp_path / "out" / "trajectories.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:6] == ["t", "phi", "theta1", "theta2", "dtheta1", "dtheta2"]
    last = np.array(rows[-1][1:4], float)
    np.testing.assert_allclose(last, data["metrics"]["verified_endpoint"], rtol=1e-15)
    assert float(rows[-1][0]) == pytest.approx(20.0)
    assert not list((tmp_path / "out").glob(".*tmp"))          # no temporary files left


def test_warm_start_from_a_result_file(tmp_path, write_problem):
    assert main(["solve", str(SRC_PAPER), "--out", str(tmp_path / "first"), "--quiet"]) == 0
    text = paper_text().replace("  constant: [(pi/6)/20, (pi/2 - pi/8)/20]",
                                f"  result: {tmp_path / 'first' / 'result.json'}")
    path = write_problem(text)
    from workbench import load_problem, solve
    pb = load_problem(path)
    r = solve(pb)
    assert r.success and r.iterations <= 2          # it starts at the optimum


def test_bad_input_exits_2_with_one_line(write_problem):
    """In a fresh interpreter: the exit code of the process itself."""
    path = write_problem(paper_text().replace("horizon: 20", "horizon: -20"))
    proc = run("solve", path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "nhplan: error: horizon: expected a positive number, got -20"


def test_missing_file_and_unknown_solver_exit_2(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "none.yaml")]) == 2
    assert main(["solve", str(SRC_PAPER), "--solver", "ipotp"]) == 2
    err = capsys.readouterr().err
    assert "cannot read" in err and "did you mean 'ipopt'?" in err


def test_failed_plan_exits_1(write_problem, tmp_path):
    text = paper_text().replace(f"settings: {ROOT / 'configs'}/ipopt.yaml",
                                "settings: {N: 4, M: 1}")
    path = write_problem(text)
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 1
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["status"] == "not_verified" and not data["success"]


def test_the_process_ends_with_mains_exit_code_and_all_of_its_output(write_problem, tmp_path):
    """``python -m workbench`` ends without the interpreter's teardown (``cli.command``):
    the exit code is the command's, and its output and files are whole."""
    solved = run("solve", SRC_PAPER, "--out", tmp_path / "ok")
    assert solved.returncode == 0, solved.stderr
    assert solved.stdout.splitlines()[-1] == f"  wrote {tmp_path / 'ok' / 'result.json'}"
    assert json.loads((tmp_path / "ok" / "result.json").read_text())["success"]
    text = paper_text().replace(f"settings: {ROOT / 'configs'}/ipopt.yaml",
                                "settings: {N: 4, M: 1}")
    failed = run("solve", write_problem(text), "--out", tmp_path / "failed")
    assert failed.returncode == 1 and "not_verified" in failed.stdout
    assert json.loads((tmp_path / "failed" / "result.json").read_text())["status"] == \
        "not_verified"


def test_a_closed_or_abandoned_output_ends_the_command_quietly_with_its_exit_code():
    command = [sys.executable, "-m", "workbench", "settings", "ipopt"]
    closed = subprocess.run(command, cwd=ROOT, preexec_fn=lambda: os.close(1),
                            capture_output=False, stderr=subprocess.PIPE, text=True, timeout=60)
    assert closed.returncode == 0 and closed.stderr == ""
    # a solve's log line by line (unbuffered), the reader gone after the first: the next
    # line meets a closed pipe
    reader = subprocess.Popen([sys.executable, "-m", "workbench", "solve", str(SRC_PAPER)],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert reader.stdout.readline().startswith("nhplan solve")
    reader.stdout.close()                          # as with | head -1
    assert reader.wait(timeout=120) == 0 and reader.stderr.read() == ""


def test_singular_reports_the_gram_verdict(write_problem, capsys):
    assert main(["singular", str(SRC_PAPER)]) == 0
    assert "regular control" in capsys.readouterr().out
    text = """
model: src_reduced
horizon: 20
start: [0, 0, pi/8]
goal: [0, 0, pi/2]
initial_control: {constant: [0, 0]}
"""
    assert main(["singular", str(write_problem(text))]) == 1
    assert "singular control: the controllability Gramian of the linearisation (12) has rank 2 < 3" in capsys.readouterr().out


def test_settings_template_is_valid_yaml(capsys):
    import yaml
    from workbench.planners import planner_class
    assert main(["settings", "ipopt"]) == 0
    template = yaml.safe_load(capsys.readouterr().out)
    assert planner_class("ipopt").schema.validate(template, "t")["N"] == 100


def test_warm_start_from_a_sinusoid_result(tmp_path, write_problem):
    """A closed-form plan is stored with its piecewise-cubic projection, which warm-starts LJI."""
    assert main(["solve", str(SRC_PAPER), "--solver", "sinusoid", "--out",
                 str(tmp_path / "s"), "--quiet"]) == 0
    text = paper_text().replace("  constant: [(pi/6)/20, (pi/2 - pi/8)/20]",
                                f"  result: {tmp_path / 's' / 'result.json'}")
    from workbench import load_problem, solve
    pb = load_problem(write_problem(text))
    assert np.abs(pb.initial_control(np.linspace(0, 20, 7)) -
                  json_control_values(tmp_path / "s" / "result.json")).max() < 1e-6
    r = solve(pb, solver="lji", settings={"verbose": False})
    assert r.success and r.history[0]["error"] < 1e-5      # the projection nearly reaches qd


def json_control_values(path):
    """The sinusoid control re-evaluated from its closed form (planner rebuilt from the file)."""
    from workbench import load_problem, solve
    data = json.loads(path.read_text())
    assert data["control"]["kind"] == "sinusoid" and "projection" in data["control"]
    r = solve(load_problem(SRC_PAPER), solver="sinusoid")
    np.testing.assert_allclose(r.control.params.ravel(), np.array(data["control"]["params"]).ravel())
    return r.control(np.linspace(0, 20, 7))


@pytest.mark.parametrize("argv, message", [
    (["solve", str(SRC_PAPER), "--pdf"], "--pdf: figures are written only with --plot"),
    (["solve", str(SRC_PAPER), "--out", ""], "--out: give a folder name"),
    (["solve", str(SRC_PAPER), "--out", str(SRC_PAPER)], "exists and is not a folder"),
    (["check", "--out", "x.md"], "--out: only the --paper report"),
    (["check", "--paper", str(SRC_PAPER)], "--paper: the paper report takes no files"),
    (["bench", "--repeat", "0"], "--repeat: expected a number of runs >= 1, got 0"),
    (["bench", "--repeat", "-1"], "got -1"),
    (["bench", "--solvers", "foo"], "unknown planner 'foo'"),
])
def test_flags_that_cannot_work_are_refused_before_any_work(argv, message, capsys, tmp_path):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and message in err and err.count("\n") == 1


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.startswith("nhplan ")


def test_compare_clears_what_an_earlier_report_left(tmp_path, capsys, monkeypatch):
    """On the chained form, one figure a report, as PNG (the figures are most of a report's
    time, and what is cleared does not depend on how many there are; what they show and the
    SVGs: tests/test_report.py)."""
    fewer_figures(monkeypatch, "states")
    out, problem = tmp_path / "report", ROOT / "problems" / "library" / "chained_3.yaml"
    assert main(["compare", str(problem), "--solvers", "ipopt,sinusoid", "--out", str(out)]) == 0
    assert (out / "sinusoid" / "result.json").exists() and (out / "ipopt" / "result.json").exists()
    (out / "notes.txt").write_text("mine")                 # not nhplan's: kept
    assert main(["compare", str(problem), "--solvers", "ipopt", "--out", str(out)]) == 0
    assert not (out / "sinusoid").exists() and (out / "notes.txt").exists()
    assert (out / "ipopt" / "result.json").exists() and (out / "report.html").exists()
    text = capsys.readouterr().out
    line = next(l for l in text.splitlines() if "reproduce:" in l)
    assert str(problem.resolve()) in line and str(out.resolve()) in line
