"""The portfolio planner (issue 23, part): the least-energy verified plan of several planners
from seeded starts, every attempt verified by the driver, the same plan for the same input."""

import numpy as np
import pytest

from workbench import ProblemError, Status, load_problem, solve
from workbench.verification.verify import verify

from conftest import ROOT


@pytest.fixture(scope="module")
def best():
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    return problem, solve(problem, "best", {"planners": ["lji", "ipopt", "sinusoid"],
                                            "starts": 2, "seed": 3})


def test_the_portfolio_returns_the_least_energy_verified_attempt(best):
    problem, r = best
    assert r.success and r.status is Status.SOLVED
    rows = r.extra["portfolio"]
    assert [(row["planner"], row["start"]) for row in rows] == [
        ("lji", 0), ("lji", 1), ("lji", 2), ("ipopt", 0), ("ipopt", 1), ("ipopt", 2),
        ("sinusoid", 0)]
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
    again = solve(problem, "best", {"planners": ["lji", "ipopt", "sinusoid"], "starts": 2,
                                    "seed": 3})
    assert np.array_equal(again.control.params, r.control.params)
    assert [row["energy"] for row in again.extra["portfolio"]] == \
        [row["energy"] for row in r.extra["portfolio"]]


def test_the_portfolio_names_unknown_members():
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    with pytest.raises(ProblemError, match=r"solver.settings.planners: 'ipopd' is not another planner"):
        solve(problem, "best", {"planners": ["ipopd"]})
