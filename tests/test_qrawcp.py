"""QRAWCP: symbolic matching (derive/qrawcp.py) and the numeric design (numeric/qrawcp.py).

Thesis (3.16)-(3.21), (3.51)-(3.54), (3.62)-(3.63); conventions and verified numbers from
ERRATA.md and the brief (Q = I, R = 1 unless said).
"""

import math

import control
import numpy as np
import pytest
import scipy.optimize
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import qrawcp as dq
from derive.errors import InputError
from numeric.qrawcp import design

EX2 = ([1.362e8], [1, 1000, 8.476e4])


def sig(x, digits=4):
    """x rounded to ``digits`` significant figures."""
    return float(f"{x:.{digits - 1}e}")


# ------------------------------------------------------------------------------------------
# symbolic


def test_kd_rule_in_terms_of_P_is_corrected_3_53_3_54():
    S = dq.plant_symbols(2)
    P = dq.P_symbols(2)
    p12, p22 = P[0, 1], P[1, 1]
    f = {k: v.subs(S.r, 1) for k, v in dq.in_terms_of_P(dq.matching(2, "kd")).items()}
    L = S.b0 * S.Kd - p22  # (3.53), lam_3 = Kd - p22 with b0 = 1
    assert sympy.simplify(f["L"] - L) == 0
    assert sympy.simplify(f["Kp"] - (p12 + L * (S.a[1] + p22)) / S.b0) == 0  # (3.54) corrected
    assert sympy.simplify(f["Ki"] - L * (S.a[0] + p12) / S.b0) == 0  # ERRATA: a2 (our a0)
    assert f["Kd"] == S.Kd


def test_target_in_terms_of_P_is_3_62_and_s3_rule_is_3_63():
    S = dq.plant_symbols(4)
    P = dq.P_symbols(4)
    a0, a1, a2, a3 = S.a
    p14, p24, p34, p44 = P[0, 3], P[1, 3], P[2, 3], P[3, 3]
    lam5 = S.L  # the thesis's lambda_5 is the factor's constant: (s + lambda_5)
    T = {j: v.subs(S.r, 1) for j, v in dq.target_in_terms_of_P(4).items()}
    printed_3_62 = {  # with a4 read as a3 (ERRATA (3.62)/(3.68))
        5: 1,
        4: a3 + p44 + lam5,
        3: a2 + p34 + (a3 + p44) * lam5,
        2: a1 + p24 + (a2 + p34) * lam5,
        1: a0 + p14 + (a1 + p24) * lam5,
        0: (a0 + p14) * lam5,
    }
    for j, v in printed_3_62.items():
        assert sympy.expand(T[j] - v) == 0
    f = {k: v.subs(S.r, 1) for k, v in dq.in_terms_of_P(dq.matching(4, "s3")).items()}
    L = -p34 / (a3 + p44)
    assert sympy.simplify(f["L"] - L) == 0
    assert sympy.simplify(f["Kp"] - (a1 * L + p24 * L + p14) / S.b0) == 0
    assert sympy.simplify(f["Ki"] - (a0 + p14) * L / S.b0) == 0
    assert sympy.simplify(f["Kd"] - (a2 * L + p34 * L + p24) / S.b0) == 0


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_thesis_3_21_is_the_coefficient_rule(n):
    """(3.21) with the thesis's k (c_i = a_i + b0 k_{i+1}) equals the ``coefficient`` rule with
    delta = 0: L from the s^n coefficient, gains from s^0..s^2.  For n = 3 that is the exact
    match of every coefficient; for n > 3 the s^3..s^{n-1} coefficients are left unmatched."""
    S = dq.plant_symbols(n)
    t = dq.thesis_3_21()
    k1, k2, k3, kn = sympy.symbols("k1 k2 k3 k_n", real=True)
    a0, a1, a2 = sympy.symbols("a0 a1 a2", real=True)
    b0 = sympy.Symbol("b0", real=True)
    # the symbols of thesis_3_21 are the same objects as ours (same names and assumptions)
    assert (a0, a1, a2, b0) == (S.a[0], S.a[1], S.a[2], S.b0)
    sub = {k1: (S.c[0] - S.a[0]) / b0, k2: (S.c[1] - S.a[1]) / b0,
           k3: (S.c[2] - S.a[2]) / b0, kn: (S.c[n - 1] - S.a[n - 1]) / b0}
    m = dq.matching(n, "coefficient")
    f = {k: v.subs(S.delta, 0) for k, v in m.formulas.items()}
    assert sympy.simplify(t["lam_prime"].subs(sub) - f["L"]) == 0
    for name in ("Kp", "Ki", "Kd"):
        assert sympy.simplify(t[name].subs(sub) - f[name]) == 0, name
    res = {j: sympy.simplify(v.subs(S.delta, 0)) for j, v in m.residual.items()}
    assert res[n] == 0  # the anchor is matched exactly when delta = 0
    unmatched = {j for j, v in res.items() if v != 0}
    assert unmatched == set(range(3, n))  # empty for n = 3: (3.21) is the exact match
    # the added pole sits at -L = b0 k_n: in the right half plane whenever b0 k_n > 0
    assert sympy.simplify(-t["lam_prime"] - b0 * kn) == 0


