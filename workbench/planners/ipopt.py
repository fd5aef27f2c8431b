"""Optimal planning by direct multiple shooting and IPOPT (``solver: ipopt``).

    minimise   J = w_E int_0^T u^T R u dt + w_T T + w_L L   (the problem's objective,
               by default int_0^T |u(t)|^2 dt; :mod:`workbench.problem.objective`)
    subject to q' = f(q) + G(q) u,  q(0) = q0,  q(T) = qd,
               the problem's constraints: state bounds and path constraints
               g(q) >= constraint_margin at the N + 1 shooting nodes and at the M - 1
               interior RK4 sub-steps of every interval (at the nodes only with
               integrator: cvodes); control bounds on the coefficients (degree 0) or on
               the Bernstein coefficients of each interval's polynomial (degree > 0),
               which bounds the whole polynomial; the path-length budget by Simpson's
               rule on those points,

with u a polynomial of degree ``degree`` on each of N intervals (coefficients in
the monomials of the local time tau in [0, 1]), so the energy is the exact
quadrature sum_k h_k c_k^T (H (x) R) c_k, H the Hilbert matrix.  The path length L is
Simpson's rule on the nodes and sub-steps.  With a free horizon T is one more unknown,
within its bounds, and every interval has length h = T / N.  Each interval is
integrated by M RK4 steps (or by a CasADi integrator); the interval end states are
decision variables, initialised by simulating the initial guess: the problem's initial
control, another planner's verified plan (``initial_guess: {planner: sinusoid}``) or a
result file (``initial_guess: {result: run/result.json}``); with state or path
constraints, by the straight line from start to goal where that is the more nearly
feasible (:meth:`IpoptPlanner.initial_guess`).

The fixed horizon T and the model's parameter values are inputs of the built NLP (its
parameter vector p, after them a pose goal's numbers), not numbers in it: one build serves
a sweep over them (:meth:`IpoptPlanner.build_key`).  Each interval's rows are one function
(:func:`stage_function`) mapped over the N intervals.

The margin is a back-off for what happens between the points where the constraints are
imposed: the driver's verification searches the whole motion
(:mod:`workbench.verification.margins`).  Where it still finds a violation, the NLP is
solved again from its own solution with the margin ten times larger, up to 1e-2.

Back ends (``solver``): IPOPT, or fatrop, the structure-exploiting interior-point method
for optimal control that ships with CasADi.  For fatrop the same NLP is handed over stage by
stage (x_0, u_0, x_1, u_1, ..., x_N; each interval's continuity x_{k+1} - F(x_k, u_k) = 0
followed by the constraints on x_k and u_k), the order its structure detection needs;
fatrop has no wall-clock limit (``time_limit`` applies to IPOPT only) and no path-length
budget (an integral couples every stage).

Retry strategy (``retry_from``): if IPOPT fails from its initial guess, it is restarted
once from the verified plan of the first planner in ``retry_from`` that applies and
succeeds.
"""

from __future__ import annotations

from functools import lru_cache

import time

import casadi as ca
import numpy as np

from ..dynamics import controls
from ..dynamics.control_files import from_result
from ..inputs.errors import ProblemError
from ..inputs.validation import (Field, Schema, boolean, choice, int_between,
                                 nonnegative_number, positive_number, scalar_mapping)
from .status import Status
from ..verification.verify import describe_violation, violations, worst_violation
from .base import PlanOutcome, Planner, register, settings_key

DEFAULT_IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-12}
"""IPOPT's own defaults otherwise (max_iter 3000): tighter tolerances, as the plan is
verified to 1e-8 by re-simulation, and quiet."""


DEFAULT_FATROP_OPTIONS = {"print_level": 0, "tol": 1e-10}
"""fatrop's own defaults otherwise: the tolerance of IPOPT's, quiet."""


IPOPT_STATUS = {
    "Solve_Succeeded": Status.SOLVED,
    "Solved_To_Acceptable_Level": Status.SOLVED,      # verification decides
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Maximum_Iterations_Exceeded": Status.MAX_ITERATIONS,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
    "Restoration_Failed": Status.RESTORATION_FAILED,
}
"""IPOPT's return statuses as nhplan statuses; any other is a solver error."""


INTEGER_OPTIONS = ("print_level", "max_iter", "max_soc", "acceptable_iter",
                   "watchdog_shortened_iter_trigger", "limited_memory_max_history")
"""IPOPT's integer options a float could be mistaken for (CasADi would truncate 2.5)."""


def _ipopt_options(value, where):
    """IPOPT options, checked at load: where one differs from nhplan's own defaults, IPOPT
    parses them on a one-variable NLP (its console output captured); its file options are
    refused, since a problem file must not make nhplan read or write files it does not
    declare."""
    options = scalar_mapping(value, where)
    for key in options:
        if "file" in str(key).lower():
            raise ProblemError(f"{where}.{key}: IPOPT's file options are refused (a problem "
                               f"file may not make nhplan read or write other files)")
    for key, v in options.items():
        if isinstance(v, float) and not v.is_integer() and key in INTEGER_OPTIONS:
            raise ProblemError(f"{where}.{key}: expected a whole number, got {v!r}")
    # nhplan's own defaults go to every solve; IPOPT is asked only where another is set
    # (its one-variable NLP cost some 10 ms of every solve; issue 22)
    if any(key not in DEFAULT_IPOPT_OPTIONS or type(v) is not type(DEFAULT_IPOPT_OPTIONS[key])
           or v != DEFAULT_IPOPT_OPTIONS[key] for key, v in options.items()):
        if _ipopt_rejects(options):
            for key, v in options.items():              # which one: each alone
                complaint = _ipopt_rejects({key: v})
                if complaint:
                    raise ProblemError(f"{where}.{key}: IPOPT refuses {v!r}: {complaint}")
            raise ProblemError(f"{where}: IPOPT refuses this combination of options")
    return options


