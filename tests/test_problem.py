"""Every key of a problem file is validated, with one line naming the key path."""

import numpy as np
import pytest

from workbench import load_problem, problem_from_dict
from workbench.inputs.errors import ProblemError

BASE = """
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
initial_control: {constant: [0.02, 0.05]}
solver: {name: ipopt, settings: {N: 50}}
"""


def test_the_paper_problem_is_read(src_paper):
    assert src_paper.T == 20.0
    np.testing.assert_allclose(src_paper.q0, [0, 0, np.pi / 8], rtol=1e-15)
    np.testing.assert_allclose(src_paper.qd, [-np.pi / 10, np.pi / 6, np.pi / 2], rtol=1e-15)
    assert src_paper.model.parameter_values["p"] == 0.02
    np.testing.assert_allclose(src_paper.initial_control(3.0),
                               [np.pi / 120, (np.pi / 2 - np.pi / 8) / 20], rtol=1e-15)
    assert src_paper.settings["ipopt"]["N"] == 100     # read from configs/ipopt.yaml
    assert src_paper.settings["lji"]["inverse"] == "slji"    # planner_settings.lji


@pytest.mark.parametrize("old, new, message", [
    ("horizon: 20", "horizon: -1", "horizon: expected a positive number, got -1"),
    ("horizon: 20", "horizon: 0", "horizon: expected a positive number"),
    ("horizon: 20", "horizon: .inf", "horizon: expected a finite number"),
    ("horizon: 20", "horizont: 20", "horizont: unknown key; did you mean 'horizon'?"),
    ("start: [0, 0, pi/8]", "start: [0, 0]", "start: expected 3 numbers (phi, theta1, theta2), got 2"),
    ("goal: [-pi/10, pi/6, pi/2]", "goal: [-pi/10, pi/6, tau]", "goal[2]: unknown name 'tau'"),
    ("goal: [-pi/10, pi/6, pi/2]", "goal: [-pi/10, pi/6, .nan]", "goal[2]: expected a finite number"),
    ("{N: 50}", "{N: -3}", "solver.settings.N: expected a whole number from 1 to 20000"),
    ("{N: 50}", "{n: 50}", "solver.settings.n: unknown key; did you mean 'N'?"),
    ("{N: 50}", "{integrator: rk5}", "solver.settings.integrator: expected one of rk4, cvodes, "
                                      "got 'rk5'; did you mean 'rk4'?"),
    ("name: ipopt", "name: ipop", "solver.settings: unknown planner 'ipop'"),
    ("name: src_manipulator", "name: src_manipulater", "did you mean 'src_manipulator'?"),
    ("{p: 0.02}", "{pp: 0.02}", "model.parameters.pp: unknown key; did you mean 'p'?"),
    ("[0.02, 0.05]", "[0.02]", "initial_control.constant: expected 2 numbers (one per control)"),
    ("{constant: [0.02, 0.05]}", "{constant: [0.02, 0.05], result: x.json}", "exactly one"),
    ("{constant: [0.02, 0.05]}", "{result: missing.json}", "initial_control.result: cannot read"),
])
def test_bad_input_names_the_key(write_problem, old, new, message):
    text = BASE.replace(old, new)
    assert text != BASE
    with pytest.raises(ProblemError) as info:
        load_problem(write_problem(text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_unreadable_and_invalid_files(tmp_path, write_problem):
    with pytest.raises(ProblemError, match="cannot read"):
        load_problem(tmp_path / "nope.yaml")
    with pytest.raises(ProblemError, match="not valid YAML"):
        load_problem(write_problem("model: [unclosed"))
    with pytest.raises(ProblemError, match="empty"):
        load_problem(write_problem(""))
    with pytest.raises(ProblemError, match="horizon: missing"):
        problem_from_dict({"model": "src_manipulator", "start": [0, 0, 0], "goal": [0, 0, 0]})


def test_yaml_tags_cannot_run_code(write_problem):
    text = BASE.replace("horizon: 20", "horizon: !!python/object/apply:os.system ['true']")
    with pytest.raises(ProblemError, match="not valid YAML"):
        load_problem(write_problem(text))


def test_fourier_initial_control(write_problem):
    text = BASE.replace("{constant: [0.02, 0.05]}",
                        "{fourier: {constant: [0.01, 0], cosines: [[0.1], [0]], sines: [[0], [pi]]}}")
    pb = load_problem(write_problem(text))
    t = 3.0
    w = 2 * np.pi / 20
    np.testing.assert_allclose(pb.initial_control(t),
                               [0.01 + 0.1 * np.cos(w * t), np.pi * np.sin(w * t)], rtol=1e-14)


def test_planner_settings_are_validated(write_problem):
    with pytest.raises(ProblemError, match="planner_settings.ljj: unknown planner 'ljj'"):
        load_problem(write_problem(BASE + "planner_settings: {ljj: {N: 10}}\n"))
    with pytest.raises(ProblemError, match="planner_settings.lji.step: expected a positive number"):
        load_problem(write_problem(BASE + "planner_settings: {lji: {step: -1}}\n"))
    with pytest.raises(ProblemError, match="planner_settings.ipopt: the settings of ipopt"):
        load_problem(write_problem(BASE + "planner_settings: {ipopt: {N: 20}}\n"))
    pb = load_problem(write_problem(BASE + "planner_settings: {lji: {N: 20}}\n"))
    assert pb.settings == {"ipopt": {"N": 50}, "lji": {"N": 20}}
