"""Constraints declared once in the problem, honoured by the planners, checked by the
independent re-simulation, drawn in the figures."""

import json

import numpy as np
import pytest
import yaml

from workbench import Status, load_problem, problem_from_dict, solve
from workbench.verification.verify import verify
from workbench.inputs.errors import ProblemError
from workbench.planners import PLANNERS, Planner, PlanOutcome, register
from workbench.report import plots
from workbench.results import result_dict

import shared_plans
from conftest import ROOT, SRC_PAPER

CONSTRAINED = ROOT / "problems" / "src_constrained.yaml"
SMALL_IPOPT = {"N": 40}           # the file's N = 100 is a benchmark (nhplan bench)
SMALL_PORTFOLIO = {"starts": 0}   # every member from the initial control, no random start


@pytest.fixture(scope="module")
def constrained():
    return load_problem(CONSTRAINED)


@pytest.fixture(scope="module")
def ipopt_plan(constrained):
    return solve(constrained, solver="ipopt", settings=SMALL_IPOPT)


@pytest.fixture(scope="module")
def paper_plan(src_paper):
    """The paper task's plan by a planner (the portfolio on SMALL_PORTFOLIO), solved once
    for every test of this file that reads it."""
    plans = {}

    def plan(name, settings=None):
        key = (name, repr(settings))
        if key not in plans:
            plans[key] = shared_plans.paper_plan(name) if settings is None else \
                solve(src_paper, solver=name, settings=settings)
        return plans[key]
    return plan


def _with_constraints(constraints, path=SRC_PAPER):
    data = yaml.safe_load(path.read_text())
    data["constraints"] = constraints
    return problem_from_dict(data, base_dir=path.parent)


def test_every_unconstrained_plan_violates_the_constrained_file(src_paper, constrained,
                                                                 paper_plan):
    """So that the constrained problem is not satisfied by accident: each of today's
    unconstrained plans breaks the joint limit and crosses the keep-out circle (the
    portfolio's from its members' initial controls, not from its default four random
    starts each; the plans of the other planners shared with the other test modules)."""
    applied = [name for name in sorted(PLANNERS) if not PLANNERS[name].refuses(src_paper)]
    assert {"ipopt", "lji", "lji_energy", "sinusoid", "best"} <= set(applied)
    for name in applied:
        r = paper_plan(name, SMALL_PORTFOLIO if name == "best" else None)
        assert r.success, name
        found = {m["constraint"]: m["margin"] for m in verify(constrained, r.control).margins}
        assert found["theta1 <= 1.6"] < -0.1 and found["keep_out"] < 0, (name, found)


def test_ipopt_meets_every_constraint_in_the_re_simulation(constrained, ipopt_plan, paper_plan):
    r = ipopt_plan
    assert r.success, r.message
    tol = constrained.constraints.tolerance
    assert all(m["margin"] >= -tol for m in r.verification.margins)
    assert {m["constraint"] for m in r.verification.margins} == set(constrained.constraints.names())
    assert r.energy > paper_plan("ipopt", SMALL_IPOPT).energy    # constraints cost energy
    saved = json.loads(json.dumps(result_dict(r)))
    assert saved["metrics"]["constraint_margins"] == r.verification.margins


def test_an_infeasible_constraint_gives_a_status_and_no_plan():
    """|u| <= 1e-3 cannot turn theta2 by 3 pi/8 in T = 20 (it needs |u| >= 0.059)."""
    pb = _with_constraints({"controls": {"dtheta1": [-1e-3, 1e-3], "dtheta2": [-1e-3, 1e-3]}})
    r = solve(pb, solver="ipopt", settings={**pb.settings["ipopt"], "retry_from": []})
    assert not r.success and r.status is Status.INFEASIBLE
    assert "loosen the bounds" in r.message


def test_the_re_simulation_rejects_a_plan_that_violates_a_constraint():
    @register("ignores_constraints")
    class IgnoresConstraints(Planner):
        """Hands back the problem's initial control, whatever it violates."""

        def plan(self):
            return PlanOutcome(Status.SOLVED, "initial control", self.problem.initial_control)

    try:
        data = {"model": "unicycle", "horizon": 10, "start": [0, 0, 0], "goal": [2, 0, 0],
                "constraints": {"path": [{"name": "post",
                                          "circle": {"center": [1, 0], "radius": 0.2}}]}}
        pb = problem_from_dict(data)          # the straight-line u0 drives through the post
        r = solve(pb, solver="ignores_constraints")
        assert r.endpoint_error < 1e-8                          # it does reach the goal ...
        assert r.status is Status.NOT_VERIFIED and not r.success   # ... but crosses the post
        assert "post by" in r.message and "at t =" in r.message
    finally:
        PLANNERS.pop("ignores_constraints")


