"""The free-floating SRC space manipulator (paper §4.1-4.2).

Everything here is derived from the Lagrangian (19) with symbolic parameters:
the angular-momentum constraint (21) is obtained as dL/dphi' = p, not typed in.
(The printed coefficient of theta1' in (21), D + E + F cos theta2, is wrong; the
derivative gives D + E + 2F cos theta2.  :func:`printed_momentum_constraint`
keeps the printed form only so that tests and ``nhplan check`` can flag it.)

Default parameters: the SRC arm values used by a public implementation of the same
model (see shared/seed/NOTES.md): M = 60.017, m1 = 4.5, m2 = 1.5, l1 = 0.619,
l2 = 0.6, d1 = 0.313, d2 = 0.287, Ib = 2.384 (SI units), and the conserved angular
momentum p = 0.02 of §4.4.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import ControlAffineSystem, from_pfaffian, parameter_symbols, symbols

DEFAULT_PARAMETERS = {
    "M": 60.017, "m1": 4.5, "m2": 1.5,
    "l1": 0.619, "l2": 0.6, "d1": 0.313, "d2": 0.287,
    "Ib": 2.384, "p": 0.02,
}
JOINT_STATES = ("phi", "theta1", "theta2")
SIGNS = {**{k: "positive" for k in DEFAULT_PARAMETERS if k != "p"}, "p": "nonzero",
         "D": "positive", "E": "positive", "F": "positive", "mc": "positive"}
REDUCED_STATES = ("alpha", "beta", "theta2")


class SRCSymbols:
    """Symbolic parameters of the SRC manipulator and the coefficients (20)."""

    def __init__(self):
        self.names = tuple(DEFAULT_PARAMETERS)
        self.vector = parameter_symbols(self.names)
        s = {n: self.vector[i] for i, n in enumerate(self.names)}
        self.__dict__.update(s)
        M, m1, m2, l1, d1, d2 = s["M"], s["m1"], s["m2"], s["l1"], s["d1"], s["d2"]
        mc = M + m1 + m2
        self.mc = mc
        self.D = (m1 * m2 * (l1 - d1) ** 2 + M * (m1 * d1 ** 2 + m2 * l1 ** 2)) / mc   # (20)
        self.E = (M + m1) * m2 * d2 ** 2 / mc                                           # (20)
        self.F = (m1 * m2 * (l1 - d1) * d2 + M * m2 * l1 * d2) / mc                     # (20)
        self.named = {"D": self.D, "E": self.E, "F": self.F, "mc": mc}


SYMBOLS = SRCSymbols()
"""The parameter symbols shared by every SRC model, so their expressions can be compared."""


def lagrangian(P: SRCSymbols = SYMBOLS):
    """The Lagrangian (19) as an SX expression.

    Returns ``(L, q, qdot)`` with q = (x, y, phi, theta1, theta2), x, y the centre of mass.
    """
    q = symbols(("x", "y", "phi", "theta1", "theta2"))
    qd = symbols(("dx", "dy", "dphi", "dtheta1", "dtheta2"))
    dx, dy, dphi, dth1, dth2 = (qd[i] for i in range(5))
    th2 = q[4]
    w1 = dphi + dth1              # angular velocity of link 1
    w12 = dphi + dth1 + dth2      # angular velocity of link 2
    L = (0.5 * P.mc * (dx ** 2 + dy ** 2) + 0.5 * P.Ib * dphi ** 2 + 0.5 * P.D * w1 ** 2
         + 0.5 * P.E * w12 ** 2 + P.F * ca.cos(th2) * w1 * w12)
    return L, q, qd


def momentum_constraint(P: SRCSymbols = SYMBOLS):
    """The angular-momentum constraint dL/dphi' = p, derived from (19).

    Returns ``(A, b, q)`` with A(q) q' = b of eq. (1), q = (phi, theta1, theta2),
    A of shape (1, 3): the coefficients K, M, N of (21) as they really are.
    """
    L, q5, qd5 = lagrangian(P)
    momentum = ca.gradient(L, qd5[2])
    angular = [2, 3, 4]
    A = ca.simplify(ca.jacobian(momentum, qd5[angular]))
    # The momentum is linear in the velocities and independent of x, y, phi.
    q = q5[angular]
    return A, ca.SX(P.p), q


def printed_momentum_constraint(q: ca.SX, P: SRCSymbols = SYMBOLS) -> ca.SX:
    """The coefficients (K, M, N) of (21) as printed in the paper (M is wrong)."""
    c2 = ca.cos(q[2])
    return ca.horzcat(P.Ib + P.D + P.E + 2 * P.F * c2, P.D + P.E + P.F * c2, P.E + P.F * c2)


def end_effector(theta1, theta2, P: SRCSymbols = SYMBOLS):
    """End-effector position (x_e, y_e) in the base frame (§4.4)."""
    return (P.l1 * ca.cos(theta1) + P.l2 * ca.cos(theta1 + theta2),
            P.l1 * ca.sin(theta1) + P.l2 * ca.sin(theta1 + theta2))


def to_reduced(q: ca.SX, P: SRCSymbols = SYMBOLS) -> ca.SX:
    """The change of coordinates (22): (phi, theta1, theta2) -> (alpha, beta, theta2)."""
    phi, th1, th2 = q[0], q[1], q[2]
    alpha = (P.Ib + P.D + P.E) * phi + (P.D + P.E) * th1 + P.E * th2 + P.F * ca.sin(th2)
    return ca.vertcat(alpha, phi + th1, th2)


def to_joint(z: ca.SX, P: SRCSymbols = SYMBOLS) -> ca.SX:
    """Inverse of (22): (alpha, beta, theta2) -> (phi, theta1, theta2).

    From (22), alpha = Ib phi + (D + E) beta + E theta2 + F sin theta2.
    """
    alpha, beta, th2 = z[0], z[1], z[2]
    phi = (alpha - (P.D + P.E) * beta - P.E * th2 - P.F * ca.sin(th2)) / P.Ib
    return ca.vertcat(phi, beta - phi, th2)


def joint_model(P: SRCSymbols = SYMBOLS) -> ControlAffineSystem:
    """Associated system of (21) in (phi, theta1, theta2), controls the joint velocities."""
    A, b, q = momentum_constraint(P)
    xe, ye = end_effector(q[1], q[2], P)
    red = to_reduced(q, P)
    return from_pfaffian(
        "src_manipulator", q, A, b, actuated=[1, 2],
        control_names=("dtheta1", "dtheta2"), state_names=JOINT_STATES,
        params=P.vector, parameter_values=DEFAULT_PARAMETERS,
        description="SRC free-floating manipulator, joint coordinates (phi, theta1, theta2)",
        outputs={"x_e": xe, "y_e": ye, "alpha": red[0], "beta": red[1]}, named=P.named,
        signs=SIGNS, angles=JOINT_STATES, roles={"path": ("x_e", "y_e"), "orientation": "phi"})


def printed_model(P: SRCSymbols = SYMBOLS) -> ControlAffineSystem:
    """The associated system of (21) *as printed* (coefficient of theta1' D + E + F cos theta2).

    It is wrong; it exists so that ``nhplan check`` can show that (22) does not carry it
    into (23).
    """
    q = symbols(JOINT_STATES)
    return from_pfaffian(
        "src_printed_21", q, printed_momentum_constraint(q, P), ca.SX(P.p), actuated=[1, 2],
        control_names=("dtheta1", "dtheta2"), state_names=JOINT_STATES, params=P.vector,
        parameter_values=DEFAULT_PARAMETERS,
        description="SRC manipulator with the printed (wrong) constraint (21); for checks only",
        named=P.named, signs=SIGNS)


def reduced_model(P: SRCSymbols = SYMBOLS) -> ControlAffineSystem:
    """The associated system (23) in (alpha, beta, theta2), controls u1 = beta', u2 = theta2'."""
    z = symbols(REDUCED_STATES)
    u = symbols(("dbeta", "dtheta2"))
    c2 = ca.cos(z[2])
    f = ca.vertcat(P.p, 0, 0)
    G = ca.vertcat(ca.horzcat(-2 * P.F * c2, 0), ca.horzcat(1, 0), ca.horzcat(0, 1))
    q = to_joint(z, P)
    xe, ye = end_effector(q[1], q[2], P)
    return ControlAffineSystem(
        name="src_reduced", q=z, u=u, f_sym=f, G_sym=G, state_names=REDUCED_STATES,
        control_names=("dbeta", "dtheta2"), params=P.vector,
        parameter_values=dict(DEFAULT_PARAMETERS),
        description="SRC manipulator in the coordinates (alpha, beta, theta2) of (22), system (23)",
        outputs={"x_e": xe, "y_e": ye, "phi": q[0], "theta1": q[1]}, named=P.named, signs=SIGNS,
        roles={"path": ("x_e", "y_e"), "orientation": "phi"})


def feedback_22(source: ControlAffineSystem, target: ControlAffineSystem, P: SRCSymbols = SYMBOLS):
    """The change of coordinates (22) as a feedback from the joint system to (23).

    The input transformation is the one (22) induces (joint velocities from u1 = beta',
    u2 = theta2'); (22) is a global diffeomorphism, so there is a single chart.
    """
    from .feedback import Feedback, induced_inputs
    phi = to_reduced(source.q, P)
    alpha, beta = induced_inputs(source, target, phi)
    return Feedback("(22)", source, target, phi, alpha, beta, to_joint(target.q, P))


def feedback_27(source: ControlAffineSystem, target: ControlAffineSystem, P: SRCSymbols = SYMBOLS):
    """The feedback (27) from (23) to the Pfaff-Darboux form (25), valid where sin theta2 != 0.

    z1 = alpha/p, z2 = 2F cos theta2, z3 = -beta/p, u1 = -p v2, u2 = -v1 / (2F sin theta2).
    Its inverse needs a chart: theta2 = 2 pi j + s arccos(z2 / 2F) with s = sign(sin theta2).
    """
    from .feedback import Feedback
    alpha, beta, th2 = source.q[0], source.q[1], source.q[2]
    z = target.q
    phi = ca.vertcat(alpha / P.p, 2 * P.F * ca.cos(th2), -beta / P.p)
    a = ca.SX.zeros(2, 1)
    b = ca.vertcat(ca.horzcat(0, -P.p), ca.horzcat(-1 / (2 * P.F * ca.sin(th2)), 0))
    s, j = ca.SX.sym("s"), ca.SX.sym("j")
    inverse = ca.vertcat(P.p * z[0], -P.p * z[2], 2 * np.pi * j + s * ca.acos(z[1] / (2 * P.F)))
    # s = sign(sin theta2); j = the nearest whole number of turns (theta2 - s acos(.) = 2 pi j)
    chart_q = ca.vertcat(ca.sign(ca.sin(th2)), ca.floor(th2 / (2 * np.pi) + 0.5))
    return Feedback("(27)", source, target, phi, a, b, inverse, ca.vertcat(s, j), chart_q,
                    1 - (z[1] / (2 * P.F)) ** 2, "sin(theta2) != 0, i.e. |z2| < 2F",
                    ca.sin(th2), "nonzero")
