"""Faults while writing: kill -9 in the middle of solve --out and compare --out, a
read-only filesystem, a write limit (as a full disk fails a write): never a torn or
half set of files, never a temporary file left, one line and a non-zero exit code.

The kills land at points the test sees (a figure written, the animation, a figure in a
report's staging folder), not after fixed sleeps.  The killed runs and those under a write
limit are forked children of this process (tests/_t3_fork.py)."""

import json
import resource
import signal
import time

from _t2_reports import fewer_figures
from _t3_fork import Forked, run_forked
from conftest import ROOT, SRC_PAPER
from helpers import run_here
from workbench.cli import main

UNICYCLE = ROOT / "problems" / "library" / "unicycle.yaml"
"""A model with a drawing (figures and GIFs of the robot) cheaper to draw than the SRC's."""
CHAINED = ROOT / "problems" / "library" / "chained_3.yaml"
"""Three figures a report, against the SRC's five (no path, no drawing)."""


def _fewer_frames(monkeypatch) -> None:
    """GIFs of 4 frames instead of 60 and filmstrips of 2 snapshots instead of 6 (the frames
    are most of the time of --animate; how many there are does not change how the files are
    written)."""
    from workbench.report import animation
    monkeypatch.setattr(animation, "FRAMES", min(animation.FRAMES, 4))
    monkeypatch.setattr(animation, "SNAPSHOTS", min(animation.SNAPSHOTS, 2))


def _png_only(monkeypatch) -> None:
    """The figures as PNG only, not also as SVG (a third of a report's time; the formats do
    not change how the report's folder is staged and renamed)."""
    import workbench.cli as cli
    monkeypatch.setattr(cli, "_formats", lambda args: ("png",))


def _kill_when(argv, ready, cwd) -> int:
    """Start ``nhplan ARGV`` (a forked child: tests/_t3_fork.py), kill -9 it once ``ready()``
    holds (polled every 5 ms); its exit code (-9 if it was killed before it ended)."""
    proc = Forked(argv, cwd)
    deadline = time.time() + 300
    while not ready() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    return proc.wait()


def _temporaries(folder):
    return [p for p in folder.parent.rglob("*") if p.name.endswith(".tmp") or ".partial-" in p.name]


def _whole(path) -> bool:
    """The file is complete by its format's own end marker (or parses, for JSON)."""
    data = path.read_bytes()
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82")
    if path.suffix == ".gif":
        return data.startswith(b"GIF8") and data.endswith(b";")
    if path.suffix == ".svg":
        return data.rstrip().endswith(b"</svg>")
    if path.suffix == ".json":
        json.loads(data)
        return True
    if path.suffix == ".csv":
        rows = data.decode().splitlines()
        return data.endswith(b"\n") and len({r.count(",") for r in rows}) == 1
    return True


def _files_whole(folder):
    """Every file in ``folder`` but the temporaries of a killed write is complete."""
    files = [p for p in folder.rglob("*") if p.is_file() and not p.name.endswith(".tmp")]
    assert all(_whole(p) for p in files), [p.name for p in files if not _whole(p)]


def _has(folder, pattern):
    return lambda: any(folder.glob(pattern))


def test_kill_9_during_solve_out_leaves_complete_files_or_none(tmp_path, capsys, monkeypatch):
    """Killed while it writes the figures, and once the GIF is written (the filmstrip, the
    trajectory and result.json next): every file there is whole, and a result.json there
    has all it lists; the next run completes and leaves no temporary file."""
    out = tmp_path / "out"
    argv = ["solve", str(UNICYCLE), "--solver", "sinusoid", "--out", str(out), "--animate",
            "--quiet"]
    _fewer_frames(monkeypatch)
    for flags, ready in ((["--plot"], _has(out, "figures/*.png")),      # during the figures,
                         ([], _has(out, "animation/*.gif"))):           # the animation
        code = _kill_when(argv + flags, ready, tmp_path)
        assert code == -signal.SIGKILL, code                         # killed in the middle
        _files_whole(out)
        if (out / "result.json").exists():                 # complete, with all it lists
            data = json.loads((out / "result.json").read_text())
            assert all((out / f).is_file() for f in data["files"])
    assert main(argv) == 0, capsys.readouterr().err          # the next run completes
    data = json.loads((out / "result.json").read_text())
    assert "trajectories.csv" in data["files"] and any(f.endswith(".gif") for f in data["files"])
    assert all((out / f).is_file() for f in data["files"])
    _files_whole(out)
    assert _temporaries(out) == []                         # the killed runs' leftovers gone


