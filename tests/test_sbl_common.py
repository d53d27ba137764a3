"""numeric.sbl.common_stable_region: the intersection of the stable regions of several loops
(Section 5.5.1.3, Figures 5.14-5.15) and AffineLoop (the thesis's Kharitonov SBL polynomials).

- the per-loop root counts on the common grid are exactly those of numeric.sbl.stable_region on
  the same grid (one decomposition by all loops' boundaries changes no count);
- membership is exact: contains() is every loop's closed-loop stability (numpy roots, where
  they are farther than 1e-7 from the axis); the drawn common region agrees with it except
  within the stated tolerance (1/(4 resolution) of the box) of its drawn boundary, and so does
  each loop's own drawn region (hypothesis: families of 2-4 perturbed random plants, with
  zeros, mixed Kd);
- the common region lies inside each loop's own region; its area (exact: along the curves) is
  at most the smallest region's;
- the thesis's cart-loop Kharitonov polynomials s^3 + a Kd s^2 + b Kp s + c Ki (5.84)-(5.95):
  by Routh the common region is Kp > 0, 0 < Ki < min(a b / c) Kd Kp; its boundaries are
  straight lines, so the drawn area in a box is exact (rel 1e-9), and the thesis's PID1 gains
  (6.9964, 0.2), 0.2 above Ki = 0 and missed by a 121-point raster, are inside;
- an AffineLoop built from a plant has the plant's boundary (rel 1e-9) and region.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import sbl as dsbl
from derive.errors import InputError
from derive.parse import parse_plant
from numeric import sbl

EX3 = ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])
X1, Y1 = 4.7529, 7.1293  # b1 interval of (5.112), Kd1 = 5 (Figure 5.14)


def _rhp_sympy(loop_rows, kp, ki) -> int:
    """Independent right-half-plane root count (SymPy polynomial, numpy roots)."""
    s = sp.Symbol("s")
    b, p, i = (sp.Poly([sp.Float(c, 30) for c in r], s) for r in loop_rows)
    c = [float(x) for x in (b + sp.Float(kp, 30) * p + sp.Float(ki, 30) * i).all_coeffs()]
    return int(np.sum(np.roots(np.trim_zeros(c, "f")).real >= 0))


# --- one loop and batching -----------------------------------------------------------------
def test_one_plant_is_stable_region():
    c = sbl.common_stable_region([EX3])
    r = sbl.stable_region(*EX3)
    assert c.bbox == pytest.approx(r.bbox, rel=1e-12)
    assert np.array_equal(c.rhp[0], r.rhp)
    assert c.area() == pytest.approx(10.0 / 3.0, rel=1e-9)
    assert c.boundaries[0]["w_close"] == pytest.approx(1.0, rel=1e-9)


def test_mixed_degrees_match_stable_region_on_the_same_grid():
    plants = [EX3, ([1.0, -2.0], [1.0, 3.0, 3.0, 1.0]), ([2.0, 1.0, 3.0], [1.0, 2.0, 5.0]),
              ([10.0], [1.0, 87.0, 1970.0, 3600.0, 0.0])]
    kds = [0.0, -0.2, 0.5, 0.1]
    box = dict(kp_range=(-3.0, 4.0), ki_range=(-1.0, 2.0), resolution=61)
    c = sbl.common_stable_region(plants, kds, **box)
    for k, (plant, kd) in enumerate(zip(plants, kds, strict=True)):
        r = sbl.stable_region(*plant, kd, **box)
        assert np.array_equal(c.rhp[k], r.rhp), k
    assert np.array_equal(c.stable_grid, np.all([c.rhp[k] == 0 for k in range(4)], axis=0))
    # spot checks of the labels against an independent root count
    rng = np.random.default_rng(3)
    for _ in range(10):
        k, j, i = rng.integers(0, 4), rng.integers(0, 61), rng.integers(0, 61)
        n, d = sbl.plant_arrays(*plants[k])
        rows = sbl._plant_rows(n, d, kds[k])
        assert c.rhp[k, j, i] == _rhp_sympy(rows, c.kp_axis[i], c.ki_axis[j])


# --- random families: the region agrees with root counting ---------------------------------
@st.composite
def plant_families(draw):
    """2-4 plants: one random stable nominal plant (order 1-4, zeros allowed, proper) with its
    gain and poles perturbed by up to 20 % (an interval-plant family)."""
    n = draw(st.integers(1, 4))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            re, im = draw(st.floats(-3.0, -0.3)), draw(st.floats(0.1, 3.0))
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(draw(st.floats(-4.0, -0.3)))
    m = draw(st.integers(0, n))
    zeros = [draw(st.floats(0.5, 4.0)) * draw(st.sampled_from([-1, 1])) for _ in range(m)]
    k0 = draw(st.floats(0.5, 3.0)) * draw(st.sampled_from([-1, 1]))
    count = draw(st.integers(2, 4))
    plants = []
    for _ in range(count):
        g = k0 * (1 + draw(st.floats(-0.2, 0.2)))
        f = 1 + draw(st.floats(-0.2, 0.2))
        num = g * np.real(np.poly(zeros)) if zeros else np.array([g])
        plants.append((num, np.real(np.poly([p * f for p in poles]))))
    return plants


def _stable_by_np_roots(num, den, kd, x, y):
    """Closed-loop stability point by point: numpy.roots of s D + (Kd s^2 + Kp s + Ki) N,
    built here with numpy.polymul (independent of numeric.sbl); ``None`` where a root is within
    1e-7 (relative) of the imaginary axis (numpy cannot decide there)."""
    sd = np.polymul(den, [1.0, 0.0])
    out = []
    for kp, ki in zip(x, y, strict=True):
        c = np.trim_zeros(np.polyadd(sd, np.polymul(num, [kd, kp, ki])), "f")
        r = np.roots(c)
        if np.min(np.abs(r.real)) <= 1e-7 * max(1.0, float(np.max(np.abs(r)))):
            out.append(None)
        else:
            out.append(bool(np.all(r.real < 0)))
    return out


def _drawn_distance(rings, bbox, x, y):
    """Distance from points to the drawn boundary, in units of the box (x / width, y / height)."""
    sx, sy = bbox[1] - bbox[0], bbox[3] - bbox[2]
    best = np.full(np.shape(x), np.inf)
    for ring in rings:
        ax, ay = ring[:-1, 0] / sx, ring[:-1, 1] / sy
        vx, vy = ring[1:, 0] / sx - ax, ring[1:, 1] / sy - ay
        px, py = np.asarray(x)[:, None] / sx, np.asarray(y)[:, None] / sy
        t = np.clip(((px - ax) * vx + (py - ay) * vy) / np.maximum(vx**2 + vy**2, 1e-300), 0, 1)
        best = np.minimum(best, np.hypot(px - ax - t * vx, py - ay - t * vy).min(axis=1))
    return best


def _agree_within_tolerance(drawn, exact, rings, bbox, tol, x, y):
    bad = np.flatnonzero(drawn != exact)
    if bad.size:
        assert np.all(_drawn_distance(rings, bbox, x[bad], y[bad]) <= tol)


@settings(max_examples=20, deadline=None)
@given(plant_families(), st.sampled_from([0.0, 0.0, 0.3, 1.0]), st.booleans(),
       st.integers(0, 2**32 - 1))
def test_common_region_agrees_with_root_counting(plants, kd, per_plant_kd, seed):
    kds = [kd * (1 + 0.1 * k) for k in range(len(plants))] if per_plant_kd else [kd] * len(plants)
    c = sbl.common_stable_region(plants, kds if per_plant_kd else kd, resolution=121)
    rng = np.random.default_rng(seed)
    lo_p, hi_p, lo_i, hi_i = c.bbox
    x, y = rng.uniform(lo_p, hi_p, 150), rng.uniform(lo_i, hi_i, 150)
    stable_pts = np.argwhere(c.stable_grid)
    if stable_pts.size:  # also sample near the common region, where it matters
        pick = stable_pts[rng.integers(0, len(stable_pts), 100)]
        dx, dy = c.kp_axis[1] - c.kp_axis[0], c.ki_axis[1] - c.ki_axis[0]
        x = np.r_[x, c.kp_axis[pick[:, 1]] + rng.uniform(-3, 3, 100) * dx]
        y = np.r_[y, c.ki_axis[pick[:, 0]] + rng.uniform(-3, 3, 100) * dy]
    each = [_stable_by_np_roots(n, d, kdk, x, y) for (n, d), kdk in zip(plants, kds, strict=True)]
    exact_each = np.array([c.plant_contains(k, x, y) for k in range(len(plants))])
    exact = c.contains(x, y)
    assert np.array_equal(exact, exact_each.all(axis=0))
    for k in range(len(plants)):
        known = np.array([v is not None for v in each[k]])
        assert np.array_equal(exact_each[k][known], np.array(each[k], dtype=object)[known]
                              .astype(bool))
    # the drawings: exact except within the stated tolerance of the drawn boundary
    inside = (x > lo_p) & (x < hi_p) & (y > lo_i) & (y < hi_i)
    x, y, exact, exact_each = x[inside], y[inside], exact[inside], exact_each[:, inside]
    tol = c.tolerance["relative"]
    _agree_within_tolerance(c.polygon_contains(x, y), exact, c.polygons, c.bbox, tol, x, y)
    for k in range(len(plants)):
        own = c.plant_polygons(k)[0]
        _agree_within_tolerance(sbl._rings_contain(own, x, y), exact_each[k], own, c.bbox, tol,
                                x, y)


def test_intersection_inside_each_region_and_area():
    plants = [([g], np.poly([-1.0 * f, -2.0 * f, -3.0 * f]))
              for g in (1.0, 1.5) for f in (0.9, 1.1)]
    c = sbl.common_stable_region(plants, 0.2)
    areas = []
    for num, den in plants:
        r = sbl.stable_region(num, den, 0.2, kp_range=c.bbox[:2], ki_range=c.bbox[2:])
        areas.append(r.area())
        # vertices of the common outline, pulled 1 % towards its centroid, are in every region
        for ring in c.polygons:
            centre = ring[:-1].mean(axis=0)
            v = ring[:-1] + 0.01 * (centre - ring[:-1])
            assert r.contains(v[:, 0], v[:, 1]).all()
            assert all(sbl.is_stabilising(num, den, a, b, 0.2) for a, b in v[::7])
    assert 0.0 < c.area() <= min(areas) * (1 + 1e-9)
    assert len(c.polygons) == 1 and not any(c.clipped)


def test_disjoint_regions_give_no_common_region():
    # 1/(s+1) needs Ki > 0, -1/(s+1) needs Ki < 0: nothing stabilises both
    c = sbl.common_stable_region([([1.0], [1.0, 1.0]), ([-1.0], [1.0, 1.0])],
                                 kp_range=(-3, 3), ki_range=(-2, 2))
    assert c.polygons == [] and not c.stable and c.area() == 0.0
    assert not c.contains(0.0, 0.5) and not c.contains(0.0, -0.5)
    assert [bool(np.any(r == 0)) for r in c.rhp] == [True, True]
    assert c.plant_contains(0, 0.0, 0.5) and c.plant_contains(1, 0.0, -0.5)


# --- the thesis's Kharitonov SBL polynomials -----------------------------------------------
def _cart_loops(kd=5.0):
    """(5.84), (5.89), (5.92), (5.95): x/y on the Ki, Kp, Kd terms of s^3 + . s^2 + . s + ."""
    abc = [(Y1, X1, X1), (Y1, Y1, X1), (X1, X1, Y1), (X1, Y1, Y1)]
    return [sbl.AffineLoop([1.0, a * kd, 0.0, 0.0], [b, 0.0], [c], label=f"K_x^{k + 1}")
            for k, (a, b, c) in enumerate(abc)], abc


def test_kharitonov_cart_loops_exact_region():
    loops, abc = _cart_loops()
    c = sbl.common_stable_region(loops, kp_range=(-2.0, 20.0), ki_range=(-5.0, 50.0))
    slope = min(a * 5.0 * b / cc for a, b, cc in abc)  # Routh: a Kd b Kp > c Ki
    assert slope == pytest.approx(5.0 * X1**2 / Y1)  # "below K_x^3" (Figure 5.14)
    exact = 20.0 * 50.0 - 0.5 * 50.0 * (50.0 / slope)  # {0 < Ki < min(slope Kp, 50)}
    assert c.area() == pytest.approx(exact, rel=1e-9)  # straight boundaries: drawn exactly
    assert c.contains(6.9964, 0.2)  # the thesis's PID1 gains (Kd1 = 5) lie inside
    assert c.polygon_contains(6.9964, 0.2)
    # the default box: the region is the wedge 0 < Ki < slope Kp, unbounded, Kp > 0
    d = sbl.common_stable_region(loops)
    assert not d.bounded and d.kp_intervals == [(0.0, np.inf)]
    assert d.contains(6.9964, 0.2) and not d.contains(6.9964, -0.2)
    assert not c.contains(1.0, 20.0) and not c.contains(5.0, -1.0)
    # the thesis's Ki(w), Kp(w) formulas (5.87)/(5.88), (5.93)/(5.94) are these loops' loci
    w = np.linspace(0.1, 5.0, 50)
    kp, ki = loops[0].boundary(w)
    np.testing.assert_allclose(kp, w**2 / X1, rtol=1e-12)
    np.testing.assert_allclose(ki, Y1 * 5.0 * w**2 / X1, rtol=1e-12)
    kp, ki = loops[2].boundary(w)
    np.testing.assert_allclose(kp, w**2 / X1, rtol=1e-12)
    np.testing.assert_allclose(ki, X1 * 5.0 * w**2 / Y1, rtol=1e-12)
    for k, lp in enumerate(loops):
        a, b, cc = abc[k]
        for kp, ki in [(6.9964, 0.2), (1.0, 20.0), (10.0, 40.0)]:
            truth = kp > 0 and 0 < ki < a * 5.0 * b * kp / cc
            assert bool(c.plant_contains(k, kp, ki)) == truth
            assert (_rhp_sympy(lp.rows, kp, ki) == 0) == truth


def test_affine_loop_from_a_plant_is_the_plant():
    num, den, kd = [2.0, -1.0], [1.0, 3.0, 0.5, 2.0], 0.75
    n, d = sbl.plant_arrays(num, den)
    base = np.polyadd(np.polymul(d, [1.0, 0.0]), kd * np.polymul(n, [1.0, 0.0, 0.0]))
    loop = sbl.AffineLoop(base, np.polymul(n, [1.0, 0.0]), n)
    w = np.linspace(0.05, 6.0, 120)
    kp_a, ki_a = loop.boundary(w)
    kp_p, ki_p = sbl.boundary(num, den, kd, w)
    np.testing.assert_allclose(kp_a, kp_p, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ki_a, ki_p, rtol=1e-9, atol=1e-12)
    assert loop.closing_frequency() == pytest.approx(sbl.closing_frequency(num, den, kd), rel=1e-9)
    # the boundary zeroes Delta(jw) (SymPy polynomial, independent of the numpy code)
    delta = dsbl.characteristic(num, den).subs(dsbl.Kd, kd)
    for wk, a, b in zip(w[::20], kp_a[::20], ki_a[::20], strict=True):
        val = complex(delta.subs({dsbl.Kp: a, dsbl.Ki: b, dsbl.s: sp.I * wk}).evalf())
        assert abs(val) <= 1e-9 * max(1.0, abs(a), abs(b)) * (1 + wk) ** 4
    box = dict(kp_range=(-3.0, 3.0), ki_range=(-2.0, 2.0), resolution=81)
    ca = sbl.common_stable_region([loop], **box)
    cp = sbl.common_stable_region([(num, den)], kd, **box)
    assert np.array_equal(ca.rhp, cp.rhp)


def test_plant_objects_json_and_decimation():
    plants = [parse_plant("1", "(s+1)^4"), parse_plant("1.2", "(s+1)^4")]
    c = sbl.common_stable_region(plants, 0.0)
    j = c.to_json(max_points=300)
    text = json.dumps(j, allow_nan=False)
    assert json.loads(text)["loops"][1]["num"] == [1.2]
    assert all(len(b["w"]) <= 300 and len(b["kp"]) == len(b["w"]) for b in j["boundaries"])
    assert j["boundaries"][0]["w"][0] == 0.0 and j["boundaries"][0]["w"][-1] == pytest.approx(1.0)
    assert len(j["regions"]) == 1 and j["regions"][0]["area"] == pytest.approx(c.area())
    # 1.2/(s+1)^4 scales the Ex3 locus by 1/1.2 (Kp + 1/1.2 ... ): its region is the smaller one
    assert c.area() == pytest.approx(10.0 / 3.0 / 1.2**2, rel=1e-9)
    w, kp, ki = sbl.decimate(np.arange(10.0), np.arange(10.0), np.arange(10.0), 4)
    assert w.tolist() == [0.0, 3.0, 6.0, 9.0] and kp.tolist() == w.tolist()


@pytest.mark.parametrize("plants, kw, match", [
    ([], {}, "1..64 entries"),
    ("1 2", {}, "list of"),
    ([EX3] * 65, {}, "1..64 entries"),
    ([[1.0]], {}, r"plants\[0\] must be"),
    ([([1, 2, 3], [1, 2])], {}, "improper plant"),
    ([([0.0], [1, 2])], {}, "zero polynomial"),
    ([EX3, EX3], {"kd": [0.0]}, "kd has 1 entries but there are 2"),
    ([EX3], {"kd": float("nan")}, "kd must be a finite"),
    ([EX3], {"wmax": 0.0}, "wmax must be positive"),
    ([EX3], {"resolution": 4}, "resolution"),
    ([EX3], {"kp_range": (1, 0)}, "lo < hi"),
])
def test_bad_input(plants, kw, match):
    with pytest.raises(InputError, match=match):
        sbl.common_stable_region(plants, **kw)


def test_bad_affine_loops():
    with pytest.raises(InputError, match="nonzero kp_row or ki_row"):
        sbl.AffineLoop([1, 2], [0], [0])
    with pytest.raises(InputError, match="degree >= 1"):
        sbl.AffineLoop([1], [0], [1])
    with pytest.raises(InputError, match="non-finite"):
        sbl.AffineLoop([1, float("inf")], [1, 0], [1])
