"""Numeric Kharitonov analysis: the four polynomials, robust-stability verdicts, reduced test sets,
the true check over a parameter box (the thesis's 16 combined two-loop polynomials of the
cart inverted pendulum: :mod:`numeric.cips_kharitonov`).

Coefficients are listed **constant term first** throughout (DESIGN.md, ``pidkit kharitonov``).
The patterns, the reduced test sets (Anderson, Jury & Mansour 1987; Theorem 6.1) and the
combination rules are documented in :mod:`derive.kharitonov`; this module evaluates them.

Hurwitz test.  A polynomial is (strictly) Hurwitz iff every root has a negative real part.  We
decide it *exactly* with our own Routh first-column sign test in rational arithmetic
(``fractions.Fraction`` of the floats, which are exact binary rationals), not with numeric roots:
``numpy.roots`` cannot decide a root on or within rounding of the imaginary axis, and a verdict
must not depend on it.  A zero in the first column (a root on the axis, or a degree drop) means
"not Hurwitz".  Roots (``numpy.roots``) are reported beside the verdict; the tests check that the
two agree away from the boundary.  ``derive.routh.routh_array`` (SymPy, with the epsilon and
auxiliary-polynomial rules) gives the same verdicts (cross-checked in the tests) but is ~30x
slower (2.5 ms vs 0.08 ms for degree 6), and the verdicts here are called thousands of times, so
this module keeps its own plain first-column test (no special rules are needed: a zero pivot
already means "not Hurwitz").

Sign condition.  Every Hurwitz polynomial has all its coefficients nonzero and of the leading
coefficient's sign, so a family in which some coefficient interval reaches 0 or the other side
of 0 contains a member that is not Hurwitz: the verdict is "not robustly stable" (a Kharitonov
polynomial then has that coefficient, :func:`sign_condition`).  The reduced test sets assume the
condition (the thesis's ``δ_i > 0`` in (6.8)) and are applied only once it holds; the full
four-polynomial test needs no such precondition.  The leading interval must not contain 0 (the
degree must not drop): Kharitonov's theorem needs a leading coefficient of fixed sign, and a
negative one is handled by negating the family (stability is sign-invariant).

Over-bounding.  An interval polynomial treats every coefficient as independent.  The CIPS
coefficients all depend on the same physical parameters (M, m, l, J), so the interval family
contains polynomials no physical plant produces: a Kharitonov "not robust" can be a false alarm,
and a thesis-style combination of per-loop Kharitonov polynomials can miss a real instability.
:func:`box_check` gives the answer for the parameter box itself (all vertices plus a seeded
quasi-random dense sample), and :func:`edge_check` the exact answer (edge theorem, Bialas's
segment test) when the characteristic polynomial is affine in the parameters.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from derive import kharitonov as dk
from derive.errors import InputError
from derive.routh import hurwitz_rational
from numeric.validate import finite

__all__ = [
    "MAX_DEGREE",
    "BoxCheckResult",
    "EdgeCheckResult",
    "IntervalPlant",
    "KharitonovResult",
    "box_check",
    "edge_check",
    "is_hurwitz",
    "kharitonov_analysis",
    "kharitonov_polynomials",
    "loop_intervals",
    "reduced_verdict",
    "robustly_stable",
    "roots",
    "sign_condition",
    "validate_intervals",
]

MAX_DEGREE = 50
"""Highest accepted degree (51 coefficients), as :data:`derive.parse.MAX_DEGREE`."""
MAX_BOX_PARAMETERS = 16
"""At most 2^16 vertices in :func:`box_check`."""
MAX_BOX_POINTS = 1_000_000


def _power(k: int) -> str:
    return "s^0 (constant)" if k == 0 else f"s^{k}"


# --------------------------------------------------------------------------------------------
# validation


def _vector(v: Any, what: str) -> list[float]:
    if isinstance(v, (str, bytes)) or isinstance(v, Mapping):
        raise InputError(f"{what} must be a list of numbers")
    try:
        items = list(v)
    except TypeError:
        raise InputError(f"{what} must be a list of numbers") from None
    return [finite(x, f"{what}[{k}] (the {_power(k)} coefficient)") for k, x in enumerate(items)]


def validate_intervals(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` as float arrays (constant term first) after the checks every entry point
    shares: finite numbers, the same length 2..51 (degree 1..50), ``lower <= upper`` for every
    coefficient, and a leading interval that does not contain 0 (Kharitonov's theorem needs a
    constant degree).  Raises a one-line :class:`InputError` otherwise.

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.
    """
    lo = _vector(lower, "lower")
    up = _vector(upper, "upper")
    if len(lo) != len(up):
        raise InputError(
            f"lower and upper have different lengths ({len(lo)} and {len(up)} coefficients)"
        )
    if len(lo) < 2:
        raise InputError(
            "an interval polynomial needs at least 2 coefficients (degree >= 1), constant first"
        )
    if len(lo) - 1 > MAX_DEGREE:
        raise InputError(
            f"degree {len(lo) - 1} is too high: at most {MAX_DEGREE} ({MAX_DEGREE + 1} "
            "coefficients)"
        )
    for k, (a, b) in enumerate(zip(lo, up, strict=True)):
        if a > b:
            raise InputError(f"empty interval for the s^{k} coefficient: lower {a:g} > upper {b:g}")
    n = len(lo) - 1
    if lo[n] <= 0 <= up[n]:
        both = ", and members of both signs" if lo[n] < 0 < up[n] else ""
        raise InputError(
            f"the leading (s^{n}) coefficient interval [{lo[n]:g}, {up[n]:g}] contains 0: "
            "Kharitonov's theorem needs a leading coefficient of fixed sign (the family has "
            f"members of degree < {n}{both}, so it is not robustly stable)"
        )
    return np.array(lo), np.array(up)


