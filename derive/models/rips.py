"""Rotary inverted pendulum system (RIPS, Furuta pendulum): mechanics by Euler-Lagrange, the motor
torque, linearisation about the upright position, the state-space model (3.146), the transfer
functions (3.145) and the symbolic check of the printed model (thesis Section 3.6.3, Appendix B).

SymPy only.  Every public function is cached; numbers come from code generation in
:mod:`numeric.rips` (``derive.codegen.generate``).  Written in the style of
:mod:`derive.models.cips`.

Model (Fig. B.1).  Arm angle ``theta`` about the vertical motor axis; pendulum angle ``alpha`` in
the plane perpendicular to the arm.  Arm tip ``P = L_r (cos theta, sin theta, 0)``, its direction
of motion ``e_t = (-sin theta, cos theta, 0)``; the pendulum (length ``L_p``, centre of mass at
``L_p/2``) has its centre of mass at

    G = P + (L_p/2) (sigma sin(alpha) e_t + zeta cos(alpha) e_z),

``zeta = +1`` when ``alpha = 0`` is upright (``zero="upright"``), ``-1`` when it is the hanging
position (``zero="hanging"``); ``sigma = +-1`` fixes the positive sense of ``alpha``.  With
``sigma = -1`` (``alpha > 0`` leans against the arm tip's motion for ``theta' > 0``) the signs
of the printed (3.146) follow (``B3, B4 > 0``, ``A32, A42 > 0``): that is our model
(``MODEL = ("upright", -1)``).  Energies (Quanser's model [79], the form of (B.1)-(B.2))::

    T = J_r theta'^2/2 + M_p |G'|^2/2 + J_p alpha'^2/2  (+ J_p sin^2(alpha) theta'^2/2 if
        tilt_inertia: the rod's own inertia about the vertical when tilted, neglected in (B.1)),
    V = M_p g (L_p/2) zeta cos(alpha),   Rayleigh  R = D_r theta'^2/2 + D_p alpha'^2/2,
    generalised forces (tau, 0),   tau = k_t (V_m - k_m theta')/R_m   (B.3).

``J_r`` is the arm's inertia about the motor axis and ``J_p`` the pendulum's about its centre of
mass (Table B.1: ``J_r = M_r L_r^2/12``, ``J_p = M_p L_p^2/12``).

The *as-printed reading* of (3.145)-(3.146) (ERRATA) is the same model with the back-EMF term
scaled by ``k_m/R_m`` once too often: ``tau = k_t (V_m - (k_m/R_m) k_m theta')/R_m``
(``emf_scale = k_m/R_m``).  :func:`compare_printed` decides every printed entry against the
derivation (``reading="corrected"``) and this reading (``reading="printed"``).

API (all cached)
----------------
- ``symbols()``: ``Rm kt km Mr Lr Mp Lp Jr Jp Dr Dp g Vm tau t s``, states ``th al thd ald``,
  accelerations ``thdd aldd``, time functions ``tht alt``; ``STATES = (th, al, thd, ald)``;
  ``PARAMS`` (the argument order of the generated code).
- ``kinematics(zero, sign)``, ``energies(zero, sign, tilt_inertia)`` (T, V, R, E),
  ``lagrange_equations(...)`` (residuals = 0, input tau), ``equations_of_motion(...)``
  ``{thdd, aldd}``, ``mass_matrix(...)``, ``motor_torque(emf_scale)`` (B.3).
- ``state_equations(input="V"|"tau", ...)``: ``d/dt (th, al, thd, ald) = f`` (nonlinear).
- ``linearise(...)`` -> (A, B) at ``alpha = 0`` (the upright position for ``zero="upright"``).
- ``state_space(reading="corrected"|"printed", damping=False)`` -> (A, B, C, D) (3.146).
- ``transfer_functions(reading, damping)`` -> namespace(den, theta_num, alpha_num, theta, alpha).
- ``tf_coefficients(reading)`` -> {b1, b2, a1, a2, a3, d1, d2, d3} of (3.145).
- ``table_b_1()`` -> {name: Rational} (Table B.1, g = 9.81, Dr = Dp = 0), ``TABLE_B_1_ROWS``.
- ``printed_numbers()``, ``printed_equations()``, ``compare_printed()``,
  ``diagnose_number(text, corrected, reading)``.
- SIMO QRAWCP on the RIPS: ``simo_characteristic()`` (3.33) with the common denominator of
  (3.145) (the subsystems are not the block-diagonal (3.32), so (3.40) does not apply),
  ``simo_matching()`` -> the 5 x 6 system ``M g = rhs`` against (3.39).
"""

from __future__ import annotations

import functools
import itertools
from types import SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError

__all__ = [
    "MODEL",
    "READINGS",
    "TABLE_B_1_ROWS",
    "symbols",
    "kinematics",
    "velocity_components",
    "energies",
    "lagrange_equations",
    "mass_matrix",
    "equations_of_motion",
    "motor_torque",
    "state_equations",
    "linearise",
    "state_space",
    "transfer_functions",
    "tf_coefficients",
    "table_b_1",
    "printed_numbers",
    "printed_equations",
    "diagnose_number",
    "compare_printed",
    "simo_symbols",
    "simo_characteristic",
    "simo_matching",
]

MODEL = ("upright", -1)
ZEROS = ("upright", "hanging")
READINGS = ("corrected", "printed")


