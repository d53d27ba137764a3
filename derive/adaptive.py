"""The adaptive update law of the weighted candidate controllers, derived with SymPy.

Thesis Section 4.2, (4.1)-(4.14): the plant input is ``i = sum_n w_n u_n`` (4.1); a plant
``a(D) y = b(D) i`` (4.3)/(4.6), ``D = d/dt``, ``a(s) = a0 + a1 s + ... + aq s^q``,
``b(s) = b0 + ... + bm s^m``; the weights move by gradient descent ``w_n <- w_n - alpha g_n``
(4.8) with ``g_n = d e_inst / d w_n`` of the *instantaneous* cost ``e_inst = (r - y)^2 / 2``
(the integrand of (4.7); ERRATA: the integral is not what is differentiated).  The chain rule
(4.9) with ``de/dy = y - r``, ``di/dw_n = u_n`` and ``dy/di = (dy/dt)/(di/dt)`` (4.10), ``di/dt``
from the time-differentiated plant equation ((4.11) differentiated, printed as (4.12)), gives
(4.13) ``g_n = (y - r) u_n b0 y' / v`` with the long denominator (4.14)
``v = sum_k a_k y^(k+1) - sum_{j>=1} b_j i^(j+1)``.  On every plant trajectory ``v = b0 di/dt``,
so the law is the ratio-of-rates rule ``g_n = u_n (d/dt e_inst) / (d/dt i)``.

Symbols: ``y0, y1, ...`` (output and its time derivatives), ``i0, i1, ...`` (plant input and
its derivatives), ``u_n``, ``w_n``, ``r`` (constant reference).  Time differentiation of a
polynomial in these symbols is our own small operator :func:`time_derivative` (SymPy's
``Derivative`` of undefined functions would work too, but plain symbols keep the printed
strings ``sympify``-parsable and the trajectory substitution a plain ``xreplace``).

"On trajectories" is made exact by :func:`on_trajectory`: every derivative ``y^(k)``, ``k >= q``,
is eliminated with the plant equation and its derivatives, which leaves an expression in the
free variables ``y0..y_{q-1}, i0, i1, ...``; an identity is proven when that residual cancels to
0.

The thesis's printed laws (4.12)-(4.14), (4.35) (flexible arm (4.15)/(4.16)), (4.53) (DC servo
(4.37)/(4.38), copied from Example 1), (5.157)-(5.161) (cart pendulum (5.149)/(5.150)) and
(6.39) (single-area LFC (6.35)/(6.36)) are typed as printed in :func:`thesis_laws`; their
``compare()`` computes each verdict (never a hard-coded answer).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError
from derive.polynomials import plant_coefficients

__all__ = ["SIGNALS", "AdaptiveLaw", "CartPendulumLaw", "Verdict", "law", "law_general",
           "on_trajectory", "plant_residual", "r", "sig", "thesis_law", "thesis_laws",
           "time_derivative", "trajectory_substitution", "u_n", "w_n"]

r = sympy.Symbol("r")
u_n = sympy.Symbol("u_n")
w_n = sympy.Symbol("w_n")
_REST = sympy.Symbol("i_rest")  # the other candidates' share of (4.1): sum_{k != n} w_k u_k

_SIGNAL = re.compile(r"^([A-Za-z]+)(\d+)$")
SIGNALS = ("y", "i")
"""Prefixes of the differentiated signals (``y3`` = third derivative of ``y``)."""


@not_derivation("names the k-th derivative of a signal as a symbol")
def sig(name: str, k: int) -> sympy.Symbol:
    """The ``k``-th time derivative of signal ``name`` as a plain symbol (``sig('y', 2)``).

    Parameters
    ----------
    name : str
        The signal's name.
    k : int
        The order of the derivative.

    Examples
    --------
    >>> sig("y", 2)
    y2
    """
    return sympy.Symbol(f"{name}{k}")


def _y(k: int) -> sympy.Symbol:
    return sig("y", k)


def _i(k: int) -> sympy.Symbol:
    return sig("i", k)


@verified_by(
    "tests/test_adaptive_law.py::test_denominator_is_b0_di_along_simulated_trajectory",
    equations=("4.8",),
)
def time_derivative(expr: sympy.Expr, signals: Sequence[str] = SIGNALS) -> sympy.Expr:
    """``d/dt expr`` for an expression in signal symbols ``name{k}`` (others constant).

    Parameters
    ----------
    expr : sympy.Expr
        An expression in the signal symbols.
    signals : sequence of str, optional
        The signal names whose symbols are time-varying.

    Examples
    --------
    >>> time_derivative(sig("y", 0) * sig("i", 1))
    i1*y1 + i2*y0
    """
    out = sympy.Integer(0)
    for s in expr.free_symbols:
        m = _SIGNAL.match(s.name)
        if m and m.group(1) in signals:
            out += sympy.diff(expr, s) * sig(m.group(1), int(m.group(2)) + 1)
    return out


@verified_by(
    "tests/test_derive_crosschecks.py::test_plant_residual_vanishes_on_a_simulated_trajectory",
    equations=("4.6",),
)
def plant_residual(a: Sequence[Any], b: Sequence[Any], y: str = "y", i: str = "i") -> sympy.Expr:
    """``a(D) y - b(D) i`` (4.6), coefficients low power first (``a[k]`` multiplies ``y^(k)``).

    Parameters
    ----------
    a, b : sequence
        The plant's coefficients, low power first.
    y, i : str, optional
        The names of the output and input signals.

    Examples
    --------
    >>> plant_residual([2, 1], [3])
    -3*i0 + 2*y0 + y1
    """
    return (sympy.Add(*(c * sig(y, k) for k, c in enumerate(a)))
            - sympy.Add(*(c * sig(i, k) for k, c in enumerate(b))))


@verified_by(
    "tests/test_derive_crosschecks.py::test_plant_residual_vanishes_on_a_simulated_trajectory",
    equations=("4.6",),
)
def trajectory_substitution(a: Sequence[Any], b: Sequence[Any], upto: int, y: str = "y",
                            i: str = "i", signals: Sequence[str] = SIGNALS) -> dict:
    """``{y^(k): expression in y0..y_{q-1}, i0, ...}`` for ``q <= k <= upto`` from (4.6).

    Parameters
    ----------
    a, b : sequence
        The plant's coefficients, low power first.
    upto : int
        The highest derivative order eliminated.
    y, i : str, optional
        The names of the output and input signals.
    signals : sequence of str, optional
        The signal names whose symbols are time-varying.

    Examples
    --------
    >>> trajectory_substitution([2, 1], [3], 2)
    {y1: 3*i0 - 2*y0, y2: -6*i0 + 3*i1 + 4*y0}
    """
    q = len(a) - 1
    yq = sympy.solve(plant_residual(a, b, y, i), sig(y, q))[0]
    subs = {sig(y, q): yq}
    cur = yq
    for k in range(q + 1, upto + 1):
        cur = sympy.expand(time_derivative(cur, signals).xreplace(subs))
        subs[sig(y, k)] = cur
    return subs


def _max_index(expr: sympy.Expr, name: str) -> int:
    ks = [int(m.group(2)) for s in expr.free_symbols
          if (m := _SIGNAL.match(s.name)) and m.group(1) == name]
    return max(ks, default=0)


@verified_by(
    "tests/test_adaptive_law.py::test_denominator_is_b0_di_along_simulated_trajectory",
    equations=("4.6",),
)
def on_trajectory(expr: sympy.Expr, a: Sequence[Any], b: Sequence[Any], y: str = "y",
                  i: str = "i", signals: Sequence[str] = SIGNALS) -> sympy.Expr:
    """``expr`` with every ``y^(k)``, ``k >= q``, eliminated by the plant equation; cancelled.

    Parameters
    ----------
    expr : sympy.Expr
        An expression in the signal symbols.
    a, b : sequence
        The plant's coefficients, low power first (``a[k]`` multiplies ``y^(k)``).
    y, i : str, optional
        The names of the output and input signals.
    signals : sequence of str, optional
        The signal names whose symbols are time-varying.

    Examples
    --------
    On the trajectories of ``y' + 2 y = 3 i``:

    >>> on_trajectory(sig("y", 1), [2, 1], [3])
    3*i0 - 2*y0
    """
    subs = trajectory_substitution(a, b, max(_max_index(expr, y), len(a) - 1), y, i, signals)
    return sympy.cancel(sympy.together(expr.xreplace(subs)))


@dataclass(frozen=True)
class Verdict:
    """One computed comparison: does ``claim`` hold?  ``residual`` is the simplified difference
    (or ratio) that decided it."""

    label: str
    claim: str
    holds: bool
    residual: str


@dataclass(frozen=True)
class AdaptiveLaw:
    """The derived law (4.8)-(4.14) for the plant ``b/a`` (``a``, ``b`` low power first).

    ``gradient`` = (4.13) without ``alpha``; ``denominator`` = ``v`` (4.14); ``ratio_rule`` =
    ``u_n (d/dt e_inst)/i1``; ``printed`` {label: the thesis's printed expression}, when the
    thesis prints one; ``compare()`` -> list of :class:`Verdict`.
    """

    a: tuple
    b: tuple
    e_inst: sympy.Expr
    de_dy: sympy.Expr
    di_dw: sympy.Expr
    plant_equation: sympy.Expr
    plant_rate: sympy.Expr
    di_dt: sympy.Expr
    dy_di: sympy.Expr
    gradient: sympy.Expr
    denominator: sympy.Expr
    ratio_rule: sympy.Expr
    reference: sympy.Expr = r
    printed: dict = field(default_factory=dict)
    checks: tuple = ()

    @property
    def order(self) -> int:
        """``q``, the plant order (degree of ``a``)."""
        return len(self.a) - 1

    @property
    def b0(self) -> sympy.Expr:
        return self.b[0]

    def along(self, expr: sympy.Expr) -> sympy.Expr:
        """``expr`` on the plant's trajectories (:func:`on_trajectory`).

        Parameters
        ----------
        expr : sympy.Expr
            An expression in the signal symbols (``y0``, ``y1``, ..., ``i0``, ...).
        """
        return on_trajectory(expr, self.a, self.b)

    @property
    def denominator_on_trajectory(self) -> sympy.Expr:
        """``v`` on trajectories; :attr:`denominator_is_b0_di` proves it is ``b0 i1``."""
        return self.along(self.denominator)

    @property
    def denominator_is_b0_di(self) -> bool:
        return sympy.cancel(self.denominator_on_trajectory - self.b0 * sig("i", 1)) == 0

    @property
    def reduces(self) -> bool:
        """True when (4.13) equals the ratio-of-rates rule on every trajectory (proven)."""
        return sympy.cancel(self.along(self.gradient) - self.along(self.ratio_rule)) == 0

    def to_json(self) -> dict:
        """The law as SymPy text (what ``pidkit adaptive-law`` and ``pidkit plant analyse``
        print): ``order``, ``b0``, ``e_inst``, ``gradient``, ``denominator``,
        ``denominator_on_trajectory``, ``denominator_is_b0_di``, ``ratio_rule``, ``reduces``
        (both proven symbolically) and ``symbols`` (what the signal names mean)."""
        on_trajectory = self.denominator_on_trajectory
        return {
            "order": self.order,
            "b0": str(self.b0),
            "e_inst": str(self.e_inst),
            "gradient": str(self.gradient),
            "denominator": str(self.denominator),
            "denominator_on_trajectory": str(on_trajectory),
            "denominator_is_b0_di": sympy.cancel(on_trajectory - self.b0 * sig("i", 1)) == 0,
            "ratio_rule": str(self.ratio_rule),
            "reduces": bool(self.reduces),
            "symbols": {
                "y0, y1, ...": "plant output and its time derivatives",
                "i0, i1, ...": "plant input i = sum w_n u_n (4.1) and its time derivatives",
                "u_n": "output of candidate controller n",
                "r": "constant reference",
            },
        }

    def compare(self) -> list[Verdict]:
        """The derived law's own identities, then every printed form's computed verdict."""
        out = [
            _verdict("(4.14)", "the long denominator v equals b0 di/dt on trajectories",
                     self.along(self.denominator - self.b0 * sig("i", 1))),
            _verdict("(4.13)", "the derived law is the ratio-of-rates rule on trajectories",
                     self.along(self.gradient - self.ratio_rule)),
        ]
        out.extend(check(self) for check in self.checks)
        return out


def _verdict(label: str, claim: str, difference: sympy.Expr) -> Verdict:
    diff = sympy.cancel(sympy.together(difference))
    return Verdict(label, claim, diff == 0, str(diff))


def _coeffs(values: Sequence[Any] | str, what: str) -> tuple:
    if isinstance(values, str):  # "1 2 1" or "(s+1)^2": the restricted parser, never sympify
        from derive.parse import parse_poly

        return tuple(parse_poly(values, what=what))
    out = []
    for v in values:
        try:
            out.append(sympy.nsimplify(v, rational=True) if isinstance(v, float)
                       else sympy.sympify(v, strict=True))
        except (sympy.SympifyError, TypeError, ValueError):
            raise InputError(f"{what}: not a number or SymPy expression: {v!r}") from None
    return tuple(out)


@verified_by(
    "tests/test_adaptive_law.py::test_denominator_is_b0_di_along_simulated_trajectory",
    "tests/test_plant_objects.py::test_adaptive_law_forms",
    equations=("4.8", "4.9", "4.10", "4.11", "4.12", "4.13", "4.14"),
)
def law(num: Sequence[Any] | str | Any, den: Sequence[Any] | str | None = None, *,
        reference: sympy.Expr = r, printed: dict | None = None,
        checks: Sequence[Callable] = ()) -> AdaptiveLaw:
    """Derive (4.8)-(4.14) for the plant ``num/den`` (coefficients highest power first, numbers
    or SymPy expressions, or the strings the command line takes: ``"1 2 1"``, ``"(s+1)^2"``,
    parsed by :mod:`derive.parse`; ``deg num <= deg den``, ``den`` of degree >= 1), or for one
    plant object as ``num`` and no ``den`` (:func:`derive.polynomials.plant_coefficients`): a
    :class:`derive.parse.Plant`, a :class:`derive.plantfile.PlantExpressions` or a plant file
    (:class:`numeric.plant.PlantFile`; the law in its named parameters, as ``pidkit plant
    analyse`` derives it).  python-control objects are numeric: convert them with
    :func:`numeric.plant_input.as_num_den` first (``law(*as_num_den(tf))``).

    Raises :class:`InputError` for an improper plant, a constant denominator, a zero numerator,
    or ``b0 = 0`` (a zero at ``s = 0``: (4.13) is then ``0/0`` on every trajectory).

    Parameters
    ----------
    num : sequence, str or plant object
        The numerator ``b(s)`` (coefficients highest power first, or text), or one plant object
        (then ``den`` is left out).
    den : sequence or str, optional
        The denominator ``a(s)``.
    reference : sympy.Expr, optional
        The reference signal ``r`` of the instantaneous error ``e_inst = r - y``.
    printed : dict, optional
        ``{label: printed expression}``: the thesis's printed forms, each judged in
        ``compare()``.
    checks : sequence of callable, optional
        Extra checks ``check(law) -> Verdict`` that ``compare()`` adds to its verdicts.

    Returns
    -------
    AdaptiveLaw

    Examples
    --------
    For ``1/(s + 1)`` the update law reduces to the ratio-of-rates rule:

    >>> result = law("1", "s + 1")
    >>> result.ratio_rule
    u_n*y1*(-r + y0)/i1
    """
    if den is None:
        if isinstance(num, (str, bytes, list, tuple)):
            raise InputError("the plant needs a denominator (law(num, den) or law(plant))")
        num, den = plant_coefficients(num)
    b = tuple(reversed(_strip(_coeffs(num, "numerator"))))
    a = tuple(reversed(_strip(_coeffs(den, "denominator"))))
    if not b:
        raise InputError("zero gain: the numerator is zero")
    if len(a) < 2:
        raise InputError("the denominator is a constant (order 0): a plant needs at least one pole")
    if len(b) > len(a):
        raise InputError(f"improper plant: numerator degree {len(b) - 1} > denominator degree "
                         f"{len(a) - 1}")
    if b[0] == 0:
        raise InputError("b0 = 0 (a plant zero at s = 0): the law (4.13) is 0/0 on every "
                         "trajectory")
    y0, y1, i1 = sig("y", 0), sig("y", 1), sig("i", 1)
    e_inst = (reference - y0) ** 2 / 2
    de_dy = sympy.diff(e_inst, y0)                               # (4.9): -(r - y)
    i_of_w = w_n * u_n + _REST                                   # (4.1)
    di_dw = sympy.diff(i_of_w, w_n)                              # u_n
    plant_equation = plant_residual(a, b)                        # (4.6) = 0
    plant_rate = sympy.expand(time_derivative(plant_equation))   # (4.11) differentiated
    di_dt = sympy.solve(plant_rate, i1)[0]                       # (4.12), correctly di/dt
    denominator = sympy.expand(b[0] * di_dt)                     # (4.14): v = b0 di/dt
    dy_di = b[0] * y1 / denominator                              # (4.10): y1 / (di/dt)
    gradient = de_dy * dy_di * di_dw                             # (4.9) -> (4.13)
    ratio_rule = u_n * time_derivative(e_inst) / i1
    return AdaptiveLaw(a, b, e_inst, de_dy, di_dw, plant_equation, plant_rate, di_dt, dy_di,
                       gradient, denominator, ratio_rule, reference, dict(printed or {}),
                       tuple(checks))


def _strip(c: tuple) -> tuple:
    k = 0
    while k < len(c) and c[k] == 0:
        k += 1
    return c[k:]


@verified_by(
    "tests/test_derive_crosschecks.py::test_law_general_specialises_to_the_simulated_law",
    equations=("4.8", "4.9", "4.10", "4.11", "4.12", "4.13", "4.14", "4.3"),
)
@lru_cache(maxsize=16)
def law_general(q: int, m: int) -> AdaptiveLaw:
    """(4.8)-(4.14) for the general plant (4.3) with symbols ``a0..aq``, ``b0..bm``, with the
    printed (4.12)-(4.14) attached (``printed`` and their verdicts in ``compare()``).

    Parameters
    ----------
    q, m : int
        The degrees of the denominator ``a`` and the numerator ``b`` of (4.3).
    """
    if not (1 <= q and 0 <= m <= q):
        raise InputError(f"need 1 <= q and 0 <= m <= q, got q={q}, m={m}")
    a = sympy.symbols(f"a0:{q + 1}")
    b = sympy.symbols(f"b0:{m + 1}")
    y, i = _y, _i
    # (4.14) as printed, each term read by its numerator's derivative order
    v_printed = (sympy.Add(*(a[k] * y(k + 1) for k in range(q + 1)))
                 - sympy.Add(*(b[j] * i(j + 1) for j in range(1, m + 1))))
    di_dy_412 = v_printed / b[0]                  # (4.12): printed label di/dy
    g_413 = (y(0) - r) * u_n * b[0] * y(1) / v_printed
    printed = {"(4.12)": di_dy_412, "(4.13)": g_413, "(4.14)": v_printed}

    def c412_label(lw):
        return _verdict("(4.12)", "the printed right side is di/dy = (di/dt)/(dy/dt) "
                        "(its label)", lw.along(di_dy_412 - i(1) / y(1)))

    def c412_rate(lw):
        return _verdict("(4.12)", "the printed right side is di/dt on trajectories",
                        lw.along(di_dy_412 - i(1)))

    def c413(lw):
        return _verdict("(4.13)", "the printed law (with (4.14)) is the ratio-of-rates rule",
                        lw.along(g_413 - lw.ratio_rule))

    # (4.12)'s last terms carry inconsistent orders: "a_q d^(q+1)y/dt^q" and
    # "b_m d^m i/dt^(m+1)".  Read either by its numerator or by its denominator order.
    def last_terms(y_last: int, i_last: int) -> sympy.Expr:
        v = (sympy.Add(*(a[k] * y(k + 1) for k in range(q))) + a[q] * y(y_last)
             - sympy.Add(*(b[j] * i(j + 1) for j in range(1, m))))
        return v - b[m] * i(i_last) if m >= 1 else v

    readings = {"numerator": last_terms(q + 1, m), "denominator": last_terms(q, m + 1)}
    printed["(4.12) literal"] = {k: e / b[0] for k, e in readings.items()}

    def c412_literal(reading):
        def check(lw):
            return _verdict("(4.12)", f"the last terms read by their {reading} derivative orders "
                            "give di/dt on trajectories",
                            lw.along(readings[reading] / b[0] - i(1)))
        return check

    checks = [c412_label, c412_rate, c413]
    if m >= 2:  # for m <= 1 the numerator reading of the input terms is unambiguous
        checks.append(c412_literal("numerator"))
    checks.append(c412_literal("denominator"))
    num = list(reversed(b))
    den = list(reversed(a))
    return law(num, den, printed=printed, checks=tuple(checks))


# --- the thesis's four laws ---------------------------------------------------------------

def _flexible_arm() -> AdaptiveLaw:
    """Flexible robotic arm (4.15), written (4.16) ``(s + b0)/(s^4 + a3 s^3 + a2 s^2 + a1 s)``;
    printed law (4.35)/(4.36); the LQR-PID gains (4.20)."""
    s = sympy.Symbol("s")
    a1, a2, a3, b0 = sympy.symbols("a1 a2 a3 b0")
    den_415 = sympy.Poly(sympy.expand(s * (s + sympy.Rational("0.0325"))
                                      * (s**2 + sympy.Rational("2.57") * s
                                         + sympy.Rational("6.667"))), s)
    num_415 = sympy.Poly(s + 500, s)
    # (4.16) coefficients from (4.15)
    d = den_415.all_coeffs()
    values = {a3: d[1], a2: d[2], a1: d[3], b0: num_415.all_coeffs()[1]}
    y, i = _y, _i
    D_435 = y(5) + a3 * y(4) + a2 * y(3) + a1 * y(2) - i(2)
    g_435 = (y(0) - r) * u_n * b0 * y(1) / D_435
    # (4.20), typed as printed, against the symbols that (4.16)-(4.19) define
    a4, b1, b3 = sympy.symbols("a4 b1 b3")
    p0, p1, p2 = sympy.symbols("p0 p1 p2")
    gains_420 = {"Kp1": p1 * b1 / a4, "Ki1": p0 * b1 / a4, "Kd1": (p2 * b1 - b3) / a4}
    defined = {a1, a2, a3, b0, *sympy.symbols("p0:5")}
    printed = {"(4.35)": g_435.xreplace(values), "(4.20)": gains_420}

    def c435(lw):
        return _verdict("(4.35)", "the printed law is the ratio-of-rates rule on the plant (4.15)",
                        lw.along(g_435.xreplace(values) - lw.ratio_rule))

    def c435_general(lw):
        ag, bg = (0, a1, a2, a3, 1), (b0, 1)
        return _verdict("(4.35)", "the printed law is the ratio-of-rates rule for every plant "
                        "of the form (4.16)",
                        on_trajectory(g_435 - lw.ratio_rule, ag, bg))

    def c420(_lw):
        used = set().union(*(e.free_symbols for e in gains_420.values()))
        unknown = sorted(map(str, used - defined))
        return Verdict("(4.20)", "the printed gains use only coefficients that (4.16)-(4.19) "
                       "define", not unknown, "undefined: " + ", ".join(unknown))

    def c417(_lw):
        kp, ki, kd = sympy.symbols("Kp Ki Kd")
        char = sympy.Poly(sympy.expand(s * (s**4 + a3 * s**3 + a2 * s**2 + a1 * s)
                                       + (s + b0) * (kd * s**2 + kp * s + ki)), s)
        ps = sympy.symbols("p0:5")
        eqs = [c - ps[k] for k, c in enumerate(reversed(char.all_coeffs()[1:]))]
        sol = sympy.solve(eqs, [kp, ki, kd], dict=True)
        return Verdict("(4.17)-(4.19)", "a PID (3 gains) can place the 5 poles of (4.19) for "
                       "arbitrary p0..p4", bool(sol),
                       f"{len(eqs)} equations, 3 unknowns, solutions: {sol}")

    return law(num_415.all_coeffs(), den_415.all_coeffs(), printed=printed,
               checks=(c435, c435_general, c420, c417))


def _dc_servo() -> AdaptiveLaw:
    """DC servo (4.37), written (4.38) ``b0/(a3 s^3 + a2 s^2 + a1 s)``; printed law (4.53)-(4.55),
    copied from Example 1's (4.35)."""
    a1, a2, a3, b0 = sympy.symbols("a1 a2 a3 b0")
    num = [sympy.Rational("0.042")]
    den = [sympy.Rational("2.424e-8"), sympy.Rational("0.0001755"), sympy.Rational("0.001764"), 0]
    values = {a3: den[0], a2: den[1], a1: den[2], b0: num[0]}
    y, i = _y, _i
    D_453 = y(5) + a3 * y(4) + a2 * y(3) + a1 * y(2) - i(2)
    g_453 = (y(0) - r) * u_n * b0 * y(1) / D_453
    D_435 = y(5) + a3 * y(4) + a2 * y(3) + a1 * y(2) - i(2)
    printed = {"(4.53)": g_453.xreplace(values)}

    def c453(lw):
        return _verdict("(4.53)", "the printed law is the ratio-of-rates rule on the plant (4.37)",
                        lw.along(g_453.xreplace(values) - lw.ratio_rule))

    def c453_general(lw):
        return _verdict("(4.53)", "the printed law is the ratio-of-rates rule for every plant "
                        "of the form (4.38)",
                        on_trajectory(g_453 - lw.ratio_rule, (0, a1, a2, a3), (b0,)))

    def copied(_lw):
        return _verdict("(4.53)", "the printed denominator is Example 1's (4.35) (copied)",
                        D_453 - D_435)

    return law(num, den, printed=printed, checks=(c453, c453_general, copied))


def _lfc() -> AdaptiveLaw:
    """Single-area LFC: (6.35) ``K/(s^3 + b2 s^2 + b1 s + b0)`` with ``U = w1 u1 + w2 u2`` (6.34),
    cost ``Delta f^2/2`` ((6.37)'s integrand, reference 0), printed law (6.39)."""
    K, b0, b1, b2, sigma = sympy.symbols("K b0 b1 b2 sigma", positive=True)
    y = _y
    D = (y(4) + b2 * y(3) + b1 * y(2) + b0 * y(1)) / (K * y(1))
    g_639 = u_n * y(0) / D
    printed = {"(6.39)": g_639}

    def c639(lw):
        return _verdict("(6.39)", "the printed law is the ratio-of-rates rule",
                        lw.along(g_639 - lw.ratio_rule))

    def c635(lw):
        # (6.35) drops 1/sigma: the law is printed with the gain K on the plant K/sigma / den
        true = law([K / sigma], [1, b2, b1, b0], reference=sympy.Integer(0))
        ratio = sympy.cancel(true.along(g_639) / true.along(true.ratio_rule))
        return Verdict("(6.35)", "the law printed with (6.35)'s gain K is the rule on the "
                       "plant K/sigma/(s^3+b2 s^2+b1 s+b0) (6.13)", sympy.cancel(ratio - 1) == 0,
                       f"printed/true = {ratio}")

    return law([K], [1, b2, b1, b0], reference=sympy.Integer(0), printed=printed,
               checks=(c639, c635))


@dataclass(frozen=True)
class CartPendulumLaw:
    """The CIPS law (5.149)-(5.161): plant input ``i`` (force ``Ka i``), outputs ``th`` (theta)
    and ``x``; cost ``e_inst = th^2 + x^2`` ((5.152)'s integrand).

    ``du_dth`` = the ratio of rates ``(di/dt)/(dth/dt)`` derived from (5.149)-(5.150);
    ``printed`` = (5.157)-(5.159) as printed; ``gradient`` = (5.160) with the derived rates.
    """

    input_of_theta: sympy.Expr
    du_dth: sympy.Expr
    dth_dx: sympy.Expr
    gradient: sympy.Expr
    ratio_rule: sympy.Expr
    printed: dict
    _checks: tuple

    def compare(self) -> list[Verdict]:
        """The verdicts of the printed cart-pendulum laws (5.147)-(5.161) against the derived
        ones."""
        return [c() for c in self._checks]


def _cart_pendulum() -> CartPendulumLaw:
    Mc, m, l, g, J, Ka = sympy.symbols("M_c m l g J K_a", positive=True)
    sigma = J + m * l**2                         # as defined in Section 5.2
    psi = J * (Mc + m) + Mc * m * l**2
    sg = ("th", "x", "i")

    def th(k):
        return sig("th", k)

    def x(k):
        return sig("x", k)

    def i(k):
        return sig("i", k)

    eq149 = (Mc + m) * x(2) + m * l * th(2) - Ka * i(0)         # (5.149), force Ka i
    eq150 = sigma * th(2) - m * g * l * th(0) + m * l * x(2)     # (5.150)
    x2 = sympy.solve(eq150, x(2))[0]
    i_of_th = sympy.expand(sympy.solve(eq149.xreplace({x(2): x2}), i(0))[0])   # (5.157)
    du_dth = sympy.cancel(time_derivative(i_of_th, sg) / th(1))               # (5.158)
    th3 = sympy.solve(time_derivative(eq150, sg), th(3))[0]
    # (5.159): dth/dx as a ratio of rates on trajectories of (5.150)
    dth_dx = th(1) / x(1)
    e_inst = th(0) ** 2 + x(0) ** 2
    di = time_derivative(i_of_th, sg)
    gradient = u_n * (2 * th(0) / du_dth + 2 * x(0) / (du_dth * dth_dx))     # (5.160)
    ratio_rule = u_n * time_derivative(e_inst, sg) / di
    p157 = (Mc + m) * g * th(0) - (sigma / (m * l)) * th(2)
    p158 = (Mc + m) * g - (sigma / (m * l)) * th(3) / th(1)
    p159 = (sigma * th(3) + m * l * x(3)) / (m * g * l * x(1))
    p160 = u_n * (2 * th(0) / p158 + 2 * x(0) / (p158 * p159))
    corrected158 = ((Mc + m) * g - (psi / (m * l)) * th(3) / th(1)) / Ka
    printed = {"(5.157)": p157, "(5.158)": p158, "(5.159)": p159, "(5.160)": p160}

    checks = (
        lambda: _verdict("(5.157)", "the printed input-to-angle relation follows from "
                         "(5.149)-(5.150)", p157 - i_of_th),
        lambda: _verdict("(5.158)", "the printed du/dtheta is the ratio of rates", p158 - du_dth),
        lambda: _verdict("(5.158)", "with psi/(m l), psi = J(Mc+m) + Mc m l^2, and 1/Ka it is",
                         corrected158 - du_dth),
        lambda: _verdict("(5.159)", "the printed dtheta/dx is the ratio of rates on "
                         "trajectories of (5.150)", (p159 - dth_dx).xreplace({th(3): th3})),
        lambda: _verdict("(5.160)", "(5.160) with the derived rates is the ratio-of-rates rule",
                         gradient - ratio_rule),
        lambda: _verdict("(5.160)", "(5.160) as printed is the ratio-of-rates rule on "
                         "trajectories", (p160 - ratio_rule).xreplace({th(3): th3})),
    )
    return CartPendulumLaw(i_of_th, du_dth, dth_dx, gradient, ratio_rule, printed, checks)


_THESIS = {
    "flexible-arm": _flexible_arm,
    "dc-servo": _dc_servo,
    "cart-pendulum": _cart_pendulum,
    "lfc": _lfc,
}


@verified_by(
    "tests/test_adaptive_law.py::test_cart_pendulum_numeric",
    equations=("4.15", "4.35", "4.37", "4.53", "5.147", "5.148", "5.149", "5.150", "5.151",
               "5.152", "5.153", "5.154", "5.155", "5.156", "5.157", "5.158", "5.159", "5.160",
               "5.161", "6.34", "6.35", "6.36", "6.37", "6.38", "6.39"),
)
@cache
def thesis_law(name: str):
    """One of the thesis's four laws: ``flexible-arm`` (4.15)/(4.35), ``dc-servo``
    (4.37)/(4.53), ``cart-pendulum`` (5.147)-(5.161), ``lfc`` (6.34)-(6.39).

    Parameters
    ----------
    name : str
        ``"flexible-arm"``, ``"dc-servo"``, ``"cart-pendulum"`` or ``"lfc"``.
    """
    try:
        return _THESIS[name]()
    except KeyError:
        raise InputError(f"unknown thesis law {name!r} (one of: {', '.join(_THESIS)})") from None


@not_derivation("all four thesis laws by name: a dictionary of thesis_law")
def thesis_laws() -> dict:
    """All four thesis laws by name."""
    return {name: thesis_law(name) for name in _THESIS}
