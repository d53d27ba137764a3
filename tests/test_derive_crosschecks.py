"""Numeric cross-checks of derivation steps that had none of their own (the registry,
:mod:`derive.checks`).

Each test evaluates the SymPy result at random numbers and compares it with an independent
numeric computation of what it stands for: complex arithmetic of the defining formula, numpy
polynomial products and roots, python-control's feedback and frequency responses.  Tolerances
are stated at each assertion (double-precision round-off of a few dozen operations on numbers
of order 1..100: relative 1e-9).
"""

from __future__ import annotations

import control
import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive import (
    adaptive,
    cips_kharitonov,
    imc,
    lfc_qrawcp,
    lqg,
    polynomials,
    qrawcp,
    sbl,
    simo,
    worst_case,
)
from derive.models import lfc

REL = 1e-9
"""Relative tolerance of a SymPy formula evaluated in floats against the numeric computation."""

coef = st.floats(0.2, 5.0)


def _c(x) -> complex:
    return complex(sp.N(x, 20))


# ------------------------------------------------------------------------------------- IMC
@settings(max_examples=25, deadline=None)
@given(a0=st.floats(-3.0, -0.1), a1=coef, b0=coef, b1=coef, b2=coef, lam=coef,
       sr=st.floats(-2.0, 2.0), si=st.floats(0.1, 5.0))
def test_imc_steps_numerically(a0, a1, b0, b1, b2, lam, sr, si):
    """Every step of (2.9)-(2.20) at a random plant and a random complex ``s``, against the
    complex arithmetic of its definition: G = G_m G_nm (2.12)-(2.13), F (2.14), Q = F/G_m
    (2.15), C = Q/(1 - G Q) (2.17), C = Kp + Ki/s + Kd s with the derived gains (2.19)-(2.20),
    G C/(1 + G C) = F G_nm, printed minus derived gains (relative 1e-9)."""
    sub = {imc.a0: a0, imc.a1: a1, imc.b0: b0, imc.b1: b1, imc.b2: b2, imc.lam: lam,
           imc.s: complex(sr, si)}
    s = complex(sr, si)
    G = (a0 * s + a1) / (b0 * s**2 + b1 * s + b2)
    Gm, Gnm = a1 / (b0 * s**2 + b1 * s + b2), 1 + a0 / a1 * s
    F = 1 / (1 + lam * s)
    Q = F / Gm
    C = Q / (1 - G * Q)

    def ev(e):
        return _c(sp.sympify(e).subs(sub))

    gm, gnm = imc.factorisation()
    for got, want in ((imc.plant(), G), (gm, Gm), (gnm, Gnm), (imc.imc_filter(), F),
                      (imc.imc_q(), Q), (imc.classical_controller(), C),
                      (imc.closed_loop_target(), F * Gnm)):
        assert abs(ev(got) - want) <= REL * max(1.0, abs(want))
    g = {k: float(v.subs(sub)) for k, v in imc.pid_gains().items()}
    pid = g["Kp"] + g["Ki"] / s + g["Kd"] * s
    assert abs(pid - C) <= REL * max(1.0, abs(C))
    assert abs(ev(imc.pid_form(imc.pid_gains())) - C) <= REL * max(1.0, abs(C))
    T = G * pid / (1 + G * pid)
    assert abs(ev(imc.closed_loop(imc.pid_gains())) - T) <= REL * max(1.0, abs(T))
    assert abs(T - F * Gnm) <= 1e-8 * max(1.0, abs(T))
    pr = {k: float(v.subs(sub)) for k, v in imc.printed_gains().items()}
    d = imc.printed_discrepancy()
    for k in ("Kp", "Ki", "Kd"):
        want = pr[k] - g[k]
        got = float(sp.sympify(d.get(k, 0)).subs(sub))
        assert abs(got - want) <= REL * max(1.0, abs(pr[k]), abs(g[k]))


# ------------------------------------------------------------------------------------- SBL
plants = st.tuples(st.lists(st.integers(-5, 5), min_size=1, max_size=3),
                   st.lists(st.integers(-5, 5), min_size=2, max_size=4)).filter(
    lambda p: p[0][0] != 0 and p[1][0] != 0 and len(p[0]) <= len(p[1]))


@settings(max_examples=25, deadline=None)
@given(p=plants, wv=st.floats(0.1, 3.0), kd=st.floats(-2.0, 2.0),
       kp=st.floats(-3.0, 3.0), ki=st.floats(-3.0, 3.0))
def test_sbl_steps_numerically(p, wv, kd, kp, ki):
    """(2.23)-(2.31) at a random integer plant, frequency and gains, against numpy's
    ``polyval`` of ``Delta(jw) = jw D(jw) + (Kd (jw)^2 + Kp jw + Ki) N(jw)``: the even/odd
    parts (2.23), Re/Im of Delta (2.24), the equations (2.27)-(2.29), the closed-form boundary
    zeroes Delta(jw) (relative 1e-9 of the terms' scale), the printed form differs by Kd w^2."""
    num, den = p
    jw = 1j * wv
    N, D = np.polyval(num, jw), np.polyval(den, jw)
    delta = jw * D + (kd * jw**2 + kp * jw + ki) * N
    scale = abs(jw * D) + (abs(kd) * wv**2 + abs(kp) * wv + abs(ki) + 1) * abs(N) + 1.0
    at = {sbl.w: wv, sbl.Kp: kp, sbl.Ki: ki, sbl.Kd: kd}
    for q in (num, den):
        pe, po = sbl.even_odd(q)
        got = complex(float(pe.subs(at)), wv * float(po.subs(at)))
        assert abs(got - np.polyval(q, jw)) <= REL * (1 + np.sum(np.abs(q)) * (1 + wv) ** 4)
        assert abs(_c(sbl.poly(q).subs(sbl.s, jw)) - np.polyval(q, jw)) <= REL * scale
    re, im = sbl.delta_jw(num, den)
    assert abs(complex(float(re.subs(at)), float(im.subs(at))) - delta) <= REL * scale
    e1, e2 = sbl.equations(num, den)
    c = sbl.coefficients(num, den)
    lin = [float((e.lhs - e.rhs).subs(at)) for e in (e1, e2)]
    via = [float((kp * c["P"] + ki * c["Q"] + kd * c["R"] - c["X"]).subs(at)),
           float((kp * c["S"] + ki * c["T"] + kd * c["U"] - c["Y"]).subs(at))]
    assert np.allclose(lin, via, rtol=REL, atol=REL * scale)
    # each equation is a real-linear combination of Re and Im Delta: both vanish together
    if abs(N) > 1e-3:
        for form in (sbl.closed_form(num, den), sbl.boundary_functions(num, den)):
            bk = {sbl.w: wv, sbl.Kd: kd}
            kpb, kib = (float(sp.sympify(form[k]).subs(bk)) for k in ("Kp", "Ki"))
            zero = jw * D + (kd * jw**2 + kpb * jw + kib) * N
            big = scale + (abs(kpb) * wv + abs(kib)) * abs(N)
            assert abs(zero) <= 1e-8 * big
        pd = sbl.printed_discrepancy(num, den)
        pr = sbl.printed_boundary(num, den)
        bf = sbl.boundary_functions(num, den)
        for k in ("Kp", "Ki"):
            want = float(sp.sympify(bf[k] - pr[k]).subs(bk))
            got = float(sp.sympify(pd[k]).subs(bk))
            assert abs(got - want) <= 1e-8 * (1 + abs(want))
        assert abs(float(pd["Ki"].subs(bk)) - kd * wv**2) <= 1e-8 * (1 + abs(kd) * wv**2)


