"""Section 5.5.3.1: stability of the CIPS with frozen adaptive weights, (5.163)-(5.166).

The modified adaptive policy mixes two candidate controllers ``C_k = (C_k1, C_k2)`` (candidate
``k``: a cart-loop PID ``C_k1`` and an angle-loop PID ``C_k2``, (4.57)) with weights ``w1, w2``:
``i = w1 u1 + w2 u2`` (5.151), ``u_k = C_k2[e_θ] - C_k1[e_x]``.  With the weights frozen, the
loop is the two-loop PID ``C_j = w1 C_1j + w2 C_2j`` of (5.14), so its characteristic equation
is (thesis angle, reduced plants ``P1 = b1/s^2``, ``P2 = +b2/(s^2 - a2)``)

    s^3 (s^2 - a2) [1 - P1 (w1 C_11 + w2 C_21) + P2 (w1 C_12 + w2 C_22)] = 0,

the quintic (5.163) ``s^5 + δ4 s^4 + δ3 s^3 + δ2 s^2 + δ1 s + δ0`` (``C_kj = K_pkj + K_ikj/s +
K_dkj s``, gain ``K_{.kj}``: candidate ``k``, loop ``j``, as the printed δ's index them).
The printed δ's (5.163) are typed in :func:`printed_deltas`; :func:`compare_printed` checks them
against the derivation.  The Routh array (5.164) is :func:`derive.routh.routh_array`'s; the
thesis's ψ (5.165) is its ``s^1`` entry ``(β1 γ2 - γ1 δ0)/β1`` and (5.166) its numerator
``β1 γ2 - γ1 δ0`` (the thesis drops ``β1`` "since w1, w2 > 0", which only holds where
``β1 > 0``).  ψ > 0 is necessary, not sufficient: the loop is Hurwitz iff *every* first-column
entry is positive (ERRATA) — :func:`first_column` gives all six as functions of (w1, w2).

API
---
- ``W1``, ``W2``, ``S`` (symbols), ``gain_symbols() -> {(k, j): (Kp, Ki, Kd)}``;
- ``characteristic_polynomial(gains=None, plant=None) -> sympy.Poly`` in ``s`` (coefficients in
  w1, w2): ``gains`` ``None`` (symbols) or ``{1: (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2), 2: (...)}``
  (candidate -> its cart and angle PID gains, numbers or strings, made exact); ``plant``
  ``None`` (symbols b1, b2, a2) or ``{"b1", "b2", "a2"}`` numbers, or ``"exact"`` /
  ``"approximated"`` (Table 5.1 with g = 9.81, ka = 15 from :mod:`derive.models.cips`);
- ``deltas(poly) -> {"delta4".."delta0"}``; ``printed_deltas() -> dict`` (5.163 as printed);
- ``compare_printed() -> dict(match: bool, difference: {name: expr})``;
- ``printed_routh(d) -> dict(gamma1, gamma2, beta1, psi, psi_numerator, s0)`` (5.164)-(5.166)
  from δ's as printed (``d``: mapping of the δ's);
- ``first_column(gains, plant) -> list[Expr]`` (all six Routh first-column entries, ``s^5``
  first, rational functions of w1, w2); ``psi(gains, plant)`` (the derived ``s^1`` entry) and
  ``psi_printed(gains, plant)`` ((5.165) evaluated from the printed formulas);
- ``stability_map(gains, plant) -> StabilityMap`` (all of the above with labels).

SymPy only; our own module because the blended two-candidate loop of (5.163) is the thesis's
specific construction (the Routh machinery is :mod:`derive.routh`'s).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derive.checks import not_derivation, verified_by
from derive.cips_mass import NOMINAL, exact
from derive.errors import InputError
from derive.models import cips as dc
from derive.routh import routh_array

__all__ = ["W1", "W2", "S", "StabilityMap", "characteristic_polynomial", "compare_printed",
           "deltas", "first_column", "gain_symbols", "plant_coefficients", "printed_deltas",
           "printed_routh", "psi", "psi_printed", "stability_map"]

W1, W2 = sp.symbols("w1 w2", positive=True)
S = sp.Symbol("s")
B1, B2, A2 = sp.symbols("b1 b2 a2", real=True)
DELTA_NAMES = ("delta4", "delta3", "delta2", "delta1", "delta0")
ROW_LABELS = ("s^5", "s^4", "s^3", "s^2", "s^1", "s^0")


@not_derivation("an accessor of the module's SymPy symbols")
def gain_symbols() -> dict:
    """``{(k, j): (K_pkj, K_ikj, K_dkj)}`` for candidate k = 1, 2 and loop j = 1 (cart), 2
    (angle): the indices of the printed δ's (5.163)."""
    return {(k, j): sp.symbols(f"K_p{k}{j} K_i{k}{j} K_d{k}{j}", real=True)
            for k in (1, 2) for j in (1, 2)}