def test_example1_as_printed_reproduces_printed_numbers():
    """The as-printed formulas evaluated on Example 1's P give the printed (slipped) numbers."""
    s2 = math.sqrt(2)
    f = dq.example1_as_printed()
    vals = {dq.plant_symbols(2).Kd: 10, sympy.Symbol("p11", real=True): s2,
            sympy.Symbol("p12", real=True): s2 - 1, dq.plant_symbols(2).a[1]: 2}
    got = {k: float(v.subs(vals)) for k, v in f.items()}
    assert sig(got["lam"], 5) == 8.5858  # printed lambda_3 = -8.5858 (magnitude)
    assert sig(got["Kp"], 6) == 21.1421
    assert sig(got["Ki"], 6) == 20.7279


def test_matching_records_matched_and_residual():
    m = dq.matching(4, "value")
    assert m.matched == (0, 1, 2) and m.anchor is None
    assert set(m.residual) == {3, 4}
    m = dq.matching(4, "s3")
    assert m.matched == (0, 1, 2, 3) and m.anchor == 3 and set(m.residual) == {4}
    m = dq.matching(4, "coefficient")
    S = dq.plant_symbols(4)
    assert m.matched == (0, 1, 2) and m.anchor == 4
    assert sympy.simplify(m.residual[4] + S.delta) == 0
    m = dq.matching(4, "s3", pi=True)
    assert m.matched == (0, 1, 2) and m.anchor == 2 and m.formulas["Kd"] == 0
    assert set(m.latex()) >= {"L", "lam", "Kp", "Ki", "Kd", "residual_s3", "residual_s4"}
    assert dq.matching(3, "s3") is dq.matching(3, "s3")  # cached


def test_matching_formulas_satisfy_matched_equations_symbolically():
    for n in range(2, 6):
        for kind in dq.RULES:
            for pi in (False, True):
                try:
                    m = dq.matching(n, kind, pi)
                except InputError:
                    continue
                S = dq.plant_symbols(n)
                subs = {S.L: m.formulas["L"], S.Kp: m.formulas["Kp"],
                        S.Ki: m.formulas["Ki"], S.Kd: m.formulas["Kd"]}
                for j in m.matched:
                    d = (m.target[j] - m.achieved[j]).subs(subs)
                    assert sympy.simplify(d) == 0, (n, kind, pi, j)


@pytest.mark.parametrize(
    "n, rule, pi, message",
    [
        (3, "kd", False, "2nd-order"),
        (2, "coefficient", False, "rule kd with a given Kd"),
        (2, "s3", False, "order >= 3"),
        (2, "bogus", False, "unknown rule"),
        (1, "value", False, "order >= 2"),
    ],
)
def test_matching_refuses(n, rule, pi, message):
    with pytest.raises(InputError, match=message):
        dq.matching(n, rule, pi)


# ------------------------------------------------------------------------------------------
# numeric: the thesis's examples


def test_example1_corrected():
    r = design([1], [1, 2, 1], kd=10)
    np.testing.assert_allclose(r.P, [[1.41421, 0.41421], [0.41421, 0.41421]], rtol=1e-5)
    assert r.lqr_gain == pytest.approx([0.41421, 0.41421], rel=1e-5)
    assert sig(r.lam, 5) == -9.5858
    assert sig(r.Kp, 6) == 23.5563
    assert sig(r.Ki, 6) == 13.5563
    assert r.Kd == 10.0
    assert r.matched == [0, 1, 2] and r.residual == {}
    assert r.stable
    # the added pole is a closed-loop pole (all coefficients matched)
    assert min(abs(complex(*p) - r.lam) for p in r.closed_loop_poles) < 1e-9


