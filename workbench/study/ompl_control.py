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
propagator (work, not time) with the random seed fixed, so a run is repeatable; a
wall-clock ``time_limit`` is only a safety net.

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
from ..planners.ompl_seed.path import bounds, clearance_function, path_space_index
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
    """Run OMPL's control planner ``planner`` on ``problem`` and re-simulate its result."""
    model = problem.model
    check_planar(problem)
    try:
        from ompl import base as ob, control as oc, util as ou
    except ImportError:
        raise InputError("the ompl package is not installed; pip install 'nhplan[ompl]'") \
            from None
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    space = ob.RealVectorStateSpace(model.n)
    space.setBounds(_real_bounds(ob, *state_box(problem)))
    cspace = oc.RealVectorControlSpace(space, model.m)
    cspace.setBounds(_real_bounds(ob, *control_box(problem)))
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
        if not information.satisfiesBounds(state):
            return False
        q = np.array([state[k] for k in range(model.n)])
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
        return ControlRun(planner, False, seconds, 0.0, float("nan"), float("nan"),
                          np.full(model.n, np.nan), np.full(model.n, np.nan), float("inf"),
                          float("nan"), None)
    path = setup.getSolutionPath()
    values = np.array([[path.getControl(i)[k] for k in range(model.m)]
                       for i in range(path.getControlCount())])
    durations = np.array(path.getControlDurations())
    last = path.getState(path.getStateCount() - 1)
    ompl_end = np.array([last[k] for k in range(model.n)])
    return _checked(problem, planner, seconds, values, durations, ompl_end, clear, goal_radius)


def _real_bounds(ob, low, high):
    """OMPL's RealVectorBounds of the arrays ``low`` and ``high``."""
    box = ob.RealVectorBounds(len(low))
    for k in range(len(low)):
        box.setLow(k, float(low[k]))
        box.setHigh(k, float(high[k]))
    return box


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


__all__ = ["CONTROL_PLANNERS", "ControlRun", "check_planar", "control_box", "plan_control", "state_box"]
