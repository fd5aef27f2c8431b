"""Symbolic feedback-equivalence checks (eqs. (13)-(14)) and the verdict on the paper."""

import re

import casadi as ca
import pytest
import sympy as sp

from workbench.cli import main
from workbench.analysis.equivalence import (builtin_equivalence_files, check_equivalence, decide,
                                   load_equivalence)
from workbench.inputs.errors import InputError, ProblemError
from workbench.models import build_model
from workbench.analysis.symbolic import exact_number, is_zero, to_sympy

PFAFF_DARBOUX = """
name: {name}
source: src_reduced
target: pfaff_darboux
coordinates: {{z1: alpha/p, z2: 2*F*cos(theta2), z3: -beta/p}}
inputs: {{dbeta: -p*v2, dtheta2: {u2}}}
domain: {{nonzero: sin(theta2)}}
expect: {expect}
"""


def _file(tmp_path, text, name="eq.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_conversion_to_sympy_is_exact():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    X, Y = sp.symbols("x y")
    expr = to_sympy(ca.vertcat(0.5 * x ** 2 / y - ca.sin(2 * x), 2 * ca.pi * x + ca.sqrt(y)),
                    {"x": X, "y": Y})
    assert sp.simplify(expr[0] - (X ** 2 / (2 * Y) - sp.sin(2 * X))) == 0
    assert sp.simplify(expr[1] - (2 * sp.pi * X + sp.sqrt(Y))) == 0
    assert exact_number(0.25) == sp.Rational(1, 4)
    assert exact_number(0.1) == sp.Rational(1, 10)      # the simplest number with that double
    assert exact_number(6.283185307179586) == 2 * sp.pi


def test_casadi_alone_leaves_the_cancellation_standing_sympy_proves_it():
    """The issue's example: F sin(theta2) v1 / (F sin(theta2)) - v1."""
    F, th, v = ca.SX.sym("F"), ca.SX.sym("theta2"), ca.SX.sym("v1")
    residual = F * ca.sin(th) * v / (F * ca.sin(th)) - v
    assert not ca.simplify(residual).is_zero()
    symbols = {"F": sp.Symbol("F", positive=True), "theta2": sp.Symbol("theta2", real=True),
               "v1": sp.Symbol("v1", real=True)}
    assert is_zero(to_sympy(residual, symbols)[0])


def test_builtin_equivalences_have_their_expected_verdicts():
    verdicts = {}
    for path in builtin_equivalence_files():
        report = check_equivalence(load_equivalence(path))
        verdicts[path.stem] = report
        assert report.as_expected, report.line()
    assert verdicts["23_to_pfaff_darboux"].residual.verdict == "proved"
    assert verdicts["23_to_pfaff_darboux"].degenerates == "sin(theta2) = 0"
    assert verdicts["23_to_martinet_near_0"].degenerates == "cos(theta2/2) = 0"
    assert verdicts["23_to_martinet_near_pi"].degenerates == "sin(theta2/2) = 0"
    assert verdicts["21_to_23"].residual.verdict == "proved"
    assert verdicts["21_to_23"].degenerates == ""          # (22) is global, K(theta2) > 0
    printed = verdicts["21_printed_to_23"].residual
    assert printed.verdict == "refuted" and printed.counterexample is not None


def test_a_wrong_feedback_is_refuted_with_a_counterexample(tmp_path):
    wrong = load_equivalence(_file(tmp_path, PFAFF_DARBOUX.format(
        name="wrong", u2="-v1/(F*sin(theta2))", expect="refuted")))
    report = check_equivalence(wrong)
    assert report.residual.verdict == "refuted"
    point = report.residual.counterexample
    # re-evaluate the residual of (14) at the counterexample, independently of decide()
    r1, r2 = wrong.feedback.residuals()
    model = wrong.feedback.source
    fn = ca.Function("r", [model.q, model.u, wrong.feedback.target.u],
                     [model.substitute_parameters(ca.vertcat(ca.vec(r1), ca.vec(r2)))])
    value = fn([point["alpha"], point["beta"], point["theta2"]], [0, 0], [1, 1])
    assert float(ca.mmax(ca.fabs(value))) > 1e-3


def test_unexpected_verdicts_exit_1_and_bad_files_exit_2(tmp_path, capsys):
    right = _file(tmp_path, PFAFF_DARBOUX.format(name="right", u2="-v1/(2*F*sin(theta2))",
                                                 expect="refuted"))
    assert main(["check", str(right)]) == 1
    assert "UNEXPECTED: expected refuted" in capsys.readouterr().out
    bad = _file(tmp_path, PFAFF_DARBOUX.format(name="bad", u2="-v1*v2", expect="proved"), "b.yaml")
    assert main(["check", str(bad)]) == 2
    assert "must be affine" in capsys.readouterr().err
    typo = _file(tmp_path, PFAFF_DARBOUX.format(name="t", u2="-v1", expect="prooved"), "t.yaml")
    assert main(["check", str(typo)]) == 2
    assert "did you mean 'proved'?" in capsys.readouterr().err


def test_equivalence_files_are_validated(tmp_path):
    text = PFAFF_DARBOUX.format(name="x", u2="-v1", expect="proved")
    with pytest.raises(ProblemError, match="coordinates.z3: missing"):
        load_equivalence(_file(tmp_path, text.replace(", z3: -beta/p", "")))
    with pytest.raises(InputError, match="coordinates.z2: unknown name 'G'"):
        load_equivalence(_file(tmp_path, text.replace("2*F*cos", "2*G*cos")))
    with pytest.raises(ProblemError, match="unknown model"):
        load_equivalence(_file(tmp_path, text.replace("src_reduced", "src_reduce")))


def test_decide_refutes_and_verifies():
    model = build_model("pfaff_darboux")
    z = model.q
    sample = lambda rng: rng.uniform(-1, 1, 3)  # noqa: E731
    assert decide(ca.sin(z[0]) ** 2 + ca.cos(z[0]) ** 2 - 1, model, sample).verdict == "proved"
    refuted = decide(ca.sin(2 * z[0]) - 2 * ca.sin(z[0]), model, sample)
    assert refuted.verdict == "refuted" and "z1" in refuted.counterexample


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    """The text `nhplan check --paper --out FILE` writes (made once, read by two tests)."""
    out = tmp_path_factory.mktemp("paper") / "paper.md"
    assert main(["check", "--paper", "--out", str(out)]) == 0
    return out.read_text()


def test_the_paper_report(paper_report):
    text = paper_report
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) >= 15
    m_row = next(r for r in rows if "coefficient M(theta2)" in r)
    assert "**refuted**" in m_row and "residual" in m_row
    assert any("Q - S R^-1 S^T = 0" in r and "**refuted**" in r for r in rows)
    assert any("(26): every control with v2 = 0" in r and "**refuted**" in r for r in rows)
    assert "UNEXPECTED" not in text
    assert "nhplan check --paper" in text


def test_the_committed_paper_verdicts_are_current(paper_report):
    """docs/paper_verdicts.md is what `nhplan check --paper` prints today (verdict column)."""
    from conftest import ROOT
    committed = (ROOT / "docs" / "paper_verdicts.md").read_text()
    verdict = r"\| \*\*([a-z ]+)\*\*"
    today = re.findall(verdict, paper_report)
    assert len(today) >= 15 and re.findall(verdict, committed) == today