# ------------------------------------------------------------------------------- checks
def _check(zero, sign):
    if zero not in ZEROS:
        raise InputError(f"zero must be 'upright' or 'hanging', got {zero!r}")
    if isinstance(sign, bool) or sign not in (1, -1):
        raise InputError(f"sign must be +1 or -1, got {sign!r}")
    return zero, int(sign)


def _check_reading(reading):
    if reading not in READINGS:
        raise InputError(f"reading must be 'corrected' or 'printed', got {reading!r}")
    return reading


# ------------------------------------------------------------------------------ symbols
@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def symbols() -> SimpleNamespace:
    """All symbols of the RIPS model (see the module docstring)."""
    pos = {"positive": True}
    Rm, kt, km = sympy.symbols("R_m k_t k_m", **pos)
    Mr, Lr, Mp, Lp, Jr, Jp, g = sympy.symbols("M_r L_r M_p L_p J_r J_p g", **pos)
    Dr, Dp = sympy.symbols("D_r D_p", nonnegative=True)
    Vm, tau = sympy.symbols("V_m tau", real=True)
    t = sympy.Symbol("t", real=True)
    s = sympy.Symbol("s")
    th, al, thd, ald = sympy.symbols("theta alpha thetadot alphadot", real=True)
    thdd, aldd = sympy.symbols("thetaddot alphaddot", real=True)
    tht = sympy.Function("theta", real=True)(t)
    alt = sympy.Function("alpha", real=True)(t)
    return SimpleNamespace(
        Rm=Rm, kt=kt, km=km, Mr=Mr, Lr=Lr, Mp=Mp, Lp=Lp, Jr=Jr, Jp=Jp, Dr=Dr, Dp=Dp, g=g,
        Vm=Vm, tau=tau, t=t, s=s, th=th, al=al, thd=thd, ald=ald, thdd=thdd, aldd=aldd,
        tht=tht, alt=alt, STATES=(th, al, thd, ald),
        PARAMS=(Rm, kt, km, Mr, Lr, Mp, Lp, Jr, Jp, Dr, Dp, g),
    )


def _to_symbols(expr):
    S = symbols()
    t = S.t
    rep = {
        sympy.Derivative(S.tht, (t, 2)): S.thdd,
        sympy.Derivative(S.alt, (t, 2)): S.aldd,
        sympy.Derivative(S.tht, t): S.thd,
        sympy.Derivative(S.alt, t): S.ald,
        S.tht: S.th,
        S.alt: S.al,
    }
    return sympy.sympify(expr, strict=True).xreplace(rep)


# ---------------------------------------------------------------------------- mechanics
@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.1",),
)
@functools.cache
def kinematics(zero: str = "upright", sign: int = -1) -> sympy.Matrix:
    """Centre of mass ``G`` of the pendulum (functions of t), see the module docstring.

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1`` (module docstring).
    """
    zero, sign = _check(zero, sign)
    S = symbols()
    th, al = S.tht, S.alt
    zeta = 1 if zero == "upright" else -1
    P = sympy.Matrix([S.Lr * sympy.cos(th), S.Lr * sympy.sin(th), 0])
    et = sympy.Matrix([-sympy.sin(th), sympy.cos(th), 0])
    ez = sympy.Matrix([0, 0, 1])
    return P + S.Lp / 2 * (sign * sympy.sin(al) * et + zeta * sympy.cos(al) * ez)


def _trig_reduce(expr, angle):
    """Expand and remove ``sin(angle)^2`` (-> ``1 - cos(angle)^2``): a cheap canonical form."""
    e = sympy.expand(expr)
    return sympy.expand(e.subs(sympy.sin(angle) ** 2, 1 - sympy.cos(angle) ** 2))


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.1",),
)
@functools.cache
def velocity_components(zero: str = "upright", sign: int = -1):
    """``G'`` projected on the rotating basis ``(e_r, e_t, e_z)`` of the arm (from the
    Cartesian derivative of :func:`kinematics`; ``theta`` drops out).

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    """
    S = symbols()
    G = kinematics(zero, sign)
    vG = G.diff(S.t)
    th = S.tht
    er = sympy.Matrix([sympy.cos(th), sympy.sin(th), 0])
    et = sympy.Matrix([-sympy.sin(th), sympy.cos(th), 0])
    ez = sympy.Matrix([0, 0, 1])
    return tuple(_trig_reduce((vG.T * e)[0, 0], th) for e in (er, et, ez))


