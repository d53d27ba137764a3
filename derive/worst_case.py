"""Worst-case Kharitonov plant selection for load frequency control, thesis Section 6.3.3
((6.8)-(6.12), Theorems 6.1-6.2), SymPy only.

The thesis's worst-case polynomial (ERRATA.md, Chapter 6) is built from the *denominator of the
droop-closed plant* (6.2)/(6.4)/(6.33) -- the plant the PID sees, with the PID not yet closed --
divided by R, so that every coefficient is a positive expression of the physical parameters:

- non-reheat (6.2):   ``D(s) + K_P/R``,  ``D = (T_G s + 1)(T_T s + 1)(T_P s + 1)``;
- reheat (6.4):       ``(T_R s + 1) D(s) + K_P (c T_R s + 1)/R`` (the printed ``c T_R + 1``
  drops the ``s``; ``printed=True`` keeps the misprint);
- New England (6.33): ``(T_G s + 1)(T_T s + 1)(2 H s + D) + 1/R``.

Each coefficient is bounded over the parameter box; the interval polynomial of those bounds
(6.8) has the four Kharitonov polynomials (6.9)-(6.12), and for degree 3 Theorem 6.1 says that
g3 = δ^{+-} (upper, lower, lower, upper, ...) alone decides robust stability.  The thesis then
designs on g3 ("the worst-case plant").

Exact bounds: a coefficient that is monotone in every parameter over a box of positive values
attains its extremes at a vertex.  :func:`monotonicity` decides the sign of each partial
derivative symbolically (all parameters are positive symbols); when SymPy cannot decide a sign
the numeric layer bounds the coefficient by optimisation and says so.

General boxes (the plant files of ``pidkit plant``: any signs, any polynomial coefficients):
:func:`bernstein_coefficients` (the exact Bernstein form of a polynomial over a box, rational
arithmetic), :func:`box_sign` (a sign certificate: all Bernstein coefficients of one sign),
:func:`box_monotonicity` (the certified sign of each partial derivative over the box) and
:func:`box_extremes` (exact minimum and maximum with the method that proves them: vertices for
a monotone polynomial, vertices plus the real roots of the derivative when one parameter is not
monotone, the Bernstein vertex condition, else a Bernstein enclosure refined by subdivision,
an outer bound that says it is not exact).  Our own code: SymPy has no Bernstein form or
box optimisation of polynomials.

The block transfer functions are written here (``_block_plant``) as the thesis prints them
below (6.2), (6.3) and (6.33), in ``_block_plant``: the normalisation matters here (the
polynomial is ``den + num/R`` with ``den`` the product of the printed block denominators, e.g.
``D(0) = 1`` for the K_P models but ``D`` for New England), which a cancelled rational function
does not fix.  ``derive.models.lfc`` (the project's plants) gives the same transfer functions:
tests/test_worst_case.py checks ``open_loop`` and ``plant`` of that module against these.
"""

from __future__ import annotations

import functools
import heapq
import itertools
import math
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

import sympy

from derive import kharitonov as dk
from derive.checks import not_derivation, verified_by
from derive.errors import InputError

__all__ = [
    "Extremes",
    "MODELS",
    "PARAMETERS",
    "SYMBOLS",
    "bernstein_coefficients",
    "block_plant",
    "box_extremes",
    "box_monotonicity",
    "box_sign",
    "characteristic_polynomial",
    "g3_pattern",
    "interval_symbols",
    "kharitonov_polynomials",
    "loop_polynomial",
    "monotonicity",
    "s",
    "symbolic_bounds",
    "symbolic_g3",
]

s = sympy.Symbol("s")
MODELS = ("nonreheat", "reheat", "newengland")
PARAMETERS = MappingProxyType({
    "nonreheat": ("K_P", "T_P", "T_G", "T_T", "R"),
    "reheat": ("K_P", "T_P", "T_G", "T_T", "T_R", "c", "R"),
    "newengland": ("H", "D", "T_G", "T_T", "R"),
})
"""The physical parameters of each model, in the order the command line lists them."""
SYMBOLS = MappingProxyType({
    name: sympy.Symbol(name, positive=True)
    for name in ("K_P", "T_P", "T_G", "T_T", "T_R", "c", "R", "H", "D")
})
GAIN_SYMBOLS = tuple(sympy.symbols("K_p K_i K_d", real=True))


