"""A collision-free geometric path in the robot's path space, planned by OMPL.

The path space is the model's path point and orientation (its roles ``path: [x, y]`` and
``orientation``), SE(2), with one of OMPL's metrics: ``reeds_shepp`` (forward and reverse
arcs of a turning radius and straight lines, for car-like robots), ``dubins`` (forward
only) or ``se2`` (straight interpolation of x, y and the heading, for robots that turn in
place).

The state validity checker is the scene's *exact* clearance (:mod:`workbench.problem.geometry`,
the geometry verification checks) of every body whose pose is a function of the path
space alone (a car's box, a tractor's), each at least ``clearance``, and the problem's state
bounds of the path space.  A body whose pose depends on other states (a trailer on its hitch
angle) depends on the motion's history, not on the path's point; OMPL cannot check it and
the local planner that repairs the path keeps it clear.

Determinism: OMPL's termination by time is wall-clock; here the planner and the path
simplifier stop after a number of validity checks (``checks``), OMPL's random generator is
seeded first (``ompl.util.RNG.setSeed``; OMPL 2.0 reseeds the generators it creates
afterwards, so one process gives the same path for the same seed each time), and the
planners used are single-threaded.  A wall-clock ``time_limit`` is only a safety net.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


SPACES = ("reeds_shepp", "dubins", "se2")
GEOMETRIC_PLANNERS = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar")
MARGIN = 0.5
"""Metres around the start, the goal and the obstacles: the path space's bounds."""


@dataclass(frozen=True)
class PathSpaceIndex:
    """Where the path space's coordinates (x, y, heading) are in the model's state."""
    x: int
    y: int
    heading: int

    @property
    def indices(self) -> list[int]:
        return [self.x, self.y, self.heading]


def path_space_index(model) -> PathSpaceIndex | None:
    """The state indices of the model's path point and orientation (None without them)."""
    names, heading = model.roles.get("path"), model.roles.get("orientation")
    if not names or len(names) != 2 or not isinstance(heading, str):
        return None
    if any(n not in model.state_names for n in (*names, heading)):
        return None
    i = model.state_names.index
    return PathSpaceIndex(i(names[0]), i(names[1]), i(heading))


def scene_pairs(problem):
    """The problem's scene constraints (those with an exact clearance)."""
    return [c for c in problem.constraints.path if c.exact is not None]


def clearance_function(problem, path_only: bool) -> ca.Function | None:
    """q -> the exact clearances of the scene's pairs (obstacle, body); with ``path_only``
    only the bodies whose pose depends on the path space's states alone."""
    model, index = problem.model, path_space_index(problem.model)
    rows = []
    others = [model.q[k] for k in range(model.n) if k not in index.indices] if index else []
    for c in scene_pairs(problem):
        if path_only and others and ca.depends_on(c.exact, ca.vertcat(*others)):
            continue
        rows.append(c.exact)
    if not rows:
        return None
    return ca.Function("clearances", [model.q], [ca.vertcat(*rows)])


def bounds(problem) -> tuple[np.ndarray, np.ndarray]:
    """The (x, y) box of the path space: the start, the goal and the obstacles, MARGIN
    around them."""
    index = path_space_index(problem.model)
    points = [problem.q0[[index.x, index.y]], problem.qd[[index.x, index.y]]]
    for c in scene_pairs(problem):
        o = c.obstacle
        points += [o.points.min(axis=0) - o.radius, o.points.max(axis=0) + o.radius]
    points = np.array(points)
    low, high = points.min(axis=0) - MARGIN, points.max(axis=0) + MARGIN
    for k, coordinate in enumerate((index.x, index.y)):
        name = problem.model.state_names[coordinate]
        if name in problem.constraints.states:
            lo, hi = problem.constraints.states[name]
            low[k], high[k] = max(low[k], lo), min(high[k], hi)
    return low, high


@dataclass
class GeometricPath:
    """OMPL's path: ``poses`` (k, 3) of x, y and the heading (unwrapped, starting at the
    start's heading), its length in the space's metric, whether OMPL solved exactly."""
    poses: np.ndarray
    length: float
    solved: bool
    checks: int
    message: str


