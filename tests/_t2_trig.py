"""A quick exact test that a trigonometric rational expression vanishes identically, for the
tests that prove identities with SymPy (on the SRC URDF's (21): 0.7 s where trigsimp takes 3)."""

import sympy as sp


def vanishes_identically(expr: sp.Expr) -> bool:
    """True iff ``expr``, rational in parameters and in sines and cosines of sums of angles,
    is zero for all angles: sin and cos of sums expanded into those of the angles
    (expand_trig), each cos(a), sin(a) replaced by symbols c, s, the numerator divided by
    s^2 + c^2 - 1 in s, angle by angle.  A zero remainder puts the numerator in the ideal
    of the unit circles (zero at every angle); a nonzero one, linear in every s, is not
    zero at some angle (a + b s vanishing at s and -s needs a = b = 0)."""
    expr = sp.expand_trig(expr)
    angles = sorted({f.args[0] for f in expr.atoms(sp.sin, sp.cos)}, key=str)
    assert all(isinstance(a, sp.Symbol) for a in angles), angles
    c = sp.symbols(f"c0:{len(angles)}")
    s = sp.symbols(f"s0:{len(angles)}")
    numerator = sp.numer(sp.together(expr)).subs(
        {**{sp.cos(a): ck for a, ck in zip(angles, c)},
         **{sp.sin(a): sk for a, sk in zip(angles, s)}})
    numerator = sp.expand(numerator)
    for ck, sk in zip(c, s):
        numerator = sp.rem(numerator, sk ** 2 + ck ** 2 - 1, sk)
    return sp.expand(numerator) == 0
