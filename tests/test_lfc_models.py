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
from numeric.models import lfc as mlfc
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


# ----------------------------------------------- generated matrices vs the former hand assembly
# numeric.lfc._assemble / numeric.adaptive.lfc_state_space built these matrices by hand before
# they were generated from derive.models.lfc (loop_state_space, plant_state_space) through
# derive.codegen (numeric.models.lfc).  That hand code is kept here verbatim as the independent
# reference.  Tolerance: both evaluate the same sums of two to four products/quotients of the
# parameters in a different order, so entries agree to a few ulps; GEN_RTOL = 1e-13 relative
# to the largest entry of the matrix (measured on the thesis cases of the loop: <= 2.8e-16; the
# plant of numeric.adaptive is generated without CSE and is bit-identical).
GEN_RTOL = 1e-13

class _Lin:
    """A linear expression ``cx . x + cw . w`` over the states and the inputs of the loop."""

    __slots__ = ("x", "w")

    def __init__(self, n, nw):
        self.x = np.zeros(n)
        self.w = np.zeros(nw)

    def __add__(self, o):
        r = _Lin(0, 0)
        r.x, r.w = self.x + o.x, self.w + o.w
        return r

    def __sub__(self, o):
        r = _Lin(0, 0)
        r.x, r.w = self.x - o.x, self.w - o.w
        return r

    def __mul__(self, k):
        r = _Lin(0, 0)
        r.x, r.w = self.x * k, self.w * k
        return r

    __rmul__ = __mul__



