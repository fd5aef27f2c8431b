"""Issue 25, the smaller frictions: model descriptions that print and read as written,
URDF tips and joint limits, sign messages, check without feedbacks, the solve header and
paths, and the README against the code."""

import re
import time
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp

from conftest import ROOT
from workbench.cli import _animate, main, parser
from workbench.inputs.errors import InputError
from workbench.models import build_model, load_model
from workbench.models.base import sign_violation
from workbench.problem.task import problem_from_dict

TWO_LINK = """
name: two_link_lagrangian
description: free-floating planar arm with two links, written as a Lagrangian
states: [{name: phi, angle: true}, {name: theta1, angle: true}, {name: theta2, angle: true}]
controls: [{name: dtheta1, unit: rad/s}, {name: dtheta2, unit: rad/s}]
parameters: {M: 60.0, Ib: 2.4, r0: 0.3, m1: 3.0, m2: 2.0, l1: 0.5, l2: 0.45, d1: 0.25,
             d2: 0.225, I1: 0.0625, I2: 0.03375, p: {value: 0.02, sign: nonzero}}
named:
  mt: {formula: M + m1 + m2, sign: positive}
  a1: phi + theta1
  a2: a1 + theta2
  w1: dphi + dtheta1
  w2: w1 + dtheta2
  v1x: -r0*sin(phi)*dphi - d1*sin(a1)*w1
  v1y: r0*cos(phi)*dphi + d1*cos(a1)*w1
  v2x: -r0*sin(phi)*dphi - l1*sin(a1)*w1 - d2*sin(a2)*w2
  v2y: r0*cos(phi)*dphi + l1*cos(a1)*w1 + d2*cos(a2)*w2
  vcx: (m1*v1x + m2*v2x)/mt
  vcy: (m1*v1y + m2*v2y)/mt
lagrangian:
  energy: (Ib*dphi^2 + I1*w1^2 + I2*w2^2)/2 + (m1*(v1x^2 + v1y^2) + m2*(v2x^2 + v2y^2))/2 - mt*(vcx^2 + vcy^2)/2
  momentum: {coordinate: phi, value: p}
  actuated: [theta1, theta2]
outputs:
  x_e: {formula: r0 + l1*cos(theta1) + l2*cos(theta1 + theta2), unit: m}
  y_e: {formula: l1*sin(theta1) + l2*sin(theta1 + theta2), unit: m}
roles: {path: [x_e, y_e], orientation: phi}
"""


def _link(name, mass=1.0, com="0.2 0 0"):
    return (f"<link name='{name}'><inertial><origin xyz='{com}'/><mass value='{mass}'/>"
            f"<inertia ixx='0.1' ixy='0' ixz='0' iyy='0.1' iyz='0' izz='0.1'/></inertial>"
            f"</link>")


def _joint(name, parent, child, xyz, kind="revolute", limit="-1 1", axis="0 0 1"):
    lo, hi = limit.split() if limit else (None, None)
    return (f"<joint name='{name}' type='{kind}'><parent link='{parent}'/><child link='{child}'/>"
            f"<origin xyz='{xyz}'/><axis xyz='{axis}'/>"
            + (f"<limit lower='{lo}' upper='{hi}' effort='1' velocity='1'/>" if limit else "")
            + "</joint>")


def _urdf(*parts) -> str:
    return f"<?xml version='1.0'?><robot name='r'>{''.join(parts)}</robot>"


ARM_WITH_TOOL = _urdf(                 # base - q1 - l1 - q2 - l2 - (fixed, offset) - tool
    _link("base", 50.0, "0 0 0"), _link("l1"), _link("l2"),
    "<link name='tool'/>",
    _joint("q1", "base", "l1", "0.3 0 0", limit="-1.5 2.0"),
    _joint("q2", "l1", "l2", "0.5 0 0", kind="continuous", limit=None),
    _joint("tool_mount", "l2", "tool", "0.4 0.1 0", kind="fixed", limit=None))

TWO_TIPS = _urdf(_link("base", 50.0, "0 0 0"), _link("la"), _link("lb"),
                 _joint("qa", "base", "la", "0.3 0 0"), _joint("qb", "base", "lb", "-0.3 0 0"))


