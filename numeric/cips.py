"""Cart inverted pendulum system (CIPS): Table 5.1 parameters, numeric linear models and transfer
functions, and a batched simulator of the two-loop PID control of Fig. 5.2 (thesis Section 5.3,
(5.14)-(5.16), 5.5.4), for the linear and the nonlinear model.

The formulas come from :mod:`derive.models.cips` (Lagrange) through code generation: the
generated functions are :mod:`numeric.models.cips` (``derive.codegen.generate``); nothing here is
typed from the thesis except Table 5.1.

API
---
- ``TABLE_5_1`` (as printed, g = 9.8), ``Params(Mc, m, l, J, g, b, d, ka)`` (frozen dataclass,
  defaults = Table 5.1 with the recorded settings ``g = 9.81``, ``ka = 15``; ``.replace(**kw)``),
  ``table_5_1(g=9.81, ka=15.0) -> Params``, ``PARAMETER_SETTINGS`` (value + reason of g, ka).
- ``coefficients(params=None, set="exact"|"approximated", input="u") -> dict(sigma, psi, b1, b2,
  a2)`` (floats; arrays if ``params`` is a sequence).
- ``linear_model(params=None, set="exact", model="linearised"|"thesis", angle_sign=-1,
  damping=None, input="u") -> (A, B, C)``: ``"linearised"`` = the Jacobian of the nonlinear model
  (with the friction b, d unless ``damping=False``; ``set="approximated"``: first order in the
  coupling m l); ``"thesis"`` = the reduced plants ``P1 = b1/s^2``, ``P2 = +b2/(s^2 - a2)``
  (thesis angle) realised as ``xdd = b1 v``, ``thdd = a2 th + b2 v`` (b = d = 0).
  States (x, xd, theta, thetad), outputs (x, theta).
- ``transfer_functions(params=None, set="exact", model="linearised", angle_sign=-1,
  damping=False, input="u") -> (Px, Ptheta)`` (``control.TransferFunction``; from the symbolic
  transfer functions by code generation, for "thesis" ``b1/s^2`` and ``b2/(s^2 - a2)``).
- ``nonlinear_rhs(X, F, params) -> Xdot`` (``X`` = [..., 4] Appendix A angle),
  ``energy(X, params) -> T + V``.
- ``simulate_two_loop(C1, C2, t, *, params=None, model="thesis"|"linearised"|"nonlinear",
  set="exact", damping=None, theta0=0.1, x0=0.0, N=None, kick=False, input_gain=1.0,
  input_delay=0.0, delay_method="buffer"|"pade", pade_order=4, output_noise=None,
  noise_std=0.0, seed=0, input_disturbance=0.0, x_ref=0.0, theta_ref=0.0, substeps=1,
  method="rk4"|"DOP853"|..., rtol=1e-10, atol=1e-12) -> CipsSimResult`` with ``t``, ``x``,
  ``theta``, ``u``, ``v``, ``x_measured``, ``theta_measured`` [B, nt], ``states`` [B, 4, nt],
  ``settings`` (model, set, method, seed, delay method, parameter sets, ...).  ``set`` and
  ``damping`` select the linear model (as :func:`linear_model`); for ``"nonlinear"``,
  ``damping=False`` sets b = d = 0 and ``set`` is ignored.
- ``closed_loop_poles(C1, C2, params=None, *, model="thesis", set="exact", damping=None, N=None,
  input_gain=1.0, input_delay=0.0, pade_order=4) -> list[ndarray]`` (Padé delay; linear models).
- ``closed_loop_matrices(...)``: the per-element closed-loop matrices used by the linear
  simulator (for oracles).

The loop (Fig. 5.2, (5.14)): ``x`` and the thesis's ``theta`` are measured (plus output noise),
``e_x = x_ref - x_m``, ``e_th = theta_ref - theta_m``, ``u = C2[e_th] - C1[e_x]``, so that the
characteristic equation is ``1 - P1 C1 + P2 C2 = 0``.  The plant input is
``v = input_gain * u(t - input_delay) + input_disturbance`` (in units of u; the force is
``F = ka v``).  ``C_n`` are :class:`numeric.simulate.PID` (``Kp + Ki/s + Kd s`` or filtered
``Kd N s/(s + N)``; ``derivative="error"`` or ``"measurement"``); ``N`` overrides their filter.
Realisation: one shared integrator ``z' = Ki2 e_th - Ki1 e_x`` (a minimal realisation of the
two integrators) and one filter state per filtered loop.  ``kick=False`` (default, the ERRATA
convention "no derivative kick") starts each filter at steady state for the initial
measurement (the derivative term is 0 at t = 0); ``kick=True`` starts it at 0.

Why our own simulator: :func:`numeric.simulate.simulate` is a SISO unity-feedback loop, and
python-control simulates one interconnected system at a time (``forced_response``; used as the
oracle in ``tests/test_cips_sim.py``) with no delay buffer; scipy's ``solve_ivp`` is not
vectorised over a batch.  Here the whole batch (controllers x parameter sets x gains x delays)
steps at once.

Methods.  Linear models: exact discretisation of the closed loop (matrix exponential of the
augmented generator, :func:`numeric.discretise.exact_step`), signals (references, noise,
disturbance) linear between samples (first-order hold), so without delay the result is the exact
closed-loop response to those signals.  Input delay: ``"buffer"`` (default) keeps the history
of u on the grid and feeds ``u(t - tau)`` linearly interpolated between samples (needs
``tau = 0`` or a multiple of dt, so the jump of ``u(t - tau)`` at ``t = tau`` (u = 0 before
t = 0) falls on the grid and is taken exactly; O(dt^2) because u is interpolated between its
samples; the grid values of ``u(t - tau)`` are the exact shifted samples);
``"pade"`` inserts a Padé approximation of order ``pade_order`` (``control.pade``) and is
then an exact LTI simulation of the approximated delay.  Nonlinear model: fixed-step classical
RK4 on the refined grid ``dt/substeps``, vectorised over the batch (signals and the delayed u
linearly interpolated at the stages), or ``method=`` any :func:`scipy.integrate.solve_ivp`
method (one element at a time, for tight-tolerance checks; no delay buffer).  Output noise:
``noise_std`` (scalar or (std_x, std_theta)) draws white Gaussian samples on the grid with
``numpy.random.default_rng(seed)`` (recorded in ``settings``), linear between samples; and/or
``output_noise={"x": signal, "theta": signal}`` (scalar, [nt], [B, nt] or callable of t).
Batch: ``C1``, ``C2``, ``params``, ``input_gain``, ``input_delay`` may each be one value or a
sequence of length B; signals may be [B, nt].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from derive import inputs
from derive.errors import InputError
from derive.models import cips as dcips
from numeric.discretise import exact_step, hold_generator, rk4_step
from numeric.models import cips as mcips
from numeric.response import Response
from numeric.simulate import PID
from numeric.validate import finite, signal_array, uniform_grid

__all__ = [
    "TABLE_5_1",
    "PARAMETER_SETTINGS",
    "Params",
    "table_5_1",
    "coefficients",
    "linear_model",
    "transfer_functions",
    "nonlinear_rhs",
    "energy",
    "CipsSimResult",
    "simulate_two_loop",
    "closed_loop_matrices",
    "closed_loop_poles",
]

#: Table 5.1 as printed (F is the force range +-20 N).
TABLE_5_1 = {k: float(v) for k, v in inputs.values("table_5_1").items()}

PARAMETER_SETTINGS = {
    "g": {"value": 9.81, "reason": "g = 9.81 reproduces the printed b1, b2, a2 (Table 5.1 "
          "prints 9.8); ERRATA"},
    "ka": {"value": 15.0, "reason": "actuator (DC motor) gain 15 of 5.5.2.3 / [1]: F = 15 u, "
           "multiplies b1 and b2 (not a2)"},
}

_PNAMES = ("Mc", "m", "l", "J", "g", "b", "d", "ka")
MODELS = ("thesis", "linearised", "nonlinear")
_R_X, _R_TH, _N_X, _N_TH, _D_I, _U_DEL = range(6)
_NSIG = 6


@dataclass(frozen=True)
class Params:
    """CIPS parameters (SI units); defaults: Table 5.1 with g = 9.81 and ka = 15.

    Parameters
    ----------
    Mc, m : float
        The cart's and the pendulum's mass [kg] (positive).
    l : float
        The distance from the pivot to the pendulum's centre of mass [m] (positive).
    J : float
        The pendulum's moment of inertia [kg m^2] (positive).
    g : float
        The gravitational acceleration [m/s^2] (positive).
    b, d : float
        The cart's and the pivot's friction coefficients (``>= 0``).
    ka : float
        The actuator gain, ``F = ka u`` (positive).
    """

    Mc: float = 2.4
    m: float = 0.23
    l: float = 0.4
    J: float = 0.099
    g: float = 9.81
    b: float = 0.055
    d: float = 0.005
    ka: float = 15.0

    def __post_init__(self):
        for name in _PNAMES:
            v = finite(getattr(self, name), name)
            if name in ("b", "d"):
                if v < 0:
                    raise InputError(f"{name} must be >= 0, got {v}")
            elif v <= 0:
                raise InputError(f"{name} must be positive, got {v}")
            object.__setattr__(self, name, v)

    def replace(self, **kw) -> Params:
        """A copy with some parameters changed (:func:`dataclasses.replace`, checked).

        Parameters
        ----------
        **kw : float
            New values by name (``Mc, m, l, J, g, b, d, ka``); an unknown name is an
            :class:`~derive.errors.InputError`.

        Returns
        -------
        Params

        Examples
        --------
        >>> table_5_1(g=9.8).replace(g=9.81) == Params()
        True
        """
        unknown = set(kw) - set(_PNAMES)
        if unknown:
            raise InputError(f"unknown CIPS parameter(s): {sorted(unknown)}")
        return replace(self, **kw)

    def as_dict(self) -> dict:
        """The parameters as ``{name: value}`` (for ``settings`` and JSON)."""
        return asdict(self)

    def values(self) -> tuple:
        """The values in the order ``(Mc, m, l, J, g, b, d, ka)`` of the generated code's
        arguments."""
        return tuple(getattr(self, n) for n in _PNAMES)


def table_5_1(g: float = 9.81, ka: float = 15.0) -> Params:
    """Table 5.1 (M_c = 2.4, m = 0.23, l = 0.4, J = 0.099, b = 0.055, d = 0.005) with g, ka.

    Parameters
    ----------
    g : float, optional
        The gravitational acceleration (the recorded setting 9.81; Table 5.1 prints 9.8).
    ka : float, optional
        The actuator gain (the recorded setting 15).

    Returns
    -------
    Params

    Examples
    --------
    The defaults of :class:`Params` are this table with the recorded settings:

    >>> table_5_1() == Params(), table_5_1(g=9.8) == Params()
    (True, False)
    """
    t = TABLE_5_1
    return Params(Mc=t["Mc"], m=t["m"], l=t["l"], J=t["J"], g=g, b=t["b"], d=t["d"], ka=ka)


def _param_list(params) -> list[Params]:
    if params is None:
        return [Params()]
    if isinstance(params, Params):
        return [params]
    if isinstance(params, dict):
        unknown = set(params) - set(_PNAMES)
        if unknown:
            raise InputError(f"unknown CIPS parameter(s): {sorted(unknown)}")
        return [Params(**params)]
    if isinstance(params, Sequence) and params and all(isinstance(p, Params) for p in params):
        return list(params)
    raise InputError("params must be a Params, a dict of parameters or a list of Params")


def _param_arrays(plist):
    return [np.array([getattr(p, n) for p in plist]) for n in _PNAMES]


# ------------------------------------------------------------------------------ models
def _check_set(set_):
    if set_ not in dcips.SETS:
        raise InputError(f"coefficient set must be 'exact' or 'approximated', got {set_!r}")


def _check_input(input_):
    if input_ not in ("u", "F"):
        raise InputError(f"input must be 'u' or 'F', got {input_!r}")


def coefficients(params=None, set: str = "exact", input: str = "u") -> dict:
    """``sigma, psi, b1, b2, a2`` ((5.9), (5.12); exact set of 5.5.4 with ``ka``).

    Parameters
    ----------
    params : Params, dict, sequence of Params or None, optional
        The parameters (default Table 5.1 with the recorded settings); a sequence gives arrays.
    set : {"exact", "approximated"}, optional
        The coefficient set (the approximated one is first order in the coupling ``m l``).
    input : {"u", "F"}, optional
        The input: the actuator command ``u`` (``F = ka u``) or the force ``F``.

    Returns
    -------
    dict
        ``{"sigma", "psi", "b1", "b2", "a2"}``: floats, or arrays for a sequence of ``params``.
    """
    _check_set(set)
    _check_input(input)
    plist = _param_list(params)
    out = mcips.coefficients_fn(set, input)(*_param_arrays(plist))
    if isinstance(params, Sequence) and not isinstance(params, dict):
        return {k: np.asarray(v, float) for k, v in out.items()}
    return {k: float(np.asarray(v).reshape(-1)[0]) for k, v in out.items()}


def _angle(angle_sign):
    if isinstance(angle_sign, bool) or angle_sign not in (1, -1):
        raise InputError(f"angle_sign must be +1 or -1, got {angle_sign!r}")
    return int(angle_sign)


def linear_model(params=None, set: str = "exact", model: str = "linearised",
                 angle_sign: int = -1, damping: bool | None = None, input: str = "u"):
    """``(A, B, C)`` numpy arrays (see the module docstring).  ``damping=None`` means True for
    ``"linearised"`` (b, d of ``params``) and is not allowed to be True for ``"thesis"``.

    Parameters
    ----------
    params : Params, dict or None, optional
        One parameter set (default Table 5.1 with the recorded settings).
    set : {"exact", "approximated"}, optional
        The coefficient set.
    model : {"linearised", "thesis"}, optional
        The Jacobian of the nonlinear model, or the thesis's reduced plants ``P1``, ``P2``.
    angle_sign : {-1, 1}, optional
        ``-1``: the thesis's angle (the negative of Appendix A's); ``+1``: Appendix A's.
    damping : bool or None, optional
        Whether the friction ``b``, ``d`` is kept (above).
    input : {"u", "F"}, optional
        The input: ``u`` (``F = ka u``) or the force ``F``.

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
    C : ndarray, shape (2, 4)
        States ``(x, xd, theta, thetad)``, outputs ``(x, theta)``.
    """
    _check_set(set)
    _check_input(input)
    angle_sign = _angle(angle_sign)
    p = _param_list(params)
    if len(p) != 1:
        raise InputError("linear_model takes one parameter set")
    p = p[0]
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    if model == "thesis":
        if damping:
            raise InputError("the thesis's reduced plants neglect b and d (damping=False)")
        c = coefficients(p, set, input)
        A = np.zeros((4, 4))
        A[0, 1] = A[2, 3] = 1.0
        A[3, 2] = c["a2"]
        B = np.array([[0.0], [c["b1"]], [0.0], [-angle_sign * c["b2"]]])
        return A, B, C
    if model != "linearised":
        raise InputError(f"model must be 'linearised' or 'thesis', got {model!r}")
    damp = True if damping is None else bool(damping)
    out = mcips.state_space_fn(set, damp, input, angle_sign)(*p.values())
    A, B = np.array(out["A"], dtype=float), np.array(out["B"], dtype=float)
    return A, B, C


def transfer_functions(params=None, set: str = "exact", model: str = "linearised",
                       angle_sign: int = -1, damping: bool = False, input: str = "u"):
    """``(x/in, theta/in)`` as ``control.TransferFunction`` (see the module docstring).

    Parameters
    ----------
    params : Params, dict or None, optional
        One parameter set (default Table 5.1 with the recorded settings).
    set : {"exact", "approximated"}, optional
        The coefficient set.
    model : {"linearised", "thesis"}, optional
        From the symbolic transfer functions of the linearised model, or ``b1/s^2`` and
        ``b2/(s^2 - a2)``.
    angle_sign : {-1, 1}, optional
        ``-1``: the thesis's angle; ``+1``: Appendix A's.
    damping : bool, optional
        Whether the friction ``b``, ``d`` is kept (``"linearised"`` only).
    input : {"u", "F"}, optional
        The input: ``u`` (``F = ka u``) or the force ``F``.

    Returns
    -------
    Px, Ptheta : control.TransferFunction
    """
    import control

    _check_set(set)
    _check_input(input)
    angle_sign = _angle(angle_sign)
    p = _param_list(params)
    if len(p) != 1:
        raise InputError("transfer_functions takes one parameter set")
    p = p[0]
    if model == "thesis":
        if damping:
            raise InputError("the thesis's reduced plants neglect b and d (damping=False)")
        c = coefficients(p, set, input)
        return (control.tf([c["b1"]], [1.0, 0.0, 0.0]),
                control.tf([-angle_sign * c["b2"]], [1.0, 0.0, -c["a2"]]))
    if model != "linearised":
        raise InputError(f"model must be 'linearised' or 'thesis', got {model!r}")
    fn, shape = mcips.transfer_functions_fn(set, bool(damping), input, angle_sign)
    out = fn(*p.values())
    tfs = []
    for name in ("x", "theta"):
        nn, nd = shape[name]
        num = [float(out[f"{name}_num_{k}"]) for k in range(nn)]
        den = [float(out[f"{name}_den_{k}"]) for k in range(nd)]
        tfs.append(control.tf(num, den))
    return tuple(tfs)


def nonlinear_rhs(X, F, params=None) -> np.ndarray:
    """``d/dt X`` of the nonlinear model, ``X = (x, xd, theta, thetad)`` (Appendix A angle) as
    ``[..., 4]``; ``F`` the force (broadcast); one parameter set.

    Parameters
    ----------
    X : array_like, shape (..., 4)
        States ``(x, xd, theta, thetad)``, Appendix A's angle.
    F : float or array_like
        The force on the cart [N] (broadcast against ``X[..., 0]``).
    params : Params, dict or None, optional
        One parameter set (default Table 5.1 with the recorded settings).

    Returns
    -------
    ndarray, shape (..., 4)
    """
    p = _param_list(params)[0]
    X = np.asarray(X, float)
    grp = mcips.groups([np.asarray(v, float) for v in p.values()])
    o = mcips.accelerations_fn()(X[..., 1], X[..., 2], X[..., 3], F, *grp)
    return np.stack([X[..., 1], o["xdd"], X[..., 3], o["thdd"]], axis=-1)


def energy(X, params=None) -> np.ndarray:
    """``T + V`` (kinetic + potential, V = m g l cos(theta)) of ``X = (x, xd, theta, thetad)``.

    Parameters
    ----------
    X : array_like, shape (..., 4)
        States ``(x, xd, theta, thetad)``.
    params : Params, dict or None, optional
        One parameter set (default Table 5.1 with the recorded settings).

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    At rest upright the energy is ``m g l``; the cart moving at 0.5 m/s (pendulum upright, not
    rotating) adds ``(M_c + m) xd^2/2``:

    >>> import numpy as np
    >>> X = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.0]])
    >>> np.round(energy(X), 5).tolist()
    [0.90252, 1.23127]
    """
    p = _param_list(params)[0]
    X = np.asarray(X, float)
    o = mcips.energy_fn()(X[..., 0], X[..., 1], X[..., 2], X[..., 3], *p.values()[:5])
    return o["T"] + o["V"]


# ----------------------------------------------------------------------------- simulator
@dataclass
class CipsSimResult(Response):
    """Two-loop CIPS simulation (a :class:`numeric.response.Response`): ``t`` [nt]; ``x``,
    ``theta`` (true plant outputs, thesis angle), ``u`` (controller output), ``v`` (plant input
    ``input_gain * u(t - delay) + d_i``), ``x_measured``, ``theta_measured`` (with output
    noise): [B, nt]; ``states`` [B, 4, nt] (x, xd, theta, thetad); ``settings``: what was
    simulated and how (method, seed, ...).  Divergence: the first non-finite sample (the RK4
    sets a diverged element to nan)."""

    t: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    v: np.ndarray
    x_measured: np.ndarray
    theta_measured: np.ndarray
    states: np.ndarray
    settings: dict = field(default_factory=dict)
    state_names: tuple = ("x", "xdot", "theta", "thetadot")

    SIGNALS = ("x", "theta", "u", "v", "x_measured", "theta_measured", "states")
    OUTPUTS = ("x", "theta")
    INPUTS = ("v",)
    STATES = ("states",)
    LABELS = {"states": "state_names"}


def _signal(name, sig, t, B) -> np.ndarray:
    a = signal_array(name, sig, t)
    if a.ndim == 2 and a.shape[0] not in (1, B):
        raise InputError(f"{name} must be a scalar, [{t.size}] or [{B}, {t.size}], got {a.shape}")
    return np.broadcast_to(a, (B, t.size)).astype(float)


def _as_list(x, what):
    if isinstance(x, (list, tuple)):
        if not x:
            raise InputError(f"{what} is an empty list")
        return list(x)
    if isinstance(x, np.ndarray) and x.ndim == 1:
        return list(x)
    return [x]


def _pid_or_zero(c, what):
    if c is None:
        return PID(0.0, 0.0, 0.0)
    if not isinstance(c, PID):
        raise InputError(f"{what} must be a numeric.simulate.PID (or None for no controller)")
    return c


def _batch(**lists):
    sizes = {k: len(v) for k, v in lists.items()}
    B = max(sizes.values())
    for k, n in sizes.items():
        if n not in (1, B):
            raise InputError(f"{k} has {n} entries; expected 1 or {B}")
    return B, {k: (v * B if len(v) == 1 else v) for k, v in lists.items()}


@dataclass
class _Ctrl:
    """One batch element's controller data."""

    Kp1: float
    Ki1: float
    Kd1: float
    N1: float | None
    meas1: bool
    Kp2: float
    Ki2: float
    Kd2: float
    N2: float | None
    meas2: bool