def _model(model: str) -> str:
    if model not in MODELS:
        raise InputError(f"unknown LFC model {model!r}: use {', '.join(MODELS)}")
    return model


def _block_plant(model: str, printed: bool = False) -> tuple[sympy.Expr, sympy.Expr]:
    """LOCAL HELPER (until ``derive.models.lfc`` provides it): ``(num, den)`` of the open loop
    ``G_G G_T G_P`` from the block transfer functions below (6.2), (6.3) and (6.33)."""
    S = SYMBOLS
    G = S["T_G"] * s + 1
    T = S["T_T"] * s + 1
    if model == "newengland":
        return sympy.Integer(1), sympy.expand(G * T * (2 * S["H"] * s + S["D"]))
    P = S["T_P"] * s + 1
    if model == "nonreheat":
        return S["K_P"], sympy.expand(G * T * P)
    zero = S["c"] * S["T_R"] + 1 if printed else S["c"] * S["T_R"] * s + 1
    return sympy.expand(S["K_P"] * zero), sympy.expand(G * T * P * (S["T_R"] * s + 1))


@verified_by(
    "tests/test_worst_case.py::test_blocks_agree_with_derive_models_lfc",
    equations=("6.1", "6.2", "6.3", "6.4"),
)
def block_plant(model: str, printed: bool = False) -> tuple[sympy.Expr, sympy.Expr]:
    """``(num, den)`` of ``G_G G_T G_P`` (droop not closed) as expressions in ``s``.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    printed : bool, optional
        Keep the printed misprint (reheat only).
    """
    return _block_plant(_model(model), printed)


def _coeffs(expr: sympy.Expr) -> tuple[sympy.Expr, ...]:
    """Coefficients of ``expr`` in ``s``, constant term first."""
    p = sympy.Poly(sympy.expand(expr), s)
    return tuple(sympy.cancel(c) for c in reversed(p.all_coeffs()))


@verified_by(
    "tests/test_worst_case.py::test_characteristic_polynomial_matches_numeric_lfc",
    "tests/test_worst_case.py::test_bounds_hypothesis_reheat",
    equations=("6.2", "6.4", "6.33", "6.3"),
)
@functools.cache
def characteristic_polynomial(model: str, printed: bool = False) -> tuple[sympy.Expr, ...]:
    """The thesis's worst-case polynomial before bounding: the denominator of the droop-closed
    plant (6.2)/(6.4)/(6.33), ``den + num/R``, divided by R -- coefficients constant term
    first.  ``printed=True`` (reheat only) keeps the misprint ``c T_R + 1`` of (6.3)/(6.4).

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    printed : bool, optional
        Keep the printed misprint (reheat only).
    """
    num, den = block_plant(_model(model), printed)
    return _coeffs(den + num / SYMBOLS["R"])


@verified_by(
    "tests/test_derive_crosschecks.py::test_worst_case_loop_polynomial_roots_are_the_feedback_poles",
    equations=("6.1", "6.15"),
)
@functools.cache
def loop_polynomial(model: str, printed: bool = False) -> tuple[sympy.Expr, ...]:
    """The PID loop's characteristic polynomial divided by R: ``s (den + num/R) + num (K_d s^2
    + K_p s + K_i)`` (``1 + G C = 0`` with the droop-closed plant (6.1) ``G = R num/(R den +
    num)`` and ``C(s) = (K_d s^2 + K_p s + K_i)/s``; (6.15) times σ for the non-reheat plant);
    coefficients constant term first, gains as the symbols K_p, K_i, K_d.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    printed : bool, optional
        Keep the printed misprint (reheat only).
    """
    num, den = block_plant(_model(model), printed)
    Kp, Ki, Kd = GAIN_SYMBOLS
    R = SYMBOLS["R"]
    return _coeffs(s * (den + num / R) + num * (Kd * s**2 + Kp * s + Ki))


