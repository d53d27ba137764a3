"""CIPS model functions (Chapter 5, Appendix A) as generated code: every number of
:mod:`numeric.cips` and the nonlinear cart plant of :mod:`numeric.pendulum_loop` comes from the
SymPy model :mod:`derive.models.cips` (Lagrange) through :func:`derive.codegen.generate`.

Each function below derives its formulas once per process (``functools.cache``) and returns the
generated function ``f(*arrays) -> {output: ndarray}`` (``backend="math"``: floats), whose
docstring documents every argument (:data:`ARG_DOCS`: the symbols of Table 5.1, the states and
the input).  The generated code is what :mod:`numeric.cips` generated before the move to this
module (the same formulas, backend, CSE pass and argument order; ``tests/test_models_move.py``).

- :func:`param_symbols` ``()``: the SymPy symbols ``(M_c, m, l, J, g, b, d, k_a)``, the argument
  order of the parameter functions (:meth:`numeric.cips.Params.values`).
- :func:`coefficients_fn` ``(set_, input_)``: ``sigma, psi, b1, b2, a2`` of (5.9), (5.12).
- :func:`state_space_fn` ``(set_, damping, input_, angle_sign)``: ``A``, ``B`` of the
  linearised model (the Jacobian of the nonlinear one).
- :func:`transfer_functions_fn` ``(set_, damping, input_, angle_sign)``: the coefficients of
  ``x/in`` and ``theta/in`` (monic denominators) and their numbers.
- :func:`accelerations_fn` ``(backend)``: ``xdd``, ``thdd`` of the nonlinear model (Appendix A
  angle) in the parameter groups sigma, kappa, M_t; ``"numpy"`` for the batched simulator,
  ``"math"`` for the single-loop one.
- :func:`groups_fn` ``()`` and :func:`groups` ``(pvals)``: the groups ``sigma = J + m l^2``,
  ``kappa = m l``, ``M_t = M_c + m``.
- :func:`energy_fn` ``()``: the kinetic and potential energy ``T``, ``V``.
"""

from __future__ import annotations

import functools

import numpy as np

from derive.models import cips as dcips

__all__ = ["ARG_DOCS", "param_symbols", "coefficients_fn", "state_space_fn",
           "transfer_functions_fn", "accelerations_fn", "groups_fn", "groups", "energy_fn"]

#: What each argument of the generated functions is (by SymPy symbol name): Table 5.1's
#: parameters (with the actuator gain of 5.5.2.3), the states (Appendix A's angle), the input
#: and the parameter groups of :func:`derive.models.cips.grouped_equations_of_motion`.
ARG_DOCS = {
    "M_c": "cart mass M_c [kg] (Table 5.1)",
    "m": "mass of the pendulum m [kg] (Table 5.1)",
    "l": "length of the pendulum l (pivot to centre of mass) [m] (Table 5.1)",
    "J": "moment of inertia of the pendulum J [kg m^2] (Table 5.1)",
    "g": "gravitational constant g [m/s^2] (Table 5.1)",
    "b": "cart friction b [N s/m] (Table 5.1)",
    "d": "damping coefficient of the pivot d [N m s/rad] (Table 5.1)",
    "k_a": "actuator (DC motor) gain k_a, F = k_a u (5.5.2.3)",
    "x": "cart position x [m] (state)",
    "xdot": "cart velocity dx/dt [m/s] (state)",
    "theta": "pendulum angle theta [rad], Appendix A's (the negative of the thesis's) (state)",
    "thetadot": "pendulum angular velocity dtheta/dt [rad/s], Appendix A's angle (state)",
    "F": "force applied to the cart F [N] (input; Table 5.1: +-20 N)",
    "sigma": "parameter group sigma = J + m l^2 [kg m^2] (5.9)",
    "kappa": "parameter group kappa = m l [kg m]",
    "M_t": "parameter group M_t = M_c + m [kg] (the total moving mass)",
}


def _docs(args) -> dict[str, str]:
    return {a.name: ARG_DOCS[a.name] for a in args}


def _tag(set_: str, damping: bool, input_: str, angle_sign: int) -> str:
    return f"{set_}_{'damped' if damping else 'undamped'}_{input_}_{'p' if angle_sign > 0 else 'm'}"