def _ctrl(c1: PID, c2: PID, N) -> _Ctrl:
    n1 = c1.N if N is None else N
    n2 = c2.N if N is None else N
    return _Ctrl(c1.Kp, c1.Ki, c1.Kd, n1 if c1.Kd != 0 else None, c1.derivative == "measurement",
                 c2.Kp, c2.Ki, c2.Kd, n2 if c2.Kd != 0 else None, c2.derivative == "measurement")


def _pade(delay, order):
    import control

    if delay == 0:
        return None
    num, den = control.pade(delay, order)
    sysd = control.ss(control.tf(num, den))
    return (np.asarray(sysd.A, float), np.asarray(sysd.B, float).reshape(-1),
            np.asarray(sysd.C, float).reshape(-1), float(np.asarray(sysd.D).reshape(-1)[0]))


def _closed_loop(Ap, Bp, Cp, ctrl: _Ctrl, gain, pade, buffer):
    """Affine closed loop of one element: ``xi' = Acl [xi; s; sdot]``, ``u = Lu [xi; s; sdot]``,
    plant input ``v = Lv [xi; s; sdot]``.

    ``xi = [plant (4, thesis angle), Padé (nd), z, w1?, w2?]``;
    ``s = (r_x, r_th, n_x, n_th, d_i, u_del)``.  Needs ``Cp Bp = 0`` (the outputs' derivatives
    are ``Cp Ap xp``, used by an ideal derivative).  Returns ``(Acl (n, n+12), Lu, Lv, info)``."""
    nd = 0 if pade is None else pade[0].shape[0]
    iz = 4 + nd
    filt = [ctrl.N1 is not None, ctrl.N2 is not None]
    iw = []
    k = iz + 1
    for f in filt:
        iw.append(k if f else None)
        k += int(f)
    n = k
    W = n + 2 * _NSIG
    S0, D0 = n, n + _NSIG  # offsets of s and sdot in the row vectors
    if np.max(np.abs(Cp @ Bp)) > 0:
        raise InputError("the plant must have relative degree >= 2 from v to (x, theta)")
    CA = Cp @ Ap

    def unit(i):
        v = np.zeros(W)
        v[i] = 1.0
        return v

    ym = [np.concatenate([Cp[j], np.zeros(W - 4)]) + unit(S0 + _N_X + j) for j in range(2)]
    yd = [np.concatenate([CA[j], np.zeros(W - 4)]) + unit(D0 + _N_X + j) for j in range(2)]
    meas = [ctrl.meas1, ctrl.meas2]
    e = [unit(S0 + _R_X + j) - ym[j] for j in range(2)]
    q = [-ym[j] if meas[j] else e[j] for j in range(2)]
    qd = [-yd[j] if meas[j] else unit(D0 + _R_X + j) - yd[j] for j in range(2)]
    Kp, Ki = [ctrl.Kp1, ctrl.Kp2], [ctrl.Ki1, ctrl.Ki2]
    Kd, Ns = [ctrl.Kd1, ctrl.Kd2], [ctrl.N1, ctrl.N2]
    Acl = np.zeros((n, W))
    U = [Kp[j] * e[j] for j in range(2)]
    for j in range(2):
        if filt[j]:  # Kd N s/(s + N): w' = q - N w, D = Kd N (q - N w)
            dw = q[j] - Ns[j] * unit(iw[j])
            U[j] = U[j] + Kd[j] * Ns[j] * dw
            Acl[iw[j]] = dw
        elif Kd[j] != 0:  # ideal: D = Kd dq/dt
            U[j] = U[j] + Kd[j] * qd[j]
    Lu = U[1] - U[0] + unit(iz)  # u = C2[e_th] - C1[e_x]
    Acl[iz] = Ki[1] * e[1] - Ki[0] * e[0]  # shared integrator z = Ki2 int e_th - Ki1 int e_x
    if buffer:
        Lv = gain * unit(S0 + _U_DEL)
    elif pade is None:
        Lv = gain * Lu
    else:
        Ad, Bd, Cd, Dd = pade
        path = Dd * Lu
        path[4:4 + nd] += Cd
        Lv = gain * path
        Acl[4:4 + nd, 4:4 + nd] = Ad
        Acl[4:4 + nd] += np.outer(Bd, Lu)
    Lv = Lv + unit(S0 + _D_I)
    Acl[:4, :4] = Ap
    Acl[:4] += np.outer(Bp[:, 0], Lv)
    info = {"n": n, "iz": iz, "iw": iw, "nd": nd, "q": q, "W": W}
    return Acl, Lu, Lv, info


