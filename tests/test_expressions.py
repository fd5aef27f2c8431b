import math

import pytest

from workbench.inputs.errors import ExpressionError
from workbench.inputs.expressions import evaluate, evaluate_number


@pytest.mark.parametrize("text, value", [
    ("pi/8", math.pi / 8), ("-pi/10", -math.pi / 10), ("(pi/6)/20", math.pi / 120),
    ("2^3", 8.0), ("2**-1", 0.5), ("sqrt(2)*cos(pi/4)", 1.0), ("1e-3", 1e-3), (3, 3.0),
])
def test_numbers_are_parsed(text, value):
    assert evaluate_number(text, "x") == pytest.approx(value, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("text", ["__import__('os').system('true')", "open('f')", "x.y",
                                  "[1, 2]", "lambda: 1", "pi if 1 else 2", "1 < 2"])
def test_code_is_refused(text):
    with pytest.raises(ExpressionError):
        evaluate_number(text, "start[0]")


def test_errors_name_the_key():
    with pytest.raises(ExpressionError, match=r"goal\[1\]: unknown name 'tau'"):
        evaluate_number("tau/2", "goal[1]")
    with pytest.raises(ExpressionError, match="division by zero"):
        evaluate_number("1/0", "horizon")
    with pytest.raises(ExpressionError, match="finite"):
        evaluate_number(float("inf"), "horizon")
    with pytest.raises(ExpressionError, match="expected a number"):
        evaluate_number(True, "horizon")


def test_huge_powers_do_not_hang():
    with pytest.raises(ExpressionError):
        evaluate_number("10**10**10", "horizon")


def test_symbolic_evaluation_uses_the_given_tables():
    import casadi as ca
    x = ca.SX.sym("x")
    expr = evaluate("2*sin(x)^2", {"x": x}, {"sin": ca.sin})
    f = ca.Function("f", [x], [expr])
    assert float(f(0.3)) == pytest.approx(2 * math.sin(0.3) ** 2, rel=1e-15)
