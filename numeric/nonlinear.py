"""Simulink-semantics nonlinear blocks as vectorised stateful steppers (batch axis first).

Used by :mod:`numeric.lfc` for the generation rate constraint (GRC) and the governor dead band
(GDB) of Section 6.4.1.1 Case 2 and 6.4.1.3 (Note 1, Figure 6.12).

Why our own: no Python library provides the Simulink blocks; python-control's nonlinear I/O
systems are continuous and have no rate limiter or backlash.  Each block below follows the
definition in the Simulink block reference (MathWorks, "Rate Limiter", "Backlash", "Dead Zone",
"Saturation" block pages), evaluated once per fixed time step:

* Rate Limiter: ``rate = (u(i) - y(i-1)) / (t(i) - t(i-1))``; ``y(i) = y(i-1) + dt R`` when
  ``rate > R`` (rising slew rate), ``y(i) = y(i-1) + dt F`` when ``rate < F`` (falling slew
  rate, negative), else ``y(i) = u(i)``.  ``y(-1)`` is the initial condition (``reset(x0)``).
* Backlash (dead band width ``w``): disengaged -> output unchanged; engaged in the positive
  direction (``u - w/2 > y(i-1)``) -> ``y = u - w/2``; negative direction
  (``u + w/2 < y(i-1)``) -> ``y = u + w/2``.  Initial output ``reset(x0)``.
* Dead Zone (start ``lo``, end ``hi``): ``0`` inside ``[lo, hi]``, ``u - hi`` above,
  ``u - lo`` below.
* Saturation: ``clip(u, lo, hi)``.

Every block is a small class with ``reset(x0)`` and ``step(u, dt) -> y``; ``u`` is a float or an
array whose first axis is the batch.  The memoryless blocks accept (and ignore) ``dt`` so that
all blocks share one calling convention.

:func:`backlash_describing_tf` is the linear describing-function substitute of the backlash used
for the GDB in the LFC literature and in Section 6.4.1.3 (``N1 = 0.8``, ``N2 = -0.2``).
"""

from __future__ import annotations

import math

import numpy as np

from derive.errors import InputError
from numeric.validate import finite

__all__ = [
    "rate_limiter",
    "backlash",
    "dead_zone",
    "saturation",
    "backlash_describing_tf",
    "Block",
]


def _arr(u) -> np.ndarray:
    a = np.asarray(u, dtype=float)
    if not np.all(np.isfinite(a)):
        raise InputError("nonlinear block input has non-finite values")
    return a


class Block:
    """Common interface: ``reset(x0=0.0)``, ``step(u, dt) -> y``, ``__call__`` = ``step``."""

    def reset(self, x0=0.0):  # pragma: no cover - overridden
        """Start the block from the initial output ``x0`` (overridden by each block).

        Parameters
        ----------
        x0 : float or array_like, optional
            The initial output (ignored by memoryless blocks).

        Returns
        -------
        self
        """
        return self

    def step(self, u, dt: float):  # pragma: no cover - overridden
        """One time step: the output for the input ``u`` (overridden by each block).

        Parameters
        ----------
        u : float or array_like
            The input at this step (batch axis first).
        dt : float
            The time step.

        Returns
        -------
        ndarray
        """
        raise NotImplementedError

    def __call__(self, u, dt: float = 0.0):
        return self.step(u, dt)

    def run(self, u, dt: float, x0=0.0) -> np.ndarray:
        """Apply the block to a whole signal ``u[..., nt]`` (last axis time) from ``reset(x0)``.

        Parameters
        ----------
        u : array_like, shape (..., nt)
            The input signal, time last.
        dt : float
            The time step.
        x0 : float or array_like, optional
            The initial output (:meth:`reset`).

        Returns
        -------
        ndarray, shape (..., nt)

        Examples
        --------
        A batch of two signals through a rate limiter of 1 per second, steps of 0.5 s:

        >>> import numpy as np
        >>> u = np.array([[0.0, 1.0, 1.0], [0.0, -1.0, -1.0]])
        >>> rate_limiter(1.0).run(u, 0.5, x0=np.zeros(2)).tolist()
        [[0.0, 0.5, 1.0], [0.0, -0.5, -1.0]]
        """
        u = _arr(u)
        self.reset(x0 if np.ndim(x0) == 0 else np.asarray(x0, float))
        out = np.empty_like(u)
        for k in range(u.shape[-1]):
            out[..., k] = self.step(u[..., k], dt)
        return out


