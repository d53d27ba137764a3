"""QRAWCP on any proper plant (issue 12): the default rule ``auto``, plants with zeros, and
python-control objects in and out.

Every check recomputes what it checks independently of numeric/qrawcp.py: the LQR with
``control.lqr`` on the canonical form, the gains by ``numpy.linalg.solve`` of the matched
coefficient equations of ``s den + num (Kd s^2 + Kp s + Ki)`` (3.19) against
``(s + L) det(sI - A + BK)`` (3.16), the closed-loop poles by ``numpy.roots``.
"""

import math

import control
import numpy as np
import pytest
import scipy.optimize
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from derive.parse import parse_plant
from numeric.lqr import canonical_form
from numeric.qrawcp import DECAY_FRACTION, design, search_grid

EX3 = ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])
ISSUE = ([2.0], [1.0, 12.0, 20.02, 0.0])  # pidkit qrawcp --num 2 --den "1 12 20.02 0"


def sig(x, digits=4):
    """x rounded to ``digits`` significant figures."""
    return float(f"{x:.{digits - 1}e}")


# ------------------------------------------------------------------------------------------
# independent reference computations


def monic(num, den):
    num, den = np.asarray(num, float), np.asarray(den, float)
    return num / den[0], den / den[0]


def lqr_c(den, q, r):
    """``c`` (low first, c0..c_{n-1}) and the LQR poles, from control.lqr on (3.12), B = e_n."""
    A, B = canonical_form(den)
    K, _, E = control.lqr(A, B, np.diag(q), np.array([[r]]))
    a = den[::-1][:-1]
    return a + np.asarray(K).ravel(), np.asarray(E)


def coefficient_equations(num, den, c, pi):
    """Each power j: ``T_j(L) - A_j(gains) = t0_j + L t1_j - sum_g M_jg gain_g`` (low first);
    gains ordered Ki, Kp, Kd (Ki, Kp for PI)."""
    n = den.size - 1
    cc = np.concatenate([c, [1.0]])
    b = num[::-1]
    t0 = np.array([cc[j - 1] if j >= 1 else 0.0 for j in range(n + 2)])  # c_{j-1}
    t1 = np.array([cc[j] if j <= n else 0.0 for j in range(n + 2)])  # L c_j
    sden = np.concatenate([den, [0.0]])[::-1]
    t0 = t0 - sden

    def bk(k):
        return b[k] if 0 <= k < b.size else 0.0

    M = np.array([[bk(j), bk(j - 1)] + ([] if pi else [bk(j - 2)]) for j in range(n + 2)])
    return t0, t1, M


def gains_at(num, den, c, L, pi):
    """Gains matching s^0..s^2 (PI: s^0, s^1) for a given L; returns (Ki, Kp, Kd)."""
    t0, t1, M = coefficient_equations(num, den, c, pi)
    rows = [0, 1] if pi else [0, 1, 2]
    g = np.linalg.solve(M[rows], t0[rows] + L * t1[rows])
    return (g[0], g[1], 0.0 if pi else g[2])


def exact_anchor_L(num, den, c, pi, anchor):
    """L and the gains matching s^0..s^2 and the ``anchor`` power jointly (unknowns gains, L)."""
    t0, t1, M = coefficient_equations(num, den, c, pi)
    rows = ([0, 1] if pi else [0, 1, 2]) + [anchor]
    sys = np.column_stack([M[rows], -t1[rows]])
    u = np.linalg.solve(sys, t0[rows])
    return u[-1]


def loop(num, den, Ki, Kp, Kd):
    """(3.19), highest power first."""
    return np.polyadd(np.polymul([1.0, 0.0], den), np.polymul(num, [Kd, Kp, Ki]))


def decay_of(poly):
    """-max Re(root); -inf unless the leading coefficient is positive."""
    poly = np.asarray(poly, float)
    if not poly[0] > 0:
        return -math.inf
    return -float(np.max(np.roots(poly).real))