# ------------------------------------------------------------------------------------ SIMO
def test_simo_target_and_generated_matrix_numerically():
    """The generated (3.40) solver at random plants and gains: M g - rhs equals the
    characteristic polynomial (numpy products of (3.36)) minus the target (3.39), row by row
    (relative 1e-9); the target polynomial's coefficients are ``1, p4, ..., p0``."""
    S = simo.simo_symbols()
    f = simo.simo_function()
    m = simo.simo_matching()
    rng = np.random.default_rng(11)
    for _ in range(5):
        a10, a11, a20, a21, b1, b2 = rng.uniform(-3, 3, 6)
        p = rng.uniform(-3, 3, 5)
        g = rng.uniform(-3, 3, 6)
        assert [x.name for x in S.gains] == ["kp1", "ki1", "kd1", "kp2", "ki2", "kd2"]
        kp1, ki1, kd1, kp2, ki2, kd2 = g
        D1, D2 = [1, a11, a10], [1, a21, a20]
        char = np.polyadd(np.polymul([1, 0], np.polymul(D1, D2)),
                          np.polyadd(b1 * np.polymul([kd1, kp1, ki1], D2),
                                     b2 * np.polymul([kd2, kp2, ki2], D1)))
        target = np.array([1.0, *p[::-1]])
        tp = simo.target_polynomial()
        tsub = dict(zip(S.p, p, strict=True))
        got_t = [float(c.subs(tsub)) for c in tp.all_coeffs()]
        np.testing.assert_allclose(got_t, target, rtol=REL)
        out = f(a10, a11, a20, a21, b1, b2, *p)
        M = np.array([[float(out[f"M_{i}_{j}"]) for j in range(6)] for i in range(5)])
        rhs = np.array([float(out[f"rhs_{i}"]) for i in range(5)])
        diff = char - target  # highest power first; rows of m are the powers m.rows
        for i, j in enumerate(m.rows):
            want = diff[5 - j]
            assert abs((M[i] @ g - rhs[i]) - want) <= REL * (1 + np.abs(char).max())


# ------------------------------------------------------------------------------------- LFC
@settings(max_examples=10, deadline=None)
@given(KP=st.floats(50.0, 150.0), TP=st.floats(5.0, 30.0), TG=st.floats(0.05, 0.3),
       TT=st.floats(0.2, 0.6), TR=st.floats(5.0, 15.0), c=st.floats(0.2, 0.6),
       H=st.floats(2.0, 8.0), D=st.floats(0.5, 2.0), R=st.floats(1.0, 3.0))
def test_lfc_blocks_against_python_control(KP, TP, TG, TT, TR, c, H, D, R):
    """The blocks of Fig. 6.3 and their product ((6.1)-(6.3), (6.33)) against python-control
    transfer functions built from the same numbers, on the imaginary axis (relative 1e-9);
    the area's block equations (Fig. 6.3), solved by numpy at ``s = jw``, give python-control's
    droop-closed plant ``feedback(G_G G_T G_P, 1/R)`` (relative 1e-8)."""
    S = lfc.symbols()
    sub = {S.K_P: KP, S.T_P: TP, S.T_G: TG, S.T_T: TT, S.T_R: TR, S.c: c, S.H: H, S.D: D,
           S.R: R}
    w = np.array([0.03, 0.4, 2.0, 11.0])
    gg = control.tf([1], [TG, 1])
    tt = control.tf([1], [TT, 1])
    tr = control.tf([1], [TT, 1]) * control.tf([c * TR, 1], [TR, 1])
    kp = control.tf([KP], [TP, 1])
    inertia = control.tf([1], [2 * H, D])
    ref = {"governor": (lfc.governor(), gg), "turbine": (lfc.turbine(), tt),
           "reheat": (lfc.turbine(reheat=True), tr), "KP": (lfc.power_system("KP"), kp),
           "inertia": (lfc.power_system("inertia"), inertia),
           "nonreheat": (lfc.open_loop("nonreheat"), gg * tt * kp),
           "reheat-loop": (lfc.open_loop("reheat"), gg * tr * kp),
           "newengland": (lfc.open_loop("newengland"), gg * tt * inertia)}
    for name, (expr, sys) in ref.items():
        for x in w:
            got = _c(expr.subs(sub).subs(S.s, 1j * x))
            want = complex(sys(1j * x))
            assert abs(got - want) <= REL * abs(want), name
    for model, ol in (("nonreheat", gg * tt * kp), ("reheat", gg * tr * kp),
                      ("newengland", gg * tt * inertia)):
        eqs, unknowns, inputs = lfc.area_equations(model)
        for x in w[:2]:
            at = {**sub, S.s: 1j * x, inputs.u: 1, inputs.P_d: 0, inputs.P_tie: 0}
            eq_at = [sp.sympify(e).subs(at) for e in eqs]

            def res(v, eq_at=eq_at, unknowns=unknowns):
                sub_v = dict(zip(unknowns, v, strict=True))
                return np.array([_c(e.subs(sub_v)) for e in eq_at])

            # the block equations are linear in the unknowns: solve them with numpy
            r0 = res((0, 0, 0))
            M = np.column_stack([res(e) - r0 for e in np.eye(3)])
            got = np.linalg.solve(M, -r0)[0]
            want = complex(control.feedback(ol, 1 / R)(1j * x))
            assert abs(got - want) <= 1e-8 * abs(want), model


