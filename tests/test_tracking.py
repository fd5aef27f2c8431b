"""Executing plans (issue 21): the sampled TV-LQR closed loop against an independent
closed-loop simulation by scipy, robustness on the paper's task, singular plans refused in
terms of (12), seeded draws, sensitivities against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from workbench import InputError, ProblemError, load_problem, solve
from workbench.cli import main
from workbench.dynamics import controls
from workbench.execution.closed_loop import Tracker, monte_carlo, statistics
from workbench.execution.lqr import parameter_sensitivity
from workbench.execution.perturbation import load_perturbation, perturbation_from_dict
from workbench.verification.verify import verify

from _scipy_oracle import segment_params, segment_rate
from conftest import ROOT

MASSES = ROOT / "problems" / "perturbations" / "masses_5pct.yaml"
WEIGHTS = dict(Q=np.eye(3), R=1e-4 * np.eye(2), Qf=1e6 * np.eye(3))


@pytest.fixture(scope="module")
def paper():
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    plan = solve(problem, "ipopt")
    assert plan.success
    return problem, plan.control, Tracker(problem, plan.control, 10.0, **WEIGHTS)


def test_the_closed_loop_equals_an_independent_scipy_simulation(paper):
    """One draw (masses, initial offset, noise, saturation, a delay) by nhplan's CVODES loop
    and by scipy's DOP853 with the same gains and the same draws: the same end state.  At
    5 Hz: a sample period is one piece of the plan (10 Hz, the other tests', is half of one)."""
    problem, control, _ = paper
    tracker = Tracker(problem, control, 5.0, **WEIGHTS)
    spec = {"seed": 4, "parameters": {"m1": {"uniform": 0.05, "relative": True}},
            "initial_state": {"normal": 1e-3}, "control_noise": {"normal": 1e-3},
            "saturation": {"dtheta1": 0.3, "dtheta2": 0.3}, "delay": 0.03}
    pert = perturbation_from_dict(spec, problem.model)
    ours = tracker.run(pert, 2, closed=True)
    draw = pert.draw(2, problem.model)
    plant = problem.model.with_parameters(draw.parameters).dynamics
    rate = segment_rate(plant, control, limit=0.3)
    x = problem.q0 + draw.initial_offset
    v_prev = np.zeros(2)
    for k, t0 in enumerate(tracker.times):
        t1 = t0 + tracker.period
        v = -tracker.K[k] @ (x - tracker.q_nominal[k]) + draw.rng.normal(0, 1e-3, 2)
        for a, b, corr in ((t0, t0 + 0.03, v_prev), (t0 + 0.03, t1, v)):
            p = segment_params(control, a, b)
            x = solve_ivp(lambda t, q, p=p, corr=corr: np.array(rate(t, q, p, corr)).ravel(),
                          (a, b), x, method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]
        v_prev = v
    # the plan is piecewise constant, so the clipped command is constant on each piece (no
    # max_step needed: the end state is the same to 1e-14 with max_step 0.01); 4.9e-8 apart
    np.testing.assert_allclose(ours.end, x, atol=1e-6)


def test_tv_lqr_holds_the_paper_plan_against_mass_errors(paper):
    """+-5 % on the masses: open loop misses the goal by up to 1.3e-2, the sampled TV-LQR
    lowers the p95 end error more than tenfold (on these 8 draws: 19.7 times, the median 32
    times, as measured; on 15: 21.5 and 70; 20 times on 100 draws, see README)."""
    problem, control, tracker = paper
    study = monte_carlo(tracker, load_perturbation(MASSES, problem.model), draws=8)
    table = study["table"]
    assert table["open"]["p95"] > 5e-3
    assert table["closed"]["p95"] * 10 < table["open"]["p95"]
    assert table["closed"]["median"] * 20 < table["open"]["median"]


def test_a_singular_plan_is_refused_in_terms_of_12():
    """The SRC's singular control (the feedback image of v = 0: theta1' = -p/Ib, theta2' = 0)
    has a Gramian (12) of rank 2 < 3: no feedback can hold the robot on it."""
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    p, Ib = problem.model.parameter_values["p"], problem.model.parameter_values["Ib"]
    singular = controls.fourier(problem.T, [-p / Ib, 0.0])
    with pytest.raises(InputError, match=r"singular control: its controllability Gramian \(12\) "
                                         r"has rank 2 < 3"):
        Tracker(problem, singular, 10.0)


def test_draws_are_seeded_and_independent_of_order(paper):
    problem, control, tracker = paper
    pert = load_perturbation(MASSES, problem.model)
    a = monte_carlo(tracker, pert, draws=3)["closed"]
    b = tracker.run(pert, 2, closed=True)
    assert a[2].end.tobytes() == b.end.tobytes()
    assert pert.draw(5, problem.model).parameters == pert.draw(5, problem.model).parameters


def test_sensitivities_match_finite_differences(paper):
    problem, control, _ = paper
    found = parameter_sensitivity(problem, control)
    for name in ("m2", "p", "l1"):
        value = problem.model.parameter_values[name]
        h = 1e-5 * max(1.0, abs(value))
        ends = []
        for sign in (1, -1):
            pb = load_problem(ROOT / "problems" / "src_paper.yaml")
            object.__setattr__(pb, "model", pb.model.with_parameters({name: value + sign * h}))
            ends.append(verify(pb, control).endpoint)
        np.testing.assert_allclose(found[name], (ends[0] - ends[1]) / (2 * h), rtol=1e-5,
                                   atol=1e-8)


def test_bad_perturbation_files_name_the_key(tmp_path):
    problem = load_problem(ROOT / "problems" / "src_paper.yaml")
    with pytest.raises(ProblemError, match=r"^perturbation.parameters.m3: unknown key; did you"):
        perturbation_from_dict({"parameters": {"m3": {"normal": 0.1}}}, problem.model)
    with pytest.raises(ProblemError, match=r"^perturbation.saturation.dtheta: unknown key"):
        perturbation_from_dict({"saturation": {"dtheta": 0.1}}, problem.model)
    for bad in ({"parameters": 5}, {"saturation": [1]}, {"initial_state": 3},
                {"control_noise": {"normal": -1}}, {"draws": 0}, {"delay": "soon"}):
        with pytest.raises(ProblemError, match=r"^perturbation\.[a-z_]+"):
            perturbation_from_dict(bad, problem.model)


def test_track_on_the_command_line(tmp_path, capsys, monkeypatch):
    from workbench.report import plots
    real = plots.save_figures                  # PNG only (SVG: tests/test_report.py), as
    monkeypatch.setattr(plots, "save_figures",  # the other report tests write them
                        lambda figs, folder, formats=("png",): real(figs, folder, ("png",)))
    out = tmp_path / "track"
    assert main(["track", str(ROOT / "problems" / "src_paper.yaml"), "--perturb", str(MASSES),
                 "--draws", "2", "--rate", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "closed loop lowers the p95 end error" in printed and "sensitivity" in printed
    assert (out / "track.json").is_file() and (out / "figures" / "funnel.png").is_file()
    import json
    table = json.loads((out / "track.json").read_text())["table"]
    page = (out / "report.html").read_text()
    for loop in ("open", "closed"):      # the page shows the numbers the study stored
        assert f"<td>{loop}</td><td>{table[loop]['median']:.3e}</td>" in page
    assert page.count("data:image/png;base64,") == 2


def test_the_receding_horizon_replans_and_reaches_the_goal_on_the_nominal_plant(paper):
    """Every 50 samples the LJI re-plans from the measured state; on the nominal plant with a
    start 1e-3 off, the closed loop ends near the goal and every re-plan is verified."""
    problem, control, _ = paper
    tracker = Tracker(problem, control, 10.0, **WEIGHTS, replan_every=50, replanner="lji")
    pert = perturbation_from_dict({"seed": 3, "initial_state": {"normal": 1e-3}}, problem.model)
    run = tracker.run(pert, 0, closed=True)
    assert tracker.replans == 3 and tracker.replan_failures == 0
    assert run.error < 1e-5 < tracker.run(pert, 0, closed=False).error


def _rerun_by_scipy(problem, run, parameters):
    """The plant (the model with the drawn parameters) under the commands nhplan's loop sent,
    integrated by scipy's DOP853: an end state independent of nhplan's integrators."""
    plant = problem.model.with_parameters(parameters).dynamics
    rates = {}
    x = np.asarray(problem.q0, float)
    for t0, t1, plan, start, v in run.commands:
        rate = rates.setdefault(id(plan), segment_rate(plant, plan))
        p = segment_params(plan, t0 - start, t1 - start)

        def f(t, q, rate=rate, p=p, start=start, v=v):
            return np.array(rate(t - start, q, p, v)).ravel()
        x = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]
    return x


def test_the_estimate_recovers_the_drawn_masses(paper):
    """Noise-free measurements: the least-squares estimate from the one-sample predictions
    ends at the drawn masses (to 1e-3 of each mass; the draws move them by up to 5 %)."""
    problem, control, _ = paper
    tracker = Tracker(problem, control, 10.0, **WEIGHTS, estimate=("M", "m1", "m2"))
    pert = load_perturbation(MASSES, problem.model)
    run = tracker.run(pert, 0, closed=True)
    drawn = pert.draw(0, problem.model).parameters
    for name, value in drawn.items():
        assert abs(run.estimated[name] - value) < 1e-3 * value
        assert abs(problem.model.parameter_values[name] - value) > 1e-3 * value or name == "M"


def test_estimating_the_masses_and_replanning_lowers_the_p95_end_error_100_times(paper):
    """The issue's figure on the paper's task: +-5 % on the masses, the closed loop estimating
    them and re-planning on the estimated model (certainty equivalence, the LJI, once at
    half time) lowers the p95 end error of 3 draws more than 100 times (on 100 draws, by
    ``nhplan track ... --db``, see the README); a closed-loop run re-simulated by scipy
    under the commands sent ends where nhplan's loop says."""
    problem, control, _ = paper
    tracker = Tracker(problem, control, 10.0, **WEIGHTS, estimate=("M", "m1", "m2"),
                      replan_every=100, replanner="lji")
    pert = load_perturbation(MASSES, problem.model)
    draws = range(3)
    runs = {"open": [tracker.run(pert, k, closed=False) for k in draws],
            "closed": [tracker.run(pert, k, closed=True, record=True) for k in draws]}
    table = statistics(runs, problem.tolerance, control.energy())
    assert table["closed"]["p95"] * 100 < table["open"]["p95"]
    assert tracker.replans == 3 and tracker.replan_failures == 0
    run = runs["closed"][2]
    end = _rerun_by_scipy(problem, run, pert.draw(2, problem.model).parameters)
    np.testing.assert_allclose(run.end, end, atol=1e-6)   # CVODES at 1e-10 per piece
    assert np.linalg.norm(end - problem.qd) < 1e-5


def test_estimate_names_are_checked(paper, capsys):
    problem, control, _ = paper
    with pytest.raises(InputError, match=r"^--estimate: m3 is not a parameter of"):
        Tracker(problem, control, 10.0, estimate=("m3",))
    assert main(["track", str(ROOT / "problems" / "src_paper.yaml"), "--plan", "absent.json",
                 "--estimate", "q1,m1"]) == 2
    assert "--estimate: q1: not parameters of src_manipulator" in capsys.readouterr().err
