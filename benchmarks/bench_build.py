"""Wall time of ``pidkit build --only ch3`` through the pipeline API: cold and warm cache.

Cold: a fresh build folder every round (no study or figure cache, and no generated code: the
build puts the code of :mod:`derive.codegen` under ``<build folder>/gen``, so it is regenerated),
with ``jobs 1`` (one process) and with the default of ``pidkit build`` (the usable cores: the
studies and the figures in a process pool).
Warm: every study and figure comes from the cache; what remains is hashing the sources,
assessing the claims and writing the report.  Skips when no ch3 study is registered.

    make bench        # or: .venv/bin/python -m pytest benchmarks/bench_build.py --benchmark-only
"""

from __future__ import annotations

import itertools

import pytest

from reports import pipeline


@pytest.fixture(scope="module")
def ch3():
    registry, _ = pipeline.discover()
    if not registry.get("ch3"):
        pytest.skip("no ch3 study is registered yet")
    return registry


def test_build_ch3_cold(benchmark, ch3, tmp_path):
    counter = itertools.count()

    def setup():
        return (), {"chapters": ["ch3"], "out": tmp_path / f"cold-{next(counter)}",
                    "registry": ch3, "jobs": 1}

    result = benchmark.pedantic(pipeline.build, setup=setup, rounds=3, iterations=1)
    assert result.cache_hits == 0
    assert result.summary["n_claims"] > 0


def test_build_ch3_cold_default_jobs(benchmark, ch3, tmp_path):
    counter = itertools.count()

    def setup():
        return (), {"chapters": ["ch3"], "out": tmp_path / f"cold-{next(counter)}",
                    "registry": ch3, "jobs": None}

    result = benchmark.pedantic(pipeline.build, setup=setup, rounds=3, iterations=1)
    assert result.cache_hits == 0
    assert result.summary["n_claims"] > 0


def test_build_ch3_warm(benchmark, ch3, tmp_path):
    out = tmp_path / "warm"
    pipeline.build(chapters=["ch3"], out=out, registry=ch3)
    result = benchmark.pedantic(pipeline.build, kwargs={"chapters": ["ch3"], "out": out,
                                                        "registry": ch3},
                                rounds=5, iterations=1)
    assert result.cache_hits == result.studies - len(result.crashed)  # crashes are not cached
