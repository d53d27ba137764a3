"""Safe parser for numbers, number vectors, polynomials in ``s`` and plants ``num/den``.

The plants of the thesis are rational transfer functions ``G(s) = num(s)/den(s)`` (e.g. the
all-pole plants ``b0/(s^n + a_{n-1}s^{n-1} + ... + a0)`` of (3.11)-(3.12) and (3.32), the
Manutec robot ``10/(s(s+2)(s+40)(s+45))`` of Example 4, the solar tracker (3.71)-(3.72)).  Users
type them on the command line, so this module turns *untrusted text* into exact SymPy numbers.

We write our own tokenizer and recursive-descent parser instead of ``eval``,
``sympy.sympify`` or ``sympy.parsing.sympy_parser.parse_expr``: those evaluate Python code
(``__import__('os')`` would run), accept names we do not want (``exp``, ``pi``, ``I``), and
have no bounds on size (``s**10**10`` exhausts memory).  The grammar here accepts only numbers,
one variable and the operators below, and every step is bounded.

Accepted forms (``parse_poly``):

* a coefficient list, highest power first: ``"1 2 1"``, ``"1, 2, 1"``, ``"[1, 2, 1]"``,
  ``"[1 2 1]"``, ``"1 -2 1"``.  Entries are number literals with an optional sign attached
  (``-2``, ``+1.5e-3``).  A text is read as a list when it contains ``,``, ``[`` or ``]``, or
  when it is two or more whitespace-separated signed literals (so ``"1 -2"`` is ``s - 2``,
  while ``"1 - 2"``, with a space after the sign, is the expression ``-1``);
* an expression in the variable (``s`` by default): ``+ - * /``, ``**`` or ``^`` (power,
  right associative, binds tighter than unary minus: ``-s^2 = -(s^2)``), parentheses, numbers.
  Multiplication must be written: ``2s`` is rejected (write ``2*s``).  Division only by a
  nonzero constant expression.  An exponent must be a constant with an integer value in
  ``0..MAX_EXPONENT``.

Numbers: ``12``, ``-3``, ``0.5``, ``.5``, ``5.``, ``1e-5``, ``1.362E8``; converted *exactly*
(``0.1`` is ``1/10``) from the decimal digits, never through a float.  A literal must be finite
in double precision (``1e400`` overflows, ``1e-400`` underflows to zero: both rejected); there
are no names for ``inf``, ``nan``, ``pi``, ``e``, ``j``: every name other than the variable is
rejected, so complex numbers cannot be written.

Limits (module constants): ``MAX_TEXT_LENGTH`` characters, ``MAX_TOKENS`` tokens,
``MAX_DEPTH`` nesting levels (parentheses, unary signs and exponents all count),
``MAX_EXPONENT``, ``MAX_DEGREE`` (checked before every product and power), ``MAX_BITS`` bits in
the numerator or denominator of every intermediate exact coefficient (this bounds the work for
nested powers of constants such as ``((1.1^50)^50)^50``), and every final coefficient must be
finite and, when nonzero, not underflow in double precision.

Every error is a :class:`derive.errors.InputError` with a one-line message saying what is wrong
and, where useful, the 1-based character position (``at position 3``).

SymPy is imported on first use (:class:`derive._lazy.LazyModule`): coefficient lists and single
number literals are read as :class:`fractions.Fraction` first, and :func:`parse_float`,
:func:`parse_floats` and :func:`parse_plant_floats` (the floats of :func:`parse_number`,
:func:`parse_vector` and :func:`parse_plant`) never need SymPy for them -- what the command line
reads for ``--kd 10`` or ``--den "1 2 1"`` costs no SymPy import.  Anything else (an expression
such as ``(s+1)^2``) goes through the SymPy parser, with the same results and messages.  Exact
values become floats through :class:`~fractions.Fraction` (correctly rounded) on every path.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from derive._lazy import LazyModule
from derive.errors import InputError

sympy = LazyModule("sympy", globals())

__all__ = [
    "MAX_BITS",
    "MAX_DEGREE",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_TEXT_LENGTH",
    "MAX_TOKENS",
    "Plant",
    "parse_float",
    "parse_floats",
    "parse_number",
    "parse_plant",
    "parse_plant_floats",
    "parse_poly",
    "parse_vector",
]

MAX_TEXT_LENGTH = 2000
"""Longest accepted input text, in characters."""
MAX_TOKENS = 1000
"""Most tokens (numbers, names, operators, parentheses) in one expression."""
MAX_DEPTH = 50
"""Deepest nesting of parentheses, unary signs and exponents."""
MAX_EXPONENT = 50
"""Exponents must be integer-valued constants in ``0..MAX_EXPONENT``."""
MAX_DEGREE = 50
"""Highest polynomial degree, checked on every intermediate result."""
MAX_BITS = 16384
"""Largest bit length of the numerator or denominator of any intermediate exact coefficient."""

_MAX_EXPONENT_DIGITS = 6  # a literal's decimal exponent beyond this many digits is out of range

_NUMBER = r"(?:(?P<int>[0-9]+)(?:\.(?P<frac1>[0-9]*))?|\.(?P<frac2>[0-9]+))" \
          r"(?:[eE](?P<exp>[+-]?[0-9]+))?"
_NUMBER_RE = re.compile(_NUMBER)
_SIGNED_NUMBER_RE = re.compile(r"(?P<sign>[+-]?)" + _NUMBER)
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_SPACE = " \t\r\n\f\v"
_SPACE_RE = re.compile(r"[ \t\r\n\f\v]+")
_CHUNK_RE = re.compile(r"[^ \t\r\n\f\v]+")

_NAME_HINTS = {
    "inf": "numbers must be finite",
    "infinity": "numbers must be finite",
    "nan": "numbers must be finite",
    "j": "complex numbers are not supported",
    "i": "complex numbers are not supported",
    "I": "complex numbers are not supported",
    "pi": "write the number, e.g. 3.14159",
    "e": "write the number, e.g. 2.71828",
    "E": "write the number, e.g. 2.71828",
}


# --------------------------------------------------------------------------------------------
# numbers


def _literal(text: str, pos: int, what: str) -> sympy.Rational:
    """Exact value of an unsigned number literal ``text`` starting at 0-based ``pos``
    (:func:`_fraction_literal` as a SymPy number)."""
    return _rational(_fraction_literal(text, pos, what))


def _rational(value: Fraction) -> sympy.Rational:
    return sympy.Rational(value.numerator, value.denominator)


def _to_float(value: Fraction | sympy.Rational) -> float:
    """The correctly rounded float of an exact value (Fraction or SymPy rational)."""
    if not isinstance(value, Fraction):
        value = Fraction(int(value.p), int(value.q))
    return float(value)


def _fraction_literal(text: str, pos: int, what: str) -> Fraction:
    """Exact value of an unsigned number literal ``text`` starting at 0-based ``pos``.

    The decimal digits and exponent are combined as integers (no float on the way), after a
    cheap range check on the exponent so that ``1e999999`` costs nothing.
    """
    m = _NUMBER_RE.fullmatch(text)
    if m is None:  # pragma: no cover - callers only pass regex matches
        raise InputError(f"{what}: malformed number {text!r} at position {pos + 1}")
    label = f"{what}: number {text!r} at position {pos + 1}"
    int_part = m.group("int") or ""
    frac_part = m.group("frac1") or m.group("frac2") or ""
    exp_text = m.group("exp") or "0"
    digits = (int_part + frac_part).lstrip("0")
    if not digits:
        return Fraction(0)
    exp_digits = exp_text.lstrip("+-").lstrip("0")
    if len(exp_digits) > _MAX_EXPONENT_DIGITS:
        kind = "underflows to zero" if exp_text.startswith("-") else "overflows"
        raise InputError(f"{label} {kind} in floating point")
    exponent = int(exp_text)
    # decimal order of magnitude of the leading digit: value is in [10^(order-1), 10^order)
    stripped_int = int_part.lstrip("0")
    if stripped_int:
        order = len(stripped_int) + exponent
    else:
        order = -(len(frac_part) - len(frac_part.lstrip("0"))) + exponent
    if order > 310:
        raise InputError(f"{label} overflows in floating point")
    if order < -330:
        raise InputError(f"{label} underflows to zero in floating point")
    value = Fraction(int(int_part + frac_part)) * Fraction(10) ** (exponent - len(frac_part))
    _check_float(value, label)
    return value


def _check_float(value: Fraction | sympy.Rational, what: str) -> None:
    """Reject an exact value that is not finite, or underflows to 0, in double precision."""
    if not isinstance(value, Fraction):
        value = Fraction(int(value.p), int(value.q))
    try:
        f = float(value)
    except OverflowError:
        raise InputError(f"{what} overflows in floating point") from None
    if math.isinf(f):
        raise InputError(f"{what} overflows in floating point")
    if value != 0 and f == 0.0:
        raise InputError(f"{what} underflows to zero in floating point")


def _check_text(text: Any, what: str) -> str:
    if not isinstance(text, str):
        raise InputError(f"{what}: expected text, got {type(text).__name__}")
    if len(text) > MAX_TEXT_LENGTH:
        raise InputError(
            f"{what} is too long: {len(text)} characters (at most {MAX_TEXT_LENGTH})"
        )
    if not text.strip(_SPACE):
        raise InputError(f"{what} is empty")
    return text


# --------------------------------------------------------------------------------------------
# coefficient lists


def _split_list(text: str, what: str, *, force: bool) -> list[tuple[str, int]] | None:
    """Entries ``(text, 0-based position)`` of a coefficient list, or ``None`` if not a list.

    With ``force`` the text must be a list (used by :func:`parse_vector`).
    """
    bracketed = any(c in text for c in "[],")
    if not bracketed:
        chunks = [(m.group(), m.start()) for m in _CHUNK_RE.finditer(text)]
        is_list = len(chunks) >= 2 and all(_SIGNED_NUMBER_RE.fullmatch(c) for c, _ in chunks)
        if not (is_list or force):
            return None
        return chunks
    start, end = 0, len(text)
    lead = len(text) - len(text.lstrip(_SPACE))
    trail = len(text.rstrip(_SPACE))
    if text[lead] == "[" or text[trail - 1] == "]":
        if not (text[lead] == "[" and text[trail - 1] == "]" and trail - 1 > lead):
            p = lead if text[lead] == "[" else trail - 1
            raise InputError(f"{what}: unbalanced bracket at position {p + 1}")
        start, end = lead + 1, trail - 1
    for i in range(start, end):
        if text[i] in "[]":
            raise InputError(f"{what}: unexpected {text[i]!r} at position {i + 1}")
    inner = text[start:end]
    if "," not in inner:
        chunks = [(m.group(), start + m.start()) for m in _CHUNK_RE.finditer(inner)]
        if not chunks:
            raise InputError(f"{what}: the list is empty")
        return chunks
    entries = []
    offset = start
    for piece in inner.split(","):
        lstripped = piece.lstrip(_SPACE)
        entry = lstripped.rstrip(_SPACE)
        pos = offset + (len(piece) - len(lstripped))
        if not entry:
            raise InputError(f"{what}: empty entry at position {pos + 1}")
        entries.append((entry, pos))
        offset += len(piece) + 1
    return entries


def _list_values(entries: list[tuple[str, int]], what: str) -> list[Fraction]:
    values = []
    for entry, pos in entries:
        m = _SIGNED_NUMBER_RE.fullmatch(entry)
        if m is None:
            shown = entry if len(entry) <= 20 else entry[:20] + "..."
            raise InputError(
                f"{what}: {shown!r} at position {pos + 1} is not a number"
                " (a list holds number literals only)"
            )
        sign = m.group("sign")
        value = _fraction_literal(entry[len(sign):], pos + len(sign), what)
        values.append(-value if sign == "-" else value)
    return values


def _signed_literal(text: str, what: str) -> Fraction | None:
    """The exact value of ``text`` when it is one signed number literal (spaces around it
    allowed), else ``None`` (the expression parser then reads it).  The same value and the same
    errors as the expression parser, which reads a literal with a sign as the unary operator
    applied to the literal."""
    body = text.strip(_SPACE)
    m = _SIGNED_NUMBER_RE.fullmatch(body)
    if m is None:
        return None
    sign = m.group("sign")
    start = len(text) - len(text.lstrip(_SPACE)) + len(sign)
    value = _fraction_literal(body[len(sign):], start, what)
    return -value if sign == "-" else value


# --------------------------------------------------------------------------------------------
# expressions


@dataclass(frozen=True)
class _Token:
    kind: str  # "num", "var", "op", "end"
    text: str
    pos: int  # 0-based
    value: sympy.Rational | None = None


def _tokenize(text: str, var: str | tuple[str, ...] | None, what: str) -> list[_Token]:
    """Tokens of ``text``; ``var`` is the allowed name (or a tuple of names: derive/routh.py
    parses polynomials in s and one parameter with the same tokenizer)."""
    names = (var,) if isinstance(var, str) else tuple(var or ())
    tokens: list[_Token] = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in _SPACE:
            i = _SPACE_RE.match(text, i).end()
            continue
        if len(tokens) >= MAX_TOKENS:
            raise InputError(f"{what} has too many tokens (at most {MAX_TOKENS})")
        if c.isascii() and (c.isdigit() or c == "."):
            m = _NUMBER_RE.match(text, i)
            if m is None:
                raise InputError(f"{what}: malformed number at position {i + 1}")
            j = m.end()
            if j < n and (text[j] == "." or (text[j] in "eE" and m.group("exp") is None)):
                bad = text[i : j + 1]
                raise InputError(f"{what}: malformed number {bad!r} at position {i + 1}")
            tokens.append(_Token("num", m.group(), i, _literal(m.group(), i, what)))
            i = j
            continue
        m = _NAME_RE.match(text, i)
        if m is not None:
            name = m.group()
            if name in names:
                tokens.append(_Token("var", name, i))
                i = m.end()
                continue
            shown = name if len(name) <= 20 else name[:20] + "..."
            hint = _NAME_HINTS.get(name)
            if hint is None and len(names) > 1:
                hint = ("the only names allowed are "
                        + " and ".join(repr(x) for x in names))
            elif hint is None:
                hint = f"the only name allowed is {var!r}" if var else "no names are allowed"
            raise InputError(f"{what}: unknown name {shown!r} at position {i + 1} ({hint})")
        if text.startswith("**", i):
            tokens.append(_Token("op", "**", i))
            i += 2
            continue
        if c in "+-*/^()":
            tokens.append(_Token("op", c, i))
            i += 1
            continue
        raise InputError(f"{what}: unexpected character {c!r} at position {i + 1}")
    tokens.append(_Token("end", "", n))
    return tokens


def _degree(p: sympy.Poly) -> int:
    return -1 if p.is_zero else int(p.degree())


def _bits(p: sympy.Poly) -> int:
    """Largest numerator/denominator bit length among the coefficients of ``p``."""
    best = 0
    for c in p.coeffs():
        best = max(best, int(c.p).bit_length(), int(c.q).bit_length())
    return best


def _power_bits_bound(p: sympy.Poly, exponent: int) -> int:
    """Upper bound on the numerator/denominator bit length of ``p**exponent``.

    With ``D`` the lcm of the denominators and ``S`` the sum of the absolute values of the
    integer coefficients of ``D*p``, every coefficient of ``p**e`` is an integer ``<= S**e``
    divided by ``D**e``.
    """
    coeffs = p.coeffs()
    d = math.lcm(*(int(c.q) for c in coeffs))
    total = sum(abs(int(c.p)) * (d // int(c.q)) for c in coeffs)
    return exponent * max(total.bit_length(), d.bit_length())


class _Parser:
    """Recursive descent over the token list; values are ``sympy.Poly`` over ``QQ`` in the
    generators ``symbols`` (one symbol for :func:`parse_poly`; two for
    :func:`derive.routh.parse_param_poly`, a polynomial in ``s`` with one parameter).

    Grammar (Python's precedence)::

        expr  := term (("+" | "-") term)*
        term  := unary (("*" | "/") unary)*
        unary := ("+" | "-") unary | power
        power := atom (("**" | "^") unary)?
        atom  := NUMBER | VAR | "(" expr ")"

    Limits (each generator separately): degree <= ``MAX_DEGREE``, exponent 0..``MAX_EXPONENT``,
    nesting <= ``MAX_DEPTH``, numbers <= ``MAX_BITS`` bits; division only by nonzero constants.
    """

    def __init__(self, tokens: list[_Token], symbols: sympy.Symbol | tuple[sympy.Symbol, ...],
                 what: str):
        self.tokens = tokens
        self.i = 0
        self.depth = 0
        self.gens = tuple(symbols) if isinstance(symbols, tuple) else (symbols,)
        self.by_name = {str(g): g for g in self.gens}
        self.what = what

    # helpers ---------------------------------------------------------------------------------
    def peek(self) -> _Token:
        return self.tokens[self.i]

    def take(self) -> _Token:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def fail(self, message: str, tok: _Token | None = None, hint: str = "") -> InputError:
        where = "" if tok is None else f" at position {tok.pos + 1}"
        hint = f" ({hint})" if hint else ""
        return InputError(f"{self.what}: {message}{where}{hint}")

    def enter(self, tok: _Token) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail(f"nesting deeper than {MAX_DEPTH} levels", tok)

    def const(self, value) -> sympy.Poly:
        return sympy.Poly(value, *self.gens, domain=sympy.QQ)

    def degree_of(self, p: sympy.Poly, g: sympy.Symbol) -> int:
        return -1 if p.is_zero else int(p.degree(g))

    def gen_label(self, g: sympy.Symbol) -> str:
        return "" if len(self.gens) == 1 else f" in {g}"

    def checked(self, p: sympy.Poly, tok: _Token) -> sympy.Poly:
        if _bits(p) > MAX_BITS:
            raise self.fail(f"a number grows beyond {MAX_BITS} bits", tok)
        return p

    # grammar ---------------------------------------------------------------------------------
    def parse(self) -> sympy.Poly:
        p = self.expr()
        tok = self.peek()
        if tok.kind != "end":
            raise self.fail(f"unexpected {tok.text!r}", tok)
        return p

    def expr(self) -> sympy.Poly:
        p = self.term()
        while self.peek().text in ("+", "-") and self.peek().kind == "op":
            op = self.take()
            q = self.term()
            p = self.checked(p + q if op.text == "+" else p - q, op)
        return p

    def term(self) -> sympy.Poly:
        p = self.unary()
        while True:
            tok = self.peek()
            if tok.kind in ("num", "var") or tok.text == "(":
                prev = self.tokens[self.i - 1]
                left = prev.text if prev.kind in ("num", "var") else "(...)"
                right = tok.text if tok.kind in ("num", "var") else "(...)"
                raise self.fail(
                    f"missing operator before {tok.text!r}",
                    tok,
                    f"implicit multiplication is not supported: write {left}*{right}",
                )
            if tok.kind != "op" or tok.text not in ("*", "/"):
                return p
            op = self.take()
            q = self.unary()
            if op.text == "*":
                for g in self.gens:
                    if self.degree_of(p, g) + self.degree_of(q, g) > MAX_DEGREE:
                        raise self.fail(f"degree{self.gen_label(g)} exceeds {MAX_DEGREE}", op)
                p = self.checked(p * q, op)
            else:
                if not q.is_ground:
                    kind = (f"an expression in {str(self.gens[0])!r}" if len(self.gens) == 1
                            else "a non-constant expression")
                    raise self.fail(
                        f"division by {kind}",
                        op,
                        "only division by a nonzero constant is allowed",
                    )
                if q.is_zero:
                    raise self.fail("division by zero", op)
                p = self.checked(p.quo_ground(q.LC()), op)

    def unary(self) -> sympy.Poly:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-"):
            self.take()
            self.enter(tok)
            p = self.unary()
            self.depth -= 1
            return -p if tok.text == "-" else p
        return self.power()

    def power(self) -> sympy.Poly:
        base = self.atom()
        tok = self.peek()
        if tok.kind != "op" or tok.text not in ("**", "^"):
            return base
        self.take()
        self.enter(tok)
        e = self.unary()
        self.depth -= 1
        if not e.is_ground:
            raise self.fail("the exponent must be a constant", tok)
        value = e.LC() if not e.is_zero else sympy.Integer(0)
        if not (value.is_integer and 0 <= value <= MAX_EXPONENT):
            raise self.fail(
                f"bad exponent {value}", tok, f"exponents must be integers in 0..{MAX_EXPONENT}"
            )
        n = int(value)
        for g in self.gens:
            if max(self.degree_of(base, g), 0) * n > MAX_DEGREE:
                raise self.fail(f"degree{self.gen_label(g)} exceeds {MAX_DEGREE}", tok)
        if not base.is_zero and _power_bits_bound(base, n) > MAX_BITS:
            raise self.fail(f"a number grows beyond {MAX_BITS} bits", tok)
        return self.checked(base**n, tok)

    def atom(self) -> sympy.Poly:
        tok = self.take()
        if tok.kind == "num":
            return self.const(tok.value)
        if tok.kind == "var":
            return sympy.Poly(self.by_name[tok.text], *self.gens, domain=sympy.QQ)
        if tok.text == "(":
            self.enter(tok)
            p = self.expr()
            close = self.take()
            if close.text != ")" or close.kind != "op":
                self.i -= 1
                if close.kind == "end":
                    raise self.fail(f"missing ')' for the '(' at position {tok.pos + 1}")
                raise self.fail(f"expected ')' but found {close.text!r}", close)
            self.depth -= 1
            return p
        if tok.kind == "end":
            raise self.fail("unexpected end of input (expected a number, a name or '(')")
        raise self.fail(f"unexpected {tok.text!r} (expected a number, a name or '(')", tok)


def _parse_expression(text: str, var: str | None, what: str) -> list[sympy.Rational]:
    """Coefficients (highest power first, ``[]`` for zero) of the expression ``text``."""
    tokens = _tokenize(text, var, what)
    symbol = sympy.Symbol(var) if var is not None else sympy.Dummy("x")
    p = _Parser(tokens, symbol, what).parse()
    return [] if p.is_zero else [sympy.Rational(c) for c in p.all_coeffs()]


def _check_var(var: str) -> str:
    if not isinstance(var, str) or not _NAME_RE.fullmatch(var):
        raise ValueError(f"the variable must be a plain name, got {var!r}")
    return var


def _strip(coeffs: list[sympy.Rational]) -> list[sympy.Rational]:
    i = 0
    while i < len(coeffs) and coeffs[i] == 0:
        i += 1
    return list(coeffs[i:])


def _finish_poly(coeffs: list[sympy.Rational], what: str, var: str) -> list[sympy.Rational]:
    coeffs = _strip(coeffs)
    if not coeffs:
        raise InputError(f"{what} is the zero polynomial")
    degree = len(coeffs) - 1
    if degree > MAX_DEGREE:
        raise InputError(f"{what} has degree {degree} (at most {MAX_DEGREE})")
    for k, c in enumerate(coeffs):
        _check_float(c, f"{what}: the coefficient of {var}^{degree - k}")
    return coeffs


# --------------------------------------------------------------------------------------------
# public API


def parse_number(text: str, *, what: str = "number") -> sympy.Rational:
    """One finite real number from ``text``, exactly.

    Accepts a literal (``-1.5e-3``) or a constant expression (``1/3``, ``2*10^3``,
    ``-(0.5)``); zero is allowed.  No names: ``inf``, ``nan``, ``pi``, ``1j`` are rejected.
    ``what`` names the input in error messages (e.g. ``"--kd"``).

    Parameters
    ----------
    text : str
        A number literal or a constant expression.
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    sympy.Rational
        The exact value.

    Raises
    ------
    InputError
        For an empty text, a name, a non-finite value or a syntax error (one line).

    Examples
    --------
    >>> parse_number("1/3"), parse_number("2*10^3"), parse_number("-1.5e-3")
    (1/3, 2000, -3/2000)
    """
    value = _number(text, what)
    return value if not isinstance(value, Fraction) else _rational(value)


def _number(text: str, what: str) -> Fraction | sympy.Rational:
    text = _check_text(text, what)
    if _split_list(text, what, force=False) is not None:
        raise InputError(f"{what}: expected one number, got a list")
    value = _signed_literal(text, what)
    if value is None:
        coeffs = _parse_expression(text, None, what)
        value = coeffs[0] if coeffs else sympy.Integer(0)
    _check_float(value, what)
    return value


def parse_float(text: str, *, what: str = "number") -> float:
    """``float(parse_number(text))``; a number literal is read without importing SymPy.

    Parameters
    ----------
    text : str
        A number literal or a constant expression (see :func:`parse_number`).
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    float
    """
    return _to_float(_number(text, what))


def parse_vector(
    text: str, *, min_len: int = 1, max_len: int = 64, what: str = "vector"
) -> list[sympy.Rational]:
    """A list of finite real numbers: ``"1 2 3"``, ``"1, 2, 3"`` or ``"[1, 2, 3]"``.

    Entries are signed number literals (``-2``, ``1e-5``); zeros are kept.  The length must be in
    ``min_len..max_len``.

    Parameters
    ----------
    text : str
        The entries, separated by spaces or commas, optionally in brackets.
    min_len, max_len : int, optional
        The allowed number of entries.
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    list of sympy.Rational
        The exact entries.

    Examples
    --------
    >>> parse_vector("[1, -2, 1e-1]")
    [1, -2, 1/10]
    """
    return [_rational(v) for v in _vector(text, min_len, max_len, what)]


def _vector(text: str, min_len: int, max_len: int, what: str) -> list[Fraction]:
    text = _check_text(text, what)
    entries = _split_list(text, what, force=True)
    values = _list_values(entries, what)
    if not (min_len <= len(values) <= max_len):
        want = str(min_len) if min_len == max_len else f"{min_len}..{max_len}"
        raise InputError(f"{what}: expected {want} numbers, got {len(values)}")
    return values


def parse_floats(
    text: str, *, min_len: int = 1, max_len: int = 64, what: str = "vector"
) -> list[float]:
    """The floats of :func:`parse_vector` (the same checks; no SymPy).

    Parameters
    ----------
    text : str
        The vector (see :func:`parse_vector`).
    min_len, max_len : int, optional
        The allowed number of entries.
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    list of float
    """
    return [_to_float(v) for v in _vector(text, min_len, max_len, what)]


def parse_poly(text: str, var: str = "s", *, what: str = "polynomial") -> list[sympy.Rational]:
    """Exact coefficients of a polynomial in ``var``, highest power first, leading zeros removed.

    ``text`` is a coefficient list (``"1 2 1"``, ``"[1, 2, 1]"``) or an expression
    (``"(s+1)^2"``, ``"s^2 + 1000*s + 8.476e4"``); see the module docstring for the grammar and
    limits.  A single number is a degree-0 polynomial.  Raises :class:`InputError` for empty
    text, the zero polynomial, unknown names, implicit multiplication, non-constant or zero
    divisors, bad exponents, degree above ``MAX_DEGREE`` and non-finite numbers.

    Parameters
    ----------
    text : str
        A coefficient list or a polynomial expression in ``var``.
    var : str, optional
        The name of the polynomial's variable.
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    list of sympy.Rational
        The coefficients, highest power first.

    Examples
    --------
    >>> parse_poly("(s+1)^2")
    [1, 2, 1]
    >>> parse_poly("1, 2.5")
    [1, 5/2]
    >>> parse_poly("2 s")
    Traceback (most recent call last):
    ...
    derive.errors.InputError: ...
    """
    coeffs = _poly_fractions(text, var, what)
    if coeffs is not None:
        return [_rational(c) for c in coeffs]
    return _finish_poly(_parse_expression(text, var, what), what, var)


def _poly_fractions(text: str, var: str, what: str) -> list[Fraction] | None:
    """:func:`parse_poly` as Fractions when ``text`` is a coefficient list or one number
    literal, else ``None`` (an expression: the SymPy parser reads it)."""
    var = _check_var(var)
    text = _check_text(text, what)
    entries = _split_list(text, what, force=False)
    if entries is not None:
        coeffs = _list_values(entries, what)
    else:
        value = _signed_literal(text, what)
        if value is None:
            return None
        coeffs = [value]
    return _finish_poly(coeffs, what, var)


def _to_rational(x: Any, what: str) -> sympy.Rational:
    """Exact rational from an int, Fraction, finite float, SymPy number or number text."""
    if isinstance(x, str):
        return parse_number(x, what=what)
    if isinstance(x, bool):
        raise InputError(f"{what}: expected a number, got a bool")
    if isinstance(x, sympy.Rational):
        return x
    if isinstance(x, numbers.Integral):
        return sympy.Integer(int(x))
    if isinstance(x, Fraction):
        return sympy.Rational(x.numerator, x.denominator)
    if isinstance(x, sympy.Basic):
        if x.is_Float and x.is_finite:
            return sympy.Rational(x)
        raise InputError(f"{what}: expected a real number, got {x}")
    try:
        f = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected a number, got {type(x).__name__}") from None
    if not math.isfinite(f):
        raise InputError(f"{what}: numbers must be finite, got {f}")
    return sympy.Rational(f)  # exact binary value of the float


def _normalised(num: list, den: list) -> tuple[list, list]:
    """``(num, den)`` of a plant from exact coefficients (SymPy rationals or Fractions): leading
    zeros stripped, divided by the leading denominator coefficient, every coefficient finite in
    double precision; :class:`InputError` for a zero numerator or denominator, a constant
    denominator or an improper plant (the checks of :class:`Plant`)."""
    num, den = _strip(num), _strip(den)
    if not den:
        raise InputError("the denominator is zero")
    if not num:
        raise InputError("zero gain: the numerator is zero")
    if len(den) == 1:
        raise InputError(
            "the denominator is a constant (order 0): a plant needs at least one pole"
        )
    if len(num) > len(den):
        raise InputError(
            f"improper plant: numerator degree {len(num) - 1} > denominator degree "
            f"{len(den) - 1}"
        )
    lead = den[0]
    num = [c / lead for c in num]
    den = [c / lead for c in den]
    n = len(den) - 1
    for k, c in enumerate(num):
        _check_float(c, f"plant: the numerator coefficient of s^{len(num) - 1 - k}")
    for k, c in enumerate(den):
        _check_float(c, f"plant: the denominator coefficient of s^{n - k}")
    return num, den


@dataclass(frozen=True)
class Plant:
    """A proper SISO plant ``G(s) = num(s)/den(s)`` with exact coefficients, ``den`` monic.

    ``num`` and ``den`` are tuples of ``sympy.Rational``, highest power first.  Construction
    normalises: leading zeros are stripped, both are divided by the leading denominator
    coefficient, lists become tuples, and ints/floats/Fractions/number strings are converted
    exactly.  It raises :class:`InputError` for a zero numerator ("zero gain"), an improper plant
    (deg num > deg den) or a constant denominator (order 0).

    For an all-pole plant ``b0/(s^n + a_{n-1}s^{n-1} + ... + a0)`` (the form of (3.11)-(3.12),
    canonical realisation with ``B = e_n``) :attr:`b0` and :attr:`a` give the symbols of the
    QRAWCP derivation.
    """

    num: tuple[sympy.Rational, ...]
    den: tuple[sympy.Rational, ...]

    def __post_init__(self):
        num, den = _normalised([_to_rational(c, "numerator") for c in self.num],
                               [_to_rational(c, "denominator") for c in self.den])
        object.__setattr__(self, "num", tuple(num))
        object.__setattr__(self, "den", tuple(den))

    @property
    def order(self) -> int:
        """Degree of the denominator (number of poles)."""
        return len(self.den) - 1

    @property
    def relative_degree(self) -> int:
        """``deg den - deg num`` (>= 0)."""
        return len(self.den) - len(self.num)

    @property
    def is_all_pole(self) -> bool:
        """True when the numerator is a constant ``b0`` (no finite zeros)."""
        return len(self.num) == 1

    @property
    def b0(self) -> sympy.Rational:
        """The numerator constant of an all-pole plant ``b0/den`` (den monic)."""
        if not self.is_all_pole:
            raise InputError(
                f"the plant has zeros (numerator degree {len(self.num) - 1}): b0 is defined "
                "only for an all-pole plant b0/den"
            )
        return self.num[0]

    @property
    def a(self) -> tuple[sympy.Rational, ...]:
        """Denominator coefficients low power first without the leading 1: ``(a0, ..., a_{n-1})``.

        ``den = s^n + a_{n-1}s^{n-1} + ... + a1 s + a0`` as in (3.11)-(3.12).
        """
        return tuple(reversed(self.den[1:]))

    def as_floats(self) -> tuple[list[float], list[float]]:
        """``(num, den)`` as float lists, highest power first (den monic)."""
        return [_to_float(c) for c in self.num], [_to_float(c) for c in self.den]

    def sympy_tf(self, s: sympy.Symbol | None = None) -> tuple[sympy.Expr, sympy.Expr]:
        """``(num(s), den(s))`` as SymPy expressions in ``s`` (``Symbol("s")`` by default).

        Parameters
        ----------
        s : sympy.Symbol, optional
            The Laplace variable of the expressions (``Symbol("s")`` when ``None``).

        Returns
        -------
        tuple of sympy.Expr
            ``(num(s), den(s))``.
        """
        s = sympy.Symbol("s") if s is None else s
        num = sympy.Add(*(c * s**k for k, c in enumerate(reversed(self.num))))
        den = sympy.Add(*(c * s**k for k, c in enumerate(reversed(self.den))))
        return num, den

    def __str__(self) -> str:
        num, den = self.sympy_tf()
        return f"({num})/({den})"


def parse_plant(num: str, den: str, *, max_order: int = 20) -> Plant:
    """Parse ``num`` and ``den`` (see :func:`parse_poly`) into a monic-denominator :class:`Plant`.

    Raises :class:`InputError` for an improper plant ("improper plant: numerator degree 3 >
    denominator degree 2"), a zero numerator ("zero gain: the numerator is zero"), a constant
    denominator, or an order above ``max_order``.

    Parameters
    ----------
    num, den : str
        Numerator and denominator, each a coefficient list or a polynomial in ``s``
        (:func:`parse_poly`).
    max_order : int, optional
        The largest denominator degree accepted.

    Returns
    -------
    Plant
        Exact coefficients, highest power first, the denominator made monic.

    Examples
    --------
    >>> p = parse_plant("2", "2*s^2 + 4*s + 2")
    >>> p.num, p.den
    ((1,), (1, 2, 1))
    >>> p.as_floats()
    ([1.0], [1.0, 2.0, 1.0])
    """
    n, d = _plant_parts(num, den, max_order, parse_poly)
    return Plant(tuple(n), tuple(d))


def _plant_parts(num: str, den: str, max_order: int, parse) -> tuple[list, list]:
    """The checked coefficient lists of :func:`parse_plant` (``parse`` as :func:`parse_poly`;
    it may return ``None`` for "not read here")."""
    try:
        n = parse(num, what="numerator")
    except InputError as exc:
        if "zero polynomial" in str(exc):
            raise InputError("zero gain: the numerator is zero") from None
        raise
    if n is None:  # the numerator's errors come first: the exact parser reads it
        return n, None
    d = parse(den, what="denominator")
    if d is None:
        return n, d
    if len(d) == 1:
        raise InputError(
            "the denominator is a constant (order 0): a plant needs at least one pole"
        )
    if len(d) - 1 > max_order:
        raise InputError(f"plant order {len(d) - 1} exceeds the limit of {max_order}")
    return n, d


def parse_plant_floats(num: str, den: str, *, max_order: int = 20
                       ) -> tuple[list[float], list[float]]:
    """``parse_plant(num, den).as_floats()``: the same checks, normalisation and errors, and no
    SymPy when ``num`` and ``den`` are coefficient lists or single number literals (exact
    arithmetic on Fractions); an expression goes through :func:`parse_plant`.

    Parameters
    ----------
    num, den : str
        Numerator and denominator (:func:`parse_plant`).
    max_order : int, optional
        The largest denominator degree accepted.

    Returns
    -------
    tuple of list of float
        ``(num, den)``, highest power first, the denominator monic.
    """
    n, d = _plant_parts(num, den, max_order,
                        lambda text, what: _poly_fractions(text, "s", what))
    if n is None or d is None:
        return parse_plant(num, den, max_order=max_order).as_floats()
    n, d = _normalised(n, d)
    return [_to_float(c) for c in n], [_to_float(c) for c in d]
