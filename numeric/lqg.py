"""Kalman filter and LQG compensator, thesis Section 3.5, (3.110)-(3.128).

Plant with process noise ``w`` (entering through ``G``, the thesis's Gamma) and measurement
noise ``v`` (3.110)-(3.113)::

    x' = A x + B u + G w,   y = C x + v,   E[w w'] = W δ,  E[v v'] = V δ.

- :func:`kalman`: the filter algebraic Riccati equation (3.120)
  ``A Pe + Pe A^T - Pe C^T V^-1 C Pe + G W G^T = 0`` and the Kalman gain (3.121)
  ``L = Pe C^T V^-1``; the filter poles are ``eig(A - L C)`` (3.119).  Solved with
  :func:`scipy.linalg.solve_continuous_are` on the dual problem ``(A^T, C^T, G W G^T, V)``
  through :func:`numeric.lqr.lqr` (so the checks are shared: W symmetric positive
  semi-definite, V symmetric positive definite, (A, C) detectable, a stabilising solution).
- :func:`lqg`: the regulator (3.116)-(3.117) from :func:`numeric.lqr.lqr`, the filter above,
  and the compensator (3.124)-(3.128) / (3.133) as a python-control ``StateSpace``
  ``Ac = A - B K - L C``, ``Bc = L``, ``Cc = K``, ``Dc = 0``: ``U(s) = -H(s) Y(s)`` with
  ``H(s) = K (sI - A + B K + L C)^-1 L``.

The compensator's transfer function is computed by us, not by ``control.ss2tf``: for every
input/output pair ``num = det(sI - Ac + Bc_j Cc_i) - det(sI - Ac)`` (the rank-one determinant
identity, what ``scipy.signal.ss2tf`` does too), so that the denominator is exactly
``det(sI - Ac)`` (the characteristic polynomial the thesis matches in (3.134)) for every
channel, without slycot and without pole/zero cancellation.
The closed loop (plant + compensator, state ``[x, x_hat]``) has the poles of
``[[A, -B K], [L C, A - B K - L C]]``; by the separation principle they are the regulator
poles ``eig(A - B K)`` together with the filter poles ``eig(A - L C)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from derive.errors import InputError
from numeric.lqr import _finite_matrix, lqr

__all__ = ["KalmanResult", "LqgResult", "kalman", "lqg", "canonical_realisation",
           "compensator_tf"]


def _sorted(z) -> np.ndarray:
    z = np.asarray(z, dtype=complex).ravel()
    return np.array(sorted(z, key=lambda v: (v.real, v.imag)))


def _pairs(z) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in _sorted(z)]


@dataclass(frozen=True)
class KalmanResult:
    """Kalman gain ``L`` (n x p), filter Riccati solution ``P`` (n x n), filter poles (sorted)."""

    L: np.ndarray
    P: np.ndarray
    poles: np.ndarray

    def __iter__(self):  # ``L, P, poles = kalman(...)``
        return iter((self.L, self.P, self.poles))


_DUAL_MESSAGES = {
    "Q must be symmetric": "G W G^T must be symmetric (W symmetric)",
    "Q must be positive semi-definite": "W must be positive semi-definite (a noise intensity "
                                        "is negative)",
    "R must be symmetric": "V must be symmetric",
    "R must be positive definite": "V must be positive definite",
    "R must be positive": "V must be positive",
    "R is numerically singular": "V is numerically singular: the Kalman gain L = P C^T V^-1 "
                                 "cannot be formed in double precision",
    "the Riccati equation was not solved accurately": (
        "the filter Riccati equation (3.120) was not solved accurately: V is numerically "
        "singular against G W G^T"
    ),
    "(A, B) is not stabilisable": "(A, C) is not detectable: an unstable mode is unobservable",
    "the Riccati equation has no stabilising solution": (
        "the filter Riccati equation (3.120) has no stabilising solution "
        "((A, G W^1/2) has an undisturbed mode on the imaginary axis?)"
    ),
}


def _translate(exc: InputError) -> InputError:
    msg = str(exc)
    for key, new in _DUAL_MESSAGES.items():
        if msg.startswith(key):
            return type(exc)(new)
    return InputError(f"Kalman filter: {msg}")


def _square_matrix(x, name: str, size: int) -> np.ndarray:
    m = _finite_matrix(x, name)
    if m.shape != (size, size):
        raise InputError(f"{name} must be {size}x{size}, got shape {m.shape}")
    return m


def kalman(A, C, W, V, G=None, *, B=None) -> KalmanResult:
    """Steady-state Kalman filter (3.118)-(3.121) for ``x' = A x + B u + G w``, ``y = C x + v``.

    ``G`` is the process-noise input matrix (n x q); when omitted it is ``B`` if ``B`` is given
    (noise entering with the input), else the identity (noise on every state).  ``W`` (q x q)
    must be symmetric positive semi-definite and ``V`` (p x p) symmetric positive definite;
    scalars are accepted for 1 x 1 matrices.  Raises :class:`InputError` otherwise, and when
    (A, C) is not detectable or the Riccati equation has no stabilising solution.

    Parameters
    ----------
    A : array_like
        The state matrix (n x n).
    C : array_like
        The output matrix (p x n).
    W : array_like or float
        The process-noise intensity (q x q, symmetric positive semi-definite).
    V : array_like or float
        The measurement-noise intensity (p x p, symmetric positive definite).
    G : array_like, optional
        The process-noise input matrix (n x q).
    B : array_like, optional
        The control input matrix: the default ``G``.

    Returns
    -------
    KalmanResult
        The gain ``L`` (n x p), the filter Riccati solution and the filter poles.

    Examples
    --------
    >>> import numpy as np
    >>> A, B = np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([[0.0], [1.0]])
    >>> np.round(kalman(A, np.array([[1.0, 0.0]]), 1.0, 0.1, B=B).L.ravel(), 4).tolist()
    [0.9382, 0.4401]
    """
    A = _finite_matrix(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"A must be square, got shape {A.shape}")
    C = _finite_matrix(C, "C")
    if C.shape[1] != n:
        if C.ndim == 2 and C.shape[0] == n and C.shape[1] == 1 and n > 1:
            raise InputError(f"C must have {n} columns (a row per output), got shape {C.shape}")
        raise InputError(f"C must have {n} columns, got shape {C.shape}")
    p = C.shape[0]
    if G is None:
        G = np.eye(n) if B is None else _finite_matrix(B, "B")
    G = _finite_matrix(G, "G")
    if G.shape[0] != n:
        raise InputError(f"G (the noise input matrix) must have {n} rows, got shape {G.shape}")
    W = _square_matrix(W, "W", G.shape[1])
    V = _square_matrix(V, "V", p)
    wscale = max(1.0, float(np.max(np.abs(W))))
    if not np.allclose(W, W.T, rtol=0.0, atol=1e-12 * wscale):
        raise InputError("W must be symmetric")
    if np.min(np.linalg.eigvalsh(W)) < -1e-12 * wscale:
        raise InputError("W must be positive semi-definite (a noise intensity is negative)")
    GWG = G @ W @ G.T
    GWG = 0.5 * (GWG + GWG.T)
    try:
        Kd, P, poles = lqr(A.T, C.T, GWG, V)
    except InputError as exc:
        raise _translate(exc) from None
    return KalmanResult(L=Kd.T.copy(), P=P, poles=_sorted(poles))


@dataclass(frozen=True)
class LqgResult:
    """One LQG design (3.114)-(3.128).

    ``K`` (m x n) regulator gain, ``L`` (n x p) Kalman gain, ``P_reg``/``P_filt`` the two
    Riccati solutions, ``compensator`` the ``control.StateSpace`` of ``H(s)`` (``u = -H y``).
    ``num``/``den``: ``H(s)`` highest power first; ``den = det(sI - A + BK + LC)`` and, for a
    SISO plant, ``num`` is one coefficient list (length n), else ``num[i][j]`` from output j to
    input i over the common ``den``.  ``compensator_dc_gain`` is ``H(0)`` (a float for SISO,
    ``inf`` when the compensator has a pole at 0).  Poles are sorted (real, imag).
    """

    K: np.ndarray
    L: np.ndarray
    P_reg: np.ndarray
    P_filt: np.ndarray
    regulator_poles: np.ndarray
    filter_poles: np.ndarray
    compensator: control.StateSpace
    num: list
    den: list
    compensator_poles: np.ndarray
    compensator_dc_gain: object
    closed_loop_poles: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.max(self.closed_loop_poles.real) < 0.0)

    def to_json(self) -> dict:
        """A JSON-ready dict (poles as ``[re, im]`` pairs); the ``pidkit lqg`` output."""
        dc = self.compensator_dc_gain
        if isinstance(dc, np.ndarray):
            dc = [[_num(v) for v in row] for row in dc]
        else:
            dc = _num(dc)
        return {
            "K": self.K.tolist(),
            "L": self.L.tolist(),
            "P_reg": self.P_reg.tolist(),
            "P_filt": self.P_filt.tolist(),
            "num": _listify(self.num),
            "den": [float(c) for c in self.den],
            "compensator_poles": _pairs(self.compensator_poles),
            "compensator_dc_gain": dc,
            "regulator_poles": _pairs(self.regulator_poles),
            "filter_poles": _pairs(self.filter_poles),
            "closed_loop_poles": _pairs(self.closed_loop_poles),
            "stable": self.stable,
        }


def _num(v) -> float | str:
    v = float(v)
    if np.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _listify(x):
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_listify(v) for v in x]
    return float(x)


def compensator_tf(Ac, Bc, Cc) -> tuple[list, list]:
    """``Cc (sI - Ac)^-1 Bc`` as (num, den), highest power first, den = det(sI - Ac) monic.

    SISO: ``num`` one list of length n; otherwise ``num[i][j]`` (Cc row i, Bc column j).

    Parameters
    ----------
    Ac, Bc, Cc : array_like
        The compensator's state-space matrices.

    Returns
    -------
    num, den : list

    Examples
    --------
    >>> import numpy as np
    >>> compensator_tf(np.array([[-1.]]), np.array([[2.]]), np.array([[3.]]))
    ([6.0], [1.0, 1.0])
    """
    den = np.real(np.poly(Ac))
    nums = []
    for i in range(Cc.shape[0]):
        row = []
        for j in range(Bc.shape[1]):
            full = np.real(np.poly(Ac - Bc[:, [j]] @ Cc[[i], :])) - den
            row.append(full[1:].tolist())  # the s^n coefficients cancel exactly (both monic)
        nums.append(row)
    num = nums[0][0] if Cc.shape[0] == 1 and Bc.shape[1] == 1 else nums
    return num, den.tolist()


def _plant_matrices(plant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of a plant given as one object: a continuous-time ``StateSpace`` (any
    object with ``A``, ``B``, ``C``; ``D`` must be zero, the measurement ``y = C x + v``), or
    anything :func:`numeric.plant_input.as_num_den` takes (its :func:`canonical_realisation`)."""
    from numeric.lqr import _state_space

    if _state_space(plant) and hasattr(plant, "C"):
        if getattr(plant, "dt", 0) not in (0, None):
            raise InputError(f"lqg: the system must be continuous-time (it has dt = {plant.dt})")
        D = np.asarray(getattr(plant, "D", 0.0), dtype=float)
        if np.any(D != 0):
            raise InputError("lqg: the plant must be strictly proper (D = 0: y = C x + v)")
        return plant.A, plant.B, plant.C
    return canonical_realisation(plant)


