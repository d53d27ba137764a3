"""QRAWCP-PID for the third-order LFC plant, thesis (6.13)-(6.32), as printed and corrected
(SymPy only).

Plant (6.13) ``G = 𝒦/(s^3 + b2 s^2 + b1 s + b0)`` with ``σ = T_G T_T T_P``, ``𝒦 = K_P/σ``
(``K_T = K_G = 1``), ``b1 = (T_G + T_T + T_P)/σ``, ``b2 = (T_G T_T + T_G T_P + T_T T_P)/σ`` and
(ERRATA.md, Chapter 6) ``b0 = (1 + K_P/R)/σ`` -- the printed ``1 + K_P K_T K_G/(σ R)`` is a
misprint (it is (6.2)'s denominator divided by ``R σ``).  The state-space form (6.14) is the
canonical form with ``B = [0, 0, 𝒦]^T`` (its printed last A entry ``+b2`` should be ``-b2``), so
the LQR gain (6.24)/(6.26) is ``κ = R^-1 𝒦 [p13, p23, p33]`` and the closed loop (6.27) has
``c_i = b_i + 𝒦^2 p_{i+1,3}/R`` (the printed (6.27) puts ``b1`` in the constant term, where
``b0`` belongs, and drops R, i.e. R = 1).

Matching with the PID loop (6.15) ``s^4 + b2 s^3 + (b1 + 𝒦 ρ_d) s^2 + (b0 + 𝒦 ρ_p) s + 𝒦 ρ_i``:

- printed (6.28)-(6.32): added factor ``(s + λ4)``, (6.29) ``λ4 = -p33 𝒦^2`` -- but (6.31)
  uses ``+p33 𝒦^2`` (``p1 = p33 𝒦^2 + b2 + p33 𝒦^2``), ``p4 = b1 + p13 𝒦^2`` misses the factor
  λ4 and has ``b1`` for ``b0``, and the ``p3`` of (6.31)/``ρ_p`` of (6.32) carry the same ``b1``;
- corrected (:func:`corrected_gains`): ``(s + λ)(s^3 + c2 s^2 + c1 s + c0)`` with
  ``λ = 𝒦^2 p33/R`` (the stable pole at ``-λ``, the sign (6.31) uses), matched on s^0, s^1,
  s^2; the s^3 coefficient cannot be matched with a stable added pole (it would need ``λ = b2 -
  c2 = -𝒦^2 p33/R < 0``): residual ``c2 + λ - b2 = 2λ``.

The corrected gains are solved here by SymPy from the two polynomials (not typed in), and equal
:func:`derive.qrawcp.matching` (n = 3, rule ``value`` with ``L = λ``) -- checked in the tests.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by

__all__ = [
    "symbols",
    "plant_coefficients",
    "closed_loop",
    "pid_loop",
    "printed_gains",
    "corrected_gains",
    "corrected_residual",
]


@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def symbols() -> SimpleNamespace:
    """``b0, b1, b2, K`` (the script 𝒦 of (6.13)), ``p13, p23, p33``, ``R``, ``lam``,
    ``rho_p, rho_i, rho_d``, ``s``, and the physical ``K_P, T_P, T_G, T_T, R_droop``."""
    pos = {"positive": True}
    return SimpleNamespace(
        s=sympy.Symbol("s"),
        b0=sympy.Symbol("b0", **pos), b1=sympy.Symbol("b1", **pos),
        b2=sympy.Symbol("b2", **pos), K=sympy.Symbol("K", **pos),
        p13=sympy.Symbol("p13", real=True), p23=sympy.Symbol("p23", real=True),
        p33=sympy.Symbol("p33", real=True), R=sympy.Symbol("R", **pos),
        lam=sympy.Symbol("lambda", real=True),
        rho_p=sympy.Symbol("rho_p", real=True), rho_i=sympy.Symbol("rho_i", real=True),
        rho_d=sympy.Symbol("rho_d", real=True),
        K_P=sympy.Symbol("K_P", **pos), T_P=sympy.Symbol("T_P", **pos),
        T_G=sympy.Symbol("T_G", **pos), T_T=sympy.Symbol("T_T", **pos),
        R_droop=sympy.Symbol("R_d", **pos),
    )


@verified_by("tests/test_worst_case.py::test_plant_coefficients_b0", equations=("6.13",))
def plant_coefficients(printed: bool = False) -> dict[str, sympy.Expr]:
    """(6.13): ``{"K", "b0", "b1", "b2", "sigma"}`` in the physical parameters (R_droop is the
    droop R).  ``printed=True`` gives the printed ``b0 = 1 + K_P/(σ R)``.

    Parameters
    ----------
    printed : bool, optional
        The printed ``b0`` instead of the derived one.

    Examples
    --------
    >>> sorted(plant_coefficients())
    ['K', 'b0', 'b1', 'b2', 'sigma']
    """
    S = symbols()
    sigma = S.T_G * S.T_T * S.T_P
    b0 = 1 + S.K_P / (sigma * S.R_droop) if printed else (1 + S.K_P / S.R_droop) / sigma
    return {
        "sigma": sigma,
        "K": S.K_P / sigma,
        "b0": b0,
        "b1": (S.T_G + S.T_T + S.T_P) / sigma,
        "b2": (S.T_G * S.T_T + S.T_G * S.T_P + S.T_T * S.T_P) / sigma,
    }


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_qrawcp_against_the_numeric_riccati_design",
    equations=("6.27",),
)
def closed_loop(printed: bool = False) -> dict[str, sympy.Expr]:
    """(6.27): ``{"c0", "c1", "c2"}`` of ``s^3 + c2 s^2 + c1 s + c0``.  Corrected: ``c_i = b_i +
    𝒦^2 p_{i+1,3}/R``; printed: R = 1 and ``c0 = b1 + p13 𝒦^2``.

    Parameters
    ----------
    printed : bool, optional
        The printed (6.27) instead of the corrected one.
    """
    S = symbols()
    if printed:
        return {"c0": S.b1 + S.p13 * S.K**2, "c1": S.b1 + S.p23 * S.K**2,
                "c2": S.b2 + S.p33 * S.K**2}
    return {"c0": S.b0 + S.p13 * S.K**2 / S.R, "c1": S.b1 + S.p23 * S.K**2 / S.R,
            "c2": S.b2 + S.p33 * S.K**2 / S.R}


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_qrawcp_against_the_numeric_riccati_design",
    equations=("6.15",),
)
def pid_loop() -> dict[int, sympy.Expr]:
    """(6.15): ``{power: coefficient}`` of ``s^4 + b2 s^3 + (b1 + 𝒦 ρ_d) s^2 + (b0 + 𝒦 ρ_p) s +
    𝒦 ρ_i`` (derived as ``s (s^3 + b2 s^2 + b1 s + b0) + 𝒦 (ρ_d s^2 + ρ_p s + ρ_i)``)."""
    S = symbols()
    expr = (S.s * (S.s**3 + S.b2 * S.s**2 + S.b1 * S.s + S.b0)
            + S.K * (S.rho_d * S.s**2 + S.rho_p * S.s + S.rho_i))
    p = sympy.Poly(sympy.expand(expr), S.s)
    return {k: p.coeff_monomial(S.s**k) for k in range(5)}


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_gains() -> dict[str, sympy.Expr]:
    """(6.32) exactly as printed (R = 1; ``b1`` where ``b0`` belongs, λ missing from p4)."""
    S = symbols()
    K2 = S.K**2
    return {
        "rho_p": (S.b1 + S.p13 * K2 + (S.b1 + S.p23 * K2) * S.p33 * K2 - S.b0) / S.K,
        "rho_i": (S.b1 + S.p13 * K2) / S.K,
        "rho_d": (S.p23 * K2 + (S.b2 + S.p33 * K2) * S.p33 * K2) / S.K,
        "lam": S.p33 * K2,
    }


@functools.cache
def _corrected() -> tuple[dict, sympy.Expr]:
    S = symbols()
    c = closed_loop(False)
    lam = S.p33 * S.K**2 / S.R
    target = sympy.Poly(sympy.expand((S.s + lam) * (S.s**3 + c["c2"] * S.s**2 + c["c1"] * S.s
                                                    + c["c0"])), S.s)
    achieved = pid_loop()
    eqs = [target.coeff_monomial(S.s**k) - achieved[k] for k in (0, 1, 2)]
    sol = sympy.solve(eqs, [S.rho_p, S.rho_i, S.rho_d], dict=True)[0]
    gains = {k: sympy.factor(sol[getattr(S, k)]) for k in ("rho_p", "rho_i", "rho_d")}
    gains["lam"] = lam
    residual = sympy.simplify(target.coeff_monomial(S.s**3) - achieved[3])
    return gains, residual


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_qrawcp_against_the_numeric_riccati_design",
    equations=("6.32",),
)
def corrected_gains() -> dict[str, sympy.Expr]:
    """The corrected (6.32): ``{"rho_p", "rho_i", "rho_d", "lam"}`` (see the module docstring),
    in ``b0, b1, b2, 𝒦, p13, p23, p33, R``."""
    return dict(_corrected()[0])


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_qrawcp_against_the_numeric_riccati_design",
    equations=("6.32",),
)
def corrected_residual() -> sympy.Expr:
    """The unmatched s^3 coefficient, target - achieved: ``2 𝒦^2 p33/R`` (= 2λ)."""
    return _corrected()[1]