def test_lfc_characteristic_6_15_roots_are_the_feedback_poles():
    """(6.15): the roots of the monic loop polynomial at random b0, b1, b2, K and PID gains
    are python-control's closed-loop poles of ``K/(s^3 + b2 s^2 + b1 s + b0)`` with the PID
    (each root matched within 1e-7 of the largest root)."""
    S = lfc.symbols()
    poly = lfc.characteristic_6_15()
    rng = np.random.default_rng(5)
    for _ in range(5):
        vals = dict(zip(("b0", "b1", "b2", "K"), rng.uniform(0.5, 4.0, 4), strict=True))
        gains = rng.uniform(0.1, 2.0, 3)
        at = {S.b0: vals["b0"], S.b1: vals["b1"], S.b2: vals["b2"], S.K: vals["K"],
              S.Kp: gains[0], S.Ki: gains[1], S.Kd: gains[2]}
        coeffs = [float(c) for c in sp.Poly(sp.sympify(poly).subs(at), S.s).all_coeffs()]
        G = control.tf([vals["K"]], [1, vals["b2"], vals["b1"], vals["b0"]])
        C = control.tf([gains[2], gains[0], gains[1]], [1, 0])
        want = np.sort_complex(control.feedback(G * C, 1).poles())
        got = np.sort_complex(np.roots(coeffs))
        assert np.max(np.abs(got - want)) <= 1e-7 * max(1.0, np.abs(want).max())


# --------------------------------------------------------------------------- polynomials
@settings(max_examples=30, deadline=None)
@given(den=st.lists(st.floats(0.2, 5.0), min_size=2, max_size=4),
       num=st.lists(st.floats(0.2, 5.0), min_size=1, max_size=2),
       kp=st.floats(0.1, 5.0), ki=st.floats(0.1, 5.0))
def test_pi_loop_polynomial_roots_are_the_feedback_poles(den, num, kp, ki):
    """``s den + num (Kp s + Ki)`` (the PI loop of (3.19)): its roots are python-control's
    closed-loop poles of the PI loop (matched within 1e-6 of the largest root)."""
    den = [1.0, *den]
    poly = polynomials.pi_loop_polynomial(num, den, kp, ki)
    got = np.sort_complex(np.roots([float(c) for c in poly.all_coeffs()]))
    fb = control.feedback(control.tf([kp, ki], [1, 0]) * control.tf(num, den), 1)
    want = np.sort_complex(fb.poles())
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) <= 1e-6 * max(1.0, np.abs(want).max())


# ----------------------------------------------------------------------------- worst case
@settings(max_examples=10, deadline=None)
@given(model=st.sampled_from(worst_case.MODELS), data=st.data())
def test_worst_case_loop_polynomial_roots_are_the_feedback_poles(model, data):
    """(6.1)/(6.15): the roots of the loop polynomial at random parameters and gains are
    python-control's closed-loop poles of the droop-closed plant with the PID (within 1e-6 of
    the largest root)."""
    names = worst_case.PARAMETERS[model]
    vals = {n: data.draw(st.floats(0.3, 0.9) if n == "c" else st.floats(0.1, 20.0), label=n)
            for n in names}
    gains = [data.draw(st.floats(0.05, 2.0), label=g) for g in ("Kp", "Ki", "Kd")]
    at = {worst_case.SYMBOLS[n]: v for n, v in vals.items()}
    at.update(dict(zip(worst_case.GAIN_SYMBOLS, gains, strict=True)))
    coeffs = [float(sp.sympify(c).subs(at)) for c in worst_case.loop_polynomial(model)]
    num, den = worst_case.block_plant(model)
    s = worst_case.s
    n_ = [float(c) for c in sp.Poly(sp.sympify(num).subs(at), s).all_coeffs()]
    d_ = [float(c) for c in sp.Poly(sp.sympify(den).subs(at), s).all_coeffs()]
    plant = control.feedback(control.tf(n_, d_), 1 / vals["R"])
    C = control.tf([gains[2], gains[0], gains[1]], [1, 0])
    want = np.sort_complex(control.feedback(plant * C, 1).poles())
    got = np.sort_complex(np.roots(coeffs[::-1]))
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) <= 1e-6 * max(1.0, np.abs(want).max())


def test_worst_case_kharitonov_polynomials_numerically():
    """(6.9)-(6.12) of a random coefficient box: each Kharitonov polynomial's coefficients are
    the lower/upper ends in the pattern l l u u (K1), l u u l (K2), u l l u (K3), u u l l (K4)
    (exact: the ends are drawn as floats and compared exactly)."""
    rng = np.random.default_rng(2)
    lo = rng.uniform(1.0, 2.0, 6)
    hi = lo + rng.uniform(0.1, 1.0, 6)
    pats = {"K1": "lluu", "K2": "luul", "K3": "ullu", "K4": "uull"}
    polys = worst_case.kharitonov_polynomials(lo, hi)
    for name, pat in pats.items():
        got = [float(c) for c in polys[name].all_coeffs()[::-1]]
        want = [lo[k] if pat[k % 4] == "l" else hi[k] for k in range(6)]
        assert got == want, name


# ----------------------------------------------------------------------------- Kharitonov
def test_thesis_combination_numerically():
    """(5.113)-(5.130): the thesis's combination of two random loop polynomials times ``s``
    equals ``D1 D2 - N1 D2 + N2 D1`` by numpy products, with ``N = K(0)``, ``D = K - N``
    (relative 1e-12)."""
    s = sp.Symbol("s")
    rng = np.random.default_rng(7)
    for _ in range(5):
        k1, k2 = rng.uniform(0.5, 3.0, 5), rng.uniform(0.5, 3.0, 4)
        K1 = sp.Poly([sp.Float(x) for x in k1], s)
        K2 = sp.Poly([sp.Float(x) for x in k2], s)
        D1, D2 = np.append(k1[:-1], 0.0), np.append(k2[:-1], 0.0)
        want = np.polyadd(np.polymul(D1, D2), np.polyadd(-k1[-1] * D2, k2[-1] * D1))
        combined = cips_kharitonov.thesis_combination(K1, K2)
        got = np.polymul([float(c) for c in combined.all_coeffs()], [1, 0])
        np.testing.assert_allclose(got, want[-len(got):], rtol=1e-12)
        assert np.all(want[:-len(got)] == 0)


# -------------------------------------------------------------------------------- adaptive
def _instant(num, den, rng, order):
    """A random instant of a trajectory of ``num/den`` (highest power first, strictly proper):
    the input derivatives ``i^(k)`` drawn at random, a random state ``x``, and the output
    derivatives ``y^(k) = C A^k x + sum_j C A^(k-1-j) B i^(j)`` from python-control's
    realisation (``D = 0``)."""
    ss = control.tf2ss(control.tf(num, den))
    A, B, C = (np.asarray(M, dtype=float) for M in (ss.A, ss.B, ss.C))
    x = rng.normal(size=(A.shape[0], 1))
    ik = list(rng.normal(size=order + 2))
    yk = []
    for k in range(order + 2):
        val = (C @ np.linalg.matrix_power(A, k) @ x)[0, 0]
        for j in range(k):
            val += (C @ np.linalg.matrix_power(A, k - 1 - j) @ B)[0, 0] * ik[j]
        yk.append(val)
    return yk, ik


