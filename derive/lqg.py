"""The LQG problem (3.110)-(3.128) in closed form for orders n = 1, 2, and the LQG-QRAWCP
matching of Section 3.6 ((3.131)-(3.135) position, (3.141)-(3.144) velocity).  SymPy only.

Realisation (controllable canonical form (3.12)/(3.132)): ``A`` companion with last row
``[-a0, ..., -a_{n-1}]``, ``B = b e_n``, ``C = c e_1^T``, process noise with the input
(``G = B``), ``Q = diag(q1, .., qn)``, ``R = r``, ``W = w``, ``V = v`` (scalars).  For
(3.132) ``b = beta_1`` and ``c = 1``; ``pidkit lqg`` uses ``b = 1``, ``c = b0``.

Method (ours, instead of solving the Riccati equations symbolically, which gives a quartic):
the regulator and filter characteristic polynomials follow from the return-difference
(Chang-Letov) identities

    Δc(s) Δc(-s) = Δ(s) Δ(-s) + (b^2/r) (q1 - q2 s^2 [+ ...]),     (regulator, (3.117))
    Δf(s) Δf(-s) = Δ(s) Δ(-s) + (c^2 b^2 w / v),                  (filter, (3.120), G = B)

with ``Δ = det(sI - A)``; taking the Hurwitz spectral factor gives, for n = 2,
``Δc = s^2 + c1 s + c0``, ``c0 = sqrt(a0^2 + b^2 q1/r)``,
``c1 = sqrt(a1^2 - 2 a0 + 2 c0 + b^2 q2/r)`` (and ``f0, f1`` alike with ``q1 -> c^2 w/v``,
``q2 -> 0``).  The gains follow by comparing coefficients: ``K = [c0 - a0, c1 - a1]/b``
(``A - BK`` is again companion) and ``L`` from ``det(sI - A + LC) = Δf``; the Riccati solutions
from ``K = R^-1 B^T P`` (3.116), ``L = Pe C^T V^-1`` (3.121) and the remaining ARE entries.
``tests/test_lqg.py`` checks every formula against scipy's Riccati solver.
The compensator (3.133) ``H(s) = K (sI - A + BK + LC)^-1 L`` is then expanded exactly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy

from derive.checks import verified_by
from derive.errors import InputError

__all__ = ["LqgSymbolic", "lqg_symbolic", "position_matching", "riccati_residuals",
           "velocity_matching"]

s = sympy.Symbol("s")
a0, a1, b, c = sympy.symbols("a0 a1 b c", real=True)
q1, q2, r, w, v = sympy.symbols("q1 q2 r w v", positive=True)

#: QUBE symbols of Section 3.6: model gain, time constant, the coefficient a0 of (3.129),
#: the derivative and integral gains chosen, and the compensator coefficients l1, l2.
Kq, tau, a0q = sympy.symbols("K tau a_0", positive=True)
Kd, Ki, Kp, l1, l2, lam = sympy.symbols("K_d K_i K_p l_1 l_2 lambda", real=True)


@dataclass(frozen=True)
class LqgSymbolic:
    """Closed-form LQG solution for order ``n``: everything a SymPy expression in the symbols
    ``a0 (a1) b c q1 (q2) r w v`` and ``s``.

    ``K`` (1 x n), ``L`` (n x 1), ``P_reg``, ``P_filt`` (n x n) Matrices; ``regulator_poly``,
    ``filter_poly`` (monic in s); ``num``/``den``: the compensator H(s) (highest power first,
    ``den`` monic = ``s^n + l1 s^(n-1) + ...``); ``A, B, C`` the realisation.
    """

    n: int
    A: sympy.Matrix
    B: sympy.Matrix
    C: sympy.Matrix
    K: sympy.Matrix
    L: sympy.Matrix
    P_reg: sympy.Matrix
    P_filt: sympy.Matrix
    regulator_poly: sympy.Expr
    filter_poly: sympy.Expr
    num: list
    den: list

    @property
    def symbols(self) -> list[sympy.Symbol]:
        return [a0, b, c, q1, r, w, v] if self.n == 1 else [a0, a1, b, c, q1, q2, r, w, v]


def _realisation(n: int):
    if n == 1:
        A = sympy.Matrix([[-a0]])
    else:
        A = sympy.Matrix([[0, 1], [-a0, -a1]])
    B = sympy.zeros(n, 1)
    B[n - 1, 0] = b
    C = sympy.zeros(1, n)
    C[0, 0] = c
    return A, B, C


@verified_by(
    "tests/test_lqg.py::test_closed_form_matches_numeric",
    "tests/test_lqg.py::test_closed_form_n2_riccati_residual_numeric",
    equations=("3.117", "3.120"),
)
@functools.cache
def lqg_symbolic(n: int) -> LqgSymbolic:
    """The closed-form LQG design of order ``n`` in {1, 2} (see the module docstring).

    Parameters
    ----------
    n : int
        The plant order, 1 or 2.
    """
    if n not in (1, 2):
        raise InputError(f"the closed-form LQG is derived for n = 1 or 2, not {n!r}")
    A, B, C = _realisation(n)
    if n == 1:
        # Δ = s + a0; Δc = s + c0 with c0^2 = a0^2 + b^2 q1/r; A - bK = -c0
        c0 = sympy.sqrt(a0**2 + b**2 * q1 / r)
        f0 = sympy.sqrt(a0**2 + c**2 * b**2 * w / v)
        K = sympy.Matrix([[(c0 - a0) / b]])
        L = sympy.Matrix([[(f0 - a0) / c]])
        P_reg = sympy.Matrix([[r * K[0, 0] / b]])
        P_filt = sympy.Matrix([[v * L[0, 0] / c]])
        reg_poly = s + c0
        filt_poly = s + f0
    else:
        c0 = sympy.sqrt(a0**2 + b**2 * q1 / r)
        c1 = sympy.sqrt(a1**2 - 2 * a0 + 2 * c0 + b**2 * q2 / r)
        f0 = sympy.sqrt(a0**2 + c**2 * b**2 * w / v)
        f1 = sympy.sqrt(a1**2 - 2 * a0 + 2 * f0)
        K = sympy.Matrix([[(c0 - a0) / b, (c1 - a1) / b]])
        la = (f1 - a1) / c
        lb = (f0 - a0 - a1 * (f1 - a1)) / c
        L = sympy.Matrix([[la], [lb]])
        # (3.116): K = B^T P / r -> p12 = r k1/b, p22 = r k2/b; ARE (1,2) entry gives p11
        p12, p22 = r * K[0, 0] / b, r * K[0, 1] / b
        p11 = a1 * p12 + a0 * p22 + b**2 * p12 * p22 / r
        P_reg = sympy.Matrix([[p11, p12], [p12, p22]])
        # (3.121): L = Pe C^T / v -> e11 = v la/c, e12 = v lb/c; ARE (1,2) entry gives e22
        e11, e12 = v * la / c, v * lb / c
        e22 = a0 * e11 + a1 * e12 + c**2 * e11 * e12 / v
        P_filt = sympy.Matrix([[e11, e12], [e12, e22]])
        reg_poly = s**2 + c1 * s + c0
        filt_poly = s**2 + f1 * s + f0
    Ac = A - B * K - L * C
    M = s * sympy.eye(n) - Ac
    den = sympy.Poly(sympy.expand(M.det()), s).all_coeffs()
    num_expr = sympy.expand((K * M.adjugate() * L)[0, 0])
    num = sympy.Poly(num_expr, s).all_coeffs()
    num = [sympy.Integer(0)] * (n - len(num)) + num
    return LqgSymbolic(n=n, A=A, B=B, C=C, K=K, L=L, P_reg=P_reg, P_filt=P_filt,
                       regulator_poly=reg_poly, filter_poly=filt_poly, num=num, den=den)


@verified_by(
    "tests/test_lqg.py::test_closed_form_n2_riccati_residual_numeric",
    equations=("3.117", "3.120"),
)
def riccati_residuals(sol: LqgSymbolic) -> tuple[sympy.Matrix, sympy.Matrix]:
    """The residuals of (3.117) and (3.120) for the closed-form solution (zero matrices).

    Parameters
    ----------
    sol : LqgSymbolic
        A closed-form design (:func:`lqg_symbolic`).

    Examples
    --------
    The closed forms solve both Riccati equations:

    >>> import sympy
    >>> [sympy.simplify(r) for r in riccati_residuals(lqg_symbolic(1))]
    [Matrix([[0]]), Matrix([[0]])]
    """
    A, B, C = sol.A, sol.B, sol.C
    Q = sympy.diag(q1) if sol.n == 1 else sympy.diag(q1, q2)
    P, E = sol.P_reg, sol.P_filt
    reg = A.T * P + P * A + Q - P * B * B.T * P / r
    filt = A * E + E * A.T - E * C.T * C * E / v + B * w * B.T
    return reg, filt


# ---- LQG-QRAWCP matching of Section 3.6 -------------------------------------------------------

@verified_by(
    "tests/test_derive_crosschecks.py::test_lqg_matchings_place_the_poles",
    equations=("3.131", "3.132", "3.133", "3.134", "3.135"),
)
@functools.cache
def position_matching() -> dict[str, sympy.Expr]:
    """(3.131)-(3.135): match ``tau s^3 + (K Kd + a0) s^2 + K Kp s + K Ki`` (divided by tau)
    with ``(s^2 + l1 s + l2)(s + lambda)`` for a chosen ``Kd``.

    Returns ``lambda``, ``Kp``, ``Ki`` (solved here by coefficient matching; they equal the
    printed formulas ``lambda_3 = (K Kd + a0)/tau - l1``, ``Kp = tau(l2 + l1 lambda_3)/K``,
    ``Ki = l2 lambda_3 tau/K``) and the residual of every power (all zero).
    """
    loop = sympy.Poly(tau * s**3 + (Kq * Kd + a0q) * s**2 + Kq * Kp * s + Kq * Ki, s)
    target = sympy.Poly(sympy.expand((s**2 + l1 * s + l2) * (s + lam)), s)
    eqs = [sympy.Eq(x / tau, y) for x, y in zip(loop.all_coeffs()[1:], target.all_coeffs()[1:],
                                                strict=True)]
    sol = sympy.solve(eqs, [lam, Kp, Ki], dict=True)[0]
    printed = {
        lam: (Kq * Kd + a0q) / tau - l1,
        Kp: tau * (l2 + l1 * lam) / Kq,
        Ki: l2 * lam * tau / Kq,
    }
    printed_subs = {k: sympy.simplify(e.subs(lam, printed[lam])) for k, e in printed.items()}
    return {
        "lam": sol[lam], "Kp": sol[Kp], "Ki": sol[Ki],
        "printed_lam": printed_subs[lam], "printed_Kp": printed_subs[Kp],
        "printed_Ki": printed_subs[Ki],
    }


@verified_by(
    "tests/test_derive_crosschecks.py::test_lqg_matchings_place_the_poles",
    equations=("3.141", "3.142"),
)
@functools.cache
def velocity_matching() -> dict[str, sympy.Expr]:
    """(3.141)-(3.142): match ``(tau + K Kd) s^2 + (K Kp + a0) s + K Ki`` with
    ``(tau + K Kd)(s + l1)(s + lambda)`` for chosen ``Kd``, ``Ki``.

    Derived (corrected): ``lambda_2 = K Ki/(l1 (tau + K Kd))``,
    ``Kp = ((l1 + lambda_2)(tau + K Kd) - a0)/K``.  The printed forms
    ``lambda_2 = K Ki/(l1 tau (1 + Kd))`` and ``Kp = tau (l1 + l1 lambda_2)(1 + Kd)/K`` put
    ``tau (1 + Kd)`` for ``tau + K Kd``, ``l1 lambda_2`` for ``lambda_2`` and drop ``a0``.
    """
    lead = tau + Kq * Kd
    loop = sympy.Poly(lead * s**2 + (Kq * Kp + a0q) * s + Kq * Ki, s)
    target = sympy.Poly(sympy.expand(lead * (s + l1) * (s + lam)), s)
    eqs = [sympy.Eq(x, y) for x, y in zip(loop.all_coeffs()[1:], target.all_coeffs()[1:],
                                          strict=True)]
    sol = sympy.solve(eqs, [lam, Kp], dict=True)[0]
    printed_lam = Kq * Ki / (l1 * tau * (1 + Kd))
    printed_kp = tau * (l1 + l1 * printed_lam) * (1 + Kd) / Kq
    return {"lam": sol[lam], "Kp": sympy.simplify(sol[Kp]),
            "printed_lam": printed_lam, "printed_Kp": printed_kp}