def _listed(out):
    return (out / ".nhplan-files").read_text().split()


def test_kill_9_during_compare_out_leaves_the_old_report_or_the_new(tmp_path, capsys,
                                                                    monkeypatch):
    """A report exists (sinusoid); compare --out is killed while it writes the figures of
    the next (ipopt and sinusoid) in its staging folder: the folder holds the old report,
    whole; the next run replaces it and removes the killed run's staging folder.  The
    reports in this process: one figure (the killed run: all three, PNG, to be killed
    among them)."""
    _png_only(monkeypatch)
    out = tmp_path / "report"
    with monkeypatch.context() as one:
        fewer_figures(one, "states")
        assert main(["compare", str(CHAINED), "--solvers", "sinusoid", "--out", str(out)]) == 0
    old = _listed(out)
    argv = ["compare", str(CHAINED), "--solvers", "ipopt,sinusoid", "--out", str(out)]
    code = _kill_when(argv, _has(tmp_path, ".report.partial-*/figures/*.png"), tmp_path)
    assert code == -signal.SIGKILL, code                       # killed in the middle
    assert _listed(out) == old and all((out / f).is_file() for f in old)     # the old, whole
    _files_whole(out)
    assert _temporaries(out)                                   # the killed run's staging
    fewer_figures(monkeypatch, "states")
    assert main(argv) == 0, capsys.readouterr().err
    assert "ipopt/result.json" in _listed(out)
    assert _temporaries(out) == []                  # the killed run's staging folder gone
    assert (out / "report.html").stat().st_size > 10000


def _one_line_failure(done, *phrases):
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert all(p in lines[0] for p in phrases), lines[0]
    assert "Traceback" not in done.stderr


def test_a_read_only_filesystem_is_one_line(tmp_path, capsys):
    done = run_here(capsys, "solve", SRC_PAPER, "--solver", "sinusoid", "--out",
                    "/proc/nhplan-out")
    _one_line_failure(done, "--out", "/proc/nhplan-out")


def test_out_naming_a_file_fails_before_the_solve(tmp_path, capsys):
    (tmp_path / "taken").write_text("mine")
    done = run_here(capsys, "solve", SRC_PAPER, "--out", tmp_path / "taken")
    _one_line_failure(done, "exists and is not a folder")
    assert "status" not in done.stdout and (tmp_path / "taken").read_text() == "mine"


def _limit_writes():
    """Files may grow to 20 kB: a write beyond fails as on a full disk (EFBIG, not a signal)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))


def test_a_write_that_fails_half_way_leaves_nothing_half_written(tmp_path):
    """In forked children (tests/_t3_fork.py), which the limit applies to alone."""
    out = tmp_path / "out"
    done = run_forked(["solve", SRC_PAPER, "--solver", "sinusoid", "--out", out, "--quiet"],
                      tmp_path, _limit_writes)
    _one_line_failure(done, "--out: cannot write", "trajectories.csv")
    assert "verified error" in done.stdout               # the solve ran; only the write failed
    assert not (out / "result.json").exists() and not (out / "trajectories.csv").exists()
    assert _temporaries(out) == []
    report = tmp_path / "report"
    done = run_forked(["compare", SRC_PAPER, "--solvers", "sinusoid", "--out", report],
                      tmp_path, _limit_writes)
    _one_line_failure(done, "--out: cannot write")
    assert not report.exists() and _temporaries(report) == []