def same_roots(a, b, tol):
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    assert a.size == b.size
    cost = np.abs(a[:, None] - b[None, :])
    i, j = scipy.optimize.linear_sum_assignment(cost)
    assert np.max(cost[i, j]) <= tol, (a, b)


# ------------------------------------------------------------------------------------------
# the thesis's examples and the issue's plant through the default rule


def test_example3_auto_is_the_thesis_reading():
    """Example 3 (3.58)-(3.63), no rule given: the s^3 match's pole mirrored into the left half
    plane, exactly the ch3/examples study's procedure.  At the printed precision pidkit gives
    lam5 = -0.1953, Kp = 1.378, Ki = 0.2762, Kd = 2.272 (printed -0.1945, 1.374, 0.2025 (a typo,
    ERRATA), 2.23: the ledger's differs-diagnosed rows; Q = I, R = 1 are not stated)."""
    res = design(*EX3)
    exact = design(*EX3, lam_rule="s3")
    study = design(*EX3, lam_rule=f"value:{-abs(exact.lam)}")
    assert exact.lam > 0 and not exact.stable  # the exact match: right half plane
    assert res.rule == "auto: s3 mirrored" and res.stable
    assert "mirrored" in res.rule_reason and "Examples 3 and 4" in res.rule_reason
    for k in ("Kp", "Ki", "Kd", "lam", "achieved_poly", "residual", "closed_loop_poles"):
        assert getattr(res, k) == getattr(study, k), k
    assert (sig(res.lam), sig(res.Kp), sig(res.Ki), sig(res.Kd)) == (-0.1953, 1.378, 0.2762, 2.272)
    assert res.matched == [0, 1, 2] and set(res.residual) == {"s^3", "s^4"}
    assert res.explicit_rule == f"value:{res.lam!r}"
    again = design(*EX3, lam_rule=res.explicit_rule)
    assert (again.Kp, again.Ki, again.Kd) == (res.Kp, res.Ki, res.Kd)
    # QRAWCP-PI (printed lam5 = -0.1359, Kp = 1.0841, Ki = 0.1921)
    pi = design(*EX3, pi=True)
    exact_pi = design(*EX3, lam_rule="s3", pi=True)
    study_pi = design(*EX3, lam_rule=f"value:{-abs(exact_pi.lam)}", pi=True)
    assert pi.rule == "auto: s3 mirrored (PI)" and pi.stable and pi.Kd == 0.0
    assert (pi.Kp, pi.Ki, pi.lam) == (study_pi.Kp, study_pi.Ki, study_pi.lam)
    assert (sig(pi.lam), sig(pi.Kp, 5), sig(pi.Ki)) == (-0.1367, 1.0888, 0.1933)


def test_example4_auto_is_the_study_procedure():
    """Example 4 (Manutec robot), as printed and corrected: auto = the study's procedure."""
    for den in ([1.0, 87.0, 1970.0, 4.0, 1.0], [1.0, 87.0, 1970.0, 3600.0, 0.0]):
        exact = design([10.0], den, lam_rule="s3")
        study = design([10.0], den, lam_rule=f"value:{-abs(exact.lam)}")
        res = design([10.0], den)
        assert res.stable and res.rule == "auto: s3 mirrored"
        assert (res.Kp, res.Ki, res.Kd, res.lam) == (study.Kp, study.Ki, study.Kd, study.lam)


def test_issue_plant_is_stable_by_default():
    """``pidkit qrawcp --num 2 --den "1 12 20.02 0"``: the old default (s3) was unstable."""
    old = design(*ISSUE, lam_rule="s3")
    assert not old.stable and old.lam > 0
    res = design(*ISSUE)
    assert res.stable and res.rule == "auto: s3 mirrored" and res.lam == -old.lam
    assert max(p[0] for p in res.closed_loop_poles) < 0
    same_roots([complex(*p) for p in res.closed_loop_poles], np.roots(res.achieved_poly), 1e-9)


