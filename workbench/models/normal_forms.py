"""The normal forms of §4.3 as models in their own right."""

from __future__ import annotations

import casadi as ca

from .base import ControlAffineSystem, symbols

NORMAL_FORM_STATES = ("z1", "z2", "z3")
NORMAL_FORM_CONTROLS = ("v1", "v2")


def _normal_form(name: str, power: int, description: str) -> ControlAffineSystem:
    z = symbols(NORMAL_FORM_STATES)
    v = symbols(NORMAL_FORM_CONTROLS)
    f = ca.vertcat(1, 0, 0)
    G = ca.vertcat(ca.horzcat(0, z[1] ** power), ca.horzcat(1, 0), ca.horzcat(0, 1))
    return ControlAffineSystem(name, z, v, f, G, NORMAL_FORM_STATES, NORMAL_FORM_CONTROLS,
                               description=description)


def pfaff_darboux() -> ControlAffineSystem:
    """Pfaff-Darboux form (25): z1' = 1 + z2 v2, z2' = v1, z3' = v2."""
    return _normal_form("pfaff_darboux", 1, "Pfaff-Darboux normal form (25)")


def martinet() -> ControlAffineSystem:
    """Martinet form (26): z1' = 1 + z2^2 v2, z2' = v1, z3' = v2."""
    return _normal_form("martinet", 2, "Martinet normal form (26)")
