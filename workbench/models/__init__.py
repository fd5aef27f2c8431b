"""Model registry: the names a problem file may give under ``model.name``."""

from __future__ import annotations

from typing import Callable

from ..errors import ModelError
from .base import ControlAffineSystem, from_pfaffian
from .normal_forms import martinet, pfaff_darboux
from .src_manipulator import joint_model, reduced_model

MODELS: dict[str, Callable[[], ControlAffineSystem]] = {
    "src_manipulator": joint_model,
    "src_reduced": reduced_model,
    "pfaff_darboux": pfaff_darboux,
    "martinet": martinet,
}


def build_model(name: str, parameters: dict | None = None) -> ControlAffineSystem:
    """Build a registered model and apply parameter overrides."""
    if name not in MODELS:
        raise ModelError(f"unknown model {name!r} (known: {', '.join(MODELS)})")
    model = MODELS[name]()
    return model.with_parameters(parameters) if parameters else model


__all__ = ["ControlAffineSystem", "from_pfaffian", "MODELS", "build_model"]
