"""Model registry: the names a problem file may give under ``model.name``."""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

from ..errors import ModelError
from .base import ControlAffineSystem, from_pfaffian
from .normal_forms import martinet, pfaff_darboux
from .src_manipulator import joint_model, printed_model, reduced_model

MODELS: dict[str, Callable[[], ControlAffineSystem]] = {
    "src_manipulator": joint_model,
    "src_reduced": reduced_model,
    "pfaff_darboux": pfaff_darboux,
    "martinet": martinet,
    "src_printed_21": printed_model,
}


@lru_cache(maxsize=32)
def feedback_to(model: ControlAffineSystem, normal_form: str):
    """The feedback a model declares to a normal form, or None.

    Declared: src_reduced -> pfaff_darboux by (27); src_manipulator -> pfaff_darboux by
    (22) then (27); every normal form to itself.
    """
    from .feedback import compose, identity
    from . import src_manipulator as src
    if model.name == normal_form:
        return identity(model)
    if normal_form != "pfaff_darboux":
        return None
    pd = pfaff_darboux()
    if model.name == "src_reduced":
        return src.feedback_27(model, pd)
    if model.name == "src_manipulator":
        reduced = reduced_model().with_parameters(model.parameter_values)
        return compose(src.feedback_22(model, reduced), src.feedback_27(reduced, pd),
                       "(27) o (22)")
    return None


def build_model(name: str, parameters: dict | None = None) -> ControlAffineSystem:
    """Build a registered model and apply parameter overrides."""
    if name not in MODELS:
        raise ModelError(f"unknown model {name!r} (known: {', '.join(MODELS)})")
    model = MODELS[name]()
    return model.with_parameters(parameters) if parameters else model


__all__ = ["ControlAffineSystem", "from_pfaffian", "MODELS", "build_model", "feedback_to"]
