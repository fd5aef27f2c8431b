"""Planners, registered by the name a problem file gives under ``solver.name``."""

from .base import PLANNERS, PlanOutcome, Planner, planner_class, register
from . import ipopt, lji, sinusoid  # noqa: F401  (register "ipopt", "lji", "sinusoid")

__all__ = ["PLANNERS", "PlanOutcome", "Planner", "planner_class", "register"]
