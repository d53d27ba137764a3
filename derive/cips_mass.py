"""Section 5.4: how much cart mass the two-loop PID keeps stable (Routh + Krishnamurthi).

The two-loop PID control of the cart inverted pendulum (Figure 5.2) has the characteristic
equation (5.14) ``1 - P1 C1 + P2 C2 = 0`` with ``C_n = K_pn + K_in/s + K_dn s`` (5.15).  With the
total cart mass ``M_c`` as the free parameter the quintic (5.16)/(5.22)
``p5 s^5 + p4 s^4 + p3 s^3 + p2 s^2 + p1 s + p0`` has coefficients *linear* in ``M_c``:

* ``model="approx"`` (Section 5.4's model, m^2 l^2 neglected, (5.9), (5.12)):
  ``P1 = b1/s^2``, ``P2 = b2/(s^2 - a2)``, ``b1 = ka/(M_c+m)``, ``b2 = ka m l/(sigma (M_c+m))``,
  ``a2 = m g l/sigma``, ``sigma = J + m l^2``; multiplied by ``(M_c + m)`` as in (5.20):
  ``p5 = M_c + m``, ``p4 = ka(-K_d1 + Jh K_d2)``, ``p3 = -(M_c+m) Jh g + ka(-K_p1 + Jh K_p2)``,
  ``p2 = ka(-K_i1 + Jh g K_d1 + Jh K_i2)``, ``p1 = ka Jh g K_p1``, ``p0 = ka Jh g K_i1`` with
  ``Jh = m l/sigma`` ((5.21)-(5.23) with the actuator gain ``ka`` that (5.19) omits: ERRATA);
* ``model="exact"`` (the full linearisation (5.5)-(5.6) with ``F = ka u``, thesis angle):
  ``P1 = ka(sigma s^2 - m g l)/(psi s^2 (s^2 - a2))``, ``P2 = ka m l/(psi (s^2 - a2))``,
  ``a2 = m g l (M_c+m)/psi``, ``psi = J(M_c+m) + M_c m l^2``; scaled so that ``p5 = psi``
  (not the thesis's reduced "exact set" ``P1 = b1/s^2`` of 5.5.4, which drops the zero of P1);
* ``model="printed"``: (5.19)-(5.23) exactly as printed (the approximated model *without* ka).

The Routh array (5.24) of the quintic gives the s^1-row test function; Krishnamurthi's corollary
(5.26) sets it to zero.  Its numerator is (ERRATA, the correct form of (5.28)-(5.30))

    f(M_c) = p2 Theta Gamma - p4 Gamma^2 - p0 Theta^2,
    Theta = p4 p3 - p2 p5,  Gamma = p1 p4 - p0 p5,

a *quadratic* in ``M_c`` (Theta and Gamma are linear in it).  Only the root where the quintic's
roots cross the imaginary axis is a stability limit: the exact stable set of ``M_c`` comes from
:func:`derive.routh.hurwitz_intervals` (every first-column entry, not only the s^1 row).  The
printed quadratics (5.36)/(5.37) and (5.46)/(5.47) do not follow from any reading of (5.19)-(5.35)
tried; :func:`printed_quadratic_roots` and :func:`quadratic_terms` redo the thesis's *arithmetic*
on its printed coefficients (the roots (5.37)/(5.47), the cases (5.40)-(5.44), (5.50)-(5.54)).

SymPy only.  The plants come from :mod:`derive.models.cips` (Lagrange + linearisation, the
thesis's angle sign); the closed-loop polynomial is ``det(sI - A) d_c(s) (1 - P1 C1 + P2 C2)``
(no cancelled mode); the printed reading (5.23) is typed from the thesis.  The Routh machinery
is :mod:`derive.routh`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import sympy as sp

from derive import inputs
from derive.checks import not_derivation, study, verified_by
from derive.errors import InputError

__all__ = ["GAINS_LQR", "GAINS_SBL", "GAIN_NAMES", "MODELS", "NOMINAL", "PARAM_NAMES",
           "LoopPolynomial", "MassBound", "S1Condition", "exact", "loop_polynomial",
           "mass_bound", "normalise_quadratic", "printed_quadratic_roots", "quadratic_terms",
           "s1_condition"]

Mc = sp.Symbol("M_c", real=True)
s = sp.Symbol("s")

GAIN_NAMES = ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")
PARAM_NAMES = ("m", "l", "J", "g", "ka")
MODELS = ("approx", "exact", "printed")

#: Table 5.1 (Section 5.4's values) with g = 9.81 and the actuator gain ka = 15 (ERRATA: 9.81
#: reproduces the printed coefficients although Table 5.1 prints 9.8; ka = 15 multiplies b1, b2).
NOMINAL = {
    **{k: sp.Rational(inputs.values("table_5_1")[k]) for k in ("Mc", "m", "l", "J")},
    "g": sp.Rational("9.81"),
    "ka": sp.Integer(15),
}

#: (5.17): the LQR-PID of [1]; (5.18): the SBL-PID of [57, 166] (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2).
GAINS_LQR = tuple(inputs.values("gains_5_17"))
GAINS_SBL = tuple(inputs.values("gains_5_18"))


@not_derivation("converts a number to an exact Rational")
def exact(x, what: str = "value") -> sp.Rational:
    """A float/int/str/SymPy number as an exact Rational (floats through their shortest repr).

    Parameters
    ----------
    x : float, int, str or sympy.Number
        The value.
    what : str, optional
        The name of the input in error messages.

    Examples
    --------
    >>> exact(0.1)
    1/10
    """
    if isinstance(x, sp.Basic):
        if not x.is_number:
            raise InputError(f"{what} must be a number, not {x}")
        return sp.nsimplify(x, rational=True) if x.is_Float else sp.Rational(x)
    if isinstance(x, bool):
        raise InputError(f"{what} must be a number, not {x!r}")
    try:
        r = sp.Rational(str(x)) if isinstance(x, (float, str)) else sp.Rational(x)
    except (TypeError, ValueError, sp.SympifyError):
        raise InputError(f"{what} must be a number, not {x!r}") from None
    if not r.is_finite:
        raise InputError(f"{what} must be finite, not {x!r}")
    return r


def _gains(gains) -> tuple:
    gains = tuple(gains)
    if len(gains) != 6:
        raise InputError(f"6 gains are required (Kp1, Ki1, Kd1, Kp2, Ki2, Kd2), got {len(gains)}")
    return tuple(exact(g, what=n) for g, n in zip(gains, GAIN_NAMES, strict=True))


def _params(params: dict | None) -> dict:
    p = {k: v for k, v in NOMINAL.items() if k != "Mc"}
    for k, v in (params or {}).items():
        if k not in PARAM_NAMES:
            raise InputError(f"unknown parameter {k!r} (known: {', '.join(PARAM_NAMES)})")
        p[k] = exact(v, what=k)
    for k in ("m", "l", "J", "g", "ka"):
        if p[k] <= 0:
            raise InputError(f"{k} must be positive, got {p[k]}")
    return p


@dataclass(frozen=True)
class LoopPolynomial:
    """The two-loop characteristic quintic with ``M_c`` symbolic.

    ``coeffs`` = ``(p5, p4, p3, p2, p1, p0)`` (each linear in ``M_c``), ``poly`` the polynomial
    in ``s`` (a SymPy expression), ``model`` one of :data:`MODELS`.
    """

    coeffs: tuple
    model: str
    gains: tuple
    params: dict = field(default_factory=dict)

    @property
    def expr(self) -> sp.Expr:
        n = len(self.coeffs) - 1
        return sp.Add(*(c * s ** (n - i) for i, c in enumerate(self.coeffs)))

    @property
    def poly(self) -> sp.Poly:
        return sp.Poly(self.expr, s)

    def at(self, mass) -> list[sp.Rational]:
        """Coefficients (highest power first) at the total cart mass ``mass``.

        Parameters
        ----------
        mass : number
            The total cart mass ``M_c`` (kg).

        Examples
        --------
        >>> loop_polynomial(GAINS_SBL).at(2.4)[:2]
        [263/100, 18075/679]
        """
        m = exact(mass, what="Mc")
        return [sp.expand(c.subs(Mc, m)) for c in self.coeffs]


def _model_coefficients(gains, model, m, l, J, g, ka) -> tuple:
    """The closed-loop characteristic polynomial from :mod:`derive.models.cips` (thesis angle,
    no damping, input u): ``det(sI - A) d_c(s) (1 - P1 C1 + P2 C2)`` (5.14), with ``d_c = s``
    the one integrator the controller ``u = C1 x - C2 theta`` needs (none when
    ``K_i1 = K_i2 = 0``), so no closed-loop mode is lost to a cancellation.  Scaled as in (5.20):
    ``p5 = M_c + m`` (approximated: the plants (5.9), (5.12)) or ``p5 = psi`` (exact: the full
    transfer functions (5.5)-(5.6) times ka)."""
    from derive.models import cips

    S = cips.symbols()
    s_ = S.s
    A, _B, _C = cips.state_space("approximated" if model == "approx" else "exact", cips.THESIS,
                                 False, "u")
    tf = cips.transfer_functions("approximated" if model == "approx" else "exact", cips.THESIS,
                                 False, "u")
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = gains
    sub = {S.m: m, S.l: l, S.J: J, S.g: g, S.ka: ka, S.Mc: Mc}
    d_p = (s_ * sp.eye(4) - A.xreplace(sub)).det()
    d_c = s_ if (Ki1 != 0 or Ki2 != 0) else sp.Integer(1)
    P1, P2 = tf.x.xreplace(sub), tf.theta.xreplace(sub)
    loop = 1 - P1 * (Kp1 + Ki1 / s_ + Kd1 * s_) + P2 * (Kp2 + Ki2 / s_ + Kd2 * s_)
    num, den = sp.fraction(sp.cancel(sp.together(d_p * d_c * loop)))
    if den.has(s_):  # pragma: no cover - structure of the model
        raise AssertionError(f"the characteristic polynomial has a denominator in s: {den}")
    poly = sp.Poly(num, s_)
    p5 = Mc + m if model == "approx" else J * (Mc + m) + Mc * m * l**2
    lead = poly.LC()  # the polynomial is monic in s up to this factor
    coeffs = tuple(sp.factor(sp.cancel(c * p5 / lead)) for c in poly.all_coeffs())
    if any(sp.fraction(c)[1].has(Mc) for c in coeffs):  # pragma: no cover - model structure
        raise AssertionError("the scaled coefficients are not polynomials in M_c")
    return tuple(sp.expand(c) for c in coeffs)


@cache
def _loop_cached(gains: tuple, model: str, items: tuple) -> LoopPolynomial:
    p = dict(items)
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = gains
    m, l, J, g, ka = (p[k] for k in ("m", "l", "J", "g", "ka"))
    sigma = J + m * l**2
    if model == "printed":
        ka = sp.Integer(1)  # (5.19): the actuator gain is missing
        Jh = m * l / sigma  # (5.20): "J^ = m l / sigma"
        coeffs = (  # (5.23) as printed
            Mc + m,
            ka * (-Kd1 + Jh * Kd2),
            -(Mc + m) * Jh * g + ka * (-Kp1 + Jh * Kp2),
            ka * (-Ki1 + Jh * g * Kd1 + Jh * Ki2),
            ka * Jh * g * Kp1,
            ka * Jh * g * Ki1,
        )
    elif model in ("approx", "exact"):
        coeffs = _model_coefficients(gains, model, m, l, J, g, ka)
    else:
        raise InputError(f"unknown model {model!r} (one of: {', '.join(MODELS)})")
    return LoopPolynomial(tuple(sp.expand(c) for c in coeffs), model, gains, p)


@verified_by(
    "tests/test_ch5_mass.py::test_quintic_roots_equal_closed_loop_eigenvalues",
    "tests/test_ch5_mass.py::test_approximated_set_is_the_exact_one_without_m2l2",
    equations=("5.16", "5.20", "5.21", "5.22", "5.23"),
)
def loop_polynomial(gains, model: str = "approx", params: dict | None = None) -> LoopPolynomial:
    """(5.16)/(5.20)-(5.23): the two-loop characteristic quintic with ``M_c`` symbolic.

    ``gains`` = ``(Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)``; ``params`` overrides ``m, l, J, g, ka`` of
    :data:`NOMINAL`.  Numbers are made exact (Rationals) so the Routh algebra is exact.

    Parameters
    ----------
    gains : sequence of 6 numbers
        ``(Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)``.
    model : str, optional
        ``"approx"`` (the thesis's approximated transfer functions) or ``"exact"``.
    params : dict, optional
        Values for ``m, l, J, g, ka`` replacing :data:`NOMINAL`.
    """
    if model not in MODELS:
        raise InputError(f"unknown model {model!r} (one of: {', '.join(MODELS)})")
    p = _params(params)
    return _loop_cached(_gains(gains), model, tuple(sorted(p.items())))


@dataclass(frozen=True)
class S1Condition:
    """The s^1-row condition (5.30) ``f = p2 Theta Gamma - p4 Gamma^2 - p0 Theta^2 >= 0``."""

    theta: sp.Expr
    gamma: sp.Expr
    f: sp.Poly  # in M_c
    roots: tuple  # real roots of f (floats, ascending)

    @property
    def coefficients(self) -> list[sp.Rational]:
        """Coefficients of ``f`` in ``M_c``, highest power first (a quadratic: [a, b, c])."""
        return list(self.f.all_coeffs())

    def normalised(self) -> list[sp.Rational]:
        """``f`` divided by ``|a|`` (the form ``-M_c^2 + ... `` of (5.37)/(5.47))."""
        a = self.f.LC()
        return [c / abs(a) for c in self.f.all_coeffs()]


@verified_by(
    "tests/test_ch5_mass.py::test_condition_is_quadratic_and_only_positive_root_limits",
    "tests/test_ch5_mass.py::test_hurwitz_set_agrees_with_numeric_roots",
    equations=("5.24",),
)
def s1_condition(loop: LoopPolynomial) -> S1Condition:
    """Krishnamurthi's s^1-row test function of (5.24) for the quintic, corrected (ERRATA).

    The s^1 entry of (5.24) is ``(Q Gamma/p4 - p0 Theta/p4)/Q`` with ``Q = (p2 Theta - p4
    Gamma)/Theta``; clearing the (sign-definite on the stable set) denominators ``p4``, ``Theta``,
    ``Q`` leaves ``f = p2 Theta Gamma - p4 Gamma^2 - p0 Theta^2`` (5.29)-(5.30).

    Parameters
    ----------
    loop : LoopPolynomial
        The quintic of :func:`loop_polynomial`.
    """
    if len(loop.coeffs) != 6:
        raise InputError(f"the closed form (5.30) is for the quintic; this loop has degree "
                         f"{len(loop.coeffs) - 1} (use derive.routh.critical_values)")
    p5, p4, p3, p2, p1, p0 = loop.coeffs
    theta = sp.expand(p4 * p3 - p2 * p5)
    gamma = sp.expand(p1 * p4 - p0 * p5)
    f = sp.Poly(sp.expand(p2 * theta * gamma - p4 * gamma**2 - p0 * theta**2), Mc)
    roots = tuple(sorted(float(r) for r in sp.real_roots(f))) if f.degree() > 0 else ()
    return S1Condition(theta, gamma, f, roots)


@dataclass(frozen=True)
class MassBound:
    """The cart-mass bounds of one controller.

    ``stable_intervals``: the exact set of ``M_c`` for which the quintic is Hurwitz
    (``[lo, hi]``, ``None`` for an infinite end); ``critical_values``: Krishnamurthi's critical
    masses (the s^1 row = 0); ``Mc_lower``/``Mc_upper``: the ends of the stable interval that
    contains ``nominal`` (``None`` where the interval reaches ``M_c <= 0`` or infinity, or when
    the nominal mass is not stable); ``quadratic``: the coefficients of ``f`` (5.30).
    """

    loop: LoopPolynomial
    condition: S1Condition | None  # None unless the loop is a quintic (K_i1 = K_i2 = 0: quartic)
    critical_values: list
    stable_intervals: list
    nominal: float
    nominal_stable: bool
    Mc_lower: float | None
    Mc_upper: float | None

    def to_json(self) -> dict:
        """The bound as a JSON-ready dict (floats; the polynomial's coefficients as strings)."""
        return {
            "model": self.loop.model,
            "gains": dict(zip(GAIN_NAMES, (float(g) for g in self.loop.gains), strict=True)),
            "params": {k: float(v) for k, v in self.loop.params.items()},
            "nominal_Mc": self.nominal,
            "nominal_stable": self.nominal_stable,
            "Mc_lower": self.Mc_lower,
            "Mc_upper": self.Mc_upper,
            "dMc_upper": None if self.Mc_upper is None else self.Mc_upper - self.nominal,
            "critical_values": list(self.critical_values),
            "stable_intervals": [list(iv) for iv in self.stable_intervals],
            "s1_condition": (None if self.condition is None
                             else [float(c) for c in self.condition.coefficients]),
            "s1_roots": None if self.condition is None else list(self.condition.roots),
            "polynomial": [str(c) for c in self.loop.coeffs],
        }


def _num(x):
    if x is None:
        return None
    f = float(x)
    return None if f in (float("inf"), float("-inf")) else f


@verified_by(
    "tests/test_ch5_mass.py::test_hurwitz_set_agrees_with_numeric_roots",
    "tests/test_ch5_mass.py::test_routh_critical_value_is_the_imaginary_axis_crossing",
    study("ch5/mass", "the bounds against a simulation that grows only beyond them"),
    equations=("5.24", "5.26", "5.36", "5.37"),
)
def mass_bound(gains, model: str = "approx", params: dict | None = None,
               nominal=None) -> MassBound:
    """Cart-mass stability bounds of the two-loop PID (Steps 1-5 of Section 5.4, corrected).

    ``critical_values`` and ``stable_intervals`` are :func:`derive.routh.critical_values` and
    :func:`derive.routh.hurwitz_intervals` of the quintic in ``M_c``.

    Parameters
    ----------
    gains : sequence of 6 numbers
        ``(Kp1, Ki1, Kd1, Kp2, Ki2, Kd2)``.
    model : str, optional
        ``"approx"`` or ``"exact"`` (:func:`loop_polynomial`).
    params : dict, optional
        Values for ``m, l, J, g, ka`` replacing :data:`NOMINAL`.
    nominal : number, optional
        The nominal total cart mass (Table 5.1's when ``None``).

    Returns
    -------
    MassBound

    Examples
    --------
    The SBL-PID (5.18) keeps the cart-pendulum stable up to ``M_c = 13.50`` kg:

    >>> bound = mass_bound(GAINS_SBL)
    >>> round(bound.to_json()["Mc_upper"], 2), bound.to_json()["nominal_stable"]
    (13.5, True)
    """
    from derive.routh import critical_values, hurwitz_intervals

    loop = loop_polynomial(gains, model, params)
    nominal = exact(NOMINAL["Mc"] if nominal is None else nominal, what="Mc")
    if nominal <= 0:
        raise InputError(f"the cart mass Mc must be positive, got {nominal}")
    cond = s1_condition(loop) if len(loop.coeffs) == 6 else None
    crit = sorted(float(c) for c in critical_values(loop.poly, Mc))
    intervals = [(_num(lo), _num(hi)) for lo, hi in hurwitz_intervals(loop.poly, Mc)]
    lower = upper = None
    stable = False
    nom = float(nominal)
    for lo, hi in intervals:
        if (lo is None or lo < nom) and (hi is None or nom < hi):
            stable = True
            lower = lo if lo is not None and lo > 0 else None
            upper = hi
            break
    return MassBound(loop, cond, crit, intervals, nom, stable, lower, upper)


# --- the thesis's own arithmetic on its printed numbers -------------------------------------


@verified_by(
    "tests/test_ch5_mass.py::test_printed_quadratic_roots_solve_the_quadratic",
    equations=("5.38",),
)
def printed_quadratic_roots(a, b, c) -> tuple[float, float]:
    """Real roots (ascending) of ``a M^2 + b M + c`` from the printed coefficients.

    Redoes the step (5.36) -> (5.37) roots; raises :class:`InputError` for complex roots.

    Parameters
    ----------
    a, b, c : float
        The printed coefficients of ``a M^2 + b M + c``.

    Examples
    --------
    >>> printed_quadratic_roots(1, -3, 2)
    (1.0, 2.0)
    """
    a, b, c = (exact(v, what="coefficient") for v in (a, b, c))
    if a == 0:
        raise InputError("not a quadratic: the M_c^2 coefficient is zero")
    disc = b**2 - 4 * a * c
    if disc < 0:
        raise InputError("the quadratic has no real roots")
    r = sorted(float(v) for v in ((-b - sp.sqrt(disc)) / (2 * a), (-b + sp.sqrt(disc)) / (2 * a)))
    return r[0], r[1]


@not_derivation(
    "the thesis's arithmetic step (5.36) -> (5.37) on its printed numbers, reproduced for the "
    "ledger"
)
def normalise_quadratic(a, b, c) -> tuple[float, float, float]:
    """(5.36) -> (5.37): divide by ``|a|`` (the thesis's ``f(M_c) = -M_c^2 + ...``).

    Parameters
    ----------
    a, b, c : float
        The coefficients of ``a M^2 + b M + c``.

    Examples
    --------
    >>> normalise_quadratic(-2.0, 4.0, 6.0)
    (-1.0, 2.0, 3.0)
    """
    a, b, c = (exact(v, what="coefficient") for v in (a, b, c))
    return float(a / abs(a)), float(b / abs(a)), float(c / abs(a))


@not_derivation(
    "the thesis's arithmetic (5.40)-(5.44) on its printed numbers, reproduced for the ledger"
)
def quadratic_terms(a, b, c, mass) -> tuple[float, float, float, float]:
    """The three terms ``a M^2``, ``b M``, ``c`` and their sum: the cases (5.40)-(5.44).

    Parameters
    ----------
    a, b, c : float
        The coefficients of ``a M^2 + b M + c``.
    mass : float
        The mass ``M`` at which they are evaluated.
    """
    a, b, c, m = (exact(v, what="value") for v in (a, b, c, mass))
    terms = (a * m**2, b * m, c)
    return float(terms[0]), float(terms[1]), float(terms[2]), float(sum(terms))