def param_symbols() -> list:
    """The parameter symbols in the argument order of the generated parameter functions.

    Returns
    -------
    list of sympy.Symbol
        ``[M_c, m, l, J, g, b, d, k_a]`` (:func:`derive.models.cips.symbols`).
    """
    S = dcips.symbols()
    return [S.Mc, S.m, S.l, S.J, S.g, S.b, S.d, S.ka]


@functools.cache
def coefficients_fn(set_: str, input_: str):
    """The generated coefficients ``sigma, psi, b1, b2, a2`` ((5.9), (5.12)).

    Parameters
    ----------
    set_ : {"exact", "approximated"}
        The coefficient set (:func:`derive.models.cips.coefficients`).
    input_ : {"u", "F"}
        The input: the actuator command ``u`` (``F = k_a u``) or the force ``F``.

    Returns
    -------
    callable
        ``f(M_c, m, l, J, g, b, d, k_a) -> {"sigma", "psi", "b1", "b2", "a2"}`` (arrays).

    Examples
    --------
    At Table 5.1 with the recorded settings (g = 9.81, k_a = 15):

    >>> from numeric.cips import Params
    >>> out = coefficients_fn("exact", "u")(*Params().values())
    >>> [round(float(out[k]), 4) for k in ("b1", "b2", "a2")]
    [5.8419, 3.9577, 6.8073]
    """
    from derive import codegen

    c = dcips.coefficients(set_, input_)
    args = param_symbols()
    return codegen.generate(f"cips_coefficients_{set_}_{input_}", c, args,
                            doc=f"CIPS coefficients ({set_} set, input {input_}).",
                            arg_docs=_docs(args))


@functools.cache
def state_space_fn(set_: str, damping: bool, input_: str, angle_sign: int):
    """The generated linearised model ``A`` (4 x 4), ``B`` (4 x 1), states ``(x, xd, theta,
    thetad)`` (:func:`derive.models.cips.state_space`).

    Parameters
    ----------
    set_ : {"exact", "approximated"}
        The coefficient set.
    damping : bool
        Whether the friction ``b``, ``d`` is kept.
    input_ : {"u", "F"}
        The input.
    angle_sign : {-1, 1}
        ``-1``: the thesis's angle; ``+1``: Appendix A's.

    Returns
    -------
    callable
        ``f(M_c, m, l, J, g, b, d, k_a) -> {"A", "B"}`` (arrays ``[..., 4, 4]``, ``[..., 4, 1]``).
    """
    from derive import codegen

    A, B, _ = dcips.state_space(set_, angle_sign, damping, input_)
    exprs = {"A": A, "B": B}
    tag = _tag(set_, damping, input_, angle_sign)
    args = param_symbols()
    return codegen.generate(f"cips_state_space_{tag}", exprs, args,
                            doc=f"CIPS linear state space ({tag}).", arg_docs=_docs(args))


@functools.cache
def transfer_functions_fn(set_: str, damping: bool, input_: str, angle_sign: int):
    """The generated coefficients of ``x/in`` and ``theta/in``
    (:func:`derive.models.cips.transfer_functions`), each divided by the leading coefficient of
    its denominator.

    Parameters
    ----------
    set_ : {"exact", "approximated"}
        The coefficient set.
    damping : bool
        Whether the friction ``b``, ``d`` is kept.
    input_ : {"u", "F"}
        The input.
    angle_sign : {-1, 1}
        ``-1``: the thesis's angle; ``+1``: Appendix A's.

    Returns
    -------
    fn : callable
        ``f(M_c, m, l, J, g, b, d, k_a) -> {"x_num_k", "x_den_k", "theta_num_k", ...}``
        (highest power of s first).
    shape : dict
        ``{"x": (numerator length, denominator length), "theta": (...)}``.
    """
    import sympy

    from derive import codegen

    S = dcips.symbols()
    tf = dcips.transfer_functions(set_, angle_sign, damping, input_)
    exprs, shape = {}, {}
    for name, G in (("x", tf.x), ("theta", tf.theta)):
        num, den = sympy.fraction(sympy.cancel(G))
        pn, pd = sympy.Poly(num, S.s), sympy.Poly(den, S.s)
        lc = pd.LC()
        cn = [sympy.cancel(c / lc) for c in pn.all_coeffs()]
        cd = [sympy.cancel(c / lc) for c in pd.all_coeffs()]
        shape[name] = (len(cn), len(cd))
        exprs.update({f"{name}_num_{k}": c for k, c in enumerate(cn)})
        exprs.update({f"{name}_den_{k}": c for k, c in enumerate(cd)})
    tag = _tag(set_, damping, input_, angle_sign)
    args = param_symbols()
    fn = codegen.generate(f"cips_tf_{tag}", exprs, args,
                          doc=f"CIPS transfer functions x/in, theta/in ({tag}).",
                          arg_docs=_docs(args))
    return fn, shape


