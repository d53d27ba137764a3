"""Issue 10 (items 1, 2 and part of 6) for derive/routh.py.

1. Exact root counts when roots lie on the imaginary axis or come in mirrored pairs: the
   epsilon method alone miscounts ``(s + 1)(s^2 + 1)(s^2 - s + 3)``; :func:`root_counts` splits
   off ``gcd(p(s), p(-s))``.  The reference counts are exact *by construction*: every test
   polynomial is a product of factors whose roots are known ((s + a), s, (s^2 + w^2),
   (s^2 - a^2), (s^2 + b s + c), s^4 + 1), so no floating-point root finder is involved.
2. The fraction-free array: SymPy's many-symbol degree-4 polynomial (its issue 28010) builds, and
   its first column equals, at a random rational point, the first column of the standard
   (division) array computed there by an independent Fraction implementation in this file.
6. Every sign decision is decidable: huge/tiny numbers give exit 0 with strict JSON, and an
   undecidable sign is a one-line InputError.
"""

from __future__ import annotations

import itertools
import json
import random
from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from derive.routh import (
    EPSILON,
    _exact_quotient,
    _NotExact,
    _numeric_sign,
    _ring_expr,
    hurwitz_intervals,
    root_counts,
    routh_array,
)
from reports import cli

S = sympy.Symbol("s")
K = sympy.Symbol("K")


def expand_coeffs(expr) -> list:
    return sympy.Poly(sympy.expand(expr), S).all_coeffs()


def counts(expr) -> tuple[int, int, int]:
    rc = root_counts(expand_coeffs(expr))
    assert rc.rhp + rc.lhp + rc.imaginary_axis == sympy.degree(expr, S)
    return rc.rhp, rc.lhp, rc.imaginary_axis


# ---------------------------------------------------------------------------------------------
# item 1: explicit cases


def test_issue_example_epsilon_miscounts_and_root_counts_are_exact():
    """s^5 + 3 s^3 + 3 s^2 + 2 s + 3 = (s + 1)(s^2 + 1)(s^2 - s + 3): 2 RHP, 1 LHP, 2 on the
    axis.  The epsilon array of p itself has 4 sign changes (the known failure)."""
    coeffs = [1, 0, 3, 3, 2, 3]
    assert sympy.expand((S + 1) * (S**2 + 1) * (S**2 - S + 3)) == sympy.Poly(coeffs, S).as_expr()
    arr = routh_array(coeffs)
    assert arr.events == [{"rule": "epsilon", "power": 4}]
    assert arr.sign_changes() == 4  # the epsilon method alone: wrong here
    rc = arr.root_counts()
    assert (rc.rhp, rc.lhp, rc.imaginary_axis) == (2, 1, 2)
    assert rc.array_sign_changes == 4
    assert rc.common_factor == S**2 + 1
    assert rc.common_factor_roots == {"rhp": 0, "lhp": 0, "imaginary_axis": 2}
    assert sympy.expand(sympy.Poly(rc.reduced.coeffs, S).as_expr() - (S**3 + 2 * S + 3)) == 0
    assert rc.rules[0]["rule"] == "common factor" and rc.rules[0]["factor"] == "s**2 + 1"
    assert rc.rules[1:] == [{"rule": "epsilon", "row": "s^2", "table": "reduced"}]
    assert arr.imaginary_axis_roots  # was False before the fix
    assert not arr.symmetric_roots  # no zero row occurred in p's own array


