"""Integral performance indices (2.32) and their Lyapunov oracles.

(2.32)::

    IE = ∫ e dt,  ISE = ∫ e² dt,  IAE = ∫ |e| dt,  ITSE = ∫ t e² dt,  ITAE = ∫ t |e| dt

over a finite horizon (the thesis writes ∫_0^∞; the horizon is a recorded setting of every
claim).  :func:`performance_indices` integrates sampled signals with the trapezoidal rule
(:func:`numpy.trapezoid`) along the last axis.  The time weight is ``t`` as given (pass a grid
starting at 0 to weight from the start of the step).

Oracles for stable LTI systems (no sampling, no truncation), for the tests and cross-checks:
:func:`ise_lyapunov` (ISE, ITSE of an impulse or initial-condition response by
:func:`scipy.linalg.solve_continuous_lyapunov`) and :func:`step_error_indices` (ISE, ITSE of the
error ``e = r - y`` of a unity-feedback loop after a unit reference step, from ``L = num/den``).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.signal

from derive.errors import InputError
from numeric.plant_input import as_num_den

__all__ = ["performance_indices", "ise_lyapunov", "step_error_indices", "INDEX_NAMES",
           "fixed_sum_share", "baseline_share"]

INDEX_NAMES = ("IE", "ISE", "IAE", "ITSE", "ITAE")


def performance_indices(t, e) -> dict:
    """IE, ISE, IAE, ITSE, ITAE (2.32) of the error ``e`` sampled on ``t`` (trapezoidal rule).

    ``t``: 1-D grid (need not be uniform, must increase); ``e``: array whose last axis matches
    ``t`` (e.g. ``[B, nt]``).  Returns floats for 1-D ``e``, arrays of ``e.shape[:-1]`` else.

    Parameters
    ----------
    t : array_like
        The time grid, 1-D, increasing.
    e : array_like
        The error, last axis over ``t``.

    Returns
    -------
    dict
        ``{"IE", "ISE", "IAE", "ITSE", "ITAE"}``.

    Examples
    --------
    ``e = exp(-t)`` on ``[0, 10]``: ISE = 1/2, ITSE = 1/4 (to the truncation and the rule):

    >>> import numpy as np
    >>> t = np.linspace(0, 10, 10001)
    >>> {k: round(float(v), 4) for k, v in performance_indices(t, np.exp(-t)).items()}
    {'IE': 1.0, 'ISE': 0.5, 'IAE': 1.0, 'ITSE': 0.25, 'ITAE': 0.9995}
    """
    try:
        t = np.asarray(t, dtype=float)
        e = np.asarray(e, dtype=float)
    except (TypeError, ValueError):
        raise InputError("t and e must be numeric arrays") from None
    if t.ndim != 1 or t.size < 2:
        raise InputError("t must be a 1-D grid with at least 2 points")
    if e.ndim == 0 or e.shape[-1] != t.size:
        raise InputError(f"e must have {t.size} samples along its last axis, got {e.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise InputError("t must be finite and strictly increasing")
    if not np.all(np.isfinite(e)):
        raise InputError("e has non-finite values (unstable or diverged simulation?)")
    ae = np.abs(e)
    e2 = e * e
    out = {
        "IE": np.trapezoid(e, t, axis=-1),
        "ISE": np.trapezoid(e2, t, axis=-1),
        "IAE": np.trapezoid(ae, t, axis=-1),
        "ITSE": np.trapezoid(t * e2, t, axis=-1),
        "ITAE": np.trapezoid(t * ae, t, axis=-1),
    }
    if e.ndim == 1:
        return {k: float(v) for k, v in out.items()}
    return out


def _hurwitz(A: np.ndarray) -> None:
    if A.size and not np.all(np.linalg.eigvals(A).real < 0):
        raise InputError("the system is not asymptotically stable: the integral is infinite")


def ise_lyapunov(A, B, C, D=None, x0=None, itse: bool = False):
    """ISE ``∫_0^∞ y² dt`` of a stable LTI system ``(A, B, C, D)`` by a Lyapunov equation.

    The response is the impulse response (``x(0+) = B``) or, when ``x0`` is given, the free
    response from ``x0`` (``B`` is then ignored).  With ``A^T P + P A + C^T C = 0``,
    ``ISE = x0^T P x0``.  With ``itse=True`` returns ``(ISE, ITSE)``, where ``ITSE = ∫ t y² dt =
    x0^T P1 x0``, ``A^T P1 + P1 A + P = 0`` (from ``∫ t y² dt = ∫ (∫_t^∞ y²) dt``).  An impulse
    response with ``D != 0`` contains ``D δ(t)`` and has infinite ISE (InputError).

    Parameters
    ----------
    A, B, C : array_like
        The state-space matrices of a stable SISO system.
    D : array_like, optional
        The feed-through (must be 0 for the impulse response).
    x0 : array_like, optional
        An initial state: the free response instead of the impulse response.
    itse : bool, optional
        Also return the ITSE.

    Examples
    --------
    >>> import numpy as np
    >>> ise_lyapunov(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]))
    0.5
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n) or C.shape[-1] != n or C.shape[0] != 1:
        raise InputError("need square A (n x n) and a single-output C (1 x n)")
    if x0 is None:
        x0 = np.asarray(B, dtype=float).reshape(-1)
        if D is not None and np.any(np.asarray(D, dtype=float) != 0):
            raise InputError("impulse response with a direct term D != 0 has infinite ISE")
    else:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
    if x0.size != n:
        raise InputError(f"initial state must have {n} entries")
    _hurwitz(A)
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -(C.T @ C))
    ise = float(x0 @ P @ x0)
    if not itse:
        return ise
    P1 = scipy.linalg.solve_continuous_lyapunov(A.T, -P)
    return ise, float(x0 @ P1 @ x0)


