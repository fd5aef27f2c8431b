"""Problem files loaded once per test process: a spatial robot's problem costs 0.3 s to load
again (its default initial control and that control's Gramian), and several tests read the
same file.  The tests only read them (a test that changes one makes a copy with
dataclasses.replace)."""

from functools import cache
from pathlib import Path


@cache
def loaded(path: Path):
    """``workbench.load_problem(path)``, once per process."""
    from workbench import load_problem
    return load_problem(path)