def _gains(gains) -> dict:
    if gains is None:
        return gain_symbols()
    if not isinstance(gains, dict) or set(gains) != {1, 2}:
        raise InputError("gains must map candidates 1 and 2 to (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)")
    out = {}
    for k in (1, 2):
        g = gains[k]
        if len(g) != 6:
            raise InputError(f"candidate {k} needs 6 gains (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)")
        g = [exact(v, f"gain {i + 1} of candidate {k}") for i, v in enumerate(g)]
        out[(k, 1)] = tuple(g[:3])
        out[(k, 2)] = tuple(g[3:])
    return out


@cache
def _table_coefficients(set_: str) -> tuple:
    c = dc.coefficients(set_, "u")
    Sy = dc.symbols()
    sub = {Sy.Mc: NOMINAL["Mc"], Sy.m: NOMINAL["m"], Sy.l: NOMINAL["l"], Sy.J: NOMINAL["J"],
           Sy.g: NOMINAL["g"], Sy.ka: NOMINAL["ka"]}
    return tuple(sp.nsimplify(sp.cancel(c[n].subs(sub))) for n in ("b1", "b2", "a2"))


@verified_by(
    "tests/test_adaptive_stability.py::test_table_plant_coefficients_match_numeric_cips",
    equations=("5.163",),
)
def plant_coefficients(plant=None) -> dict:
    """``{"b1", "b2", "a2"}``: symbols (``None``), Table 5.1 (``"exact"``/``"approximated"``:
    g = 9.81, ka = 15, :func:`derive.models.cips.coefficients`) or given numbers (exact).

    Parameters
    ----------
    plant : None, str or dict, optional
        ``None`` (symbols), ``"exact"`` or ``"approximated"`` (Table 5.1), or ``{"b1", "b2",
        "a2"}`` numbers.

    Examples
    --------
    >>> plant_coefficients({"b1": 0.5, "b2": 2, "a2": 3})
    {'b1': 1/2, 'b2': 2, 'a2': 3}

    ``"exact"`` gives Table 5.1's ``{'b1': 67900/11623, 'b2': 46000/11623, 'a2':
    1978023/290575}`` (a Lagrange derivation of several seconds: not run here).
    """
    if plant is None:
        return {"b1": B1, "b2": B2, "a2": A2}
    if isinstance(plant, str):
        if plant not in dc.SETS:
            raise InputError(f"plant must be one of {dc.SETS} or a dict, got {plant!r}")
        return dict(zip(("b1", "b2", "a2"), _table_coefficients(plant), strict=True))
    if not isinstance(plant, dict) or set(plant) != {"b1", "b2", "a2"}:
        raise InputError("plant must be a dict with keys b1, b2, a2")
    return {k: exact(v, k) for k, v in plant.items()}


def _pid(Kp, Ki, Kd):
    return Kp + Ki / S + Kd * S


@verified_by(
    "tests/test_adaptive_stability.py::test_polynomial_roots_equal_numeric_closed_loop_poles",
    "tests/test_adaptive_stability.py::test_numeric_plant_dict",
    equations=("5.163",),
)
def characteristic_polynomial(gains=None, plant=None) -> sp.Poly:
    """(5.163): numerator of ``1 - P1 (w1 C_11 + w2 C_21) + P2 (w1 C_12 + w2 C_22)`` times
    ``s^3 (s^2 - a2)`` (monic, degree 5, coefficients polynomial in w1, w2).

    Parameters
    ----------
    gains : dict, optional
        ``{1: (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2), 2: (...)}``: the two candidate designs' gains of
        the two loops (:func:`gain_symbols` when ``None``).
    plant : None, str or dict, optional
        The plant coefficients (:func:`plant_coefficients`).
    """
    G = _gains(gains)
    p = plant_coefficients(plant)
    b1, b2, a2 = p["b1"], p["b2"], p["a2"]
    C1 = W1 * _pid(*G[(1, 1)]) + W2 * _pid(*G[(2, 1)])
    C2 = W1 * _pid(*G[(1, 2)]) + W2 * _pid(*G[(2, 2)])
    expr = sp.expand(S**3 * (S**2 - a2) - b1 * S * (S**2 - a2) * C1 + b2 * S**3 * C2)
    return sp.Poly(expr, S)


