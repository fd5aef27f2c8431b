"""Faults while writing: kill -9 in the middle of solve --out and compare --out, a
read-only filesystem, a write limit (as a full disk fails a write): never a torn or
half set of files, never a temporary file left, one line and a non-zero exit code."""

import json
import resource
import signal
import subprocess
import sys
import time

from conftest import SRC_PAPER

NHPLAN = [sys.executable, "-m", "workbench"]


def _kill_after(cmd, seconds, cwd):
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=cwd)
    time.sleep(seconds)
    proc.send_signal(signal.SIGKILL)
    proc.wait()


def _temporaries(folder):
    return [p for p in folder.parent.rglob("*") if p.name.endswith(".tmp") or ".partial-" in p.name]


def test_kill_9_during_solve_out_leaves_complete_files_or_none(tmp_path):
    out = tmp_path / "out"
    cmd = NHPLAN + ["solve", str(SRC_PAPER), "--solver", "lji", "--out", str(out), "--plot",
                    "--animate", "--quiet"]
    for delay in (2.0, 2.8, 3.6, 4.4):          # Python starts in ~1.5 s; writing ends ~5 s
        _kill_after(cmd, delay, tmp_path)
        if (out / "result.json").exists():                 # complete, with all it lists
            data = json.loads((out / "result.json").read_text())
            assert all((out / f).is_file() for f in data["files"])
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "result.json").read_text())
    assert "trajectories.csv" in data["files"] and any(f.endswith(".gif") for f in data["files"])
    assert all((out / f).is_file() for f in data["files"])
    assert _temporaries(out) == []


def test_kill_9_during_compare_out_leaves_the_old_report_or_none(tmp_path):
    out = tmp_path / "report"
    cmd = NHPLAN + ["compare", str(SRC_PAPER), "--solvers", "ipopt,sinusoid", "--out", str(out)]
    for delay in (2.5, 4.0):
        _kill_after(cmd, delay, tmp_path)
        if out.exists():                                    # a whole report: all it lists
            listed = (out / ".nhplan-files").read_text().split()
            assert "report.md" in listed and all((out / f).is_file() for f in listed)
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert _temporaries(out) == []
    assert (out / "report.html").stat().st_size > 10000


def _one_line_failure(done, *phrases):
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert all(p in lines[0] for p in phrases), lines[0]
    assert "Traceback" not in done.stderr


def test_a_read_only_filesystem_is_one_line(tmp_path):
    done = subprocess.run(NHPLAN + ["solve", str(SRC_PAPER), "--solver", "sinusoid", "--out",
                                    "/proc/nhplan-out"], capture_output=True, text=True, cwd=tmp_path)
    _one_line_failure(done, "--out", "/proc/nhplan-out")


def test_out_naming_a_file_fails_before_the_solve(tmp_path):
    (tmp_path / "taken").write_text("mine")
    done = subprocess.run(NHPLAN + ["solve", str(SRC_PAPER), "--out", str(tmp_path / "taken")],
                          capture_output=True, text=True, cwd=tmp_path)
    _one_line_failure(done, "exists and is not a folder")
    assert "status" not in done.stdout and (tmp_path / "taken").read_text() == "mine"


def _limit_writes():
    """Files may grow to 20 kB: a write beyond fails as on a full disk (EFBIG, not a signal)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))


def test_a_write_that_fails_half_way_leaves_nothing_half_written(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run(NHPLAN + ["solve", str(SRC_PAPER), "--solver", "sinusoid", "--out",
                                    str(out), "--quiet"], capture_output=True, text=True,
                          cwd=tmp_path, preexec_fn=_limit_writes)
    _one_line_failure(done, "--out: cannot write", "trajectories.csv")
    assert "verified error" in done.stdout               # the solve ran; only the write failed
    assert not (out / "result.json").exists() and not (out / "trajectories.csv").exists()
    assert _temporaries(out) == []
    report = tmp_path / "report"
    done = subprocess.run(NHPLAN + ["compare", str(SRC_PAPER), "--solvers", "sinusoid", "--out",
                                    str(report)], capture_output=True, text=True, cwd=tmp_path,
                          preexec_fn=_limit_writes)
    _one_line_failure(done, "--out: cannot write")
    assert not report.exists() and _temporaries(report) == []
