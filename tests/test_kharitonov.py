"""Kharitonov polynomials, verdicts, reduced test sets, the 16 combined CIPS polynomials and the
parameter-box check (derive/kharitonov.py, numeric/kharitonov.py).

Tolerances are stated where used.  Root-based comparisons skip families whose Kharitonov
polynomials have a root within ``ROOT_TOL`` (relative to the root scale) of the imaginary axis:
there a floating-point root finder cannot decide, the exact Routh test can.
"""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest
import sympy
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from derive import cips_kharitonov as dck
from derive import kharitonov as dk
from derive.errors import InputError
from numeric import cips_kharitonov as nck
from numeric import kharitonov as nk

ROOT_TOL = 1e-7  # |Re| below ROOT_TOL * max(1, max|root|) is "on the axis" for numpy.roots
P = np.polynomial.polynomial


def max_re(c):
    return float(np.max(np.roots(np.asarray(c, float)[::-1]).real))


def root_margin(c):
    r = np.roots(np.asarray(c, float)[::-1])
    return float(np.min(np.abs(r.real)) / max(1.0, float(np.max(np.abs(r)))))


# ------------------------------------------------------------------------------------------
# patterns, symbolic/numeric twins


def test_patterns_are_the_thesis_ones():
    # (6.9)-(6.12): g1 = l l u u l ..., g2 = l u u l l ..., g3 = u l l u u ..., g4 = u u l l u ...
    assert dk.kharitonov_pattern("K1", 5) == list("lluull")
    assert dk.kharitonov_pattern("K2", 5) == list("luullu")
    assert dk.kharitonov_pattern("K3", 5) == list("ulluul")
    assert dk.kharitonov_pattern("K4", 5) == list("uulluu")
    with pytest.raises(ValueError):
        dk.kharitonov_pattern("K5", 3)


def test_symbolic_and_numeric_polynomials_agree():
    lo, up = dk.symbolic_family(6)
    sym = dk.kharitonov_polynomials(lo, up)
    rng = np.random.default_rng(3)
    low = rng.uniform(1, 2, 7)
    high = low + rng.uniform(0, 1, 7)
    num = nk.kharitonov_polynomials(low, high)
    subs = {**dict(zip(lo, low, strict=True)), **dict(zip(up, high, strict=True))}
    for name in dk.KHARITONOV_NAMES:
        got = [float(c) for c in sym[name].as_expr().subs(subs).as_poly(sympy.Symbol("s"))
               .all_coeffs()[::-1]]
        np.testing.assert_allclose(got, num[name], rtol=1e-14)


