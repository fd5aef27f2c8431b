"""``nhplan check --paper``: the workbench's verdict on the paper's equations and claims.

Every verdict is computed here by the tools of :mod:`workbench.analysis.equivalence` (identities
and feedback equivalences) and :mod:`workbench.dynamics.jacobian` (Gram-matrix rank); nothing is
typed in.  ``expected`` records what the verdict was when this report was written, so
that ``nhplan check --paper`` fails (exit 1) when a result changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..dynamics import controls
from .equivalence import (Verdict, builtin_equivalence_files, check_equivalence, decide,
                          load_equivalence)
from ..dynamics.jacobian import gram_verdict
from ..models import build_model, feedback_to
from ..models import src_manipulator as src

T = 20.0
Q0 = np.array([0.0, 0.0, np.pi / 8])          # the start of §4.4 in (phi, theta1, theta2)


@dataclass
class Row:
    item: str
    claim: str
    verdict: Verdict
    expected: str

    @property
    def as_expected(self) -> bool:
        return self.verdict.verdict == self.expected


def _box_sampler(n: int, lo: float = -3.0, hi: float = 3.0):
    return lambda rng: rng.uniform(lo, hi, n)


def momentum_rows() -> list[Row]:
    """(21) against dL/dphi' of (19), coefficient by coefficient."""
    model = build_model("src_manipulator")
    A, _, q = src.momentum_constraint()
    A = ca.substitute(A, q, model.q)
    printed = src.printed_momentum_constraint(model.q)
    rows = []
    for i, (name, text) in enumerate((("K", "Ib + D + E + 2F cos theta2"),
                                      ("M", "D + E + F cos theta2"),
                                      ("N", "E + F cos theta2"))):
        velocity = ("phi'", "theta1'", "theta2'")[i]
        verdict = decide(A[0, i] - printed[0, i], model, _box_sampler(3))
        rows.append(Row("(21)", f"the coefficient {name}(theta2) of {velocity} in dL/dphi' = p "
                        f"is {text}", verdict, "refuted" if name == "M" else "proved"))
    return rows


def equivalence_rows() -> list[Row]:
    rows = []
    for path in builtin_equivalence_files():
        eq = load_equivalence(path)
        report = check_equivalence(eq)
        v = report.residual
        evidence = f"{v.evidence}; det dphi/dq = {report.det_phi}, det beta = {report.det_beta}"
        if report.degenerates:
            evidence += f"; degenerates where {report.degenerates}"
        rows.append(Row(eq.paper or eq.name, f"{eq.description} [{path.name}]",
                        Verdict(v.verdict, evidence, v.max_residual, v.points, v.counterexample),
                        eq.expect or v.verdict))
    return rows


def slji_rows() -> list[Row]:
    """§3.3: Q - S R^-1 S^T for Q = A^T A, S = A^T B, R = B^T B, along (23) with any u."""
    model = build_model("src_reduced")
    A = ca.jacobian(model.f_sym + ca.mtimes(model.G_sym, model.u), model.q)
    B = model.G_sym
    Q, S, R = ca.mtimes(A.T, A), ca.mtimes(A.T, B), ca.mtimes(B.T, B)
    schur = Q - ca.mtimes(S, ca.mtimes(ca.inv(R), S.T))
    projector = ca.SX.eye(model.n) - ca.mtimes(B, ca.mtimes(ca.inv(R), B.T))
    sample = _box_sampler(3)
    return [
        Row("§3.3", "with Q = A^T A, S = A^T B, R = B^T B the identity Q - S R^-1 S^T = 0 holds "
            "(checked on (23), any control u)", decide(schur, model, sample), "refuted"),
        Row("§3.3", "instead Q - S R^-1 S^T = A^T (I - B (B^T B)^-1 B^T) A, positive "
            "semidefinite and non-zero wherever A has a part outside range B",
            decide(schur - ca.mtimes(A.T, ca.mtimes(projector, A)), model, sample), "proved"),
    ]


def _gram(name, u, q0, expect_regular: bool, claim: str, item: str) -> Row:
    model = build_model(name)
    g = gram_verdict(model, u, q0)
    ok = g.regular == expect_regular
    verdict = Verdict("numerically verified" if ok else "refuted",
                      f"{g.message}; T = {T:g}, start {np.round(q0, 4).tolist()}")
    return Row(item, claim, verdict, "numerically verified")


