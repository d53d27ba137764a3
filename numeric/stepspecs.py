"""Step-response specifications (Table 3.4): t_r, t_s, M_p, A_tp, t_p, e_ss.

Definitions (the final value ``y_f`` is the last sample, as the thesis's tables are read off a
finite simulation, unless ``final_value`` is given, e.g. ``"reference"`` for MATLAB's
``stepinfo(y, t, r)`` convention):

* ``rise_time``: 10 % -> 90 % of ``y_f`` (first crossings, linearly interpolated between samples);
* ``settling_time``: the last time ``|y - y_f|`` leaves the band ``settling * |y_f|`` (the
  crossing is interpolated), measured from ``t[0]``; 0 if the response never leaves the band;
* ``overshoot``: ``100 (max(sgn y_f * y) - |y_f|) / |y_f|`` percent of the final value, >= 0;
* ``peak``: ``max |y|`` (the absolute peak value A_tp), ``peak_time``: its (first) sample time
  from ``t[0]``;
* ``steady_state_error``: ``|r - y_f|``.

Why our own instead of ``control.step_info``: step_info quantises rise and settling times to the
samples (its settling time is the first sample after the last one outside the band; ours is the
interpolated crossing, earlier by less than one step), takes the final value from ``dcgain()``
when given a system, and works on one response at a time.  ``tests/test_stepspecs.py`` checks
both agree to one time step where step_info is right, and shows its pitfalls: (a) its default
time grid can be too short or coarse (give ``T``), (b) an integrating response has no final
value (step_info returns NaN/inf), (c) a truncated grid gives a wrong steady state.

Responses that have not settled (no final value on this grid): by default
:func:`step_specs` raises :class:`~derive.errors.InputError` with the reason; with
``unsettled="nan"`` it returns NaN for every spec of such a response (and ``settled = False``).
A response counts as settled when it stays inside the band for the last ``tail`` fraction of
the horizon (default 10 %) and ``y_f != 0``.  This catches a response still moving at the end
of the grid (integrating, unstable, or a horizon too short), not one that happens to end flat
at an extremum: the horizon remains the caller's (recorded) choice.
"""

from __future__ import annotations

import numpy as np

from derive.errors import InputError

__all__ = ["step_specs", "SPEC_NAMES"]

