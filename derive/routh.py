"""Routh array (epsilon method, auxiliary polynomial), exact root counts, Krishnamurthi's
corollary and the exact one-parameter Hurwitz set (thesis Section 5.4, (5.22)-(5.30)).

The thesis writes the cart-inverted-pendulum loop as ``p5 s^5 + ... + p0`` (5.22)-(5.23), builds
its Routh array (5.24)-(5.25) and applies Krishnamurthi's corollary [161]: the *test function*,
the first entry of the ``s^1`` row, vanishes exactly when a pair of imaginary roots exists, so
setting it to zero gives the marginal (critical) parameter values (5.26)-(5.30).  The correct
``s^1``-row condition is ``p2 Θ Γ − p4 Γ^2 − p0 Θ^2 ≥ 0`` (ERRATA, Chapter 5).

This module is our own: SymPy 1.14 (the pinned version) and python-control have no symbolic
Routh array with the special-case rules (newer SymPy's ``RouthHurwitz`` divides at every entry,
not fraction-free, and gives no exact root counts when roots lie on the imaginary axis), and
none gives the exact parameter set of a one-parameter family.

* :func:`routh_array` — the array of a polynomial with symbolic or numeric coefficients.  A zero
  pivot (first entry of a row zero, the row not all zero) is replaced by a positive symbol ε and
  signs are read in the limit ε → 0+ (the sign of the lowest-order term in ε).  An all-zero row
  is replaced by the derivative of the auxiliary polynomial built from the row above
  (``symmetric_roots``).  "Zero" means *identically* zero as a rational function of the
  symbols.  The array is built fraction-free (Bareiss-style exact divisions by the pivot two
  rows up, see :func:`_build`): no polynomial gcd while building, so a quartic in 24 symbols
  takes well under a second instead of minutes; the entries returned are the standard ones.
* :func:`root_counts` — exact numbers of right-half-plane, left-half-plane and imaginary-axis
  roots (with multiplicity) of a polynomial with rational coefficients, also when the epsilon
  method fails (roots on the imaginary axis or mirrored pairs): ``gcd(p(s), p(-s))`` is split
  off and counted exactly, the quotient by its array.
* :func:`critical_values` — Krishnamurthi's corollary: the real roots of the numerator of the
  ``s^1``-row entry, exact (rationals, radicals, ``CRootOf``).
* :func:`hurwitz_intervals` — the exact set of parameter values for which the polynomial is
  Hurwitz: the real roots of the numerators and denominators of the first column (and of the
  leading coefficient) are isolated exactly (``Poly.intervals`` + refinement, no grid) and the
  sign pattern is tested at a rational point of each open interval between consecutive roots.
  The first-column entries are ``r_{k+1} = Δ_k/Δ_{k-1}`` (Hurwitz determinants), which is why
  every root of a denominator is also a root of a numerator (see the function).
* :func:`routh_analysis` — all of the above from one array computation (the CLI uses it); these
  three take the polynomial, its text, or a plant with ``pid=(Kp, Ki, Kd)`` (its PID loop).
* :func:`parse_param_poly` — a safe parser for a polynomial in ``s`` with one parameter (the
  restricted parser :mod:`derive.parse` accepts one variable only).

Every sign is decided exactly (rational arithmetic, exact root isolation, SymPy's
accuracy-tracked ``evalf`` for irrational constants, minimal polynomials for a zero test) or
refused with :class:`InputError` (:func:`_numeric_sign`); no ``bool()`` of a SymPy relational.

SymPy only.
"""

from __future__ import annotations

import heapq
import keyword
import numbers
import re
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import pairwise
from typing import Any

import sympy
from sympy.core.mul import _mulsort
from sympy.polys.polyutils import dict_from_expr
from sympy.polys.rings import PolyRing

from derive.checks import not_derivation, verified_by
from derive.errors import InputError
from derive.parse import MAX_DEGREE, MAX_TEXT_LENGTH, _Parser, _tokenize

__all__ = [
    "RouthAnalysis",
    "RouthArray",
    "RootCounts",
    "critical_values",
    "hurwitz_intervals",
    "parse_param_poly",
    "root_counts",
    "routh_analysis",
    "routh_array",
    "test_function",
]

EPSILON = sympy.Symbol("epsilon", positive=True)
"""The positive symbol that replaces a zero pivot (the epsilon method)."""

S = sympy.Symbol("s")


# --------------------------------------------------------------------------------------------
# coefficients


def _exact(c: Any, real: bool = True) -> sympy.Expr:
    """A SymPy expression for a coefficient; floats become their exact binary rationals.
    ``real=False`` skips the test that the value is real (a whole polynomial in ``s``)."""
    if isinstance(c, bool):
        raise InputError("a polynomial coefficient must be a number or an expression, not a bool")
    if isinstance(c, Fraction):
        return sympy.Rational(c.numerator, c.denominator)
    if isinstance(c, float):
        if c != c or c in (float("inf"), float("-inf")):
            raise InputError(f"polynomial coefficients must be finite, got {c}")
        return sympy.Rational(c)
    if isinstance(c, int):
        return sympy.Integer(c)
    if isinstance(c, str):
        raise InputError(
            "text coefficients are not accepted (no sympify of raw text): pass numbers or SymPy "
            "expressions, or parse the text with parse_param_poly"
        )
    if isinstance(c, sympy.Basic):
        expr = c
    elif isinstance(c, numbers.Number):  # numpy scalars and other number types
        if isinstance(c, numbers.Integral):
            expr = sympy.Integer(int(c))
        elif isinstance(c, numbers.Real):
            return _exact(float(c))
        else:
            raise InputError(f"polynomial coefficients must be real, got {c!r}")
    else:
        raise InputError(f"expected a number or a SymPy expression, got {type(c).__name__}")
    if expr.has(sympy.Float):
        expr = expr.xreplace({f: sympy.Rational(f) for f in expr.atoms(sympy.Float)})
    if expr.has(sympy.oo, -sympy.oo, sympy.zoo, sympy.nan):
        raise InputError(f"polynomial coefficients must be finite, got {expr}")
    if real and (expr.is_real is False or (expr.is_number and not expr.is_extended_real)):
        raise InputError(f"polynomial coefficients must be real, got {expr}")
    return expr


def _coefficients(poly: Any, s: sympy.Symbol | None) -> tuple[list[sympy.Expr], sympy.Symbol]:
    """Coefficients (highest power first, leading identically-zero ones stripped) and ``s``."""
    if isinstance(poly, sympy.Poly):
        s = poly.gens[0] if s is None else s
        if s not in poly.gens:
            raise InputError(f"{s} is not a generator of the polynomial")
        coeffs = sympy.Poly(poly.as_expr(), s).all_coeffs()
    elif isinstance(poly, (list, tuple)):
        coeffs = [_exact(c) for c in poly]
        s = S if s is None else s
    elif isinstance(poly, sympy.Basic):
        s = S if s is None else s
        expr = _exact(poly, real=False)  # each coefficient is checked below
        try:
            terms, _gens = dict_from_expr(expr, gens=(s,))  # expands; no coefficient domain
        except sympy.PolynomialError as exc:
            raise InputError(f"not a polynomial in {s}: {exc}") from None
        top = max(m for (m,) in terms) if terms else 0
        coeffs = [terms.get((k,), sympy.Integer(0)) for k in range(top, -1, -1)]
    else:
        raise InputError(f"expected a coefficient list, a Poly or an expression, got {poly!r}")
    coeffs = [_exact(c) for c in coeffs]
    for c in coeffs:
        if s in c.free_symbols:
            raise InputError(f"coefficient {c} depends on {s}")
    coeffs = [_cancel(c) for c in coeffs]
    while coeffs and (coeffs[0] == 0 or (coeffs[0].is_number and not coeffs[0].is_Rational
                                         and _numeric_sign(coeffs[0]) == 0)):
        coeffs.pop(0)
    if not coeffs:
        raise InputError("the zero polynomial has no Routh array")
    return coeffs, s


def _cancel(c: sympy.Expr) -> sympy.Expr:
    """``sympy.cancel(c)``: the same result, without the ``factor_terms``/``signsimp`` pass that
    ``cancel`` makes on an expression first (most of its time on a sum of many terms): the
    numerator and denominator are cancelled as a pair."""
    if c.is_Number:
        return c
    try:
        coef, num, den = sympy.cancel(c.as_numer_denom())
    except sympy.PolynomialError:
        return sympy.cancel(c)
    return coef * (num / den)


# --------------------------------------------------------------------------------------------
# the array


def _power_label(k: int) -> str:
    return f"s^{k}"


