"""How far a regenerated value is from the printed one: the relative difference, its band and a
short text for people (``2.0 %``, ``×10⁴``).

A ledger entry (:func:`reports.ledger.assess`) compares ``regenerated`` with the claim's true value
``printed * scale``; :func:`relative_difference` is ``|regenerated - value| / |value|`` (for a
formula the thesis gets wrong, ``regenerated`` is the as-printed formula's value and
``corrected`` the corrected one: the difference measured is the one the status is about).

Bands (:data:`BANDS`, from good to bad), decided by :func:`difference` (:func:`band` from the
numbers alone):

``within``   within the claim's tolerance, by the ledger's own rule (:func:`within_tolerance`);
``lt10``     < 10 %;
``lt100``    < 100 % and within a factor of 10 (same order of magnitude);
``ge100``    ≥ 100 % but within a factor of 10 (``×3.2``, or the opposite sign);
``x10``      a factor of 10 or more either way (``×10⁴``, ``×10⁻³``), an infinite value against a
             finite one, or a regenerated 0 against a printed non-zero value;
``na``       no numeric difference: no regenerated value (or NaN), a non-numeric value (a
             formula, a list, a word) that does not match, or a printed 0 outside its
             tolerance (no relative size; the text then gives the absolute difference).

Written here because no library measures a printed-vs-regenerated gap in these bands.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

from reports.claims import as_number, width
from reports.ledger import within

#: band -> legend text, from good to bad.
BANDS = {
    "within": "within tolerance",
    "lt10": "< 10 %",
    "lt100": "< 100 %",
    "ge100": "≥ 100 %, within ×10",
    "x10": "≥ ×10 (order of magnitude)",
    "na": "no numeric difference",
}
#: A factor of at least this much either way is an order-of-magnitude difference.
ORDER = 10.0

_SUP = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def _value(entry: dict) -> float | None:
    """The claim's true value ``printed * scale`` as a float (``None`` for a string)."""
    p = as_number(entry.get("printed"))
    if p is None:
        return None
    scale = entry.get("scale", 1.0)
    return p * scale if scale != 1.0 and math.isfinite(p) else p


def _regenerated(entry: dict) -> float | None:
    r = as_number(entry.get("regenerated"))
    return None if r is None or math.isnan(r) else r


def relative_difference(claim: dict) -> float | None:
    """``|regenerated - printed*scale| / |printed*scale|`` of a ledger entry.

    ``0.0`` for equal infinities, ``inf`` for an infinity against a finite value or a different
    infinity; ``None`` when either value is not a number (missing, NaN, a string, a list) or the
    printed value is 0 (no relative size)."""
    t, r = _value(claim), _regenerated(claim)
    if t is None or r is None or math.isnan(t):
        return None
    if math.isinf(t) or math.isinf(r):
        return 0.0 if r == t else math.inf
    if t == 0:
        return None
    return abs(r - t) / abs(t)


def factor(claim: dict) -> float | None:
    """``|regenerated| / |printed*scale|`` (the order-of-magnitude factor), ``None`` where
    :func:`relative_difference` is ``None`` or a value is infinite."""
    t, r = _value(claim), _regenerated(claim)
    if t is None or r is None or t == 0 or not (math.isfinite(t) and math.isfinite(r)):
        return None
    return abs(r) / abs(t)


def relative_tolerance(claim: dict) -> float:
    """The claim's tolerance half-width relative to its value (``max(abs/|value|, rel)``);
    ``0.0`` for a printed 0, a string or an infinity (compared exactly)."""
    t = _value(claim)
    if t is None or t == 0 or not math.isfinite(t):
        return 0.0
    return width(claim.get("tolerance") or {}, t) / abs(t)


def band(rel: float | None, tolerance: float, fac: float | None = None) -> str:
    """The band (:data:`BANDS`) of a relative difference ``rel`` given the relative tolerance
    ``tolerance`` (:func:`relative_tolerance`) and, optionally, the factor
    ``|regenerated|/|printed|`` (:func:`factor`) that decides an order of magnitude."""
    if rel is None or math.isnan(rel):
        return "na"
    if rel <= tolerance:
        return "within"
    if math.isinf(rel):
        return "x10"
    if fac is not None and (fac == 0 or fac >= ORDER or fac <= 1 / ORDER):
        return "x10"
    if fac is None and rel >= ORDER - 1:  # |r| >= 10 |t| when the sign is the same
        return "x10"
    if rel < 0.1:
        return "lt10"
    if rel < 1.0:
        return "lt100"
    return "ge100"