@pytest.mark.parametrize(
    "M, lam, Kp, Ki, Kd, Kp_printed",
    [
        (2, -187.0054, 0.0013730, 0.1164, 1.3730e-6, 0.0014),
        (4, -374.0108, 0.0027460, 0.2328, 2.7460e-6, 0.0027),
        (6, -561.0163, 0.0041191, 0.3491, 4.1191e-6, 0.0041),
    ],
)
def test_example2_dominant_rule(M, lam, Kp, Ki, Kd, Kp_printed):
    r = design(*EX2, lam_rule=f"dominant:{M}")
    assert sorted(p[0] for p in r.lqr_poles) == pytest.approx([-906.4978, -93.5027], rel=1e-6)
    assert r.lam == pytest.approx(M * -93.50271004, rel=1e-8)
    assert sig(r.lam, 4) == sig(lam, 4)
    assert sig(r.Kp, 4) == sig(Kp, 4) and sig(r.Kp, 2) == Kp_printed
    assert sig(r.Ki, 4) == sig(Ki, 4)
    assert sig(r.Kd, 4) == sig(Kd, 4)
    assert r.matched == [0, 1, 2] and r.residual == {} and r.stable


def test_example3_s3_rule_forces_rhp_pole():
    r = design([1], [1, 4, 6, 4, 1], lam_rule="s3")
    assert sig(r.lam, 5) == 0.19529  # L = -0.19529: the added pole is at +0.19529
    assert r.matched == [0, 1, 2, 3]
    assert list(r.residual) == ["s^4"] and sig(r.residual["s^4"], 5) == 0.12773
    assert r.Kp < 0 and r.Ki < 0 and r.Kd < 0
    assert r.stable is False
    assert max(p[0] for p in r.closed_loop_poles) > 0


def test_coefficient_rule_delta_and_pi():
    base = design([1], [1, 4, 6, 4, 1], lam_rule="coefficient")
    assert base.matched == [0, 1, 2, 4] and set(base.residual) == {"s^3"}
    assert base.lam > 0  # (3.21): exact s^n match puts the added pole in the RHP
    shifted = design([1], [1, 4, 6, 4, 1], lam_rule="coefficient", delta=-2.0)
    assert shifted.lam == pytest.approx(base.lam - 2.0, rel=1e-12)
    assert shifted.matched == [0, 1, 2]
    assert shifted.residual["s^4"] == pytest.approx(2.0, rel=1e-12)  # target - achieved
    pi = design([1], [1, 4, 6, 4, 1], lam_rule="s3", pi=True)
    assert pi.Kd == 0.0 and pi.matched == [0, 1, 2] and set(pi.residual) == {"s^3", "s^4"}
    assert pi.rule == "s3+pi" and shifted.rule == "coefficient+delta:-2"


def test_order_never_used_by_thesis():
    for den in ([1, 5, 10, 10, 5, 1], np.poly(-np.arange(1.0, 8.0))):
        r = design([3.0], den, lam_rule="value:-4")
        roots = sorted(np.roots(r.achieved_poly), key=lambda z: (z.real, z.imag))
        np.testing.assert_allclose(roots, [complex(*p) for p in r.closed_loop_poles], rtol=1e-12)
        assert r.lam == -4.0 and len(r.lqr_gain) == len(den) - 1


# ------------------------------------------------------------------------------------------
# numeric: properties


@st.composite
def plants(draw):
    n = draw(st.integers(2, 6))
    roots = []
    while len(roots) < n:
        re = -draw(st.floats(0.1, 10.0))
        if n - len(roots) >= 2 and draw(st.booleans()):
            im = draw(st.floats(0.1, 10.0))
            roots += [complex(re, im), complex(re, -im)]
        else:
            roots.append(complex(re, 0.0))
    den = np.real(np.poly(roots))
    b0 = draw(st.floats(0.1, 100.0))
    q = draw(st.lists(st.floats(0.01, 100.0), min_size=n, max_size=n))
    r = draw(st.floats(0.01, 100.0))
    return n, b0, den, q, r


