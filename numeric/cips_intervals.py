"""The CIPS interval coefficients of Section 5.5.1: bounds (5.79), (5.82) and (5.112).

The two loops of the cart-inverted pendulum, ``P1 = b1/s^2`` (cart) and ``P2 = b2/(s^2 - a3)``
(angle), get interval coefficients from ``+-delta`` bounds of the cart mass ``M``, pendulum mass
``m``, length ``L`` and inertia ``J``.  As printed, every occurrence of a parameter is bounded on
its own (an outer box, not the exact range of the coefficient): ``x_i`` is the lower, ``y_i`` the
upper bound of ``b1`` (i = 1), ``b2`` (i = 2) and ``a3`` (i = 3).  (5.112) multiplies ``b1`` and
``b2`` by the actuator gain ``ka``; ``a3`` carries none.

One home for the report's Section 5.5.1 study (``reports/studies/ch5_robust.py``) and the GUI's
Kharitonov check (``gui/model.py``).  Our own: no library has the thesis's bounds.
"""

from __future__ import annotations

__all__ = ["BOUND_NAMES", "interval_bounds"]

#: the six bounds, in the order (5.79), (5.82) print them
BOUND_NAMES = ("x1", "y1", "x2", "y2", "x3", "y3")


def interval_bounds(M: float, m: float, L: float, J: float, g: float, frac: float,
                    frac_J: float | None = None, ka: float | None = None) -> dict[str, float]:
    """(5.79), (5.82): ``x1, y1`` (b1), ``x2, y2`` (b2), ``x3, y3`` (a3) at ``+-frac`` of ``M``,
    ``m``, ``L`` and ``+-frac_J`` of ``J`` (default ``frac``), each parameter occurrence bounded
    on its own as printed.  With ``ka``, (5.112): ``ka`` times the bounds of ``b1`` and ``b2``.

    Raises ``ValueError`` when a lower parameter bound is not positive.

    Parameters
    ----------
    M, m, L, J, g : float
        Table 5.1's cart mass, pendulum mass, length, inertia and gravity.
    frac : float
        The relative uncertainty of ``M``, ``m``, ``L``.
    frac_J : float, optional
        The relative uncertainty of ``J`` (``frac`` when ``None``).
    ka : float, optional
        The input gain of (5.112).

    Examples
    --------
    >>> b = interval_bounds(2.4, 0.23, 0.4, 0.099, 9.81, 0.1)
    >>> round(b["x1"], 4), round(b["y1"], 4)
    (0.3457, 0.4225)
    """
    frac_J = frac if frac_J is None else frac_J
    dM, dm, dL, dJ = frac * M, frac * m, frac * L, frac_J * J
    if min(M - dM, m - dm, L - dL, J - dJ) <= 0:
        raise ValueError("the lower parameter bounds must stay positive (delta < 100 %)")
    b = {
        "x1": 1.0 / ((M + dM) + (m + dm)),
        "y1": 1.0 / ((M - dM) + (m - dm)),
        "x2": (m - dm) * (L - dL) / (((J + dJ) + (m + dm) * (L + dL) ** 2) * ((M + dM) + (m + dm))),
        "y2": (m + dm) * (L + dL) / (((J - dJ) + (m - dm) * (L - dL) ** 2) * ((M - dM) + (m - dm))),
        "x3": (m - dm) * g * (L - dL) / ((J + dJ) + (m + dm) * (L + dL) ** 2),
        "y3": (m + dm) * g * (L + dL) / ((J - dJ) + (m - dm) * (L - dL) ** 2),
    }
    if ka is None:
        return b
    return {k: (ka * v if k in ("x1", "y1", "x2", "y2") else v) for k, v in b.items()}
