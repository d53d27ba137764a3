"""Formulas as readable plain text: what a report formula shows without JavaScript, in print and
to screen readers (the report renders its LaTeX with KaTeX; this is the fallback text).

``sympy.sstr`` is Python syntax (``l**2*m**2``, ``sqrt(x)``, ``Eq(a, b)``, ``Matrix([[...]])``):
machine-readable, and kept where a machine reads it (CSV files, ``ledger.json``).  For people
:func:`plain` writes the same expression with

- ``^`` for a power and ``·`` for a product: ``l^2·m^2``, ``(s + 1)^3``, ``x^(1/3)``;
- ``√(x)`` for a square root, ``|x|`` for an absolute value, ``π``, ``∞``, ``i`` for the
  imaginary unit;
- Greek symbol names as letters (``omega_n`` -> ``ω_n``, ``lambda4`` -> ``λ4``, as
  ``sympy.latex`` names them);
- ``a = b``, ``a ≠ b``, ``a ≤ b`` for relations; a matrix as ``[a, b; c, d]``;
- floats without trailing zeros (``0.5``, not ``0.500000000000000``: the digits of
  ``sympy.latex``).

The terms, factors and their order are exactly those of ``sympy.sstr`` (the same printer, a
:class:`sympy.printing.str.StrPrinter` subclass), so the text is complete: never cut.

:func:`readable` applies the same spelling to a text already in SymPy's str form (an expression
the thesis transcription stores as ``"Kd1*w**2"``): token by token, never evaluated.
:func:`readable_expression` does so only for a text that :mod:`derive.parse`'s tokenizer reads
as an arithmetic expression (names, numbers, ``+ - * / ** ^``, parentheses) with an operator;
any other text (a word, a sentence) is returned as it is.

We write this small printer because SymPy has none between ``sstr`` (Python syntax) and
``pretty`` (a two-dimensional drawing over several lines, which does not wrap in a table cell).
"""

from __future__ import annotations

import re

from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pretty.pretty_symbology import greek_unicode
from sympy.printing.str import StrPrinter

from derive.errors import InputError
from derive.parse import _tokenize

__all__ = ["MUL", "POW", "PlainTextPrinter", "plain", "readable", "readable_expression"]

#: The product and power signs of the plain text.
MUL = "·"
POW = "^"

#: Greek letter names (``sympy.latex`` renders a symbol named so as the letter).
_GREEK = dict(greek_unicode)

#: One token of a text in SymPy's str form: a number (digits before names, so that the ``e`` of
#: ``1e-5`` is not a name), a name, ``**``, or any other single character.
_TOKEN_RE = re.compile(r"(?P<num>(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
                       r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<pow>\*\*)|(?P<other>.)",
                       re.DOTALL)
#: A Greek letter name with an optional number after it: ``omega``, ``lambda4``
_GREEK_PIECE_RE = re.compile(r"(?P<name>[A-Za-z]+)(?P<digits>[0-9]*)")

_RELATIONS = {"==": "=", "!=": "≠", "<=": "≤", ">=": "≥", "<": "<", ">": ">"}


def _name(name: str) -> str:
    """A symbol name with its Greek pieces as letters: ``omega_n`` -> ``ω_n``."""
    pieces = name.split("_")
    out = []
    for piece in pieces:
        m = _GREEK_PIECE_RE.fullmatch(piece)
        if m and m.group("name") in _GREEK:
            piece = _GREEK[m.group("name")] + m.group("digits")
        out.append(piece)
    return "_".join(out)