_KINEMATIC = (
    np.array([[0.0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]),
    np.array([[0.0], [1.0], [0.0], [1.0]]),
    np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]]),
)


def _lists(C1, C2, params, input_gain, input_delay):
    c1s = [_pid_or_zero(c, "C1") for c in _as_list(C1, "C1")]
    c2s = [_pid_or_zero(c, "C2") for c in _as_list(C2, "C2")]
    plist = _param_list(list(params) if isinstance(params, np.ndarray) else params)
    gains = [finite(g_, "input_gain") for g_ in _as_list(input_gain, "input_gain")]
    delays = [finite(d_, "input_delay") for d_ in _as_list(input_delay, "input_delay")]
    for d_ in delays:
        if d_ < 0:
            raise InputError(f"input_delay must be >= 0, got {d_}")
    return _batch(C1=c1s, C2=c2s, params=plist, input_gain=gains, input_delay=delays)


def _filter_N(N):
    if N is None:
        return None
    Nv = finite(N, "N")
    if Nv <= 0:
        raise InputError(f"derivative filter N must be positive, got {N!r}")
    return Nv


def _check_pade_order(pade_order):
    if isinstance(pade_order, bool) or not isinstance(pade_order, int) or not (
            1 <= pade_order <= 10):
        raise InputError(f"pade_order must be an integer 1..10, got {pade_order!r}")


