"""The two-loop cart inverted pendulum's combined polynomials of Section 5.5.1.4, numerically.

The numeric twin of :mod:`derive.cips_kharitonov`: the 16 polynomials (5.115)-(5.130) the thesis
forms from the Kharitonov polynomials of the cart loop (5.80) and the angle loop (5.83), and the
true two-loop characteristic polynomials ``1 - P1 C1 + P2 C2 = 0`` at the vertex plants.  The
general interval machinery (interval plants, loop intervals, Kharitonov verdicts, box and edge
checks) is :mod:`numeric.kharitonov`.  Our own code (no library has interval polynomials).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from derive import cips_kharitonov as dck
from derive.errors import InputError
from numeric.kharitonov import (
    IntervalPlant,
    _roots_json,
    is_hurwitz,
    kharitonov_polynomials,
    loop_intervals,
    roots,
)
from numeric.validate import finite

__all__ = ["CombinedPolynomial", "combined_polynomials"]


def _gains(gains: Any) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """``((Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2))`` from that nesting or a mapping with those keys."""
    if isinstance(gains, Mapping):
        try:
            g = [[gains[f"{k}{i}"] for k in ("Kp", "Ki", "Kd")] for i in (1, 2)]
        except KeyError as exc:
            raise InputError(f"gains lacks {exc.args[0]!r}") from None
    else:
        try:
            g = [list(x) for x in gains]
        except TypeError:
            raise InputError("gains must be ((Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2))") from None
        if len(g) != 2 or any(len(x) != 3 for x in g):
            raise InputError("gains must be ((Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2))")
    names = (("Kp1", "Ki1", "Kd1"), ("Kp2", "Ki2", "Kd2"))
    return tuple(
        tuple(finite(v, n) for v, n in zip(row, nm, strict=True))
        for row, nm in zip(g, names, strict=True)
    )


@dataclass
class CombinedPolynomial:
    """One of the combined two-loop polynomials (constant term first)."""

    i: int | str
    j: int | str
    label: str
    equation: str | None
    coefficients: np.ndarray
    hurwitz: bool
    roots: np.ndarray

    def to_json(self) -> dict[str, Any]:
        """The polynomial as a JSON-ready dict."""
        return {"i": self.i, "j": self.j, "label": self.label, "equation": self.equation,
                "coefficients": self.coefficients.tolist(), "hurwitz": self.hurwitz,
                "roots": _roots_json(self.roots),
                "max_real_part": float(np.max(self.roots.real)) if self.roots.size else None}


def _strip_high(c: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(c)
    return c[: nz[-1] + 1] if nz.size else c[:1]


def combined_polynomials(
    plant1_intervals: Any, plant2_intervals: Any, gains: Any, form: str = "thesis"
) -> list[CombinedPolynomial]:
    """The combined two-loop polynomials of Section 5.5.1.4, constant term first.

    ``plant1_intervals`` (cart, ``P1``) and ``plant2_intervals`` (angle, ``P2``) are
    :class:`IntervalPlant` (or ``(num_lower, num_upper, den_lower, den_upper)``); ``gains`` is
    ``((Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2))`` or a mapping with those keys.

    ``form="thesis"``: the 16 polynomials (5.115)-(5.130) as the thesis forms them: the four
    Kharitonov polynomials ``K_x^i`` of loop 1's interval PID polynomial (5.80) and ``K_θ^j`` of
    loop 2's (5.83), combined by ``1 - N1/D1 + N2/D2`` (:func:`derive.cips_kharitonov.
    thesis_combination`); ``i, j`` in 1..4, ``equation`` the thesis's number.  NOT the two-loop
    characteristic polynomial (ERRATA: sign of the x-loop).

    ``form="true"``: the characteristic polynomial of ``1 - P1 C1 + P2 C2 = 0``,
    ``s d1 d2 - n1 c1 d2 + n2 c2 d1`` (:func:`derive.cips_kharitonov.true_combination`), at every
    pair of the distinct Kharitonov plants of the two loops (:meth:`IntervalPlant.vertices`;
    ``i, j`` are their labels such as ``"num upper, den K3"``; 2 x 4 = 8 pairs for the CIPS,
    whose numerators are single intervals and whose denominators have one uncertain
    coefficient).  These are vertices only; the physical answer is :func:`box_check` over the
    parameters.

    Parameters
    ----------
    plant1_intervals : IntervalPlant or tuple
        The cart loop's plant ``P1``.
    plant2_intervals : IntervalPlant or tuple
        The angle loop's plant ``P2``.
    gains : tuple or mapping
        ``((Kp1, Ki1, Kd1), (Kp2, Ki2, Kd2))``.
    form : str, optional
        ``"thesis"`` or ``"true"``.

    Returns
    -------
    list of CombinedPolynomial

    Examples
    --------
    A cart ``[1, 2]/s^2`` and an angle ``[1, 2]/(s^2 - [1, 2])`` loop: of the thesis's 16
    combinations (5.115)-(5.130) the first has a negative constant term; 4 of the 8 true vertex
    polynomials are Hurwitz:

    >>> P1 = ([1.0], [2.0], [0, 0, 1], [0, 0, 1])
    >>> P2 = ([1.0], [2.0], [-2, 0, 1], [-1, 0, 1])
    >>> gains = ((1, 0.1, 1), (20, 1, 5))
    >>> c = combined_polynomials(P1, P2, gains)
    >>> len(c), c[0].equation, c[0].coefficients.tolist(), c[0].hurwitz
    (16, '(5.115)', [-0.8, 19.0, 46.9, 39.0, 12.0, 1.0], False)
    >>> [p.hurwitz for p in combined_polynomials(P1, P2, gains, form="true")].count(True)
    4
    """
    p1 = IntervalPlant.coerce(plant1_intervals, "plant1_intervals")
    p2 = IntervalPlant.coerce(plant2_intervals, "plant2_intervals")
    g1, g2 = _gains(gains)
    out: list[CombinedPolynomial] = []
    if form == "thesis":
        k1 = kharitonov_polynomials(*loop_intervals(p1, *g1))
        k2 = kharitonov_polynomials(*loop_intervals(p2, *g2))
        for i, j in itertools.product(range(1, 5), range(1, 5)):
            a, b = k1[f"K{i}"], k2[f"K{j}"]
            N1, D1 = a[0], a.copy()
            D1[0] = 0.0
            N2, D2 = b[0], b.copy()
            D2[0] = 0.0
            c = np.polynomial.polynomial.polyadd(
                np.polynomial.polynomial.polymul(D1, D2),
                np.polynomial.polynomial.polyadd(-N1 * D2, N2 * D1),
            )
            c = _strip_high(np.asarray(c, dtype=float)[1:])  # exact division by s
            out.append(CombinedPolynomial(
                i, j, f"1 - {{P1C1}}_x^{i} + {{P2C2}}_θ^{j}", dck.equation_number(i, j), c,
                is_hurwitz(c), roots(c),
            ))
    elif form == "true":
        P = np.polynomial.polynomial
        for (la, n1, d1), (lb, n2, d2) in itertools.product(p1.vertices(), p2.vertices()):
            c1 = np.array([g1[1], g1[0], g1[2]])  # Ki + Kp s + Kd s^2
            c2 = np.array([g2[1], g2[0], g2[2]])
            sd1d2 = P.polymul([0.0, 1.0], P.polymul(d1, d2))
            c = P.polyadd(P.polysub(sd1d2, P.polymul(P.polymul(n1, c1), d2)),
                          P.polymul(P.polymul(n2, c2), d1))
            c = _strip_high(np.asarray(c, dtype=float))
            out.append(CombinedPolynomial(
                la, lb, f"1 - P1C1 + P2C2 at P1 = {la}, P2 = {lb}", None, c,
                is_hurwitz(c), roots(c),
            ))
    else:
        raise InputError(f"form must be 'thesis' or 'true', got {form!r}")
    return out
