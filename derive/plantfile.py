"""The expressions of a plant file (``pidkit plant``): a transfer function ``num(s)/den(s)`` whose
coefficients are polynomials in named physical parameters, and the PID loop built on it.

A plant file (``docs/plant-file.md``, ``../shared/DESIGN.md`` "Plant files") writes e.g. the DC
motor's position transfer function as ``num = "K"``, ``den = "s*((J*s + b)*(L*s + R) + K^2)"``
with ``J, b, K, L, R`` declared under ``[parameters]``.  This module turns that untrusted text
into SymPy polynomials with the project's restricted parser (:mod:`derive.parse`, the
recursive-descent ``_Parser`` over the generators ``s`` and the declared names; no ``eval``,
no ``sympify`` of text), and derives what the analysis needs symbolically:

- :func:`plant_expressions` -> :class:`PlantExpressions` (coefficients in ``s``, highest power
  first, each a polynomial in the parameters with rational coefficients);
- :func:`loop_coefficients`: the PID loop's characteristic polynomial ``s den + num (Kd s^2 +
  Kp s + Ki)`` ((3.19) for any proper plant; :func:`derive.polynomials.pid_loop_polynomial`),
  constant term first, in the parameters;
- :func:`common_factor`: a factor (in ``s``) shared by ``num`` and ``den`` (a hidden mode);
- :func:`check_box`: the plant is proper and of fixed degree over the parameter box (the
  leading coefficient of ``den`` never vanishes there, decided exactly by
  :func:`derive.worst_case.box_extremes`).

Decisions.  Division is only by nonzero constants, as in :func:`derive.parse.parse_poly`: a
rational form such as ``(b/m) s`` is written by multiplying numerator and denominator through
(``den = "m*s^2 + b*s + k"``), so every loop coefficient stays a *polynomial* in the parameters
and the Routh, Bernstein and vertex arguments stay exact.  Parameter names are identifiers
starting with a letter (so no dunder), at most :data:`MAX_NAME_LENGTH` characters, not ``s``,
not a Python keyword and not a name the derivations use for themselves (:data:`RESERVED`: the
Routh array's ``epsilon``, the adaptive law's signals ``r``, ``u_n``, ``w_n``, ``i_rest``,
``y0, y1, ...``, ``i0, i1, ...``).  Only the declared names are accepted in an expression.

SymPy only.  Every error is a one-line :class:`derive.errors.InputError` that starts with the
key it concerns (``plant.num: ...``); :mod:`numeric.plant` adds the file name.
"""

from __future__ import annotations

import keyword
import re
from dataclasses import dataclass

import sympy

from derive import worst_case as dw
from derive.errors import InputError
from derive.parse import MAX_TEXT_LENGTH, _Parser
from derive.polynomials import pid_loop_polynomial
from derive.routh import _tokens

__all__ = [
    "MAX_NAME_LENGTH",
    "MAX_ORDER",
    "MAX_PARAMETERS",
    "RESERVED",
    "PlantExpressions",
    "S",
    "check_box",
    "check_name",
    "common_factor",
    "gain_symbols",
    "loop_coefficients",
    "parse_expression",
    "plant_expressions",
]

S = sympy.Symbol("s")
MAX_PARAMETERS = 32
"""Most parameters one plant file may declare."""
MAX_NAME_LENGTH = 32
MAX_ORDER = 12
"""Highest plant order (degree of ``den`` in ``s``)."""
MAX_PARAMETER_DEGREE = 12
"""Highest degree of a coefficient in one parameter."""

RESERVED = ("s", "epsilon", "r", "u_n", "w_n", "i_rest")
_RESERVED_RE = re.compile(r"^(y|i)[0-9]+$")
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")

# The PID gains as symbols: names no parameter can take (a parameter starts with a letter).
_GAINS = (sympy.Symbol("_Kp"), sympy.Symbol("_Ki"), sympy.Symbol("_Kd"))


def gain_symbols() -> tuple[sympy.Symbol, sympy.Symbol, sympy.Symbol]:
    """``(Kp, Ki, Kd)`` as the symbols the generated code takes (``_Kp, _Ki, _Kd``: a
    parameter name cannot start with ``_``, so they never clash)."""
    return _GAINS


