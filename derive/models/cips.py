"""Cart inverted pendulum system (CIPS): mechanics by Lagrange, linearisation, transfer functions
and the symbolic check of the printed model equations (thesis Section 5.3, Appendix A, 5.5.2.3).

SymPy only.  Every public function is cached (:func:`functools.cache`); numbers are produced by
code generation in :mod:`numeric.cips` (``derive.codegen.generate``).

Model (Fig. 5.1, Appendix A).  Cart position ``x``, pendulum angle ``theta`` from the upright,
centre of mass at ``x_G = x + l sin(theta)``, ``y_G = l cos(theta)`` ((A.2); the text before
(A.1) prints ``x + l cos(theta)``, see :func:`compare_printed`).  Symbols: ``M_c`` cart mass,
``m`` pendulum mass, ``l`` pivot to centre of mass, ``J`` inertia about the centre of mass,
``g``, ``b`` cart friction, ``d`` pivot damping (the thesis's ``zeta`` in Appendix A), ``F``
force on the cart, ``k_a`` actuator gain with ``F = k_a u`` (the "DC motor gain 15" of
5.5.2.3; ERRATA: it multiplies b1 and b2, not a2).

    T = M_c xd^2/2 + m (xG'^2 + yG'^2)/2 + J thd^2/2,   V = m g l cos(theta),
    Rayleigh R = b xd^2/2 + d thd^2/2,   generalised forces (F, 0).

Angle sign.  The derivation uses Appendix A's angle (``APPENDIX_A = +1``: theta > 0 when the
pendulum leans towards +x).  The thesis's angle in (5.6), (5.10)-(5.12) and in the loop (5.14)
is its negative (``THESIS = -1``; then ``P2 = +b2/(s^2 - a2)``).  ``angle_sign`` is the factor
``theta_used = angle_sign * theta_AppendixA``.

Coefficient sets (``set=``).  ``"exact"``: the linearisation as it is.  ``"approximated"``: every
``m^2 l^2`` neglected (thesis (5.7)-(5.12): ``sigma (M_c + m) = psi + m^2 l^2`` with ``m^2 l^2``
small), made precise here as *first order in the coupling* ``kappa = m l`` with
``sigma = J + m l^2`` and ``M_c + m`` held fixed (we write the model in ``sigma, M_c + m, kappa``
and keep the terms of order ``kappa^0`` and ``kappa^1``).  Without damping its transfer functions
are exactly the thesis's ``P1 = b1/s^2``, ``P2 = b2/(s^2 - a2)`` with ``b1 = k_a/(M_c + m)``,
``b2 = k_a m l/(sigma (M_c + m))``, ``a2 = m g l/sigma``; the exact set's reduced coefficients
are ``b1 = k_a sigma/psi``, ``b2 = k_a m l/psi``, ``a2 = m g l (M_c + m)/psi``,
``psi = J (M_c + m) + M_c m l^2`` (computed from the transfer functions, not typed).

API (all cached)
----------------
- ``symbols()`` -> namespace: ``Mc m l J g b d F ka u t s``, states ``x xd th thd``,
  accelerations ``xdd thdd``, time functions ``xt tht``, reaction forces ``lam gam``, thesis
  names ``sigma psi a2 b1 b2``, coupling ``kappa``, ``Mt`` (= M_c + m), loop gains
  ``Kp1 Ki1 Kd1 Kp2 Ki2 Kd2 N1 N2``; ``STATES = (x, xd, th, thd)``.
- ``kinematics()``, ``energies()`` (T, V, R, E = T + V in state symbols), ``lagrange_equations()``
  (the two residuals = 0, in symbols), ``reaction_forces()`` (lambda, gamma by Newton's law for
  the centre of mass), ``equations_of_motion()`` -> ``{xdd: ..., thdd: ...}``,
  ``mass_matrix_determinant()`` = ``psi + m^2 l^2 sin^2(theta)``,
  ``grouped_equations_of_motion()`` (the same in sigma, kappa = m l, M_t = M_c + m).
- ``state_equations(input="F"|"u")`` -> Matrix f with ``d/dt (x, xd, th, thd) = f`` (Appendix A
  angle; nonlinear).
- ``jacobian(input)`` -> (A, B) at the upright equilibrium (exact, Appendix A angle).
- ``state_space(set="exact", angle_sign=THESIS, damping=True, input="u")`` -> (A, B, C),
  ``C`` = rows (x, theta).
- ``transfer_functions(set="exact", angle_sign=THESIS, damping=False, input="u")`` ->
  namespace(x=x/in, theta=theta/in) = ``C (sI - A)^-1 B`` (cancelled rational functions in s).
- ``coefficients(set="exact", input="u")`` -> {"sigma", "psi", "b1", "b2", "a2"} in the physical
  symbols; ``named_coefficients(set, input)`` -> the same written with the symbols sigma, psi.
- ``thesis_plants(set="exact", angle_sign=THESIS, input="u", symbolic=False)`` -> (P1, P2) =
  ``b1/s^2``, ``angle_sign*(-1)*b2/(s^2 - a2)`` (symbolic=True: in the symbols b1, b2, a2).
- ``loop_characteristic(filtered=False)`` -> Poly in s: numerator of ``1 - P1 C1 + P2 C2``
  (5.14)-(5.16) with ``P1 = b1/s^2``, ``P2 = b2/(s^2 - a2)``, ``C_n = Kp + Ki/s + Kd s`` (or
  ``Kd N s/(s + N)`` when filtered): ``s^3 (s^2 - a2) (...)`` (ideal), monic, degree 5.
- ``printed_equations()`` -> {eq: dict(kind, printed, ...)} typed from the thesis as printed;
  ``compare_printed()`` -> [{"eq", "printed", "derived", "correct", "difference", "note",
  "convention"}] decided symbolically.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError

__all__ = [
    "SETS",
    "THESIS",
    "APPENDIX_A",
    "symbols",
    "kinematics",
    "energies",
    "lagrange_equations",
    "reaction_forces",
    "equations_of_motion",
    "mass_matrix_determinant",
    "grouped_equations_of_motion",
    "state_equations",
    "jacobian",
    "state_space",
    "transfer_functions",
    "coefficients",
    "named_coefficients",
    "thesis_plants",
    "loop_characteristic",
    "printed_equations",
    "compare_printed",
]

SETS = ("exact", "approximated")
THESIS = -1
APPENDIX_A = 1
_INPUTS = ("F", "u")


# ------------------------------------------------------------------------------- checks
def _check_set(set_: str) -> str:
    if set_ not in SETS:
        raise InputError(f"coefficient set must be 'exact' or 'approximated', got {set_!r}")
    return set_


def _check_sign(angle_sign) -> int:
    if isinstance(angle_sign, bool) or angle_sign not in (1, -1):
        raise InputError(f"angle_sign must be +1 (Appendix A) or -1 (thesis), got {angle_sign!r}")
    return int(angle_sign)


def _check_input(inp: str) -> str:
    if inp not in _INPUTS:
        raise InputError(f"input must be 'F' (force) or 'u' (F = ka u), got {inp!r}")
    return inp


# ------------------------------------------------------------------------------ symbols
@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def symbols() -> SimpleNamespace:
    """All symbols of the CIPS model (see the module docstring)."""
    pos = {"positive": True}
    Mc, m, l, J, g, ka = sympy.symbols("M_c m l J g k_a", **pos)
    b, d = sympy.symbols("b d", nonnegative=True)
    F, u = sympy.symbols("F u", real=True)
    t = sympy.Symbol("t", real=True)
    s = sympy.Symbol("s")
    x, xd, xdd = sympy.symbols("x xdot xddot", real=True)
    th, thd, thdd = sympy.symbols("theta thetadot thetaddot", real=True)
    xt = sympy.Function("x", real=True)(t)
    tht = sympy.Function("theta", real=True)(t)
    lam, gam = sympy.symbols("lambda gamma", real=True)
    sigma, psi = sympy.symbols("sigma psi", **pos)
    a2, b1, b2 = sympy.symbols("a2 b1 b2", real=True)
    kappa, Mt = sympy.symbols("kappa M_t", **pos)
    gains = sympy.symbols("K_p1 K_i1 K_d1 K_p2 K_i2 K_d2", real=True)
    N1, N2 = sympy.symbols("N1 N2", **pos)
    return SimpleNamespace(
        Mc=Mc, m=m, l=l, J=J, g=g, b=b, d=d, F=F, ka=ka, u=u, t=t, s=s,
        x=x, xd=xd, xdd=xdd, th=th, thd=thd, thdd=thdd, xt=xt, tht=tht, lam=lam, gam=gam,
        sigma=sigma, psi=psi, a2=a2, b1=b1, b2=b2, kappa=kappa, Mt=Mt,
        Kp1=gains[0], Ki1=gains[1], Kd1=gains[2], Kp2=gains[3], Ki2=gains[4], Kd2=gains[5],
        N1=N1, N2=N2, STATES=(x, xd, th, thd),
        params=(Mc, m, l, J, g, b, d, ka),
    )


def _to_symbols(expr):
    """Replace x(t), theta(t) and their first two derivatives by the state symbols."""
    S = symbols()
    t = S.t
    rep = {
        sympy.Derivative(S.xt, (t, 2)): S.xdd,
        sympy.Derivative(S.tht, (t, 2)): S.thdd,
        sympy.Derivative(S.xt, t): S.xd,
        sympy.Derivative(S.tht, t): S.thd,
        S.xt: S.x,
        S.tht: S.th,
    }
    return sympy.sympify(expr).xreplace(rep)


def _sigma_expr():
    S = symbols()
    return S.J + S.m * S.l**2


def _psi_expr():
    S = symbols()
    return S.J * (S.Mc + S.m) + S.Mc * S.m * S.l**2


# ----------------------------------------------------------------------- Lagrange mechanics
@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_mechanics_numerically",
    equations=("A.2",),
)
@functools.cache
def kinematics() -> SimpleNamespace:
    """Centre of mass of the pendulum (functions of t): ``xG = x + l sin(theta)``,
    ``yG = l cos(theta)`` (Fig. 5.1, (A.2))."""
    S = symbols()
    return SimpleNamespace(xG=S.xt + S.l * sympy.sin(S.tht), yG=S.l * sympy.cos(S.tht))


@verified_by("tests/test_derive_crosschecks.py::test_cips_mechanics_numerically")
@functools.cache
def energies() -> SimpleNamespace:
    """Kinetic energy T, potential energy V, Rayleigh dissipation R and E = T + V (in the state
    symbols); ``*_t`` versions in the time functions."""
    S = symbols()
    K = kinematics()
    t = S.t
    xd = sympy.diff(S.xt, t)
    thd = sympy.diff(S.tht, t)
    T = (S.Mc * xd**2 / 2
         + S.m * (sympy.diff(K.xG, t) ** 2 + sympy.diff(K.yG, t) ** 2) / 2
         + S.J * thd**2 / 2)
    V = S.m * S.g * K.yG
    R = S.b * xd**2 / 2 + S.d * thd**2 / 2
    Ts = sympy.trigsimp(sympy.expand(_to_symbols(T)))
    return SimpleNamespace(
        T=Ts, V=_to_symbols(V), R=_to_symbols(R), E=Ts + _to_symbols(V), T_t=T, V_t=V, R_t=R,
    )


@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_mechanics_numerically",
    equations=("A.5", "A.6"),
)
@functools.cache
def lagrange_equations() -> tuple:
    """Lagrange's equations with dissipation, ``d/dt dL/dqd - dL/dq + dR/dqd - Q = 0``,
    ``q = (x, theta)``, ``Q = (F, 0)``; returned as the two residuals in the state symbols
    (they are (A.5) and (A.6))."""
    S = symbols()
    E = energies()
    t = S.t
    L = E.T_t - E.V_t
    res = []
    for q, Q in ((S.xt, S.F), (S.tht, 0)):
        qd = sympy.diff(q, t)
        r = sympy.diff(sympy.diff(L, qd), t) - sympy.diff(L, q) + sympy.diff(E.R_t, qd) - Q
        res.append(sympy.expand(sympy.trigsimp(_to_symbols(r))))
    return tuple(res)


@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_mechanics_numerically",
    equations=("A.2", "A.3"),
)
@functools.cache
def reaction_forces() -> SimpleNamespace:
    """Pivot forces on the pendulum by Newton's law for its centre of mass: horizontal
    ``lambda = m xG''``, vertical ``gamma = m yG'' + m g`` (state symbols; cf. (A.2), (A.3))."""
    S = symbols()
    K = kinematics()
    t = S.t
    lam = _to_symbols(S.m * sympy.diff(K.xG, t, 2))
    gam = _to_symbols(S.m * sympy.diff(K.yG, t, 2) + S.m * S.g)
    return SimpleNamespace(lam=sympy.expand(lam), gam=sympy.expand(gam))


@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_mechanics_numerically",
    equations=("5.1", "A.10"),
)
@functools.cache
def mass_matrix_determinant():
    """``J (M_c + m) + M_c m l^2 + m^2 l^2 sin^2(theta)`` (the denominator of (5.1), (A.10))."""
    S = symbols()
    return _psi_expr() + S.m**2 * S.l**2 * sympy.sin(S.th) ** 2


@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_mechanics_numerically",
    equations=("A.11", "A.10"),
)
@functools.cache
def equations_of_motion() -> dict:
    """Lagrange's equations solved for the accelerations: ``{xdd: ..., thdd: ...}`` over the
    common denominator :func:`mass_matrix_determinant` ((A.11), and (A.10) corrected)."""
    S = symbols()
    res = sympy.Matrix(lagrange_equations())
    acc = sympy.Matrix([S.xdd, S.thdd])
    M = res.jacobian(acc)  # mass matrix (the residuals are linear in the accelerations)
    rhs = -res.xreplace({S.xdd: 0, S.thdd: 0})
    D = mass_matrix_determinant()
    if not _is_zero(M.det() - D):  # pragma: no cover - internal consistency
        raise AssertionError("mass matrix determinant differs from psi + m^2 l^2 sin^2")
    num = M.adjugate() * rhs
    out = {}
    for i, k in enumerate((S.xdd, S.thdd)):
        out[k] = sympy.collect(sympy.expand(num[i]), [S.F, S.b, S.d, S.g]) / D
    return out


@verified_by(
    "tests/test_codegen_backends.py::test_the_pendulum_accelerations_equal_lambdify",
    equations=("A.11",),
)
@functools.cache
def grouped_equations_of_motion() -> SimpleNamespace:
    """:func:`equations_of_motion` rewritten in the parameter groups ``sigma = J + m l^2``,
    ``kappa = m l``, ``M_t = M_c + m`` (and g, b, d): the nonlinear model depends on the
    masses, length and inertia only through these three (used for fast generated code).
    Returns ``namespace(xdd, thdd, groups={sigma: ..., kappa: ..., Mt: ...})``."""
    S = symbols()
    eom = equations_of_motion()
    rep = {S.J: S.sigma - S.kappa * S.l, S.Mc: S.Mt - S.kappa / S.l, S.m: S.kappa / S.l}
    out = {}
    for k in (S.xdd, S.thdd):
        num, den = sympy.fraction(sympy.cancel(eom[k].xreplace(rep)))
        e = (sympy.collect(sympy.expand(num), [S.F, S.b, S.d, S.g])
             / sympy.collect(sympy.expand(den), [S.kappa]))
        if S.l in e.free_symbols:  # pragma: no cover - structure of the model
            raise AssertionError("the CIPS equations depend on l beyond sigma, kappa, M_t")
        out[k] = e
    groups = {S.sigma: _sigma_expr(), S.kappa: S.m * S.l, S.Mt: S.Mc + S.m}
    return SimpleNamespace(xdd=out[S.xdd], thdd=out[S.thdd], groups=groups)


def _force(input: str):
    S = symbols()
    return S.F if input == "F" else S.ka * S.u


@verified_by("tests/test_derive_crosschecks.py::test_cips_mechanics_numerically")
@functools.cache
def state_equations(input: str = "F") -> sympy.Matrix:
    """``d/dt (x, xd, theta, thetad) = f`` (nonlinear, Appendix A angle); ``input="u"``
    substitutes ``F = ka u``.

    Parameters
    ----------
    input : str, optional
        ``"F"`` (the force) or ``"u"`` (the voltage, ``F = ka u``).
    """
    _check_input(input)
    S = symbols()
    eom = equations_of_motion()
    f = sympy.Matrix([S.xd, eom[S.xdd], S.thd, eom[S.thdd]])
    return f.xreplace({S.F: _force(input)})


@verified_by("tests/test_derive_crosschecks.py::test_cips_mechanics_numerically")
@functools.cache
def jacobian(input: str = "F") -> tuple:
    """Exact linearisation about the upright equilibrium ``x = xd = theta = thetad = 0``,
    input 0: ``(A, B)`` = Jacobians of :func:`state_equations` (Appendix A angle).

    Parameters
    ----------
    input : str, optional
        ``"F"`` or ``"u"`` (:func:`state_equations`).
    """
    _check_input(input)
    S = symbols()
    f = state_equations(input)
    X = sympy.Matrix(S.STATES)
    v = S.F if input == "F" else S.u
    at = {S.x: 0, S.xd: 0, S.th: 0, S.thd: 0, v: 0}
    A = f.jacobian(X).subs(at).applyfunc(sympy.simplify)
    B = f.jacobian(sympy.Matrix([v])).subs(at).applyfunc(sympy.simplify)
    return A, B


def _first_order_in_coupling(expr):
    """``expr`` (rational in the physical symbols) to first order in ``kappa = m l`` with
    ``sigma = J + m l^2`` and ``M_c + m`` held fixed (the thesis's 'm^2 l^2 neglected')."""
    S = symbols()
    eps = sympy.Symbol("epsilon")
    e = sympy.sympify(expr).xreplace({
        S.J: S.sigma - S.kappa * S.l, S.Mc: S.Mt - S.kappa / S.l, S.m: S.kappa / S.l,
    })
    e = sympy.cancel(e)
    if S.l in e.free_symbols:  # pragma: no cover - the linear model depends on m, l via kappa
        raise AssertionError("the linear CIPS model is not a function of sigma, M_c + m, m l")
    e = e.xreplace({S.kappa: eps * S.kappa})
    approx = e.subs(eps, 0) + sympy.diff(e, eps).subs(eps, 0)
    back = {S.sigma: _sigma_expr(), S.Mt: S.Mc + S.m, S.kappa: S.m * S.l}
    return sympy.factor(sympy.cancel(approx.xreplace(back)))


def _transform(A, B, angle_sign):
    T = sympy.diag(1, 1, angle_sign, angle_sign)
    return T * A * T, T * B


@verified_by(
    "tests/test_cips_model.py::test_linear_model_equals_numeric_jacobian",
    "tests/test_cips_model.py::test_transfer_functions_equal_ss2tf",
    equations=("5.3", "5.4", "5.5"),
)
@functools.cache
def state_space(
    set: str = "exact", angle_sign: int = THESIS, damping: bool = True, input: str = "u"
) -> tuple:
    """Linear state-space model ``(A, B, C)``, states ``(x, xd, theta, thetad)`` in the chosen
    angle convention, outputs ``(x, theta)``.  ``damping=False`` sets ``b = d = 0`` (the thesis
    neglects them from (5.5) on); ``set="approximated"``: first order in the coupling.

    Parameters
    ----------
    set : str, optional
        ``"exact"`` or ``"approximated"``.
    angle_sign : int, optional
        ``THESIS = -1`` (the thesis's angle of Chapter 5) or ``APPENDIX_A = +1``.
    damping : bool, optional
        Keep the frictions ``b`` and ``d``.
    input : str, optional
        ``"F"`` or ``"u"`` (:func:`state_equations`).
    """
    _check_set(set)
    angle_sign = _check_sign(angle_sign)
    _check_input(input)
    S = symbols()
    A, B = jacobian(input)
    if not damping:
        A = A.subs({S.b: 0, S.d: 0})
    if set == "approximated":
        A = A.applyfunc(_first_order_in_coupling)
        B = B.applyfunc(_first_order_in_coupling)
    A, B = _transform(A, B, angle_sign)
    C = sympy.Matrix([[1, 0, 0, 0], [0, 0, 1, 0]])
    return A.applyfunc(sympy.factor), B.applyfunc(sympy.factor), C


@verified_by(
    "tests/test_cips_model.py::test_transfer_functions_equal_ss2tf",
    equations=("5.6", "5.7", "5.8"),
)
@functools.cache
def transfer_functions(
    set: str = "exact", angle_sign: int = THESIS, damping: bool = False, input: str = "u"
) -> SimpleNamespace:
    """``x/in`` and ``theta/in`` = ``C (sI - A)^-1 B`` of :func:`state_space` (cancelled).

    Exact, no damping, input F, Appendix A angle: (5.5) and (5.6) up to the angle sign.

    Parameters
    ----------
    set : str, optional
        ``"exact"`` or ``"approximated"``.
    angle_sign : int, optional
        ``THESIS = -1`` (the thesis's angle) or ``APPENDIX_A = +1``.
    damping : bool, optional
        Keep the frictions ``b`` and ``d``.
    input : str, optional
        ``"F"`` or ``"u"``.
    """
    S = symbols()
    s = S.s
    A, B, C = state_space(set, angle_sign, damping, input)
    # second-order form: rows 0, 2 of A are the kinematics (xd, thd); rows 1, 3 give
    # s^2 q = K q + D s q + Bq v  ->  (s^2 I - D s - K) q = Bq v, a 2 x 2 polynomial system
    if list(A[0, :]) != [0, 1, 0, 0] or list(A[2, :]) != [0, 0, 0, 1]:  # pragma: no cover
        raise AssertionError("unexpected state-space structure")
    K = A.extract([1, 3], [0, 2])
    D = A.extract([1, 3], [1, 3])
    Bq = B.extract([1, 3], [0])
    P = s**2 * sympy.eye(2) - D * s - K
    dens = [sympy.fraction(sympy.together(e))[1] for e in list(P) + list(Bq)]
    Lden = sympy.lcm_list(dens)
    P = (Lden * P).applyfunc(lambda e: sympy.expand(sympy.cancel(e)))
    Bq = (Lden * Bq).applyfunc(lambda e: sympy.expand(sympy.cancel(e)))
    den = sympy.expand(P.det())
    num = (P.adjugate() * Bq).applyfunc(sympy.expand)
    x = sympy.factor(sympy.cancel(num[0] / den))
    th = sympy.factor(sympy.cancel(num[1] / den))
    return SimpleNamespace(x=x, theta=th)


def _leading_ratio(expr):
    S = symbols()
    num, den = sympy.fraction(sympy.cancel(expr))
    pn, pd = sympy.Poly(num, S.s), sympy.Poly(den, S.s)
    return pn, pd, sympy.cancel(pn.LC() / pd.LC())


@verified_by(
    "tests/test_cips_model.py::test_coefficients_match_transfer_functions",
    "tests/test_derive_crosschecks.py::test_cips_thesis_plants_numerically",
    equations=("5.9", "5.10", "5.11", "5.12"),
)
@functools.cache
def coefficients(set: str = "exact", input: str = "u") -> dict:
    """The thesis's coefficients computed from the damping-free transfer functions:
    ``b1 = lim s^2 x/in``, ``b2 = lim s^2 theta/in`` (thesis angle, s -> oo), ``a2`` = the
    nonzero pole of ``theta/in`` squared (its denominator ``~ s^2 - a2``); plus the
    definitions ``sigma = J + m l^2``, ``psi = J (M_c + m) + M_c m l^2``.

    Parameters
    ----------
    set : str, optional
        ``"exact"`` or ``"approximated"``.
    input : str, optional
        ``"F"`` or ``"u"``.
    """
    _check_set(set)
    _check_input(input)
    S = symbols()
    tf = transfer_functions(set, THESIS, False, input)
    pn, pd, b1 = _leading_ratio(S.s**2 * tf.x)
    pn, pd, b2 = _leading_ratio(S.s**2 * tf.theta)
    den = sympy.Poly(sympy.fraction(sympy.cancel(tf.theta))[1], S.s)
    while den.eval(0) == 0:
        den = sympy.Poly(sympy.cancel(den.as_expr() / S.s), S.s)
    cs = den.all_coeffs()
    if len(cs) != 3 or cs[1] != 0:  # pragma: no cover - structure of the model
        raise AssertionError(f"theta/in denominator is not c (s^2 - a2): {den}")
    a2 = sympy.factor(-cs[2] / cs[0])
    return {"sigma": _sigma_expr(), "psi": _psi_expr(), "b1": sympy.factor(b1),
            "b2": sympy.factor(b2), "a2": a2}


def _name_factors(expr):
    """Write ``expr`` with the factors equal to sigma or psi replaced by those symbols."""
    S = symbols()
    named = {S.sigma: _sigma_expr(), S.psi: _psi_expr()}
    num, den = sympy.fraction(sympy.factor(expr))

    def rename(p):
        c, fs = sympy.factor_list(p)
        out = c
        for f, k in fs:
            for sym, e in named.items():
                if sympy.expand(f - e) == 0:
                    f = sym
                    break
            out *= f**k
        return out

    return rename(num) / rename(den)


@verified_by("tests/test_derive_crosschecks.py::test_cips_thesis_plants_numerically")
@functools.cache
def named_coefficients(set: str = "exact", input: str = "u") -> dict:
    """:func:`coefficients` written with the thesis's symbols sigma, psi, e.g. exact
    ``b1 = ka sigma/psi``; approximated ``b2 = ka m l/(sigma (M_c + m))``.

    Parameters
    ----------
    set : str, optional
        ``"exact"`` or ``"approximated"``.
    input : str, optional
        ``"F"`` or ``"u"``.
    """
    c = coefficients(set, input)
    return {k: _name_factors(v) for k, v in c.items() if k in ("b1", "b2", "a2")}


@verified_by(
    "tests/test_derive_crosschecks.py::test_cips_thesis_plants_numerically",
    equations=("5.9", "5.11"),
)
@functools.cache
def thesis_plants(
    set: str = "exact", angle_sign: int = THESIS, input: str = "u", symbolic: bool = False
) -> tuple:
    """The thesis's reduced plants (5.9), (5.11): ``P1 = b1/s^2``, ``P2 = +-b2/(s^2 - a2)``
    (``+`` in the thesis's angle).  ``symbolic=True`` uses the symbols b1, b2, a2.

    Parameters
    ----------
    set : str, optional
        ``"exact"`` or ``"approximated"``.
    angle_sign : int, optional
        ``THESIS = -1`` (the thesis's angle) or ``APPENDIX_A = +1``.
    input : str, optional
        ``"F"`` or ``"u"``.
    symbolic : bool, optional
        Write the plants in the symbols ``b1, b2, a2``.

    Examples
    --------
    >>> thesis_plants(symbolic=True)
    (b1/s**2, b2/(-a2 + s**2))
    """
    S = symbols()
    angle_sign = _check_sign(angle_sign)
    if symbolic:
        b1, b2, a2 = S.b1, S.b2, S.a2
    else:
        c = coefficients(set, input)
        b1, b2, a2 = c["b1"], c["b2"], c["a2"]
    return b1 / S.s**2, -angle_sign * b2 / (S.s**2 - a2)


def _pid(Kp, Ki, Kd, N=None):
    S = symbols()
    s = S.s
    if N is None:
        return Kp + Ki / s + Kd * s
    return Kp + Ki / s + Kd * N * s / (s + N)


@verified_by(
    "tests/test_cips_sim.py::test_loop_polynomial_matches_derive_5_170",
    "tests/test_cips_sim.py::test_closed_loop_poles_are_roots_of_the_loop_polynomial",
    equations=("5.14", "5.15", "5.16", "5.170"),
)
@functools.cache
def loop_characteristic(filtered: bool = False) -> sympy.Poly:
    """Numerator of ``1 - P1 C1 + P2 C2`` ((5.14), thesis angle) with the symbolic thesis plants
    and PIDs (5.15): ideal, ``s^3 (s^2 - a2) (1 - P1 C1 + P2 C2)`` = (5.16)/(5.170) (degree 5);
    filtered (``Kd N s/(s + N)``), ``s^3 (s^2 - a2)(s + N1)(s + N2) (...)`` (degree 7).

    Parameters
    ----------
    filtered : bool, optional
        The PIDs with the derivative filter ``Kd N s/(s + N)``.

    Examples
    --------
    >>> loop_characteristic().degree(), loop_characteristic(filtered=True).degree()
    (5, 7)
    """
    S = symbols()
    s = S.s
    P1, P2 = thesis_plants(angle_sign=THESIS, symbolic=True)
    N1, N2 = (S.N1, S.N2) if filtered else (None, None)
    C1 = _pid(S.Kp1, S.Ki1, S.Kd1, N1)
    C2 = _pid(S.Kp2, S.Ki2, S.Kd2, N2)
    mult = s**3 * (s**2 - S.a2)
    if filtered:
        mult *= (s + S.N1) * (s + S.N2)
    return sympy.Poly(sympy.cancel(mult * (1 - P1 * C1 + P2 * C2)), s)


# ------------------------------------------------------------------------- zero testing
def _trig_poly(expr):
    S = symbols()
    sn, cs = sympy.symbols("S_theta C_theta", real=True)
    e = sympy.sympify(expr).subs({sympy.sin(S.th): sn, sympy.cos(S.th): cs})
    return e, sn, cs


def _is_zero(expr) -> bool:
    """Exact zero test of a rational function of the symbols, sin(theta) and cos(theta):
    numerator reduced modulo ``sin^2 + cos^2 - 1``."""
    e, sn, cs = _trig_poly(expr)
    num = sympy.expand(sympy.fraction(sympy.together(e))[0])
    if num == 0:
        return True
    if num.has(sympy.sin, sympy.cos):  # other trigonometric arguments: fall back
        return sympy.simplify(num) == 0
    rem = sympy.Poly(num, cs).rem(sympy.Poly(cs**2 + sn**2 - 1, cs))
    return sympy.expand(rem.as_expr()) == 0


def _reduced(expr):
    """``expr`` as numerator/denominator with the numerator reduced modulo
    ``sin^2 + cos^2 - 1`` (lowest power of cos), factored: a canonical, compact form."""
    e, sn, cs = _trig_poly(expr)
    num, den = sympy.fraction(sympy.cancel(sympy.together(e)))
    num = sympy.expand(num)
    if not num.has(sympy.sin, sympy.cos) and num != 0:
        num = sympy.Poly(num, cs).rem(sympy.Poly(cs**2 + sn**2 - 1, cs)).as_expr()
    S = symbols()
    back = {sn: sympy.sin(S.th), cs: sympy.cos(S.th)}
    return (sympy.factor(num) / sympy.factor(den)).xreplace(back)


def _pretty(expr) -> str:
    if isinstance(expr, sympy.MatrixBase):
        return str(expr.applyfunc(_reduced).tolist())
    return str(_reduced(expr))


def _tex(expr) -> str:
    """The LaTeX of what :func:`_pretty` shows (for the report's formulas)."""
    if isinstance(expr, sympy.MatrixBase):
        return sympy.latex(expr.applyfunc(_reduced))
    return sympy.latex(_reduced(expr))


# ----------------------------------------------------------------------- printed equations
@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
@functools.cache
def printed_equations() -> dict:
    """The printed model equations typed from the thesis exactly as printed.

    Each entry: ``kind`` and the printed object:
    ``accel`` (``target`` xdd/thdd, ``expr``; ``model`` nonlinear or linear (b = d = 0)),
    ``relation`` (``expr`` = lhs - rhs, must hold on the derived motion; ``model``),
    ``tf`` (``which`` x/theta, ``expr`` in s, ``set``; input F),
    ``coefficient`` (``name``, ``expr``, ``set``; input F), ``matrix`` (``A``, ``B``; input F),
    ``force`` (``name`` lam/gam, ``expr``), ``relation_forces`` (``expr`` in lam, gam),
    ``kinematics`` (``name`` xG, ``expr``), ``identity`` (``expr`` = 0),
    ``loop`` (``expr`` polynomial in s).  ``where`` is the thesis line (approximate)."""
    S = symbols()
    Mc, m, l, J, g, b, d, F, s = S.Mc, S.m, S.l, S.J, S.g, S.b, S.d, S.F, S.s
    x, xd, xdd, th, thd, thdd = S.x, S.xd, S.xdd, S.th, S.thd, S.thdd
    sin, cos = sympy.sin(th), sympy.cos(th)
    zeta = d
    psi = J * (Mc + m) + Mc * m * l**2
    sigma = J + m * l**2
    t = S.t
    out = {}
    # --- Section 5.3 ---------------------------------------------------------------------
    out["5.1"] = dict(kind="accel", target=xdd, model="nonlinear", where=2000, expr=(
        (J + m * l**2) * (F - b * xd + m * l * thd**2 * sin)
        - m**2 * l**2 * g * cos * sin + d * thd * (m * l * cos)
    ) / (J * (Mc + m) + Mc * m * l**2 + m**2 * l**2 * sin**2))
    out["5.2"] = dict(kind="accel", target=thdd, model="nonlinear", where=2002, expr=(
        -m * l * ((F - b * xd) * cos - (Mc + m) * g * sin + m * l * thd**2 * cos * sin)
        + (Mc + m) * d * thd
    ) / (J * (Mc + m) + Mc * m * l**2 - m**2 * l**2 * sin**2),
        reading="the pmatrix of the numerator is read as the argument of -ml (both rows)")
    out["5.3"] = dict(kind="accel", target=xdd, model="linear", where=2006, expr=(
        (J + m * l**2) * F - m**2 * l**2 * g * th) / (J * (Mc + m) + Mc * m * l**2))
    out["5.4"] = dict(kind="accel", target=thdd, model="linear", where=2008, expr=(
        -m * l * F + (Mc + m) * m * g * l * th) / (J * (Mc + m) + Mc * m * l**2))
    out["5.5"] = dict(kind="tf", which="x", set="exact", where=2012, expr=(
        (J + m * l**2) * s**2 - m * g * l) / (psi * s**4 - (m * g * l * (Mc + m)) * s**2))
    out["5.6"] = dict(kind="tf", which="theta", set="exact", where=2016, expr=(
        m * l * s**2) / (psi * s**4 - (m * g * l * (Mc + m)) * s**2))
    out["5.7"] = dict(kind="tf", which="x", set="exact", where=2020, expr=(
        (J + m * l**2) * (s**2 - m * g * l / (J + m * l**2))
    ) / (psi * (s**4 - m * g * l * (Mc + m) / psi * s**2)))
    out["5.7 identity"] = dict(kind="identity", where=2022,
                               expr=sigma * (Mc + m) - (psi + m**2 * l**2),
                               text="sigma (M_c + m) = psi + m^2 l^2")
    out["5.8"] = dict(kind="tf", which="x", set="approximated", where=2024, expr=(
        sigma * (s**2 - m * g * l / sigma)
    ) / (sigma * (Mc + m) * (s**4 - m * g * l * (Mc + m) / (sigma * (Mc + m)) * s**2)))
    out["5.9"] = dict(kind="tf", which="x", set="approximated", where=2028,
                      expr=1 / ((Mc + m) * s**2))
    out["5.9 b1"] = dict(kind="coefficient", name="b1", set="approximated", where=2032,
                         expr=1 / (Mc + m))
    out["5.10"] = dict(kind="tf", which="theta", set="approximated", where=2036, expr=(
        m * l * s**2
    ) / (sigma * (Mc + m) * (s**4 - m * g * l * (Mc + m) / (sigma * (Mc + m)) * s**2)))
    out["5.11"] = dict(kind="tf", which="theta", set="approximated", where=2038, expr=(
        m * l * s**2) / (sigma * (Mc + m) * (s**4 - m * g * l / sigma * s**2)))
    out["5.12 b2"] = dict(kind="coefficient", name="b2", set="approximated", where=2046,
                          expr=m * l / (sigma * (Mc + m)))
    out["5.12 a2"] = dict(kind="coefficient", name="a2", set="approximated", where=2046,
                          expr=m * g * l / sigma)
    out["5.13"] = dict(kind="matrix", where=2050, A=sympy.Matrix([
        [0, 1, 0, 0],
        [0, 0, (Mc + m) / (Mc * l) * g, 0],
        [0, 0, 0, 1],
        [0, 0, -m / Mc * g, 0],
    ]), B=sympy.Matrix([0, -1 / (Mc * l), 0, 1 / Mc]))
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = S.Kp1, S.Ki1, S.Kd1, S.Kp2, S.Ki2, S.Kd2
    a2_, b1_, b2_ = S.a2, S.b1, S.b2
    out["5.16"] = dict(kind="loop", where=2072, expr=(
        s**5 + (-b1_ * Kd1 + b2_ * Kd2) * s**4 + (-a2_ - b1_ * Kp1 + b2_ * Kp2) * s**3
        + (-b1_ * Ki1 + a2_ * b1_ * Kd1 + b2_ * Ki2) * s**2 + (a2_ * b1_ * Kp1)
        + (a2_ * b1_ * Ki1)))
    out["5.170"] = dict(kind="loop", where=3531, expr=(
        s**5 + (-b1_ * Kd1 + b2_ * Kd2) * s**4 + (-a2_ - b1_ * Kp1 + b2_ * Kp2) * s**3
        + (-b1_ * Ki1 + a2_ * b1_ * Kd1 + b2_ * Ki2) * s**2 + (a2_ * b1_ * Kp1) * s
        + a2_ * b1_ * Ki1))
    # --- Appendix A -------------------------------------------------------------------------
    out["A.text xG"] = dict(kind="kinematics", name="xG", where=4269, expr=x + l * cos)
    out["A.1"] = dict(kind="relation_forces", where=4273, expr=(
        S.gam * l * sin - S.lam * l * cos - zeta * thd - J * thdd))
    xG_printed = _to_symbols(m * sympy.diff(S.xt + l * sympy.sin(S.tht), t, 2))
    out["A.2"] = dict(kind="force", name="lam", where=4275, expr=xG_printed,
                      text="lambda = m d^2/dt^2 (x + l sin theta)")
    out["A.2 expanded"] = dict(kind="force", name="lam", where=4276, expr=(
        m * xdd + m * l * thdd * cos - m * l * thd**2 * sin))
    out["A.3"] = dict(kind="force", name="gam", where=4281, expr=(
        -m * l * thdd * sin - m * l * thd**2 * cos + m * g))
    out["A.4"] = dict(kind="relation_forces", where=4285, expr=Mc * xdd - (F - S.lam - b * xd))
    out["A.5"] = dict(kind="relation", model="nonlinear", where=4289, expr=(
        (Mc + m) * xdd + b * xd + m * l * thdd * cos - m * l * thd**2 * sin - F))
    out["A.6"] = dict(kind="relation", model="nonlinear", where=4293, expr=(
        (J + m * l**2) * thdd - m * g * l * sin + m * l * xdd * cos + zeta * thd))
    out["A.7"] = dict(kind="relation", model="nonlinear", where=4297, expr=xdd - (
        (F - b * xd - m * l * thdd * cos + m * l * thd**2 * sin) / (Mc + m)))
    out["A.8"] = dict(kind="relation", model="nonlinear", where=4299, expr=(
        (J + m * l**2) * thdd - m * g * l * sin
        + m * l * ((F - b * xd - m * l * thdd * cos + m * l * thd**2 * sin) / (Mc + m)) * cos
        + zeta * thd))
    out["A.9"] = dict(kind="relation", model="nonlinear", where=4301, expr=(
        (J * (Mc + m) + m * l**2 * Mc + m**2 * l**2 - m**2 * l**2 * cos**2) * thdd
        + (zeta * thd - m * g * l * sin) * (Mc + m)
        + m * l * (F - b * xd) * cos + m**2 * l**2 * thd**2 * cos * sin))
    out["A.10"] = dict(kind="accel", target=thdd, model="nonlinear", where=4305, expr=m * l * (
        (F - b * xd) * cos + m * l * thd**2 * cos * sin
        - (zeta * thd / (m * l) - g * sin) * (Mc + m)
    ) / (J * (Mc + m) + m * l**2 * Mc + m**2 * l**2 * sin**2))
    out["A.11"] = dict(kind="accel", target=xdd, model="nonlinear", where=4307, expr=(
        (J + m * l**2) * (F - b * xd + m * l * thd**2 * sin)
        + (m * l * cos) * (zeta * thd - m * g * l * sin)
    ) / (J * (Mc + m) + Mc * m * l**2 + m**2 * l**2 * sin**2))
    # --- Section 5.5.2.3 --------------------------------------------------------------------
    out["5.147"] = dict(kind="relation", model="nonlinear", where=3134, expr=(
        (Mc + m) * xdd + b * xd + m * l * cos * thdd - m * l * thdd * sin - F))
    out["5.148"] = dict(kind="relation", model="nonlinear", where=3138, expr=(
        (J + m * l**2) * thdd + m * g * l * sin + m * l * cos * xdd))
    out["5.149"] = dict(kind="relation", model="linear", where=3144, expr=(
        (Mc + m) * xdd + m * l * thdd - F), text="u_n read as the force F")
    out["5.150"] = dict(kind="relation", model="linear", where=3146, expr=(
        (J + m * l**2) * thdd - m * g * l * th + m * l * xdd))
    return out


# -------------------------------------------------------------------------- comparison
def _flip(expr):
    """Rewrite an expression in the thesis's angle as one in Appendix A's (theta -> -theta)."""
    S = symbols()
    return sympy.sympify(expr).xreplace({S.th: -S.th, S.thd: -S.thd, S.thdd: -S.thdd})


@functools.cache
def _linear_accelerations() -> dict:
    """Linearised accelerations (b = d = 0, input F, Appendix A angle)."""
    S = symbols()
    A, B, _ = state_space("exact", APPENDIX_A, False, "F")
    X = sympy.Matrix(S.STATES)
    f = A * X + B * S.F
    return {S.xdd: sympy.factor(f[1]), S.thdd: sympy.factor(f[3])}


def _on_motion(expr, model):
    acc = equations_of_motion() if model == "nonlinear" else _linear_accelerations()
    return sympy.sympify(expr).xreplace(acc)


def _verdict(eq, printed_str, derived_str, tests, note="", tex=None):
    """``tests``: [(convention, difference expr)]; correct when one difference is zero.
    ``tex``: the LaTeX of the printed and derived sides (``{"printed", "derived"}``, either
    ``None`` for a text such as "residual on the derived motion"): the result's
    ``printed_latex``, ``derived_latex`` and ``difference_latex``."""
    tex = {"printed": None, "derived": None, **(tex or {})}
    for conv, diff in tests:
        if _is_zero(diff):
            return {"eq": eq, "printed": printed_str, "derived": derived_str, "correct": True,
                    "difference": "0", "note": note, "convention": conv,
                    "printed_latex": tex["printed"], "derived_latex": tex["derived"],
                    "difference_latex": "0"}
    conv, diff = tests[0]
    return {"eq": eq, "printed": printed_str, "derived": derived_str, "correct": False,
            "difference": _pretty(diff), "note": note, "convention": conv,
            "printed_latex": tex["printed"], "derived_latex": tex["derived"],
            "difference_latex": _tex(diff)}


def _both(expr_fn):
    """[(convention, difference)] for the Appendix A angle and the thesis's angle."""
    return [("appendix", expr_fn(False)), ("thesis", expr_fn(True))]


def _compare_one(eq, item) -> dict:
    S = symbols()
    kind = item["kind"]
    note = item.get("reading", "") or item.get("text", "")
    eom = equations_of_motion()
    if kind == "accel":
        tgt = item["target"]
        if item["model"] == "nonlinear":
            derived = eom[tgt]
            note = (note + "; " if note else "") + "nonlinear model (Lagrange)"
        else:
            derived = _linear_accelerations()[tgt]
            note = (note + "; " if note else "") + "linearised, b = d = 0"
        sgn = -1 if tgt == S.thdd else 1
        p = item["expr"]
        res = _verdict(eq, str(p), _pretty(derived), _both(
            lambda flip: (sgn * _flip(p) if flip else p) - derived), note,
            {"printed": sympy.latex(p), "derived": _tex(derived)})
        if not res["correct"]:
            res["note"] += "; " + _diagnose_accel(eq, p, derived)
        return res
    if kind == "relation":
        p = item["expr"]
        model = item["model"]
        base = "must hold on the derived " + (
            "equations of motion" if model == "nonlinear" else "linearised motion (b = d = 0)")
        note = (note + "; " if note else "") + base
        tests = _both(lambda flip: _on_motion(_flip(p) if flip else p, model))
        res = _verdict(eq, str(p) + " = 0", "residual on the derived motion", tests, note,
                       {"printed": sympy.latex(p) + " = 0"})
        if not res["correct"]:
            res["note"] += "; " + _diagnose_relation(eq, p)
        return res
    if kind == "tf":
        tf = transfer_functions(item["set"], APPENDIX_A, False, "F")
        derived = tf.x if item["which"] == "x" else tf.theta
        p = item["expr"]
        sgn = 1 if item["which"] == "x" else -1
        note = (note + "; " if note else "") + f"{item['set']} set, b = d = 0, input F"
        return _verdict(eq, str(p), _pretty(derived), _both(
            lambda flip: sympy.cancel((sgn * p if flip else p) - derived)), note,
            {"printed": sympy.latex(p), "derived": _tex(derived)})
    if kind == "coefficient":
        c = coefficients(item["set"], "F")
        derived = c[item["name"]]
        p = item["expr"]
        note = (note + "; " if note else "") + (
            f"{item['set']} set, input F (with F = ka u the coefficient is multiplied by ka)"
            if item["name"] != "a2" else f"{item['set']} set")
        return _verdict(eq, str(p), _pretty(derived), [("thesis", p - derived)], note,
                        {"printed": sympy.latex(p), "derived": _tex(derived)})
    if kind == "matrix":
        return _compare_matrix(eq, item)
    if kind == "force":
        derived = getattr(reaction_forces(), item["name"])
        p = item["expr"]
        note = (note + "; " if note else "") + "Newton's law for the centre of mass"
        return _verdict(eq, str(p), _pretty(derived), [("appendix", p - derived)], note,
                        {"printed": sympy.latex(p), "derived": _tex(derived)})
    if kind == "relation_forces":
        F_ = reaction_forces()
        p = item["expr"]
        sub = sympy.sympify(p).xreplace({S.lam: F_.lam, S.gam: F_.gam})
        note = "with lambda, gamma from Newton's law; must hold on the derived equations of motion"
        return _verdict(eq, str(p) + " = 0", "residual on the derived motion",
                        [("appendix", _on_motion(sub, "nonlinear"))], note,
                        {"printed": sympy.latex(p) + " = 0"})
    if kind == "kinematics":
        derived = sympy.expand(_to_symbols(kinematics().xG))
        p = item["expr"]
        res = _verdict(eq, str(p), str(derived), [("appendix", p - derived)],
                       "centre of mass of the pendulum",
                       {"printed": sympy.latex(p), "derived": sympy.latex(derived)})
        if not res["correct"]:
            upright = sympy.simplify(p.subs(S.th, 0) - S.x)
            res["note"] += (f"; at the upright equilibrium theta = 0 the printed form gives "
                            f"x_G - x = {upright} (must be 0); (A.2) itself uses x + l sin(theta)")
        return res
    if kind == "identity":
        p = item["expr"]
        return _verdict(eq, item["text"], "0", [("appendix", sympy.expand(p))], "")
    if kind == "loop":
        derived = loop_characteristic(False).as_expr()
        p = item["expr"]
        res = _verdict(eq, str(p) + " = 0", str(derived) + " = 0",
                       [("thesis", sympy.expand(p - derived))],
                       "numerator of 1 - P1 C1 + P2 C2 with P1 = b1/s^2, P2 = b2/(s^2 - a2)",
                       {"printed": sympy.latex(p) + " = 0",
                        "derived": sympy.latex(derived) + " = 0"})
        if not res["correct"]:
            s_ = S.s
            fixes = [str(term) for term in sympy.Add.make_args(sympy.expand(p))
                     if not term.has(s_)
                     and sympy.expand(p - term + s_ * term - derived) == 0]
            res["note"] += ("; the term " + fixes[0] + " lacks its factor s (typo)"
                            if fixes else "; no computed repair")
        return res
    raise AssertionError(f"unknown kind {kind}")  # pragma: no cover


def _diagnose_accel(eq, p, derived) -> str:
    """A computed diagnosis for the note: the smallest set of sign changes of the printed
    numerator's groups of terms (those with F, b, d, g, thetadot^2) and of the sin^2 term of
    the denominator that makes the printed acceleration equal the derived one."""
    import itertools

    S = symbols()
    num, den = sympy.fraction(sympy.together(p))
    num, den = sympy.expand(num), sympy.expand(den)
    keys = (("F", S.F), ("b", S.b), ("d", S.d), ("g", S.g), ("thetadot^2", S.thd**2))
    groups = {}
    for term in sympy.Add.make_args(num):
        for name, sym in keys:
            if term.has(sym):
                groups[name] = groups.get(name, 0) + term
                break
    den_sin = sum(t_ for t_ in sympy.Add.make_args(den) if t_.has(sympy.sin))
    options = [(f"the {k} term{'s' if k == 'F' else ''} of the numerator", v)
               for k, v in groups.items()]
    for size in range(1, 4):
        for flip_den in (False, True):
            for combo in itertools.combinations(options, size - int(flip_den)):
                if not combo and not flip_den:
                    continue
                n_try = num - 2 * sum(v for _, v in combo)
                d_try = den - 2 * den_sin if flip_den else den
                if _is_zero(n_try / d_try - derived):
                    what = [k for k, _ in combo]
                    if flip_den:
                        what.append("the m^2 l^2 sin^2 term of the denominator")
                    return "fixed by changing the sign of " + " and ".join(what)
    return "no sign change of up to three groups of terms repairs it"


def _diagnose_relation(eq, p) -> str:
    """Computed diagnoses for relations that do not hold (notes only)."""
    S = symbols()
    if eq == "5.147":
        fixed = sympy.sympify(p).subs(S.thdd * sympy.sin(S.th), S.thd**2 * sympy.sin(S.th))
        if _is_zero(_on_motion(fixed, "nonlinear")):
            return "holds with thetaddot sin(theta) replaced by thetadot^2 sin(theta) (typo)"
    if eq == "5.148":
        # the angle measured from the hanging position, phi = pi - theta (CTMS-style form)
        phi = sympy.sympify(p).xreplace({S.th: sympy.pi - S.th, S.thd: -S.thd,
                                         S.thdd: -S.thdd})
        if _is_zero(_on_motion(sympy.expand_trig(phi), "nonlinear").subs(S.d, 0)):
            return ("holds (without the pivot damping d) only for the angle measured from the "
                    "hanging position, phi = pi - theta; not in the upright-angle convention of "
                    "(5.149)-(5.150)")
    return "no computed repair"


def _compare_matrix(eq, item) -> dict:
    S = symbols()
    Ap, Bp = item["A"], item["B"]
    A, B, _ = state_space("exact", APPENDIX_A, False, "F")
    tests = []
    for conv, sgn in (("appendix", 1), ("thesis", -1)):
        At, Bt = _transform(A, B, sgn)
        tests.append((conv, list(Ap - At) + list(Bp - Bt)))

    def zero(M):
        return all(_is_zero(e) for e in M)

    printed = f"A = {Ap.tolist()}, B = {Bp.T.tolist()[0]}"
    derived = f"A = {A.applyfunc(sympy.factor).tolist()}, B = {B.T.tolist()[0]}"
    tex = {"printed_latex": f"A = {sympy.latex(Ap)},\\; B = {sympy.latex(Bp)}",
           "derived_latex": f"A = {sympy.latex(A.applyfunc(sympy.factor))},\\; "
                            f"B = {sympy.latex(B)}"}
    note = "exact linearisation, b = d = 0, input F (the printed B has no ka)"
    for conv, diff in tests:
        if zero(diff):
            return {"eq": eq, "printed": printed, "derived": derived, "correct": True,
                    "difference": "0", "note": note, "convention": conv, **tex,
                    "difference_latex": "0"}
    # computed diagnosis: J = 0 and rows 2 <-> 4 swapped
    perm = sympy.Matrix([[1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0], [0, 1, 0, 0]])
    A0, B0 = A.subs(S.J, 0), B.subs(S.J, 0)
    diag = []
    for conv, sgn in (("appendix", 1), ("thesis", -1)):
        At, Bt = _transform(A0, B0, sgn)
        if zero(list(Ap - At) + list(Bp - Bt)):
            diag.append(f"equals the J = 0 model ({conv} angle)")
        Asw, Bsw = perm * At, perm * Bt
        if zero(list(Ap - Asw) + list(Bp - Bsw)):
            diag.append(f"equals the J = 0 model ({conv} angle) with the xddot and thetaddot "
                        "rows swapped")
    note += "; " + ("; ".join(diag) if diag else "no computed repair")
    diffA = (Ap - A).applyfunc(sympy.factor)
    diffB = (Bp - B).applyfunc(sympy.factor)
    return {"eq": eq, "printed": printed, "derived": derived, "correct": False,
            "difference": f"A: {diffA.tolist()}, B: {diffB.T.tolist()[0]}", "note": note,
            "convention": "appendix", **tex,
            "difference_latex": f"A: {sympy.latex(diffA)},\\; B: {sympy.latex(diffB)}"}


@functools.cache
def _compare_all() -> tuple:
    return tuple(_compare_one(eq, item) for eq, item in printed_equations().items())


@not_derivation(
    "a comparison tool: derived against printed, decided by an exact zero test; the "
    "derivations it compares carry their checks"
)
def compare_printed() -> list[dict]:
    """For every printed equation of :func:`printed_equations`: ``{"eq", "printed",
    "derived", "correct", "difference", "note", "convention"}`` (and the LaTeX of the formulas,
    ``printed_latex``, ``derived_latex``, ``difference_latex``: ``None`` where the side is a
    text), decided symbolically (exact
    zero test of printed - derived, modulo sin^2 + cos^2 = 1; a relation must hold on the
    derived equations of motion).  ``convention`` is the angle sign under which it holds
    ("appendix" or "thesis"); for an incorrect one, the first tried.  ``note`` carries the
    model/assumptions and, for an incorrect one, a computed repair when one is found."""
    return [dict(r) for r in _compare_all()]
