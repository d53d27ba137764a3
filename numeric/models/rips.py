"""RIPS model functions (Section 3.6.3, Appendix B) as generated code: every number of
:mod:`numeric.rips` and the nonlinear rotary plant of :mod:`numeric.pendulum_loop` comes from the
SymPy model :mod:`derive.models.rips` (Euler-Lagrange, upright ``alpha = 0``, the sign convention
of (3.146)) through :func:`derive.codegen.generate`.

Each function below derives its formulas once (cached) and returns the generated function
``f(*arrays) -> {output: ndarray}`` (``backend="math"``: floats), whose docstring documents
every argument (:data:`ARG_DOCS`: the symbols of Table B.1, the states and the motor voltage).
The generated code is what :mod:`numeric.rips` and :mod:`numeric.pendulum_loop` generated before
the move to this module (the same formulas, backend, CSE pass and argument order;
``tests/test_models_move.py``).

- :func:`state_space_fn` ``(reading)``: ``A``, ``B`` of the linear model (3.146), with damping.
- :func:`tf_coefficients_fn` ``(reading)``: the transfer-function coefficients (3.145).
- :func:`accelerations_fn` ``(tilt_inertia)``: ``thdd``, ``aldd`` of (B.1)-(B.3), the
  parameters as arguments.
- :func:`accelerations_fixed_fn` ``(pvals, tilt_inertia, backend)``: the same with the
  parameters folded in as numbers (a smaller function for the simulators' inner loops;
  ``"numpy"`` for the batched :func:`numeric.rips.simulate`, ``"math"`` for the single loop of
  :func:`numeric.pendulum_loop.rips_plant`).
- :func:`energy_fn` ``(tilt_inertia)``: the total energy ``T + V``.
"""

from __future__ import annotations

import functools

from derive.models import rips as drips

__all__ = ["ARG_DOCS", "PARAM_NAMES", "state_space_fn", "tf_coefficients_fn",
           "accelerations_fn", "accelerations_fixed_fn", "energy_fn"]

#: The parameters in the argument order of the generated functions
#: (:data:`derive.models.rips.symbols` ``PARAMS``; :data:`numeric.rips.PARAM_NAMES`).
PARAM_NAMES = ("Rm", "kt", "km", "Mr", "Lr", "Mp", "Lp", "Jr", "Jp", "Dr", "Dp", "g")

#: What each argument of the generated functions is (by SymPy symbol name): Table B.1's
#: parameters, the damping and g of Appendix B, the states and the input.
ARG_DOCS = {
    "R_m": "terminal resistance of the DC motor R_m [Ohm] (Table B.1)",
    "k_t": "torque constant of the DC motor k_t [N m/A] (Table B.1)",
    "k_m": "back-emf constant of the DC motor k_m [V/(rad/s)] (Table B.1)",
    "M_r": "mass of the rotary arm M_r [kg] (Table B.1)",
    "L_r": "length of the rotary arm L_r [m] (Table B.1)",
    "M_p": "mass of the pendulum M_p [kg] (Table B.1)",
    "L_p": "length of the pendulum L_p [m] (Table B.1)",
    "J_r": "moment of inertia of the rotary arm at the pivot J_r [kg m^2] (Table B.1: "
           "M_r L_r^2/12)",
    "J_p": "moment of inertia of the pendulum at the pivot J_p [kg m^2] (Table B.1: "
           "M_p L_p^2/12)",
    "D_r": "viscous damping coefficient of the rotary arm D_r [N m s/rad] (Appendix B)",
    "D_p": "viscous damping coefficient of the pendulum D_p [N m s/rad] (Appendix B)",
    "g": "gravitational constant g [m/s^2]",
    "theta": "rotary arm angle theta [rad] (state)",
    "alpha": "pendulum angle alpha [rad], 0 upright (state)",
    "thetadot": "rotary arm angular velocity dtheta/dt [rad/s] (state)",
    "alphadot": "pendulum angular velocity dalpha/dt [rad/s] (state)",
    "V_m": "motor voltage V_m [V] (input)",
}


def _docs(args) -> dict[str, str]:
    return {a.name: ARG_DOCS[a.name] for a in args}


def _tilt(tilt_inertia: bool) -> str:
    return "_tilt" if tilt_inertia else ""


@functools.cache
def state_space_fn(reading: str):
    """The generated linear model (3.146) with damping: ``A`` (4 x 4), ``B`` (4 x 1), states
    ``(theta, alpha, theta', alpha')`` (:func:`derive.models.rips.state_space`).

    Parameters
    ----------
    reading : {"corrected", "printed"}
        The reading of (3.146) (``ERRATA.md``).

    Returns
    -------
    callable
        ``f(R_m, k_t, k_m, M_r, L_r, M_p, L_p, J_r, J_p, D_r, D_p, g) -> {"A", "B"}``.

    Examples
    --------
    >>> from numeric.rips import PARAM_NAMES, resolve
    >>> out = state_space_fn("corrected")(*(resolve()[n] for n in PARAM_NAMES))
    >>> out["A"].shape, out["B"].shape, round(float(out["A"][3, 1]), 3)
    ((4, 4), (4, 1), 261.609)
    """
    from derive import codegen

    S = drips.symbols()
    A, B, _, _ = drips.state_space(reading, damping=True)
    exprs = {"A": A, "B": B}
    args = list(S.PARAMS)
    return codegen.generate(f"rips_state_space_{reading}", exprs, args,
                            doc=f"RIPS linear model (3.146), {reading} reading, with damping.",
                            arg_docs=_docs(args))


