"""Benchmarks of derive.routh (pytest-benchmark; no timed assertions).

Run: ``make bench`` or ``pytest benchmarks/bench_routh.py --benchmark-only
-o python_files='bench_*.py'``.

- ``many_symbols``: the fraction-free array of SymPy's slow-table quartic (its issue 28010,
  coefficients rational functions of 24 symbols; target of issue 10: under a second, it did not
  finish in 30 s with the gcd-at-every-step array), and the same with five further symbols;
- ``one_parameter``: :func:`derive.routh.routh_analysis` (array, critical values, exact
  intervals) of a degree-8 family, the size the command line handles;
- ``root_counts``: exact counts of a degree-12 polynomial with repeated imaginary-axis roots,
  a mirrored quadruple and a zero pivot.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import sympy

from derive.routh import root_counts, routh_analysis, routh_array

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_routh_axis import sympy_issue_28010_polynomial  # noqa: E402

S, K = sympy.symbols("s K")


@pytest.mark.parametrize("extra", [0, 5], ids=["24_symbols", "29_symbols"])
def test_bench_many_symbols(benchmark, extra):
    expr = sympy_issue_28010_polynomial()
    if extra:
        e = sympy.symbols(f"e1:{extra + 1}")
        expr += e[0] * S**3 + e[1] * e[2] * S**2 + e[3] * S + e[4]
    arr = benchmark(routh_array, expr, S)
    assert arr.degree == 4 and arr.regular


def test_bench_one_parameter(benchmark):
    p = sympy.expand((S + 1) ** 6 * (S**2 + S + 2) + K * (S**3 + 2 * S + 1) + K**2 * S)
    res = benchmark(routh_analysis, p, K, S)
    assert res.array.degree == 8


def test_bench_root_counts(benchmark):
    p = sympy.expand((S**2 + 1) ** 2 * (S**4 + 1) * (S + 1) * (S**3 + 2 * S + 3))
    coeffs = sympy.Poly(p, S).all_coeffs()
    rc = benchmark(root_counts, coeffs)
    assert (rc.rhp, rc.lhp, rc.imaginary_axis) == (4, 4, 4)
