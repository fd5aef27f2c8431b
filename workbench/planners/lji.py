"""Collocated Lagrangian-Jacobian-inverse homotopy (``solver: lji``), eqs. (10), (15)-(18).

The homotopy (18), du/dtheta = -gamma J#(u) (H(u) - qd), is followed by Euler steps
of length gamma * dtheta = ``step`` (1: a Newton-like step) on the collocated
end-point map of :mod:`workbench.collocation`, with J# a Lagrangian Jacobian inverse
from :mod:`workbench.inverses`.  The error then decays as e <- (1 - step) e up to
second-order terms, the discrete picture of (11).
"""

from __future__ import annotations

import numpy as np

from ..collocation import CollocatedSystem, scheme
from ..errors import ProblemError
from ..inverses import FORMULATIONS, INVERSES, weights
from ..control_files import from_description
from ..status import Status
from ..validation import (Field, Schema, boolean, choice, nonnegative_number, positive_int,
                          positive_number)
from .base import PlanOutcome, Planner, register


def _any(value, where):
    return value


SCHEMA = Schema(
    Field("N", positive_int, 100, "number of control intervals"),
    Field("degree", positive_int, 3, "collocation nodes per interval (controls of degree - 1)"),
    Field("nodes", choice(["legendre", "radau"]), "legendre", "collocation node family"),
    Field("inverse", choice(INVERSES), "slji",
          "slji (Q = A^T A, S = A^T B, R = B^T B), moore-penrose (Q = S = 0, R = I) or custom"),
    Field("Q", _any, None, "custom inverse: constant n x n matrix, Q >= 0"),
    Field("S", _any, None, "custom inverse: constant n x m matrix"),
    Field("R", _any, None, "custom inverse: constant m x m matrix, R > 0, Q - S R^-1 S^T >= 0"),
    Field("formulation", choice(list(FORMULATIONS)), "discrete",
          "discrete (exact inverse of the discrete Jacobian) or pmp (closed form (16)-(17))"),
    Field("step", positive_number, 1.0, "Euler step gamma * dtheta of the homotopy (1: Newton-like)"),
    Field("adaptive", boolean, False, "halve the step while the error does not decrease"),
    Field("tol", positive_number, 1e-10, "stop when |e| = |H(u) - qd| <= tol"),
    Field("max_iter", positive_int, 50, "maximal homotopy steps"),
    Field("damping", nonnegative_number, 0.0,
          "mu > 0: damped inverse (J J^T + mu I)^-1 style, to pass through singular controls"),
    Field("initial_control", _any, None,
          "u0 as in the problem file ({constant: ..}, {fourier: ..}, {result: ..}); "
          "default: the problem's initial_control"),
    Field("verbose", boolean, True, "print one line per iteration"),
)


def _check_custom(settings: dict, n: int, m: int, where: str) -> dict:
    """Validate the constant Q, S, R of a custom inverse against the conditions under (15)."""
    from ..validation import matrix
    missing = [k for k in ("Q", "S", "R") if settings[k] is None]
    if missing:
        raise ProblemError(f"{where}.{missing[0]}: required by inverse: custom "
                           f"(Q is {n}x{n}, S {n}x{m}, R {m}x{m})")
    Q = np.array(matrix(settings["Q"], n, n, f"{where}.Q"))
    S = np.array(matrix(settings["S"], n, m, f"{where}.S"))
    R = np.array(matrix(settings["R"], m, m, f"{where}.R"))
    for name, M in (("Q", Q), ("R", R)):
        if not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max())):
            raise ProblemError(f"{where}.{name}: must be symmetric")
    eig = np.linalg.eigvalsh
    scale = max(1.0, np.abs(Q).max(), np.abs(R).max())
    if eig(Q).min() < -1e-12 * scale:
        raise ProblemError(f"{where}.Q: must be positive semidefinite (smallest eigenvalue "
                           f"{eig(Q).min():.3g})")
    if eig(R).min() <= 1e-12 * scale:
        raise ProblemError(f"{where}.R: must be positive definite (smallest eigenvalue "
                           f"{eig(R).min():.3g})")
    schur = Q - S @ np.linalg.solve(R, S.T)
    if eig(0.5 * (schur + schur.T)).min() < -1e-12 * scale:
        raise ProblemError(f"{where}: Q - S R^-1 S^T must be positive semidefinite (smallest "
                           f"eigenvalue {eig(0.5 * (schur + schur.T)).min():.3g}); "
                           f"reduce S or enlarge Q")
    return {"Q": Q, "S": S, "R": R}