@dataclass
class RouthArray:
    """The Routh array of ``coeffs`` (highest power first), rows ``s^n .. s^0``.

    ``rows[i]`` belongs to the power ``powers[i] = n - i`` and holds the entries as used by the
    algorithm (a zero pivot replaced by :data:`EPSILON`, an all-zero row replaced by the
    derivative of the auxiliary polynomial).  ``events`` lists, in order, where a special rule
    was applied: ``{"rule": "epsilon", "power": k}`` or ``{"rule": "auxiliary", "power": k,
    "auxiliary": "<A(s)>"}`` (``A`` built from the row of ``s^(k+1)``).  ``lowest_terms`` is
    False when some very large many-symbol entry was left as a fraction-free numerator over its
    pivot factors (see :data:`GCD_TERMS`); the values are exact either way.

    The first-column sign changes count the right-half-plane roots only when the polynomial has
    no roots symmetric about the origin (no imaginary-axis roots, no pairs ``r, -r``): there the
    epsilon method can miscount.  :meth:`root_counts` counts exactly in every case.
    """

    coeffs: list[sympy.Expr]
    s: sympy.Symbol
    eps: sympy.Symbol
    rows: list[list[sympy.Expr]]
    events: list[dict] = field(default_factory=list)
    auxiliary_polynomials: list[sympy.Expr] = field(default_factory=list)
    lowest_terms: bool = True

    @property
    def degree(self) -> int:
        return len(self.coeffs) - 1

    @property
    def powers(self) -> list[int]:
        return list(range(self.degree, -1, -1))

    @property
    def first_column(self) -> list[sympy.Expr]:
        """First entry of every row, ``s^n`` first (may contain ε)."""
        return [row[0] for row in self.rows]

    @property
    def symmetric_roots(self) -> bool:
        """True when an all-zero row occurred (the auxiliary rule): then roots symmetric about
        the origin exist.  False does not exclude them (a zero pivot can hide them, e.g.
        ``(s + 1)(s^2 + 1)(s^2 - s + 3)``): :meth:`root_counts` decides exactly."""
        return bool(self.auxiliary_polynomials)

    @property
    def imaginary_axis_roots(self) -> bool:
        """True when the polynomial has a root on the imaginary axis (0 included), decided
        exactly by :meth:`root_counts`; rational coefficients only (:class:`InputError`
        otherwise: symbolically it is a condition, not a fact)."""
        return self.root_counts().imaginary_axis > 0

    def root_counts(self) -> RootCounts:
        """Exact numbers of roots in the right/left half plane and on the imaginary axis
        (:func:`root_counts`); rational coefficients only."""
        return root_counts(self.coeffs, self.s, eps=self.eps)

    @property
    def uses_epsilon(self) -> bool:
        return any(e["rule"] == "epsilon" for e in self.events)

    @property
    def regular(self) -> bool:
        """True when no special rule was needed."""
        return not self.events

    def row(self, power: int) -> list[sympy.Expr]:
        """The row of ``s^power``.

        Parameters
        ----------
        power : int
            The power ``k`` of the row's ``s^k`` (0 .. degree).

        Returns
        -------
        list of sympy.Expr
        """
        if not 0 <= power <= self.degree:
            raise InputError(f"no row s^{power} in a degree-{self.degree} array")
        return self.rows[self.degree - power]

    @property
    def test_function(self) -> sympy.Expr:
        """Krishnamurthi's test function: the first entry of the ``s^1`` row (5.26)."""
        return self.row(1)[0]

    def first_column_signs(self, subs: dict | None = None) -> list[int]:
        """Signs (+1, -1, 0) of the first column in the limit ε → 0+.

        With ``subs`` the *polynomial* is substituted first and its array recomputed (a
        substitution can create zero pivots the symbolic array does not have).  Raises
        :class:`InputError` when a sign depends on a remaining symbol.

        Parameters
        ----------
        subs : dict, optional
            Values for the coefficients' symbols ({symbol: value}).

        Returns
        -------
        list of int
            One sign per row, ``s^n`` first.
        """
        if subs:
            return self.substituted(subs).first_column_signs()
        return [_limit_sign(c, self.eps) for c in self.first_column]

    def substituted(self, subs: dict) -> RouthArray:
        """The array of the polynomial after the substitution ``subs`` (exact: floats become
        rationals).

        Parameters
        ----------
        subs : dict
            Values for the coefficients' symbols ({symbol: value}).

        Returns
        -------
        RouthArray
        """
        subs = {_symbol(k): _exact(v) for k, v in subs.items()}
        coeffs = [sympy.cancel(c.subs(subs)) for c in self.coeffs]
        return routh_array(coeffs, s=self.s, eps=self.eps)

    def sign_changes(self, subs: dict | None = None) -> int:
        """Number of sign changes in the first column (ε → 0+).  Numeric coefficients, or a
        substitution ``subs`` making them numeric.

        This is the number of right-half-plane roots when ``gcd(p(s), p(-s))`` is constant (no
        roots symmetric about the origin, none on the imaginary axis), not in general: for
        ``(s + 1)(s^2 + 1)(s^2 - s + 3)`` the epsilon method gives 4 sign changes for 2 such
        roots.  :meth:`root_counts` is exact for every polynomial.

        Parameters
        ----------
        subs : dict, optional
            Values for the coefficients' symbols ({symbol: value}).

        Returns
        -------
        int
        """
        signs = self.first_column_signs(subs)
        if 0 in signs:  # pragma: no cover - pivots are never zero after the rules
            raise InputError("a first-column entry is zero in the limit")
        return sum(1 for a, b in pairwise(signs) if a != b)

    def is_hurwitz(self, subs: dict | None = None) -> bool:
        """True when every root is in the open left half plane (regular array, no sign change).

        Parameters
        ----------
        subs : dict, optional
            Values for the coefficients' symbols ({symbol: value}).

        Returns
        -------
        bool
        """
        arr = self.substituted(subs) if subs else self
        if not arr.regular:
            return False
        signs = arr.first_column_signs()
        return all(x == signs[0] for x in signs)

    def to_json(self) -> dict:
        """The array as a JSON-ready dict (first column and rows as strings, the events)."""
        return {
            "degree": self.degree,
            "first_column": [str(c) for c in self.first_column],
            "rows": {
                _power_label(k): [str(c) for c in r]
                for k, r in zip(self.powers, self.rows, strict=True)
            },
            "events": list(self.events),
            "symmetric_roots": self.symmetric_roots,
            "lowest_terms": self.lowest_terms,
        }


def _symbol(key: Any) -> sympy.Symbol:
    """A substitution key: a Symbol, or a plain name (never sympified text)."""
    if isinstance(key, sympy.Symbol):
        return key
    if isinstance(key, str) and _IDENT_RE.match(key):
        return sympy.Symbol(key)
    raise InputError(f"a substitution key must be a symbol or a plain name, got {key!r}")


def _limit_sign(c: sympy.Expr, eps: sympy.Symbol) -> int:
    """Sign of ``c`` for small ``eps > 0``: the sign of the lowest-order term in ``eps`` (of
    numerator and denominator; a coefficient that is zero without being structurally zero, an
    irrational constant, is skipped)."""
    c = _cancel(c)
    num, den = sympy.fraction(c)
    sign = 1
    for part in (num, den):
        coeffs = ([v for _m, v in reversed(sympy.Poly(part, eps).terms())]
                  if eps in part.free_symbols else [part])
        part_sign = 0
        for v in coeffs:  # lowest power of eps first
            if v.free_symbols:
                names = sorted(map(str, v.free_symbols))
                raise InputError(f"the sign of {c} depends on {names}")
            part_sign = _numeric_sign(v)
            if part_sign:
                break
        sign *= part_sign
    return sign


def _numeric_sign(v: sympy.Expr) -> int:
    """The sign of a real constant, decided exactly or not at all (never ``bool()`` of a
    relational SymPy cannot decide).

    Rationals directly; otherwise ``evalf`` with ``strict=True`` (SymPy's accuracy tracking: a
    result is returned only when its requested relative accuracy is reached, so its sign is the
    sign of ``v``), at up to ``_MAX_DIGITS`` digits of working precision.  A value numerics cannot
    tell from zero is zero exactly when its minimal polynomial is ``x`` (algebraic numbers);
    anything else that close to zero raises :class:`InputError`.
    """
    v = sympy.sympify(v)
    if v.is_Rational:
        return _sign(v)
    try:
        x = sympy.N(v, 15, strict=True, maxn=_MAX_DIGITS)
    except (sympy.polys.polyerrors.PolynomialError, ValueError, TypeError):
        raise InputError(f"cannot evaluate the number {v}") from None
    except sympy.core.evalf.PrecisionExhausted:
        x = None
    if x is not None:
        re_part, im_part = x.as_real_imag()
        if im_part != 0 and (re_part == 0 or abs(im_part) > abs(re_part) * 1e-10):
            raise InputError(f"a first-column entry is not real: {v}")
        if re_part.is_Number and re_part != 0:
            return 1 if re_part > 0 else -1
    try:
        if sympy.minimal_polynomial(v, _X) == _X:
            return 0
    except (NotImplementedError, sympy.polys.polyerrors.NotAlgebraic,
            sympy.polys.polyerrors.PolynomialError):
        pass
    raise InputError(f"cannot decide the sign of {v}: it is within 10^-{_MAX_DIGITS} of zero "
                     "and not provably zero")