def closed_loop_matrices(C1, C2, params=None, *, model="thesis", set="exact", damping=None,
                         N=None, input_gain=1.0, input_delay=0.0, pade_order=4):
    """Per batch element ``(A_cl, info)``: the closed-loop state matrix of the linear two-loop
    system (an input delay by its Padé approximation of order ``pade_order``), states
    ``[x, xd, theta, thetad, Padé..., z, w1?, w2?]`` (``info`` has the indices).

    Parameters
    ----------
    C1, C2 : PID, None or sequence of them
        The cart loop's and the angle loop's controllers (:class:`numeric.simulate.PID`;
        ``None``: no controller); one or one per batch element.
    params : Params, dict, sequence of Params or None, optional
        The parameters, one set or one per batch element.
    model : {"thesis", "linearised"}, optional
        The linear plant (:func:`linear_model`).
    set : {"exact", "approximated"}, optional
        The coefficient set.
    damping : bool or None, optional
        As :func:`linear_model`.
    N : float or None, optional
        A derivative filter overriding the controllers' own.
    input_gain : float or sequence of float, optional
        The gain between controller and plant.
    input_delay : float or sequence of float, optional
        The input delay [s] (``>= 0``), by its Padé approximation.
    pade_order : int, optional
        The Padé order (1..10).

    Returns
    -------
    list of (ndarray, dict)
        Per batch element the closed-loop matrix and ``info`` (``"n"``, ``"iz"``, ``"iw"``,
        ``"nd"``, ...).
    """
    if model not in ("thesis", "linearised"):
        raise InputError(f"model must be 'thesis' or 'linearised', got {model!r}")
    _check_pade_order(pade_order)
    B, L = _lists(C1, C2, params, input_gain, input_delay)
    Nv = _filter_N(N)
    out = []
    for b in range(B):
        Ap, Bp, Cp = linear_model(L["params"][b], set, model, -1, damping, "u")
        pade = _pade(L["input_delay"][b], pade_order)
        Acl, _, _, info = _closed_loop(Ap, Bp, Cp, _ctrl(L["C1"][b], L["C2"][b], Nv),
                                       L["input_gain"][b], pade, False)
        out.append((Acl[:, :info["n"]].copy(), info))
    return out