def check_name(name: object, what: str = "parameters") -> str:
    """``name`` if it is an acceptable parameter name, else a one-line :class:`InputError`.

    Parameters
    ----------
    name : object
        The candidate name.
    what : str, optional
        Where the name appears, for the error message.
    """
    if not isinstance(name, str):
        raise InputError(f"{what}: a parameter name must be text, got {type(name).__name__}")
    shown = name if len(name) <= 40 else name[:40] + "..."
    if not _NAME_RE.match(name):
        raise InputError(f"{what}: bad parameter name {shown!r} (a letter, then letters, digits "
                         "or '_')")
    if len(name) > MAX_NAME_LENGTH:
        raise InputError(f"{what}: parameter name {shown!r} is longer than {MAX_NAME_LENGTH} "
                         "characters")
    if keyword.iskeyword(name):
        raise InputError(f"{what}: parameter name {name!r} is a Python keyword; choose another")
    if name in RESERVED or _RESERVED_RE.match(name):
        why = ("the Laplace variable" if name == "s" else
               "the epsilon of the Routh array" if name == "epsilon" else
               "a signal of the adaptive law (4.8)-(4.14)")
        raise InputError(f"{what}: parameter name {name!r} is reserved ({why}); choose another")
    return name


def parse_expression(text: object, names: tuple[str, ...], *, what: str) -> sympy.Poly:
    """``text`` as a polynomial in ``s`` and the parameters ``names`` (a ``sympy.Poly`` over QQ
    in the generators ``(s, *names)``): the grammar and limits of :mod:`derive.parse`, the
    declared names allowed besides ``s``, numbers glued to names (``2K``) refused.

    Parameters
    ----------
    text : object
        The polynomial's text.
    names : tuple of str
        The declared parameter names.
    what : str
        The name of the input in error messages (``"plant.num"``).

    Examples
    --------
    >>> parse_expression("2*K*s + 1", ("K",), what="plant.num")
    Poly(2*s*K + 1, s, K, domain='QQ')
    """
    if not isinstance(text, str):
        raise InputError(f"{what}: expected text (a polynomial in s and the parameters), got "
                         f"{type(text).__name__}")
    if len(text) > MAX_TEXT_LENGTH:
        raise InputError(f"{what} is too long: {len(text)} characters (at most "
                         f"{MAX_TEXT_LENGTH})")
    if not text.strip():
        raise InputError(f"{what} is empty")
    gens = (S, *(sympy.Symbol(n) for n in names))
    try:
        tokens = _tokens(text, tuple(str(g) for g in gens), what)
    except InputError as exc:
        msg = str(exc)
        if "unknown name" in msg and "the only names allowed" in msg:
            msg = msg[: msg.index(" (the only names")]
            declared = ", ".join(names) if names else "none"
            raise InputError(f"{msg} (not a declared parameter; declared: {declared})") from None
        raise
    return _Parser(tokens, gens, what).parse()