def test_second_order_auto_and_kd():
    """Order 2: dominant:2 (every location matches exactly); a kd with no rule means rule kd."""
    res = design([1.0], [1.0, 2.0, 1.0])
    ref = design([1.0], [1.0, 2.0, 1.0], lam_rule="dominant:2")
    assert res.rule == "auto: dominant:2" and res.stable and res.residual == {}
    assert (res.Kp, res.Ki, res.Kd, res.lam) == (ref.Kp, ref.Ki, ref.Kd, ref.lam)
    c, E = lqr_c(np.array([1.0, 2.0, 1.0]), [1.0, 1.0], 1.0)
    assert res.lam == pytest.approx(2 * np.max(E.real), rel=1e-12)
    kd = design([1.0], [1.0, 2.0, 1.0], kd=10)
    assert kd.rule == "kd" and kd.rule_reason == "" and kd.Kd == 10.0  # Example 1 corrected
    assert sig(kd.Kp, 6) == 23.5563


def test_search_when_the_thesis_reading_is_unstable():
    """1/((s+3)(s+2)(s-3)) (open-loop unstable): s3 mirrored is unstable, the search finds a
    stabilising pole; the result says so and which explicit rule reproduces it."""
    num, den = [1.0], list(np.poly([-3.0, -2.0, 3.0]))
    mirrored = design(num, den, lam_rule=f"value:{-abs(design(num, den, lam_rule='s3').lam)}")
    assert not mirrored.stable
    res = design(num, den)
    assert res.stable and res.rule.startswith("auto: searched lam = ")
    assert "unstable" in res.rule_reason and "smallest residual" in res.rule_reason
    assert res.search["stabilising"] > 0 and res.search["points"] == search_grid(
        [complex(*p) for p in res.lqr_poles]).size
    again = design(num, den, lam_rule=res.explicit_rule)
    assert (again.Kp, again.Ki, again.Kd) == (res.Kp, res.Ki, res.Kd) and again.stable


def test_no_stabilising_location_is_said_plainly():
    """1/(s^3 - 1), Q = I: no added-pole location on the grid stabilises (brute force), and the
    result says so instead of returning a design that looks fine."""
    num, den = np.array([1.0]), np.array([1.0, 0.0, 0.0, -1.0])
    c, E = lqr_c(den, [1.0] * 3, 1.0)
    for L in search_grid(E):
        assert decay_of(loop(num, den, *gains_at(num, den, c, L, False))) < 0
    res = design(num, den)
    assert res.stable is False and res.rule == "auto: no stabilising pole"
    assert res.rule_reason.startswith("no added-pole location stabilises this plant with QRAWCP")
    assert res.search["stabilising"] == 0


def test_auto_refuses_what_no_rule_can_do():
    with pytest.raises(InputError, match="biproper"):
        design([1.0, 2.0, 3.0], [1.0, 2.0, 1.0])
    with pytest.raises(InputError, match="delta applies only"):
        design(*EX3, delta=1.0)


# ------------------------------------------------------------------------------------------
# property: the default rule on random order-3/4 plants


@st.composite
def plants(draw, zeros=True):
    n = draw(st.integers(3, 4))
    roots = []
    while len(roots) < n:
        re = draw(st.floats(-5.0, 2.0))
        if n - len(roots) >= 2 and draw(st.booleans()):
            im = draw(st.floats(0.1, 5.0))
            roots += [complex(re, im), complex(re, -im)]
        else:
            roots.append(complex(re, 0.0))
    den = np.real(np.poly(roots))
    m = draw(st.integers(0, n - 1)) if zeros and draw(st.booleans()) else 0
    zs = [draw(st.sampled_from([-1.0, -1.0, -1.0, 1.0])) * draw(st.floats(0.05, 5.0))
          for _ in range(m)]  # minimum phase 3 times in 4
    gain = draw(st.floats(0.1, 10.0)) * draw(st.sampled_from([-1.0, 1.0]))
    num = gain * np.real(np.poly(zs)) if m else np.array([gain])
    q = draw(st.lists(st.floats(0.01, 100.0), min_size=n, max_size=n))
    r = draw(st.floats(0.1, 10.0))
    return num, den, q, r