_MAX_DIGITS = 1000
_X = sympy.Dummy("x")


def _domain(coeffs: list[sympy.Expr], eps: sympy.Symbol | None):
    """A fraction field containing the coefficients (and ``eps`` if given): exact arithmetic;
    SymPy's expression domain ``EX`` when the coefficients are not rational functions over QQ.
    ``eps`` is left out unless a zero pivot needs it (one variable fewer)."""
    gens = set()
    for c in coeffs:
        gens |= c.free_symbols
    gens = sorted(gens - {eps}, key=str) + ([eps] if eps is not None else [])
    try:
        K = sympy.QQ.frac_field(*gens) if gens else sympy.QQ
        elems = [K.from_sympy(c) for c in coeffs]
    except (sympy.CoercionFailed, sympy.polys.polyerrors.GeneratorsError):
        K = sympy.EX
        elems = [K.from_sympy(c) for c in coeffs]
    return K, elems


class _NotExact(Exception):
    """An attempted exact polynomial division left a remainder."""


def _exact_quotient(a, b):
    """``a / b`` for elements of a sparse polynomial ring (``sympy.polys.rings``) when ``b``
    divides ``a``; raises :class:`_NotExact` otherwise (early: at the first remainder term the
    leading term of ``b`` does not divide).

    Our own: SymPy's ``PolyElement.exquo`` rescans the whole remainder for its leading term at
    every quotient term (quadratic in the size of ``a``); here the remainder's monomials are kept
    in a heap (the classical heap division, lex order), so the cost is about
    ``len(quotient) * len(b)`` dictionary updates.
    """
    ring = a.ring
    if not b:
        raise ZeroDivisionError("polynomial division by zero")
    if not a:
        return ring.zero
    dom = ring.domain
    lead = b.leading_expv()
    lc = b[lead]
    tail = [(m, c) for m, c in b.items() if m != lead]
    rem = dict(a)
    heap = [tuple(-e for e in m) for m in rem]
    heapq.heapify(heap)
    quot = {}
    while heap:
        m = tuple(-e for e in heapq.heappop(heap))
        c = rem.pop(m, None)
        if not c:  # a stale heap entry (cancelled, or already taken)
            continue
        qm = tuple(x - y for x, y in zip(m, lead, strict=True))
        if min(qm, default=0) < 0:
            raise _NotExact
        try:
            qc = dom.exquo(c, lc)
        except sympy.polys.polyerrors.ExactQuotientFailed:
            raise _NotExact from None
        quot[qm] = qc
        for tm, tc in tail:
            t = tuple(x + y for x, y in zip(qm, tm, strict=True))
            v = rem.get(t)
            if v is None:
                rem[t] = -qc * tc
                heapq.heappush(heap, tuple(-e for e in t))
            else:
                v -= qc * tc
                if v:
                    rem[t] = v
                else:
                    del rem[t]
    return ring.from_dict(quot)


GCD_TERMS = 10_000
"""An entry ``num/den`` of a symbolic array (three or more symbols) is reduced to lowest terms by
a polynomial gcd only while ``len(num) * len(den) <= GCD_TERMS`` (multivariate gcds of large
polynomials are what made many-symbol arrays take minutes); larger entries keep the fraction-free
numerator over the known pivot factors, cancelled only by exact division
(:attr:`RouthArray.lowest_terms` is then False).  One or two symbols are always reduced."""


class _Arithmetic:
    """Exact arithmetic of the fraction-free array (see :func:`_build`): integer polynomials in
    the coefficients' symbols (``ZZ[x, ...]``, exact division by :func:`_exact_quotient`), or
    SymPy's expression domain ``EX`` (a field: exact division is division)."""

    def __init__(self, K, elems):
        self.K = K
        if not (K.is_FractionField or K.is_QQ):  # EX
            self.ring = None
            self.zero, self.one = K.zero, K.one
            self.rows0 = elems
            self.scale = K.one
            return
        gens = list(K.symbols) if K.is_FractionField else [sympy.Dummy("c")]
        self.gens = gens
        self.ring = PolyRing(gens, sympy.ZZ, sympy.polys.orderings.lex)
        self.qq_ring = PolyRing(gens, sympy.QQ, sympy.polys.orderings.lex)
        self.zero, self.one = self.ring.zero, self.ring.one
        self.known: dict[int, tuple] = {}
        nums, dens = [], []
        for e in elems:  # e = num/den over QQ -> integer polynomials times a rational
            if K.is_QQ:
                n, d = self.ring(int(e.numerator)), self.ring(int(e.denominator))
            else:
                cn, n = e.numer.clear_denoms()
                cd, d = e.denom.clear_denoms()
                n = n.set_ring(self.ring) * int(cd)
                d = d.set_ring(self.ring) * int(cn)
            nums.append(n)
            dens.append(d)
        common = self.one
        seen = []
        for d in dens:
            if d == self.one or any(d == x for x in seen):
                continue
            seen.append(d)
            common = common.lcm(d) if common != self.one else d
        self.rows0 = [n * _exact_quotient(common, d) for n, d in zip(nums, dens, strict=True)]
        self.scale = common  # coefficient c_k = rows0[k] / scale

    def is_zero(self, a) -> bool:
        if self.ring is not None:
            return not a
        return _ex_is_zero(self.K, a)

    def cross(self, x0, y1, y0, x1, div):
        """``(x0*y1 - y0*x1) / div``, exact; a product is divided through one of its factors
        when the other term vanishes (the last entry of every row): far smaller operands."""
        if self.ring is None:
            x = x0 * y1 - y0 * x1
            return x if div == self.one else self.K.quo(x, div)
        if not x1 or not y1:
            a, b = (x0, y1) if not x1 else (-y0, x1)
            if not a or not b:
                return self.zero
            if div == self.one:
                return self._product(a, b)
            for u, v in ((b, a), (a, b)):
                try:
                    return self._product(_exact_quotient(u, div), v)
                except _NotExact:
                    pass
            return _exact_quotient(a * b, div)
        x = x0 * y1 - y0 * x1
        return x if div == self.one else _exact_quotient(x, div)

    def _product(self, u, v):
        """``u * v``, remembering the factors: :meth:`entry` cancels a factor that is also a
        pivot factor of the denominator by identity, with no division at all."""
        x = u * v
        self.known[id(x)] = (x, u, v)
        return x

    def _cancel_known(self, num, factors: list) -> tuple[Any, list]:
        """Cancel the factors of ``num`` known from :meth:`_product` against ``factors``."""
        factors = list(factors)
        while True:
            rec = self.known.get(id(num))
            if rec is None or rec[0] is not num:
                return num, factors
            _x, u, v = rec
            for k, f in enumerate(factors):
                if f is u or f is v:
                    num = v if f is u else u
                    del factors[k]
                    break
            else:
                return num, factors

    def entry(self, num, factors) -> tuple[sympy.Expr, bool, int]:
        """``num / prod(factors)`` as a SymPy expression, whether it is in lowest terms, and its
        size (terms of numerator and denominator; 0 for ``EX``).

        In lowest terms by a gcd while small (:data:`GCD_TERMS`); a large entry keeps its
        denominator as the product of the pivot factors that do not divide the numerator
        exactly (no multivariate gcd of large polynomials)."""
        K = self.K
        if self.ring is None:
            den = K.one
            for f in factors:
                den = den * f
            return K.to_sympy(K.quo(num, den)), True, 0
        if not num:
            return sympy.Integer(0), True, 0
        num, factors = self._cancel_known(num, factors)
        den = self.one
        for f in factors:
            den = den * f
        if K.is_QQ:
            return sympy.Rational(int(num.LC), int(den.LC)), True, 2
        if len(self.gens) <= 2 or len(num) * len(den) <= GCD_TERMS:
            return self._reduced(num, den)
        rest = []
        for f in factors:  # cancel the known factors, by exact division
            try:
                num = _exact_quotient(num, f)
            except _NotExact:
                rest.append(f)
        den = self.one
        for f in rest:
            den = den * f
        if len(num) * len(den) <= GCD_TERMS:
            return self._reduced(num, den)
        const = 1
        polys = []
        for f in rest:
            if f.is_ground:
                const *= int(f.LC)
            else:
                polys.append(f)
        g = sympy.igcd(int(num.content()), const)
        num, const = num.quo_ground(g), const // g
        if const < 0:
            num, const = -num, -const
        expr = _ring_expr(num) / (const * sympy.Mul(*(_ring_expr(f) for f in polys)))
        return expr, False, len(num) + sum(len(f) for f in polys)

    def _reduced(self, num, den) -> tuple[sympy.Expr, bool, int]:
        x = self.K.field.new(num.set_ring(self.qq_ring), den.set_ring(self.qq_ring))
        return self.K.to_sympy(x), True, len(x.numer) + len(x.denom)