@pytest.mark.parametrize(
    "expr, expected",
    [
        ((S**2 + 1) ** 2 * (S + 1), (0, 1, 4)),  # repeated imaginary pair
        ((S**2 + 1) ** 3, (0, 0, 6)),
        (S**2 * (S + 1), (0, 1, 2)),  # double root at 0
        (S**3, (0, 0, 3)),
        (S, (0, 0, 1)),
        (S**2 - 1, (1, 1, 0)),  # mirrored real pair
        ((S**2 - 1) ** 2 * (S - 3), (3, 2, 0)),
        (S**4 + 1, (2, 2, 0)),  # mirrored complex quadruple
        ((S**4 + 1) * (S**2 + 4) * S, (2, 2, 3)),
        ((S**2 + 1) * (S**2 - 1), (1, 1, 2)),
        ((S + 7) * (S**4 + 6 * S**2 + 8), (0, 1, 4)),  # the auxiliary-rule textbook case
        ((S + 2) * (S - 1) * (S + 1), (1, 2, 0)),
        (S**5 + 2 * S**4 + 2 * S**3 + 4 * S**2 + 11 * S + 10, (2, 3, 0)),  # epsilon, valid
        (-(S**2 + S + 1) * (S**2 - 2 * S + 5), (2, 2, 0)),  # negative leading coefficient
        ((S**2 - S + 3) ** 2 * (S**2 + S + 3) ** 2, (4, 4, 0)),  # mirrored complex, doubled
    ],
)
def test_root_counts_of_known_factorisations(expr, expected):
    assert counts(expr) == expected


def test_root_counts_rules_and_json():
    rc = root_counts(expand_coeffs((S**2 + 1) ** 2 * (S + 1)))
    assert sympy.expand(rc.common_factor - (S**2 + 1) ** 2) == 0
    j = rc.to_json()
    assert {"rhp", "lhp", "imaginary_axis", "common_factor", "common_factor_roots", "rules",
            "reduced_polynomial", "reduced_rows", "reduced_first_column",
            "array_sign_changes"} <= set(j)
    json.dumps(j)  # plain JSON types
    # no common factor: the reduced array is p's, its epsilon rows are reported
    rc = root_counts([1, 2, 2, 4, 11, 10])
    assert rc.common_factor == 1 and rc.rules == [
        {"rule": "epsilon", "row": "s^3", "table": "reduced"}]
    assert rc.array_sign_changes == rc.rhp == 2
    assert root_counts([5]).degree == 0


def test_root_counts_input_errors():
    for bad, match in (([1, K, 1], "numeric"), ([1, sympy.sqrt(2), 1], "rational")):
        with pytest.raises(InputError, match=match) as info:
            root_counts(bad)
        assert "\n" not in str(info.value)
    with pytest.raises(InputError, match="numeric"):
        routh_array([1, K, 1]).imaginary_axis_roots  # noqa: B018 - the property raises


# ---------------------------------------------------------------------------------------------
# item 1: property test against counts known by construction

small_int = st.integers(-4, 4)
nonzero = small_int.filter(bool)
rational = st.fractions(min_value=-4, max_value=4, max_denominator=3)


@st.composite
def factor(draw):
    """(polynomial, (rhp, lhp, axis)) for one factor with known roots."""
    kind = draw(st.sampled_from(["linear", "origin", "axis", "mirror", "quadratic", "quartic"]))
    if kind == "linear":  # s + a
        a = draw(rational)
        return S + sympy.Rational(a), (int(a < 0), int(a > 0), int(a == 0))
    if kind == "origin":
        return S, (0, 0, 1)
    if kind == "axis":  # s^2 + w^2
        w = sympy.Rational(draw(rational))
        return S**2 + w**2, (0, 0, 2)
    if kind == "mirror":  # s^2 - a^2
        a = draw(rational)
        return S**2 - sympy.Rational(a) ** 2, ((1, 1, 0) if a != 0 else (0, 0, 2))
    if kind == "quadratic":  # s^2 + b s + c: roots sum to -b, multiply to c
        b, c = draw(rational), draw(rational)  # Fractions: plain comparisons
        if c < 0:
            split = (1, 1, 0)
        elif c > 0:
            split = (2, 0, 0) if b < 0 else ((0, 2, 0) if b > 0 else (0, 0, 2))
        else:  # s (s + b)
            split = (int(b < 0), int(b > 0), 1 + int(b == 0))
        return S**2 + sympy.Rational(b) * S + sympy.Rational(c), split
    a = sympy.Rational(draw(st.integers(1, 3)))  # s^4 + a^4: a mirrored quadruple
    return S**4 + a**4, (2, 2, 0)


