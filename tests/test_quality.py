"""Plan-quality warnings fire on bad verified plans and stay quiet on good ones."""

import json


from workbench import load_problem, problem_from_dict, solve
from workbench.report import compare
from workbench.results import result_dict

from conftest import ROOT


def test_a_wandering_lji_plan_is_flagged():
    """The 0.1 behaviour, safeguards off: verified, but 281 energy units and theta2 spinning."""
    pb = problem_from_dict({
        "model": "src_manipulator", "horizon": 10, "start": [0.2, -0.5, "pi/3"],
        "goal": [0, "pi/4", "2*pi/3"], "initial_control": {"constant": [0.01, 0.01]}})
    r = solve(pb, solver="lji", settings={"N": 400, "trust": 1e9, "adaptive": False,
                                          "refine": False, "verbose": False})
    assert r.success and r.energy > 100
    assert any("theta2 turns" in w for w in r.warnings)
    assert json.loads(json.dumps(result_dict(r)))["warnings"] == r.warnings
    default = solve(pb, solver="lji", settings={"verbose": False})
    assert default.success and default.energy < 2 and default.warnings == []


def test_no_warning_on_the_paper_plans(src_paper):
    for name in ("ipopt", "lji", "lji_energy", "sinusoid"):
        assert solve(src_paper, solver=name).warnings == [], name


def test_a_plan_ten_times_dearer_than_another_is_flagged():
    pb = load_problem(ROOT / "problems" / "hard" / "base_rotation_plus_half_pi.yaml")
    entries = compare.run(pb, ["ipopt", "sinusoid"], log=lambda s: None)
    sinusoid = entries[1].result
    assert sinusoid.success
    assert any("times that of the ipopt plan" in w for w in sinusoid.warnings)
    assert not any("times that of" in w for w in entries[0].result.warnings)


def test_a_plan_along_a_singular_control_is_flagged():
    """Drift alone reaches the goal of (25): v = 0, a singular control (its Gramian has
    rank 2), is the minimum-energy plan."""
    pb = problem_from_dict({"model": "pfaff_darboux", "horizon": 5, "start": [0, 0.3, 0],
                            "goal": [5, 0.3, 0], "initial_control": {"constant": [0.1, 0.1]}})
    r = solve(pb, solver="ipopt")
    assert r.success and r.energy < 1e-12
    assert any("Gramian (12) of the plan is nearly singular" in w for w in r.warnings)
