"""IMC-PID for the second-order plant (2.9), derived with SymPy: thesis (2.9)-(2.20).

Steps of Section 2.6 (r = 1, the first-order filter that makes Q semi-proper):

- (2.9)/(2.10) ``G = (a0 s + a1)/(b0 s^2 + b1 s + b2) = a1 (1 + a2 s)/(...)``, ``a2 = a0/a1``;
- (2.11)-(2.13) ``G = G_m G_nm`` with ``G_m = a1/(b0 s^2 + b1 s + b2)``, ``G_nm = 1 + a2 s``
  (the thesis treats ``a2 < 0``: a right-half-plane zero kept out of the inverse);
- (2.14) ``F = 1/(1 + lambda s)^r``; (2.15)/(2.16) ``Q = F/G_m``;
- (2.17) ``C = Q/(1 - G Q)``, which simplifies to
  ``C = (b0 s^2 + b1 s + b2)/((a1 lambda - a0) s)``, i.e.
  ``Kp = b1/(a1 lambda - a0)``, ``Ki = b2/(a1 lambda - a0)``, ``Kd = b0/(a1 lambda - a0)``.

The printed (2.18)/(2.20) give ``Ki = b1/(a1 lambda - a0)``: b1 where the integral gain needs
b2 (ERRATA, Chapter 2); :func:`printed_gains` keeps the printed form and
:func:`printed_discrepancy` the difference.  The closed loop ``G C/(1 + G C)`` equals the IMC
design target ``G Q = F G_nm = (1 + a2 s)/(1 + lambda s)`` (:func:`closed_loop_target`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derive.checks import not_derivation, verified_by

__all__ = ["GAINS", "IMCDerivation", "classical_controller", "closed_loop",
           "closed_loop_target", "derive", "factorisation", "imc_filter", "imc_q", "pid_form",
           "pid_gains", "plant", "printed_discrepancy", "printed_gains"]

s = sp.Symbol("s")
a0, a1, b0, b1, b2 = sp.symbols("a0 a1 b0 b1 b2", real=True)
lam = sp.Symbol("lambda", positive=True)
a2 = a0 / a1  # (2.10)

GAINS = ("Kp", "Ki", "Kd")


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.9",))
def plant() -> sp.Expr:
    """(2.9) ``G(s) = (a0 s + a1)/(b0 s^2 + b1 s + b2)``."""
    return (a0 * s + a1) / (b0 * s**2 + b1 * s + b2)


@verified_by(
    "tests/test_derive_crosschecks.py::test_imc_steps_numerically",
    equations=("2.12", "2.13"),
)
def factorisation() -> tuple[sp.Expr, sp.Expr]:
    """(2.12), (2.13): ``G_m = a1/(b0 s^2 + b1 s + b2)``, ``G_nm = 1 + a2 s``."""
    return a1 / (b0 * s**2 + b1 * s + b2), 1 + a2 * s


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.14",))
def imc_filter(r: int = 1) -> sp.Expr:
    """(2.14) ``F(s) = 1/(1 + lambda s)^r``.

    Parameters
    ----------
    r : int, optional
        The filter's order.

    Examples
    --------
    >>> imc_filter(2)
    (lambda*s + 1)**(-2)
    """
    return 1 / (1 + lam * s) ** r


@verified_by(
    "tests/test_derive_crosschecks.py::test_imc_steps_numerically",
    equations=("2.15", "2.16"),
)
def imc_q(r: int = 1) -> sp.Expr:
    """(2.15)/(2.16) ``Q = F/G_m = (b0 s^2 + b1 s + b2)/(a1 (1 + lambda s))`` for r = 1.

    Parameters
    ----------
    r : int, optional
        The order of the IMC filter (2.14).
    """
    g_m, _ = factorisation()
    return sp.cancel(imc_filter(r) / g_m)


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.17",))
def classical_controller(r: int = 1) -> sp.Expr:
    """(2.17) ``C = Q/(1 - G Q)``, simplified (one rational function in s).

    Parameters
    ----------
    r : int, optional
        The order of the IMC filter (2.14).
    """
    q = imc_q(r)
    return sp.factor(sp.cancel(q / (1 - plant() * q)))


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.20",))
@cache
def pid_gains() -> dict[str, sp.Expr]:
    """The corrected (2.20): gains read off ``C(s) = Kp + Ki/s + Kd s``."""
    cs = sp.Poly(sp.cancel(classical_controller(1) * s), s)  # s C(s) = Kd s^2 + Kp s + Ki
    if cs.degree() > 2:
        raise ValueError("C(s) is not of PID form")
    d = a1 * lam - a0  # written over the printed denominator when it divides out
    out = {}
    for g, mono in (("Kp", s), ("Ki", 1), ("Kd", s**2)):
        e = sp.factor(cs.coeff_monomial(mono))
        num = sp.cancel(e * d)
        out[g] = num / d if not sp.denom(num).free_symbols else e
    return out


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_gains() -> dict[str, sp.Expr]:
    """(2.18)/(2.20) exactly as printed (``Ki`` with b1)."""
    d = a1 * lam - a0
    return {"Kp": b1 / d, "Ki": b1 / d, "Kd": b0 / d}


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.20",))
def printed_discrepancy() -> dict[str, sp.Expr]:
    """printed minus derived gain, simplified: only ``Ki`` differs, by ``(b1 - b2)/(a1 lambda
    - a0)`` (the printed formula has b1 where the integral gain needs b2)."""
    p, c = printed_gains(), pid_gains()
    d = a1 * lam - a0
    return {g: sp.factor(sp.cancel((p[g] - c[g]) * d)) / d for g in GAINS}


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.19",))
def pid_form(gains: dict[str, sp.Expr]) -> sp.Expr:
    """``Kp + Ki/s + Kd s`` (2.19).

    Parameters
    ----------
    gains : dict
        ``{"Kp", "Ki", "Kd"}`` numbers or SymPy expressions.

    Examples
    --------
    The corrected (2.20): the derived gains give back the classical controller (2.17):

    >>> import sympy
    >>> sympy.simplify(pid_form(pid_gains()) - classical_controller(1))
    0
    """
    return gains["Kp"] + gains["Ki"] / s + gains["Kd"] * s


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.14",))
def closed_loop_target() -> sp.Expr:
    """The IMC design target ``G Q = F G_nm = (1 + a2 s)/(1 + lambda s)`` (r = 1)."""
    _, g_nm = factorisation()
    return sp.cancel(imc_filter(1) * g_nm)


@verified_by("tests/test_derive_crosschecks.py::test_imc_steps_numerically", equations=("2.17",))
def closed_loop(gains: dict[str, sp.Expr]) -> sp.Expr:
    """``G C/(1 + G C)`` for the PID ``gains`` (unity feedback), cancelled.

    Parameters
    ----------
    gains : dict
        ``{"Kp", "Ki", "Kd"}`` SymPy expressions.
    """
    gc = plant() * pid_form(gains)
    return sp.cancel(gc / (1 + gc))


@dataclass(frozen=True)
class IMCDerivation:
    """Everything :func:`derive` shows for Section 2.6 (SymPy expressions)."""

    G: sp.Expr
    G_m: sp.Expr
    G_nm: sp.Expr
    F: sp.Expr
    Q: sp.Expr
    C: sp.Expr  # (b0 s^2 + b1 s + b2)/((a1 lambda - a0) s)
    gains: dict
    printed: dict
    discrepancy: dict
    target: sp.Expr
    checks: dict

    def latex(self) -> dict[str, str]:
        """Each derived expression as LaTeX, by name."""
        out = {k: sp.latex(getattr(self, k)) for k in ("G", "G_m", "G_nm", "F", "Q", "C", "target")}
        out.update({f"{g} (derived)": sp.latex(e) for g, e in self.gains.items()})
        out.update({f"{g} (printed)": sp.latex(e) for g, e in self.printed.items()})
        return out


@verified_by(
    "tests/test_imc.py::test_rule_data_matches_the_derivation",
    "tests/test_imc.py::test_closed_loop_is_the_imc_target",
    equations=("2.9", "2.10", "2.11", "2.12", "2.13", "2.14", "2.15", "2.16", "2.17", "2.18",
               "2.19", "2.20"),
)
@cache
def derive() -> IMCDerivation:
    """(2.9)-(2.20) with the symbolic checks: ``C`` equals the PID form of the derived gains, the
    closed loop equals the IMC target, ``G = G_m G_nm``, and the printed ``Ki`` is not ``Ki``."""
    g_m, g_nm = factorisation()
    c = classical_controller(1)
    gains = pid_gains()
    target = closed_loop_target()
    checks = {
        "G = G_m G_nm": sp.simplify(plant() - g_m * g_nm) == 0,
        "C = Kp + Ki/s + Kd s": sp.simplify(c - pid_form(gains)) == 0,
        "G C/(1 + G C) = F G_nm": sp.simplify(closed_loop(gains) - target) == 0,
        "printed Ki = derived Ki": sp.simplify(printed_gains()["Ki"] - gains["Ki"]) == 0,
    }
    d = a1 * lam - a0
    c_shown = sp.expand(sp.cancel(c * s * d)) / (d * s)
    return IMCDerivation(
        G=plant(), G_m=g_m, G_nm=g_nm, F=imc_filter(1), Q=imc_q(1), C=c_shown, gains=gains,
        printed=printed_gains(), discrepancy=printed_discrepancy(), target=target, checks=checks,
    )