@settings(max_examples=200)
@given(st.lists(factor(), min_size=1, max_size=5), nonzero)
def test_root_counts_match_construction(factors, lead):
    """Random products of (s + a), s, (s^2 + w^2), (s^2 - a^2), (s^2 + b s + c), s^4 + a^4
    (repeats allowed, any sign of the leading coefficient): rhp/lhp/axis counts with
    multiplicity equal the counts known from the factors."""
    expr = sympy.Integer(lead)
    want = [0, 0, 0]
    for f, split in factors:
        expr *= f
        want = [x + y for x, y in zip(want, split, strict=True)]
    coeffs = expand_coeffs(expr)
    rc = root_counts(coeffs)
    assert (rc.rhp, rc.lhp, rc.imaginary_axis) == tuple(want), (expr, rc.rules)
    # without roots symmetric about the origin the epsilon array of p itself is right
    if rc.common_factor == 1:
        assert routh_array(coeffs).sign_changes() == rc.rhp


def test_all_small_polynomials_against_numpy():
    """Every polynomial of degree 1..4 with coefficients in {-1, 0, 1, 2}: the exact counts
    equal numpy's on the square-free factors (numpy is inaccurate on repeated roots), a root
    with |Re| < 1e-6 counting as on the axis.  The tolerance is safe here: a nonzero real part
    of a root of such a small integer polynomial is far larger (root separation), and numpy's
    error on these simple roots is ~1e-12.  Axis cases are included, not skipped."""
    tol = 1e-6
    axis_cases = 0
    for n in range(1, 5):
        for c in itertools.product((-1, 0, 1, 2), repeat=n + 1):
            if c[0] == 0:
                continue
            want = [0, 0, 0]
            for f, mult in sympy.sqf_list(sympy.Poly(c, S))[1]:
                for r in np.roots([float(x) for x in f.all_coeffs()]):
                    want[0 if r.real > tol else (1 if r.real < -tol else 2)] += mult
            rc = root_counts(list(c))
            assert (rc.rhp, rc.lhp, rc.imaginary_axis) == tuple(want), c
            axis_cases += want[2] > 0
    assert axis_cases > 100


# ---------------------------------------------------------------------------------------------
# item 2: the fraction-free array against an independent division-based array


def standard_first_column(coeffs: list[Fraction]) -> list[Fraction]:
    """The standard Routh array (division form), regular case only: an independent oracle."""
    n = len(coeffs) - 1
    width = n // 2 + 1
    rows = [coeffs[0::2] + [Fraction(0)] * (width - len(coeffs[0::2])),
            coeffs[1::2] + [Fraction(0)] * (width - len(coeffs[1::2]))]
    for _ in range(2, n + 1):
        r2, r1 = rows[-2], rows[-1]
        assert r1[0] != 0, "the oracle handles regular arrays only"
        rows.append([(r1[0] * r2[j + 1] - r2[0] * r1[j + 1]) / r1[0] if j + 1 < width
                     else Fraction(0) for j in range(width)])
    return [r[0] for r in rows[: n + 1]]


