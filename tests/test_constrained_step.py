"""The constrained LJI's step programme (workbench/planners/lji/constrained_step.py): its two
solvers, DAQP and PIQP, give the same step of (18), which with no constraint near is the
closed-form minimum-norm step in the energy metric; the programme is solved exactly for
the step lengths gamma where SciPy's linprog finds a step of (18) within the bounds, and
says it is not for the others.
"""

import numpy as np
import pytest
from scipy.optimize import linprog

from workbench import problem_from_dict
from workbench.planners.lji.collocation import CollocatedSystem, scheme
from workbench.planners.lji.constrained_step import QP_SOLVERS, ConstrainedStep


def _linearised(bound: float, N: int = 8):
    """A unicycle's step on N intervals, controls bounded by +-bound, from a constant
    control that ends far from (1, 0.5, 0): the step programmes' rows at that control."""
    pb = problem_from_dict({"model": "unicycle", "horizon": 4, "start": [0, 0, 0],
                            "goal": [1.0, 0.5, 0.0],
                            "initial_control": {"constant": [0.1, 0.05]},
                            "constraints": {"controls": {"v": [-bound, bound],
                                                         "omega": [-bound, bound]}}})
    cs = CollocatedSystem(pb.model, pb.T, N, scheme(2, "legendre"))
    U = cs.node_values(pb.initial_control)
    x, Z = cs.simulate(pb.q0, U)
    lin = cs.linearise(x, Z, U)
    J, e = cs.jacobian_rows(lin), x[-1] - pb.qd
    steps = {name: ConstrainedStep(cs, pb.constraints, pb.model, 1e-4, name)
             for name in QP_SOLVERS}
    g, G = steps["daqp"].rows(U, x, Z, lin)
    return steps, g, G, J.reshape(len(e), -1), e


def _floor(step, g, gamma=1.0):
    return step.margin - (1.0 - gamma) * np.maximum(0.0, step.margin - g)


def test_piqp_and_daqp_give_the_same_step_of_18_with_bounds_active():
    steps, g, G, J, e = _linearised(bound=1.0)
    found = {name: step(g, G, J, e, 1.0, 10.0) for name, step in steps.items()}
    assert all(ok for _, ok, _, _ in found.values())
    dU = found["daqp"][0]
    assert np.allclose(J @ dU, -e, atol=1e-8)
    slack = G @ dU + g - _floor(steps["daqp"], g)
    assert slack.min() >= -1e-7 and slack.min() <= 1e-6              # some bound active
    # both stop at residuals of 1e-8 (PIQP's eps_abs) on a programme of condition ~1e2
    assert np.abs(found["piqp"][0] - dU).max() <= 1e-5 * (1 + np.abs(dU).max())


@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_with_no_constraint_near_the_step_is_the_minimum_norm_step_of_18(solver):
    steps, g, G, J, e = _linearised(bound=10.0)
    dU, ok, _, _ = steps[solver](g, G, J, e, 1.0, 10.0)
    assert ok
    w = steps[solver].w                       # the energy metric's weights per node value
    minimum_norm = -(J / w).T @ np.linalg.solve((J / w) @ J.T, e)
    assert np.abs(dU - minimum_norm).max() <= 1e-6 * np.abs(minimum_norm).max()


@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_the_programme_is_solved_exactly_where_linprog_finds_a_step_of_18(solver):
    """|u| <= 0.12: no step of (18) for gamma >= 1/8, steps for gamma <= 1/16 (the halving
    the homotopy does); the programme says which, as SciPy's linprog does."""
    steps, g, G, J, e = _linearised(bound=0.12)
    feasible = []
    for gamma in 0.5 ** np.arange(7):
        floor = _floor(steps[solver], g, gamma)
        exists = linprog(np.zeros(J.shape[1]), A_ub=-G, b_ub=g - floor, A_eq=J,
                         b_eq=-gamma * e, bounds=(None, None)).status == 0
        dU, ok, _, _ = steps[solver](g, G, J, e, gamma, 10.0)
        assert ok == exists, gamma
        if ok:
            assert np.allclose(J @ dU, -gamma * e, atol=1e-8)
            assert (G @ dU + g - floor).min() >= -1e-7
        feasible.append(exists)
    assert feasible[0] is False and feasible[-1] is True     # both cases met
