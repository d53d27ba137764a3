"""Linear quadratic regulator on the controllable canonical form, thesis Section 3.1.

- :func:`canonical_form` builds (3.12)/(3.13) with the input column normalised to ``B = e_n``
  (the plant gain b0 enters the QRAWCP design only when matching, see ERRATA.md, Chapter 3);
  it takes the denominator or any plant :func:`numeric.plant_input.as_num_den` takes.
- :func:`lqr` solves the algebraic Riccati equation (3.9) ``PA + A^T P - P B R^-1 B^T P = -Q``
  with :func:`scipy.linalg.solve_continuous_are` and returns the optimal gain (3.10)/(3.14)
  ``K = R^-1 B^T P`` and the closed-loop poles ``eig(A - BK)`` (3.15); ``lqr(sys, Q, R)`` takes
  a python-control ``StateSpace`` (its ``A``, ``B``) in place of ``A, B``, as ``control.lqr``
  does, and ``lqr(plant, Q, R)`` a transfer function or plant object (a ``TransferFunction``, a
  plant file: anything :func:`numeric.plant_input.as_num_den` takes alone), on the canonical form
  (3.12) of its denominator with ``B = e_n`` (:func:`canonical_form`: the realisation of the
  thesis and of :func:`numeric.qrawcp.design`, so Q weights the same states as the design's
  ``q``).
  The input checks (Q symmetric positive semi-definite, R symmetric positive definite,
  (A, B) stabilisable by the PBH rank test) are ours: scipy either raises an opaque error or
  silently returns a non-stabilising P for such input, and bad input must give a one-line
  :class:`~derive.errors.InputError`.
- :func:`bryson` and :func:`modified_bryson`: the weight-selection rules of Section 3.1.4.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from derive.errors import InputError, NumericalError
from numeric.plant_input import as_num_den, is_plant

__all__ = ["LqrResult", "canonical_form", "lqr", "bryson", "modified_bryson"]

_TOL = 1e-10


class LqrResult(NamedTuple):
    """Optimal gain ``K`` (m x n), Riccati solution ``P`` (n x n), closed-loop poles (sorted).

    A named tuple, so ``K, P, poles = lqr(...)`` also works (docs/architecture.md).
    """

    K: np.ndarray
    P: np.ndarray
    poles: np.ndarray


def _finite_matrix(x, name: str, ndim: int = 2) -> np.ndarray:
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric matrix") from None
    if arr.ndim == 0 and ndim == 2:
        arr = arr.reshape(1, 1)
    if arr.ndim != ndim:
        raise InputError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} has non-finite entries")
    return arr


def canonical_form(den) -> tuple[np.ndarray, np.ndarray]:
    """Controllable canonical form (3.12) of ``1/den`` with ``B = e_n``.

    ``den`` lists the denominator coefficients highest power first (or is a plant object: a
    python-control system, an object with ``as_floats()``, whose denominator is used); it is
    normalised to be monic, ``s^n + a_{n-1} s^{n-1} + ... + a0``.  The last row of ``A`` is
    ``[-a0, ..., -a_{n-1}]``.

    Parameters
    ----------
    den : array_like or plant object
        The denominator's coefficients, highest power first, or a plant object (its denominator).

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)

    Examples
    --------
    >>> A, B = canonical_form([1, 2, 1])
    >>> A.tolist(), B.ravel().tolist()
    ([[0.0, 1.0], [-1.0, -2.0]], [0.0, 1.0])
    """
    if is_plant(den):
        den = as_num_den(den)[1]
    d = _finite_matrix(den, "den", ndim=1)
    nz = np.flatnonzero(d)
    if nz.size == 0:
        raise InputError("the denominator is the zero polynomial")
    d = d[nz[0]:]
    n = d.size - 1
    if n < 1:
        raise InputError("the denominator must have degree >= 1")
    a = d[::-1][:n] / d[0]  # a0 .. a_{n-1}
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -a
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    return A, B


def _stabilisable(A: np.ndarray, B: np.ndarray) -> bool:
    """PBH test: rank [A - lam I, B] = n for every eigenvalue lam of A with Re(lam) >= 0."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)))
    for lam in np.linalg.eigvals(A):
        if lam.real < -1e-9 * scale:
            continue
        M = np.hstack([A - lam * np.eye(n), B.astype(complex)])
        sv = np.linalg.svd(M, compute_uv=False)
        # numerical rank as numpy.linalg.matrix_rank decides it (times 10 for margin): a
        # badly scaled but controllable canonical form (solar tracker: sv ratio 4.5e-11) passes
        if sv[n - 1] <= 10 * max(M.shape) * np.finfo(float).eps * sv[0]:
            return False
    return True


#: Largest accepted relative residual of the Riccati equation (3.9), see :func:`_check_residual`.
ARE_RESIDUAL_TOL = 1e-8