def _printed_equations(text: str, model) -> dict:
    """The right sides q_i' of a description, read back (common subexpressions x0 = ...
    substituted), as SymPy expressions in the model's symbols."""
    block = text.split("(2):\n")[1].split("\n\n")[0]
    names = {n: sp.Symbol(n) for n in (*model.parameter_values, *model.named,
                                        *model.state_names, *model.control_names)}
    out = {}
    for line in block.splitlines():
        lhs, rhs = (s.strip() for s in line.split(" = ", 1))
        value = sp.sympify(rhs, locals={**names, **out})
        out[lhs] = value
    return {n: out[n + "'"] for n in model.state_names}


def test_a_lagrangian_two_link_arm_prints_bounded_correct_equations_in_seconds(tmp_path, capsys):
    """The researcher's case: a free-floating two-link arm written as a Lagrangian.  The
    description is printed within seconds, kilobytes long (it was 120 KB of formulas with
    sin^2 + cos^2 standing, after ~10 s), and its equations, read back, are the model's."""
    path = tmp_path / "two_link.yaml"
    path.write_text(TWO_LINK)
    t0 = time.perf_counter()
    assert main(["models", str(path)]) == 0
    seconds = time.perf_counter() - t0
    text = capsys.readouterr().out
    assert len(text) < 8000 and seconds < 30, (len(text), seconds)
    assert re.search(r"^    x0 = ", text, re.M)                 # common subexpressions named
    model = load_model(path)
    rhs = _printed_equations(text, model)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, u = rng.uniform(-2, 2, model.n), rng.uniform(-1, 1, model.m)
        values = {sp.Symbol(n): v for n, v in zip(model.state_names, q)}
        values.update({sp.Symbol(n): v for n, v in zip(model.control_names, u)})
        values.update({sp.Symbol(n): v for n, v in model.parameter_values.items()})
        values[sp.Symbol("mt")] = sum(model.parameter_values[k] for k in ("M", "m1", "m2"))
        expected = np.array(model.dynamics(q, u)).ravel()
        got = [float(rhs[n].subs(values)) for n in model.state_names]
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


def test_library_descriptions_are_quick_and_small(capsys):
    """three_link took 20-40 s and printed 1.3 MB; the SRC keeps its readable equation."""
    for name, most in (("three_link", 6000), ("src_manipulator", 4000)):
        t0 = time.perf_counter()
        assert main(["models", name]) == 0
        text = capsys.readouterr().out
        assert len(text) < most and time.perf_counter() - t0 < 30, name
    phi = next(line for line in text.splitlines() if line.startswith("    phi'"))
    assert phi.endswith("/(D + E + 2*F*cos(theta2) + Ib)") and len(phi) < 120, phi


def test_a_long_description_is_cut_saying_so_and_all_prints_it(capsys, monkeypatch):
    """The cut and --all, on the formulas as they are (simplifying them, seconds here, is
    what the test above checks)."""
    from workbench.analysis import describe
    monkeypatch.setattr(describe, "MAX_LINES", 10)
    monkeypatch.setattr(describe, "SIMPLE", 0)
    assert main(["models", "three_link"]) == 0
    cut = capsys.readouterr().out
    assert len(cut.splitlines()) == 11 and "more lines" in cut.splitlines()[-1]
    assert "nhplan models three_link --all" in cut
    assert main(["models", "three_link", "--all"]) == 0
    full = capsys.readouterr().out
    assert "more lines" not in full and len(full.splitlines()) > 40


def test_two_tips_name_the_tips_and_the_option_and_the_option_works(tmp_path, capsys,
                                                                    monkeypatch):
    """The tips and the option; the equations printed as they are (simplifying them is
    what the tests of descriptions above check; this tree's took ~15 s a description)."""
    from workbench.analysis import describe
    monkeypatch.setattr(describe, "SIMPLE", 0)
    path = tmp_path / "tree.urdf"
    path.write_text(TWO_TIPS)
    assert main(["models", str(path)]) == 2
    err = capsys.readouterr().err
    assert "'la'" in err and "'lb'" in err and "end_effector" in err and "--end-effector" in err
    assert main(["models", str(path), "--end-effector", "lb"]) == 0
    assert "x_e [m]" in capsys.readouterr().out
    assert main(["models", str(path), "--tip", "la"]) == 0
    model = load_model(path, {"end_effector": "lb"})
    np.testing.assert_allclose(np.array(model.output_function(q=[0, 0, 0])["x_e"]), -0.3)