@register("lji")
class LJIPlanner(Planner):
    """Lagrangian Jacobian inverse homotopy on a collocation grid."""

    schema = SCHEMA
    refine_hint = "raise N or degree (the collocation grid)"

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        cls._initial_control(settings, problem, where)
        if settings["inverse"] == "custom":
            _check_custom(settings, problem.model.n, problem.model.m, where)
        elif any(settings[k] is not None for k in ("Q", "S", "R")):
            raise ProblemError(f"{where}: Q, S, R are used only with inverse: custom")

    @staticmethod
    def _initial_control(settings: dict, problem, where: str):
        if settings["initial_control"] is None:
            return problem.initial_control
        return from_description(settings["initial_control"], problem.model.m, problem.T,
                                problem.base_dir, f"{where}.initial_control")

    def build(self) -> None:
        s, pb = self.settings, self.problem
        n, m = pb.model.n, pb.model.m
        self.custom = (_check_custom(s, n, m, "solver.settings") if s["inverse"] == "custom"
                       else None)
        self.u0 = self._initial_control(s, pb, "solver.settings")
        self.cs = CollocatedSystem(pb.model, pb.T, s["N"], scheme(s["degree"], s["nodes"]))
        self.inverse = FORMULATIONS[s["formulation"]](self.cs)

    def _variation(self, x, Z, U, e):
        lin = self.cs.linearise(x, Z, U)
        Q, S, R = weights(self.settings["inverse"], lin["A"], lin["B"], self.custom)
        return self.inverse(lin, Q, S, R, e, self.settings["damping"])

    def plan(self) -> PlanOutcome:
        s, pb, cs = self.settings, self.problem, self.cs
        log = self.log if s["verbose"] else (lambda line: None)
        U = cs.node_values(self.u0)
        x, Z = cs.simulate(pb.q0, U)
        e = x[-1] - pb.qd
        err0 = np.linalg.norm(e)
        history = []
        status, message = Status.MAX_ITERATIONS, (f"|e| still above tol = {s['tol']:g} after "
                                             f"{s['max_iter']} steps; raise max_iter or step")
        log(f"{'iter':>4} {'|e|':>10} {'int|u|^2':>12} {'objective(15)':>14} "
            f"{'condition':>10} {'step':>6}")
        it = 0
        for it in range(s["max_iter"] + 1):
            err = float(np.linalg.norm(e))
            row = {"iteration": it, "error": err, "control_energy": cs.energy(U)}
            if not np.isfinite(err) or err > 1e6 * max(err0, 1e-300):
                status, message = Status.DIVERGED, (f"the end-point error grew to {err:.3e}; use a "
                                               f"smaller or adaptive step, or another u0")
                history.append(row)
                break
            if err <= s["tol"]:
                status, message = Status.CONVERGED, f"|e| = {err:.3e} <= tol = {s['tol']:g}"
                history.append(row)
                log(f"{it:>4} {err:>10.3e} {row['control_energy']:>12.6e}")
                break
            if it == s["max_iter"]:
                history.append(row)
                break
            var = self._variation(x, Z, U, e)
            row.update(objective=var.objective, condition=var.condition)
            if s["damping"] == 0 and var.singular_values[-1] <= pb.rank_tolerance * var.singular_values[0]:
                status = Status.SINGULAR_CONTROL
                what = ("Gram matrix of the discrete Jacobian" if s["formulation"] == "discrete"
                        else "phi12(T) of (16)")
                message = (f"singular control: the {what} has lost rank (singular values "
                           f"{', '.join(f'{v:.2e}' for v in var.singular_values)}; condition "
                           f"{var.condition:.2e} > 1/rank_tolerance) - start from another "
                           f"initial_control, or set damping > 0 to pass through")
                history.append(row)
                break
            step = s["step"]
            while True:
                U_new = U - step * var.V
                x_new, Z_new = cs.simulate(pb.q0, U_new)
                e_new = x_new[-1] - pb.qd
                if not s["adaptive"] or np.linalg.norm(e_new) < err or step < 1e-6:
                    break
                step /= 2
            row["step"] = step
            history.append(row)
            log(f"{it:>4} {err:>10.3e} {row['control_energy']:>12.6e} {var.objective:>14.6e} "
                f"{var.condition:>10.3e} {step:>6.3g}")
            if s["adaptive"] and not np.linalg.norm(e_new) < err:
                status, message = Status.STALLED, (f"no step down to {step:.1e} reduces |e| = "
                                              f"{err:.3e}; try another initial_control or damping")
                break
            U, x, Z, e = U_new, x_new, Z_new, e_new
        control = cs.control(U)
        return PlanOutcome(status, message, control, it, history,
                           float(np.linalg.norm(e)), {"initial_control": self.u0.to_dict()})
