"""Tuning-rule formulas as SymPy expressions, built from the rule data (``numeric/rules/*.toml``).

A rule term (``K_p``, ``T_i``, ``T_d`` ... of Tables 2.1-2.5, (2.20), SIMC) is stored as data:
a *form* name from :data:`FORMS` plus its constants, e.g. ``{form = "c/K*(T/L+d)", c = 1.35,
d = 0.185}`` for Table 2.3's ``1.35/G_p (tau/tau_d + 0.185)``.  Forms are looked up in a fixed
table of builders (no ``eval``/``sympify`` of strings), so the data cannot run code.

:func:`match_constants` is the algebra that regenerates the printed constants: it rewrites a
cited rule (e.g. Cohen-Coon 1953, ``T/(K L) (4/3 + R/4)``) into the shape the thesis prints
(``c/K (T/L + d)``) by equating the numerator of the difference to zero coefficient-wise in
``T`` and ``L`` and solving for the constants.

Symbols (thesis vocabulary): FOPDT ``K e^{-Ls}/(Ts+1)`` (2.4)/(2.8) with ``a = K L/T``
(Tables 2.4/2.5) and ``R = L/T``; the critical gain/period ``K_c, T_c`` of ZN method 2
(Table 2.2); the IMC plant (2.9) ``(a0 s + a1)/(b0 s^2 + b1 s + b2)`` with filter constant
``lambda``; Skogestad's SOPDT ``k e^{-theta s}/((tau1 s+1)(tau2 s+1))`` with ``tau_c``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from derive.checks import not_derivation, study, verified_by
from derive.errors import InputError

# --- plant symbols ---------------------------------------------------------------------------
__all__ = ["FORMS", "PLANT_SYMBOLS", "Form", "build", "constant", "match_constants", "render",
           "template"]

K = sp.Symbol("K", real=True, nonzero=True)
T = sp.Symbol("T", positive=True)
L = sp.Symbol("L", positive=True)
Kc = sp.Symbol("K_c", positive=True)
Tc = sp.Symbol("T_c", positive=True)
a0, a1, b0, b1, b2 = sp.symbols("a0 a1 b0 b1 b2", real=True)
lam = sp.Symbol("lambda", positive=True)
k = sp.Symbol("k", real=True, nonzero=True)
theta = sp.Symbol("theta", nonnegative=True)
tau1 = sp.Symbol("tau1", positive=True)
tau2 = sp.Symbol("tau2", nonnegative=True)
tau_c = sp.Symbol("tau_c", positive=True)

#: plant parameter name (as used by ``numeric.tuning.evaluate``) -> SymPy symbol
PLANT_SYMBOLS: dict[str, sp.Symbol] = {
    "K": K, "T": T, "L": L, "Kc": Kc, "Tc": Tc,
    "a0": a0, "a1": a1, "b0": b0, "b1": b1, "b2": b2, "lam": lam,
    "k": k, "theta": theta, "tau1": tau1, "tau2": tau2, "tau_c": tau_c,
}


@not_derivation("reads one rule constant from the data")
def constant(value) -> sp.Expr:
    """A rule constant from the data: int, float (read as the decimal it prints), ``"p/q"``,
    ``"inf"`` or the name of a plant symbol (IMC numerators ``"b1"``/``"b2"``).

    Parameters
    ----------
    value : int, float or str
        The constant as the rule file gives it.

    Examples
    --------
    >>> constant(0.185), constant("1/3")
    (37/200, 1/3)
    """
    if isinstance(value, bool):
        raise InputError(f"rule constant {value!r} is not a number")
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        return sp.Rational(repr(value))
    if isinstance(value, str):
        text = value.strip()
        if text in PLANT_SYMBOLS:
            return PLANT_SYMBOLS[text]
        if text == "inf":
            return sp.oo
        try:
            f = Fraction(text)
        except (ValueError, ZeroDivisionError) as exc:
            raise InputError(f"rule constant {value!r} is not a number or p/q") from exc
        return sp.Rational(f.numerator, f.denominator)
    raise InputError(f"rule constant {value!r} is not a number")


@dataclass(frozen=True)
class Form:
    """One term shape: its constant names, a SymPy builder and a plain-text template."""

    name: str
    constants: tuple[str, ...]
    build: Callable[[Mapping[str, sp.Expr]], sp.Expr]
    text: str  # placeholders {c} ... for constants, {K} {T} {L} {a} {Kc} {Tc} for symbols


def _R() -> sp.Expr:
    return L / T


FORMS: dict[str, Form] = {f.name: f for f in [
    # absent / limits
    Form("inf", (), lambda c: sp.oo, "∞"),
    Form("zero", (), lambda c: sp.Integer(0), "0"),
    Form("none", (), lambda c: sp.nan, "-"),
    # Ziegler-Nichols / CHR, FOPDT (2.4), a = K L / T
    Form("c*T/L", ("c",), lambda c: c["c"] * T / L, "{c}{T}/{L}"),
    Form("c/a", ("c",), lambda c: c["c"] * T / (K * L), "{c!}/{a}"),
    Form("c*Kc/a", ("c",), lambda c: c["c"] * Kc * T / (K * L), "{c}{Kc}/{a}"),
    Form("c*L", ("c",), lambda c: c["c"] * L, "{c}{L}"),
    Form("c*T", ("c",), lambda c: c["c"] * T, "{c}{T}"),
    Form("L/c", ("c",), lambda c: L / c["c"], "{L}/{c!}"),
    # ZN method 2 (critical gain K_c, period T_c)
    Form("c*Kc", ("c",), lambda c: c["c"] * Kc, "{c}{Kc}"),
    Form("c*Tc", ("c",), lambda c: c["c"] * Tc, "{c}{Tc}"),
    Form("Tc/c", ("c",), lambda c: Tc / c["c"], "{Tc}/{c!}"),
    # Cohen-Coon as printed in Table 2.3
    Form("c/K*(T/L+d)", ("c", "d"), lambda c: c["c"] / K * (T / L + c["d"]),
         "{c!}/{K} ({T}/{L} {d+} {L0})"),
    Form("c*L*(T+d*L)/(T+e*L)", ("c", "d", "e"),
         lambda c: c["c"] * L * (T + c["d"] * L) / (T + c["e"] * L),
         "{c}{L} ({T} {d+}{L})/({T} {e+}{L})"),
    Form("c*L*T/(T+e*L)", ("c", "e"), lambda c: c["c"] * L * T / (T + c["e"] * L),
         "{c}{L} {T}/({T} {e+}{L})"),
    # Cohen-Coon 1953, R = L/T
    Form("T/(K*L)*(n0+n1*R)", ("n0", "n1"),
         lambda c: T / (K * L) * (c["n0"] + c["n1"] * _R()),
         "{T}/({K} {L}) ({n0!} {n1+R})"),
    Form("L*(n0+n1*R)/(d0+d1*R)", ("n0", "n1", "d0", "d1"),
         lambda c: L * (c["n0"] + c["n1"] * _R()) / (c["d0"] + c["d1"] * _R()),
         "{L} ({n0!} {n1+R})/({d0!} {d1+R})"),
    # IMC-PID (2.20): x/(a1 lambda - a0), x a plant symbol (b0, b1, b2)
    Form("x/(a1*lam-a0)", ("x",), lambda c: c["x"] / (a1 * lam - a0), "{x!}/(a1 λ - a0)"),
    # SIMC (Skogestad 2003), series form
    Form("tau1/(k*(tau_c+theta))", (), lambda c: tau1 / (k * (tau_c + theta)),
         "τ1/(k (τc + θ))"),
    Form("min(tau1,c*(tau_c+theta))", ("c",), lambda c: sp.Min(tau1, c["c"] * (tau_c + theta)),
         "min(τ1, {c!} (τc + θ))"),
    Form("tau2", (), lambda c: tau2, "τ2"),
]}


@not_derivation(
    "builds the SymPy expression of a rule-table entry (data from numeric/rules/*.toml)"
)
def build(spec: Mapping) -> sp.Expr:
    """SymPy expression of one term ``{form = ..., <constants>}`` (``nan`` for ``"none"``).

    Parameters
    ----------
    spec : mapping
        The term: ``{"form": name, <constants>}``.
    """
    form = FORMS.get(spec.get("form", ""))
    if form is None:
        raise InputError(f"unknown rule form {spec.get('form')!r}")
    extra = set(spec) - {"form", *form.constants}
    missing = [n for n in form.constants if n not in spec]
    if extra or missing:
        raise InputError(f"rule form {form.name!r} takes constants {list(form.constants)}")
    return form.build({n: constant(spec[n]) for n in form.constants})


@not_derivation("a rule form with unknown constants (input of match_constants)")
def template(form_name: str) -> tuple[sp.Expr, dict[str, sp.Symbol]]:
    """The form with unknown constants ``c_<name>`` (for :func:`match_constants`).

    Parameters
    ----------
    form_name : str
        A key of :data:`FORMS`.
    """
    form = FORMS[form_name]
    unknowns = {n: sp.Symbol(f"c_{n}", real=True) for n in form.constants}
    return form.build(unknowns), unknowns


@verified_by(
    study("ch2/rules",
              "the constants rewritten from the cited 1942/1952/1953 rules against the printed "
              "Tables 2.1-2.5 and (2.6)-(2.7)"),
)
def match_constants(expr: sp.Expr, form_name: str, subs: Mapping | None = None) -> dict:
    """Rewrite ``expr`` into the shape ``form_name`` and return its constants (exact).

    The numerator of ``expr - template`` must vanish identically in the plant symbols; its
    coefficients give polynomial equations in the unknown constants, solved by SymPy.
    ``subs`` fixes symbols first (e.g. ``{K: 1}``: Table 2.1 omits the process gain).
    Raises ``ValueError`` if ``expr`` cannot be written in that shape.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    form_name : str
        A key of :data:`FORMS`.
    subs : mapping, optional
        Symbols fixed before matching.
    """
    subs = dict(subs or {})
    tmpl, unknowns = template(form_name)
    e = sp.sympify(expr).subs(subs)
    tmpl = tmpl.subs(subs)
    if not unknowns:
        if sp.simplify(e - tmpl) != 0:
            raise ValueError(f"expression {e} is not of the form {form_name}")
        return {}
    num = sp.numer(sp.together(e - tmpl))
    variables = sorted(num.free_symbols - set(unknowns.values()), key=str)
    eqs = sp.Poly(sp.expand(num), *variables).coeffs() if variables else [num]
    sols = sp.solve(eqs, list(unknowns.values()), dict=True)
    for sol in sols:
        if all(u in sol for u in unknowns.values()) and sp.simplify(
            (e - tmpl).subs(sol)
        ) == 0:
            return {n: sp.nsimplify(sol[u]) for n, u in unknowns.items()}
    raise ValueError(f"expression {e} is not of the form {form_name}")


def _fmt_number(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return repr(value) if isinstance(value, float) else str(value)


@not_derivation("renders a rule term as the thesis prints it (text)")
def render(spec: Mapping, names: Mapping[str, str] | None = None) -> str:
    """Plain-text rendering of a term as the thesis prints it (``1.35/G_p (τ/τ_d + 0.185)``).

    ``names`` maps ``K T L a Kc Tc`` to the symbols a table uses (Table 2.3 writes ``G_p``,
    ``τ``, ``τ_d``).  A coefficient 1 in front of a symbol is dropped (``T/L``).

    Parameters
    ----------
    spec : mapping
        The term: ``{"form": name, <constants>}``.
    names : mapping, optional
        The symbols the table uses for ``K T L a Kc Tc``.
    """
    form = FORMS[spec["form"]]
    sym = {"K": "K", "T": "T", "L": "L", "a": "a", "Kc": "K_c", "Tc": "T_c"}
    sym.update(names or {})
    out = form.text
    for key, val in sym.items():
        out = out.replace("{" + key + "}", val)
    out = out.replace("{L0}", "")
    for n in form.constants:
        v = spec[n]
        txt = _fmt_number(v)
        out = out.replace("{" + n + "!}", txt)
        try:
            val = Fraction(str(v)) if not isinstance(v, bool) else None
        except (ValueError, ZeroDivisionError):
            val = None  # a plant symbol (IMC numerators)
        neg = val is not None and val < 0
        mag = _fmt_number(-v if isinstance(v, (int, float)) else txt.lstrip("-")) if neg else txt
        signed = ("- " if neg else "+ ") + mag
        out = out.replace("{" + n + "+R}", "" if val == 0 else signed + " R")
        out = out.replace("{" + n + "+}", signed + " ")
        out = out.replace("{" + n + "}", "" if val == 1 else txt + " ")
    return " ".join(out.split()).replace("( ", "(").replace(" )", ")")