@verified_by(
    "tests/test_rips_model.py::test_power_balance",
    "tests/test_rips_model.py::test_energy_conserved_without_damping_and_input",
    equations=("B.1",),
)
@functools.cache
def energies(zero: str = "upright", sign: int = -1, tilt_inertia: bool = False):
    """``T``, ``V``, Rayleigh ``R`` (in time functions) and ``E = T + V`` (state symbols).

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).
    """
    zero, sign = _check(zero, sign)
    S = symbols()
    G = kinematics(zero, sign)
    thd, ald = S.tht.diff(S.t), S.alt.diff(S.t)
    v2 = sum(c**2 for c in velocity_components(zero, sign))
    T = S.Jr * thd**2 / 2 + S.Mp * v2 / 2 + S.Jp * ald**2 / 2
    if tilt_inertia:
        T += S.Jp * sympy.sin(S.alt)**2 * thd**2 / 2
    T = _trig_reduce(T, S.alt)
    V = S.Mp * S.g * G[2]
    R = S.Dr * thd**2 / 2 + S.Dp * ald**2 / 2
    return SimpleNamespace(T=T, V=V, R=R, E=_to_symbols(T + V))


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.2",),
)
@functools.cache
def lagrange_equations(zero: str = "upright", sign: int = -1, tilt_inertia: bool = False):
    """The two Euler-Lagrange residuals (= 0) in state symbols, input torque ``tau``:
    ``d/dt dL/dq' - dL/dq + dR/dq' - Q_q`` for ``q = theta, alpha`` (``L = T - V``).

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).
    """
    S = symbols()
    E = energies(zero, sign, tilt_inertia)
    L = E.T - E.V
    out = []
    for q, Q in ((S.tht, S.tau), (S.alt, 0)):
        qd = q.diff(S.t)
        r = L.diff(qd).diff(S.t) - L.diff(q) + E.R.diff(qd) - Q
        out.append(sympy.expand(_to_symbols(r)))
    return tuple(out)


@functools.cache
def _split(zero, sign, tilt_inertia):
    """Residuals as ``M(q) q'' - h(q, q', tau)``: (M, h)."""
    S = symbols()
    res = lagrange_equations(zero, sign, tilt_inertia)
    acc = (S.thdd, S.aldd)
    M = sympy.Matrix(2, 2, lambda i, j: sympy.expand(res[i].coeff(acc[j])))
    h = sympy.Matrix([sympy.expand(-(res[i] - M[i, 0] * acc[0] - M[i, 1] * acc[1]))
                      for i in range(2)])
    return M, h


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.8",),
)
@functools.cache
def mass_matrix(zero: str = "upright", sign: int = -1, tilt_inertia: bool = False):
    """The (symmetric) mass matrix of the residuals: coefficients of (thetaddot, alphaddot).

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).
    """
    return _split(zero, sign, tilt_inertia)[0]


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.2",),
)
@functools.cache
def equations_of_motion(zero: str = "upright", sign: int = -1, tilt_inertia: bool = False):
    """``{thetaddot: ..., alphaddot: ...}`` from the Lagrange equations (input tau):
    ``q'' = adj(M) h / det(M)`` (Cramer's rule, not simplified: code generation shares the
    common subexpressions).

    Parameters
    ----------
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).
    """
    S = symbols()
    M, h = _split(zero, sign, tilt_inertia)
    det = sympy.expand(M.det())
    acc = M.adjugate() * h
    return {S.thdd: acc[0] / det, S.aldd: acc[1] / det}


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.3", "3.146"),
)
def motor_torque(emf_scale=1):
    """(B.3) as it must read: ``tau = k_t (V_m - emf_scale k_m theta')/R_m`` (``emf_scale`` = 1;
    the as-printed reading of (3.146) has ``k_m/R_m``).  The thesis prints ``k_m`` for ``k_t``
    (numerically the same in Table B.1).

    Parameters
    ----------
    emf_scale : number, optional
        The factor of the back-EMF term (1 for (B.3) as it must read).

    Examples
    --------
    >>> motor_torque()
    k_t*(V_m - k_m*thetadot)/R_m
    """
    S = symbols()
    return S.kt * (S.Vm - emf_scale * S.km * S.thd) / S.Rm


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_mechanics_numerically",
    equations=("B.3",),
)
@functools.cache
def state_equations(input: str = "V", damping: bool = True, zero: str = "upright",
                    sign: int = -1, tilt_inertia: bool = False, emf_scale=1) -> sympy.Matrix:
    """Nonlinear ``d/dt (theta, alpha, theta', alpha') = f`` with input ``V_m`` (via (B.3)) or
    the torque ``tau``; without ``damping`` ``D_r = D_p = 0``.

    Parameters
    ----------
    input : str, optional
        ``"V"`` (the motor voltage, through (B.3)) or ``"tau"`` (the torque).
    damping : bool, optional
        Keep the viscous dampings ``D_r``, ``D_p``.
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    tilt_inertia : bool, optional
        Include the rod's own inertia about the vertical when tilted (neglected in (B.1)).
    emf_scale : number, optional
        The factor of the back-EMF term (:func:`motor_torque`).
    """
    if input not in ("V", "tau"):
        raise InputError(f"input must be 'V' (voltage) or 'tau' (torque), got {input!r}")
    S = symbols()
    eom = equations_of_motion(zero, sign, tilt_inertia)
    sub = {S.tau: motor_torque(emf_scale)} if input == "V" else {}
    if not damping:
        sub.update({S.Dr: 0, S.Dp: 0})
    f = sympy.Matrix([S.thd, S.ald, eom[S.thdd].subs(sub), eom[S.aldd].subs(sub)])
    return f


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_linearise_is_the_finite_difference_jacobian",
    equations=("3.146",),
)
@functools.cache
def linearise(input: str = "V", damping: bool = True, zero: str = "upright", sign: int = -1,
              emf_scale=1):
    """(A, B): the Jacobian of :func:`state_equations` at ``alpha = 0`` and rest (the upright
    position for ``zero="upright"``; the tilt inertia drops out there).  With
    ``M(q) q'' = h(q, q', u)`` and ``h = 0`` at the equilibrium, the Jacobian of
    ``M^-1 h`` there is ``M0^-1 dh`` (the derivative of ``M^-1`` multiplies ``h = 0``).

    Parameters
    ----------
    input : str, optional
        ``"V"`` or ``"tau"`` (:func:`state_equations`).
    damping : bool, optional
        Keep the viscous dampings ``D_r``, ``D_p``.
    zero : str, optional
        Where ``alpha = 0`` is: ``"upright"`` or ``"hanging"``.
    sign : int, optional
        The positive sense of ``alpha``, ``sigma = +-1``.
    emf_scale : number, optional
        The factor of the back-EMF term (:func:`motor_torque`).
    """
    if input not in ("V", "tau"):
        raise InputError(f"input must be 'V' (voltage) or 'tau' (torque), got {input!r}")
    S = symbols()
    M, h = _split(zero, sign, False)
    sub = {S.tau: motor_torque(emf_scale)} if input == "V" else {}
    if not damping:
        sub.update({S.Dr: 0, S.Dp: 0})
    h = h.subs(sub)
    u = S.Vm if input == "V" else S.tau
    at = {S.th: 0, S.al: 0, S.thd: 0, S.ald: 0, u: 0}
    if any(sympy.simplify(e.subs(at)) != 0 for e in h):
        raise AssertionError("alpha = 0 at rest is not an equilibrium")
    M0inv = M.subs(at).inv()
    X = sympy.Matrix(S.STATES)
    Aq = (M0inv * h.jacobian(X).subs(at)).applyfunc(sympy.factor)
    Bq = (M0inv * h.diff(u).subs(at)).applyfunc(sympy.factor)
    A = sympy.zeros(4, 4)
    A[0, 2] = A[1, 3] = 1
    A[2:, :] = Aq
    B = sympy.zeros(4, 1)
    B[2:, 0] = Bq
    return A, B


