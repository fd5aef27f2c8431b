"""Control functions u(.) on [0, T]: the "configurations" of the robot (§2).

A :class:`Control` is a list of segments on breakpoints 0 = t_0 < ... < t_S = T.
On segment k the control is ``function(t, params[k])``, a CasADi Function of the
global time t and the segment's parameter vector.  This single form covers
piecewise polynomials (planner grids), truncated Fourier series and closed-form
signals (sinusoids mapped through a feedback); integrators restart at every
breakpoint, so discontinuities between segments cost no accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb

import casadi as ca
import numpy as np


@dataclass(frozen=True, eq=False)
class Control:
    """A control function u: [0, T] -> R^m given segment by segment.

    Attributes
    ----------
    breakpoints : ndarray, shape (S + 1,)
    params : ndarray, shape (S, P)
        Parameters of each segment.
    function : casadi.Function
        (t, p) -> u, shape (m, 1).
    kind : str
        ``piecewise_polynomial``, ``fourier`` or ``closed_form``.
    """

    breakpoints: np.ndarray
    params: np.ndarray
    function: ca.Function
    kind: str

    def __repr__(self) -> str:
        return (f"Control(kind={self.kind!r}, m={self.m}, segments={self.segments}, "
                f"T={self.T:g})")

    @property
    def T(self) -> float:
        return float(self.breakpoints[-1])

    @property
    def m(self) -> int:
        return int(self.function.size1_out(0))

    @property
    def segments(self) -> int:
        return len(self.breakpoints) - 1

    def segment_of(self, t: np.ndarray) -> np.ndarray:
        """Index of the segment holding each time (right-continuous, last one closed)."""
        idx = np.searchsorted(self.breakpoints, np.asarray(t, float), side="right") - 1
        return np.clip(idx, 0, self.segments - 1)

    def __call__(self, t) -> np.ndarray:
        """Values u(t), shape (len(t), m) for an array, (m,) for a scalar."""
        times = np.atleast_1d(np.asarray(t, float))
        seg = self.segment_of(times)
        fn = self.function.map(len(times))
        out = np.array(fn(times[None, :], self.params[seg].T)).T
        return out[0] if np.ndim(t) == 0 else out

    def energy(self, points: int = 8, weights=None) -> float:
        """The control energy  int_0^T |u(t)|^2 dt  by Gauss-Legendre quadrature, or
        int u^T R u dt with R = diag(weights).

        Exact for piecewise polynomials of degree < points; other kinds are
        integrated on 64 pieces per segment (Gauss error ~ (h/T)^16).
        """
        x, w = np.polynomial.legendre.leggauss(points)
        pieces = 1 if self.kind == "piecewise_polynomial" else 64
        grid = np.concatenate([np.linspace(a, b, pieces + 1)[:-1] for a, b in
                               zip(self.breakpoints[:-1], self.breakpoints[1:])]
                              + [self.breakpoints[-1:]])
        a, b = grid[:-1], grid[1:]
        h = b - a
        t = (a[:, None] + h[:, None] * (x[None, :] + 1) / 2).ravel()
        u = self(t).reshape(len(h), points, -1)
        r = np.ones(u.shape[2]) if weights is None else np.asarray(weights, float)
        return float(np.sum((h[:, None] / 2) * w[None, :] * np.sum(r * u ** 2, axis=2)))

    def to_dict(self) -> dict:
        """JSON-ready description.

        Piecewise polynomials are stored exactly.  Other kinds store their parameters and,
        for warm starts, ``projection``: their L2 projection onto cubics on 200 intervals.
        """
        if self.kind == "piecewise_polynomial":
            m = self.m
            coeffs = self.params[:, 2:].reshape(self.segments, -1, m)
            return {"kind": self.kind, "breakpoints": self.breakpoints.tolist(),
                    "coefficients": coeffs.tolist(),
                    "basis": "monomials in tau = (t - t_k)/(t_{k+1} - t_k), shape (N, degree+1, m)"}
        approx = project(self, np.linspace(0.0, self.T, 201), 3).to_dict()
        approx["note"] = "L2 projection onto piecewise cubics, for warm starts"
        return {"kind": self.kind, "breakpoints": self.breakpoints.tolist(),
                "params": self.params.tolist(), "projection": approx}


@lru_cache(maxsize=None)
def _tau_function(degree: int, m: int) -> ca.Function:
    """Shared by every piecewise polynomial of this degree and size, so integrators built
    for one are reused for all."""
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", 2 + (degree + 1) * m)
    t0, h = p[0], p[1]
    tau = (t - t0) / h
    coeffs = ca.reshape(p[2:], m, degree + 1)   # column j: coefficient of tau^j
    powers = ca.vertcat(*[tau ** j for j in range(degree + 1)])
    return ca.Function("u_piecewise", [t, p], [ca.mtimes(coeffs, powers)], ["t", "p"], ["u"])


@lru_cache(maxsize=16)
def bernstein_matrix(degree: int) -> np.ndarray:
    """M with b = M c: the Bernstein coefficients b of a polynomial of ``degree`` on [0, 1]
    from its monomial coefficients c (b_k = sum_j<=k binom(k, j) / binom(degree, j) c_j).

    A polynomial lies between the smallest and the largest of its Bernstein coefficients
    (they are the control points of a Bezier curve, which lies in their convex hull), so
    lo <= b_k <= hi for every k bounds it on the whole interval, exactly at degree <= 1.
    """
    M = np.zeros((degree + 1, degree + 1))
    for k in range(degree + 1):
        for j in range(k + 1):
            M[k, j] = comb(k, j) / comb(degree, j)
    return M


def piecewise_polynomial(breakpoints, coefficients) -> Control:
    """u(t) = sum_j c_{k,j} tau^j on segment k, tau = (t - t_k)/(t_{k+1} - t_k).

    Parameters
    ----------
    breakpoints : array, shape (N + 1,)
    coefficients : array, shape (N, degree + 1, m)
        ``coefficients[k, j]`` multiplies tau^j on segment k.
    """
    bp = np.asarray(breakpoints, float)
    c = np.asarray(coefficients, float)
    N, d1, m = c.shape
    h = np.diff(bp)
    # Segment parameters: [t_k, h_k, c_k0 (m values), c_k1, ...], as _tau_function reads them.
    params = np.hstack([bp[:-1, None], h[:, None], c.reshape(N, d1 * m)])
    return Control(bp, params, _tau_function(d1 - 1, m), "piecewise_polynomial")


def piecewise_constant(breakpoints, values) -> Control:
    """u(t) = values[k] on [t_k, t_{k+1}); values of shape (N, m)."""
    v = np.asarray(values, float)
    return piecewise_polynomial(breakpoints, v[:, None, :])


def fourier(T: float, constant, cosines=None, sines=None) -> Control:
    """Truncated Fourier series u_i(t) = a0_i + sum_k a_ik cos(k w t) + b_ik sin(k w t), w = 2 pi / T.

    Parameters
    ----------
    constant : array, shape (m,)
    cosines, sines : array, shape (m, K), optional
    """
    a0 = np.asarray(constant, float).reshape(-1)
    m = a0.size
    a = np.zeros((m, 0)) if cosines is None else np.asarray(cosines, float).reshape(m, -1)
    b = np.zeros((m, 0)) if sines is None else np.asarray(sines, float).reshape(m, -1)
    K = max(a.shape[1], b.shape[1])
    a = np.pad(a, ((0, 0), (0, K - a.shape[1])))
    b = np.pad(b, ((0, 0), (0, K - b.shape[1])))
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", m * (1 + 2 * K))
    P = ca.reshape(p, m, 1 + 2 * K)
    w = 2 * np.pi / T
    u = P[:, 0]
    for k in range(1, K + 1):
        u = u + P[:, k] * ca.cos(k * w * t) + P[:, K + k] * ca.sin(k * w * t)
    fn = ca.Function("u_fourier", [t, p], [u], ["t", "p"], ["u"])
    params = np.hstack([a0[:, None], a, b]).reshape(-1, order="F")[None, :]
    return Control(np.array([0.0, float(T)]), params, fn, "fourier")


def closed_form(T: float, t_sym: ca.SX, expr: ca.SX) -> Control:
    """A control given as one CasADi expression of the time symbol ``t_sym``."""
    p = ca.SX.sym("p", 0)
    fn = ca.Function("u_closed_form", [t_sym, p], [expr], ["t", "p"], ["u"])
    return Control(np.array([0.0, float(T)]), np.zeros((1, 0)), fn, "closed_form")


def project(control: Control, breakpoints, degree: int = 0, points: int = 8) -> Control:
    """L2 projection of ``control`` onto piecewise polynomials of ``degree`` on ``breakpoints``."""
    bp = np.asarray(breakpoints, float)
    x, w = np.polynomial.legendre.leggauss(points)
    tau = (x + 1) / 2
    N = len(bp) - 1
    h = np.diff(bp)
    t = (bp[:-1, None] + h[:, None] * tau[None, :]).ravel()
    u = control(t).reshape(N, points, -1)                       # (N, points, m)
    V = tau[:, None] ** np.arange(degree + 1)[None, :]          # (points, d+1)
    gram = V.T @ (w[:, None] / 2 * V)                           # Hilbert matrix
    rhs = np.einsum("pj,p,kpm->kjm", V, w / 2, u)
    coeffs = np.linalg.solve(gram, rhs.transpose(1, 0, 2).reshape(degree + 1, -1))
    return piecewise_polynomial(bp, coeffs.reshape(degree + 1, N, -1).transpose(1, 0, 2))


def from_dict(data: dict) -> Control:
    """Rebuild a control written by :meth:`Control.to_dict` (for closed-form kinds: its
    piecewise-cubic projection).  Breakpoints must start at 0 and increase strictly, and
    every number must be finite."""
    if not isinstance(data, dict):
        raise ValueError(f"expected a mapping, got {type(data).__name__}")
    if data.get("kind") != "piecewise_polynomial":
        if not isinstance(data.get("projection"), dict):
            raise ValueError(f"a control of kind {data.get('kind')!r} cannot be read back")
        data = data["projection"]
    bp = np.asarray(data["breakpoints"], float)
    c = np.asarray(data["coefficients"], float)
    if bp.ndim != 1 or bp.size < 2 or not np.all(np.isfinite(bp)) or bp[0] != 0 \
            or not np.all(np.diff(bp) > 0):
        raise ValueError("breakpoints must be finite, start at 0 and increase strictly")
    if c.ndim != 3 or c.shape[0] != bp.size - 1 or not np.all(np.isfinite(c)):
        raise ValueError("coefficients must be finite, of shape (segments, degree + 1, m)")
    return piecewise_polynomial(bp, c)


def stack(first: Control, second: Control) -> Control:
    """The control t -> (first(t), second(t)) on the union of both breakpoint sets."""
    if abs(first.T - second.T) > 1e-12 * max(1.0, first.T):
        raise ValueError("controls on different horizons cannot be stacked")
    bp = np.union1d(first.breakpoints, second.breakpoints)
    mid = 0.5 * (bp[:-1] + bp[1:])
    params = np.hstack([first.params[first.segment_of(mid)], second.params[second.segment_of(mid)]])
    t = ca.SX.sym("t")
    p1 = ca.SX.sym("p1", first.params.shape[1])
    p2 = ca.SX.sym("p2", second.params.shape[1])
    u = ca.vertcat(first.function(t, p1), second.function(t, p2))
    fn = ca.Function("u_stacked", [t, ca.vertcat(p1, p2)], [u], ["t", "p"], ["u"])
    return Control(bp, params, fn, "stacked")


def refine(control: Control, times) -> Control:
    """The same control with extra breakpoints at ``times`` (where integrators then stop)."""
    bp = np.union1d(control.breakpoints, np.clip(np.asarray(times, float), 0.0, control.T))
    mid = 0.5 * (bp[:-1] + bp[1:])
    return Control(bp, control.params[control.segment_of(mid)], control.function, control.kind)


def random_fourier(rng: np.random.Generator, T: float, scale: float, limits) -> Control:
    """A seeded random control: a constant and two harmonics per input, amplitudes uniform in
    [-scale, scale], shrunk so that |u_j| <= limits[j] everywhere (inf: no limit)."""
    m = len(limits)
    a0 = rng.uniform(-scale, scale, m)
    cos, sin = (rng.uniform(-scale, scale, (m, 2)) for _ in range(2))
    total = np.abs(a0) + np.abs(cos).sum(1) + np.abs(sin).sum(1)
    shrink = np.minimum(1.0, np.asarray(limits, float) / np.maximum(total, 1e-300))[:, None]
    return fourier(T, a0 * shrink[:, 0], cos * shrink, sin * shrink)