def test_the_old_ipopt_bounds_point_to_the_constraints_section(src_paper):
    with pytest.raises(ProblemError, match="moved to the problem file's 'constraints.states'"):
        solve(src_paper, solver="ipopt", settings={"state_bounds": {"phi": [-1, 1]}})


@pytest.mark.parametrize("constraints, message", [
    ({"states": {"theta3": [0, 1]}}, "constraints.states.theta3: unknown state"),
    ({"states": {"theta1": [1, 0]}}, "lower bound 1 is above the upper bound 0"),
    ({"controls": {"dtheta1": [0]}}, "constraints.controls.dtheta1: expected 2 numbers"),
    ({"path": [{"formula": "x_f^2 - 1"}]}, "unknown name 'x_f'"),
    ({"path": [{"formula": "2*p"}]}, "does not depend on the state"),
    ({"path": [{"circle": {"center": [0, 0]}}]}, "circle.radius: missing"),
    ({"path": [{"circle": {"center": [0, 0], "radius": 1}, "formula": "1"}]}, "exactly one"),
    ({"path": [{"name": "a", "formula": "x_e"}, {"name": "a", "formula": "y_e"}]}, "share a name"),
    ({"limits": {}}, "constraints.limits: unknown key"),
])
def test_bad_constraints_get_one_clear_line(constraints, message):
    with pytest.raises(ProblemError) as info:
        _with_constraints(constraints)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_sinusoid_refuses_naming_the_constraint(constrained):
    r = solve(constrained, solver="sinusoid")
    assert r.status is Status.INFEASIBLE and r.control is None
    assert "violates theta1 <= 1.6" in r.message


def test_the_sinusoid_picks_a_sinusoid_that_meets_the_constraint(paper_plan):
    """The least-energy sinusoid of the paper's task reaches theta2 = 1.641; with theta2 <=
    1.6 the planner must choose another amplitude or harmonic."""
    free = paper_plan("sinusoid")
    assert free.verification.q[:, 2].max() > 1.6
    r = solve(_with_constraints({"states": {"theta2": [0, 1.6]}}), solver="sinusoid")
    assert r.success, r.message
    assert r.verification.q[:, 2].max() <= 1.6 + 1e-6 and r.energy > free.energy


def test_a_path_length_budget(paper_plan):
    free = paper_plan("ipopt")
    budget = 0.9 * free.verification.path_length
    r = solve(_with_constraints({"path_length": budget}), solver="ipopt")
    assert r.success, r.message
    assert r.verification.path_length <= budget * (1 + 1e-6)


SMALL_CONSTRAINED = {"states": {"theta1": [-0.5, 2.0]},
                     "controls": {"dtheta1": [-0.6, 0.6], "dtheta2": [-0.6, 0.6]},
                     "path": [{"name": "keep_out", "circle": {"center": [0.4, 1.0],
                                                              "radius": 0.15}}],
                     "tolerance": 1e-6}
"""src_constrained's constraint kinds (a joint limit, actuator limits, the keep-out circle)
at bounds the LJI meets on N = 20 in seconds (from a seeded random start; on N = 40 it
meets them from its initial control at 3x the cost); the full src_constrained run (nine
starts, N = 100) is a benchmark (``nhplan bench``)."""


def test_the_lji_plans_the_constrained_task(paper_plan):
    """The constrained homotopy: verified by the dense re-simulation, every margin >= 0 (the
    driver would say not_verified otherwise; checked here once more), on a task whose
    constraints every unconstrained LJI plan breaks (the joint limit, an actuator limit and
    the keep-out circle), with a margin raised where the check points missed a violation."""
    data = yaml.safe_load(CONSTRAINED.read_text())
    data["constraints"] = SMALL_CONSTRAINED
    data["planner_settings"]["lji"]["N"] = 20
    constrained = problem_from_dict(data, base_dir=CONSTRAINED.parent)
    free = {m["constraint"]: m["margin"]
            for m in verify(constrained, paper_plan("lji").control).margins}
    assert free["theta1 <= 2"] < -0.1 and free["dtheta1 >= -0.6"] < 0 and free["keep_out"] < 0
    r = solve(constrained, solver="lji")
    assert r.success, r.message
    assert r.endpoint_error <= constrained.tolerance
    assert min(m["margin"] for m in r.verification.margins) >= 0
    assert r.extra["start"] >= 0 and r.extra["margin"] >= 1e-4


