"""Vectorised fixed-step simulator of SISO PID loops (unity feedback, optional saturation).

Why our own simulator: python-control simulates linear systems (``forced_response``) and
general nonlinear I/O systems one at a time, but it has no batched, saturated PID loop; the
studies need many plants x controllers x 10^4-10^5 samples in one call.  This module steps a
whole batch at once with one batched ``matmul`` per time step (state vectors of plants of
different orders are zero-padded to a common size).

The loop (Section 3.4: PID output saturation +-50 V, derivative on the measured output)::

    e = r - y,   v = Kp e + Ki ∫e dt + u_D,   u = sat(v),
    plant input  u + d_i,   measured output  y = G(u + d_i) + d_o

with ``u_D = Kd de/dt`` (``derivative="error"``) or ``u_D = -Kd dy/dt``
(``derivative="measurement"``), either ideal (``N=None``) or filtered ``Kd N s/(s+N)``.

Method (exact piecewise-linear discretisation)
-----------------------------------------------
The plant is realised with :func:`scipy.signal.tf2ss` (controllable canonical form).  Plant,
integrator and derivative filter form one closed-loop state ``xi``.  Between two samples the
loop is linear in one of a few *modes*: unsaturated (``u = v``), saturated high/low
(``u = u_max``/``u_min``) and, with ``anti_windup="clamp"``, saturated with the integrator
frozen.  Each mode is an LTI system driven by the exogenous signals ``s = (r, d_i, d_o)``;
it is discretised *exactly* by the matrix exponential of an augmented matrix (:func:`expm`, a
batched numpy Padé-13 scaling and squaring), with the signals interpolated linearly between
samples (first-order hold, the convention of ``control.forced_response``).  Plant, integrator and
filter are therefore all stepped exactly (no Euler or trapezoidal rule anywhere).  The mode of a
step is chosen from the controller output at the start of the step (and corrected by event
location when it changes inside the step, below).

Consequences (tested in ``tests/test_simulate.py``):
* without saturation the result equals the closed-loop transfer-function response of
  ``control.forced_response`` on the same grid to rounding error, for every dt;
* signals that are not piecewise linear on the grid converge with O(dt^2);
* with saturation, a switching instant inside a step is located (event location on the exact
  intra-step solution) and the step is redone in two exact pieces, so the result equals an
  accurate ODE solution to ~1e-11, independent of dt.  Exception: a switch less than 8 steps
  after the previous one of the same element is not located.  That is sliding along a switching
  surface (clamping anti-windup produces it: the integrator alternately frozen and running on
  ``v = u_max``); the sliding motion is then approximated by chattering of one step (O(dt)).

Ideal derivative (``N=None``)
-----------------------------
``dy/dt`` is taken exactly from the state, ``dy/dt = C A x + C B (u + d_i) + d(d_o)/dt``; with
``C B != 0`` (relative degree 1) this is an algebraic loop, solved exactly (well posed when
``1 + Kd C B > 0``).  An ideal derivative needs a strictly proper plant (``D = 0``).
The derivatives of the signals are the slopes of their linear interpolation.  Signals are taken
to switch on at ``t[0]`` (Heaviside convention, as ``control.forced_response`` with zero initial
state): a nonzero ``r[0]`` (or ``d_o[0]``) through an ideal derivative is an impulse
``w δ(t)`` in ``u``; it is applied as the exact state jump ``x += B w`` with
``w = Kd Δq / (1 + Kd C B)`` (``Δq = r[0] - d_o[0]`` on the error, ``-d_o[0]`` on the
measurement), so that the result equals the closed-loop transfer function's step response.
Through a saturation an impulse has zero area: the jump is skipped when the limit on the side of
the impulse is finite.  With a filter ``N`` there is no impulse (the filter state is continuous).

Anti-windup: none by default (the integrator keeps integrating while the output saturates).
``anti_windup="clamp"`` freezes the integrator while the output is saturated and the error would
drive it further into saturation (conditional integration).
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.signal

from derive.errors import InputError
from numeric.discretise import exact_step, hold_generator
from numeric.plant_input import as_num_den, is_plant
from numeric.response import Response
from numeric.validate import finite, signal_array, uniform_grid

__all__ = ["PID", "PIDBlock", "SimResult", "simulate", "plant_realisation", "pid_realisation",
           "closed_loop_tf", "expm", "expm_scaling", "expm_taylor", "expm_taylor_plan",
           "signal_slopes"]

_DERIVATIVES = ("error", "measurement")
_ANTI_WINDUP = ("none", "clamp")
# modes of one step
_LIN, _HIGH, _LOW, _HIGH_FROZEN, _LOW_FROZEN = range(5)
_NSIG = 3  # exogenous signals s = (r, d_i, d_o)
_SLIDE = 8  # after a sliding switch, switches within this many steps are not located
_MAX_SPLITS = 16  # switches located inside one step (more: the rest is chattered)


@dataclass(frozen=True)
class PID:
    """A PID controller ``Kp + Ki/s + Kd s`` (ideal derivative) or ``Kp + Ki/s + Kd N s/(s+N)``.

    ``derivative="error"`` differentiates ``e = r - y``; ``"measurement"`` differentiates ``-y``
    (no derivative kick on reference steps; Section 3.4).  ``u_min``/``u_max`` saturate the
    controller output (e.g. +-50 V in Section 3.4).  ``anti_windup`` is ``"none"`` (default) or
    ``"clamp"`` (extension of the documented interface: conditional integration).

    Parameters
    ----------
    Kp, Ki, Kd : float
        The proportional, integral and derivative gains.
    N : float or None, optional
        The derivative filter (positive); ``None``: an ideal derivative.
    derivative : {"error", "measurement"}, optional
        What the derivative acts on.
    u_min, u_max : float or None, optional
        The output limits (``None``: no limit on that side).
    anti_windup : {"none", "clamp"}, optional
        The anti-windup scheme.

    Examples
    --------
    >>> PID(2.0, 1.0, u_min=-50.0, u_max=50.0).saturated
    True
    >>> PID(2.0, 1.0).saturated
    False
    """

    Kp: float
    Ki: float = 0.0
    Kd: float = 0.0
    N: float | None = None
    derivative: str = "error"
    u_min: float | None = None
    u_max: float | None = None
    anti_windup: str = "none"

    def __post_init__(self):
        for name in ("Kp", "Ki", "Kd"):
            object.__setattr__(self, name, finite(getattr(self, name), name))
        if self.N is not None:
            n = finite(self.N, "N")
            if n <= 0:
                raise InputError(f"derivative filter N must be positive, got {self.N!r}")
            object.__setattr__(self, "N", n)
        if self.derivative not in _DERIVATIVES:
            raise InputError(
                f"derivative must be 'error' or 'measurement', got {self.derivative!r}"
            )
        if self.anti_windup not in _ANTI_WINDUP:
            raise InputError(f"anti_windup must be 'none' or 'clamp', got {self.anti_windup!r}")
        for name in ("u_min", "u_max"):
            val = getattr(self, name)
            if val is not None:
                f = float(val) if isinstance(val, (int, float, np.number)) else None
                if f is None or math.isnan(f):
                    raise InputError(f"{name} must be a number or None, got {val!r}")
                object.__setattr__(self, name, f)
        if self.u_min is not None and self.u_max is not None and not self.u_min < self.u_max:
            raise InputError(f"need u_min < u_max, got {self.u_min} and {self.u_max}")

    @property
    def saturated(self) -> bool:
        """True when at least one output limit is finite."""
        return any(v is not None and math.isfinite(v) for v in (self.u_min, self.u_max))


@dataclass
class SimResult(Response):
    """Simulation result (a :class:`numeric.response.Response`): ``t`` [nt]; ``y`` (measured,
    incl. d_o), ``u`` (saturated controller output, without d_i), ``e = r - y``, ``r`` and ``v``
    (controller output before saturation), all [B, nt]; ``settings`` (step, method).  Values at
    a grid point are right limits (after the t[0] impulse jump).  Divergence: a non-finite
    sample (the exact discretisation has no other bound)."""

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    e: np.ndarray
    r: np.ndarray
    v: np.ndarray | None = None
    settings: dict = field(default_factory=dict)

    SIGNALS = ("y", "u", "e", "r", "v")
    OUTPUTS = ("y",)
    INPUTS = ("r",)


# ----------------------------------------------------------------------------------- plants
def _as_pair(p, den=None):
    """(num, den) float arrays of any plant :func:`numeric.plant_input.as_num_den` takes (a
    ``(num, den)`` pair, a python-control system, a plant object); a static gain is accepted."""
    return as_num_den(p, den, static=True)


def _is_number(c) -> bool:
    if isinstance(c, (str, bytes, list, tuple, dict)):
        return False
    try:
        float(c)
    except (TypeError, ValueError):
        return False
    return True


def _is_single_pair(plants) -> bool:
    if is_plant(plants):
        return True
    if isinstance(plants, (tuple, list)) and len(plants) == 2:
        first = plants[0]
        if isinstance(first, str) and isinstance(plants[1], str):  # ("2", "s^2 + 3*s + 2")
            return True
        if _is_number(first):
            return True
        if isinstance(first, np.ndarray) and first.ndim <= 1:
            return True
        if isinstance(first, (list, tuple)) and all(_is_number(c) for c in first):
            return True
    return False


def plant_realisation(num, den=None):
    """``(A, B, C, D)`` of ``num/den`` from :func:`scipy.signal.tf2ss` (controllable canonical);
    ``den=None``: ``num`` is a plant object (:func:`numeric.plant_input.as_num_den`).

    A static gain (degree 0) gives empty ``A`` (0x0).

    Parameters
    ----------
    num : array_like or plant object
        The numerator's coefficients, highest power first; with ``den=None`` a whole plant
        (anything :func:`numeric.plant_input.as_num_den` takes).
    den : array_like, optional
        The denominator's coefficients, highest power first.

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (1, n)
    D : float

    Examples
    --------
    >>> A, B, C, D = plant_realisation([1.0], [1.0, 3.0, 2.0])
    >>> A.tolist(), B.ravel().tolist(), C.tolist(), D
    ([[-3.0, -2.0], [1.0, 0.0]], [1.0, 0.0], [[0.0, 1.0]], 0.0)
    """
    num, den = _as_pair(num, den)
    if den.size == 1:  # static gain
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), float(num[-1] / den[0])
    with warnings.catch_warnings():  # tiny leading numerator terms are legitimate here
        warnings.simplefilter("ignore", scipy.signal.BadCoefficients)
        A, B, C, D = scipy.signal.tf2ss(num, den)
    n = den.size - 1
    A = np.asarray(A, float).reshape(n, n)
    B = np.asarray(B, float).reshape(n, 1)
    C = np.asarray(C, float).reshape(1, n)
    D = float(np.asarray(D, float).reshape(-1)[0]) if np.size(D) else 0.0
    return A, B, C, D


# ----------------------------------------------------------------------------- loop model
@dataclass
class _Loop:
    """Affine closed-loop description of one plant + PID (before choosing a mode).

    ``xi' = A0 xi + Bs s + Bu u``; ``v = Vx xi + Vs s + Vd sdot + Vu u``;
    ``y = Yx xi + Ys s + Yu u``; integrator state index ``iz``.
    """

    m: int
    A0: np.ndarray
    Bs: np.ndarray
    Bu: np.ndarray
    Vx: np.ndarray
    Vs: np.ndarray
    Vd: np.ndarray
    Vu: float
    Yx: np.ndarray
    Ys: np.ndarray
    Yu: float
    iz: int


@dataclass(frozen=True)
class PIDBlock:
    """A PID as an LTI block on its inputs ``e`` (the error), ``q`` (the derivative's source:
    ``e``, or ``-y`` on the measurement) and ``dq/dt``::

        xc' = Ac xc + be e + bq q,    u = cc xc + de e + dq q + dd dq/dt.

    States: the integrator ``z`` (index 0), ``z' = e``; with a filter (``N`` and ``Kd != 0``)
    also ``w`` (index 1), ``w' = q - N w`` and ``u_D = Kd N (q - N w)``; an ideal derivative
    is ``u_D = Kd dq/dt`` (``dd = Kd``, no state).  ``measurement``: ``q = -y``."""

    Ac: np.ndarray
    be: np.ndarray
    bq: np.ndarray
    cc: np.ndarray
    de: float
    dq: float
    dd: float
    measurement: bool


def pid_realisation(pid: PID) -> PIDBlock:
    """The controller of ``pid`` as a :class:`PIDBlock` (the one realisation of every PID
    form: :func:`simulate` closes the loop with it, and so does :mod:`numeric.adaptive` for
    each candidate).  Output limits are not part of the block.

    Parameters
    ----------
    pid : PID
        The controller.

    Returns
    -------
    PIDBlock

    Examples
    --------
    A filtered derivative adds the state ``w`` (``w' = q - N w``, output ``Kd N (q - N w)``):

    >>> blk = pid_realisation(PID(2.0, 1.0, 0.5, N=10.0))
    >>> blk.Ac.tolist(), blk.cc.tolist(), blk.de, blk.dq
    ([[0.0, 0.0], [0.0, -10.0]], [1.0, -50.0], 2.0, 5.0)
    """
    meas = pid.derivative == "measurement"
    if pid.N is not None and pid.Kd != 0.0:
        N = pid.N
        KdN = pid.Kd * N
        return PIDBlock(np.array([[0.0, 0.0], [0.0, -N]]), np.array([1.0, 0.0]),
                        np.array([0.0, 1.0]), np.array([pid.Ki, -KdN * N]), pid.Kp, KdN, 0.0,
                        meas)
    dd = pid.Kd if pid.N is None else 0.0
    return PIDBlock(np.zeros((1, 1)), np.ones(1), np.zeros(1), np.array([pid.Ki]), pid.Kp, 0.0,
                    dd, meas)


def _loop(num, den, pid: PID) -> _Loop:
    A, B, C, D = plant_realisation(num, den)
    n = A.shape[0]
    blk = pid_realisation(pid)
    nc = blk.Ac.shape[0]
    ideal = blk.dd != 0.0
    if ideal and D != 0.0:
        raise InputError(
            "an ideal derivative (N=None) needs a strictly proper plant; give a filter N"
        )
    m = n + nc
    iz = n
    A0 = np.zeros((m, m))
    Bs = np.zeros((m, _NSIG))
    Bu = np.zeros(m)
    # signals s = (r, d_i, d_o); y = C x + D (u + d_i) + d_o
    Yx = np.zeros(m)
    Yx[:n] = C[0]
    Ys = np.array([0.0, D, 1.0])
    Yu = D
    # e = r - y
    Ex, Es, Eu = -Yx, np.array([1.0, 0.0, 0.0]) - Ys, -Yu
    # plant
    A0[:n, :n] = A
    Bu[:n] = B[:, 0]
    Bs[:n, 1] = B[:, 0]
    # derivative source q = e or -y
    if blk.measurement:
        Qx, Qs, Qu = -Yx, -Ys, -Yu
    else:
        Qx, Qs, Qu = Ex, Es, Eu
    # controller states xc' = Ac xc + be e + bq q (integrator z' = e, filter w' = q - N w)
    for j in range(nc):
        row = n + j
        for coef, fx, fs, fu in ((blk.be[j], Ex, Es, Eu), (blk.bq[j], Qx, Qs, Qu)):
            if coef != 0.0:
                A0[row] += fx if coef == 1.0 else coef * fx
                Bs[row] += fs if coef == 1.0 else coef * fs
                Bu[row] += fu if coef == 1.0 else coef * fu
        for i in range(nc):
            if blk.Ac[j, i] != 0.0:
                A0[row, n + i] += blk.Ac[j, i]
    # controller v = de e + cc xc + dq q + dd dq/dt
    Vx = blk.de * Ex
    Vx[iz] += blk.cc[0]
    Vs = blk.de * Es
    Vd = np.zeros(_NSIG)
    Vu = blk.de * Eu
    if blk.dq != 0.0:
        Vx = Vx + blk.dq * Qx
        Vx[n + 1:] += blk.cc[1:]
        Vs = Vs + blk.dq * Qs
        Vu = Vu + blk.dq * Qu
    elif ideal:
        Kd = blk.dd
        CA = (C @ A)[0]
        CB = float((C @ B)[0, 0])
        # ydot = CA x + CB (u + d_i) + d(d_o)/dt
        ydx = np.zeros(m)
        ydx[:n] = CA
        yds = np.array([0.0, CB, 0.0])
        ydd = np.array([0.0, 0.0, 1.0])
        ydu = CB
        if blk.measurement:
            qdx, qds, qdd, qdu = -ydx, -yds, -ydd, -ydu
        else:  # qdot = rdot - ydot
            qdx, qds, qdd, qdu = -ydx, -yds, np.array([1.0, 0.0, 0.0]) - ydd, -ydu
        Vx = Vx + Kd * qdx
        Vs = Vs + Kd * qds
        Vd = Vd + Kd * qdd
        Vu = Vu + Kd * qdu
    return _Loop(m, A0, Bs, Bu, Vx, Vs, Vd, float(Vu), Yx, Ys, float(Yu), iz)


_PADE13 = (
    64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
    129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
    40840800.0, 960960.0, 16380.0, 182.0, 1.0,
)
_THETA13 = 5.371920351148152
# Taylor polynomials of degree 12 and 16 by Paterson-Stockmeyer (blocks in X^4): the coefficient
# rows of B_i = sum_l X^l / (4 i + l)!, i = 0..3, and the 1-norms up to which the remainder
# (X^(m+1)/(m+1)! e^|X|) is below 2^-53
_TAYLOR_C = np.array([[1.0 / math.factorial(4 * i + j) for j in range(4)] for i in range(4)])
_THETA12, _THETA16 = 0.32, 0.78  # degrees 12, 16
_SPREAD = 4  # matrices of scaling powers within this many of the largest: scaled as one


def _balance(A: np.ndarray) -> np.ndarray:
    """Diagonal power-of-two balancing vector ``sc`` (``diag(sc)^-1 A diag(sc)`` balanced),
    from LAPACK gebal, limited to 2^+-100 (near-zero rows would otherwise ask for extremes)."""
    with warnings.catch_warnings():  # scipy casts the scalings to int internally
        warnings.simplefilter("ignore", RuntimeWarning)
        _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return np.exp2(np.clip(np.round(np.log2(sc)), -100, 100))


def expm_scaling(A) -> np.ndarray:
    """The balancing vectors :func:`expm` uses for ``A`` (``[..., n, n]`` -> ``[..., n]``):
    diagonal power-of-two similarities from LAPACK gebal (ones for a non-finite matrix).

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        The matrices.

    Returns
    -------
    ndarray, shape (..., n)
        ``sc`` with ``diag(sc)^-1 A diag(sc)`` balanced.

    Examples
    --------
    >>> expm_scaling([[0.0, 1e6], [1e-6, 0.0]]).tolist()
    [1048576.0, 1.0]
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[-1]
    Af = A.reshape(-1, n, n)
    sc = np.ones((Af.shape[0], n))
    for i in range(Af.shape[0]):
        if np.all(np.isfinite(Af[i])):
            sc[i] = _balance(Af[i])
    return sc.reshape(*A.shape[:-2], n)


def expm_taylor(A, plan=None) -> np.ndarray:
    """``exp`` of a batch ``[..., n, n]`` of matrices that are already balanced (no balancing
    here: :mod:`numeric.adaptive` keeps its state in the coordinates :func:`expm_scaling` gives
    once), by the Taylor polynomial of degree 12 (1-norm <= 0.32) or 16 (<= 0.78), else degree
    16 after scaling by a power of two to 1-norm <= 0.78 (the remainder is then below 2^-53 of
    the result); Paterson-Stockmeyer: 3 + degree/4 - 1 matrix products and one coefficient
    product, no linear solve; one power for a batch whose powers differ by at most 4 (a few
    extra squarings cost no accuracy), else each matrix its own power (one polynomial for the
    batch, the j-th squaring on the matrices whose power is >= j).

    Why beside :func:`expm`'s Padé 13: on small matrices the cost is the number of array
    operations, and a matrix exponential once per sample (a generator that changes every
    sample) has to be cheap; the accuracy is the same (tested against scipy).

    ``plan``: ``(degree, powers or None)`` for these matrices, from
    :func:`expm_taylor_plan` of a batch they belong to (default: of ``A`` itself).

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Balanced matrices.
    plan : tuple, optional
        ``(degree, powers or None)`` from :func:`expm_taylor_plan`; default: the plan of ``A``.

    Returns
    -------
    ndarray, shape (..., n, n)

    Examples
    --------
    >>> import numpy as np
    >>> E = expm_taylor([[1.0, 0.0], [0.0, 2.0]])
    >>> bool(np.allclose(E.diagonal(), np.exp([1.0, 2.0]), rtol=1e-15))
    True
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[-1]
    batch = A.shape[:-2]
    Af = A.reshape(-1, n, n)
    if n == 0 or Af.shape[0] == 0:
        return A.copy()
    deg, pw = expm_taylor_plan(Af) if plan is None else plan
    if pw is None:  # the common cases
        return _taylor(Af, deg).reshape(*batch, n, n)
    if pw.min() == pw.max():  # one power for all (expm_taylor_plan)
        R = _taylor(Af / 2.0 ** int(pw.max()), 16)
        for _ in range(int(pw.max())):
            R = R @ R
        return R.reshape(*batch, n, n)
    # every matrix scaled by its own power, one polynomial for all, then each squared as
    # often as its power (sorted by power: the j-th squaring on a leading block)
    order = np.argsort(-pw, kind="stable")
    pw = pw[order]
    R = _taylor(Af[order] / np.exp2(pw)[:, None, None], 16)
    done = 0
    for c in range(pw.size, 0, -1):  # the leading c matrices: squared up to the c-th power
        if pw[c - 1] > done:
            X = R[:c]
            for _ in range(int(pw[c - 1]) - done):
                X = X @ X
            R[:c] = X
            done = int(pw[c - 1])
    out = np.empty_like(R)
    out[order] = R
    return out.reshape(*batch, n, n)


def expm_taylor_plan(A) -> tuple[int, np.ndarray | None]:
    """How :func:`expm_taylor` treats the batch ``A`` ``[b, n, n]``: ``(degree, None)`` (no
    scaling) or ``(16, powers [b])``, the scaling power applied to each matrix (the largest
    for all when they differ by at most 4).  With this plan a sub-batch gives each matrix its
    exponential in the whole batch bit for bit (numeric.adaptive recomputes only the
    exponentials whose generator or treatment changed).

    Parameters
    ----------
    A : ndarray, shape (b, n, n)
        The batch.

    Returns
    -------
    degree : int
        12 or 16.
    powers : ndarray of int, shape (b,), or None
        The scaling power of each matrix (``None``: no scaling).

    Examples
    --------
    >>> import numpy as np
    >>> expm_taylor_plan(np.array([[[0.1, 0.0], [0.0, 0.1]]]))
    (12, None)
    >>> degree, powers = expm_taylor_plan(np.array([[[3.0, 0.0], [0.0, 0.0]]]))
    >>> degree, powers.tolist()
    (16, [2])
    """
    norms = np.abs(A).sum(axis=-2).max(axis=-1)
    top = norms.max()  # NaN if a matrix has one (then scaled, power 0)
    if top <= _THETA12:
        return 12, None
    if top <= _THETA16:
        return 16, None
    with np.errstate(divide="ignore", invalid="ignore"):
        pw = np.where(norms > _THETA16, np.ceil(np.log2(norms / _THETA16)), 0.0)
    pw[~np.isfinite(pw)] = 0.0
    pw = pw.astype(int)
    if pw.max() - pw.min() <= _SPREAD:  # one power for all: a few extra squarings are harmless
        pw[:] = pw.max()
    return 16, pw


def _taylor(X, degree):
    """Taylor polynomial of degree 12 or 16 of ``exp(X)`` by Paterson-Stockmeyer: the blocks
    ``B_i = sum_l X^l / (4 i + l)!`` from one coefficient product, Horner in ``X^4``."""
    b, n = X.shape[0], X.shape[-1]
    P = np.empty((4, b, n, n))  # [I, X, X^2, X^3]
    P[0] = _eye(n)
    P[1] = X
    np.matmul(X, X, out=P[2])
    np.matmul(P[2], X, out=P[3])
    X4 = P[2] @ P[2]
    nb = degree // 4
    Bk = (_TAYLOR_C[:nb] @ P.reshape(4, b * n * n)).reshape(nb, b, n, n)
    R = (1.0 / math.factorial(degree)) * X4
    R += Bk[nb - 1]
    for i in range(nb - 2, -1, -1):
        R = R @ X4
        R += Bk[i]
    return R


@functools.lru_cache(maxsize=32)
def _eye(n: int) -> np.ndarray:
    e = np.eye(n)
    e.flags.writeable = False
    return e


def expm(A) -> np.ndarray:
    """Matrix exponential of ``A`` (``[..., n, n]``, batched): each matrix is balanced by a
    diagonal power-of-two similarity (LAPACK gebal via :func:`scipy.linalg.matrix_balance`),
    then scaling and squaring with the degree-13 Padé approximant (Higham 2005), each matrix
    scaled by its own power of two (the balancing: :func:`expm_scaling`; without it:
    :func:`expm_taylor`).

    Why not :func:`scipy.linalg.expm`: (1) it does not balance, and the loop generators mix
    plant states of size ~1e-8 with an integrator of size ~1 (e.g. ``136.2e6/(s^2 + 1000 s +
    84760)``): without balancing, small entries of the result lose up to 4 digits (with
    balancing: 1e-16 relative, tested against mpmath); (2) on small matrices it was measured up
    to ~100x slower on a loaded 2-core machine (BLAS thread start-up inside its compiled Padé
    step), while this numpy version costs a few matrix products and one ``solve``.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        The matrices.

    Returns
    -------
    ndarray, shape (..., n, n)

    Examples
    --------
    A quarter turn of the harmonic oscillator:

    >>> import numpy as np
    >>> E = expm(np.array([[0.0, 1.0], [-1.0, 0.0]]) * np.pi / 2)
    >>> np.round(E, 12).tolist()
    [[0.0, 1.0], [-1.0, 0.0]]
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[-1]
    batch = A.shape[:-2]
    Af = A.reshape(-1, n, n)
    if n == 0:
        return A.copy()
    sc = expm_scaling(Af)
    Ab = Af * sc[:, None, :] / sc[:, :, None]
    norms = np.abs(Ab).sum(axis=-2).max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        pw = np.where(norms > _THETA13, np.ceil(np.log2(norms / _THETA13)), 0.0)
    pw = np.nan_to_num(pw, nan=0.0, posinf=0.0).astype(int)
    out = np.empty_like(Af)
    eye = np.eye(n)
    b = _PADE13
    for s_ in np.unique(pw):
        idx = np.flatnonzero(pw == s_)
        X = Ab[idx] / 2.0 ** int(s_)
        X2 = X @ X
        X4 = X2 @ X2
        X6 = X4 @ X2
        U = X @ (X6 @ (b[13] * X6 + b[11] * X4 + b[9] * X2)
                 + b[7] * X6 + b[5] * X4 + b[3] * X2 + b[1] * eye)
        V = (X6 @ (b[12] * X6 + b[10] * X4 + b[8] * X2)
             + b[6] * X6 + b[4] * X4 + b[2] * X2 + b[0] * eye)
        R = np.linalg.solve(V - U, V + U)
        for _ in range(int(s_)):
            R = R @ R
        out[idx] = R
    out = out * sc[:, :, None] / sc[:, None, :]
    return out.reshape(*batch, n, n)


def _generator(M: int, A, Bs, Bd, bc) -> np.ndarray:
    """Generator of the augmented state ``[xi (padded to M), s, sdot, 1]`` of one mode.

    ``xi' = A xi + Bs s + Bd sdot + bc``, ``s' = sdot`` (signals linear over a step), ``sdot``
    and 1 constant; ``expm(G tau) @ aug(t_k) = aug(t_k + tau)`` exactly."""
    m = A.shape[0]
    Ap = np.zeros((M, M))
    Ap[:m, :m] = A
    Bp = np.zeros((M, 2 * _NSIG + 1))  # inputs [s, sdot, 1]: s linear, sdot and 1 held
    Bp[:m, :_NSIG] = Bs
    Bp[:m, _NSIG:2 * _NSIG] = Bd
    Bp[:m, -1] = bc
    return hold_generator(Ap, Bp, ramps=_NSIG)


def signal_slopes(S: np.ndarray, dt: float) -> np.ndarray:
    """Slopes of the signals ``S`` (``[..., nt]``) linear between samples: ``(S[k+1] - S[k])
    / dt`` on step k, the last sample taking the previous step's slope.

    Parameters
    ----------
    S : ndarray, shape (..., nt)
        Samples, time last (``nt >= 2``).
    dt : float
        The grid step.

    Returns
    -------
    ndarray, shape (..., nt)

    Examples
    --------
    >>> import numpy as np
    >>> signal_slopes(np.array([0.0, 1.0, 3.0]), 0.5).tolist()
    [2.0, 4.0, 4.0]
    """
    Sd = np.empty_like(S)
    Sd[..., :-1] = np.diff(S, axis=-1) / dt
    Sd[..., -1] = Sd[..., -2]
    return Sd


# ---------------------------------------------------------------------------------- signals
# -------------------------------------------------------------------------------- simulate
def simulate(
    plants,
    pids,
    t,
    reference=1.0,
    input_disturbance=0.0,
    output_disturbance=0.0,
) -> SimResult:
    """Simulate a batch of unity-feedback PID loops on a uniform grid ``t``.

    ``plants``: one plant or a list of them (orders may differ), each anything
    :func:`numeric.plant_input.as_num_den` takes alone: a ``(num, den)`` pair (coefficient lists
    highest power first, or strings), a SISO ``control.TransferFunction`` or ``StateSpace``, a
    plant object with ``as_floats()`` (a ``derive`` Plant, a plant file); proper, a static gain
    allowed; ``pids``: one :class:`PID` or a list; both broadcast to a batch ``B``.
    ``reference``, ``input_disturbance`` (added to the plant input) and ``output_disturbance``
    (added to the plant output): a scalar (a step switched on at ``t[0]``), an array over ``t``,
    an array ``[B, nt]``, a callable of ``t``, or ``None`` (zero).  Signals are linearly
    interpolated between samples.  Zero initial state.  See the module docstring for the method.

    Parameters
    ----------
    plants : plant or list of plants
        One plant or a batch of them (above).
    pids : PID or list of PID
        One controller or a batch.
    t : array_like
        The uniform time grid.
    reference : float, array_like, callable or None, optional
        The reference ``r`` (default: a unit step).
    input_disturbance : float, array_like, callable or None, optional
        ``d_i``, added to the plant input.
    output_disturbance : float, array_like, callable or None, optional
        ``d_o``, added to the plant output.

    Returns
    -------
    SimResult
        ``y``, ``u``, ``e``, ``r``, ``v`` as ``[B, nt]``.

    Examples
    --------
    Without saturation the loop equals its closed-loop transfer function
    (:func:`closed_loop_tf`, through ``control.forced_response``) to rounding error:

    >>> import control, numpy as np
    >>> t = np.linspace(0.0, 20.0, 2001)
    >>> pid = PID(2.0, 1.0)
    >>> res = simulate(([1.0], [1.0, 1.0]), pid, t)
    >>> T_r = closed_loop_tf([1.0], [1.0, 1.0], pid)[0]
    >>> y_tf = control.forced_response(T_r, t, np.ones_like(t)).y[0]
    >>> bool(np.max(np.abs(res.y[0] - y_tf)) < 1e-9)
    True

    A batch of two loops, the second saturated at ``u_max = 1.2``:

    >>> res = simulate(([1.0], [1.0, 1.0]), [pid, PID(2.0, 1.0, u_max=1.2)], t)
    >>> np.round(res.u.max(axis=1), 3).tolist(), np.round(res.y[:, -1], 3).tolist()
    ([2.0, 1.2], [1.0, 1.0])
    """
    t, dt = uniform_grid(t)
    single_plant = _is_single_pair(plants)
    plant_list = [plants] if single_plant else list(plants)
    pid_list = [pids] if isinstance(pids, PID) else list(pids)
    if not plant_list or not pid_list:
        raise InputError("need at least one plant and one PID")
    for p in pid_list:
        if not isinstance(p, PID):
            raise InputError("pids must be PID objects")
    sigs = [
        signal_array("reference", reference, t),
        signal_array("input_disturbance", input_disturbance, t),
        signal_array("output_disturbance", output_disturbance, t),
    ]
    sizes = {"plants": len(plant_list), "pids": len(pid_list)}
    names = ("reference", "input_disturbance", "output_disturbance")
    sizes.update({n: a.shape[0] for n, a in zip(names, sigs, strict=True) if a.ndim == 2})
    B = max(sizes.values())
    for name, size in sizes.items():
        if size not in (1, B):
            raise InputError(f"{name} has {size} entries (rows); expected 1 or {B}")
    pairs = [_as_pair(p) for p in plant_list]
    if len(pairs) == 1:
        pairs = pairs * B
    if len(pid_list) == 1:
        pid_list = pid_list * B

    nt = t.size
    S = np.stack([np.broadcast_to(a, (B, nt)) for a in sigs], axis=1)  # [B, 3, nt]
    Sd = signal_slopes(S, dt)

    loops = [_loop(num, den, pid) for (num, den), pid in zip(pairs, pid_list, strict=True)]
    M = max(lp.m for lp in loops)
    W = M + 2 * _NSIG + 1  # aug = [xi, s, sdot, 1]
    any_sat = any(p.saturated for p in pid_list)
    nmodes = 5 if any_sat else 1
    Gen = np.zeros((B, nmodes, W, W))
    Vrow = np.zeros((B, W))  # v_lin (unsaturated controller output)
    Yrow = np.zeros((B, W))  # y without the u term
    Yu = np.zeros(B)
    Vu = np.zeros(B)
    Bu = np.zeros((B, M))
    u_hi = np.full(B, np.inf)
    u_lo = np.full(B, -np.inf)
    clamp = np.zeros(B, dtype=bool)
    Ki = np.zeros(B)
    for b, (lp, pid) in enumerate(zip(loops, pid_list, strict=True)):
        m = lp.m
        g = 1.0 - lp.Vu  # v (1 - Vu) = Vx xi + Vs s + Vd sdot in the linear mode
        if abs(g) < 1e-12:
            raise InputError("the loop is ill-posed (algebraic loop 1 + k = 0)")
        if pid.saturated and g <= 0:
            raise InputError("the saturated loop is ill-posed (algebraic loop gain <= -1)")
        Vu[b], Yu[b] = lp.Vu, lp.Yu
        Bu[b, :m] = lp.Bu
        Ki[b] = pid.Ki
        clamp[b] = pid.anti_windup == "clamp"
        if pid.u_max is not None:
            u_hi[b] = pid.u_max
        if pid.u_min is not None:
            u_lo[b] = pid.u_min
        Gen[b, _LIN] = _generator(
            M,
            lp.A0 + np.outer(lp.Bu, lp.Vx) / g,
            lp.Bs + np.outer(lp.Bu, lp.Vs) / g,
            np.outer(lp.Bu, lp.Vd) / g,
            np.zeros(m),
        )
        if nmodes > 1:
            for mode, lim in ((_HIGH, u_hi[b]), (_LOW, u_lo[b])):
                if not math.isfinite(lim):  # never selected
                    Gen[b, mode] = Gen[b, mode + 2] = Gen[b, _LIN]
                    continue
                Gen[b, mode] = _generator(M, lp.A0, lp.Bs, np.zeros((m, _NSIG)), lp.Bu * lim)
                A_f, Bs_f, bu_f = lp.A0.copy(), lp.Bs.copy(), lp.Bu * lim
                A_f[lp.iz] = Bs_f[lp.iz] = bu_f[lp.iz] = 0.0  # integrator frozen
                Gen[b, mode + 2] = _generator(M, A_f, Bs_f, np.zeros((m, _NSIG)), bu_f)
        Vrow[b, :m] = lp.Vx / g
        Vrow[b, M:M + _NSIG] = lp.Vs / g
        Vrow[b, M + _NSIG:M + 2 * _NSIG] = lp.Vd / g
        Yrow[b, :m] = lp.Yx
        Yrow[b, M:M + _NSIG] = lp.Ys
    Psi = exact_step(Gen, dt, M)  # one batched call for every element and mode

    # state and the impulse of an ideal derivative at t[0] (Heaviside convention)
    xi0 = np.zeros((B, M))
    w_imp = np.einsum("bj,bj->b", Vrow[:, M + _NSIG:M + 2 * _NSIG], S[:, :, 0])
    passes = np.where(w_imp > 0, np.isinf(u_hi), np.isinf(u_lo)) & (w_imp != 0)
    xi0 += np.where(passes, w_imp, 0.0)[:, None] * Bu

    # the exogenous part of aug for every step is precomputed
    ext = np.empty((nt, B, W - M))
    ext[:, :, :_NSIG] = np.moveaxis(S, 2, 0)
    ext[:, :, _NSIG:2 * _NSIG] = np.moveaxis(Sd, 2, 0)
    ext[:, :, -1] = 1.0
    aug = np.empty((B, W, 1))
    aug[:, :M, 0] = xi0
    rows = np.stack([Vrow, Yrow], axis=1)  # [B, 2, W]: v_lin and y without the u term
    vy = np.empty((nt, B, 2, 1))
    bufs = (aug, np.empty_like(aug))  # aug at t_k and at t_{k+1}
    Psi0 = Psi[:, _LIN]
    if nmodes == 1:
        for k in range(nt):
            cur = bufs[k & 1]
            cur[:, M:, 0] = ext[k]
            np.matmul(rows, cur, out=vy[k])
            if k + 1 < nt:
                np.matmul(Psi0, cur, out=bufs[(k + 1) & 1][:, :M])
        vy = vy[..., 0]
        v = vy[:, :, 0].T.copy()
        u = v
    else:
        sw = _Switching(Gen, Psi, Vrow, Yrow, Yu, Ki, u_hi, u_lo, clamp, dt)
        ar = np.arange(B)
        any_clamp = bool(clamp.any())
        mode_prev = np.zeros(B, dtype=np.intp)
        last_slide = np.full(B, -_SLIDE - 2)
        sat_prev = False
        for k in range(nt):
            cur = bufs[k & 1]
            cur[:, M:, 0] = ext[k]
            out2 = vy[k]
            np.matmul(rows, cur, out=out2)
            vk = out2[:, 0, 0]
            hi = vk > u_hi
            lo = vk < u_lo
            sat_now = hi.any() or lo.any()
            if sat_now or sat_prev:
                if any_clamp:
                    mode = sw.modes(vk, out2[:, 1, 0], ext[k, :, 0])
                else:
                    mode = hi * _HIGH + lo * _LOW
                if k and (mode != mode_prev).any():
                    # a switch inside the last step: locate it (and any further ones) and
                    # redo that step exactly, unless the element is sliding along a switching
                    # surface (e.g. with clamping; detected at its last located switch within
                    # _SLIDE steps): then keep the step as is (chattering of one step)
                    prev = bufs[(k - 1) & 1]
                    changed = np.flatnonzero(mode != mode_prev)
                    sliding = last_slide[changed] >= k - _SLIDE
                    last_slide[changed[sliding]] = k  # still sliding: the window moves on
                    changed = changed[~sliding]
                    if changed.size:
                        for b in changed:
                            cur[b, :M, 0], slid = sw.split_step(b, mode_prev[b], prev[b, :, 0])
                            if slid:
                                last_slide[b] = k
                        sub = np.matmul(rows[changed], cur[changed])
                        out2[changed] = sub
                        mode[changed] = sw.modes(
                            sub[:, 0, 0], sub[:, 1, 0], ext[k, changed, 0], changed
                        )
                sat_now = bool(mode.any())
                P = Psi[ar, mode] if sat_now else Psi0
                mode_prev = mode
            else:
                P = Psi0
            sat_prev = sat_now
            if k + 1 < nt:
                np.matmul(P, cur, out=bufs[(k + 1) & 1][:, :M])
        vy = vy[..., 0]
        vlin = vy[:, :, 0].T
        u = np.clip(vlin, u_lo[:, None], u_hi[:, None])
        sat = u != vlin
        # the pre-saturation output in a saturated step includes the Vu u term
        v = np.where(sat, vlin * (1.0 - Vu[:, None]) + Vu[:, None] * u, vlin)
    y = vy[:, :, 1].T + Yu[:, None] * u
    r = S[:, 0, :].copy()
    settings = {"dt": dt, "saturated": bool(any_sat),
                "method": "exact piecewise-linear discretisation (expm), first-order hold of "
                          "r, d_i, d_o" + (", switching located" if any_sat else "")}
    return SimResult(t=t.copy(), y=y, u=u, e=r - y, r=r, v=v, settings=settings)


class _Switching:
    """Mode selection and event location for saturated loops.

    The mode of a step is chosen from ``v_lin`` (and, with clamping, the sign of ``Ki e``) at its
    start.  When the mode at the end of a step differs, the switching instant inside the step is
    located (bisection + secant on the exact intra-step solution ``expm(G tau) aug``) and the
    step is redone in two exact pieces, so switching costs no accuracy beyond the root tolerance
    (one switch per step is resolved; a second one inside the same step is caught at the next
    step; see ``_SLIDE`` for sliding motions).
    """

    def __init__(self, Gen, Psi, Vrow, Yrow, Yu, Ki, u_hi, u_lo, clamp, dt):
        self.Gen, self.Vrow, self.Yrow, self.Yu, self.Ki = Gen, Vrow, Yrow, Yu, Ki
        self.u_hi, self.u_lo, self.clamp, self.dt = u_hi, u_lo, clamp, dt
        self.M = Gen.shape[2] - 2 * _NSIG - 1
        self.Psi = Psi
        self._tail = expm(Gen[0, 0] * dt)[self.M:]  # rows of [s, sdot, 1] (same for all)

    def modes(self, vk, y0, rk, idx=None):
        sl = slice(None) if idx is None else idx
        u_hi, u_lo = self.u_hi[sl], self.u_lo[sl]
        hi = vk > u_hi
        lo = vk < u_lo
        mode = hi * _HIGH + lo * _LOW
        clamp = self.clamp[sl]
        if clamp.any():
            uk = np.clip(vk, u_lo, u_hi)
            drive = self.Ki[sl] * (rk - (y0 + self.Yu[sl] * uk))
            freeze = clamp & ((hi & (drive > 0)) | (lo & (drive < 0)))
            mode = mode + 2 * freeze
        return mode

    def _mode1(self, b, a):
        vy = np.stack([self.Vrow[b], self.Yrow[b]]) @ a
        return int(self.modes(vy[:1], vy[1:], a[self.M:self.M + 1], [b])[0])

    def _events(self, b, mode, a):
        """Event functions of a mode at the augmented state ``a`` (sign changes = switches)."""
        v = self.Vrow[b] @ a
        f = [v - self.u_hi[b], v - self.u_lo[b]]
        if self.clamp[b] and mode != _LIN:
            lim = self.u_hi[b] if mode in (_HIGH, _HIGH_FROZEN) else self.u_lo[b]
            y = self.Yrow[b] @ a + self.Yu[b] * lim
            f.append(self.Ki[b] * (a[self.M] - y))
        return np.array([x if math.isfinite(x) else 1.0 for x in f])

    def split_step(self, b, mode, a0):
        """Redo one step of element ``b`` from ``a0`` in ``mode`` with its switches located.

        Returns ``(state, sliding)``.  Every sign change of an event function inside the step
        is located in turn (up to ``_MAX_SPLITS`` per step): the first one on the remaining
        interval is bracketed by bisection on a ladder ``expm(G h 2^-j)`` (j = 1..20, by
        repeated squaring; used only to locate the root), refined by one secant step; the state
        at the switch is computed directly with ``expm`` and the rest of the step continues in
        the new mode.  ``sliding`` is ``True`` when the new mode at a switch would leave again
        at once (both vector fields point at the switching surface: a sliding motion, e.g. with
        clamping); the rest of that step is then taken in the new mode (chattering of one
        step, O(dt))."""
        dt = self.dt
        a, m, left = a0, mode, dt
        for _ in range(_MAX_SPLITS):
            G0 = self.Gen[b, m]
            end = (self.Psi_full(b, m) if left == dt else expm(G0 * left)) @ a
            f0 = self._events(b, m, a)
            cross = f0 * self._events(b, m, end) < 0
            if not cross.any():  # no switch left in this step (or a double crossing)
                if left == dt and m == mode:
                    return (self.Psi_full(b, self._mode1(b, a)) @ a)[:self.M], False
                return end[:self.M], False
            tau, a_mid, probe, hair = self._locate(b, m, a, left, f0, cross)
            new = self._mode1(b, probe)
            left -= tau
            if left <= 0.0:
                return a_mid[:self.M], False
            # sliding: the new mode, a hair later along its own solution, wants to leave again
            back = self._mode1(b, hair(self.Gen[b, new], a_mid))
            a, m = a_mid, new
            if back != new:
                return (expm(self.Gen[b, new] * left) @ a)[:self.M], True
        return (expm(self.Gen[b, m] * left) @ a)[:self.M], True

    def _locate(self, b, mode, a0, length, f0, cross):
        """First switch of ``mode`` from ``a0`` within ``length``: ``(tau, state at the switch,
        a probe a hair after it along the old mode, hair(G, a) stepping a hair along G)``."""
        G0 = self.Gen[b, mode]
        levels = 20
        # the ladder is built and applied in balanced coordinates a = sc * a_bal
        sc = _balance(G0)
        Gb = G0 * sc[None, :] / sc[:, None]
        ladder = [expm(Gb * (length * 2.0**-levels))]
        for _ in range(levels - 1):
            ladder.append(ladder[-1] @ ladder[-1])
        ladder.reverse()  # ladder[j] = expm(Gb length 2^-(j+1))
        tau_lo, a_lo = 0.0, a0 / sc
        sign0 = np.sign(f0)
        for j, E in enumerate(ladder):
            a_try = E @ a_lo
            f_try = self._events(b, mode, sc * a_try)
            if not np.any(cross & (np.sign(f_try) != sign0)):
                tau_lo, a_lo = tau_lo + length * 2.0 ** -(j + 1), a_try
        h = length * 2.0**-levels
        f_lo = self._events(b, mode, sc * a_lo)
        f_hi = self._events(b, mode, sc * (ladder[-1] @ a_lo))
        frac = [f_lo[i] / (f_lo[i] - f_hi[i]) for i in np.flatnonzero(cross)
                if f_lo[i] * f_hi[i] <= 0 and f_lo[i] != f_hi[i]]
        tau = min(length, tau_lo + h * (min(frac) if frac else 1.0))
        a_mid = expm(G0 * tau) @ a0
        # mode just after the switch: evaluate a hair later along the old-mode solution
        probe = sc * (ladder[-1] @ (ladder[-1] @ (a_mid / sc))) if tau < length else a_mid

        def hair(G, a):
            return expm(G * (2.0 * h)) @ a

        return tau, a_mid, probe, hair

    def Psi_full(self, b, mode):
        return np.vstack([self.Psi[b, mode], self._tail])


def closed_loop_tf(num, den=None, pid: PID | None = None):
    """Closed-loop transfer functions ``(T_r, T_di, T_do)`` from r, d_i, d_o to y (no
    saturation) as ``control.TransferFunction``: an independent oracle by polynomial algebra
    (``G = n/d``, ``C = c_n/c_d``: ``T_r = n c_r/(d c_d + n c_y)``, ``T_di = n c_d/(...)``,
    ``T_do = d c_d/(...)``), not from this module's state-space model.  ``den=None``: ``num`` is
    a plant object (``closed_loop_tf(G, pid=PID(...))``).

    Parameters
    ----------
    num : array_like or plant object
        The plant's numerator, highest power first; with ``den=None`` a whole plant.
    den : array_like, optional
        The plant's denominator, highest power first.
    pid : PID
        The controller (required; by keyword after a plant object).

    Returns
    -------
    T_r, T_di, T_do : control.TransferFunction

    Examples
    --------
    ``G = 1/(s + 1)`` with ``C = 2 + 1/s``: ``T_r = (2 s + 1)/(s^2 + 3 s + 1)``, static gain 1
    from the reference, 0 from an output disturbance (the integrator):

    >>> T_r, T_di, T_do = closed_loop_tf([1.0], [1.0, 1.0], PID(2.0, 1.0))
    >>> [c.tolist() for c in (T_r.num[0][0], T_r.den[0][0])]
    [[2.0, 1.0], [1.0, 3.0, 1.0]]
    >>> float(T_r.dcgain()), float(T_do.dcgain())
    (1.0, 0.0)
    """
    import control

    n, d = _as_pair(num, den)
    if not isinstance(pid, PID):
        raise InputError("closed_loop_tf needs a PID (after a plant object, by keyword: "
                         "closed_loop_tf(plant, pid=PID(...)))")
    pi_n = np.array([pid.Kp, pid.Ki])  # (Kp s + Ki) / s
    if pid.N is None:
        c_d = np.array([1.0, 0.0])
        d_n = np.array([pid.Kd, 0.0, 0.0])  # Kd s^2 / s
        pi_n_full = pi_n
    else:
        c_d = np.polymul([1.0, 0.0], [1.0, pid.N])
        d_n = np.array([pid.Kd * pid.N, 0.0, 0.0])  # Kd N s^2 / (s (s + N))
        pi_n_full = np.polymul(pi_n, [1.0, pid.N])
    c_y = np.polyadd(pi_n_full, d_n)
    c_r = c_y if pid.derivative == "error" else pi_n_full
    char = np.polyadd(np.polymul(d, c_d), np.polymul(n, c_y))
    T_r = control.tf(np.polymul(n, c_r), char)
    T_di = control.tf(np.polymul(n, c_d), char)
    T_do = control.tf(np.polymul(d, c_d), char)
    return T_r, T_di, T_do
