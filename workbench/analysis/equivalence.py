"""Deciding identities and feedback equivalences (eqs. (13)-(14)).

:func:`decide` takes residual expressions that should vanish and returns a
:class:`Verdict`:

* **proved** - SymPy reduces every entry to 0, with the parameters kept symbolic
  under the signs the model declares (for the SRC: masses, lengths and inertias
  positive, p non-zero);
* **numerically verified** - no proof was found, but the largest residual over many
  random points of the domain is at round-off level (points and scale reported);
* **refuted** - a point where the residual is far from zero (the counterexample).

Equivalences are declared in YAML files (``workbench/library/equivalences/*.yaml``)
naming the two systems, z = phi(q) and u = alpha(q) + beta(q) v as formulas, and the
domain; a model file's ``feedbacks`` are checked the same way (:func:`declared`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import casadi as ca
import numpy as np
import sympy as sp

from ..inputs.errors import ProblemError
from ..inputs.expressions import evaluate
from ..models.feedback import Feedback
from ..models import ControlAffineSystem, build_model, library
from ..models.formulas import CASADI_FUNCTIONS, as_sx
from ..inputs.reading import read_yaml
from .symbolic import is_zero, to_sympy
from ..inputs.validation import check_keys, choice, vector

VERDICTS = ("proved", "numerically verified", "refuted")
ASSUMPTIONS = {"positive": {"positive": True}, "nonzero": {"real": True, "nonzero": True},
               "real": {"real": True}}


@dataclass
class Verdict:
    """The outcome of :func:`decide`."""
    verdict: str
    evidence: str
    max_residual: float | None = None
    points: int = 0
    counterexample: dict | None = None

    def to_dict(self) -> dict:
        return {"verdict": self.verdict, "evidence": self.evidence,
                "max_residual": self.max_residual, "points": self.points,
                "counterexample": self.counterexample}


def sympy_symbols(model: ControlAffineSystem, extra: ca.SX | None = None) -> dict:
    """SymPy symbols for the model's parameters, named coefficients, states and any extra
    SX symbols.  Parameters and named coefficients carry the signs the model declares."""
    out = {n: sp.Symbol(n, **ASSUMPTIONS[model.signs.get(n, "real")])
           for n in (*model.parameter_values, *model.named)}
    names = list(model.state_names) + list(model.control_names)
    if extra is not None:
        names += [extra[i].name() for i in range(extra.numel())]
    out.update({n: sp.Symbol(n, real=True) for n in names if n not in out})
    return out


def decide(residual: ca.SX, model: ControlAffineSystem, sample: Callable, *,
           points: int = 200, tolerance: float = 1e-9, seconds: float = 20.0,
           rng: np.random.Generator | None = None, scale: ca.SX | None = None) -> Verdict:
    """Decide whether ``residual`` (SX, in the model's states, parameters and possibly other
    symbols) vanishes on the domain that ``sample(rng)`` draws state points from.

    The numerical fallback evaluates at the model's parameter values; other free symbols
    are drawn uniformly from [-1, 1].  ``scale`` (SX) sets the size the residual is
    compared with; by default 1.
    """
    rng = rng or np.random.default_rng(2024)
    residual = ca.vec(residual)
    free = ca.symvar(residual)
    params = set(model.parameter_values)
    states = set(model.state_names)
    extra = [s for s in free if s.name() not in params | states]
    symbols = sympy_symbols(model, ca.vertcat(*extra) if extra else None)
    xs = ca.vertcat(*extra) if extra else ca.SX(0, 1)
    num = model.substitute_parameters(residual)
    sc = model.substitute_parameters(scale if scale is not None else ca.SX(1))
    fn = ca.Function("residual", [model.q, xs], [num, sc])
    worst, where, biggest = -1.0, None, 0.0
    for _ in range(points):
        q = sample(rng)
        x = rng.uniform(-1, 1, len(extra))
        r, s = (np.abs(np.array(a)).ravel() for a in fn(q, x))
        size = float(r.max()) / max(1.0, float(s.max()))
        biggest = max(biggest, float(s.max()))
        if not size <= worst:                  # NaN counts as the worst
            worst, where = size, (q, x)
    point = {n: float(v) for n, v in zip(model.state_names, where[0])}
    point.update({e.name(): float(v) for e, v in zip(extra, where[1])})
    if not worst <= tolerance:                 # a counterexample is a disproof: no algebra
        return Verdict("refuted", f"residual {worst:.3e} at {_fmt(point)}", worst, points, point)
    # First with the named coefficients (D, E, F) as independent symbols, then in the raw
    # parameters: either proof holds for the actual values.
    for named, how in ((model.named, "named coefficients " + ", ".join(model.named)),
                       ({}, "the raw parameters")):
        if named is model.named and not named:
            continue
        try:
            exprs = list(to_sympy(residual, symbols, named))
        except (KeyError, ValueError):
            break                              # an operation SymPy lacks: numbers decide
        if all(is_zero(e, seconds) for e in exprs):
            return Verdict("proved", f"SymPy reduces every residual to 0, symbolic in {how}; "
                           f"max relative residual {worst:.1e} at {points} random points", 0.0,
                           points)
    return Verdict("numerically verified", f"no proof found; max relative residual "
                   f"{worst:.1e} over {points} random points of the domain "
                   f"(scale {max(1.0, biggest):.2g})", worst, points)


def _fmt(point: dict) -> str:
    return "(" + ", ".join(f"{k} = {v:.4g}" for k, v in point.items()) + ")"


@dataclass
class Equivalence:
    """A declared feedback equivalence (a ``workbench/library/equivalences/*.yaml`` file)."""
    name: str
    description: str
    feedback: Feedback
    domain_expr: ca.SX          # the domain is {domain_expr != 0} or {domain_expr > 0}
    domain_kind: str
    domain_text: str
    box: dict
    expect: str | None
    path: Path | None = None
    paper: str = ""


@dataclass
class EquivalenceReport:
    equivalence: Equivalence
    residual: Verdict
    det_phi: str
    det_beta: str
    degenerates: str
    admissible: Verdict

    @property
    def as_expected(self) -> bool:
        """No expectation, or exactly the expected verdict (a lost proof counts as a failure)."""
        return self.equivalence.expect in (None, self.residual.verdict)

    def line(self) -> str:
        e = self.equivalence
        flag = "" if self.as_expected else f"  [UNEXPECTED: expected {e.expect}]"
        return (f"{e.name}: {self.residual.verdict} - {self.residual.evidence}; "
                f"det dphi/dq = {self.det_phi}, det beta = {self.det_beta}"
                f"{'; degenerates where ' + self.degenerates if self.degenerates else ''}{flag}")


def load_equivalence(path: str | Path) -> Equivalence:
    """Read and validate an equivalence file."""
    path = Path(path)
    data = read_yaml(path)
    where = str(path.name)
    check_keys(data, ("name", "description", "paper", "source", "target", "coordinates",
                      "inputs", "domain", "box", "expect"), where,
               required=("source", "target", "coordinates", "inputs"))
    try:
        source, target = (build_model(data[k]) for k in ("source", "target"))
    except ValueError as exc:
        raise ProblemError(f"{where}: {exc}") from None
    names = {n: source.q[i] for i, n in enumerate(source.state_names)}
    names.update({n: source.params[i] for i, n in enumerate(source.parameter_values)})
    names.update(source.named)
    coords = check_keys(data["coordinates"], target.state_names, f"{where}.coordinates",
                        required=target.state_names)
    phi = ca.vertcat(*[_formula(coords[n], names, f"{where}.coordinates.{n}")
                       for n in target.state_names])
    with_v = dict(names)
    clash = set(with_v) & set(target.control_names)
    if clash:
        raise ProblemError(f"{where}.inputs: target input {sorted(clash)[0]!r} shadows a name "
                           f"of the source")
    v = target.u
    with_v.update({n: v[i] for i, n in enumerate(target.control_names)})
    inputs = check_keys(data["inputs"], source.control_names, f"{where}.inputs",
                        required=source.control_names)
    u_of_v = ca.vertcat(*[_formula(inputs[n], with_v, f"{where}.inputs.{n}")
                          for n in source.control_names])
    if ca.depends_on(ca.jacobian(u_of_v, v), v):
        raise ProblemError(f"{where}.inputs: u must be affine in the target inputs "
                           f"({', '.join(target.control_names)})")
    beta = ca.jacobian(u_of_v, v)
    alpha = ca.substitute(u_of_v, v, ca.DM.zeros(v.numel()))
    dom = data.get("domain") or {"nonzero": "1"}
    check_keys(dom, ("nonzero", "positive"), f"{where}.domain")
    if len(dom) != 1:
        raise ProblemError(f"{where}.domain: give one of nonzero, positive")
    kind, text = next(iter(dom.items()))
    dexpr = _formula(text, names, f"{where}.domain.{kind}")
    box = {}
    for k, b in check_keys(data.get("box") or {}, source.state_names, f"{where}.box").items():
        box[k] = vector(b, 2, f"{where}.box.{k}", "[lo, hi]")
    expect = choice(VERDICTS)(data["expect"], f"{where}.expect") if "expect" in data else None
    fb = Feedback(str(data.get("name", path.stem)), source, target, phi, alpha, beta, None)
    domain_text = f"{text} != 0" if kind == "nonzero" else f"{text} > 0"
    return Equivalence(fb.name, str(data.get("description", "")), fb, dexpr, kind, domain_text,
                       box, expect, path, str(data.get("paper", "")))


def _formula(text: Any, names: dict, where: str) -> ca.SX:
    value = evaluate(str(text), names, CASADI_FUNCTIONS, where)
    return as_sx(value, where)


def domain_sampler(eq: Equivalence) -> Callable:
    """Random states in the box (default [-3, 3]) where the domain condition holds clearly."""
    model = eq.feedback.source
    lo = np.array([eq.box.get(n, [-3.0, 3.0])[0] for n in model.state_names])
    hi = np.array([eq.box.get(n, [-3.0, 3.0])[1] for n in model.state_names])
    g = ca.Function("g", [model.q], [model.substitute_parameters(eq.domain_expr)])

    def sample(rng):
        for _ in range(10000):
            q = rng.uniform(lo, hi)
            value = float(g(q))
            if (eq.domain_kind == "nonzero" and abs(value) > 1e-3) or value > 1e-3:
                return q
        raise ProblemError(f"{eq.name}: no point of the box satisfies the domain {eq.domain_text}")
    return sample


def check_equivalence(eq: Equivalence, points: int = 200, seconds: float = 20.0) -> EquivalenceReport:
    """Decide (14) for a declared equivalence and check that it is admissible on its domain."""
    fb = eq.feedback
    model = fb.source
    r1, r2 = fb.residuals()
    J = ca.jacobian(fb.phi, model.q)
    scale = ca.vertcat(ca.vec(ca.mtimes(J, model.f_sym)), ca.vec(ca.mtimes(J, model.G_sym)))
    sample = domain_sampler(eq)
    residual = decide(ca.vertcat(ca.vec(r1), ca.vec(r2)), model, sample, points=points,
                      seconds=seconds, scale=scale)
    symbols = sympy_symbols(model)
    det_phi, det_beta = (sp.factor(sp.simplify(to_sympy(M, symbols, model.named).det()))
                         for M in (J, fb.beta))
    zeros = [f for f in _zero_factors(det_phi) + _zero_factors(det_beta)
             if _vanishes(f, model, symbols)]
    degenerates = " or ".join(f"{z} = 0" for z in dict.fromkeys(str(z) for z in zeros))
    # admissible: both determinants stay away from zero at random domain points
    dets = ca.Function("dets", [model.q], [model.substitute_parameters(ca.det(J)),
                                            model.substitute_parameters(ca.det(fb.beta))])
    rng = np.random.default_rng(7)
    smallest = min(min(abs(float(d)) for d in dets(sample(rng))) for _ in range(points))
    admissible = Verdict("numerically verified" if smallest > 0 else "refuted",
                         f"smallest |det| over {points} domain points: {smallest:.3g}",
                         smallest, points)
    return EquivalenceReport(eq, residual, str(det_phi), str(det_beta), degenerates, admissible)


def _zero_factors(expr: sp.Expr) -> list:
    """The state-dependent factors of a product that can vanish (numerator factors)."""
    num, _ = sp.fraction(sp.factor(expr))
    factors = sp.Mul.make_args(num)
    return [f for f in factors if f.free_symbols and not all(
        s.is_positive or s.is_nonzero for s in f.free_symbols) and not f.is_positive]


def _vanishes(factor: sp.Expr, model: ControlAffineSystem, symbols: dict) -> bool:
    """Whether a determinant factor changes sign or reaches zero for the model's parameter
    values, over states in [-2 pi, 2 pi] (e.g. sin(theta2) does, K(theta2) does not)."""
    values = {symbols[n]: v for n, v in model.parameter_values.items()}
    named = ca.Function("named", [model.params], list(model.named.values()))
    if model.named:
        out = named(list(model.parameter_values.values()))
        out = [out] if len(model.named) == 1 else out
        values.update({symbols[n]: float(v) for n, v in zip(model.named, out)})
    f = sp.lambdify([symbols[n] for n in model.state_names], factor.subs(values), "numpy")
    grid = np.random.default_rng(11).uniform(-2 * np.pi, 2 * np.pi, (4000, model.n))
    vals = np.broadcast_to(np.asarray(f(*grid.T), float), (len(grid),))
    return bool(vals.min() <= 0 <= vals.max() or np.abs(vals).min() < 1e-9)


def builtin_equivalence_files() -> list[Path]:
    """The equivalence files shipped with nhplan (package data)."""
    folder = Path(__file__).resolve().parent.parent / "library" / "equivalences"
    if not folder.is_dir():
        raise ProblemError(f"built-in equivalence files not found in {folder}; pass the files "
                           f"to check explicitly")
    return sorted(folder.glob("*.yaml"))


def declared(model: ControlAffineSystem) -> list[Equivalence]:
    """The feedbacks a model declares (its file's ``feedbacks``), as equivalences to check;
    a declared feedback is expected to be proved."""
    out = []
    for target, fb in model.feedbacks.items():
        kind = fb.domain_kind
        expr = fb.domain_q if fb.domain_q is not None else ca.SX(1)
        out.append(Equivalence(f"{model.name}_to_{target}", f"{model.name} -> {target}", fb,
                               expr, kind, fb.domain, {}, "proved", None))
    return out


def library_declared() -> list[Equivalence]:
    """Every feedback declared by a library model."""
    return [eq for name in library() for eq in declared(build_model(name))]