def _src_constrained(**keys):
    """src_constrained.yaml with some of its top-level keys replaced."""
    data = yaml.safe_load(CONSTRAINED.read_text())
    data.update(keys)
    return problem_from_dict(data, base_dir=CONSTRAINED.parent)


def test_the_lji_screens_its_starts_on_a_coarse_grid(constrained, tmp_path):
    """src_constrained's own constraints on N = 64: the starts are screened in order on
    N / 4 = 16, the fine grid continues from the screened plans in the order of
    :meth:`LJIPlanner._screened`, and the plan verifies (the dense re-simulation: the goal
    within the tolerance, every margin >= 0).  The coarse steps count in the iterations.
    A warm start from the plan is not screened: it is the plan, with no step.
    (Without screening, ``screen: 1``, and ``step_length: halving`` the nine raw starts on
    N = 64 all stall: 151 steps, 30 s, a benchmark, not run here.)"""
    r = solve(constrained, solver="lji", settings={"N": 64, "verbose": False})
    assert r.success, r.message
    assert r.endpoint_error <= constrained.tolerance
    assert min(m["margin"] for m in r.verification.margins) >= 0
    screened, attempts = r.extra["screened"], r.extra["starts"]
    assert [s["start"] for s in screened] == list(range(len(screened)))
    assert {s["N"] for s in screened} == {16}
    # the fine grid's attempts: the coarse plans that reached the goal, as they come; once
    # every start is screened, the nearest other coarse plan, then the starts, nearest first
    reached = [(s["start"], "coarse plan") for s in screened if s["status"] == "converged"]
    ranked = sorted(screened, key=lambda s: (0.0 if s["status"] == "converged"
                                             else s["shortfall"], s["start"]))
    others = [(s["start"], "coarse plan") for s in ranked if s["status"] != "converged"]
    expected = reached + others[:1] + [(s["start"], "start") for s in ranked]
    assert [(a["start"], a["from"]) for a in attempts] == expected[:len(attempts)]
    if len(screened) < 9:                     # the screening stopped at a plan that verified
        assert attempts[-1]["start"] == screened[-1]["start"]
    assert r.extra["start"] == attempts[-1]["start"] and attempts[-1]["status"] == "converged"
    assert r.iterations == sum(s["iterations"] for s in screened) + \
        sum(a["iterations"] for a in attempts)
    assert "continued from its plan on N = 16" in r.message
    # a warm start from that plan meets the goal on N = 64 already: no screening, no step
    r.save(tmp_path / "plan")
    warm = solve(_src_constrained(initial_control={"result": str(tmp_path / "plan" /
                                                                 "result.json")}),
                 solver="lji", settings={"N": 64, "verbose": False})
    assert warm.success and warm.iterations == 0 and warm.extra["screened"] == []
    assert "skipped" in warm.extra["starts"][0]["screen"]
    times = np.linspace(0, constrained.T, 201)
    np.testing.assert_allclose(warm.control(times), r.control(times), rtol=0, atol=1e-12)


def test_the_fine_grid_meets_the_screened_plans_in_their_order(monkeypatch):
    """The order of :meth:`LJIPlanner._screened` with the homotopy replaced by a script
    (each start a constant control k/1000 that the script recognises; on the coarse grid
    start 2 reaches the goal and the others stop at the shortfalls below, moving the
    control by 1 to mark a coarse plan; on the fine grid every attempt stalls): start 2's
    coarse plan at once, then, once all are screened, the nearest other coarse plan, then
    the starts themselves nearest first; the fine grid gets the control each entry says,
    and lji_energy's descent runs on the fine grid only."""
    from workbench.dynamics import controls
    from workbench.planners.lji.planner import LJIPlanner

    shortfall = {0: 0.5, 1: 0.2, 2: 0.0, 3: 0.9, 4: 0.3}
    seen, descents = [], set()

    def script(self, U, history, used, log, margin, energy=True, stepper=None):
        k = int(round(1000 * (U.mean() % 1)))
        coarse = self.cs.N < 64
        descents.add((coarse, energy))
        if not coarse:
            seen.append((k, "coarse plan" if U.mean() > 0.5 else "start"))
        status = Status.CONVERGED if coarse and k == 2 else Status.STALLED
        error = shortfall[k] if coarse else 1.0 + k
        history.append({"iteration": used + 3, "N": self.cs.N, "error": error,
                        "violation": 0.0})
        return status, "scripted", U + 1.0 if coarse else U, used + 3, error

    def constant_starts(self, count, seed):
        return [controls.fourier(self.problem.T, np.full(self.problem.model.m, k / 1000))
                for k in range(1, count + 1)]

    monkeypatch.setattr(LJIPlanner, "_constrained", script)
    monkeypatch.setattr(LJIPlanner, "_random_starts", constant_starts)
    r = solve(_src_constrained(initial_control={"constant": [0.0, 0.0]}), solver="lji_energy",
              settings={"N": 64, "starts": 4, "verbose": False})
    order = [(2, "coarse plan"), (1, "coarse plan"), (2, "start"), (1, "start"),
             (4, "start"), (0, "start"), (3, "start")]
    assert seen == order
    assert descents == {(True, False), (False, True)}   # no energy descent on the screening
    assert [(a["start"], a["from"]) for a in r.extra["starts"]] == order
    assert [s["start"] for s in r.extra["screened"]] == [0, 1, 2, 3, 4]
    assert r.iterations == 3 * (5 + len(order)) and not r.success
    assert "no start of 5 reached the goal" in r.message and "(7 attempts)" in r.message


