"""OMPL's control planners (``ompl.control``: RRT, KPIECE1, EST;
SST and PDST have no constructor in the OMPL 2.0.1 wheels) on nhplan's problems.

The same kinematics: OMPL's StatePropagator integrates the model's q' = f(q) + G(q) u
(its CasADi function, RK4 with ``STEPS`` steps per propagation step) under a constant
control; the state space is R^n, x and y within the path space's box
(:func:`workbench.planners.ompl_seed.path.bounds`), the other states within the problem's
state bounds or pi around the start and the goal; the controls within the problem's
control bounds.  A state is valid where every exact clearance of the scene's pairs
(obstacle, body) is >= 0.  Success is reaching the goal region: the Euclidean distance of
the full state to the goal at most ``goal_radius``.

OMPL's planners end by wall-clock time; here they end after ``propagations`` calls of the
propagator (work, not time) with the random seed fixed, each run in a fresh process (see
:func:`plan_control`), so a run is repeatable; a wall-clock ``time_limit`` is only a
safety net.

Nothing OMPL reports is taken on trust: its controls are re-simulated by nhplan's own
integrator (CVODES), and the run counts as solved only if that motion ends within the goal
radius and keeps every exact clearance >= 0 at ``SAMPLES`` points per control.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..dynamics import controls
from ..inputs.errors import InputError, ProblemError
from ..dynamics.simulate import simulate
from ..planners.ompl_seed.path import (bounds, clearance_function, path_space_index,
                                        real_bounds)
from ..planners.ompl_seed.seed import rk4_function

CONTROL_PLANNERS = ("RRT", "KPIECE1", "EST")
STEPS = 4
SAMPLES = 20
STEP_SIZE = 0.1
"""Seconds of one propagation step; a control lasts 1 to 10 steps."""


@dataclass
class ControlRun:
    """One run of an OMPL control planner, re-simulated by nhplan."""
    planner: str
    solved: bool
    seconds: float
    duration: float
    length: float
    energy: float
    ompl_end: np.ndarray
    simulated_end: np.ndarray
    goal_distance: float
    min_clearance: float
    control: controls.Control | None


def state_box(problem) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of OMPL's state space (see the module docstring)."""
    model, index = problem.model, path_space_index(problem.model)
    ends = np.vstack([problem.q0, problem.qd])
    low, high = ends.min(axis=0) - np.pi, ends.max(axis=0) + np.pi
    (low[index.x], low[index.y]), (high[index.x], high[index.y]) = bounds(problem)
    for name, (lo, hi) in problem.constraints.states.items():
        k = model.state_names.index(name)
        low[k], high[k] = lo, hi
    return low, high


def control_box(problem, default: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The control bounds (``default`` in magnitude for a control without bounds)."""
    model = problem.model
    low, high = np.full(model.m, -default), np.full(model.m, default)
    for name, (lo, hi) in problem.constraints.controls.items():
        k = model.control_names.index(name)
        low[k], high[k] = lo, hi
    return low, high


def check_planar(problem) -> None:
    """Refuse a model without a path point and orientation in one line."""
    if path_space_index(problem.model) is None:
        raise ProblemError(f"{problem.name}: model {problem.model.name} declares no path "
                           f"point and orientation (roles: path, orientation); OMPL's "
                           f"planners are compared on planar robots")


def plan_control(problem, planner: str, seed: int = 0, propagations: int = 20000,
                 goal_radius: float = 0.1, time_limit: float = 60.0) -> ControlRun:
    """Run OMPL's control planner ``planner`` on ``problem`` in a fresh process (the
    problem rebuilt there from its mapping) and re-simulate its result here.

    A fresh process (``python -m workbench.study.ompl_control``, JSON both ways) because
    ``RNG.setSeed`` does not make OMPL 2.0.1's control planners repeatable within one
    process (measured: RRT twice on the same problem and seed in one process gave two
    motions; in fresh processes the same one each time)."""
    import json
    import subprocess
    import sys
    check_planar(problem)
    try:
        import ompl  # noqa: F401
    except ImportError:
        raise InputError("the ompl package is not installed; pip install 'nhplan[ompl]'") \
            from None
    job = {"problem": dict(problem.echo), "base_dir": str(problem.base_dir),
           "name": problem.name, "planner": planner, "seed": seed,
           "propagations": propagations, "goal_radius": goal_radius, "time_limit": time_limit}
    done = subprocess.run([sys.executable, "-m", __name__], input=json.dumps(job),
                          capture_output=True, text=True, timeout=time_limit + 120)
    if done.returncode != 0:
        raise RuntimeError(f"OMPL's {planner} in a child process failed: "
                           f"{done.stderr.strip().splitlines()[-1:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if out["values"] is None:
        n = problem.model.n
        return ControlRun(planner, False, out["seconds"], 0.0, float("nan"), float("nan"),
                          np.full(n, np.nan), np.full(n, np.nan), float("inf"),
                          float("nan"), None)
    values, durations, ompl_end = (np.array(out[k], float) for k in
                                   ("values", "durations", "ompl_end"))
    return _checked(problem, planner, out["seconds"], values, durations, ompl_end,
                    clearance_function(problem, path_only=False), goal_radius)


def _child() -> None:
    """``python -m workbench.study.ompl_control``: one job (JSON on stdin) planned by
    :func:`plan_raw`, its result as JSON on stdout's last line."""
    import json
    import sys
    from ..problem.task import problem_from_dict
    job = json.loads(sys.stdin.read())
    problem = problem_from_dict(job["problem"], job["base_dir"], job["name"])
    seconds, values, durations, end = plan_raw(problem, job["planner"], job["seed"],
                                               job["propagations"], job["goal_radius"],
                                               job["time_limit"])
    listed = [None if a is None else a.tolist() for a in (values, durations, end)]
    print(json.dumps({"seconds": seconds, "values": listed[0], "durations": listed[1],
                      "ompl_end": listed[2]}))


