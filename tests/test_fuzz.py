"""The fuzz suite in CI: a few hundred seeded mutants of nhplan's own input files, each run
as `nhplan ...` would run it, and some as real processes (the 10,000-case run is
`nhplan bench-fuzz`).  Every case must end in one clear line (exit 2), a verified plan
(exit 0), a planner failure with a status (exit 1) or a verdict, within the time limit,
without writing outside --out."""

from conftest import ROOT
from workbench.cli import main
from workbench.study import fuzzing


def test_a_seeded_fuzz_run_finds_no_defect():
    corpus = fuzzing.Corpus.load(ROOT)
    # 300 s a case: the slowest valid ones (ipopt from a wild start, restarting from the
    # constrained LJI) take about 120 s on a busy 2-core machine
    outcomes = fuzzing.run(corpus, cases=240, seed=2026, jobs=2, cli_cases=8, time_limit=300,
                           main=main)
    found = fuzzing.summary(outcomes)
    assert found["cases"] == 248
    assert not found["defects"], "\n".join(f"{o.case.describe()}: {o.defect}"
                                           for o in found["defects"])
    counts = found["counts"]
    assert counts.get("clean_error", 0) > 100          # the mutants are mostly bad input,
    assert counts.get("verified", 0) > 5               # some still valid, solved and verified


def test_the_mutator_is_reproducible():
    corpus = fuzzing.Corpus.load(ROOT)
    a, b = fuzzing.make_case(corpus, 5, 17), fuzzing.make_case(corpus, 5, 17)
    assert a.files == b.files and a.argv == b.argv and a.mutations == b.mutations
    assert fuzzing.make_case(corpus, 5, 18).files != a.files


def test_the_judge_catches_each_kind_of_defect(tmp_path):
    """The harness must be able to fail: a traceback, a hang, a write outside --out, a
    multi-line error and an unverified exit 0 are each reported."""
    corpus = fuzzing.Corpus.load(ROOT)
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