def test_cart_loop_is_5_80_and_angle_loop_is_5_83():
    cart, angle, S = dck.cips_loop_polynomials()
    s, x1, y1, x2, y2, x3, y3 = (S[k] for k in ("s", "x1", "y1", "x2", "y2", "x3", "y3"))
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = (S[k] for k in ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2"))
    printed_5_80 = {
        "K1": x1 * Ki1 + x1 * Kp1 * s + y1 * Kd1 * s**2 + s**3,
        "K2": x1 * Ki1 + y1 * Kp1 * s + y1 * Kd1 * s**2 + s**3,
        "K3": y1 * Ki1 + x1 * Kp1 * s + x1 * Kd1 * s**2 + s**3,
        "K4": y1 * Ki1 + y1 * Kp1 * s + x1 * Kd1 * s**2 + s**3,
    }
    printed_5_83 = {
        "K1": x2 * Ki2 + (x2 * Kp2 - y3) * s + y2 * Kd2 * s**2 + s**3,
        "K2": x2 * Ki2 + (y2 * Kp2 - x3) * s + y2 * Kd2 * s**2 + s**3,
        "K3": y2 * Ki2 + (x2 * Kp2 - y3) * s + x2 * Kd2 * s**2 + s**3,
        "K4": y2 * Ki2 + (y2 * Kp2 - x3) * s + x2 * Kd2 * s**2 + s**3,
    }
    for k in dk.KHARITONOV_NAMES:
        assert sympy.expand(cart[k].as_expr() - printed_5_80[k]) == 0
        assert sympy.expand(angle[k].as_expr() - printed_5_83[k]) == 0


def test_combination_reproduces_printed_5_116():
    P16 = dck.cips_combined_polynomials()
    _, _, S = dck.cips_loop_polynomials()
    s, x1, y1, x2, y2, x3 = (S[k] for k in ("s", "x1", "y1", "x2", "y2", "x3"))
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = (S[k] for k in ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2"))
    printed = (
        s**5 + (Kd1 * y1 + Kd2 * y2) * s**4
        + (Kp1 * x1 + (Kd1 * Kd2 * y1 + Kp2) * y2 - x3) * s**3
        + ((Kd2 * Kp1 * y2 - Ki1) * x1 + Kd1 * Kp2 * y1 * y2 - Kd1 * x3 * y1 + x2 * Ki2) * s**2
        + (((-Kd2 * Ki1 + Kp1 * Kp2) * y2 - Kp1 * x3) * x1 + Ki2 * x2 * y1 * Kd1) * s
        + x1 * (-Ki1 * Kp2 * y2 + Ki2 * Kp1 * x2 + x3 * Ki1)
    )
    assert dck.equation_number(1, 2) == "(5.116)"
    assert sympy.expand(P16[(1, 2)].as_expr() - printed) == 0
    # the printed (5.115) is a copy of (5.118) (x^1 with theta^4), not x^1 with theta^1
    # (Table 5.6's row (5.115) is x^1 with theta^1: see the Table 5.6 test)
    printed_5_115 = (
        s**5 + (Kd1 * y1 + x2 * Kd2) * s**4
        + (Kd1 * Kd2 * x2 * y1 + Kp1 * x1 + y2 * Kp2 - x3) * s**3
        + ((Kd2 * Kp1 * x2 - Ki1) * x1 + (Kd1 * Kp2 * y1 + Ki2) * y2 - Kd1 * x3 * y1) * s**2
        + ((-Kd2 * Ki1 * x2 + Kp1 * Kp2 * y2 - Kp1 * x3) * x1 + Kd1 * Ki2 * y1 * y2) * s
        + x1 * ((-Ki1 * Kp2 + Ki2 * Kp1) * y2 + x3 * Ki1)
    )
    assert sympy.expand(P16[(1, 4)].as_expr() - printed_5_115) == 0
    assert sympy.expand(P16[(1, 1)].as_expr() - printed_5_115) != 0


def test_degree3_test_set_is_theorem_6_1():
    d = dk.degree3_test_set()
    assert d["name"] == "K3" and d["pattern"] == ["u", "l", "l", "u"]
    assert dk.THESIS_NAMES["K3"].startswith("g3") and "+-" in dk.THESIS_NAMES["K3"]
    assert dk.reduced_test_set(3) == ("K3",)


def test_degree4_test_set_is_derived():
    d = dk.degree4_test_set()
    assert d["concave"] and d["names"] == ["K3", "K4"]
    assert tuple(d["names"]) == dk.reduced_test_set(4)


# ------------------------------------------------------------------------------------------
# Hurwitz test


@pytest.mark.parametrize("coeffs, expected", [
    ([1, 1], True),
    ([1, -1], False),
    ([-1, -1], True),                        # -(1 + s)
    ([2, 3, 1], True),                       # (s + 1)(s + 2)
    ([1, 0, 1], False),                      # s^2 + 1: roots on the axis
    ([0, 1, 1], False),                      # root at 0
    ([1, 1, 1, 1], False),                   # (s + 1)(s^2 + 1): exactly on the boundary
    ([1.0000001, 1, 1, 1], False),           # a1 a2 < a0 a3: RHP pair
    ([0.9999999, 1, 1, 1], True),
    ([24, 50, 35, 10, 1], True),             # (s+1)(s+2)(s+3)(s+4)
    ([1, 2, 3, 4, 5], False),
])
def test_is_hurwitz_known_cases(coeffs, expected):
    assert nk.is_hurwitz(coeffs) is expected


@settings(max_examples=200)
@given(st.lists(st.floats(-10, 10), min_size=2, max_size=9))
def test_is_hurwitz_matches_roots(c):
    c = [x for x in c]
    assume(abs(c[-1]) > 1e-3)
    r = np.roots(np.array(c, float)[::-1])
    margin = float(np.min(np.abs(r.real))) / max(1.0, float(np.max(np.abs(r))))
    assume(margin > ROOT_TOL)
    assert nk.is_hurwitz(c) == bool(np.all(r.real < 0))


# ------------------------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("lower, upper, message", [
    ([1, 2], [1, 2, 3], "different lengths (2 and 3"),
    ([3, 1], [2, 1], "empty interval for the s^0 coefficient: lower 3 > upper 2"),
    ([1, 1, -1], [2, 2, 1], "leading (s^2) coefficient interval [-1, 1] contains 0"),
    ([1, 1, -1], [2, 2, 1], "needs a leading coefficient of fixed sign"),
    ([1, 0], [2, 0], "contains 0"),
    ([1, 0], [2, 1], "needs a leading coefficient of fixed sign"),
    ([1], [2], "at least 2 coefficients"),
    ([1, math.inf], [2, 3], "finite"),
    ([1, math.nan], [2, 3], "finite"),
    ([1, "x"], [2, 3], "lower[1] (the s^1 coefficient)"),  # the wording is numeric.validate's
    ("1,2", [2, 3], "list of numbers"),
    (list(range(1, 53)), list(range(1, 53)), "degree 51 is too high"),
])
def test_bad_intervals(lower, upper, message):
    with pytest.raises(InputError) as e:
        nk.kharitonov_polynomials(lower, upper)
    assert message in str(e.value) and "\n" not in str(e.value)