def sympy_issue_28010_polynomial() -> sympy.Expr:
    """SymPy's slow-table test (sympy/physics/control/tests/test_routh_table.py, issue 28010):
    a monic quartic whose coefficients are rational functions of 24 symbols."""
    I_L, I_T, d_L, d_T, l_L, m_L, m_T, g = sympy.symbols(
        "I_L I_T d_L d_T l_L m_L m_T g", nonnegative=True, real=True)
    k_00, k_01, k_02, k_03, k_10, k_11, k_12, k_13 = sympy.symbols(
        "k_00 k_01 k_02 k_03 k_10 k_11 k_12 k_13")
    s_00, s_01, s_02, s_03, s_10, s_11, s_12, s_13 = sympy.symbols(
        "s_00 s_01 s_02 s_03 s_10 s_11 s_12 s_13")
    den = (I_L * I_T + I_L * d_T**2 * m_T + I_T * d_L**2 * m_L + I_T * l_L**2 * m_T
           + d_L**2 * d_T**2 * m_L * m_T)
    c3 = (I_L * k_13 * s_13 + I_T * k_02 * s_02 - I_T * k_03 * s_03 - I_T * k_12 * s_12
          + I_T * k_13 * s_13 + d_L**2 * k_13 * m_L * s_13 + d_T**2 * k_02 * m_T * s_02
          - d_T**2 * k_03 * m_T * s_03 - d_T**2 * k_12 * m_T * s_12 + d_T**2 * k_13 * m_T * s_13
          - d_T * k_03 * l_L * m_T * s_03 - d_T * k_12 * l_L * m_T * s_12
          + 2 * d_T * k_13 * l_L * m_T * s_13 + k_13 * l_L**2 * m_T * s_13)
    c2 = (I_L * d_T * g * m_T - I_L * k_11 * s_11 + I_T * d_L * g * m_L + I_T * g * l_L * m_T
          - I_T * k_00 * s_00 + I_T * k_01 * s_01 + I_T * k_10 * s_10 - I_T * k_11 * s_11
          + d_L**2 * d_T * g * m_L * m_T - d_L**2 * k_11 * m_L * s_11
          + d_L * d_T**2 * g * m_L * m_T + d_T**2 * g * l_L * m_T**2 - d_T**2 * k_00 * m_T * s_00
          + d_T**2 * k_01 * m_T * s_01 + d_T**2 * k_10 * m_T * s_10 - d_T**2 * k_11 * m_T * s_11
          + d_T * g * l_L**2 * m_T**2 + d_T * k_01 * l_L * m_T * s_01
          + d_T * k_10 * l_L * m_T * s_10 - 2 * d_T * k_11 * l_L * m_T * s_11
          + k_02 * k_13 * s_02 * s_13 - k_03 * k_12 * s_03 * s_12 - k_11 * l_L**2 * m_T * s_11)
    c1 = (d_L * g * k_13 * m_L * s_13 + d_T * g * k_02 * m_T * s_02 - d_T * g * k_03 * m_T * s_03
          - d_T * g * k_12 * m_T * s_12 + d_T * g * k_13 * m_T * s_13 + g * k_13 * l_L * m_T * s_13
          - k_00 * k_13 * s_00 * s_13 + k_01 * k_12 * s_01 * s_12 - k_02 * k_11 * s_02 * s_11
          + k_03 * k_10 * s_03 * s_10)
    c0 = (d_L * d_T * g**2 * m_L * m_T - d_L * g * k_11 * m_L * s_11 + d_T * g**2 * l_L * m_T**2
          - d_T * g * k_00 * m_T * s_00 + d_T * g * k_01 * m_T * s_01 + d_T * g * k_10 * m_T * s_10
          - d_T * g * k_11 * m_T * s_11 - g * k_11 * l_L * m_T * s_11 + k_00 * k_11 * s_00 * s_11
          - k_01 * k_10 * s_01 * s_10)
    return S**4 + S**3 * c3 / den + S**2 * c2 / den + S * c1 / den + c0 / den


def _check_against_oracle(expr, seed: int) -> None:
    arr = routh_array(expr, S)
    assert arr.regular and arr.degree == 4
    symbols = sorted(expr.free_symbols - {S}, key=str)
    rng = random.Random(seed)
    for _ in range(3):
        point = {x: sympy.Rational(rng.randint(1, 40), rng.randint(1, 9)) for x in symbols}
        coeffs = [Fraction(int(c.p), int(c.q)) for c in
                  (sympy.Rational(c.xreplace(point)) for c in arr.coeffs)]
        try:
            want = standard_first_column(coeffs)
        except (AssertionError, ZeroDivisionError):
            continue  # a zero pivot at this point: draw another
        got = [sympy.Rational(c.xreplace(point)) for c in arr.first_column]
        assert got == [sympy.Rational(w.numerator, w.denominator) for w in want]
        return
    pytest.fail("no regular point drawn")  # pragma: no cover