def _ring_expr(p) -> sympy.Expr:
    """``p.as_expr()`` for an element of an integer polynomial ring: the same expression
    (``==``, same hash, same ``args``), built faster for large polynomials.

    ``Mul`` and ``Add`` sort their arguments with SymPy's comparison ``Basic.compare``
    (``_mulsort``/``_addsort``), one Python-level comparison at a time.  Here the few distinct
    objects that occur as arguments (the coefficients, the powers ``x^a``) and the few classes
    are ranked once with that same comparison, and a monomial ``c x^a y^b ...`` and the sum are
    assembled in that order: ``Basic.compare`` orders by class, then by the number of arguments,
    then argument by argument, which the rank tuples reproduce.  Tested against ``as_expr``
    (tests/test_routh_axis.py)."""
    gens = p.ring.symbols
    to_sympy = p.ring.domain.to_sympy
    powers: dict[tuple[int, int], sympy.Expr] = {}
    coeffs: dict[Any, sympy.Expr] = {}
    for monom, c in p.items():
        for k, e in enumerate(monom):
            if e and (k, e) not in powers:
                powers[(k, e)] = gens[k] if e == 1 else sympy.Pow(gens[k], e)
        if c not in coeffs:
            coeffs[c] = to_sympy(c)
    atoms = list({*powers.values(), *coeffs.values()})
    _mulsort(atoms)  # one sort by Basic.compare
    rank = {a: r for r, a in enumerate(atoms)}
    numbers, terms = [], []
    for monom, c in p.items():
        factors = sorted((powers[(k, e)] for k, e in enumerate(monom) if e), key=rank.__getitem__)
        coeff = coeffs[c]
        if not factors:
            numbers.append(coeff)
        elif coeff == 1:
            terms.append(factors[0] if len(factors) == 1 else sympy.Mul._from_args(factors, True))
        else:
            terms.append(sympy.Mul._from_args([coeff, *factors], True))
    if not terms:
        return numbers[0] if numbers else sympy.Integer(0)
    if not numbers and len(terms) == 1:
        return terms[0]
    classes = {}
    for t in terms:
        classes.setdefault(type(t), t)
    representatives = list(classes.values())
    _mulsort(representatives)  # terms of different classes: ordered by class alone
    class_rank = {type(t): r for r, t in enumerate(representatives)}

    def key(t):
        if type(t) is sympy.Mul:
            return (class_rank[sympy.Mul], len(t.args), tuple(rank[a] for a in t.args))
        return (class_rank[type(t)], 1, (rank[t],))

    terms.sort(key=key)
    return sympy.Add._from_args(numbers + terms, True)


def _ex_is_zero(K, a) -> bool:
    """Zero test for the expression domain: structural after SymPy's normalisation; for a
    number (no symbols), decided exactly for algebraic numbers (minimal polynomial) and by
    :func:`_numeric_sign` otherwise."""
    if K.is_zero(a):
        return True
    expr = K.to_sympy(a)
    if expr.free_symbols:
        return False
    return _numeric_sign(expr) == 0


FACTOR_TERMS = 2000
"""An entry is displayed with its common factors pulled out (``sympy.factor_terms``: cosmetic,
and slow on large many-symbol sums) while its number of terms (numerator plus denominator) times
the number of symbols is at most this."""


def _display(expr: sympy.Expr, cost: int) -> sympy.Expr:
    return sympy.factor_terms(expr) if cost <= FACTOR_TERMS else expr


class _NeedEpsilon(Exception):
    """A zero pivot occurred while building the array without ε."""


@verified_by(
    "tests/test_routh.py::test_sign_changes_equal_rhp_roots",
    "tests/test_routh.py::test_all_small_polynomials",
    "tests/test_sweep.py::test_routh_margin_against_the_symbolic_array",
    equations=("5.24",),
)
def routh_array(poly: Any, s: sympy.Symbol | None = None,
                eps: sympy.Symbol = EPSILON) -> RouthArray:
    """The Routh array of ``poly`` (coefficients highest power first, a ``Poly`` or an
    expression in ``s``), rows ``s^n .. s^0`` (thesis (5.24)).

    The entries are those of the standard array: ``b_j = (r1[0]*r2[j+1] - r2[0]*r1[j+1]) /
    r1[0]`` from the two rows above (``r2`` the older).  Special cases: a zero pivot in a row
    that is not all zero becomes ``eps`` (the epsilon method); an all-zero row of ``s^k``
    becomes the coefficients of ``dA/ds`` with ``A(s)`` the auxiliary polynomial of the row of
    ``s^(k+1)``.  Entries are exact rational functions of the coefficients' symbols (and
    ``eps``), in lowest terms unless :attr:`RouthArray.lowest_terms` is False (very large
    many-symbol entries, see :data:`GCD_TERMS`).  They are computed fraction-free
    (:func:`_build`), so a table in many symbols needs no gcd while it is built.

    Parameters
    ----------
    poly : object
        Coefficients (highest power first), a ``Poly`` or an expression in ``s``.
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).
    eps : sympy.Symbol, optional
        The symbol that replaces a zero pivot.

    Returns
    -------
    RouthArray

    Examples
    --------
    ``(s + 3)(s^2 + 2)`` has a zero row, replaced from the auxiliary polynomial ``3 s^2 + 6``:

    >>> a = routh_array([1, 3, 2, 6])
    >>> a.rows
    [[1, 2], [3, 6], [6], [6]]
    >>> a.is_hurwitz()
    False
    """
    coeffs, s = _coefficients(poly, s)
    try:
        return _build(coeffs, s, eps, use_eps=False)
    except _NeedEpsilon:
        return _build(coeffs, s, eps, use_eps=True)


def _build(coeffs: list[sympy.Expr], s: sympy.Symbol, eps: sympy.Symbol,
           use_eps: bool) -> RouthArray:
    """The array, fraction-free.

    Row ``i`` is kept as a polynomial row ``F_i`` and a tuple of scale factors ``d_i`` with
    ``r_i = F_i / prod(d_i)`` the standard row.  From ``r_{i+1}[j] = r_{i-1}[j+1] -
    r_{i-1}[0] r_i[j+1] / r_i[0]``::

        F_{i+1}[j] = (F_i[0] F_{i-1}[j+1] - F_{i-1}[0] F_i[j+1]) / E,
        d_{i+1}    =  d_{i-1} * F_i[0] / E,

    and the division by ``E = F_{i-2}[0]`` is exact (Sylvester's identity, as in Bareiss's
    fraction-free elimination: the ``F`` are minors of the Hurwitz matrix, ``F_i[0] = Δ_i``,
    the Hurwitz determinants, and ``d_i = c Δ_{i-1}`` with ``c`` the coefficients' common
    denominator; so ``r_i[0] = Δ_i / Δ_{i-1}``, the first column is the standard one, not the
    fraction-free ``Δ_i``).  The first two rows of a chain, and the two rows after a special
    rule (the rule changes a row, and the chain restarts from it), use ``E = 1``.
    """
    n = len(coeffs) - 1
    K, elems = _domain(coeffs, eps if use_eps else None)
    ar = _Arithmetic(K, elems)
    width = n // 2 + 1
    base = ar.rows0
    F = [base[0::2] + [ar.zero] * (width - len(base[0::2])),
         base[1::2] + [ar.zero] * (width - len(base[1::2]))]
    d: list[tuple] = [(ar.scale,), (ar.scale,)]
    special: list[tuple] = []  # (row index, rule) in order
    start = 0  # the first row of the current fraction-free chain
    eps_el = None
    if use_eps:
        eps_el = ar.ring.gens[-1] if ar.ring is not None else K.from_sympy(eps)
    for i in range(1, n + 1):
        if i >= 2:
            r2, r1 = F[i - 2], F[i - 1]
            if i - 3 >= start + 1:
                div = F[i - 3][0]
                scale = d[i - 2][:-1] + (r1[0],)  # d[i-2] ends with F[i-3][0] = div
            else:
                div = ar.one
                scale = d[i - 2] + (r1[0],)
            row = [ar.cross(r1[0], r2[j + 1], r2[0], r1[j + 1], div) if j + 1 < width
                   else ar.zero for j in range(width)]
            F.append(row)
            d.append(scale)
        row = F[i]
        power = n - i
        if all(ar.is_zero(x) for x in row):
            k = power + 1  # A(s) from the row of s^(power+1); the new row is dA/ds
            F[i] = row = [F[i - 1][j] * (k - 2 * j) if k - 2 * j > 0 else ar.zero
                          for j in range(width)]
            d[i] = d[i - 1]
            special.append((i, "auxiliary"))
            start = i - 1
        if ar.is_zero(row[0]):
            if not use_eps:
                raise _NeedEpsilon
            pivot = eps_el
            for f in d[i]:
                pivot = pivot * f
            F[i] = [pivot] + row[1:]
            special.append((i, "epsilon"))
            start = i - 1
    # the standard entries r_i[j] = F_i[j] / prod(d_i)
    lowest = True
    std: list[list] = []
    sizes: list[list[int]] = []
    changed = {i for i, _rule in special}
    for i in range(n + 1):
        out, size = [], []
        for j in range(width):
            if i < 2 and i not in changed:  # the coefficients themselves, already reduced
                k = i + 2 * j
                x = K.to_sympy(elems[k]) if k <= n else sympy.Integer(0)
                terms = (len(elems[k].numer) + len(elems[k].denom)
                         if K.is_FractionField and k <= n else 2)
            else:
                x, reduced, terms = ar.entry(F[i][j], d[i])
                lowest = lowest and reduced
            out.append(x)
            size.append(terms)
        std.append(out)
        sizes.append(size)
    events: list[dict] = []
    aux: list[sympy.Expr] = []
    for i, rule in special:
        power = n - i
        if rule == "auxiliary":
            above, k = std[i - 1], power + 1
            a_expr = sympy.Add(*(
                above[j] * s ** (k - 2 * j) for j in range(width) if k - 2 * j >= 0
            ))
            aux.append(a_expr)
            events.append({"rule": "auxiliary", "power": power, "auxiliary": str(a_expr)})
        else:
            events.append({"rule": "epsilon", "power": power})
    rows = []
    ngens = len(K.symbols) if K.is_FractionField else 1
    for i, r in enumerate(std):
        used = (n - i) // 2 + 1
        rows.append([_display(x, terms * ngens)
                     for x, terms in zip(r[:used], sizes[i][:used], strict=True)])
    return RouthArray(coeffs=coeffs, s=s, eps=eps, rows=rows, events=events,
                      auxiliary_polynomials=aux, lowest_terms=lowest)


