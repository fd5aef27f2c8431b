"""Plan-quality warnings: a verified plan can still be a bad one.

Every check reads the independent re-simulation (never the planner's own numbers):

* joint travel: an angle that turns more than a full turn although its start and goal are
  less than half a turn apart;
* controls at their bounds for more than a quarter of the horizon (the bound, not the
  task, shapes the plan; not with a time objective, whose optimum rides them);
* a nearly singular controllability Gramian (12) of the plan (condition number >= 1e6,
  the square root of the default rank threshold): a control close to a singular one;
* a motion that comes within DOMAIN_WARNING (relative) of where the model is not defined
  (its declared or derived ``domain``, e.g. cos(delta) != 0 for the car's steering): near
  a pole the energy may have no minimum, and the plan leans on the model where it fails;
* energy against the yardstick, a quick estimate of the minimum that needs no second planner
  (:func:`workbench.solve.energy_yardstick`): ENERGY_RATIO times its energy or more;
* energy against another planner's verified plan of the same problem
  (:func:`relative_warnings`, used by ``nhplan compare`` and ``nhplan suite``).
"""

from __future__ import annotations

import numpy as np

from ..dynamics.jacobian import tangent_gramian

ENERGY_RATIO = 10.0          # against another planner's verified plan, or the yardstick
GRAM_CONDITION = 1e6
DOMAIN_WARNING = 1e-2         # |condition| / its typical size along the motion


def plan_warnings(result) -> list[str]:
    """Warnings about one verified plan (empty if it has no re-simulated trajectory)."""
    v, pb = result.verification, result.problem
    if v is None:
        return []
    model, out = pb.model, []
    fixed = model.angles if pb.goal.kind == "state" else tuple(pb.goal.parts.get("joints", ()))
    for name in fixed:                  # the angles the goal fixes (a pose leaves joints free)
        i = model.state_index(name)
        travel = float(np.sum(np.abs(np.diff(v.q[:, i]))))
        apart = abs(pb.qd[i] - pb.q0[i])
        if travel > 2 * np.pi and apart < np.pi:
            out.append(f"{name} turns {travel / (2 * np.pi):.1f} times ({travel:.3g} rad) "
                       f"although its start and goal are {apart:.3g} rad apart")
    bounds = {} if pb.objective.time else pb.constraints.controls   # minimum time rides them
    for name, (lo, hi) in bounds.items():
        j = model.control_names.index(name)
        scale = max(1.0, abs(lo), abs(hi))
        at = np.mean((np.abs(v.u[:, j] - lo) < 1e-6 * scale) | (np.abs(v.u[:, j] - hi) < 1e-6 * scale))
        if at > 0.25:
            out.append(f"{name} is at its bound for {100 * at:.0f}% of the horizon")
    near = v.domain
    if near is not None and near.crossing is None and near.margin < DOMAIN_WARNING:
        out.append(f"the motion comes within {near.margin:.1e} (relative) of where the model "
                   f"is not defined (it needs {near.condition}) at t = {v.t[near.index]:.3g}: "
                   f"the energy may have no minimum there; bound the state away from it")
    stick = getattr(result, "yardstick", None)
    if stick and stick["energy"] > 0 and v.energy >= ENERGY_RATIO * stick["energy"]:
        out.append(f"control energy {v.energy:.4g} is {v.energy / stick['energy']:.0f} times "
                   f"the yardstick {stick['energy']:.4g} (a quick {stick['planner']} plan on a "
                   f"coarse grid ending {stick['endpoint_error']:.1e} from the goal): a far "
                   f"cheaper motion exists")
    condition = gramian_condition(result)
    if condition >= GRAM_CONDITION:
        out.append(f"the controllability Gramian (12) of the plan is nearly singular "
                   f"(condition number {condition:.2e}): a control close to a singular one")
    return out


def gramian_condition(result) -> float:
    """Condition number of the Gramian (12) along the plan, from the re-simulation, on the
    variations that move the goal's residual."""
    v, goal = result.verification, result.problem.goal
    if goal.kind == "state":
        W = tangent_gramian(result.problem.model, v.gramian, qT=v.q[-1])
    else:                                    # E W E^T, E the pose residual's Jacobian
        E = goal.tangent(v.q[-1])
        W = E @ v.gramian @ E.T
    s = np.linalg.svd(W, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else np.inf


def relative_warnings(results) -> dict[str, list[str]]:
    """Planner -> warnings for an objective (by default the control energy) ENERGY_RATIO
    times another verified plan's."""
    verified = [r for r in results if r is not None and r.success]
    if not verified:
        return {}
    best = min(verified, key=lambda o: o.verification.objective)
    low = best.verification.objective
    what = ("control energy" if best.problem.objective.is_default else "objective")
    out = {}
    for r in verified:
        value = r.verification.objective
        if best is not r and low > 0 and value >= ENERGY_RATIO * low:
            out[r.solver] = [f"{what} {value:.4g} is {value / low:.0f} times that of the "
                             f"{best.solver} plan ({low:.4g})"]
    return out


__all__ = ["plan_warnings", "relative_warnings", "gramian_condition"]
