"""Where a model is defined: declared and derived domains, starts and goals on the singular
set, and how close (or across) a trajectory comes to it (issue 19, item 8)."""

import numpy as np
import pytest

from workbench.cli import main
from workbench.inputs.errors import ProblemError
from workbench.models import build_model, library, load_model
from workbench.problem.task import problem_from_dict

CAR = """
model: kinematic_car
horizon: 1
start: {start}
goal: {goal}
solver: {{name: ipopt}}
"""

# x' = dy / tan(theta): the constraint tan(theta) x' = y' cannot be solved where tan(theta) = 0
PFAFFIAN = """
states: [x, y, {name: theta, angle: true}]
controls: [dy, dtheta]
pfaffian:
  A: [[tan(theta), -1, 0]]
  actuated: [y, theta]
"""


def _run(tmp_path, problem: str, model: str | None = None) -> int:
    if model is not None:
        (tmp_path / "robot.yaml").write_text(model)
    path = tmp_path / "problem.yaml"
    path.write_text(problem)
    return main(["solve", str(path)])


def _quiet(capfd) -> str:
    """stdout + stderr, which must carry no CasADi NaN lines or CVODES messages."""
    out, err = capfd.readouterr()
    assert "nan" not in (out + err).lower() and "cvode" not in (out + err).lower(), out + err
    return out + err


def test_car_start_on_the_steering_pole_is_an_input_error(tmp_path, capfd):
    code = _run(tmp_path, CAR.format(start="[0, 0, 0, pi/2]", goal="[1, 1, 0.5, 0]"))
    text = _quiet(capfd)
    assert code == 2
    assert "start: the model is not defined where cos(delta) = 0" in text
    assert "move the start away from it" in text


def test_car_goal_on_the_steering_pole_names_the_goal():
    data = {"model": "kinematic_car", "horizon": 1, "start": [0, 0, 0, 0],
            "goal": [1, 1, 0.5, -np.pi / 2]}
    with pytest.raises(ProblemError, match=r"^goal: the model is not defined where "
                                           r"cos\(delta\) = 0"):
        problem_from_dict(data)


def test_pfaffian_start_where_the_constraint_is_singular(tmp_path, capfd):
    code = _run(tmp_path, "model: {file: robot.yaml}\nhorizon: 1\nstart: [0, 0, 0]\n"
                          "goal: [1, 1, 0.5]\nsolver: {name: ipopt}\n", PFAFFIAN)
    text = _quiet(capfd)
    assert code == 2
    assert "start: the model is not defined where tan(theta) = 0" in text


def test_det_A_u_is_derived_for_a_pfaffian_file(tmp_path):
    (tmp_path / "robot.yaml").write_text(PFAFFIAN)
    model = load_model(tmp_path / "robot.yaml")
    statements = [c.statement for c in model.domain]
    assert statements == ["tan(theta) != 0", "cos(theta) != 0"]   # det A_u, then tan's pole
    q = np.random.default_rng(2).uniform(-1.5, 1.5, (3, 5))
    assert np.allclose(np.array(model.domain_function(q))[0], np.tan(q[2]))


def test_a_constant_det_A_u_adds_nothing(tmp_path):
    (tmp_path / "brockett.yaml").write_text(
        "states: [x, y, z]\npfaffian: {A: [[y, -x, 1]], actuated: [x, y]}\n")
    assert load_model(tmp_path / "brockett.yaml").domain == ()
    assert build_model("unicycle").domain == ()


def test_library_domains():
    car = build_model("kinematic_car")
    assert [c.statement for c in car.domain] == ["cos(delta) != 0"]
    assert car.with_parameters({"L": 2.0}).domain == car.domain
    src = build_model("src_manipulator")
    assert len(src.domain) == 1 and src.domain[0].text.startswith("det A_u")
    assert np.array(src.domain_function(np.zeros(3))).item() > 0


