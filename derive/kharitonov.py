"""Kharitonov polynomials and reduced test sets of interval polynomials (SymPy only).

An *interval polynomial* is the family ``{d0 + d1 s + ... + dn s^n : lk <= dk <= uk}``
(coefficients are always listed **constant term first** in this module, as DESIGN.md's
``pidkit kharitonov`` does).  Kharitonov's theorem: if the leading interval does not contain 0,
every member is Hurwitz iff the four *Kharitonov polynomials* are Hurwitz.  Their lower/upper
patterns repeat with period 4 in the power of ``s`` (thesis (6.9)-(6.12); the cart loop (5.78)
and the angle loop (5.81) use the same numbering):

====  =====================================================  ==========  ===============
name  coefficients                                           thesis      pattern (k mod 4)
====  =====================================================  ==========  ===============
K1    l0 + l1 s + u2 s^2 + u3 s^3 + l4 s^4 + l5 s^5 + ...    g1, δ^{--}  l l u u
K2    l0 + u1 s + u2 s^2 + l3 s^3 + l4 s^4 + u5 s^5 + ...    g2, δ^{-+}  l u u l
K3    u0 + l1 s + l2 s^2 + u3 s^3 + u4 s^4 + l5 s^5 + ...    g3, δ^{+-}  u l l u
K4    u0 + u1 s + l2 s^2 + l3 s^3 + u4 s^4 + u5 s^5 + ...    g4, δ^{++}  u u l l
====  =====================================================  ==========  ===============

Reduced test sets (positive coefficients: every lower bound ``> 0``, the thesis's ``δ_i > 0`` of
(6.8); Anderson, Jury & Mansour, "On robust Hurwitz polynomials", IEEE TAC 32(10), 1987, the
thesis's refs [209, 210] in Section 6.3.3): they are valid only under that sign condition (a
box with ``l0 <= 0`` can have K3 Hurwitz and K1 not), which must be checked first; then degree
1-2 need nothing more, degree 3 only K3 (Theorem 6.1: g3 = δ^{+-}, which
:func:`degree3_test_set` re-derives), degree 4 K3 and K4, degree 5 K2, K3 and K4, degree >= 6
all four.  For a negative leading coefficient the family is negated; ``-K_i`` of the negated
family is ``K_{5-i}`` of the original, so the names map ``i -> 5 - i``.

All of this module is our own code (SymPy
has no interval polynomials); numeric verdicts live in :mod:`numeric.kharitonov`; the two-loop
cart inverted pendulum's combinations of Kharitonov polynomials (5.115)-(5.130) are in
:mod:`derive.cips_kharitonov`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sympy

from derive.checks import not_derivation, verified_by

__all__ = [
    "KHARITONOV_NAMES",
    "PATTERNS",
    "REDUCED_TEST_SETS_REFERENCE",
    "THESIS_NAMES",
    "degree3_test_set",
    "degree4_test_set",
    "interval_loop_polynomial",
    "kharitonov_pattern",
    "kharitonov_polynomials",
    "negated_name",
    "reduced_test_set",
    "symbolic_family",
]

KHARITONOV_NAMES = ("K1", "K2", "K3", "K4")
PATTERNS: dict[str, tuple[str, str, str, str]] = {
    "K1": ("l", "l", "u", "u"),
    "K2": ("l", "u", "u", "l"),
    "K3": ("u", "l", "l", "u"),
    "K4": ("u", "u", "l", "l"),
}
"""Lower (``l``) / upper (``u``) choice for the coefficient of ``s^k``, indexed by ``k mod 4``."""
THESIS_NAMES = {"K1": "g1 (δ^{--})", "K2": "g2 (δ^{-+})", "K3": "g3 (δ^{+-})",
                "K4": "g4 (δ^{++})"}
"""The names of (6.9)-(6.12)."""
REDUCED_TEST_SETS_REFERENCE = (
    "Anderson, Jury & Mansour, On robust Hurwitz polynomials, IEEE Trans. Autom. Control "
    "32(10):909-913, 1987 (thesis refs [209, 210], Section 6.3.3; Theorem 6.1 for degree 3)"
)


@verified_by(
    "tests/test_kharitonov.py::test_symbolic_and_numeric_polynomials_agree",
    "tests/test_kharitonov.py::test_verdict_equals_the_four_polynomials_roots",
    equations=("6.9", "6.10", "6.11", "6.12"),
)
def kharitonov_pattern(name: str, n: int) -> list[str]:
    """``["l" | "u"]`` for ``s^0 .. s^n`` of Kharitonov polynomial ``name`` (K1..K4).

    Parameters
    ----------
    name : str
        ``"K1"`` .. ``"K4"``.
    n : int
        The degree.

    Examples
    --------
    >>> kharitonov_pattern("K1", 3)
    ['l', 'l', 'u', 'u']
    """
    if name not in PATTERNS:
        raise ValueError(f"unknown Kharitonov polynomial {name!r} (K1..K4)")
    return [PATTERNS[name][k % 4] for k in range(n + 1)]


def _sym(x: Any) -> sympy.Expr:
    if isinstance(x, (str, bytes)):
        raise TypeError("pass numbers or SymPy expressions, not text")
    return sympy.sympify(x, strict=True)


@not_derivation("symbols of a generic interval family (an accessor)")
def symbolic_family(n: int, lower: str = "l", upper: str = "u"):
    """Symbols ``(l0..ln, u0..un)`` (positive reals) of a generic degree-``n`` interval family.

    Parameters
    ----------
    n : int
        The degree.
    lower, upper : str, optional
        The prefixes of the lower and upper bound symbols.
    """
    lo = sympy.symbols(f"{lower}0:{n + 1}", positive=True)
    up = sympy.symbols(f"{upper}0:{n + 1}", positive=True)
    return list(lo), list(up)


@verified_by(
    "tests/test_kharitonov.py::test_symbolic_and_numeric_polynomials_agree",
    equations=("6.9", "6.10", "6.11", "6.12", "5.78"),
)
def kharitonov_polynomials(
    lower: Sequence[Any], upper: Sequence[Any], s: sympy.Symbol | None = None
) -> dict[str, sympy.Poly]:
    """The four Kharitonov polynomials (thesis (6.9)-(6.12), (5.78)) of the interval polynomial
    with bounds ``lower``/``upper`` (constant term first; numbers or SymPy expressions).

    Parameters
    ----------
    lower, upper : sequence
        The coefficient bounds, constant term first.
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    dict of str to sympy.Poly
        ``{"K1": ..., "K4": ...}``.

    Examples
    --------
    >>> K = kharitonov_polynomials([1, 2, 3, 1], [2, 3, 4, 1])
    >>> {name: p.all_coeffs() for name, p in K.items()}
    {'K1': [1, 4, 2, 1], 'K2': [1, 4, 3, 1], 'K3': [1, 3, 2, 2], 'K4': [1, 3, 3, 2]}
    """
    if len(lower) != len(upper):
        raise ValueError("lower and upper must have the same length")
    s = sympy.Symbol("s") if s is None else s
    n = len(lower) - 1
    out = {}
    for name in KHARITONOV_NAMES:
        pat = kharitonov_pattern(name, n)
        expr = sympy.Add(*(
            _sym(lower[k] if p == "l" else upper[k]) * s**k for k, p in enumerate(pat)
        ))
        out[name] = sympy.Poly(expr, s)
    return out


@verified_by(
    "tests/test_kharitonov_signs.py::test_negative_leading_interval_is_the_mirrored_family",
    "tests/test_kharitonov_signs.py::test_verdict_is_the_brute_force_one",
)
def negated_name(name: str) -> str:
    """``K_i`` of ``-family`` is ``-K_{5-i}`` of ``family``: the name map for a negative leading
    coefficient (K1 <-> K4, K2 <-> K3).

    Parameters
    ----------
    name : str
        ``"K1"`` .. ``"K4"``.

    Examples
    --------
    >>> negated_name("K1"), negated_name("K2")
    ('K4', 'K3')
    """
    return f"K{5 - int(name[1])}"


@verified_by(
    "tests/test_kharitonov.py::test_reduced_test_set_agrees_with_the_full_verdict",
    "tests/test_kharitonov.py::test_reduced_sets_are_the_minimal_sufficient_ones",
    equations=("6.8",),
)
def reduced_test_set(n: int) -> tuple[str, ...]:
    """The Kharitonov polynomials that decide robust stability for degree ``n`` when every
    coefficient interval is positive (all lower bounds ``> 0``, as (6.8) assumes; Anderson, Jury
    & Mansour 1987; Theorem 6.1 for ``n = 3``).  Without that sign condition the set does not
    decide: check it first (``numeric.kharitonov.sign_condition``).

    ``()`` for ``n <= 2``: all lower bounds positive is necessary and sufficient there.

    Parameters
    ----------
    n : int
        The degree of the interval polynomial.

    Examples
    --------
    >>> reduced_test_set(3), reduced_test_set(4), reduced_test_set(5)
    (('K3',), ('K3', 'K4'), ('K2', 'K3', 'K4'))
    """
    if n < 1:
        raise ValueError("degree must be >= 1")
    if n <= 2:
        return ()
    return {3: ("K3",), 4: ("K3", "K4"), 5: ("K2", "K3", "K4")}.get(n, KHARITONOV_NAMES)


@verified_by(
    "tests/test_kharitonov.py::test_degree3_test_set_is_theorem_6_1",
    "tests/test_kharitonov.py::test_reduced_test_set_agrees_with_the_full_verdict",
    equations=("6.8", "6.11"),
)
def degree3_test_set() -> dict[str, Any]:
    """Re-derive Theorem 6.1 (degree 3, test set ``δ^{+-}`` = g3 = K3) from the Routh-Hurwitz
    condition.

    For ``a0 + a1 s + a2 s^2 + a3 s^3`` with positive coefficients the only non-trivial Hurwitz
    condition is ``H = a1 a2 - a0 a3 > 0``.  ``H`` is multilinear; on positive coefficients
    ``dH/da1 = a2 > 0``, ``dH/da2 = a1 > 0``, ``dH/da0 = -a3 < 0``, ``dH/da3 = -a0 < 0``, so its
    minimum over the box is at ``(u0, l1, l2, u3)``, which is the pattern of K3.  Returns
    ``{"condition", "gradient_signs", "pattern", "name"}``.
    """
    a = sympy.symbols("a0:4", positive=True)
    H = a[1] * a[2] - a[0] * a[3]
    signs = []
    for ak in a:
        d = sympy.diff(H, ak)
        signs.append(1 if d.is_positive else -1 if d.is_negative else 0)
    if 0 in signs:  # pragma: no cover - cannot happen for this H
        raise AssertionError("gradient sign undetermined")
    pattern = ["l" if g > 0 else "u" for g in signs]  # minimise H
    name = next(k for k in KHARITONOV_NAMES if kharitonov_pattern(k, 3) == pattern)
    return {"condition": H, "gradient_signs": signs, "pattern": pattern, "name": name}


@verified_by(
    "tests/test_kharitonov.py::test_degree4_test_set_is_derived",
    "tests/test_kharitonov.py::test_reduced_test_set_agrees_with_the_full_verdict",
    equations=("6.8",),
)
def degree4_test_set() -> dict[str, Any]:
    """Re-derive the degree-4 test set {K3, K4} (Anderson, Jury & Mansour 1987).

    For ``a0 + ... + a4 s^4`` with positive coefficients the only non-trivial Hurwitz condition
    is ``H3 = a1 a2 a3 - a0 a3^2 - a4 a1^2 > 0``, i.e. ``H3/(a1 a3) = a2 - a0 t - a4/t > 0`` with
    ``t = a3/a1``.  That is increasing in ``a2``, decreasing in ``a0`` and ``a4`` (so ``l2``,
    ``u0``, ``u4``) and concave in ``t > 0``, so its minimum over ``t in [l3/u1, u3/l1]`` is at
    an end: ``(a1, a3) = (u1, l3)`` or ``(l1, u3)``.  The two worst patterns are K4 = u u l l u
    and K3 = u l l u u.  Returns ``{"condition", "reduced", "concave", "patterns", "names"}``.
    """
    a = sympy.symbols("a0:5", positive=True)
    t = sympy.Symbol("t", positive=True)
    H3 = a[1] * a[2] * a[3] - a[0] * a[3] ** 2 - a[4] * a[1] ** 2
    reduced = sympy.expand(sympy.cancel((H3 / (a[1] * a[3])).subs(a[3], t * a[1])))
    if sympy.simplify(reduced - (a[2] - a[0] * t - a[4] / t)) != 0:  # pragma: no cover
        raise AssertionError("unexpected reduced condition")
    concave = bool(sympy.diff(reduced, t, 2).is_negative)
    signs = {k: sympy.diff(reduced, a[k]) for k in (0, 2, 4)}
    fixed = {k: ("l" if d.is_positive else "u") for k, d in signs.items()}
    patterns = []
    for a1, a3 in (("u", "l"), ("l", "u")):  # t smallest, t largest
        patterns.append([fixed[0], a1, fixed[2], a3, fixed[4]])
    names = [next(k for k in KHARITONOV_NAMES if kharitonov_pattern(k, 4) == p)
             for p in patterns]
    return {"condition": H3, "reduced": reduced, "concave": concave, "patterns": patterns,
            "names": sorted(names)}


def _scaled_interval(g: sympy.Expr, lo: sympy.Expr, up: sympy.Expr):
    """``g * [lo, up]`` as an interval (needs the sign of ``g``)."""
    if g == 0:
        return sympy.Integer(0), sympy.Integer(0)
    if g.is_nonnegative:
        return g * lo, g * up
    if g.is_nonpositive:
        return g * up, g * lo
    raise ValueError(f"the sign of the gain {g} is unknown: use a number or a positive symbol")


@verified_by(
    "tests/test_kharitonov.py::test_loop_intervals_numeric_matches_symbolic",
    equations=("5.74", "5.77", "5.83"),
)
def interval_loop_polynomial(
    num_lower: Sequence[Any], num_upper: Sequence[Any],
    den_lower: Sequence[Any], den_upper: Sequence[Any],
    Kp: Any, Ki: Any, Kd: Any,
) -> tuple[list[sympy.Expr], list[sympy.Expr]]:
    """Coefficient bounds of the PID loop polynomial ``s*d(s) + n(s)*(Kd s^2 + Kp s + Ki)`` for
    an interval plant ``n/d`` (bounds constant term first), as the thesis bounds (5.74), (5.77):
    every coefficient is bounded on its own (interval arithmetic, each occurrence of a plant
    coefficient independent), e.g. the ``s^1`` bound ``[x2 Kp2 - y3, y2 Kp2 - x3]`` of (5.83).

    Gains must be numbers or symbols of known sign.  Returns ``(lower, upper)``, constant first.

    Parameters
    ----------
    num_lower, num_upper : sequence
        Bounds of the plant's numerator coefficients, constant term first.
    den_lower, den_upper : sequence
        Bounds of the denominator coefficients, constant term first.
    Kp, Ki, Kd : number or sympy.Symbol
        The PID gains (symbols of known sign).

    Examples
    --------
    ``n in [1, 2]``, ``d = s`` under ``Kp = Ki = 1``:

    >>> interval_loop_polynomial([1], [2], [0, 1], [0, 1], 1, 1, 0)
    ([1, 1, 1], [2, 2, 1])
    """
    nl, nu, dl, du = ([_sym(c) for c in v] for v in (num_lower, num_upper, den_lower, den_upper))
    Kp, Ki, Kd = (_sym(g) for g in (Kp, Ki, Kd))
    n = max(len(dl) + 1, len(nl) + 2) - 1
    lo = [sympy.Integer(0)] * (n + 1)
    up = [sympy.Integer(0)] * (n + 1)
    for k in range(len(dl)):  # s * d(s)
        lo[k + 1] += dl[k]
        up[k + 1] += du[k]
    for shift, g in ((0, Ki), (1, Kp), (2, Kd)):
        for k in range(len(nl)):
            a, b = _scaled_interval(g, nl[k], nu[k])
            lo[k + shift] += a
            up[k + shift] += b
    while len(lo) > 2 and lo[-1] == 0 and up[-1] == 0:
        lo.pop()
        up.pop()
    return [sympy.expand(c) for c in lo], [sympy.expand(c) for c in up]