def _direct_gains(res, n, den_m, b0, L):
    """Gains from numpy.linalg.solve of the matched s^0, s^1, s^2 equations."""
    a = den_m[::-1][:n]
    c = a + np.asarray(res.lqr_gain)
    T = np.polymul([1.0, L], np.concatenate([[1.0], c[::-1]]))[::-1]  # low first
    Mat = np.diag([b0, b0, b0])  # unknowns [Ki, Kp, Kd]
    rhs = np.array([T[0], T[1] - a[0], T[2] - a[1]])
    Ki, Kp, Kd = np.linalg.solve(Mat, rhs)
    scale = np.array([abs(T[0]), abs(T[1]) + abs(a[0]), abs(T[2]) + abs(a[1])]) / b0
    return (Kp, Ki, Kd), (scale[1], scale[0], scale[2])


def _coefficient_scale(res, n, L):
    """Per-coefficient scale |c_{j-1}| + |L c_j| + |a_{j-1}| (+ b0|gain| terms), low first."""
    a = np.asarray(res.den)[::-1][:n]
    c = np.concatenate([a + np.asarray(res.lqr_gain), [1.0]])
    T = np.asarray(res.target_poly)[::-1]
    A = np.asarray(res.achieved_poly)[::-1]
    out = []
    for j in range(n + 2):
        s = abs(T[j]) + abs(A[j])
        s += (abs(c[j - 1]) if j >= 1 else 0.0) + (abs(L * c[j]) if j <= n else 0.0)
        s += abs(a[j - 1]) if 1 <= j <= n else 0.0
        out.append(s)
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(p=plants(), X=st.floats(-50.0, -0.1))
def test_value_rule_properties(p, X):
    n, b0, den, q, r = p
    res = design([b0], den, q=q, r=r, lam_rule=f"value:{X!r}")
    L = -res.lam
    assert res.lam == X
    den_m = np.asarray(res.den)
    # matched coefficients are equal (relative 1e-8 of each coefficient's scale)
    T = np.asarray(res.target_poly)[::-1]
    A = np.asarray(res.achieved_poly)[::-1]
    scale = _coefficient_scale(res, n, L)
    for j in res.matched:
        assert abs(T[j] - A[j]) <= 1e-8 * scale[j], j
    # residual reported on exactly the other coefficients and equal to target - achieved
    assert set(res.residual) == {f"s^{j}" for j in range(n + 1) if j not in res.matched}
    for j in range(n + 1):
        if j not in res.matched:
            assert res.residual[f"s^{j}"] == pytest.approx(T[j] - A[j], rel=1e-12, abs=0)
    # generated code == direct numeric solve of the matched equations (1e-10 relative)
    gains, sc = _direct_gains(res, n, den_m, b0, L)
    for got, ref, s in zip((res.Kp, res.Ki, res.Kd), gains, sc, strict=True):
        assert abs(got - ref) <= 1e-10 * max(s, abs(ref)), (got, ref)
    # closed-loop poles: numpy.roots of the achieved polynomial and python-control feedback
    ours = np.array([complex(*z) for z in res.closed_loop_poles])
    roots = np.roots(res.achieved_poly)
    C = control.tf([res.Kd, res.Kp, res.Ki], [1.0, 0.0])
    G = control.tf([b0], list(den))
    fb = control.feedback(C * G, 1).poles()
    pscale = max(1.0, float(np.max(np.abs(roots))))
    for other in (roots, fb):
        assert len(other) == len(ours)
        cost = np.abs(ours[:, None] - other[None, :])
        i, j = scipy.optimize.linear_sum_assignment(cost)
        assert np.max(cost[i, j]) <= 1e-6 * pscale
    assert res.stable == bool(np.all(roots.real < 0))


@settings(max_examples=30, deadline=None)
@given(p=plants(), data=st.data())
def test_anchor_rules_properties(p, data):
    n, b0, den, q, r = p
    rule = data.draw(st.sampled_from(["coefficient", "s3"] if n >= 3 else ["kd"]))
    pi = data.draw(st.booleans())
    kd = data.draw(st.floats(0.01, 10.0)) if rule == "kd" and not pi else None
    res = design([b0], den, q=q, r=r, lam_rule=rule, kd=kd, pi=pi)
    T = np.asarray(res.target_poly)[::-1]
    A = np.asarray(res.achieved_poly)[::-1]
    scale = _coefficient_scale(res, n, -res.lam)
    for j in res.matched:
        assert abs(T[j] - A[j]) <= 1e-8 * scale[j], (rule, pi, j)
    if rule == "coefficient" and not pi:
        # lam = -L = k_n = p_nn / r > 0: the exact s^n match always adds an RHP pole
        assert res.lam == pytest.approx(res.P[n - 1][n - 1] / r, rel=1e-9)
        assert res.lam > 0 and not res.stable
    if pi:
        assert res.Kd == 0.0