@settings(max_examples=100, deadline=None)
@given(p=plants(), pi=st.booleans())
def test_auto_finds_a_stabilising_pole_whenever_the_grid_has_one(p, pi):
    num, den, q, r = p
    num, den = monic(num, den)
    n, m = den.size - 1, num.size - 1
    res = design(num, den, q=q, r=r, pi=pi)
    event(res.rule.split(" lam")[0].replace(" (PI)", ""))
    c, E = lqr_c(den, q, r)
    np.testing.assert_allclose(np.asarray(res.lqr_gain), c - den[::-1][:-1], rtol=1e-6,
                               atol=1e-9 * max(1.0, float(np.max(np.abs(c)))))
    w0 = float(np.exp(np.mean(np.log(np.abs(E)))))
    # brute force over the same grid: gains by numpy.solve, poles by numpy.roots
    grid = search_grid(E)
    decays, rhos = [], []
    unmatched = [j for j in range(2 if pi else 3, n + 2)
                 if j <= n or (m == n - 1 and not pi)]
    for L in grid:
        Ki, Kp, Kd = gains_at(num, den, c, L, pi)
        ach = loop(num, den, Ki, Kp, Kd)
        tgt = np.polymul([1.0, L], np.concatenate([[1.0], c[::-1]]))
        d = (tgt - ach)[::-1]
        rhos.append(np.linalg.norm([d[j] * w0 ** -(n + 1 - j) for j in unmatched]))
        decays.append(decay_of(ach))
    decays = np.array(decays)
    exists = bool(np.any(decays > 1e-6 * w0))
    if exists:
        assert res.stable, res.rule_reason
    if not res.stable:
        assert res.rule.startswith("auto: no stabilising pole")
        assert "no added-pole location stabilises" in res.rule_reason
    # what is reported is the truth about the reported gains
    ach = loop(num, den, res.Ki, res.Kp, res.Kd)
    scale = np.max(np.abs(ach))
    np.testing.assert_allclose(res.achieved_poly, ach, rtol=0, atol=1e-12 * scale)
    same_roots([complex(*z) for z in res.closed_loop_poles], np.roots(res.achieved_poly),
               1e-9 * max(1.0, float(np.max(np.abs(np.roots(res.achieved_poly))))))
    assert res.stable == (res.achieved_poly[0] > 0 and all(z[0] < 0 for z in res.closed_loop_poles))
    # which rule: the thesis's reading first
    L3 = exact_anchor_L(num, den, c, pi, 2 if pi else 3)
    if res.rule.startswith("auto: s3 mirrored"):
        assert L3 < 0 and res.lam == pytest.approx(L3, rel=1e-7)  # lam = -|L3|
    elif res.rule.startswith("auto: s3"):
        assert L3 > 0 and res.lam == pytest.approx(-L3, rel=1e-7)
    if res.search is not None and res.stable:
        # decays at least DECAY_FRACTION as fast as the best grid location (1e-4 slack for the
        # two root computations), and no grid location that does has a smaller residual
        best = float(np.max(decays))
        assert -max(z[0] for z in res.closed_loop_poles) >= DECAY_FRACTION * best * (1 - 1e-4)
        inside = decays >= DECAY_FRACTION * best * (1 + 1e-4)
        assert res.residual_norm <= np.min(np.where(inside, rhos, np.inf)) * (1 + 1e-7) + 1e-12


# ------------------------------------------------------------------------------------------
# property: plants with zeros, every explicit rule


