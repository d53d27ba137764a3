"""Benchmarks of numeric.adaptive (pytest-benchmark; no timed assertions).

Run: ``pytest benchmarks/bench_adaptive.py --benchmark-only``.

Issue 15's target is the adaptive simulator within 2x of :func:`numeric.simulate.simulate` per
sample, batched over cases.  Each SISO benchmark therefore also times ``numeric.simulate`` on
the same plant, the first candidate, the same grid, batch size and input disturbance (best of
a few runs in the same process) and records in ``extra_info``: ``adaptive_us_per_sample``,
``simulate_us_per_sample`` and their ``ratio`` (the adaptive time is the benchmark's minimum).
The ensemble benchmark is the batch of Table 5.12 (75 runs of the raw law on the CIPS, 1 ms
updates; its cost depends on how far the weights of the diverging runs grow: squarings of
their exponentials).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from numeric.adaptive import band_limited_white_noise, simulate_adaptive
from numeric.simulate import PID, simulate

PLANT = ([1.0], [1.0, 3.0, 2.0])
CANDS = [PID(1.0, 0.5, 0.1, N=100), PID(2.0, 1.0, 0.0), PID(0.5, 0.2, 0.05, N=100)]


@pytest.fixture(scope="module")
def grid():
    return np.linspace(0.0, 10.0, 10_001)  # 10 s at the thesis's 1 ms update


def _best(fn, rounds: int = 3) -> float:
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _ratio(benchmark, grid, B: int, d) -> None:
    """The per-sample comparison with numeric.simulate on the same loop data, in extra_info."""
    if benchmark.stats is None:  # --benchmark-disable
        return
    sim = _best(lambda: simulate([PLANT] * B, [CANDS[0]] * B, grid, input_disturbance=d))
    ada = benchmark.stats.stats.min
    benchmark.extra_info["adaptive_us_per_sample"] = round(ada / grid.size * 1e6, 2)
    benchmark.extra_info["simulate_us_per_sample"] = round(sim / grid.size * 1e6, 2)
    benchmark.extra_info["ratio"] = round(ada / sim, 2)


@pytest.mark.parametrize("B", [1, 16, 64])
@pytest.mark.parametrize("policy", ["raw", "modified"])
def test_bench_adaptive_10s(benchmark, grid, B, policy):
    d = np.stack([band_limited_white_noise(grid, 0.01, 1e-3, s) for s in range(B)])
    res = benchmark.pedantic(simulate_adaptive, args=(PLANT, CANDS, grid),
                             kwargs=dict(alpha=1.0, policy=policy, clip=(-10.0, 10.0),
                                         input_disturbance=d), rounds=3, iterations=1)
    assert res.w.shape == (B, 3, grid.size)
    _ratio(benchmark, grid, B, d)


def test_bench_adaptive_cips_10s(benchmark, grid):
    from numeric.adaptive import simulate_adaptive_cips

    C1, C2 = PID(43.3, 33.796, 2.254), PID(120.9, 247.43, 10.0)
    res = benchmark(simulate_adaptive_cips, C1, C2, grid, alpha=1.0, clip=(0.5, 2.0),
                    noise=dict(power=0.01, sample_time=1e-3, seeds=list(range(8))))
    assert res.y.shape == (8, 2, grid.size)


def test_bench_table_5_12_ensemble(benchmark):
    """The raw-law ensemble of Table 5.12 (reports.studies.ch5_adaptive.run_ensemble's batch)."""
    import copy

    from reports.studies import ch5_adaptive as ad

    s = copy.deepcopy(ad.adaptive_cips.spec.settings)
    ens = benchmark.pedantic(ad.run_ensemble, args=(s,), rounds=1, iterations=1)
    benchmark.extra_info["runs"] = sum(len(v) for v in ens.values())
    if benchmark.stats is not None:
        nt = ad._grid(ad._v(s, "horizon"), ad._v(s, "dt")).size
        benchmark.extra_info["us_per_sample"] = round(benchmark.stats.stats.min / nt * 1e6, 1)