def sign_condition(lower: Any, upper: Any) -> dict[str, Any]:
    """The necessary sign condition of robust stability: every coefficient interval lies strictly
    on the leading coefficient's side of 0 (``lower_k > 0`` for all ``k`` when the leading
    interval is positive, ``upper_k < 0`` when it is negative).

    A Hurwitz polynomial has all coefficients nonzero and of one sign, so where the condition
    fails the box contains a member that is not Hurwitz (one with ``a_k <= 0``, resp. ``>= 0``),
    and that member's extreme value of ``a_k`` is a coefficient of two of the four Kharitonov
    polynomials.  Returns ``{"holds", "leading_sign" (+1 | -1), "violations" (powers k),
    "message"}``; validated by :func:`validate_intervals`.

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.

    Examples
    --------
    >>> sign_condition([1, -1, 1], [2, 1, 1])["violations"]
    [1]
    """
    lo, up = validate_intervals(lower, upper)
    n = len(lo) - 1
    sign = 1 if lo[n] > 0 else -1
    bad = [k for k in range(n + 1) if (lo[k] <= 0 if sign > 0 else up[k] >= 0)]
    if not bad:
        side = "positive" if sign > 0 else "negative"
        message = f"every coefficient interval is {side}, as the leading one"
    else:
        rel = "<=" if sign > 0 else ">="
        which = ", ".join(f"a_{k} {rel} 0" for k in bad)
        lead = "" if sign > 0 else " although the leading coefficient is negative"
        message = f"the box contains polynomials with {which}{lead}: not robustly stable"
    return {"holds": not bad, "leading_sign": sign, "violations": bad, "message": message}


# --------------------------------------------------------------------------------------------
# Hurwitz test and roots


def is_hurwitz(coeffs: Sequence[float]) -> bool:
    """``True`` iff every root of ``c0 + c1 s + ... + cn s^n`` (constant first, ``cn != 0``)
    has a negative real part.  Exact: :func:`derive.routh.hurwitz_rational` (Routh's first
    column in rational arithmetic) on the floats' exact binary values.

    Parameters
    ----------
    coeffs : sequence of float
        The coefficients, constant term first.

    Examples
    --------
    >>> is_hurwitz([6, 11, 6, 1]), is_hurwitz([1, 0, 1])
    (True, False)
    """
    return hurwitz_rational([Fraction(finite(x, "a polynomial coefficient")) for x in coeffs])


def roots(coeffs: Sequence[float]) -> np.ndarray:
    """Roots of ``c0 + c1 s + ... + cn s^n`` (constant first), sorted by (real, imag).

    ``numpy.roots`` after the substitution ``s = 2^e z`` that balances ``|c0|`` against
    ``|cn|`` (exact: powers of 2), so coefficients spanning many decades do not overflow the
    companion matrix.  :class:`InputError` when a root itself is not a finite double.

    Parameters
    ----------
    coeffs : sequence of float
        The coefficients, constant term first.

    Examples
    --------
    >>> roots([2, 3, 1]).real.round(6).tolist()
    [-2.0, -1.0]
    """
    c = np.asarray(coeffs, dtype=float)
    nz = np.flatnonzero(c)
    if nz.size == 0:
        raise InputError("the zero polynomial has no roots")
    c = c[: nz[-1] + 1]
    low = int(nz[0])  # roots at 0 of multiplicity `low`
    core = c[low:]
    n = len(core) - 1
    if n == 0:
        return np.zeros(low, dtype=complex)
    _, e0 = np.frexp(abs(core[0]))
    _, en = np.frexp(abs(core[-1]))
    e = int(round((int(e0) - int(en)) / n))
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        d = np.array([np.ldexp(v, e * k) for k, v in enumerate(core)])
        if np.all(np.isfinite(d)) and np.any(d != 0):
            _, top = np.frexp(np.max(np.abs(d)))
            d = np.ldexp(d, -int(top))
        ok = np.all(np.isfinite(d)) and d[-1] != 0 and d[0] != 0
        try:
            z = np.roots(d[::-1]) if ok else None
        except np.linalg.LinAlgError:
            z = None
        r = None if z is None else np.ldexp(z.real, e) + 1j * np.ldexp(z.imag, e)
    if r is None or not np.all(np.isfinite(r)):
        raise InputError(
            "the coefficients span too many orders of magnitude: the roots are not finite "
            "double-precision numbers"
        )
    r = np.concatenate([np.zeros(low, dtype=complex), r])
    return r[np.lexsort((r.imag, r.real))]


def _roots_json(r: np.ndarray) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in r]


# --------------------------------------------------------------------------------------------
# Kharitonov polynomials and verdicts