def plan_raw(problem, planner: str, seed: int, propagations: int, goal_radius: float,
             time_limit: float):
    """OMPL's run in this process: (seconds, controls (k, m), durations (k,), OMPL's last
    state), the arrays None without a solution path."""
    from ompl import base as ob, control as oc, util as ou
    model = problem.model
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    space = ob.RealVectorStateSpace(model.n)
    low, high = state_box(problem)
    space.setBounds(real_bounds(ob, low, high))
    cspace = oc.RealVectorControlSpace(space, model.m)
    cspace.setBounds(real_bounds(ob, *control_box(problem)))
    setup = oc.SimpleSetup(cspace)
    information = setup.getSpaceInformation()
    F = rk4_function(model, STEPS)
    clear = clearance_function(problem, path_only=False)
    count = [0]

    def propagate(start, control, duration, result):
        count[0] += 1
        q = np.array([start[k] for k in range(model.n)])
        u = np.array([control[k] for k in range(model.m)])
        out = np.array(F(q, u, duration)).ravel()
        for k in range(model.n):
            result[k] = float(out[k])

    def valid(state) -> bool:
        q = np.array([state[k] for k in range(model.n)])
        if np.any(q < low) or np.any(q > high):
            return False
        return clear is None or float(np.min(clear(q).full())) >= 0.0

    setup.setStatePropagator(propagate)
    setup.setStateValidityChecker(valid)
    information.setPropagationStepSize(STEP_SIZE)
    information.setMinMaxControlDuration(1, 10)
    ends = []
    for q in (problem.q0, problem.qd):
        s = space.allocState()
        for k in range(model.n):
            s[k] = float(q[k])
        ends.append(s)
    setup.setStartAndGoalStates(ends[0], ends[1], goal_radius)
    setup.setPlanner(getattr(oc, planner)(information))
    t0 = time.perf_counter()
    setup.solve(ob.plannerOrTerminationCondition(
        ob.PlannerTerminationCondition(lambda: count[0] >= propagations),
        ob.timedPlannerTerminationCondition(time_limit)))
    seconds = time.perf_counter() - t0
    if not setup.haveSolutionPath():
        return seconds, None, None, None
    path = setup.getSolutionPath()
    values = np.array([[path.getControl(i)[k] for k in range(model.m)]
                       for i in range(path.getControlCount())])
    durations = np.array(path.getControlDurations())
    last = path.getState(path.getStateCount() - 1)
    return seconds, values, durations, np.array([last[k] for k in range(model.n)])


def _checked(problem, planner, seconds, values, durations, ompl_end, clear,
             goal_radius) -> ControlRun:
    """The run as nhplan's integrator sees it: its end, length, energy and clearance."""
    breakpoints = np.concatenate([[0.0], np.cumsum(durations)])
    control = controls.piecewise_constant(breakpoints, values)
    _, q = simulate(problem.model.dynamics, control, problem.q0, SAMPLES)
    index = path_space_index(problem.model)
    xy = q[:, [index.x, index.y]]
    length = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    energy = float(np.sum(durations * np.sum(values ** 2, axis=1)))
    margin = float(min(np.min(clear(row).full()) for row in q)) if clear is not None \
        else float("inf")
    distance = float(np.linalg.norm(q[-1] - problem.qd))
    return ControlRun(planner, distance <= goal_radius and margin >= 0.0, seconds,
                      float(breakpoints[-1]), length, energy, ompl_end, q[-1], distance,
                      margin, control)


__all__ = ["CONTROL_PLANNERS", "ControlRun", "check_planar", "plan_raw", "control_box", "plan_control", "state_box"]


if __name__ == "__main__":
    _child()
