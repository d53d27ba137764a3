"""Section 5.5.4 study (QRAWCP-PID for the CIPS): reports/studies/ch5_qrawcp.py.

(5.170) is checked symbolically three ways, the corrected design by its closed-loop poles
(LQR poles plus the added pole), the as-printed formulas by their residual, the infeasibility of
the printed lambda5 by a property over random LQR weights, [1]'s 6x rule on Kp1, Figure 5.42's
noise case, and the claims file against the study's output.
"""

from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st

from numeric.lqr import lqr
from reports.claims import load_file
from reports.ledger import assess
from reports.studies import ch5_qrawcp as cq

CLAIMS = Path(cq.__file__).resolve().parents[1] / "claims" / "ch5.toml"
PREFIXES = ("S5.5.4/", "Eq5.178/", "Eq5.179/")


@pytest.fixture(scope="module")
def coef():
    return cq.coefficients()


@pytest.fixture(scope="module")
def quartic(coef):
    return cq.lqr_quartic(coef)


@pytest.fixture(scope="module")
def output():
    return cq.qrawcp_cips(cq.SETTINGS).to_dict()


def test_coefficients_exact_set(coef):
    # typed from Appendix A (independent of numeric.cips): sigma, psi with g = 9.81, ka = 15
    M, m, l, J, g = 2.4, 0.23, 0.4, 0.099, 9.81
    sig, psi = J + m * l * l, J * (M + m) + M * m * l * l
    assert coef["b1"] == pytest.approx(15 * sig / psi, rel=1e-12)
    assert coef["b2"] == pytest.approx(15 * m * l / psi, rel=1e-12)
    assert coef["a2"] == pytest.approx(m * g * l * (M + m) / psi, rel=1e-12)


def test_5_170_three_ways():
    S = cq.symbolic_5_170()
    for k in ("direct", "simo"):
        assert sympy.expand(S[k].as_expr() - S["printed"].as_expr()) == 0


def test_char_poly_numeric_matches_symbolic(coef):
    S = cq.symbolic_5_170()
    sy = cq.simo.simo_symbols()
    g = (1.5, 0.7, 2.0, 3.0, 4.0, 5.0)
    vals = {sy.b1: coef["b1"], sy.b2: coef["b2"], S["a2"]: coef["a2"],
            **dict(zip(sy.gains, g, strict=True))}
    ref = [float(c.subs(vals)) for c in S["printed"].all_coeffs()]
    np.testing.assert_allclose(cq.char_poly(coef, g), ref, rtol=1e-12)


