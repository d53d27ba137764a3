"""Test signals of the thesis: the unit step and the disturbance (3.103) of Section 3.4.

Both functions take a time array (or a scalar) and return a float array of the same shape.
"""

from __future__ import annotations

import numpy as np

__all__ = ["step", "disturbance_3_103"]


def step(t, t0: float = 0.0, amplitude: float = 1.0) -> np.ndarray:
    """Step of height ``amplitude`` switched on at ``t0``: ``amplitude`` for ``t >= t0``, else 0.

    On a sampled grid the simulator (:func:`numeric.simulate.simulate`) interpolates linearly
    between samples, so a step at an interior grid time becomes a ramp over one time step.

    Parameters
    ----------
    t : array_like
        The times.
    t0 : float, optional
        The switching time.
    amplitude : float, optional
        The step's height.

    Examples
    --------
    >>> import numpy as np
    >>> step(np.array([0.0, 1.0, 2.0]), t0=1.0, amplitude=2.0).tolist()
    [0.0, 2.0, 2.0]
    """
    t = np.asarray(t, dtype=float)
    return np.where(t >= t0, float(amplitude), 0.0)


def disturbance_3_103(t) -> np.ndarray:
    """The disturbance d(t) of (3.103), Section 3.4 (solar tracker), exactly as printed.

    ``d(t) = 0`` for ``t < 2`` or ``t > 4``, and on ``2 <= t <= 4``::

        d(t) = 0.15 * (sin 4πt + cos 2πt + sin πt + sin 4πt) - 0.5

    Note that ``sin 4πt`` appears twice in the printed formula; it is kept twice here (as
    printed), so the term is effectively ``0.3 sin 4πt``.  At ``t = 2`` and ``t = 4`` the value
    jumps between 0 and ``0.15 - 0.5 = -0.35``.

    Parameters
    ----------
    t : array_like
        The times (s).

    Examples
    --------
    >>> import numpy as np
    >>> np.round(disturbance_3_103(np.array([1.0, 2.0, 3.0, 4.5])), 4).tolist()
    [0.0, -0.35, -0.35, 0.0]
    """
    t = np.asarray(t, dtype=float)
    pi = np.pi
    inner = 0.15 * (
        np.sin(4 * pi * t) + np.cos(2 * pi * t) + np.sin(pi * t) + np.sin(4 * pi * t)
    ) - 0.5
    return np.where((t >= 2.0) & (t <= 4.0), inner, 0.0)