@verified_by("tests/test_worst_case.py::test_monotonicity_against_finite_differences")
def monotonicity(expr: sympy.Expr, names) -> dict[str, int | None]:
    """``{name: +1 | -1 | 0 | None}``: the sign of ``d expr / d name`` for positive parameters
    (``None``: SymPy cannot decide it -- then the extremes need not be at a vertex).

    Parameters
    ----------
    expr : sympy.Expr
        An expression in the LFC parameters (:data:`SYMBOLS`).
    names : iterable of str
        The parameters' names.
    """
    out: dict[str, int | None] = {}
    expr = sympy.sympify(expr, strict=True)
    for name in names:
        d = sympy.cancel(sympy.diff(expr, SYMBOLS[name]))
        if d == 0:
            out[name] = 0
        elif d.is_nonnegative:
            out[name] = 1
        elif d.is_nonpositive:
            out[name] = -1
        else:
            num, den = sympy.fraction(sympy.factor(d))
            sn, sd = _sign(num), _sign(den)
            out[name] = None if sn is None or sd is None else sn * sd
    return out


def _sign(e: sympy.Expr) -> int | None:
    e = sympy.expand(e)
    if e.is_positive:
        return 1
    if e.is_negative:
        return -1
    # a polynomial in positive symbols whose coefficients all share one sign
    try:
        coeffs = sympy.Poly(e, *sorted(e.free_symbols, key=str)).coeffs()
    except sympy.PolynomialError:
        return None
    if coeffs and all(c > 0 for c in coeffs):
        return 1
    if coeffs and all(c < 0 for c in coeffs):
        return -1
    return None


@not_derivation("an accessor of the module's SymPy symbols")
def interval_symbols(name: str) -> tuple[sympy.Symbol, sympy.Symbol]:
    """``(name_lo, name_hi)``: positive symbols for the ends of a parameter's interval.

    Parameters
    ----------
    name : str
        The parameter's name.
    """
    return (sympy.Symbol(f"{name}_lo", positive=True), sympy.Symbol(f"{name}_hi", positive=True))


@verified_by(
    "tests/test_derive_crosschecks.py::test_worst_case_symbolic_bounds_enclose_a_sample",
    equations=("6.8",),
)
@functools.cache
def symbolic_bounds(model: str, printed: bool = False) -> tuple[tuple, tuple]:
    """``(lower, upper)``: each coefficient of :func:`characteristic_polynomial` with every
    parameter replaced by the end of its interval that minimises (maximises) it, by
    :func:`monotonicity` -- exact because every LFC coefficient is monotone in each parameter
    (:class:`ValueError` otherwise).  E.g. non-reheat ``s^0``: ``1 + K_P_lo/R_hi`` and
    ``1 + K_P_hi/R_lo``.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    printed : bool, optional
        Keep the printed misprint (reheat only).

    Examples
    --------
    >>> lower, upper = symbolic_bounds("nonreheat")
    >>> lower[0], upper[0]
    (K_P_lo/R_hi + 1, K_P_hi/R_lo + 1)
    """
    names = PARAMETERS[_model(model)]
    lower, upper = [], []
    for e in characteristic_polynomial(model, printed):
        mono = monotonicity(e, names)
        if any(m is None for m in mono.values()):
            raise ValueError(f"coefficient {e} is not provably monotone")
        lo_sub, hi_sub = {}, {}
        for k, m in mono.items():
            lo_s, hi_s = interval_symbols(k)
            lo_sub[SYMBOLS[k]] = lo_s if m >= 0 else hi_s
            hi_sub[SYMBOLS[k]] = hi_s if m >= 0 else lo_s
        lower.append(sympy.expand(e.subs(lo_sub)))
        upper.append(sympy.expand(e.subs(hi_sub)))
    return tuple(lower), tuple(upper)


@verified_by("tests/test_worst_case.py::test_symbolic_g3_equals_numeric", equations=("6.11",))
def symbolic_g3(model: str, printed: bool = False) -> tuple[sympy.Expr, ...]:
    """Theorem 6.1's g3 (constant term first) of :func:`symbolic_bounds`.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    printed : bool, optional
        Keep the printed misprint (reheat only).
    """
    lower, upper = symbolic_bounds(model, printed)
    pat = g3_pattern(len(lower) - 1)
    return tuple(upper[k] if p == "u" else lower[k] for k, p in enumerate(pat))


