"""Loop robustness (Section 3.4.2.2, Table 3.5): GM, PM, crossovers, ||S||_inf, delay margin.

For the loop ``L(s) = num/den`` ((3.105) for a PID loop, see :func:`pid_loop`):

* gain margin ``gm_db`` (dB) at the phase crossover ``wpc`` and phase margin ``pm_deg`` (deg) at
  the gain crossover ``wgc`` from ``control.stability_margins`` (python-control, polynomial
  method; with several crossovers it reports the margins closest to instability).  A missing
  crossover gives ``inf`` (GM and wpc when the phase never reaches -180 deg; PM, wgc and DM when
  ``|L|`` never reaches 1);
* ``sensitivity_peak`` ``||S||_inf = max_w |1/(1+L(jw))|`` on a dense log grid around all poles
  and zeros (200 points/decade), refined by :func:`scipy.optimize.minimize_scalar` around the
  grid maximum, and including the limits ``w -> 0`` and ``w -> inf``; ``(3.104)``: ``S = 1/Δ``;
* ``delay_margin`` (3.106): ``DM = PM π / (180 ω_gc)`` seconds, from the reported PM and wgc.

Extensions (not in the documented interface, added compatibly): ``closed_loop_stable`` (roots
of ``den + num``), ``w_sensitivity_peak``, ``delay_margin_exact`` (the smallest delay that puts
``-1`` on the Nyquist plot: min over *all* gain crossovers of the phase distance to -180 deg over
the frequency; equals (3.106) with one gain crossover).  The margins only mean "distance to
instability" when ``closed_loop_stable`` is True.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.optimize

from derive.errors import InputError
from numeric.plant_input import as_num_den
from numeric.validate import finite

__all__ = ["loop_robustness", "pid_loop", "sensitivity_peak"]


def _loop(num, den) -> tuple[np.ndarray, np.ndarray]:
    """The loop ``L = num/den`` (or one loop object: ``den=None``) as float arrays."""
    return as_num_den(num, den, static=True, what="loop")


def pid_loop(num, den=None, Kp: float | None = None, Ki: float = 0.0, Kd: float = 0.0,
             N: float | None = None):
    """Loop ``L = G C`` of a plant ``num/den`` and a PID as ``(L_num, L_den)`` (3.105):
    ``C = (Kd s^2 + Kp s + Ki)/s`` (ideal) or ``Kp + Ki/s + Kd N s/(s+N)`` (filtered).
    The plant is anything :func:`numeric.plant_input.as_num_den` takes (``den=None``: ``num``
    is a plant object and the gains follow by keyword, ``pid_loop(G, Kp=1.0, Ki=0.5)``).

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, or one plant object (``den`` left out).
    den : array_like, optional
        The plant's denominator.
    Kp : float
        The proportional gain (required).
    Ki, Kd : float, optional
        The integral and derivative gains.
    N : float, optional
        The derivative filter's coefficient (``None``: the ideal PID).

    Returns
    -------
    L_num, L_den : ndarray

    Examples
    --------
    >>> num, den = pid_loop([1], [1, 2, 1], Kp=1.0, Ki=0.5)
    >>> num.tolist(), den.tolist()
    ([1.0, 0.5], [1.0, 2.0, 1.0, 0.0])
    """
    num, den = as_num_den(num, den, static=True)
    if Kp is None:
        raise InputError("pid_loop needs Kp (after a plant object, by keyword: "
                         "pid_loop(plant, Kp=..., Ki=..., Kd=...))")
    Kp, Ki, Kd = (finite(g, name) for g, name in ((Kp, "Kp"), (Ki, "Ki"), (Kd, "Kd")))
    if N is None:
        c_n, c_d = np.array([Kd, Kp, Ki], float), np.array([1.0, 0.0])
    else:
        if not N > 0:
            raise InputError("derivative filter N must be positive")
        c_n = np.polyadd(np.polymul([Kp, Ki], [1.0, N]), [Kd * N, 0.0, 0.0])
        c_d = np.polymul([1.0, 0.0], [1.0, N])
    return np.polymul(num, c_n), np.polymul(den, c_d)


def _freq_grid(num: np.ndarray, den: np.ndarray, extra=()) -> np.ndarray:
    mags = [abs(z) for z in np.concatenate([np.roots(num), np.roots(den)]) if abs(z) > 0]
    mags += [w for w in extra if np.isfinite(w) and w > 0]
    if not mags:
        mags = [1.0]
    lo = math.log10(min(mags)) - 3.0
    hi = math.log10(max(mags)) + 3.0
    npts = int(max(400, 200 * (hi - lo)))
    return np.logspace(lo, hi, npts)


def _S_abs(num, den, w):
    s = 1j * np.asarray(w, dtype=float)
    dv = np.polyval(den, s)
    return np.abs(dv / (dv + np.polyval(num, s)))


def sensitivity_peak(num, den=None, extra=()) -> tuple[float, float]:
    """``(||S||_inf, w_peak)`` of ``S = den/(den + num)`` (w_peak = 0 or inf for the limits);
    ``den=None``: ``num`` is the loop as one object (e.g. ``QrawcpResult.loop_tf()``).

    Parameters
    ----------
    num : array_like or plant object
        The loop's numerator, or the loop as one object (``den`` left out).
    den : array_like, optional
        The loop's denominator.
    extra : sequence of float, optional
        Extra frequencies (rad/s) added to the search grid of ``|S|``.
    """
    num, den = _loop(num, den)
    w = _freq_grid(num, den, extra)
    with np.errstate(all="ignore"):
        sv = _S_abs(num, den, w)
    if not np.all(np.isfinite(sv)):
        return float("inf"), float(w[np.flatnonzero(~np.isfinite(sv))[0]])
    i = int(np.argmax(sv))
    best, wbest = float(sv[i]), float(w[i])
    if 0 < i < w.size - 1:
        res = scipy.optimize.minimize_scalar(
            lambda lw: -_S_abs(num, den, 10.0**lw)[()],
            bounds=(math.log10(w[i - 1]), math.log10(w[i + 1])),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if -res.fun > best:
            best, wbest = float(-res.fun), float(10.0**res.x)
    # limits w -> 0 and w -> inf
    nn = np.concatenate([np.zeros(max(0, den.size - num.size)), num])
    dd = np.concatenate([np.zeros(max(0, num.size - den.size)), den])
    c = dd + nn  # den + num aligned
    lim_inf = abs(dd[0] / c[0]) if c[0] != 0 else float("inf")
    d0, n0 = den[-1], num[-1]
    lim_0 = abs(d0 / (d0 + n0)) if (d0 + n0) != 0 else float("inf")
    if lim_inf > best:
        best, wbest = float(lim_inf), float("inf")
    if lim_0 > best:
        best, wbest = float(lim_0), 0.0
    return best, wbest


def loop_robustness(num, den=None) -> dict:
    """GM (dB), wpc, PM (deg), wgc, ||S||_inf and DM (3.106) of the loop ``L = num/den``.

    The loop is anything :func:`numeric.plant_input.as_num_den` takes (static gains allowed):
    ``(num, den)`` lists, or one object with ``den=None``, e.g. ``loop_robustness(
    design(G).loop_tf())`` or ``loop_robustness(*pid_loop(G, Kp=1.0, Ki=0.5))``.

    Parameters
    ----------
    num : array_like or plant object
        The loop's numerator, or the loop as one object (``den`` left out).
    den : array_like, optional
        The loop's denominator.

    Returns
    -------
    dict
        ``gm_db``, ``wpc``, ``pm_deg``, ``wgc``, ``sensitivity_peak``, ``w_sensitivity_peak``,
        ``delay_margin``, ``delay_margin_exact`` and ``closed_loop_stable``.

    Examples
    --------
    >>> m = loop_robustness(*pid_loop([1], [1, 2, 1], Kp=1.0, Ki=0.5))
    >>> round(m["pm_deg"], 2), round(m["sensitivity_peak"], 3), round(m["delay_margin"], 3)
    (79.29, 1.214, 2.417)
    """
    import control

    num, den = _loop(num, den)
    L = control.tf(num, den)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(L)
        _GM, PM, _SM, _W180, WC, _WS = control.stability_margins(L, returnall=True)
    gm, pm, wpc, wgc = (float(x) for x in (gm, pm, wpc, wgc))
    if not np.isfinite(gm) or not np.isfinite(wpc):
        gm_db, wpc = float("inf"), float("inf")
    else:
        gm_db = 20.0 * math.log10(gm) if gm > 0 else float("-inf")
    if not np.isfinite(pm) or not np.isfinite(wgc):
        pm, wgc, dm = float("inf"), float("inf"), float("inf")
    else:
        dm = pm * math.pi / (180.0 * wgc) if wgc > 0 else float("inf")
    # exact delay margin over all gain crossovers
    WC = np.asarray(WC, float)
    PM = np.asarray(PM, float)
    ok = np.isfinite(WC) & (WC > 0)
    if np.any(ok):
        phase_room = np.remainder(PM[ok], 360.0)  # delay adds phase lag only
        dm_exact = float(np.min(np.deg2rad(phase_room) / WC[ok]))
    else:
        dm_exact = float("inf")
    s_peak, w_peak = sensitivity_peak(num, den, extra=(wgc, wpc))
    char = np.polyadd(den, num)
    stable = bool(np.all(np.roots(char).real < 0)) if char.size > 1 else True
    return {
        "gm_db": gm_db,
        "wpc": wpc,
        "pm_deg": pm,
        "wgc": wgc,
        "sensitivity_peak": s_peak,
        "delay_margin": dm,
        "closed_loop_stable": stable,
        "w_sensitivity_peak": w_peak,
        "delay_margin_exact": dm_exact,
    }
