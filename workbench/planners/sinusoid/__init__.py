"""The sinusoid planner on a normal form: the planner (:mod:`.planner`), the closed forms of
§4.3 (:mod:`.closed_forms`) and SX Functions replayed with numpy for its search
(:mod:`.vectorized`)."""

from .planner import SinusoidPlanner

__all__ = ["SinusoidPlanner"]