@verified_by("tests/test_routh.py::test_k_family_third_order", equations=("5.26",))
def test_function(poly: Any, s: sympy.Symbol | None = None) -> sympy.Expr:
    """Krishnamurthi's test function: the ``s^1``-row entry of the Routh array (5.26).

    Parameters
    ----------
    poly : object
        Coefficients (highest power first), a ``Poly`` or an expression in ``s``.
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> test_function([1, 3, 2, 5])
    1/3
    """
    return routh_array(poly, s).test_function


test_function.__test__ = False  # not a pytest test


# --------------------------------------------------------------------------------------------
# exact root counts: split off gcd(p(s), p(-s))


@dataclass
class RootCounts:
    """Where the roots of a polynomial ``p`` with rational coefficients lie, with multiplicity:
    ``rhp + lhp + imaginary_axis == degree`` (0 counts as on the imaginary axis).

    ``common_factor`` is ``g = gcd(p(s), p(-s))`` (monic; ``1`` when there is none), the factor
    carrying every root ``r`` whose mirror ``-r`` is a root too: imaginary-axis roots, real
    pairs ``±a``, complex quadruples.  ``common_factor_roots`` is its split
    (``{"rhp", "lhp", "imaginary_axis"}``).  ``reduced`` is the Routh array of ``q = p / g``,
    whose sign changes count the right-half-plane roots of ``q``.  ``rules`` lists what was
    applied, in order: ``{"rule": "common factor", ...}`` when ``g`` is not constant, then
    ``{"rule": "epsilon", "row": "s^k", "table": "reduced"}`` for each zero pivot of the reduced
    array.  ``array_sign_changes`` is the sign-change count of ``p``'s own array (ε → 0+), which
    differs from ``rhp`` exactly when the epsilon method fails on ``p``.
    """

    rhp: int
    lhp: int
    imaginary_axis: int
    common_factor: sympy.Expr
    common_factor_roots: dict
    reduced: RouthArray
    rules: list[dict]
    array_sign_changes: int | None = None

    @property
    def degree(self) -> int:
        return self.rhp + self.lhp + self.imaginary_axis

    def to_json(self) -> dict:
        """The counts as a JSON-ready dict (the common factor and its roots as strings)."""
        return {
            "rhp": self.rhp,
            "lhp": self.lhp,
            "imaginary_axis": self.imaginary_axis,
            "common_factor": str(self.common_factor),
            "common_factor_roots": dict(self.common_factor_roots),
            "reduced_polynomial": str(sympy.Poly(self.reduced.coeffs, self.reduced.s).as_expr()),
            "reduced_first_column": [str(c) for c in self.reduced.first_column],
            "reduced_rows": {
                _power_label(k): [str(c) for c in r]
                for k, r in zip(self.reduced.powers, self.reduced.rows, strict=True)
            },
            "rules": [dict(r) for r in self.rules],
            "array_sign_changes": self.array_sign_changes,
        }


@verified_by("tests/test_routh_axis.py::test_all_small_polynomials_against_numpy")
def root_counts(poly: Any, s: sympy.Symbol | None = None, *,
                eps: sympy.Symbol = EPSILON) -> RootCounts:
    """Exact numbers of right-half-plane, left-half-plane and imaginary-axis roots of ``poly``
    (rational coefficients), with multiplicity.

    The epsilon method is not valid when the polynomial has roots on the imaginary axis or
    pairs ``r, -r``: ``(s + 1)(s^2 + 1)(s^2 - s + 3)`` has a zero pivot (no zero row) and its
    epsilon array has 4 sign changes for 2 right-half-plane roots.  So, exactly over QQ:

    1. ``g = gcd(p(s), p(-s))``; its roots are the roots ``r`` of ``p`` with ``-r`` a root too
       (multiplicity ``min(m(r), m(-r))``), so ``g(-s) = ±g(s)`` and ``g = s^k h(s^2)`` with
       ``h(0) != 0``.  A root ``x`` of ``h`` gives ``s = ±sqrt(x)``: both on the imaginary axis
       when ``x < 0``, one in each half plane otherwise.  So ``g`` has
       ``k + 2·#{negative real roots of h}`` imaginary-axis roots (Sturm counts on the
       square-free factors of ``h``, times their multiplicities) and the rest split equally.
    2. ``q = p / g`` has no root ``r`` with ``-r`` a root (none on the axis): its array has no
       zero row, and a zero pivot is a perturbation that moves no root across the axis, so the
       epsilon method counts its right-half-plane roots correctly (the sign changes).

    Parameters
    ----------
    poly : object
        The polynomial: rational coefficients highest power first, a ``Poly`` or an expression.
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).
    eps : sympy.Symbol, optional
        The symbol of the epsilon method.

    Returns
    -------
    RootCounts

    Examples
    --------
    ``(s + 1)(s^2 + 1)(s^2 - s + 3)``, where the epsilon method miscounts:

    >>> c = root_counts([1, 0, 3, 3, 2, 3])
    >>> c.rhp, c.lhp, c.imaginary_axis, c.array_sign_changes
    (2, 1, 2, 4)
    """
    coeffs, s = _coefficients(poly, s)
    bad = [c for c in coeffs if not c.is_Rational]
    if bad:
        if any(c.free_symbols for c in bad):
            names = sorted({str(x) for c in bad for x in c.free_symbols})
            raise InputError(f"root counts need numeric coefficients; the polynomial depends on "
                             f"{', '.join(names)} (substitute values first)")
        raise InputError(f"exact root counts need rational coefficients, got {bad[0]}")
    n = len(coeffs) - 1
    p = sympy.Poly(coeffs, s, domain=sympy.QQ)
    mirrored = sympy.Poly([c * (-1) ** (n - i) for i, c in enumerate(coeffs)], s,
                          domain=sympy.QQ)  # p(-s)
    g = p.gcd(mirrored).monic()
    q = p.exquo(g)
    reduced = routh_array(q.all_coeffs(), s, eps)
    if reduced.auxiliary_polynomials:  # pragma: no cover - q has no mirrored roots
        raise RuntimeError(f"the reduced polynomial {q.as_expr()} has a zero row")
    q_rhp = reduced.sign_changes()
    # g = s^k h(s^2)
    low = g.all_coeffs()[::-1]
    k = next(i for i, c in enumerate(low) if c != 0)
    rest = low[k:]
    if any(c != 0 for c in rest[1::2]):  # pragma: no cover - g is even or odd
        raise RuntimeError(f"gcd(p(s), p(-s)) = {g.as_expr()} is neither even nor odd")
    h = sympy.Poly(rest[0::2][::-1], _X, domain=sympy.QQ)
    negative = 0
    if h.degree() > 0:
        for f, mult in h.sqf_list()[1]:
            negative += int(mult) * int(f.count_roots(None, 0))  # h(0) != 0: roots x < 0
    g_axis = k + 2 * negative
    g_half = (g.degree() - g_axis) // 2
    rules: list[dict] = []
    if g.degree() > 0:
        rules.append({
            "rule": "common factor",
            "factor": str(g.as_expr()),
            "note": "gcd(p(s), p(-s)) split off: roots symmetric about the origin, counted "
                    "exactly (s^2 = x, real roots x < 0 of the even part by Sturm)",
        })
    rules += [{"rule": e["rule"], "row": _power_label(e["power"]), "table": "reduced"}
              for e in reduced.events]
    own = reduced if g.degree() == 0 else routh_array(coeffs, s, eps)
    return RootCounts(
        rhp=q_rhp + g_half,
        lhp=q.degree() - q_rhp + g_half,
        imaginary_axis=g_axis,
        common_factor=g.as_expr(),
        common_factor_roots={"rhp": g_half, "lhp": g_half, "imaginary_axis": g_axis},
        reduced=reduced,
        rules=rules,
        array_sign_changes=own.sign_changes(),
    )


