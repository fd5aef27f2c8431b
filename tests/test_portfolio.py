"""The portfolio planner (issue 23, part): the least-energy verified plan of several planners
from seeded starts, every attempt verified by the driver, the same plan for the same input."""

import numpy as np
import pytest

from workbench import ProblemError, Status, load_problem, solve
from workbench.verification.verify import verify

from _t1_dask import local_cluster
from conftest import ROOT

# three planners, the initial control and one seeded random start each: every kind of row
SETTINGS = {"planners": ["lji", "ipopt", "sinusoid"], "starts": 1, "seed": 3}


@pytest.fixture(scope="module")
def best():
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    return problem, solve(problem, "best", SETTINGS)


def test_the_portfolio_returns_the_least_energy_verified_attempt(best):
    problem, r = best
    assert r.success and r.status is Status.SOLVED
    rows = r.extra["portfolio"]
    assert [(row["planner"], row["start"]) for row in rows] == [
        ("lji", 0), ("lji", 1), ("ipopt", 0), ("ipopt", 1), ("sinusoid", 0)]
    energies = [row["energy"] for row in rows if row["energy"] is not None]
    assert r.energy == pytest.approx(min(energies), rel=1e-12)
    chosen = r.extra["chosen"]
    alone = solve(problem, chosen["planner"]) if chosen["start"] == 0 else None
    if alone is not None:
        assert alone.energy == pytest.approx(r.energy, rel=1e-12)
    assert verify(problem, r.control).endpoint_error <= problem.tolerance
    assert r.energy <= solve(problem, "lji").energy          # never worse than a member alone


def test_the_portfolio_is_deterministic(best):
    problem, r = best
    again = solve(problem, "best", SETTINGS)
    assert np.array_equal(again.control.params, r.control.params)
    assert [row["energy"] for row in again.extra["portfolio"]] == \
        [row["energy"] for row in r.extra["portfolio"]]


def test_the_portfolio_names_unknown_members():
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    with pytest.raises(ProblemError, match=r"solver.settings.planners: 'ipopd' is not another planner"):
        solve(problem, "best", {"planners": ["ipopd"]})


def _table(result):
    return [(row["planner"], row["start"], row["status"]) for row in result.extra["portfolio"]]


def _energies(result):
    return [row["energy"] or 0.0 for row in result.extra["portfolio"]]


def test_attempts_on_a_pool_and_on_dask_give_the_plan_of_one_process(best):
    """The attempts spread over a local pool of 2 and over a Dask LocalCluster on loopback:
    the same table, in the order of the attempts, and the same chosen plan (each worker
    rebuilds the problem from its file's mapping and verifies its attempts; another
    process's BLAS may round differently, so numbers agree to 1e-9, not bit for bit)."""
    problem, r = best
    pooled = solve(problem, "best", {**SETTINGS, "workers": 2})
    with local_cluster() as address:
        on_dask = solve(problem, "best", {**SETTINGS, "scheduler": address})
    for other in (pooled, on_dask):
        assert other.success and _table(other) == _table(r)
        np.testing.assert_allclose(_energies(other), _energies(r), rtol=1e-9)
        assert other.extra["chosen"] == r.extra["chosen"]
        np.testing.assert_allclose(other.control(np.linspace(0, problem.T, 7)),
                                   r.control(np.linspace(0, problem.T, 7)), rtol=1e-8)
        assert other.energy == pytest.approx(r.energy, rel=1e-9)


def test_a_problem_changed_in_code_runs_its_attempts_here(best):
    """A worker rebuilds the problem from its file's mapping, which a goal changed in code
    does not match: the attempts then run in this process, on the changed problem."""
    from dataclasses import replace
    problem, _ = best
    moved = replace(problem, qd=problem.qd + np.array([0.05, 0.0, 0.0]))
    here = solve(moved, "best", {**SETTINGS, "workers": 2})
    assert here.success
    assert np.linalg.norm(verify(moved, here.control).endpoint - moved.qd) <= moved.tolerance


def test_a_sinusoid_plan_seeds_the_iterative_planners(best):
    problem, _ = best
    r = solve(problem, "best", {"planners": ["ipopt"], "starts": 0, "seeded_by": ["sinusoid"]})
    seeds = [row["seed"] for row in r.extra["portfolio"]]
    assert seeds == ["initial", "sinusoid"] and r.success
    energies = [row["energy"] for row in r.extra["portfolio"]]
    assert r.energy == pytest.approx(min(energies), rel=1e-12)
    with pytest.raises(ProblemError, match=r"workers: the Dask scheduler decides"):
        solve(problem, "best", {"workers": 2, "scheduler": "tcp://127.0.0.1:1"})