def lqg(A, B=None, C=None, Q=None, R=None, W=None, V=None, G=None) -> LqgResult:
    """LQG design (3.114)-(3.128): LQR gain ``K`` with weights (Q, R) and Kalman gain ``L``
    with noise intensities (W, V); ``G`` (default ``B``: process noise enters with the input).

    ``lqg(A, B, C, Q, R, W, V)`` or ``lqg(plant, Q, R, W, V)`` with one plant object in place
    of ``A, B, C``: a python-control ``StateSpace`` (its ``A, B, C``; ``D = 0``), or a
    ``TransferFunction`` or plant object with ``as_floats()`` (a plant file), realised by
    :func:`canonical_realisation` (all-pole plants; Q then weights the states of the canonical
    form (3.12), as in :func:`numeric.qrawcp.design`).  A ``(num, den)`` pair: pass
    ``*canonical_realisation(num, den)``.

    Raises :class:`InputError` for wrong shapes, Q not PSD, R or V not positive definite,
    W not PSD, (A, B) not stabilisable, (A, C) not detectable, or no stabilising Riccati
    solution.

    Parameters
    ----------
    A : array_like or plant object
        The state matrix (n x n), or a plant object in place of ``A, B, C``.
    B : array_like, optional
        The input matrix (n x m).
    C : array_like, optional
        The output matrix (p x n).
    Q : array_like, optional
        The state weight of the regulator (n x n, PSD).
    R : array_like or float, optional
        The input weight of the regulator (m x m, positive definite).
    W : array_like or float, optional
        The process-noise intensity (PSD).
    V : array_like or float, optional
        The measurement-noise intensity (positive definite).
    G : array_like, optional
        The process-noise input matrix (default ``B``).

    Returns
    -------
    LqgResult

    Examples
    --------
    The plant ``3/(s^3 + 2 s^2 + 5 s + 1)`` of ``pidkit lqg``: the closed-loop poles are the
    regulator's and the filter's together (the separation principle):

    >>> import numpy as np
    >>> r = lqg(*canonical_realisation([3], [1, 2, 5, 1]), np.diag([1, 2, 3]), 0.5, 2.0, 0.1)
    >>> poles = np.sort_complex(np.concatenate([r.regulator_poles, r.filter_poles]))
    >>> bool(np.allclose(np.sort_complex(r.closed_loop_poles), poles))
    True
    >>> round(float(r.compensator_dc_gain), 4)
    0.0582
    """
    from numeric.lqr import _state_space
    from numeric.plant_input import is_plant

    if is_plant(A) or _state_space(A):
        if V is not None or G is not None:
            raise InputError("lqg(plant, Q, R, W, V): with a plant object give Q, R, W, V "
                             "and optionally G")
        (A, B, C), Q, R, W, V, G = _plant_matrices(A), B, C, Q, R, W
    if any(x is None for x in (B, C, Q, R, W, V)):
        raise InputError("lqg needs A, B, C, Q, R, W, V (or a plant object and Q, R, W, V)")
    A = _finite_matrix(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"A must be square, got shape {A.shape}")
    B = _finite_matrix(B, "B")
    if B.shape[0] != n:
        raise InputError(f"B must have {n} rows, got shape {B.shape}")
    reg = lqr(A, B, Q, R)
    filt = kalman(A, C, W, V, G=B if G is None else G)
    K, L = reg.K, filt.L
    C = _finite_matrix(C, "C")
    Ac = A - B @ K - L @ C
    comp = control.ss(Ac, L, K, np.zeros((K.shape[0], L.shape[1])))
    num, den = compensator_tf(Ac, L, K)
    if num and isinstance(num[0], list):
        try:
            dc = -K @ np.linalg.solve(Ac, L)
        except np.linalg.LinAlgError:
            dc = np.full((K.shape[0], L.shape[1]), np.inf)
    else:
        dc = num[-1] / den[-1] if den[-1] != 0.0 else (np.inf if num[-1] >= 0 else -np.inf)
    big = np.block([[A, -B @ K], [L @ C, Ac]])
    return LqgResult(
        K=K, L=L, P_reg=reg.P, P_filt=filt.P,
        regulator_poles=_sorted(reg.poles), filter_poles=filt.poles,
        compensator=comp, num=num, den=den,
        compensator_poles=_sorted(np.linalg.eigvals(Ac)),
        compensator_dc_gain=dc,
        closed_loop_poles=_sorted(np.linalg.eigvals(big)),
    )


def canonical_realisation(num, den=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical realisation of ``b0/den`` (3.12): ``A`` companion (last row
    ``-a0 .. -a_{n-1}`` of the monic den), ``B = e_n``, ``C = [b0/d_n, 0, ..., 0]``.

    The plant is anything :func:`numeric.plant_input.as_num_den` takes (``den=None``: one
    plant object).  ``num`` must be a nonzero constant (an all-pole plant): a numerator with
    zeros needs ``C = [b0, b1, ...]`` and is not supported here (InputError says so).

    Parameters
    ----------
    num : array_like or plant object
        The constant numerator ``b0``, or one plant object (``den`` left out).
    den : array_like, optional
        The denominator's coefficients, highest power first.

    Returns
    -------
    A, B, C : ndarray
    """
    from numeric.lqr import canonical_form
    from numeric.plant_input import as_num_den

    nm, dn = as_num_den(num, den)
    if nm.size > 1:
        raise InputError(
            "only all-pole plants b0/den are supported (the realisation's output row is "
            f"[b0, 0, ..., 0]); the numerator has degree {nm.size - 1}"
        )
    A, B = canonical_form(dn)
    C = np.zeros((1, A.shape[0]))
    C[0, 0] = nm[0] / dn[0]
    return A, B, C
