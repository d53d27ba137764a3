"""Structured text of the report: what a study's section (and a table cell) says, as JSON data.

A study writes no HTML.  A section is a list of *blocks*, each a one-key object; text inside
blocks is a list of *inline parts*, each a plain string or a one-key object::

    {"p": [parts]}                       a paragraph
    {"ul": [[parts], ...]}               a list (one parts list per item)
    {"h": [parts]}                       a sub-heading
    {"pre": "text"}                      preformatted text
    {"table": {"header": [[parts], ...], "rows": [[[parts], ...], ...]}}
                                         a small table of text (study tables with claims are
                                         StudyOutput.table, not this)

    "text"  {"code": "text"}  {"em": "text"}  {"strong": "text"}  {"sub": "text"}
    {"sup": "text"}  {"math": "LaTeX", "text": "the same in plain text"[, "str": "SymPy str form"]}

Formulas are :func:`math` parts, made where the SymPy expression is: its LaTeX
(``sympy.latex``), its readable plain text (:func:`derive.plaintext.plain`: ``l^2·m^2``,
``√(x)``, ``ω_n``; complete, never cut) and, where that differs, its SymPy str form
(``sympy.sstr``: ``l**2*m**2``, machine-readable).  The report renders the LaTeX with KaTeX;
without JavaScript, in print and for screen readers it shows the plain text; CSV files get the
str form (:func:`machine_text`) and LaTeX files the LaTeX.  A table cell of
:meth:`reports.study.StudyOutput.table` may be a :func:`math` part as well.

The report treats this data as untrusted (the study cache is read back from disk):
:func:`blocks` turns *any* JSON into the canonical form above (unknown shapes become their text),
and the templates escape every string (Jinja autoescape), so no study output is ever inserted as
markup.
"""

from __future__ import annotations

import re
from typing import Any

#: Inline part kinds (besides plain strings) and block kinds.
INLINE = ("code", "em", "strong", "sub", "sup", "math")
BLOCKS = ("p", "ul", "h", "pre", "table")
#: The keys of a formula part.
_MATH_KEYS = frozenset({"math", "text", "str"})
#: A plain name (the left side of an :func:`equation` that SymPy can write as a symbol).
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


# ---------------------------------------------------------------------------------------------
# constructors (used by the studies)


def code(text: Any) -> dict:
    return {"code": str(text)}


def em(text: Any) -> dict:
    return {"em": str(text)}


def strong(text: Any) -> dict:
    return {"strong": str(text)}


def sub(text: Any) -> dict:
    return {"sub": str(text)}


def sup(text: Any) -> dict:
    return {"sup": str(text)}


def math(expr: Any = None, *, tex: str | None = None, text: str | None = None) -> dict:
    """A formula: from a SymPy object (``sympy.latex``, :func:`derive.plaintext.plain` and
    ``sympy.sstr`` of it), or given as ``tex`` and ``text``.  ``tex`` may be combined with
    ``expr`` to override the LaTeX only (e.g. ``... = 0`` around an expression).  A given
    ``text`` in SymPy's str form (``Kd*w**2``) is kept as the str form and shown respelled
    (:func:`derive.plaintext.readable`: ``Kd·w^2``)."""
    from derive import plaintext

    if expr is not None:
        import sympy

        tex = sympy.latex(expr) if tex is None else tex
        if text is None:
            return _formula(tex, plaintext.plain(expr), sympy.sstr(expr))
    if tex is None:
        raise ValueError("math() needs an expression or tex=")
    if text is None:
        raise ValueError("math(tex=...) needs text=, the formula in plain text (the LaTeX is "
                         "not readable as text)")
    return _formula(tex, plaintext.readable(text), text)


def _formula(tex: str, text: str, str_form: str) -> dict:
    out = {"math": str(tex), "text": str(text)}
    if str_form != text:
        out["str"] = str(str_form)
    return out


def equation(lhs: str, expr: Any, *, lhs_tex: str | None = None) -> dict:
    r"""``lhs = expr`` as one formula: ``lhs`` is the left side in plain text, ``lhs_tex`` its
    LaTeX (default: a name such as ``delta4`` as SymPy writes the symbol, ``\delta_{4}``;
    other text as it is)."""
    import sympy

    from derive import plaintext

    if lhs_tex is None:
        lhs_tex = sympy.latex(sympy.Symbol(lhs)) if _NAME.fullmatch(lhs) else lhs
    return _formula(f"{lhs_tex} = {sympy.latex(expr)}",
                    f"{plaintext.readable(lhs)} = {plaintext.plain(expr)}",
                    f"{lhs} = {sympy.sstr(expr)}")


def _parts(args) -> list:
    out: list = []
    for a in args:
        if isinstance(a, (list, tuple)):
            out.extend(_parts(a))
        elif isinstance(a, dict):
            out.append(a)
        else:
            out.append(str(a))
    return out


