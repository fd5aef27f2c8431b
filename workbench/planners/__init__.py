"""Planners, registered by the name a problem file gives under ``solver.name``."""

from .base import PLANNERS, PlanOutcome, PlanResult, Planner, planner_class, register, solve
from . import ipopt, lji, sinusoid  # noqa: F401  (register "ipopt", "lji", "sinusoid")

__all__ = ["PLANNERS", "PlanOutcome", "PlanResult", "Planner", "planner_class", "register", "solve"]
