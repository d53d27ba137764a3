"""Stability boundary locus (Section 2.7): derive.sbl (SymPy) and numeric.sbl.

- symbolic: the corrected boundary makes Delta(jw) vanish (numeric and symbolic plants); the
  printed (2.30)-(2.31) equal it at Kd = 0 only, off by Kd w^2 in Ki;
- numeric boundary == the SymPy boundary (rel 1e-9) and |Delta(jw)| = 0 on it (relative to the
  size of its terms, 1e-9);
- Example 3 (1/(s+1)^4, Kd = 0): the locus closes at w = 1, the region's area is the exact
  10/3 (integral of Ki dKp along the curve) within rel 1e-9 at any resolution (the areas follow
  the curves, not the chords), its Kp range is exactly (-1, 4) and its box the region's extent
  with 10 % margin;
- the root-count grid is consistent with the exact test, a half-plane region cut by a user box
  has the exact area, bad input is a one-line InputError (wmax range, box, resolution).
  The exactness of the regions on random plants: tests/test_sbl_exact.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import sbl as dsbl
from derive.errors import InputError
from numeric import sbl

EX3 = ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])


# --- symbolic ------------------------------------------------------------------------------
def test_example3_boundary_closed_form():
    b = dsbl.boundary_functions(*EX3)
    w, kd = dsbl.w, dsbl.Kd
    assert sp.expand(b["Kp"] - (-(w**4) + 6 * w**2 - 1)) == 0
    assert sp.expand(b["Ki"] - (4 * w**2 * (1 - w**2) + kd * w**2)) == 0
    assert dsbl.printed_discrepancy(*EX3) == {"Kp": 0, "Ki": kd * w**2}


@pytest.mark.parametrize("num, den", [
    (EX3[0], EX3[1]),
    ([10], [1, 87, 1970, 3600, 0]),            # Manutec robot (3.64): integrator
    ([2, -1, 3], [1, 2, 5]),                  # biproper, complex zeros
    ([1, -2], [1, 3, 3, 1]),                  # right-half-plane zero
    (sp.symbols("n1 n0"), [1, *sp.symbols("d2 d1 d0")]),   # general 3rd order, symbolic
    (sp.symbols("n2 n1 n0"), [1, *sp.symbols("d1 d0")]),   # general biproper 2nd order
])
def test_boundary_solves_delta_jw(num, den):
    assert dsbl.check_boundary(num, den)


def test_equations_2_28_2_29_are_delta_jw():
    re, im = dsbl.delta_jw(*EX3)
    e1, e2 = dsbl.equations(*EX3)
    assert sp.expand((e1.lhs - e1.rhs) - re) == 0
    assert sp.expand((e2.lhs - e2.rhs) - im) == 0


# --- numeric boundary ----------------------------------------------------------------------
@st.composite
def stable_plants(draw, max_order=4):
    """A random stable plant of order 2..4 (real or complex poles), proper, N(0) != 0."""
    n = draw(st.integers(2, max_order))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            re = draw(st.floats(-3.0, -0.2))
            im = draw(st.floats(0.1, 4.0))
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(draw(st.floats(-5.0, -0.2)))
    m = draw(st.integers(0, n))
    zeros = [draw(st.floats(0.3, 5.0)) * draw(st.sampled_from([-1, 1])) for _ in range(m)]
    k = draw(st.floats(0.3, 5.0)) * draw(st.sampled_from([-1, 1]))
    num = k * np.real(np.poly(zeros)) if zeros else np.array([k])
    den = np.real(np.poly(poles))
    return num, den


@settings(max_examples=30, deadline=None)
@given(stable_plants(), st.floats(-1.0, 2.0))
def test_numeric_boundary_is_the_sympy_one_and_zeroes_delta(plant, kd):
    num, den = plant
    w = np.linspace(0.0, 6.0, 61)
    kp, ki = sbl.boundary(num, den, kd, w)
    b = dsbl.boundary_functions(num.tolist(), den.tolist())
    fkp = sp.lambdify(dsbl.w, b["Kp"], "numpy")
    fki = sp.lambdify((dsbl.w, dsbl.Kd), b["Ki"], "numpy")
    np.testing.assert_allclose(kp[1:], fkp(w[1:]), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ki[1:], fki(w[1:], kd), rtol=1e-9, atol=1e-9)
    s = 1j * w
    N, D = np.polyval(num, s), np.polyval(den, s)
    terms = [s * D, kd * s**2 * N, kp * s * N, ki * N]
    delta = sum(terms)
    scale = sum(np.abs(t) for t in terms) + 1e-300
    assert np.all(np.abs(delta) <= 1e-9 * scale)
    # the printed (2.31) misses the boundary when Kd != 0
    if abs(kd) > 1e-3:
        kip = sp.lambdify(dsbl.w, dsbl.printed_boundary(num.tolist(), den.tolist())["Ki"])(w[1:])
        miss = np.abs(s[1:] * D[1:] + (kd * s[1:] ** 2 + kp[1:] * s[1:] + kip) * N[1:])
        assert np.max(miss / scale[1:]) > 1e-6


def test_ki_zero_line_is_part_of_the_boundary():
    for kp in (-0.5, 0.35, 3.5):
        assert not sbl.is_stabilising(*EX3, kp, -1e-3)
        assert sbl.is_stabilising(*EX3, kp, 1e-3)
    kp0, ki0 = sbl.boundary(*EX3, 0.0, [0.0])
    assert kp0[0] == -1.0 and ki0[0] == 0.0  # Kp(0) = -D(0)/N(0)


# --- the stable region ---------------------------------------------------------------------
def test_example3_region():
    r = sbl.stable_region(*EX3, 0.0)
    assert r.w_close == pytest.approx(1.0, rel=1e-9)
    assert r.area() == pytest.approx(10.0 / 3.0, rel=1e-9)
    assert sbl.stable_region(*EX3, 0.0, resolution=8).area() == pytest.approx(10 / 3, rel=1e-9)
    assert len(r.polygons) == 1 and not r.clipped[0]
    assert r.bounded and r.kp_intervals == [(-1.0, pytest.approx(4.0, rel=1e-12))]
    # the box is the region's closure (Kp in [-1, 4], Ki in [0, 1]) with a 10 % margin
    assert r.bbox == pytest.approx((-1.5, 4.5, -0.1, 1.1), rel=1e-9)
    assert r.tolerance["relative"] == pytest.approx(0.25 / 241)
    assert not r.contains(4.0, 0.0) and not r.contains(0.0, 0.0)  # on the boundary: marginal
    assert r.contains(0.35, 0.3) and sbl.is_stabilising(*EX3, 0.35, 0.3)
    assert not r.contains(0.35, 1.1) and not sbl.is_stabilising(*EX3, 0.35, 1.1)
    assert not r.contains(4.5, 0.1) and not r.contains(0.35, -0.05)
    assert r.to_json()["regions"][0]["area"] == pytest.approx(10.0 / 3.0, rel=1e-9)
    # the drawn polygon (chords of the curve) is within the tolerance: its area a little less
    assert 0 < 10 / 3 - sbl._rings_area(r.polygons) < 1e-3


def test_grid_counts_are_the_exact_verdicts():
    """rhp == 0 exactly where the exact test says stable; the counts are closed-loop root
    counts (numpy, away from the boundary)."""
    num, den, kd = [1.0, -2.0], [1.0, 3.0, 3.0, 1.0], -0.2
    r = sbl.stable_region(num, den, kd, resolution=61)
    rng = np.random.default_rng(5)
    for _ in range(60):
        j, i = rng.integers(0, 61, 2)
        kp, ki = r.kp_axis[i], r.ki_axis[j]
        assert (r.rhp[j, i] == 0) == bool(r.contains(kp, ki)) == sbl.is_stabilising(num, den,
                                                                                      kp, ki, kd)
        c = np.trim_zeros(sbl.characteristic(num, den, kp, ki, kd), "f")
        re = np.roots(c).real
        if np.min(np.abs(re)) > 1e-6:
            assert r.rhp[j, i] == int(np.sum(re >= 0))


def test_characteristic_polynomial_is_the_sympy_one():
    num, den = [2.0, -1.0], [1.0, 3.0, 0.5, 2.0]
    got = sbl.characteristic(num, den, 1.5, 0.25, 0.75)
    delta = dsbl.characteristic(num, den).subs({dsbl.Kp: 1.5, dsbl.Ki: 0.25, dsbl.Kd: 0.75})
    expected = [float(c) for c in sp.Poly(delta, dsbl.s).all_coeffs()]
    np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_unbounded_region_is_clipped_and_user_ranges():
    r = sbl.stable_region([1.0], [1.0, 1.0])  # s^2 + (1 + Kp) s + Ki: Kp > -1, Ki > 0
    assert r.w_close is None and r.clipped == [True]
    r = sbl.stable_region([1.0], [1.0, 1.0], kp_range=(-2, 2), ki_range=(-1, 1))
    assert r.bbox == (-2, 2, -1, 1)
    assert r.contains(0.0, 0.5) and not r.contains(-1.5, 0.5) and not r.contains(0.0, -0.5)
    assert r.area() == pytest.approx(3.0, rel=1e-12)  # (2 - (-1)) x 1, cut by the box
    assert not r.bounded and r.kp_intervals == [(-1.0, math.inf)]


def test_unstable_everywhere_gives_no_region():
    # G = -1/(s+1)^4 with Ki > 0 region of the Ex3 locus mirrored: no stable point in the box
    r = sbl.stable_region([1.0], [1.0, 4.0, 6.0, 4.0, 1.0], kd=0.0, kp_range=(10, 20),
                          ki_range=(5, 6))
    assert r.polygons == [] and not r.stable and not r.contains(15, 5.5)


@pytest.mark.parametrize("num, den, match", [
    ([1, 2, 3], [1, 2], "improper plant"),
    ([0.0], [1, 2], "zero polynomial"),
    ([1.0], [0, 0], "zero polynomial"),
    ([float("nan")], [1, 2], "non-finite"),
    ("1 2 x", [1, 2], "unknown name"),  # text goes through the safe parser
    ([[1, 2]], [1, 2], "list of coefficients"),
])
def test_bad_plants(num, den, match):
    with pytest.raises(InputError, match=match):
        sbl.stable_region(num, den)


def test_bad_options():
    with pytest.raises(InputError, match="resolution"):
        sbl.stable_region(*EX3, resolution=3)
    with pytest.raises(InputError, match="lo < hi"):
        sbl.stable_region(*EX3, kp_range=(1, 0))
    with pytest.raises(InputError, match="wmax must be positive"):
        sbl.stable_region(*EX3, wmax=-1)
    for w in (1e-320, 1e-200, 1e200):  # w or w^2 of the grid would not be a normal double
        with pytest.raises(InputError, match="wmax must be between 1e-150 and 1e"):
            sbl.stable_region(*EX3, wmax=w)
        with pytest.raises(InputError, match="wmax must be between"):
            sbl.frequency_grid(*EX3, wmax=w)
    with pytest.raises(InputError, match="too wide or too narrow"):
        sbl.stable_region(*EX3, kp_range=(-1e308, 1e308))
    with pytest.raises(InputError, match="resolution"):
        sbl.stable_region(*EX3, resolution=2.5)
    with pytest.raises(InputError, match="kd must be a finite"):
        sbl.stable_region(*EX3, kd=float("inf"))
    with pytest.raises(InputError, match="kp must be a finite"):
        sbl.is_stabilising(*EX3, float("nan"), 0.0)