def _ipopt_rejects(options: dict) -> str | None:
    """IPOPT's first complaint about ``options`` (None if it accepts them)."""
    import os
    import sys
    import tempfile
    x = ca.SX.sym("x")
    with tempfile.TemporaryFile() as console:
        sys.stdout.flush()
        saved = os.dup(1)
        os.dup2(console.fileno(), 1)
        try:
            ca.nlpsol("check", "ipopt", {"x": x, "f": x ** 2},
                      {"ipopt": {**DEFAULT_IPOPT_OPTIONS, **options}, "print_time": False})
            error = None
        except RuntimeError as exc:
            error = str(exc)
        finally:
            _flush_c_stdout()                    # IPOPT prints through C's buffered stdout
            os.dup2(saved, 1)
            os.close(saved)
        console.seek(0)
        text = console.read().decode("utf-8", "replace")
    if error is None:
        return None
    import re
    lines = [re.sub(r"^\S*\.(cpp|hpp):\d+:\s*", "", line).strip()
             for line in (text + "\n" + error).splitlines()]
    for line in lines:
        if "not a valid" in line or "no such ipopt option" in line.lower() or \
                "type mismatch" in line:
            return line[:200]
    return "not a valid value or option (see IPOPT's option documentation)"


def _flush_c_stdout() -> None:
    import ctypes
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


EXPAND_LIMIT = 200_000
"""``expand: auto`` expands the NLP where it has state or path constraints (their barrier
takes hundreds of iterations: 631 on src_constrained) and N times the instructions of one
interval's function is at most this: src_constrained's 90,700 cost 0.6 s to expand on an
idle machine, 10x the plain build, repaid within 100 iterations; the car parking tasks'
568,500 took 29 s on a busy one.  Unconstrained tasks take 5 to 30 iterations
(problems/library), where the plain build wins."""


def _expand_setting(value, where):
    if value == "auto" or isinstance(value, bool):
        return value
    raise ProblemError(f"{where}: expected true, false or auto, got {value!r}")


def _fatrop_options(value, where):
    """fatrop options (passed to casadi.nlpsol's ``fatrop`` dictionary; fatrop reports an
    unknown one when it solves); file options are refused as for IPOPT."""
    options = scalar_mapping(value, where)
    for key in options:
        if "file" in str(key).lower():
            raise ProblemError(f"{where}.{key}: file options are refused (a problem file may "
                               f"not make nhplan read or write other files)")
    return options


def _guess(value, where):
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in ("planner",
                                                                                   "result"):
        raise ProblemError(f"{where}: expected {{planner: NAME}} (another planner's verified "
                           f"plan) or {{result: path/to/result.json}}")
    if not isinstance(next(iter(value.values())), str):
        raise ProblemError(f"{where}: expected a planner name or a path")
    return dict(value)


def _planner_names(value, where):
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ProblemError(f"{where}: expected a list of planner names, e.g. [sinusoid, lji]")
    return list(value)


SCHEMA = Schema(
    Field("N", int_between(1, 20000, "larger grids exceed memory and time"), 100,
          "number of control intervals"),
    Field("degree", int_between(0, 9), 0, "polynomial degree of the control on each interval"),
    Field("integrator", choice(["rk4", "cvodes"]), "rk4",
          "interval integrator: rk4 (M fixed steps) or cvodes (CasADi's adaptive integrator)"),
    Field("M", int_between(1, 1000), 4, "RK4 steps per interval"),
    Field("expand", _expand_setting, False, "expand the NLP to SX before solving: faster "
          "iterations (half the time on src_constrained), a slower build (0.6 s against "
          "0.06 s there); false keeps CasADi's mapped MX graph; auto (configs/ipopt.yaml): "
          "expand where there are state or path constraints and the expanded graph is small "
          f"(N times one interval's instructions at most {EXPAND_LIMIT:,}), not with "
          "compiled: true.  Expanding changes the Hessian in the last digit, and on some "
          "constrained tasks IPOPT's local minimum with it (see README)"),
    Field("compiled", boolean, False, "evaluate the NLP's functions as C compiled by the "
          "system's compiler, cached on disk by content ($NHPLAN_CACHE, else "
          "~/.cache/nhplan/compiled): the same iterates, faster solves, a compile of seconds "
          "once per model and settings (see nhplan bench); plain evaluation with a warning "
          "where it cannot compile"),
    Field("solver", choice(["ipopt", "fatrop"]), "ipopt", "the NLP solver: ipopt, or fatrop "
          "(structure-exploiting, stage by stage; faster per iteration where the NLP is "
          "expanded, see nhplan bench; no path-length budget, no time_limit)"),
    Field("fatrop", _fatrop_options, {}, "fatrop options passed to casadi.nlpsol "
          f"(defaults: {DEFAULT_FATROP_OPTIONS})"),
    Field("ipopt", _ipopt_options, {}, "IPOPT options passed to casadi.nlpsol (checked by "
          "IPOPT at load; its file options are refused) "
          f"(defaults: {DEFAULT_IPOPT_OPTIONS})"),
    Field("time_limit", positive_number, 600.0, "a safety net: the longest one IPOPT solve "
          "may run, in seconds of wall-clock time (IPOPT's max_wall_time; then status "
          "time_limit), and no further IPOPT solve (a retry, a wider margin) starts once it "
          "has passed since the planner's start, so its own solves end within twice it (a "
          "consulted planner has its own safety net); the work is bounded by IPOPT's "
          "max_iter, so a busy machine does not change a plan whose solves end within it (the "
          "hard suite's base rotation by -pi, 2401 iterations, takes 26 s on an idle 2-core "
          "machine and passed the former 120 s at load 8)"),
    Field("initial_guess", _guess, None, "{planner: NAME}: start from that planner's verified "
          "plan; {result: FILE}: from a result file; default: the problem's initial control"),
    Field("constraint_margin", nonnegative_number, 1e-4, "with constraints: state and path "
          "constraints must hold with this margin at the nodes and sub-steps, for what happens "
          "between them (raised tenfold, up to 1e-2, where the verification finds a "
          "violation; 0: no back-off)"),
    Field("retry_from", _planner_names, ["sinusoid", "lji"], "if IPOPT fails, restart once "
          "from the verified plan of the first of these planners that applies and succeeds"),
    moved={"state_bounds": "constraints.states", "control_bounds": "constraints.controls"},
)