def test_many_symbol_quartic_builds_and_matches_the_standard_array():
    """SymPy's 24-symbol quartic (the Routh table that did not finish in 30 s): the array is
    built fraction-free, and its first column is the standard array's at a rational point."""
    expr = sympy_issue_28010_polynomial()
    assert len(expr.free_symbols - {S}) == 24
    _check_against_oracle(expr, seed=28010)


def test_29_symbol_quartic_builds_and_matches_the_standard_array():
    """The same quartic with five further symbols (29 besides s)."""
    e1, e2, e3, e4, e5 = sympy.symbols("e1:6")
    expr = sympy_issue_28010_polynomial() + e1 * S**3 + e2 * e3 * S**2 + e4 * S + e5
    assert len(expr.free_symbols - {S}) == 29
    _check_against_oracle(expr, seed=29)


@settings(max_examples=60)
@given(st.integers(2, 7).flatmap(lambda n: st.lists(
    st.tuples(st.integers(-4, 4), st.integers(-3, 3)), min_size=n + 1, max_size=n + 1)))
def test_one_parameter_array_matches_the_oracle(pairs):
    """Coefficients u + v K: where the symbolic array is regular, its first column at a
    rational K equals the division array computed there (fraction-free restarts and the
    exact divisions are checked through the values)."""
    coeffs = [u + v * K for u, v in pairs]
    if coeffs[0] == 0:
        coeffs[0] = sympy.Integer(1)
    arr = routh_array(coeffs)
    if not arr.regular or arr.degree < 2:
        return
    for k in (sympy.Rational(7, 3), sympy.Rational(-5, 2)):
        c = [sympy.Rational(x.subs(K, k)) for x in arr.coeffs]
        if c[0] == 0:
            continue
        try:
            want = standard_first_column([Fraction(int(x.p), int(x.q)) for x in c])
        except (AssertionError, ZeroDivisionError):
            continue
        got = [sympy.Rational(x.subs(K, k)) for x in arr.first_column]
        assert got == [sympy.Rational(w.numerator, w.denominator) for w in want]


def oracle_field(coeffs: list):
    """Q(symbols of ``coeffs``, epsilon): SymPy's sparse rational-function field, whose elements
    are kept in lowest terms (so ``== 0`` and ``==`` are exact)."""
    gens = sorted(set().union(*(c.free_symbols for c in coeffs)) | {EPSILON}, key=str)
    return sympy.polys.fields.field(gens, sympy.QQ)[0]


