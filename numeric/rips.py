"""Rotary inverted pendulum (RIPS): numbers from the symbolic model :mod:`derive.models.rips`
(thesis Section 3.6.3, (3.145)-(3.146), Appendix B), and a batched closed-loop simulator.

Every model number is produced by code generated from the SymPy model
(:func:`derive.codegen.generate`; the generated functions are :mod:`numeric.models.rips`): the
linear model (3.146), the transfer-function coefficients (3.145), the nonlinear right-hand side
(B.1)-(B.3) (Euler-Lagrange, upright ``alpha = 0``, the sign convention of (3.146)) and the
energy.

- :func:`table_b_1`: Table B.1 (``J_r = M_r L_r^2/12``, ``J_p = M_p L_p^2/12``, ``g = 9.81``,
  ``D_r = D_p = 0``), names ``Rm, kt, km, Mr, Lr, Mp, Lp, Jr, Jp, Dr, Dp, g``.
- :func:`resolve`: Table B.1 with overrides (``Jr``/``Jp`` follow ``Mr, Lr``/``Mp, Lp`` unless
  given); :class:`InputError` for unknown names, non-finite values, non-positive masses,
  lengths, inertias, resistance, motor constants or g, negative damping.
- :func:`linear_model` ``(params=None, reading="corrected") -> (A, B, C, D)``;
  :func:`tf_coefficients`, :func:`transfer_functions`, :func:`open_loop_poles`.
- :func:`nonlinear_rhs` ``(X, V, params=None)``: ``X[..., 4]`` -> ``dX/dt`` (vectorised).
- :func:`energy` ``(X, params=None)``: ``T + V`` (potential 0 at the pivot height).
- Controllers as continuous LTI systems from ``[r, theta_m, alpha_m]`` to the voltage:
  :func:`pid_pair` (the two PIDs of the SIMO loop (3.33)), :func:`state_feedback` (LQR with
  filtered-derivative velocities, the thesis's "derivative function"), :func:`observer`
  (the LQG compensator (3.124), reference into the regulator).  :func:`simulate` runs a
  batch of them on the nonlinear model: fixed-step RK4 (our own: the batch is stepped
  together, and the controller is a sampled ZOH system, which scipy's adaptive solvers do not
  give), voltage saturation, seeded measurement noise.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from derive.errors import InputError
from derive.models import rips as drips
from numeric.discretise import discretise, rk4_step
from numeric.models import rips as mrips

__all__ = [
    "PARAM_NAMES",
    "table_b_1",
    "resolve",
    "linear_model",
    "tf_coefficients",
    "transfer_functions",
    "open_loop_poles",
    "nonlinear_rhs",
    "energy",
    "Controller",
    "pid_pair",
    "state_feedback",
    "observer",
    "simulate",
]

PARAM_NAMES = mrips.PARAM_NAMES
_POSITIVE = ("Rm", "kt", "km", "Mr", "Lr", "Mp", "Lp", "Jr", "Jp", "g")
_WHAT = {"Rm": "resistance", "Mr": "mass", "Mp": "mass", "Lr": "length", "Lp": "length",
         "Jr": "inertia", "Jp": "inertia", "kt": "motor constant", "km": "motor constant",
         "g": "gravity"}


def table_b_1() -> dict[str, float]:
    """Table B.1 defaults (floats; exact values in :func:`derive.models.rips.table_b_1`).

    Returns
    -------
    dict
        ``{name: value}`` for the names of :data:`PARAM_NAMES`.

    Examples
    --------
    The inertias are the rods' ``M L^2/12``:

    >>> p = table_b_1()
    >>> abs(p["Jp"] - p["Mp"] * p["Lp"] ** 2 / 12) < 1e-18
    True
    """
    return {k: float(v) for k, v in drips.table_b_1().items()}


def resolve(params: dict | None = None) -> dict[str, float]:
    """Table B.1 with ``params`` overriding; ``Jr = Mr Lr^2/12``, ``Jp = Mp Lp^2/12`` follow the
    (overridden) masses and lengths unless ``Jr``/``Jp`` are given themselves.

    Parameters
    ----------
    params : dict or None, optional
        ``{name: value}`` overrides (names of :data:`PARAM_NAMES`); bad names or values are an
        :class:`~derive.errors.InputError`.

    Returns
    -------
    dict
        Every parameter of :data:`PARAM_NAMES`.

    Examples
    --------
    A heavier pendulum: its inertia follows the mass, the arm's does not change:

    >>> p = resolve({"Mp": 0.2})
    >>> round(p["Jp"], 8), p["Jr"] == resolve()["Jr"]
    (0.00027735, True)
    """
    params = dict(params or {})
    unknown = sorted(set(params) - set(PARAM_NAMES))
    if unknown:
        raise InputError(f"unknown RIPS parameter {unknown[0]!r} (known: "
                         f"{', '.join(PARAM_NAMES)})")
    base = table_b_1()
    out = {}
    for k, v in params.items():
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"RIPS parameter {k} must be a number, got {v!r}") from None
        if not math.isfinite(f):
            raise InputError(f"RIPS parameter {k} must be finite, got {v!r}")
        if k in _POSITIVE and f <= 0:
            raise InputError(f"RIPS parameter {k}: the {_WHAT[k]} must be positive, got {v}")
        if k in ("Dr", "Dp") and f < 0:
            raise InputError(f"RIPS parameter {k}: the damping must be >= 0, got {v}")
        out[k] = f
    full = base | out
    if "Jr" not in out:
        full["Jr"] = full["Mr"] * full["Lr"] ** 2 / 12.0
    if "Jp" not in out:
        full["Jp"] = full["Mp"] * full["Lp"] ** 2 / 12.0
    return full


def _pvals(p: dict) -> list:
    return [np.asarray(p[n], dtype=float) for n in PARAM_NAMES]


def _reading(reading: str) -> str:
    if reading not in drips.READINGS:
        raise InputError(f"reading must be 'corrected' or 'printed', got {reading!r}")
    return reading


# ------------------------------------------------------------------------------ the models
def linear_model(params: dict | None = None, reading: str = "corrected"):
    """(3.146) at ``params``: ``A`` (4x4), ``B`` (4x1), ``C`` (2x4: theta, alpha), ``D``
    (2x1 zeros); states theta, alpha, theta', alpha'; input the motor voltage.

    Parameters
    ----------
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    reading : {"corrected", "printed"}, optional
        The reading of (3.146) (``ERRATA.md``).

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
    C : ndarray, shape (2, 4)
    D : ndarray, shape (2, 1)

    Examples
    --------
    >>> A, B, C, D = linear_model()
    >>> A[:2].tolist(), C.tolist()
    ([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    """
    p = resolve(params)
    out = mrips.state_space_fn(_reading(reading))(*_pvals(p))
    A, B = np.array(out["A"], dtype=float), np.array(out["B"], dtype=float)
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    return A, B, C, np.zeros((2, 1))


def tf_coefficients(params: dict | None = None, reading: str = "corrected") -> dict:
    """(3.145): ``b1, b_s, b2`` (theta numerator), ``a1, a2, a3`` (alpha numerator),
    ``d1..d4`` (common monic denominator ``s^4 + d1 s^3 + d2 s^2 + d3 s + d4``).

    Parameters
    ----------
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    reading : {"corrected", "printed"}, optional
        The reading of (3.145).

    Returns
    -------
    dict
        ``{"b1", "b_s", "b2", "a1", "a2", "a3", "d1", "d2", "d3", "d4"}`` (floats).
    """
    p = resolve(params)
    out = mrips.tf_coefficients_fn(_reading(reading))(*_pvals(p))
    return {k: float(v) for k, v in out.items()}


def transfer_functions(params: dict | None = None, reading: str = "corrected") -> dict:
    """``{"theta": (num, den), "alpha": (num, den)}``, highest power first, common den.

    Parameters
    ----------
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    reading : {"corrected", "printed"}, optional
        The reading of (3.145).

    Returns
    -------
    dict
        ``{"theta": (num, den), "alpha": (num, den)}`` (lists of floats).
    """
    c = tf_coefficients(params, reading)
    den = [1.0, c["d1"], c["d2"], c["d3"], c["d4"]]
    return {"theta": ([c["b1"], c["b_s"], c["b2"]], den),
            "alpha": ([c["a1"], c["a2"], c["a3"]], den)}


def open_loop_poles(params: dict | None = None, reading: str = "corrected") -> np.ndarray:
    """The eigenvalues of the linear model's ``A`` (3.146), sorted by real part.

    Parameters
    ----------
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    reading : {"corrected", "printed"}, optional
        The reading of (3.146).

    Returns
    -------
    ndarray, shape (4,)

    Examples
    --------
    The upright pendulum has one unstable pole, the arm a pole at 0:

    >>> import numpy as np
    >>> (np.round(open_loop_poles().real, 3) + 0.0).tolist()
    [-16.809, -0.907, 0.0, 15.627]
    """
    A = linear_model(params, reading)[0]
    z = np.linalg.eigvals(A)
    return np.array(sorted(z, key=lambda v: (v.real, v.imag)))


def nonlinear_rhs(X, V, params: dict | None = None, tilt_inertia: bool = False) -> np.ndarray:
    """``dX/dt`` of the nonlinear model for ``X[..., 4] = (theta, alpha, theta', alpha')`` and
    voltage ``V`` (broadcast against ``X[..., 0]``); vectorised.

    Parameters
    ----------
    X : array_like, shape (..., 4)
        States ``(theta, alpha, theta', alpha')``.
    V : float or array_like
        The motor voltage.
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1);
        :func:`derive.models.rips.state_equations`).

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    Near upright the linear model (3.146) is the Jacobian of this right-hand side:

    >>> import numpy as np
    >>> X = np.array([0.0, 1e-6, 0.0, 0.0])
    >>> A = linear_model()[0]
    >>> bool(np.allclose(nonlinear_rhs(X, 0.0), A @ X, rtol=1e-5, atol=0.0))
    True
    """
    p = resolve(params)
    return _rhs(np.asarray(X, dtype=float), np.asarray(V, dtype=float), _pvals(p), tilt_inertia)


def _rhs(X, V, pv, tilt_inertia=False):
    th, al, thd, ald = (X[..., k] for k in range(4))
    out = mrips.accelerations_fn(tilt_inertia)(th, al, thd, ald, V, *pv)
    shape = np.broadcast(th, V).shape
    return np.stack([np.broadcast_to(thd, shape), np.broadcast_to(ald, shape),
                     np.broadcast_to(out["thdd"], shape), np.broadcast_to(out["aldd"], shape)],
                    axis=-1)


def energy(X, params: dict | None = None, tilt_inertia: bool = False) -> np.ndarray:
    """Total energy ``T + V`` for ``X[..., 4]`` (``V = M_p g (L_p/2) cos(alpha)``).

    Parameters
    ----------
    X : array_like, shape (..., 4)
        States ``(theta, alpha, theta', alpha')``.
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    tilt_inertia : bool, optional
        As :func:`nonlinear_rhs`.

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    At rest, upright and hanging: ``+-M_p g L_p/2``:

    >>> import numpy as np
    >>> np.round(energy([[0.0, 0.0, 0.0, 0.0], [0.0, np.pi, 0.0, 0.0]]), 8).tolist()
    [0.01518588, -0.01518588]
    """
    p = resolve(params)
    X = np.asarray(X, dtype=float)
    out = mrips.energy_fn(tilt_inertia)(*(X[..., k] for k in range(4)), *_pvals(p))
    return np.broadcast_to(np.asarray(out["E"], float), X.shape[:-1]).copy()


# ----------------------------------------------------------------------------- controllers
class Controller:
    """A continuous LTI controller ``z' = Ak z + Bk y``, ``V = Ck z + Dk y`` with
    ``y = [r, theta_m, alpha_m]`` (arm reference, measured angles); ``label`` for figures.

    Parameters
    ----------
    Ak : array_like, shape (n, n)
    Bk : array_like, shape (n, 3)
    Ck : array_like, shape (1, n)
    Dk : array_like, shape (1, 3)
        The controller's matrices (finite).
    label : str, optional
        Its name in figures.
    """

    def __init__(self, Ak, Bk, Ck, Dk, label: str = ""):
        self.Ak = np.atleast_2d(np.asarray(Ak, float))
        self.Bk = np.atleast_2d(np.asarray(Bk, float))
        self.Ck = np.atleast_2d(np.asarray(Ck, float))
        self.Dk = np.atleast_2d(np.asarray(Dk, float))
        n = self.Ak.shape[0]
        if (self.Ak.shape != (n, n) or self.Bk.shape != (n, 3) or self.Ck.shape != (1, n)
                or self.Dk.shape != (1, 3)):
            raise InputError("controller matrices have inconsistent shapes")
        for M in (self.Ak, self.Bk, self.Ck, self.Dk):
            if not np.all(np.isfinite(M)):
                raise InputError("controller matrices must be finite")
        self.label = label


def _derivative_filter(N: float):
    if not (math.isfinite(N) and N > 0):
        raise InputError(f"derivative filter N must be positive, got {N}")
    return float(N)


def pid_pair(gains, N: float = 100.0, label: str = "PID pair") -> Controller:
    """The SIMO loop (3.33): ``V = C1 (r - theta_m) + C2 (0 - alpha_m)``,
    ``C_k = kp_k + ki_k/s + kd_k s`` with the derivative on the measurement, filtered
    ``N s/(s + N)``.  ``gains = (kp1, ki1, kd1, kp2, ki2, kd2)``.  States: the two
    integrals, the two filter states.

    Parameters
    ----------
    gains : sequence of 6 floats
        ``(kp1, ki1, kd1, kp2, ki2, kd2)``: the arm loop ``C1``, the pendulum loop ``C2``.
    N : float, optional
        The derivative filter (positive).
    label : str, optional
        The controller's name in figures.

    Returns
    -------
    Controller

    Examples
    --------
    Proportional gains only: ``V = kp1 (r - theta_m) - kp2 alpha_m``:

    >>> pid_pair((2.0, 0.0, 0.0, 3.0, 0.0, 0.0)).Dk.tolist()
    [[2.0, -2.0, -3.0]]
    """
    kp1, ki1, kd1, kp2, ki2, kd2 = (float(g) for g in gains)
    N = _derivative_filter(N)
    Ak = np.diag([0.0, 0.0, -N, -N])
    Bk = np.array([[1.0, -1.0, 0.0], [0.0, 0.0, -1.0], [0.0, N, 0.0], [0.0, 0.0, N]])
    Ck = np.array([[ki1, ki2, kd1 * N, kd2 * N]])
    Dk = np.array([[kp1, -kp1 - kd1 * N, -kp2 - kd2 * N]])
    return Controller(Ak, Bk, Ck, Dk, label)


def state_feedback(K, N: float = 100.0, label: str = "LQR") -> Controller:
    """``V = -K [theta_m - r, alpha_m, D theta_m, D alpha_m]`` with ``D = N s/(s + N)`` (the
    velocities from a filtered derivative of the measured angles).

    Parameters
    ----------
    K : array_like, 4 entries
        The state-feedback gain (e.g. LQR).
    N : float, optional
        The derivative filter (positive).
    label : str, optional
        The controller's name in figures.

    Returns
    -------
    Controller

    Examples
    --------
    >>> c = state_feedback([1.0, 2.0, 3.0, 4.0], N=10.0)
    >>> c.Dk.tolist(), c.Ck.tolist()
    ([[1.0, -31.0, -42.0]], [[30.0, 40.0]])
    """
    k1, k2, k3, k4 = (float(v) for v in np.ravel(K))
    N = _derivative_filter(N)
    Ak = np.diag([-N, -N])
    Bk = np.array([[0.0, N, 0.0], [0.0, 0.0, N]])
    Ck = np.array([[k3 * N, k4 * N]])
    Dk = np.array([[k1, -k1 - k3 * N, -k2 - k4 * N]])
    return Controller(Ak, Bk, Ck, Dk, label)


def observer(A, B, C, K, L, label: str = "LQG") -> Controller:
    """The LQG compensator (3.118)-(3.124) tracking the arm reference: the Kalman filter on the
    measured angles ``y = [theta_m, alpha_m]``, ``xh' = A xh + B V + L (y - C xh)``, and the
    regulator about the set point, ``V = -K (xh - [r, 0, 0, 0])``; for ``r = 0`` it is
    ``U = -H(s) Y`` with ``H(s) = K (sI - A + BK + LC)^-1 L`` (3.128).  (The reference enters
    the regulator, not the filter, so a set-point step does not disturb the estimate.)

    Parameters
    ----------
    A, B, C : array_like
        The plant's linear model (4x4, 4x1, 2x4; :func:`linear_model`).
    K : array_like, shape (1, 4)
        The regulator gain.
    L : array_like, shape (4, 2)
        The Kalman filter gain.
    label : str, optional
        The controller's name in figures.

    Returns
    -------
    Controller
    """
    A, B, C = (np.asarray(M, float) for M in (A, B, C))
    K = np.atleast_2d(np.asarray(K, float))
    L = np.asarray(L, float).reshape(A.shape[0], C.shape[0])
    n = A.shape[0]
    e1 = np.zeros((n, 1))
    e1[0, 0] = 1.0
    Kr = K @ e1  # 1 x 1
    Bk = np.hstack([B @ Kr, L])
    Dk = np.hstack([Kr, np.zeros((1, L.shape[1]))])
    return Controller(A - B @ K - L @ C, Bk, -K, Dk, label)


def _zoh(Ak, Bk, dt):
    """Exact ZOH discretisation of the controller (:func:`numeric.discretise.discretise`) with
    scipy's exponential, the one the recorded results were computed with."""
    import scipy.linalg

    return discretise(Ak, Bk, dt, expm=scipy.linalg.expm)


