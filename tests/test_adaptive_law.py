"""derive.adaptive: the adaptive law (4.8)-(4.14), its ratio-of-rates form and the thesis's
four printed laws (4.35), (4.53), (5.157)-(5.161), (6.39), with numeric cross-checks."""

import math

import control
import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.adaptive import law, law_general, on_trajectory, sig, thesis_law, time_derivative
from derive.errors import InputError

y, i = (lambda k: sig("y", k)), (lambda k: sig("i", k))
REL_TOL = 1e-8
"""Relative tolerance of the identity v = b0 di/dt along a simulated trajectory (round-off of
C A^k x in double precision; the scale is the sum of the magnitudes of v's terms)."""
FD_TOL = 1e-4
"""Relative tolerance of dy/dt from the state-space model against a central difference of the
simulated output (dt = 1 ms, error O(dt^2 y''')), relative to max |dy/dt|."""


@pytest.mark.parametrize("q", range(1, 6))
def test_reduction_general_orders_1_to_5(q):
    for m in range(q + 1):
        lw = law_general(q, m)
        assert lw.reduces
        b0 = sympy.Symbol("b0")
        assert sympy.cancel(lw.denominator_on_trajectory - b0 * i(1)) == 0
        # the derived (4.14) is the sum a_k y^(k+1) - sum_{j>=1} b_j i^(j+1)
        assert sympy.expand(lw.denominator - lw.printed["(4.14)"]) == 0
        verdicts = lw.compare()
        holds = [v for v in verdicts if v.label == "(4.12)"]
        # not di/dy; it is di/dt; the literal (inconsistent) derivative orders are not
        literal = [False] * (2 if m >= 2 else 1)
        assert [v.holds for v in holds] == [False, True, *literal]
        assert all(v.holds for v in verdicts if v.label in ("(4.13)", "(4.14)"))


def test_chain_rule_pieces():
    lw = law([2, 3], [1, 4, 5])
    assert lw.de_dy == y(0) - sympy.Symbol("r")
    assert lw.di_dw == sympy.Symbol("u_n")
    assert sympy.expand(lw.plant_rate - time_derivative(lw.plant_equation)) == 0
    # v = a0 y1 + a1 y2 + a2 y3 - b1 i2 for (2 s + 3)/(s^2 + 4 s + 5)
    assert sympy.expand(lw.denominator - (5 * y(1) + 4 * y(2) + y(3) - 2 * i(2))) == 0
    assert sympy.cancel(lw.gradient - lw.de_dy * lw.di_dw * 3 * y(1) / lw.denominator) == 0


def test_a_wrong_law_does_not_reduce():
    # the check can fail: a denominator missing the b1 term is not b0 di/dt
    lw = law([2, 3], [1, 4, 5])
    wrong = 5 * y(1) + 4 * y(2) + y(3)
    assert sympy.cancel(on_trajectory(wrong - 3 * i(1), lw.a, lw.b)) != 0


@pytest.mark.parametrize("num, den, message", [
    ([1, 0], [1, 1], "b0 = 0"),
    ([1, 2, 3], [1, 1], "improper"),
    ([0], [1, 1], "zero gain"),
    ([1], [3], "constant"),
    (["x+"], [1, 1], "numerator"),
])
def test_bad_plants(num, den, message):
    with pytest.raises(InputError, match=message):
        law(num, den)


def test_thesis_verdicts():
    # each law's verdicts computed once (the symbolic comparisons are the test's whole cost)
    computed = {name: thesis_law(name).compare()
                for name in ("flexible-arm", "dc-servo", "cart-pendulum", "lfc")}

    def verdicts(name):
        return [(v.label, v.holds) for v in computed[name]]

    assert verdicts("flexible-arm") == [
        ("(4.14)", True), ("(4.13)", True), ("(4.35)", True), ("(4.35)", True),
        ("(4.20)", False), ("(4.17)-(4.19)", False)]
    assert verdicts("dc-servo") == [
        ("(4.14)", True), ("(4.13)", True), ("(4.53)", False), ("(4.53)", False),
        ("(4.53)", True)]
    assert verdicts("cart-pendulum") == [
        ("(5.157)", False), ("(5.158)", False), ("(5.158)", True), ("(5.159)", True),
        ("(5.160)", True), ("(5.160)", False)]
    assert verdicts("lfc") == [("(4.14)", True), ("(4.13)", True), ("(6.39)", True),
                               ("(6.35)", False)]
    lfc = {v.label: v for v in computed["lfc"]}
    assert lfc["(6.35)"].residual == "printed/true = sigma"
    arm = {v.label: v for v in computed["flexible-arm"]}
    assert arm["(4.20)"].residual == "undefined: a4, b1, b3"
    with pytest.raises(InputError, match="unknown thesis law"):
        thesis_law("nope")