@lru_cache(maxsize=32)
def hoisted_dynamics(model) -> tuple[ca.Function, ca.Function]:
    """((q, u, k) -> f + G u, p -> k): k the model's parameters and the subexpressions of
    its dynamics that depend on them alone (``casadi.extract_parametric``), computed once
    per evaluation of the NLP rather than in each of the 4 M evaluations of the dynamics
    in every interval (SRC: 456 instructions per interval against 907).  One pair per model
    (cached), so the step and the NLP agree on k's layout."""
    rhs = model.parametric_dynamics(model.q, model.u, model.params)
    expr, symbols, derived = ca.extract_parametric(rhs, model.params)
    k = ca.vertcat(model.params, *symbols)
    return (ca.Function("dynamics_k", [model.q, model.u, k], [expr], ["q", "u", "k"],
                        ["qdot"]),
            ca.Function("derived", [model.params], [ca.vertcat(model.params, *derived)],
                        ["p"], ["k"]))


def rk4_interval(model, degree: int, steps: int) -> ca.Function:
    """(x, c, h, k) -> (x after one interval of length h, the states after each of the M
    sub-steps, shape (n, M)) with u(tau) = C [1, tau, .., tau^d] and k the model's
    parameters with what depends on them alone (:func:`hoisted_dynamics`)."""
    dynamics, derived = hoisted_dynamics(model)
    x = ca.SX.sym("x", model.n)
    c = ca.SX.sym("c", model.m * (degree + 1))
    h = ca.SX.sym("h")
    p = ca.SX.sym("k", derived.size1_out(0))
    C = ca.reshape(c, model.m, degree + 1)

    def u_at(tau):
        return ca.mtimes(C, ca.vertcat(*[tau ** j for j in range(degree + 1)]))

    def f(state, control):
        return dynamics(state, control, p)

    dt = h / steps
    xk, sub = x, []
    for s in range(steps):
        tau0 = s / steps
        k1 = f(xk, u_at(tau0))
        k2 = f(xk + dt / 2 * k1, u_at(tau0 + 0.5 / steps))
        k3 = f(xk + dt / 2 * k2, u_at(tau0 + 0.5 / steps))
        k4 = f(xk + dt * k3, u_at(tau0 + 1.0 / steps))
        xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        sub.append(xk)
    return ca.Function("rk4_interval", [x, c, h, p], [xk, ca.horzcat(*sub)],
                       ["x", "c", "h", "k"], ["xf", "sub"])


def cvodes_interval(model, degree: int) -> ca.Function:
    """(x, c, h, k) -> x after one interval, integrated by CVODES (k as for RK4)."""
    dynamics, derived = hoisted_dynamics(model)
    x = ca.SX.sym("x", model.n)
    c = ca.SX.sym("c", model.m * (degree + 1))
    h = ca.SX.sym("h")
    p = ca.SX.sym("k", derived.size1_out(0))
    s = ca.SX.sym("s")
    C = ca.reshape(c, model.m, degree + 1)
    u = ca.mtimes(C, ca.vertcat(*[s ** j for j in range(degree + 1)]))
    dae = {"x": x, "t": s, "p": ca.vertcat(c, h, p), "ode": h * dynamics(x, u, p)}
    F = ca.integrator("interval", "cvodes", dae, 0.0, 1.0,
                      {"abstol": 1e-12, "reltol": 1e-12, "disable_internal_warnings": True,
                       "show_eval_warnings": False})
    xs, cs, hs = ca.MX.sym("x", model.n), ca.MX.sym("c", c.numel()), ca.MX.sym("h")
    ps = ca.MX.sym("p", p.numel())
    xf = F(x0=xs, p=ca.vertcat(cs, hs, ps))["xf"]
    return ca.Function("cvodes_interval", [xs, cs, hs, ps], [xf, xf], ["x", "c", "h", "p"],
                       ["xf", "sub"])


