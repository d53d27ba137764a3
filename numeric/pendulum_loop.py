"""One pendulum (cart CIPS or rotary RIPS) under one LTI controller, with actuator saturation, on
the linear or the nonlinear model: the fast single-run simulator behind the interactive GUI of
thesis Section 5.6 (``gui/``).

Why another simulator.  :func:`numeric.cips.simulate_two_loop` runs the two-loop PID of
Fig. 5.2 (batched, exact discretisation of the linear loop) but has neither state feedback
(pole placement, LQR: 5.6.1 (ii)) nor saturation; :func:`numeric.rips.simulate` has both for
the RIPS but only on the nonlinear model; both step numpy arrays, whose per-call overhead
dominates a batch of one (a 10 s nonlinear CIPS run at 1 ms takes seconds).  Section 5.6
simulates *every* controller on the linear *or* the nonlinear model with the hardware's
actuator limit and must answer at once, so this module steps one loop with its right-hand side
in plain Python floats: classical RK4 (:func:`numeric.discretise.rk4_step`, the kernel of the
batched simulators too) on the small array ``[plant state, controller state]`` with the
controller output ``u`` evaluated (and saturated) at every stage.  The nonlinear right-hand
sides are the SymPy models of :mod:`derive.models.cips` (Lagrange, the parameter groups of
``grouped_equations_of_motion``) and :mod:`derive.models.rips` (Euler-Lagrange (B.1)-(B.3)),
turned into ``math``-module code by :func:`derive.codegen.generate` (``backend="math"``:
scalar code; its numpy backend generates code for batches): the generated functions are
:func:`numeric.models.cips.accelerations_fn` and
:func:`numeric.models.rips.accelerations_fixed_fn`, the same ones (with the numpy backend) as
the batched simulators'.  Nothing is typed from the thesis.

API
---
- :class:`Plant` (``A``, ``B``, a scalar nonlinear ``rhs``, ``state_names``, ``tracked``):
  :func:`cips_plant` ``(params)`` (states ``x, xd, theta, thetad``, the thesis's angle; input
  ``u`` with ``F = ka u``; linear model = :func:`numeric.cips.linear_model` ``"linearised"``
  exact set with the friction b, d, i.e. the Jacobian of the nonlinear model) and
  :func:`rips_plant` ``(params)`` (states ``theta, alpha, thetad, alphad``, input the motor
  voltage; :func:`numeric.rips.linear_model`, corrected reading with damping).
- :class:`Controller` ``(Ak, Bk, Ck, Dk)``: ``z' = Ak z + Bk y``, ``u = Ck z + Dk y`` with
  ``y = [r, X_0, X_1, X_2, X_3]`` (reference, full plant state).
  :func:`state_feedback` ``(K, nbar)``: ``u = nbar r - K X``; :func:`reference_gain`
  ``(A, B, K, out)``: the ``nbar`` that makes the static gain from ``r`` to ``X_out`` one (the
  reference scaled by a gain of 5.6.1 (ii)); :func:`cips_two_loop_pid` ``(gains, N)``: the
  two-loop PID of Fig. 5.2 / [1], ``u = C2[0 - theta] - C1[r - x]`` (``1 - P1 C1 + P2 C2 = 0``),
  derivative on the measurement, ideal (``N=None``: the velocity states) or filtered
  ``Kd N s/(s + N)`` started at steady state (no derivative kick), as
  :func:`numeric.cips.simulate_two_loop`; :func:`from_rips_controller` (a
  :class:`numeric.rips.Controller`, e.g. :func:`numeric.rips.pid_pair`, whose input is
  ``[r, theta_m, alpha_m]``).  The loop integrators are merged into one state (a minimal
  realisation: separate ones leave an unobservable mode at s = 0) and filters start at steady
  state.
- :func:`closed_loop_matrix` ``(plant, controller)``: the linear closed loop (no saturation).
- :func:`simulate` ``(plant, controller, t, x0, reference=0.0, *, model="linear"|"nonlinear",
  u_limit=None, substeps=None) -> LoopResult`` (``t``, ``X [nt, 4]``, ``u`` = the saturated
  plant input, ``u_demand`` = the controller output, ``r``, ``saturated`` fraction,
  ``diverged_at``, ``settings``, ``state_names``; a :class:`numeric.response.Response`).
  ``substeps=None`` picks the RK4 step from the spectral radius rho of the linear closed loop:
  ``h <= 0.5/rho`` (``|h lambda| <= 0.5``: the fastest mode integrated to ~3e-4 per step, the
  slow ones far better) and ``h <= dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from derive.errors import InputError
from numeric.discretise import rk4_step
from numeric.response import Response
from numeric.validate import finite, uniform_grid

__all__ = [
    "Plant",
    "Controller",
    "LoopResult",
    "cips_plant",
    "rips_plant",
    "state_feedback",
    "reference_gain",
    "cips_two_loop_pid",
    "from_rips_controller",
    "closed_loop_matrix",
    "simulate",
]

MODELS = ("linear", "nonlinear")
#: RK4 step rule: |h * lambda_max| of the linear closed loop.
H_RHO = 0.5
MAX_STEPS = 2_000_000
#: A state beyond this is taken as diverged (the pendulum has fallen / the loop blew up).
DIVERGED = 1e6


@dataclass(frozen=True)
class Plant:
    """A pendulum plant: linear model ``X' = A X + B v``, scalar nonlinear ``rhs(X, v)``.

    Parameters
    ----------
    name : str
        ``"cips"`` or ``"rips"``.
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
        The linear model.
    rhs : callable
        ``rhs(X, v) -> dX/dt`` (four floats in, a 4-tuple out): the nonlinear model.
    state_names : tuple of str
        The names of the four states.
    tracked : int
        The index of the state the reference acts on.
    params : dict
        The parameters the plant was built with.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    rhs: object = field(repr=False)
    state_names: tuple
    tracked: int
    params: dict