def test_a_declared_domain_parses(tmp_path):
    (tmp_path / "robot.yaml").write_text(
        "states: [x, y, theta]\ncontrols: [v, w]\nparameters: {r: 2}\n"
        "affine: {G: {v: [1, 0, 0], w: [0, 1/x, 1]}}\n"
        "domain: {nonzero: [cos(theta), sin(theta)], positive: r - x}\n")
    model = load_model(tmp_path / "robot.yaml")
    assert [(c.statement, c.kind) for c in model.domain] == [
        ("cos(theta) != 0", "nonzero"), ("sin(theta) != 0", "nonzero"),
        ("r - x > 0", "positive"), ("x != 0", "nonzero")]      # the last from 1/x
    values = np.array(model.domain_function([1.0, 0.0, 0.3])).ravel()
    assert values == pytest.approx([np.cos(0.3), np.sin(0.3), 1.0, 1.0])
    data = {"model": {"file": str(tmp_path / "robot.yaml")}, "horizon": 1,
            "start": [3, 0, 0.3], "goal": [1, 1, 0.3]}
    with pytest.raises(ProblemError, match=r"^start: the model is not defined where "
                                           r"r - x <= 0 \(r - x = -1 here\)"):
        problem_from_dict(data)


@pytest.mark.parametrize("domain, message", [
    ("{nonzero: L}", "domain.nonzero: 'L' does not depend on the states"),
    ("{nonzero: [cos(delta), dx]}", "domain.nonzero[1]: uses a velocity"),
    ("{nonzero: delta - delta}", "is zero everywhere"),
    ("{positive: sin(delta)*cos(delta) - sin(2*delta)/2}", "is zero everywhere"),
    ("{nonzero: []}", "domain.nonzero: expected a formula or a non-empty list"),
    ("{nonzro: cos(delta)}", "domain.nonzro: unknown key; did you mean 'nonzero'"),
])
def test_bad_domains_name_the_key(tmp_path, domain, message):
    text = library()["kinematic_car"].read_text()
    text = text.replace("domain: {nonzero: cos(delta)}", f"domain: {domain}")
    (tmp_path / "car.yaml").write_text(text)
    with pytest.raises(ProblemError, match="domain") as info:
        load_model(tmp_path / "car.yaml")
    assert message in str(info.value)


def test_domain_margin_finds_the_closest_sample_and_the_crossing():
    from workbench.models.base import domain_margin
    car = build_model("kinematic_car")
    delta = np.array([1.4, 1.5, 1.565, 1.5])               # approaches pi/2, turns back
    q = np.column_stack([delta * 0, delta * 0, delta * 0, delta])
    near = domain_margin(car, q)
    assert near.index == 2 and near.condition == "cos(delta) != 0" and near.crossing is None
    assert near.margin == pytest.approx(np.cos(1.565) / car.domain_scale[0])
    assert 1e-3 < near.margin < 1e-2                          # close: worth a warning
    delta = np.linspace(1.4, 1.7, 31)                        # crosses pi/2 after 1.57
    q = np.column_stack([delta * 0, delta * 0, delta * 0, delta])
    across = domain_margin(car, q)
    assert across.index == 17                                 # delta = 1.57, 8e-4 from pi/2
    assert across.crossing == 18 and across.crossing_condition == "cos(delta) != 0"
    assert domain_margin(build_model("unicycle"), np.zeros((3, 3))).margin == np.inf


def test_a_plan_across_the_domain_is_not_verified(tmp_path):
    """A smooth motion through a declared singular set x = 0.5 is refused by the driver."""
    from workbench import solve
    (tmp_path / "robot.yaml").write_text(
        "states: [x, y]\ncontrols: [u1, u2]\naffine: {G: {u1: [1, 0], u2: [0, 1]}}\n"
        "domain: {nonzero: x - 0.5}\n")
    problem = problem_from_dict({"model": {"file": str(tmp_path / "robot.yaml")},
                                 "horizon": 1, "start": [0, 0], "goal": [1, 0]})
    result = solve(problem, "ipopt", {"N": 10})
    assert result.status.value == "not_verified"
    assert "leaves the model's domain: x - 0.5 != 0 fails by t = 0.5" in result.message