def _hand_assemble(S, model, mp, pids, grc, gdb):
    """Matrices of one case: the base (all modes 0) ``A [n, n]``, ``Bw [n, nw]``, the per-area
    rows a mode changes (``rows``: turbine row ``t``, integrator row ``z``, the turbine
    derivative with the backlash engaged upwards/downwards), the block input rows ``Q`` and the
    governor-output rate rows ``Qdot`` (backlash direction), and the output rows (with the error
    rows ``e`` for the integrator clamp)."""
    n, nw = S.n, S.nw
    areas = mp.areas if isinstance(mp, lfc.MultiArea) else (mp,)
    Tm = mp.tie_matrix() if isinstance(mp, lfc.MultiArea) else np.zeros((1, 1))

    def X(k):
        e = _Lin(n, nw)
        e.x[k] = 1.0
        return e

    def W(k):
        e = _Lin(n, nw)
        e.w[k] = 1.0
        return e

    zero = _Lin(n, nw)
    deriv = [dict() for _ in areas]  # state name -> expression (mode independent)
    q_rows = [None] * S.nq
    rows = []  # per area: what the modes change
    qdot_rows = [None] * S.nq
    out = {"df": [], "ptie": [], "ace": [], "u": [], "e": []}
    df = [X(S.st[i]["f"]) for i in range(len(areas))]
    ptie = [X(S.st[i]["p"]) if S.multi else zero for i in range(len(areas))]
    ptie_dot = []
    for i in range(len(areas)):
        acc = zero
        for j in range(len(areas)):
            if Tm[i, j]:
                acc = acc + 2.0 * math.pi * Tm[i, j] * (df[i] - df[j])
        ptie_dot.append(acc)
    for i, a in enumerate(areas):
        st = S.st[i]
        pid = pids[i]
        # turbine output P_T and generated power P_G
        if "r" in st:
            P_T = a.c * X(st["t"]) + (1.0 - a.c) * X(st["r"])
        else:
            P_T = X(st["t"])
        gov_rl = (i, "grc_rl") in S.bidx and grc["where"] == "governor"
        if (i, "grc_rl") in S.bidx and not gov_rl:
            j = S.bidx[(i, "grc_rl")]
            q_rows[j] = P_T
            P_G = W(j)
        else:
            P_G = P_T
        P_d = W(S.load0 + i)
        Kp_sys, Tp = a.K_P, a.T_P
        df_dot = (Kp_sys * (P_G - P_d - ptie[i]) - df[i]) * (1.0 / Tp)
        if S.multi:
            ace = a.B * df[i] + ptie[i]
            ace_dot = a.B * df_dot + ptie_dot[i]
        else:
            ace, ace_dot = df[i], df_dot
        e, e_dot = ace * -1.0, ace_dot * -1.0
        # PID
        u = pid.Kp * e + pid.Ki * X(st["z"])
        if "d" in st and pid.Kd != 0.0:
            Nf = pid.N
            u = u + pid.Kd * Nf * (e - Nf * X(st["d"]))
            deriv[i]["d"] = e - Nf * X(st["d"])
        else:
            u = u + pid.Kd * e_dot
            if "d" in st:
                deriv[i]["d"] = zero
        deriv[i]["z"] = e
        v = u - df[i] * (1.0 / a.R)
        # governor (+ describing-function GDB)
        g = X(st["g"])
        deriv[i]["g"] = (v - g) * (1.0 / a.T_G)
        if gdb is not None and gdb["model"] == "describing":
            kk = gdb["N2"] / gdb["omega0"]
            y_g = (kk / a.T_G) * v + (gdb["N1"] - kk / a.T_G) * g
        else:
            y_g = g
        if gov_rl:  # literal rate limiter on the valve position
            j = S.bidx[(i, "grc_rl")]
            q_rows[j] = y_g
            y_g = W(j)
        xt = X(st["t"])
        gov_lim = grc is not None and grc["where"] == "governor"
        info = {"t": st["t"], "z": st["z"], "one": S.one,
                "lim": st["g"] if gov_lim else st["t"]}
        if (i, "backlash") in S.bidx:
            j = S.bidx[(i, "backlash")]
            q_rows[j] = y_g
            # direction of the valve: the governor state's rate (a held limiter output: none)
            qdot_rows[j] = None if gov_rl else deriv[i]["g"]
            G_out = W(j)
            h = 0.5 * gdb["width"]
            info["up"] = (y_g - h * W(S.one) - xt) * (1.0 / a.T_T)
            info["down"] = (y_g + h * W(S.one) - xt) * (1.0 / a.T_T)
        else:
            G_out = y_g
        lin_t = (G_out - xt) * (1.0 / a.T_T)
        if (i, "grc_aw") in S.bidx:
            q_rows[S.bidx[(i, "grc_aw")]] = deriv[i]["g"] if gov_lim else lin_t
        deriv[i]["t"] = lin_t
        rows.append(info)
        if "r" in st:
            deriv[i]["r"] = (xt - X(st["r"])) * (1.0 / a.T_R)
        deriv[i]["f"] = df_dot
        if S.multi:
            deriv[i]["p"] = ptie_dot[i]
        out["df"].append(df[i])
        out["ptie"].append(ptie[i])
        out["ace"].append(ace)
        out["u"].append(u)
        out["e"].append(e)
    # check the evaluation order of the blocks (block j may use outputs of blocks < j only)
    for j, q in enumerate(q_rows):
        if np.any(q.w[j:S.nq] != 0.0):
            raise AssertionError("nonlinear block depends on itself or a later block")
    A = np.zeros((n, n))
    Bw = np.zeros((n, nw))
    for i in range(len(areas)):
        for name, expr in deriv[i].items():
            A[S.st[i][name]] = expr.x
            Bw[S.st[i][name]] = expr.w
    Q = (np.array([q.x for q in q_rows]).reshape(S.nq, n),
         np.array([q.w for q in q_rows]).reshape(S.nq, nw))
    zrow = _Lin(n, nw)
    Qd = (np.array([(q or zrow).x for q in qdot_rows]).reshape(S.nq, n),
          np.array([(q or zrow).w for q in qdot_rows]).reshape(S.nq, nw))
    O = {k: (np.array([e.x for e in v]), np.array([e.w for e in v])) for k, v in out.items()}
    return (A, Bw, rows), Q, Qd, O