@settings(max_examples=60, deadline=None)
@given(p=plants(), data=st.data())
def test_plants_with_zeros_match_the_full_loop_polynomial(p, data):
    num, den, q, r = p
    num, den = monic(num, den)
    n, m = den.size - 1, num.size - 1
    pi = data.draw(st.booleans())
    rule = data.draw(st.sampled_from(["value", "dominant", "s3", "coefficient"]))
    delta, lam_rule = 0.0, rule
    if rule == "value":
        lam_rule = f"value:{data.draw(st.floats(-20.0, -0.05))!r}"
    elif rule == "dominant":
        lam_rule = f"dominant:{data.draw(st.floats(0.5, 8.0))!r}"
    elif rule == "coefficient":
        delta = data.draw(st.sampled_from([0.0, -1.5]))
    try:
        res = design(num, den, q=q, r=r, lam_rule=lam_rule, delta=delta, pi=pi)
    except InputError as exc:  # an anchor equation that is singular for this plant
        assert "no finite solution" in str(exc)
        assume(False)
    c, E = lqr_c(den, q, r)
    # the independent gains
    if rule == "value":
        L = -float(lam_rule.split(":")[1])
    elif rule == "dominant":
        L = -float(lam_rule.split(":")[1]) * float(np.max(E.real))
    else:
        anchor = 2 if pi else (3 if rule == "s3" else n)
        L = exact_anchor_L(num, den, c, pi, anchor) - delta
    assert -res.lam == pytest.approx(L, rel=1e-7, abs=1e-9 * max(1.0, abs(L)))
    Ki, Kp, Kd = gains_at(num, den, c, -res.lam, pi)
    for got, ref in ((res.Ki, Ki), (res.Kp, Kp), (res.Kd, Kd)):
        assert got == pytest.approx(ref, rel=1e-7, abs=1e-9 * max(1.0, abs(Ki), abs(Kp), abs(Kd)))
    # achieved = s den + num (Kd s^2 + Kp s + Ki) with the reported gains (3.19)
    ach = loop(num, den, res.Ki, res.Kp, res.Kd)
    np.testing.assert_allclose(res.achieved_poly, ach, rtol=0, atol=1e-12 * np.max(np.abs(ach)))
    # matched coefficients equal the target; the residual is target - achieved on the others
    T = np.asarray(res.target_poly)[::-1]
    A = np.asarray(res.achieved_poly)[::-1]
    tscale = np.abs(T) + np.abs(A) + np.max(np.abs(c)) * (1 + abs(L))
    for j in res.matched:
        assert abs(T[j] - A[j]) <= 1e-8 * tscale[j], j
    top = n + 1 if (m == n - 1 and not pi) else n
    expected = {f"s^{j}" for j in range(top + 1) if j not in res.matched}
    assert set(res.residual) == expected
    for key, v in res.residual.items():
        j = int(key[2:])
        assert v == pytest.approx(T[j] - A[j], rel=1e-12, abs=1e-12 * tscale[j])
    # the closed loop of python-control has the same poles
    fb = control.feedback(res.loop_tf(), 1).poles()
    same_roots([complex(*z) for z in res.closed_loop_poles], fb,
               1e-6 * max(1.0, float(np.max(np.abs(fb)))))


def test_relative_degree_one_leading_coefficient_is_a_residual():
    """(s+1)(s+5)/((s+2)(s+3)(s+4)): Kd s^2 (s^2 + 6s + 5) reaches s^4, so s^4 is unmatched and
    the loop is not monic."""
    num, den = [1.0, 6.0, 5.0], list(np.poly([-2.0, -3.0, -4.0]))
    res = design(num, den, lam_rule="value:-2")
    assert set(res.residual) == {"s^3", "s^4"}
    assert res.achieved_poly[0] == pytest.approx(1.0 + res.Kd, rel=1e-14)
    assert res.residual["s^4"] == pytest.approx(-res.Kd, rel=1e-12)


