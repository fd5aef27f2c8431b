"""The statuses every planner reports, each with whether it is a success and its remedy.

A status is a ``str`` (its value, e.g. ``"solved"``), so result files, tables and
comparisons with plain strings keep working; ``status.success`` and ``status.remedy``
say what it means.  Planners never invent statuses: a new way to fail is a new member.
"""

from __future__ import annotations

import enum


class Status(str, enum.Enum):
    """Outcome of a planning attempt (``PlanResult.status``)."""

    def __new__(cls, value: str, success: bool, remedy: str):
        member = str.__new__(cls, value)
        member._value_ = value
        member.success = success
        member.remedy = remedy
        return member

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    SOLVED = ("solved", True, "")
    CONVERGED = ("converged", True, "")
    NOT_VERIFIED = ("not_verified", False,
                    "refine the planner's discretisation, or loosen 'tolerance'")
    NOT_APPLICABLE = ("not_applicable", False, "choose a planner that applies to this model")
    TIME_LIMIT = ("time_limit", False,
                  "raise the planner's time_limit, or start from a better initial guess")
    MAX_ITERATIONS = ("max_iterations", False,
                      "raise max_iter, or start from another initial control or guess")
    DIVERGED = ("diverged", False, "start from another initial control")
    STALLED = ("stalled", False, "start from another initial control, or set damping > 0")
    SINGULAR_CONTROL = ("singular_control", False,
                        "start from another initial_control, or set damping > 0 to pass "
                        "through the singular control")
    CHART_BOUNDARY = ("chart_boundary", False,
                      "use the lji or ipopt planner, or split the task at the boundary")
    INFEASIBLE = ("infeasible", False,
                  "loosen the bounds or constraints, or start from another planner's plan "
                  "(initial_guess)")
    RESTORATION_FAILED = ("restoration_failed", False,
                          "start from another planner's plan (initial_guess), or refine N")
    SOLVER_ERROR = ("solver_error", False,
                    "the NLP solver stopped on an internal error; try another initial guess")


__all__ = ["Status"]
