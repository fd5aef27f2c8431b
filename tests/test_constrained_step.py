"""The constrained LJI's step programme (workbench/planners/lji/constrained_step.py): with no
constraint near, its step is the closed-form minimum-norm step of (18) in the energy metric;
it is solved exactly for the step lengths gamma where SciPy's linprog finds a step of (18)
within the bounds, and says it is not for the others; starting the row generation from the
rows an earlier programme needed gives the step that all the rows give; with the step length
an unknown, it finds the largest that linprog finds and that length's step.
"""

import numpy as np
import pytest
from scipy.optimize import linprog

from workbench import problem_from_dict, solve
from workbench.planners.lji.collocation import CollocatedSystem, scheme
from workbench.planners.lji.constrained_step import ConstrainedStep


def _linearised(bound: float, N: int = 8, heading_limit: bool = False,
                bounded=("v", "omega")):
    """A unicycle's step on N intervals, the ``bounded`` controls bounded by +-bound (and
    its heading by theta <= 0.3), from a constant control that ends far from (1, 0.5, 0):
    the programme and its rows at that control."""
    data = {"model": "unicycle", "horizon": 4, "start": [0, 0, 0], "goal": [1.0, 0.5, 0.0],
            "initial_control": {"constant": [0.1, 0.05]},
            "constraints": {"controls": {name: [-bound, bound] for name in bounded}}}
    if heading_limit:
        data["constraints"]["states"] = {"theta": [-1.0, 0.3]}
    pb = problem_from_dict(data)
    cs = CollocatedSystem(pb.model, pb.T, N, scheme(2, "legendre"))
    U = cs.node_values(pb.initial_control)
    x, Z = cs.simulate(pb.q0, U)
    lin = cs.linearise(x, Z, U)
    J, e = cs.jacobian_rows(lin), x[-1] - pb.qd
    step = ConstrainedStep(cs, pb.constraints, pb.model, 1e-4)
    g, G = step.rows(U, x, Z, lin)
    return step, g, G, J.reshape(len(e), -1), e, (cs, pb)


def _floor(step, g, gamma=1.0):
    return step.margin - (1.0 - gamma) * np.maximum(0.0, step.margin - g)


def test_with_no_constraint_near_the_step_is_the_minimum_norm_step_of_18():
    step, g, G, J, e, _ = _linearised(bound=10.0)
    dU, ok, _, _ = step(g, G, J, e, 1.0, 10.0)
    assert ok
    w = step.w                                # the energy metric's weights per node value
    minimum_norm = -(J / w).T @ np.linalg.solve((J / w) @ J.T, e)
    assert np.abs(dU - minimum_norm).max() <= 1e-6 * np.abs(minimum_norm).max()


def test_the_programme_is_solved_exactly_where_linprog_finds_a_step_of_18():
    """|u| <= 0.12: no step of (18) for gamma >= 1/8, steps for gamma <= 1/16 (the halving
    the homotopy does); the programme says which, as SciPy's linprog does."""
    step, g, G, J, e, _ = _linearised(bound=0.12)
    feasible = []
    for gamma in 0.5 ** np.arange(7):
        floor = _floor(step, g, gamma)
        exists = linprog(np.zeros(J.shape[1]), A_ub=-G, b_ub=g - floor, A_eq=J,
                         b_eq=-gamma * e, bounds=(None, None)).status == 0
        dU, ok, _, _ = step(g, G, J, e, gamma, 10.0)
        assert ok == exists, gamma
        if ok:
            assert np.allclose(J @ dU, -gamma * e, atol=1e-8)
            assert (G @ dU + g - floor).min() >= -1e-7
        feasible.append(exists)
    assert feasible[0] is False and feasible[-1] is True     # both cases met