def test_cart_pendulum_numeric():
    """(5.157) derived vs a numeric solve of (5.149)-(5.150) at Table 5.1-like numbers."""
    cart = thesis_law("cart-pendulum")
    Mc, m, l, g, J, Ka = sympy.symbols("M_c m l g J K_a", positive=True)
    vals = {Mc: 2.4, m: 0.23, l: 0.36, g: 9.81, J: 0.0099, Ka: 15.0}
    th0, th2 = 0.07, -1.3
    # solve (5.149)-(5.150) for (x'', i) numerically given theta, theta''
    sigma = vals[J] + vals[m] * vals[l] ** 2
    x2 = -(sigma * th2 - vals[m] * vals[g] * vals[l] * th0) / (vals[m] * vals[l])
    i0 = ((vals[Mc] + vals[m]) * x2 + vals[m] * vals[l] * th2) / vals[Ka]
    got = float(cart.input_of_theta.subs(vals).subs({sig("th", 0): th0, sig("th", 2): th2}))
    assert math.isclose(got, i0, rel_tol=1e-12)


def _derivs_of_sines(t, amp, w, ph, n):
    """i^(k)(t) for k = 0..n of sum amp sin(w t + ph) (analytic)."""
    return [sum(a * wk**k * np.sin(wk * t + p + k * np.pi / 2) for a, wk, p in zip(amp, w, ph,
                                                                                   strict=True))
            for k in range(n + 1)]


plants = st.integers(1, 4).flatmap(lambda q: st.tuples(
    st.lists(st.floats(0.3, 4.0), min_size=q, max_size=q),                    # -poles
    st.integers(0, q).flatmap(lambda m: st.lists(
        st.one_of(st.floats(-4.0, -0.2), st.floats(0.2, 4.0)), min_size=m, max_size=m)),
    st.floats(0.5, 3.0),                                                        # gain
))
signals = st.lists(st.tuples(st.floats(0.2, 2.0), st.floats(0.3, 6.0), st.floats(0, 6.3)),
                   min_size=1, max_size=3)


@settings(max_examples=20, deadline=None)
@given(plants, signals)
def test_denominator_is_b0_di_along_simulated_trajectory(plant, sines):
    poles, zeros, gain = plant
    den = np.poly([-p for p in poles])
    num = gain * np.poly(zeros) if zeros else np.array([gain])
    q = len(den) - 1
    lw = law([float(c) for c in num], [float(c) for c in den])
    assert lw.reduces and lw.denominator_is_b0_di
    m = len(lw.b) - 1
    t = np.linspace(0.0, 4.0, 4001)
    amp, w, ph = zip(*sines, strict=True)
    ik = _derivs_of_sines(t, amp, w, ph, max(q + 1, m + 1))
    ss = control.tf2ss(control.tf(num, den))
    A, B, C, D = (np.asarray(M, dtype=float) for M in (ss.A, ss.B, ss.C, ss.D))
    res = control.forced_response(ss, t, ik[0], return_states=True)
    x = np.asarray(res.states).reshape(q, -1)
    # output derivatives from the state-space model: y^(k) = C A^k x + sum C A^(k-1-j) B i^(j)
    yk = []
    for k in range(q + 2):
        val = (C @ np.linalg.matrix_power(A, k) @ x).ravel() + D[0, 0] * ik[k]
        for j in range(k):
            val = val + (C @ np.linalg.matrix_power(A, k - 1 - j) @ B)[0, 0] * ik[j]
        yk.append(val)
    assert np.allclose(yk[0], np.asarray(res.outputs).ravel(), rtol=0, atol=1e-9)
    fd = np.gradient(yk[0], t)[2:-2]
    assert np.max(np.abs(fd - yk[1][2:-2])) <= FD_TOL * (np.max(np.abs(yk[1])) + 1e-3)
    # evaluate the derived SymPy denominator (4.14) on the trajectory
    syms = [y(k) for k in range(q + 2)] + [i(k) for k in range(m + 2)]
    f = sympy.lambdify(syms, lw.denominator, "numpy")
    v = f(*yk, *ik[: m + 2])
    b0 = float(lw.b0)
    terms = sympy.Add.make_args(lw.denominator)
    scale = sum(np.abs(sympy.lambdify(syms, tm, "numpy")(*yk, *ik[: m + 2])) for tm in terms)
    assert np.all(np.abs(v - b0 * ik[1]) <= REL_TOL * (scale + abs(b0) * np.abs(ik[1])) + 1e-12)


def test_law_takes_the_strings_and_plants_the_command_line_takes():
    """Issue 12: ``law`` accepts "1 2 1"/"(s+1)^2" strings (the restricted parser) and a
    :class:`derive.parse.Plant`, and gives the same law as coefficient lists."""
    from derive.adaptive import law
    from derive.errors import InputError
    from derive.parse import parse_plant

    ref = law([2, 1, 6], [1, 6, 11, 6])
    assert law("2*s^2 + s + 6", "(s+1)*(s+2)*(s+3)").gradient == ref.gradient
    assert law("2 1 6", "1 6 11 6").gradient == ref.gradient
    assert law(parse_plant("2*s^2+s+6", "(s+1)*(s+2)*(s+3)")).gradient == ref.gradient
    with pytest.raises(InputError):
        law("2*s + __import__('os')", "s + 1")
    with pytest.raises(InputError, match="needs a denominator"):
        law([1, 2])