def _hand_plant_state_space(params) -> dict:
    """The linear LFC plant of :mod:`numeric.lfc` with the control inputs open: for a
    :class:`numeric.lfc.MultiArea` (or one :class:`numeric.lfc.AreaParams`) per area i

    ``Δf_i' = (K_P,i (ΔP_G,i - ΔP_d,i - ΔP_tie,i) - Δf_i)/T_P,i``, turbine ``x_T' = (X_G -
    x_T)/T_T`` (reheat: ``x_R' = (x_T - x_R)/T_R``, ``ΔP_G = c x_T + (1 - c) x_R``), governor
    ``X_G' = (U_i - Δf_i/R_i - X_G)/T_G``, tie line ``ΔP_tie,i' = 2 pi sum_j T_ij (Δf_i -
    Δf_j)`` (6.6) -- the equations :func:`numeric.lfc.simulate_lfc` assembles (tested equal).

    Returns ``dict(A, B, E, C, outputs, states)``: ``B`` [nx, m] the control inputs U_i
    (added to the governor input), ``E`` [nx, m] the loads ΔP_d,i (at the power-system
    input), ``C`` rows ``ACE_1..ACE_m, Δf_1..Δf_m, ΔP_tie,1..ΔP_tie,m`` with ``ACE_i = B_i
    Δf_i + ΔP_tie,i`` (6.5) (one area: ACE = Δf, ΔP_tie = 0)."""
    if isinstance(params, lfc.MultiArea):
        areas, Tm = list(params.areas), params.tie_matrix()
    elif isinstance(params, lfc.AreaParams):
        areas, Tm = [params], np.zeros((1, 1))
    else:
        raise InputError("params must be numeric.lfc.MultiArea or AreaParams")
    multi = len(areas) > 1
    names, idx = [], {}
    for i, a in enumerate(areas):
        for s in ("f", "t") + (("r",) if a.reheat else ()) + ("g",) + (("p",) if multi else ()):
            idx[(i, s)] = len(names)
            names.append(f"{s}{i + 1}")
    nx, m = len(names), len(areas)
    A = np.zeros((nx, nx))
    Bu = np.zeros((nx, m))
    E = np.zeros((nx, m))
    C = np.zeros((3 * m, nx))
    for i, a in enumerate(areas):
        f, tt, g = idx[(i, "f")], idx[(i, "t")], idx[(i, "g")]
        if a.reheat:
            rr = idx[(i, "r")]
            A[f, tt] += a.K_P * a.c / a.T_P
            A[f, rr] += a.K_P * (1.0 - a.c) / a.T_P
            A[rr, tt] += 1.0 / a.T_R
            A[rr, rr] -= 1.0 / a.T_R
        else:
            A[f, tt] += a.K_P / a.T_P
        A[f, f] -= 1.0 / a.T_P
        E[f, i] = -a.K_P / a.T_P
        A[tt, g] += 1.0 / a.T_T
        A[tt, tt] -= 1.0 / a.T_T
        A[g, f] -= 1.0 / (a.R * a.T_G)
        A[g, g] -= 1.0 / a.T_G
        Bu[g, i] = 1.0 / a.T_G
        C[m + i, f] = 1.0
        C[i, f] = a.B if multi else 1.0
        if multi:
            p = idx[(i, "p")]
            A[f, p] -= a.K_P / a.T_P
            for j in range(m):
                if Tm[i, j]:
                    A[p, f] += 2.0 * np.pi * Tm[i, j]
                    A[p, idx[(j, "f")]] -= 2.0 * np.pi * Tm[i, j]
            C[i, p] = 1.0
            C[2 * m + i, p] = 1.0
    outputs = ([f"ACE{i + 1}" for i in range(m)] + [f"df{i + 1}" for i in range(m)]
               + [f"ptie{i + 1}" for i in range(m)])
    return dict(A=A, B=Bu, E=E, C=C, outputs=outputs, states=names)


def _hand_mode_matrices(base, digits, grc):
    """``(A, Bw)`` of one mode (per area ``(b, g)``, see :class:`_Structure`)."""
    A0, Bw0, rows = base
    A, Bw = A0.copy(), Bw0.copy()
    for info, (b, g) in zip(rows, digits, strict=True):
        if b:  # backlash engaged: the turbine is driven by the valve position -+ w/2
            expr = info["up"] if b == 1 else info["down"]
            A[info["t"]] = expr.x
            Bw[info["t"]] = expr.w
        if g:  # the limited stage (turbine or governor) moves at the limit rate
            row = info["lim"]
            A[row] = 0.0
            Bw[row] = 0.0
            Bw[row, info["one"]] = grc["rate"] if g in (1, 3) else grc["falling"]
            if g in (3, 4):
                A[info["z"]] = 0.0
                Bw[info["z"]] = 0.0
    return A, Bw


def _close(hand, gen, what):
    hand, gen = np.asarray(hand, float), np.asarray(gen, float)
    assert hand.shape == gen.shape, what
    scale = max(float(np.max(np.abs(hand))), 1e-300) if hand.size else 1.0
    np.testing.assert_allclose(gen, hand, rtol=0.0, atol=GEN_RTOL * scale, err_msg=what)


