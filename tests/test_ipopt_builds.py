"""ipopt's built NLP takes the horizon and the model's parameter values as inputs: a sweep over
them reuses one build and gives what fresh builds give."""

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from helpers import problem_for
from workbench import controls, solve
from workbench.models.base import ControlAffineSystem, symbols
from workbench.planners.ipopt import IpoptPlanner
from workbench.problem.constraints import Constraints
from workbench.solve import BuildCache, problem_from_dict


def scaled_double_integrator() -> ControlAffineSystem:
    """x' = v, v' = b u, b a parameter (1 by default)."""
    q, u, b = symbols(("x", "v")), symbols(("a",)), ca.SX.sym("b")
    return ControlAffineSystem("scaled_double_integrator", q, u, ca.vertcat(q[1], 0),
                               ca.vertcat(0, b), ("x", "v"), ("a",), params=b,
                               parameter_values={"b": 1.0})


def discrete_minimum_energy(N: int, T: float, b: float) -> float:
    """Least h |u|^2 of piecewise-constant u on N intervals driving x'' = b u from (0, 0) to
    (1, 0) in time T: x(T) = sum_k h b u_k (T - t_{k+1/2}) and v(T) = sum_k h b u_k hold
    exactly for such u, so the minimum subject to A u = e_1 is h e_1^T (A A^T)^{-1} e_1."""
    h = T / N
    mid = (np.arange(N) + 0.5) * h
    A = b * np.vstack([h * (T - mid), h * np.ones(N)])
    e1 = np.array([1.0, 0.0])
    return float(h * e1 @ np.linalg.solve(A @ A.T, e1))


@pytest.fixture
def counted_builds(monkeypatch):
    """The number of times ipopt's build() runs."""
    count = {"builds": 0}
    build = IpoptPlanner.build

    def counting(self):
        count["builds"] += 1
        return build(self)

    monkeypatch.setattr(IpoptPlanner, "build", counting)
    return count


def test_one_build_serves_every_horizon_and_parameter_value(counted_builds):
    base, cache, N = scaled_double_integrator(), BuildCache(), 10
    for T in (1.0, 2.5):
        for b in (1.0, 0.5, 3.0):
            model = base.with_parameters({"b": b})
            pb = problem_for(model, [0, 0], [1, 0], T, [0.1], settings={"N": N, "M": 1})
            r = solve(pb, cache=cache)
            assert r.success, r.message
            assert r.energy == pytest.approx(discrete_minimum_energy(N, T, b), rel=1e-9)
    assert counted_builds["builds"] == 1 and cache.hits == 5


def test_another_structure_is_built_anew(counted_builds):
    base, cache = scaled_double_integrator(), BuildCache()
    pb = problem_for(base, [0, 0], [1, 0], 1.0, [0.1], settings={"N": 10, "M": 1})
    solve(pb, cache=cache)
    solve(problem_for(base, [0, 0], [1, 0], 1.0, [0.1], settings={"N": 12, "M": 1}),
          cache=cache)                                               # another N
    other = scaled_double_integrator()                               # another model
    solve(problem_for(other, [0, 0], [1, 0], 1.0, [0.1], settings={"N": 10, "M": 1}),
          cache=cache)
    assert counted_builds["builds"] == 3 and cache.hits == 0


def src_task(src_paper, T: float, p: float):
    data = dict(src_paper.echo)
    data.update(model={"name": "src_manipulator", "parameters": {"p": p}}, horizon=T)
    return problem_from_dict(data, src_paper.base_dir, "src_sweep")


def test_a_reused_build_gives_the_plan_of_a_fresh_build(src_paper, counted_builds):
    """A sweep over the paper task's momentum p and horizon T through one cache: the plans
    (energy, iterations, verified end point) of fresh builds, and one build."""
    cache, settings = BuildCache(), {"N": 20}
    for T, p in ((20.0, 0.02), (20.0, 0.05), (16.0, -0.03)):
        pb = src_task(src_paper, T, p)
        reused = solve(pb, "ipopt", settings, cache=cache, yardstick=False)
        fresh = solve(pb, "ipopt", settings, yardstick=False)
        assert reused.success and fresh.success, (reused.message, fresh.message)
        assert reused.iterations == fresh.iterations
        assert reused.energy == pytest.approx(fresh.energy, rel=1e-9)
        assert reused.endpoint_error <= pb.tolerance
    assert cache.hits == 2 and counted_builds["builds"] == 1 + 3