@verified_by("tests/test_worst_case.py::test_symbolic_g3_equals_numeric", equations=("6.11",))
def g3_pattern(n: int) -> list[str]:
    """Theorem 6.1's g3 = δ^{+-} (6.11) for degree n: ``["u", "l", "l", "u", "u", ...]`` for
    ``s^0 .. s^n`` -- the upper bound of the constant term, lower bounds of s and s^2, ...

    Parameters
    ----------
    n : int
        The degree.

    Examples
    --------
    >>> g3_pattern(3)
    ['u', 'l', 'l', 'u']
    """
    return dk.kharitonov_pattern("K3", n)


@verified_by(
    "tests/test_derive_crosschecks.py::test_worst_case_kharitonov_polynomials_numerically",
    equations=("6.9", "6.10", "6.11", "6.12"),
)
def kharitonov_polynomials(lower, upper) -> dict[str, sympy.Poly]:
    """(6.9)-(6.12) of the coefficient box (constant term first): :mod:`derive.kharitonov`.

    Parameters
    ----------
    lower, upper : sequence
        The coefficient bounds, constant term first.
    """
    return dk.kharitonov_polynomials(list(lower), list(upper), s)


# --------------------------------------------------------------------------------------------
# general boxes: Bernstein form, sign certificates, exact extremes (plant files)

MAX_BERNSTEIN_TERMS = 200_000
"""Largest tensor of Bernstein coefficients (product of (degree + 1) over the varied symbols)."""
MAX_SUBDIVISIONS = 64
"""Sub-boxes examined by :func:`box_extremes` before it settles for an enclosure."""
MAX_END_ENUMERATION = 12
"""At most 2^12 end combinations of the parameters a coefficient is affine in."""


def _fraction(x) -> Fraction:
    x = sympy.Rational(x)
    return Fraction(int(x.p), int(x.q))


def _box_items(expr: sympy.Expr, box) -> tuple[list, list, dict]:
    """``(varied symbols, their (lo, hi) as Fractions, substitution of the fixed ones)``; every
    free symbol of ``expr`` must be in ``box`` (``{Symbol: (lo, hi)}``, exact numbers)."""
    missing = expr.free_symbols - set(box)
    if missing:
        raise ValueError(f"symbols without an interval: {sorted(map(str, missing))}")
    varied, ends, fixed = [], [], {}
    for x in sorted(expr.free_symbols, key=str):
        lo, hi = (_fraction(v) for v in box[x])
        if lo > hi:
            raise ValueError(f"empty interval for {x}: {lo} > {hi}")
        if lo == hi:
            fixed[x] = sympy.Rational(lo.numerator, lo.denominator)
        else:
            varied.append(x)
            ends.append((lo, hi))
    return varied, ends, fixed


@verified_by(
    "tests/test_plantfile.py::test_box_extremes_enclosure_is_an_outer_bound",
    "tests/test_plantfile.py::test_box_extremes_random_quadratics",
)
def bernstein_coefficients(expr: sympy.Expr, box) -> tuple[list, tuple, dict]:
    """The Bernstein form of the polynomial ``expr`` over ``box`` (``{Symbol: (lo, hi)}``).

    Returns ``(varied, degrees, b)``: the symbols with ``lo < hi`` (sorted by name), their
    degrees ``n_i`` and ``b = {(i_1, ..., i_k): Fraction}`` with ``expr = sum_I b_I prod_k
    C(n_k, i_k) t_k^i_k (1 - t_k)^(n_k - i_k)`` where ``x_k = lo_k + (hi_k - lo_k) t_k``.
    Exact (rational arithmetic).  Properties used here: ``min b <= expr <= max b`` on the box,
    and the coefficients at the corner indices (every ``i_k`` in ``{0, n_k}``) are the values
    at the vertices.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in the box's symbols.
    box : dict
        ``{Symbol: (lo, hi)}``, exact ends.
    """
    expr = sympy.expand(sympy.sympify(expr, strict=True))
    varied, ends, fixed = _box_items(expr, box)
    e = expr.xreplace(fixed) if fixed else expr
    if not varied:
        return [], (), {(): _fraction(e)}
    ts = [sympy.Dummy(f"t_{x}") for x in varied]
    sub = {x: sympy.Rational(lo.numerator, lo.denominator)
           + sympy.Rational((hi - lo).numerator, (hi - lo).denominator) * t
           for x, (lo, hi), t in zip(varied, ends, ts, strict=True)}
    try:
        P = sympy.Poly(sympy.expand(e.xreplace(sub)), *ts, domain=sympy.QQ)
    except sympy.PolynomialError:
        raise ValueError(f"not a polynomial in {', '.join(map(str, varied))}: {expr}") from None
    degs = tuple(P.degree(t) for t in ts)
    if math.prod(n + 1 for n in degs) > MAX_BERNSTEIN_TERMS:
        raise ValueError("too many Bernstein coefficients (degrees too high for this many "
                         "parameters)")
    terms = {m: Fraction(int(c.p), int(c.q)) for m, c in P.terms()}
    a = {I: terms.get(I, Fraction(0)) for I in itertools.product(*(range(n + 1) for n in degs))}
    for axis, n in enumerate(degs):
        if n == 0:
            continue
        w = [[Fraction(math.comb(i, j), math.comb(n, j)) for j in range(i + 1)]
             for i in range(n + 1)]
        new = {}
        for I in a:
            i = I[axis]
            new[I] = sum((a[I[:axis] + (j,) + I[axis + 1:]] * w[i][j] for j in range(i + 1)),
                         Fraction(0))
        a = new
    return varied, degs, a