# ------------------------------------------------------------------------------------------
# verdicts: properties on random interval polynomials


@st.composite
def interval_family(draw, min_degree=1, max_degree=6):
    """A positive interval family around a random stable or unstable nominal polynomial."""
    n = draw(st.integers(min_degree, max_degree))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    roots = -rng.uniform(0.05, 3.0, n) + 0j
    for q in range(rng.integers(0, n // 2 + 1)):
        w, sig = rng.uniform(0.1, 3.0), rng.uniform(-0.3, 1.0)
        roots[2 * q], roots[2 * q + 1] = -sig + 1j * w, -sig - 1j * w
    c = np.real(np.poly(roots))[::-1] * rng.uniform(0.5, 2.0)
    width = draw(st.floats(0.0, 0.4))
    lo = c - np.abs(c) * width * rng.uniform(0, 1, n + 1)
    up = c + np.abs(c) * width * rng.uniform(0, 1, n + 1)
    if draw(st.booleans()):  # the same family with a negative leading coefficient
        lo, up = -up, -lo
    return lo, up


@settings(max_examples=150)
@given(interval_family())
def test_verdict_equals_the_four_polynomials_roots(fam):
    lo, up = fam
    polys = nk.kharitonov_polynomials(lo, up)
    assume(all(root_margin(c) > ROOT_TOL for c in polys.values()))
    by_roots = all(max_re(c) < 0 for c in polys.values())
    assert nk.robustly_stable(lo, up) == by_roots
    res = nk.kharitonov_analysis(lo, up)
    assert res.robustly_stable == by_roots and res.hurwitz == [max_re(c) < 0 for c in
                                                                polys.values()]


@settings(max_examples=100)
@given(interval_family(), st.integers(0, 2**32 - 1))
def test_no_sampled_member_is_unstable_when_the_verdict_is_stable(fam, seed):
    lo, up = fam
    verdict = nk.robustly_stable(lo, up)
    rng = np.random.default_rng(seed)
    members = lo + rng.uniform(0, 1, (50, len(lo))) * (up - lo)
    members = np.vstack([members, [lo, up]])  # the two corner members too
    for c in members:
        r = np.roots(c[::-1])
        scale = max(1.0, float(np.max(np.abs(r))))
        if np.max(r.real) > ROOT_TOL * scale:  # a member with a right-half-plane root
            assert verdict is False
        if verdict:
            assert nk.is_hurwitz(c)


@settings(max_examples=200)
@given(interval_family())
def test_reduced_test_set_agrees_with_the_full_verdict(fam):
    lo, up = fam
    full = nk.robustly_stable(lo, up)
    red = nk.reduced_verdict(lo, up)
    assert red["verdict"] == full
    n = len(lo) - 1
    positive = up[-1] > 0
    holds = bool(np.all(lo > 0)) if positive else bool(np.all(up < 0))
    assert red["sign_condition"]["holds"] is holds
    if n <= 2 or not holds:
        assert red["polynomials"] == []
    elif positive:
        assert tuple(red["polynomials"]) == dk.reduced_test_set(n)


def _near_boundary_families(n, count, rng):
    """Families whose nominal is close to instability: where test sets are discriminated."""
    for _ in range(count):
        roots = -rng.uniform(0.05, 3, n) + 0j
        for q in range(rng.integers(0, n // 2 + 1)):
            w, sig = rng.uniform(0.1, 3), rng.uniform(0.01, 0.5)
            roots[2 * q], roots[2 * q + 1] = -sig + 1j * w, -sig - 1j * w
        c = np.real(np.poly(roots))[::-1]
        rel = rng.uniform(0, 0.3, n + 1) * rng.uniform(0, 1)
        yield (c * (1 - rel * rng.uniform(0, 1, n + 1)), c * (1 + rel * rng.uniform(0, 1, n + 1)))


@pytest.mark.parametrize("n, count", [(3, 1000), (4, 1500), (5, 1500), (6, 2000)])
def test_reduced_sets_are_the_minimal_sufficient_ones(n, count):
    """On ``count`` near-boundary families per degree (seeded), the subsets of {K1..K4} that always
    give the full verdict are exactly the supersets of the Anderson-Jury-Mansour set: so the
    published set is sufficient here and no smaller set would be (the test can fail)."""
    rng = np.random.default_rng(100 + n)
    subsets = [c for r in (1, 2, 3, 4) for c in itertools.combinations(dk.KHARITONOV_NAMES, r)]
    wrong = dict.fromkeys(subsets, 0)
    unstable = 0
    for lo, up in _near_boundary_families(n, count, rng):
        polys = nk.kharitonov_polynomials(lo, up)
        hw = {k: nk.is_hurwitz(c) for k, c in polys.items()}
        full = all(hw.values())
        unstable += not full
        for sub in subsets:
            wrong[sub] += all(hw[k] for k in sub) != full
    assert unstable > 20  # the sample really probes the boundary
    sufficient = {sub for sub, w in wrong.items() if w == 0}
    expected = set(dk.reduced_test_set(n))
    assert sufficient == {sub for sub in subsets if expected <= set(sub)}


def test_negative_leading_family_is_the_negated_one():
    lo, up = np.array([1.0, 2, 3, 1]), np.array([2.0, 3, 4, 1.5])
    a = nk.kharitonov_analysis(lo, up)
    b = nk.kharitonov_analysis(-up, -lo)
    assert a.robustly_stable == b.robustly_stable
    assert b.test_set["polynomials"] == ["K2"]  # K3 of the negated family is -K2
    np.testing.assert_array_equal(b.polynomials[1], -np.array(a.polynomials[2]))


def test_degree_two_and_one_are_sign_tests():
    assert nk.reduced_verdict([1, 2, 1], [2, 3, 2])["verdict"] is True
    assert nk.reduced_verdict([-1, 2, 1], [2, 3, 2])["verdict"] is False
    assert nk.robustly_stable([-1, 2, 1], [2, 3, 2]) is False
    assert nk.reduced_verdict([-2, -1], [-1, -0.5])["verdict"] is True


def test_textbook_degree_3_family():
    """s^3 + [a2] s^2 + [a1] s + [a0]: Routh-Hurwitz for degree 3 (positive coefficients) is
    a1 a2 > a0 a3, and its minimum over the box is l1 l2 - u0 u3 (K3): with a2 in [2, 3],
    a1 in [3, 4], a0 in [1, 5] it is 2*3 - 5*1 = 1 > 0 -> robustly stable; raising the upper
    a0 to 6 gives 0 (K3 = (s + 2)(s^2 + 3), on the axis) -> not; to 7: K3 unstable."""
    ok = nk.kharitonov_analysis([1, 3, 2, 1], [5, 4, 3, 1])
    assert ok.robustly_stable and ok.test_set["polynomials"] == ["K3"]
    edge = nk.kharitonov_analysis([1, 3, 2, 1], [6, 4, 3, 1])
    assert not edge.robustly_stable and edge.hurwitz == [True, True, False, True]
    k3 = np.array(edge.roots[2])
    assert np.max(np.abs(k3[:, 0])) == pytest.approx(2.0, rel=1e-9)  # the real root -2
    assert np.min(np.abs(k3[:, 0])) < 1e-9 and np.max(np.abs(k3[:, 1])) == pytest.approx(
        math.sqrt(3), rel=1e-9)
    bad = nk.kharitonov_analysis([1, 3, 2, 1], [7, 4, 3, 1])
    assert not bad.robustly_stable and bad.max_real_part[2] > 0


# ------------------------------------------------------------------------------------------
# the 16 combined CIPS polynomials (Table 5.6)

M, m, L, J, G = 2.4, 0.23, 0.4, 0.099, 9.81  # Table 5.1 (g = 9.81, ERRATA)
GAINS = ((6.9964, 0.2, 5.0), (50.3294, 5.0, 10.0))  # PID1, PID2 of Section 5.5.1.3


def cips_bounds(d, dJ):
    """(5.79), (5.82) times the actuator gain 15 (b1, b2 only) for relative perturbation d of
    M, m, L and dJ of J."""
    dM, dm, dL, dj = M * d, m * d, L * d, J * dJ
    x1 = 15 / ((M + dM) + (m + dm))
    y1 = 15 / ((M - dM) + (m - dm))
    x2 = 15 * (m - dm) * (L - dL) / (((J + dj) + (m + dm) * (L + dL) ** 2) * ((M + dM) + (m + dm)))
    y2 = 15 * (m + dm) * (L + dL) / (((J - dj) + (m - dm) * (L - dL) ** 2) * ((M - dM) + (m - dm)))
    x3 = (m - dm) * G * (L - dL) / ((J + dj) + (m + dm) * (L + dL) ** 2)
    y3 = (m + dm) * G * (L + dL) / ((J - dj) + (m - dm) * (L - dL) ** 2)
    return x1, y1, x2, y2, x3, y3


def cips_plants(d, dJ):
    x1, y1, x2, y2, x3, y3 = cips_bounds(d, dJ)
    return (nk.IntervalPlant((x1,), (y1,), (0, 0, 1), (0, 0, 1)),
            nk.IntervalPlant((x2,), (y2,), (-y3, 0, 1), (-x3, 0, 1)))


def test_bounds_5_112():
    # printed (5.112) with +-20 % and delta_J = 20 % (ERRATA); printed to 4-5 decimals
    got = cips_bounds(0.2, 0.2)
    printed = (4.7529, 7.1293, 1.5343, 9.6335, 3.1669, 13.2559)
    np.testing.assert_allclose(got, printed, atol=6e-5)


# Table 5.6, s^4 .. s^0 as printed (constant last); the s^1 entry of (5.123) is printed
# "4367 x 10^4", a typo for 4367.  Every entry is the computed value rounded to its printed
# digits except the s^3 entry of (5.125): 784.479... is printed 784.4 (truncated, not rounded).
TRUNCATED = {((3, 3), 1)}  # (pair, index in the s^4..s^0 list)
TABLE_5_6 = {
    (1, 1): ["92.54", "2078", "5823", "4451", "325.9"],
    (1, 2): ["92.54", "2266", "1.178e4", "1.127e4", "131.1"],
    (1, 3): ["56.16", "925.5", "4521", "5065", "985.8"],
    (1, 4): ["56.16", "1113", "1.047e4", "1.188e4", "790.9"],
    (2, 1): ["92.54", "2086", "6314", "5368", "424.6"],
    (2, 2): ["92.54", "2274", "1.227e4", "1.37e4", "229.7"],
    (2, 3): ["56.16", "933.5", "4719", "5982", "1231"],
    (2, 4): ["56.16", "1121", "1.067e4", "1.431e4", "1036"],
    (3, 1): ["86.78", "1728", "5167", "4367", "299.7"],
    (3, 2): ["86.78", "1916", "1.004e4", "1.118e4", "61.58"],
    (3, 3): ["50.4", "784.4", "3866", "4884", "959.6"],
    (3, 4): ["50.4", "972.4", "8737", "1.17e4", "721.4"],
    (4, 1): ["86.78", "1736", "5658", "5283", "398.4"],
    (4, 2): ["86.78", "1924", "1.053e4", "1.361e4", "160.2"],
    (4, 3): ["50.4", "792.5", "4063", "5801", "1205"],
    (4, 4): ["50.4", "980.4", "8934", "1.413e4", "966.7"],
}


def half_last_digit(text):
    """Half a unit in the last printed digit of ``text`` (e.g. '1.178e4' -> 5)."""
    mant, _, exp = text.partition("e")
    decimals = len(mant.partition(".")[2])
    return 0.5 * 10.0 ** (int(exp or 0) - decimals)


def test_thesis_form_reproduces_table_5_6_with_10_percent():
    p1, p2 = cips_plants(0.1, 0.1)
    combos = nck.combined_polynomials(p1, p2, GAINS, form="thesis")
    assert len(combos) == 16
    for c in combos:
        printed = TABLE_5_6[(c.i, c.j)]
        assert c.equation == dck.equation_number(c.i, c.j)
        assert len(c.coefficients) == 6 and c.coefficients[-1] == 1.0
        for k, (got, text) in enumerate(zip(c.coefficients[::-1][1:], printed, strict=True)):
            # the printed number is the computed one rounded: within half its last digit
            # (plus 1e-9 relative for the float arithmetic); a truncated one within a digit
            units = 2.0 if ((c.i, c.j), k) in TRUNCATED else 1.0
            assert abs(got - float(text)) <= units * half_last_digit(text) + 1e-9 * abs(got), (
                c.equation, got, text)
        assert c.hurwitz  # "Stable" for all sixteen (Table 5.6)


def test_thesis_form_roots_of_5_115():
    p1, p2 = cips_plants(0.1, 0.1)
    c = nck.combined_polynomials(p1, p2, GAINS)[0]
    printed = [-58.9260, -30.4950, -1.8081, -1.2278, -0.0817]  # Table 5.6, 4 decimals
    np.testing.assert_allclose(np.sort(c.roots.real), sorted(printed), atol=5e-5 + 1e-9)
    assert np.all(c.roots.imag == 0)


def test_numeric_combinations_match_the_symbolic_ones():
    P16 = dck.cips_combined_polynomials()
    _, _, S = dck.cips_loop_polynomials()
    vals = dict(zip(("x1", "y1", "x2", "y2", "x3", "y3"), cips_bounds(0.2, 0.2), strict=True))
    vals.update(Kp1=GAINS[0][0], Ki1=GAINS[0][1], Kd1=GAINS[0][2],
                Kp2=GAINS[1][0], Ki2=GAINS[1][1], Kd2=GAINS[1][2])
    subs = {S[k]: v for k, v in vals.items()}
    combos = nck.combined_polynomials(*cips_plants(0.2, 0.2), GAINS)
    for c in combos:
        sym = [float(v) for v in P16[(c.i, c.j)].as_expr().subs(subs)
               .as_poly(S["s"]).all_coeffs()[::-1]]
        np.testing.assert_allclose(c.coefficients, sym, rtol=1e-12)


def test_true_form_is_the_coupled_loop():
    x1, y1, x2, y2, x3, y3 = cips_bounds(0.2, 0.2)
    combos = nck.combined_polynomials(*cips_plants(0.2, 0.2), GAINS, form="true")
    assert len(combos) == 8  # 2 cart plants x 4 angle plants
    s = sympy.Symbol("s")
    for c in combos:
        b1 = x1 if "lower" in c.i else y1
        b2 = x2 if "lower" in c.j else y2
        a3 = y3 if "K1" in c.j else x3  # den lower K1 pattern at s^0: -y3
        assert re.search(r"den (K1|K3)", c.j)
        sym = dck.true_combination([b1], [0, 0, 1], [b2], [-a3, 0, 1], GAINS[0], GAINS[1], s)
        np.testing.assert_allclose(c.coefficients, [float(v) for v in sym.all_coeffs()[::-1]],
                                   rtol=1e-12)
        # s^4 coefficient b2 Kd2 - b1 Kd1: the x-loop enters with the opposite sign
        assert c.coefficients[4] == pytest.approx(b2 * 10 - b1 * 5, rel=1e-12)
    # the true loop is NOT stable at the small-b2 corners although Table 5.6 says "Stable"
    assert any(not c.hurwitz for c in combos) and any(c.hurwitz for c in combos)


def test_true_combination_by_hand():
    # P1 = 1/s^2, P2 = 1/(s^2 - 1), C1 = 1/s (Ki1 = 1, so c1 = 1), C2 = 2 (Kp2, c2 = 2 s):
    # s * s^2 (s^2 - 1) - 1 * 1 * (s^2 - 1) + 1 * 2s * s^2 = s^5 + s^3 - s^2 + 1
    p = dck.true_combination([1], [0, 0, 1], [1], [-1, 0, 1], (0, 1, 0), (2, 0, 0))
    assert p.all_coeffs() == [1, 0, 1, -1, 0, 1]


def test_combined_input_errors():
    p1, p2 = cips_plants(0.1, 0.1)
    with pytest.raises(InputError, match="form must be"):
        nck.combined_polynomials(p1, p2, GAINS, form="other")
    with pytest.raises(InputError, match="gains"):
        nck.combined_polynomials(p1, p2, (1, 2, 3))
    with pytest.raises(InputError, match="empty interval"):
        nck.combined_polynomials(([2], [1], [0, 0, 1], [0, 0, 1]), p2, GAINS)
    with pytest.raises(InputError, match="improper"):
        nck.combined_polynomials(([1, 1, 1, 1], [1, 1, 1, 1], [0, 1], [0, 1]), p2, GAINS)
    # a mapping of gains works the same
    g = dict(Kp1=6.9964, Ki1=0.2, Kd1=5, Kp2=50.3294, Ki2=5, Kd2=10)
    a = nck.combined_polynomials(p1, p2, g)
    b = nck.combined_polynomials(p1, p2, GAINS)
    assert all(np.array_equal(u.coefficients, v.coefficients) for u, v in zip(a, b, strict=True))


def test_loop_intervals_numeric_matches_symbolic():
    # negative gains swap the bounds
    lo, up = nk.loop_intervals(([1, 2], [2, 3], [1, 1, 1], [2, 2, 1]), -1.0, 2.0, 0.5)
    slo, sup = dk.interval_loop_polynomial([1, 2], [2, 3], [1, 1, 1], [2, 2, 1], -1, 2, 0.5)
    np.testing.assert_allclose(lo, [float(v) for v in slo], rtol=1e-15)
    np.testing.assert_allclose(up, [float(v) for v in sup], rtol=1e-15)
    assert np.all(lo <= up)


# ------------------------------------------------------------------------------------------
# box check and edge theorem


def cubic(a, b):
    return [1.0, b, a, 1.0]  # s^3 + a s^2 + b s + 1: Hurwitz iff a, b > 0 and a b > 1


def test_box_check_finds_the_unstable_corner_and_records_the_seed():
    r = nk.box_check(cubic, {"a": (0.5, 2.5), "b": (0.5, 2.5)}, n_dense=256, seed=7)
    assert r.n_vertices == 4 and r.n_dense == 256 and r.seed == 7 and r.method == "sobol"
    assert not r.stable and r.n_unstable_vertices == 1 and r.n_unstable_dense > 0
    assert r.worst_point == {"a": 0.5, "b": 0.5} and r.worst_is_vertex
    assert all(p["point"]["a"] * p["point"]["b"] <= 1 + 1e-12 for p in r.unstable_points)
    again = nk.box_check(cubic, {"a": (0.5, 2.5), "b": (0.5, 2.5)}, n_dense=256, seed=7)
    assert again.to_json() == r.to_json()


def test_box_check_halton_and_vectorized_agree():
    box = {"a": (1.2, 2.0), "b": (1.0, 2.0)}
    r1 = nk.box_check(cubic, box, n_dense=100, method="halton", seed=1)
    r2 = nk.box_check(lambda a, b: np.stack([np.ones_like(a), b, a, np.ones_like(a)], 1),
                      box, n_dense=100, method="halton", seed=1, vectorized=True)
    r3 = nk.box_check(lambda a, b: [1.0, b, a, 1.0], box, n_dense=100, method="halton", seed=1,
                      vectorized=True)  # a list of coefficients, scalars broadcast
    assert r1.stable and r2.stable and r3.stable and r1.n_dense == 100
    assert r3.worst_max_real_part == r2.worst_max_real_part
    assert r1.worst_max_real_part == pytest.approx(r2.worst_max_real_part, rel=1e-12)
    assert r1.worst_max_real_part < 0


def test_box_is_stable_where_the_interval_overbound_is_not():
    """s^3 + q s^2 + q s + q^2/2, q in [1, 3]: a1 a2 - a0 a3 = q^2/2 > 0, stable for every q;
    its coefficient box [0.5, 4.5] x [1, 3] x [1, 3] is not (K3: 1*1 < 4.5)."""
    def f(q):
        return [q * q / 2, q, q, 1.0]
    r = nk.box_check(f, {"q": (1.0, 3.0)}, n_dense=512)
    assert r.stable
    assert not nk.robustly_stable([0.5, 1, 1, 1], [4.5, 3, 3, 1])
    e = nk.edge_check(f, {"q": (1.0, 3.0)})
    assert not e.affine and not e.stable  # not a verdict: the family is not affine


def test_interior_pocket_found_only_by_the_dense_sample():
    def f(q):
        return [1.0, (q - 0.5) ** 2 - 0.01, 1.0]  # s^2 + a1 s + 1, a1 < 0 for |q - .5| < .1
    r = nk.box_check(f, {"q": (0.0, 1.0)}, n_dense=64)
    assert r.n_unstable_vertices == 0 and r.n_unstable_dense > 0 and not r.worst_is_vertex
    assert all(abs(p["point"]["q"] - 0.5) <= 0.1 for p in r.unstable_points)
    assert nk.box_check(f, {"q": (0.0, 1.0)}, n_dense=0).stable  # vertices alone miss it


# two Hurwitz quartics whose midpoint is not (found by a seeded search)
SEG0 = np.array([33.3, 0.5, 14.3, 0.1, 1.0])
SEG1 = np.array([368.9, 15.6, 38.8, 0.8, 1.0])


def test_edge_theorem_catches_an_unstable_segment_between_stable_vertices():
    assert nk.is_hurwitz(SEG0) and nk.is_hurwitz(SEG1) and not nk.is_hurwitz((SEG0 + SEG1) / 2)

    def f(q):
        return (1 - q) * SEG0 + q * SEG1
    e = nk.edge_check(f, {"q": (0.0, 1.0)})
    assert e.affine and not e.stable and not e.unstable_vertices and len(e.unstable_edges) == 1
    r = nk.box_check(f, {"q": (0.0, 1.0)}, n_dense=256)
    assert not r.stable and r.n_unstable_vertices == 0


def test_edge_check_on_a_stable_affine_box_agrees_with_kharitonov():
    # coefficients independent and affine: the box is the interval family itself
    lo, up = np.array([1.0, 3, 2, 1]), np.array([5.0, 4, 3, 1])

    def f(a0, a1, a2):
        return [a0, a1, a2, 1.0]
    box = {"a0": (1, 5), "a1": (3, 4), "a2": (2, 3)}
    e = nk.edge_check(f, box)
    assert e.affine and e.stable and e.n_edges == 12 and e.n_vertices == 8
    assert nk.robustly_stable(lo, up)
    bad = nk.edge_check(f, {"a0": (1, 7), "a1": (3, 4), "a2": (2, 3)})
    assert bad.affine and not bad.stable and not nk.robustly_stable([1, 3, 2, 1], [7, 4, 3, 1])


@pytest.mark.parametrize("kwargs, message", [
    (dict(param_box={}), "non-empty mapping"),
    (dict(param_box={"a": (2, 1), "b": (0, 1)}), "empty range for a"),
    (dict(param_box={"a": (0, 1), "b": (0, math.inf)}), "finite"),
    (dict(param_box={"a": 1, "b": (0, 1)}), "(low, high)"),
    (dict(param_box={"a": (1, 2), "b": (1, 2)}, n_dense=-1), "n_dense"),
    (dict(param_box={"a": (1, 2), "b": (1, 2)}, method="grid"), "method"),
])
def test_box_check_errors(kwargs, message):
    with pytest.raises(InputError) as e:
        nk.box_check(cubic, **kwargs)
    assert message in str(e.value)


def cips_true_loop(M, m, L, J):
    """Coefficients (constant first) of the true two-loop polynomial ``1 - P1 C1 + P2 C2 = 0``
    with the approximated coefficients of 5.5.1 (b1 = 15/(M+m), b2 = 15 m L/((J+m L^2)(M+m)),
    a3 = m g L/(J+m L^2)) and the thesis's gains; vectorised over the parameters."""
    (Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2) = GAINS
    psi = J + m * L**2
    b1, b2, a3 = 15 / (M + m), 15 * m * L / (psi * (M + m)), m * G * L / psi
    return np.stack([a3 * b1 * Ki1, a3 * b1 * Kp1, b2 * Ki2 - b1 * Ki1 + a3 * b1 * Kd1,
                     -a3 + b2 * Kp2 - b1 * Kp1, b2 * Kd2 - b1 * Kd1, np.ones_like(M)], -1)


def test_cips_true_loop_function_is_true_combination():
    x = dict(M=2.0, m=0.25, L=0.35, J=0.1)
    c = cips_true_loop(*(np.array(v) for v in x.values()))
    psi = x["J"] + x["m"] * x["L"] ** 2
    b1 = 15 / (x["M"] + x["m"])
    b2 = 15 * x["m"] * x["L"] / (psi * (x["M"] + x["m"]))
    a3 = x["m"] * G * x["L"] / psi
    sym = dck.true_combination([b1], [0, 0, 1], [b2], [-a3, 0, 1], GAINS[0], GAINS[1])
    np.testing.assert_allclose(c, [float(v) for v in sym.all_coeffs()[::-1]], rtol=1e-12)
    poly, S = dck.cips_true_polynomial()
    subs = {S["b1"]: b1, S["b2"]: b2, S["a3"]: a3}
    subs.update({S[k]: v for k, v in zip(("Kp1", "Ki1", "Kd1"), GAINS[0], strict=True)})
    subs.update({S[k]: v for k, v in zip(("Kp2", "Ki2", "Kd2"), GAINS[1], strict=True)})
    got = [float(v) for v in poly.as_expr().subs(subs).as_poly(S["s"]).all_coeffs()[::-1]]
    np.testing.assert_allclose(c, got, rtol=1e-12)
    b1s, b2s, a3s = S["b1"], S["b2"], S["a3"]
    Kd1, Kd2 = S["Kd1"], S["Kd2"]
    assert sympy.expand(poly.coeff_monomial(S["s"] ** 4) - (b2s * Kd2 - b1s * Kd1)) == 0
    assert sympy.expand(poly.coeff_monomial(1) - a3s * b1s * S["Ki1"]) == 0


def test_cips_physical_box_loses_stability_at_20_percent():
    """The true coupled loop over the physical box (ERRATA, Chapter 5): stable at the nominal
    point and over the +-10 % box (the one Table 5.6 used), not over the +-20 % box the text
    claims, where it fails at mixed-sign corners (small m and l, large J)."""
    nominal = dict(M=M, m=m, L=L, J=J)

    def box(d):
        return {k: (v * (1 - d), v * (1 + d)) for k, v in nominal.items()}
    assert nk.is_hurwitz(cips_true_loop(*(np.array(v) for v in nominal.values())))
    ten = nk.box_check(cips_true_loop, box(0.1), n_dense=1024, vectorized=True)
    assert ten.stable and ten.worst_max_real_part < 0
    twenty = nk.box_check(cips_true_loop, box(0.2), n_dense=1024, vectorized=True)
    assert not twenty.stable and twenty.n_unstable_vertices > 0
    corners = [p["point"] for p in twenty.unstable_points if p["vertex"]]
    for c in corners:
        assert c["m"] < m and c["L"] < L and c["J"] > J  # mixed signs of the perturbations
        assert nk.is_hurwitz(cips_true_loop(*(np.array(c[k]) for k in nominal))) is False


def test_is_hurwitz_agrees_with_derive_routh():
    routh = pytest.importorskip("derive.routh")
    rng = np.random.default_rng(11)
    cases = [[1, 1, 1, 1], [1, 2, 3, 4, 5], [24, 50, 35, 10, 1], [1, 0, 1], [0, 1, 1]]
    cases += [list(rng.integers(-3, 10, rng.integers(2, 8))) for _ in range(40)]
    for c in cases:
        c = [int(v) for v in c]
        while c and c[-1] == 0:
            c.pop()
        if len(c) < 2:
            continue
        arr = routh.routh_array(c[::-1])  # highest power first there
        assert nk.is_hurwitz(c) == arr.is_hurwitz(), c


def test_box_check_decides_points_near_the_axis_exactly():
    # s^3 + s^2 + b s + 1 is Hurwitz iff b > 1; at b = 1 + 2^-40 the roots are 1e-13 from the
    # axis, below what the eigenvalue solver resolves: the exact Routh test decides
    b = 1 + 2.0**-40
    on = nk.box_check(cubic, {"a": (1.0, 1.0), "b": (1.0, 1.0)}, n_dense=0)
    off = nk.box_check(cubic, {"a": (1.0, 1.0), "b": (b, b)}, n_dense=0)
    assert not on.stable and off.stable
    assert abs(off.worst_max_real_part) < 1e-6
