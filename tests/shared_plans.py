"""Plans that several test modules read: each solved once per test process, with the
problem's shipped settings.  The tests only read them (a test that changes one copies it)."""

from functools import cache

from conftest import ROOT, SRC_PAPER


@cache
def _problem(path):
    from workbench import load_problem
    return load_problem(path)


@cache
def paper_plan(planner: str):
    """``planner``'s plan of the paper's task, problems/src_paper.yaml."""
    from workbench import solve
    return solve(_problem(SRC_PAPER), solver=planner)


@cache
def unicycle_plan(planner: str):
    """``planner``'s plan of problems/library/unicycle.yaml (a sideways shift)."""
    from workbench import solve
    return solve(_problem(ROOT / "problems" / "library" / "unicycle.yaml"), solver=planner)