# --------------------------------------------------------------------------------------------
# one free parameter: Krishnamurthi's critical values and the exact Hurwitz set


def _is_plant_object(poly: Any) -> bool:
    """A plant (``num``/``den``, a plant file's ``expressions``, a python-control system), as
    opposed to a polynomial (a coefficient list, a ``Poly``, an expression or text)."""
    if isinstance(poly, (str, bytes, list, tuple, sympy.Basic, sympy.Poly)):
        return False
    return (type(poly).__module__.split(".")[0] == "control" or hasattr(poly, "expressions")
            or (hasattr(poly, "num") and hasattr(poly, "den")))


def _param_poly(poly: Any, param: sympy.Symbol | str, s: sympy.Symbol | None, pid):
    """The polynomial of the one-parameter functions: ``poly`` itself; text parsed by
    :func:`parse_param_poly` (names ``s`` and ``param`` only); or, for a plant object, the PID
    loop polynomial ``s den + num (Kd s^2 + Kp s + Ki)`` (3.19) with ``pid = (Kp, Ki, Kd)``
    (numbers, SymPy expressions, or the parameter's name: a gain may be the parameter) and a
    plant file's other parameters at their nominal values
    (:func:`derive.polynomials.plant_coefficients`).  Returns ``(poly, param, s)``."""
    if isinstance(param, str):
        if not _IDENT_RE.match(param):
            raise InputError(f"the parameter name must be a simple identifier, got {param!r}")
        param = sympy.Symbol(param)
    if not isinstance(param, sympy.Symbol):
        raise InputError(f"the parameter must be a name or a SymPy Symbol, got {param!r}")
    if _is_plant_object(poly):
        from derive.polynomials import pid_loop_polynomial, plant_coefficients

        if pid is None:
            raise InputError("a plant needs pid=(Kp, Ki, Kd): the parameter's interval is that "
                             "of the PID loop s den + num (Kd s^2 + Kp s + Ki)")
        try:
            gains = list(pid)
        except TypeError:
            raise InputError("pid must be (Kp, Ki, Kd)") from None
        if len(gains) != 3:
            raise InputError(f"pid must be (Kp, Ki, Kd), got {len(gains)} values")
        name = str(param)
        for k, g in enumerate(gains):
            if isinstance(g, str):
                if g != name:
                    raise InputError(f"pid: {g!r} is not the parameter {name!r}; give the "
                                     "gains as numbers or SymPy expressions")
                gains[k] = param
        gains = [_exact(g) for g in gains]
        pe = getattr(poly, "expressions", None)
        symbolic = [name] if pe is not None and name in pe.names else []
        num, den = plant_coefficients(poly, symbolic=symbolic)
        s = S if s is None else s
        return pid_loop_polynomial(num, den, *gains, s=s), param, s
    if pid is not None:
        raise InputError("pid= is for a plant object; a polynomial already holds the gains")
    if isinstance(poly, str):
        var = "s" if s is None else str(s)
        coeffs, s_sym, p_sym = parse_param_poly(poly, str(param), var)
        sub = {p_sym: param} | ({} if s is None else {s_sym: s})
        return [c.xreplace(sub) for c in coeffs], param, (s_sym if s is None else s)
    return poly, param, s


def _param_coeffs(poly: Any, param: sympy.Symbol, s: sympy.Symbol | None):
    """Coefficients cleared of denominators in ``param`` (polynomials in ``param``), ``s``, and
    the common denominator (the polynomial is undefined at its zeros)."""
    if isinstance(param, str):
        param = sympy.Symbol(param)
    coeffs, s = _coefficients(poly, s)
    if param == s:
        raise InputError(f"the parameter must differ from the variable {s}")
    extra = set().union(*(c.free_symbols for c in coeffs)) - {param}
    if extra:
        names = ", ".join(sorted(map(str, extra)))
        raise InputError(f"more than one free symbol: {names} besides {param}")
    nums, dens = zip(*(sympy.fraction(sympy.cancel(c)) for c in coeffs), strict=True)
    try:
        nums = [sympy.Poly(v, param, domain=sympy.QQ) for v in nums]
        dens = [sympy.Poly(v, param, domain=sympy.QQ) for v in dens]
    except (sympy.CoercionFailed, sympy.PolynomialError):
        raise InputError(
            f"the coefficients must be rational functions of {param} with rational numbers "
            "(exact root isolation needs QQ)"
        ) from None
    common = sympy.Poly(1, param, domain=sympy.QQ)
    for d in dens:
        common = common.lcm(d)
    out = [(nu * common.exquo(de)).as_expr() for nu, de in zip(nums, dens, strict=True)]
    return out, s, param, common.as_expr()


def _squarefree_factors(exprs: list[sympy.Expr], param: sympy.Symbol) -> list[sympy.Poly]:
    """A coprime basis of the non-constant ``exprs`` (as polynomials in ``param``): square-free,
    pairwise coprime polynomials with the same real roots, so distinct members have distinct
    roots.  Built with gcds only (``sqf_part`` + gcd splitting), no factorisation over QQ:
    factoring high-degree numerators with large rational coefficients is far slower."""
    basis: list[sympy.Poly] = []
    for e in exprs:
        e = sympy.sympify(e)
        if param not in e.free_symbols:
            continue
        pending = [sympy.Poly(e, param, domain=sympy.QQ).sqf_part().monic()]
        while pending:
            q = pending.pop()
            if q.degree() < 1:
                continue
            for i, b in enumerate(basis):
                g = q.gcd(b)
                if g.degree() >= 1:
                    basis.pop(i)
                    pending.extend([g.monic(), b.exquo(g).monic(), q.exquo(g).monic()])
                    break
            else:
                basis.append(q)
    return basis


@dataclass
class _Root:
    factor: sympy.Poly
    index: int
    lo: sympy.Rational
    hi: sympy.Rational

    def refine(self) -> None:
        if self.lo == self.hi:
            return
        width = self.hi - self.lo
        lo, hi = self.factor.refine_root(self.lo, self.hi, eps=width / 64)
        self.lo, self.hi = sympy.Rational(lo), sympy.Rational(hi)

    @property
    def exact(self) -> sympy.Expr:
        """The root as an exact number: a rational, a quadratic surd, or a ``CRootOf``.

        ``index`` is the root's rank among the real roots of ``factor`` (``Poly.intervals`` is
        sorted), which is also ``CRootOf``'s numbering; a quadratic's two real roots are told
        apart by the sign of their surd part, exactly (no comparison with the interval ends,
        which SymPy cannot always decide for huge or tiny coefficients)."""
        if self.lo == self.hi:
            return self.lo
        f = self.factor
        if f.degree() == 1:
            a, b = f.all_coeffs()
            return -b / a
        if f.degree() == 2:  # radicals: -b/(2a) + w with w = +-sqrt(disc)/(2a)
            a, b, _c = f.all_coeffs()
            centre = -b / (2 * a)
            for r in sympy.roots(f, multiple=True):
                w = sympy.expand(r - centre)
                if _numeric_sign(w) == (1 if self.index == 1 else -1):
                    return sympy.radsimp(r)
            raise RuntimeError(f"no real root of {f} of index {self.index}")  # pragma: no cover
        return sympy.CRootOf(f.as_expr(), f.gens[0], self.index)


def _sorted_roots(factors: list[sympy.Poly]) -> list[_Root]:
    """All real roots of the (distinct, irreducible) factors, isolated and sorted, with
    disjoint isolating intervals (distinct irreducible factors have distinct roots)."""
    roots = []
    for f in factors:
        for k, ((lo, hi), _m) in enumerate(f.intervals()):
            roots.append(_Root(f, k, sympy.Rational(lo), sympy.Rational(hi)))
    for _ in range(5000):
        roots.sort(key=lambda r: (r.lo, r.hi))
        clash = False
        for a, b in pairwise(roots):
            if not a.hi < b.lo:
                clash = True
                a.refine()
                b.refine()
        if not clash:
            return roots
    raise RuntimeError("root isolation did not separate the roots")  # pragma: no cover