@dataclass(frozen=True)
class Controller:
    """``z' = Ak z + Bk y``, ``u = Ck z + Dk y``, ``y = [r, X_0..X_3]``; ``z0`` is filled by
    ``initial(y0)`` (filter states at steady state) when given.

    Parameters
    ----------
    Ak : array_like, shape (n, n)
    Bk : array_like, shape (n, 5)
    Ck : array_like, shape (1, n)
    Dk : array_like, shape (1, 5)
        The controller's matrices (finite; ``n = 0``: a static gain).
    label : str, optional
        Its name in figures and ``settings``.
    initial : callable or None, optional
        ``initial(y0) -> z0``, the initial controller state for the initial input ``y0``
        (default: zero).
    """

    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray
    label: str = ""
    initial: object = field(default=None, repr=False)

    def __post_init__(self):
        Ak = np.atleast_2d(np.asarray(self.Ak, float)) if np.size(self.Ak) else np.zeros((0, 0))
        n = Ak.shape[0]
        Bk = np.asarray(self.Bk, float).reshape(n, 5)
        Ck = np.asarray(self.Ck, float).reshape(1, n)
        Dk = np.asarray(self.Dk, float).reshape(1, 5)
        for M, name in ((Ak, "Ak"), (Bk, "Bk"), (Ck, "Ck"), (Dk, "Dk")):
            if not np.all(np.isfinite(M)):
                raise InputError(f"controller matrix {name} must be finite")
        if Ak.shape != (n, n):
            raise InputError("controller matrix Ak must be square")
        object.__setattr__(self, "Ak", Ak)
        object.__setattr__(self, "Bk", Bk)
        object.__setattr__(self, "Ck", Ck)
        object.__setattr__(self, "Dk", Dk)

    @property
    def order(self) -> int:
        return self.Ak.shape[0]