def oracle_rows(coeffs: list, fd=None) -> tuple[list[list], list[tuple[int, str]]]:
    """The standard array by division with the epsilon and auxiliary rules, every entry an
    element of :func:`oracle_field` (exact rational functions in lowest terms, as
    ``sympy.cancel`` at every entry would give, without re-cancelling growing expressions): an
    independent oracle for the fraction-free array."""
    fd = oracle_field(coeffs) if fd is None else fd
    c = [fd.from_expr(x) for x in coeffs]
    n = len(coeffs) - 1
    width = n // 2 + 1
    rows = [c[0::2] + [fd.zero] * (width - len(c[0::2])),
            c[1::2] + [fd.zero] * (width - len(c[1::2]))]
    rules = []
    for i in range(1, n + 1):
        if i >= 2:
            r2, r1 = rows[i - 2], rows[i - 1]
            rows.append([(r1[0] * r2[j + 1] - r2[0] * r1[j + 1]) / r1[0]
                         if j + 1 < width else fd.zero for j in range(width)])
        if all(x == 0 for x in rows[i]):
            k = n - i + 1
            rows[i] = [rows[i - 1][j] * (k - 2 * j) if k - 2 * j > 0 else fd.zero
                       for j in range(width)]
            rules.append((n - i, "auxiliary"))
        if rows[i][0] == 0:
            rows[i][0] = fd.from_expr(EPSILON)
            rules.append((n - i, "epsilon"))
    return [r[: (n - i) // 2 + 1] for i, r in enumerate(rows[: n + 1])], rules


@settings(max_examples=120)
@given(st.integers(1, 8).flatmap(lambda n: st.lists(
    st.sampled_from([0, 0, 0, 1, -1, 2, 3, -2, K, K + 1]), min_size=n + 1, max_size=n + 1)))
def test_array_with_special_rules_matches_the_division_oracle(coeffs):
    """Random (often sparse) polynomials, some coefficients K: every entry of the fraction-free
    array equals the division oracle's, epsilon and auxiliary rows included (the chain restarts
    after a special row).  Equality is exact: both sides as elements of Q(K, epsilon)."""
    if coeffs[0] == 0:
        coeffs[0] = 1
    coeffs = [sympy.sympify(c) for c in coeffs]
    arr = routh_array(coeffs)
    fd = oracle_field(coeffs)
    rows, rules = oracle_rows(coeffs, fd)
    assert [(e["power"], e["rule"]) for e in arr.events] == rules
    for got, want in zip(arr.rows, rows, strict=True):
        assert len(got) == len(want)
        for x, y in zip(got, want, strict=True):
            assert fd.from_expr(sympy.sympify(x)) == y, (coeffs, arr.rows, rows)


def test_special_rules_keep_the_standard_entries():
    """Epsilon and auxiliary rows restart the fraction-free chain; the entries are the standard
    ones (values from the textbook)."""
    arr = routh_array([1, 2, 2, 4, 11, 10])
    assert arr.row(3)[0] == EPSILON
    assert sympy.cancel(arr.row(2)[0] - (4 * EPSILON - 12) / EPSILON) == 0
    assert sympy.cancel(arr.row(1)[0] - (6 - 10 * EPSILON**2 / (4 * EPSILON - 12))) == 0
    assert arr.row(0) == [10]
    arr = routh_array([1, 2, 8, 12, 20, 16, 16])  # SymPy's zero-row example
    assert arr.row(4) == [2, 12, 16]
    assert arr.auxiliary_polynomials == [2 * S**4 + 12 * S**2 + 16]
    assert arr.row(3) == [8, 24] and arr.row(2) == [6, 16]
    assert arr.row(1) == [sympy.Rational(8, 3)] and arr.row(0) == [16]
    assert arr.lowest_terms


@settings(max_examples=80)
@given(st.lists(st.integers(-5, 5), min_size=1, max_size=6),
       st.lists(st.integers(-5, 5), min_size=1, max_size=6), st.booleans())
def test_exact_quotient(qc, bc, exact):
    """The heap division returns the quotient of a multiple, and refuses exactly when SymPy's
    division (one divisor: remainder zero iff ``b`` divides ``a``) leaves a remainder."""
    R, x, y = sympy.ring("x, y", sympy.ZZ)
    q = sum((c * x ** (i % 3) * y ** (i // 3) for i, c in enumerate(qc)), R.zero)
    b = sum((c * x ** (i % 2) * y ** (i // 2) for i, c in enumerate(bc)), R.zero)
    if not b:
        return
    a = q * b + (0 if exact else 2 * x**7 * y**5 + 1)
    if exact:
        assert _exact_quotient(a, b) == q
    quotient, remainder = a.div(b)
    if remainder:
        with pytest.raises(_NotExact):
            _exact_quotient(a, b)
    else:
        assert _exact_quotient(a, b) == quotient


_NAMES = sympy.symbols("I_L x10 x2 k_00 s_13 g", nonnegative=True) + sympy.symbols("b c_1")


@settings(max_examples=150)
@given(st.lists(st.tuples(st.sampled_from([1, -1, 2, -2, 3, -7, 10**30]),
                          st.lists(st.sampled_from([0, 0, 0, 1, 2, 5]), min_size=len(_NAMES),
                                   max_size=len(_NAMES))), max_size=12))
def test_ring_expr_is_as_expr(terms):
    """The fast canonical conversion builds exactly SymPy's expression (same args, same
    printing) for sums of monomials in symbols with and without assumptions."""
    R, *xs = sympy.ring(_NAMES, sympy.ZZ)
    p = R.zero
    for c, exps in terms:
        m = R(c)
        for x, e in zip(xs, exps, strict=True):
            m *= x**e
        p += m
    want, got = p.as_expr(), _ring_expr(p)
    assert got == want and got.args == want.args and str(got) == str(want)


# ---------------------------------------------------------------------------------------------
# item 6: decidable signs


def test_huge_coefficients_give_exact_intervals():
    """s^3 + K s^2 + 1e40 s + K^2 + 1: Hurwitz iff K > 0 and K^2 - 1e40 K + 1 < 0; the two ends
    are quadratic surds 1e-40 apart from 0 and 1e40 (the comparison that used to be
    undecidable)."""
    p = S**3 + K * S**2 + sympy.Integer(10) ** 40 * S + K**2 + 1
    ((lo, hi),) = hurwitz_intervals(p, K)
    quad = K**2 - sympy.Integer(10) ** 40 * K + 1
    assert sympy.expand(quad.subs(K, lo)) == 0 and sympy.expand(quad.subs(K, hi)) == 0
    assert _numeric_sign(hi - lo) == 1
    assert float(lo) == pytest.approx(1e-40, rel=1e-12) and float(hi) == pytest.approx(1e40)


def test_cli_huge_coefficients_exit_0_strict_json(capsys):
    status = cli.main(["routh", "s^3 + K*s^2 + 1e40*s + K^2+1", "--param", "K", "--json"])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    j = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert j["stable_intervals"] == [[pytest.approx(1e-40, rel=1e-12), pytest.approx(1e40)]]
    assert j["root_counts"] is None  # depends on K


def test_numeric_sign_is_exact_or_refuses():
    nested_zero = sympy.sqrt(3 + 2 * sympy.sqrt(2)) - 1 - sympy.sqrt(2)  # = 0, not structurally
    assert _numeric_sign(nested_zero) == 0
    assert _numeric_sign(sympy.pi - sympy.Rational(355, 113)) == -1
    tiny = sympy.sqrt(2) - sympy.Rational(14142135623730950488016887242097, 10**31)
    assert _numeric_sign(tiny) == -1
    undecidable = sympy.log(2) + sympy.log(3) - sympy.log(6)  # zero, transcendental
    with pytest.raises(InputError, match="cannot decide") as info:
        _numeric_sign(undecidable)
    assert "\n" not in str(info.value)
    with pytest.raises(InputError, match="cannot decide"):
        routh_array([1, undecidable, 1])  # the s^1 pivot: zero or not?


def test_cli_reports_root_counts_for_a_numeric_polynomial(capsys):
    status = cli.main(["routh", "s^5 + 3*s^3 + 3*s^2 + 2*s + 3", "--param", "K", "--json"])
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    j = json.loads(out)
    rc = j["root_counts"]
    assert (rc["rhp"], rc["lhp"], rc["imaginary_axis"]) == (2, 1, 2)
    assert rc["common_factor"] == "s**2 + 1" and rc["array_sign_changes"] == 4
    assert rc["rules"][1] == {"rule": "epsilon", "row": "s^2", "table": "reduced"}
    assert j["events"] == [{"rule": "epsilon", "power": 4}]  # p's own array, unchanged
    status = cli.main(["routh", "s^5 + 3*s^3 + 3*s^2 + 2*s + 3", "--param", "K"])
    out, _ = capsys.readouterr()
    assert "Roots: 2 in the right half plane, 1 in the left, 2 on the imaginary axis" in out
