"""numeric.ensemble: the statistics and the note of a rounding-sensitive cell (hand cases)."""

import math

import pytest

from numeric import ensemble


def test_stats_over_bounded_runs():
    st = ensemble.stats([3.0, None, 1.0, 2.0, None])
    assert st == {"n": 5, "diverged": 2, "fraction": 0.4, "min": 1.0, "median": 2.0, "max": 3.0}
    every = ensemble.stats([None, None])
    assert every["fraction"] == 1.0 and every["median"] == math.inf
    assert math.isnan(ensemble.stats([])["fraction"])


def test_verdict_and_perturbations():
    st = ensemble.stats([1.0, 2.0, None])
    assert [ensemble.verdict(st, v) for v in (0.5, 1.0, 1.5, 2.0, 3.0)] == [
        "below", "inside", "inside", "inside", "above"]
    assert ensemble.verdict(ensemble.stats([None]), 1.0) == "all diverge"
    assert ensemble.perturbations(2) == [-2, -1, 0, 1, 2]
    with pytest.raises(ValueError):
        ensemble.perturbations(-1)


def test_describe_says_the_fates_and_the_range():
    kw = {"runs_of": "the law", "who": "k = -1..1", "diverged": "rule", "q": "ISE", "sig": "x"}
    some = ensemble.describe(ensemble.stats([1.0, None, 2.0]), prefix="sensitive", **kw)
    assert some == ("sensitive: both fates occur; ensemble of the law: 1 of 3 runs (k = -1..1) "
                    "diverge (rule); the bounded runs give ISE x in [1, 2] (median 1.5: the "
                    "regenerated value)")
    none = ensemble.describe(ensemble.stats([1.0, 2.0]), **kw)
    assert none.startswith("ensemble of the law: 0 of 2 runs") and "both fates" not in none
    every = ensemble.describe(ensemble.stats([None]), unbounded=" (k = 0: diverged at 1 s)", **kw)
    assert every.endswith("diverge (rule); the index is unbounded (k = 0: diverged at 1 s)")