def closed_loop_poles(C1, C2, params=None, **kw) -> list[np.ndarray]:
    """Eigenvalues of :func:`closed_loop_matrices` (one array per batch element).

    Parameters
    ----------
    C1, C2 : PID, None or sequence of them
        The cart loop's and the angle loop's controllers.
    params : Params, dict, sequence of Params or None, optional
        The parameters.
    **kw
        The keywords of :func:`closed_loop_matrices` (``model``, ``set``, ``damping``, ``N``,
        ``input_gain``, ``input_delay``, ``pade_order``).

    Returns
    -------
    list of ndarray
    """
    return [np.linalg.eigvals(A) for A, _ in closed_loop_matrices(C1, C2, params, **kw)]


def simulate_two_loop(
    C1, C2, t, *, params=None, model: str = "thesis", set: str = "exact", damping=None,
    theta0: float = 0.1, x0: float = 0.0, N=None, kick: bool = False, input_gain=1.0,
    input_delay=0.0, delay_method: str = "buffer", pade_order: int = 4, output_noise=None,
    noise_std=0.0, seed: int | None = 0, input_disturbance=0.0, x_ref=0.0, theta_ref=0.0,
    substeps: int = 1, method: str = "rk4", rtol: float = 1e-10, atol: float = 1e-12,
) -> CipsSimResult:
    """Simulate the two-loop PID control of the CIPS (Fig. 5.2) for a batch (module docstring).

    ``theta0``, ``x0``: initial angle (thesis angle, rad) and position; velocities 0.

    Parameters
    ----------
    C1, C2 : PID, None or sequence of them
        The cart loop's and the angle loop's controllers (:class:`numeric.simulate.PID`;
        ``None``: no controller); one or one per batch element.
    t : array_like
        The uniform time grid.
    params : Params, dict, sequence of Params or None, optional
        The parameters, one set or one per batch element.
    model : {"thesis", "linearised", "nonlinear"}, optional
        The plant.
    set : {"exact", "approximated"}, optional
        The coefficient set of the linear models.
    damping : bool or None, optional
        The friction of the linear models (:func:`linear_model`); ``False`` with
        ``"nonlinear"``: ``b = d = 0``.
    theta0 : float, optional
        The initial angle (thesis angle) [rad].
    x0 : float, optional
        The initial cart position [m].
    N : float or None, optional
        A derivative filter overriding the controllers' own.
    kick : bool, optional
        ``False``: each filter starts at steady state (no derivative kick); ``True``: at 0.
    input_gain : float or sequence of float, optional
        The gain between controller and plant.
    input_delay : float or sequence of float, optional
        The input delay [s] (``>= 0``).
    delay_method : {"buffer", "pade"}, optional
        How the delay is simulated (module docstring).
    pade_order : int, optional
        The Padé order with ``delay_method="pade"`` (1..10).
    output_noise : dict or None, optional
        ``{"x": signal, "theta": signal}`` added to the measurements.
    noise_std : float or (float, float), optional
        The standard deviation of white Gaussian measurement noise (x, theta).
    seed : int or None, optional
        The seed of ``numpy.random.default_rng`` for ``noise_std``.
    input_disturbance : float, array_like or callable, optional
        ``d_i``, added to the plant input (units of u).
    x_ref, theta_ref : float, array_like or callable, optional
        The references of the two loops.
    substeps : int, optional
        RK4 steps per sample of the nonlinear model (1..1000).
    method : str, optional
        ``"rk4"`` or a :func:`scipy.integrate.solve_ivp` method (nonlinear model).
    rtol, atol : float, optional
        The tolerances of a ``solve_ivp`` method.

    Returns
    -------
    CipsSimResult
    """
    t, dt = uniform_grid(t)
    nt = t.size
    if model not in MODELS:
        raise InputError(f"model must be one of {MODELS}, got {model!r}")
    _check_set(set)
    if delay_method not in ("buffer", "pade"):
        raise InputError(f"delay_method must be 'buffer' or 'pade', got {delay_method!r}")
    _check_pade_order(pade_order)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or not 1 <= substeps <= 1000:
        raise InputError(f"substeps must be an integer 1..1000, got {substeps!r}")
    theta0 = finite(theta0, "theta0")
    x0 = finite(x0, "x0")
    Nv = _filter_N(N)
    Bn, L = _lists(C1, C2, params, input_gain, input_delay)
    if model == "nonlinear" and damping is False:  # the frictionless nonlinear model
        L["params"] = [p_.replace(b=0.0, d=0.0) for p_ in L["params"]]
    for d_ in L["input_delay"]:
        if delay_method == "buffer" and d_ > 0 and (
                d_ < dt * (1 - 1e-9) or abs(d_ / dt - round(d_ / dt)) > 1e-6):
            raise InputError(f"a buffered input delay must be 0 or a multiple of dt = {dt:g}, "
                             f"got {d_:g}; use delay_method='pade' or another grid")
    rows = [np.shape(s_)[0] for s_ in (x_ref, theta_ref, input_disturbance)
            if not callable(s_) and np.ndim(s_) == 2]
    if isinstance(output_noise, dict):
        rows += [np.shape(s_)[0] for s_ in output_noise.values()
                 if not callable(s_) and np.ndim(s_) == 2]
    sig_b = max([Bn, *rows])
    B = sig_b
    if B != Bn:
        if Bn != 1:
            raise InputError(f"signals have {B} rows but the batch has {Bn} elements")
        L = {k: v * B for k, v in L.items()}
    # noise
    try:
        nstd = np.array(noise_std, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        nstd = np.array([np.nan])
    if nstd.size == 1:
        nstd = np.repeat(nstd, 2)
    if nstd.size != 2 or not np.all(np.isfinite(nstd)) or np.any(nstd < 0):
        raise InputError("noise_std must be a non-negative number or a pair (std_x, std_theta)")
    if np.any(nstd > 0) and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        raise InputError(f"random output noise needs an integer seed, got {seed!r}")
    noise = np.zeros((B, 2, nt))
    if np.any(nstd > 0):
        rng = np.random.default_rng(int(seed))
        noise += rng.standard_normal((B, 2, nt)) * nstd[None, :, None]
    if output_noise is not None:
        if not isinstance(output_noise, dict) or _bad_noise_keys(output_noise):
            raise InputError("output_noise must be a dict with keys 'x' and/or 'theta'")
        noise[:, 0] += _signal("output_noise['x']", output_noise.get("x"), t, B)
        noise[:, 1] += _signal("output_noise['theta']", output_noise.get("theta"), t, B)
    sig = np.zeros((B, _NSIG, nt))
    sig[:, _R_X] = _signal("x_ref", x_ref, t, B)
    sig[:, _R_TH] = _signal("theta_ref", theta_ref, t, B)
    sig[:, _N_X] = noise[:, 0]
    sig[:, _N_TH] = noise[:, 1]
    sig[:, _D_I] = _signal("input_disturbance", input_disturbance, t, B)
    ctrls = [_ctrl(L["C1"][b], L["C2"][b], Nv) for b in range(B)]
    settings = {
        "model": model, "set": set if model != "nonlinear" else None,
        "damping": damping, "theta0": theta0, "x0": x0, "N": Nv, "kick": kick,
        "input_gain": L["input_gain"], "input_delay": L["input_delay"],
        "delay_method": delay_method, "pade_order": pade_order if delay_method == "pade" else None,
        "noise_std": nstd.tolist(), "seed": seed if np.any(nstd > 0) else None, "dt": dt,
        "angle": "thesis (negative of Appendix A's)",
        "params": [p_.as_dict() for p_ in L["params"]],
        "loop": "u = C2[theta_ref - theta_m] - C1[x_ref - x_m] (1 - P1 C1 + P2 C2 = 0)",
    }
    if model == "nonlinear":
        settings.update({"method": method, "substeps": substeps if method == "rk4" else None,
                         "rtol": rtol if method != "rk4" else None,
                         "atol": atol if method != "rk4" else None})
        return _simulate_nonlinear(t, dt, sig, L, ctrls, theta0, x0, kick, delay_method,
                                   pade_order, substeps, method, rtol, atol, settings)
    settings["method"] = "exact discretisation (expm), first-order hold of the signals"
    return _simulate_linear(t, dt, sig, L, ctrls, model, set, damping, theta0, x0, kick,
                            delay_method, pade_order, settings)


def _bad_noise_keys(d) -> bool:
    return bool(set(d) - {"x", "theta"})


def _build(L, ctrls, model, set_, damping, delay_method, pade_order, buffered):
    """Per-element closed loops, padded into common matrices: ``Acl [B, M, W]`` (columns
    ``[xi (M), s, sdot]``), ``Lu``, ``Lv`` ``[B, W]``, initial-state helpers."""
    B = len(ctrls)
    loops = []
    for b in range(B):
        if model == "nonlinear":
            Ap, Bp, Cp = _KINEMATIC  # only the controller rows are used
        else:
            Ap, Bp, Cp = linear_model(L["params"][b], set_, model, -1, damping, "u")
        pade = _pade(L["input_delay"][b], pade_order) if delay_method == "pade" else None
        loops.append(_closed_loop(Ap, Bp, Cp, ctrls[b], L["input_gain"][b], pade,
                                  bool(buffered[b])))
    M = max(lp[3]["n"] for lp in loops)
    W = M + 2 * _NSIG
    Acl = np.zeros((B, M, W))
    Lu = np.zeros((B, W))
    Lv = np.zeros((B, W))
    for b, (A_, u_, v_, info) in enumerate(loops):
        n = info["n"]
        Acl[b, :n, :n] = A_[:, :n]
        Acl[b, :n, M:] = A_[:, n:]
        Lu[b, :n], Lu[b, M:] = u_[:n], u_[n:]
        Lv[b, :n], Lv[b, M:] = v_[:n], v_[n:]
    return Acl, Lu, Lv, [lp[3] for lp in loops], M, W


def _initial(infos, M, ctrls, theta0, x0, kick, s0):
    """Initial closed-loop states [B, M]: plant (x0, 0, theta0, 0), Padé and integrator 0, each
    derivative filter at steady state for the initial measurement (``kick=False``: the
    derivative term is 0 at t = 0) or at 0 (``kick=True``)."""
    B = len(infos)
    xi = np.zeros((B, M))
    xi[:, 0] = x0
    xi[:, 2] = theta0
    if kick:
        return xi
    for b, info in enumerate(infos):
        n = info["n"]
        aug = np.concatenate([xi[b, :n], s0[b], np.zeros(_NSIG)])
        for j, Nj in enumerate((ctrls[b].N1, ctrls[b].N2)):
            iw = info["iw"][j]
            if iw is not None:
                xi[b, iw] = info["q"][j] @ aug / Nj
    return xi


def _slopes(sig, dt):
    sd = np.empty_like(sig)
    sd[..., :-1] = np.diff(sig, axis=-1) / dt
    sd[..., -1] = sd[..., -2]
    return sd


def _delay_interp(hist, when, delay, t0, h, upto, left=False):
    """``u(when - delay)`` per batch row from the samples ``hist[:, :upto+1]`` (grid step h,
    linear interpolation; u = 0 before t0, so u(t - delay) jumps at t0 + delay: ``left=True``
    gives the left limit there).  Rows with ``delay = 0`` return 0."""
    B = hist.shape[0]
    pos = (when - delay - t0) / h
    out = np.zeros(B)
    ok = ((pos > 1e-9) if left else (pos >= -1e-9)) & (delay > 0)
    pos = np.clip(pos, 0.0, float(upto))
    i = np.floor(pos + 1e-9).astype(int)
    frac = np.where(pos - i < 1e-9, 0.0, pos - i)
    i1 = np.minimum(i + 1, upto)
    rows = np.arange(B)
    val = hist[rows, i] * (1 - frac) + hist[rows, i1] * frac
    out[ok] = val[ok]
    return out


def _result(t, X, U, V, sig, settings):
    states = X[:, :4, :].copy()
    xm = states[:, 0] + sig[:, _N_X]
    thm = states[:, 2] + sig[:, _N_TH]
    return CipsSimResult(t=t.copy(), x=states[:, 0].copy(), theta=states[:, 2].copy(), u=U,
                         v=V, x_measured=xm, theta_measured=thm, states=states,
                         settings=settings)


def _simulate_linear(t, dt, sig, L, ctrls, model, set_, damping, theta0, x0, kick,
                     delay_method, pade_order, settings):
    B, _, nt = sig.shape
    delays = np.array(L["input_delay"], float)
    buffered = (delays > 0) & (delay_method == "buffer")
    Acl, Lu, Lv, infos, M, W = _build(L, ctrls, model, set_, damping, delay_method,
                                      pade_order, buffered)
    # [B, M, W]: one batched call; the signals linear over a step (first-order hold)
    Phi = exact_step(hold_generator(Acl[:, :, :M], Acl[:, :, M:], ramps=_NSIG), dt, M)
    xi = _initial(infos, M, ctrls, theta0, x0, kick, sig[:, :, 0])
    sd = _slopes(sig, dt)
    ext = np.moveaxis(np.concatenate([sig, sd], axis=1), 2, 0).copy()  # [nt, B, 12]
    X = np.zeros((nt, B, M))
    UV = np.zeros((nt, B, 2, 1))
    rows = np.stack([Lu, Lv], axis=1)  # [B, 2, W]
    aug = np.zeros((B, W, 1))
    any_buf = bool(buffered.any())
    U = np.zeros((B, nt))
    t0 = t[0]
    for k in range(nt):
        aug[:, :M, 0] = xi
        aug[:, M:, 0] = ext[k]
        X[k] = xi
        np.matmul(rows, aug, out=UV[k])
        if k + 1 < nt:
            if any_buf:
                # u(t - tau) at t_{k+1} from the history (tau >= dt: past samples only); u_k
                # does not depend on u_del, so it is known here
                U[:, k] = UV[k, :, 0, 0]
                ud1 = _delay_interp(U, t[k + 1], delays, t0, dt, k)
                ud1_left = _delay_interp(U, t[k + 1], delays, t0, dt, k, left=True)
                ext[k + 1, :, _U_DEL] = ud1
                ext[k, :, _NSIG + _U_DEL] = (ud1_left - ext[k, :, _U_DEL]) / dt
                aug[:, M + _NSIG + _U_DEL, 0] = ext[k, :, _NSIG + _U_DEL]
            xi = (Phi @ aug)[:, :, 0]
    if any_buf:  # v at the samples with the final u_del values
        for k in range(nt):
            aug[:, :M, 0] = X[k]
            aug[:, M:, 0] = ext[k]
            np.matmul(rows, aug, out=UV[k])
    X = X.transpose(1, 2, 0)  # [B, M, nt]
    U = UV[:, :, 0, 0].T.copy()
    V = UV[:, :, 1, 0].T.copy()
    return _result(t, X, U, V, sig, settings)


class _Nonlinear:
    """Right-hand side of the nonlinear closed loop for a batch: plant states in the thesis's
    angle (the generated Lagrange accelerations take Appendix A's, theta_A = -theta), the
    linear controller/Padé part as one batched matrix product (rows of :func:`_closed_loop`)."""

    def __init__(self, L, ctrls, delay_method, pade_order, buffered):
        self.Acl, self.Lu, self.Lv, self.infos, self.M, self.W = _build(
            L, ctrls, "nonlinear", None, None, delay_method, pade_order, buffered)
        self.rows = np.concatenate([self.Acl[:, 4:, :], self.Lu[:, None], self.Lv[:, None]],
                                   axis=1)  # [B, M - 4 + 2, W]
        pv = _param_arrays(L["params"])
        self.ka = pv[7]
        self.groups = mcips.groups(pv)
        self.acc = mcips.accelerations_fn()
        self.B = len(ctrls)

    def subset(self, b):
        one = _Nonlinear.__new__(_Nonlinear)
        one.__dict__.update(self.__dict__)
        one.rows = self.rows[b:b + 1]
        one.ka = self.ka[b:b + 1]
        one.groups = tuple(g_[b:b + 1] for g_ in self.groups)
        one.B = 1
        return one

    def __call__(self, Y, ext):
        """``ext`` = [s, sdot] [B, 12]; returns (dY, u, v)."""
        M = self.M
        z = np.concatenate([Y, ext], axis=1)[:, :, None]
        out = (self.rows @ z)[:, :, 0]
        dY = np.empty_like(Y)
        dY[:, 4:] = out[:, :M - 4]
        u = out[:, M - 4]
        v = out[:, M - 3]
        a = self.acc(Y[:, 1], -Y[:, 2], -Y[:, 3], self.ka * v, *self.groups)
        dY[:, 0] = Y[:, 1]
        dY[:, 1] = a["xdd"]
        dY[:, 2] = Y[:, 3]
        dY[:, 3] = -a["thdd"]
        return dY, u, v


def _simulate_nonlinear(t, dt, sig, L, ctrls, theta0, x0, kick, delay_method, pade_order,
                        substeps, method, rtol, atol, settings):
    B, _, nt = sig.shape
    delays = np.array(L["input_delay"], float)
    buffered = (delays > 0) & (delay_method == "buffer")
    sysn = _Nonlinear(L, ctrls, delay_method, pade_order, buffered)
    M = sysn.M
    sd = _slopes(sig, dt)
    Y = _initial(sysn.infos, M, ctrls, theta0, x0, kick, sig[:, :, 0])
    ext = np.concatenate([sig, sd], axis=1)  # [B, 12, nt]
    if method != "rk4":
        return _nonlinear_ivp(t, dt, ext, sig, sysn, Y, buffered, method, rtol, atol, settings)
    h = dt / substeps
    n_int = (nt - 1) * substeps + 1
    any_buf = bool(buffered.any())
    uh = np.zeros((B, n_int)) if any_buf else None  # u on the internal grid (delay buffer)
    Yout = np.zeros((nt, B, M))
    Uout = np.zeros((B, nt))
    Vout = np.zeros((B, nt))
    t0 = t[0]

    def at(k, tau, T, i, left=False):
        """[s, sdot] at t_k + tau (signals linear on the grid), with u(T - delay)."""
        e = ext[:, :, k] + 0.0
        e[:, :_NSIG] += tau * ext[:, _NSIG:, k]
        if any_buf:
            e[:, _U_DEL] = _delay_interp(uh, T, delays, t0, h, i, left)
        return e

    with np.errstate(over="ignore", invalid="ignore"):
        _rk4_loop(sysn, Y, at, uh, Yout, Uout, Vout, nt, substeps, h, t0, any_buf)
    return _result(t, Yout.transpose(1, 2, 0), Uout, Vout, sig, settings)


def _rk4_loop(sysn, Y, at, uh, Yout, Uout, Vout, nt, substeps, h, t0, any_buf):
    """Classical RK4 on the internal grid; an element that has diverged (non-finite state)
    stays non-finite (nan) from then on.  Each step is :func:`numeric.discretise.rk4_step` with
    the signals at the stage times (linear between samples, the delayed u from the buffer)."""

    def f(Y_, e):
        return sysn(Y_, e)[0]

    for k in range(nt):
        i0 = k * substeps
        e0 = at(k, 0.0, t0 + i0 * h, max(i0 - 1, 0))
        dY1, u1, v1 = sysn(Y, e0)
        if any_buf:
            uh[:, i0] = u1
        Yout[k], Uout[:, k], Vout[:, k] = Y, u1, v1
        if k + 1 == nt:
            break
        kk = min(k, nt - 2)
        for j in range(substeps):
            i = i0 + j
            T = t0 + i * h
            if j:
                dY1, u1, _ = sysn(Y, at(kk, j * h, T, max(i - 1, 0)))
                if any_buf:
                    uh[:, i] = u1
            ea = at(kk, (j + 0.5) * h, T + 0.5 * h, i)
            eb = at(kk, (j + 1.0) * h, T + h, i, left=True)
            Y = rk4_step(f, Y, h, (None, ea, eb), k1=dY1)
        if not np.all(np.isfinite(Y)):
            Y = np.where(np.isfinite(Y).all(axis=1, keepdims=True), Y, np.nan)
            if np.isnan(Y).all():
                Yout[k + 1:] = np.nan
                Uout[:, k + 1:] = np.nan
                Vout[:, k + 1:] = np.nan
                return


def _nonlinear_ivp(t, dt, ext, sig, sysn, Y0, buffered, method, rtol, atol, settings):
    """One :func:`scipy.integrate.solve_ivp` run per element (signals linear between
    samples; no delay buffer)."""
    from scipy.integrate import solve_ivp

    if buffered.any():
        raise InputError("solve_ivp methods do not support the delay buffer; use "
                         "delay_method='pade' or method='rk4'")
    B, _, nt = sig.shape
    t0 = t[0]
    M = sysn.M
    Yout = np.zeros((nt, B, M))
    Uout = np.zeros((B, nt))
    Vout = np.zeros((B, nt))
    for b in range(B):
        one = sysn.subset(b)
        eb = ext[b]

        def f(T, y, one=one, eb=eb):
            k = int(min(max(np.floor((T - t0) / dt), 0), nt - 2))
            e = eb[:, k] + 0.0
            e[:_NSIG] += (T - t[k]) * eb[_NSIG:, k]
            return one(y[None, :], e[None, :])[0][0]

        try:
            sol = solve_ivp(f, (t[0], t[-1]), Y0[b], method=method, t_eval=t, rtol=rtol,
                            atol=atol)
        except ValueError as exc:
            raise InputError(f"solve_ivp: {exc}") from None
        if not sol.success:
            raise InputError(f"solve_ivp failed: {sol.message}")
        Yb = sol.y.T
        Yout[:, b] = Yb
        _, u_, v_ = one(Yb, eb.T)
        Uout[b], Vout[b] = u_, v_
    return _result(t, Yout.transpose(1, 2, 0), Uout, Vout, sig, settings)
