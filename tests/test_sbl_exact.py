"""The SBL regions never contradict the exact root test (issue 10, item 3).

- the issue's examples: PI on 1/(s^2 + 8 s + 8) at (5, 10) and (5, 103) is stabilising (Routh:
  0 < Ki < 8 (8 + Kp)) and lies in the region (``contains``: the exact test) and in its drawing
  (``polygon_contains``); (5, 104) is on the boundary (a root pair on the imaginary axis) and is
  not; the stabilising Kp are exactly (-8, inf), the region is unbounded, and the box chosen from
  the locus shows both points (it reached Ki = 4e4 before, with a wedge thinner than one cell);
- 1/(m s^2 + 0.4 s + 4): the stabilising Kp are exactly Kp > -4 (Routh: 0.4 (4 + Kp) > m Ki > 0)
  for m = 0.5, 1, 2 (a grid step made it "Kp >= -2");
- thin regions: that wedge near its apex (Kp = -8 + d, 0 < Ki < 8 d for d down to 1e-9) is in the
  region and in the drawing; the tiny stable region of chapter 4's Example 1 plant (Kp < 1.2e-3,
  Ki < 1e-5) gets its own box;
- hypothesis, random plants of order 1-4 (zeros of either sign, slightly unstable poles allowed)
  and random Kd: ``contains`` is the exact test (checked independently: numpy roots where every
  root is farther than 1e-7 from the axis, else the SymPy Routh array of derive.routh); the
  drawing (and the root-count grid) agrees with it at random points of the box and at points
  near the locus, except within the stated tolerance ``tolerance["relative"]``: the distance to
  the drawn boundary in box units (Kp / box width, Ki / box height); it is 1/(4 resolution)
  unless the locus's own rounding (4 x its error bound, across the curve) is larger, as for
  poles of size 1e-7 next to poles of size 1 that make a stable region of size 1e-14 x 1e-21
  (found by hypothesis), and it is the whole box (1: no claim) when the plant's factors are
  common only up to rounding (rounding, not the locus, decides stability there);
- the stabilising Kp against a brute-force scan of Ki (numpy eigenvalues at 14002 Ki values: 18
  decades of either sign and a fine grid over the box): 1 % inside each reported interval some Ki
  stabilises with a margin, 1 % outside none does (plants whose poles are 0 or at least 0.05 from
  the imaginary axis: numpy's roots decide those).
- (a Kd of 1e-250, which hypothesis finds, puts a closed-loop root near -1e250: the regions handle
  it exactly, the numpy oracles do not, so the strategy keeps |Kd| >= 1e-3; test_sbl.py keeps an
  exact check of that case.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.routh import routh_array
from numeric import sbl

WEDGE = ([1.0], [1.0, 8.0, 8.0])


# --- independent checks --------------------------------------------------------------------
def _delta_exact(num, den, kd, kp, ki) -> list:
    """Coefficients of s D + (Kd s^2 + Kp s + Ki) N in exact rationals (SymPy)."""
    s = sp.Symbol("s")
    q = [sp.Rational(float(v)) for v in (kd, kp, ki)]
    n = sp.Poly([sp.Rational(float(c)) for c in num], s)
    d = sp.Poly([sp.Rational(float(c)) for c in den], s)
    return (sp.Poly(s, s) * d + sp.Poly(q, s) * n).all_coeffs()


def _stable_independent(num, den, kd, kp, ki) -> bool:
    """numpy roots where every root is clearly off the imaginary axis, else the SymPy Routh
    array (derive.routh.routh_array, not the fast test numeric.sbl uses)."""
    c = np.trim_zeros(np.polyadd(np.polymul(den, [1.0, 0.0]), np.polymul(num, [kd, kp, ki])),
                      "f")
    r = np.roots(c)
    if np.min(np.abs(r.real)) > 1e-7 * max(1.0, float(np.max(np.abs(r)))):
        return bool(np.all(r.real < 0))
    coeffs = _delta_exact(num, den, kd, kp, ki)
    while coeffs and coeffs[0] == 0:
        return False  # a root through infinity
    return routh_array(coeffs).is_hurwitz()


def _drawn_distance(region, x, y) -> np.ndarray:
    """Distance from points to the drawn boundary in box units."""
    b = region.bbox
    sx, sy = b[1] - b[0], b[3] - b[2]
    best = np.full(np.shape(x), np.inf)
    px, py = np.asarray(x)[:, None] / sx, np.asarray(y)[:, None] / sy
    for ring in region.polygons:
        ax, ay = ring[:-1, 0] / sx, ring[:-1, 1] / sy
        vx, vy = ring[1:, 0] / sx - ax, ring[1:, 1] / sy - ay
        t = np.clip(((px - ax) * vx + (py - ay) * vy) / np.maximum(vx**2 + vy**2, 1e-300), 0, 1)
        best = np.minimum(best, np.hypot(px - ax - t * vx, py - ay - t * vy).min(axis=1))
    return best


def _scan_stable(num, den, kd, kp, ki_scale) -> bool:
    """Whether some Ki on a brute-force scan (0, +-geomspace over 18 decades around
    ``ki_scale`` and a fine linear grid over +-2 ``ki_scale``) stabilises at this Kp with a
    margin (every root's real part below -1e-12 of the largest root's size): numpy eigenvalues
    of the companion matrices."""
    g = np.geomspace(1e-12 * ki_scale, 1e6 * ki_scale, 3000)
    ki = np.concatenate([-g[::-1], [0.0], g, np.linspace(-2 * ki_scale, 2 * ki_scale, 8001)])
    base = np.polyadd(np.polymul(den, [1.0, 0.0]), np.polymul(num, [kd, kp, 0.0]))
    n = np.concatenate([np.zeros(base.size - len(num)), np.asarray(num, dtype=float)])
    rows = base[None, :] + ki[:, None] * n[None, :]
    rows = rows[:, np.flatnonzero(np.any(rows != 0, axis=0))[0]:]
    if rows.shape[1] < 2:
        return False
    ok = rows[:, 0] != 0
    m = rows.shape[1] - 1
    comp = np.zeros((rows.shape[0], m, m))
    comp[:, 0, :] = -rows[:, 1:] / np.where(ok, rows[:, 0], 1.0)[:, None]
    comp[:, np.arange(1, m), np.arange(m - 1)] = 1.0
    r = np.linalg.eigvals(comp)
    margin = 1e-12 * np.max(np.abs(r), axis=1)
    return bool(np.any(ok & np.all(r.real < -margin[:, None], axis=1)))


# --- the issue's examples ------------------------------------------------------------------
def test_issue_wedge_points_are_in_the_region():
    r = sbl.stable_region(*WEDGE, 0.0)
    for kp, ki in [(5.0, 10.0), (5.0, 103.0)]:
        assert sbl.is_stabilising(*WEDGE, kp, ki) and 0 < ki < 8 * (8 + kp)
        assert r.contains(kp, ki) and r.polygon_contains(kp, ki)
        lo, hi, klo, khi = r.bbox
        assert lo < kp < hi and klo < ki < khi
    for kp, ki in [(5.0, 104.0), (5.0, 105.0), (5.0, 0.0), (5.0, -1.0), (-8.5, 1.0)]:
        assert not sbl.is_stabilising(*WEDGE, kp, ki)
        assert not r.contains(kp, ki)
    assert not r.polygon_contains(5.0, 105.0) and not r.polygon_contains(5.0, -1.0)
    assert r.kp_intervals == [(-8.0, math.inf)] and not r.bounded
    assert r.clipped == [True] and len(r.polygons) == 1
    # the box from the locus: the apex (-8, 0) and the locus up to w_show = 2 * 6.83
    assert r.bbox[0] < -8.0 and r.bbox[3] < 2000.0


def test_issue_wedge_thin_near_its_apex():
    r = sbl.stable_region(*WEDGE, 0.0)
    for d in (1e-1, 1e-3, 1e-6, 1e-9):
        kp, ki = -8.0 + d, 4.0 * d  # half way up the wedge 0 < Ki < 8 d
        assert sbl.is_stabilising(*WEDGE, kp, ki) and r.contains(kp, ki)
        assert r.polygon_contains(kp, ki)
        assert not r.contains(kp, 9.0 * d) and not r.polygon_contains(kp, 9.0 * d)


@pytest.mark.parametrize("m", [0.5, 1.0, 2.0])
def test_kp_range_is_exact(m):
    num, den = [1.0], [m, 0.4, 4.0]
    r = sbl.stable_region(num, den, 0.0)
    assert r.kp_intervals == [(-4.0, math.inf)] and not r.bounded
    # Routh: s^3 m + 0.4 s^2 + (4 + Kp) s + Ki: 0 < Ki < 0.4 (4 + Kp)/m
    for kp in (-3.99, -3.0, 10.0):
        ki = 0.2 * (4 + kp) / m
        assert r.contains(kp, ki) and sbl.is_stabilising(num, den, kp, ki)
    assert not any(sbl.is_stabilising(num, den, -4.01, ki) for ki in (1e-6, 1e-3, 0.1))
    assert r.bbox[0] < -4.0


def test_tiny_region_gets_its_own_box():
    num = [1.0, 500.0]  # chapter 4, Example 1
    den = np.polymul(np.polymul([1.0, 0.0], [1.0, 0.0325]), [1.0, 2.57, 6.667]).tolist()
    r = sbl.stable_region(num, den, 0.0)
    assert r.bounded and len(r.kp_intervals) == 1
    lo, hi = r.kp_intervals[0]
    assert lo == 0.0 and 1e-3 < hi < 1.3e-3
    assert r.bbox[1] < 2e-3 and r.bbox[3] < 2e-5  # not the [-0.5, 0.5]^2 of a unit margin
    assert np.sum(r.rhp == 0) > 1000
    kp, ki = 0.5 * hi, 1e-7
    assert r.contains(kp, ki) == sbl.is_stabilising(num, den, kp, ki) is True


def test_grid_is_consistent_with_the_exact_test():
    r = sbl.stable_region(*WEDGE, 0.0, resolution=41)
    kk, ii = np.meshgrid(r.kp_axis, r.ki_axis)
    assert np.array_equal(r.rhp == 0, r.contains(kk, ii))


# --- random plants -------------------------------------------------------------------------
@st.composite
def plants(draw, conditioned: bool = False):
    """Order 1-4, real or complex poles (Re in [-4, 0.5]: mostly stable), 0..n zeros of either
    sign, a gain of either sign, Kd = 0 or in [-1, 2].  ``conditioned``: every pole's real part
    is 0 or at least 0.05 from the axis (poles within rounding of the axis make regions of
    width 1e-300 or 1e-17 that the exact test resolves and numpy's roots cannot)."""

    def real(lo, hi):
        x = draw(st.floats(lo, hi))
        return 0.0 if conditioned and abs(x) < 0.05 else x

    n = draw(st.integers(1, 4))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            re, im = real(-4.0, 0.5), draw(st.floats(0.1, 4.0))
            if conditioned and re == 0.0:
                re = -0.05
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(real(-5.0, 0.5))
    m = draw(st.integers(0, n))
    zeros = [draw(st.floats(0.3, 5.0)) * draw(st.sampled_from([-1, 1])) for _ in range(m)]
    k = draw(st.floats(0.3, 5.0)) * draw(st.sampled_from([-1, 1]))
    num = k * np.real(np.poly(zeros)) if zeros else np.array([k])
    den = np.real(np.poly(poles))
    kd = draw(st.sampled_from([0.0, 0.0, None]))
    if kd is None:  # |Kd| >= 1e-3: a Kd of 1e-250 puts a root near 1e250, beyond numpy's oracle
        kd = draw(st.floats(1e-3, 2.0)) * draw(st.sampled_from([-0.5, 1.0]))
    return num, den, kd


@settings(max_examples=30, deadline=None)
@given(plants(), st.integers(0, 2**32 - 1))
def test_region_is_the_exact_test(plant, seed):
    num, den, kd = plant
    r = sbl.stable_region(num, den, kd, resolution=121)
    rng = np.random.default_rng(seed)
    lo_p, hi_p, lo_i, hi_i = r.bbox
    x, y = rng.uniform(lo_p, hi_p, 250), rng.uniform(lo_i, hi_i, 250)
    near = np.flatnonzero(np.isfinite(r.kp) & np.isfinite(r.ki) & (r.kp > lo_p) & (r.kp < hi_p)
                          & (r.ki > lo_i) & (r.ki < hi_i))
    if near.size:  # points within about 0.3 % of the box from the locus
        pick = rng.choice(near, 100)
        x = np.r_[x, r.kp[pick] + rng.normal(0.0, 3e-3, 100) * (hi_p - lo_p)]
        y = np.r_[y, r.ki[pick] + rng.normal(0.0, 3e-3, 100) * (hi_i - lo_i)]
    exact = r.contains(x, y)
    for k in rng.choice(x.size, 40, replace=False):
        assert exact[k] == _stable_independent(num, den, kd, x[k], y[k])
    assert all(exact[k] == sbl.is_stabilising(num, den, x[k], y[k], kd) for k in range(0, 350, 7))
    inside = (x > lo_p) & (x < hi_p) & (y > lo_i) & (y < hi_i)
    drawn = r.polygon_contains(x, y)
    bad = np.flatnonzero((drawn != exact) & inside)
    tol = r.tolerance["relative"]
    if bad.size and tol < 1.0:  # 1: the whole box (rounding decides): no claim
        assert np.all(_drawn_distance(r, x[bad], y[bad]) <= tol)
    # the grid counts say stable where the exact test does (read off the cells: the same
    # tolerance)
    j, i = rng.integers(0, 121, 8), rng.integers(0, 121, 8)
    gx, gy = r.kp_axis[i], r.ki_axis[j]
    off = np.flatnonzero((r.rhp[j, i] == 0) != r.contains(gx, gy))
    if off.size and tol < 1.0:
        assert np.all(_drawn_distance(r, gx[off], gy[off]) <= tol)


@settings(max_examples=20, deadline=None)
@given(plants(conditioned=True))
def test_kp_range_against_a_brute_force_scan(plant):
    num, den, kd = plant
    r = sbl.stable_region(num, den, kd, resolution=41)
    scale = max(abs(r.bbox[2]), abs(r.bbox[3]), 1e-300)
    for lo, hi in r.kp_intervals:
        size = max(1.0, abs(lo) if math.isfinite(lo) else 0.0, abs(hi) if math.isfinite(hi)
                   else 0.0)
        a = lo + 0.01 * (hi - lo if math.isfinite(hi - lo) else size) if math.isfinite(lo) \
            else hi - size
        b = hi - 0.01 * (hi - lo if math.isfinite(hi - lo) else size) if math.isfinite(hi) \
            else lo + size
        for kp in {a, b, 0.5 * (a + b)}:
            assert _scan_stable(num, den, kd, kp, scale), (lo, hi, kp)
    ends = sorted({e for iv in r.kp_intervals for e in iv if math.isfinite(e)})
    for e in ends:
        for kp in (e - 0.01 * max(1.0, abs(e)), e + 0.01 * max(1.0, abs(e))):
            if not any(lo < kp < hi for lo, hi in r.kp_intervals):
                assert not _scan_stable(num, den, kd, kp, scale), (e, kp)
    if not r.kp_intervals:  # no stabilising Kp at all: a few Kp across the box
        for kp in np.linspace(r.bbox[0], r.bbox[1], 5):
            assert not _scan_stable(num, den, kd, kp, scale)