@dataclass(frozen=True)
class PlantExpressions:
    """``num(s)/den(s)`` with coefficients polynomial in the parameters.

    ``num``/``den``: coefficients in ``s``, highest power first (SymPy expressions in
    ``symbols``, rational coefficients), leading coefficients not identically zero;
    ``names``/``symbols``: the declared parameters in declaration order; ``used``: the names
    that occur.  ``num_text``/``den_text``: the expressions as written."""

    names: tuple[str, ...]
    symbols: tuple[sympy.Symbol, ...]
    num: tuple[sympy.Expr, ...]
    den: tuple[sympy.Expr, ...]
    num_text: str
    den_text: str

    @property
    def used(self) -> frozenset[str]:
        free = set()
        for c in self.num + self.den:
            free |= {str(x) for x in c.free_symbols}
        return frozenset(free)

    @property
    def order(self) -> int:
        """The degree of ``den`` in ``s`` (generic: its leading coefficient may still vanish
        at some parameter values; :func:`check_box` rules that out over the box)."""
        return len(self.den) - 1

    def symbol(self, name: str) -> sympy.Symbol:
        """The SymPy symbol of parameter ``name``.

        Parameters
        ----------
        name : str
            A declared parameter name.
        """
        return self.symbols[self.names.index(name)]

    def num_expr(self) -> sympy.Expr:
        """The numerator as an expression in ``s`` and the parameters."""
        return _expr(self.num)

    def den_expr(self) -> sympy.Expr:
        """The denominator as an expression in ``s`` and the parameters."""
        return _expr(self.den)

    def substituted(self, values: dict) -> tuple[list[sympy.Expr], list[sympy.Expr]]:
        """``(num, den)`` coefficients (highest first) with ``values`` ``{name: number}``
        substituted exactly (leading zeros kept: the caller checks the degrees).

        Parameters
        ----------
        values : dict
            ``{name: number}`` for the parameters.

        Examples
        --------
        >>> pe = plant_expressions("K", "J*s^2 + s", ("K", "J"))
        >>> pe.substituted({"K": 2, "J": 1})
        ([2], [1, 1, 0])
        """
        sub = {self.symbol(k): sympy.Rational(v) for k, v in values.items()}
        return ([sympy.expand(c.xreplace(sub)) for c in self.num],
                [sympy.expand(c.xreplace(sub)) for c in self.den])


def _expr(coeffs) -> sympy.Expr:
    n = len(coeffs) - 1
    return sympy.Add(*(c * S ** (n - k) for k, c in enumerate(coeffs)))


def _coeffs_in_s(p: sympy.Poly) -> list[sympy.Expr]:
    """Coefficients in ``s`` (highest first) of a Poly in ``(s, params...)``."""
    q = sympy.Poly(p.as_expr(), S)
    return [sympy.expand(c) for c in q.all_coeffs()]


def plant_expressions(num_text: object, den_text: object, names, *,
                      max_order: int = MAX_ORDER) -> PlantExpressions:
    """Parse the plant ``num/den`` of a plant file.

    ``names``: the declared parameter names (validated by :func:`check_name`).  Raises
    :class:`InputError` (``plant.num: ...`` / ``plant.den: ...``) for a grammar error, an
    undeclared name, a zero numerator, a denominator without ``s`` (order 0), an order above
    ``max_order``, a coefficient of degree above :data:`MAX_PARAMETER_DEGREE` in a parameter,
    and a numerator of higher degree in ``s`` than the denominator (improper for every value of
    the parameters: its leading coefficient would have to vanish identically).

    Parameters
    ----------
    num_text, den_text : object
        The numerator and denominator texts, polynomials in ``s`` and the parameters.
    names : iterable of str
        The declared parameter names.
    max_order : int, optional
        The largest denominator degree in ``s``.

    Returns
    -------
    PlantExpressions

    Examples
    --------
    >>> pe = plant_expressions("K", "J*s^2 + s", ("K", "J"))
    >>> pe.num_expr(), pe.den_expr()
    (K, J*s**2 + s)
    """
    names = tuple(names)
    if len(names) > MAX_PARAMETERS:
        raise InputError(f"parameters: {len(names)} parameters declared (at most "
                         f"{MAX_PARAMETERS})")
    for n in names:
        check_name(n)
    if len(set(names)) != len(names):
        raise InputError("parameters: a name is declared twice")
    pn = parse_expression(num_text, names, what="plant.num")
    pd = parse_expression(den_text, names, what="plant.den")
    if pn.is_zero:
        raise InputError("plant.num: zero gain (the numerator is the zero polynomial)")
    if pd.is_zero:
        raise InputError("plant.den: the denominator is the zero polynomial")
    if pd.degree(S) < 1:
        raise InputError("plant.den: the denominator does not contain s (order 0): a plant "
                         "needs at least one pole")
    if pd.degree(S) > max_order:
        raise InputError(f"plant.den: order {pd.degree(S)} exceeds the limit of {max_order}")
    if pn.degree(S) > pd.degree(S):
        raise InputError(f"plant.num: improper plant: the numerator has degree {pn.degree(S)} "
                         f"in s, the denominator {pd.degree(S)}")
    gens = pn.gens
    for which, p in (("plant.num", pn), ("plant.den", pd)):
        for g in gens[1:]:
            if p.degree(g) > MAX_PARAMETER_DEGREE:
                raise InputError(f"{which}: degree {p.degree(g)} in {g} (at most "
                                 f"{MAX_PARAMETER_DEGREE})")
    return PlantExpressions(names, tuple(gens[1:]), tuple(_coeffs_in_s(pn)),
                            tuple(_coeffs_in_s(pd)), num_text, den_text)


