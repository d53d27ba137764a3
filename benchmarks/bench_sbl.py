"""Benchmarks for the stability boundary locus regions (run: ``make bench`` or
``pytest benchmarks/bench_sbl.py --benchmark-only``).

- one plant: Example 3 (a bounded region), the issue's wedge 1/(s^2+8s+8) (unbounded), the
  Manutec robot (integrator, Kd = 0.1), at the default resolution (241);
- the common region of the thesis's four Kharitonov cart-loop polynomials (Figure 5.14 box);
- membership: the exact Routh test at 1000 points (contains) against the drawing's ray casting.
"""

import numpy as np
import pytest

from numeric import sbl

PLANTS = {
    "ex3": ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0], 0.0),
    "wedge": ([1.0], [1.0, 8.0, 8.0], 0.0),
    "manutec": ([10.0], [1.0, 87.0, 1970.0, 3600.0, 0.0], 0.1),
}
X1, Y1 = 4.7529, 7.1293


@pytest.mark.parametrize("name", list(PLANTS))
def test_stable_region(benchmark, name):
    r = benchmark(sbl.stable_region, *PLANTS[name])
    assert r.polygons


def test_common_region_kharitonov(benchmark):
    abc = [(Y1, X1, X1), (Y1, Y1, X1), (X1, X1, Y1), (X1, Y1, Y1)]
    loops = [sbl.AffineLoop([1.0, a * 5.0, 0.0, 0.0], [b, 0.0], [c]) for a, b, c in abc]
    c = benchmark(sbl.common_stable_region, loops, kp_range=(-1.0, 12.0),
                  ki_range=(-10.0, 150.0), resolution=121)
    assert c.contains(6.9964, 0.2)


@pytest.mark.parametrize("how", ["exact", "drawing"])
def test_membership_1000_points(benchmark, how):
    r = sbl.stable_region(*PLANTS["ex3"])
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1.5, 4.5, 1000), rng.uniform(-0.1, 1.1, 1000)
    f = r.contains if how == "exact" else r.polygon_contains
    out = benchmark(f, x, y)
    assert out.shape == (1000,)
