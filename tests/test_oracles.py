"""Independent oracles for the planners off the paper's task: a plain CasADi Opti script
with IPOPT's own defaults, and the minimum energy that IPOPT finds for the LJI variant."""

import casadi as ca
import pytest

from workbench import load_problem, solve

from conftest import ROOT

HARD = ROOT / "problems" / "hard"


def opti_minimum_energy(pb, N: int, M: int = 4):
    """Minimum int |u|^2 by multiple shooting, written from scratch with casadi.Opti: RK4
    with M steps per interval (one function of the interval's start and control, called on
    each interval), piecewise-constant u, zero initial guess, IPOPT defaults."""
    model, h = pb.model, pb.T / N
    x, u = ca.SX.sym("x", model.n), ca.SX.sym("u", model.m)
    f, dt, end = model.dynamics, h / M, x
    for _ in range(M):
        k1 = f(end, u)
        k2 = f(end + dt / 2 * k1, u)
        k3 = f(end + dt / 2 * k2, u)
        k4 = f(end + dt * k3, u)
        end = end + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("rk4_interval", [x, u], [end])
    opti = ca.Opti()
    X, U = opti.variable(model.n, N + 1), opti.variable(model.m, N)
    for k in range(N):
        opti.subject_to(X[:, k + 1] == step(X[:, k], U[:, k]))
    opti.subject_to(X[:, 0] == pb.q0)
    opti.subject_to(X[:, N] == pb.qd)
    opti.minimize(h * ca.sumsqr(U))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    try:
        sol = opti.solve()
    except RuntimeError:
        return None
    return float(sol.value(opti.f))


def test_the_issues_base_rotation_is_solved_like_a_plain_opti_script():
    """Base rotation by -pi from u = 0: 0.1 stopped at its own 200-iteration cap.  With
    IPOPT's own limits (no max_iter of ours) it is solved, at the minimum that a plain Opti
    script of the same transcription from a zero guess finds: on N = 30 intervals of 8 RK4
    steps, 121 iterations, 63.690 both, 1 s for the two (N = 60, M = 4: 1104 iterations,
    63.086 both, 6.5 s; N = 30, M = 4 ends in another local minimum, 79.5, that does not
    verify: the NLP is not convex; on the issue's N = 200 the script finds a neighbouring
    one, 62.90 against 63.37).  Expanded to SX: the same iterations and minimum in 30 %
    less time."""
    from workbench.planners.ipopt import DEFAULT_IPOPT_OPTIONS
    pb = load_problem(HARD / "base_rotation_minus_pi.yaml")
    ours = solve(pb, solver="ipopt", settings={"N": 30, "M": 8, "expand": True})
    assert "max_iter" not in {**DEFAULT_IPOPT_OPTIONS, **ours.settings["ipopt"]}
    reference = opti_minimum_energy(pb, 30, M=8)
    assert reference is not None and ours.success, ours.message
    assert ours.energy == pytest.approx(reference, rel=0.01)


@pytest.mark.parametrize("task", ["large_momentum", "short_horizon", "across_theta2_zero",
                                  "three_link_rotation"])
def test_ipopt_solves_what_opti_solves(task):
    """Both on N = 50 (the files' N = 100 doubles the time and finds the same minima to
    1e-3), three_link_rotation on N = 30 (its costlier model: 1.1 s against 1.7 s on 50;
    large_momentum's plan on 30 does not verify)."""
    pb = load_problem(HARD / f"{task}.yaml")
    N = 30 if task == "three_link_rotation" else 50
    reference = opti_minimum_energy(pb, N)
    ours = solve(pb, solver="ipopt", settings={"N": N})
    if reference is not None:
        assert ours.success, ours.message
        # different initial guesses may end in different local minima (three_link_rotation
        # on N = 50: 4.61 here, 3.19 from Opti's zero states; on 30: 4.62 and 4.83); both
        # are verified plans of the task
        assert ours.energy <= 2 * reference


@pytest.mark.parametrize("task", [ROOT / "problems" / "src_paper.yaml", HARD / "new_task.yaml",
                                  HARD / "small_momentum.yaml", HARD / "pfaff_darboux_far.yaml"],
                         ids=lambda p: p.stem)
def test_the_energy_aware_lji_is_within_one_percent_of_the_ipopt_minimum(task):
    """The null-space descent makes the LJI a minimum-energy planner: its verified energy is
    within 1 % of IPOPT's (its degree-2 controls can even do slightly better).  IPOPT is
    the yardstick here: no coarse one after the LJIs' plans."""
    pb = load_problem(task)
    lji, ipopt = solve(pb, solver="lji_energy", yardstick=False), solve(pb, solver="ipopt")
    assert lji.success and ipopt.success
    assert abs(lji.energy - ipopt.energy) <= 0.01 * ipopt.energy
    plain = solve(pb, solver="lji", yardstick=False)
    assert plain.energy > lji.energy                         # the paper's LJI spends more
