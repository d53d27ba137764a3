"""The two-loop cart inverted pendulum's combinations of Kharitonov polynomials (Section 5.5.1.4;
SymPy only).

The two-loop cart inverted pendulum (Section 5.5.1.4) combines the four Kharitonov polynomials
of each loop's PID characteristic polynomial into 16 polynomials (5.115)-(5.130): writing each
loop polynomial as ``K = N + D`` with ``N = K(0)`` (the thesis's "open loop" ``{P C} = N/D`` of
(5.113)-(5.114)), the equation ``1 - N1/D1 + N2/D2 = 0`` gives

    (D1 D2 - N1 D2 + N2 D1) / s          (:func:`thesis_combination`)

(``D`` has the factor ``s``, so the division is exact; this reproduces the printed (5.116)).
The correct two-loop equation ``1 - P1 C1 + P2 C2 = 0`` (ERRATA, Chapter 5) with ``P = n/d``
and ``C = c/s``, ``c = Kd s^2 + Kp s + Ki``, is instead

    s d1 d2 - n1 c1 d2 + n2 c2 d1        (:func:`true_combination`)

in which the x-loop's PID enters with the opposite sign: the thesis's 16 polynomials are not
characteristic polynomials of the two-loop system.

All of this module is our own code (SymPy has no interval polynomials); the general interval
polynomials and Kharitonov's four are :mod:`derive.kharitonov`, the numeric twins of these
combinations :mod:`numeric.cips_kharitonov`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sympy

from derive.checks import not_derivation, verified_by
from derive.kharitonov import _sym, interval_loop_polynomial, kharitonov_polynomials

__all__ = [
    "cips_combined_polynomials",
    "cips_loop_polynomials",
    "cips_true_polynomial",
    "equation_number",
    "thesis_combination",
    "true_combination",
]


def _split(K: sympy.Poly) -> tuple[sympy.Expr, sympy.Expr]:
    s = K.gen
    N = K.as_expr().subs(s, 0)
    return N, sympy.expand(K.as_expr() - N)


@verified_by(
    "tests/test_derive_crosschecks.py::test_thesis_combination_numerically",
    equations=("5.115", "5.116", "5.117", "5.118", "5.119", "5.120", "5.121", "5.122", "5.123",
               "5.124", "5.125", "5.126", "5.127", "5.128", "5.129", "5.130", "5.80", "5.83",
               "5.113", "5.114"),
)
def thesis_combination(K1: sympy.Poly, K2: sympy.Poly) -> sympy.Poly:
    """The thesis's combined polynomial of (5.115)-(5.130) for loop polynomials ``K1`` (cart,
    from (5.80)) and ``K2`` (angle, from (5.83)): ``1 - N1/D1 + N2/D2 = 0`` with ``N = K(0)``,
    ``D = K - N`` ((5.113)-(5.114)), i.e. ``(D1 D2 - N1 D2 + N2 D1)/s``.

    Parameters
    ----------
    K1 : sympy.Poly
        The cart loop's Kharitonov polynomial (5.80).
    K2 : sympy.Poly
        The angle loop's Kharitonov polynomial (5.83).
    """
    s = K1.gen
    N1, D1 = _split(K1)
    N2, D2 = _split(sympy.Poly(K2.as_expr(), s))
    q, r = sympy.div(sympy.expand(D1 * D2 - N1 * D2 + N2 * D1), s, s)
    if r != 0:  # pragma: no cover - D has the factor s
        raise AssertionError("the combination is not divisible by s")
    return sympy.Poly(q, s)


@verified_by(
    "tests/test_kharitonov.py::test_true_form_is_the_coupled_loop",
    "tests/test_kharitonov.py::test_cips_true_loop_function_is_true_combination",
)
def true_combination(
    num1: Sequence[Any], den1: Sequence[Any], num2: Sequence[Any], den2: Sequence[Any],
    gains1: Sequence[Any], gains2: Sequence[Any], s: sympy.Symbol | None = None,
) -> sympy.Poly:
    """Characteristic polynomial of ``1 - P1 C1 + P2 C2 = 0`` (ERRATA, Chapter 5; the thesis's
    Section 5.5.1.4 sentence), ``P = num/den`` (coefficients constant term first), ``C = Kp +
    Ki/s + Kd s`` with ``gains = (Kp, Ki, Kd)``: ``s d1 d2 - n1 c1 d2 + n2 c2 d1``.

    Parameters
    ----------
    num1, den1 : sequence
        The cart plant ``P1``, coefficients constant term first.
    num2, den2 : sequence
        The angle plant ``P2``, coefficients constant term first.
    gains1, gains2 : sequence
        ``(Kp, Ki, Kd)`` of the cart and the angle PID.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    """
    s = sympy.Symbol("s") if s is None else s

    def poly(c):
        return sympy.Add(*(_sym(v) * s**k for k, v in enumerate(c)))

    def pid(g):
        Kp, Ki, Kd = (_sym(v) for v in g)
        return Kd * s**2 + Kp * s + Ki

    n1, d1, n2, d2 = poly(num1), poly(den1), poly(num2), poly(den2)
    c1, c2 = pid(gains1), pid(gains2)
    return sympy.Poly(sympy.expand(s * d1 * d2 - n1 * c1 * d2 + n2 * c2 * d1), s)


@not_derivation("maps a pair of Kharitonov polynomials to its thesis equation number (a label)")
def equation_number(i: int, j: int) -> str:
    """Thesis equation of the pair (cart K_x^i, angle K_θ^j): ``(5.115)`` .. ``(5.130)``.

    Parameters
    ----------
    i, j : int
        The cart and the angle Kharitonov polynomial, 1..4 each.

    Examples
    --------
    >>> equation_number(1, 1), equation_number(4, 4)
    ('(5.115)', '(5.130)')
    """
    return f"(5.{115 + 4 * (i - 1) + (j - 1)})"


@verified_by(
    "tests/test_kharitonov.py::test_numeric_combinations_match_the_symbolic_ones",
    equations=("5.80", "5.83"),
)
def cips_loop_polynomials(s: sympy.Symbol | None = None):
    """The cart and angle Kharitonov polynomials (5.80) and (5.83) in the thesis's symbols.

    Built from :func:`interval_loop_polynomial` with ``b1 in [x1, y1]`` (5.74), ``b2 in [x2,
    y2]``, ``a3 in [x3, y3]`` (5.77) and positive gains.  Returns ``(cart, angle, symbols)``:
    two dicts ``{"K1": Poly, ...}`` and a dict of the symbols used.

    Parameters
    ----------
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    """
    s = sympy.Symbol("s") if s is None else s
    x1, y1, x2, y2, x3, y3 = sympy.symbols("x1 y1 x2 y2 x3 y3", positive=True)
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = sympy.symbols("K_p1 K_i1 K_d1 K_p2 K_i2 K_d2", positive=True)
    cart = interval_loop_polynomial([x1], [y1], [0, 0, 1], [0, 0, 1], Kp1, Ki1, Kd1)
    angle = interval_loop_polynomial([x2], [y2], [-y3, 0, 1], [-x3, 0, 1], Kp2, Ki2, Kd2)
    names = dict(x1=x1, y1=y1, x2=x2, y2=y2, x3=x3, y3=y3,
                 Kp1=Kp1, Ki1=Ki1, Kd1=Kd1, Kp2=Kp2, Ki2=Ki2, Kd2=Kd2, s=s)
    return kharitonov_polynomials(*cart, s), kharitonov_polynomials(*angle, s), names


@verified_by(
    "tests/test_kharitonov.py::test_numeric_combinations_match_the_symbolic_ones",
    equations=("5.115", "5.116", "5.117", "5.118", "5.119", "5.120", "5.121", "5.122", "5.123",
               "5.124", "5.125", "5.126", "5.127", "5.128", "5.129", "5.130"),
)
def cips_combined_polynomials(s: sympy.Symbol | None = None) -> dict[tuple[int, int], sympy.Poly]:
    """The 16 polynomials (5.115)-(5.130) as the thesis forms them, symbolically:
    ``{(i, j): thesis_combination(K_x^i, K_θ^j)}`` (see :func:`equation_number`).

    Parameters
    ----------
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    """
    cart, angle, _ = cips_loop_polynomials(s)
    return {
        (i, j): thesis_combination(cart[f"K{i}"], angle[f"K{j}"])
        for i in range(1, 5) for j in range(1, 5)
    }


@verified_by(
    "tests/test_kharitonov.py::test_cips_true_loop_function_is_true_combination",
    equations=("5.66", "5.70"),
)
def cips_true_polynomial(s: sympy.Symbol | None = None):
    """The true two-loop CIPS polynomial ``1 - P1 C1 + P2 C2 = 0`` with ``P1 = b1/s^2`` (5.66),
    ``P2 = b2/(s^2 - a3)`` (5.70) and the two PIDs: ``s^3 (s^2 - a3) - b1 c1 (s^2 - a3) +
    b2 c2 s^2``, i.e. ``s^5 + (b2 Kd2 - b1 Kd1) s^4 + (b2 Kp2 - b1 Kp1 - a3) s^3 + (b2 Ki2 -
    b1 Ki1 + a3 b1 Kd1) s^2 + a3 b1 Kp1 s + a3 b1 Ki1``.  Returns ``(Poly, symbols)``.

    Parameters
    ----------
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    """
    s = sympy.Symbol("s") if s is None else s
    b1, b2, a3 = sympy.symbols("b1 b2 a3", positive=True)
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = sympy.symbols("K_p1 K_i1 K_d1 K_p2 K_i2 K_d2", positive=True)
    p = true_combination([b1], [0, 0, 1], [b2], [-a3, 0, 1], (Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2), s)
    names = dict(b1=b1, b2=b2, a3=a3, Kp1=Kp1, Ki1=Ki1, Kd1=Kd1, Kp2=Kp2, Ki2=Ki2, Kd2=Kd2, s=s)
    return p, names