def stage_function(step: ca.Function, gq: ca.Function, substeps: int,
                   free_horizon: bool = False) -> ca.Function:
    """(x_k, c_k, x_{k+1}, h, p) -> (the continuity gap x(t_{k+1}) - x_{k+1}, the state
    constraints g at x_k, g at the M - 1 interior sub-steps, the sub-step states): one
    interval's rows as one function, SX where the step is (RK4), so that mapped over the
    N intervals the NLP's MX graph is one call and its derivatives mapped SX functions.
    The model's parameters p, and h unless the horizon is free, are not differentiated
    (``is_diff_in``): derivatives through them would cost 1.6x those of the unknowns alone
    on the three-link arm's 16 parameters (64,776 instructions against 40,613).  No ``casadi.cse``: it would share what depends
    on the parameters alone between the 4 M evaluations of the dynamics (SRC: 373
    instructions against 907), but its reordered sums change the Hessian in the last
    digit, and IPOPT's path with it (another minimum on a scene test and the hard suite)."""
    sym = ca.SX if step.is_a("SXFunction") else ca.MX
    x, xn = sym.sym("x", step.size1_in(0)), sym.sym("x_next", step.size1_in(0))
    c, h, p = (sym.sym(k, step.size1_in(i)) for i, k in ((1, "c"), (2, "h"), (3, "p")))
    xf, sub = step(x, c, h, p)
    inner = [sub[:, k] for k in range(substeps - 1)]
    rows = [xf - xn, gq(x), ca.vertcat(*[gq(v) for v in inner]) if inner else sym(0, 1), sub]
    return ca.Function("stage", [x, c, xn, h, p], rows,
                       ["x", "c", "x_next", "h", "p"], ["gap", "g_node", "g_inner", "sub"],
                       {"is_diff_in": [True, True, True, free_horizon, False]})