def common_factor(pe: PlantExpressions) -> sympy.Expr:
    """The greatest common divisor of ``num`` and ``den`` (as polynomials in ``s`` and the
    parameters) that contains ``s``, or ``1``: a pole-zero cancellation the loop polynomial
    keeps as a closed-loop pole whatever the PID (a hidden mode).

    Parameters
    ----------
    pe : PlantExpressions
        The plant.
    """
    g = sympy.gcd(sympy.Poly(pe.num_expr(), S, *pe.symbols),
                  sympy.Poly(pe.den_expr(), S, *pe.symbols))
    if g.degree(S) < 1:
        return sympy.Integer(1)
    return sympy.factor(g.as_expr())


def loop_coefficients(pe: PlantExpressions, Kp=None, Ki=None, Kd=None) -> list[sympy.Expr]:
    """The PID loop's characteristic polynomial ``s den + num (Kd s^2 + Kp s + Ki)`` (3.19),
    coefficients **constant term first**, polynomials in the parameters; a gain left ``None``
    is the symbol of :func:`gain_symbols`.

    Parameters
    ----------
    pe : PlantExpressions
        The plant.
    Kp, Ki, Kd : number or sympy.Expr, optional
        The PID gains (symbols when ``None``).
    """
    gains = [g if v is None else v for g, v in zip(_GAINS, (Kp, Ki, Kd), strict=True)]
    poly = pid_loop_polynomial(list(pe.num), list(pe.den), *gains, s=S)
    return [sympy.expand(c) for c in reversed(poly.all_coeffs())]


def check_box(pe: PlantExpressions, nominal: dict, box: dict) -> None:
    """The plant is proper with a denominator of constant degree at every point of the box.

    ``nominal``: ``{name: exact number}`` for every declared parameter; ``box``: ``{name: (lo,
    hi)}`` for the uncertain ones (the others sit at nominal).  The leading coefficient of
    ``den`` must not vanish anywhere in the box (else the order drops and the plant may become
    improper there): decided by its exact range (:func:`derive.worst_case.box_extremes`); a
    range known only as an enclosure that contains 0 is refused too ("may vanish").  Raises
    :class:`InputError` (``plant.den: ...``, ``plant.num: ...``).

    Parameters
    ----------
    pe : PlantExpressions
        The plant.
    nominal : dict
        ``{name: exact number}`` for every declared parameter.
    box : dict
        ``{name: (lo, hi)}`` for the uncertain parameters.
    """
    sym_box = {}
    for name in pe.names:
        x = pe.symbol(name)
        lo, hi = box.get(name, (nominal[name], nominal[name]))
        sym_box[x] = (sympy.Rational(lo), sympy.Rational(hi))
    num_nom, den_nom = pe.substituted(nominal)
    if den_nom[0] == 0:
        raise InputError(f"plant.den: the leading coefficient {pe.den[0]} of s^{pe.order} is 0 "
                         "at the nominal parameters (the order drops)")
    if all(c == 0 for c in num_nom):
        raise InputError("plant.num: zero gain: the numerator is 0 at the nominal parameters")
    lead = pe.den[0]
    ex = dw.box_extremes(lead, sym_box)
    lo, hi = sympy.N(ex.lower, 30), sympy.N(ex.upper, 30)
    if lo <= 0 <= hi:
        if ex.exact:
            where = f" (its range over the box is [{float(lo):.6g}, {float(hi):.6g}])"
        else:
            where = f" (it may: its enclosure over the box is [{float(lo):.6g}, {float(hi):.6g}])"
        raise InputError(f"plant.den: the leading coefficient {lead} of s^{pe.order} vanishes "
                         f"in the parameter box{where}: the order drops and the plant can be "
                         "improper there; narrow the intervals")
