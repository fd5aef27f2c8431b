"""ArrayFunction (workbench/dynamics/arrays.py): a CasADi Function evaluated through its
buffer gives, bit for bit, what the ordinary call gives, for dense and sparse results, for
arguments in the input's shape or flat in column-major order, sparse inputs by their
nonzeros, solvers by argument name with their status, and from several threads at once."""

from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np
import pytest

from workbench.dynamics.arrays import ArrayFunction


def _function():
    x, y = ca.SX.sym("x", 3, 2), ca.SX.sym("y", 2)
    return ca.Function("f", [x, y], [ca.mtimes(x, y), ca.sparsify(ca.diag(y)),
                                     ca.sin(x) * y[0]])


def _reference(f, *args):
    return [np.array(r) for r in f(*args)]


def test_results_are_the_ordinary_calls_bit_for_bit():
    f = _function()
    F = ArrayFunction(f)
    rng = np.random.default_rng(1)
    for _ in range(5):
        X, Y = rng.normal(size=(3, 2)), rng.normal(size=2)
        got = F(X, Y)
        for a, b in zip(_reference(f, X, Y), got):
            assert a.shape == b.shape and np.array_equal(a, b)
        flat = F(X.reshape(-1, order="F"), Y[None, :])             # column-major, as CasADi
        assert all(np.array_equal(a, b) for a, b in zip(got, flat))
    assert got[1][0, 1] == 0.0 and got[1][0, 0] == Y[0]               # the sparse diag result


def test_results_are_copies_not_the_buffer():
    F = ArrayFunction(_function())
    first = F(np.ones((3, 2)), np.ones(2))[0]
    F(np.zeros((3, 2)), np.zeros(2))
    assert np.array_equal(first, np.full((3, 1), 2.0))


def test_a_mapped_collocation_sized_function_from_threads():
    x = ca.SX.sym("x", 4)
    f = ca.Function("g", [x], [ca.vertcat(ca.sin(x), ca.dot(x, x))]).map(50)
    F = ArrayFunction(f)
    rng = np.random.default_rng(2)
    inputs = [rng.normal(size=(4, 50)) for _ in range(40)]
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda a: F(a)[0], inputs))
    for a, r in zip(inputs, results):
        assert np.array_equal(r, np.array(f(a)))


def test_wrong_argument_counts_and_sizes_are_refused():
    F = ArrayFunction(_function())
    with pytest.raises(TypeError, match="2 arguments"):
        F(np.ones((3, 2)))
    with pytest.raises(ValueError, match="5 elements for an input of 6"):
        F(np.ones(5), np.ones(2))
    with pytest.raises(TypeError, match="no input 'z'"):
        F.named(z=np.ones(2))


def test_a_sparse_input_takes_its_nonzeros():
    s = ca.SX.sym("s", ca.Sparsity.lower(3))
    f = ca.Function("h", [s], [ca.mtimes(s, s.T)])
    values = np.arange(1.0, 7.0)                     # the six nonzeros, column by column
    assert np.array_equal(ArrayFunction(f)(values)[0],
                          np.array(f(ca.DM(ca.Sparsity.lower(3), values))))


@pytest.mark.parametrize("solver", ["daqp", "highs"])
def test_a_solver_by_name_gives_the_ordinary_calls_solution_and_status(solver):
    """A bounded QP (an LP for HiGHS) through the buffer: the solution of the ordinary call
    bit for bit, ``success`` in stats; a programme with no solution says so."""
    H = ca.DM(ca.Sparsity.diag(3), [1.0, 2.0, 3.0]) if solver == "daqp" else ca.DM(3, 3)
    A = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 0.0]])
    qp = ca.conic("qp", solver, {"h": H.sparsity(), "a": ca.Sparsity.dense(*A.shape)},
                  {"error_on_fail": False})
    F = ArrayFunction(qp)
    feasible = dict(g=[1.0, -1.0, 0.5], lba=[1.0, -0.5], uba=[1.0, 0.5], lbx=[-2.0] * 3,
                    ubx=[2.0] * 3)
    got = F.named(h=H.nonzeros(), a=A, **feasible)
    reference = qp(h=H, a=A, **feasible)
    assert F.stats()["success"] and qp.stats()["success"]
    assert np.array_equal(got["x"], np.array(reference["x"]))
    assert abs(got["x"].sum() - 1.0) <= 1e-9
    got = F.named(h=H.nonzeros(), a=A, **{**feasible, "lba": [7.0, -0.5], "uba": [7.0, 0.5]})
    assert not F.stats()["success"]                        # |x_i| <= 2 cannot sum to 7