# ------------------------------------------------------------------------------------------
# validation


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(num=[1], den=[1, 4, 6, 4, 1], q=[1, 1, 1], lam_rule="s3"),
         "q has 3 entries but the plant has order 4"),
        (dict(num=[1], den=[1, 2, 1], q=[-1, 1], kd=1), "positive semi-definite"),
        (dict(num=[1], den=[1, 2, 1], r=0.0, kd=1), "R must be positive"),
        (dict(num=[1], den=[1, 2, 1], r=-1.0, kd=1), "R must be positive"),
        (dict(num=[0], den=[1, 2, 1], kd=1), "zero gain"),
        (dict(num=[1, 0], den=[1, 2, 1], kd=1), "zero at s = 0"),
        (dict(num=[1, 0, 0, 0], den=[1, 2, 1], kd=1), "improper"),
        (dict(num=[1, 2, 3], den=[1, 2, 1], kd=1), "biproper"),
        (dict(num=[1, 2, 3], den=[1, 2, 1]), "biproper"),
        (dict(num=[1], den=[1, 4, 6, 4, 1], kd=1), "2nd-order"),
        (dict(num=[1], den=[1, 4, 6, 4, 1], lam_rule="kd"), "needs a derivative gain kd"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="kd"), "needs a derivative gain kd"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="dominant:0"), "M > 0"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="dominant:-2"), "M > 0"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="dominant:abc"), "dominant:M"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="dominant"), "needs a number"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="fastest"), "unknown lambda rule"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="auto:3"), "unknown lambda rule"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="s3:2"), "takes no number"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="value:-1", kd=1), "implies rule kd"),
        (dict(num=[1], den=[1, 2, 1], lam_rule="value:-1", delta=1), "delta applies only"),
        (dict(num=[1], den=[1, 2, 1], delta=1), "delta applies only"),
        (dict(num=[1], den=[1, 2, 1], kd=1, pi=True), "PI design"),
        (dict(num=[1], den=[1, 2], lam_rule="value:-1"), "orders 2..8"),
        (dict(num=[1], den=list(np.poly(-np.arange(1.0, 10.0))), lam_rule="s3"), "orders 2..8"),
        (dict(num=[1], den=[1, 2, float("nan")], kd=1), "finite"),
        (dict(den=[1, 2, 1]), "needs a plant"),
        (dict(num=[1], den=[1, 2, 1], plant_or_num=[1]), "plant once"),
    ],
)
def test_design_input_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        design(**kwargs)


def test_library_errors_name_no_command_line_flags():
    """Issue 12, item 5: a library error speaks of parameters, not of ``--kd``-style flags."""
    cases = [dict(lam_rule="kd"), dict(lam_rule="value:-1", kd=1), dict(delta=1),
             dict(q=[1, 1, 1]), dict(kd=1, pi=True), dict(lam_rule="coefficient")]
    for kw in cases:
        with pytest.raises(InputError) as exc:
            design([1], [1, 2, 1], **kw)
        assert "--" not in str(exc.value), (kw, str(exc.value))
    for n, rule in ((3, "kd"), (2, "coefficient"), (2, "s3")):
        with pytest.raises(InputError) as exc:
            dq.matching(n, rule)
        assert "--" not in str(exc.value)


def test_to_json_keys():
    j = design(*EX2, lam_rule="dominant:2").to_json()
    assert set(j) == {"Kp", "Ki", "Kd", "lam", "lqr_gain", "lqr_poles", "target_poly",
                      "achieved_poly", "matched", "residual", "closed_loop_poles", "stable",
                      "rule", "q", "r", "formulas", "rule_reason", "explicit_rule",
                      "residual_norm", "search", "num", "den"}
    assert j["rule"] == "dominant:2" and j["q"] == [1.0, 1.0] and j["r"] == 1.0
    assert j["rule_reason"] == "" and j["search"] is None and j["explicit_rule"] == "dominant:2.0"
    assert j["num"] == [1.362e8] and j["den"] == [1.0, 1000.0, 8.476e4]
    assert all(isinstance(v, str) for v in j["formulas"].values())


