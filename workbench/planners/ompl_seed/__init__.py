"""Sampling-based seeds: OMPL's collision-free path in the path space (:mod:`.path`),
tracked into an initial control (:mod:`.seed`) that a local planner repairs
(:mod:`.planner`, ``solver: ompl_seed``)."""

from . import planner  # noqa: F401  (registers ompl_seed)
