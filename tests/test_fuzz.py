"""The fuzz suite in CI: a few hundred seeded mutants of nhplan's own input files (problems,
settings, model files, equivalences, result files, run databases, URDF, sweep files) and
hostile command lines, each run as `nhplan ...` would run it, and some as real processes
(the 10,000-case run is `nhplan bench-fuzz`; here 104 of them).  Every case must end in one clear line
(exit 2), a verified plan (exit 0), a planner failure with a status (exit 1) or a verdict,
within the time limit, without writing outside --out, and a sweep refused leaves its run
database as it was."""

import sqlite3
from dataclasses import replace

import pytest

from conftest import ROOT
from workbench.cli import main
from workbench.study import fuzzing

NEW_KINDS = {"database": 4, "urdf": 2, "sweep": 1, "cli": 2}


@pytest.fixture(scope="module")
def corpus():
    """The corpus without the spatial problems, loaded once for the module (a load plans
    the paper's task for its result file and writes a run database: 0.7 s); the tests only
    read it (a case copies the files it changes)."""
    return fuzzing.Corpus.load(ROOT, skip=("spatial",))


def test_a_seeded_fuzz_run_finds_no_defect(corpus):
    """60 in-process cases and 2 processes (the other test runs 2 more), every kind of case
    among them (this test ran 240 and 8 before, then 60 and 4; long runs are ``nhplan
    bench-fuzz``, over the spatial and hard problems too: their valid mutants take seconds
    to minutes to plan, a third of this run's time with the hard ones in it)."""
    hard = ROOT / "problems" / "hard"                   # Corpus.load(skip=("spatial", "hard"))
    corpus = replace(corpus, problems=[p for p in corpus.problems if hard not in p.parents])
    # 300 s a case: the slowest valid ones (ipopt from a wild start, restarting from the
    # constrained LJI) take about 120 s on a busy 2-core machine
    outcomes = fuzzing.run(corpus, cases=60, seed=2026, jobs=2, cli_cases=2, time_limit=300,
                           main=main)
    found = fuzzing.summary(outcomes)
    assert found["cases"] == 62
    assert not found["defects"], "\n".join(f"{o.case.describe()}: {o.defect}"
                                           for o in found["defects"])
    assert {o.case.kind for o in outcomes} == set(fuzzing.KINDS)
    counts = found["counts"]
    assert counts.get("clean_error", 0) > 40           # the mutants are mostly bad input,
    assert counts.get("verified", 0) >= 3              # some still valid, solved and verified


def test_the_mutator_is_reproducible(corpus):
    a, b = fuzzing.make_case(corpus, 5, 17), fuzzing.make_case(corpus, 5, 17)
    assert a.files == b.files and a.argv == b.argv and a.mutations == b.mutations
    assert fuzzing.make_case(corpus, 5, 18).files != a.files


def test_the_judge_catches_each_kind_of_defect(corpus, tmp_path):
    """The harness must be able to fail: a traceback, a hang, a write outside --out, a
    multi-line error and an unverified exit 0 are each reported."""
    case = fuzzing.make_case(corpus, 0, 0)
    judge = lambda rc, err="", folder=tmp_path, before=None: fuzzing._judge(  # noqa: E731
        case, rc, "", err, 1.0, folder, fuzzing._snapshot(folder) if before is None else before)
    assert judge("exception RuntimeError: x").is_defect
    assert judge("timeout").is_defect
    assert judge(2, "nhplan: error: a\nsecond line").is_defect
    assert judge(2, "nhplan: error: \x1b[31m").is_defect
    assert not judge(2, "nhplan: error: horizon: expected a positive number").is_defect
    assert judge(0).is_defect                            # exit 0 but no result.json
    (tmp_path / "stray.txt").write_text("x")
    assert "wrote outside --out" in judge(2, "nhplan: error: x", before={}).defect