@verified_by(
    "tests/test_rips_model.py::test_linearisation_is_the_jacobian_of_the_nonlinear_rhs",
    "tests/test_rips_model.py::test_generated_code_equals_sympy_evaluation",
    equations=("3.146",),
)
@functools.cache
def state_space(reading: str = "corrected", damping: bool = False):
    """(3.146): ``(A, B, C, D)`` with states (theta, alpha, theta', alpha'), input V_m, outputs
    (theta, alpha); ``reading="printed"`` is the as-printed reading (back-EMF x k_m/R_m).

    Parameters
    ----------
    reading : str, optional
        ``"corrected"`` or ``"printed"`` (module docstring).
    damping : bool, optional
        Keep the viscous dampings ``D_r``, ``D_p``.
    """
    _check_reading(reading)
    S = symbols()
    scale = 1 if reading == "corrected" else S.km / S.Rm
    A, B = linearise("V", damping, *MODEL, emf_scale=scale)
    C = sympy.Matrix([[1, 0, 0, 0], [0, 1, 0, 0]])
    D = sympy.zeros(2, 1)
    return A, B, C, D


@verified_by(
    "tests/test_rips_model.py::test_transfer_functions_match_the_state_space",
    equations=("3.145",),
)
@functools.cache
def transfer_functions(reading: str = "corrected", damping: bool = False):
    """(3.145): ``theta/V`` and ``alpha/V`` over the common denominator ``det(sI - A)``
    (monic, degree 4, the form of (3.145)); ``theta``, ``alpha``: the cancelled functions.

    Parameters
    ----------
    reading : str, optional
        ``"corrected"`` or ``"printed"``.
    damping : bool, optional
        Keep the viscous dampings ``D_r``, ``D_p``.
    """
    S = symbols()
    A, B, C, _ = state_space(reading, damping)
    s = S.s
    # det and adjugate on placeholder symbols for the entries (fast), then substitute
    ph = {}

    def holder(e, name):
        if e.is_number:
            return e
        sym = sympy.Symbol(name)
        ph[sym] = e
        return sym

    Ap = sympy.Matrix(4, 4, lambda i, j: holder(A[i, j], f"A{i}{j}"))
    Bp = sympy.Matrix(4, 1, lambda i, j: holder(B[i, 0], f"B{i}"))
    M = s * sympy.eye(4) - Ap
    den = sympy.Poly(sympy.expand(M.det()), s)
    adj = M.adjugate()
    nums = [sympy.Poly(sympy.expand((C[i, :] * adj * Bp)[0, 0]), s) for i in range(2)]

    def back(poly):
        cs = [sympy.factor(sympy.together(c.xreplace(ph))) for c in poly.all_coeffs()]
        return sympy.Poly(sum(c * s**k for k, c in enumerate(reversed(cs))), s)

    den, nums = back(den), [back(n) for n in nums]
    lc = den.LC()
    if lc != 1:
        raise AssertionError("det(sI - A) must be monic")
    return SimpleNamespace(
        den=den, theta_num=nums[0], alpha_num=nums[1],
        theta=sympy.cancel(nums[0].as_expr() / den.as_expr()),
        alpha=sympy.cancel(nums[1].as_expr() / den.as_expr()),
    )


def _coeff(poly, k):
    return sympy.factor(poly.coeff_monomial(symbols().s**k))


