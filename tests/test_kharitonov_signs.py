"""Kharitonov verdicts on interval boxes that reach or cross 0 (issue 10, item 4).

The reduced test sets (Anderson, Jury & Mansour 1987; Theorem 6.1) assume every coefficient
interval strictly on the leading coefficient's side of 0; ``numeric.kharitonov`` checks that sign
condition first.  Here random boxes of degree 1-6, many of them reaching or straddling 0, are
checked against a brute force that shares no code with the module's verdict: the four
Kharitonov polynomials rebuilt from the printed patterns (6.9)-(6.12), their ``numpy.roots``, a
seeded sample of members, and SymPy's exact Routh array (``derive.routh.routh_array``, not the
module's ``hurwitz_rational``) for every witness.

Tolerance: root-based comparisons skip polynomials with a root within ``ROOT_TOL`` (relative to
the root scale) of the imaginary axis, where ``numpy.roots`` cannot decide and the exact test
can; the exact checks have no tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import kharitonov as dk
from derive.errors import InputError
from derive.routh import routh_array
from numeric import kharitonov as nk

ROOT_TOL = 1e-7
NAMES = ("K1", "K2", "K3", "K4")
PRINTED = {"K1": "lluu", "K2": "luul", "K3": "ullu", "K4": "uull"}  # (6.9)-(6.12), k mod 4
AJM = {3: {"K3"}, 4: {"K3", "K4"}, 5: {"K2", "K3", "K4"}}  # positive leading coefficient
MODES = ("none", "near", "straddle", "touch", "flip", "zero", "two")
WIDTHS = (0.0, 0.001, 0.02, 0.1, 0.3)


def draw_box(rng, n, mode, k, width, negate):
    """An interval box of degree ``n`` around a random (mostly Hurwitz; ``near``: with a lightly
    damped pair) nominal polynomial, with the ``s^k`` interval (``k < n``) made to straddle 0 /
    touch 0 / lie on the wrong side / be ``[0, 0]``, or (``two``) two intervals straddling 0;
    ``negate``: the mirrored family."""
    roots = -rng.uniform(0.05, 3.0, n) + 0j
    near = mode == "near"  # a lightly damped pair: boxes near the stability boundary
    for q in range(max(int(near and n >= 2), rng.integers(0, n // 2 + 1))):
        w = rng.uniform(0.1, 3.0)
        sig = rng.uniform(0.01, 0.3) if near else rng.uniform(-0.2, 1.0)
        roots[2 * q], roots[2 * q + 1] = -sig + 1j * w, -sig - 1j * w
    c = np.real(np.poly(roots))[::-1] * rng.uniform(0.5, 2.0)
    lo = c - np.abs(c) * width * rng.uniform(0, 1, n + 1)
    up = c + np.abs(c) * width * rng.uniform(0, 1, n + 1)
    scale = max(1.0, float(np.abs(c).max()))
    if mode == "straddle":
        lo[k], up[k] = -rng.uniform(0.01, 1) * scale, rng.uniform(0.01, 1) * scale
    elif mode == "touch":
        lo[k], up[k] = 0.0, max(up[k], rng.uniform(0.01, 1) * scale)
    elif mode == "flip":
        lo[k], up[k] = -abs(up[k]) - 0.1, -abs(lo[k]) - 0.05
    elif mode == "zero":
        lo[k] = up[k] = 0.0
    elif mode == "two":
        for j in {k, (k + 1) % n}:
            lo[j], up[j] = -rng.uniform(0.01, 1) * scale, rng.uniform(0.01, 1) * scale
    lo, up = np.minimum(lo, up), np.maximum(lo, up)  # a negative nominal coefficient
    if negate:
        lo, up = -up, -lo
    return lo, up


@st.composite
def boxes(draw):
    n = draw(st.sampled_from(range(1, 7)))
    mode = draw(st.sampled_from(MODES[:2] * 2 + MODES[2:]))  # 4 in 9 keep the signs
    k = draw(st.integers(0, n - 1))
    width = draw(st.sampled_from(WIDTHS))
    negate = draw(st.booleans())
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return draw_box(rng, n, mode, k, width, negate)


def printed_kharitonov(lo, up):
    n = len(lo) - 1
    return {name: [float(lo[k] if PRINTED[name][k % 4] == "l" else up[k]) for k in range(n + 1)]
            for name in NAMES}


def exact_hurwitz(c):
    """SymPy's exact Routh array on the floats' exact rational values (highest power first)."""
    return routh_array([sympy.Rational(float(v)) for v in c[::-1]]).is_hurwitz()


def root_margin(c):
    r = np.roots(np.asarray(c, float)[::-1])
    return float(np.min(np.abs(r.real)) / max(1.0, float(np.max(np.abs(r)))))


def check_box(lo, up, seed, n_samples=40):
    """Every assertion of the property; returns the branch taken (for coverage counts)."""
    n = len(lo) - 1
    res = nk.kharitonov_analysis(lo, up)  # a verdict, never an exception
    sign = 1 if up[n] > 0 else -1
    holds = bool(np.all(lo > 0)) if sign > 0 else bool(np.all(up < 0))
    signs = res.test_set["sign_condition"]
    assert signs["holds"] is holds and signs["leading_sign"] == sign
    polys = printed_kharitonov(lo, up)
    assert res.polynomials == [polys[k] for k in NAMES]
    # the reduced test set agrees with the full four-polynomial test on every draw
    assert res.test_set["verdict"] is res.robustly_stable
    assert nk.reduced_verdict(lo, up)["verdict"] is nk.robustly_stable(lo, up)
    if not holds:
        bad = [k for k in range(n + 1) if (lo[k] <= 0 if sign > 0 else up[k] >= 0)]
        assert signs["violations"] == bad and res.test_set["polynomials"] == []
        rel = "<=" if sign > 0 else ">="
        assert res.reason == signs["message"]
        assert res.reason.startswith(f"the box contains polynomials with a_{bad[0]} {rel} 0")
        assert res.reason.endswith(": not robustly stable")
        assert res.robustly_stable is False
        branch = "sign"
    else:
        # brute force: the roots of the four polynomials, away from the axis
        if all(root_margin(c) > ROOT_TOL for c in polys.values()):
            by_roots = [bool(np.max(np.roots(np.array(c)[::-1]).real) < 0)
                        for c in polys.values()]
            assert res.hurwitz == by_roots
            assert res.robustly_stable is all(by_roots)
        if n <= 2:  # Hurwitz iff all coefficients have one sign
            assert res.robustly_stable is True and res.test_set["polynomials"] == []
        else:  # the reduced set alone, from the (exact) per-polynomial verdicts
            want = AJM.get(n, set(NAMES))
            want = want if sign > 0 else {dk.negated_name(x) for x in want}
            assert set(res.test_set["polynomials"]) == want
            assert all(res.hurwitz[NAMES.index(x)] for x in want) is res.robustly_stable
        branch = "stable" if res.robustly_stable else "unstable"
    if res.robustly_stable:
        assert res.witness is None and "robustly stable" in res.reason
        rng = np.random.default_rng(seed)
        members = np.vstack([lo + rng.uniform(0, 1, (n_samples, n + 1)) * (up - lo), lo, up])
        for c in members:
            assert nk.is_hurwitz(c), c
            r = np.roots(c[::-1])
            assert np.max(r.real) < ROOT_TOL * max(1.0, float(np.max(np.abs(r))))
    else:
        w = res.witness
        c = np.array(w["coefficients"])
        assert w["name"] in NAMES and w["coefficients"] == polys[w["name"]]
        assert np.all(lo <= c) and np.all(c <= up)  # a member of the box (a vertex)
        assert exact_hurwitz(c) is False
        if not holds:
            assert np.any(sign * c <= 0)  # itself violates the necessary condition
    return branch


@settings(max_examples=300)
@given(boxes(), st.integers(0, 2**32 - 1))
def test_verdict_is_the_brute_force_one(box, seed):
    check_box(*box, seed)


@settings(max_examples=150)
@given(boxes())
def test_negative_leading_interval_is_the_mirrored_family(box):
    lo, up = box
    a = nk.kharitonov_analysis(lo, up)
    b = nk.kharitonov_analysis(-up, -lo)
    assert a.robustly_stable is b.robustly_stable and a.test_set["verdict"] is b.test_set["verdict"]
    sa, sb = a.test_set["sign_condition"], b.test_set["sign_condition"]
    assert sa["holds"] is sb["holds"] and sa["violations"] == sb["violations"]
    assert sa["leading_sign"] == -sb["leading_sign"]
    # K_i of the mirrored family is -K_{5-i} of the family
    assert b.hurwitz == a.hurwitz[::-1]
    for i, name in enumerate(NAMES):
        j = NAMES.index(dk.negated_name(name))
        assert b.polynomials[i] == [-v for v in a.polynomials[j]]
    if a.test_set["polynomials"]:
        assert sorted(b.test_set["polynomials"]) == sorted(
            dk.negated_name(x) for x in a.test_set["polynomials"])


@pytest.mark.parametrize("n", range(1, 7))
def test_seeded_sweep_covers_every_branch(n):
    """The same checks on 200 seeded boxes per degree, and the sample really reaches every
    branch: stable, unstable with the sign condition holding, and sign violations."""
    rng = np.random.default_rng(1000 + n)
    counts = dict.fromkeys(("stable", "unstable", "sign"), 0)
    for i in range(200):
        mode = MODES[(i // 2) % 2] if i % 2 else MODES[2 + (i // 2) % (len(MODES) - 2)]
        box = draw_box(rng, n, mode, int(rng.integers(0, n)), WIDTHS[(i // 2) % len(WIDTHS)],
                       bool(i % 4 > 1))
        counts[check_box(*box, seed=i, n_samples=10)] += 1
    assert counts["sign"] >= 90 and counts["stable"] >= 10, counts
    if n >= 3:  # degree <= 2: the sign condition is sufficient, "unstable" cannot occur
        assert counts["unstable"] >= 3, counts


def test_issue_example_degree_3():
    """K3 (the degree-3 test set of Theorem 6.1) is Hurwitz, but the box has a_0 in [-1, 2]."""
    lo, up = [-1, 2, 3, 1], [2, 3, 4, 1]
    res = nk.kharitonov_analysis(lo, up)
    assert res.hurwitz == [False, False, True, True] and res.robustly_stable is False
    assert res.reason == "the box contains polynomials with a_0 <= 0: not robustly stable"
    assert res.witness == {"name": "K1", "coefficients": [-1.0, 2.0, 4.0, 1.0]}
    assert exact_hurwitz(np.array([0.0, 2, 3, 1])) is False  # a_0 = 0 is in the box
    assert nk.sign_condition(lo, up)["violations"] == [0]


@pytest.mark.parametrize("lo, up", [
    ([1, 2, 3, -1], [2, 3, 4, 1]),   # straddles 0
    ([1, 2, 3, 0], [2, 3, 4, 1]),    # touches 0 from above
    ([-2, -3, -4, -1], [-1, -2, -3, 0]),
    ([1, 0], [2, 0]),
])
def test_leading_interval_containing_zero_needs_a_fixed_sign(lo, up):
    with pytest.raises(InputError) as e:
        nk.kharitonov_analysis(lo, up)
    msg = str(e.value)
    assert "contains 0" in msg and "needs a leading coefficient of fixed sign" in msg
    assert "needs it constant" not in msg and "\n" not in msg
    assert ("members of both signs" in msg) is (lo[-1] < 0 < up[-1])
    # the claim "not robustly stable": straddling 0, the two members with the extreme leading
    # coefficients (the rest at mid-box) cannot both be Hurwitz (opposite leading signs, one
    # against a_{n-1}); touching 0, the member with a_n = 0 has degree < n
    n = len(lo) - 1
    mid = list((np.array(lo[:n], float) + np.array(up[:n], float)) / 2)
    if lo[n] < 0 < up[n]:
        assert not (exact_hurwitz(np.array([*mid, lo[n]]))
                    and exact_hurwitz(np.array([*mid, up[n]])))


def test_empty_interval_is_an_input_error():
    with pytest.raises(InputError, match=r"empty interval for the s\^1 coefficient"):
        nk.kharitonov_analysis([1, 3, 2, 1], [2, 2, 3, 1])
    with pytest.raises(InputError, match="empty interval"):
        nk.sign_condition([1, 3], [2, 2])
