"""Clearance between convex shapes: the exact signed distance verification checks, and the
smooth, conservative form planners use.

A shape is the convex hull of a few points inflated by a radius (:class:`Hull`): a circle or
sphere is its centre and radius, a capsule the two ends of its segment and its radius, a box
or convex polygon its corners (radius 0).  The clearance of two shapes is the distance
between their hulls minus both radii; where the hulls overlap it is minus the overlap along
the best separating axis (the penetration depth of two convex polygons) minus the radii.

Exact (:func:`exact_clearance`): the distance between two disjoint convex hulls is attained
between a corner of one and an edge of the other, so it is the least point-to-segment
distance over those pairs, each with the projection clamped to the segment; whether the
hulls are disjoint is decided by the separating-axis theorem (the hulls' edge normals, and
the directions of degenerate hulls: a segment's own direction).  Written with ``fmin``,
``fmax`` and ``if_else``: exact, piecewise smooth, for verification, never for an NLP.

Smooth (:func:`smooth_clearance`), which is never positive where the exact clearance is not
(conservative), in one of two forms:

* a point against a point or a segment (circle or sphere against circle, sphere or capsule):
  the squared distance to the segment minus the squared sum of the radii, the projection
  clamped by ``fmin``/``fmax``.  It is exact, and C^1 although the clamp is not: the squared
  distance to a convex set is continuously differentiable (Danskin's theorem, gradient
  2 (p - projection)).  A smooth clamp was not used because it moves the projection off the
  nearest point and so *overestimates* the distance: not conservative.
* otherwise (a box or polygon involved) the separating-axis form: for each axis n of either
  hull the gap between the projections, min_j n.b_j - max_i n.a_i (and with the hulls
  swapped), each inner minimum and maximum replaced by a log-sum-exp bound that errs to the
  safe side, and the largest gap by a log-sum-exp lower bound.  A gap along any unit axis
  is a lower bound of the distance (projection is 1-Lipschitz), so the form is conservative;
  its over-approximation is that corners are square: a circle passing a polygon's corner
  must clear the corner's two edge lines by its radius (at most (sqrt 2 - 1) r more than
  needed at a right angle), plus at most ln(k)/SHARPNESS per soft bound over k values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import casadi as ca

SHARPNESS = 400.0
"""beta of the soft bounds, per unit of length: a soft maximum of k values is within
ln(k)/beta of the true one (1.7e-3 for k = 2, 6.2e-3 for k = 12 at beta = 400 per metre)."""
TINY = 1e-18


@dataclass(frozen=True)
class Hull:
    """The convex hull of ``points`` (columns of 2 or 3 coordinates, SX or numbers; a
    polygon's corners in order around it) inflated by ``radius``."""
    points: tuple
    radius: Any = 0.0
    normals: tuple | None = None
    """The unit normals of its edges, where known without the antiparallel ones (a box's
    two directions): the same test with fewer axes."""

    @property
    def dimension(self) -> int:
        return int(ca.SX(self.points[0]).numel())

    def edges(self) -> list[tuple]:
        """The edges (a, b); a point is one degenerate edge (p, p), a segment one edge."""
        p, k = [ca.SX(x) for x in self.points], len(self.points)
        if k <= 2:
            return [(p[0], p[-1])]
        return [(p[i], p[(i + 1) % k]) for i in range(k)]

    def axes(self) -> list:
        """Unit normals of the edges of a planar hull (and a segment's direction): the
        separating-axis candidates it contributes."""
        if len(self.points) == 1 or self.dimension != 2:
            return []
        if self.normals is not None:
            return [ca.SX(n) for n in self.normals]
        out = []
        for a, b in self.edges():
            e = b - a
            length = ca.sqrt(ca.dot(e, e))
            out.append(ca.vertcat(-e[1], e[0]) / length)
            if len(self.points) == 2:
                out.append(e / length)
        return out


def lowest(values: Sequence) -> Any:
    """The minimum of a list (hard: ``fmin``)."""
    out = values[0]
    for v in values[1:]:
        out = ca.fmin(out, v)
    return out


def highest(values: Sequence) -> Any:
    """The maximum of a list (hard: ``fmax``)."""
    out = values[0]
    for v in values[1:]:
        out = ca.fmax(out, v)
    return out


def soft_max_above(values: Sequence, beta: float = SHARPNESS) -> Any:
    """(1/beta) ln sum exp(beta v_i) >= max v_i (by at most ln(k)/beta); shifted by the
    hard maximum, so it cannot overflow (the shift cancels in value and derivatives)."""
    if len(values) == 1:
        return values[0]
    top = highest(values)
    return top + ca.log(sum(ca.exp(beta * (v - top)) for v in values)) / beta


def soft_max_below(values: Sequence, beta: float = SHARPNESS) -> Any:
    """(1/beta) ln mean exp(beta v_i) <= max v_i (by at most ln(k)/beta)."""
    if len(values) == 1:
        return values[0]
    return soft_max_above(values, beta) - ca.log(len(values)) / beta


def soft_min_below(values: Sequence, beta: float = SHARPNESS) -> Any:
    """-(1/beta) ln sum exp(-beta v_i) <= min v_i (by at most ln(k)/beta)."""
    return -soft_max_above([-v for v in values], beta)


def nearest_on_segment(p, a, b):
    """The point of the segment [a, b] nearest to p (the projection clamped to it)."""
    e = b - a
    t = ca.fmin(ca.fmax(ca.dot(p - a, e) / ca.fmax(ca.dot(e, e), TINY), 0.0), 1.0)
    return a + t * e


def point_segment_distance(p, a, b):
    """|p - nearest point of [a, b]| (exact)."""
    d = p - nearest_on_segment(p, a, b)
    return ca.sqrt(ca.dot(d, d))


def _gaps(A: Hull, B: Hull, low, high) -> list:
    """Gaps between the projections of A and B on every separating-axis candidate, both
    ways round; ``low`` and ``high`` take the minimum and maximum of projections."""
    out = []
    for n in A.axes() + B.axes():
        pa = [ca.dot(n, ca.SX(p)) for p in A.points]
        pb = [ca.dot(n, ca.SX(p)) for p in B.points]
        out += [low(pb) - high(pa), low(pa) - high(pb)]
    return out


def exact_clearance(A: Hull, B: Hull):
    """Distance between the hulls minus both radii; where they overlap, the largest
    separating-axis gap (minus the penetration depth) minus the radii.  Planar hulls of
    any size; in space, one of them must have at most two points (a sphere or capsule
    against a sphere)."""
    pairs = [(ca.SX(p), a, b) for p in A.points for a, b in B.edges()]
    pairs += [(ca.SX(p), a, b) for p in B.points for a, b in A.edges()]
    distance = lowest([point_segment_distance(p, a, b) for p, a, b in pairs])
    gaps = _gaps(A, B, lowest, highest)
    core = ca.if_else(highest(gaps) > 0, distance, highest(gaps)) if gaps else distance
    return core - A.radius - B.radius


def smooth_clearance(A: Hull, B: Hull, beta: float = SHARPNESS):
    """A smooth g with g > 0 only where :func:`exact_clearance` > 0 (see the module
    docstring for the two forms and their over-approximation)."""
    small, other = (A, B) if len(A.points) <= len(B.points) else (B, A)
    if len(small.points) == 1 and len(other.points) <= 2:
        a, b = other.edges()[0]
        p = ca.SX(small.points[0])
        d = p - nearest_on_segment(p, a, b)
        return ca.dot(d, d) - (A.radius + B.radius) ** 2
    gaps = _gaps(A, B, lambda v: soft_min_below(v, beta), lambda v: soft_max_above(v, beta))
    return soft_max_below(gaps, beta) - A.radius - B.radius


__all__ = ["Hull", "SHARPNESS", "exact_clearance", "smooth_clearance", "point_segment_distance",
           "soft_max_above", "soft_max_below", "soft_min_below"]