def _at(yk, ik):
    return {**{adaptive.sig("y", k): v for k, v in enumerate(yk)},
            **{adaptive.sig("i", k): v for k, v in enumerate(ik)}}


@settings(max_examples=20, deadline=None)
@given(poles=st.lists(st.floats(0.3, 4.0), min_size=1, max_size=4),
       zeros=st.lists(st.floats(0.3, 4.0), max_size=3), gain=st.floats(0.5, 3.0),
       seed=st.integers(0, 2**32 - 1))
def test_plant_residual_vanishes_on_a_simulated_trajectory(poles, zeros, gain, seed):
    """(4.6) at a random instant of a trajectory (python-control realisation): the residual
    ``a(D) y - b(D) i`` is 0 and the substituted ``y^(k)``, ``q <= k <= q + 1``, equal the
    state-space derivatives (relative 1e-9 of the terms' scale)."""
    zeros = zeros[: len(poles) - 1]
    den = np.poly([-p for p in poles])
    num = gain * np.poly([-z for z in zeros]) if zeros else np.array([gain])
    a, b = [float(c) for c in den[::-1]], [float(c) for c in num[::-1]]
    q = len(a) - 1
    yk, ik = _instant(num, den, np.random.default_rng(seed), q)
    at = _at(yk, ik)
    res = adaptive.plant_residual(a, b)
    scale = sum(abs(float(t.subs(at))) for t in sp.Add.make_args(res))
    assert abs(float(res.subs(at))) <= REL * scale
    subs = adaptive.trajectory_substitution(a, b, q + 1)
    for k in (q, q + 1):
        got = float(subs[adaptive.sig("y", k)].subs(at))
        assert abs(got - yk[k]) <= REL * (1 + abs(yk[k]) + max(map(abs, yk)) * 10 ** q)


@settings(max_examples=10, deadline=None)
@given(q=st.integers(1, 3), data=st.data())
def test_law_general_specialises_to_the_simulated_law(q, data):
    """(4.8)-(4.14) for the general plant (4.3) with random rational coefficients put in is
    :func:`derive.adaptive.law` of that plant (exactly), and its denominator (4.14) equals
    ``b0 di/dt`` at a random instant of a trajectory of the plant (python-control
    realisation; relative 1e-9), the identity the simulation test checks for ``law``."""
    m = data.draw(st.integers(0, q - 1), label="m")
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label="seed"))
    poles = rng.uniform(0.5, 3.0, q)
    den = [sp.Rational(c).limit_denominator(1000) for c in np.poly(-poles)]
    num = [sp.Rational(c).limit_denominator(1000) for c in
           rng.uniform(0.5, 3.0) * np.atleast_1d(np.poly(-rng.uniform(0.5, 3.0, m)))]
    gen = adaptive.law_general(q, m)
    vals = {**dict(zip(sp.symbols(f"a0:{q + 1}"), den[::-1], strict=True)),
            **dict(zip(sp.symbols(f"b0:{m + 1}"), num[::-1], strict=True))}
    lw = adaptive.law(num, den)
    assert sp.simplify(gen.denominator.subs(vals) - lw.denominator) == 0
    assert sp.simplify(gen.gradient.subs(vals) - lw.gradient) == 0
    yk, ik = _instant([float(c) for c in num], [float(c) for c in den], rng, q)
    at = _at(yk, ik)
    v = gen.denominator.subs(vals).subs(at)
    scale = sum(abs(float(t.subs(vals).subs(at))) for t in sp.Add.make_args(gen.denominator))
    assert abs(float(v) - float(num[-1]) * ik[1]) <= REL * (scale + abs(ik[1]))


# ------------------------------------------------------------------------------------- LQG
def _match_poles(got, want, rel=1e-7):
    got, want = np.sort_complex(np.asarray(got)), np.sort_complex(np.asarray(want))
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) <= rel * max(1.0, np.abs(want).max())


@settings(max_examples=25, deadline=None)
@given(K=st.floats(0.5, 30.0), tau=st.floats(0.05, 2.0), a0=st.floats(0.1, 3.0),
       Kd=st.floats(0.01, 2.0), Ki=st.floats(0.1, 5.0), l1=st.floats(0.5, 10.0),
       l2=st.floats(0.5, 20.0))
def test_lqg_matchings_place_the_poles(K, tau, a0, Kd, Ki, l1, l2):
    """(3.131)-(3.135) and (3.141)-(3.142): the matched gains put python-control's closed-loop
    poles of the PID loop with ``K/(s (tau s + a0))`` (position) and ``K/(tau s + a0)``
    (velocity) at the target roots (within 1e-7 of the largest root)."""
    at = {lqg.Kq: K, lqg.tau: tau, lqg.a0q: a0, lqg.Kd: Kd, lqg.Ki: Ki, lqg.l1: l1, lqg.l2: l2}
    pm = {k: float(v.subs(at)) for k, v in lqg.position_matching().items()}
    C = control.tf([Kd, pm["Kp"], pm["Ki"]], [1, 0])
    fb = control.feedback(C * control.tf([K], [tau, a0, 0]), 1)
    _match_poles(fb.poles(), np.roots(np.polymul([1, l1, l2], [1, pm["lam"]])))
    vm = {k: float(v.subs(at)) for k, v in lqg.velocity_matching().items()}
    C = control.tf([Kd, vm["Kp"], Ki], [1, 0])
    fb = control.feedback(C * control.tf([K], [tau, a0]), 1)
    _match_poles(fb.poles(), np.roots(np.polymul([1, l1], [1, vm["lam"]])))


# ---------------------------------------------------------------------------------- QRAWCP
@settings(max_examples=15, deadline=None)
@given(n=st.integers(2, 4), data=st.data())
def test_qrawcp_formulas_through_P_equal_the_numeric_design(n, data):
    """(3.18)/(3.52)/(3.62) and (3.53)-(3.54)/(3.63) written through the Riccati solution P:
    evaluated at the P that SciPy's Riccati solver gives for a random plant (the numeric
    design, :func:`numeric.qrawcp.design`) they are its target polynomial and its gains
    (relative 1e-8 of each value's scale)."""
    from numeric.qrawcp import design

    poles = [data.draw(st.floats(0.2, 5.0), label=f"pole{k}") for k in range(n)]
    b0 = data.draw(st.floats(0.5, 5.0), label="b0")
    r = data.draw(st.floats(0.5, 2.0), label="r")
    den = np.poly([-p for p in poles])
    rule, kd = ("kd", data.draw(st.floats(0.1, 3.0), label="kd")) if n == 2 else ("s3", None)
    res = design([b0], den, r=r, lam_rule=rule, kd=kd)
    S = qrawcp.plant_symbols(n)
    P = qrawcp.P_symbols(n)
    Pn = np.asarray(res.P, dtype=float)
    at = {S.b0: b0, S.r: r, **dict(zip(S.a, den[::-1][:n], strict=True))}
    at.update({P[j, k]: Pn[j, k] for j in range(n) for k in range(n)})
    if kd is not None:
        at[S.Kd] = kd
    f = qrawcp.in_terms_of_P(qrawcp.matching(n, rule))
    for name, want in (("Kp", res.Kp), ("Ki", res.Ki), ("Kd", res.Kd), ("L", -res.lam)):
        got = float(sp.sympify(f[name]).subs(at))
        assert abs(got - want) <= 1e-8 * max(1.0, abs(want)), name
    at[S.L] = -res.lam
    T = qrawcp.target_in_terms_of_P(n)
    want = np.asarray(res.target_poly, dtype=float)[::-1]
    for j, e in T.items():
        assert abs(float(sp.sympify(e).subs(at)) - want[j]) <= 1e-8 * max(1.0, np.abs(want).max())


