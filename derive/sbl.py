"""Stability boundary locus (SBL), thesis Section 2.7, (2.21)-(2.31), derived with SymPy.

For ``G = N/D`` (2.21) and the PID (2.22) the closed-loop characteristic polynomial is
``Delta(s) = s D(s) + (Kd s^2 + Kp s + Ki) N(s)``.  With ``s = j w`` and the even/odd split
(2.23) ``N(jw) = Ne(-w^2) + j w No(-w^2)``, ``D(jw) = De(-w^2) + j w Do(-w^2)``:

- (2.24)-(2.26): ``Re Delta = -w^2 Do + Kd(-w^2 Ne) + Kp(-w^2 No) + Ki Ne`` and
  ``Im Delta = w De + Kd(-w^3 No) + Kp(w Ne) + Ki(w No)``;
- (2.27)-(2.29): ``Kp P + Ki Q + Kd R = X``, ``Kp S + Ki T + Kd U = Y`` with
  ``P = -w^2 No, Q = Ne, R = -w^2 Ne, S = w Ne, T = w No, U = -w^3 No, X = w^2 Do, Y = -w De``;
- the boundary for a fixed ``Kd`` (ERRATA, Chapter 2: the printed (2.30)-(2.31) hold for
  ``Kd = 0`` only; for fixed ``Kd`` replace ``X`` by ``X - Kd R`` and ``Y`` by ``Y - Kd U``)::

      Kp = ((X - Kd R) T - (Y - Kd U) Q)/(P T - Q S)
      Ki = ((Y - Kd U) P - (X - Kd R) S)/(P T - Q S)

  which simplify to ``Kp = -(w^2 Do No + De Ne)/|N|^2`` (independent of ``Kd``) and
  ``Ki = w^2 (Do Ne - De No)/|N|^2 + Kd w^2``, ``|N|^2 = Ne^2 + w^2 No^2``.
  ``P T - Q S = -w |N|^2`` vanishes at ``w = 0``: there ``Delta(0) = Ki N(0)``, so the line
  ``Ki = 0`` is always part of the boundary (real root at s = 0).

Plants are coefficient sequences (highest power first) of numbers or SymPy expressions (so a
Kharitonov or symbolic plant works too).
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from derive.checks import not_derivation, verified_by

__all__ = ["Kd", "Ki", "Kp", "boundary_functions", "characteristic", "check_boundary",
           "closed_form", "coefficients", "delta_jw", "equations", "even_odd", "poly",
           "printed_boundary", "printed_discrepancy", "s", "w"]

s = sp.Symbol("s")
w = sp.Symbol("omega", positive=True)
Kp, Ki, Kd = sp.symbols("K_p K_i K_d", real=True)
_u = sp.Symbol("u")  # stands for -omega^2


def _coeffs(p: Sequence) -> list[sp.Expr]:
    # floats are read as the decimals they print (exact rationals: no float round-off in
    # the cancellations)
    c = [sp.Rational(repr(float(x))) if isinstance(x, float) else sp.sympify(x) for x in p]
    while len(c) > 1 and c[0] == 0:
        c = c[1:]
    if not c or all(x == 0 for x in c):
        raise ValueError("zero polynomial")
    return c


@not_derivation("builds an expression in s from a coefficient list")
def poly(p: Sequence) -> sp.Expr:
    """``p[0] s^n + ... + p[n]`` as an expression in ``s``.

    Parameters
    ----------
    p : sequence
        The coefficients, highest power first.
    """
    c = _coeffs(p)
    n = len(c) - 1
    return sp.Add(*[ci * s ** (n - i) for i, ci in enumerate(c)])


@verified_by("tests/test_derive_crosschecks.py::test_sbl_steps_numerically", equations=("2.23",))
def even_odd(p: Sequence) -> tuple[sp.Expr, sp.Expr]:
    """(2.23): ``(Pe(-w^2), Po(-w^2))`` with ``p(jw) = Pe(-w^2) + j w Po(-w^2)``.

    Parameters
    ----------
    p : sequence
        The polynomial's coefficients, highest power first.

    Examples
    --------
    >>> even_odd([1, 2, 1])
    (1 - omega**2, 2)
    """
    c = _coeffs(p)[::-1]  # low power first
    even = sum((c[k] * _u ** (k // 2) for k in range(0, len(c), 2)), sp.Integer(0))
    odd = sum((c[k] * _u ** (k // 2) for k in range(1, len(c), 2)), sp.Integer(0))
    return sp.expand(even.subs(_u, -(w**2))), sp.expand(odd.subs(_u, -(w**2)))


@verified_by(
    "tests/test_sbl.py::test_characteristic_polynomial_is_the_sympy_one",
    "tests/test_cli_sbl.py::test_point_agrees_with_closed_loop_roots",
    equations=("2.21", "2.22"),
)
def characteristic(num: Sequence, den: Sequence) -> sp.Expr:
    """``Delta(s) = s D(s) + (Kd s^2 + Kp s + Ki) N(s)``: ``1 + C G = 0`` times ``s D``.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    return sp.expand(s * poly(den) + (Kd * s**2 + Kp * s + Ki) * poly(num))