def wrap(angle: float) -> float:
    """The angle in OMPL's SO(2) range [-pi, pi)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def real_bounds(ob, low, high):
    """OMPL's RealVectorBounds (module ``ob``: ``ompl.base``) of the arrays low, high."""
    box = ob.RealVectorBounds(len(low))
    for k in range(len(low)):
        box.setLow(k, float(low[k]))
        box.setHigh(k, float(high[k]))
    return box


def plan_path(problem, space: str, turning_radius: float, planner: str, seed: int,
              checks: int, clearance: float, resolution: float, time_limit: float,
              points: int) -> GeometricPath:
    """Plan a path from the start's pose to the goal's with OMPL (see the module
    docstring); ``points`` states along it after simplification."""
    from ompl import base as ob, geometric as og, util as ou
    index = path_space_index(problem.model)
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    if space == "reeds_shepp":
        state_space = ob.ReedsSheppStateSpace(turning_radius)
    elif space == "dubins":
        state_space = ob.DubinsStateSpace(turning_radius)
    else:
        state_space = ob.SE2StateSpace()
    low, high = bounds(problem)
    state_space.setBounds(real_bounds(ob, low, high))
    setup = og.SimpleSetup(state_space)
    information = setup.getSpaceInformation()
    information.setStateValidityCheckingResolution(
        resolution / state_space.getMaximumExtent())
    clear = clearance_function(problem, path_only=True)
    q = np.array(problem.q0, float)
    heading_bounds = problem.constraints.states.get(problem.model.state_names[index.heading])
    count = [0]

    def valid(state) -> bool:
        count[0] += 1
        q[index.indices] = state.getX(), state.getY(), state.getYaw()
        if not (low[0] <= q[index.x] <= high[0] and low[1] <= q[index.y] <= high[1]):
            return False
        if heading_bounds is not None:
            yaw = state.getYaw()
            if not any(heading_bounds[0] <= yaw + 2 * np.pi * k <= heading_bounds[1]
                       for k in (-1, 0, 1)):
                return False
        return clear is None or float(np.min(clear(q).full())) >= clearance

    setup.setStateValidityChecker(valid)
    ends = []
    for pose in (problem.q0, problem.qd):
        s = state_space.allocState()
        s.setX(float(pose[index.x]))
        s.setY(float(pose[index.y]))
        s.setYaw(wrap(pose[index.heading]))
        ends.append(s)
    for what, s in zip(("start", "goal"), ends):
        if not valid(s):
            return GeometricPath(np.empty((0, 3)), float("nan"), False, count[0],
                                 f"the {what}'s pose is not valid (a body within "
                                 f"{clearance:g} of an obstacle, or out of bounds)")
    setup.setStartAndGoalStates(ends[0], ends[1])
    setup.setPlanner(getattr(og, planner)(information))
    safety = ob.timedPlannerTerminationCondition(time_limit)
    budget = ob.PlannerTerminationCondition(lambda: count[0] >= checks)
    status = setup.solve(ob.plannerOrTerminationCondition(budget, safety))
    solved = bool(setup.haveExactSolutionPath())
    if not solved:
        return GeometricPath(np.empty((0, 3)), float("nan"), False, count[0],
                             f"OMPL's {planner} found no path in {count[0]} validity "
                             f"checks ({status}); raise checks or lower clearance")
    used = count[0]
    setup.simplifySolution(ob.plannerOrTerminationCondition(
        ob.PlannerTerminationCondition(lambda: count[0] >= used + checks // 4),
        ob.timedPlannerTerminationCondition(time_limit)))
    path = setup.getSolutionPath()
    length = float(path.length())
    path.interpolate(points)
    poses = np.array([[s.getX(), s.getY(), s.getYaw()] for s in path.getStates()])
    poses[:, 2] = np.unwrap(poses[:, 2])
    poses[:, 2] += problem.q0[index.heading] - poses[0, 2]
    return GeometricPath(poses, length, True, count[0],
                         f"OMPL's {planner} in {space}: a path of length {length:.4g} "
                         f"({count[0]} validity checks)")


__all__ = ["GEOMETRIC_PLANNERS", "GeometricPath", "PathSpaceIndex", "SPACES", "bounds",
           "clearance_function", "path_space_index", "plan_path", "real_bounds", "scene_pairs", "wrap"]
