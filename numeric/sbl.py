"""Stability boundary locus in the (Kp, Ki) plane for a fixed Kd: thesis Section 2.7.

- :func:`boundary`: the boundary ``Kp(w), Ki(w)`` (vectorised), in the simplified form derived
  in :mod:`derive.sbl` (``Kp = -(w^2 Do No + De Ne)/|N|^2``,
  ``Ki = w^2 (Do Ne - De No)/|N|^2 + Kd w^2``; ERRATA: the printed (2.30)-(2.31) lack the
  ``Kd`` terms), evaluated with numpy from the even/odd coefficient split (2.23).
- :func:`is_stabilising` and the regions' ``contains``: **exact** membership.  The closed-loop
  polynomial ``Delta(s) = s D + (Kd s^2 + Kp s + Ki) N`` is formed in rational arithmetic from the
  floats' exact binary values and tested by Routh's first column
  (:func:`derive.routh.hurwitz_rational`, the test shared with the Kharitonov code).  A vanishing
  leading coefficient (a root through infinity: the loop is not well posed) is not stabilising.
- :func:`stable_region`: the stable region(s) as polygons, built from the boundary curves rather
  than a raster (the thesis's test points T1, T2, T3, done once per cell of the plane).  The
  boundaries of the stable set are the locus ``(Kp(w), Ki(w))`` for ``w > 0`` (a root at
  ``jw``), the line ``Delta(0) = 0`` (``Ki = 0`` for a plant: a real root at ``s = 0``) and the
  line where the leading coefficient vanishes (a root through infinity; ``Kp = -d_n/n_n`` for a
  biproper plant with ``Kd = 0``).  The locus is split at its turning points in ``Kp`` (roots of
  ``dKp/dv``, ``v = w^2``) and at its poles (``N(jw) = 0``) into pieces that are graphs
  ``Ki = f(Kp)``; with the lines these cut the plane by a *vertical decomposition*: between two
  consecutive critical ``Kp`` values (piece ends, crossings of the pieces and lines with each
  other, vertical lines) no two boundaries cross, so every cell between two consecutive
  boundaries has one label, which the exact test gives at one interior point.  The polygons are
  the stable cells glued together; their edges are the boundary pieces sampled adaptively, so a
  thin wedge is drawn however thin.  ``tolerance``: the drawing is within ``1/(4 resolution)``
  of the box of the true boundary (the chord error), or within 4 times the locus's own rounding
  bound where that is larger (a box at the scale of the rounding of ``Kp(w)``, ``Ki(w)``).
  Own code (vertical decomposition, ring tracing): no library for it is in the project.
- The plot box is chosen from the locus: the extent of the closure of the stable region with a
  10 % margin; if the stable region is unbounded (``bounded`` is False) its finite corners and the
  locus up to a frequency ``w_show`` (twice the largest plant root or locus feature frequency).
  ``kp_intervals`` is the exact range of ``Kp`` for which some ``Ki`` stabilises (the union of
  the decomposition's slabs holding a stable cell), not a grid step.
- :func:`common_stable_region`: the intersection of the stable regions of several loops (the
  four Kharitonov plants of one CIPS loop, Section 5.5.1.3, Figures 5.14-5.15: "the
  intersection region K^1 n K^2 n K^3 n K^4 is selected"): one decomposition by every loop's
  boundaries, a cell is in the common region when every loop is stable at its test point.  A
  "plant" may also be an :class:`AffineLoop`, a characteristic polynomial
  ``Delta(s) = B(s) + Kp P(s) + Ki I(s)`` given directly (the thesis's Kharitonov SBL
  polynomials (5.84)-(5.109) put different interval ends on the ``Kp``, ``Ki`` and ``Kd`` terms).
- A grid of right-half-plane root counts (``rhp``, for figures and the chapter-4 centroid pick)
  is read off the cells (numpy root count at each cell's test point, made consistent with the
  exact verdict), points on a boundary counted directly.

Plants: every function that takes one takes any form :func:`numeric.plant_input.as_num_den`
accepts, all converted there (one conversion): ``num, den`` coefficient lists (highest power
first) or strings for the safe parser (``"1 12 20.02 0"``, ``"(s+1)^4"``), a SISO continuous-time
python-control ``TransferFunction`` or ``StateSpace``, or a plant object with ``as_floats()``
(:class:`derive.parse.Plant`, a plant file :class:`numeric.plant.PlantFile`: its nominal plant);
any proper plant, a static gain included.  With a plant object, ``den`` is left out and the
remaining arguments are passed by keyword (``is_stabilising(G, kp=1.0, ki=0.5)``); the
positional ``(num, den, ...)`` calls are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from derive.errors import InputError, NumericalError
from derive.routh import hurwitz_rational
from numeric.plant_input import as_num_den, is_plant
from numeric.validate import coefficients, finite

__all__ = [
    "DEFAULT_RESOLUTION", "DEFAULT_SAMPLES", "MAX_PLANTS", "ROUNDING_SAFETY", "SNAP",
    "WMAX_LIMITS", "AffineLoop", "CommonSBLRegion", "SBLRegion", "batch_roots", "boundary",
    "characteristic", "closed_loop_point", "closing_frequency", "common_stable_region",
    "decimate", "frequency_grid", "is_stabilising", "nan_to_none", "plant_arrays", "rhp_count",
    "spectral_abscissa", "stable_region", "validate_wmax",
]

DEFAULT_RESOLUTION = 241
DEFAULT_SAMPLES = 2001
_CHUNK_ENTRIES = 4_000_000  # companion-matrix entries per eigvals call (32 MB)
MAX_PLANTS = 64
#: ``wmax`` range: ``w`` and ``w^2`` of the sampled locus stay normal double-precision numbers.
WMAX_LIMITS = (1e-150, 1e150)
#: Relative distance (to the box, or to the locus's size) under which two boundary values at one
#: ``Kp`` are one point; cells thinner than this are not drawn.
SNAP = 1e-9
#: The drawing tolerance is at least this multiple of the locus's rounding-error bound (in box
#: units), for loci computed with cancellation at the box's scale.
ROUNDING_SAFETY = 4.0
_EPS = float(np.finfo(float).eps)
_NO_FLOAT = (
    "the coefficients span too many orders of magnitude: the stability boundary is not "
    "representable in double precision"
)


# --- input ---------------------------------------------------------------------------------
def plant_arrays(num, den=None) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(num, den)`` float arrays (highest power first, not normalised) of any plant
    description :func:`numeric.plant_input.as_num_den` takes (``den=None``: ``num`` is a plant
    object or a ``(num, den)`` pair); a static gain (constant ``den``) is accepted.

    Parameters
    ----------
    num : array_like, pair or plant object
        The plant's numerator, a ``(num, den)`` pair, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    """
    return as_num_den(num, den, static=True)


def _need_gains(kp, ki, func: str) -> None:
    """One line when a gain is missing (the gains follow ``den``, so after a plant object they
    are passed by keyword)."""
    if kp is None or ki is None:
        raise InputError(f"{func} needs the gains kp and ki (after a plant object, by keyword: "
                         f"{func}(plant, kp=..., ki=...))")


def validate_wmax(wmax, what: str = "wmax") -> float:
    """``wmax`` as a float: positive, finite and inside :data:`WMAX_LIMITS` (else the frequency
    grid, or ``w^2`` on it, leaves the normal double-precision numbers).

    Parameters
    ----------
    wmax : float
        The value.
    what : str, optional
        The name of the input in error messages.
    """
    w = finite(wmax, what)
    if w <= 0:
        raise InputError(f"{what} must be positive, got {w:g}")
    lo, hi = WMAX_LIMITS
    if not lo <= w <= hi:
        raise InputError(
            f"{what} must be between {lo:g} and {hi:g} (the frequency grid and w^2 must be "
            f"normal double-precision numbers), got {w:g}"
        )
    return w


def _resolution(resolution) -> int:
    if (isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer))
            or not 8 <= resolution <= 2001):
        raise InputError(f"resolution must be an integer in 8..2001, got {resolution!r}")
    return int(resolution)


def _range(r, what: str) -> tuple[float, float]:
    try:
        lo, hi = (finite(x, what) for x in r)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be two numbers (lo, hi)") from None
    if not lo < hi:
        raise InputError(f"{what} must have lo < hi, got {lo:g}, {hi:g}")
    if not math.isfinite(hi - lo) or hi - lo < 1e-12 * max(abs(lo), abs(hi)):
        raise InputError(
            f"{what} [{lo:g}, {hi:g}] is too wide or too narrow for double precision"
        )
    return lo, hi


