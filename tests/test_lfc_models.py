"""LFC models: symbolic plants (derive.models.lfc) vs block-diagram reductions by python-control,
the printed equations (6.1)-(6.4), (6.7), (6.13)-(6.15), (6.33), and the linear runs of
numeric.lfc.simulate_lfc vs the transfer-function responses of the load path."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from derive.models import lfc as dlfc
from numeric import lfc
from numeric.simulate import PID

PROPOSED = PID(6.5208, 8.7649, 3.1385)  # Section 6.4.1.1 gains (inputs here, not results)
S = dlfc.symbols()

# tolerances: exact methods (ZOH of a step, exact expm) agree with python-control to rounding;
# 1e-9 relative to the peak leaves room for the conditioning of tf2ss / expm on these plants.
EXACT = 1e-9


# ------------------------------------------------------------------------------ helpers
def _tf(num, den):
    return control.tf(np.asarray(num, float), np.asarray(den, float))


def _freq(sysfun, w):
    return np.array([complex(sysfun(1j * wk)) for wk in w])


def _sym_eval(expr, values, w):
    f = sympy.lambdify(S.s, expr.subs(values), "numpy")
    return np.array([complex(f(1j * wk)) for wk in w])


def _shifted_step(sys, t, t0, amp):
    """Exact response to ``amp * step(t - t0)`` on an arbitrary grid (expm per sample)."""
    ss = control.tf2ss(sys)
    A, B, C, D = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C, ss.D))
    n = A.shape[0]
    G = np.zeros((n + 1, n + 1))
    G[:n, :n], G[:n, n:] = A, B
    y = np.zeros(t.size)
    for k, tk in enumerate(t):
        if tk >= t0:
            x = scipy.linalg.expm(G * (tk - t0))[:n, n]
            y[k] = amp * (C @ x + D[0, 0])[0]
    return y


W = np.array([0.03, 0.3, 1.0, 3.0, 10.0])
pos = st.floats(0.05, 5.0)


# ------------------------------------------------------------------------- printed equations
def test_compare_printed_verdicts_and_corrections():
    rows = {r["equation"]: r for r in dlfc.compare_printed()}
    for eq in ("(6.1)", "(6.2)", "(6.7)", "(6.13) K", "(6.13) b1", "(6.13) b2", "(6.15)",
               "(6.33)"):
        assert rows[eq]["equal"] is True, eq
    for eq in ("(6.3)", "(6.4)", "(6.13) b0", "(6.14)"):
        assert rows[eq]["equal"] is False, eq
    assert "with c T_R s + 1 it is equal" in rows["(6.3)"]["note"]
    assert "with c T_R s + 1 it is equal" in rows["(6.4)"]["note"]
    assert rows["(6.14)"]["note"].endswith("True")
    for r in rows.values():
        assert set(r) == {"equation", "printed", "derived", "equal", "note", "printed_latex",
                          "derived_latex"}
        assert r["printed_latex"] and r["derived_latex"]


def test_corrected_6_13_b0_and_6_14_realisation():
    g = dlfc.generalised_6_13()
    sigma = S.T_G * S.T_T * S.T_P
    assert sympy.simplify(g.b0 - (1 + S.K_P / S.R) / sigma) == 0
    assert sympy.simplify(g.K - S.K_P / sigma) == 0
    A, B, C = dlfc.state_space_6_14(corrected=True)
    tf = sympy.cancel((C * (S.s * sympy.eye(3) - A).inv() * B)[0, 0])
    target = S.K / (S.s**3 + S.b2 * S.s**2 + S.b1 * S.s + S.b0)
    assert sympy.cancel(tf - target) == 0
    # numeric cross-check: (6.13) with Case 1 values vs numeric.lfc.loop_plant (monic)
    p = lfc.nominal("nonreheat")
    vals = {S.K_P: p.K_P, S.T_P: p.T_P, S.T_G: p.T_G, S.T_T: p.T_T, S.R: p.R}
    num, den = lfc.loop_plant("nonreheat", p)
    den_m = den / den[0]
    assert np.allclose([float(g.b2.subs(vals)), float(g.b1.subs(vals)), float(g.b0.subs(vals))],
                       den_m[1:], rtol=1e-12)
    assert math.isclose(float(g.K.subs(vals)), num[-1] / den[0], rel_tol=1e-12)


# ----------------------------------------------------------- symbolic == block reductions
@settings(max_examples=25)
@given(KP=st.floats(1.0, 200.0), TP=st.floats(1.0, 40.0), TG=pos, TT=pos, R=st.floats(0.5, 5.0),
       TR=st.floats(0.5, 10.0), c=st.floats(0.05, 0.95), H=st.floats(1.0, 40.0),
       D=st.floats(0.5, 20.0))
def test_symbolic_plants_equal_python_control_reductions(KP, TP, TG, TT, R, TR, c, H, D):
    GG = _tf([1], [TG, 1])
    GTn = _tf([1], [TT, 1])
    # reheat: HP stage in series with (c + (1 - c)/(1 + s T_R)) (parallel connection)
    GTr = control.series(GTn, control.parallel(_tf([c], [1]), _tf([1 - c], [TR, 1])))
    GP = _tf([KP], [TP, 1])
    GPi = _tf([1], [2 * H, D])
    droop = _tf([1 / R], [1])
    vals = {S.K_P: KP, S.T_P: TP, S.T_G: TG, S.T_T: TT, S.R: R, S.T_R: TR, S.c: c, S.H: H,
            S.D: D}
    cases = {"nonreheat": (GTn, GP), "reheat": (GTr, GP), "newengland": (GTn, GPi)}
    for model, (GT, Gp) in cases.items():
        ref = control.feedback(control.series(GG, GT, Gp), droop)
        got = _sym_eval(dlfc.plant(model), vals, W)
        exp = _freq(ref, W)
        assert np.allclose(got, exp, rtol=1e-9, atol=0), model
        # numeric.lfc builds the same plants from its parameters
        a = lfc.AreaParams(K_P=KP, T_P=TP, T_G=TG, T_T=TT, R=R, T_R=TR, c=c)
        if model == "newengland":
            a = lfc.newengland_area(H, D, TG, TT, R=R)
        num, den = lfc.loop_plant(model, a)
        assert np.allclose(_freq(_tf(num, den), W), exp, rtol=1e-9, atol=0), model
        onum, oden = lfc.plant(model, a)
        assert np.allclose(_freq(_tf(onum, oden), W), _freq(control.series(GG, GT, Gp), W),
                           rtol=1e-9, atol=0)


@settings(max_examples=15)
@given(KP=st.floats(1.0, 200.0), TP=st.floats(1.0, 40.0), TG=pos, TT=pos, R=st.floats(0.5, 5.0),
       kp=st.floats(0.1, 10.0), ki=st.floats(0.1, 10.0), kd=st.floats(0.0, 5.0))
def test_load_path_symbolic_equals_numeric_equals_feedback(KP, TP, TG, TT, R, kp, ki, kd):
    vals = {S.K_P: KP, S.T_P: TP, S.T_G: TG, S.T_T: TT, S.R: R, S.Kp: kp, S.Ki: ki, S.Kd: kd}
    a = lfc.AreaParams(K_P=KP, T_P=TP, T_G=TG, T_T=TT, R=R)
    num, den = lfc.load_path("nonreheat", a, PID(kp, ki, kd))
    # -G_P/(1 + G_G G_T G_P (1/R + C)) by python-control: feedback of -G_P with the rest
    s = control.tf("s")
    GP = KP / (TP * s + 1)
    rest = 1 / (TG * s + 1) / (TT * s + 1) * (1 / R + kp + ki / s + kd * s)
    W1 = W[1:]
    ref = _freq(lambda z: -GP(z) / (1 + GP(z) * rest(z)), W1)
    assert np.allclose(_freq(_tf(num, den), W1), ref, rtol=1e-9)
    assert np.allclose(_sym_eval(dlfc.load_path("nonreheat"), vals, W1), ref, rtol=1e-9)


# ------------------------------------------------------------ linear simulation == TF response
@pytest.mark.parametrize("model", ["nonreheat", "reheat"])
@pytest.mark.parametrize("N", [None, 50.0])
def test_linear_run_equals_forced_response_of_load_path(model, N):
    p = lfc.nominal(model)
    cases = [p, p.scaled(0.5), p.scaled(1.5)]
    t = np.linspace(0.0, 30.0, 3001)
    res = lfc.simulate_lfc(model, cases, PROPOSED, t, N=N)
    assert res.df.shape == (3, 1, t.size) and res.ptie is None
    assert np.array_equal(res.ace, res.df)
    pid = PROPOSED if N is None else PID(PROPOSED.Kp, PROPOSED.Ki, PROPOSED.Kd, N=N)
    on = t >= 1.0
    for b, q in enumerate(cases):
        sys = _tf(*lfc.load_path(model, q, pid))
        y = np.zeros(t.size)
        y[on] = 0.01 * control.forced_response(sys, T=t[on] - 1.0, U=np.ones(on.sum())).outputs
        peak = np.abs(y).max()
        assert peak > 1e-4
        assert np.abs(res.df[b, 0] - y).max() <= EXACT * peak
        # ``finite`` flags the unstable cases (the -50 % plant with N = 50 is one)
        stable = np.max(np.roots(lfc.load_path(model, q, pid)[1]).real) < 0
        assert bool(res.finite[b]) == (stable or peak < 1e12)


def test_load_step_between_grid_points_is_exact():
    p = lfc.nominal("reheat")
    t = np.linspace(0.0, 20.0, 401)
    res = lfc.simulate_lfc("reheat", p, PROPOSED, t, t_load=1.2345)
    y = _shifted_step(_tf(*lfc.load_path("reheat", p, PROPOSED)), t, 1.2345, 0.01)
    assert np.abs(res.df[0, 0] - y).max() <= EXACT * np.abs(y).max()


def test_describing_function_gdb_is_linear_and_exact():
    """The describing-function GDB keeps the loop linear: equal to the load path with the
    governor (N1 + (N2/omega0) s)/(1 + s T_G) (here with a milder PID: the thesis's PID with
    this describing function is unstable, see the next test)."""
    p = lfc.nominal("nonreheat")
    pid = PID(0.5, 0.3, 0.0)
    gdb = {"model": "describing", "N1": 0.8, "N2": -0.2}
    t = np.linspace(0.0, 30.0, 3001)
    res = lfc.simulate_lfc("nonreheat", p, pid, t, gdb=gdb)
    y = _shifted_step(_tf(*lfc.load_path("nonreheat", p, pid, gdb=gdb)), t[::50], 1.0, 0.01)
    assert np.abs(res.df[0, 0, ::50] - y).max() <= EXACT * np.abs(y).max()
    assert res.settings["gdb"]["model"] == "describing"


def test_describing_function_with_thesis_pid_is_unstable():
    # measured fact: with N1 + (N2/pi) s the right-half-plane zero at pi*N1/|N2| = 12.6 rad/s
    # destabilises the loop of the thesis's PID (Kd = 3.1385)
    p = lfc.nominal("nonreheat")
    num, den = lfc.load_path("nonreheat", p, PROPOSED, gdb={"model": "describing"})
    assert np.max(np.roots(den).real) > 0
    num0, den0 = lfc.load_path("nonreheat", p, PROPOSED)
    assert np.max(np.roots(den0).real) < 0


# ------------------------------------------------------------------------------- two areas
def _two_area_numeric(expr, a, T12, pid):
    tw = dlfc.two_area()
    vals = {S.T12: T12, sympy.pi: math.pi}
    for Si in tw["symbols"]:
        vals.update({Si.K_P: a.K_P, Si.T_P: a.T_P, Si.T_G: a.T_G, Si.T_T: a.T_T, Si.R: a.R,
                     Si.B: a.B, Si.Kp: pid.Kp, Si.Ki: pid.Ki, Si.Kd: pid.Kd})
    num, den = sympy.fraction(expr)  # expanded numerator over the common denominator
    num = [float(c) for c in sympy.Poly(num.xreplace(vals), S.s).all_coeffs()]
    den = [float(c) for c in sympy.Poly(den.xreplace(vals), S.s).all_coeffs()]
    return num, den


def test_two_area_simulation_equals_symbolic_closed_loop():
    mp0 = lfc.nominal("two_area")
    a = mp0.areas[0]
    T12 = 0.545 / (2 * math.pi)  # stable with the thesis's PID (see the next test)
    mp = lfc.MultiArea(mp0.areas, ((0, 1, T12),))
    t = np.linspace(0.0, 30.0, 601)
    res = lfc.simulate_lfc("two_area", mp, PROPOSED, t, load=(0.01, 0.01), t_load=(1.0, 15.0))
    assert res.df.shape == (1, 2, t.size) and res.ptie.shape == (1, 2, t.size)
    assert np.allclose(res.ptie[0, 1], -res.ptie[0, 0], atol=1e-15)
    tw = dlfc.two_area()
    sel = slice(None, None, 20)
    for key, sig in (("df1", res.df[0, 0]), ("df2", res.df[0, 1]), ("ptie1", res.ptie[0, 0]),
                     ("ace1", res.ace[0, 0])):
        y = np.zeros(t[sel].size)
        for j, t0 in ((1, 1.0), (2, 15.0)):
            sys = _tf(*_two_area_numeric(tw[f"{key}/Pd{j}"], a, T12, PROPOSED))
            y += _shifted_step(sys, t[sel], t0, 0.01)
        assert np.abs(sig[sel] - y).max() <= 1e-8 * np.abs(y).max(), key


def test_two_area_printed_T12_is_unstable_with_the_thesis_pid():
    """Measured: Note 2's T12 = 0.545 in (6.6) (2 pi T12 = 3.42) gives an unstable loop with the
    thesis's PID on both ACEs; 2 pi T12 = 0.545 is stable.  Decided from the symbolic
    closed-loop denominator and seen in the simulation."""
    a = lfc.nominal("two_area").areas[0]
    tw = dlfc.two_area()
    for T12, unstable in ((0.545, True), (0.545 / (2 * math.pi), False)):
        _, den = _two_area_numeric(tw["df1/Pd1"], a, T12, PROPOSED)
        assert bool(np.max(np.roots(den).real) > 0) == unstable
    t = np.linspace(0.0, 40.0, 801)
    res = lfc.simulate_lfc("two_area", lfc.nominal("two_area"), PROPOSED, t)
    assert np.abs(res.df[0, 0, -50:]).max() > 1.0  # grown from a 0.01 p.u. load


# ------------------------------------------------------------------------- New England data
def test_newengland_nominal_is_table_6_7_and_6_33():
    ne = lfc.nominal("newengland")
    table = ((35.8, 10.0, 0.15, 0.3), (26.4, 8.0, 0.1, 0.3), (34.5, 14.0, 0.1, 0.3))
    for a, (H, D, TG, TT) in zip(ne.areas, table, strict=True):
        assert (a.H, a.D, a.T_G, a.T_T, a.R) == (H, D, TG, TT, 0.05)
        assert math.isclose(a.B, D + 1 / 0.05)
        assert math.isclose(a.K_P, 1 / D) and math.isclose(a.T_P, 2 * H / D)
        num, den = lfc.loop_plant("newengland", a)
        vals = {S.H: H, S.D: D, S.T_G: TG, S.T_T: TT, S.R: 0.05}
        printed = dlfc.printed_equations()["(6.33)"]
        assert np.allclose(_freq(_tf(num, den), W), _sym_eval(printed, vals, W), rtol=1e-12)
    t = np.linspace(0.0, 100.0, 1001)
    res = lfc.simulate_lfc("newengland", ne, PID(4.3644, 1.1676, 1.6518), t,
                           load=(0.038, 0.064, 0.043), t_load=(1.0, 50.0, 80.0))
    assert res.df.shape == (1, 3, t.size) and res.finite.all()
    assert abs(res.ptie[0].sum(axis=0)).max() < 1e-12  # net tie power is conserved
    assert res.settings["df_unit"] == "p.u."


# ------------------------------------------------------------------ parameters and errors
def test_area_params_scaling_and_replace():
    p = lfc.nominal("reheat")
    q = p.scaled(1.5)
    for name in ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c"):
        assert math.isclose(getattr(q, name), 1.5 * getattr(p, name))
    assert p.replace(R=3.0).R == 3.0 and p.replace(R=3.0).K_P == p.K_P
    ne = lfc.nominal("newengland").areas[0]
    h = ne.scaled(0.5)
    assert math.isclose(h.H, 0.5 * ne.H) and math.isclose(h.K_P, 1 / h.D)
    assert math.isclose(ne.replace(D=5.0).K_P, 0.2)
    two = lfc.nominal("two_area")
    assert two.T12 == 0.545 and math.isclose(two.scaled(0.5).T12, 0.2725)
    assert two.scaled(0.5, ties=False).T12 == 0.545


@pytest.mark.parametrize("call", [
    lambda: lfc.nominal("threearea"),
    lambda: dlfc.plant("two_area"),
    lambda: lfc.AreaParams(K_P=-1, T_P=20, T_G=0.08, T_T=0.3, R=2.4),
    lambda: lfc.AreaParams(K_P=120, T_P=20, T_G=0.08, T_T=0.3),
    lambda: lfc.AreaParams(K_P=120, T_P=20, T_G=0.08, T_T=0.3, R=2.4, T_R=4.2),
    lambda: lfc.nominal("nonreheat").replace(Q=1),
    lambda: lfc.simulate_lfc("reheat", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 2]),
    lambda: lfc.simulate_lfc("two_area", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 2]),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 3]),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), "pid", [0, 1, 2]),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 2],
                             grc={"rate": -1}),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 2],
                             gdb={"model": "hysteresis"}),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), PROPOSED, [0, 1, 2],
                             anti_windup="maybe"),
    lambda: lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), PID(1, 1, 0, u_max=1),
                             [0, 1, 2]),
    lambda: lfc.simulate_lfc("nonreheat", [lfc.nominal("nonreheat")] * 2, [PROPOSED] * 3,
                             [0, 1, 2]),
])
def test_bad_input_raises_input_error(call):
    with pytest.raises(InputError):
        call()


def test_batch_broadcast_equals_one_by_one():
    p = lfc.nominal("nonreheat")
    t = np.linspace(0.0, 10.0, 501)
    pids = [PROPOSED, PID(1.0, 0.5, 0.2)]
    both = lfc.simulate_lfc("nonreheat", p, pids, t, grc={"rate": 0.1 / 60},
                            gdb={"model": "backlash", "width": 0.0006})
    for b, pid in enumerate(pids):
        one = lfc.simulate_lfc("nonreheat", p, pid, t, grc={"rate": 0.1 / 60},
                               gdb={"model": "backlash", "width": 0.0006})
        assert np.array_equal(one.df[0], both.df[b])
        assert np.array_equal(one.u[0], both.u[b])