@verified_by("tests/test_plantfile.py::test_box_extremes_random_quadratics")
def box_sign(expr: sympy.Expr, box) -> int | None:
    """A certified sign of ``expr`` over the box: ``+1`` (``expr >= 0`` everywhere), ``-1``
    (``<= 0``), ``0`` (identically zero) or ``None`` (no certificate: the Bernstein coefficients
    have both signs).  Exact; see :func:`bernstein_coefficients`.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in the box's symbols.
    box : dict
        ``{Symbol: (lo, hi)}``, exact ends.

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> box_sign(x**2 - x + 1, {x: (0, 2)}), box_sign(x - 1, {x: (0, 2)})
    (1, None)

    ``(x - 1)^2 >= 0`` gets no certificate over ``[0, 2]``: its Bernstein coefficients are
    ``1, -1, 1``.

    >>> box_sign((x - 1)**2, {x: (0, 2)})
    """
    expr = sympy.expand(sympy.sympify(expr, strict=True))
    if expr == 0:
        return 0
    _v, _d, b = bernstein_coefficients(expr, box)
    vals = list(b.values())
    if all(v == 0 for v in vals):
        return 0
    if all(v >= 0 for v in vals):
        return 1
    if all(v <= 0 for v in vals):
        return -1
    return None


@verified_by("tests/test_derive_crosschecks.py::test_box_monotonicity_against_finite_differences")
def box_monotonicity(expr: sympy.Expr, box) -> dict[sympy.Symbol, int | None]:
    """``{symbol: +1 | -1 | 0 | None}``: the certified sign of ``d expr / d symbol`` over the box
    (:func:`box_sign`) for every symbol of ``expr`` varied by the box (the general-box twin of
    :func:`monotonicity`, which assumes positive symbols).

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in the box's symbols.
    box : dict
        ``{Symbol: (lo, hi)}``, exact ends.
    """
    expr = sympy.expand(sympy.sympify(expr, strict=True))
    varied, _ends, _fixed = _box_items(expr, box)
    return {x: box_sign(sympy.diff(expr, x), box) for x in varied}


@dataclass(frozen=True)
class Extremes:
    """Minimum and maximum of a polynomial over a box.

    ``lower``/``upper`` are SymPy numbers (exact when ``exact``: rationals or algebraic numbers),
    ``argmin``/``argmax`` the points ``{symbol: value}`` attaining them (the best point found for
    an enclosure), ``method`` one line per bound (``{"lower": ..., "upper": ...}``), ``monotone``
    the certified signs of the partial derivatives.  When ``exact`` is False, ``lower``/``upper``
    are guaranteed outer bounds and ``attained`` the values at the best points found (the true
    extremes lie between)."""

    lower: sympy.Expr
    upper: sympy.Expr
    argmin: dict
    argmax: dict
    method: dict
    exact: bool
    monotone: dict
    attained: tuple

    @property
    def method_text(self) -> str:
        lo, hi = self.method["lower"], self.method["upper"]
        return lo if lo == hi else f"lower: {lo}; upper: {hi}"


def _num(x: sympy.Expr) -> sympy.Float:
    return sympy.N(x, 40)


