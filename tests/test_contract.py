"""One contract, every registered planner: the same problems, the same promises."""

import json

import numpy as np
import pytest

from workbench import PLANNERS, Status, load_problem, problem_from_dict, solve
from workbench.results import result_dict

from conftest import ROOT

PROBLEMS = {
    "src_paper": lambda: load_problem(ROOT / "problems" / "src_paper.yaml"),
    "unicycle": lambda: load_problem(ROOT / "problems" / "library" / "unicycle.yaml"),
    "martinet": lambda: load_problem(ROOT / "problems" / "library" / "martinet.yaml"),
    # u = 0 is a singular control of (23): the LJI must refuse it, not hand back a plan
    "singular_start": lambda: problem_from_dict({
        "model": "src_reduced", "horizon": 20, "start": [0, 0, 0.4], "goal": [0.3, 0.2, 1.2],
        "initial_control": {"constant": [0, 0]}, "solver": "ipopt"}),
    # the start and goal on two sides of sin(theta2) = 0: the sinusoid's chart boundary
    "across_boundary": lambda: load_problem(ROOT / "problems" / "hard" / "across_theta2_zero.yaml"),
}

# the portfolio runs every member once, from the initial control, not from four random
# starts more (5x the time): its promises are the same; its random starts are checked in
# tests/test_portfolio.py
SETTINGS = {"best": {"starts": 0}}


@pytest.fixture(scope="module")
def problems():
    return {k: make() for k, make in PROBLEMS.items()}


@pytest.mark.parametrize("planner", sorted(PLANNERS))
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_planner_contract(planner, name, problems):
    pb = problems[name]
    r = solve(pb, solver=planner, settings=SETTINGS.get(planner))   # never raises on a failure
    assert isinstance(r.status, Status) and r.success == r.status.success
    json.dumps(result_dict(r))                              # the result file can be written
    if r.status is Status.NOT_APPLICABLE:
        assert r.control is None and r.verification is None and r.message
        return
    if r.success:
        v = r.verification
        assert r.control is not None and v is not None
        assert v.endpoint_error <= pb.tolerance             # verified, not the planner's word
        assert np.isfinite(v.energy) and v.energy == r.energy
        assert set(r.times) == {"build", "solve", "verify"}
    else:
        assert r.message and r.status.remedy
        if r.verification is not None and r.status is not Status.NOT_VERIFIED:
            assert r.verification.endpoint_error > 0


def test_the_singular_start_and_the_chart_boundary_are_failures(problems):
    assert solve(problems["singular_start"], solver="lji").status is Status.SINGULAR_CONTROL
    assert solve(problems["across_boundary"], solver="sinusoid").status is Status.CHART_BOUNDARY
    assert solve(problems["martinet"], solver="sinusoid").status is Status.NOT_APPLICABLE


def test_statuses_are_a_vocabulary_with_remedies():
    for s in Status:
        assert s.success == (s in (Status.SOLVED, Status.CONVERGED))
        assert s.success or s.remedy
        assert str(s) == s.value and f"{s}" == s.value
