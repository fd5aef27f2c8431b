"""Model files: the SRC file is the Python derivation, bad files get clear errors."""

import casadi as ca
import numpy as np
import pytest

from workbench.analysis.equivalence import sympy_symbols
from workbench.inputs.errors import ProblemError
from workbench.models import build_model, load_model
from workbench.models import src_manipulator as src
from workbench.analysis.symbolic import is_zero, to_sympy

from conftest import ROOT


@pytest.mark.parametrize("name, reference", [("src_manipulator", src.joint_model),
                                             ("src_reduced", src.reduced_model),
                                             ("src_printed_21", src.printed_model)])
def test_src_file_is_the_python_derivation(name, reference):
    """f and G from the model file equal the Python-built ones, proved by SymPy with every
    parameter symbolic (the two share parameter symbols; states are matched by name)."""
    from_file, python = build_model(name), reference()
    assert from_file.state_names == python.state_names
    assert from_file.control_names == python.control_names
    assert from_file.parameter_values == python.parameter_values
    same_q = lambda e: ca.substitute(e, python.q, from_file.q)  # noqa: E731
    symbols = sympy_symbols(from_file, from_file.u)
    for a, b in ((from_file.f_sym, python.f_sym), (from_file.G_sym, python.G_sym)):
        difference = to_sympy(a - same_q(b), symbols)          # raw parameters, no D, E, F
        assert all(is_zero(e) for e in difference), difference


def test_src_outputs_match_the_python_model():
    from_file, python = build_model("src_manipulator"), src.joint_model()
    f, g = from_file.output_function, python.output_function
    for q in np.random.default_rng(1).uniform(-3, 3, (10, 3)):
        for k in python.outputs:
            assert float(f(q=q)[k]) == pytest.approx(float(g(q=q)[k]), abs=1e-14)