def test_rule_keyword_alias():
    assert design([1], [1, 4, 6, 4, 1], rule="s3").lam == design(
        [1], [1, 4, 6, 4, 1], lam_rule="s3").lam
    with pytest.raises(InputError, match="rule"):
        design([1], [1, 4, 6, 4, 1], rule="s3", lam_rule="coefficient")


# ------------------------------------------------------------------------------------------
# plants with zeros (issue 12): the full loop polynomial s den + num (Kd s^2 + Kp s + Ki)


def _loop_coefficients(n, m, pi):
    """(3.19) for num = b_m s^m + ... + b0, expanded by SymPy from the polynomials themselves
    (not from the matching's coefficient formulas): {power: coefficient}."""
    S = dq.plant_symbols(n)
    b = dq.numerator_symbols(m)
    s = sympy.Symbol("s")
    den = s**n + sum(S.a[i] * s**i for i in range(n))
    num = sum(b[k] * s**k for k in range(m + 1))
    pid = (0 if pi else S.Kd * s**2) + S.Kp * s + S.Ki
    p = sympy.Poly(sympy.expand(s * den + num * pid), s)
    return {j: p.coeff_monomial(s**j) for j in range(n + 2)}


def _random_point(symbols, rng):
    return {x: sympy.Rational(int(rng.integers(-97, 98)) or 1, int(rng.integers(1, 31)))
            for x in symbols}


def test_matching_with_zeros_solves_the_full_loop_polynomial():
    """Every matched coefficient equation holds and every residual is target - achieved,
    checked exactly (rational arithmetic) at two random rational points of the inputs: a nonzero
    rational function vanishes there with probability ~0 (simplify() of every case took
    minutes).  The loop coefficients are SymPy's expansion of s den + num (Kd s^2 + Kp s + Ki)."""
    rng = np.random.default_rng(0)
    for n in (2, 3, 4):
        for m in range(1, n + 1):
            for kind in dq.RULES:
                for pi in (False, True):
                    try:
                        mt = dq.matching(n, kind, pi, m)
                    except InputError as exc:
                        assert (m == n and not pi) or "order" in str(exc), (n, m, kind, pi)
                        continue
                    S = dq.plant_symbols(n)
                    A = _loop_coefficients(n, m, pi)
                    assert all(sympy.expand(A[j] - mt.achieved[j]) == 0 for j in A)
                    for _ in range(2):
                        point = _random_point(mt.inputs, rng)
                        unknowns = {S.L: mt.formulas["L"], S.Kp: mt.formulas["Kp"],
                                    S.Ki: mt.formulas["Ki"], S.Kd: mt.formulas["Kd"]}
                        at = dict(point)
                        at.update({k: sympy.sympify(v).xreplace(point)
                                   for k, v in unknowns.items()})
                        for j in mt.matched:
                            assert (mt.target[j] - A[j]).xreplace(at) == 0, (n, m, kind, pi, j)
                        for j, v in mt.residual.items():
                            d = (mt.target[j] - A[j]).xreplace(at) - v.xreplace(point)
                            assert d == 0, (n, m, kind, pi, j)
                    # the unmatched powers: every other one up to n, and s^{n+1} exactly when
                    # num (Kd s^2 + Kp s) reaches it
                    top = n + 1 if (m == n - 1 and not pi) or m == n else n
                    assert set(mt.residual) | set(mt.matched) == set(range(top + 1))
                    assert mt.m == m and len(mt.inputs) == 2 * n + m + 4


def test_matching_m0_is_the_all_pole_matching():
    assert dq.matching(4, "s3", False, 0) is dq.matching(4, "s3")
    assert dq.numerator_symbols(2)[0] == dq.plant_symbols(3).b0


@pytest.mark.parametrize("n, m, pi, message", [
    (3, 3, False, "biproper"),
    (3, 4, True, "numerator degree"),
    (3, -1, False, "numerator degree"),
])
def test_matching_with_zeros_refuses(n, m, pi, message):
    with pytest.raises(InputError, match=message):
        dq.matching(n, "value", pi, m)