def _check_residual(A, B, Q, R, P, K, rmin: float) -> None:
    """Refuse a Riccati solution that does not solve (3.9): ``A^T P + P A - P B K + Q = 0``.

    The residual is measured relative to the size of its terms (Frobenius norms), so it is
    scale-free; :data:`ARE_RESIDUAL_TOL` is far above the ~1e-14 that well-posed problems reach
    and far below the O(1) of a failed solve.  scipy's solver returns ``P = 0`` without an error
    when R is tiny against Q (e.g. R = 1e-16, Q = 2): that would be the answer "K = 0", wrong.
    """
    terms = (A.T @ P, P @ A, P @ B @ K, Q)
    scale = sum(float(np.linalg.norm(t)) for t in terms)
    res = float(np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]))
    if not np.isfinite(res) or res > ARE_RESIDUAL_TOL * max(scale, np.finfo(float).tiny):
        qn = float(np.linalg.norm(Q))
        raise NumericalError(
            f"the Riccati equation was not solved accurately (relative residual "
            f"{res / scale if scale else float('inf'):.2g}): R is numerically singular "
            f"against Q (smallest eigenvalue of R {rmin:.3g}, |Q| {qn:.3g})")


def _state_space(obj) -> bool:
    return (not isinstance(obj, (np.ndarray, list, tuple, str, bytes, int, float))
            and hasattr(obj, "A") and hasattr(obj, "B"))


def lqr(A, B, Q=None, R=None) -> LqrResult:
    """Continuous-time LQR, (3.4)-(3.10): ``K = R^-1 B^T P`` with P from the ARE (3.9).

    ``lqr(A, B, Q, R)`` or ``lqr(sys, Q, R)`` with a python-control ``StateSpace`` (any object
    with ``A`` and ``B`` attributes) in place of ``A, B``, or ``lqr(plant, Q, R)`` with a
    transfer function or plant object: ``A, B = canonical_form(plant)`` (3.12), ``B = e_n`` (a
    transfer function has no state of its own; this is the thesis's choice, the one
    :func:`numeric.qrawcp.design` uses).  Raises :class:`InputError` for wrong
    shapes, Q not symmetric positive semi-definite, R not symmetric positive definite, (A, B) not
    stabilisable, or a Riccati equation without a stabilising solution (typically (Q, A) has an
    undetectable mode on the imaginary axis).

    Parameters
    ----------
    A : array_like or StateSpace or plant object
        The state matrix (n x n), or a system in place of ``A, B`` (then ``Q`` and ``R`` follow).
    B : array_like, optional
        The input matrix (n x m); with a system as ``A`` this is ``Q``.
    Q : array_like, optional
        The state weight (n x n, symmetric positive semi-definite).
    R : array_like or float, optional
        The input weight (m x m, symmetric positive definite).

    Returns
    -------
    LqrResult
        ``K`` (m x n), ``P`` (the ARE solution) and the closed-loop ``poles``.

    Examples
    --------
    The double-pole plant ``1/(s + 1)^2`` in the canonical form (3.12), ``Q = I``, ``R = 1``:

    >>> import numpy as np
    >>> result = lqr(*canonical_form([1, 2, 1]), np.eye(2), 1.0)
    >>> np.round(result.K, 4).tolist()
    [[0.4142, 0.4142]]
    >>> bool(np.all(result.poles.real < 0))
    True
    """
    if _state_space(A):
        if R is not None:
            raise InputError("lqr(sys, Q, R): with a state-space system give only Q and R")
        if getattr(A, "dt", 0) not in (0, None):
            raise InputError(f"lqr: the system must be continuous-time (it has dt = {A.dt})")
        A, B, Q, R = A.A, A.B, B, Q
    elif is_plant(A):
        if R is not None:
            raise InputError("lqr(plant, Q, R): with a plant object give only Q and R")
        (A, B), Q, R = canonical_form(A), B, Q
    if Q is None or R is None:
        raise InputError("lqr needs the weights Q and R: lqr(A, B, Q, R) or lqr(sys, Q, R)")
    A = _finite_matrix(A, "A")
    B = _finite_matrix(B, "B")
    Q = _finite_matrix(Q, "Q")
    R = _finite_matrix(R, "R")
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"A must be square, got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != n:
        raise InputError(f"B must have {n} rows, got shape {B.shape}")
    m = B.shape[1]
    if Q.shape != (n, n):
        raise InputError(f"Q must be {n}x{n}, got shape {Q.shape}")
    if R.shape != (m, m):
        raise InputError(f"R must be {m}x{m}, got shape {R.shape}")
    qscale = max(1.0, float(np.max(np.abs(Q))))
    if not np.allclose(Q, Q.T, rtol=0.0, atol=1e-12 * qscale):
        raise InputError("Q must be symmetric")
    if np.min(np.linalg.eigvalsh(Q)) < -1e-12 * qscale:
        raise InputError("Q must be positive semi-definite (a weight is negative)")
    rscale = max(1e-300, float(np.max(np.abs(R))))
    if not np.allclose(R, R.T, rtol=0.0, atol=1e-12 * rscale):
        raise InputError("R must be symmetric")
    rmin = float(np.min(np.linalg.eigvalsh(R)))
    if rmin <= 0.0:
        raise InputError("R must be positive" if m == 1 else "R must be positive definite")
    if rmin < np.finfo(float).tiny or rmin < np.finfo(float).eps * rscale:
        raise NumericalError(
            f"R is numerically singular (smallest eigenvalue {rmin:.3g}): its inverse in "
            "K = R^-1 B^T P cannot be formed in double precision")
    if not _stabilisable(A, B):
        raise InputError("(A, B) is not stabilisable: an unstable mode is uncontrollable")
    try:
        P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(
            f"the Riccati equation has no stabilising solution ((Q, A) not detectable?): {first}"
        ) from None
    K = np.linalg.solve(R, B.T @ P)
    _check_residual(A, B, Q, R, P, K, rmin)
    poles = np.linalg.eigvals(A - B @ K)
    if not np.all(np.isfinite(P)) or np.max(poles.real) >= 0.0:
        raise InputError(
            "the Riccati equation has no stabilising solution ((Q, A) not detectable?)"
        )
    poles = np.array(sorted(poles, key=lambda z: (z.real, z.imag)))
    return LqrResult(K=K, P=P, poles=poles)