def _batch(model, cases, pids, grc=None, gdb=None, anti_windup=True, N=None):
    """The structure and per-case PIDs as simulate_lfc prepares them."""
    import dataclasses

    multi = model in ("two_area", "newengland")
    n_areas = len(cases[0].areas) if multi else 1
    reheat = [model == "reheat" or (multi and cases[0].areas[i].reheat) for i in range(n_areas)]
    rows = []
    for p in pids:
        row = list(p) if isinstance(p, tuple) else [p] * n_areas
        rows.append([dataclasses.replace(q, N=N) if q.N is None and N is not None else q
                     for q in row])
    filt = [any(r[i].N is not None and r[i].Kd != 0.0 for r in rows) for i in range(n_areas)]
    grc, gdb = lfc._check_grc(grc), lfc._check_gdb(gdb)
    aw = lfc._check_anti_windup(anti_windup)
    S = lfc._Structure(n_areas, reheat, filt, multi, grc, gdb, aw)
    return S, rows, grc, gdb


def _check_loop(model, cases, pids, **kw):
    S, rows, grc, gdb = _batch(model, cases, pids, **kw)
    (A, Bw, info), Q, Qd, O = lfc._assemble(S, cases, rows, grc, gdb)
    n = S.n
    for b, case in enumerate(cases):
        (hA, hBw, hinfo), (hQx, hQw), (hQdx, hQdw), hO = _hand_assemble(
            S, model, case, rows[b], grc, gdb)
        _close(hA, A[b], "A")
        _close(hBw, Bw[b], "Bw")
        _close(np.concatenate([hQx, hQw], axis=1), Q[b], "Q")
        _close(np.concatenate([hQdx, hQdw], axis=1), Qd[b], "Qd")
        for k, (cx, cw) in hO.items():
            _close(np.concatenate([cx, cw], axis=1), O[k][b], k)
        for i, h in enumerate(hinfo):
            for k in ("t", "z", "one", "lim"):
                assert h[k] == info[i][k], k
            for k in ("up", "down"):
                if k in h:
                    _close(np.concatenate([h[k].x, h[k].w]), info[i][k][b], k)
        # every mode: the batched mode matrices equal the hand ones applied to the hand base
        for mode in range(S.base ** S.n_areas if S.modal else 1):
            digits = S.digits(mode)
            gA, gB = lfc._mode_matrices((A, Bw, info), digits, grc)
            rA, rB = _hand_mode_matrices((hA, hBw, hinfo), digits, grc)
            _close(rA, gA[b], f"A of mode {mode}")
            _close(rB, gB[b], f"Bw of mode {mode}")
    assert A.shape == (len(cases), n, n)
    assert mlfc._AREA == dlfc.AREA_PARAMS


_NL = dict(grc={"rate": 0.1 / 60}, gdb={"model": "backlash", "width": 0.0006})
_LOOP_CASES = [
    ("nonreheat", {}), ("nonreheat", _NL), ("nonreheat", dict(_NL, anti_windup="turbine")),
    ("nonreheat", dict(grc={"rate": 0.1 / 60}, anti_windup="none")),
    ("nonreheat", dict(_NL, anti_windup="none")),
    ("nonreheat", dict(grc={"rate": 0.1 / 60, "where": "governor"}, gdb=_NL["gdb"])),
    ("nonreheat", dict(grc={"rate": 0.1 / 60, "where": "governor"}, gdb=_NL["gdb"],
                       anti_windup="none")),
    ("nonreheat", dict(gdb={"model": "describing"})),
    ("nonreheat", dict(N=20.0)), ("reheat", dict(_NL, N=50.0)), ("reheat", {}),
    ("two_area", dict(_NL, N=20.0)), ("two_area", {}), ("newengland", _NL),
    ("newengland", dict(gdb={"model": "describing"}, N=10.0)),
]


@pytest.mark.parametrize("model,kw", _LOOP_CASES)
def test_generated_loop_matrices_equal_hand_assembly(model, kw):
    """derive.models.lfc.loop_state_space, generated (numeric.models.lfc), equals the former
    hand assembly on the thesis cases (nominal, +-50 %), every structure and every mode, with
    a batch with a PD-less PID that carries a filter (Kd = 0: no filter state)."""
    p = lfc.nominal(model)
    cases = [p, p.scaled(0.5), p.scaled(1.5)]
    pids = [PROPOSED, PID(1.0, 0.5, 0.2), PID(2.0, 1.0, 0.0, N=30.0)]
    if model == "two_area":
        cases[1] = lfc.MultiArea(p.areas, ((0, 1, lfc.TWO_AREA_T12_READ),))
    _check_loop(model, cases, pids, **kw)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.3, 3.0), min_size=9, max_size=9),
       st.tuples(st.floats(0.0, 10.0), st.floats(0.0, 10.0), st.floats(0.0, 5.0)),
       st.sampled_from([None, 5.0, 100.0]), st.sampled_from(range(len(_LOOP_CASES))),
       st.floats(0.01, 2.0))
