"""SIMO QRAWCP with k = 2 subsystems, thesis (3.22)-(3.46), derived by SymPy.

One input drives two second-order subsystems ``P_k = b_k/(s^2 + a_k1 s + a_k0)`` (3.32), each
with its own PID ``C_k = (kd_k s^2 + kp_k s + ki_k)/s``.  The closed loop ``1 + P1 C1 + P2 C2 = 0``
(3.33) times ``s D1 D2`` gives the characteristic polynomial (3.36)

    s D1 D2 + b1 Nc1 D2 + b2 Nc2 D1,

monic of degree 5.  Matching it with the target ``s^5 + p4 s^4 + ... + p0`` (3.39) whose roots
are the four LQR poles and one compensating pole (3.41)-(3.46) gives 5 equations, linear in the
6 gains ``g = [kp1, ki1, kd1, kp2, ki2, kd2]``: ``M g = rhs`` (3.40).  :func:`simo_matching`
derives M and rhs from the coefficients; :func:`printed_3_40` is the matrix as printed and
:func:`compare_with_printed` lists the entries that differ (decided by the derivation).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by

__all__ = [
    "simo_symbols",
    "characteristic_polynomial",
    "target_polynomial",
    "target_from_poles",
    "SimoMatching",
    "simo_matching",
    "printed_3_40",
    "compare_with_printed",
    "simo_function",
]

ROWS = (4, 3, 2, 1, 0)  # row i of (3.40) is the coefficient of s^ROWS[i]


@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def simo_symbols() -> SimpleNamespace:
    """Symbols: s, a10, a11, a20, a21, b1, b2, the six gains and p0..p4, lam1..lam4, lamc."""
    s = sympy.Symbol("s")
    a10, a11, a20, a21 = sympy.symbols("a10 a11 a20 a21", real=True)
    b1, b2 = sympy.symbols("b1 b2", real=True)
    gains = sympy.symbols("kp1 ki1 kd1 kp2 ki2 kd2", real=True)
    p = sympy.symbols("p0:5", real=True)
    lams = sympy.symbols("lambda1:5")
    lamc = sympy.Symbol("lambda_c")
    return SimpleNamespace(
        s=s, a10=a10, a11=a11, a20=a20, a21=a21, b1=b1, b2=b2, gains=gains, p=p,
        lams=lams, lamc=lamc,
    )


@verified_by(
    "tests/test_simo.py::test_characteristic_polynomial_is_3_36",
    equations=("3.36", "3.37", "3.38"),
)
def characteristic_polynomial() -> sympy.Poly:
    """(3.36)-(3.38): ``s D1 D2 + b1 Nc1 D2 + b2 Nc2 D1`` as a Poly in s.

    Examples
    --------
    >>> characteristic_polynomial().degree()
    5
    """
    S = simo_symbols()
    s = S.s
    kp1, ki1, kd1, kp2, ki2, kd2 = S.gains
    D1 = s**2 + S.a11 * s + S.a10
    D2 = s**2 + S.a21 * s + S.a20
    Nc1 = kd1 * s**2 + kp1 * s + ki1
    Nc2 = kd2 * s**2 + kp2 * s + ki2
    return sympy.Poly(s * D1 * D2 + S.b1 * Nc1 * D2 + S.b2 * Nc2 * D1, s)


@verified_by(
    "tests/test_derive_crosschecks.py::test_simo_target_and_generated_matrix_numerically",
    equations=("3.39",),
)
def target_polynomial() -> sympy.Poly:
    """(3.39): ``s^5 + p4 s^4 + p3 s^3 + p2 s^2 + p1 s + p0``."""
    S = simo_symbols()
    return sympy.Poly(S.s**5 + sum(S.p[j] * S.s**j for j in range(5)), S.s)


@verified_by(
    "tests/test_simo.py::test_target_from_poles_3_41_3_46",
    equations=("3.41", "3.42", "3.43", "3.44", "3.45", "3.46"),
)
def target_from_poles() -> dict[sympy.Symbol, sympy.Expr]:
    """(3.41)-(3.46): ``p_j`` from the pole locations lambda1..lambda4 and the compensating pole
    lambda_c, i.e. the coefficients of ``prod (s - lambda)``: ``p_j = (-1)^(5-j) e_(5-j)``.
    ((3.46) prints ``lambda5`` for the compensating pole.)"""
    S = simo_symbols()
    roots = list(S.lams) + [S.lamc]
    poly = sympy.Poly(sympy.prod([S.s - x for x in roots]), S.s)
    coeffs = poly.all_coeffs()[::-1]  # low first
    return {S.p[j]: sympy.expand(coeffs[j]) for j in range(5)}


@dataclass(frozen=True, eq=False)
class SimoMatching:
    """(3.40) as derived: ``M`` (5 x 6), ``rhs`` (5 x 1); row i is the power ``rows[i]``."""

    M: sympy.Matrix
    rhs: sympy.Matrix
    gains: tuple
    rows: tuple


@verified_by(
    "tests/test_simo.py::test_solve_simo_reproduces_target",
    "tests/test_simo.py::test_matrix_reproduces_characteristic_polynomial",
    equations=("3.38", "3.39", "3.40"),
)
@functools.cache
def simo_matching() -> SimoMatching:
    """Coefficient matching of (3.38) with (3.39): the 5 x 6 linear system ``M g = rhs``."""
    S = simo_symbols()
    char = characteristic_polynomial()
    tgt = target_polynomial()
    M = sympy.zeros(5, 6)
    rhs = sympy.zeros(5, 1)
    for i, j in enumerate(ROWS):
        eq = sympy.expand(tgt.coeff_monomial(S.s**j) - char.coeff_monomial(S.s**j))
        # eq = rhs_i - M_i . g  (linear in g)
        for col, g in enumerate(S.gains):
            M[i, col] = sympy.expand(-eq.coeff(g))
        rhs[i, 0] = sympy.expand(eq.subs({g: 0 for g in S.gains}))
    return SimoMatching(M=M, rhs=rhs, gains=tuple(S.gains), rows=ROWS)


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_3_40() -> tuple[sympy.Matrix, sympy.Matrix]:
    """The matrix and right-hand side of (3.40) exactly as printed."""
    S = simo_symbols()
    b1, b2, a10, a11, a20, a21 = S.b1, S.b2, S.a10, S.a11, S.a20, S.a21
    M = sympy.Matrix([
        [0, 0, b1, 0, 0, b2],
        [b1, 0, b1 * a21, 0, 0, 0],
        [0, b1, b1 * a20, 0, b2, b2 * a10],
        [b1 * a20, b1 * a21, 0, b2 * a10, b2 * a11, 0],
        [0, b1 * a20, 0, 0, b2 * a10, 0],
    ])
    p0, p1, p2, p3, p4 = S.p
    rhs = sympy.Matrix([
        p4 - a11 - a21,
        p3 - a10 - a20,
        p2 - a21 * a10 - a11 * a20,
        p1 - a10 * a20,
        p0,
    ])
    return M, rhs


@not_derivation(
    "a comparison tool: derived against printed, decided by an exact zero test; the "
    "derivations it compares carry their checks"
)
def compare_with_printed() -> list[dict]:
    """Entries where the printed (3.40) differs from the derivation:
    ``[{"power": j, "column": gain name or "rhs", "derived": expr, "printed": expr}]``."""
    der = simo_matching()
    M, rhs = printed_3_40()
    out = []
    for i, j in enumerate(ROWS):
        for col, g in enumerate(der.gains):
            if sympy.expand(der.M[i, col] - M[i, col]) != 0:
                out.append({"power": j, "column": str(g), "derived": der.M[i, col],
                            "printed": M[i, col]})
        if sympy.expand(der.rhs[i, 0] - rhs[i, 0]) != 0:
            out.append({"power": j, "column": "rhs", "derived": der.rhs[i, 0],
                        "printed": rhs[i, 0]})
    return out


@verified_by(
    "tests/test_derive_crosschecks.py::test_simo_target_and_generated_matrix_numerically",
    equations=("3.40",),
)
def simo_function():
    """Generated vectorised function (derive/codegen.py)
    ``f(a10, a11, a20, a21, b1, b2, p0, p1, p2, p3, p4)`` -> {"M_i_j", "rhs_i"} for (3.40)."""
    from derive import codegen

    S = simo_symbols()
    m = simo_matching()
    exprs = {}
    for i in range(5):
        for j in range(6):
            exprs[f"M_{i}_{j}"] = m.M[i, j]
        exprs[f"rhs_{i}"] = m.rhs[i, 0]
    args = [S.a10, S.a11, S.a20, S.a21, S.b1, S.b2, *S.p]
    return codegen.generate(
        "simo_3_40", exprs, args,
        doc="SIMO QRAWCP (k = 2): the 5 x 6 system (3.40) as derived from (3.36)-(3.39).",
    )
