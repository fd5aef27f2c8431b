"""Evaluate a CasADi SX Function on many points at once with numpy.

CasADi's virtual machine evaluates an SX Function point by point (about 10 ns per
instruction); ``Function.map`` repeats that.  For a search that evaluates one small
expression at thousands of points, replaying the Function's instruction list once with
numpy arrays is several times faster.  Only elementwise operations are supported; a
Function with any other instruction is refused at construction, so callers can fall
back to ``Function.map``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

_OPS = {
    ca.OP_ADD: np.add, ca.OP_SUB: np.subtract, ca.OP_MUL: np.multiply, ca.OP_DIV: np.divide,
    ca.OP_NEG: np.negative, ca.OP_SQ: np.square, ca.OP_TWICE: lambda a: 2.0 * a,
    ca.OP_INV: lambda a: 1.0 / a, ca.OP_SQRT: np.sqrt, ca.OP_EXP: np.exp, ca.OP_LOG: np.log,
    ca.OP_SIN: np.sin, ca.OP_COS: np.cos, ca.OP_TAN: np.tan, ca.OP_ASIN: np.arcsin,
    ca.OP_ACOS: np.arccos, ca.OP_ATAN: np.arctan, ca.OP_ATAN2: np.arctan2,
    ca.OP_SINH: np.sinh, ca.OP_COSH: np.cosh, ca.OP_TANH: np.tanh, ca.OP_FABS: np.abs,
    ca.OP_SIGN: np.sign, ca.OP_POW: np.power, ca.OP_CONSTPOW: np.power,
    ca.OP_FMIN: np.minimum, ca.OP_FMAX: np.maximum, ca.OP_FLOOR: np.floor,
    ca.OP_CEIL: np.ceil,
}


class NumpyFunction:
    """``f`` replayed on arrays: ``call(x1, x2, ...)`` with ``x_i`` of shape (numel_i, P)
    returns a list of arrays of shape (numel_o, P), one per output (dense)."""

    def __init__(self, f: ca.Function):
        if not f.is_a("SXFunction"):
            raise ValueError(f"{f.name()}: only SX Functions can be replayed")
        self.n_out = f.n_out()
        self.sizes = [f.numel_out(i) for i in range(self.n_out)]
        self.work = f.sz_w()
        program = []
        for k in range(f.n_instructions()):
            op, ins, out = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_INPUT:
                program.append(("in", out[0], (ins[0], ins[1])))
            elif op == ca.OP_OUTPUT:
                program.append(("out", ins[0], (out[0], out[1])))
            elif op == ca.OP_CONST:
                program.append(("const", out[0], f.instruction_constant(k)))
            elif op in _OPS:
                program.append((_OPS[op], out[0], tuple(ins)))
            else:
                raise ValueError(f"{f.name()}: operation {op} cannot be vectorised")
        self.program = program

    def __call__(self, *args):
        args = [np.atleast_2d(np.asarray(a, float)) for a in args]
        points = max(a.shape[1] for a in args)
        w = [None] * self.work
        outs = [np.zeros((s, points)) for s in self.sizes]
        with np.errstate(all="ignore"):          # NaN/inf are the caller's business
            for step, target, data in self.program:
                if step == "in":
                    w[target] = args[data[0]][data[1]]
                elif step == "out":
                    outs[data[0]][data[1]] = w[target]
                elif step == "const":
                    w[target] = data
                else:
                    w[target] = step(*(w[i] for i in data))
        return outs