def test_generated_loop_matrices_equal_hand_assembly_random(f, gains, N, which, tie):
    model, kw = _LOOP_CASES[which]
    kw = {k: v for k, v in kw.items() if k != "N"}
    p = lfc.nominal(model)
    names = ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c", "B")
    if model == "newengland":
        p = lfc.MultiArea(tuple(a.replace(H=a.H * f[0], D=a.D * f[1], T_G=a.T_G * f[2],
                                          T_T=a.T_T * f[3], B=a.B * f[7]) for a in p.areas),
                          tuple((i, j, T * tie) for i, j, T in p.ties))
    elif model == "two_area":
        a = p.areas[0].replace(**{n: getattr(p.areas[0], n) * f[k]
                                  for k, n in enumerate(names) if getattr(p.areas[0], n)})
        p = lfc.MultiArea((a, p.areas[1]), ((0, 1, tie),))
    else:
        p = p.replace(**{n: getattr(p, n) * f[k] for k, n in enumerate(names) if getattr(p, n)})
        if model == "reheat":
            p = p.replace(c=min(p.c, 0.99))
    _check_loop(model, [p], [PID(*gains, N=N)], **kw)


def _systems():
    nr, rh = lfc.nominal("nonreheat"), lfc.nominal("reheat")
    two = lfc.nominal("two_area")
    return [nr, rh, two, lfc.MultiArea(two.areas, ((0, 1, lfc.TWO_AREA_T12_READ),)),
            lfc.nominal("newengland"),
            lfc.MultiArea((rh.replace(B=0.4), nr.replace(B=0.425)), ((0, 1, 0.1),))]


@pytest.mark.parametrize("k", range(6))
def test_generated_plant_state_space_equals_hand_assembly(k):
    """numeric.adaptive.lfc_state_space (generated from derive.models.lfc.plant_state_space)
    equals the former hand assembly bit for bit on the thesis systems (generated without a
    common-subexpression pass, each entry is the hand code's operations: (K_P c)/T_P,
    -1/(R T_G), (2 pi) T_ij, ...; the Case 3 adaptive runs are sensitive to the last bit),
    with the same state/output names."""
    from numeric import adaptive

    p = _systems()[k]
    hand, gen = _hand_plant_state_space(p), adaptive.lfc_state_space(p)
    assert gen["states"] == hand["states"] and gen["outputs"] == hand["outputs"]
    for m in "ABEC":
        assert np.array_equal(hand[m], gen[m]), m


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(0.3, 3.0), min_size=8, max_size=8), st.floats(0.01, 2.0),
       st.booleans(), st.booleans())
def test_generated_plant_state_space_equals_hand_assembly_random(f, tie, rh1, rh2):
    from numeric import adaptive

    base = lfc.nominal("reheat").replace(B=0.425)
    names = ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c", "B")
    a = base.replace(**{n: getattr(base, n) * f[k] for k, n in enumerate(names)})
    a = a.replace(c=min(a.c, 0.99))
    strip = {"T_R": None, "c": None}
    areas = (a if rh1 else a.replace(**strip), base if rh2 else base.replace(**strip))
    for p in (lfc.MultiArea(areas, ((0, 1, tie),)), areas[0]):
        hand, gen = _hand_plant_state_space(p), adaptive.lfc_state_space(p)
        for m in "ABEC":
            _close(hand[m], gen[m], m)


def _tf_sym(A, b, c):
    """``c (sI - A)^-1 b``, exact: solved in the field of rational functions (SymPy's
    DomainMatrix; cancelling the expression of a plain ``LUsolve`` of the two-area loop took
    minutes)."""
    from sympy.polys.matrices import DomainMatrix

    s = S.s
    M = DomainMatrix.from_Matrix(s * sympy.eye(A.shape[0]) - A)
    rhs = DomainMatrix.from_Matrix(sympy.Matrix(b)).convert_to(M.domain)
    K = M.domain.get_field()
    x = M.convert_to(K).lu_solve(rhs.convert_to(K)).to_Matrix()
    return sympy.cancel((c * x)[0, 0])