def _critical_extremes(g: sympy.Expr, x: sympy.Symbol, lo: Fraction, hi: Fraction):
    """Exact candidates for the extremes of a univariate polynomial ``g(x)`` on ``[lo, hi]``:
    the ends and the real roots of ``g'`` inside (``CRootOf``/radicals/rationals)."""
    lo_s = sympy.Rational(lo.numerator, lo.denominator)
    hi_s = sympy.Rational(hi.numerator, hi.denominator)
    cands = [lo_s, hi_s]
    d = sympy.Poly(sympy.diff(g, x), x, domain=sympy.QQ)
    if d.degree() >= 1:
        for r in d.real_roots():
            if lo_s < r < hi_s:
                cands.append(r)
    vals = [(sympy.expand(g.subs(x, c)), c) for c in cands]
    return vals


@verified_by(
    "tests/test_plantfile.py::test_box_extremes_exact",
    "tests/test_plantfile.py::test_box_extremes_random_quadratics",
)
def box_extremes(expr: sympy.Expr, box, *, rtol: float = 1e-12) -> Extremes:
    """Exact minimum and maximum of the polynomial ``expr`` over ``box`` (``{Symbol: (lo, hi)}``,
    exact ends; a symbol with ``lo == hi`` is fixed) and how they are proven.

    1. The sign of every partial derivative is certified over the box (:func:`box_monotonicity`).
       A symbol in which ``expr`` is monotone sits at the end that minimises (maximises) it,
       whatever the others are: ``"vertex (monotone)"`` when that fixes every symbol.
    2. Of the symbols left, those of degree <= 1 take one of their ends (the polynomial is
       affine in each): their end combinations are enumerated; with at most one symbol of
       higher degree its ends and the real roots of the derivative (exact real-root isolation)
       are the candidates: ``"critical points (exact)"``.
    3. Otherwise the Bernstein form over the remaining box; when its smallest (largest) coefficient
       sits at a corner it is the vertex value, exact: ``"Bernstein vertex condition (exact)"``.
       Otherwise the box is subdivided (branch and bound on the Bernstein bounds, at most
       :data:`MAX_SUBDIVISIONS` sub-boxes) until the corner condition holds (exact) or the gap
       between the outer bound and the best vertex value is below ``rtol`` of the scale:
       ``"Bernstein enclosure (outer bound, gap ...)"``, not exact.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in the box's symbols.
    box : dict
        ``{Symbol: (lo, hi)}``, exact ends.
    rtol : float, optional
        The relative gap at which the branch and bound stops (an enclosure, not exact).

    Returns
    -------
    Extremes

    Examples
    --------
    >>> import sympy
    >>> x, y = sympy.symbols("x y")
    >>> e = box_extremes(x*y - x, {x: (0, 2), y: (0, 3)})
    >>> e.lower, e.upper, e.exact
    (-2, 4, True)
    """
    expr = sympy.expand(sympy.sympify(expr, strict=True))
    varied, ends, fixed = _box_items(expr, box)
    if not varied:
        v = expr.xreplace(fixed)
        return Extremes(v, v, dict(fixed), dict(fixed), {"lower": "constant", "upper": "constant"},
                        True, {}, (v, v))
    mono = box_monotonicity(expr, box)
    span = dict(zip(varied, ends, strict=True))
    out = {}
    for sense in (1, -1):  # 1: minimum, -1: maximum
        point = dict(fixed)
        free = []
        for x in varied:
            m = mono[x]
            lo, hi = span[x]
            if m is None:
                free.append(x)
            else:
                end = lo if (m * sense >= 0) else hi
                point[x] = sympy.Rational(end.numerator, end.denominator)
        g = sympy.expand(expr.xreplace(point))
        if not free:
            out[sense] = (g, point, "vertex (monotone)", True, g)
        else:
            out[sense] = _free_extreme(g, free, span, point, sense, rtol)
    (lo_v, amin, mlo, elo, alo), (hi_v, amax, mhi, ehi, ahi) = out[1], out[-1]
    return Extremes(lo_v, hi_v, amin, amax, {"lower": mlo, "upper": mhi}, elo and ehi,
                    mono, (alo, ahi))