def p(*parts: Any) -> dict:
    """A paragraph of inline parts (strings, :func:`code`, :func:`math`, ...)."""
    return {"p": _parts(parts)}


def ul(*items: Any) -> dict:
    """A list; each item is one part or a list/tuple of parts."""
    return {"ul": [_parts(i if isinstance(i, (list, tuple)) else [i]) for i in items]}


def h(*parts: Any) -> dict:
    """A sub-heading inside a section."""
    return {"h": _parts(parts)}


def pre(text: Any) -> dict:
    return {"pre": str(text)}


def table(header: list, rows: list[list]) -> dict:
    """A small text table inside a section; cells are one part or a list/tuple of parts."""
    def cell(c):
        return _parts(c if isinstance(c, (list, tuple)) else [c])

    return {"table": {"header": [cell(c) for c in header],
                      "rows": [[cell(c) for c in row] for row in rows]}}


# ---------------------------------------------------------------------------------------------
# reading (used by the renderer and the tests): any JSON -> the canonical form


def _text(x: Any) -> str:
    if isinstance(x, str):
        return x
    if x is None:
        return ""
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, (int, float)):
        return repr(x) if isinstance(x, float) else str(x)
    if isinstance(x, list):
        return " ".join(_text(v) for v in x)
    if isinstance(x, dict):
        return " ".join(_text(v) for _, v in sorted(x.items()))
    return str(x)


def part(x: Any) -> str | dict:
    """One inline part in canonical form: a string, or ``{kind: text}`` (``math`` with its
    ``text`` and, if given, its ``str`` form); anything else becomes its text."""
    if isinstance(x, dict) and len(x) in (1, 2, 3):
        if "math" in x and set(x) <= _MATH_KEYS:
            tex = _text(x["math"])
            out = {"math": tex, "text": _text(x.get("text", tex))}
            if "str" in x:
                out["str"] = _text(x["str"])
            return out
        if len(x) == 1:
            (kind, value), = x.items()
            if kind in INLINE and kind != "math":
                return {kind: _text(value)}
    return _text(x)


def parts(x: Any) -> list:
    """A list of inline parts in canonical form (a single part is a list of one)."""
    items = x if isinstance(x, list) else [x]
    return [part(v) for v in items]


def block(x: Any) -> dict:
    """One block in canonical form (an unknown block is a paragraph of its text)."""
    if isinstance(x, dict) and len(x) == 1:
        (kind, value), = x.items()
        if kind in ("p", "h"):
            return {kind: parts(value)}
        if kind == "ul" and isinstance(value, list):
            return {"ul": [parts(i) for i in value]}
        if kind == "pre":
            return {"pre": _text(value)}
        if kind == "table" and isinstance(value, dict):
            rows = value.get("rows", [])
            return {"table": {
                "header": [parts(c) for c in value.get("header", [])]
                if isinstance(value.get("header"), list) else [],
                "rows": [[parts(c) for c in r] if isinstance(r, list) else [parts(r)]
                         for r in (rows if isinstance(rows, list) else [rows])]}}
    return {"p": parts(x if isinstance(x, (str, list)) else _text(x))}


def blocks(x: Any) -> list[dict]:
    """A section's blocks in canonical form (see the module docstring); never raises."""
    return [block(b) for b in (x if isinstance(x, list) else [x])]


def plain(x: Any) -> str:
    """The plain text of blocks, parts or a part (math as its text): for tests, CSV and
    searching."""
    if isinstance(x, str):
        return x
    if isinstance(x, list):
        is_blocks = any(isinstance(v, dict) and len(v) == 1 and next(iter(v)) in BLOCKS
                        for v in x)
        texts = [plain(v) for v in x]
        return "\n".join(t for t in texts if t) if is_blocks else "".join(texts)
    if isinstance(x, dict):
        if "math" in x:
            return _text(x.get("text", x["math"]))
        if len(x) == 1:
            (kind, value), = x.items()
            if kind == "table" and isinstance(value, dict):
                rows = [value.get("header", []), *value.get("rows", [])]
                return "\n".join(" | ".join(plain(c) for c in r) for r in rows
                                  if isinstance(r, list))
            if kind == "ul" and isinstance(value, list):
                return "\n".join(plain(i) for i in value)
            return plain(value)
    return _text(x)


def is_math(x: Any) -> bool:
    """Whether a table cell is a formula (:func:`math`)."""
    return isinstance(x, dict) and "math" in x and set(x) <= _MATH_KEYS


def machine_text(x: dict) -> str:
    """The text of a formula part for machines (CSV): its SymPy str form where it has one, else
    its plain text."""
    return _text(x.get("str", x.get("text", x.get("math"))))
