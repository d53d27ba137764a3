"""derive.codegen's scalar ``math`` backend and ``cse=False`` (the replacements of ``lambdify``).

The code generator is the one place a SymPy formula becomes a numeric function
(tests/test_layering.py).  Its scalar backend must do what ``lambdify(..., "math", cse=True)``
did in the nonlinear loops, and ``cse=False`` what a plain ``lambdify`` did (tuning rules,
worst-case coefficients), bit for bit: the regenerated report does not move when the call sites
switch.  Checked on random expression trees (hypothesis) and on the project's own formulas.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st

from derive import codegen

SYMS = sympy.symbols("a b c x0 thd")  # ``x0`` clashes with lambdify's own CSE names


@pytest.fixture(autouse=True)
def gen_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    codegen.clear_memory_cache()
    yield
    codegen.clear_memory_cache()


def _leaf():
    return st.one_of(st.sampled_from(SYMS),
                     st.integers(1, 9).map(sympy.Integer),
                     st.floats(0.1, 9.0).map(lambda v: sympy.Float(v, 17)))


def _tree(children):
    unary = st.tuples(st.sampled_from([sympy.sin, sympy.cos, sympy.exp, lambda e: e**2]),
                      children).map(lambda t: t[0](t[1]))
    binary = st.tuples(st.sampled_from(["+", "*", "/", "-"]), children, children).map(
        lambda t: {"+": t[1] + t[2], "*": t[1] * t[2], "-": t[1] - t[2],
                   "/": t[1] / (t[2] ** 2 + 1)}[t[0]])
    return st.one_of(unary, binary)


EXPR = st.recursive(_leaf(), _tree, max_leaves=12)
POINT = st.lists(st.floats(-2.0, 2.0), min_size=len(SYMS), max_size=len(SYMS))


def _same(u: float, v: float) -> bool:
    return (math.isnan(u) and math.isnan(v)) or u == v


@given(st.lists(EXPR, min_size=1, max_size=3), POINT)
def test_math_backend_is_lambdify_with_cse_bit_for_bit(exprs, point):
    reference = sympy.lambdify(SYMS, exprs, modules="math", cse=True)
    f = codegen.generate("scalar_check", {f"o{k}": e for k, e in enumerate(exprs)}, SYMS,
                         backend="math")
    try:
        want = [float(v) for v in reference(*point)]
    except (OverflowError, ZeroDivisionError, ValueError):
        return  # the reference itself fails at this point; nothing to compare
    got = f(*point)
    assert all(isinstance(v, float) for v in got.values())
    assert all(_same(w, g) for w, g in zip(want, got.values(), strict=True)), (want, got)


@given(EXPR, st.lists(POINT, min_size=1, max_size=20))
def test_numpy_backend_without_cse_is_plain_lambdify(expr, points):
    X = np.array(points, dtype=float).T
    reference = sympy.lambdify(SYMS, expr, "numpy")
    f = codegen.generate("array_check", {"c": expr}, SYMS, cse=False)
    with np.errstate(all="ignore"):
        want = np.broadcast_to(np.asarray(reference(*X), dtype=float), X.shape[1:])
        got = f(*X)["c"]
    assert np.array_equal(want, got, equal_nan=True)


def test_math_backend_source_is_scalar_and_says_so():
    x, y = sympy.symbols("x y")
    source = codegen.generate_source("s", {"u": sympy.sin(x + y) + sympy.cos(x + y)}, (x, y),
                                     backend="math")
    assert "import math" in source and "numpy" not in source
    assert "math.sin" in source and "x0 = " in source  # the CSE pass ran
    plain = codegen.generate_source("s", {"u": sympy.sin(x + y) + sympy.cos(x + y)}, (x, y),
                                    backend="math", cse=False)
    assert "x0 = " not in plain


def test_unknown_backend_is_refused():
    x = sympy.Symbol("x")
    with pytest.raises(ValueError, match="backend must be one of"):
        codegen.generate("bad", {"u": x}, (x,), backend="fortran")


def test_the_pendulum_accelerations_equal_lambdify():
    """The scalar accelerations of the nonlinear loop (numeric/pendulum_loop.py)."""
    from derive.models import cips as dcips
    from numeric.models import cips as mcips

    S = dcips.symbols()
    G = dcips.grouped_equations_of_motion()
    args = (S.xd, S.th, S.thd, S.F, S.sigma, S.kappa, S.Mt, S.g, S.b, S.d)
    reference = sympy.lambdify(args, (G.xdd, G.thdd), modules="math", cse=True)
    f = mcips.accelerations_fn("math")
    rng = np.random.default_rng(7)
    for _ in range(200):
        x = [float(v) for v in rng.normal(size=len(args))]
        want = reference(*x)
        got = f(*x)
        assert (got["xdd"], got["thdd"]) == tuple(want)


def test_matrix_outputs_and_the_one_cse_pass():
    """A matrix output joins the CSE pass; numpy: shape broadcast + (rows, cols); math: rows."""
    x, y = sympy.symbols("x y")
    A = sympy.Matrix([[sympy.sin(x + y), x * y], [sympy.cos(x + y), 1]])
    exprs = {"A": A, "s": sympy.sin(x + y) * 2}
    f = codegen.generate("matrix_check", exprs, (x, y))
    X, Y = np.linspace(0, 1, 5), np.linspace(1, 2, 5)
    out = f(X, Y)
    assert out["A"].shape == (5, 2, 2) and out["s"].shape == (5,)
    for k in range(5):  # against SymPy's own evaluation, entry by entry (1 ulp: libm vs mpmath)
        ref = np.array(A.subs({x: X[k], y: Y[k]}).evalf(17), dtype=float)
        np.testing.assert_allclose(out["A"][k], ref, rtol=1e-15, atol=0)
    assert f(0.3, 0.4)["A"].shape == (2, 2)
    g = codegen.generate("matrix_check_math", exprs, (x, y), backend="math")
    got = g(0.3, 0.4)
    assert isinstance(got["A"], list) and len(got["A"]) == 2 and len(got["A"][0]) == 2
    np.testing.assert_array_equal(np.array(got["A"]), f(0.3, 0.4)["A"])
    src = codegen.generate_source("matrix_check", exprs, (x, y))
    assert src.count("numpy.sin(") == 1  # sin(x + y) computed once for A and s


def test_argument_docs_are_in_the_generated_docstring():
    x, y = sympy.symbols("x y")
    f = codegen.generate("documented", {"u": x + y}, (x, y),
                         arg_docs={"x": "cart position (m)", "y": "angle (rad)"})
    doc = inspect.cleandoc(f.__doc__)
    assert "Parameters\n" in doc and "x : array_like\n    cart position (m)" in doc
    assert "y : array_like\n    angle (rad)" in doc
    assert f(x=1.0, y=2.0)["u"] == 3.0  # named (keyword) arguments
    with pytest.raises(ValueError, match="arg_docs names no argument"):
        codegen.generate("documented", {"u": x}, (x,), arg_docs={"z": "?"})