@verified_by(
    "tests/test_rips_model.py::test_transfer_functions_match_the_state_space",
    equations=("3.145",),
)
@functools.cache
def tf_coefficients(reading: str = "corrected", damping: bool = False) -> dict:
    """The coefficients of (3.145): ``P1 = (b1 s^2 + b_s s + b2)/(s^4 + d1 s^3 + d2 s^2 + d3 s
    + d4)``, ``P2 = (a1 s^2 + a2 s + a3)/(...)``; ``b_s`` and ``d4`` are not printed (0 here
    without damping and at rest, kept so a check can say so).

    Parameters
    ----------
    reading : str, optional
        ``"corrected"`` or ``"printed"``.
    damping : bool, optional
        Keep the viscous dampings ``D_r``, ``D_p``.
    """
    tf = transfer_functions(reading, damping)
    n1, n2, d = tf.theta_num, tf.alpha_num, tf.den
    if n1.degree() > 2 or n2.degree() > 2 or d.degree() != 4:
        raise AssertionError("unexpected degrees of the RIPS transfer functions")
    return {
        "b1": _coeff(n1, 2), "b_s": _coeff(n1, 1), "b2": _coeff(n1, 0),
        "a1": _coeff(n2, 2), "a2": _coeff(n2, 1), "a3": _coeff(n2, 0),
        "d1": _coeff(d, 3), "d2": _coeff(d, 2), "d3": _coeff(d, 1), "d4": _coeff(d, 0),
    }


# ---------------------------------------------------------------------------- Table B.1
#: Table B.1 as printed: (name, symbol, description, value text, units).  ``Jr``/``Jp`` are
#: printed as formulas.  The motor/disk rows are not used by the RIPS model.
TABLE_B_1_ROWS = (
    ("Rm", "R_m", "Terminal resistance", "8.4", "Ohm"),
    ("kt", "k_t", "Torque constant", "0.042", "N.m/A"),
    ("km", "k_m", "Motor back-emf constant", "0.042", "V/(rad/s)"),
    ("Jm", "J_m", "Rotor inertia", "4e-6", "kg.m^2"),
    ("Lm", "L_m", "Rotor inductance", "1.16", "mH"),
    ("mh", "m_h", "Load hub mass", "0.0106", "kg"),
    ("rh", "r_h", "Load hub radius", "0.0111", "m"),
    ("Jh", "J_h", "Load hub inertia", "0.6e-6", "kg.m^2"),
    ("md", "m_d", "Mass of disk load", "0.053", "kg"),
    ("rd", "r_d", "Radius of disk load", "0.024", "m"),
    ("Mr", "M_r", "Mass of rotary arm", "0.095", "kg"),
    ("Lr", "L_r", "Length of rotary arm", "0.085", "m"),
    ("Jr", "J_r", "Moment of inertia at pivot", "M_r L_r^2/12", "kg.m^2"),
    ("Mp", "M_p", "Mass of pendulum", "0.024", "kg"),
    ("Lp", "L_p", "Length of pendulum", "0.129", "m"),
    ("Jp", "J_p", "Moment of inertia at pivot", "M_p L_p^2/12", "kg.m^2"),
)

#: Values the thesis does not give: g (ERRATA: 9.81) and the viscous damping (ERRATA: none).
UNSTATED = {"g": "9.81", "Dr": "0", "Dp": "0"}


@not_derivation("Table B.1's parameters as exact numbers (data)")
def table_b_1() -> dict:
    """Model parameters ``Rm, kt, km, Mr, Lr, Mp, Lp, Jr, Jp, Dr, Dp, g`` as exact Rationals
    (Table B.1; ``J_r = M_r L_r^2/12``, ``J_p = M_p L_p^2/12``; ``g = 9.81``, ``D_r = D_p = 0``)."""
    v = {name: sympy.Rational(text) for name, _, _, text, _ in TABLE_B_1_ROWS
         if name in ("Rm", "kt", "km", "Mr", "Lr", "Mp", "Lp")}
    v["Jr"] = v["Mr"] * v["Lr"] ** 2 / 12
    v["Jp"] = v["Mp"] * v["Lp"] ** 2 / 12
    v.update({k: sympy.Rational(t) for k, t in UNSTATED.items()})
    return {name: v[name] for name in _param_names()}


def _param_names():
    return ("Rm", "kt", "km", "Mr", "Lr", "Mp", "Lp", "Jr", "Jp", "Dr", "Dp", "g")


def _subs_table():
    t = table_b_1()
    S = symbols()
    return {sym: t[name] for sym, name in zip(S.PARAMS, _param_names(), strict=True)}