@not_derivation("reads the coefficients of a monic quintic (the deltas of (5.163))")
def deltas(poly: sp.Poly) -> dict:
    """``{"delta4": .., ..., "delta0": ..}`` of a monic quintic (5.163).

    Parameters
    ----------
    poly : sympy.Poly
        A monic polynomial of degree 5.

    Examples
    --------
    The ``s^4`` coefficient of (5.163) for ``b1 = 1, b2 = 2``:

    >>> d = deltas(characteristic_polynomial(plant={"b1": 1, "b2": 2, "a2": 3}))
    >>> d["delta4"]
    -K_d11*w1 + 2*K_d12*w1 - K_d21*w2 + 2*K_d22*w2
    """
    c = poly.all_coeffs()
    if len(c) != 6 or sp.simplify(c[0] - 1) != 0:
        raise InputError("expected a monic quintic")
    return {n: sp.expand(v) for n, v in zip(DELTA_NAMES, c[1:], strict=True)}


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_deltas() -> dict:
    """(5.163) as printed (typed from the thesis), symbolic gains and plant."""
    G = gain_symbols()
    (Kp11, Ki11, Kd11), (Kp12, Ki12, Kd12) = G[(1, 1)], G[(1, 2)]
    (Kp21, Ki21, Kd21), (Kp22, Ki22, Kd22) = G[(2, 1)], G[(2, 2)]
    w1, w2, b1, b2, a2 = W1, W2, B1, B2, A2
    return {
        "delta4": (-Kd11 * w1 - Kd21 * w2) * b1 + b2 * (Kd12 * w1 + Kd22 * w2),
        "delta3": (-Kp11 * w1 - Kp21 * w2) * b1 + b2 * Kp12 * w1 + Kp22 * b2 * w2 - a2,
        "delta2": ((Kd11 * a2 - Ki11) * w1 - w2 * (-Kd21 * a2 + Ki21)) * b1
        + b2 * (Ki12 * w1 + Ki22 * w2),
        "delta1": a2 * b1 * (Kp11 * w1 + Kp21 * w2),
        "delta0": a2 * b1 * (Ki11 * w1 + Ki21 * w2),
    }


@not_derivation(
    "a comparison tool: derived against printed, decided by an exact zero test; the "
    "derivations it compares carry their checks"
)
def compare_printed() -> dict:
    """The printed δ's (5.163) against the derived polynomial (symbolic gains and plant)."""
    derived = deltas(characteristic_polynomial())
    printed = printed_deltas()
    diff = {n: sp.expand(derived[n] - printed[n]) for n in DELTA_NAMES}
    return {"match": all(v == 0 for v in diff.values()), "difference": diff,
            "derived": derived, "printed": {n: sp.expand(v) for n, v in printed.items()}}


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_routh(d: dict) -> dict:
    """(5.164)-(5.166) as printed, from the δ's ``d``: ``γ1 = (δ4 δ3 - δ2)/δ4``,
    ``γ2 = (δ4 δ1 - δ0)/δ4``, ``β1 = (γ1 δ2 - δ4 γ2)/γ1``, ``ψ = (β1 γ2 - γ1 δ0)/β1`` (5.165),
    ``psi_numerator = β1 γ2 - γ1 δ0`` (5.166), ``s0 = ψ δ0/ψ``.

    Parameters
    ----------
    d : dict
        The δ's (:func:`deltas`).
    """
    d4, d3, d2, d1, d0 = (d[n] for n in DELTA_NAMES)
    g1 = (d4 * d3 - d2) / d4
    g2 = (d4 * d1 - d0) / d4
    b1 = (g1 * d2 - d4 * g2) / g1
    ps = (b1 * g2 - g1 * d0) / b1
    return {"gamma1": g1, "gamma2": g2, "beta1": b1, "psi": ps,
            "psi_numerator": b1 * g2 - g1 * d0, "s0": ps * d0 / ps,
            "first_column": [sp.Integer(1), d4, g1, b1, ps, d0]}