@dataclass
class LoopResult(Response):
    """``t`` [nt]; ``X`` [nt, 4]; ``u`` the plant input (saturated), ``u_demand`` the controller
    output, ``r`` the reference [nt]; ``saturated``: fraction of samples at the limit;
    ``diverged_at``: first time a state left ``|X| < DIVERGED`` (None if never);
    ``state_names`` of ``X``.  A :class:`numeric.response.Response` of one case: its signals
    are given batch first, time last (``X`` as ``[1, 4, nt]``, ``u`` as ``[1, nt]``)."""

    t: np.ndarray
    X: np.ndarray
    u: np.ndarray
    u_demand: np.ndarray
    r: np.ndarray
    saturated: float
    diverged_at: float | None
    settings: dict = field(default_factory=dict)
    state_names: tuple = ()

    SIGNALS = ("X", "u", "u_demand", "r")
    OUTPUTS = ("X",)
    INPUTS = ("u",)
    STATES = ("X",)
    LABELS = {"X": "state_names"}

    def _batched(self, name, a):
        return a.T[None] if a.ndim == 2 else a[None]

    def _divergence_index(self):
        if self.diverged_at is None:
            return np.array([-1])
        return np.array([int(np.searchsorted(np.asarray(self.t, float), self.diverged_at))])


# ------------------------------------------------------------------------------- plants
def cips_plant(params=None) -> Plant:
    """The CIPS (:class:`numeric.cips.Params`, default Table 5.1 with g = 9.81, ka = 15):
    states ``(x, xd, theta, thetad)`` in the thesis's angle (the negative of Appendix A's),
    input ``u`` (``F = ka u``); the linear model is the Jacobian of the nonlinear one.

    Parameters
    ----------
    params : Params, dict or None, optional
        The CIPS parameters (:class:`numeric.cips.Params` or a dict of them; default Table 5.1
        with the recorded settings).

    Returns
    -------
    Plant
    """
    from numeric import cips
    from numeric.models import cips as mcips

    p = params if isinstance(params, cips.Params) else cips._param_list(params)[0]
    A, B, _ = cips.linear_model(p, set="exact", model="linearised", damping=True)
    acc = mcips.accelerations_fn("math")
    sigma = p.J + p.m * p.l**2
    kappa = p.m * p.l
    Mt = p.Mc + p.m
    g, b, d, ka = p.g, p.b, p.d, p.ka

    def rhs(X, v):
        # the Lagrange accelerations take Appendix A's angle theta_A = -theta
        a = acc(X[1], -X[2], -X[3], ka * v, sigma, kappa, Mt, g, b, d)
        xdd, thdd_a = a["xdd"], a["thdd"]
        return (X[1], xdd, X[3], -thdd_a)

    return Plant("cips", A, B, rhs, ("x", "xdot", "theta", "thetadot"), 0, p.as_dict())


def rips_plant(params: dict | None = None) -> Plant:
    """The RIPS (Table B.1 with ``params`` overriding, :func:`numeric.rips.resolve`): states
    ``(theta, alpha, thetad, alphad)``, input the motor voltage.

    Parameters
    ----------
    params : dict or None, optional
        Overrides of Table B.1 (:func:`numeric.rips.resolve`).

    Returns
    -------
    Plant

    Examples
    --------
    >>> P = rips_plant()
    >>> P.name, P.state_names[:2], P.A.shape
    ('rips', ('theta', 'alpha'), (4, 4))
    """
    from numeric import rips
    from numeric.models import rips as mrips

    p = rips.resolve(params)
    A, B, _, _ = rips.linear_model(p)
    acc = mrips.accelerations_fixed_fn(tuple(float(p[n]) for n in rips.PARAM_NAMES), False,
                                       "math")

    def rhs(X, v):
        a = acc(X[1], X[2], X[3], v)
        return (X[2], X[3], a["thdd"], a["aldd"])

    return Plant("rips", A, B, rhs, ("theta", "alpha", "thetadot", "alphadot"), 0, p)


# --------------------------------------------------------------------------- controllers
def state_feedback(K, nbar: float = 1.0, label: str = "state feedback") -> Controller:
    """``u = nbar r - K X`` (full-state feedback; no controller state).

    Parameters
    ----------
    K : array_like, 4 entries
        The state-feedback gain.
    nbar : float, optional
        The reference gain (:func:`reference_gain`).
    label : str, optional
        The controller's name.

    Returns
    -------
    Controller

    Examples
    --------
    >>> c = state_feedback([1.0, 2.0, 3.0, 4.0], nbar=0.5)
    >>> c.order, c.Dk.tolist()
    (0, [[0.5, -1.0, -2.0, -3.0, -4.0]])
    """
    K = np.asarray(K, float).reshape(-1)
    if K.size != 4:
        raise InputError(f"the state-feedback gain needs 4 entries, got {K.size}")
    nbar = finite(nbar, "reference gain")
    return Controller(np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)),
                      np.concatenate([[nbar], -K]), label)