def _positive_vector(x, name: str) -> np.ndarray:
    v = np.atleast_1d(np.array(x, dtype=float))
    if v.ndim != 1 or v.size == 0:
        raise InputError(f"{name} must be a non-empty vector")
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise InputError(f"{name} must be positive and finite")
    return v


def bryson(x_max, u_max) -> tuple[np.ndarray, np.ndarray]:
    """Bryson's rule (Section 3.1.4): ``q_ii = 1/x_i,max^2``, ``r_jj = 1/u_j,max^2``.

    Parameters
    ----------
    x_max : array_like
        The largest acceptable value of each state.
    u_max : array_like
        The largest acceptable value of each input.

    Returns
    -------
    Q, R : ndarray
        Diagonal weights.

    Examples
    --------
    >>> Q, R = bryson([2.0, 0.5], [10.0])
    >>> Q.diagonal().tolist(), R.diagonal().tolist()
    ([0.25, 4.0], [0.01])
    """
    x = _positive_vector(x_max, "x_max")
    u = _positive_vector(u_max, "u_max")
    return np.diag(1.0 / x**2), np.diag(1.0 / u**2)


def modified_bryson(x_max, u_max, alpha, beta, rho) -> tuple[np.ndarray, np.ndarray]:
    """Modified Bryson's rule (Section 3.1.4): ``q_ii = alpha_i^2/x_i,max^2``,
    ``r_jj = rho beta_j^2/u_j,max^2`` with ``sum alpha_i^2 = 1`` and ``sum beta_j^2 = 1``.

    Parameters
    ----------
    x_max : array_like
        The largest acceptable value of each state.
    u_max : array_like
        The largest acceptable value of each input.
    alpha : array_like
        The states' relative weights, ``sum alpha_i^2 = 1``.
    beta : array_like
        The inputs' relative weights, ``sum beta_j^2 = 1``.
    rho : float
        The weight of the input term against the state term.

    Returns
    -------
    Q, R : ndarray
        Diagonal weights.
    """
    x = _positive_vector(x_max, "x_max")
    u = _positive_vector(u_max, "u_max")
    al = np.atleast_1d(np.array(alpha, dtype=float))
    be = np.atleast_1d(np.array(beta, dtype=float))
    if al.shape != x.shape:
        raise InputError(f"alpha has {al.size} entries but x_max has {x.size}")
    if be.shape != u.shape:
        raise InputError(f"beta has {be.size} entries but u_max has {u.size}")
    if not (np.all(np.isfinite(al)) and np.all(np.isfinite(be))):
        raise InputError("alpha and beta must be finite")
    if abs(float(np.sum(al**2)) - 1.0) > 1e-9:
        raise InputError(f"the squares of alpha must sum to 1 (they sum to {np.sum(al**2):.6g})")
    if abs(float(np.sum(be**2)) - 1.0) > 1e-9:
        raise InputError(f"the squares of beta must sum to 1 (they sum to {np.sum(be**2):.6g})")
    try:
        rho = float(rho)
    except (TypeError, ValueError):
        raise InputError("rho must be a number") from None
    if not np.isfinite(rho) or rho <= 0:
        raise InputError("rho must be positive")
    return np.diag(al**2 / x**2), np.diag(rho * be**2 / u**2)