# --- the boundary --------------------------------------------------------------------------
def _even_odd_in_v(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (highest first) in ``v = w^2`` of ``Pe(-v)`` and ``Po(-v)`` (2.23)."""
    c = np.asarray(p, dtype=float)[::-1]  # low power first
    even = np.array([c[k] * (-1) ** (k // 2) for k in range(0, c.size, 2)])
    odd = np.array([c[k] * (-1) ** (k // 2) for k in range(1, c.size, 2)])
    return (even[::-1] if even.size else np.zeros(1)), (odd[::-1] if odd.size else np.zeros(1))


def boundary(num, den=None, kd: float = 0.0, w=None) -> tuple[np.ndarray, np.ndarray]:
    """``Kp(w), Ki(w)`` on the stability boundary for a fixed ``Kd`` (arrays like ``w``).

    ``w`` defaults to :func:`frequency_grid` up to the closing frequency.  Where
    ``N(jw) = 0``, or where a value is not a finite double, the result is ``nan``.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kd : float, optional
        The fixed ``K_d``.
    w : array_like, optional
        The frequencies (:func:`frequency_grid` when ``None``).

    Returns
    -------
    Kp, Ki : ndarray

    Examples
    --------
    The corrected (2.30)-(2.31) for ``1/(s + 1)^3``:

    >>> import numpy as np
    >>> kp, ki = boundary([1], [1, 3, 3, 1], w=np.array([0.5, 1.0]))
    >>> kp.tolist(), ki.tolist()
    ([-0.25, 2.0], [0.6875, 2.0])
    """
    n, d = plant_arrays(num, den)
    kd = finite(kd, "kd")
    if w is None:
        w = frequency_grid(n, d, kd)
    w = np.asarray(w, dtype=float)
    with np.errstate(all="ignore"):
        v = w**2
        ne, no = (np.polyval(c, v) for c in _even_odd_in_v(n))
        de, do = (np.polyval(c, v) for c in _even_odd_in_v(d))
        mag = ne**2 + v * no**2
        kp = np.where(mag > 0, -(v * do * no + de * ne) / mag, np.nan)
        ki = np.where(mag > 0, v * (do * ne - de * no) / mag + kd * v, np.nan)
    kp = np.where(np.isfinite(kp), kp, np.nan)
    ki = np.where(np.isfinite(ki), ki, np.nan)
    return kp, ki


def closing_frequency(num, den=None, kd: float = 0.0) -> float | None:
    """The largest ``w > 0`` where the boundary returns to ``Ki = 0`` (None if it never does).

    Positive real roots in ``v = w^2`` of ``(Do Ne - De No)(-v) + Kd (Ne^2 + v No^2)(-v)``.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kd : float, optional
        The fixed ``K_d``.

    Examples
    --------
    >>> round(closing_frequency([1], [1, 3, 3, 1]), 6)   # sqrt(3)
    1.732051
    """
    n, d = plant_arrays(num, den)
    kd = finite(kd, "kd")
    ne, no = _even_odd_in_v(n)
    de, do = _even_odd_in_v(d)
    f = np.polysub(np.polymul(do, ne), np.polymul(de, no))
    if kd:
        mag = np.polyadd(np.polymul(ne, ne), np.polymul([1.0, 0.0], np.polymul(no, no)))
        f = np.polyadd(f, kd * mag)
    f = np.trim_zeros(f, "f")
    if f.size < 2:
        return None
    roots = _roots(f)
    scale = max(1.0, float(np.max(np.abs(roots))))
    pos = [r.real for r in roots if abs(r.imag) <= 1e-9 * scale and r.real > 1e-12 * scale]
    return math.sqrt(max(pos)) if pos else None


def frequency_grid(num, den=None, kd: float = 0.0, wmax: float | None = None,
                   samples: int = DEFAULT_SAMPLES) -> np.ndarray:
    """``[0, wmax]``, linear plus logarithmic points (the curve moves fast at low w for slow
    plants); ``wmax`` defaults to the closing frequency (or ``w_show``, twice the largest plant
    root or locus feature frequency), and is checked by :func:`validate_wmax`.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kd : float, optional
        The fixed ``K_d``.
    wmax : float, optional
        The grid's end (rad/s).
    samples : int, optional
        The number of points.
    """
    n, d = plant_arrays(num, den)
    kd = finite(kd, "kd")
    wmax = _plant_loop(n, d, kd).default_wmax if wmax is None else validate_wmax(wmax)
    return _w_grid(wmax, samples)


def _w_grid(wmax: float, samples: int) -> np.ndarray:
    half = max(samples // 2, 2)
    w = np.concatenate([[0.0], np.linspace(0.0, wmax, half), np.geomspace(wmax * 1e-4, wmax, half)])
    return np.unique(w)


# --- closed-loop roots ---------------------------------------------------------------------
def characteristic(num, den=None, kp=None, ki=None, kd: float = 0.0) -> np.ndarray:
    """Coefficients (highest first, last axis) of ``s D + (Kd s^2 + Kp s + Ki) N`` for arrays
    ``kp``, ``ki`` (broadcast); shape ``kp.shape + (degree + 1,)``.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kp, ki : array_like
        The gains (broadcast together).
    kd : float, optional
        The derivative gain.

    Examples
    --------
    >>> characteristic([1], [1, 3, 3, 1], kp=1.0, ki=0.5).tolist()
    [1.0, 3.0, 3.0, 2.0, 0.5]
    """
    n, d = plant_arrays(num, den)
    _need_gains(kp, ki, "characteristic")
    rows = _plant_rows(n, d, finite(kd, "kd"))
    kp, ki = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(ki, dtype=float))
    return rows[0] + kp[..., None] * rows[1] + ki[..., None] * rows[2]


def _stack_rows(base, cp, ci) -> np.ndarray:
    """``[base, Kp row, Ki row]`` padded to one length, structural leading zeros removed."""
    m = max(len(base), len(cp), len(ci))

    def pad(c):
        return [0] * (m - len(c)) + list(c)

    rows = [pad(base), pad(cp), pad(ci)]
    first = next(j for j in range(m) if any(r[j] != 0 for r in rows))
    out = [r[first:] for r in rows]  # structural leading zeros (e.g. Kd = -1/b_m) are no roots
    if isinstance(base, np.ndarray):
        return np.array(out, dtype=float)
    return out


def _exact_plant_rows(n: np.ndarray, d: np.ndarray, kd: float) -> list[list[Fraction]]:
    """Rows of ``Delta = (s D + Kd s^2 N) + Kp (s N) + Ki N`` (2.24) in exact rationals (the
    floats' binary values), structural leading zeros removed."""
    fn = [Fraction(float(x)) for x in n]
    fd = [Fraction(float(x)) for x in d]
    fkd = Fraction(kd)
    sd = fd + [Fraction(0)]
    kdn = [fkd * x for x in fn] + [Fraction(0)] * 2
    m = max(len(sd), len(kdn))
    base = [Fraction(0)] * (m - len(sd)) + sd
    kdn = [Fraction(0)] * (m - len(kdn)) + kdn
    base = [a + b for a, b in zip(base, kdn, strict=True)]
    return _stack_rows(base, fn + [Fraction(0)], fn)


def _plant_rows(n: np.ndarray, d: np.ndarray, kd: float) -> np.ndarray:
    """Rows of ``Delta = (s D + Kd s^2 N) + Kp (s N) + Ki N`` (2.24), floats (each coefficient
    rounded once from the exact rows)."""
    return np.array(_exact_plant_rows(n, d, kd), dtype=float)


def _roots(p) -> np.ndarray:
    """``numpy.roots`` that fails with a one-line :class:`NumericalError` instead of a warning
    or a LinAlgError when the polynomial leaves double precision."""
    with np.errstate(all="ignore"):
        try:
            r = np.roots(np.asarray(p, dtype=float))
        except (np.linalg.LinAlgError, ValueError):
            raise NumericalError(_NO_FLOAT) from None
    if not np.all(np.isfinite(r)):
        raise NumericalError(_NO_FLOAT)
    return r


def batch_roots(coeffs: np.ndarray) -> np.ndarray:
    """Roots of many polynomials of one degree at once (companion-matrix eigenvalues, as in
    ``numpy.roots``); rows whose leading coefficient vanishes give ``nan`` roots.

    Parameters
    ----------
    coeffs : ndarray
        ``[..., degree + 1]`` coefficients, highest power first.

    Examples
    --------
    >>> import numpy as np
    >>> batch_roots(np.array([[1.0, 3.0, 2.0], [1.0, -1.0, 0.0]])).real.tolist()
    [[-2.0, -1.0], [0.0, 1.0]]
    """
    c = np.asarray(coeffs, dtype=float)
    shape = c.shape[:-1]
    c = c.reshape(-1, c.shape[-1])
    lead = c[:, 0]
    deg = c.shape[1] - 1
    if deg == 0:
        return np.empty(shape + (0,), dtype=complex)
    bad = np.abs(lead) <= 1e-14 * np.max(np.abs(c), axis=1)
    lead = np.where(bad, 1.0, lead)
    r = np.empty((c.shape[0], deg), dtype=complex)
    step = max(1, _CHUNK_ENTRIES // (deg * deg))  # bound the memory of the stacked matrices
    idx = np.arange(deg - 1)
    for a in range(0, c.shape[0], step):
        sl = slice(a, a + step)
        comp = np.zeros((c[sl].shape[0], deg, deg))
        comp[:, 0, :] = -c[sl, 1:] / lead[sl, None]
        comp[:, idx + 1, idx] = 1.0
        r[sl] = np.linalg.eigvals(comp)
    r[bad] = np.nan
    return r.reshape(shape + (deg,))


def rhp_count(num, den=None, kp=None, ki=None, kd: float = 0.0) -> np.ndarray:
    """Number of closed-loop roots with ``Re >= 0`` at each ``(kp, ki)`` (numpy eigenvalues, a
    degenerate leading coefficient counts as one unstable root).

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kp, ki : array_like
        The gains (broadcast together).
    kd : float, optional
        The derivative gain.

    Examples
    --------
    >>> import numpy as np
    >>> rhp_count([1], [1, 3, 3, 1], kp=np.array([1.0, 1.0]), ki=np.array([0.5, 5.0])).tolist()
    [0, 2]
    """
    num, den = plant_arrays(num, den)
    _need_gains(kp, ki, "rhp_count")
    r = batch_roots(characteristic(num, den, kp, ki, kd))
    unstable = np.where(np.isnan(r.real), True, r.real >= 0)
    return unstable.sum(axis=-1)


def spectral_abscissa(num, den=None, kp=None, ki=None, kd: float = 0.0) -> np.ndarray:
    """Largest real part of the closed-loop roots (``+inf`` for a degenerate polynomial).

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kp, ki : array_like
        The gains (broadcast together).
    kd : float, optional
        The derivative gain.
    """
    num, den = plant_arrays(num, den)
    _need_gains(kp, ki, "spectral_abscissa")
    r = batch_roots(characteristic(num, den, kp, ki, kd))
    re = np.where(np.isnan(r.real), np.inf, r.real)
    return re.max(axis=-1)


# --- exact membership ----------------------------------------------------------------------
def _dyadic(x) -> tuple[int, int]:
    """``x = m 2^e`` exactly (a float, or a rational with a power-of-2 denominator)."""
    num, den = (x.as_integer_ratio() if isinstance(x, (float, np.floating))
                else (Fraction(x).numerator, Fraction(x).denominator))
    e = den.bit_length() - 1
    if den != 1 << e:
        raise ValueError(f"{x!r} is not a dyadic rational")
    return int(num), -e


class _Exact:
    """The rows ``B, P, I`` of ``Delta = B + Kp P + Ki I`` in exact dyadic form ``m 2^e`` (the
    floats' values, and their exact sums and products), for fast exact coefficients."""

    def __init__(self, rows):
        self.rows = [[_dyadic(x) for x in r] for r in rows]

    def coefficients(self, kp: float, ki: float) -> list[int]:
        """``2^-E`` times the coefficients of ``Delta`` at ``(kp, ki)``: integers (one common
        power of 2 does not change the roots)."""
        (mk, ek), (mi, ei) = _dyadic(float(kp)), _dyadic(float(ki))
        cols = [((mb, eb), (mk * mp, ek + ep), (mi * mq, ei + eq))
                for (mb, eb), (mp, ep), (mq, eq) in zip(*self.rows, strict=True)]
        low = min((e for col in cols for m, e in col if m), default=0)
        return [sum(m << (e - low) for m, e in col if m) for col in cols]


def _hurwitz_exact(rows, kp: float, ki: float) -> bool:
    """Whether ``B + kp P + ki I`` (exact rows, :class:`_Exact`) has every root in ``Re < 0``
    (:func:`derive.routh.hurwitz_rational` on integer coefficients); a vanishing leading
    coefficient (a root through infinity) is not."""
    if not isinstance(rows, _Exact):
        rows = _Exact(rows)
    c = rows.coefficients(kp, ki)
    if c[0] == 0:
        return False
    return hurwitz_rational(c[::-1])


def _count_at(rows_f: np.ndarray, rows_x: list, kp: float, ki: float,
              stable: bool | None = None) -> int:
    """Closed-loop roots with ``Re >= 0`` at one point: numpy's eigenvalue count, made
    consistent with the exact verdict (rounding can put a root within rounding of the axis on
    the wrong side: then the root nearest the axis is the one counted, or not)."""
    if stable is None:
        stable = _hurwitz_exact(rows_x, kp, ki)
    if stable:
        return 0
    c = rows_f[0] + kp * rows_f[1] + ki * rows_f[2]
    extra = 0
    while c.size and c[0] == 0:  # degree drop: a root through infinity
        c, extra = c[1:], 1
    count = extra + (int(np.sum(_roots(c).real >= 0)) if c.size > 1 else 0)
    return max(count, 1)


def _counts_at(loop, kp: np.ndarray, ki: np.ndarray) -> np.ndarray:
    """:func:`_count_at` at many points of one loop: a batched numpy count, checked by the
    exact test where numpy says stable or every root it puts in ``Re >= 0`` is within 1e-6
    (relative) of the axis."""
    kp, ki = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(ki, dtype=float))
    if loop.never:
        return np.ones(kp.size, dtype=int)
    r = batch_roots(loop.rows[0] + kp.ravel()[:, None] * loop.rows[1]
                    + ki.ravel()[:, None] * loop.rows[2])
    re = np.where(np.isnan(r.real), np.inf, r.real)
    count = np.sum(re >= 0, axis=1)
    close = np.abs(re) <= 1e-6 * np.maximum(np.abs(r), 1e-300)
    doubt = (count == 0) | np.all(close | (re < 0), axis=1)
    for j in np.flatnonzero(doubt):
        stable = _hurwitz_exact(loop.exact, kp.flat[j], ki.flat[j])
        count[j] = 0 if stable else max(int(count[j]), 1)
    return count


def _points(kp, ki) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(ki, dtype=float))
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("kp and ki must be finite numbers")
    return x, y


def _exact_contains(loop_rows: list, kp, ki) -> np.ndarray:
    x, y = _points(kp, ki)
    out = np.zeros(x.shape, dtype=bool)
    for idx in np.ndindex(x.shape):
        out[idx] = all(_hurwitz_exact(r, x[idx], y[idx]) for r in loop_rows)
    return out


def closed_loop_point(num, den=None, kp: float | None = None, ki: float | None = None,
                      kd: float = 0.0) -> dict:
    """One PID at ``(kp, ki)``: ``{"stable": exact verdict, "rhp": roots with Re >= 0
    (consistent with the verdict, :func:`_count_at`), "roots": numpy roots}``.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kp, ki : float
        The gains.
    kd : float, optional
        The derivative gain.
    """
    n, d = plant_arrays(num, den)
    _need_gains(kp, ki, "closed_loop_point")
    kp, ki = finite(kp, "kp"), finite(ki, "ki")
    kd = finite(kd, "kd")
    fr = _exact_plant_rows(n, d, kd)
    rows, exact = np.array(fr, dtype=float), _Exact(fr)
    stable = _hurwitz_exact(exact, kp, ki)
    c = np.trim_zeros(rows[0] + kp * rows[1] + ki * rows[2], "f")
    roots = _roots(c) if c.size > 1 else np.empty(0, dtype=complex)
    return {"stable": stable, "rhp": _count_at(rows, exact, kp, ki, stable), "roots": roots}


def is_stabilising(num, den=None, kp: float | None = None, ki: float | None = None,
                   kd: float = 0.0) -> bool:
    """Whether ``Kp + Ki/s + Kd s`` stabilises ``num/den`` in unity feedback: the exact Routh
    test of ``s D + (Kd s^2 + Kp s + Ki) N`` (rational arithmetic on the floats' values).

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kp, ki : float
        The gains.
    kd : float, optional
        The derivative gain.

    Examples
    --------
    >>> is_stabilising([1], [1, 3, 3, 1], kp=1.0, ki=0.5)
    True
    >>> is_stabilising([1], [1, 3, 3, 1], kp=1.0, ki=5.0)
    False
    """
    n, d = plant_arrays(num, den)
    _need_gains(kp, ki, "is_stabilising")
    kp, ki = finite(kp, "kp"), finite(ki, "ki")
    return _hurwitz_exact(_exact_plant_rows(n, d, finite(kd, "kd")), kp, ki)


# --- rational functions of v = w^2 ---------------------------------------------------------
def _trim(p: np.ndarray) -> np.ndarray:
    p = np.trim_zeros(np.asarray(p, dtype=float), "f")
    return p if p.size else np.zeros(1)


def _align(*ps) -> list[np.ndarray]:
    m = max(p.size for p in ps)
    return [np.concatenate([np.zeros(m - p.size), p]) for p in ps]


def _combine(terms, with_size: bool = False):
    """``sum(c * a * b)`` over ``terms = [(c, a, b), ...]`` (polynomials, highest first), the
    entries below the rounding of their terms set to zero (exact cancellations stay exact);
    with ``with_size`` also the polynomial of the terms' sizes (``sum |c| |a| |b|``, for
    rounding-error bounds)."""
    vals = [c * np.polymul(a, b) for c, a, b in terms]
    mags = [abs(c) * np.polymul(np.abs(a), np.abs(b)) for c, a, b in terms]
    vals, mags = _align(*vals), _align(*mags)
    r, m = np.sum(vals, axis=0), np.sum(mags, axis=0)
    r = _trim(np.where(np.abs(r) <= 32 * _EPS * m, 0.0, r))
    return (r, _trim(m)) if with_size else r


def _deriv(p: np.ndarray) -> np.ndarray:
    return np.polyder(p) if p.size > 1 else np.zeros(1)


def _ratio(num: np.ndarray, den: np.ndarray, v) -> np.ndarray:
    """``num(v)/den(v)`` for ``v >= 0`` (``inf`` allowed: the limit), evaluated in ``1/v`` for
    ``v > 1`` so large ``v`` does not overflow the powers."""
    v = np.asarray(v, dtype=float)
    out = np.empty(v.shape)
    with np.errstate(all="ignore"):
        small = v <= 1.0
        out[small] = np.polyval(num, v[small]) / np.polyval(den, v[small])
        big = v[~small]
        u = 1.0 / big
        r = np.polyval(num[::-1], u) / np.polyval(den[::-1], u)
        out[~small] = r * big ** float((num.size - 1) - (den.size - 1))
    return out


def _pos_roots(p: np.ndarray, lo: float = 0.0, hi: float = math.inf) -> np.ndarray:
    """Real roots of ``p`` in ``(lo, hi)`` (numpy eigenvalues; a root whose imaginary part is
    below 1e-7 of its size counts as real: a spurious split of a curve is harmless; roots
    within 1e-6 (relative) of each other, the spread of a multiple root, are one)."""
    p = _trim(p)
    if p.size < 2 or not np.any(p):
        return np.empty(0)
    r = _roots(p)
    keep = (np.abs(r.imag) <= 1e-7 * np.abs(r)) & (r.real > lo) & (r.real < hi)
    v = np.sort(r.real[keep])
    if v.size < 2:
        return v
    groups = np.split(v, np.flatnonzero(np.diff(v) > 1e-6 * np.abs(v[1:])) + 1)
    return np.array([float(np.mean(g)) for g in groups])


def _vanishes(p: np.ndarray, v0: float) -> bool:
    """``p(v0) = 0`` up to rounding (1e-8 of the size of its terms)."""
    return abs(float(np.polyval(p, v0))) <= 1e-8 * float(np.polyval(np.abs(p), abs(v0)))


# --- boundary elements ---------------------------------------------------------------------
class _Line:
    """A boundary line ``y = m x + q`` (a root at ``s = 0`` or through infinity, a box edge)."""

    x_lo, x_hi = -math.inf, math.inf
    is_line = True

    def __init__(self, m: float, q: float, loop: int, box: bool = False):
        self.m, self.q, self.loop, self.box = float(m), float(q), loop, box

    def y_at(self, x) -> np.ndarray:
        return self.m * np.asarray(x, dtype=float) + self.q

    def v_at(self, x) -> np.ndarray:
        return np.full(np.shape(x), np.nan)


@dataclass
class _Curve:
    """``Kp = sx Np(v)/Dt(v)``, ``Ki = sy Ni(v)/Dt(v)`` for ``v = w^2``: ``Delta(jw) = 0`` solved
    for ``(Kp, Ki)`` (the general form of (2.28)-(2.31); rows scaled by powers of 2)."""

    np_: np.ndarray
    ni: np.ndarray
    dt: np.ndarray
    sx: float
    sy: float
    sizes: tuple = ()  # the terms' size polynomials of np_, ni, dt as computed (before
    dt0: np.ndarray | None = None  # common factors were cancelled) and that dt
    cancelled: tuple = ()  # v0 > 0 where a factor (v - v0) was common to np_, ni and dt

    def x(self, v) -> np.ndarray:
        return self.sx * _ratio(self.np_, self.dt, v)

    def y(self, v) -> np.ndarray:
        return self.sy * _ratio(self.ni, self.dt, v)

    def err(self, v) -> tuple[np.ndarray, np.ndarray]:
        """Rounding-error bounds of ``Kp(v)``, ``Ki(v)``: ``8 eps`` times the size of the
        terms of ``Np``/``Ni`` and ``Dt`` (the coefficients' and Horner's rounding) over
        ``|Dt|``."""
        mn, mi, md = self.sizes
        dt = self.dt if self.dt0 is None else self.dt0
        with np.errstate(all="ignore"):
            rd = np.abs(_ratio(md, dt, v))
            ex = 8 * _EPS * np.abs(self.sx) * (np.abs(_ratio(mn, dt, v))
                                               + np.abs(_ratio(self.np_, self.dt, v)) * rd)
            ey = 8 * _EPS * np.abs(self.sy) * (np.abs(_ratio(mi, dt, v))
                                               + np.abs(_ratio(self.ni, self.dt, v)) * rd)
        return np.where(np.isfinite(ex), ex, 0.0), np.where(np.isfinite(ey), ey, 0.0)

    def dy(self, v) -> np.ndarray:
        """``dKi/dv``."""
        v = np.asarray(v, dtype=float)
        with np.errstate(all="ignore"):
            d = np.polyval(self.dt, v)
            return self.sy * (np.polyval(_deriv(self.ni), v) * d
                              - np.polyval(self.ni, v) * np.polyval(_deriv(self.dt), v)) / d**2

    def normal_err(self, v, sx: float, sy: float) -> np.ndarray:
        """The rounding bound of :meth:`err` across the curve (normal to it), in units of a box
        ``sx`` by ``sy``: ``(|y'| ex + |x'| ey) / |(x', y')|`` with the derivatives in box
        units."""
        ex, ey = self.err(v)
        v = np.asarray(v, dtype=float)
        with np.errstate(all="ignore"):
            d = np.polyval(self.dt, v)
            dd = np.polyval(_deriv(self.dt), v)
            dx = self.sx * (np.polyval(_deriv(self.np_), v) * d - np.polyval(self.np_, v) * dd)
            dy = self.sy * (np.polyval(_deriv(self.ni), v) * d - np.polyval(self.ni, v) * dd)
            dx, dy = dx / sx, dy / sy
            length = np.hypot(dx, dy)
            out = (np.abs(dy) * ex / sx + np.abs(dx) * ey / sy) / length
        fallback = np.maximum(ex / sx, ey / sy)  # no finite direction: the larger bound
        return np.where(np.isfinite(out), out, fallback)


def _curve(rows: np.ndarray) -> _Curve:
    scale = []
    for r in rows:
        top = float(np.max(np.abs(r)))
        scale.append(2.0 ** math.frexp(top)[1] if top > 0 else 1.0)
    b, p, i = (r / s for r, s in zip(rows, scale, strict=True))
    be, bo = _even_odd_in_v(b)
    pe, po = _even_odd_in_v(p)
    ie, io = _even_odd_in_v(i)
    # [Pe Ie; Po Io] [Kp; Ki] = -[Be; Bo]
    np_, mn = _combine([(1.0, ie, bo), (-1.0, be, io)], with_size=True)
    ni, mi = _combine([(1.0, po, be), (-1.0, pe, bo)], with_size=True)
    dt, md = _combine([(1.0, pe, io), (-1.0, ie, po)], with_size=True)
    for poly in (np_, ni, dt, mn, mi, md):
        if not np.all(np.isfinite(poly)):
            raise NumericalError(_NO_FLOAT)
    dt0 = dt
    np_, ni, dt, gone = _cancel_common(np_, ni, dt)
    return _Curve(np_, ni, dt, scale[0] / scale[1], scale[0] / scale[2], (mn, mi, md), dt0,
                  tuple(gone))


def _cancel_common(np_, ni, dt):
    """Cancel the factors ``(v - v0)``, ``v0 > 0``, common to ``Np``, ``Ni`` and ``Dt``: a
    plant zero ``N(jw0) = 0`` makes ``Dt = -|N(jw)|^2`` vanish twice and ``Np``, ``Ni`` once
    there, and ``Kp(w)`` has a simple pole, not the ``0/0`` the rounding of the uncancelled
    ratio makes near ``w0``.  Roots within 1e-5 (relative) of each other are one (the spread of
    a multiple root)."""
    if dt.size < 2 or not np.any(ni) or not np.any(np_):
        return np_, ni, dt, []
    rd = _roots(dt)
    cand = np.sort(rd[(rd.real > 0) & (np.abs(rd.imag) <= 1e-5 * np.abs(rd))].real)
    gone = []
    for group in np.split(cand, np.flatnonzero(np.diff(cand) > 1e-5 * cand[1:]) + 1):
        if group.size == 0:
            continue
        v0 = float(np.mean(group))
        k = min(_multiplicity(p, v0) for p in (dt, np_, ni))
        for _ in range(k):
            np_, ni, dt = (_deflate(p, v0) for p in (np_, ni, dt))
        if k:
            gone.append(v0)
    return np_, ni, dt, gone


def _multiplicity(p: np.ndarray, v0: float) -> int:
    """How many roots of ``p`` lie within 1e-5 (relative) of ``v0``."""
    return int(np.sum(np.abs(_roots(p) - v0) <= 1e-5 * v0)) if p.size > 1 else 0


def _deflate(p: np.ndarray, v0: float) -> np.ndarray:
    """``p / (v - v0)`` (the remainder is rounding), coefficients below 32 eps of the largest
    set to zero (a structural zero such as ``Ni(0) = 0`` stays exact)."""
    q = np.polydiv(p, [1.0, -v0])[0]
    return _trim(np.where(np.abs(q) <= 32 * _EPS * np.max(np.abs(q)), 0.0, q))


class _Piece:
    """A piece ``v in (va, vb)`` of a loop's locus on which ``Kp`` is strictly monotone: a graph
    ``Ki = f(Kp)`` over ``Kp`` in ``[x_lo, x_hi]`` (ends may be infinite).  ``vs, xs, ys``: a
    dense table (brackets for inversion, crossings, chain samples)."""

    is_line = False
    box = False

    def __init__(self, curve: _Curve, loop: int, va: float, vb: float, ends: tuple,
                 vscale: float, extra: np.ndarray):
        self.c, self.loop, self.va, self.vb, self.vscale = curve, loop, va, vb, vscale
        self._d = None
        vs = _piece_samples(va, vb, vscale, extra)
        xs, ys = curve.x(vs), curve.y(vs)
        ok = np.isfinite(xs) & np.isfinite(ys)
        self.vs, self.xs, self.ys = vs[ok], xs[ok], ys[ok]
        if self.vs.size == 0:  # too short to sample: no graph
            self.dir, self.xa = 0.0, math.nan
            return
        self.xa, self.ya = self._limit(va, ends[0], +1)
        self.xb, self.yb = self._limit(vb, ends[1], -1)
        span = self.xb - self.xa
        if not np.isnan(span) and span != 0:
            self.dir = 1.0 if span > 0 else -1.0
        elif self.xs.size > 1 and self.xs[-1] != self.xs[0]:
            self.dir = 1.0 if self.xs[-1] > self.xs[0] else -1.0
        else:
            self.dir = 0.0  # numerically constant Kp: no graph (a vertical boundary)
        self.x_lo, self.x_hi = sorted((self.xa, self.xb))
        self.z = np.maximum.accumulate(self.dir * self.xs) if self.xs.size else self.xs

    def _limit(self, v0: float, kind: str, side: int) -> tuple[float, float]:
        """``(Kp, Ki)`` at the piece's end ``v0`` (the one-sided limit at a pole, ``v -> inf``)."""
        c = self.c
        if kind != "pole":
            return float(c.x(v0)), float(c.y(v0))
        near = self.vs[0] if side > 0 else self.vs[-1]
        out = []
        for full, s in ((c.np_, c.sx), (c.ni, c.sy)):
            num, den = full, c.dt
            for _ in range(den.size):  # cancel common factors (v - v0), multiplicity counted
                if not (_vanishes(num, v0) and _vanishes(den, v0)):
                    break
                num, den = (_trim(np.polydiv(p, [1.0, -v0])[0]) for p in (num, den))
            if _vanishes(den, v0):  # a pole: the sign from the nearest sample
                val = math.copysign(math.inf, s * float(_ratio(full, c.dt, near)))
            else:
                val = s * float(np.polyval(num, v0) / np.polyval(den, v0))
            out.append(val)
        return out[0], out[1]

    def xy(self, v) -> tuple[np.ndarray, np.ndarray]:
        return self.c.x(v), self.c.y(v)

    def _mid(self, lo, hi):
        with np.errstate(all="ignore"):
            return np.where(np.isinf(hi), lo + np.maximum(lo, self.vscale), 0.5 * (lo + hi))

    def v_at(self, x) -> np.ndarray:
        """The parameter ``v`` where ``Kp(v) = x`` on this piece (``x`` clipped to the piece's
        range): a bracket from the table, then the Illinois variant of regula falsi (bisection,
        or doubling towards ``v = inf``, where a bracket end has no finite value)."""
        x = np.clip(np.asarray(x, dtype=float), self.x_lo, self.x_hi)
        shape = x.shape
        x = x.ravel()
        z = self.dir * x
        n = self.z.size
        j = np.searchsorted(self.z, z)
        lo = np.where(j == 0, self.va, self.vs[np.clip(j - 1, 0, n - 1)]).astype(float)
        hi = np.where(j >= n, self.vb, self.vs[np.clip(j, 0, n - 1)]).astype(float)
        with np.errstate(all="ignore"):
            fl = np.where(j == 0, self.dir * self.xa, self.z[np.clip(j - 1, 0, n - 1)]) - z
            fh = np.where(j >= n, self.dir * self.xb, self.z[np.clip(j, 0, n - 1)]) - z
        side = np.zeros(x.size)
        best = np.where(np.abs(fl) <= np.abs(fh), lo, hi)
        todo = (x != self.xa) & (x != self.xb) & (fl != 0) & (fh != 0)  # a table point: done
        with np.errstate(all="ignore"):  # the size of rounding in Kp near the target
            noise = 1e-14 * np.fmax(np.abs(z), np.fmin(np.abs(fl), np.abs(fh)))
        for _ in range(1300):  # doubling towards v = inf is the only slow case
            if not todo.any():
                break
            t = np.flatnonzero(todo)
            a, b, fa, fb = lo[t], hi[t], fl[t], fh[t]
            with np.errstate(all="ignore"):
                c = b - fb * (b - a) / (fb - fa)
                plain = ~(np.isfinite(c) & (c > a) & (c < b))
                c = np.where(plain, self._mid(a, b), c)
                fc = self.dir * self.c.x(c) - z[t]
            best[t] = c
            neg = fc < 0
            # Illinois: halve the kept end's value when the same end is kept twice
            keep_hi = neg & (side[t] < 0)
            keep_lo = ~neg & (side[t] > 0)
            fh[t] = np.where(neg, np.where(keep_hi, 0.5 * fb, fb), fc)
            fl[t] = np.where(neg, fc, np.where(keep_lo, 0.5 * fa, fa))
            lo[t], hi[t] = np.where(neg, c, a), np.where(neg, b, c)
            side[t] = np.where(neg, -1.0, 1.0)
            stuck = (c == a) | (c == b)
            tight = np.isfinite(hi[t]) & (hi[t] - lo[t] <= 4e-16 * np.abs(hi[t]))
            small = np.abs(fc) <= noise[t]
            done = stuck | tight | small | np.isnan(fc)
            todo[t[done]] = False
        v = np.where(x == self.xa, self.va, best)
        return np.where(x == self.xb, self.vb, v).reshape(shape)

    def y_from_v(self, v) -> np.ndarray:
        """``Ki`` at parameters ``v`` (the end limits at ``va``/``vb``)."""
        v = np.asarray(v, dtype=float)
        y = self.c.y(v)
        y = np.where(v == self.va, self.ya, y)
        return np.where(v == self.vb, self.yb, y)

    def y_at(self, x) -> np.ndarray:
        return self.y_from_v(self.v_at(x))

    def interp(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Approximate ``(v, Ki)`` at ``x`` from the table (linear interpolation)."""
        z = self.dir * np.asarray(x, dtype=float)
        return np.interp(z, self.z, self.vs), np.interp(z, self.z, self.ys)

    def derivs(self, v: float) -> tuple[float, float, float, float]:
        """``Kp, Ki, dKp/dv, dKi/dv`` at ``v`` (plain polynomial evaluation)."""
        c = self.c
        if self._d is None:
            self._d = (_deriv(c.np_), _deriv(c.ni), _deriv(c.dt))
        dnp, dni, ddt = self._d
        with np.errstate(all="ignore"):
            d, dd = np.polyval(c.dt, v), np.polyval(ddt, v)
            nx, ny = np.polyval(c.np_, v), np.polyval(c.ni, v)
            dx = c.sx * (np.polyval(dnp, v) * d - nx * dd) / d**2
            dy = c.sy * (np.polyval(dni, v) * d - ny * dd) / d**2
            return float(c.sx * nx / d), float(c.sy * ny / d), float(dx), float(dy)


def _piece_samples(va: float, vb: float, vscale: float, extra: np.ndarray) -> np.ndarray:
    if math.isinf(vb):
        base = max(va, vscale)
        v = va + base * np.concatenate([np.geomspace(1e-9, 1e12, 220),
                                        np.linspace(0.0, 16.0, 161)[1:]])
    else:
        span = vb - va
        u = np.linspace(0.0, 1.0, 161)[1:-1]
        g = np.geomspace(1e-12, 1e-2, 30)
        v = np.concatenate([va + span * (1 - np.cos(np.pi * u)) / 2, va + span * g,
                            vb - span * g])
    v = np.unique(np.concatenate([v, extra]))
    return v[(v > va) & (v < vb)]


@dataclass
class _Loop:
    rows: np.ndarray       # [3, m] floats, highest power first: B, P, I
    exact: _Exact          # the same rows, exact
    describe: dict
    boundary: object       # w -> (kp, ki), for drawing
    w_close: float | None
    w_scale: float         # largest root magnitude of the rows (1 if none)
    pieces: list = field(default_factory=list)
    lines: list = field(default_factory=list)      # (m, q) of non-vertical lines
    verticals: list = field(default_factory=list)  # Kp of vertical boundaries
    vertical_err: list = field(default_factory=list)  # (Kp, rounding bound) of computed ones
    curve: _Curve | None = None  # the jw locus as rational functions of v = w^2
    never: bool = False    # a root at s = 0 (or on the axis) for every gain
    degenerate: bool = False  # a common factor on the axis up to rounding only
    features: list = field(default_factory=list)   # feature frequencies of the locus
    poles: list = field(default_factory=list)      # frequencies where N(jw) = 0 (Kp -> inf)

    @property
    def w_show(self) -> float:
        return 2.0 * max([self.w_scale, *self.features])

    @property
    def default_wmax(self) -> float:
        w = self.w_close if self.w_close is not None else self.w_show
        return float(min(max(w, WMAX_LIMITS[0]), WMAX_LIMITS[1]))


def _line(a: float, b: float, c: float, loop: _Loop) -> None:
    """Record the boundary ``a Kp + b Ki + c = 0`` of ``loop``."""
    if b != 0:
        loop.lines.append((-a / b, -c / b))
    elif a != 0:
        loop.verticals.append(-c / a)


def _build_elements(loop: _Loop) -> None:
    """The loop's boundaries: lines (``s = 0``, infinity, singular frequencies), vertical
    boundaries and monotone pieces of the ``jw`` locus."""
    rows = loop.rows
    b0, p0, i0 = rows[0][-1], rows[1][-1], rows[2][-1]
    if p0 == 0 and i0 == 0:
        loop.never = b0 == 0
    else:
        _line(p0, i0, b0, loop)  # Delta(0) = 0: a real root at s = 0
    bt, pt, it = rows[0][0], rows[1][0], rows[2][0]
    if pt != 0 or it != 0:
        _line(pt, it, bt, loop)  # the leading coefficient vanishes: a root through infinity
    if loop.never:
        return
    loop.degenerate = _near_common_roots(rows, loop.exact)
    c = _curve(rows)
    loop.curve = c
    vscale = loop.w_scale**2
    if not np.any(c.dt):  # P(jw), I(jw) parallel at every w: lines at the consistent w
        cand = _pos_roots(c.np_) if np.any(c.np_) else _pos_roots(c.ni)
        for v0 in cand:
            _singular_line(rows, v0, loop)
        return
    poles = _pos_roots(c.dt)
    loop.poles = [math.sqrt(v) for v in poles] + [math.sqrt(v) for v in c.cancelled]
    for v0 in c.cancelled:  # the 2x2 system is singular and consistent at jw0: a line of gains
        _singular_line(rows, v0, loop)  # with a root there, or none (a plant zero at jw0)
    if loop.never:
        return
    q = _combine([(1.0, _deriv(c.np_), c.dt), (-1.0, c.np_, _deriv(c.dt))])
    if not np.any(q):  # Kp(w) constant: the locus is a vertical boundary
        kp = c.x(np.array([vscale]))[0]
        if math.isfinite(kp):
            loop.verticals.append(float(kp))
            v = vscale * np.geomspace(1e-3, 1e3, 13)
            loop.vertical_err.append((float(kp), float(np.max(c.err(v)[0]))))
        loop.features += [math.sqrt(v) for v in poles]
        return
    turns = _pos_roots(q)
    qi = _combine([(1.0, _deriv(c.ni), c.dt), (-1.0, c.ni, _deriv(c.dt))])
    ki_ext = _pos_roots(qi) if np.any(qi) else np.empty(0)
    pole_set = set(poles.tolist())
    breaks = np.unique(np.concatenate([[0.0], poles, turns]))
    breaks = np.append(breaks, math.inf)
    loop.features += [math.sqrt(v) for v in breaks[1:-1]]
    for va, vb in zip(breaks[:-1], breaks[1:], strict=True):
        if not vb > va * (1 + 1e-12) + 1e-300:
            continue
        ends = ("pole" if va in pole_set or (va == 0 and np.polyval(c.dt, 0.0) == 0) else "turn",
                "inf" if math.isinf(vb) else ("pole" if vb in pole_set else "turn"))
        piece = _Piece(c, -1, float(va), float(vb), ends, vscale, ki_ext)
        if piece.dir == 0.0 or piece.xs.size == 0:
            if math.isfinite(piece.xa):
                loop.verticals.append(piece.xa)
                loop.vertical_err.append((piece.xa, float(c.err(np.array([piece.va]))[0][0])))
            continue
        loop.pieces.append(piece)


def _singular_line(rows: np.ndarray, v0: float, loop: _Loop) -> None:
    """At a frequency where ``Delta(jw0) = 0`` is one equation in ``(Kp, Ki)`` (or none): the
    line of gains with a root at ``jw0``; if ``P(jw0) = I(jw0) = 0`` (a plant zero at ``jw0``)
    the gains do not move that root: a root for every gain when ``B(jw0) = 0`` too."""
    s = 1j * math.sqrt(v0)
    b, p, i = (complex(np.polyval(r, s)) for r in rows)
    size = [float(np.polyval(np.abs(r), abs(s))) for r in rows]
    if abs(p) <= 1e-8 * size[1] and abs(i) <= 1e-8 * size[2]:
        if abs(b) <= 1e-8 * size[0]:
            if _common_axis_root(loop.exact):
                loop.never = True
            else:  # a common factor on the axis up to rounding only: rounding decides there
                loop.degenerate = True
        return
    # Re and Im of B + Kp P + Ki I = 0 are one line (rank 1 at a singular frequency)
    a1, b1, c1 = p.real, i.real, b.real
    if abs(a1) + abs(b1) <= 1e-8 * (abs(p) + abs(i)):
        a1, b1, c1 = p.imag, i.imag, b.imag
    _line(a1, b1, c1, loop)
    loop.features.append(math.sqrt(v0))


def _exact_gcd(exact: _Exact):
    """The gcd of the rows ``B``, ``P``, ``I`` over the rationals (SymPy ``Poly`` in ``s``)."""
    import sympy

    s = sympy.Symbol("s")
    polys = [sympy.Poly([sympy.Rational(m) * sympy.Integer(2) ** e for m, e in row], s,
                        domain=sympy.QQ) for row in exact.rows]
    g = None
    for poly in polys:
        if not poly.is_zero:
            g = poly if g is None else g.gcd(poly)
    return g


def _near_common_roots(rows: np.ndarray, exact: _Exact) -> bool:
    """Whether the rows share roots up to rounding that they do not share exactly (a common
    factor the floats' rounding broke, e.g. ``(s^2 + 1.8 s + 9)`` in ``N`` and ``D``): then
    rounding, not the locus, decides stability near those gains."""
    nonzero = [r for r in (_trim(rows[1]), _trim(rows[2])) if r.size > 1 and np.any(r)]
    if not nonzero:
        return False
    probe = min(nonzero, key=lambda r: r.size)
    near = 0
    for z in _roots(probe):
        if all(abs(complex(np.polyval(r, z))) <= 1e-7 * float(np.polyval(np.abs(r), abs(z)))
               for r in rows if np.any(r)):
            near += 1
    if near == 0:
        return False
    g = _exact_gcd(exact)
    return near > (g.degree() if g is not None else 0)


def _common_axis_root(exact: _Exact) -> bool:
    """Whether ``B``, ``P`` and ``I`` have a common root on the imaginary axis, exactly: the
    gcd ``g`` of the rows over the rationals, and ``g(jw) = 0`` iff the even and odd parts of
    ``g`` in ``v = w^2`` have a common root ``v >= 0`` (Sturm count, SymPy)."""
    import sympy

    v = sympy.Symbol("v")
    g = _exact_gcd(exact)
    if g is None or g.degree() < 1:
        return False
    c = g.all_coeffs()[::-1]  # low power first
    even = sympy.Poly(sum(c[k] * (-v) ** (k // 2) for k in range(0, len(c), 2)), v)
    odd = sympy.Poly(sum(c[k] * (-v) ** (k // 2) for k in range(1, len(c), 2)) + 0 * v, v)
    h = even if odd.is_zero else (odd if even.is_zero else even.gcd(odd))
    return h.degree() >= 1 and h.count_roots(0, None) > 0 or (h.degree() == 0 and h.is_zero)


def _row_scale(rows) -> float:
    mags = []
    for r in rows:
        r = _trim(r)
        if r.size > 1:
            mags += [abs(z) for z in _roots(r) if abs(z) > 0]
    return float(max(mags)) if mags else 1.0


def _plant_loop(n: np.ndarray, d: np.ndarray, kd: float) -> _Loop:
    fr = _exact_plant_rows(n, d, kd)
    rows = np.array(fr, dtype=float)
    exact = _Exact(fr)
    mags = [abs(z) for p in (n, d) if p.size > 1 for r in [_roots(p)] for z in r if abs(z) > 0]
    loop = _Loop(rows, exact, {"num": n.tolist(), "den": d.tolist(), "kd": kd},
                 lambda w, n=n, d=d, kd=kd: boundary(n, d, kd, w),
                 closing_frequency(n, d, kd), float(max(mags)) if mags else 1.0)
    _build_elements(loop)
    return loop


# --- crossings ----------------------------------------------------------------------------
def _piece_line_x(piece: _Piece, m: float, q: float) -> list[float]:
    """``Kp`` where the piece meets ``Ki = m Kp + q``: roots of a polynomial in ``v``."""
    c = piece.c
    f = _combine([(c.sy, c.ni, np.ones(1)), (-m * c.sx, c.np_, np.ones(1)),
                  (-q, c.dt, np.ones(1))])
    if not np.any(f):
        return []  # the piece lies on the line
    hi = piece.vb if math.isfinite(piece.vb) else math.inf
    v = _pos_roots(f, piece.va, hi)
    x = piece.c.x(v)
    return [float(t) for t in x if math.isfinite(t)]


def _piece_piece_x(a: _Piece, b: _Piece) -> list[float]:
    """``Kp`` where two pieces cross: sign changes of ``Ki_a - Ki_b`` at both tables' ``Kp``
    values (each piece evaluated exactly there), polished by Newton's method on
    ``(v_a, v_b)``."""
    lo, hi = max(a.x_lo, b.x_lo), min(a.x_hi, b.x_hi)
    if not lo < hi or a.xs.size == 0 or b.xs.size == 0:
        return []
    xs = np.concatenate([a.xs, b.xs])
    xs = np.unique(xs[(xs > lo) & (xs < hi)])
    if xs.size < 2:
        return []
    va, vb = a.v_at(xs), b.v_at(xs)
    ya, yb = a.y_from_v(va), b.y_from_v(vb)
    h = ya - yb
    s = np.where(np.abs(h) <= SNAP * np.maximum(np.abs(ya), np.abs(yb)), 0.0, np.sign(h))
    out = [float(t) for t in xs[s == 0]]
    nz = np.flatnonzero(s != 0)
    for j0, j1 in zip(nz[:-1], nz[1:], strict=True):
        if s[j0] == s[j1] or j1 != j0 + 1:
            continue
        t = h[j0] / (h[j0] - h[j1])
        x0 = xs[j0] + t * (xs[j1] - xs[j0])
        ua = va[j0] + t * (va[j1] - va[j0])
        ub = vb[j0] + t * (vb[j1] - vb[j0])
        out.append(_newton_cross(a, b, x0, ua, ub, xs[j0], xs[j1]))
    return out


def _newton_cross(a: _Piece, b: _Piece, x0: float, ua: float, ub: float, xl: float,
                  xr: float) -> float:
    """Newton's method on ``Kp_a(ua) = Kp_b(ub)``, ``Ki_a(ua) = Ki_b(ub)`` from a bracketed
    guess; the guess ``x0`` when it fails or leaves the bracket ``[xl, xr]``."""
    if not (math.isfinite(ua) and math.isfinite(ub)):
        return x0
    for _ in range(30):
        xa, ya, dxa, dya = a.derivs(ua)
        xb, yb, dxb, dyb = b.derivs(ub)
        f1, f2 = xa - xb, ya - yb
        det = dxb * dya - dxa * dyb
        if not (math.isfinite(det) and det != 0 and math.isfinite(f1) and math.isfinite(f2)):
            return x0
        da = (f1 * dyb - dxb * f2) / det
        db = (dya * f1 - dxa * f2) / det
        na, nb = ua + da, ub + db
        if not (a.va < na < a.vb and b.va < nb < b.vb):
            return x0
        ua, ub = na, nb
        if abs(da) <= 1e-15 * abs(ua) and abs(db) <= 1e-15 * abs(ub):
            break
    x = float(a.c.x(np.array([ua]))[0])
    return x if xl <= x <= xr else x0


def _unique_close(values, tol: float, relative: bool = False) -> np.ndarray:
    """Sorted finite ``values`` with those within ``tol`` (times their size if ``relative``)
    of the previous kept one dropped."""
    v = np.sort(np.asarray([x for x in values if math.isfinite(x)], dtype=float))
    if v.size == 0:
        return v
    keep = [v[0]]
    for x in v[1:]:
        t = tol * max(abs(x), abs(keep[-1])) if relative else tol
        if x - keep[-1] > t:
            keep.append(x)
    return np.array(keep)


def _elements(loops: list[_Loop]) -> tuple[list, list[float]]:
    """All loops' boundary elements (duplicate lines once) and vertical ``Kp`` values."""
    elems, seen, verticals = [], set(), []
    for k, lp in enumerate(loops):
        for m, q in lp.lines:
            key = (float(m) + 0.0, float(q) + 0.0)
            if key not in seen:
                seen.add(key)
                elems.append(_Line(m, q, k))
        for p in lp.pieces:
            p.loop = k
            elems.append(p)
        verticals += lp.verticals
    return elems, verticals


def _criticals(elems: list, verticals: list[float], extra=()) -> list[float]:
    """``Kp`` values where the order of the boundaries can change: vertical boundaries, piece
    ends, crossings (``extra``: elements whose crossings with ``elems`` are also wanted)."""
    xs = list(verticals)
    for e in elems:
        if not e.is_line:
            xs += [e.xa, e.xb]
    pairs_from = list(extra) if extra else elems
    for i, e in enumerate(pairs_from):
        others = elems if extra else elems[i + 1:]
        for f in others:
            if e is f:
                continue
            if e.is_line and f.is_line:
                if e.m != f.m:
                    xs.append((f.q - e.q) / (e.m - f.m))
            elif e.is_line or f.is_line:
                line, piece = (e, f) if e.is_line else (f, e)
                xs += _piece_line_x(piece, line.m, line.q)
            else:
                xs += _piece_piece_x(e, f)
    return [x for x in xs if math.isfinite(x)]


# --- the vertical decomposition ------------------------------------------------------------
@dataclass
class _Cells:
    """The plane (or the box) cut into slabs ``xb[s] < Kp < xb[s + 1]``; in slab ``s`` the
    boundaries ``groups[s]`` (element ids, bottom to top; coincident ones grouped) bound the cells
    ``0..len(groups[s])``: cell ``j`` lies between groups ``j - 1`` and ``j``.  ``stable[s]``:
    ``[cells, loops]`` exact verdicts at the cells' test points ``tests[s]``; ``yb``/``vb``: the
    elements' ``Ki`` (snapped) and ``v`` at the slab boundaries; ``inside[s]``: the cells inside
    the box."""

    xb: np.ndarray
    elems: list
    groups: list
    is_box: list
    stable: list
    counts: list
    tests: list
    yb: np.ndarray
    vb: np.ndarray
    inside: list
    box: tuple | None
    mids: list = field(default_factory=list)   # per slab: (Kp, [Ki of each group]) at its middle
    verticals: list = field(default_factory=list)


def _slab_mids(xb: np.ndarray, xscale: float) -> np.ndarray:
    mids = []
    for a, b in zip(xb[:-1], xb[1:], strict=True):
        if math.isinf(a) and math.isinf(b):
            mids.append(0.0)
        elif math.isinf(a):
            mids.append(b - max(abs(b), xscale))
        elif math.isinf(b):
            mids.append(a + max(abs(a), xscale))
        else:
            mids.append(0.5 * (a + b))
    return np.array(mids)


def _group(ids: list[int], ys: list[float], elems: list) -> list[list[int]]:
    """Element ids sorted by ``ys``; values within :data:`SNAP` (relative) are one group."""
    order = sorted(range(len(ids)), key=lambda j: ys[j])
    groups: list[list[int]] = []
    last = None
    for j in order:
        if groups and ys[j] - last <= SNAP * max(abs(ys[j]), abs(last)):
            groups[-1].append(ids[j])
        else:
            groups.append([ids[j]])
        last = ys[j]
    # the representative first: a box edge if the group holds one
    return [sorted(g, key=lambda e: not elems[e].box) for g in groups]


def _monotone(y: np.ndarray, order: list[int], elems: list) -> bool:
    """Make ``y[order]`` non-decreasing in place (pool adjacent violators): two boundaries
    that a slab orders one below the other meet at its end, where rounding can swap their
    values; a pooled block takes a box edge's or a line's value if it holds one, else the
    mean.  Whether anything changed."""
    ids = [e for e in order if math.isfinite(y[e])]
    blocks: list[list[int]] = []
    vals: list[float] = []
    for e in ids:
        blocks.append([e])
        vals.append(float(y[e]))
        while len(blocks) > 1 and vals[-2] > vals[-1]:
            b = blocks.pop()
            vals.pop()
            blocks[-1] += b
            members = blocks[-1]
            pick = ([m for m in members if elems[m].box]
                    or [m for m in members if elems[m].is_line])
            vals[-1] = float(y[pick[0]]) if pick else float(np.mean(y[members]))
    changed = False
    for b, v in zip(blocks, vals, strict=True):
        if len(b) > 1 and np.any(y[b] != v):
            y[b] = v
            changed = True
    return changed


def _decompose(loops: list[_Loop], elems: list, xb: np.ndarray, *, box=None,
               xscale: float, yscale: float, counts: bool = False,
               all_only: bool = False) -> _Cells:
    """Cut the plane by ``elems`` into the slabs between the consecutive ``xb`` and label every
    cell by the exact test at its test point (``box``: its two edges are the last elements and
    only the cells between them are labelled; ``counts``: also root counts; ``all_only``: stop
    a cell's tests at its first unstable loop)."""
    S = xb.size - 1
    mids = _slab_mids(xb, xscale)
    E = len(elems)
    ym = np.full((E, S), np.nan)
    yb = np.full((E, S + 1), np.nan)
    vb = np.full((E, S + 1), np.nan)
    for e, el in enumerate(elems):
        act = (el.x_lo < mids) & (mids < el.x_hi)
        if act.any():
            ym[e, act] = el.y_at(mids[act])
        ym[e, ~np.isfinite(ym[e])] = np.nan  # no value there: not a boundary of that slab
        act &= ~np.isnan(ym[e])
        bi = np.zeros(S + 1, dtype=bool)  # the ends of the slabs where it is active
        bi[:-1] |= act
        bi[1:] |= act
        bi &= np.isfinite(xb)
        if bi.any():
            if el.is_line:
                yb[e, bi] = el.y_at(xb[bi])
            else:
                v = el.v_at(xb[bi])  # clipped to the piece: its end where rounding differs
                vb[e, bi] = v
                yb[e, bi] = el.y_from_v(v)
    active = ~np.isnan(ym)
    orders = [sorted(np.flatnonzero(active[:, s]), key=lambda e, s=s: ym[e, s]) for s in range(S)]
    for i in range(S + 1):  # order the boundary values as the slabs order the elements
        for _ in range(4):
            changed = False
            for s in (i - 1, i):
                if 0 <= s < S:
                    changed |= _monotone(yb[:, i], orders[s], elems)
            if not changed:
                break
    for i in range(S + 1):  # snap coincident boundary values at each slab boundary
        near = np.zeros(E, dtype=bool)
        if i > 0:
            near |= active[:, i - 1]
        if i < S:
            near |= active[:, i]
        ids = [e for e in np.flatnonzero(near) if np.isfinite(yb[e, i])]
        for g in _group(ids, [yb[e, i] for e in ids], elems):
            yb[g, i] = yb[g[0], i]
    box_lo = box_hi = None
    if box is not None:
        box_lo, box_hi = E - 2, E - 1  # the box edges are the last two elements
    groups, is_box, stable, cnts, tests, inside, mid_y = [], [], [], [], [], [], []
    L = len(loops)
    for s in range(S):
        ids = list(np.flatnonzero(active[:, s]))
        gs = _group(ids, [ym[e, s] for e in ids], elems)
        reps = [g[0] for g in gs]
        ys = [ym[g, s] for g in reps]
        G = len(gs)
        if box is not None:
            pos = {e: gi for gi, g in enumerate(gs) for e in g}
            j0, j1 = pos[box_lo] + 1, pos[box_hi]
        else:
            j0, j1 = 0, G
        pts, st, ct = [], np.zeros((G + 1, L), dtype=bool), np.zeros((G + 1, L), dtype=int)
        for j in range(G + 1):
            if j == 0:
                y = ys[0] - max(abs(ys[0]), yscale) if G else 0.0
            elif j == G:
                y = ys[-1] + max(abs(ys[-1]), yscale)
            else:
                y = 0.5 * (ys[j - 1] + ys[j])
            pts.append((float(mids[s]), float(y)))
            if not j0 <= j <= j1:
                continue
            for k, lp in enumerate(loops):
                st[j, k] = (not lp.never) and _hurwitz_exact(lp.exact, mids[s], y)
                if counts:
                    ct[j, k] = 1 if lp.never else _count_at(lp.rows, lp.exact, mids[s], y,
                                                            bool(st[j, k]))
                if all_only and not st[j, k]:
                    break
        groups.append(gs)
        is_box.append([any(elems[e].box for e in g) for g in gs])
        stable.append(st)
        cnts.append(ct)
        tests.append(pts)
        mid_y.append((float(mids[s]), [float(y) for y in ys]))
        inside.append((j0, j1))
    return _Cells(xb, elems, groups, is_box, stable, cnts, tests, yb, vb, inside, box, mid_y)


def _stable_runs(cells: _Cells, s: int, pred: np.ndarray):
    """Maximal runs of consecutive cells of slab ``s`` where ``pred`` holds (inside the box):
    ``(first cell, last cell)``."""
    j0, j1 = cells.inside[s]
    j = j0
    while j <= j1:
        if not pred[j]:
            j += 1
            continue
        k = j
        while k + 1 <= j1 and pred[k + 1]:
            k += 1
        yield j, k
        j = k + 1


_GAUSS = np.polynomial.legendre.leggauss(5)


def _x_dy(el, v: np.ndarray, pts: np.ndarray) -> float:
    """``integral of Kp dKi`` along the curve for ``v`` ascending (5-point Gauss-Legendre on
    each sample interval; the trapezoid of the points where an end is not finite)."""
    a, b = v[:-1], v[1:]
    x, y = pts[:, 0], pts[:, 1]
    seg = 0.5 * (x[:-1] + x[1:]) * (y[1:] - y[:-1])
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.any():
        half, mid = 0.5 * (b[ok] - a[ok]), 0.5 * (a[ok] + b[ok])
        nodes = mid[:, None] + half[:, None] * _GAUSS[0][None, :]
        with np.errstate(all="ignore"):
            g = np.sum(_GAUSS[1] * el.c.x(nodes) * el.c.dy(nodes), axis=1) * half
        seg[ok] = np.where(np.isfinite(g), g, seg[ok])
    return float(np.sum(seg))


def _chain(cells: _Cells, e: int, s: int, tol: float, scale: tuple,
           errs: list | None = None) -> tuple[np.ndarray, float]:
    """Points of boundary ``e`` across slab ``s`` from left to right: the exact end vertices
    and, for a curve, samples refined until every chord is within ``tol / 10`` (relative to the
    box) of the curve at its midpoint parameter; and ``integral of Kp dKi`` along it (the
    curve's, not the chords': exact areas)."""
    el = cells.elems[e]
    x0, x1 = cells.xb[s], cells.xb[s + 1]
    y0, y1 = cells.yb[e, s], cells.yb[e, s + 1]
    if el.is_line:
        return np.array([[x0, y0], [x1, y1]]), 0.5 * (x0 + x1) * (y1 - y0)
    v0, v1 = cells.vb[e, s], cells.vb[e, s + 1]
    lo, hi = min(v0, v1), max(v0, v1)
    v = np.concatenate([[lo], el.vs[(el.vs > lo) & (el.vs < hi)], [hi]])
    sx, sy = scale
    for _ in range(14):
        a, b = v[:-1], v[1:]
        with np.errstate(all="ignore"):
            mid = np.where(np.isinf(b), a + np.maximum(a, el.vscale),
                           np.where((a > 0) & (b > 4 * a), np.sqrt(a * b), 0.5 * (a + b)))
        px, py = el.xy(v)
        mx, my = el.xy(mid)
        px, py = px / sx, py / sy
        mx, my = mx / sx, my / sy
        dx, dy = px[1:] - px[:-1], py[1:] - py[:-1]
        with np.errstate(all="ignore"):
            length = np.hypot(dx, dy)
            dev = np.where(length > 0,
                           np.abs(dx * (my - py[:-1]) - dy * (mx - px[:-1])) / length,
                           np.hypot(mx - px[:-1], my - py[:-1]))
        bad = ~(dev <= 0.1 * tol) & np.isfinite(mid) & (mid > a) & (mid < b)
        if not bad.any():
            break
        v = np.sort(np.concatenate([v, mid[bad]]))
    x, y = el.xy(v)
    if errs is not None:  # rounding of the curve's points across it, in box units
        errs.append(float(np.max(el.c.normal_err(v, sx, sy))))
    pts = np.column_stack([x, y])
    pts[0], pts[-1] = ((x0, y0), (x1, y1)) if v0 <= v1 else ((x1, y1), (x0, y0))
    area = _x_dy(el, v, pts)
    if v0 > v1:
        pts, area = pts[::-1], -area
    keep = np.all(np.isfinite(pts), axis=1)
    keep[0] = keep[-1] = True
    return pts[keep], area


def _assemble(cells: _Cells, pred: list, tol: float,
              errs: list | None = None) -> tuple[list, list, list]:
    """Closed rings (counter-clockwise outside, clockwise around holes) of the union of the
    cells where ``pred[s][j]`` holds, whether each runs along the box, and each ring's signed
    area (of the true boundary: ``integral of Kp dKi``); ``errs`` collects the curves' rounding
    bounds in box units."""
    bx = cells.box
    scale = (bx[1] - bx[0], bx[3] - bx[2])
    S = cells.xb.size - 1
    edges: list[tuple[np.ndarray, bool, float]] = []
    cover: list[list] = [[] for _ in range(S + 1)]
    for s in range(S):
        for j, k in _stable_runs(cells, s, pred[s]):
            g_lo, g_hi = j - 1, k
            e_lo, e_hi = cells.groups[s][g_lo][0], cells.groups[s][g_hi][0]
            lower, a_lo = _chain(cells, e_lo, s, tol, scale, errs)
            upper, a_hi = _chain(cells, e_hi, s, tol, scale, errs)
            edges.append((lower, cells.is_box[s][g_lo], a_lo))
            edges.append((upper[::-1], cells.is_box[s][g_hi], -a_hi))
            cover[s].append(("R", cells.yb[e_lo, s], cells.yb[e_hi, s]))
            cover[s + 1].append(("L", cells.yb[e_lo, s + 1], cells.yb[e_hi, s + 1]))
    for i in range(S + 1):
        if not cover[i]:
            continue
        x = cells.xb[i]
        ends = np.unique([y for _, a, b in cover[i] for y in (a, b)])
        for p, q in zip(ends[:-1], ends[1:], strict=True):
            m = 0.5 * (p + q)
            in_l = any(side == "L" and min(a, b) < m < max(a, b) for side, a, b in cover[i])
            in_r = any(side == "R" and min(a, b) < m < max(a, b) for side, a, b in cover[i])
            if in_l and not in_r:
                edges.append((np.array([[x, p], [x, q]]), i in (0, S), x * (q - p)))
            elif in_r and not in_l:
                edges.append((np.array([[x, q], [x, p]]), i in (0, S), x * (p - q)))
    return _trace(edges)


def _trace(edges: list) -> tuple[list, list, list]:
    """Chain directed edges ``(points, on the box, integral of Kp dKi)`` into closed rings; at
    a vertex with several ways on, the sharpest left turn (keeps rings that touch at a point
    apart).  Returns the rings, their box flags and signed areas."""
    out: dict[tuple, list[int]] = {}
    for k, (pts, _, _) in enumerate(edges):
        out.setdefault((pts[0, 0], pts[0, 1]), []).append(k)
    used = [False] * len(edges)
    rings, clipped, areas = [], [], []
    for start in range(len(edges)):
        if used[start]:
            continue
        used[start] = True
        parts, on_box, area = [edges[start][0]], edges[start][1], edges[start][2]
        origin = (edges[start][0][0, 0], edges[start][0][0, 1])
        cur = edges[start][0]
        for _ in range(len(edges)):
            end = (cur[-1, 0], cur[-1, 1])
            if end == origin:
                break
            cand = [k for k in out.get(end, []) if not used[k]]
            if not cand:
                break
            d_in = _direction(cur, last=True)
            best = max(cand, key=lambda k: _turn(d_in, _direction(edges[k][0], last=False)))
            used[best] = True
            cur = edges[best][0]
            parts.append(cur)
            on_box |= edges[best][1]
            area += edges[best][2]
        ring = np.vstack([parts[0]] + [p[1:] for p in parts[1:]])
        if not np.array_equal(ring[0], ring[-1]):
            area += 0.5 * (ring[-1, 0] + ring[0, 0]) * (ring[0, 1] - ring[-1, 1])
            ring = np.vstack([ring, ring[:1]])
        keep = np.r_[True, np.any(np.diff(ring, axis=0) != 0, axis=1)]
        ring = ring[keep]
        if ring.shape[0] >= 4 and abs(_shoelace(ring)) > 0:
            rings.append(ring)
            clipped.append(bool(on_box))
            areas.append(float(area))
    return rings, clipped, areas


def _direction(pts: np.ndarray, last: bool) -> np.ndarray:
    seq = pts[::-1] if last else pts
    for q in seq[1:]:
        d = (seq[0] - q) if last else (q - seq[0])
        if np.any(d != 0):
            return d
    return np.zeros(2)


def _turn(d_in: np.ndarray, d_out: np.ndarray) -> float:
    cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
    dot = d_in[0] * d_out[0] + d_in[1] * d_out[1]
    return math.atan2(cross, dot)


# --- the regions ---------------------------------------------------------------------------
def _ring_contains(ring: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Even-odd ray casting of points ``(x, y)`` against one closed ring (own code: small)."""
    x1, y1 = ring[:-1, 0], ring[:-1, 1]
    x2, y2 = ring[1:, 0], ring[1:, 1]
    inside = np.zeros(x.shape, dtype=bool)
    for a, b, c, e in zip(x1, y1, x2, y2, strict=True):
        cross = (b > y) != (e > y)
        if not np.any(cross):
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = a + (y - b) * (c - a) / (e - b)
        inside ^= cross & (x < xi)
    return inside


def _shoelace(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def _rings_contain(polygons, kp, ki) -> np.ndarray:
    x, y = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(ki, dtype=float))
    inside = np.zeros(x.shape, dtype=bool)
    for ring in polygons:
        inside ^= _ring_contains(ring, x, y)
    return inside


def _rings_area(polygons) -> float:
    """Area of the drawn set: the rings' signed areas (counter-clockwise outlines, clockwise
    holes) summed."""
    return float(sum(_shoelace(r) for r in polygons))


class _Rings:
    """The queries shared by the region results: ``polygons`` is a list of rings (for drawing),
    membership is decided exactly."""

    polygons: list

    def polygon_contains(self, kp, ki) -> np.ndarray:
        """Whether points lie in the drawn polygons (even-odd rule; agrees with
        :meth:`contains` except within :attr:`tolerance` of the drawn boundary)."""
        return _rings_contain(self.polygons, kp, ki)

    def area(self) -> float:
        """Area of the stable set inside the box: the rings' signed areas of the true boundary
        (``integral of Kp dKi`` along the curves, Gauss-Legendre), summed."""
        if len(self.ring_areas) == len(self.polygons):
            return float(sum(self.ring_areas))
        return _rings_area(self.polygons)

    @property
    def stable(self) -> bool:
        return bool(self.polygons)

    def kp_json(self) -> list:
        return [[None if math.isinf(a) else a, None if math.isinf(b) else b]
                for a, b in self.kp_intervals]


def _regions_json(polygons, clipped, areas) -> list:
    return [{"polygon": ring.tolist(), "clipped": bool(c), "area": abs(a), "hole": a < 0}
            for ring, c, a in zip(polygons, clipped, areas, strict=True)]


@dataclass
class SBLRegion(_Rings):
    """The stability boundary locus and the stable region(s) for one fixed ``Kd``.

    ``polygons``: closed rings ``[(Kp, Ki), ...]`` (first point repeated at the end) of the
    stable set inside ``bbox`` (outlines counter-clockwise, holes clockwise); they are within
    ``tolerance`` (``{"kp": .., "ki": ..}``, absolute) of the exact boundary.  :meth:`contains`
    answers membership by the exact Routh test; :meth:`polygon_contains` by the drawing.
    ``clipped[i]``: ring ``i`` runs along the box (the region extends beyond it);
    ``ring_areas[i]``: its signed area (negative for a hole) along the true boundary, so
    :meth:`area` is exact up to rounding whatever the resolution.
    ``bounded``: the whole stable set is bounded; ``kp_intervals``: the exact ``Kp`` ranges with
    a stabilising ``Ki`` (closures, ``inf`` for an unbounded end).  ``rhp``: right-half-plane
    root counts at the grid ``[len(ki_axis), len(kp_axis)]`` (read off the cells).
    ``w``, ``kp``, ``ki``: the locus sampled on ``[0, wmax]`` for drawing.
    """

    num: list
    den: list
    kd: float
    w: np.ndarray
    kp: np.ndarray
    ki: np.ndarray
    wmax: float
    w_close: float | None
    bbox: tuple[float, float, float, float]
    kp_axis: np.ndarray
    ki_axis: np.ndarray
    rhp: np.ndarray
    polygons: list = field(default_factory=list)
    clipped: list = field(default_factory=list)
    ring_areas: list = field(default_factory=list)
    bounded: bool = True
    kp_intervals: list = field(default_factory=list)
    tolerance: dict = field(default_factory=dict)
    _loop: _Loop | None = field(default=None, repr=False)

    def contains(self, kp, ki) -> np.ndarray:
        """Whether ``(kp, ki)`` stabilises the loop: the exact Routh test at each point.

        Parameters
        ----------
        kp, ki : array_like
            The gains (broadcast together).
        """
        return _exact_contains([self._loop.exact], kp, ki)

    def to_json(self) -> dict:
        """The region as a JSON-ready dict (loci, polygons, intervals; ``None`` for non-finite
        values)."""
        return {
            "num": list(self.num), "den": list(self.den), "kd": self.kd,
            "wmax": self.wmax, "w_close": self.w_close,
            "bbox": {"kp": [self.bbox[0], self.bbox[1]], "ki": [self.bbox[2], self.bbox[3]]},
            "boundary": {"w": self.w.tolist(), "kp": _nan_none(self.kp), "ki": _nan_none(self.ki)},
            "regions": _regions_json(self.polygons, self.clipped, self.ring_areas),
            "bounded": self.bounded, "stabilising_kp": self.kp_json(),
            "tolerance": dict(self.tolerance),
            "grid": {"kp": len(self.kp_axis), "ki": len(self.ki_axis)},
        }


def nan_to_none(a) -> list:
    """A float list for JSON, ``None`` for the non-finite entries.

    Parameters
    ----------
    a : array_like
        The values.

    Examples
    --------
    >>> import numpy as np
    >>> nan_to_none(np.array([1.0, np.nan]))
    [1.0, None]
    """
    return [None if not math.isfinite(x) else float(x) for x in np.asarray(a, dtype=float)]


_nan_none = nan_to_none


def _span(lo: float, hi: float, noise: float = 0.0) -> tuple[float, float]:
    """``[lo, hi]`` with a 10 % margin; a degenerate span (within rounding of one value, or
    below ``noise``, e.g. a boundary at constant ``Kp``) is widened by half the value's size
    (1 when that is rounding too) each way."""
    span = hi - lo
    size = max(abs(lo), abs(hi))
    if span <= max(1e-9 * size, noise) or span == 0:
        half = 0.5 * (size if size > noise else 1.0)
        return lo - half, hi + half
    return lo - 0.1 * span, hi + 0.1 * span


@dataclass
class _Solved:
    """What :func:`_solve` finds for a set of loops."""

    cells: _Cells
    bbox: tuple
    bounded: bool
    kp_intervals: list
    polygons: list
    clipped: list
    areas: list
    tolerance: dict
    kp_axis: np.ndarray
    ki_axis: np.ndarray
    rhp: np.ndarray


def _scales(loops: list[_Loop], elems: list) -> tuple[float, float]:
    xs, ys = [], []
    for lp in loops:
        kp, ki = lp.boundary(_w_grid(lp.w_show, 201))
        xs += np.abs(kp[np.isfinite(kp)]).tolist()
        ys += np.abs(ki[np.isfinite(ki)]).tolist()
    for e in elems:
        if not e.is_line:
            xs += [abs(t) for t in (e.xa, e.xb) if math.isfinite(t)]
            ys += [abs(t) for t in (e.ya, e.yb) if math.isfinite(t)]
    xm = max(xs, default=0.0)
    ym = max(ys, default=0.0)
    return (xm if xm > 0 else 1.0), (ym if ym > 0 else 1.0)


def _full_plane(loops, elems, crit_all, xscale, yscale) -> _Cells:
    crit = _unique_close(crit_all, 1e-12, relative=True)
    xb = np.concatenate([[-math.inf], crit, [math.inf]])
    return _decompose(loops, elems, xb, xscale=xscale, yscale=yscale,
                      all_only=True)


def _cell_bounds(cells: _Cells, s: int, j: int, k: int):
    """Bounding elements (or None for +-inf) of the run of cells ``j..k`` of slab ``s``."""
    gs = cells.groups[s]
    lo = gs[j - 1][0] if j > 0 else None
    hi = gs[k][0] if k < len(gs) else None
    return lo, hi


def _analyse(cells: _Cells, loops: list[_Loop]) -> tuple[bool, list, list]:
    """From the full-plane decomposition: boundedness, the ``Kp`` intervals with a stable cell,
    and feature points ``(Kp, Ki)`` of the stable set (for the box)."""
    S = cells.xb.size - 1
    bounded, spans, pts = True, [], []
    for s in range(S):
        pred = np.all(cells.stable[s], axis=1)
        runs = list(_stable_runs(cells, s, pred))
        if not runs:
            continue
        a, b = cells.xb[s], cells.xb[s + 1]
        cover_l, cover_r = [], []
        for j, k in runs:
            lo, hi = _cell_bounds(cells, s, j, k)
            ylo = [cells.yb[lo, s], cells.yb[lo, s + 1]] if lo is not None else [-math.inf] * 2
            yhi = [cells.yb[hi, s], cells.yb[hi, s + 1]] if hi is not None else [math.inf] * 2
            xm, ym = cells.mids[s]
            pts += [(xm, ym[g]) for g in (j - 1, k) if 0 <= g < len(ym) and math.isfinite(ym[g])]
            cover_l.append((ylo[0], yhi[0]))
            cover_r.append((ylo[1], yhi[1]))
            finite_cell = (math.isfinite(a) and math.isfinite(b)
                           and all(map(math.isfinite, ylo + yhi)))
            if not finite_cell:
                bounded = False
            for e, side in ((lo, ylo), (hi, yhi)):
                for xv, yv in ((a, side[0]), (b, side[1])):
                    if math.isfinite(xv) and math.isfinite(yv):
                        pts.append((xv, yv))
                if e is not None and finite_cell and not cells.elems[e].is_line:
                    el = cells.elems[e]
                    v0, v1 = sorted((cells.vb[e, s], cells.vb[e, s + 1]))
                    inner = el.vs[(el.vs > v0) & (el.vs < v1)]
                    x, y = el.xy(inner)
                    pts += list(zip(x.tolist(), y.tolist(), strict=True))
        spans.append([a, b, cover_l, cover_r])
    merged: list = []
    for a, b, cl, cr in spans:
        if merged and merged[-1][1] == a and _overlap(merged[-1][3], cl):
            merged[-1][1], merged[-1][3] = b, cr
        else:
            merged.append([a, b, cl, cr])
    return bounded, [(float(a), float(b)) for a, b, _, _ in merged], pts


def _overlap(left: list, right: list) -> bool:
    return any(min(a1, b1) < max(a2, b2) and min(a2, b2) < max(a1, b1)
               for a1, b1 in left for a2, b2 in right)


def _auto_box(loops, verticals, bounded: bool, pts: list):
    """The default box: the stable set's extent (bounded), else the locus up to ``w_show`` and
    the stable set's corners near it (within 3 times its extent); no stable set: the locus,
    the vertical boundaries and ``Ki = 0``."""
    has_stable = bool(pts)
    xs, ys = [], []
    noise = [0.0, 0.0]  # rounding of the locus: a span below it is no span
    if has_stable and bounded:
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    else:
        for lp in loops:
            w = _w_grid(lp.w_show, 801)
            kp, ki = lp.boundary(w)
            ok = np.isfinite(kp) & np.isfinite(ki)
            for wp in lp.poles:  # the locus runs off to infinity there: not a feature
                ok &= np.abs(w - wp) > 0.05 * wp
            xs += kp[ok].tolist()
            ys += ki[ok].tolist()
            if lp.curve is not None and ok.any():
                ex, ey = lp.curve.err(w[ok] ** 2)
                noise = [max(noise[0], 16 * float(np.max(ex))),
                         max(noise[1], 16 * float(np.max(ey)))]
        if not has_stable:
            xs += list(verticals)
            ys.append(0.0)
        elif xs:
            (x0, x1), (y0, y1) = (min(xs), max(xs)), (min(ys), max(ys))
            wx, wy = max(x1 - x0, abs(x0), abs(x1)), max(y1 - y0, abs(y0), abs(y1))
            near = [(x, y) for x, y in pts
                    if abs(x - 0.5 * (x0 + x1)) <= 3 * wx and abs(y - 0.5 * (y0 + y1)) <= 3 * wy]
            xs += [p[0] for p in near]
            ys += [p[1] for p in near]
        else:
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    if not has_stable and not xs:
        xs = [-1.0, 1.0]
    if not ys:
        ys = [-1.0, 1.0]
    kp_range = _span(min(xs), max(xs), noise[0])
    ki_range = _span(min(ys), max(ys), noise[1])
    return kp_range, ki_range


def _solve(loops: list[_Loop], kp_range, ki_range, resolution: int) -> _Solved:
    """The region of the points stable for every loop: the full-plane decomposition (bounded,
    the ``Kp`` intervals, the default box), then the box's decomposition (polygons, areas, the
    root-count grid) and the tolerance."""
    elems, verticals = _elements(loops)
    xscale, yscale = _scales(loops, elems)
    crit_all = _criticals(elems, verticals)
    full = _full_plane(loops, elems, crit_all, xscale, yscale)
    bounded, kp_intervals, pts = _analyse(full, loops)
    if kp_range is None or ki_range is None:
        auto_kp, auto_ki = _auto_box(loops, verticals, bounded, pts)
        kp_range = auto_kp if kp_range is None else kp_range
        ki_range = auto_ki if ki_range is None else ki_range
    kp_lo, kp_hi = _range(kp_range, "kp_range")
    ki_lo, ki_hi = _range(ki_range, "ki_range")
    box = (kp_lo, kp_hi, ki_lo, ki_hi)
    h = ki_hi - ki_lo
    box_lines = [_Line(0.0, ki_lo, -1, box=True), _Line(0.0, ki_hi, -1, box=True)]
    crit = [x for x in crit_all if kp_lo < x < kp_hi]
    crit += [x for x in _criticals(elems, [], extra=box_lines) if kp_lo < x < kp_hi]
    crit = _unique_close(crit, SNAP * 1e-3 * (kp_hi - kp_lo))
    crit = crit[(crit - kp_lo > SNAP * 1e-3 * (kp_hi - kp_lo))
                & (kp_hi - crit > SNAP * 1e-3 * (kp_hi - kp_lo))]
    xb = np.concatenate([[kp_lo], crit, [kp_hi]])
    cells = _decompose(loops, elems + box_lines, xb, box=box,
                       xscale=kp_hi - kp_lo, yscale=h, counts=True)
    cells.verticals = list(verticals)
    chord = 0.25 / resolution
    pred = [np.all(st, axis=1) for st in cells.stable]
    errs: list[float] = []
    for e, el in enumerate(cells.elems):  # rounding of the vertices inside the box
        v, y = cells.vb[e], cells.yb[e]
        keep = np.isfinite(v) & (y >= ki_lo) & (y <= ki_hi)
        if not el.is_line and keep.any():
            errs.append(float(np.max(el.c.normal_err(v[keep], kp_hi - kp_lo, h))))
    polygons, clipped, areas = _assemble(cells, pred, chord, errs)
    kp_axis = np.linspace(kp_lo, kp_hi, resolution)
    ki_axis = np.linspace(ki_lo, ki_hi, resolution)
    rhp = _grid_counts(cells, loops, kp_axis, ki_axis)
    for lp in loops:  # vertical boundaries computed from the locus
        errs += [ex / (kp_hi - kp_lo) for x, ex in lp.vertical_err if kp_lo <= x <= kp_hi]
    rel = max(chord, ROUNDING_SAFETY * max(errs, default=0.0))
    if any(lp.degenerate for lp in loops):  # rounding, not the curves, decides stability there
        rel = max(rel, 1.0)
    tol = {"kp": rel * (kp_hi - kp_lo), "ki": rel * h, "relative": rel}
    return _Solved(cells, box, bounded, kp_intervals, polygons, clipped, areas, tol,
                   kp_axis, ki_axis, rhp)


def _grid_counts(cells: _Cells, loops: list[_Loop], xs: np.ndarray,
                 ys: np.ndarray) -> np.ndarray:
    """Right-half-plane root counts ``[loops, ki, kp]`` on a grid, from the cells (the counts at
    their test points); grid points on a boundary are counted directly."""
    L = len(loops)
    out = np.zeros((L, ys.size, xs.size), dtype=int)
    S = cells.xb.size - 1
    slab = np.clip(np.searchsorted(cells.xb, xs, side="right") - 1, 0, S - 1)
    interior = np.asarray(cells.verticals, dtype=float)
    w = cells.xb[-1] - cells.xb[0]
    eps_y = SNAP * (cells.box[3] - cells.box[2])
    direct_r, direct_c = [], []  # grid points on a boundary: counted directly
    for s in range(S):
        cols = np.flatnonzero(slab == s)
        if cols.size == 0:
            continue
        reps = [g[0] for g in cells.groups[s]]
        real = np.array([not b for b in cells.is_box[s]])
        j0, j1 = cells.inside[s]
        yv = np.array([cells.elems[e].y_at(xs[cols]) for e in reps])  # [G, cols]
        for c_i, col in enumerate(cols):
            ycol = yv[:, c_i]
            j = np.clip(np.searchsorted(ycol, ys), j0, j1)  # cell index for each grid Ki
            out[:, :, col] = cells.counts[s][j].T
            yr = ycol[real]
            if yr.size:
                on_edge = np.min(np.abs(ys[:, None] - yr[None, :]), axis=1) <= eps_y
            else:
                on_edge = np.zeros(ys.size, dtype=bool)
            if interior.size and np.min(np.abs(interior - xs[col])) <= SNAP * w:
                on_edge[:] = True
            rows = np.flatnonzero(on_edge)
            direct_r.append(rows)
            direct_c.append(np.full(rows.size, col))
    if direct_r:
        rr, cc = np.concatenate(direct_r), np.concatenate(direct_c)
        if rr.size:
            for k, lp in enumerate(loops):
                out[k, rr, cc] = _counts_at(lp, xs[cc], ys[rr])
    return out


def stable_region(num, den=None, kd: float = 0.0, wmax: float | None = None, *,
                  kp_range=None, ki_range=None, resolution: int = DEFAULT_RESOLUTION,
                  samples: int = DEFAULT_SAMPLES) -> SBLRegion:
    """The SBL for a fixed ``Kd`` and the stable region(s) in the ``(Kp, Ki)`` plane.

    The region comes from the whole locus (``w`` in ``(0, inf)``), the line ``Ki = 0`` and the
    infinite-root line (module docstring); ``wmax`` (default: the frequency where the curve
    closes on ``Ki = 0``, else ``w_show``) only sets the sampled locus ``w, kp, ki`` for drawing.
    The box defaults to the closure of the stable region with a 10 % margin (its finite
    corners and the locus up to ``w_show`` when it is unbounded); ``kp_range``/``ki_range``
    override it.  ``resolution``: grid points per axis of ``rhp``, and the drawing tolerance
    ``1/(4 resolution)`` of the box.

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    kd : float, optional
        The fixed ``K_d``.
    wmax : float, optional
        The upper frequency of the sampled locus.
    kp_range, ki_range : tuple of float, optional
        The box of the plane.
    resolution : int, optional
        Grid points per axis.
    samples : int, optional
        Points of the sampled locus.

    Returns
    -------
    SBLRegion

    Examples
    --------
    ``1/(s + 1)^3`` with ``Kd = 0``: stabilising ``Kp`` lies in ``(-1, 8)``:

    >>> region = stable_region([1], [1, 3, 3, 1])
    >>> region.kp_intervals
    [(-1.0, 8.0)]
    >>> bool(region.contains(1.0, 0.5))
    True
    """
    n, d = plant_arrays(num, den)
    kd = finite(kd, "kd")
    resolution = _resolution(resolution)
    loop = _plant_loop(n, d, kd)
    wmax = loop.default_wmax if wmax is None else validate_wmax(wmax)
    w = _w_grid(wmax, samples)
    kp, ki = boundary(n, d, kd, w)
    sol = _solve([loop], kp_range, ki_range, resolution)
    return SBLRegion(
        num=n.tolist(), den=d.tolist(), kd=kd, w=w, kp=kp, ki=ki, wmax=float(wmax),
        w_close=loop.w_close, bbox=sol.bbox, kp_axis=sol.kp_axis, ki_axis=sol.ki_axis,
        rhp=sol.rhp[0], polygons=sol.polygons, clipped=sol.clipped, ring_areas=sol.areas,
        bounded=sol.bounded,
        kp_intervals=sol.kp_intervals, tolerance=sol.tolerance, _loop=loop,
    )


# --- several plants: the common stable region ----------------------------------------------
class AffineLoop:
    """A closed-loop characteristic polynomial affine in the gains,
    ``Delta(s) = B(s) + Kp P(s) + Ki I(s)`` (coefficients highest power first), for loops that
    are not ``s D + (Kd s^2 + Kp s + Ki) N`` with one ``N``: e.g. the Kharitonov SBL
    polynomials (5.84), (5.89), (5.92), (5.95), where ``B = s^3 + y1 Kd s^2``, ``P = x1 s``,
    ``I = x1`` (``Kd`` is inside ``B``).  The boundary solves ``Delta(jw) = 0`` for ``Kp``,
    ``Ki`` at each ``w`` (the general form of (2.28)-(2.31)).
    """

    def __init__(self, base, kp_row, ki_row, label: str = ""):
        b = coefficients(base, "base")
        p = coefficients(kp_row, "kp_row")
        i = coefficients(ki_row, "ki_row")
        if not (np.any(p) or np.any(i)):
            raise InputError("an AffineLoop needs a nonzero kp_row or ki_row")
        rows = _stack_rows(b, p, i)
        if rows.shape[1] < 2:
            raise InputError("an AffineLoop characteristic polynomial must have degree >= 1")
        self.rows = rows
        self.exact = _Exact(rows)
        self.label = str(label)

    def evaluate(self, kp, ki) -> np.ndarray:
        """Coefficients of ``Delta`` at ``(kp, ki)`` (broadcast), last axis.

        Parameters
        ----------
        kp, ki : array_like
            The gains (broadcast together).
        """
        kp, ki = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(ki, dtype=float))
        return self.rows[0] + kp[..., None] * self.rows[1] + ki[..., None] * self.rows[2]

    def is_stable(self, kp: float, ki: float) -> bool:
        """The exact Routh test of ``Delta`` at ``(kp, ki)``.

        Parameters
        ----------
        kp, ki : float
            The gains.

        Examples
        --------
        ``Delta = s^3 + 3 s^2 + (3 + Kp) s + Ki`` (the loop of ``1/(s + 1)^3`` without ``1``):

        >>> loop = AffineLoop([1, 3, 3, 0], [1, 0], [1])
        >>> loop.is_stable(1.0, 0.5), loop.is_stable(1.0, 20.0)
        (True, False)
        """
        return _hurwitz_exact(self.exact, finite(kp, "kp"), finite(ki, "ki"))

    def boundary(self, w) -> tuple[np.ndarray, np.ndarray]:
        """``Kp(w), Ki(w)`` with ``Delta(jw) = 0``: ``Kp = -Im(B I*)/Im(P I*)``,
        ``Ki = -Im(B P*)/Im(I P*)`` (``nan`` where the 2x2 system is singular, e.g. ``w = 0``).

        Parameters
        ----------
        w : array_like
            Frequencies (rad/s).
        """
        w = np.asarray(w, dtype=float)
        with np.errstate(all="ignore"):
            b, p, i = (np.polyval(r, 1j * w) for r in self.rows)
            det = np.imag(p * np.conj(i))
            scale = np.abs(p) * np.abs(i)
            ok = np.abs(det) > 1e-12 * scale
            kp = np.where(ok, -np.imag(b * np.conj(i)) / det, np.nan)
            ki = np.where(ok, np.imag(b * np.conj(p)) / det, np.nan)
        return np.where(np.isfinite(kp), kp, np.nan), np.where(np.isfinite(ki), ki, np.nan)

    def closing_frequency(self) -> float | None:
        """Largest ``w > 0`` where the boundary returns to ``Ki = 0``: a root of
        ``Im(B(jw) P(jw)*)``, a real polynomial in ``w``."""
        def in_w(r):  # coefficients in w (highest first) of r(jw)
            m = r.size - 1
            return r * (1j ** np.arange(m, -1, -1))

        f = np.imag(np.polymul(in_w(self.rows[0]), np.conj(in_w(self.rows[1]))))
        f = np.trim_zeros(np.where(np.abs(f) > 1e-14 * np.max(np.abs(f), initial=0.0), f, 0.0),
                          "f")
        if f.size < 2:
            return None
        roots = _roots(f)
        scale = max(1.0, float(np.max(np.abs(roots))))
        pos = [r.real for r in roots if abs(r.imag) <= 1e-9 * scale and r.real > 1e-9 * scale]
        if not pos:
            return None
        w = max(pos)
        return w if np.isfinite(self.boundary([w])[0][0]) else None

    def to_json(self) -> dict:
        """The loop as a JSON-ready dict (its rows and label)."""
        return {"base": self.rows[0].tolist(), "kp_row": self.rows[1].tolist(),
                "ki_row": self.rows[2].tolist(), "label": self.label}


def _as_loop(item, kd: float, k: int) -> _Loop:
    if isinstance(item, AffineLoop):
        loop = _Loop(item.rows, item.exact, item.to_json(), item.boundary,
                     item.closing_frequency(), _row_scale(item.rows))
        _build_elements(loop)
        return loop
    if not is_plant(item) and not (isinstance(item, (tuple, list)) and len(item) == 2):
        raise InputError(f"plants[{k}] must be (num, den), a plant object (a python-control "
                         "system, a plant file) or an AffineLoop")
    n, d = as_num_den(item, static=True, what=f"plants[{k}]")
    return _plant_loop(n, d, kd)


@dataclass
class CommonSBLRegion(_Rings):
    """The intersection of the stable regions of several loops at fixed ``Kd`` (Figures
    5.14-5.15).  ``polygons``/``clipped``/``bounded``/``kp_intervals``/``tolerance`` as in
    :class:`SBLRegion` but for the points stable for **every** loop (:meth:`contains`: the exact
    test of every loop); ``boundaries[k]`` is loop ``k``'s locus (``{"w", "kp", "ki", "wmax",
    "w_close"}``, arrays) for plotting; ``kd[k]`` the ``Kd`` used for loop ``k`` (``None`` for an
    :class:`AffineLoop`, whose base holds it); ``rhp[k]`` its right-half-plane root counts on
    the grid ``[k, ki, kp]``; :meth:`plant_polygons` / :meth:`plant_contains` give loop ``k``'s
    own region (drawn from the same cells / exact).
    """

    loops: list
    kd: list
    boundaries: list
    bbox: tuple[float, float, float, float]
    kp_axis: np.ndarray
    ki_axis: np.ndarray
    rhp: np.ndarray
    polygons: list = field(default_factory=list)
    clipped: list = field(default_factory=list)
    ring_areas: list = field(default_factory=list)
    bounded: bool = True
    kp_intervals: list = field(default_factory=list)
    tolerance: dict = field(default_factory=dict)
    _loops: list = field(default_factory=list, repr=False)
    _cells: _Cells | None = field(default=None, repr=False)
    _own: dict = field(default_factory=dict, repr=False)

    @property
    def stable_grid(self) -> np.ndarray:
        """Grid points stable for every loop, ``[ki, kp]``."""
        return np.all(self.rhp == 0, axis=0)

    def contains(self, kp, ki) -> np.ndarray:
        """Whether ``(kp, ki)`` stabilises every loop (exact Routh tests).

        Parameters
        ----------
        kp, ki : array_like
            The gains (broadcast together).
        """
        return _exact_contains([lp.exact for lp in self._loops], kp, ki)

    def plant_polygons(self, k: int) -> tuple[list, list]:
        """``(polygons, clipped)`` of loop ``k``'s own stable region in the box.

        Parameters
        ----------
        k : int
            The loop's index in ``plants``.
        """
        if k not in self._own:
            pred = [st[:, k] for st in self._cells.stable]
            self._own[k] = _assemble(self._cells, pred, 0.25 / len(self.kp_axis))
        return self._own[k][:2]

    def plant_contains(self, k: int, kp, ki) -> np.ndarray:
        """Whether ``(kp, ki)`` stabilises loop ``k`` (exact Routh test).

        Parameters
        ----------
        k : int
            The loop's index in ``plants``.
        kp, ki : array_like
            The gains (broadcast together).
        """
        return _exact_contains([self._loops[k].exact], kp, ki)

    def to_json(self, max_points: int | None = None) -> dict:
        """JSON-ready dict; ``max_points`` decimates each boundary (:func:`decimate`).

        Parameters
        ----------
        max_points : int, optional
            The most samples kept per boundary (all when ``None``).
        """
        bounds = []
        for b in self.boundaries:
            w, kp, ki = (b["w"], b["kp"], b["ki"]) if max_points is None else decimate(
                b["w"], b["kp"], b["ki"], max_points)
            bounds.append({"w": w.tolist(), "kp": _nan_none(kp), "ki": _nan_none(ki),
                           "wmax": b["wmax"], "w_close": b["w_close"]})
        return {
            "loops": list(self.loops), "kd": list(self.kd),
            "bbox": {"kp": [self.bbox[0], self.bbox[1]], "ki": [self.bbox[2], self.bbox[3]]},
            "boundaries": bounds,
            "regions": _regions_json(self.polygons, self.clipped, self.ring_areas),
            "bounded": self.bounded, "stabilising_kp": self.kp_json(),
            "tolerance": dict(self.tolerance),
            "stable_somewhere": [bool(np.any(r == 0)) for r in self.rhp],
            "grid": {"kp": len(self.kp_axis), "ki": len(self.ki_axis)},
        }


def decimate(w, kp, ki, max_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At most ``max_points`` samples of a sampled locus, evenly spaced in index, first and last
    kept (for JSON output).

    Parameters
    ----------
    w, kp, ki : ndarray
        The sampled locus.
    max_points : int
        The most samples kept.
    """
    w = np.asarray(w)
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 2:
        raise InputError(f"max_points must be an integer >= 2, got {max_points!r}")
    if w.size <= max_points:
        return w, np.asarray(kp), np.asarray(ki)
    idx = np.unique(np.linspace(0, w.size - 1, max_points).round().astype(int))
    return w[idx], np.asarray(kp)[idx], np.asarray(ki)[idx]