def test_path_constraints_of_the_parameters_are_part_of_the_key(src_paper):
    """A keep-out circle of the end effector, whose position depends on the link lengths,
    holds their values as numbers: another value, by a digit in the tenth place, is another
    key."""
    data = dict(src_paper.echo)
    data["constraints"] = {"path": [{"name": "keep_out",
                                     "circle": {"center": [0.4, 1.0], "radius": 0.15}}]}
    keys = []
    for l1 in (0.619, 0.6190000001):
        data["model"] = {"name": "src_manipulator", "parameters": {"p": 0.02, "l1": l1}}
        pb = problem_from_dict(data, src_paper.base_dir, "keep_out")
        keys.append(IpoptPlanner.build_key(pb, IpoptPlanner.schema.validate({}, "s")))
    assert keys[0] != keys[1]
    same = [src_task(src_paper, 20.0, p) for p in (0.02, 0.04)]   # no constraint: one key
    settings = IpoptPlanner.schema.validate({}, "s")
    assert IpoptPlanner.build_key(same[0], settings) == IpoptPlanner.build_key(same[1], settings)


def discrete_minimum_control(N: int, T: float) -> np.ndarray:
    """The least-norm piecewise-constant u of :func:`discrete_minimum_energy` (b = 1)."""
    h = T / N
    mid = (np.arange(N) + 0.5) * h
    A = np.vstack([h * (T - mid), h * np.ones(N)])
    return A.T @ np.linalg.solve(A @ A.T, np.array([1.0, 0.0]))


def test_the_start_is_the_more_nearly_feasible_of_simulation_and_line():
    """With a state bound (|v| <= 10, inactive), u = 0 leaves the double integrator at rest:
    its simulation misses the goal by 1 in the last interval, the straight line x = t by h
    per interval: the line.  The discrete optimum's simulation (RK4 is exact for
    x'' = const) meets every row: the simulation.  Without constraints the simulation is
    the start.  Every run ends at the closed-form minimum."""
    N, T = 10, 1.0
    bound = Constraints(states={"v": (-10.0, 10.0)})
    at_rest = problem_for(scaled_double_integrator(), [0, 0], [1, 0], T, [0.0],
                          settings={"N": N, "M": 1})
    optimum = controls.piecewise_polynomial(np.linspace(0, T, N + 1),
                                            discrete_minimum_control(N, T).reshape(N, 1, 1))
    cases = [(replace(at_rest, constraints=bound), "the straight line"),
             (replace(at_rest, constraints=bound, initial_control=optimum), "the simulation"),
             (at_rest, "the simulation")]
    for pb, states in cases:
        r = solve(pb)
        assert r.success and r.extra["initial_states"] == states
        assert r.energy == pytest.approx(discrete_minimum_energy(N, T, 1.0), rel=1e-9)


def test_expand_auto_expands_constrained_nlps_only():
    model = scaled_double_integrator()
    free = problem_for(model, [0, 0], [1, 0], 1.0, [0.1], settings={"N": 10, "M": 1})
    bounded = replace(free, constraints=Constraints(states={"v": (-1.6, 1.6)}))
    auto = {"N": 10, "M": 1, "expand": "auto"}
    plain, expanded = solve(free, settings=auto), solve(bounded, settings=auto)
    assert plain.success and not plain.extra["expanded"]
    assert expanded.success and expanded.extra["expanded"]
    assert max(abs(v) for v in expanded.verification.q[:, 1]) <= 1.6 + 1e-6
    forced = solve(bounded, settings={"N": 10, "M": 1, "expand": False})
    assert not forced.extra["expanded"]
    assert forced.energy == pytest.approx(expanded.energy, rel=1e-9)


def test_the_compiled_library_serves_every_horizon_and_parameter_value(src_paper):
    """The generated C takes T and the parameters as inputs: the same content key for
    another T or momentum p, another for another N."""
    from workbench.dynamics import compiled

    def key(problem, N=10):
        planner = IpoptPlanner(problem, IpoptPlanner.schema.validate({"N": N}, "s"),
                               lambda line: None)
        planner.build()
        return compiled.content_key(compiled.generated_source(planner.solver, "ms"),
                                    compiled.compiler_command())

    base = key(src_task(src_paper, 20.0, 0.02))
    assert key(src_task(src_paper, 16.0, 0.05)) == base
    assert key(src_task(src_paper, 20.0, 0.02), N=11) != base


def test_the_hoisted_dynamics_are_the_models_at_every_parameter_value(src_paper):
    """(q, u, k(p)) -> f + G u with the parametric parts hoisted equals the model's own
    dynamics with the numbers substituted, at seeded states, controls and parameter sets."""
    from workbench.planners.ipopt import hoisted_dynamics
    rng = np.random.default_rng(3)
    base = src_paper.model
    dynamics, derived = hoisted_dynamics(base)
    assert derived.size1_out(0) > base.params.numel()       # something was hoisted
    for scale in (1.0, 0.7, 1.3):
        model = base.with_parameters({k: scale * v for k, v in base.parameter_values.items()})
        k = derived([float(v) for v in model.parameter_values.values()])
        for _ in range(5):
            q, u = rng.uniform(-2, 2, model.n), rng.uniform(-1, 1, model.m)
            np.testing.assert_allclose(np.array(dynamics(q, u, k)).ravel(),
                                       np.array(model.dynamics(q, u)).ravel(),
                                       rtol=1e-12, atol=1e-14)