# ----------------------------------------------------------------------------- LFC QRAWCP
@settings(max_examples=20, deadline=None)
@given(b=st.tuples(coef, coef, coef), K=coef, R=st.floats(0.1, 5.0),
       q=st.tuples(st.floats(0.1, 100.0), st.floats(0.1, 100.0), st.floats(0.1, 100.0)))
def test_lfc_qrawcp_against_the_numeric_riccati_design(b, K, R, q):
    """(6.14)-(6.32) corrected, against SciPy's Riccati solution for the canonical form (6.14)
    with ``B = [0, 0, K]``: the closed loop (6.27) is ``det(sI - A + B kappa)`` (numpy.poly of
    the eigenvalues), the PID loop (6.15) is numpy's product ``s d(s) + K (rho_d s^2 + rho_p s +
    rho_i)``, and with the corrected gains it equals ``(s + lam)(s^3 + c2 s^2 + c1 s + c0)`` on
    s^0..s^2 while the s^3 coefficient misses by the residual (relative 1e-8)."""
    from scipy.linalg import solve_continuous_are

    b0, b1, b2 = b
    A = np.array([[0, 1, 0], [0, 0, 1], [-b0, -b1, -b2]], dtype=float)
    B = np.array([[0.0], [0.0], [K]])
    P = solve_continuous_are(A, B, np.diag(q), np.array([[R]]))
    S = lfc_qrawcp.symbols()
    at = {S.b0: b0, S.b1: b1, S.b2: b2, S.K: K, S.R: R, S.p13: P[0, 2], S.p23: P[1, 2],
          S.p33: P[2, 2]}
    kappa = (B.T @ P) / R
    char = np.real(np.poly(np.linalg.eigvals(A - B @ kappa)))  # 1, c2, c1, c0
    cl = {k: float(v.subs(at)) for k, v in lfc_qrawcp.closed_loop().items()}
    np.testing.assert_allclose([cl["c2"], cl["c1"], cl["c0"]], char[1:], rtol=1e-8)
    g = {k: float(v.subs(at)) for k, v in lfc_qrawcp.corrected_gains().items()}
    rho = {S.rho_p: g["rho_p"], S.rho_i: g["rho_i"], S.rho_d: g["rho_d"]}
    loop = np.polyadd(np.polymul([1, 0], [1, b2, b1, b0]),
                      K * np.array([g["rho_d"], g["rho_p"], g["rho_i"]]))
    pl = lfc_qrawcp.pid_loop()
    got = [float(sp.sympify(pl.get(j, 0)).subs({**at, **rho})) for j in range(4, -1, -1)]
    scale = np.abs(loop).max()
    assert np.max(np.abs(np.array(got) - loop)) <= 1e-8 * scale
    target = np.polymul([1, g["lam"]], char)
    np.testing.assert_allclose(loop[2:], target[2:], rtol=1e-8)
    res = float(lfc_qrawcp.corrected_residual().subs(at))
    assert abs((target[1] - loop[1]) - res) <= 1e-8 * max(1.0, abs(res), scale)


@settings(max_examples=8, deadline=None)
@given(model=st.sampled_from(worst_case.MODELS), data=st.data())
def test_worst_case_symbolic_bounds_enclose_a_sample(model, data):
    """The symbolic worst-case bounds (6.8) at a random parameter box are the minimum and
    maximum of each coefficient over the box's vertices (where monotone coefficients take
    their extremes), and enclose random interior points (relative 1e-12)."""
    import itertools

    names = worst_case.PARAMETERS[model]
    box = {}
    for n in names:
        lo = data.draw(st.floats(0.1, 0.5) if n == "c" else st.floats(0.05, 10.0), label=n)
        box[n] = (lo, lo * data.draw(st.floats(1.0, 1.8), label=f"{n}-width"))
    ends = {}
    for n, (lo, hi) in box.items():
        s_lo, s_hi = worst_case.interval_symbols(n)
        ends[s_lo], ends[s_hi] = lo, hi
    lower, upper = worst_case.symbolic_bounds(model)
    lo_v = np.array([float(e.subs(ends)) for e in lower])
    hi_v = np.array([float(e.subs(ends)) for e in upper])
    coeffs = worst_case.characteristic_polynomial(model)
    syms = [worst_case.SYMBOLS[n] for n in names]

    def at(point):
        sub = dict(zip(syms, point, strict=True))
        return np.array([float(sp.sympify(e).subs(sub)) for e in coeffs])

    vertices = np.array([at(v) for v in itertools.product(*(box[n] for n in names))])
    np.testing.assert_allclose(vertices.min(axis=0), lo_v, rtol=1e-12)
    np.testing.assert_allclose(vertices.max(axis=0), hi_v, rtol=1e-12)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label="seed"))
    for _ in range(5):
        c = at([rng.uniform(*box[n]) for n in names])
        assert np.all(c >= lo_v * (1 - 1e-12)) and np.all(c <= hi_v * (1 + 1e-12))


@settings(max_examples=30, deadline=None)
@given(c=st.lists(st.integers(-3, 3), min_size=6, max_size=6), positive=st.booleans(),
       lo=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
       width=st.tuples(st.floats(0.1, 2.0), st.floats(0.1, 2.0)))