def _write(tmp_path, text, name="robot.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


UNICYCLE = """
states: [x, y, theta]
controls: [v, omega]
affine:
  G: {v: [cos(theta), sin(theta), 0], omega: [0, 0, 1]}
"""


@pytest.mark.parametrize("text, message", [
    (UNICYCLE.replace("cos(theta), sin", "cos(heading), sin"),
     "affine.G.v[0]: unknown name 'heading'"),
    (UNICYCLE.replace("[0, 0, 1]", "[0, 1]"), "affine.G.omega: expected a list of 3 formulas"),
    (UNICYCLE.replace("affine", "afine"), "unknown key; did you mean 'affine'"),
    (UNICYCLE.replace("omega: [0, 0, 1]", "omgea: [0, 0, 1]"), "affine.G.omgea: unknown key"),
    (UNICYCLE + "roles: {path: [x, z]}\n", "roles.path: 'z' is neither a state nor an output"),
    (UNICYCLE.replace("states: [x, y, theta]", "states: [x, y, pi]"), "'pi' is reserved"),
    (UNICYCLE + "parameters: {L: {value: -1}}\n",
     "parameters.L (its default): -1 is not allowed: parameters are positive unless"),
    (UNICYCLE + "parameters: {L: {value: 0, sign: nonzero}}\n",
     "parameters.L (its default): 0 is not allowed: the model declares it nonzero"),
    (UNICYCLE + "pfaffian: {A: [[1, 0, 0]], actuated: [y, theta]}\n",
     "exactly one of lagrangian, pfaffian, affine"),
    # a constraint that cannot be solved for the unactuated velocity
    ("states: [x, y, theta]\npfaffian: {A: [[0, sin(theta), 1]], actuated: [y, theta]}\n",
     "cannot be solved for the velocities of the unactuated coordinates (x)"),
    ("states: [x, y, theta]\npfaffian: {A: [[1, 0, 0]], actuated: [y]}\n",
     "name 2 actuated coordinates"),
    # the momentum of a coordinate the energy contains is not conserved
    ("states: [a, b]\nlagrangian: {energy: (1 + cos(a))*da^2/2 + db^2/2 + da*db,"
     " momentum: {coordinate: a, value: 1}, actuated: [b]}\n", "a is not cyclic"),
    ("states: [a, b]\nlagrangian: {energy: da^4/4 + db^2/2,"
     " momentum: {coordinate: a, value: 1}, actuated: [b]}\n", "not linear in the velocities"),
    ("states: [a, b]\naffine: {G: {u: [da, 1]}}\ncontrols: [u]\n", "velocities may appear only"),
    (UNICYCLE + "feedbacks:\n  chained_3:\n    coordinates: {x1: x, x2: tan(theta), x3: y}\n"
     "    inputs: {v: v1/cos(theta), omega: v2*cos(theta)^2}\n"
     "    inverse: {x: x1, y: x3, theta: atan(x2) + 1}\n", "does not invert the coordinates"),
    # NaN where the checks look is not a pass: A_u singular wherever it is defined, and an
    # inverse whose domain condition is not a number at any point tried
    ("states: [a, b, c]\npfaffian: {A: [[1, sqrt(b), 2*sqrt(b)], [0, sqrt(b), 2*sqrt(b)]], "
     "actuated: [a]}\n", "cannot be solved for the velocities of the unactuated coordinates"
     " (b, c)"),
    (UNICYCLE + "feedbacks:\n  chained_3:\n    coordinates: {x1: x, x2: tan(theta), x3: y}\n"
     "    inputs: {v: v1/cos(theta), omega: v2*cos(theta)^2}\n"
     "    domain: {positive: sqrt(theta - 3)}\n"
     "    inverse: {x: x1, y: x3, theta: atan(x2) + 1}\n", "does not invert the coordinates"),
    (UNICYCLE + "feedbacks: {chained_5: {coordinates: {}, inputs: {}}}\n",
     "feedbacks.chained_5: unknown model 'chained_5'"),
])
def test_bad_model_files_get_one_clear_line(tmp_path, text, message):
    with pytest.raises(ProblemError) as info:
        load_model(_write(tmp_path, text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_a_momentum_coordinate_written_with_cancelling_terms_is_cyclic(tmp_path):
    """cos(a - a) contains a, structurally; the cyclicity test is numerical, not syntactic."""
    text = ("states: [a, b]\nlagrangian: {energy: 'cos(a - a)*da^2/2 + db^2/2 + da*db/2',"
            " momentum: {coordinate: a, value: 1}, actuated: [b]}\n")
    model = load_model(_write(tmp_path, text))
    # dL/da' = da + db/2 = 1  ->  a' = 1 - b'/2
    f, G = model.fields([0.3, 0.1])
    np.testing.assert_allclose(np.array(f).ravel(), [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(np.array(G).ravel(), [-0.5, 1.0], atol=1e-15)


def test_a_problem_names_a_model_file_relative_to_itself(write_problem):
    from workbench import load_problem, solve
    pb = load_problem(ROOT / "problems" / "diff_drive.yaml")
    assert pb.model.name == "diff_drive" and pb.model.parameter_values["r"] == 0.05
    r = solve(pb, solver="ipopt")
    assert r.success and r.endpoint_error <= 1e-8


def test_problem_model_section_errors(write_problem):
    from workbench import load_problem
    base = "horizon: 1\nstart: [0, 0, 0]\ngoal: [1, 0, 0]\n"
    cases = [("model: {name: unicycle, file: x.yaml}\n", "give one of name"),
             ("model: {name: unicycle, momentum: 1}\n", "model.momentum: an option of URDF models"),
             ("model: {urdf: nowhere.urdf}\n", "cannot read the model file"),
             ("model: {file: nowhere.yaml}\n", "cannot read the model file"),
             ("model: {name: unicylce}\n", "did you mean 'unicycle'"),
             ("model: {name: {a: 1}}\n", "unknown model {'a': 1}"),
             ("model: {name: unicycle, parameters: 0}\n", "model.parameters: expected a mapping"),
             ("model: {name: kinematic_car, parameters: {L: -1}}\n",
              "parameters are positive unless the model file declares")]
    for model, message in cases:
        with pytest.raises(ProblemError) as info:
            load_problem(write_problem(model + base))
        assert message in str(info.value)


def test_declared_feedbacks_equal_the_python_reference():
    """The library files declare (27) and (27) o (22) as data; the Python reference builds
    them from the paper's formulas: the same maps at random points of their domain."""
    from workbench.models.feedback import compose
    pd = build_model("pfaff_darboux")
    reduced = src.reduced_model()
    references = {"src_reduced": src.feedback_27(reduced, pd),
                  "src_manipulator": compose(src.feedback_22(src.joint_model(), reduced),
                                             src.feedback_27(reduced, pd))}
    rng = np.random.default_rng(8)
    for name, ref in references.items():
        fb = build_model(name).feedbacks["pfaff_darboux"]
        for q in rng.uniform(-3, 3, (20, 3)):
            if abs(np.sin(q[2])) < 0.05:
                continue
            for key in ("phi", "alpha", "beta"):
                np.testing.assert_allclose(np.array(fb.functions[key](q)),
                                           np.array(ref.functions[key](q)), rtol=1e-10,
                                           atol=1e-10)
            np.testing.assert_array_equal(fb.chart_of(q), ref.chart_of(q))