# ----------------------------------------------------------------------- printed material
@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def printed_numbers() -> dict:
    """(3.145)-(3.146) as printed (strings, to keep the printed precision)."""
    return {
        "3.145": {"b1": "49.7275", "b2": "-5.6724", "a1": "49.1493", "a2": "-1.7203",
                  "a3": "-3.6669", "d1": "0.0104", "d2": "-261.6091", "d3": "1.1912"},
        "3.146": {"A32": "149.2751", "A33": "-0.204", "A34": "0", "A42": "261.6091",
                  "A43": "-0.0103", "A44": "0", "B3": "49.7275", "B4": "49.1493"},
    }


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
@functools.cache
def printed_equations() -> dict:
    """(B.1)-(B.8) typed from the thesis as printed (Appendix B, lines 4347-4375)."""
    S = symbols()
    mp, Lp, Lr, Jr, Jp, g, Dr, Dp = S.Mp, S.Lp, S.Lr, S.Jr, S.Jp, S.g, S.Dr, S.Dp
    al, thd, ald, thdd, aldd, tau = S.al, S.thd, S.ald, S.thdd, S.aldd, S.tau
    sa, ca = sympy.sin(al), sympy.cos(al)
    h = sympy.Rational(1, 2)
    q = sympy.Rational(1, 4)
    JT = Jp * mp * Lr**2 + Jr * Jp + q * Jr * mp * Lp**2
    return {
        "B.1": dict(kind="relation", model="nonlinear", expr=(
            (mp * Lr**2 + q * mp * Lp**2 - q * mp * Lp**2 * ca**2 + Jr) * thdd
            - (h * mp * Lp * Lr * ca) * aldd + (h * mp * Lp**2 * sa * ca) * thd * ald
            + (h * mp * Lp * Lr * sa) * ald**2 - (tau - Dr * thd))),
        "B.2": dict(kind="relation", model="nonlinear", expr=(
            h * mp * Lp * Lr * ca * thdd + (Jp + q * mp * Lp**2) * aldd
            - q * mp * Lp**2 * ca * sa * thd**2 + h * mp * Lp * g * sa + Dp * ald)),
        "B.3": dict(kind="torque", expr=S.km * (S.Vm - S.km * thd) / S.Rm),
        "B.4": dict(kind="relation", model="linear", expr=(
            (mp * Lr**2 + Jr) * thdd - h * mp * Lp * Lr * aldd - (tau - Dr * thd))),
        "B.5": dict(kind="relation", model="linear", expr=(
            h * mp * Lp * Lr * thdd + (Jp + q * mp * Lp**2) * aldd + h * mp * Lp * g * al
            + Dp * ald)),
        "B.6": dict(kind="accel", target=thdd, expr=(
            -(Jp + q * mp * Lp**2) * Dr * thd + h * mp * Lp * Lr * Dp * ald
            + q * mp**2 * Lp**2 * Lr * g * al + (Jp + q * mp * Lp**2) * tau) / JT),
        "B.7": dict(kind="accel", target=aldd, expr=(
            h * mp * Lp * Lr * Dr * thd - (Jr + mp * Lr**2) * Dp * ald
            - h * mp * Lp * g * (Jr + mp * Lr**2) * al - h * mp * Lp * Lr * tau) / JT),
        "B.8": dict(kind="determinant", expr=JT),
    }


# -------------------------------------------------------------------------- comparison
def _is_zero(expr) -> bool:
    """Exact zero test modulo ``sin^2 + cos^2 = 1``: the expression as a polynomial in
    ``cos(alpha)`` (coefficients rational functions of the rest) reduced by
    ``cos^2 + sin^2 - 1``."""
    S = symbols()
    sn, cs = sympy.symbols("sn cs")
    e = sympy.sympify(expr, strict=True).xreplace({sympy.sin(S.al): sn, sympy.cos(S.al): cs})
    if e.has(sympy.sin, sympy.cos):  # other trigonometric arguments: fall back
        return sympy.simplify(e) == 0
    num = sympy.expand(e)
    if num == 0:
        return True
    try:
        rem = sympy.Poly(num, cs).rem(sympy.Poly(cs**2 + sn**2 - 1, cs))
    except sympy.PolynomialError:
        num = sympy.expand(sympy.fraction(sympy.together(num))[0])
        rem = sympy.Poly(num, cs).rem(sympy.Poly(cs**2 + sn**2 - 1, cs))
    return rem.is_zero


@functools.cache
def _linear_acc(zero, sign):
    """Linearised accelerations at alpha = 0 with input tau and damping (convention given)."""
    S = symbols()
    A, B = linearise("tau", True, zero, sign)
    f = A * sympy.Matrix(S.STATES) + B * S.tau
    return {S.thdd: sympy.factor(f[2]), S.aldd: sympy.factor(f[3])}


def _on_motion(expr, zero, sign, model):
    """Numerator of a printed relation (linear in the accelerations) on the derived motion:
    ``c . adj(M) h + c0 det(M)`` for the nonlinear model (polynomial, no large fractions)."""
    S = symbols()
    e = sympy.expand(expr)
    if model != "nonlinear":
        return e.xreplace(_linear_acc(zero, sign))
    adj_h, det = _adj_det(zero, sign)
    c = sympy.Matrix([[e.coeff(S.thdd), e.coeff(S.aldd)]])
    c0 = e.subs({S.thdd: 0, S.aldd: 0})
    return sympy.expand((c * adj_h)[0, 0] + c0 * det)


@functools.cache
def _adj_det(zero, sign):
    M, h = _split(zero, sign, False)
    return (M.adjugate() * h).applyfunc(sympy.expand), sympy.expand(M.det())


def _conventions():
    return [(z, sg) for z in ZEROS for sg in (-1, 1)]


def _conv_name(z, sg):
    return f"{z}, alpha sign {'+' if sg > 0 else '-'}"


def _holds(eq, item) -> list[str]:
    """The conventions under which a printed equation holds."""
    S = symbols()
    kind = item["kind"]
    out = []
    for z, sg in _conventions():
        if kind == "relation":
            ok = _is_zero(_on_motion(item["expr"], z, sg, item["model"]))
        elif kind == "accel":
            ok = _is_zero(item["expr"] - _linear_acc(z, sg)[item["target"]])
        elif kind == "determinant":
            ok = _is_zero(item["expr"] - mass_matrix(z, sg).subs(S.al, 0).det())
        else:
            raise AssertionError(kind)
        if ok:
            out.append(_conv_name(z, sg))
    return out


