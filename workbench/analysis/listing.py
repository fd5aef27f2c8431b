"""``nhplan models`` without a name: the model library, one block per model.

Apart from :mod:`workbench.analysis.describe` (one model's equations through SymPy), so that
listing the library does not import SymPy.
"""

from __future__ import annotations

from ..models import build_model, library


def listing() -> str:
    """One block per library model: name, description, states, controls, parameters."""
    lines = []
    for name in library():
        m = build_model(name)
        params = ", ".join(f"{k} = {v:g}" for k, v in m.parameter_values.items()) or "none"
        lines += [f"{name}: {m.description}",
                  f"    states ({m.n}): {', '.join(m.state_names)}",
                  f"    controls ({m.m}): {', '.join(m.control_names)}",
                  f"    parameters: {params}"]
    return "\n".join(lines)
