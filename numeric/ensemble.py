"""Statistics of a rounding-sensitive result over an ensemble of runs (issue 11 item 7).

The raw adaptive law of Sections 5.5.2/5.5.3 divides by ``di/dt`` (the ratio-of-rates rule,
(4.8)/(5.160)): near its zero crossings one update can be arbitrarily large, so whether a run
diverges, and the index of a bounded run, depend on floating-point rounding.  Such a result is
reported as a statistic over runs from tiny perturbations of the initial state (and the noise
seeds): how many diverge, and min / median / max of the index over the bounded ones.  Our own
code (a few lines of numpy); the runs themselves come from :mod:`numeric.adaptive`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = ["describe", "perturbations", "stats", "verdict"]


def perturbations(k_max: int) -> list[int]:
    """The perturbation multipliers ``k = -K..K`` of an ensemble (θ(0) + k·step).

    Parameters
    ----------
    k_max : int
        The largest multiplier ``K``.

    Examples
    --------
    >>> perturbations(2)
    [-2, -1, 0, 1, 2]
    """
    k_max = int(k_max)
    if k_max < 0:
        raise ValueError(f"k_max must be >= 0, got {k_max}")
    return list(range(-k_max, k_max + 1))


def stats(values: Iterable[float | None]) -> dict:
    """``{"n", "diverged", "fraction", "min", "median", "max"}`` of one cell: ``values`` holds
    one index per run, ``None`` for a run that diverged.  The statistics run over the bounded
    runs; all ``inf`` when every run diverged (``fraction`` 1; ``nan`` for no runs).

    Parameters
    ----------
    values : iterable of float or None
        One index per run, ``None`` for a diverged run.

    Examples
    --------
    >>> stats([1.0, 2.0, None, 4.0])
    {'n': 4, 'diverged': 1, 'fraction': 0.25, 'min': 1.0, 'median': 2.0, 'max': 4.0}
    """
    vals = list(values)
    fin = np.array([v for v in vals if v is not None], float)
    n = len(vals)
    nd = n - fin.size
    if not fin.size:
        return {"n": n, "diverged": nd, "fraction": 1.0 if n else math.nan,
                "min": math.inf, "median": math.inf, "max": math.inf}
    return {"n": n, "diverged": nd, "fraction": nd / n, "min": float(fin.min()),
            "median": float(np.median(fin)), "max": float(fin.max())}


def verdict(st: dict, printed: float) -> str:
    """Where a printed value lies against the ensemble ``st`` (:func:`stats`): ``"all
    diverge"``, ``"inside"`` ([min, max] of the bounded runs), ``"below"`` or ``"above"``.

    Parameters
    ----------
    st : dict
        The ensemble's statistics (:func:`stats`).
    printed : float
        The printed value.

    Examples
    --------
    >>> verdict(stats([1.0, 2.0, None, 4.0]), 3.0)
    'inside'
    """
    if st["diverged"] == st["n"]:
        return "all diverge"
    if st["min"] <= printed <= st["max"]:
        return "inside"
    return "below" if printed < st["min"] else "above"


def describe(st: dict, *, runs_of: str, who: str, diverged: str, q: str, sig: str,
             prefix: str = "rounding-sensitive", unbounded: str = "") -> str:
    """The note of one ensemble cell (:func:`stats` ``st``): how many of the runs of
    ``runs_of`` (``who``: which perturbations and seeds) diverge (``diverged``: the rule), the
    range and median of index ``q`` of signal ``sig`` over the bounded ones; ``prefix`` leads a
    cell where both fates occur, ``unbounded`` follows "the index is unbounded".

    Parameters
    ----------
    st : dict
        The cell's statistics (:func:`stats`).
    runs_of : str
        What the runs are of (a table's name).
    who : str
        Which perturbations and seeds.
    diverged : str
        The divergence rule.
    q : str
        The index's name.
    sig : str
        The signal's name.
    prefix : str, optional
        The words leading a cell where both fates occur.
    unbounded : str, optional
        The words following "the index is unbounded".
    """
    head = (f"ensemble of {runs_of}: {st['diverged']} of {st['n']} runs ({who}) diverge "
            f"({diverged})")
    if 0 < st["diverged"] < st["n"]:
        head = f"{prefix}: both fates occur; " + head
    if st["diverged"] == st["n"]:
        return head + "; the index is unbounded" + unbounded
    return (head + f"; the bounded runs give {q} {sig} in [{st['min']:.5g}, {st['max']:.5g}] "
            f"(median {st['median']:.5g}: the regenerated value)")