@verified_by(
    "tests/test_adaptive_stability.py::test_routh_verdict_equals_numeric_roots",
    equations=("5.163",),
)
def first_column(gains=None, plant=None) -> list:
    """All six first-column entries of the Routh array of (5.163) (``s^5`` first) by
    :func:`derive.routh.routh_array`, rational functions of w1, w2 (and of the other symbols
    left free).

    Parameters
    ----------
    gains : dict, optional
        The two candidates' gains (:func:`characteristic_polynomial`).
    plant : None, str or dict, optional
        The plant coefficients (:func:`plant_coefficients`).
    """
    arr = routh_array(characteristic_polynomial(gains, plant).all_coeffs(), s=S)
    if not arr.regular:  # pragma: no cover - symbolic w1, w2 never make a pivot identically 0
        raise InputError("the Routh array of (5.163) needed a special rule")
    return [sp.cancel(c) for c in arr.first_column]


@verified_by(
    "tests/test_adaptive_stability.py::test_psi_positive_is_not_sufficient",
    "tests/test_adaptive_stability.py::test_psi_printed_equals_derived_s1_entry",
    equations=("5.164",),
)
def psi(gains=None, plant=None):
    """ψ(w1, w2) as derived: the ``s^1`` first-column entry of (5.164).

    Parameters
    ----------
    gains : dict, optional
        The two candidates' gains (:func:`characteristic_polynomial`).
    plant : None, str or dict, optional
        The plant coefficients (:func:`plant_coefficients`).
    """
    return first_column(gains, plant)[4]


@not_derivation(
    "the printed formulas (5.164)-(5.165) evaluated (a transcription); "
    "test_psi_printed_equals_derived_s1_entry shows it equals the derived psi"
)
def psi_printed(gains=None, plant=None):
    """ψ(w1, w2) from the printed formulas (5.164)-(5.165) and the printed δ's (5.163).

    Parameters
    ----------
    gains : dict, optional
        The two candidates' gains (:func:`characteristic_polynomial`).
    plant : None, str or dict, optional
        The plant coefficients (:func:`plant_coefficients`).
    """
    G = _gains(gains)
    p = plant_coefficients(plant)
    sub = {B1: p["b1"], B2: p["b2"], A2: p["a2"]}
    for key, syms in gain_symbols().items():
        sub.update(dict(zip(syms, G[key], strict=True)))
    d = {n: v.subs(sub) for n, v in printed_deltas().items()}
    return sp.cancel(printed_routh(d)["psi"])


@dataclass
class StabilityMap:
    """Everything Figure 5.37 needs, as SymPy expressions in w1, w2."""

    polynomial: sp.Poly
    deltas: dict
    first_column: list
    psi: sp.Expr
    psi_printed: sp.Expr
    psi_numerator_printed: sp.Expr
    labels: tuple = ROW_LABELS


@verified_by(
    "tests/test_adaptive_stability.py::test_polynomial_roots_equal_numeric_closed_loop_poles",
    "tests/test_adaptive_stability.py::test_routh_verdict_equals_numeric_roots",
    equations=("5.163", "5.164", "5.165", "5.166"),
)
def stability_map(gains, plant="exact") -> StabilityMap:
    """(5.163)-(5.166) for numeric gains and plant: the polynomial, the δ's, all six Routh
    first-column entries, ψ derived and as printed, and the printed (5.166) numerator.

    Parameters
    ----------
    gains : dict
        The two candidates' numeric gains (:func:`characteristic_polynomial`).
    plant : str or dict, optional
        The plant coefficients (:func:`plant_coefficients`).
    """
    poly = characteristic_polynomial(gains, plant)
    col = first_column(gains, plant)
    d = deltas(poly)
    pr = printed_routh(d)
    return StabilityMap(polynomial=poly, deltas=d, first_column=col, psi=col[4],
                        psi_printed=sp.cancel(pr["psi"]),
                        psi_numerator_printed=sp.cancel(pr["psi_numerator"]))