def _sign(x: sympy.Rational) -> int:
    return 1 if x > 0 else (-1 if x < 0 else 0)


def _simple_rational(lo: sympy.Rational, hi: sympy.Rational) -> sympy.Rational:
    """A rational with a small denominator strictly inside ``(lo, hi)``."""
    lo, hi = Fraction(int(lo.p), int(lo.q)), Fraction(int(hi.p), int(hi.q))
    for den in range(1, 1 << 12):
        num = (lo * den).__floor__() + 1
        x = Fraction(num, den)
        if lo < x < hi:
            return sympy.Rational(x.numerator, x.denominator)
    mid = (lo + hi) / 2
    return sympy.Rational(mid.numerator, mid.denominator)


@dataclass
class RouthAnalysis:
    """Everything :func:`routh_analysis` finds for a one-parameter polynomial.

    ``array`` is the Routh array of ``coeffs`` (the coefficients with the parameter's
    denominators cleared), ``critical_values`` Krishnamurthi's values (sorted, exact),
    ``stable_intervals`` the exact open intervals of Hurwitz parameter values (``None`` for an
    infinite end), ``degree_drop`` the real zeros of the leading coefficient.
    """

    array: RouthArray
    param: sympy.Symbol
    coeffs: list[sympy.Expr]
    critical_values: list[sympy.Expr]
    stable_intervals: list[tuple[Any, Any]]
    degree_drop: list[sympy.Expr]


@verified_by(
    "tests/test_derive_crosschecks.py::test_routh_analysis_against_numpy_roots",
    "tests/test_plant_objects.py::test_routh_forms",
    equations=("5.24", "5.26"),
)
def routh_analysis(poly: Any, param: sympy.Symbol | str, s: sympy.Symbol | None = None,
                   eps: sympy.Symbol = EPSILON, *, pid=None) -> RouthAnalysis:
    """The Routh array, Krishnamurthi's critical values and the Hurwitz intervals of ``poly``
    (one free parameter ``param``) from ONE array computation; see :func:`critical_values`
    and :func:`hurwitz_intervals`.

    ``poly``: coefficients (highest power first), a ``Poly`` or expression in ``s``, the text
    the command line takes (``"s^3 + 3*s^2 + 2*s + K"``, :func:`parse_param_poly`), or a plant
    object with ``pid=(Kp, Ki, Kd)``: then the PID loop polynomial (3.19) of the plant, e.g.
    ``routh_analysis(plant_file, "J", pid=(Kp, Ki, Kd))`` (the file's other parameters at
    nominal, as ``pidkit plant analyse`` does) or ``routh_analysis(parse_plant("1",
    "(s+1)*(s+2)"), "Ki", pid=(0, "Ki", 0))`` (a gain as the parameter: ``0 < Ki < 6``).

    Parameters
    ----------
    poly : object
        The polynomial in ``s`` and ``param``: coefficients (highest power first), a ``Poly`` or
        expression, text, or a plant object with ``pid``.
    param : sympy.Symbol or str
        The free parameter.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    eps : sympy.Symbol, optional
        The symbol of the epsilon method.
    pid : tuple, optional
        ``(Kp, Ki, Kd)`` when ``poly`` is a plant object (numbers, or the name ``param``).

    Returns
    -------
    RouthAnalysis

    Examples
    --------
    >>> r = routh_analysis("s^3 + 3*s^2 + 2*s + K", "K")
    >>> r.critical_values, r.stable_intervals
    ([6], [(0, 6)])
    >>> from derive.parse import parse_plant
    >>> routh_analysis(parse_plant("1", "(s+1)*(s+2)"), "Ki", pid=(0, "Ki", 0)).stable_intervals
    [(0, 6)]
    """
    poly, param, s = _param_poly(poly, param, s, pid)
    coeffs, s, param, common = _param_coeffs(poly, param, s)
    if len(coeffs) < 2:
        raise InputError(f"the polynomial is constant in {s}: it has no s^1 row")
    arr = routh_array(coeffs, s, eps)
    drop = [r.exact for r in _sorted_roots(_squarefree_factors([coeffs[0]], param))]
    return RouthAnalysis(
        array=arr,
        param=param,
        coeffs=coeffs,
        critical_values=_critical(arr, param, eps),
        stable_intervals=_intervals(arr, coeffs, common, param),
        degree_drop=drop,
    )


@verified_by(
    "tests/test_routh.py::test_k_family_third_order",
    "tests/test_routh.py::test_k_family_fourth_order",
    "tests/test_plant_objects.py::test_routh_forms",
    equations=("5.26", "5.27", "5.28", "5.29", "5.30"),
)
def critical_values(poly: Any, param: sympy.Symbol | str, s: sympy.Symbol | None = None,
                    eps: sympy.Symbol = EPSILON, *, pid=None) -> list[sympy.Expr]:
    """Krishnamurthi's critical parameter values: the sorted real roots of the numerator of the
    ``s^1``-row entry, the test function (thesis Corollary 1, (5.26)-(5.30)); exact (rationals,
    radicals, ``CRootOf``; ``float()`` gives the value).

    When the ``s^1`` entry contains ε (a zero pivot above it) the lowest-order coefficient in
    ε is used; an identically zero ``s^1`` row (auxiliary rule there) gives ``[]``.  ``poly``
    and ``pid`` as in :func:`routh_analysis` (text, or a plant object with its PID).

    Parameters
    ----------
    poly : object
        The polynomial (coefficients, a ``Poly``, an expression, text or a plant with ``pid``).
    param : sympy.Symbol or str
        The free parameter.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    eps : sympy.Symbol, optional
        The symbol of the epsilon method.
    pid : tuple, optional
        ``(Kp, Ki, Kd)`` when ``poly`` is a plant object (numbers, or the name ``param``).

    Returns
    -------
    list of sympy.Expr

    Examples
    --------
    >>> critical_values("s^3 + 3*s^2 + 2*s + K", "K")
    [6]
    """
    poly, param, s = _param_poly(poly, param, s, pid)
    coeffs, s, param, _common = _param_coeffs(poly, param, s)
    if len(coeffs) < 2:
        raise InputError(f"the polynomial is constant in {s}: it has no s^1 row")
    return _critical(routh_array(coeffs, s, eps), param, eps)


def _critical(arr: RouthArray, param: sympy.Symbol, eps: sympy.Symbol) -> list[sympy.Expr]:
    if any(e["rule"] == "auxiliary" and e["power"] == 1 for e in arr.events):
        return []
    num, _den = sympy.fraction(sympy.cancel(arr.test_function))
    if eps in num.free_symbols:
        num = sympy.Poly(num, eps).terms()[-1][1]
    factors = _squarefree_factors([num], param)
    return [r.exact for r in _sorted_roots(factors)]


@verified_by(
    "tests/test_routh.py::test_family_third_order_scan",
    "tests/test_routh.py::test_family_linear_in_parameter_scan",
    "tests/test_routh.py::test_several_stable_intervals",
)
def hurwitz_intervals(poly: Any, param: sympy.Symbol | str, s: sympy.Symbol | None = None,
                      eps: sympy.Symbol = EPSILON, *, pid=None) -> list[tuple[Any, Any]]:
    """The exact set of ``param`` values for which ``poly`` is Hurwitz, as sorted disjoint open
    intervals ``(lo, hi)`` (``None`` for -inf/+inf; ends are exact SymPy numbers: rationals,
    radicals or ``CRootOf``).

    The first-column entries are rational functions of ``param``.  The real roots of their
    numerators and denominators, of the leading coefficient and of the coefficients' common
    denominator are isolated exactly (``Poly.intervals``, refined until disjoint; no grid); in
    each open interval between consecutive roots the sign pattern is evaluated at a rational
    point.  Every end is excluded (open intervals):

    * at a root of a numerator a first-column entry vanishes, so the polynomial is not Hurwitz
      there (a Hurwitz polynomial has a regular array whose first column has one sign);
    * a denominator root is a numerator root too: the entries are ``r_{k+1} = Δ_k/Δ_{k-1}``
      (Hurwitz determinants, ``Δ_0 = 1``), and a factor of ``Δ_{k-1}`` missing from every
      numerator would need its multiplicity in ``Δ_j`` to be non-increasing in ``j`` from
      ``Δ_0``, i.e. zero; the denominators are included only as a safeguard;
    * at a root of the leading coefficient (or of a coefficient's denominator) the degree drops
      (a root at infinity) and the point is excluded whatever the lower-degree polynomial does.

    If the generic array needs a special rule (ε or an auxiliary polynomial) the polynomial is
    Hurwitz for no value: the Hurwitz set is open, and the special case holds for all but
    finitely many values.  ``poly`` and ``pid`` as in :func:`routh_analysis` (text, or a plant
    object with its PID).

    Parameters
    ----------
    poly : object
        The polynomial (coefficients, a ``Poly``, an expression, text or a plant with ``pid``).
    param : sympy.Symbol or str
        The free parameter.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).
    eps : sympy.Symbol, optional
        The symbol of the epsilon method.
    pid : tuple, optional
        ``(Kp, Ki, Kd)`` when ``poly`` is a plant object (numbers, or the name ``param``).

    Returns
    -------
    list of tuple
        The open intervals ``(lo, hi)``.

    Examples
    --------
    >>> hurwitz_intervals("s^3 + 3*s^2 + 2*s + K", "K")
    [(0, 6)]
    """
    poly, param, s = _param_poly(poly, param, s, pid)
    coeffs, s, param, common = _param_coeffs(poly, param, s)
    if len(coeffs) < 2:
        raise InputError(f"the polynomial is constant in {s}")
    return _intervals(routh_array(coeffs, s, eps), coeffs, common, param)