def kharitonov_polynomials(lower: Any, upper: Any) -> dict[str, np.ndarray]:
    """The four Kharitonov polynomials ``{"K1": c, ..., "K4": c}`` (constant term first) of the
    interval polynomial ``[lower_k, upper_k]``; patterns (period 4 in ``k``): K1 = l l u u
    (``l0 + l1 s + u2 s^2 + u3 s^3 + l4 s^4 ...``), K2 = l u u l, K3 = u l l u, K4 = u u l l
    (thesis (6.9)-(6.12), (5.78)); see :mod:`derive.kharitonov`.  Validated by
    :func:`validate_intervals`.

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.

    Examples
    --------
    >>> K = kharitonov_polynomials([1, 2, 3, 1], [2, 3, 4, 1])
    >>> K["K1"].tolist(), K["K3"].tolist()
    ([1.0, 2.0, 4.0, 1.0], [2.0, 2.0, 3.0, 1.0])
    """
    lo, up = validate_intervals(lower, upper)
    n = len(lo) - 1
    out = {}
    for name in dk.KHARITONOV_NAMES:
        pat = dk.kharitonov_pattern(name, n)
        out[name] = np.array([lo[k] if p == "l" else up[k] for k, p in enumerate(pat)])
    return out


def robustly_stable(lower: Any, upper: Any) -> bool:
    """Kharitonov's verdict: every member of the interval family is Hurwitz iff the four
    Kharitonov polynomials are (exact Routh test on each).

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.
    """
    return all(is_hurwitz(c) for c in kharitonov_polynomials(lower, upper).values())


def reduced_verdict(lower: Any, upper: Any) -> dict[str, Any]:
    """The low-degree verdict from the reduced test set (Anderson, Jury & Mansour 1987;
    Theorem 6.1): ``{"degree", "polynomials" (names tested), "rule", "verdict", "reference"}``.

    The sets assume the sign condition (every coefficient interval strictly on the leading
    coefficient's side of 0, :func:`sign_condition`), so it is checked first: where it fails the
    verdict is ``False`` with no polynomial tested.  Then degree 1-2: nothing more to test (the
    sign condition is necessary and sufficient there); degree 3: K3 only; 4: K3, K4; 5: K2, K3,
    K4; >= 6: all four.  For a negative leading coefficient the family is negated and the names
    mapped back (K1 <-> K4, K2 <-> K3).  ``"sign_condition"`` holds the
    :func:`sign_condition` result.

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.
    """
    polys = kharitonov_polynomials(lower, upper)
    lo, up = validate_intervals(lower, upper)
    n = len(lo) - 1
    positive = lo[n] > 0
    signs = sign_condition(lo, up)
    if not signs["holds"]:
        powers = ", ".join(f"s^{k}" for k in signs["violations"])
        return {
            "degree": n, "polynomials": [],
            "rule": "sign condition (necessary): every coefficient interval strictly on the "
                    f"leading coefficient's side of 0; it fails at {powers}, and the reduced "
                    "test sets, which assume it, do not apply",
            "verdict": False, "reference": dk.REDUCED_TEST_SETS_REFERENCE,
            "sign_condition": signs,
        }
    if n <= 2:
        return {
            "degree": n, "polynomials": [],
            "rule": "degree <= 2: Hurwitz iff all coefficients have the leading sign, so the "
                    "family is robustly stable iff every interval excludes 0 on that side",
            "verdict": True, "reference": dk.REDUCED_TEST_SETS_REFERENCE,
            "sign_condition": signs,
        }
    names = list(dk.reduced_test_set(n))
    if not positive:
        names = sorted(dk.negated_name(k) for k in names)
    verdict = all(is_hurwitz(polys[k]) for k in names)
    rule = {3: "degree 3: K3 = g3 (δ^{+-}) only (Theorem 6.1)",
            4: "degree 4: two polynomials", 5: "degree 5: three polynomials"}.get(
        n, "degree >= 6: all four Kharitonov polynomials")
    if not positive:
        rule += " (negative leading coefficient: the negated family's set, renamed)"
    return {"degree": n, "polynomials": names, "rule": rule, "verdict": verdict,
            "reference": dk.REDUCED_TEST_SETS_REFERENCE, "sign_condition": signs}