def singular_control_rows(samples: int = 8) -> list[Row]:
    rng = np.random.default_rng(5)
    rows = [
        _gram("pfaff_darboux", controls.fourier(T, [0, 0]), [0, 0.3, 0], False,
              "(25): the trivial control v = 0 is singular", "§4.3"),
    ]
    # ... and non-trivial controls are regular: random Fourier controls
    regular, smallest = 0, np.inf
    pd = build_model("pfaff_darboux")
    for _ in range(samples):
        u = controls.fourier(T, rng.normal(size=2) * 0.3, rng.normal(size=(2, 2)) * 0.3,
                             rng.normal(size=(2, 2)) * 0.3)
        g = gram_verdict(pd, u, rng.normal(size=3))
        regular += g.regular
        smallest = min(smallest, g.singular_values[-1] / g.singular_values[0])
    rows.append(Row("§4.3", "(25): the singular controls are only the trivial one",
                    Verdict("numerically verified" if regular == samples else "refuted",
                            f"{regular} of {samples} random non-zero Fourier controls are regular "
                            f"(smallest relative singular value {smallest:.2e}); a proof needs "
                            f"more than sampling", points=samples), "numerically verified"))
    mt = build_model("martinet")
    g = gram_verdict(mt, controls.fourier(T, [0.1, 0.0]), [0, 0, 0])
    rows.append(Row("§4.3", "(26): every control with v2 = 0 (v1 arbitrary) is singular",
                    Verdict("refuted" if g.regular else "numerically verified",
                            f"counterexample v1 = 0.1, v2 = 0 from z = 0: {g.message}"),
                    "refuted"))
    rows.append(_gram("martinet", controls.fourier(T, [0, 0]), [0, 0.3, 0], False,
                      "(26): v = 0 is singular (z2 stays constant, so B(t) is constant)", "§4.3"))
    model = build_model("src_manipulator")
    rows.append(_gram("src_reduced", controls.fourier(T, [0, 0]), np.array(
        ca.Function("z", [model.q], [model.substitute_parameters(src.to_reduced(model.q))])(Q0)
    ).ravel(), False, "u = 0 is singular for the SRC system in the coordinates (23)", "§4.3"))
    g = gram_verdict(model, controls.fourier(T, [0, 0]), Q0)
    rows.append(Row("§4.3", "u = 0 is singular for the SRC system in joint coordinates "
                    "(phi, theta1, theta2)",
                    Verdict("refuted" if g.regular else "numerically verified",
                            f"{g.message}: the drift p/K(theta2) depends on theta2"), "refuted"))
    fb = feedback_to(model, "pfaff_darboux")
    alpha = np.array(fb.functions["alpha"](Q0)).ravel()
    ratio = -model.parameter_values["p"] / model.parameter_values["Ib"]
    rows.append(_gram("src_manipulator", controls.fourier(T, alpha), Q0, False,
                      f"singular controls are preserved by feedback: the image of v = 0 under "
                      f"(27) o (22), u = alpha(q0) = ({alpha[0]:.8g}, {alpha[1]:.3g}) (-p/Ib = "
                      f"{ratio:.8g}), is singular", "§3.2"))
    return rows


def lji_rows() -> list[Row]:
    """(16)-(17) with Q = S = 0, R = I against the Gramian formula v = B^T Phi(T,t)^T G^-1 w."""
    from ..planners.lji.collocation import CollocatedSystem, scheme
    from ..planners.lji.inverses import PmpInverse, weights
    from ..dynamics.jacobian import minimum_norm_variation
    model = build_model("src_manipulator")
    u0 = controls.fourier(T, [np.pi / 120, (np.pi / 2 - np.pi / 8) / 20])
    cs = CollocatedSystem(model, T, 50, scheme(3))
    U = cs.node_values(u0)
    x, Z = cs.simulate(Q0, U)
    lin = cs.linearise(x, Z, U)
    w = np.array([0.1, -0.2, 0.3])
    V = PmpInverse(cs)(lin, *weights("moore-penrose", lin["A"], lin["B"]), w).V.reshape(-1, 2)
    nodes = cs.node_times.ravel()
    expected = minimum_norm_variation(model, cs.control(U), Q0, w, nodes)
    dev = float(np.abs(V - expected).max() / np.abs(expected).max())
    ok = dev < 1e-6
    return [Row("(16)-(17)", "with Q = S = 0, R = I the Lagrangian Jacobian inverse is the "
                "minimum-norm inverse v(t) = B^T Phi(T,t)^T G^-1 w, G the Gram matrix (12)",
                Verdict("numerically verified" if ok else "refuted",
                        f"(17) collocated (N = 50, 3 Gauss nodes) against Phi and G from the "
                        f"adaptive integrator: max relative deviation {dev:.1e} over "
                        f"{len(nodes)} nodes, SRC system, u0 of problems/src_paper.yaml", dev,
                        len(nodes)), "numerically verified")]


def rows() -> list[Row]:
    return (momentum_rows() + equivalence_rows() + slji_rows() + lji_rows()
            + singular_control_rows())


def markdown(table: list[Row]) -> str:
    from ..results import versions
    v = versions()
    lines = [
        "# Verdicts on Tchoń & Ratajczak, *Singularities, Normal Forms, and Motion Planning "
        "for Non-holonomic Robotic Systems*",
        "",
        f"Reproduce with `nhplan check --paper` (nhplan {v['nhplan']}, casadi {v['casadi']}, "
        f"sympy {_sympy_version()}). Proofs keep the parameters symbolic (masses, lengths, "
        f"inertias and D, E, F positive; p non-zero); numerical checks use the default SRC "
        f"parameters; Gram-matrix tests use T = {T:g}.",
        "",
        "| # | equation | claim | verdict | evidence |",
        "|---|---|---|---|---|",
    ]
    for i, r in enumerate(table, 1):
        mark = "" if r.as_expected else f" (UNEXPECTED, was {r.expected})"
        lines.append(f"| {i} | {r.item} | {_cell(r.claim)} | **{r.verdict.verdict}**{mark} | "
                     f"{_cell(r.verdict.evidence)} |")
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _sympy_version() -> str:
    import sympy
    return sympy.__version__