def reference_gain(A, B, K, out: int = 0) -> float:
    """``nbar = -1 / (e_out^T (A - B K)^-1 B)``: the static gain from ``r`` to ``X_out`` of
    ``X' = (A - B K) X + B nbar r`` is one (reference tracking by a gain, 5.6.1 (ii)).

    Parameters
    ----------
    A : array_like, shape (4, 4)
    B : array_like, shape (4, 1)
        The plant's linear model.
    K : array_like, 4 entries
        The state-feedback gain.
    out : int, optional
        The index of the tracked state.

    Returns
    -------
    float

    Examples
    --------
    A double integrator ``X = (x, xd)`` under ``u = -K X`` tracks ``x`` with ``nbar = K_1``:

    >>> float(reference_gain([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], [4.0, 3.0]))
    4.0
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(-1, 1)
    Acl = A - B @ np.asarray(K, float).reshape(1, -1)
    try:
        dc = -np.linalg.solve(Acl, B)[out, 0]
    except np.linalg.LinAlgError:
        raise InputError("the closed loop has a pole at s = 0: no reference gain") from None
    if not math.isfinite(dc) or abs(dc) < 1e-12:
        raise InputError("the tracked output has no static gain from the input: no "
                         "reference gain")
    return 1.0 / dc


def cips_two_loop_pid(gains, N: float | None = None, label: str = "two-loop PID") -> Controller:
    """The two-loop PID of Fig. 5.2 / [1]: ``u = C2[0 - theta] - C1[r - x]``,
    ``gains = (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)`` (cart loop C1, angle loop C2), the derivative
    on the measurement: ideal (``N=None``, from the velocity states) or ``Kd N s/(s + N)`` with
    the filter started at steady state (the derivative term is 0 at t = 0).

    Parameters
    ----------
    gains : sequence of 6 floats
        ``(Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)``.
    N : float or None, optional
        The derivative filter (positive); ``None``: an ideal derivative.
    label : str, optional
        The controller's name.

    Returns
    -------
    Controller

    Examples
    --------
    The two integrators merge into one state; each filtered derivative adds one:

    >>> from derive.cips_mass import GAINS_LQR as gains  # the printed design (5.17)
    >>> cips_two_loop_pid(gains).order, cips_two_loop_pid(gains, N=100.0).Ak.diagonal().tolist()
    (1, [0.0, -100.0, -100.0])
    """
    g = [finite(v, f"gain {k}") for k, v in zip(("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2"),
                                                np.ravel(gains), strict=True)]
    if len(g) != 6:
        raise InputError("the two-loop PID needs 6 gains Kp1, Ki1, Kd1, Kp2, Ki2, Kd2")
    kp1, ki1, kd1, kp2, ki2, kd2 = g
    # y = [r, x, xd, theta, thetad]; states: z1 = int(r - x), z2 = int(-theta), filters w_j
    rows_B, C, idx = [], [], {}
    rows_B.append([1.0, -1.0, 0, 0, 0])
    rows_B.append([0, 0, 0, -1.0, 0])
    C += [-ki1, ki2]
    D = np.array([-kp1, kp1, 0.0, -kp2, 0.0])
    q = {1: np.array([0, -1.0, 0, 0, 0]), 2: np.array([0, 0, 0, -1.0, 0])}  # -x, -theta
    sign = {1: -1.0, 2: 1.0}
    kd = {1: kd1, 2: kd2}
    if N is not None:
        N = finite(N, "derivative filter N")
        if N <= 0:
            raise InputError(f"derivative filter N must be positive, got {N}")
    for j in (1, 2):
        if kd[j] == 0:
            continue
        if N is None:  # ideal: Kd d/dt(-y) from the velocity state
            D = D + sign[j] * kd[j] * (-np.eye(5)[2 if j == 1 else 4])
        else:  # w' = q - N w,  D = Kd N (q - N w)
            idx[j] = 2 + len(idx)
            rows_B.append(list(q[j]))
            C.append(sign[j] * kd[j] * N * (-N))
            D = D + sign[j] * kd[j] * N * q[j]
    n = len(rows_B)
    Ak = np.zeros((n, n))
    for i in idx.values():
        Ak[i, i] = -N
    return _minimal(Ak, np.array(rows_B, float), np.array(C, float), D, label)


def _minimal(Ak, Bk, Ck, Dk, label) -> Controller:
    """Merge the pure integrators (states with zero rows and columns of ``Ak``) into one state
    ``z = sum_i Ck_i z_i`` (two loop integrators feed one sum, so separately they leave an
    unobservable mode at s = 0, as :func:`numeric.cips.simulate_two_loop`'s shared integrator
    avoids), and start every other (filter) state at steady state for the initial input ``y0``
    (``Ak`` diagonal there: ``z_i = -Bk_i y0 / Ak_ii``; no derivative kick)."""
    Ak, Bk, Ck = (np.asarray(M, float) for M in (Ak, Bk, Ck))
    Ck = Ck.reshape(-1)
    n = Ak.shape[0]
    integ = [i for i in range(n) if not Ak[i].any() and not Ak[:, i].any()]
    if len(integ) >= 2:
        keep = [i for i in range(n) if i not in integ]
        Bi = Ck[integ] @ Bk[integ]
        Ak = np.block([[np.zeros((1, 1)), np.zeros((1, len(keep)))],
                       [np.zeros((len(keep), 1)), Ak[np.ix_(keep, keep)]]])
        Bk = np.vstack([Bi, Bk[keep]])
        Ck = np.concatenate([[1.0], Ck[keep]])
        n = Ak.shape[0]
    off = Ak - np.diag(np.diag(Ak))
    if off.any():
        raise InputError("controller states must be integrators or first-order filters")
    diag = np.diag(Ak).copy()
    Bk_ = Bk.copy()

    def initial(y0):
        z = np.zeros(n)
        f = diag != 0
        z[f] = -(Bk_[f] @ y0) / diag[f]
        return z

    return Controller(Ak, Bk, Ck, Dk, label, initial)


def from_rips_controller(c) -> Controller:
    """A :class:`numeric.rips.Controller` (input ``[r, theta_m, alpha_m]``) in this module's
    form (input ``[r, theta, alpha, thetad, alphad]``: the velocity columns are zero), its
    integrators merged and its filters started at steady state (:func:`_minimal`).

    Parameters
    ----------
    c : numeric.rips.Controller
        The controller (input ``[r, theta_m, alpha_m]``).

    Returns
    -------
    Controller

    Examples
    --------
    The PID pair of :func:`numeric.rips.pid_pair` has four states, two of them integrators:

    >>> from numeric import rips
    >>> pair = rips.pid_pair((1.0, 0.5, 0.1, 30.0, 0.0, 2.0))
    >>> pair.Ak.shape[0], from_rips_controller(pair).order
    (4, 3)
    """
    n = c.Ak.shape[0]
    Bk = np.zeros((n, 5))
    Bk[:, :3] = c.Bk
    Dk = np.zeros(5)
    Dk[:3] = c.Dk[0]
    return _minimal(c.Ak, Bk, c.Ck, Dk, c.label)


def closed_loop_matrix(plant: Plant, controller: Controller) -> np.ndarray:
    """The linear closed loop (no saturation) in ``[X, z]``: ``[[A + B Dx, B Ck], [Bx, Ak]]``
    (``Dx``, ``Bx``: the state columns of ``Dk``, ``Bk``).

    Parameters
    ----------
    plant : Plant
        The plant.
    controller : Controller
        The controller.

    Returns
    -------
    ndarray, shape (4 + n, 4 + n)

    Examples
    --------
    With state feedback it is ``A - B K``:

    >>> import numpy as np
    >>> P = rips_plant()
    >>> K = np.array([-1.0, 16.8, -0.5, 1.25])
    >>> M = closed_loop_matrix(P, state_feedback(K))
    >>> bool(np.allclose(M, P.A - P.B.reshape(4, 1) @ K[None, :]))
    True
    """
    A, B = plant.A, plant.B.reshape(4, 1)
    c = controller
    n = c.order
    M = np.zeros((4 + n, 4 + n))
    M[:4, :4] = A + B @ c.Dk[:, 1:]
    M[:4, 4:] = B @ c.Ck
    M[4:, :4] = c.Bk[:, 1:]
    M[4:, 4:] = c.Ak
    return M


# ------------------------------------------------------------------------------ simulate
def _reference(reference, t) -> np.ndarray:
    if callable(reference):
        r = np.asarray(reference(t), float)
    else:
        r = np.asarray(reference, float)
    r = np.broadcast_to(r, t.shape).astype(float) if r.ndim == 0 else r.astype(float)
    if r.shape != t.shape or not np.all(np.isfinite(r)):
        raise InputError(f"the reference must be a finite number or [{t.size}] samples")
    return r


def simulate(plant: Plant, controller: Controller, t, x0, reference=0.0, *,
             model: str = "linear", u_limit: float | None = None,
             substeps: int | None = None) -> LoopResult:
    """Run ``controller`` on ``plant`` from ``x0`` (4 states) over the uniform grid ``t``
    (module docstring).  The reference is linear between its samples; ``u_limit``: the plant
    input is ``clip(u, -u_limit, u_limit)``.

    Parameters
    ----------
    plant : Plant
        The plant (:func:`cips_plant`, :func:`rips_plant`).
    controller : Controller
        The controller.
    t : array_like
        The uniform time grid.
    x0 : array_like, 4 entries
        The initial plant state.
    reference : float, array_like or callable, optional
        The reference (a number, ``[nt]`` samples or a callable of ``t``).
    model : {"linear", "nonlinear"}, optional
        The plant model.
    u_limit : float or None, optional
        The actuator limit (positive; ``None``: none).
    substeps : int or None, optional
        RK4 steps per sample (``None``: from the closed loop's spectral radius).

    Returns
    -------
    LoopResult

    Examples
    --------
    An LQR design on the RIPS's linear model moves the nonlinear arm to 0.5 rad with the
    reference gain of :func:`reference_gain`:

    >>> import control, numpy as np
    >>> P = rips_plant()
    >>> K = control.lqr(P.A, P.B, np.diag([1.0, 1.0, 0.0, 0.0]), 1.0)[0]
    >>> c = state_feedback(K, reference_gain(P.A, P.B, K))
    >>> res = simulate(P, c, np.linspace(0.0, 5.0, 501), [0.0, 0.0, 0.0, 0.0], reference=0.5,
    ...                model="nonlinear", u_limit=5.0)
    >>> round(float(res.X[-1, 0]), 6), res.diverged_at
    (0.5, None)
    """
    t, dt = uniform_grid(t)
    if model not in MODELS:
        raise InputError(f"model must be 'linear' or 'nonlinear', got {model!r}")
    x0 = np.asarray(x0, float).reshape(-1)
    if x0.size != 4 or not np.all(np.isfinite(x0)):
        raise InputError("the initial state needs 4 finite numbers")
    lim = None
    if u_limit is not None:
        lim = finite(u_limit, "actuator limit")
        if lim <= 0:
            raise InputError(f"the actuator limit must be positive, got {lim}")
    r = _reference(reference, t)
    c = controller
    n = c.order
    Mcl = closed_loop_matrix(plant, c)
    rho = float(np.max(np.abs(np.linalg.eigvals(Mcl)))) if Mcl.size else 0.0
    if substeps is None:
        substeps = max(1, math.ceil(dt * rho / H_RHO - 1e-9)) if rho > 0 else 1
    elif isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise InputError(f"substeps must be a positive integer, got {substeps!r}")
    if substeps * (t.size - 1) > MAX_STEPS:
        raise InputError(f"the closed loop is too fast for this horizon ({substeps} RK4 "
                         f"steps per sample of {dt:g} s); shorten the run or slow the design")
    h = dt / substeps
    y0 = np.concatenate([[r[0]], x0])
    z0 = c.initial(y0) if c.initial is not None else np.zeros(n)

    # plain-float copies for the inner loop
    A = [list(map(float, row)) for row in plant.A]
    Bv = [float(v) for v in plant.B.reshape(-1)]
    Ak = [list(map(float, row)) for row in c.Ak]
    Bk = [list(map(float, row)) for row in c.Bk]
    Ck = [float(v) for v in c.Ck.reshape(-1)]
    Dk = [float(v) for v in c.Dk.reshape(-1)]
    lin = model == "linear"
    f_nl = plant.rhs
    hi = lim if lim is not None else math.inf

    a = [tuple(row) for row in A]
    Dr, D0, D1, D2, D3 = Dk
    ctrl_rows = [(tuple(Ak[i]), *Bk[i]) for i in range(n)]
    zc = tuple(Ck)

    def deriv(s, rr):
        """``(d[X, z]/dt, u, v)`` at the state ``s = [X, z]`` (numpy; plain floats inside)."""
        vals = s.tolist()
        X = vals[:4]
        z = vals[4:]
        x0_, x1_, x2_, x3_ = X
        u = Dr * rr + D0 * x0_ + D1 * x1_ + D2 * x2_ + D3 * x3_
        for ci, zi in zip(zc, z, strict=False):
            u += ci * zi
        v = -hi if u < -hi else (hi if u > hi else u)
        if lin:
            dX = [ai[0] * x0_ + ai[1] * x1_ + ai[2] * x2_ + ai[3] * x3_ + bi * v
                  for ai, bi in zip(a, Bv, strict=False)]
        else:
            dX = f_nl(X, v)
        dz = [sum(aij * zj for aij, zj in zip(ai, z, strict=False)) + br * rr + b0 * x0_ + b1 * x1_
              + b2 * x2_ + b3 * x3_ for ai, br, b0, b1, b2, b3 in ctrl_rows]
        return np.array([*dX, *dz]), u, v

    def f(s, rr):
        return deriv(s, rr)[0]

    nt = t.size
    Xout = np.full((nt, 4), np.nan)
    U = np.full(nt, np.nan)
    Ud = np.full(nt, np.nan)
    S = np.array([*(float(v) for v in x0), *(float(v) for v in z0)])  # [X, z]
    diverged = None
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(nt):
                dS1, u1, v1 = deriv(S, r[k])
                Xout[k] = S[:4]
                U[k], Ud[k] = v1, u1
                if k + 1 == nt:
                    break
                r0, r1 = r[k], r[k + 1]
                for j in range(substeps):
                    ra = r0 + (r1 - r0) * (j / substeps)
                    rm = r0 + (r1 - r0) * ((j + 0.5) / substeps)
                    rb = r0 + (r1 - r0) * ((j + 1) / substeps)
                    if j:
                        dS1 = f(S, ra)
                    S = rk4_step(f, S, h, (ra, rm, rb), k1=dS1)
                if not all(abs(v) < DIVERGED for v in S[:4].tolist()):
                    diverged = float(t[k + 1])
                    break
    except (OverflowError, ValueError, ZeroDivisionError):
        diverged = float(t[min(k + 1, nt - 1)])
    settings = {
        "model": model, "plant": plant.name, "controller": c.label, "dt": dt,
        "substeps": substeps, "rk4_step": h, "closed_loop_spectral_radius": rho,
        "u_limit": lim, "method": "classical RK4, u evaluated (and saturated) at every stage",
    }
    valid = np.isfinite(U)
    sat = float(np.mean(U[valid] != Ud[valid])) if lim is not None and valid.any() else 0.0
    return LoopResult(t=t, X=Xout, u=U, u_demand=Ud, r=r, saturated=sat, diverged_at=diverged,
                      settings=settings, state_names=tuple(plant.state_names))
