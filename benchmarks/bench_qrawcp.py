"""Benchmarks for the QRAWCP design (run: ``make bench`` or
``pytest benchmarks/bench_qrawcp.py --benchmark-only``).

- cold: symbolic matching + CSE code generation + file write/import + LQR (all caches cleared,
  fresh generated-code folder);
- warm: the same design with the generated function cached in memory;
- batch: many random plants through :func:`numeric.qrawcp.design` one by one, and the matched
  gains of a whole batch in one vectorised call of the generated function.
"""

import numpy as np
import pytest

from derive import codegen
from derive import qrawcp as dq
from numeric import qrawcp as nq
from numeric.lqr import canonical_form, lqr

EX3 = ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])


def _random_plants(count, n, seed=0):
    rng = np.random.default_rng(seed)
    return [np.real(np.poly(-rng.uniform(0.1, 10.0, size=n))) for _ in range(count)]


def _clear_caches():
    nq.gain_function.cache_clear()
    nq.matching_record.cache_clear()
    dq._matching.cache_clear()
    codegen.clear_memory_cache()


def test_design_cold(benchmark, tmp_path, monkeypatch):
    counter = iter(range(10**6))

    def setup():
        monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / f"gen{next(counter)}"))
        _clear_caches()

    benchmark.pedantic(nq.design, args=EX3, kwargs={"lam_rule": "s3"}, setup=setup,
                       rounds=5, iterations=1)


def test_design_warm(benchmark):
    nq.design(*EX3, lam_rule="s3")
    result = benchmark(nq.design, *EX3, lam_rule="s3")
    assert result.matched == [0, 1, 2, 3]


@pytest.mark.parametrize("n", [2, 4, 6])
def test_design_batch_loop(benchmark, n):
    plants = _random_plants(200, n)
    rule = "value:-2"

    def run():
        return [nq.design([1.0], den, lam_rule=rule) for den in plants]

    out = benchmark(run)
    assert len(out) == 200


@pytest.mark.parametrize("n", [4])
def test_gains_vectorised_batch(benchmark, n):
    """LQR per plant (scipy) + one broadcast call of the generated gain formulas."""
    plants = _random_plants(2000, n)
    f = nq.gain_function(n, "s3", False)

    def run():
        a = np.empty((len(plants), n))
        c = np.empty_like(a)
        for i, den in enumerate(plants):
            A, B = canonical_form(den)
            a[i] = den[::-1][:n]
            c[i] = a[i] + lqr(A, B, np.eye(n), 1.0).K[0]
        return f(*a.T, *c.T, 1.0, 0.0, 0.0, 0.0)

    out = benchmark(run)
    assert out["Kp"].shape == (2000,)


def test_gains_only_vectorised(benchmark):
    """The generated formulas alone on 10^5 (a, c) sets: broadcasting, no Python loop."""
    n = 4
    rng = np.random.default_rng(1)
    a = rng.uniform(0.1, 10, size=(n, 100_000))
    c = a + rng.uniform(0.1, 1, size=(n, 100_000))
    f = nq.gain_function(n, "s3", False)
    out = benchmark(f, *a, *c, 1.0, 0.0, 0.0, 0.0)
    assert out["L"].shape == (100_000,)