def _free_extreme(g, free: list, span: dict, point: dict, sense: int, rtol: float):
    """Step 2 of :func:`box_extremes`: the extreme of ``g`` over the symbols ``free`` (not
    certified monotone).  A symbol of degree <= 1 in ``g`` takes one of its ends whatever the
    others are (``g`` is affine in it), so its ends are enumerated; with at most one symbol of
    higher degree left the candidates are exact (ends and real roots of the derivative),
    otherwise the Bernstein branch and bound decides."""
    P = sympy.Poly(g, *free)
    linear = [x for x in free if P.degree(x) <= 1]
    other = [x for x in free if P.degree(x) > 1]
    if len(linear) > MAX_END_ENUMERATION or len(other) > 1:
        return _branch_and_bound(g, {x: span[x] for x in free}, point, sense, rtol)
    best = None
    for ends in itertools.product(*(span[x] for x in linear)):
        p = dict(point)
        p.update({x: sympy.Rational(e.numerator, e.denominator)
                  for x, e in zip(linear, ends, strict=True)})
        gc = sympy.expand(g.xreplace(p))
        if other:
            x = other[0]
            for val, c in _critical_extremes(gc, x, *span[x]):
                if best is None or sense * _num(val) < sense * _num(best[0]):
                    best = (val, {**p, x: c})
        elif best is None or sense * _num(gc) < sense * _num(best[0]):
            best = (gc, p)
    if other:
        how = "critical points (exact)"
    else:
        how = "vertex (affine in each remaining parameter)"
    if linear and other:
        how = "ends of the affine parameters + critical points (exact)"
    return (best[0], best[1], how, True, best[0])


def _branch_and_bound(g, span: dict, point: dict, sense: int, rtol: float):
    """Minimum (``sense = 1``) or maximum (``-1``) of ``g`` over the box ``span`` by Bernstein
    bounds with subdivision (see :func:`box_extremes`, step 3): minimises ``h = sense * g``."""
    names = sorted(span, key=str)
    h = sympy.expand(sense * g)

    def bounds(sub):
        """(lower bound of h on sub, corner condition holds, best vertex value, its point)."""
        varied, degs, b = bernstein_coefficients(h, {x: sub[x] for x in names})
        low_I = min(b, key=b.get)
        corner = all(i in (0, n) for i, n in zip(low_I, degs, strict=True))
        verts = [I for I in b if all(i in (0, n) for i, n in zip(I, degs, strict=True))]
        vI = min(verts, key=b.get)
        vpoint = {x: sub[x][0] for x in names}
        vpoint.update({x: (sub[x][0] if i == 0 else sub[x][1])
                       for x, i in zip(varied, vI, strict=True)})
        return b[low_I], corner, b[vI], vpoint

    root = {x: span[x] for x in names}
    bound, corner, best_val, best_pt = bounds(root)
    heap = [(bound, 0, root, corner)] if bound < best_val else []
    counter = 1
    scale = max(abs(float(bound)), abs(float(best_val)), 1e-300)
    while heap and counter < MAX_SUBDIVISIONS:
        b0, _, sub, corner = heap[0]
        if corner or float(best_val - b0) <= rtol * scale:
            break
        heapq.heappop(heap)
        x = max(names, key=lambda y: sub[y][1] - sub[y][0])
        lo, hi = sub[x]
        mid = (lo + hi) / 2
        for half in ((lo, mid), (mid, hi)):
            child = dict(sub)
            child[x] = half
            cb, cc, cv, cp = bounds(child)
            if cv < best_val:
                best_val, best_pt = cv, cp
            counter += 1
            if cb < best_val:
                heapq.heappush(heap, (cb, counter, child, cc))
        heap = [e for e in heap if e[0] < best_val]
        heapq.heapify(heap)
    outer = min(heap[0][0], best_val) if heap else best_val
    p = dict(point)
    p.update({x: sympy.Rational(v.numerator, v.denominator) for x, v in best_pt.items()})
    attained = sympy.Rational(best_val.numerator, best_val.denominator) * sense
    if outer == best_val:
        return (attained, p, "Bernstein vertex condition (exact)", True, attained)
    bound_v = sympy.Rational(outer.numerator, outer.denominator) * sense
    gap = float(best_val - outer)
    return (bound_v, p, f"Bernstein enclosure (outer bound, gap {gap:.3g}; not exact)", False,
            attained)