def _compare_equation(eq, item) -> dict:
    S = symbols()
    printed = str(item["expr"])
    if item["kind"] == "torque":
        derived = motor_torque()
        equal = _is_zero(item["expr"] - derived)
        same_num = _is_zero((item["expr"] - derived).subs(_subs_table()).subs(
            {S.Vm: 1, S.thd: 1}))
        note = ("prints k_m where the torque constant k_t belongs; numerically the same "
                "(Table B.1: k_t = k_m = 0.042)" if not equal and same_num else "")
        return _row(eq, "", printed, str(derived), None, None, equal, note)
    holds = _holds(eq, item)
    ours = _conv_name(*MODEL)
    equal = ours in holds
    if item["kind"] == "determinant":
        derived = str(sympy.factor(mass_matrix(*MODEL).subs(S.al, 0).det()))
        note = "the determinant of the linearised mass matrix"
    elif item["kind"] == "accel":
        derived = str(_linear_acc(*MODEL)[item["target"]])
        note = "linearised about alpha = 0, input tau, damping D_r, D_p"
    else:
        derived = "residual on the derived " + (
            "equations of motion" if item["model"] == "nonlinear" else "linearised motion")
        note = "Euler-Lagrange, input tau, damping D_r, D_p"
    if equal:
        note += f"; holds in the convention of (3.146) ({ours})"
    else:
        note += (f"; does not hold in the convention of (3.146) ({ours}): "
                 f"{_relation_repair(eq, item)}")
    note += ("; holds for: " + "; ".join(holds) if holds else
             "; holds in none of the conventions (upright/hanging zero, either sign of alpha)")
    return _row(eq, "", printed, derived, None, None, equal, note)


def _relation_repair(eq, item) -> str:
    """Computed repair: the single term of the printed expression whose sign change makes it
    hold in the convention of (3.146)."""
    S = symbols()
    if item["kind"] == "accel":
        acc = None
        target = _linear_acc(*MODEL)[item["target"]]
        expr = sympy.expand(sympy.fraction(sympy.together(item["expr"]))[0])
        den = sympy.fraction(sympy.together(item["expr"]))[1]
    elif item["kind"] == "relation":
        acc = True
        expr = item["expr"]
    else:
        return "no computed repair"
    terms = sympy.Add.make_args(sympy.expand(expr))
    groups: dict = {}
    for tm in terms:
        key = sympy.Mul(*[f for f in sympy.Mul.make_args(tm) if f.has(
            S.thdd, S.aldd, S.thd, S.ald, S.tau, S.g)])
        groups[key] = groups.get(key, 0) + tm
    names = list(groups)
    for n in (1, 2, 3):
        for combo in itertools.combinations(names, n):
            trial = expr - 2 * sum(groups[c] for c in combo)
            ok = (_is_zero(_on_motion(trial, *MODEL, item["model"])) if acc is not None
                  else _is_zero(trial / den - target))
            if ok:
                return ("holds in the convention of (3.146) after changing the sign of the "
                        + " and ".join(f"{c} term" for c in combo))
    return "no sign change of up to three terms repairs it"


def _row(eq, entry, printed, derived, vp, vd, equal, note, vr=None):
    return {"equation": eq, "entry": entry, "printed": printed, "derived": derived,
            "value_printed": vp, "value_derived": vd, "value_reading": vr, "equal": bool(equal),
            "note": note}


def _half_unit(text: str) -> float:
    """Half a unit of the last printed digit of ``text`` (0.5 for an integer)."""
    mant = text.lower().split("e")[0]
    dec = len(mant.split(".")[1]) if "." in mant else 0
    exp = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    return 0.5 * 10.0 ** (exp - dec)


def _close(p: float, v: float, tol: float) -> bool:
    return abs(p - v) <= tol


@not_derivation("decides a printed number against the derived value (a comparison tool)")
def diagnose_number(text: str, corrected: float, reading: float) -> tuple[bool, str]:
    """Decide one printed number against the corrected value and the as-printed reading:
    (equal to the derivation?, computed note).  Tolerance: half a unit of the last printed
    digit; then sign slips, decimal-scale slips (10^k, |k| <= 6) and exact zeros.

    Parameters
    ----------
    text : str
        The printed number, as printed.
    corrected : float
        The value of the corrected derivation.
    reading : float
        The value of the as-printed reading.

    Returns
    -------
    tuple
        ``(agrees with the derivation, note)``.

    Examples
    --------
    >>> diagnose_number("1.23", 1.2301, 2.0)
    (True, 'equals the derivation')
    """
    p = float(text)
    tol = _half_unit(text)
    if _close(p, corrected, tol):
        return True, "equals the derivation"
    if _close(p, reading, tol):
        return False, ("equals the as-printed reading (back-EMF term scaled by k_m/R_m once "
                       f"too often); corrected {corrected:.6g}")
    for name, v in (("derivation", corrected), ("as-printed reading", reading)):
        if v != 0 and _close(p, -v, tol):
            return False, f"sign slip: equals minus the {name} ({v:.6g})"
    for name, v in (("derivation", corrected), ("as-printed reading", reading)):
        for k in range(-6, 7):
            if k and v != 0 and _close(p * 10.0**k, v, tol * 10.0**k):
                return False, (f"scale slip: printed x 10^{k} equals the {name} ({v:.6g}); the "
                               "decimal exponent was dropped")
    if corrected == 0 and reading == 0:
        return False, ("the derived coefficient is exactly 0 (also in the as-printed reading); "
                       "the printed value is not explained (possibly a numerical round-off "
                       "residue printed without its exponent: a hypothesis)")
    return False, (f"no computed repair; the as-printed reading gives {reading:.6g}, the "
                   f"derivation {corrected:.6g}")