def test_the_planar_end_effector_is_the_tip_links_frame_through_fixed_joints(tmp_path):
    """x_e, y_e of the planar model = the closed-form position of the tool frame (fixed
    joint at (0.4, 0.1) in link 2), in the base frame."""
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_WITH_TOOL)
    model = load_model(path)
    for q1, q2 in np.random.default_rng(3).uniform(-1.4, 1.4, (5, 2)):
        a2 = q1 + q2
        x = 0.3 + 0.5 * np.cos(q1) + 0.4 * np.cos(a2) - 0.1 * np.sin(a2)
        y = 0.5 * np.sin(q1) + 0.4 * np.sin(a2) + 0.1 * np.cos(a2)
        out = model.output_function(q=[0.7, q1, q2])
        np.testing.assert_allclose([float(out["x_e"]), float(out["y_e"])], [x, y], atol=1e-12)


def test_the_spatial_end_effector_is_the_tip_frame_as_pinocchio_has_it(tmp_path):
    """Spatial model: x_e, y_e, z_e (the tool frame relative to the system's centre of mass,
    base attitude identity) agree with Pinocchio's forward kinematics and centre of mass."""
    import pinocchio as pin
    text = ARM_WITH_TOOL.replace("axis xyz='0 0 1'/><limit lower='-1.5'",
                                 "axis xyz='0 1 0'/><limit lower='-1.5'")
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    model = load_model(path, {"spatial": True})
    pm = pin.buildModelFromXML(text)
    data = pm.createData()
    tool = pm.getFrameId("tool")
    for q1, q2 in np.random.default_rng(4).uniform(-1.4, 1.4, (5, 2)):
        qp = pin.neutral(pm)
        qp[pm.joints[pm.getJointId("q1")].idx_q] = q1
        j2 = pm.joints[pm.getJointId("q2")]
        qp[j2.idx_q:j2.idx_q + 2] = [np.cos(q2), np.sin(q2)]          # continuous joint
        pin.framesForwardKinematics(pm, data, qp)
        arm = pin.centerOfMass(pm, data, qp)        # of the links that move (not the base)
        centre = data.mass[0] * arm / (data.mass[0] + 50.0)      # the base: 50 kg at 0
        expected = data.oMf[tool].translation - centre
        out = model.output_function(q=[1, 0, 0, 0, q1, q2])
        np.testing.assert_allclose([float(out[k]) for k in ("x_e", "y_e", "z_e")], expected,
                                   atol=1e-12)


def _urdf_problem(path, **constraints) -> dict:
    return {"model": {"urdf": str(path)}, "horizon": 5, "start": [0, 0, 0],
            "goal": [0.1, 0.5, 0.2], "solver": "ipopt",
            **({"constraints": constraints} if constraints else {})}


def test_urdf_joint_limits_become_state_bounds_unless_the_problem_says_otherwise(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_WITH_TOOL)
    assert load_model(path).limits == {"q1": (-1.5, 2.0)}        # q2 is continuous
    assert load_model(path, {"spatial": True}).limits == {"q1": (-1.5, 2.0)}
    bounded = problem_from_dict(_urdf_problem(path))
    assert dict(bounded.constraints.states) == {"q1": (-1.5, 2.0)}
    assert problem_from_dict(_urdf_problem(path, joint_limits=False)).constraints.states == {}
    own = problem_from_dict(_urdf_problem(path, states={"q1": [-0.5, 0.5]}))
    assert dict(own.constraints.states) == {"q1": (-0.5, 0.5)}        # the problem's wins
    from workbench import controls
    from workbench.verification.verify import verify
    beyond = verify(bounded, controls.fourier(5.0, [0.6, 0.0]))   # q1 reaches 3 > 2
    assert min(m["margin"] for m in beyond.margins) < -0.5


def test_joint_limits_in_a_model_file_are_checked(tmp_path):
    from workbench.inputs.errors import ProblemError
    path = tmp_path / "m.yaml"
    path.write_text("states: [x]\naffine: {G: {u: [1]}}\ncontrols: [u]\nlimits: {y: [0, 1]}\n")
    with pytest.raises(ProblemError, match=r"limits\.y: unknown state"):
        load_model(path)