def _intervals(arr: RouthArray, coeffs: list[sympy.Expr], common: sympy.Expr,
               param: sympy.Symbol) -> list[tuple[Any, Any]]:
    if not arr.regular:
        return []
    column = arr.first_column
    exprs = [coeffs[0], common]
    parts = []
    for c in column:
        num, den = sympy.fraction(sympy.cancel(c))
        exprs += [num, den]
        parts.append((sympy.Poly(num, param, domain=sympy.QQ),
                      sympy.Poly(den, param, domain=sympy.QQ)))
    roots = _sorted_roots(_squarefree_factors(exprs, param))

    def stable_at(t: sympy.Rational) -> bool:
        signs = [_sign(num.eval(t)) * _sign(den.eval(t)) for num, den in parts]
        return 0 not in signs and all(x == signs[0] for x in signs)

    # one rational test point per open interval between consecutive roots
    bounds: list[tuple[Any, Any]] = []
    points = []
    if not roots:
        bounds.append((None, None))
        points.append(sympy.Integer(0))
    else:
        bounds.append((None, roots[0]))
        points.append(sympy.floor(roots[0].lo) - 1)
        for a, b in pairwise(roots):
            bounds.append((a, b))
            points.append(_simple_rational(a.hi, b.lo))
        bounds.append((roots[-1], None))
        points.append(sympy.floor(roots[-1].hi) + 1)
    out: list[tuple[Any, Any]] = []
    for (lo, hi), t in zip(bounds, points, strict=True):
        if not stable_at(t):
            continue
        out.append((lo, hi))
    return [tuple(None if r is None else r.exact for r in pair) for pair in out]


# --------------------------------------------------------------------------------------------
# parsing a polynomial in s with one parameter


_IDENT_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _tokens(text: str, names: tuple[str, str], what: str) -> list:
    """The tokens of :func:`derive.parse._tokenize` (one tokenizer, its limits and number
    checks) with both names allowed; a number glued to a name (``2K``) is refused here."""
    tokens = _tokenize(text, names, what)
    for prev, tok in zip(tokens, tokens[1:], strict=False):
        if (prev.kind == "num" and tok.kind == "var"
                and tok.pos == prev.pos + len(prev.text)):
            raise InputError(f"{what}: malformed number or missing '*' in "
                             f"{text[prev.pos:tok.pos + 1]!r} at position {prev.pos + 1}")
    return tokens


@not_derivation("parses user input (a polynomial in s with coefficients in one parameter)")
def parse_param_poly(text: str, param: str, var: str = "s", *, what: str = "polynomial",
                     max_degree: int = MAX_DEGREE, max_param_degree: int = MAX_DEGREE,
                     ) -> tuple[list[sympy.Expr], sympy.Symbol, sympy.Symbol]:
    """Parse ``text``, a polynomial in ``var`` whose coefficients are polynomials in ``param``.

    Returns ``(coeffs, s, P)``: coefficients highest power of ``s`` first (SymPy polynomials in
    ``P`` with rational coefficients), and the two symbols.  The grammar and limits are those of
    :func:`derive.parse.parse_poly` (``+ - * / ** ^``, parentheses, numbers; division by nonzero
    constants only; exponents 0..``MAX_EXPONENT``; degree <= ``MAX_DEGREE`` in each symbol); the
    only names accepted are exactly ``var`` and ``param`` (no ``eval``, no ``sympify``).  Raises
    :class:`InputError` for a bad parameter name (not a simple identifier, or equal to ``var``),
    unknown names, a polynomial constant in ``var``, and every error of the grammar.
    ``max_degree``/``max_param_degree`` tighten the degree limits in ``var``/``param`` (the
    command line uses them to bound the cost of the symbolic array).

    Parameters
    ----------
    text : str
        The polynomial, e.g. ``"s^3 + 3*s^2 + 2*s + K"``.
    param : str
        The parameter's name.
    var : str, optional
        The polynomial's variable.
    what : str, optional
        The name of the input in error messages.
    max_degree, max_param_degree : int, optional
        The largest degree accepted in ``var`` and in ``param``.

    Returns
    -------
    tuple
        ``(coeffs, s, P)``.

    Examples
    --------
    >>> parse_param_poly("s^2 + K*s + 1", "K")
    ([1, K, 1], s, K)
    """
    if not isinstance(param, str) or not _IDENT_RE.match(param):
        raise InputError(f"the parameter name must be a simple identifier, got {param!r}")
    if param == var:
        raise InputError(f"the parameter name must differ from the variable {var!r}")
    if keyword.iskeyword(param) or hasattr(sympy, param) or param == str(EPSILON):
        raise InputError(
            f"the parameter name {param!r} is reserved (a Python keyword, a SymPy name or the "
            "epsilon of the Routh array): choose another, e.g. K"
        )
    if not isinstance(text, str):
        raise InputError(f"{what}: expected text, got {type(text).__name__}")
    if len(text) > MAX_TEXT_LENGTH:
        raise InputError(f"{what} is too long: {len(text)} characters (at most "
                         f"{MAX_TEXT_LENGTH})")
    if not text.strip():
        raise InputError(f"{what} is empty")
    s, p = sympy.Symbol(var), sympy.Symbol(param)
    tokens = _tokens(text, (var, param), what)
    q = _Parser(tokens, (s, p), what).parse()
    if q.is_zero:
        raise InputError(f"{what} is the zero polynomial")
    if q.degree(s) < 1:
        raise InputError(f"{what} is constant in {var} (it must contain {var})")
    for c in q.coeffs():  # every coefficient finite (and not underflowing) in double precision
        try:
            f = float(Fraction(int(c.p), int(c.q)))
        except OverflowError:
            f = float("inf")
        if f in (float("inf"), float("-inf")):
            raise InputError(f"{what}: a coefficient overflows in floating point")
        if f == 0.0:
            raise InputError(f"{what}: a coefficient underflows to zero in floating point")
    if q.degree(s) > max_degree:
        raise InputError(f"{what} has degree {q.degree(s)} in {var} (at most {max_degree})")
    if q.degree(p) > max_param_degree:
        raise InputError(
            f"{what} has degree {q.degree(p)} in {param} (at most {max_param_degree})"
        )
    coeffs = sympy.Poly(q.as_expr(), s).all_coeffs()
    return [sympy.expand(c) for c in coeffs], s, p


# --------------------------------------------------------------------------------------------
# fast exact test for numeric coefficients


def hurwitz_rational(coeffs_low_first) -> bool:
    """``True`` iff every root of ``c0 + c1 s + ... + cn s^n`` has a negative real part, for
    exact rational coefficients (``Fraction``/``int``; constant term first, trailing zeros of
    the top dropped).

    The fast path of the Routh test for numbers (used thousands of times by the Kharitonov
    and box checks): the necessary sign condition, then the first column in rational arithmetic
    without SymPy.  A zero in the first column means a root on or right of the imaginary axis,
    so the polynomial is not Hurwitz (the epsilon and auxiliary rules of :func:`routh_array`
    are only needed to *count* such roots).  A nonzero constant (no roots) counts as Hurwitz.
    """
    c = [Fraction(x) for x in coeffs_low_first]
    while len(c) > 1 and c[-1] == 0:
        c.pop()
    if len(c) < 2:
        return c[0] != 0
    positive = c[-1] > 0
    if any((x <= 0) if positive else (x >= 0) for x in c):  # necessary condition
        return False
    high = c[::-1]
    prev, row = list(high[0::2]), list(high[1::2])
    col = [high[0]]
    for _ in range(len(high) - 1):
        if not row or row[0] == 0:
            return False
        col.append(row[0])
        pad_prev = prev + [Fraction(0)]
        pad_row = row + [Fraction(0)]
        nxt = [(row[0] * pad_prev[k + 1] - prev[0] * pad_row[k + 1]) / row[0]
               for k in range(len(prev) - 1)]
        prev, row = row, nxt
    return all((x > 0) == positive for x in col)