def test_run_databases_urdf_sweep_files_and_arguments_find_no_defect(corpus):
    """Issue 26: run databases of every shape (another schema, triggers, zeroed and truncated
    pages, flipped bytes, control JSON that is NULL, a blob, invalid, 10,000 deep or NaN,
    ids like #², # 1, #, #10^30) as warm starts, for sweep-report and appended to by sweep;
    URDF that is no tree or has NaN, 4-component or huge numbers, or 1100 links; sweep files;
    --db, --out, --scheduler, --workers, --control and names that cannot work.  40 cases
    and 2 processes (100 and 2 before), every kind and every use of a database among them."""
    outcomes = fuzzing.run(corpus, cases=40, seed=2626, jobs=2, cli_cases=2, time_limit=300,
                           main=main, kinds=NEW_KINDS)
    found = fuzzing.summary(outcomes)
    assert not found["defects"], "\n".join(f"{o.case.describe()}: {o.defect}"
                                           for o in found["defects"])
    kinds = {o.case.kind for o in outcomes}
    assert kinds == set(NEW_KINDS)
    uses = {o.case.argv[0] for o in outcomes if o.case.kind == "database"}
    assert {"solve", "sweep-report", "sweep"} <= uses
    assert found["counts"].get("clean_error", 0) > 24


def test_the_database_and_urdf_mutators_are_reproducible(corpus):
    for kind in ("database", "urdf", "sweep", "cli"):
        a = fuzzing.make_case(corpus, 9, 3, {kind: 1})
        b = fuzzing.make_case(corpus, 9, 3, {kind: 1})
        assert a.files == b.files and a.argv == b.argv and a.kind == kind


def test_the_judge_catches_a_refused_sweep_that_changed_its_database(corpus, tmp_path):
    case = fuzzing.make_case(corpus, 0, 1, {"sweep": 1})
    (tmp_path / "out").mkdir()
    db = tmp_path / "out" / "runs.sqlite"
    case.files["out/runs.sqlite"] = corpus.database
    db.write_bytes(corpus.database + b"x")             # changed by a sweep that was refused
    before = fuzzing._snapshot(tmp_path)
    found = fuzzing._judge(case, 2, "", "nhplan: error: x", 1.0, tmp_path, before)
    assert "changed its database" in found.defect
    db.write_bytes(corpus.database)
    conn = sqlite3.connect(db)
    conn.execute("PRAGMA foreign_keys = OFF")
    conn.execute("INSERT INTO controls VALUES (99, '{}')")      # a control without its run
    conn.commit()
    conn.close()
    found = fuzzing._judge(case, 0, "", "", 1.0, tmp_path, fuzzing._snapshot(tmp_path))
    assert "without their run" in found.defect


SCRIPT = '''
import ctypes, sys
from workbench.study import fuzzing

def main(argv):
    print("nhplan's own line")
    ctypes.CDLL(None).printf(b" ** On entry to DLASCL parameter number  4 had an illegal value\\n")
    return 0

case = fuzzing.Case(0, "test", "none", [], {}, ["models"])
running = fuzzing._Running(case, False, 60.0, main)
while not running.done():
    pass
outcome = running.finish()
print(outcome.verdict, "|", outcome.defect)
'''


def test_the_harness_counts_a_compiled_library_s_message_as_a_defect(tmp_path):
    """A case whose run prints, as OpenBLAS does for LAPACK, a line through C's printf
    (buffered in full when standard output is a file, as in a user's shell without
    PYTHONUNBUFFERED): the harness catches it at the file descriptor, flushed before the
    child ends, and judges it a defect (library noise), where Python's own lines alone
    are accepted."""
    import os
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    run = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    verdict, defect = run.stdout.strip().splitlines()[-1].split(" | ")
    assert verdict == "defect" and "library's own message" in defect, run.stdout
    quiet = SCRIPT.replace('    ctypes.CDLL(None).printf(b" ** On entry to DLASCL parameter '
                           'number  4 had an illegal value\\n")\n', "")
    assert quiet != SCRIPT
    run = subprocess.run([sys.executable, "-c", quiet], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.stdout.strip().splitlines()[-1].startswith("accepted"), run.stdout