def test_box_monotonicity_against_finite_differences(c, positive, lo, width):
    """The certified signs of the partial derivatives of a random quadratic in ``x, y`` over a
    random box agree with central differences on a 5 x 5 grid of the box (a certified +1 is
    never contradicted beyond round-off); with positive coefficients on a positive box both
    signs are certified +1 (so the check is not vacuous)."""
    x, y = sp.symbols("x y", real=True)
    if positive:
        c = [abs(k) + 1 for k in c]
        lo = (abs(lo[0]) + 0.1, abs(lo[1]) + 0.1)
    expr = c[0] * x**2 + c[1] * x * y + c[2] * y**2 + c[3] * x + c[4] * y + c[5]
    box = {x: (sp.Rational(lo[0]), sp.Rational(lo[0] + width[0])),
           y: (sp.Rational(lo[1]), sp.Rational(lo[1] + width[1]))}
    mono = worst_case.box_monotonicity(expr, box)
    if positive:
        assert mono == {x: 1, y: 1}
    h = 1e-6
    for sym, sign in mono.items():
        if sign is None:
            continue
        for px in np.linspace(lo[0], lo[0] + width[0], 5):
            for py in np.linspace(lo[1], lo[1] + width[1], 5):
                dx, dy = (h, 0.0) if sym == x else (0.0, h)
                fd = (float(expr.subs({x: px + dx, y: py + dy}))
                      - float(expr.subs({x: px - dx, y: py - dy}))) / (2 * h)
                if sign == 0:
                    assert abs(fd) <= 1e-6
                else:
                    assert sign * fd >= -1e-6 * (1 + sum(map(abs, c)) * 10)


# ------------------------------------------------------------------------------ CIPS model
@settings(max_examples=8, deadline=None)
@given(p=st.tuples(st.floats(0.5, 3.0), st.floats(0.05, 0.5), st.floats(0.1, 0.8),
                   st.floats(0.001, 0.05), st.floats(0.0, 2.0), st.floats(0.0, 0.05)),
       state=st.tuples(*[st.floats(-1.5, 1.5)] * 4), F=st.floats(-5.0, 5.0))
def test_cips_mechanics_numerically(p, state, F):
    """Appendix A's mechanics at a random state, against Newton-Euler and energy, in floats:

    - kinematics (A.2): the centre of mass's velocity by central differences in time along
      ``x(t) = x + xd t``, ``theta(t) = th + thd t`` gives the kinetic energy ``T`` of
      :func:`energies` (relative 1e-6);
    - the mass matrix read off the Lagrange residuals (A.5)-(A.6) numerically has the
      determinant (A.10) and the accelerations of :func:`equations_of_motion` (A.11) zero the
      residuals; :func:`state_equations` is ``(xd, xdd, thd, thdd)``;
    - Newton for the cart, ``M_c xdd = F - b xd - lambda``, and Euler for the pendulum about its
      centre of mass, ``J thdd = l sin(th) gamma - l cos(th) lambda - d thd`` (the pivot force
      ``(lambda, gamma)`` of :func:`reaction_forces`, torque ``r x f``), hold (relative 1e-9);
    - power balance ``dE/dt = F xd - b xd^2 - d thd^2`` with ``dE/dt`` by central differences
      along the state equations (relative 1e-6);
    - :func:`jacobian` (A, B) equals central differences of the state equations at the
      upright equilibrium (relative 1e-6)."""
    from derive.models import cips

    S = cips.symbols()
    Mc, m, l, J, b, d = p
    g = 9.81
    x, xd, th, thd = state
    par = {S.Mc: Mc, S.m: m, S.l: l, S.J: J, S.g: g, S.b: b, S.d: d, S.F: F}
    st_ = {S.x: x, S.xd: xd, S.th: th, S.thd: thd}
    at = {**par, **st_}
    # kinematics -> T
    kin = cips.kinematics()
    h = 1e-6

    def pos(t):
        sub = {S.xt: x + xd * t, S.tht: th + thd * t}
        return np.array([float(kin.xG.subs(sub).subs(par)), float(kin.yG.subs(sub).subs(par))])

    vG = (pos(h) - pos(-h)) / (2 * h)
    T_num = Mc * xd**2 / 2 + m * vG @ vG / 2 + J * thd**2 / 2
    en = cips.energies()
    assert abs(float(en.T.subs(at)) - T_num) <= 1e-6 * (1 + T_num)
    # mass matrix and accelerations
    res = cips.lagrange_equations()

    def r(xdd, thdd):
        return np.array([float(e.subs({**at, S.xdd: xdd, S.thdd: thdd})) for e in res])

    r0 = r(0.0, 0.0)
    M = np.column_stack([r(1.0, 0.0) - r0, r(0.0, 1.0) - r0])
    det = float(cips.mass_matrix_determinant().subs(at))
    assert abs(np.linalg.det(M) - det) <= 1e-9 * abs(det)
    eom = cips.equations_of_motion()
    acc = np.array([float(eom[S.xdd].subs(at)), float(eom[S.thdd].subs(at))])
    np.testing.assert_allclose(acc, np.linalg.solve(M, -r0), rtol=1e-9, atol=1e-12)
    f = cips.state_equations("F")
    fv = np.array([float(e.subs(at)) for e in f])
    np.testing.assert_allclose(fv, [xd, acc[0], thd, acc[1]], rtol=1e-12, atol=1e-12)
    # Newton-Euler with the pivot force
    rf = cips.reaction_forces()
    acc_sub = {**at, S.xdd: acc[0], S.thdd: acc[1]}
    lam, gam = float(rf.lam.subs(acc_sub)), float(rf.gam.subs(acc_sub))
    scale = abs(F) + b * abs(xd) + Mc * abs(acc[0]) + abs(lam) + 1
    assert abs(Mc * acc[0] - (F - b * xd - lam)) <= 1e-9 * scale
    # torque about G of the pivot force at r = pivot - G = (-l sin th, -l cos th); theta
    # grows clockwise (x_G = x + l sin th), so J thdd = -(r x f)_z - d thd
    torque = l * np.sin(th) * gam - l * np.cos(th) * lam
    scale = J * abs(acc[1]) + l * (abs(lam) + abs(gam)) + d * abs(thd) + 1e-3
    assert abs(J * acc[1] - (torque - d * thd)) <= 1e-9 * scale
    # power balance
    E = en.E

    def energy(v):
        return float(E.subs({**par, **dict(zip(S.STATES, v, strict=True))}))

    v0 = np.array(state)
    dE = (energy(v0 + h * fv) - energy(v0 - h * fv)) / (2 * h)
    power = F * xd - b * xd**2 - d * thd**2
    assert abs(dE - power) <= 1e-6 * (1 + abs(power) + abs(F * xd))
    # the Jacobian at the upright equilibrium
    A, B = cips.jacobian("F")
    zero = {S.x: 0.0, S.xd: 0.0, S.th: 0.0, S.thd: 0.0}

    def rhs(v, force):
        sub = {**par, S.F: force, **dict(zip(S.STATES, v, strict=True))}
        return np.array([float(e.subs(sub)) for e in f])

    An = np.column_stack([(rhs(h * e, 0.0) - rhs(-h * e, 0.0)) / (2 * h) for e in np.eye(4)])
    Bn = (rhs(np.zeros(4), h) - rhs(np.zeros(4), -h)) / (2 * h)
    Ad = np.array(A.subs({**par, **zero}), dtype=float)
    Bd = np.array(B.subs({**par, **zero}), dtype=float).ravel()
    np.testing.assert_allclose(Ad, An, rtol=1e-6, atol=1e-6 * np.abs(An).max())
    np.testing.assert_allclose(Bd, Bn, rtol=1e-6, atol=1e-9)


