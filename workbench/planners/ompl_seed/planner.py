"""Sampling-based seeds (``solver: ompl_seed``): OMPL's path, repaired by a local planner.

OMPL plans a collision-free geometric path in the robot's path space (:mod:`.path`);
it is timed over the horizon and tracked into an initial control (:mod:`.seed`); the
local planner (``local``, ipopt by default) is consulted through the driver from that
control, and repairs it to the exact dynamics, the goal and the constraints.  The plan
handed back is the local planner's, verified by the driver like any other; OMPL's path
and the seed control are kept in ``extra.ompl``.

Why a planner and not an initial-control kind: the seed needs the scene's obstacles and
the model's collision bodies (the problem layer) and the local planner it feeds (the
driver), while initial controls are read below the problem layer; as a planner it is
consulted and verified like the others, and the portfolio can list it.
"""

from __future__ import annotations

from ...inputs.errors import ProblemError
from ...inputs.validation import (Field, Schema, choice, int_between, nonnegative_number,
                                  positive_number)
from ..base import PLANNERS, PlanOutcome, Planner, register
from ..status import Status
from .path import GEOMETRIC_PLANNERS, SPACES, path_space_index, plan_path
from .seed import tracking_control

def _name(value, where):
    if not isinstance(value, str) or not value:
        raise ProblemError(f"{where}: expected a planner's name, e.g. ipopt")
    return value


SCHEMA = Schema(
    Field("local", _name, "ipopt", "the planner that repairs the seed"),
    Field("planner", choice(GEOMETRIC_PLANNERS), "RRTConnect", "OMPL's geometric planner"),
    Field("space", choice(SPACES), "reeds_shepp", "the path space's metric: reeds_shepp, "
          "dubins (car-like), se2 (robots that turn in place)"),
    Field("turning_radius", positive_number, 1.0, "of Reeds-Shepp and Dubins curves, in m "
          "(a car: wheelbase / tan(largest steering angle) or more)"),
    Field("seed", int_between(0, 2 ** 31 - 1), 0, "OMPL's random seed"),
    Field("checks", int_between(100, 10 ** 7), 20000, "the work budget: validity checks of "
          "the planner (a quarter more for the path simplifier)"),
    Field("clearance", nonnegative_number, 0.02, "the least exact clearance OMPL's path "
          "keeps from the obstacles, in m"),
    Field("resolution", positive_number, 0.01, "the length between validity checks along "
          "the path's motions, in m"),
    Field("intervals", int_between(2, 2000), 40, "piecewise-constant intervals of the seed"),
    Field("points", int_between(10, 100000), 200, "states along OMPL's path"),
    Field("time_limit", positive_number, 60.0, "a wall-clock safety net for OMPL, in s"),
)


@register("ompl_seed")
class OmplSeedPlanner(Planner):
    """OMPL's geometric path in the path space, tracked into a seed, repaired locally."""

    schema = SCHEMA
    refine_hint = "raise the local planner's discretisation"

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        local = settings["local"]
        if local not in PLANNERS or local == cls.name:
            raise ProblemError(f"{where}.local: {local!r} is not another planner (known: "
                               f"{', '.join(n for n in sorted(PLANNERS) if n != cls.name)})")

    @classmethod
    def applies(cls, problem) -> str | None:
        if path_space_index(problem.model) is None:
            return (f"model {problem.model.name} declares no path point and orientation "
                    f"(roles: path, orientation); OMPL plans in SE(2)")
        try:
            import ompl  # noqa: F401
        except ImportError:
            return "the ompl package is not installed (pip install 'nhplan[ompl]')"
        return None

    def plan(self) -> PlanOutcome:
        s, pb = self.settings, self.problem
        reason = self.consult_applies(s["local"])
        if reason:
            return PlanOutcome(Status.NOT_APPLICABLE, f"the local planner: {reason}", None)
        path = plan_path(pb, s["space"], s["turning_radius"], s["planner"], s["seed"],
                         s["checks"], s["clearance"], s["resolution"], s["time_limit"],
                         s["points"])
        self.log(f"ompl_seed: {path.message}")
        extra = {"ompl": {"path": path.poses.tolist(), "length": path.length,
                          "checks": path.checks, "message": path.message}}
        if not path.solved:
            return PlanOutcome(Status.INFEASIBLE, path.message, None, 0, [], None, extra)
        index = path_space_index(pb.model)
        seed = tracking_control(pb, path.poses, index.indices, s["intervals"])
        extra["ompl"]["seed_control"] = seed.to_dict()
        result = self.consult(s["local"], seed)
        extra["ompl"]["local"] = {"planner": s["local"], "status": result.status.value}
        message = f"{path.message}; {s['local']} from its seed: {result.message}"
        return PlanOutcome(result.status, message, result.control if result.success else None,
                           result.iterations, [], result.planner_endpoint_error, extra)


__all__ = ["OmplSeedPlanner", "SCHEMA"]