def test_rows_carried_over_from_an_earlier_programme_give_the_step_of_all_the_rows():
    step, g, G, J, e, (cs, pb) = _linearised(bound=10.0, heading_limit=True)
    fresh = ConstrainedStep(cs, pb.constraints, pb.model, 1e-4)
    first, ok_first, _, _ = fresh(g, G, J, e, 0.25, 10.0)       # leaves its rows behind
    again, ok_again, _, _ = fresh(g, G, J, e, 0.5, 10.0)
    alone, ok_alone, _, _ = step(g, G, J, e, 0.5, 10.0)
    assert ok_first and ok_again and ok_alone
    assert np.abs(again - alone).max() <= 1e-7 * (1 + np.abs(alone).max())
    floor = _floor(step, g, 0.5)
    slack = G @ again + g - floor
    assert slack.min() >= -1e-7 and slack.min() <= 1e-6               # a row is active
    assert np.allclose(J @ again, -0.5 * e, atol=1e-8)


@pytest.mark.parametrize("bound", [0.12, 0.09])
def test_the_largest_step_length_is_the_one_linprog_finds(bound):
    """|u| <= 0.12 (and 0.09, which the start's v = 0.1 violates) admits no step of (18) at
    gamma = 1; the largest step length is the one SciPy's linprog finds (maximise gamma over
    the linearised end point and constraints), and the programme has a step just below it."""
    step, g, G, J, e, _ = _linearised(bound=bound)
    assert not step(g, G, J, e, 1.0, 10.0).solved
    shortfall = np.maximum(0.0, step.margin - g)
    assert (shortfall > 0).any() == (bound < 0.1)
    # unknowns [dU, gamma]: J dU + gamma e = 0, G dU - gamma v >= margin - v - g
    lp = linprog(np.r_[np.zeros(J.shape[1]), -1.0],
                 A_ub=-np.hstack([G, -shortfall[:, None]]), b_ub=-(step.margin - shortfall - g),
                 A_eq=np.hstack([J, e[:, None]]), b_eq=np.zeros(len(e)),
                 bounds=[(None, None)] * J.shape[1] + [(0.0, 1.0)])
    assert lp.status == 0 and 0 < lp.x[-1] < 0.5
    largest = step.largest_gamma(g, G, J, e, 1.0, 10.0)
    assert abs(largest - lp.x[-1]) <= 1e-7 * lp.x[-1]
    length = largest * (1 - 1e-6)
    below = step(g, G, J, e, length, 10.0)
    assert below.solved
    assert np.allclose(J @ below.dU, -length * e, atol=1e-8)
    assert (G @ below.dU + g - _floor(step, g, length)).min() >= -1e-7
    assert not step(g, G, J, e, min(1.0, largest * 1.01), 10.0).solved


def _bounded_unicycle(step_length: str):
    """The unicycle of _linearised, |u| <= 0.4 and theta <= 0.6, planned on N = 16: at
    gamma = 1 the first step's programme has no solution."""
    data = {"model": "unicycle", "horizon": 4, "start": [0, 0, 0], "goal": [1.0, 0.5, 0.0],
            "initial_control": {"constant": [0.1, 0.05]},
            "constraints": {"controls": {"v": [-0.4, 0.4], "omega": [-0.4, 0.4]},
                            "states": {"theta": [-1.0, 0.6]}}}
    return solve(problem_from_dict(data), solver="lji",
                 settings={"N": 16, "starts": 0, "verbose": False, "step_length": step_length})


def test_each_step_length_rule_plans_the_bounded_unicycle(monkeypatch):
    """step_length: halving halves gamma through the programmes without solution (no linear
    programme); largest steps at 0.99 of the length the linear programme finds instead:
    both reach the goal within the constraints, verified by the dense re-simulation."""
    lengths, gammas = [], []
    largest_gamma, call = ConstrainedStep.largest_gamma, ConstrainedStep.__call__

    def spy_largest(self, *args):
        lengths.append(largest_gamma(self, *args))
        return lengths[-1]

    def spy_call(self, g, G, J, e, gamma, *args, **kwargs):
        gammas.append(gamma)
        return call(self, g, G, J, e, gamma, *args, **kwargs)

    monkeypatch.setattr(ConstrainedStep, "largest_gamma", spy_largest)
    monkeypatch.setattr(ConstrainedStep, "__call__", spy_call)
    halving = _bounded_unicycle("halving")
    assert halving.success and not lengths
    assert set(gammas) <= {0.5 ** k for k in range(20)} and min(gammas) < 1
    gammas.clear()
    greedy = _bounded_unicycle("largest")
    assert greedy.success and greedy.endpoint_error <= 1e-8
    assert lengths and 0 < lengths[0] < 1                   # gamma = 1 had no step
    assert any(abs(g - 0.99 * lengths[0]) <= 1e-12 for g in gammas)
    for r in (halving, greedy):
        assert min(m["margin"] for m in r.verification.margins) >= 0