def step_error_indices(num, den=None) -> dict:
    """Exact ISE and ITSE of ``e = r - y`` after a unit reference step, loop ``L = num/den``.

    ``E(s) = 1/(s (1 + L)) = den / (s (den + num))``; for a type-1 (or higher) loop ``den`` has a
    root at 0 which cancels, leaving a strictly proper ``E``; ``e(t)`` is its impulse response and
    :func:`ise_lyapunov` gives the integrals.  A loop without an integrator has a nonzero
    steady-state error and infinite ISE (InputError).  The loop is anything
    :func:`numeric.plant_input.as_num_den` takes (``den=None``: one object, e.g.
    ``QrawcpResult.loop_tf()``).

    Parameters
    ----------
    num : array_like or plant object
        The loop's numerator, or the loop as one object (``den`` left out).
    den : array_like, optional
        The loop's denominator.

    Returns
    -------
    dict
        ``{"ISE", "ITSE"}``.

    Examples
    --------
    The loop ``1/(s (s + 1))``: ``E(s) = (s + 1)/(s^2 + s + 1)``, ISE = 1, ITSE = 3/4:

    >>> {k: round(v, 6) for k, v in step_error_indices([1], [1, 1, 0]).items()}
    {'ISE': 1.0, 'ITSE': 0.75}
    """
    num, den = as_num_den(num, den, static=True, what="loop")
    if den[-1] != 0:
        raise InputError("the loop has no integrator: the step error does not vanish (ISE = inf)")
    den_red = den[:-1]  # den = s * den_red
    char = np.polyadd(den, num)
    A, B, C, D = scipy.signal.tf2ss(den_red, char)
    ise, itse = ise_lyapunov(A, B, C, None, itse=True)
    return {"ISE": ise, "ITSE": itse}


def fixed_sum_share(best: float, fixed_sum: float | None, adaptive: float | None) -> float | None:
    """``(best - fixed_sum) / (best - adaptive)``: the part of an adaptive policy's improvement
    over the best single candidate that the fixed sum of the candidates (all weights 1, where
    the adaptive run starts) already gives.  ``None`` when either value is missing or not
    finite, or the adaptive run is not better than the best candidate (Sections 4.5, 5.5, 6.5:
    the "fixed-sum baseline" of the adaptive-policy studies).  Our own measure, not the
    thesis's.

    Parameters
    ----------
    best : float
        The best single candidate's index.
    fixed_sum : float or None
        The fixed sum's index.
    adaptive : float or None
        The adaptive run's index.

    Examples
    --------
    >>> fixed_sum_share(10.0, 7.0, 4.0)
    0.5
    """
    if fixed_sum is None or adaptive is None or not math.isfinite(adaptive):
        return None
    if not best - adaptive > 0:
        return None
    return (best - fixed_sum) / (best - adaptive)


def baseline_share(idx: dict, names, q: str = "ISE") -> dict:
    """Best candidate (over ``names``), fixed sum (``idx["sum"]``) and adaptive
    (``idx["proposed"]``) value of index ``q`` from per-run index dicts (``None`` for a run that
    diverged), with their :func:`fixed_sum_share` as ``share``.

    Parameters
    ----------
    idx : dict
        ``{run: {index: value}}`` with the runs ``names``, ``"sum"`` and ``"proposed"``.
    names : iterable of str
        The single candidates' runs.
    q : str, optional
        The index (``"ISE"``, ...).
    """
    best = min(idx[n][q] for n in names if idx[n] is not None)
    fs = None if idx["sum"] is None else idx["sum"][q]
    ad = None if idx["proposed"] is None else idx["proposed"][q]
    return {"best": best, "sum": fs, "adaptive": ad, "share": fixed_sum_share(best, fs, ad)}
