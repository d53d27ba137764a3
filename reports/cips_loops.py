"""The two-loop cart-inverted pendulum of Chapter 5 as the Chapter 5 studies share it.

One home for what Sections 5.5.1 (``ch5_robust``), 5.5.2-5.5.3 (``ch5_adaptive``,
``ch5_modified``) and 5.5.4 (``ch5_qrawcp``) all use, so that no study imports another
(tests/test_layering.py):

- the inputs: Table 5.1 as the models use it (:data:`TABLE_5_1`), the two candidate PIDs
  (5.17) LQR-PID [1] and (5.18) SBL-PID (:data:`GAINS`, from :mod:`derive.cips_mass`, the exact
  decimal strings), the index names of Tables 5.7-5.10;
- the recorded settings the sections share (:data:`GRAVITY`, :data:`ACTUATOR_GAIN`,
  :data:`HORIZON`, :data:`DERIVATIVE_FILTER`, :data:`THETA0`): the same text in every study's
  settings;
- the loop: ``C1`` (cart) and ``C2`` (angle) of (5.15) (:func:`pids`), the parameter cases
  (:func:`case_params`), the approximated coefficient set (5.66), (5.70)-(5.71)
  (:func:`approx_coefficients`) and one batched simulation of many runs (:func:`simulate`).
"""

from __future__ import annotations

import numpy as np

from derive.cips_mass import GAINS_LQR, GAINS_SBL
from numeric import cips
from numeric.simulate import PID
from reports.study import decimate, setting

__all__ = ["TABLE_5_1", "GAINS", "GAIN_NAMES", "INDICES", "MAX_POINTS", "GRAVITY",
           "ACTUATOR_GAIN", "HORIZON", "DERIVATIVE_FILTER", "THETA0", "params_of",
           "approx_coefficients", "case_params", "pids", "simulate", "decimated"]

#: Table 5.1 as the models use it: numeric.cips.table_5_1 with its recorded g = 9.81 (printed
#: 9.8; ERRATA: 9.81 reproduces every printed coefficient) and ka = 15 -- the one copy of the
#: data (Table 5.5's nominal column echoes it).
_PARAMS = cips.table_5_1(g=cips.PARAMETER_SETTINGS["g"]["value"],
                         ka=cips.PARAMETER_SETTINGS["ka"]["value"])
TABLE_5_1 = {"M": _PARAMS.Mc, "m": _PARAMS.m, "l": _PARAMS.l, "J": _PARAMS.J, "g": _PARAMS.g,
             "ka": _PARAMS.ka}

#: (5.17) LQR-PID [1] and (5.18) SBL-PID (the proposed PID of 5.5.1): (Kp1, Ki1, Kd1, Kp2, Ki2,
#: Kd2).  Inputs: the cited design and the trial-and-error choice of 5.5.1.3.
GAINS = {"LQR": tuple(float(v) for v in GAINS_LQR), "SBL": tuple(float(v) for v in GAINS_SBL)}
GAIN_NAMES = ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")
INDICES = ("ISE", "IAE", "ITSE", "ITAE")
#: points per plotted curve (:func:`decimated`)
MAX_POINTS = 1500

# --- the recorded settings the sections share -------------------------------------------------
GRAVITY = setting(9.81, "ERRATA: g = 9.81 reproduces the printed coefficients (Table 5.1 "
                        "prints 9.8)")
ACTUATOR_GAIN = setting(15.0, "(5.112): alpha = 15 multiplies b1 and b2, not a3")
HORIZON = setting(10.0, "ERRATA: the indices regenerate with a 10 s horizon (not printed)")
DERIVATIVE_FILTER = setting(
    {"N": 100.0, "on": "measurement", "initial": "filter state = y(0): no derivative kick"},
    "ERRATA: N = 100 without derivative kick; not printed")
THETA0 = setting(0.1, "5.5.1.5: 'initial condition is considered as theta = 0.1 rad'")


def params_of(M, m, L, J) -> cips.Params:
    """A :class:`numeric.cips.Params` with Table 5.1's other values (g = 9.81, ka = 15)."""
    return cips.table_5_1(g=TABLE_5_1["g"], ka=TABLE_5_1["ka"]).replace(Mc=M, m=m, l=L, J=J)


def approx_coefficients(M, m, L, J):
    """(5.66), (5.70)-(5.71): the approximated set ``b1, b2, a3`` (alpha on b1, b2) from
    :func:`numeric.cips.coefficients`; arrays in, arrays out."""
    M, m, L, J = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (M, m, L, J)))
    plist = [params_of(*v) for v in zip(M.ravel(), m.ravel(), L.ravel(), J.ravel(), strict=True)]
    c = cips.coefficients(plist if len(plist) > 1 else plist[0], set="approximated")
    return tuple(np.reshape(c[k], M.shape) for k in ("b1", "b2", "a2"))


def case_params(case: str, frac: float = 0.2, frac_J: float = 0.2) -> dict:
    """Parameter set of a simulation case: nominal, every parameter at -frac ('min') or +frac
    ('max') together (J with them)."""
    s = {"nominal": 0.0, "min": -1.0, "max": 1.0}[case]
    p = TABLE_5_1
    return {"M": p["M"] * (1 + s * frac), "m": p["m"] * (1 + s * frac),
            "l": p["l"] * (1 + s * frac), "J": p["J"] * (1 + s * frac_J)}


def pids(gains, N: float | None) -> tuple[PID, PID]:
    """``C1`` (cart) and ``C2`` (angle) of (5.15), derivative on the measurement."""
    return (PID(*gains[:3], N=N, derivative="measurement"),
            PID(*gains[3:], N=N, derivative="measurement"))


def simulate(runs: list[dict], t: np.ndarray, **kw) -> list[dict]:
    """One batched :func:`numeric.cips.simulate_two_loop` call for ``runs`` (each ``{"gains",
    "case", "N", "input_gain", "input_delay"}``); returns ``{"t", "x", "theta", "u"}`` per run."""
    C1, C2, P, gain, delay = [], [], [], [], []
    for r in runs:
        c1, c2 = pids(r["gains"], r["N"])
        C1.append(c1)
        C2.append(c2)
        cp = case_params(r["case"])
        P.append(params_of(cp["M"], cp["m"], cp["l"], cp["J"]))
        gain.append(r.get("input_gain", 1.0))
        delay.append(r.get("input_delay", 0.0))
    res = cips.simulate_two_loop(C1, C2, t, params=P, input_gain=gain, input_delay=delay, **kw)
    return [{"t": res.t, "x": res.x[b], "theta": res.theta[b], "u": res.u[b]}
            for b in range(len(runs))]


def decimated(x, y, n: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """:func:`reports.study.decimate` as arrays (a plotted curve of at most ``n`` points)."""
    xs, ys = decimate(x, y, n)
    return np.asarray(xs), np.asarray(ys)