SPEC_NAMES = (
    "rise_time",
    "settling_time",
    "overshoot",
    "peak",
    "peak_time",
    "steady_state_error",
)


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time ``y`` reaches ``level`` (``y`` rising towards a positive level)."""
    idx = np.flatnonzero(y >= level)
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def _one(t, y, r, settling, tail, final):
    tt = t - t[0]
    out = {"steady_state_error": abs(r - float(y[-1]))}
    yf = float(y[-1]) if final is None else final
    if yf == 0.0:
        return out, "the final value is 0 (no step response to measure)"
    sg = 1.0 if yf > 0 else -1.0
    ys = sg * y  # rising towards |yf|
    af = abs(yf)
    band = settling * af
    outside = np.flatnonzero(np.abs(y - yf) > band)
    if outside.size == 0:
        ts = 0.0
    else:
        i = outside[-1]
        if i + 1 >= y.size:  # cannot happen (the last sample is yf) but keep it safe
            ts = float(tt[-1])
        else:
            d0 = abs(y[i] - yf) - band
            d1 = abs(y[i + 1] - yf) - band
            ts = float(tt[i] + d0 / (d0 - d1) * (tt[i + 1] - tt[i])) if d0 != d1 else float(tt[i])
    if ts > (1.0 - tail) * tt[-1]:
        of = "its last sample" if final is None else f"the final value {yf:g}"
        return out, (
            f"the response has not settled: it leaves the {100 * settling:g} % band of {of} "
            f"at t = {ts:.6g} (later than {100 * (1 - tail):g} % of the horizon "
            f"{tt[-1]:.6g}); an integrating or unstable response, or a grid too short"
        )
    t10 = _first_crossing(tt, ys, 0.1 * af)
    t90 = _first_crossing(tt, ys, 0.9 * af)
    ip = int(np.argmax(np.abs(y)))
    out.update(
        rise_time=t90 - t10,
        settling_time=ts,
        overshoot=max(0.0, 100.0 * (float(ys.max()) - af) / af),
        peak=float(abs(y[ip])),
        peak_time=float(tt[ip]),
    )
    return out, ""


def step_specs(t, y, r=1.0, settling: float = 0.02, unsettled: str = "raise",
               tail: float = 0.1, final_value=None) -> dict:
    """Step specs of Table 3.4 for ``y`` sampled on ``t`` (see the module docstring).

    ``y``: 1-D, or ``[..., nt]`` (batched over the leading axes; ``r`` broadcasts to them).
    Returns a dict of :data:`SPEC_NAMES` plus ``settled`` (bool); floats for 1-D ``y``, arrays of
    ``y.shape[:-1]`` otherwise.  ``unsettled="raise"`` (default) or ``"nan"``.
    ``final_value`` (extension): the value rise time, settling band and overshoot are measured
    against; ``None`` (default) = the last sample, ``"reference"`` = ``r`` (MATLAB's
    ``stepinfo(y, t, r)``), or numbers broadcasting to the leading axes.  ``steady_state_error``
    is ``|r - y(T)|`` in every case.

    Parameters
    ----------
    t : array_like
        The time grid, 1-D, increasing.
    y : array_like
        The response, last axis over ``t``.
    r : float or array_like, optional
        The reference (step height).
    settling : float, optional
        The settling band, relative to the final value.
    unsettled : str, optional
        ``"raise"`` or ``"nan"`` for a response that has not settled.
    tail : float, optional
        The response counts as settled when it stays in the band over the last ``tail``
        fraction of the horizon.
    final_value : None, str or array_like, optional
        What rise time, band and overshoot are measured against.

    Examples
    --------
    A second-order step response (``zeta = 0.447``, ``wn = 2.24``):

    >>> import numpy as np
    >>> t = np.linspace(0, 10, 2001)
    >>> y = 1 - np.exp(-t) * (np.cos(2 * t) + 0.5 * np.sin(2 * t))
    >>> s = step_specs(t, y)
    >>> round(s["overshoot"], 2), round(s["peak_time"], 3), bool(s["settled"])
    (20.79, 1.57, True)
    """
    try:
        t = np.asarray(t, dtype=float)
        y = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise InputError("t and y must be numeric arrays") from None
    if unsettled not in ("raise", "nan"):
        raise InputError(f"unsettled must be 'raise' or 'nan', got {unsettled!r}")
    if not 0.0 < float(settling) < 1.0:
        raise InputError(f"settling band must be in (0, 1), got {settling!r}")
    if not 0.0 <= float(tail) < 1.0:
        raise InputError(f"tail must be in [0, 1), got {tail!r}")
    if t.ndim != 1 or t.size < 3:
        raise InputError("t must be a 1-D grid with at least 3 points")
    if y.ndim == 0 or y.shape[-1] != t.size:
        raise InputError(f"y must have {t.size} samples along its last axis, got {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise InputError("t must be finite and strictly increasing")
    lead = y.shape[:-1]
    try:
        rr = np.broadcast_to(np.asarray(r, dtype=float), lead)
    except ValueError:
        raise InputError(f"r must broadcast to {lead}") from None
    if final_value is None:
        ff = None
    else:
        if isinstance(final_value, str):
            if final_value != "reference":
                raise InputError(f"final_value must be None, 'reference' or numbers, "
                                 f"got {final_value!r}")
            fv = rr
        else:
            try:
                fv = np.broadcast_to(np.asarray(final_value, dtype=float), lead)
            except (TypeError, ValueError):
                raise InputError(f"final_value must broadcast to {lead}") from None
        if not np.all(np.isfinite(fv)):
            raise InputError("final_value must be finite")
        ff = np.asarray(fv, dtype=float).reshape(-1)
    yy = y.reshape(-1, t.size)
    rr = rr.reshape(-1)
    res = {k: np.full(yy.shape[0], np.nan) for k in SPEC_NAMES}
    settled = np.zeros(yy.shape[0], dtype=bool)
    for j in range(yy.shape[0]):
        if not np.all(np.isfinite(yy[j])):
            reason = "the response has non-finite values (diverged)"
            out = {}
        else:
            fj = None if ff is None else float(ff[j])
            out, reason = _one(t, yy[j], float(rr[j]), float(settling), float(tail), fj)
        if reason:
            if unsettled == "raise":
                idx = tuple(int(i) for i in np.unravel_index(j, lead))
                where = f"response {idx}: " if lead else ""
                raise InputError(where + reason)
            continue
        settled[j] = True
        for k, v in out.items():
            res[k][j] = v
    if not lead:
        d = {k: float(v[0]) for k, v in res.items()}
        d["settled"] = bool(settled[0])
        return d
    d = {k: v.reshape(lead) for k, v in res.items()}
    d["settled"] = settled.reshape(lead)
    return d
