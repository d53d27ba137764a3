"""The QRAWCP-PID of the CIPS, Section 5.5.4: (5.171)-(5.177) with the exact s^4 match.

The two-loop cart-inverted pendulum ``P1 = b1/s^2``, ``P2 = b2/(s^2 - a2)`` (exact coefficient
set) with ``C1``, ``C2`` PIDs has the quintic loop polynomial of (5.172).  The design:

1. (5.171): the LQR closed-loop quartic ``s^4 + p1 s^3 + p2 s^2 + p3 s + p4`` of the reduced
   model, from :func:`numeric.qrawcp.solve_simo` (block-diagonal canonical form, B = [0, -b1, 0,
   b2]: the SIMO sign convention; the LQR does not depend on the compensating pole);
2. the compensating pole ``-L`` from the s^4 coefficient with ``Kd1``, ``Kd2`` given:
   ``L = b2 Kd2 - b1 Kd1 - p1`` (the exact match; the printed (5.174) differs: see the study);
3. the remaining gains from the 5 x 5 solve of :func:`numeric.qrawcp.solve_simo` with ``Kd2``
   fixed (it returns ``Kd1`` as well).

One home for the report's Section 5.5.4 study (``reports/studies/ch5_qrawcp.py``) and the GUI's
QRAWCP-PID button (``gui/model.py``).  Our own composition of :mod:`numeric.qrawcp`.
"""

from __future__ import annotations

import numpy as np

from numeric.qrawcp import SimoResult, solve_simo

__all__ = ["lqr_quartic", "corrected_design"]


def _solve(c: dict, lam: float, kd2: float, q, r: float) -> SimoResult:
    return solve_simo((0.0, 0.0), (-c["a2"], 0.0), -c["b1"], c["b2"], lam, q=q, r=r, kd2=kd2)


def lqr_quartic(c: dict, kd2: float, q=None, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(5.171): the LQR closed-loop quartic ``[1, p1, p2, p3, p4]`` and its poles for the
    coefficients ``c = {"b1", "b2", "a2"}`` (``q``: the diagonal of Q, default I; ``r``: R).

    Parameters
    ----------
    c : dict
        ``{"b1", "b2", "a2"}``: the plant coefficients (5.9), (5.11).
    kd2 : float
        The angle loop's ``K_d``.
    q : array_like, optional
        The diagonal of Q (the identity when ``None``).
    r : float, optional
        R.

    Returns
    -------
    p : ndarray
        ``[1, p1, p2, p3, p4]``.
    poles : ndarray
        The LQR closed-loop poles.

    Examples
    --------
    >>> import numpy as np
    >>> c = {"b1": 67900 / 11623, "b2": 46000 / 11623, "a2": 1978023 / 290575}  # Table 5.1
    >>> p, poles = lqr_quartic(c, 10.0)
    >>> np.round(p, 4).tolist(), bool(np.all(poles.real < 0))
    ([1.0, 12.7464, 49.5331, 77.3669, 39.7672], True)
    """
    res = _solve(c, -1.0, kd2, q, r)  # any pole: the LQR does not depend on it
    poles = np.array([complex(*p) for p in res.lqr_poles])
    return np.real(np.poly(poles)), poles


def corrected_design(c: dict, p: np.ndarray, kd1: float, kd2: float, q=None,
                     r: float = 1.0) -> dict:
    """The exact match: ``L = b2 Kd2 - b1 Kd1 - p1`` (the s^4 coefficient), the pole at ``-L``,
    the gains from :func:`numeric.qrawcp.solve_simo` (5 x 5 solve with ``Kd2`` fixed).  ``p``
    is the quartic of :func:`lqr_quartic` with the same ``q``, ``r``.  Returns ``{"lam5": -L,
    "gains": (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2), "result": SimoResult}``; the gains are in the
    SIMO sign convention (b1 -> -b1).

    Parameters
    ----------
    c : dict
        ``{"b1", "b2", "a2"}``: the plant coefficients.
    p : ndarray
        The quartic of :func:`lqr_quartic`.
    kd1, kd2 : float
        The cart and angle loops' ``K_d``.
    q : array_like, optional
        The diagonal of Q (the identity when ``None``).
    r : float, optional
        R.

    Examples
    --------
    The compensating pole is ``-L`` with ``L = b2 Kd2 - b1 Kd1 - p1``:

    >>> c = {"b1": 67900 / 11623, "b2": 46000 / 11623, "a2": 1978023 / 290575}
    >>> p, _ = lqr_quartic(c, 10.0)
    >>> d = corrected_design(c, p, 5.0, 10.0)
    >>> round(float(d["lam5"]), 4), round(float(c["b1"] * 5.0 + p[1] - c["b2"] * 10.0), 4)
    (2.379, 2.379)
    """
    L = c["b2"] * kd2 - c["b1"] * kd1 - p[1]
    res = _solve(c, -L, kd2, q, r)
    return {"lam5": -L, "gains": tuple(res.gains), "result": res}
