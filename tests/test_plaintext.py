"""derive/plaintext.py: formulas as readable plain text (the report's no-JavaScript/print text).

The law: the plain text is the same expression, only spelled for people.  Respelled back
(``^`` -> ``**``, ``·`` -> ``*``, Greek letters -> their names) and read by the project's
restricted parser (:mod:`derive.parse`, never ``sympify``) it is the expression again, for random
polynomials in several symbols built unexpanded (powers of sums, products, negative and
fractional coefficients: every precedence case of ``^``, ``·``, unary minus and parentheses).
"""

from __future__ import annotations

import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st
from sympy.printing.pretty.pretty_symbology import greek_unicode

from derive import plaintext
from derive.parse import _Parser, _tokenize

NAMES = ("x", "y", "K_d", "omega_n", "lambda4", "b2")
SYMS = sympy.symbols(NAMES)
LETTERS = {v: k for k, v in greek_unicode.items() if k != "lamda"}


def _back(text: str) -> str:
    """The plain text respelled as SymPy's str form (the inverse of the spelling only)."""
    text = text.replace("·", "*").replace("^", "**")
    return "".join(LETTERS.get(ch, ch) for ch in text)


def _parse(text: str) -> sympy.Poly:
    return _Parser(_tokenize(text, NAMES, "plain text"), SYMS, "plain text").parse()


coefficients = st.fractions(min_value=-20, max_value=20, max_denominator=12).map(
    lambda f: sympy.Rational(f.numerator, f.denominator))
atoms = st.one_of(st.sampled_from(SYMS), coefficients)


def _combine(children):
    return st.one_of(
        st.tuples(children, children).map(lambda ab: sympy.Add(*ab)),
        st.tuples(children, children).map(lambda ab: sympy.Mul(*ab)),
        st.tuples(children, st.integers(0, 4)).map(lambda be: sympy.Pow(be[0], be[1])),
        children.map(lambda a: -a),
    )


polynomials = st.recursive(atoms, _combine, max_leaves=10)


@given(polynomials)
def test_plain_text_reads_back_as_the_same_polynomial(expr):
    text = plaintext.plain(expr)
    assert "**" not in text and "*" not in text
    gens = [s for s in SYMS if s.name in NAMES]
    assert _parse(_back(text)) == sympy.Poly(expr, *gens, domain=sympy.QQ), text


@given(polynomials.filter(lambda e: not e.is_Symbol))
def test_str_form_respelled_is_the_plain_text(expr):
    """A value stored in SymPy's str form shows exactly as the formula's plain text would (a
    name alone is a word, kept: ``readable_expression`` respells expressions only)."""
    assert plaintext.readable_expression(sympy.sstr(expr)) == plaintext.plain(expr)


x, y = sympy.symbols("x y")
omega_n, zeta, lam, K_d = sympy.symbols("omega_n zeta lambda K_d")


@pytest.mark.parametrize("expr, text", [
    (x**2 * y**2, "x^2·y^2"),
    ((x + 1) ** 3 / (2 * y), "(x + 1)^3/(2·y)"),
    (x ** sympy.Rational(1, 3), "x^(1/3)"),
    (x ** -2, "x^(-2)"),
    (sympy.sqrt(x + 1) / y, "√(x + 1)/y"),
    (1 / sympy.sqrt(x), "1/√(x)"),
    (-x**2, "-x^2"),
    (K_d * omega_n**2 + 2 * zeta * omega_n, "K_d·ω_n^2 + 2·ω_n·ζ"),  # sstr's order of factors
    (sympy.Symbol("lambda4") - lam, "-λ + λ4"),
    (sympy.Eq(x, y + 1), "x = y + 1"),
    (sympy.Le(x, 2), "x ≤ 2"),
    (sympy.Ne(x, 2), "x ≠ 2"),
    (sympy.Matrix([[1, x], [y**2, 2]]), "[1, x; y^2, 2]"),
    (sympy.Matrix([x, y]), "[x; y]"),
    (sympy.Abs(x - 1), "|x - 1|"),
    (sympy.I * x + sympy.pi, "i·x + π"),
    (sympy.oo, "∞"),
    (sympy.exp(-x * y), "exp(-x·y)"),
    (sympy.Float(0.5) * x, "0.5·x"),
    (sympy.Float(1.25e-8) * x, "1.25e-8·x"),
])
def test_plain_text_of_hand_cases(expr, text):
    assert plaintext.plain(expr) == text


def test_plain_text_is_complete():
    """A long expression is never cut: every term is in the text."""
    expr = sympy.expand((x + 2 * y + 3) ** 9)
    text = plaintext.plain(expr)
    assert len(sympy.Add.make_args(expr)) == 55 == text.count(" + ") + 1
    assert "..." not in text and "…" not in text


def test_plain_refuses_text():
    with pytest.raises(TypeError, match="not text"):
        plaintext.plain("x**2")


@pytest.mark.parametrize("text, shown", [
    ("Kd1*w**2", "Kd1·w^2"),
    ("(a3 + w**2)/b2", "(a3 + w^2)/b2"),
    ("b2/(-a0 + a1*lambda)", "b2/(-a0 + a1·λ)"),
    ("1e-5*s", "1e-5·s"),
    ("sqrt(x)*y", "√(x)·y"),  # names, parentheses, operators: respelled
    ("stable", "stable"),  # a word
    ("12", "12"),  # a number has no operator
    ("see (3.4) and *", "see (3.4) and *"),  # no expression
    ("lambda", "lambda"),  # a word alone, not respelled
])
def test_readable_expression(text, shown):
    assert plaintext.readable_expression(text) == shown


def test_readable_matrix_str_form():
    """A matrix stored in SymPy's str form (over several lines) reads as the printer writes it."""
    b0, b1, b2 = sympy.symbols("b0 b1 b2")
    A = sympy.Matrix([[0, 1, 0], [0, 0, 1], [-b0, -b1, -b2**2]])
    assert plaintext.readable(sympy.sstr(A)) == plaintext.plain(A) == \
        "[0, 1, 0; 0, 0, 1; -b0, -b1, -b2^2]"
    assert plaintext.readable("x*" + sympy.sstr(sympy.Matrix([1, b0]))) == "x·[1; b0]"
    for text in ("Matrix(3)", "MyMatrix([[1]])", "Matrix([[1]"):  # not a matrix: kept
        assert plaintext.readable(text) == text


def test_readable_never_evaluates():
    """The respelling is textual: Python in the text is not run, only its operators respelled."""
    text = "__import__('os').system('x')*2"
    assert plaintext.readable_expression(text) == text  # not an arithmetic expression
    assert plaintext.readable(text) == "__import__('os').system('x')·2"
    assert plaintext.readable("a**b*c") == "a^b·c"
    assert plaintext.readable("sqrt(x)*gamma(y)*gamma") == "√(x)·gamma(y)·γ"