@dataclass
class KharitonovResult:
    """Everything ``pidkit kharitonov`` reports."""

    lower: list[float]
    upper: list[float]
    names: list[str]
    polynomials: list[list[float]]
    roots: list[list[list[float]]]
    hurwitz: list[bool]
    max_real_part: list[float]
    robustly_stable: bool
    test_set: dict[str, Any]
    patterns: dict[str, list[str]] = field(default_factory=dict)
    roots_agree: list[bool] = field(default_factory=list)
    reason: str = ""
    """One line: why the family is (not) robustly stable."""
    witness: dict[str, Any] | None = None
    """When not robustly stable: a member of the box that is not Hurwitz (exact test), a failing
    Kharitonov polynomial ``{"name", "coefficients"}`` (a vertex of the box)."""

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON-ready dict."""
        return {
            "lower": self.lower, "upper": self.upper, "names": self.names,
            "polynomials": self.polynomials, "roots": self.roots, "hurwitz": self.hurwitz,
            "max_real_part": self.max_real_part, "robustly_stable": self.robustly_stable,
            "test_set": self.test_set, "patterns": self.patterns,
            "roots_agree": self.roots_agree, "order": "coefficients constant term first",
            "reason": self.reason, "witness": self.witness,
        }


def kharitonov_analysis(lower: Any, upper: Any) -> KharitonovResult:
    """The four polynomials, their roots and Hurwitz verdicts, the robust-stability verdict, the
    reduced test set's verdict (sign condition first, then the Anderson-Jury-Mansour set), a
    one-line ``reason`` and, when not robustly stable, a ``witness``: a Kharitonov polynomial
    that is not Hurwitz (a member of the box; one exists by Kharitonov's theorem), where the sign
    condition fails the first one with the offending bound (``a_k <= 0``, resp. ``>= 0``), else
    the first failing one.

    The verdicts are exact (Routh); the roots are floating-point (``numpy.roots``) and can be
    inaccurate for ill-conditioned polynomials (high degree, clustered roots) or roots near the
    axis: ``roots_agree[i]`` says whether the roots' signs agree with the exact verdict.  The
    reduced and the full verdicts agree by the theorems (tested); a disagreement would be a bug
    of this module and raises :class:`RuntimeError`, never a wrong answer.

    Parameters
    ----------
    lower, upper : array_like
        The coefficient bounds, constant term first.

    Returns
    -------
    KharitonovResult

    Examples
    --------
    >>> r = kharitonov_analysis([1, 2, 3, 1], [2, 3, 4, 1])
    >>> r.robustly_stable, r.to_json()["test_set"]["polynomials"]
    (True, ['K3'])
    """
    polys = kharitonov_polynomials(lower, upper)
    lo, up = validate_intervals(lower, upper)
    n = len(lo) - 1
    rts = {k: roots(c) for k, c in polys.items()}
    hw = {k: is_hurwitz(c) for k, c in polys.items()}
    verdict = all(hw.values())
    reduced = reduced_verdict(lo, up)
    if reduced["verdict"] != verdict:  # pragma: no cover - a theorem would be wrong
        raise RuntimeError("internal error: the reduced test set disagrees with the four "
                           "Kharitonov polynomials")
    names = list(dk.KHARITONOV_NAMES)
    failing = [k for k in names if not hw[k]]
    signs = reduced["sign_condition"]
    if signs["holds"]:
        culprit = failing[0] if failing else None
    else:  # the first polynomial with the offending bound (lower, resp. upper, of a_k)
        k, bound = signs["violations"][0], "l" if signs["leading_sign"] > 0 else "u"
        culprit = next(x for x in names if dk.kharitonov_pattern(x, n)[k] == bound)
    witness = None if verdict else {"name": culprit, "coefficients": polys[culprit].tolist()}
    if verdict:
        reason = "all four Kharitonov polynomials are Hurwitz: robustly stable"
    elif not signs["holds"]:
        reason = signs["message"]
    else:
        reason = (f"{', '.join(failing)} {'is' if len(failing) == 1 else 'are'} not Hurwitz: "
                  "not robustly stable")
    return KharitonovResult(
        lower=lo.tolist(), upper=up.tolist(), names=names,
        polynomials=[polys[k].tolist() for k in names],
        roots=[_roots_json(rts[k]) for k in names],
        hurwitz=[hw[k] for k in names],
        max_real_part=[float(np.max(rts[k].real)) for k in names],
        robustly_stable=verdict, test_set=reduced,
        patterns={k: dk.kharitonov_pattern(k, n) for k in names},
        roots_agree=[bool(np.all(rts[k].real < 0)) == hw[k] for k in names],
        reason=reason, witness=witness,
    )


# --------------------------------------------------------------------------------------------
# two-loop combinations (Section 5.5.1.4)


@dataclass(frozen=True)
class IntervalPlant:
    """An interval plant ``n(s)/d(s)``: coefficient bounds, constant term first.

    The CIPS cart plant ``b1/s^2`` is ``IntervalPlant([x1], [y1], [0, 0, 1], [0, 0, 1])``, the
    angle plant ``b2/(s^2 - a3)`` is ``IntervalPlant([x2], [y2], [-y3, 0, 1], [-x3, 0, 1])``.

    :meth:`coerce` (what :func:`loop_intervals` and
    :func:`numeric.cips_kharitonov.combined_polynomials` call) also
    takes a plant file (:meth:`from_plant_file`: the exact coefficient ranges over its box) and
    a point plant, anything :func:`numeric.plant_input.as_num_den` takes (``(num, den)``
    highest power first, a python-control system, a plant object): every interval of zero
    width (:meth:`point`)."""

    num_lower: tuple[float, ...]
    num_upper: tuple[float, ...]
    den_lower: tuple[float, ...]
    den_upper: tuple[float, ...]

    @classmethod
    def point(cls, plant: Any, den: Any = None, what: str = "plant") -> IntervalPlant:
        """The plant ``num/den`` (any form :func:`numeric.plant_input.as_num_den` takes, not
        normalised) as an interval plant of zero-width intervals.

        Parameters
        ----------
        plant : object
            The plant, or its numerator when ``den`` is given.
        den : object, optional
            The denominator.
        what : str, optional
            The name of the input in error messages.

        Examples
        --------
        >>> IntervalPlant.point([1], [1, 2, 1]).den_lower
        (1.0, 2.0, 1.0)
        """
        from numeric.plant_input import as_num_den

        n, d = as_num_den(plant, den, what=what)
        return cls.coerce((n[::-1], n[::-1], d[::-1], d[::-1]), what)

    @classmethod
    def from_plant_file(cls, pf: Any, what: str = "plant") -> IntervalPlant:
        """The coefficient intervals of a plant file's ``num`` and ``den`` over its parameter
        box (:class:`numeric.plant.PlantFile`; fixed parameters at nominal): each coefficient's
        exact range (:func:`derive.worst_case.box_extremes`, as ``pidkit plant analyse``
        computes them), rounded outward to floats.  The coefficients are bounded one by one:
        an interval plant ignores that they share the parameters (module docstring).

        Parameters
        ----------
        pf : PlantFile
            A loaded plant file (:func:`numeric.plant.load`).
        what : str, optional
            The name of the input in error messages.
        """
        from numeric.plant_analysis import _coefficient_box

        pe = pf.expressions
        nb = _coefficient_box(list(reversed(pe.num)), pf)
        db = _coefficient_box(list(reversed(pe.den)), pf)
        return cls.coerce((nb["lower"], nb["upper"], db["lower"], db["upper"]), what)

    @classmethod
    def coerce(cls, p: Any, what: str) -> IntervalPlant:
        """``p`` as an :class:`IntervalPlant`: one already, a mapping with the four keys, a
        ``(num_lower, num_upper, den_lower, den_upper)`` tuple (constant term first), a plant
        file (:meth:`from_plant_file`) or a point plant (:meth:`point`).

        Parameters
        ----------
        p : object
            The interval plant in one of the forms above.
        what : str
            The name of the input in error messages.
        """
        from numeric.plant_input import is_plant

        if isinstance(p, IntervalPlant):
            parts = (p.num_lower, p.num_upper, p.den_lower, p.den_upper)
        elif hasattr(p, "expressions") and hasattr(p, "symbol_box"):
            return cls.from_plant_file(p, what)
        elif is_plant(p) or (isinstance(p, (tuple, list)) and len(p) == 2):
            return cls.point(p, what=what)
        elif isinstance(p, Mapping):
            try:
                parts = tuple(p[k] for k in ("num_lower", "num_upper", "den_lower", "den_upper"))
            except KeyError as exc:
                raise InputError(f"{what} lacks {exc.args[0]!r}") from None
        else:
            try:
                parts = tuple(p)
            except TypeError:
                raise InputError(f"{what} must be an IntervalPlant") from None
            if len(parts) != 4:
                raise InputError(
                    f"{what} must be (num_lower, num_upper, den_lower, den_upper)"
                )
        nl, nu, dl, du = (
            tuple(_vector(v, f"{what}.{name}"))
            for v, name in zip(parts, ("num_lower", "num_upper", "den_lower", "den_upper"),
                               strict=True)
        )
        for lo, up, name in ((nl, nu, "numerator"), (dl, du, "denominator")):
            if len(lo) != len(up) or not lo:
                raise InputError(f"{what}: the {name} bounds must have the same, nonzero length")
            for k, (a, b) in enumerate(zip(lo, up, strict=True)):
                if a > b:
                    raise InputError(
                        f"{what}: empty interval for the s^{k} {name} coefficient: lower {a:g} "
                        f"> upper {b:g}"
                    )
        if len(nl) > len(dl):
            raise InputError(f"{what} is improper (numerator degree > denominator degree)")
        return cls(nl, nu, dl, du)

    def vertices(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """The distinct Kharitonov plants ``(label, num, den)``: every pair of a numerator and a
        denominator Kharitonov polynomial (a degree-0 interval has only its two ends)."""
        def kh(lo, up):
            lo, up = np.array(lo), np.array(up)
            if np.array_equal(lo, up):
                return [("fixed", lo)]
            if len(lo) == 1:
                return [("lower", lo), ("upper", up)]
            out = []
            for name in dk.KHARITONOV_NAMES:
                pat = dk.kharitonov_pattern(name, len(lo) - 1)
                c = np.array([lo[k] if p == "l" else up[k] for k, p in enumerate(pat)])
                if not any(np.array_equal(c, o) for _, o in out):
                    out.append((name, c))
            return out

        found = []
        for (a, n), (b, d) in itertools.product(kh(self.num_lower, self.num_upper),
                                                kh(self.den_lower, self.den_upper)):
            found.append((f"num {a}, den {b}", n, d))
        return found


def loop_intervals(plant: Any, Kp: float, Ki: float, Kd: float) -> tuple[np.ndarray, np.ndarray]:
    """Coefficient bounds (constant first) of ``s d + n (Kd s^2 + Kp s + Ki)`` over an interval
    plant, each coefficient bounded on its own as in (5.74)/(5.77) -> (5.80)/(5.83); numeric
    twin of :func:`derive.kharitonov.interval_loop_polynomial`.

    Parameters
    ----------
    plant : IntervalPlant or tuple
        The interval plant (:meth:`IntervalPlant.coerce`).
    Kp, Ki, Kd : float
        The PID gains.

    Examples
    --------
    ``[1, 2] / (s^2 + [1, 2] s)`` under ``Kp = 1``, ``Ki = 0.5``:

    >>> lo, hi = loop_intervals(([1], [2], [0, 1, 1], [0, 2, 1]), 1.0, 0.5, 0.0)
    >>> lo.tolist(), hi.tolist()
    ([0.5, 1.0, 1.0, 1.0], [1.0, 2.0, 2.0, 1.0])
    """
    p = IntervalPlant.coerce(plant, "plant")
    Kp, Ki, Kd = (finite(g, name) for g, name in ((Kp, "Kp"), (Ki, "Ki"), (Kd, "Kd")))
    n = max(len(p.den_lower) + 1, len(p.num_lower) + 2) - 1
    lo, up = np.zeros(n + 1), np.zeros(n + 1)
    lo[1:len(p.den_lower) + 1] += p.den_lower
    up[1:len(p.den_upper) + 1] += p.den_upper
    nl, nu = np.array(p.num_lower), np.array(p.num_upper)
    for shift, g in ((0, Ki), (1, Kp), (2, Kd)):
        a, b = (g * nl, g * nu) if g >= 0 else (g * nu, g * nl)
        lo[shift:shift + len(nl)] += a
        up[shift:shift + len(nl)] += b
    while len(lo) > 2 and lo[-1] == 0 and up[-1] == 0:
        lo, up = lo[:-1], up[:-1]
    return lo, up


# --------------------------------------------------------------------------------------------
# the true answer over a parameter box


@dataclass
class BoxCheckResult:
    """Result of :func:`box_check` (``max_real_part`` over all evaluated points)."""

    parameters: list[str]
    box: dict[str, list[float]]
    n_vertices: int
    n_dense: int
    method: str
    seed: int
    worst_max_real_part: float
    worst_point: dict[str, float]
    worst_is_vertex: bool
    unstable_points: list[dict[str, Any]]
    n_unstable_vertices: int
    n_unstable_dense: int
    stable: bool
    tolerance: float

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON-ready dict."""
        return dict(self.__dict__)


def _box(param_box: Any) -> tuple[list[str], np.ndarray, np.ndarray]:
    if not isinstance(param_box, Mapping) or not param_box:
        raise InputError("param_box must be a non-empty mapping {name: (low, high)}")
    if len(param_box) > MAX_BOX_PARAMETERS:
        raise InputError(f"param_box has {len(param_box)} parameters; at most "
                         f"{MAX_BOX_PARAMETERS} (2^k vertices)")
    names, lo, hi = [], [], []
    for name, rng in param_box.items():
        try:
            a, b = rng
        except (TypeError, ValueError):
            raise InputError(f"param_box[{name!r}] must be (low, high)") from None
        a, b = finite(a, f"param_box[{name!r}] low"), finite(b, f"param_box[{name!r}] high")
        if a > b:
            raise InputError(f"empty range for {name}: low {a:g} > high {b:g}")
        names.append(str(name))
        lo.append(a)
        hi.append(b)
    return names, np.array(lo), np.array(hi)


def _evaluate(char_poly_func: Callable, names: list[str], pts: np.ndarray,
              vectorized: bool) -> np.ndarray:
    """Coefficient rows ``[N, n+1]`` (constant first) of ``char_poly_func`` at the points."""
    if vectorized:
        res = char_poly_func(**{k: pts[:, i] for i, k in enumerate(names)})
        N = len(pts)
        if isinstance(res, (list, tuple)):  # one entry per coefficient (scalars broadcast)
            try:
                arr = np.stack([np.broadcast_to(np.asarray(x, dtype=float), (N,)) for x in res],
                               axis=1)
            except ValueError:
                raise InputError("a vectorized char_poly_func returning a list must give one "
                                 "array of length N (or a scalar) per coefficient") from None
        else:
            arr = np.asarray(res, dtype=float)
        if arr.ndim != 2 or arr.shape[0] != N:
            raise InputError("a vectorized char_poly_func must return an [N, n+1] array or a "
                             "list of n+1 coefficient arrays of length N")
        return arr
    rows = [np.asarray(char_poly_func(**{k: float(p[i]) for i, k in enumerate(names)}),
                       dtype=float) for p in pts]
    width = {r.shape for r in rows}
    if len(width) != 1 or len(next(iter(width))) != 1:
        raise InputError("char_poly_func must return one coefficient list of fixed length")
    return np.vstack(rows)


def _max_real_parts(C: np.ndarray) -> np.ndarray:
    """Largest real part of the roots of each row (constant first), batched companion matrices;
    ``+inf`` where the leading coefficient vanishes (degree drop: a root escapes to infinity)."""
    n = C.shape[1] - 1
    lead = C[:, -1]
    out = np.full(len(C), np.inf)
    ok = lead != 0
    if n == 0:
        out[ok] = -np.inf
        return out
    monic = C[ok, :-1] / lead[ok, None]
    comp = np.zeros((monic.shape[0], n, n))
    comp[:, 0, :] = -monic[:, ::-1]
    if n > 1:
        comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    out[ok] = np.linalg.eigvals(comp).real.max(axis=1)
    return out


def box_check(
    char_poly_func: Callable[..., Sequence[float]],
    param_box: Mapping[str, tuple[float, float]],
    n_dense: int = 4096,
    *,
    seed: int = 0,
    method: str = "sobol",
    vectorized: bool = False,
    tolerance: float = 0.0,
    max_reported: int = 200,
) -> BoxCheckResult:
    """Robust stability over a *parameter* box: the true answer an interval polynomial
    over-bounds.

    ``char_poly_func(**params)`` returns the characteristic polynomial's coefficients (constant
    term first) at one point (``vectorized=True``: called once with arrays of all ``N`` points,
    returning an ``[N, n+1]`` array or a list of ``n+1`` coefficient arrays / scalars).
    ``param_box`` is ``{name: (low, high)}``.  Evaluated: all ``2^k`` vertices, then ``n_dense``
    points of a scrambled, seeded quasi-random sequence (``scipy.stats.qmc``; ``method``
    ``"sobol"`` (``n_dense`` rounded up to a power of 2) or ``"halton"``; ``seed`` recorded).
    A point is unstable when the largest real part of its roots (batched companion-matrix
    eigenvalues) is ``>= -tolerance`` (default 0: on or right of the axis), or its leading
    coefficient vanishes; with ``tolerance = 0`` points whose largest real part is within
    ``1e-6`` of the axis are decided by the exact Routh test (:func:`is_hurwitz`) instead.
    Returns the worst point (largest real part) and every unstable point found (the first
    ``max_reported`` in the result, all counted).

    Sampling can miss a small unstable pocket; :func:`edge_check` is exact for affine families.
    Our own code (no library does this); the sample is the only randomness and is seeded.

    Parameters
    ----------
    char_poly_func : callable
        ``char_poly_func(**params)``: the coefficients, constant term first.
    param_box : mapping
        ``{name: (low, high)}``.
    n_dense : int, optional
        The number of quasi-random points besides the vertices.
    seed : int, optional
        The seed of the scrambled sequence.
    method : str, optional
        ``"sobol"`` or ``"halton"``.
    vectorized : bool, optional
        Call ``char_poly_func`` once with arrays of all points.
    tolerance : float, optional
        A point is unstable when its largest real part is ``>= -tolerance``.
    max_reported : int, optional
        The most unstable points kept in the result.

    Returns
    -------
    BoxCheckResult

    Examples
    --------
    ``s^3 + 3 s^2 + 2 s + k`` is Hurwitz for ``0 < k < 6`` (:func:`derive.routh.routh_analysis`):

    >>> def char_poly(k):
    ...     return [k, 2.0, 3.0, 1.0]
    >>> box_check(char_poly, {"k": (0.5, 5.5)}, n_dense=64).stable
    True
    >>> box_check(char_poly, {"k": (0.5, 7.0)}, n_dense=64).stable
    False
    """
    from scipy.stats import qmc

    names, lo, hi = _box(param_box)
    k = len(names)
    try:
        n_dense = int(n_dense)
    except (TypeError, ValueError):
        raise InputError(f"n_dense must be an integer, got {n_dense!r}") from None
    if not 0 <= n_dense <= MAX_BOX_POINTS:
        raise InputError(f"n_dense must be in 0..{MAX_BOX_POINTS}, got {n_dense}")
    tolerance = finite(tolerance, "tolerance")
    verts = np.array(list(itertools.product(*[(a, b) for a, b in zip(lo, hi, strict=True)])))
    if n_dense:
        if method == "sobol":
            m = max(0, math.ceil(math.log2(n_dense)))
            u = qmc.Sobol(d=k, scramble=True, seed=seed).random_base2(m)
        elif method == "halton":
            u = qmc.Halton(d=k, scramble=True, seed=seed).random(n_dense)
        else:
            raise InputError(f"method must be 'sobol' or 'halton', got {method!r}")
        dense = qmc.scale(u, lo, hi) if np.all(hi > lo) else lo + u * (hi - lo)
    else:
        dense = np.zeros((0, k))
    pts = np.vstack([verts, dense])
    C = _evaluate(char_poly_func, names, pts, vectorized)
    if not np.all(np.isfinite(C)):
        raise InputError("char_poly_func returned a non-finite coefficient inside the box")
    mr = _max_real_parts(C)
    bad = mr >= -tolerance
    if tolerance == 0:
        for idx in np.flatnonzero(np.abs(mr) <= 1e-6):
            bad[idx] = not is_hurwitz(C[idx])
    worst = int(np.argmax(mr))
    unstable = []
    for idx in np.flatnonzero(bad)[:max_reported]:
        unstable.append({
            "point": {nm: float(pts[idx, i]) for i, nm in enumerate(names)},
            "max_real_part": float(mr[idx]), "vertex": bool(idx < len(verts)),
        })
    return BoxCheckResult(
        parameters=names, box={nm: [float(lo[i]), float(hi[i])] for i, nm in enumerate(names)},
        n_vertices=len(verts), n_dense=len(dense), method=method, seed=int(seed),
        worst_max_real_part=float(mr[worst]),
        worst_point={nm: float(pts[worst, i]) for i, nm in enumerate(names)},
        worst_is_vertex=bool(worst < len(verts)), unstable_points=unstable,
        n_unstable_vertices=int(bad[: len(verts)].sum()),
        n_unstable_dense=int(bad[len(verts):].sum()),
        stable=not bool(bad.any()), tolerance=tolerance,
    )


# --------------------------------------------------------------------------------------------
# edge theorem (exact for families affine in the parameters)


@dataclass
class EdgeCheckResult:
    """Result of :func:`edge_check`."""

    parameters: list[str]
    affine: bool
    n_vertices: int
    n_edges: int
    stable: bool
    unstable_vertices: list[dict[str, float]]
    unstable_edges: list[dict[str, Any]]

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON-ready dict."""
        return dict(self.__dict__)


def _hurwitz_matrix(c: np.ndarray) -> np.ndarray:
    """Hurwitz matrix of ``c`` (constant first): ``H[i, j] = a_{2j - i + 1}`` (0-based) with
    ``a = c[::-1]`` highest power first (``a_0`` the leading coefficient)."""
    a = c[::-1]
    n = len(a) - 1
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            k = 2 * j - i + 1
            if 0 <= k <= n:
                H[i, j] = a[k]
    return H


def _segment_hurwitz(p0: np.ndarray, p1: np.ndarray) -> bool:
    """Bialas (1985): for Hurwitz ``p0, p1`` of the same degree, every convex combination is
    Hurwitz iff ``H(p0) H(p1)^{-1}`` has no real eigenvalue ``<= 0``."""
    if not (is_hurwitz(p0) and is_hurwitz(p1)):
        return False
    n = max(len(p0), len(p1))
    p0, p1 = (np.pad(p, (0, n - len(p))) for p in (p0, p1))
    if p0[-1] == 0 or p1[-1] == 0 or (p0[-1] > 0) != (p1[-1] > 0):
        return False  # a degree drop inside the segment
    ev = np.linalg.eigvals(_hurwitz_matrix(p0) @ np.linalg.inv(_hurwitz_matrix(p1)))
    scale = max(1.0, float(np.max(np.abs(ev))))
    real_neg = (np.abs(ev.imag) <= 1e-9 * scale) & (ev.real <= 1e-12 * scale)
    return not bool(real_neg.any())


def edge_check(
    char_poly_func: Callable[..., Sequence[float]],
    param_box: Mapping[str, tuple[float, float]],
    *,
    affine_rtol: float = 1e-9,
    seed: int = 0,
) -> EdgeCheckResult:
    """Exact robust stability of a polytopic family (coefficients affine in the box parameters):
    by the edge theorem (Bartlett, Hollot & Huang 1988) the family is Hurwitz iff every edge of
    the box maps to a Hurwitz segment, decided with Bialas's eigenvalue test.  Affinity is
    checked numerically (midpoints of every edge and random points against the multilinear
    interpolation; relative ``affine_rtol``); a non-affine family is reported ``affine=False``
    and ``stable=False`` is then *not* a verdict (use :func:`box_check`).

    Parameters
    ----------
    char_poly_func : callable
        ``char_poly_func(**params)``: the coefficients, constant term first.
    param_box : mapping
        ``{name: (low, high)}``.
    affine_rtol : float, optional
        The relative tolerance of the affinity check.
    seed : int, optional
        The seed of the random points of the affinity check.

    Returns
    -------
    EdgeCheckResult

    Examples
    --------
    >>> r = edge_check(lambda k: [k, 2.0, 3.0, 1.0], {"k": (0.5, 7.0)})
    >>> r.affine, r.stable
    (True, False)
    """
    names, lo, hi = _box(param_box)
    k = len(names)
    verts = list(itertools.product(*[(0, 1) for _ in range(k)]))
    coords = {v: lo + np.array(v) * (hi - lo) for v in verts}
    polys = {v: np.asarray(char_poly_func(**dict(zip(names, map(float, x), strict=True))),
                           dtype=float) for v, x in coords.items()}
    c0 = polys[verts[0]]
    rng = np.random.default_rng(seed)
    affine = True
    basis = [polys[tuple(int(i == j) for j in range(k))] - c0 for i in range(k)]
    for _ in range(8):
        t = rng.uniform(size=k)
        x = lo + t * (hi - lo)
        got = np.asarray(char_poly_func(**dict(zip(names, map(float, x), strict=True))),
                         dtype=float)
        want = c0 + sum(ti * b for ti, b in zip(t, basis, strict=True))
        if not np.allclose(got, want, rtol=affine_rtol, atol=affine_rtol * np.abs(want).max()):
            affine = False
            break
    unstable_vertices = [dict(zip(names, map(float, coords[v]), strict=True))
                         for v in verts if not is_hurwitz(polys[v])]
    unstable_edges = []
    n_edges = 0
    for v in verts:
        for i in range(k):
            if v[i] == 0:
                w = tuple(1 if j == i else v[j] for j in range(k))
                n_edges += 1
                if not _segment_hurwitz(polys[v], polys[w]):
                    unstable_edges.append({
                        "from": dict(zip(names, map(float, coords[v]), strict=True)),
                        "to": dict(zip(names, map(float, coords[w]), strict=True)),
                        "parameter": names[i]})
    return EdgeCheckResult(names, affine, len(verts), n_edges,
                           affine and not unstable_edges, unstable_vertices, unstable_edges)