def simulate(controllers, t, x0, reference=0.0, params: dict | None = None, *,
             u_limit: float | None = None, noise_std=(0.0, 0.0), seed: int = 0,
             tilt_inertia: bool = False) -> dict:
    """Run each controller on the nonlinear RIPS from ``x0`` over the uniform grid ``t``.

    The controller is sampled at the grid step (its input discretised by ZOH, exact), its
    output held over the step (saturated at ``+-u_limit``); the plant is integrated by one
    classical RK4 step per sample.  Measurement noise: Gaussian, std ``noise_std`` on
    (theta, alpha), one seeded sequence (``numpy.random.default_rng(seed)``) shared by the
    batch.  ``reference``: scalar, array over ``t`` or callable of ``t`` (the arm set-point).
    Returns ``{"t", "x": [B, nt, 4], "u": [B, nt], "r": [nt], "labels"}``.

    Parameters
    ----------
    controllers : iterable of Controller
        The batch.
    t : array_like
        The uniform time grid.
    x0 : array_like, 4 entries
        The initial state ``(theta, alpha, theta', alpha')``.
    reference : float, array_like or callable, optional
        The arm set-point.
    params : dict or None, optional
        Overrides of Table B.1 (:func:`resolve`).
    u_limit : float or None, optional
        The voltage limit (``None``: none).
    noise_std : (float, float), optional
        The measurement noise's standard deviation on (theta, alpha).
    seed : int, optional
        The noise's seed.
    tilt_inertia : bool, optional
        As :func:`nonlinear_rhs`.

    Returns
    -------
    dict

    Examples
    --------
    An LQR design on the linear model catches the nonlinear pendulum from 0.05 rad, with the
    voltage saturated at 5 V:

    >>> import control, numpy as np
    >>> A, B, _, _ = linear_model()
    >>> K = control.lqr(A, B, np.diag([1.0, 1.0, 0.0, 0.0]), 1.0)[0]
    >>> out = simulate([state_feedback(K)], np.linspace(0.0, 5.0, 501), [0.0, 0.05, 0.0, 0.0],
    ...                u_limit=5.0)
    >>> float(np.abs(out["u"]).max()), bool(np.abs(out["x"][0, -1]).max() < 1e-4)
    (5.0, True)
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        raise InputError("t must be a finite 1-D grid with at least two points")
    dt = float(t[1] - t[0])
    if dt <= 0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12):
        raise InputError("t must be a uniform increasing grid")
    ctrls = list(controllers)
    nb = len(ctrls)
    pv = _pvals(resolve(params))
    r = reference(t) if callable(reference) else np.broadcast_to(
        np.asarray(reference, float), t.shape)
    r = np.asarray(r, float)
    nz = max(c.Ak.shape[0] for c in ctrls)
    Ad = np.zeros((nb, nz, nz))
    Bd = np.zeros((nb, nz, 3))
    Ck = np.zeros((nb, nz))
    Dk = np.zeros((nb, 3))
    for b, c in enumerate(ctrls):
        n = c.Ak.shape[0]
        Ad[b, :n, :n], Bd[b, :n, :] = _zoh(c.Ak, c.Bk, dt)
        Ck[b, :n] = c.Ck[0]
        Dk[b] = c.Dk[0]
    fixed = mrips.accelerations_fixed_fn(tuple(float(v) for v in pv), bool(tilt_inertia))

    def rhs(xx, uu):
        acc = fixed(xx[:, 1], xx[:, 2], xx[:, 3], uu)
        out = np.empty_like(xx)
        out[:, 0], out[:, 1] = xx[:, 2], xx[:, 3]
        out[:, 2], out[:, 3] = acc["thdd"], acc["aldd"]
        return out

    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((t.size, 2)) * np.asarray(noise_std, float)
    x = np.broadcast_to(np.asarray(x0, float), (nb, 4)).copy()
    z = np.zeros((nb, nz))
    X = np.zeros((nb, t.size, 4))
    U = np.zeros((nb, t.size))
    lim = None if u_limit is None else float(u_limit)
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(t.size):
            y = np.column_stack([np.full(nb, r[k]), x[:, 0] + noise[k, 0],
                                 x[:, 1] + noise[k, 1]])
            u = np.einsum("bn,bn->b", Ck, z) + np.einsum("bm,bm->b", Dk, y)
            if lim is not None:
                u = np.clip(u, -lim, lim)
            X[:, k], U[:, k] = x, u
            if k == t.size - 1:
                break
            z = np.einsum("bij,bj->bi", Ad, z) + np.einsum("bij,bj->bi", Bd, y)
            x = rk4_step(rhs, x, dt, (u, u, u))  # u held over the step
    return {"t": t, "x": X, "u": U, "r": r, "labels": [c.label for c in ctrls]}


# ------------------------------------------------------------------- SIMO QRAWCP (3.33)
@functools.cache
def _simo_fn():
    from derive import codegen

    Z = drips.simo_symbols()
    m = drips.simo_matching()
    exprs = {f"M_{i}_{j}": m.M[i, j] for i in range(5) for j in range(6)}
    exprs.update({f"rhs_{i}": m.rhs[i, 0] for i in range(5)})
    return codegen.generate("rips_simo_matching", exprs, [*Z.coeffs, *Z.p],
                            doc="RIPS SIMO QRAWCP: the 5 x 6 matching system of (3.33)/(3.39) "
                                "for the common-denominator plant (3.145).")


GAIN_NAMES = ("kp1", "ki1", "kd1", "kp2", "ki2", "kd2")


def simo_qrawcp(poles, lam: float, params: dict | None = None, fixed: dict | None = None) -> dict:
    """SIMO QRAWCP on the RIPS: the two PIDs (theta: ``C1``, alpha: ``C2``) whose loop
    (3.33) has the four ``poles`` (LQR or LQG-compensator poles) and the compensating pole
    ``lam`` (3.39), (3.41)-(3.46).  Five equations, six gains: with ``fixed = {gain: value}``
    (one gain) the 5 x 5 rest is solved, otherwise the minimum-norm solution is returned with
    the null space.  Returns ``{"gains": {...}, "target", "achieved", "null_space", "method",
    "closed_loop_poles"}`` (achieved: (3.33) recomputed independently of the matrix)."""
    poles = np.asarray(poles, dtype=complex).ravel()
    if poles.size != 4 or not np.all(np.isfinite(poles)):
        raise InputError("simo_qrawcp needs four finite target poles")
    lam = float(lam)
    if not math.isfinite(lam):
        raise InputError("the compensating pole must be finite")
    target = np.real(np.poly(np.concatenate([poles, [lam]])))
    c = tf_coefficients(params)
    keys = ("b1", "b_s", "b2", "a1", "a2", "a3", "d1", "d2", "d3", "d4")
    out = _simo_fn()(*[c[k] for k in keys], *target[::-1][:5])
    M = np.array([[float(out[f"M_{i}_{j}"]) for j in range(6)] for i in range(5)])
    rhs = np.array([float(out[f"rhs_{i}"]) for i in range(5)])
    import scipy.linalg

    ns = scipy.linalg.null_space(M)
    if fixed:
        if len(fixed) != 1 or next(iter(fixed)) not in GAIN_NAMES:
            raise InputError(f"fixed must name one gain of {', '.join(GAIN_NAMES)}")
        name, value = next(iter(fixed.items()))
        j = GAIN_NAMES.index(name)
        rest = [k for k in range(6) if k != j]
        try:
            g5 = np.linalg.solve(M[:, rest], rhs - M[:, j] * float(value))
        except np.linalg.LinAlgError:
            raise InputError(f"with {name} fixed the remaining 5x5 system is singular") from None
        g = np.empty(6)
        g[rest], g[j] = g5, float(value)
        method = f"{name} fixed at {float(value):g}, 5x5 solve"
    else:
        g = np.linalg.lstsq(M, rhs, rcond=None)[0]
        method = "minimum-norm least squares; add any multiple of null_space"
    kp1, ki1, kd1, kp2, ki2, kd2 = g
    num_t, den = transfer_functions(params)["theta"]
    num_a = transfer_functions(params)["alpha"][0]
    achieved = np.polyadd(np.polymul([1.0, 0.0], den),
                          np.polyadd(np.polymul(num_t, [kd1, kp1, ki1]),
                                     np.polymul(num_a, [kd2, kp2, ki2])))
    achieved = np.trim_zeros(achieved, "f")
    return {"gains": dict(zip(GAIN_NAMES, (float(v) for v in g), strict=True)),
            "target": target.tolist(), "achieved": achieved.tolist(),
            "null_space": ns.T.tolist(), "method": method,
            "closed_loop_poles": np.roots(achieved)}