def _kd_list(kd, count: int) -> list[float]:
    if np.ndim(kd) == 0:
        return [finite(kd, "kd")] * count
    try:
        vals = list(kd)
    except TypeError:
        raise InputError("kd must be a number or one number per plant") from None
    if len(vals) != count:
        raise InputError(f"kd has {len(vals)} entries but there are {count} plants")
    return [finite(v, f"kd[{k}]") for k, v in enumerate(vals)]


def common_stable_region(plants, kd=0.0, wmax: float | None = None, *, kp_range=None,
                         ki_range=None, resolution: int = DEFAULT_RESOLUTION,
                         samples: int = DEFAULT_SAMPLES) -> CommonSBLRegion:
    """The region of ``(Kp, Ki)`` stabilising every loop of ``plants`` for the fixed ``Kd``
    (Section 5.5.1.3: the intersection of the SBL regions of the four Kharitonov plants).

    ``plants``: a list of ``(num, den)`` pairs, plant objects (python-control systems, plant
    files, anything :func:`numeric.plant_input.as_num_den` takes alone) or
    :class:`AffineLoop` objects;
    ``kd``: one value, or one per plant (ignored for an ``AffineLoop``, whose ``Kd`` is in its
    base).  ``wmax`` (all loops) sets the sampled loci for drawing, default per loop as in
    :func:`stable_region`.  The region is one vertical decomposition by all loops' boundaries,
    each cell labelled by the exact test of every loop; the default box is chosen as in
    :func:`stable_region` for the common region.

    Parameters
    ----------
    plants : list
        The loops: ``(num, den)`` pairs, plant objects or :class:`AffineLoop`.
    kd : float or sequence of float, optional
        The fixed ``K_d``, one for all or one per plant.
    wmax : float, optional
        The upper frequency of the sampled loci.
    kp_range, ki_range : tuple of float, optional
        The box of the plane (chosen from the region when ``None``).
    resolution : int, optional
        Grid points per axis.
    samples : int, optional
        Points of each sampled locus.

    Returns
    -------
    CommonSBLRegion

    Examples
    --------
    >>> region = common_stable_region([([1], [1, 3, 3, 1]), ([1.2], [1, 3, 3, 1])])
    >>> bool(region.contains(1.0, 0.5)), bool(region.contains(1.0, 5.0))
    (True, False)
    """
    if isinstance(plants, (str, bytes)) or is_plant(plants) or not hasattr(plants, "__len__"):
        raise InputError("plants must be a list of plants ((num, den) pairs, python-control "
                         "systems, plant objects) or AffineLoops, e.g. [G1, G2]")
    plants = list(plants)
    if not 1 <= len(plants) <= MAX_PLANTS:
        raise InputError(f"plants must have 1..{MAX_PLANTS} entries, got {len(plants)}")
    kds = _kd_list(kd, len(plants))
    resolution = _resolution(resolution)
    if wmax is not None:
        wmax = validate_wmax(wmax)
    loops = [_as_loop(item, kds[k], k) for k, item in enumerate(plants)]
    boundaries = []
    for lp in loops:
        wm = lp.default_wmax if wmax is None else wmax
        w = _w_grid(wm, samples)
        kp, ki = lp.boundary(w)
        boundaries.append({"w": w, "kp": kp, "ki": ki, "wmax": float(wm), "w_close": lp.w_close})
    sol = _solve(loops, kp_range, ki_range, resolution)
    return CommonSBLRegion(
        loops=[lp.describe for lp in loops],
        kd=[None if isinstance(item, AffineLoop) else kds[k] for k, item in enumerate(plants)],
        boundaries=boundaries, bbox=sol.bbox, kp_axis=sol.kp_axis, ki_axis=sol.ki_axis,
        rhp=sol.rhp, polygons=sol.polygons, clipped=sol.clipped, ring_areas=sol.areas,
        bounded=sol.bounded,
        kp_intervals=sol.kp_intervals, tolerance=sol.tolerance, _loops=loops,
        _cells=sol.cells,
    )