@pytest.mark.parametrize("model", ["nonreheat", "reheat"])
def test_plant_state_space_transfer_functions_equal_symbolic_plants(model):
    """The state space of derive.models.lfc.plant_state_space has the transfer functions of the
    block-diagram reductions: Δf/U = plant(model) (6.1)-(6.4) and Δf/ΔP_d = load_path(model, 0)
    (exact, symbolic); two areas: Δf_1/ΔP_d1 equals two_area(0) (exact rationals)."""
    r = dlfc.plant_state_space((model == "reheat",))
    sub = {getattr(dlfc._area_symbols(1), n): getattr(S, n)
           for n in ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c")}
    A, B, E, C = (m.xreplace(sub) for m in (r.A, r.B, r.E, r.C))
    row = C[1, :]  # Δf_1
    assert sympy.cancel(_tf_sym(A, B, row) - dlfc.plant(model)) == 0
    assert sympy.cancel(_tf_sym(A, E, row) - dlfc.load_path(model, 0)) == 0
    if model == "nonreheat":
        two = dlfc.plant_state_space((False, False))
        tw = dlfc.two_area(0)
        vals = {}
        for i, Si in enumerate(tw["symbols"]):
            for k, n in enumerate(("K_P", "T_P", "T_G", "T_T", "R", "B")):
                vals[getattr(Si, n)] = sympy.Rational(3 + k + i, 2 + k)
        vals[S.T12] = vals[dlfc._tie_symbol(0, 1)] = sympy.Rational(1, 7)
        A2, E2, C2 = (m.xreplace(vals) for m in (two.A, two.E, two.C))
        for out, name in ((2, "df1/Pd1"), (3, "df2/Pd1"), (4, "ptie1/Pd1"), (0, "ace1/Pd1")):
            got = _tf_sym(A2, E2[:, 0], C2[out, :])
            assert sympy.cancel(got - tw[name].xreplace(vals)) == 0, name


def test_lfc_matrices_are_generated_code_loaded_without_sympy(tmp_path):
    """A second process finds the generated modules by their manifests: no SymPy import."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\n"
            "from numeric import lfc, adaptive\nfrom numeric.simulate import PID\n"
            "lfc.simulate_lfc('nonreheat', lfc.nominal('nonreheat'), PID(1, 1, 1), "
            "np.linspace(0, 1, 11))\nadaptive.lfc_state_space(lfc.nominal('two_area'))\n"
            "print('sympy' in sys.modules)\n")
    env = {**__import__("os").environ, "PIDKIT_GEN_DIR": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, check=True).stdout.strip() for _ in range(2)]
    assert runs == ["True", "False"]


def test_batch_mixing_filtered_and_ideal_derivatives_equals_one_by_one():
    """A batch of a filtered (N) and an ideal-derivative PID (the former hand assembly raised
    TypeError here): each case equals its own run (the ideal one has no filter state)."""
    p = lfc.nominal("nonreheat")
    t = np.linspace(0.0, 10.0, 501)
    pids = [PID(6.5208, 8.7649, 3.1385, N=20.0), PROPOSED]
    both = lfc.simulate_lfc("nonreheat", p, pids, t, **_NL)
    for b, pid in enumerate(pids):
        one = lfc.simulate_lfc("nonreheat", p, pid, t, **_NL)
        np.testing.assert_allclose(both.df[b], one.df[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(both.u[b], one.u[0], rtol=0, atol=1e-10)


@pytest.mark.parametrize("model", ["nonreheat", "reheat"])
def test_loop_state_space_load_path_equals_symbolic(model):
    """derive.models.lfc.loop_state_space without nonlinear blocks: Δf/ΔP_d of its matrices,
    df (sI - A)^-1 Bw[:, load], equals load_path(model) (ideal PID on -Δf), exactly."""
    names = ("g", "t") + (("r",) if model == "reheat" else ()) + ("f", "z")
    r = dlfc.loop_state_space((names,), (), False)
    P = dlfc._area_symbols(1)
    sub = {getattr(P, n): getattr(S, n) for n in ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c",
                                                   "Kp", "Ki", "Kd")}
    A, Bw, df = (r.M[k].xreplace(sub) for k in ("A", "Bw", "df"))
    n = A.shape[0]
    assert Bw.shape == (n, 2) and df[0, n + 1] == 0  # inputs (1, ΔP_d); no feedthrough
    got = _tf_sym(A, Bw[:, 1], df[:, :n])
    assert sympy.cancel(got - dlfc.load_path(model)) == 0
