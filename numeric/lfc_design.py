"""QRAWCP-PID for the LFC plants, thesis Section 6.4.1 ((6.13)-(6.32)); only what is LFC
specific -- the design itself is :func:`numeric.qrawcp.design`.

- :func:`lfc_plant`: the all-pole plant the QRAWCP design sees, ``num/den`` with ``den`` monic:
  the droop-closed plant (6.2)/(6.33) divided by ``R σ`` ((6.13) with ``b0 = (1 + K_P/R)/σ``,
  ERRATA), or, with ``worst``, the same numerator over Theorem 6.1's g3 (the thesis's
  "worst-case plant", Section 6.4.1.2).  The reheat plant (6.4) has the zero ``c T_R s + 1``,
  which QRAWCP (all-pole) cannot take: it is designed on the plant *as printed* in (6.4), whose
  numerator ``K_P (c T_R + 1)`` is a constant (the misprint; the design is then an
  approximation of the true plant's).
- :func:`qrawcp_lfc`: the design, rule ``"kn"`` by default (the added pole at ``-k_n``, the
  corrected (6.29)-(6.32): :mod:`numeric.infer_weights`); any :func:`numeric.qrawcp.design` rule
  is accepted.
- :func:`compare_632`: the third-order formulas (6.32) as printed and corrected
  (:mod:`derive.lfc_qrawcp`) evaluated with the thesis's convention ``B = [0, 0, 𝒦]^T`` and
  ``R_thesis = r 𝒦^2`` (the same LQR as ours with ``B = e_3`` and ``r``), beside the design.

:data:`INFERRED_Q` = diag(100, 100, 1000), R = 1 (our convention) is the diagonal Q that
:func:`numeric.infer_weights.infer_weights` finds for the printed non-reheat gains (6.5208,
8.7649, 3.1385) on the *nominal* plant with rule ``kn`` (the search returns 100.018, 100.004,
1000.006; the rounded values reproduce the printed gains to all printed digits -- the tests
recompute both).  The thesis never states Q, and its own condition q11 > q22 > q33 is violated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy

from derive import lfc_qrawcp as dl
from derive import worst_case as dw
from derive.errors import InputError
from numeric import worst_case as nwc
from numeric.infer_weights import design_with_rule

__all__ = ["INFERRED_Q", "INFERRED_R", "PRINTED_GAINS", "Lfc632", "compare_632", "lfc_plant",
           "qrawcp_lfc"]

INFERRED_Q = (100.0, 100.0, 1000.0)
INFERRED_R = 1.0
PRINTED_GAINS = {
    # Section 6.4.1.1/6.4.1.2 Case 1 and Case 3, Case 2, Case 4 (Kp, Ki, Kd)
    "nonreheat": (6.5208, 8.7649, 3.1385),
    "reheat": (27.9082, 19.1910, 14.3941),
    "newengland": (4.3644, 1.1676, 1.6518),
}


def _numerator(model: str, p: dict) -> float:
    if model == "nonreheat":
        return p["K_P"]
    if model == "reheat":
        return p["K_P"] * (p["c"] * p["T_R"] + 1.0)  # (6.4) as printed: a constant
    return 1.0


def lfc_plant(model: str, params: Any = None, *, worst: bool = False,
              box=None) -> tuple[list[float], list[float]]:
    """``(num, den)`` (highest power first, ``den`` monic) of the all-pole plant for QRAWCP.
    ``params``: mapping or ``numeric.lfc.AreaParams`` (default the thesis's nominal values);
    ``worst``: the denominator is g3 of :func:`numeric.worst_case.worst_case` over ``box``.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    params : mapping or AreaParams, optional
        The plant parameters (the thesis's nominal values when ``None``).
    worst : bool, optional
        Use g3 of the worst-case box as the denominator.
    box : mapping, optional
        The parameter box of ``worst``.

    Examples
    --------
    >>> num, den = lfc_plant("nonreheat")
    >>> num, [round(c, 4) for c in den]
    ([250.0], [1.0, 15.8833, 42.4583, 106.25])
    """
    model = dw._model(model)
    p = nwc._params(model, params)
    fixed = {k: (v, v) for k, v in p.items()}
    if worst:
        c = nwc.worst_case(model, box, p, printed=model == "reheat").g3
    else:
        c = nwc.worst_case(model, fixed, printed=model == "reheat").lower
    den = np.array(c[::-1], dtype=float)
    lead = den[0]
    return [float(_numerator(model, p) / lead)], [float(v) for v in den / lead]


def qrawcp_lfc(model: str, params: Any = None, q=None, r: float = 1.0, rule: str = "kn", *,
               worst: bool = False, box=None):
    """QRAWCP PID (:class:`numeric.qrawcp.QrawcpResult`) for the LFC plant of
    :func:`lfc_plant`; ``q`` defaults to :data:`INFERRED_Q` padded with ones for order 4.

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    params : mapping or AreaParams, optional
        The plant parameters (the thesis's nominal values when ``None``).
    q : array_like, optional
        The diagonal of Q (:data:`INFERRED_Q` when ``None``).
    r : float, optional
        R.
    rule : str, optional
        The rule for the compensating pole (:func:`numeric.infer_weights.design_with_rule`).
    worst : bool, optional
        Design for the worst-case plant.
    box : mapping, optional
        The parameter box of ``worst``.
    """
    num, den = lfc_plant(model, params, worst=worst, box=box)
    n = len(den) - 1
    if q is None:
        q = list(INFERRED_Q) + [1.0] * (n - 3)
    return design_with_rule(num, den, q, r, rule)


@dataclass(frozen=True)
class Lfc632:
    """(6.32) evaluated: printed and corrected formula gains, and the design they belong to."""

    model: str
    K: float
    b: list
    q: list
    r: float
    r_thesis: float
    P: list
    printed: dict
    corrected: dict
    design: dict
    printed_loop_stable: bool
    corrected_matches_design: bool
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        """The comparison as a JSON-ready dict."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def compare_632(model: str = "nonreheat", params: Any = None, q=None, r: float = 1.0, *,
                worst: bool = False, box=None) -> Lfc632:
    """Evaluate the printed and the corrected (6.32) (third-order plants: ``nonreheat``,
    ``newengland``) with the LQR of ``Q = diag(q)``, R = ``r`` in our convention (``B = e_3``),
    i.e. ``R_thesis = r 𝒦^2`` with (6.14)'s ``B = [0, 0, 𝒦]^T``; the Riccati solution is the
    same in both conventions.

    Parameters
    ----------
    model : str, optional
        ``"nonreheat"`` or ``"newengland"``.
    params : mapping or AreaParams, optional
        The plant parameters (the thesis's nominal values when ``None``).
    q : array_like, optional
        The diagonal of Q.
    r : float, optional
        R in our convention (``B = e_3``).
    worst : bool, optional
        Use the worst-case plant (g3) over ``box``.
    box : mapping, optional
        The parameter box of ``worst``.
    """
    num, den = lfc_plant(model, params, worst=worst, box=box)
    if len(den) != 4:
        raise InputError("(6.13)-(6.32) are for the third-order plants (nonreheat, newengland)")
    res = qrawcp_lfc(model, params, q, r, "kn", worst=worst, box=box)
    K = float(num[0])
    b2, b1, b0 = den[1], den[2], den[3]
    P = np.array(res.P)
    r_th = float(r) * K**2
    S = dl.symbols()
    vals = {S.b0: b0, S.b1: b1, S.b2: b2, S.K: K, S.p13: P[0, 2], S.p23: P[1, 2],
            S.p33: P[2, 2], S.R: r_th}

    def ev(exprs):
        return {k: float(sympy.sympify(v).subs(vals)) for k, v in exprs.items()}

    # the printed formulas have R = 1 absorbed: evaluate them with P scaled to R_thesis = 1
    vals_printed = dict(vals)
    for name in ("p13", "p23", "p33"):
        vals_printed[getattr(S, name)] = vals[getattr(S, name)] / r_th
    printed = {k: float(sympy.sympify(v).subs(vals_printed))
               for k, v in dl.printed_gains().items()}
    corrected = ev(dl.corrected_gains())
    loop = [1.0, b2, b1 + K * printed["rho_d"], b0 + K * printed["rho_p"], K * printed["rho_i"]]
    stable = bool(np.all(np.roots(loop).real < 0))
    same = bool(np.allclose([corrected["rho_p"], corrected["rho_i"], corrected["rho_d"]],
                            [res.Kp, res.Ki, res.Kd], rtol=1e-9, atol=1e-12))
    return Lfc632(
        model=model, K=K, b=[b0, b1, b2], q=list(res.q), r=float(r), r_thesis=r_th,
        P=P.tolist(), printed=printed, corrected=corrected, design=res.to_json(),
        printed_loop_stable=stable, corrected_matches_design=same,
        notes=["printed (6.32): b1 where b0 belongs in rho_p and rho_i, lambda missing from p4",
               "corrected: (s + lambda)(s^3 + c2 s^2 + c1 s + c0), lambda = K^2 p33/R_thesis; "
               "s^3 unmatched (residual 2 lambda)"],
    )