def _split_top(text: str) -> list[str] | None:
    """``text`` split at its commas outside brackets/parentheses (``None`` if unbalanced)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
            if depth < 0:
                return None
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    if depth:
        return None
    parts.append(text[start:])
    return parts


def _matrices(text: str) -> str:
    """``Matrix([[a, b], [c, d]])`` (SymPy's str form of a matrix, over several lines) as
    ``[a, b; c, d]``; anything that is not of that form is left as it is."""
    out, i = [], 0
    for m in _MATRIX_RE.finditer(text):
        if m.start() < i:
            continue
        depth, j = 0, m.end() - 1  # from the "(" after Matrix to its ")"
        for j in range(m.end() - 1, len(text)):
            if text[j] in "([":
                depth += 1
            elif text[j] in ")]":
                depth -= 1
            if depth == 0:
                break
        inner = text[m.end():j].strip()
        rows = _split_top(inner[1:-1]) if inner.startswith("[") and inner.endswith("]") \
            else None
        if depth or not rows or not all(r.strip().startswith("[") and r.strip().endswith("]")
                                        for r in rows):
            continue
        cells = ["; ".join(", ".join(c.strip() for c in (_split_top(r.strip()[1:-1]) or []))
                           for r in rows)]
        out += [text[i:m.start()], "[" + cells[0] + "]"]
        i = j + 1
    return "".join(out) + text[i:] if out else text


#: ``Matrix(`` as a name (not the end of a longer name)
_MATRIX_RE = re.compile(r"(?<![A-Za-z0-9_])Matrix\(")


def readable(text: str) -> str:
    """A text in SymPy's str form with the plain-text spelling of :func:`plain`: ``**`` -> ``^``,
    ``*`` -> ``·``, ``sqrt(`` -> ``√(``, ``Matrix([[a, b], [c, d]])`` -> ``[a, b; c, d]``,
    Greek names -> letters (a name before ``(`` is a function and is kept, except ``sqrt``).
    Nothing is evaluated; spaces are kept.

    Parameters
    ----------
    text : str
        A text in SymPy's str form.

    Examples
    --------
    >>> readable("Kd1*w**2")
    'Kd1·w^2'
    """
    out = []
    tokens = list(_TOKEN_RE.finditer(_matrices(str(text))))
    for i, m in enumerate(tokens):
        kind, tok = m.lastgroup, m.group()
        if kind == "pow":
            out.append(POW)
        elif kind == "other" and tok == "*":
            out.append(MUL)
        elif kind == "name":
            nxt = tokens[i + 1].group() if i + 1 < len(tokens) else ""
            if nxt == "(":
                out.append("√" if tok == "sqrt" else tok)
            else:
                out.append(_name(tok))
        else:
            out.append(tok)
    return "".join(out)


def readable_expression(text: str) -> str:
    """:func:`readable` of ``text`` when :mod:`derive.parse` tokenizes it as an arithmetic
    expression with at least one operator and no two operands side by side (a name before
    ``(`` is a function call: ``sqrt(x)``): ``"Kd1*w**2"`` -> ``"Kd1·w^2"``; otherwise ``text``
    unchanged (``"stable"``, ``"see (3.4) and *"``).

    Parameters
    ----------
    text : str
        Any text.

    Examples
    --------
    >>> readable_expression("Kd1*w**2"), readable_expression("stable")
    ('Kd1·w^2', 'stable')
    """
    if not isinstance(text, str):
        return text
    names = tuple(sorted(set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text))))
    try:
        tokens = _tokenize(text, names, "expression")
    except InputError:
        return text
    if not any(t.kind == "op" and t.text not in "()" for t in tokens):
        return text
    for prev, tok in zip(tokens, tokens[1:], strict=False):
        ends = prev.kind in ("num", "var") or prev.text == ")"
        starts = tok.kind in ("num", "var") or (tok.text == "(" and prev.kind != "var")
        if ends and starts:  # two operands side by side: words, not an expression
            return text
    return readable(text)


class PlainTextPrinter(StrPrinter):
    """``sympy.sstr`` with relations, matrices, absolute values and constants written as a
    person reads them (:func:`plain` finishes the spelling with :func:`readable`)."""

    printmethod = "_plaintext"
    _default_settings = {**StrPrinter._default_settings, "full_prec": False}

    def _print_Relational(self, expr):
        op = _RELATIONS.get(expr.rel_op)
        if op is None:  # pragma: no cover - every SymPy relation is in the table
            return super()._print_Relational(expr)
        prec = PRECEDENCE["Relational"]  # also for Eq/Ne (SymPy gives them a product's)
        return (f"{self.parenthesize(expr.lhs, prec)} {op} "
                f"{self.parenthesize(expr.rhs, prec)}")

    def _print_MatrixBase(self, expr):
        return "[" + "; ".join(", ".join(self._print(expr[i, j]) for j in range(expr.cols))
                               for i in range(expr.rows)) + "]"

    def _print_Abs(self, expr):
        return f"|{self._print(expr.args[0])}|"

    def _print_ImaginaryUnit(self, expr):
        return "i"

    def _print_Infinity(self, expr):
        return "∞"

    def _print_NegativeInfinity(self, expr):
        return "-∞"

    def _print_Pi(self, expr):
        return "π"

    def _print_Exp1(self, expr):
        return "e"


def plain(expr) -> str:
    """The readable plain text of a SymPy object (see the module docstring), complete.  Text is
    refused (``TypeError``): a text is not an expression until :mod:`derive.parse` reads it.

    Parameters
    ----------
    expr : sympy.Basic
        The SymPy object.

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> plain(x**2 / 3 + sympy.sqrt(2))
    'x^2/3 + √(2)'
    """
    if isinstance(expr, str):
        raise TypeError("plain() takes a SymPy object, not text (see readable_expression)")
    return readable(PlainTextPrinter().doprint(expr))