# ------------------------------------------------------------------------------------------
# python-control in and out


def test_python_control_objects_give_the_same_design():
    ref = design(*ISSUE)
    G = control.tf(*ISSUE)
    forms = [G, ISSUE, tuple(ISSUE), parse_plant("2", "1 12 20.02 0"),
             type("PlantFile", (), {"as_floats": lambda self: ISSUE})()]
    for plant in forms:
        res = design(plant)
        assert (res.Kp, res.Ki, res.Kd, res.lam, res.rule) == (
            ref.Kp, ref.Ki, ref.Kd, ref.lam, ref.rule), plant
    ss = design(control.tf2ss(G))  # a realisation: the same plant up to rounding
    for k in ("Kp", "Ki", "Kd", "lam"):
        assert getattr(ss, k) == pytest.approx(getattr(ref, k), rel=1e-9), k
    with_zeros = control.tf([1.0, 3.0], np.poly([-1.0, -1.0, -1.0, 1.0]))
    a, b = design(with_zeros, lam_rule="value:-2"), design(
        [1.0, 3.0], list(np.poly([-1.0, -1.0, -1.0, 1.0])), lam_rule="value:-2")
    assert (a.Kp, a.Ki, a.Kd) == (b.Kp, b.Ki, b.Kd)


def test_results_as_python_control_objects():
    res = design([1.0, 3.0], list(np.poly([-1.0, -2.0, -5.0])))
    C, G, L, T = res.pid_tf(), res.plant_tf(), res.loop_tf(), res.closed_loop_tf()
    for s in (0.7j, 2.0 + 1.0j, -0.3 + 4.0j):
        pid = res.Kp + res.Ki / s + res.Kd * s
        g = np.polyval([1.0, 3.0], s) / np.polyval(np.poly([-1.0, -2.0, -5.0]), s)
        assert complex(C(s)) == pytest.approx(pid, rel=1e-12)
        assert complex(G(s)) == pytest.approx(g, rel=1e-12)
        assert complex(L(s)) == pytest.approx(pid * g, rel=1e-12)
        assert complex(T(s)) == pytest.approx(pid * g / (1 + pid * g), rel=1e-10)
    same_roots(T.poles(), [complex(*z) for z in res.closed_loop_poles], 1e-9)
    same_roots(control.feedback(C * G, 1).poles(), T.poles(), 1e-7)
    pi = design(*EX3, pi=True).pid_tf()
    assert len(pi.num[0][0]) == 2  # a PI: (Kp s + Ki)/s


@pytest.mark.parametrize("num", [[1.0, 3.0], [-0.5, 2.0]])
def test_kd_rule_on_a_second_order_plant_with_a_zero(num):
    """Example 1's rule kd (Kd given, L from s^2) on (b1 s + b0)/(s + 1)^2: the gains solve the
    s^0..s^2 equations of the full loop, and s^3 = 1 + b1 Kd is the reported residual."""
    num, den = np.array(num), np.array([1.0, 2.0, 1.0])
    res = design(num, den, kd=0.8)
    c, _ = lqr_c(den, [1.0, 1.0], 1.0)
    t0, t1, M = coefficient_equations(num, den, c, False)
    # unknowns Ki, Kp, L with Kd = 0.8 known: rows s^0..s^2
    sys = np.column_stack([M[:3, :2], -t1[:3]])
    Ki, Kp, L = np.linalg.solve(sys, t0[:3] - 0.8 * M[:3, 2])
    assert (res.Ki, res.Kp, -res.lam) == pytest.approx((Ki, Kp, L), rel=1e-10)
    assert res.Kd == 0.8 and res.matched == [0, 1, 2] and set(res.residual) == {"s^3"}
    assert res.residual["s^3"] == pytest.approx(-num[0] * 0.8, rel=1e-12)
    assert res.achieved_poly[0] == pytest.approx(1.0 + num[0] * 0.8, rel=1e-14)