@settings(max_examples=10, deadline=None)
@given(p=st.tuples(st.floats(0.5, 3.0), st.floats(0.05, 0.5), st.floats(0.1, 0.8),
                   st.floats(0.001, 0.05), st.floats(1.0, 20.0)),
       set_=st.sampled_from(["exact", "approximated"]))
def test_cips_thesis_plants_numerically(p, set_):
    """(5.9)-(5.12): python-control's transfer functions of the numeric state space (damping
    off) give ``b1 = lim s^2 x/u``, ``b2 = lim s^2 theta/u`` (s -> oo) and ``a2`` = the
    square of the positive eigenvalue of A (the nonzero poles are ``+-sqrt(a2)``);
    :func:`coefficients` and :func:`named_coefficients` (sigma = J + m l^2,
    psi = J (M_c + m) + M_c m l^2 put in) equal them, and for the
    approximated set :func:`thesis_plants` equals the transfer functions on the imaginary
    axis (relative 1e-8)."""
    from derive.models import cips

    S = cips.symbols()
    Mc, m, l, J, ka = p
    par = {S.Mc: Mc, S.m: m, S.l: l, S.J: J, S.g: 9.81, S.ka: ka, S.b: 0, S.d: 0}
    A, B, C = (np.array(M.subs(par), dtype=float)
               for M in cips.state_space(set_, cips.THESIS, False, "u"))
    big = 1e4
    Gx = control.ss(A, B, C[0:1], 0)
    Gth = control.ss(A, B, C[1:2], 0)
    b1 = np.real(big**2 * Gx(big))
    b2 = np.real(big**2 * Gth(big))
    a2 = max(np.real(np.linalg.eigvals(A))) ** 2  # poles 0, 0, +-sqrt(a2)
    want = {"b1": b1, "b2": b2, "a2": a2}
    sigma, psi = J + m * l**2, J * (Mc + m) + Mc * m * l**2
    names = {**par, S.sigma: sigma, S.psi: psi, S.kappa: m * l, S.Mt: Mc + m}
    coeffs = cips.coefficients(set_)
    named = cips.named_coefficients(set_)
    for k in ("b1", "b2", "a2"):
        # s^2 G(s) at |s| = 1e4 differs from its limit by O(a2/|s|^2) = 1e-7 relative
        assert abs(float(coeffs[k].subs(par)) - want[k]) <= 1e-6 * abs(want[k]), k
        assert abs(float(named[k].subs(names)) - float(coeffs[k].subs(par))) <= (
            1e-12 * abs(want[k])), k
    if set_ == "approximated":
        P1, P2 = cips.thesis_plants(set_)
        for w in (0.3, 2.0, 9.0):
            for P, G in ((P1, Gx), (P2, Gth)):
                got = _c(P.subs(par).subs(S.s, 1j * w))
                assert abs(got - complex(G(1j * w))) <= 1e-8 * abs(got)


# ------------------------------------------------------------------------------ RIPS model
def _rips_params(scale):
    """Table B.1 with every length and mass scaled by a random factor, and some damping."""
    from derive.models import rips

    S = rips.symbols()
    t = {getattr(S, k): float(v) for k, v in rips.table_b_1().items()}
    for k in ("Mr", "Lr", "Mp", "Lp"):
        t[getattr(S, k)] *= scale
    t[S.Jr] = t[S.Mr] * t[S.Lr] ** 2 / 12
    t[S.Jp] = t[S.Mp] * t[S.Lp] ** 2 / 12
    t[S.Dr], t[S.Dp] = 2e-4, 3e-5
    return S, t


@settings(max_examples=8, deadline=None)
@given(scale=st.floats(0.7, 1.5), state=st.tuples(*[st.floats(-1.2, 1.2)] * 4),
       V=st.floats(-5.0, 5.0))
