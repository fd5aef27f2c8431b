"""Seeded pseudo-random probe points for the checks made when a model is read: a block of
A(q) that must be invertible somewhere, an expression that must not vanish, a declared
inverse that must invert, the scale of a domain expression.

Drawn by Python's own Mersenne Twister (``random``, already imported by the standard
library's ``tempfile``) rather than ``numpy.random``, whose import is some 15 ms of every
command (issue 22); the same points on every platform for a seed.
"""

from __future__ import annotations

import random

import numpy as np


def probe_points(seed: int, count: int, n: int, low: float, high: float) -> np.ndarray:
    """``count`` points drawn uniformly from [low, high]^n, shape (n, count): one point per
    column, as a CasADi function of an (n, 1) input evaluates them all in one call."""
    rng = random.Random(seed)
    return np.array([[rng.uniform(low, high) for _ in range(n)] for _ in range(count)],
                    dtype=float).reshape(count, n).T