def test_corrected_design_places_lqr_poles_plus_one(coef, quartic):
    p, poles = quartic
    co = cq.corrected_design(coef, p)
    L = -co["lam5"]
    assert L > 0
    want = np.sort_complex(np.concatenate([poles, [-L]]))
    np.testing.assert_allclose(np.sort_complex(co["poles"]), want, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(co["gains"], co["closed_form"], rtol=1e-9)
    assert co["gains"][2] == pytest.approx(cq.KD[0], rel=1e-10)  # Kd1 comes back
    assert co["gains"][5] == cq.KD[1]


def test_printed_formulas_residual_is_a2(coef, quartic):
    """As printed, the pole is at +|lam| so the s^4 coefficient (fixed by Kd1, Kd2) misses the
    target by 2 |lam| ((5.174)'s reversed signs), and the s^3 one by a2 ((5.177) drops it)."""
    p, _ = quartic
    pr = cq.printed_design(coef, p)
    lam = pr["lam5"]
    target = np.polymul([1.0, lam], p)  # (s + lambda5)(quartic), lambda5 as printed (< 0)
    got = cq.char_poly(coef, pr["gains"])
    resid = got - target
    assert resid[1] == pytest.approx(-2 * lam, rel=1e-9)
    assert resid[2] == pytest.approx(-coef["a2"], rel=1e-9)
    np.testing.assert_allclose(np.delete(resid, [1, 2]), 0.0, atol=1e-8 * np.max(np.abs(target)))
    assert lam < 0  # the factor (s + lam) is a right-half-plane pole


@given(st.lists(st.floats(1e-3, 1e3), min_size=4, max_size=4), st.floats(1e-3, 1e3))
def test_no_lqr_weight_gives_the_printed_lambda5(q, r):
    """The s^4 match fixes the pole at p1 - (b2 Kd2 - b1 Kd1); a stable LQR has p1 > 0, so the
    pole lies right of -(b2 Kd2 - b1 Kd1) = -26.4, never at the printed -46.1606."""
    c = cq.coefficients()
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[3, 2] = c["a2"]
    B = np.array([[0.0], [-c["b1"]], [0.0], [c["b2"]]])
    res = lqr(A, B, np.diag(q), np.array([[r]]))
    p1 = float(-np.sum(res.poles).real)
    assert p1 > 0
    location = p1 - (c["b2"] * cq.KD[1] - c["b1"] * cq.KD[0])
    assert location > -46.1606 + 19.0


def test_printed_gains_have_no_pole_at_printed_lambda5(coef):
    r = np.roots(cq.char_poly(coef, cq.PRINTED_PROPOSED))
    assert np.min(np.abs(r + 46.1606)) > 30.0
    assert np.all(r.real < 0)


def test_kp1_rule_says_43_3(coef):
    res = cq.kp1_typo_check(coef)
    assert res["Kp1"] == pytest.approx(43.3, abs=0.05)
    assert res["ratio"][43.3] == pytest.approx(6.0, abs=0.01)
    assert abs(res["ratio"][44.3] - 6.0) > 1.0


def test_noise_case_equals_filter_case_before_the_noise(output):
    fig = next(f for f in output["figures"] if f["id"] == "Figure 5.42")
    d, g = fig["panels"][4], fig["panels"][7]  # theta with filter, with filter + noise
    for a, b in zip(d["series"], g["series"], strict=True):
        ta, ya = np.asarray(a["x"], dtype=float), np.asarray(a["y"], dtype=float)
        tb, yb = np.asarray(b["x"], dtype=float), np.asarray(b["y"], dtype=float)
        # the figure series are decimated (first sample and extremes per bucket), so compare
        # the samples both series kept before the noise starts, at the same times
        common, ia, ib = np.intersect1d(ta, tb, return_indices=True)
        pre = common < 4.99
        assert pre.sum() > 100
        np.testing.assert_allclose(ya[ia[pre]], yb[ib[pre]], atol=1e-12)
        post = ta >= 4.99
        assert np.max(np.abs(ya[post] - np.interp(ta[post], tb, yb))) > 1e-3


def test_claim_ids_and_statuses(output):
    claims = [c for c in load_file(CLAIMS) if c.id.startswith(PREFIXES)]
    produced = {k for k in output["values"] if k.startswith(PREFIXES)}
    assert produced == {c.id for c in claims}
    status = {c.id: assess(c, output["values"][c.id])["status"] for c in claims}
    assert "differs-undiagnosed" not in status.values()
    assert status["S5.5.4/a2"] == "reproduced"
    # Kd1 = 2.254 is an input of the solve that returns it: it agrees by construction, which
    # the ledger records as its basis (it does not count as reproduced by computation)
    kd1 = {c.id: c for c in claims}["Eq5.178/Kd1"]
    assert kd1.basis == "by-construction" and "design input" in kd1.basis_note
    assert output["values"]["Eq5.178/Kd1"]["basis"] == "by-construction"
    assert output["values"]["Eq5.178/Kd1"]["regenerated"] == pytest.approx(2.254, rel=1e-12)
    assert status["Eq5.179/Kp1"] == "differs-diagnosed"  # 44.3 vs the rule's 43.30
    assert status["S5.5.4/lam5"] == "differs-diagnosed"