def _scatter(values: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """The vector with values[j] at positions[j]."""
    out = np.empty_like(values)
    out[positions] = values
    return out


@register("ipopt")
class IpoptPlanner(Planner):
    """Direct multiple shooting, the problem's objective, IPOPT."""

    schema = SCHEMA
    minimises = frozenset({"energy", "weighted_energy", "time", "path_length"})
    chooses_horizon = True
    refine_hint = "raise N or M, or use integrator: cvodes"
    yardstick_settings = {"N": 25, "M": 2, "retry_from": [], "time_limit": 10.0,
                          "ipopt": {"hessian_approximation": "limited-memory"}}
    """Minimum energy on 25 intervals, quasi-Newton (no second derivatives to build): within
    a few per cent of the fine minimum where it finds the same local minimum, in tens of
    milliseconds for the planar models, a few seconds for a 7-joint spatial one."""

    @classmethod
    def check_settings(cls, settings: dict, problem, where: str) -> None:
        from .base import PLANNERS
        if settings["solver"] == "fatrop" and problem.objective.path_length:
            raise ProblemError(f"{where}.solver: fatrop takes the NLP stage by stage, and the "
                               f"path-length objective's epigraph is not staged; use "
                               f"solver: ipopt")
        if settings["solver"] == "fatrop" and problem.horizon.free:
            raise ProblemError(f"{where}.solver: fatrop takes the NLP stage by stage, and a "
                               f"free final time is shared by every stage; use solver: ipopt")
        if settings["compiled"] and settings["integrator"] == "cvodes":
            raise ProblemError(f"{where}.compiled: CasADi generates no C for its CVODES "
                               f"integrator; use integrator: rk4 or compiled: false")
        model = problem.model
        others = list(settings["retry_from"])
        guess = settings["initial_guess"]
        if guess and "planner" in guess:
            others.append(guess["planner"])
        for other in others:
            if other not in PLANNERS or other == cls.name:
                raise ProblemError(f"{where}: {other!r} is not another planner (known: "
                                   f"{', '.join(n for n in sorted(PLANNERS) if n != cls.name)})")
        if guess and "result" in guess:
            from_result(guess["result"], model.m, problem.T, problem.base_dir,
                        f"{where}.initial_guess.result")
        if settings["solver"] == "fatrop" and problem.constraints.path_length is not None:
            raise ProblemError(f"{where}.solver: fatrop takes the NLP stage by stage, and a "
                               f"path-length budget couples every stage; use solver: ipopt")

    @classmethod
    def build_key(cls, problem, settings):
        """The NLP depends on the model's symbolic structure, the settings, the constraints,
        the objective and what the goal is made of (a state, the parts of a pose); the start
        and the goal's numbers are bounds, and a fixed T, the model's parameter values and a
        pose goal's numbers the NLP's parameters, given at each solve (a sweep over them
        reuses one build).  Path constraints and a pose goal's residual hold the parameter
        values as numbers: their expressions (serialised: every digit), and for a pose goal
        the values, are part of the key."""
        model, goal = problem.model, problem.goal
        baked = tuple(model.parameter_values.items()) if goal.kind == "pose" else ()
        return (model.structure, settings_key(settings),
                settings_key(problem.echo.get("constraints")),
                tuple(c.expr.serialize() for c in problem.constraints.path), problem.objective,
                problem.free_horizon, goal.structure, baked)

    def build(self) -> None:
        s, model, pb = self.settings, self.problem.model, self.problem
        N, d = s["N"], s["degree"]
        n, m = model.n, model.m
        self.free = pb.horizon.free
        T = self._T = ca.MX.sym("T")     # an unknown (free horizon) or a parameter
        P = self._P = ca.MX.sym("params", model.params.numel())
        h = T / N
        if s["integrator"] == "rk4":
            step = rk4_interval(model, d, s["M"])
            self._substeps = s["M"]
        else:
            step = cvodes_interval(model, d)
            self._substeps = 1
        self.step = step
        nc = m * (d + 1)
        self.fatrop = s["solver"] == "fatrop"
        if self.fatrop:          # the unknowns stage by stage: x_0, u_0, x_1, u_1, ..., x_N
            stage = np.arange(N + 1)[:, None] * (n + nc)
            self._order = np.concatenate([(stage + np.arange(n)).ravel(),
                                          (stage[:-1] + n + np.arange(nc)).ravel()])
            z = ca.MX.sym("z", n * (N + 1) + nc * N)
            X = ca.reshape(z[self._order[:n * (N + 1)].tolist()], n, N + 1)
            U = ca.reshape(z[self._order[n * (N + 1):].tolist()], nc, N)
        else:
            X = ca.MX.sym("X", n, N + 1)
            U = ca.MX.sym("U", nc, N)
        x = ca.SX.sym("x", n)
        gq = ca.Function("gq", [x], [pb.constraints.state_g(model, x)])
        self._derived = hoisted_dynamics(model)[1]
        stage = stage_function(step, gq, self._substeps, self.free)
        gaps, g_node, g_inner, sub = stage.map(N)(X[:, :-1], U, X[:, 1:], h,
                                                  self._derived(P))
        self.expanded = self._expands(stage, g_node.shape[0] > 0)
        hilbert = np.array([[1.0 / (i + j + 1) for j in range(d + 1)] for i in range(d + 1)])
        objective = pb.objective
        weight = np.kron(hilbert, np.diag(objective.weights(m)))   # order: (power, control)
        cost = objective.energy * h * ca.sum2(ca.sum1(U * ca.mtimes(ca.DM(weight), U)))
        if objective.time:
            cost += objective.time * T
        w = z if self.fatrop else ca.vertcat(ca.vec(X), ca.vec(U))
        g, self.lbg, self.ubg = self._constraints(X, U, sub, gaps, g_node, g_inner, h)
        self._slacks = 0
        if objective.path_length:
            S, length, rows = self._length_term(X, U, sub, h)
            cost += objective.path_length * length
            w, g, self._slacks = ca.vertcat(w, ca.vec(S)), ca.vertcat(g, rows), S.numel()
            self.lbg = np.concatenate([self.lbg, np.zeros(rows.numel())])
            self.ubg = np.concatenate([self.ubg, np.full(rows.numel(), np.inf)])
        if self.free:
            w = ca.vertcat(w, T)
        inputs = [P] if self.free else [T, P]       # p = ([T,] parameters[, goal])
        nlp = {"x": w, "f": cost, "g": g}
        if not pb.goal.identity:     # the goal's residual: up to the quaternion's sign, a pose
            goal = ca.MX.sym("goal", pb.goal.parameters.size)
            end = pb.goal.residual_function(X[:, -1], goal)
            nlp.update(g=ca.vertcat(g, end))
            inputs.append(goal)
            self.lbg = np.concatenate([self.lbg, np.zeros(end.numel())])
            self.ubg = np.concatenate([self.ubg, np.zeros(end.numel())])
            self._row_stage = np.concatenate([self._row_stage, np.full(end.numel(), N)])
        nlp["p"] = ca.vertcat(*inputs)
        self._g = ca.Function("g", [w, nlp["p"]], [nlp["g"]])     # to compare starts
        expand = self.expanded
        if self.fatrop:
            # rows stage by stage, each interval's continuity first (a stable sort keeps the
            # order within a stage); fatrop wants them as x_{k+1} - F(x_k, u_k)
            gap = np.arange(self.lbg.size) < gaps.numel()
            self._rows = np.lexsort((~gap, self._row_stage))
            sign = np.where(gap, -1.0, 1.0)[self._rows]
            nlp["g"] = nlp["g"][self._rows.tolist()] * ca.DM(sign)
            self._sign = sign
            self._create_solver("fatrop", nlp, {
                "fatrop": {**DEFAULT_FATROP_OPTIONS, **s["fatrop"]},
                "structure_detection": "auto",
                "equality": (self.lbg == self.ubg)[self._rows].tolist(),
                "print_time": False, "show_eval_warnings": False, "expand": expand})
            return
        opts = dict(DEFAULT_IPOPT_OPTIONS, max_wall_time=s["time_limit"])
        opts.update(s["ipopt"])
        self._create_solver("ipopt", nlp, {
            "ipopt": opts, "print_time": False, "show_eval_warnings": False,
            "expand": expand})

    def _expands(self, stage: ca.Function, constrained: bool) -> bool:
        """Whether to expand the NLP (``expand``; never with CVODES intervals)."""
        s = self.settings
        if s["integrator"] != "rk4":
            return False
        if s["expand"] != "auto":
            return s["expand"]
        return (constrained and not s["compiled"]      # an expanded NLP's C compiles slowly
                and s["N"] * stage.n_instructions() <= EXPAND_LIMIT)

    def _create_solver(self, plugin: str, nlp: dict, options: dict) -> None:
        """The NLP solver; with ``compiled``, its functions from a cached compiled library
        (:mod:`workbench.dynamics.compiled`; plain evaluation and a warning where there is
        none), noted in every outcome's ``extra``."""
        self.solver = ca.nlpsol("ms", plugin, nlp, options)
        self._compiled = {}
        if self.settings["compiled"]:
            from ..dynamics import compiled          # only where asked: startup
            self.solver, note = compiled.nlp_solver(self.solver, "ms", plugin, options)
            self._compiled = {"compiled": note}
            if note.get("warning"):
                self.log(f"ipopt: {note['warning']}")
                self._compiled["warnings"] = [note["warning"]]

    def _constraints(self, X, U, sub, gaps, g_node, g_inner, h):
        """The NLP's constraint rows: continuity (= 0), then the problem's constraints
        g >= 0 on the states at the interior nodes and sub-steps (their lower bound is the
        margin, set in :meth:`plan`), the control bounds on the Bernstein coefficients
        (degree > 0) and the path-length budget."""
        s, model, pb = self.settings, self.problem.model, self.problem
        cons, N, d, m = pb.constraints, s["N"], s["degree"], model.m
        rows, lower = [ca.vec(gaps)], [np.zeros(gaps.numel())]
        stages = [np.repeat(np.arange(N), model.n)]      # the stage (interval) of each row
        u = ca.SX.sym("u", m)
        ng = g_node.shape[0]
        self._state_rows = slice(0, 0)
        if ng:               # at the nodes 1..N-1, then the sub-steps interval by interval
            rows.append(ca.vertcat(ca.vec(g_node[:, 1:]), ca.vec(g_inner)))
            lower.append(np.zeros(rows[-1].numel()))
            stages.append(np.concatenate([np.repeat(np.arange(1, N), ng),
                                          np.repeat(np.arange(N), g_inner.shape[0])]))
            self._state_rows = slice(gaps.numel(), gaps.numel() + rows[-1].numel())
        if cons.controls and d > 0:              # the Bernstein coefficients bound u(tau)
            C = ca.reshape(U, m * (d + 1), N)
            gu = ca.Function("gu", [u], [cons.control_g(model, u)])
            for row in controls.bernstein_matrix(d):
                basis = np.kron(row, np.eye(m))
                rows.append(ca.vec(gu.map(N)(ca.mtimes(ca.DM(basis), C))))
                lower.append(np.zeros(rows[-1].numel()))
                stages.append(np.repeat(np.arange(N), rows[-1].numel() // N))
        if cons.path_length is not None:
            rows.append(cons.path_length - self._path_length(X, U, sub, h))
            lower.append(np.zeros(1))
            stages.append(np.array([N]))             # fatrop refuses it (check_settings)
        self._row_stage = np.concatenate(stages)
        lbg = np.concatenate(lower)
        ubg = np.concatenate([np.zeros(gaps.numel()), np.full(lbg.size - gaps.numel(), np.inf)])
        return ca.vertcat(*rows), lbg, ubg

    def _path_length(self, X, U, sub, h):
        """int |p'| dt of the path point p, by Simpson's rule on the speed at the interval
        start and the M sub-steps (trapezoid for odd M): O(h^4), where chords would always
        fall short of the arc; h the interval length."""
        squared, w = self._squared_speeds(X, U, sub)
        return h * ca.sum1(ca.mtimes(ca.DM(w).T, ca.sqrt(squared + 1e-24)).T)

    def _squared_speeds(self, X, U, sub):
        """|p'|^2 of the path point at the interval starts and the M sub-steps, shape
        (M + 1, N), and the quadrature weights of those points (Simpson's, or the
        trapezoid's for odd M), shape (M + 1,), summing to 1."""
        s, model = self.settings, self.problem.model
        N, d, M, m = s["N"], s["degree"], self._substeps, model.m
        point = ca.vertcat(*[model.q[model.state_index(k)] if k in model.state_names
                             else model.outputs[k] for k in model.roles["path"]])
        rhs = model.f_sym + ca.mtimes(model.G_sym, model.u)      # parameters symbolic
        squared = ca.Function("speed2", [model.q, model.u, model.params], [ca.sumsqr(
            ca.mtimes(ca.jacobian(point, model.q), rhs))], {"is_diff_in": [True, True, False]})
        if M % 2 == 0:
            w = np.ones(M + 1)
            w[1:-1:2], w[2:-1:2] = 4, 2
            w = w / (3 * M)
        else:
            w = np.full(M + 1, 1.0 / M)
            w[[0, -1]] = 0.5 / M
        C = ca.reshape(U, m * (d + 1), N)
        rows = []
        for j, tau in enumerate(np.linspace(0.0, 1.0, M + 1)):
            states = X[:, :-1] if j == 0 else sub[:, j - 1::M]
            basis = np.kron([tau ** i for i in range(d + 1)], np.eye(m))
            rows.append(squared.map(N)(states, ca.mtimes(ca.DM(basis), C), self._P))
        return ca.vertcat(*rows), w

    def _length_term(self, X, U, sub, h):
        """The path length as an objective, in epigraph form: slacks S >= 0 at the
        quadrature points with S^2 >= |p'|^2, and the length h sum w_j S_j.  The length
        itself, a norm, is not differentiable where the point stops, which is where a
        shortest path turns (a unicycle turning on the spot); the epigraph's rows are
        smooth.  Returns the slacks, the length and the rows S^2 - |p'|^2 (>= 0)."""
        squared, w = self._squared_speeds(X, U, sub)
        S = ca.MX.sym("S", *squared.shape)
        self._speed = ca.Function("speed", [X, U, self._P, self._T],
                                  [ca.sqrt(squared)])     # the sub-steps depend on T
        length = h * ca.sum1(ca.mtimes(ca.DM(w).T, S).T)
        return S, length, ca.vec(S ** 2 - squared)

    def _bounds(self, N, d):
        """Start and goal fixed; control bounds on the coefficients of degree-0 controls."""
        model, pb = self.problem.model, self.problem
        n, m = model.n, model.m
        xlo = np.full((n, N + 1), -np.inf)
        xhi = np.full((n, N + 1), np.inf)
        xlo[:, 0] = xhi[:, 0] = pb.q0
        if pb.goal.identity:                 # else the goal residual's rows hold it
            xlo[:, -1] = xhi[:, -1] = pb.qd
        ulo = np.full((m * (d + 1), N), -np.inf)
        uhi = np.full((m * (d + 1), N), np.inf)
        if d == 0:
            for name, (lo, hi) in pb.constraints.controls.items():
                i = model.control_names.index(name)
                ulo[i], uhi[i] = lo, hi
        self.lbx = np.concatenate([xlo.ravel(order="F"), ulo.ravel(order="F")])
        self.ubx = np.concatenate([xhi.ravel(order="F"), uhi.ravel(order="F")])
        self.lbx = np.concatenate([self.lbx, np.zeros(self._slacks)])
        self.ubx = np.concatenate([self.ubx, np.full(self._slacks, np.inf)])
        if self.free:
            self.lbx = np.append(self.lbx, pb.horizon.lower)
            self.ubx = np.append(self.ubx, pb.horizon.upper)

    def _parameter_values(self) -> np.ndarray:
        """The model's parameter values, in the order of its symbols."""
        return np.array([float(v) for v in self.problem.model.parameter_values.values()])

    def _nlp_parameters(self) -> np.ndarray:
        """The NLP's parameter vector p: the fixed T, the model's parameter values and a
        goal's numbers (their order in :meth:`build`)."""
        pb = self.problem
        head = [] if self.free else [pb.T]
        tail = [] if pb.goal.identity else list(pb.goal.parameters)
        return np.array(head + list(self._parameter_values()) + tail, float)

    def initial_guess(self, control, lbg=None) -> np.ndarray:
        """The start of the NLP: ``control`` projected onto the grid, and as states its
        simulation by the planner's own step or, with state or path constraints, the
        straight line from the start to the goal state where that is the more nearly
        feasible (the largest violation of a constraint row or bound, IPOPT's primal
        infeasibility, is the smaller; ``lbg``: the rows' lower bounds, the margin
        included).  A plan's own simulation meets every row (a warm start); a rough
        initial control's may end far from the goal, its whole error in the last
        interval's gap, which the barrier then closes in steps of 1e-3 (1346 iterations on
        src_constrained, 631 from the line).  Without constraints the simulation is kept:
        from the line IPOPT found other minima on the hard suite's base rotations (20.95
        against 20.61 for -pi/2)."""
        s, pb = self.settings, self.problem
        N, d = s["N"], s["degree"]
        u0 = controls.project(control, np.linspace(0.0, pb.T, N + 1), d)
        coeffs = u0.params[:, 2:].T                          # (m (d+1), N)
        h = pb.T / N
        params = self._parameter_values()
        X = np.array(self.step.mapaccum(N)(pb.q0, coeffs, h, self._derived(params))[0])
        simulated = np.hstack([pb.q0[:, None], X])
        starts = [self._start(simulated, coeffs, params)]
        self._states_from = "the simulation"
        if pb.goal.identity and self._state_rows.stop > self._state_rows.start:
            line = np.linspace(pb.q0, pb.qd, N + 1).T
            starts.append(self._start(line, coeffs, params))
        if len(starts) == 1:
            return starts[0]
        lbg = self.lbg if lbg is None else lbg
        violation = [self._violation(w, lbg) for w in starts]
        self._states_from = ["the simulation", "the straight line"][int(np.argmin(violation))]
        return starts[int(np.argmin(violation))]

    def _start(self, X, coeffs, params) -> np.ndarray:
        """The NLP's unknowns from states X (n, N + 1) and control coefficients."""
        pb = self.problem
        tail = [pb.T] if self.free else []
        slacks = [] if not self._slacks else \
            1.1 * np.array(self._speed(X, coeffs, params, pb.T)).ravel(order="F") + 1e-3
        return np.concatenate([X.ravel(order="F"), coeffs.ravel(order="F"), slacks, tail])

    def _violation(self, w: np.ndarray, lbg: np.ndarray) -> float:
        """The largest violation of a constraint row at ``w`` moved into its bounds (as
        IPOPT moves its start)."""
        w = np.clip(w, self.lbx, self.ubx)
        g = np.array(self._g(w, self._nlp_parameters())).ravel()
        worst = np.maximum(lbg - g, g - self.ubg)
        return float(np.max(np.nan_to_num(worst, nan=np.inf), initial=0.0))

    def _first_guess(self):
        """The control to start from, and where it comes from."""
        guess, pb = self.settings["initial_guess"], self.problem
        if guess is None:
            return pb.initial_control, "the initial control", None
        if "result" in guess:
            return (from_result(guess["result"], pb.model.m, pb.T, pb.base_dir,
                                "solver.settings.initial_guess.result"),
                    f"the control in {guess['result']}", None)
        other = self.consult(guess["planner"])
        if other.success:
            return other.control, f"the verified {other.solver} plan", other.solver
        self.log(f"ipopt: initial guess: {guess['planner']} did not give a verified plan "
                 f"({other.status}); starting from the initial control")
        return pb.initial_control, "the initial control", guess["planner"]

    def plan(self) -> PlanOutcome:
        """The NLP from the first guess; where IPOPT fails, once more from the first
        ``retry_from`` planner's verified plan; where the verification finds a constraint
        violated between the nodes, again with a wider margin (:meth:`_widen_margin`).  No
        IPOPT solve after the first starts once ``time_limit`` has passed since the start,
        so the planner's own solves end within twice ``time_limit`` (a consulted planner,
        the retry's or the initial guess's, runs within its own safety net)."""
        self._bounds(self.settings["N"], self.settings["degree"])
        self.margin = self.settings["constraint_margin"]
        self._deadline = time.perf_counter() + self.settings["time_limit"]
        control, origin, used = self._first_guess()
        outcome = self._solve_from(control, origin)
        if outcome.success or outcome.status is Status.TIME_LIMIT:   # a retry would double it
            return self._widen_margin(outcome)
        for other in self.settings["retry_from"]:
            if time.perf_counter() > self._deadline:
                break
            if other == used or self.consult_applies(other) is not None:
                continue
            result = self.consult(other)
            if not result.success or time.perf_counter() > self._deadline:
                continue
            self.log(f"ipopt: {outcome.status} from {origin}; restarting from the verified "
                     f"{other} plan")
            second = self._solve_from(result.control, f"the verified {other} plan")
            second.iterations += outcome.iterations
            second.history = outcome.history + second.history
            second.extra["retry"] = {"first_status": outcome.status.value,
                                     "first_message": outcome.message, "restarted_from": other}
            return self._widen_margin(second)
        return outcome

    def _widen_margin(self, outcome: PlanOutcome) -> PlanOutcome:
        """While the driver's verification finds a constraint violated between the points
        where the NLP imposes it, solve again from the plan with the margin ten times
        larger (up to 1e-2; a margin of 0 turns the back-off off)."""
        pb = self.problem
        while outcome.success and self.margin > 0 and self._verify is not None \
                and self._state_rows.stop > self._state_rows.start:
            verification = self._verify(outcome.control)
            broken = [] if verification is None else violations(pb, verification)
            if not broken or self.margin >= 1e-2:
                break
            if time.perf_counter() > self._deadline:
                self.log(f"ipopt: between the nodes {describe_violation(worst_violation(broken))}"
                         f"; time_limit has passed: no solve with a wider margin")
                break
            self.log(f"ipopt: between the nodes {describe_violation(worst_violation(broken))}"
                     f"; solving again with margin {10 * self.margin:g}")
            self.margin = 10 * self.margin
            again = self._solve_from(outcome.control, f"its own plan, margin {self.margin:g}")
            again.iterations += outcome.iterations
            again.history = outcome.history + again.history
            outcome = again
        outcome.extra["constraint_margin"] = self.margin
        return outcome

    def _solve_from(self, control, origin: str) -> PlanOutcome:
        s, pb, model = self.settings, self.problem, self.problem.model
        N, d, n, m = s["N"], s["degree"], model.n, model.m
        back = "fatrop" if self.fatrop else "IPOPT"
        lbg = self.lbg.copy()
        lbg[self._state_rows] = self.margin
        extra = {"p": self._nlp_parameters()}
        x0, lbx, ubx, ubg = self.initial_guess(control, lbg), self.lbx, self.ubx, self.ubg
        self.log(f"ipopt: {N} intervals ({s['integrator']}), {self.lbx.size} unknowns, "
                 f"{self.lbg.size} constraints; {back} iterating from {origin} (states: "
                 f"{self._states_from})")
        if self.fatrop:              # stage by stage (the gap rows' bounds are zero)
            x0, lbx, ubx = (_scatter(v, self._order) for v in (x0, lbx, ubx))
            lbg, ubg = lbg[self._rows], ubg[self._rows]
        sol = self.solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **extra)
        stats = self.solver.stats()
        w = np.array(sol["x"]).ravel()
        if self.fatrop:
            w = w[self._order]
        T = float(w[-1]) if self.free else pb.T
        coeffs = w[n * (N + 1):n * (N + 1) + m * (d + 1) * N].reshape(m * (d + 1), N, order="F")
        grid = np.linspace(0.0, T, N + 1)
        control = controls.piecewise_polynomial(grid, coeffs.T.reshape(N, d + 1, m))
        x_end = np.array(self.step.mapaccum(N)(pb.q0, coeffs, T / N, self._derived(
            self._parameter_values()))[0])[:, -1]
        its = stats.get("iterations", {})
        history = [{"iteration": k, "objective": float(o), "infeasibility": float(i)}
                   for k, (o, i) in enumerate(zip(its.get("obj", []), its.get("inf_pr", [])))]
        ret = stats.get("return_status", "unknown")
        status = IPOPT_STATUS.get(ret, Status.SOLVER_ERROR)
        if self.fatrop:
            g = np.array(sol["g"]).ravel()
            violation = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
            status, ret = self._fatrop_status(stats, violation)
        message = f"{back} from {origin}: {ret}" + ("" if status.success else
                                                   f" - {status.remedy}")
        self.log(f"ipopt: {ret} after {stats.get('iter_count', 0)} iterations from {origin}, "
                 f"objective {float(sol['f']):.6e}" + (f", T = {T:.6g}" if self.free else ""))
        return PlanOutcome(status, message, control, int(stats.get("iter_count", 0)), history,
                           pb.goal.error(x_end), {"initial_guess": origin,
                                                  "initial_states": self._states_from,
                                                  "expanded": self.expanded,
                                                  **self._compiled},
                           T if self.free else None)

    def _fatrop_status(self, stats: dict, violation: float):
        """fatrop's outcome as a status and a word: its return flag 0 is success; at its
        iteration limit, max_iterations; a stop with every constraint met to 1e-6 (fatrop
        gives up when the dual infeasibility stalls above tol, near 1e-7 on constrained
        tasks, its iterate a hair inside the margin's back-off) counts as IPOPT's
        Solved_To_Acceptable_Level: the verification decides; any other stop a solver
        error."""
        if stats.get("success"):
            return Status.SOLVED, "Solve_Succeeded"
        limit = {**DEFAULT_FATROP_OPTIONS, **self.settings["fatrop"]}.get("max_iter", 1000)
        if int(stats.get("iter_count", 0)) >= int(limit):
            return Status.MAX_ITERATIONS, "Maximum_Iterations_Exceeded"
        if violation <= 1e-6 and int(stats.get("iter_count", 0)) > 0:
            return Status.SOLVED, "Solved_To_Acceptable_Level"
        return Status.SOLVER_ERROR, f"fatrop return flag {stats.get('return_status')}"
