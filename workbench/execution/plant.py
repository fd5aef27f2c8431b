"""The perturbed plant over one stretch of a plan: the model with parameters as inputs, the
plan's control plus a held correction, clipped at the actuators' limits, and the control
energy, integrated by CVODES (one integrator per model and plan, shared by every draw)."""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

BIG = 1e30


@lru_cache(maxsize=16)
def plant_segment(model, control_fn: ca.Function, tol: float):
    """[q; E] over one segment, s in [0, 1], t = t0 + s h, u = clip(u*(t) + v, -s, s),
    E' = |u|^2; inputs t0, h, the plan's segment parameters, v, the limits, the model's
    parameters."""
    n, m = model.n, model.m
    x = ca.SX.sym("x", n + 1)
    s, t0, h = ca.SX.sym("s"), ca.SX.sym("t0"), ca.SX.sym("h")
    pu = ca.SX.sym("pu", control_fn.size1_in(1))
    v, limit = ca.SX.sym("v", m), ca.SX.sym("limit", m)
    u = ca.fmin(ca.fmax(control_fn(t0 + s * h, pu) + v, -limit), limit)
    rhs = model.f_sym + ca.mtimes(model.G_sym, model.u)
    rhs = ca.substitute(ca.substitute(rhs, model.u, u), model.q, x[:n])
    dae = {"x": x, "t": s, "p": ca.vertcat(t0, h, pu, v, limit, model.params),
           "ode": h * ca.vertcat(rhs, ca.sumsqr(u))}
    return ca.integrator("plant", "cvodes", dae, 0.0, 1.0,
                         {"abstol": tol, "reltol": tol, "max_num_steps": 100000,
                          "disable_internal_warnings": True, "show_eval_warnings": False})