class rate_limiter(Block):  # noqa: N801 - Simulink block name, lower case as in the brief
    """Simulink Rate Limiter: output slope limited to ``[falling, rising]`` (units of u per s).

    ``rising > 0``; ``falling < 0`` (default ``-rising``).  The GRC of Section 6.4.1.1 is
    ``rate_limiter(0.1/60)`` (0.1 p.u./min).

    Parameters
    ----------
    rising : float
        The rising slew rate (positive).
    falling : float or None, optional
        The falling slew rate (negative; default ``-rising``).

    Examples
    --------
    >>> import numpy as np
    >>> rate_limiter(1.0).run(np.array([0.0, 1.0, 1.0, 1.0, -1.0]), 0.25).tolist()
    [0.0, 0.25, 0.5, 0.75, 0.5]
    """

    def __init__(self, rising: float, falling: float | None = None):
        r = finite(rising, "rate limiter rising slew rate")
        f = -r if falling is None else finite(falling, "rate limiter falling slew rate")
        if not r > 0:
            raise InputError(f"rate limiter rising slew rate must be positive, got {rising!r}")
        if not f < 0:
            raise InputError(f"rate limiter falling slew rate must be negative, got {falling!r}")
        self.rising, self.falling = r, f
        self.y = np.asarray(0.0)

    def reset(self, x0=0.0):
        """Start the block (from output ``x0``).

        Parameters
        ----------
        x0 : float or array_like, optional
            The initial output ``y(-1)`` (one per batch element, or one for all).

        Returns
        -------
        self
        """
        self.y = _arr(x0).copy()
        return self

    def step(self, u, dt: float):
        """One step: ``u`` with the output's slope limited to ``[falling, rising]``.

        Parameters
        ----------
        u : float or array_like
            The input at this step (batch axis first).
        dt : float
            The time step (positive).

        Returns
        -------
        ndarray
            The output ``y(i)``.
        """
        u = _arr(u)
        dt = float(dt)
        if not dt > 0:
            raise InputError("rate limiter needs a positive time step")
        return self._advance(u, dt)

    def _advance(self, u: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`step` without input checks (for the simulator's inner loop)."""
        y = np.clip(u, self.y + dt * self.falling, self.y + dt * self.rising)
        self.y = y
        return y


class backlash(Block):  # noqa: N801
    """Simulink Backlash with dead band ``width`` (total play, centred on the input).

    The GDB of Section 6.4.1.1 is ``backlash(0.0006)`` (0.06 %, the interface's p.u. value).

    Parameters
    ----------
    width : float
        The dead band's total width (``>= 0``).

    Examples
    --------
    The output follows only once the input has crossed half the play:

    >>> import numpy as np
    >>> backlash(0.5).run(np.array([0.0, 0.125, 0.75, 0.5, 0.0]), 0.1).tolist()
    [0.0, 0.0, 0.5, 0.5, 0.25]
    """

    def __init__(self, width: float):
        w = finite(width, "backlash width")
        if w < 0:
            raise InputError(f"backlash width must be non-negative, got {width!r}")
        self.width = w
        self.y = np.asarray(0.0)

    def reset(self, x0=0.0):
        """Start the block (from output ``x0``).

        Parameters
        ----------
        x0 : float or array_like, optional
            The initial output ``y(-1)`` (one per batch element, or one for all).

        Returns
        -------
        self
        """
        self.y = _arr(x0).copy()
        return self

    def step(self, u, dt: float = 0.0):
        """One step: the output moved only as far as the play forces it.

        Parameters
        ----------
        u : float or array_like
            The input at this step (batch axis first).
        dt : float, optional
            Unused (the common calling convention).

        Returns
        -------
        ndarray
            The output ``y(i)``.
        """
        return self._advance(_arr(u), dt)

    def _advance(self, u: np.ndarray, dt: float = 0.0) -> np.ndarray:
        """:meth:`step` without input checks: ``y = clip(y_prev, u - w/2, u + w/2)`` (the three
        cases of the definition in one expression)."""
        h = 0.5 * self.width
        y = np.clip(self.y, u - h, u + h)
        self.y = y
        return y


class dead_zone(Block):  # noqa: N801
    """Simulink Dead Zone: zero on ``[lo, hi]``, shifted input outside (memoryless).

    Parameters
    ----------
    lo, hi : float
        The start and the end of the dead zone (``lo <= hi``).

    Examples
    --------
    >>> import numpy as np
    >>> dead_zone(-0.1, 0.1).step(np.array([-0.5, 0.05, 0.5])).tolist()
    [-0.4, 0.0, 0.4]
    """

    def __init__(self, lo: float, hi: float):
        lo, hi = finite(lo, "dead zone start"), finite(hi, "dead zone end")
        if not lo <= hi:
            raise InputError(f"dead zone needs start <= end, got {lo} and {hi}")
        self.lo, self.hi = lo, hi

    def reset(self, x0=0.0):
        """Nothing to reset (a memoryless block); for the common interface.

        Parameters
        ----------
        x0 : float or array_like, optional
            Ignored.

        Returns
        -------
        self
        """
        return self

    def step(self, u, dt: float = 0.0):
        """The dead zone's output for ``u``.

        Parameters
        ----------
        u : float or array_like
            The input at this step (batch axis first).
        dt : float, optional
            Unused (the common calling convention).

        Returns
        -------
        ndarray
            The output ``y(i)``.
        """
        u = _arr(u)
        return np.where(u > self.hi, u - self.hi, np.where(u < self.lo, u - self.lo, 0.0))


class saturation(Block):  # noqa: N801
    """Simulink Saturation: ``clip(u, lo, hi)`` (memoryless; ``-inf``/``inf`` allowed).

    Parameters
    ----------
    lo, hi : float
        The lower and the upper limit (``lo < hi``).

    Examples
    --------
    >>> import numpy as np
    >>> saturation(-1.0, 1.0)(np.array([-2.0, 0.5, 3.0])).tolist()
    [-1.0, 0.5, 1.0]
    """

    def __init__(self, lo: float, hi: float):
        lo, hi = float(lo), float(hi)
        if math.isnan(lo) or math.isnan(hi) or not lo < hi:
            raise InputError(f"saturation needs lower < upper limit, got {lo} and {hi}")
        self.lo, self.hi = lo, hi

    def reset(self, x0=0.0):
        """Nothing to reset (a memoryless block); for the common interface.

        Parameters
        ----------
        x0 : float or array_like, optional
            Ignored.

        Returns
        -------
        self
        """
        return self

    def step(self, u, dt: float = 0.0):
        """``u`` clipped to ``[lo, hi]``.

        Parameters
        ----------
        u : float or array_like
            The input at this step (batch axis first).
        dt : float, optional
            Unused (the common calling convention).

        Returns
        -------
        ndarray
            The output ``y(i)``.
        """
        return np.clip(_arr(u), self.lo, self.hi)


def backlash_describing_tf(N1: float = 0.8, N2: float = -0.2, omega0: float = math.pi):
    """Describing-function model of the governor backlash: ``N1 + (N2/omega0) s``.

    The GDB of a steam governor is commonly replaced in LFC studies by the first two Fourier
    terms of the backlash output for a sinusoidal input of frequency ``omega0`` (about 0.5 Hz:
    ``omega0 = pi``): ``y ~= N1 x + (N2/omega0) dx/dt`` with ``N1 = 0.8``, ``N2 = -0.2``
    (Section 6.4.1.3 Case 4: ``N_1dgl = 0.8``, ``N_2dgl = -0.2``; the thesis does not print
    ``omega0``: recorded as a setting).  The result is improper on its own; :mod:`numeric.lfc`
    puts it in series with the governor ``1/(1 + s T_G)``, giving the proper
    ``(N1 + (N2/omega0) s)/(1 + s T_G)``.  Returns ``(num, den)`` highest power first.

    Parameters
    ----------
    N1, N2 : float
        The describing function's in-phase and quadrature coefficients.
    omega0 : float
        The frequency of the describing function [rad/s] (positive).

    Returns
    -------
    num, den : ndarray

    Examples
    --------
    >>> num, den = backlash_describing_tf()
    >>> [round(float(c), 6) for c in num], den.tolist()
    ([-0.063662, 0.8], [1.0])
    """
    N1, N2, omega0 = finite(N1, "N1"), finite(N2, "N2"), finite(omega0, "omega0")
    if not omega0 > 0:
        raise InputError(f"describing-function frequency omega0 must be positive, got {omega0}")
    return np.array([N2 / omega0, N1]), np.array([1.0])
