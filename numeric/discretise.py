"""The two fixed-step kernels every simulator of the package steps with (issue 16 item 4).

* **Exact discretisation** of an LTI system driven by inputs held or linear over a step:
  :func:`hold_generator` builds the augmented generator ``[[A, B], [0, J]]`` (``J = 0``: the
  inputs are held, a zero-order hold; ``ramps=k``: the first ``k`` inputs are linear over the
  step with their slopes as the next ``k`` inputs, a first-order hold), :func:`exact_step` its
  step matrix ``expm(G dt)[:n]`` and :func:`discretise` the pair ``(Ad, Bd)`` with
  ``x_{k+1} = Ad x_k + Bd w_k`` exact (no truncation error: the exponential of the augmented
  matrix, Van Loan's construction).  Batched over leading axes.  Users:
  :func:`numeric.simulate.simulate` (modes of the PID loop, first-order hold of r, d_i, d_o and
  a constant), :func:`numeric.cips.simulate_two_loop` (the linear two-loop CIPS, first-order
  hold of its six signals), :func:`numeric.rips.simulate` (the sampled controller, ZOH of its
  input).
* **Classical RK4** (:func:`rk4_step`): one step of ``x' = f(x, s)`` with the stage inputs
  ``s`` given by the caller (the input-hold policy: the same value three times for an input
  held over the step; the values at ``t``, ``t + h/2``, ``t + h`` for an input linear over
  it).  Users: :func:`numeric.cips.simulate_two_loop` (nonlinear model),
  :func:`numeric.pendulum_loop.simulate` and :func:`numeric.rips.simulate`.

Why our own: scipy has ``scipy.signal.cont2discrete`` (one system at a time, no batch axis, no
choice of the exponential) and no fixed-step RK4 (``solve_ivp`` is adaptive and not
vectorised over a batch); python-control has neither.  The operation order of each kernel is
the one the three simulators used before they shared it, so their results are unchanged bit
for bit (tests/test_response.py compares them with copies of the old loops).
"""

from __future__ import annotations

import numpy as np

__all__ = ["hold_generator", "exact_step", "discretise", "rk4_step"]


def hold_generator(A, B, ramps: int = 0) -> np.ndarray:
    """The augmented generator ``G = [[A, B], [0, J]]`` of ``x' = A x + B w``.

    Parameters
    ----------
    A : array_like
        ``[..., n, n]`` state matrices (a batch on the leading axes).
    B : array_like
        ``[..., n, m]`` input matrices.
    ramps : int
        ``0``: every input is held over a step (``w' = 0``, zero-order hold).  ``k > 0``: the
        first ``k`` inputs are linear over the step with slopes the inputs ``k..2k-1``
        (``J[i, k + i] = 1``: first-order hold); the inputs from ``2k`` on are held.

    Returns
    -------
    numpy.ndarray
        ``[..., n + m, n + m]``; ``expm(G tau) [x; w](t) = [x; w](t + tau)`` exactly.

    Examples
    --------
    >>> hold_generator([[-1.0]], [[2.0]]).tolist()
    [[-1.0, 2.0], [0.0, 0.0]]
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    if B.shape[-2] != n or A.shape[-2] != n:
        raise ValueError(f"A must be [..., n, n] and B [..., n, m], got {A.shape}, {B.shape}")
    if not 0 <= 2 * ramps <= m:
        raise ValueError(f"ramps = {ramps} needs 2 * ramps <= {m} inputs")
    batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    G = np.zeros((*batch, n + m, n + m))
    G[..., :n, :n] = A
    G[..., :n, n:] = B
    if ramps:
        G[..., n:n + ramps, n + ramps:n + 2 * ramps] = np.eye(ramps)
    return G


def exact_step(G, dt: float, n: int | None = None, expm=None) -> np.ndarray:
    """The exact step matrix ``expm(G dt)`` of an augmented generator, its first ``n`` rows.

    Parameters
    ----------
    G : array_like
        ``[..., W, W]`` generators (:func:`hold_generator`, or one built to that pattern).
    dt : float
        The step.
    n : int or None
        Rows kept (the states; the input rows of the exponential are known); ``None``: all.
    expm : callable or None
        The matrix exponential; default :func:`numeric.simulate.expm` (balanced Padé 13,
        batched).  :func:`numeric.rips.simulate` passes :func:`scipy.linalg.expm`, the one its
        recorded results were computed with.

    Returns
    -------
    numpy.ndarray
        ``[..., n, W]``.
    """
    if expm is None:
        from numeric import simulate  # numeric.simulate imports this module

        expm = simulate.expm
    E = expm(G * dt)
    return E if n is None else E[..., :n, :]


def discretise(A, B, dt: float, ramps: int = 0, expm=None) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation ``x_{k+1} = Ad x_k + Bd w_k`` of ``x' = A x + B w``.

    Parameters
    ----------
    A : array_like
        ``[..., n, n]``.
    B : array_like
        ``[..., n, m]``.
    dt : float
        The step.
    ramps : int
        The hold of the inputs (:func:`hold_generator`; 0 = zero-order hold).
    expm : callable or None
        The matrix exponential (:func:`exact_step`).

    Returns
    -------
    tuple of numpy.ndarray
        ``(Ad [..., n, n], Bd [..., n, m])``.

    Examples
    --------
    >>> import math
    >>> Ad, Bd = discretise([[-1.0]], [[1.0]], 0.5)
    >>> bool(abs(Ad[0, 0] - math.exp(-0.5)) < 1e-15)
    True
    >>> bool(abs(Bd[0, 0] - (1 - math.exp(-0.5))) < 1e-15)
    True
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[-1]
    E = exact_step(hold_generator(A, B, ramps), dt, n, expm)
    return E[..., :n], E[..., n:]


def rk4_step(f, x, h: float, inputs=(None, None, None), k1=None):
    """One classical Runge-Kutta step of ``x' = f(x, s)``:
    ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` with ``k2``, ``k3`` at ``x + (h/2) k1``,
    ``x + (h/2) k2`` and ``k4`` at ``x + h k3``.

    Parameters
    ----------
    f : callable
        ``f(x, s) -> dx`` (``x`` an array, e.g. ``[B, n]`` for a batch; any type with ``+``
        and scalar ``*``).
    x : numpy.ndarray
        The state at ``t``.
    h : float
        The step.
    inputs : tuple
        ``(s_0, s_half, s_1)``: the input at ``t``, ``t + h/2`` and ``t + h`` (the hold
        policy: one value three times for an input held over the step).  ``s_0`` is not used
        when ``k1`` is given.
    k1 : numpy.ndarray or None
        ``f(x, s_0)`` when the caller already has it (it also evaluates the outputs there).

    Returns
    -------
    numpy.ndarray
        The state at ``t + h``.

    Examples
    --------
    >>> import numpy as np
    >>> x = rk4_step(lambda x, s: -x, np.array([1.0]), 0.1)
    >>> bool(abs(x[0] - np.exp(-0.1)) < 1e-7)
    True
    """
    s0, sm, s1 = inputs
    if k1 is None:
        k1 = f(x, s0)
    hh = 0.5 * h
    k2 = f(x + hh * k1, sm)
    k3 = f(x + hh * k2, sm)
    k4 = f(x + h * k3, s1)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