def test_without_screening_the_fine_grid_runs_the_raw_starts():
    """``screen: 1`` (and a grid too coarse to screen on, N / screen < 16) is the search
    over the raw starts: the same plan bit for bit, no screening listed."""
    problem = _src_constrained(constraints=SMALL_CONSTRAINED)
    runs = [solve(problem, solver="lji", settings={"N": 32, "screen": screen,
                                                   "verbose": False}) for screen in (1, 4)]
    for r in runs:
        assert r.success and r.extra["screened"] == [] and "screen" not in r.extra["starts"][0]
    assert np.array_equal(runs[0].control(np.linspace(0, 20, 101)),
                          runs[1].control(np.linspace(0, 20, 101)))


def test_a_descent_the_homotopy_cannot_undo_keeps_the_feasible_plan(monkeypatch):
    """lji_energy under constraints: where the feasibility steps cannot bring the energy
    descent's control back to the goal within the constraints, the feasible plan the
    descent started from is the answer (verified), and the message says why.  The descent
    is replaced by one that returns a control of NaN; the plan is then the constrained
    homotopy's, the same as the lji's bit for bit."""
    from workbench.planners.lji.planner import LJIPlanner

    def nowhere(self, stepper, U, x, Z, used, history, log):
        return np.full_like(U, np.nan), used, "replaced by the test"

    problem = _src_constrained(constraints=SMALL_CONSTRAINED)
    settings = {"N": 20, "degree": 2, "max_iter": 40, "verbose": False}
    plain = solve(problem, solver="lji", settings=settings)
    monkeypatch.setattr(LJIPlanner, "_constrained_energy", nowhere)
    kept = solve(problem, solver="lji_energy", settings=settings)
    assert plain.success and kept.success, kept.message
    assert min(m["margin"] for m in kept.verification.margins) >= 0
    assert "): kept the feasible plan it started from" in kept.message
    times = np.linspace(0, problem.T, 201)
    assert np.array_equal(kept.control(times), plain.control(times))


def test_lji_energy_holds_the_saturated_bounds_and_ends_where_whole_programmes_do(
        constrained, monkeypatch):
    """lji_energy on src_constrained (N = 64), whose minimum-energy plan saturates the
    actuator limits over much of the horizon: the descent's programmes are solved first
    with the bounds the last one ended on held (programmes in the free unknowns only), and
    the descent ends where the same descent of whole programmes does (the same energy to
    1e-7, the plan to 1e-3 of the control, within two steps: rounding can move the last
    step across stationarity_tol), verified (the dense re-simulation)."""
    from workbench.planners.lji.constrained_step import ConstrainedStep
    sizes, solver = [], ConstrainedStep._solver

    def spy(self, name, rows, free=None):
        sizes.append(free)
        return solver(self, name, rows, free)

    monkeypatch.setattr(ConstrainedStep, "_solver", spy)
    settings = {"N": 64, "verbose": False}
    held = solve(constrained, solver="lji_energy", settings=settings)
    assert any(free is not None for free in sizes)            # held programmes were solved
    whole_only = ConstrainedStep._solve_bounded
    monkeypatch.setattr(ConstrainedStep, "_solve_bounded",
                        lambda self, *args, hold: whole_only(self, *args, hold=False))
    whole = solve(constrained, solver="lji_energy", settings=settings)
    for r in (held, whole):
        assert r.success, r.message
        assert "a first-order point of minimum energy" in r.extra["energy_descent"]
        assert min(m["margin"] for m in r.verification.margins) >= 0
    assert abs(held.iterations - whole.iterations) <= 2
    assert abs(held.energy - whole.energy) <= 1e-7 * whole.energy
    times = np.linspace(0, constrained.T, 401)
    a, b = held.control(times), whole.control(times)
    assert np.abs(a - b).max() <= 1e-3 * np.abs(b).max()


