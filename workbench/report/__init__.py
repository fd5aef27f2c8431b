"""Figures and comparison reports: results in, matplotlib figures and HTML/Markdown out.

For notebooks, each ``plot_*`` function takes one result or a list of results and an
optional ``ax=`` (an Axes, or one per panel), and returns its axes::

    from workbench.report import plot_states, plot_robot
    axes = plot_states([ipopt_result, lji_result])
    plot_robot(lji_result)
"""

from .plots import (plot_controls, plot_energy_history, plot_homotopy_error,
                    plot_orientation, plot_path, plot_robot, plot_states)
from .style import planner_style

__all__ = ["plot_controls", "plot_energy_history", "plot_homotopy_error", "plot_orientation",
           "plot_path", "plot_robot", "plot_states", "planner_style"]