def _sig(x: float, digits: int = 2) -> str:
    """``x`` with ``digits`` significant digits, whole from 10 on (``3.3``, ``45``, ``200``)."""
    return f"{x:.0f}" if x >= 10 else f"{x:.{digits}g}"


def _percent(rel: float) -> str:
    """``1.9 %``, ``45 %``, ``200 %``; ``< 0.01 %`` below (round-off, mostly)."""
    pct = rel * 100
    return "< 0.01 %" if pct < 0.01 else _sig(pct) + " %"


def _power(f: float) -> str:
    """``×10⁴`` for a factor of about 10^4 (rounded to the nearest power), ``×10⁻³``."""
    return "×10" + str(round(math.log10(f))).translate(_SUP)


def _abs_text(claim: dict) -> str:
    t, r = _value(claim), _regenerated(claim)
    if t is None or r is None or math.isnan(t) or math.isinf(r):
        return ""
    return "0" if r == t else f"|Δ| = {abs(r - t):.2g}"


def difference_text(claim: dict) -> str:
    """A short text for people: ``0`` (equal numbers), ``< 0.01 %``, ``1.9 %``, ``45 %``,
    ``×3.2``, ``×10⁴``, ``×10⁻³``, ``×0`` (regenerated 0), ``opposite sign, 200 %``,
    ``∞ vs finite``, ``|Δ| = 3e-05`` (printed 0), ``equal`` (equal strings), ``no value`` (no
    regenerated value), ``not numeric`` (a value that is not a number and does not match)."""
    rel = relative_difference(claim)
    if rel is None:
        if _value(claim) == 0 and _regenerated(claim) is not None:
            return _abs_text(claim)
        if _strings_equal(claim):
            return "equal"
        r = claim.get("regenerated")
        if r is None or (isinstance(r, float) and math.isnan(r)):
            return "no value"
        return "not numeric"
    if math.isinf(rel):
        return "∞ vs finite" if math.isinf(_value(claim) or 0) != math.isinf(
            _regenerated(claim) or 0) else "opposite infinity"
    if rel == 0:
        return "0"
    fac = factor(claim)
    sign = ""
    t, r = _value(claim), _regenerated(claim)
    if t is not None and r is not None and r * t < 0:
        sign = "opposite sign, "
    if fac == 0:
        return "×0"
    if fac is not None and (fac >= ORDER or fac <= 1 / ORDER):
        return sign + _power(fac)
    if rel < 1.0:
        return sign + _percent(rel)
    if fac is not None and not sign:
        return "×" + _sig(fac)
    return sign + _percent(rel)


def within_tolerance(claim: dict) -> bool:
    """Whether the entry's ``regenerated`` is within its tolerance of ``printed * scale``: the
    ledger's own rule (:func:`reports.ledger.within`, an absolute half-width), so that the band
    ``within`` and a reproduced status never disagree at a boundary."""
    value = _value(claim)
    target = SimpleNamespace(value=claim.get("printed") if value is None else value,
                             tolerance=claim.get("tolerance") or {})
    return within(claim.get("regenerated"), target)


def difference(claim: dict) -> dict:
    """``{"rel", "band", "text"}`` of a ledger entry (``rel`` is ``None`` where there is no
    relative size; an infinite ``rel`` is kept as ``inf``).  The band is ``within`` exactly when
    :func:`within_tolerance` holds (this also covers a printed 0 and equal strings), else
    :func:`band` of the relative difference and the factor."""
    rel = relative_difference(claim)
    b = "within" if within_tolerance(claim) else band(rel, 0.0, factor(claim))
    return {"rel": rel, "band": b, "text": difference_text(claim)}


def _strings_equal(claim: dict) -> bool:
    p, r = claim.get("printed"), claim.get("regenerated")
    return (isinstance(p, str) and as_number(p) is None and isinstance(r, str)
            and r.strip() == p.strip())


def band_of(claim: dict) -> str:
    """The band of a ledger entry (:func:`difference`'s ``band``)."""
    return difference(claim)["band"]


__all__ = ["BANDS", "band", "band_of", "difference", "difference_text", "factor",
           "relative_difference", "relative_tolerance", "within_tolerance"]