def test_refine_false_keeps_the_constrained_lji_on_its_grid(monkeypatch):
    """``refine: false`` under constraints: where the plan meets the collocated goal but
    the re-simulation misses it, the constrained LJI does not continue on a finer grid (as
    without constraints) and says so (status not_verified, naming the setting); with the
    default the same search verifies on finer grids."""
    from workbench.planners.lji.planner import LJIPlanner
    grids, grid = [], LJIPlanner._grid

    def spy(self, N):
        grids.append(N)
        return grid(self, N)

    monkeypatch.setattr(LJIPlanner, "_grid", spy)
    problem = _src_constrained(constraints=SMALL_CONSTRAINED)
    settings = {"N": 20, "degree": 2, "max_iter": 40, "verbose": False}
    kept = solve(problem, solver="lji", settings={**settings, "refine": False})
    assert kept.status is Status.NOT_VERIFIED and not kept.success
    assert "refine is off" in kept.message
    assert kept.endpoint_error > problem.tolerance
    assert set(grids) == {20}
    grids.clear()
    refined = solve(problem, solver="lji", settings=settings)
    assert refined.success and refined.endpoint_error <= problem.tolerance
    assert max(grids) > 20


def test_the_lji_refuses_a_path_length_budget(src_paper):
    r = solve(_with_constraints({"path_length": 3.0}), solver="lji")
    assert r.status is Status.NOT_APPLICABLE and "path-length budget" in r.message


def test_the_lji_on_infeasible_bounds_gives_a_failure_not_a_plan():
    """Bounds the joints cannot reach the goal within are refused before planning; bounds
    that allow the joints but not the base rotation end in the LJI's search over starts."""
    problem = _with_constraints({"controls": {"dtheta1": [-1e-3, 1e-3], "dtheta2": [-1e-3, 1e-3]}})
    r = solve(problem, solver="lji", settings={"starts": 2, "max_iter": 10, "verbose": False})
    assert r.status is Status.INFEASIBLE and r.status.remedy and r.control is None
    assert "out of reach" in r.message and "theta1" in r.message
    problem = _with_constraints({"controls": {"dtheta1": [-0.03, 0.03], "dtheta2": [-0.06, 0.06]}})
    r = solve(problem, solver="lji", settings={"starts": 2, "max_iter": 10, "verbose": False,
                                               "N": 40})
    assert not r.success and r.status.remedy
    assert "no start of 3" in r.message


def test_bounds_and_zones_are_drawn(ipopt_plan):
    from matplotlib.patches import Circle
    figs = plots.figures([ipopt_plan])
    bound_lines = [l for ax in figs["states"].axes for l in ax.lines if l.get_label() == "bound"]
    assert len(bound_lines) == 1                        # theta1's panel, labelled once
    levels = sorted({float(l.get_ydata()[0]) for ax in figs["controls"].axes for l in ax.lines
                     if l.get_linestyle() == "--" and l.get_color() == "0.35"})
    assert levels == [-0.25, 0.25]
    circles = [p for p in figs["path"].axes[0].patches if isinstance(p, Circle)]
    assert len(circles) == 1 and circles[0].radius == pytest.approx(0.15)
    assert circles[0].center == pytest.approx((0.4, 1.0))


def test_a_goal_or_start_inside_a_constraint_is_infeasible_before_any_work():
    """No motion can end in a keep-out zone or start outside a bound: the driver says so
    at once (status infeasible, the constraint named), for every planner."""
    inside = _with_constraints({"path": [{"name": "post", "circle": {"center": [0.3, 0.85],
                                                                      "radius": 0.2}}]})
    out = inside.model.output_function(q=inside.qd)
    tip = np.array([float(out["x_e"]), float(out["y_e"])])
    assert np.linalg.norm(tip - [0.3, 0.85]) < 0.2 - 0.1        # the goal's tip is inside
    for name in ("ipopt", "lji", "sinusoid"):
        r = solve(inside, name)
        assert r.status.value == "infeasible" and r.control is None
        assert r.message.startswith("the goal violates post by ")
    outside = _with_constraints({"states": {"phi": [0.1, 1.0]}})
    r = solve(outside, "ipopt")
    assert r.status.value == "infeasible" and "the start violates phi >= 0.1 by 0.1" in r.message