def test_rips_mechanics_numerically(scale, state, V):
    """Appendix B's mechanics at a random state of a scaled Table B.1 pendulum, in floats:
    the centre of mass (Fig. B.1) differentiated by central differences in time gives the
    velocity components on the arm's basis and the energy ``E = T + V`` of :func:`energies`
    (relative 1e-6); the mass matrix read off the Lagrange residuals (B.2) numerically is
    :func:`mass_matrix` and :func:`equations_of_motion` zero the residuals (relative 1e-9);
    :func:`state_equations` with the voltage input is the torque model with
    ``tau = k_t (V_m - k_m theta')/R_m`` (B.3, :func:`motor_torque`); power balance
    ``dE/dt = tau theta' - D_r theta'^2 - D_p alpha'^2`` along the state equations (central
    differences, relative 1e-6)."""
    from derive.models import rips

    S, par = _rips_params(scale)
    th, al, thd, ald = state
    at = {**par, S.th: th, S.al: al, S.thd: thd, S.ald: ald}
    h = 1e-6
    G = rips.kinematics()

    def pos(t):
        sub = {S.tht: th + thd * t, S.alt: al + ald * t}
        return np.array([float(c.subs(sub).subs(par)) for c in G])

    vG = (pos(h) - pos(-h)) / (2 * h)
    er = np.array([np.cos(th), np.sin(th), 0.0])
    et = np.array([-np.sin(th), np.cos(th), 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    d_sub = {S.tht.diff(S.t): thd, S.alt.diff(S.t): ald}
    comps = [float(c.subs(d_sub).subs({S.tht: th, S.alt: al}).subs(par))
             for c in rips.velocity_components()]
    np.testing.assert_allclose(comps, [vG @ er, vG @ et, vG @ ez], rtol=1e-6, atol=1e-9)
    T = par[S.Jr] * thd**2 / 2 + par[S.Mp] * vG @ vG / 2 + par[S.Jp] * ald**2 / 2
    Vpot = par[S.Mp] * par[S.g] * pos(0.0)[2]
    en = rips.energies()
    assert abs(float(en.E.subs(at)) - (T + Vpot)) <= 1e-6 * (abs(T) + abs(Vpot) + 1e-6)
    tau = par[S.kt] * (V - par[S.km] * thd) / par[S.Rm]
    assert abs(float(rips.motor_torque().subs({**at, S.Vm: V})) - tau) <= 1e-12 * (1 + abs(tau))
    res = rips.lagrange_equations()

    def r(a1, a2):
        return np.array([float(e.subs({**at, S.tau: tau, S.thdd: a1, S.aldd: a2}))
                         for e in res])

    r0 = r(0.0, 0.0)
    M = np.column_stack([r(1.0, 0.0) - r0, r(0.0, 1.0) - r0])
    np.testing.assert_allclose(np.array(rips.mass_matrix().subs(at), dtype=float), M,
                               rtol=1e-9, atol=1e-15)
    eom = rips.equations_of_motion()
    acc = np.array([float(eom[k].subs({**at, S.tau: tau})) for k in (S.thdd, S.aldd)])
    np.testing.assert_allclose(M @ acc, -r0, rtol=1e-9, atol=1e-12 * np.abs(r0).max())
    f_tau = np.array([float(e.subs({**at, S.tau: tau})) for e in rips.state_equations("tau")])
    f_v = np.array([float(e.subs({**at, S.Vm: V})) for e in rips.state_equations("V")])
    np.testing.assert_allclose(f_tau, [thd, ald, *acc], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f_v, f_tau, rtol=1e-9, atol=1e-12)

    def energy(v):
        return float(en.E.subs({**par, **dict(zip(S.STATES, v, strict=True))}))

    v0 = np.array(state)
    dE = (energy(v0 + h * f_v) - energy(v0 - h * f_v)) / (2 * h)
    power = tau * thd - par[S.Dr] * thd**2 - par[S.Dp] * ald**2
    assert abs(dE - power) <= 1e-6 * (abs(tau * thd) + abs(power) + 1e-6)


@settings(max_examples=5, deadline=None)
@given(scale=st.floats(0.7, 1.5))
def test_rips_linearise_is_the_finite_difference_jacobian(scale):
    """(3.146): :func:`linearise` (A, B) at the upright rest equals central differences (step
    1e-6) of the nonlinear state equations (relative 1e-6 of the largest entry)."""
    from derive.models import rips

    S, par = _rips_params(scale)
    f = rips.state_equations("V")

    def rhs(v, u):
        sub = {**par, S.Vm: u, **dict(zip(S.STATES, v, strict=True))}
        return np.array([float(e.subs(sub)) for e in f])

    h = 1e-6
    An = np.column_stack([(rhs(h * e, 0.0) - rhs(-h * e, 0.0)) / (2 * h) for e in np.eye(4)])
    Bn = (rhs(np.zeros(4), h) - rhs(np.zeros(4), -h)) / (2 * h)
    A, B = rips.linearise("V")
    Ad = np.array(A.subs(par), dtype=float)
    Bd = np.array(B.subs(par), dtype=float).ravel()
    np.testing.assert_allclose(Ad, An, rtol=1e-6, atol=1e-6 * np.abs(An).max())
    np.testing.assert_allclose(Bd, Bn, rtol=1e-6, atol=1e-6 * np.abs(Bn).max())


def test_rips_simo_loop_against_python_control():
    """(3.33) for the RIPS at Table B.1: with python-control's transfer functions of the
    numeric state space (common denominator ``det(sI - A)``), ``s D + N_theta (kd1 s^2 + kp1 s
    + ki1) + N_alpha (kd2 s^2 + kp2 s + ki2)`` by numpy products equals
    :func:`simo_characteristic` for random gains, and the matching system gives ``M g - rhs`` =
    that polynomial minus the target (3.39) (relative 1e-9 of the largest coefficient)."""
    from derive.models import rips

    Z = rips.simo_symbols()
    S = rips.symbols()
    par = {getattr(S, k): v for k, v in rips.table_b_1().items()}
    A, B, C, _ = (np.array(M.subs(par), dtype=float) for M in rips.state_space("corrected"))
    D = np.real(np.poly(A))
    nums = []
    for k in range(2):
        G = control.ss2tf(A, B, C[k:k + 1], np.zeros((1, 1)))
        n, d = np.ravel(G.num[0][0]), np.ravel(G.den[0][0])
        nums.append(n / d[0])
        np.testing.assert_allclose(d / d[0], D, rtol=1e-9, atol=1e-9 * np.abs(D).max())
    coeffs = {getattr(Z, k): sp.sympify(v).subs(par)
              for k, v in rips.tf_coefficients("corrected").items()}
    M = rips.simo_matching()
    rng = np.random.default_rng(4)
    for _ in range(3):
        g = rng.uniform(-5, 5, 6)
        p = rng.uniform(-5, 5, 5)
        kp1, ki1, kd1, kp2, ki2, kd2 = g
        char = np.polyadd(np.polymul([1, 0], D),
                          np.polyadd(np.polymul(nums[0], [kd1, kp1, ki1]),
                                     np.polymul(nums[1], [kd2, kp2, ki2])))
        sub = {**coeffs, **dict(zip(Z.gains, g, strict=True)), **dict(zip(Z.p, p, strict=True))}
        got = [float(c.subs(sub)) for c in rips.simo_characteristic().all_coeffs()]
        scale = np.abs(char).max()
        assert np.max(np.abs(np.array(got) - char[-len(got):])) <= 1e-9 * scale
        Mn = np.array(M.M.subs(sub), dtype=float)
        rhs = np.array(M.rhs.subs(sub), dtype=float).ravel()
        target = np.array([1.0, *p[::-1]])
        for i, j in enumerate(M.rows):
            assert abs((Mn[i] @ g - rhs[i]) - (char[5 - j] - target[5 - j])) <= 1e-9 * scale


# ----------------------------------------------------------------------------------- Routh
@settings(max_examples=15, deadline=None)
@given(c=st.tuples(*[st.integers(1, 9)] * 3), d=st.integers(-5, 5).filter(bool),
       ks=st.lists(st.floats(-30.0, 30.0), min_size=5, max_size=5))
def test_routh_analysis_against_numpy_roots(c, d, ks):
    """One Routh analysis of ``s^4 + c2 s^3 + c1 s^2 + (c0 + d K) s + K`` in ``K``: a value of
    K inside a stable interval has every numpy root in the open left half-plane, one outside
    has one in the closed right half-plane (values within 1e-6 of an interval end or a
    critical value are skipped, where the float verdict is unreliable)."""
    from derive.routh import routh_analysis

    s, K = sp.symbols("s K")
    c2, c1, c0 = c
    ra = routh_analysis(s**4 + c2 * s**3 + c1 * s**2 + (c0 + d * K) * s + K, K)
    ends = [float(v) for iv in ra.stable_intervals for v in iv if v is not None]
    ends += [float(v) for v in ra.critical_values]
    for k in ks:
        if any(abs(k - e) < 1e-6 for e in ends):
            continue
        inside = any((lo is None or k > float(lo)) and (hi is None or k < float(hi))
                     for lo, hi in ra.stable_intervals)
        roots = np.roots([1, c2, c1, c0 + d * k, k])
        assert inside == bool(np.all(roots.real < 0)), (k, ra.stable_intervals)