@functools.cache
def tf_coefficients_fn(reading: str):
    """The generated transfer-function coefficients (3.145) with damping
    (:func:`derive.models.rips.tf_coefficients`).

    Parameters
    ----------
    reading : {"corrected", "printed"}
        The reading of (3.145).

    Returns
    -------
    callable
        ``f(R_m, ..., g) -> {"b1", "b_s", "b2", "a1", "a2", "a3", "d1", "d2", "d3", "d4"}``.
    """
    from derive import codegen

    S = drips.symbols()
    c = drips.tf_coefficients(reading, damping=True)
    args = list(S.PARAMS)
    return codegen.generate(f"rips_tf_{reading}", c, args,
                            doc=f"RIPS transfer-function coefficients (3.145), {reading} "
                                "reading, with damping (b_s, d4 not printed).",
                            arg_docs=_docs(args))


@functools.cache
def accelerations_fn(tilt_inertia: bool):
    """The generated accelerations of the nonlinear model (B.1)-(B.3), voltage input
    (:func:`derive.models.rips.state_equations`).

    Parameters
    ----------
    tilt_inertia : bool
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).

    Returns
    -------
    callable
        ``f(theta, alpha, thetadot, alphadot, V_m, R_m, ..., g) -> {"thdd", "aldd"}``.
    """
    from derive import codegen

    S = drips.symbols()
    f = drips.state_equations("V", True, *drips.MODEL, tilt_inertia)
    args = [S.th, S.al, S.thd, S.ald, S.Vm, *S.PARAMS]
    return codegen.generate(
        f"rips_nonlinear_rhs{_tilt(tilt_inertia)}",
        {"thdd": f[2], "aldd": f[3]}, args,
        doc="RIPS nonlinear accelerations (Euler-Lagrange, (B.1)-(B.3), upright alpha = 0).",
        arg_docs=_docs(args))


#: The generated function's name per backend (as the two simulators named them before).
_FIXED_NAMES = {"numpy": "rips_nonlinear_rhs_fixed", "math": "rips_accelerations_scalar"}


@functools.lru_cache(maxsize=64)
def accelerations_fixed_fn(pvals: tuple, tilt_inertia: bool = False, backend: str = "numpy"):
    """The accelerations of :func:`accelerations_fn` with the parameters folded in as numbers
    (``sympy.Float(v, 17)``: each float exactly); the arm angle theta does not enter (the
    model is symmetric about the vertical), so it is no argument.

    Parameters
    ----------
    pvals : tuple of float
        The parameters in the order of :data:`PARAM_NAMES`.
    tilt_inertia : bool, optional
        As :func:`accelerations_fn`.
    backend : {"numpy", "math"}, optional
        ``"numpy"``: arrays (the batched :func:`numeric.rips.simulate`); ``"math"``: scalar
        floats (the single loop of :func:`numeric.pendulum_loop.rips_plant`).

    Returns
    -------
    callable
        ``f(alpha, thetadot, alphadot, V_m) -> {"thdd", "aldd"}``.

    Examples
    --------
    The general accelerations at any arm angle (here 2 rad) and Table B.1's parameters:

    >>> from numeric.rips import PARAM_NAMES, resolve
    >>> pv = tuple(resolve()[n] for n in PARAM_NAMES)
    >>> fixed = accelerations_fixed_fn(pv)(0.1, 0.0, 0.0, 1.0)
    >>> full = accelerations_fn(False)(2.0, 0.1, 0.0, 0.0, 1.0, *pv)
    >>> bool(abs(fixed["thdd"] - full["thdd"]) <= 1e-12 * abs(full["thdd"]))
    True
    """
    import sympy

    from derive import codegen

    if backend not in _FIXED_NAMES:
        raise ValueError(f"backend must be one of {tuple(_FIXED_NAMES)}, not {backend!r}")
    S = drips.symbols()
    f = drips.state_equations("V", True, *drips.MODEL, tilt_inertia)
    sub = {sym: sympy.Float(v, 17) for sym, v in zip(S.PARAMS, pvals, strict=True)}
    exprs = {"thdd": f[2].xreplace(sub), "aldd": f[3].xreplace(sub)}
    args = [S.al, S.thd, S.ald, S.Vm]
    return codegen.generate(
        f"{_FIXED_NAMES[backend]}{_tilt(tilt_inertia)}", exprs, args,
        doc="RIPS nonlinear accelerations (B.1)-(B.3), upright alpha = 0, at fixed parameters "
            + ", ".join(f"{n} = {v!r}" for n, v in zip(PARAM_NAMES, pvals, strict=True)),
        backend=backend, arg_docs=_docs(args))


@functools.cache
def energy_fn(tilt_inertia: bool):
    """The generated total energy ``T + V`` (upright ``alpha = 0``; potential 0 at the pivot
    height) (:func:`derive.models.rips.energies`).

    Parameters
    ----------
    tilt_inertia : bool
        As :func:`accelerations_fn`.

    Returns
    -------
    callable
        ``f(theta, alpha, thetadot, alphadot, R_m, ..., g) -> {"E"}``.
    """
    from derive import codegen

    S = drips.symbols()
    E = drips.energies(*drips.MODEL, tilt_inertia).E
    args = [S.th, S.al, S.thd, S.ald, *S.PARAMS]
    return codegen.generate(f"rips_energy{_tilt(tilt_inertia)}", {"E": E}, args,
                            doc="RIPS total energy T + V (upright alpha = 0).",
                            arg_docs=_docs(args))
