"""Plant files: the expressions (derive/plantfile.py), the exact box extremes they rely on
(derive/worst_case.py, general boxes) and the validated file object (numeric/plant.py)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import plantfile as dp
from derive import worst_case as dw
from derive.errors import InputError
from numeric import plant as npl

REPO = Path(__file__).resolve().parents[1]
R = sympy.Rational
J, b, K, L, Rr = sympy.symbols("J b K L R")
S = dp.S

DC = {
    "name": "DC motor",
    "plant": {"num": "K", "den": "s*((J*s + b)*(L*s + R) + K^2)"},
    "parameters": {"J": {"nominal": 0.01, "interval": [0.008, 0.015]}, "b": 0.1, "K": 0.01,
                   "L": 0.5, "R": 1.0},
}


def _file(**changes) -> dict:
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DC.items()}
    d["parameters"] = dict(DC["parameters"])
    for k, v in changes.items():
        if v is None:
            d.pop(k, None)
        else:
            d[k] = v
    return d


# ------------------------------------------------------------------------ expressions


def test_dc_motor_expressions():
    pe = dp.plant_expressions("K", "s*((J*s + b)*(L*s + R) + K^2)", ("J", "b", "K", "L", "R"))
    assert pe.num == (K,)
    assert [sympy.expand(c - w) for c, w in zip(pe.den, [J * L, J * Rr + b * L, b * Rr + K**2,
                                                          0], strict=True)] == [0] * 4
    assert pe.order == 3 and pe.used == frozenset("JbKLR")
    loop = dp.loop_coefficients(pe, 2, 3, 5)  # constant first
    want = [3 * K, 2 * K, 5 * K + b * Rr + K**2, J * Rr + b * L, J * L]
    assert [sympy.expand(a - w) for a, w in zip(loop, want, strict=True)] == [0] * 5


@settings(max_examples=25)
@given(st.lists(st.floats(0.1, 10.0), min_size=5, max_size=5),
       st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5)))
def test_loop_coefficients_match_numpy(values, gains):
    """The symbolic loop polynomial at a point equals numpy's s*den + num*(Kd s^2+Kp s+Ki)."""
    names = ("J", "b", "K", "L", "R")
    pe = dp.plant_expressions("K*(s + b)", "s*((J*s + b)*(L*s + R) + K^2)", names)
    sub = dict(zip(pe.symbols, map(R, values), strict=True))
    Kp, Ki, Kd = (R(g) for g in gains)
    loop = [float(c.xreplace(sub)) for c in dp.loop_coefficients(pe, Kp, Ki, Kd)]
    num = [float(c.xreplace(sub)) for c in pe.num]
    den = [float(c.xreplace(sub)) for c in pe.den]
    ref = np.polyadd(np.polymul([1.0, 0.0], den), np.polymul(num, [float(Kd), float(Kp),
                                                                  float(Ki)]))[::-1]
    np.testing.assert_allclose(loop, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("text, message", [
    ("Q*s + 1", "unknown name 'Q' at position 1 (not a declared parameter; declared: J, b"),
    ("2J*s + 1", "malformed number or missing '*'"),
    ("J s + 1", "missing operator"),
    ("s/J + 1", "division by"),
    ("s^J", "the exponent must be a constant"),
    ("__import__('os')", "unknown name '__import__'"),
    ("s + 'a'", "unexpected character"),
    ("", "is empty"),
    ("s^60", "exponent"),
])
def test_expression_errors(text, message):
    with pytest.raises(InputError) as exc:
        dp.parse_expression(text, ("J", "b"), what="plant.den")
    assert message in str(exc.value) and str(exc.value).startswith("plant.den")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("name, why", [
    ("s", "reserved"), ("epsilon", "reserved"), ("r", "reserved"), ("y0", "reserved"),
    ("i12", "reserved"), ("u_n", "reserved"), ("lambda", "keyword"), ("_x", "bad parameter"),
    ("__class__", "bad parameter"), ("1a", "bad parameter"), ("a-b", "bad parameter"),
    ("x" * 33, "longer than"), ("é", "bad parameter"),
])
def test_bad_names(name, why):
    with pytest.raises(InputError, match=why):
        dp.check_name(name)


def test_good_names():
    for n in ("R", "K", "L", "J", "b", "k_a", "Mc", "x0", "N", "I", "E", "pi", "y", "ia"):
        assert dp.check_name(n) == n


@pytest.mark.parametrize("num, den, message", [
    ("0", "s + 1", "zero gain"),
    ("J*s^3", "s^2 + 1", "improper plant"),
    ("1", "J + 1", "does not contain s"),
    ("1", "0*s", "zero polynomial"),
    ("1", "s^13 + 1", "exceeds the limit"),
])
def test_plant_errors(num, den, message):
    with pytest.raises(InputError, match=message):
        dp.plant_expressions(num, den, ("J",))


def test_common_factor():
    pe = dp.plant_expressions("(s + a)*k", "(s + a)*(s^2 + 1)", ("a", "k"))
    assert sympy.expand(dp.common_factor(pe) - (S + sympy.Symbol("a"))) == 0
    pe = dp.plant_expressions("k", "(s + a)*(s^2 + 1)", ("a", "k"))
    assert dp.common_factor(pe) == 1


def test_check_box_leading_coefficient():
    pe = dp.plant_expressions("1", "J*s^2 + s + 1", ("J",))
    dp.check_box(pe, {"J": R(1)}, {"J": (R(1, 2), R(2))})  # J > 0 on the box: fine
    with pytest.raises(InputError, match=r"vanishes in the parameter box.*\[-1, 2\]"):
        dp.check_box(pe, {"J": R(1)}, {"J": (R(-1), R(2))})
    with pytest.raises(InputError, match="is 0 at the nominal"):
        dp.check_box(pe, {"J": R(0)}, {})
    # a product that vanishes inside although both ends are positive: (J - 1)^2 + 0 at J = 1
    pe = dp.plant_expressions("1", "(J - 1)^2*s^2 + s + 1", ("J",))
    with pytest.raises(InputError, match="vanishes"):
        dp.check_box(pe, {"J": R(2)}, {"J": (R(0), R(2))})


# ------------------------------------------------------------------------ box extremes


x, y, z = sympy.symbols("x y z")


def _grid_range(expr, box, n=101):
    f = sympy.lambdify(list(box), expr, "numpy")
    axes = [np.linspace(float(a), float(b), n) for a, b in box.values()]
    v = np.asarray(f(*np.meshgrid(*axes)), dtype=float)
    v = np.broadcast_to(v, np.meshgrid(*axes)[0].shape)
    return float(v.min()), float(v.max())


def test_bernstein_vertex_values():
    e = 3 * x**2 * y - x + 2 * y**2 - 1
    box = {x: (R(-1), R(2)), y: (R(1, 2), R(3))}
    varied, degs, bc = dw.bernstein_coefficients(e, box)
    assert varied == [x, y] and degs == (2, 2)
    for ix, iy in itertools.product((0, 2), (0, 2)):
        pt = {x: box[x][ix // 2], y: box[y][iy // 2]}
        assert bc[(ix, iy)] == e.xreplace(pt)


def test_box_sign():
    box = {x: (R(0), R(1)), y: (R(1), R(2))}
    assert dw.box_sign(x * y + 1, box) == 1
    assert dw.box_sign(-x - y, box) == -1
    assert dw.box_sign(x - y + R(1, 2), box) is None
    assert dw.box_sign(sympy.Integer(0), box) == 0


@pytest.mark.parametrize("expr, box, method", [
    (x**2 - x * y + y, {x: (R(-1), R(2)), y: (R(0), R(1))}, "critical points"),
    (x * y * z - x**2 + 3 * z, {x: (R(-1), R(2)), y: (R(-2), R(1)), z: (R(1, 2), R(1))},
     "critical points"),
    (x**3 - x, {x: (R(-2), R(2))}, "critical points"),
    (x * y + 2 * x, {x: (R(1), R(2)), y: (R(0), R(3))}, "vertex (monotone)"),
    (3 * x + 2, {x: (R(1), R(1))}, "constant"),
])
def test_box_extremes_exact(expr, box, method):
    ex = dw.box_extremes(expr, box)
    assert ex.exact and method in ex.method_text
    lo, hi = _grid_range(expr, box)
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    assert float(ex.lower) <= lo + tol and float(ex.upper) >= hi - tol
    # attained: the bounds are the values at argmin/argmax
    assert abs(float(expr.xreplace(ex.argmin)) - float(ex.lower)) <= tol
    assert abs(float(expr.xreplace(ex.argmax)) - float(ex.upper)) <= tol
    # and not far from the grid extremes (the grid is within the box)
    assert lo - float(ex.lower) <= 0.05 * max(1.0, abs(lo))


def test_box_extremes_enclosure_is_an_outer_bound():
    e = -x * y**2 + (x - R(1, 3))**2 * (y + 1)
    box = {x: (R(0), R(1)), y: (R(0), R(2))}
    ex = dw.box_extremes(e, box)
    lo, hi = _grid_range(e, box, 401)
    assert float(ex.lower) <= lo + 1e-12 and float(ex.upper) >= hi - 1e-12
    if not ex.exact:
        assert "not exact" in ex.method_text
        assert float(ex.attained[1]) <= float(ex.upper)


@settings(max_examples=30)
@given(st.lists(st.integers(-4, 4), min_size=6, max_size=6),
       st.tuples(st.integers(-3, 2), st.integers(1, 3)),
       st.tuples(st.integers(-3, 2), st.integers(1, 3)))
def test_box_extremes_random_quadratics(c, bx, by):
    """Random quadratics in two variables on random boxes: the bounds enclose a dense grid,
    are attained at their argmin/argmax, and exact ones equal the true extremes (within the
    grid's resolution)."""
    e = c[0] + c[1] * x + c[2] * y + c[3] * x**2 + c[4] * x * y + c[5] * y**2
    box = {x: (R(bx[0]), R(bx[0] + bx[1])), y: (R(by[0]), R(by[0] + by[1]))}
    ex = dw.box_extremes(e, box)
    lo, hi = _grid_range(e, box, 201)
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    assert float(ex.lower) <= lo + tol and float(ex.upper) >= hi - tol
    if ex.exact:
        assert abs(float(e.xreplace({k: v for k, v in ex.argmin.items()})) - float(ex.lower)) \
            <= tol
        scale = sum(abs(v) for v in c) * 9.0
        assert lo - float(ex.lower) <= 1e-3 * scale  # grid step 3/200, slope <= scale
        assert float(ex.upper) - hi <= 1e-3 * scale


# ------------------------------------------------------------------------ the file object


def test_from_mapping_dc_motor():
    pf = npl.from_mapping(_file(), "dc.toml")
    assert pf.name == "DC motor" and pf.order == 3
    assert list(pf.box()) == ["J"] and pf.parameters["J"].nominal == R(1, 100)
    num, den = pf.as_floats()
    ref_den = np.polymul([1.0, 0.0], np.polyadd(np.polymul([0.01, 0.1], [0.5, 1.0]),
                                                [0.01**2]))
    np.testing.assert_allclose(den, ref_den / ref_den[0], rtol=1e-14)
    np.testing.assert_allclose(num, [0.01 / ref_den[0]], rtol=1e-14)
    assert pf.design.lam_rule == "auto" and pf.controller is None and pf.warnings == ()
    # generated code vs SymPy substitution
    Js = np.array([0.008, 0.01, 0.015])
    nc, dc, lc = pf.coefficients({"J": Js}, gains=(2.0, 3.0, 5.0))
    for i, jv in enumerate(Js):
        sub = {sym: (R(str(jv)) if str(sym) == "J" else pf.parameters[str(sym)].nominal)
               for sym in pf.expressions.symbols}
        want = [float(c.xreplace(sub)) for c in dp.loop_coefficients(pf.expressions, 2, 3, 5)]
        np.testing.assert_allclose(lc[i], want, rtol=1e-13)
        np.testing.assert_allclose(dc[i], [float(c.xreplace(sub)) for c in
                                           reversed(pf.expressions.den)], rtol=1e-13)
    assert nc.shape == (3, 1)
    assert pf.digest() == npl.from_mapping(_file(), "other.toml").digest()


def test_numbers_are_exact_decimals():
    pf = npl.from_mapping(_file(parameters={"J": 0.1, "b": 1e-5, "K": 3, "L": 2.5e3, "R": 1.0}))
    assert pf.parameters["J"].nominal == R(1, 10)
    assert pf.parameters["b"].nominal == R(1, 100000)
    assert pf.parameters["K"].nominal == 3 and pf.parameters["L"].nominal == 2500


def _err(data, **kw) -> str:
    with pytest.raises(InputError) as exc:
        npl.from_mapping(data, "my.toml")
    msg = str(exc.value)
    assert msg.startswith("my.toml: ") and "\n" not in msg
    return msg


@pytest.mark.parametrize("change, key, problem", [
    ({"plnt": {}}, "plnt", "unknown key"),
    ({"plant": {"num": "K", "den": "s", "dne": "1"}}, "plant.dne", "unknown key"),
    ({"plant": {"num": "K"}}, "plant.den", "missing"),
    ({"plant": {"num": 5, "den": "s"}}, "plant.num", "expected text"),
    ({"plant": {"num": "Q", "den": "s + 1"}}, "plant.num", "unknown name 'Q'"),
    ({"plant": {"num": "s^4", "den": "s*(J*s + 1)"}}, "plant.num", "improper"),
    ({"plant": {"num": "1", "den": "(J - 0.009)*s^2 + 1"}}, "plant.den", "vanishes"),
    ({"parameters": {"J": {"nominal": 0.01, "interval": [0.015, 0.008]}, "b": 0.1, "K": 0.01,
                     "L": 0.5, "R": 1.0}}, "parameters.J.interval", "empty interval"),
    ({"parameters": {"J": {"nominal": 0.02, "interval": [0.008, 0.015]}, "b": 0.1, "K": 0.01,
                     "L": 0.5, "R": 1.0}}, "parameters.J", "outside its interval"),
    ({"parameters": {"J": {"nominal": 0.01, "range": [0, 1]}, "b": 0.1, "K": 0.01,
                     "L": 0.5, "R": 1.0}}, "parameters.J.range", "unknown key"),
    ({"parameters": {"J": {"interval": [0, 1]}, "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0}},
     "parameters.J", "needs a nominal"),
    ({"parameters": {"J": float("nan"), "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0}},
     "parameters.J", "finite"),
    ({"parameters": {"J": float("inf"), "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0}},
     "parameters.J", "finite"),
    ({"parameters": {"J": True, "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0}},
     "parameters.J", "expected a number"),
    ({"parameters": {"J": "0.01", "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0}},
     "parameters.J", "expected a number"),
    ({"parameters": {"J": 0.01, "b": 0.1, "K": 0.01, "L": 0.5, "R": 1.0, "s": 1}},
     "parameters.s", "reserved"),
    ({"parameters": 3}, "parameters", "expected a table"),
    ({"design": {"q": [1, 1]}}, "design.q", "order 3"),
    ({"design": {"q": [1, -1, 1]}}, "design.q", ">= 0"),
    ({"design": {"q": "1,1,1"}}, "design.q", "expected a list"),
    ({"design": {"r": 0}}, "design.r", "must be positive"),
    ({"design": {"lam_rule": "fastest"}}, "design.lam_rule", "unknown lambda rule"),
    ({"design": {"delta": 1.0}}, "design.delta", "coefficient"),
    ({"design": {"weights": 1}}, "design.weights", "unknown key"),
    ({"design": {}, "controller": {"Kp": 1, "Ki": 1}}, "controller", "not both"),
    ({"controller": {"Kp": 1}}, "controller.Ki", "missing"),
    ({"analysis": {"bounds": ["Q"]}}, "analysis.bounds", "unknown parameter 'Q'"),
    ({"analysis": {"bounds": "J"}}, "analysis.bounds", "list of parameter names"),
    ({"analysis": {"samples": -1}}, "analysis.samples", "integer"),
    ({"analysis": {"horizon": 0}}, "analysis.horizon", "positive"),
    ({"name": ""}, "name", "non-empty"),
])
def test_validation_errors(change, key, problem):
    msg = _err(_file(**change))
    assert f"my.toml: {key}" in msg and problem in msg, msg


def test_unused_parameter_warns_and_bounds_on_it_fails():
    params = dict(DC["parameters"], unused=2.0)
    pf = npl.from_mapping(_file(parameters=params), "w.toml")
    assert any("unused" in w and "does not occur" in w for w in pf.warnings)
    msg = _err(_file(parameters=params, analysis={"bounds": ["unused"]}))
    assert "does not occur in the plant" in msg


def test_hidden_mode_warns():
    pf = npl.from_mapping({"plant": {"num": "s + a", "den": "(s + a)*(s + 2)"},
                           "parameters": {"a": 1.0}})
    assert any("share the factor" in w for w in pf.warnings) and pf.hidden_factor == "a + s"


def test_load_errors(tmp_path):
    with pytest.raises(InputError, match="nothere.toml: file not found"):
        npl.load(tmp_path / "nothere.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n[plant", encoding="utf-8")
    with pytest.raises(InputError, match="bad.toml: not valid TOML"):
        npl.load(bad)
    with pytest.raises(InputError, match="is a folder"):
        npl.load(tmp_path)
    good = tmp_path / "dc.toml"
    good.write_text((REPO / "examples" / "dc_motor.toml").read_text(), encoding="utf-8")
    link = tmp_path / "link.toml"
    link.symlink_to(good)
    assert npl.load(link).name == "DC motor, position"


def test_dc_motor_example_is_the_format_example():
    pf = npl.load(REPO / "examples" / "dc_motor.toml")
    assert pf.name == "DC motor, position"
    assert pf.expressions.num_text == "K"
    assert pf.expressions.den_text == "s*((J*s + b)*(L*s + R) + K^2)"
    assert pf.parameters["J"].interval == (R(8, 1000), R(15, 1000))
    assert pf.design.q == (1.0, 1.0, 1.0) and pf.analysis.bounds == ("J",)