@verified_by("tests/test_derive_crosschecks.py::test_sbl_steps_numerically", equations=("2.24",))
def delta_jw(num: Sequence, den: Sequence) -> tuple[sp.Expr, sp.Expr]:
    """(2.24): real and imaginary parts of ``Delta(jw)`` from the even/odd parts.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    ne, no = even_odd(num)
    de, do = even_odd(den)
    re = -(w**2) * do + Kd * (-(w**2) * ne) + Kp * (-(w**2) * no) + Ki * ne
    im = w * de + Kd * (-(w**3) * no) + Kp * (w * ne) + Ki * (w * no)
    return sp.expand(re), sp.expand(im)


@verified_by("tests/test_derive_crosschecks.py::test_sbl_steps_numerically", equations=("2.27",))
def coefficients(num: Sequence, den: Sequence) -> dict[str, sp.Expr]:
    """(2.27): ``P, Q, R, S, T, U, X, Y`` as expressions in ``omega``.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    ne, no = even_odd(num)
    de, do = even_odd(den)
    return {
        "P": -(w**2) * no, "Q": ne, "R": -(w**2) * ne, "S": w * ne,
        "T": w * no, "U": -(w**3) * no, "X": w**2 * do, "Y": -w * de,
    }


@verified_by(
    "tests/test_derive_crosschecks.py::test_sbl_steps_numerically",
    equations=("2.28", "2.29"),
)
def equations(num: Sequence, den: Sequence) -> tuple[sp.Eq, sp.Eq]:
    """(2.28) and (2.29): ``Kp P + Ki Q + Kd R = X`` and ``Kp S + Ki T + Kd U = Y``.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    c = coefficients(num, den)
    return (
        sp.Eq(Kp * c["P"] + Ki * c["Q"] + Kd * c["R"], c["X"]),
        sp.Eq(Kp * c["S"] + Ki * c["T"] + Kd * c["U"], c["Y"]),
    )


def _solve(c: dict, x: sp.Expr, y: sp.Expr) -> dict[str, sp.Expr]:
    den = c["P"] * c["T"] - c["Q"] * c["S"]
    return {
        "Kp": sp.cancel((x * c["T"] - y * c["Q"]) / den),
        "Ki": sp.cancel((y * c["P"] - x * c["S"]) / den),
    }


@verified_by(
    "tests/test_sbl.py::test_numeric_boundary_is_the_sympy_one_and_zeroes_delta",
    equations=("2.30", "2.31"),
)
def boundary_functions(num: Sequence, den: Sequence) -> dict[str, sp.Expr]:
    """The corrected boundary ``{"Kp": Kp(omega), "Ki": Ki(omega, K_d)}`` for a fixed ``K_d``.

    Rational functions of ``omega`` (and ``K_d``), cancelled: ready for code generation.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.

    Examples
    --------
    For ``1/(s + 1)^2``:

    >>> boundary_functions([1], [1, 2, 1])
    {'Kp': omega**2 - 1, 'Ki': K_d*omega**2 + 2*omega**2}
    """
    c = coefficients(num, den)
    return _solve(c, c["X"] - Kd * c["R"], c["Y"] - Kd * c["U"])


@verified_by(
    "tests/test_sbl.py::test_numeric_boundary_is_the_sympy_one_and_zeroes_delta",
    equations=("2.30", "2.31"),
)
def printed_boundary(num: Sequence, den: Sequence) -> dict[str, sp.Expr]:
    """(2.30)-(2.31) as printed: ``X`` and ``Y`` without the ``K_d`` terms (right for Kd = 0).

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    c = coefficients(num, den)
    return _solve(c, c["X"], c["Y"])


@verified_by(
    "tests/test_derive_crosschecks.py::test_sbl_steps_numerically",
    equations=("2.30", "2.31"),
)
def closed_form(num: Sequence, den: Sequence) -> dict[str, sp.Expr]:
    """The simplified boundary: ``Kp = -(w^2 Do No + De Ne)/|N|^2``,
    ``Ki = w^2 (Do Ne - De No)/|N|^2 + Kd w^2`` (equal to :func:`boundary_functions`).

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    """
    ne, no = even_odd(num)
    de, do = even_odd(den)
    mag = ne**2 + w**2 * no**2
    return {
        "Kp": -(w**2 * do * no + de * ne) / mag,
        "Ki": w**2 * (do * ne - de * no) / mag + Kd * w**2,
    }


@not_derivation(
    "a symbolic self-check of the boundary "
    "(tests/test_sbl.py::test_boundary_solves_delta_jw); the boundary carries the numeric "
    "check"
)
def check_boundary(num: Sequence, den: Sequence) -> bool:
    """Substituting the boundary into ``Delta(jw)`` gives 0 (real and imaginary parts), the
    simplified form equals the solved one, and the printed form is right at ``Kd = 0``.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.

    Examples
    --------
    >>> check_boundary([1], [1, 2, 1])
    True
    """
    b = boundary_functions(num, den)
    re, im = delta_jw(num, den)
    ok = all(sp.cancel(part.subs({Kp: b["Kp"], Ki: b["Ki"]})) == 0 for part in (re, im))
    full = sp.expand(characteristic(num, den).subs(s, sp.I * w))
    ok &= sp.cancel(sp.expand(full - (re + sp.I * im))) == 0
    cf = closed_form(num, den)
    ok &= all(sp.cancel(cf[k] - b[k]) == 0 for k in ("Kp", "Ki"))
    pr = printed_boundary(num, den)
    ok &= all(sp.cancel(pr[k] - b[k].subs(Kd, 0)) == 0 for k in ("Kp", "Ki"))
    return bool(ok)


@verified_by(
    "tests/test_derive_crosschecks.py::test_sbl_steps_numerically",
    equations=("2.30", "2.31"),
)
def printed_discrepancy(num: Sequence, den: Sequence) -> dict[str, sp.Expr]:
    """corrected minus printed: ``Kp`` 0 (``Kd`` cancels), ``Ki`` ``Kd omega^2``.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.

    Examples
    --------
    >>> printed_discrepancy([1], [1, 2, 1])
    {'Kp': 0, 'Ki': K_d*omega**2}
    """
    b, pr = boundary_functions(num, den), printed_boundary(num, den)
    return {k: sp.factor(sp.cancel(b[k] - pr[k])) for k in ("Kp", "Ki")}