def test_an_undeclared_sign_says_the_default_and_how_to_allow_the_value(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text("states: [x]\nparameters: {p: {value: 0}}\naffine: {G: {u: [p]}}\n"
                    "controls: [u]\n")
    assert main(["models", str(path)]) == 2
    err = capsys.readouterr().err
    assert "p (its default): 0 is not allowed" in err and "declared positive" not in err
    assert "parameters are positive unless the model file declares" in err
    assert "declare sign: real to allow 0" in err
    path.write_text(path.read_text().replace("{value: 0}", "{value: 0, sign: real}"))
    assert load_model(path).undeclared_signs == frozenset()
    assert sign_violation("p", "positive", -1.0, declared=True) == \
        "p: -1 is not allowed: the model declares it positive"
    assert sign_violation("p", "nonzero", 2.0) is None


def test_check_of_a_model_without_feedbacks_says_there_is_nothing_to_check(capsys):
    assert main(["check", str(ROOT / "workbench" / "library" / "models" / "three_link.yaml")]) == 0
    out = capsys.readouterr().out
    assert "declares no feedback equivalences; nothing to check" in out


def test_solve_without_a_planner_fails_before_the_header(write_problem, capsys):
    path = write_problem("model: unicycle\nhorizon: 10\nstart: [0, 0, 0]\ngoal: [1, 0.5, 0]\n")
    assert main(["solve", str(path)]) == 2
    captured = capsys.readouterr()
    assert "planner None" not in captured.out and captured.out == ""
    assert "names no planner" in captured.err and "--solver" in captured.err


def test_a_plan_that_never_ran_prints_no_empty_time_line(capsys):
    assert main(["solve", str(ROOT / "problems" / "library" / "three_link.yaml"), "--solver",
                 "sinusoid", "--quiet"]) == 1
    out = capsys.readouterr().out
    assert "not_applicable" in out
    assert not re.search(r"^  time\s*$", out, re.M)


def test_animation_paths_are_printed_as_the_final_folder(tmp_path, capsys, monkeypatch):
    from workbench.report import animation
    staged = tmp_path / ".report.partial-abc" / "animation"
    monkeypatch.setattr(animation, "can_animate", lambda model: True)
    monkeypatch.setattr(animation, "save_animations", lambda results, folder: {
        "ipopt": {"gif": folder / "ipopt.gif", "filmstrip": folder / "ipopt_filmstrip.png"}})
    result = SimpleNamespace(problem=SimpleNamespace(model=None))
    _animate([result], staged, tmp_path / "report" / "animation")
    out = capsys.readouterr().out
    assert ".partial-" not in out and str(tmp_path / "report" / "animation" / "ipopt.gif") in out


def _readme() -> str:
    return (ROOT / "README.md").read_text()


def test_the_readme_shows_paper_claim_as_it_is():
    text = _readme()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    claim = (ROOT / "problems" / "sweeps" / "paper_claim.yaml").read_text()
    assert claim in blocks


def test_the_readme_lists_every_status():
    from workbench.planners.status import Status
    listed = re.search(r"each with its\s+remedy: (.*?)\. A planner", _readme(), re.S).group(1)
    assert {s.strip() for s in listed.split(",")} == {s.value for s in Status}


@pytest.mark.parametrize("command", ["solve", "compare", "sweep", "sweep-report", "models"])
def test_the_readme_names_every_option_of_the_documented_commands(command):
    sub = next(a for a in parser()._actions if a.dest == "command").choices[command]
    options = [o for a in sub._actions for o in a.option_strings[:1] if o not in ("-h",)]
    lines = [line for line in _readme().splitlines() if line.startswith(f"nhplan {command} ")]
    assert lines, command
    missing = [o for o in options if not any(re.search(rf"{o}\b", line) for line in lines)]
    assert not missing, f"README's nhplan {command} line lacks {missing}"


def test_the_readme_states_how_long_the_tests_take():
    assert re.search(r"takes about \d+.\d+ minutes on 2 cores", _readme())


def test_end_effector_of_a_model_file_is_refused():
    """--end-effector on a model file (not a URDF) is refused in one line."""
    from workbench.cli import _model_from_argument
    with pytest.raises(InputError, match="an option of URDF models"):
        _model_from_argument(str(ROOT / "workbench" / "library" / "models" / "unicycle.yaml"),
                             {"end_effector": "x"})
    assert build_model("unicycle").limits == {}