def test_a_step_keeps_a_bounded_number_of_solvers_and_the_same_steps(monkeypatch):
    """The solvers (one per programme size) a step keeps are bounded: with room for one,
    the steps are those of a step that keeps them all."""
    import workbench.planners.lji.constrained_step as module
    step, g, G, J, e, (cs, pb) = _linearised(bound=10.0, heading_limit=True)
    kept = [step(g, G, J, e, gamma, 10.0).dU for gamma in (1.0, 0.5, 0.25)]
    monkeypatch.setattr(module, "SOLVERS", 1)
    small = ConstrainedStep(cs, pb.constraints, pb.model, 1e-4)
    for gamma, dU in zip((1.0, 0.5, 0.25), kept):
        assert np.abs(small(g, G, J, e, gamma, 10.0).dU - dU).max() <= 1e-12
        assert len(small._solvers) == 1


@pytest.mark.parametrize("bounded", [("v", "omega"), ("omega",)])
@pytest.mark.parametrize("guess", ["none", "every second lower", "every third upper",
                                   "the last"])
def test_bounds_held_from_any_guess_give_the_solution_slsqp_finds(guess, bounded,
                                                                  monkeypatch):
    """The energy step's programme (|u| <= 0.12 for both controls, or for omega only, the
    other's coefficients unbounded; gamma = 1/16: some bounds active at its solution, not
    all) solved with bounds held from a guess -- none, every second bound held at its
    lower side (a programme with no solution: then the whole one is solved), every third
    at its upper side (some released: their multipliers have the wrong sign, and held
    infinite bounds are not held), or those the last programme ended on (one programme
    with them held): the step is the one SciPy's SLSQP finds for the whole programme,
    min 1/2 |U + dU|_W^2 over the linearised end point and constraints."""
    from scipy.optimize import minimize
    step, g, G, J, e, (cs, pb) = _linearised(bound=0.12, bounded=bounded)
    U = cs.node_values(pb.initial_control).ravel()
    gamma, w = 1 / 16, step.w
    floor = _floor(step, g, gamma)
    oracle = minimize(lambda d: 0.5 * np.sum(w * (U + d) ** 2), np.zeros(len(U)),
                      jac=lambda d: w * (U + d), method="SLSQP",
                      constraints=[{"type": "eq", "fun": lambda d: J @ d + gamma * e,
                                    "jac": lambda d: J},
                                   {"type": "ineq", "fun": lambda d: G @ d + g - floor,
                                    "jac": lambda d: G}],
                      options={"ftol": 1e-14, "maxiter": 500})
    assert oracle.success
    if guess == "the last":
        step(g, G, J, e, gamma, 10.0, U=U)
    elif guess != "none":
        step._at_bound = np.zeros(step.nu, dtype=int)
        if guess == "every second lower":
            step._at_bound[::2] = -1
        else:
            step._at_bound[::3] = 1
    sizes, solver = [], ConstrainedStep._solver
    monkeypatch.setattr(ConstrainedStep, "_solver",
                        lambda self, name, rows, free=None: sizes.append(free) or
                        solver(self, name, rows, free))
    result = step(g, G, J, e, gamma, 10.0, U=U)
    assert result.solved
    assert np.abs(result.dU - oracle.x).max() <= 1e-6 * (1 + np.abs(oracle.x).max())
    held = np.count_nonzero(step._at_bound)
    assert 0 < held < step.nu                   # the solution ends on some bounds, not all
    if guess == "the last":
        assert len(sizes) == 1 and sizes[0] is not None and sizes[0] < step.nu
