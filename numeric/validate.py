"""Validation of numeric inputs shared by the numeric modules (one-line ``InputError``s)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from derive.errors import InputError

__all__ = ["coefficients", "finite", "finite_real", "signal_array", "uniform_grid"]


def finite(x, what: str) -> float:
    """``x`` as a float; InputError unless it is a finite real number (bools refused).

    A string goes through the project's own number parser (:func:`derive.parse.parse_number`),
    never Python's ``float``: that one also takes ``1_0``, ``nan`` and non-ASCII digits.

    Parameters
    ----------
    x : object
        A number or a numeric string.
    what : str
        The name of the input in error messages.

    Examples
    --------
    >>> finite("1e-3", "kd")
    0.001
    >>> finite(float("nan"), "kd")
    Traceback (most recent call last):
    ...
    derive.errors.InputError: kd must be a finite number, got nan
    """
    if isinstance(x, bool):
        raise InputError(f"{what} must be a finite number, got {x!r}")
    if isinstance(x, str):
        from derive.parse import parse_number

        x = parse_number(x, what=what)
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a finite number, got {x!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{what} must be a finite number, got {x!r}")
    return v


def finite_real(x, what: str) -> float:
    """As :func:`finite` but only for real-number objects (no numeric strings).

    Parameters
    ----------
    x : object
        A real number.
    what : str
        The name of the input in error messages.
    """
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise InputError(f"{what} must be a real number, got {x!r}")
    return finite(x, what)


def coefficients(c, what: str, *, zero: str = "allow") -> np.ndarray:
    """A polynomial's coefficients (highest power first) as a float array, leading zeros
    stripped.  ``zero="allow"`` returns ``[0.]`` for the zero polynomial, ``"reject"`` raises
    (with "(zero gain)" for a numerator).

    Parameters
    ----------
    c : array_like
        The coefficients.
    what : str
        The name of the input in error messages.
    zero : str, optional
        ``"allow"`` or ``"reject"`` the zero polynomial.

    Examples
    --------
    >>> coefficients([0, 0, 1, 2], "den").tolist()
    [1.0, 2.0]
    """
    if isinstance(c, (str, bytes)):
        raise InputError(f"{what} must be a list of coefficients, not a string")
    try:
        a = np.atleast_1d(np.asarray(c, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a list of real coefficients") from None
    if a.ndim != 1 or a.size == 0:
        raise InputError(f"{what} must be a non-empty list of coefficients")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what} has a non-finite coefficient")
    nz = np.flatnonzero(a)
    if nz.size == 0:
        if zero == "reject":
            gain = " (zero gain)" if "num" in what else ""
            raise InputError(f"{what} is the zero polynomial{gain}")
        return np.zeros(1)
    return a[nz[0]:]


def uniform_grid(t) -> tuple[np.ndarray, float]:
    """A simulation time grid: 1-D, finite, increasing, uniformly spaced (to 1e-6 of a step);
    returns ``(t, dt)``.

    Parameters
    ----------
    t : array_like
        The time grid.

    Examples
    --------
    >>> import numpy as np
    >>> uniform_grid(np.linspace(0, 1, 5))[1]
    0.25
    """
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("t must be an array of times") from None
    if t.ndim != 1 or t.size < 2:
        raise InputError("t must be a 1-D grid with at least 2 points")
    if not np.all(np.isfinite(t)):
        raise InputError("t has non-finite values")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise InputError("t must be increasing")
    if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise InputError("t must be a uniform grid (fixed step)")
    return t, float(dt)


def signal_array(name: str, sig, t: np.ndarray) -> np.ndarray:
    """An exogenous signal on the grid ``t`` as a float array ``[nt]`` or ``[rows, nt]`` (not
    yet broadcast to a batch): ``None`` (zero), a scalar (a step at ``t[0]``), an array over
    ``t`` or ``[rows, nt]``, or a callable of ``t``.

    Parameters
    ----------
    name : str
        The signal's name in error messages.
    sig : None, float, array_like or callable
        The signal.
    t : ndarray
        The time grid.
    """
    nt = t.size
    if sig is None:
        return np.zeros(nt)
    if callable(sig):
        sig = sig(t)
    try:
        a = np.array(sig, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, an array over t or a callable") from None
    if a.ndim == 0:
        a = np.full(nt, float(a))
    if a.ndim not in (1, 2) or a.shape[-1] != nt:
        raise InputError(f"{name} must be a scalar or have {nt} samples per row, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has non-finite values")
    return a