@functools.cache
def _compare_all() -> tuple:
    rows = [_compare_equation(eq, item) for eq, item in printed_equations().items()]
    sub = _subs_table()
    A, B, _, _ = state_space("corrected")
    Ar, Br, _, _ = state_space("printed")
    pn = printed_numbers()
    for entry, text in pn["3.146"].items():
        i, j = int(entry[1]) - 1, (int(entry[2]) - 1 if entry[0] == "A" else 0)
        M, Mr_ = (A, Ar) if entry[0] == "A" else (B, Br)
        vd, vr = float(M[i, j].subs(sub)), float(Mr_[i, j].subs(sub))
        equal, note = diagnose_number(text, vd, vr)
        rows.append(_row("3.146", entry, text, str(M[i, j]), float(text), vd, equal, note,
                         vr))
    c, cr = tf_coefficients("corrected"), tf_coefficients("printed")
    for entry, text in pn["3.145"].items():
        vd, vr = float(c[entry].subs(sub)), float(cr[entry].subs(sub))
        equal, note = diagnose_number(text, vd, vr)
        rows.append(_row("3.145", entry, text, str(c[entry]), float(text), vd, equal, note,
                         vr))
    return tuple(rows)


@not_derivation(
    "a comparison tool: derived against printed, decided by an exact zero test; the "
    "derivations it compares carry their checks"
)
def compare_printed() -> list[dict]:
    """Rows ``{equation, entry, printed, derived, value_printed, value_derived, value_reading,
    equal, note}`` for (B.1)-(B.8) (decided symbolically, in the convention of (3.146), with
    the conventions under which a printed equation holds) and every printed entry of (3.145)
    and (3.146) at Table B.1 (``value_derived``: corrected; ``value_reading``: the as-printed
    reading; ``equal``: the printed number equals the derivation to its printed precision)."""
    return [dict(r) for r in _compare_all()]


# ------------------------------------------------------------------- SIMO QRAWCP (3.33)
@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def simo_symbols() -> SimpleNamespace:
    """Symbols of the RIPS SIMO loop: the (3.145) coefficients ``b1 b_s b2 a1 a2 a3 d1..d4``,
    the gains ``kp1 ki1 kd1 kp2 ki2 kd2`` and the target coefficients ``p0..p4``."""
    c = sympy.symbols("b1 b_s b2 a1 a2 a3 d1 d2 d3 d4", real=True)
    gains = sympy.symbols("kp1 ki1 kd1 kp2 ki2 kd2", real=True)
    p = sympy.symbols("p0:5", real=True)
    return SimpleNamespace(coeffs=c, gains=gains, p=p, s=symbols().s,
                           **{str(x): x for x in c})


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_simo_loop_against_python_control",
    equations=("3.33",),
)
@functools.cache
def simo_characteristic() -> sympy.Poly:
    """(3.33) for the RIPS, ``1 + P1 C1 + P2 C2 = 0`` times ``s D``:
    ``s D + N_theta (kd1 s^2 + kp1 s + ki1) + N_alpha (kd2 s^2 + kp2 s + ki2)`` with the
    common denominator ``D`` of (3.145) (monic degree 4): monic of degree 5, like (3.38).
    Unlike (3.32) the two subsystems share ``D`` (the RIPS is not block-diagonal), so (3.40)
    does not apply; the matching is derived here the same way."""
    Z = simo_symbols()
    s = Z.s
    kp1, ki1, kd1, kp2, ki2, kd2 = Z.gains
    D = s**4 + Z.d1 * s**3 + Z.d2 * s**2 + Z.d3 * s + Z.d4
    N1 = Z.b1 * s**2 + Z.b_s * s + Z.b2
    N2 = Z.a1 * s**2 + Z.a2 * s + Z.a3
    return sympy.Poly(s * D + N1 * (kd1 * s**2 + kp1 * s + ki1)
                      + N2 * (kd2 * s**2 + kp2 * s + ki2), s)


@verified_by(
    "tests/test_derive_crosschecks.py::test_rips_simo_loop_against_python_control",
    equations=("3.39", "3.40"),
)
@functools.cache
def simo_matching():
    """Coefficient matching with the target ``s^5 + p4 s^4 + ... + p0`` (3.39): ``M g = rhs``,
    5 x 6, rows s^4 .. s^0, gains ``(kp1, ki1, kd1, kp2, ki2, kd2)``."""
    Z = simo_symbols()
    s = Z.s
    char = simo_characteristic()
    M = sympy.zeros(5, 6)
    rhs = sympy.zeros(5, 1)
    for i, j in enumerate((4, 3, 2, 1, 0)):
        eq = sympy.expand(Z.p[j] - char.coeff_monomial(s**j))
        for col, g in enumerate(Z.gains):
            M[i, col] = sympy.expand(-eq.coeff(g))
        rhs[i, 0] = sympy.expand(eq.subs({g: 0 for g in Z.gains}))
    return SimpleNamespace(M=M, rhs=rhs, gains=Z.gains, rows=(4, 3, 2, 1, 0))
