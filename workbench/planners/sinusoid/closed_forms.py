"""Closed-form sinusoidal steering of the Pfaff-Darboux form (25) (Murray-Sastry style).

With w = z1 - t the drift of (25) disappears:  w' = z2 v2,  z2' = v1,  z3' = v2,  a
chained system.  The inputs

    v2(t) = a0 + a sin(omega t),   v1(t) = b0 + b cos(omega t),   omega = 2 pi k / T,

integrate in closed form (``path``).  At t = T the sinusoids of z2 and z3 vanish, so
a0 = dz3/T and b0 = dz2/T, and

    dw = z2(0) a0 T + b0 a0 T^2/2 + (a T/omega)(b/2 - b0),

which fixes the product a (b/2 - b0) = ``rhs``; the split between a and b, the
harmonic k and the signs are free (:func:`amplitudes`).

The same formulas steer the driftless chained form of order 3 (Murray & Sastry),
x1' = u1, x2' = u2, x3' = x2 u1: it *is* the system in (w, z2, z3) with w = x3,
z2 = x2, z3 = x1, v1 = u2, v2 = u1.  ``drift`` is 1 for (25) and 0 for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Sinusoid:
    """The input (v1, v2) of the module docstring."""
    a0: float
    a: float
    b0: float
    b: float
    omega: float

    def as_vector(self) -> np.ndarray:
        return np.array([self.a0, self.a, self.b0, self.b, self.omega])


def endpoint_constraint(z0: np.ndarray, zd: np.ndarray, T: float, drift: float = 1.0):
    """(a0, b0, c) with c = a (b/2 - b0) * T / omega the remaining condition of the endpoint."""
    a0 = (zd[2] - z0[2]) / T
    b0 = (zd[1] - z0[1]) / T
    dw = (zd[0] - drift * T) - z0[0]
    c = dw - z0[1] * a0 * T - b0 * a0 * T ** 2 / 2
    return a0, b0, c


def amplitudes(z0, zd, T: float, k: int, a: float | np.ndarray, drift: float = 1.0):
    """The b that completes a given amplitude a of v2 for harmonic k (a != 0)."""
    a0, b0, c = endpoint_constraint(np.asarray(z0), np.asarray(zd), T, drift)
    omega = 2 * np.pi * k / T
    return a0, b0, 2 * (b0 + c * omega / (T * np.asarray(a))), omega


def path(t, theta, z0, lib=ca, drift: float = 1.0):
    """z(t) and v(t) of (25) under the sinusoid ``theta`` = (a0, a, b0, b, omega), from z0
    (with ``drift`` 0: the chained form in the order (w, z2, z3)).

    ``lib`` is :mod:`casadi` (SX expressions) or :mod:`numpy` (arrays broadcast over t).
    Returns the tuples (z1, z2, z3) and (v1, v2).
    """
    a0, a, b0, b, om = (theta[i] for i in range(5))
    s, c = lib.sin(om * t), lib.cos(om * t)
    z2 = z0[1] + b0 * t + b / om * s
    z3 = z0[2] + a0 * t + a / om * (1 - c)
    w = (z0[0] + z0[1] * a0 * t + z0[1] * a * (1 - c) / om + b0 * a0 * t ** 2 / 2
         + b0 * a * (s / om ** 2 - t * c / om) + b * a0 / om ** 2 * (1 - c)
         + a * b / om * (t / 2 - lib.sin(2 * om * t) / (4 * om)))
    return (w + drift * t, z2, z3), (b0 + b * c, a0 + a * s)