#: The generated function's name per backend (as the two simulators named them before).
_ACC_NAMES = {"numpy": "cips_nonlinear_rhs", "math": "cips_accelerations_scalar"}


@functools.cache
def accelerations_fn(backend: str = "numpy"):
    """The generated accelerations of the nonlinear model (Lagrange, Appendix A's angle) in the
    parameter groups sigma, kappa, M_t (:func:`derive.models.cips.grouped_equations_of_motion`:
    fewer operations per call).

    Parameters
    ----------
    backend : {"numpy", "math"}, optional
        ``"numpy"``: arrays (the batched :func:`numeric.cips.simulate_two_loop`); ``"math"``:
        scalar floats (the single loop of :func:`numeric.pendulum_loop.cips_plant`).

    Returns
    -------
    callable
        ``f(xdot, theta, thetadot, F, sigma, kappa, M_t, g, b, d) -> {"xdd", "thdd"}``.

    Examples
    --------
    Upright and at rest without force the pendulum is in equilibrium:

    >>> from numeric.cips import Params
    >>> acc = accelerations_fn("math")
    >>> acc(0.0, 0.0, 0.0, 0.0, *(float(v) for v in groups(Params().values())))
    {'xdd': 0.0, 'thdd': 0.0}
    """
    from derive import codegen

    if backend not in _ACC_NAMES:
        raise ValueError(f"backend must be one of {tuple(_ACC_NAMES)}, not {backend!r}")
    S = dcips.symbols()
    G = dcips.grouped_equations_of_motion()
    args = [S.xd, S.th, S.thd, S.F, S.sigma, S.kappa, S.Mt, S.g, S.b, S.d]
    return codegen.generate(
        _ACC_NAMES[backend], {"xdd": G.xdd, "thdd": G.thdd}, args,
        doc="CIPS nonlinear accelerations (Lagrange; Appendix A angle) in the parameter "
            "groups sigma = J + m l^2, kappa = m l, M_t = M_c + m.",
        backend=backend, arg_docs=_docs(args))


@functools.cache
def groups_fn():
    """The generated parameter groups of :func:`accelerations_fn`.

    Returns
    -------
    callable
        ``f(M_c, m, l, J, g, b, d, k_a) -> {"sigma", "kappa", "M_t"}`` (arrays).
    """
    from derive import codegen

    G = dcips.grouped_equations_of_motion()
    args = param_symbols()
    return codegen.generate(
        "cips_parameter_groups", {str(k): v for k, v in G.groups.items()}, args,
        doc="CIPS parameter groups sigma, kappa, M_t.", arg_docs=_docs(args))


def groups(pvals) -> tuple:
    """The group arguments ``(sigma, kappa, M_t, g, b, d)`` of :func:`accelerations_fn`.

    Parameters
    ----------
    pvals : sequence of array_like
        The parameter arrays in the order ``(M_c, m, l, J, g, b, d, k_a)``.

    Returns
    -------
    tuple of ndarray
        ``(sigma, kappa, M_t, g, b, d)`` (float arrays).
    """
    out = groups_fn()(*pvals)
    return (np.asarray(out["sigma"], float), np.asarray(out["kappa"], float),
            np.asarray(out["M_t"], float), *(np.asarray(v, float) for v in pvals[4:7]))


@functools.cache
def energy_fn():
    """The generated kinetic and potential energy (Appendix A's angle; ``V = m g l cos theta``).

    Returns
    -------
    callable
        ``f(x, xdot, theta, thetadot, M_c, m, l, J, g) -> {"T", "V"}`` (arrays).
    """
    from derive import codegen

    S = dcips.symbols()
    E = dcips.energies()
    args = [S.x, S.xd, S.th, S.thd, S.Mc, S.m, S.l, S.J, S.g]
    return codegen.generate("cips_energy", {"T": E.T, "V": E.V}, args,
                            doc="CIPS kinetic and potential energy (Appendix A angle).",
                            arg_docs=_docs(args))
