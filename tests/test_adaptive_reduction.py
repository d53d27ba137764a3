"""The alpha = 0 reduction of numeric.adaptive (issue 10, item 5).

With ``alpha = 0`` the weights never move, so the adaptive loop must *be* the fixed loop:
one candidate that PID's loop, several candidates the loop of their weighted sum.  The
adaptive simulator closes the loop continuously over each sample (weights held) with
numeric.simulate's PID realisation (``pid_realisation``) and an exact discretisation, so:

* against :func:`numeric.simulate.simulate` with the PID of the weighted summed gains (the
  same realisation and the same exact arithmetic up to rounding): ``SIM_TOL = 1e-10``
  relative to max|y| (measured <= 1e-12 over 2e4 steps);
* against python-control (``forced_response`` of the closed-loop transfer function, an
  independent oracle by polynomial algebra, exact for the linearly interpolated inputs):
  ``CONTROL_TOL = 1e-9`` relative (measured <= 5e-13).  An ideal derivative makes the
  controller improper but the closed loop ``r -> y`` proper (the plant is strictly proper),
  so y is compared for every form; u only where it is proper (a filter, or no derivative);
* the two-loop CIPS against :func:`numeric.cips.simulate_two_loop` and the two-area LFC
  against :func:`numeric.lfc.simulate_lfc` (both exact discretisations): ``SIM_TOL``.

Before the fix the mixed output was sampled and held and the reference held, so an ideal
derivative on the error never saw the reference step (no kick: it acted like derivative on
the measurement): on the DC motor position loop below with PID(100, 200, 10) y was 0.43 off
at dt = 1 ms *and* at 0.1 ms (measured with the old code); a filtered derivative was O(dt) off.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from numeric.adaptive import (
    simulate_adaptive,
    simulate_adaptive_cips,
    simulate_adaptive_cips_designs,
    simulate_adaptive_lfc,
    simulate_adaptive_mimo,
)
from numeric.simulate import PID, closed_loop_tf, plant_realisation, simulate

SIM_TOL = 1e-10  # same realisation and exact discretisation: rounding only
CONTROL_TOL = 1e-9  # python-control's closed-loop transfer function: rounding only

# DC motor position (J s + b)(L s + R) + K^2 with J = 0.01, b = 0.1, K = 0.01, L = 0.5, R = 1
J, B_, K, L, R = 0.01, 0.1, 0.01, 0.5, 1.0
MOTOR = ([K], np.polymul([1.0, 0.0], np.polyadd(np.polymul([J, B_], [L, R]), [K * K])).tolist())
INTEGRATING = ([1.0], [1.0, 1.0, 0.0])  # 1/(s (s + 1))
FIRST_ORDER = ([1.0], [1.0, 1.0])  # relative degree 1: an ideal derivative is an algebraic loop

FORMS = {
    "ideal-error": dict(),
    "ideal-measurement": dict(derivative="measurement"),
    "filtered-error": dict(N=50.0),
    "filtered-measurement": dict(N=50.0, derivative="measurement"),
}


def grid(T, dt):
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def rel(a, b):
    """max |a - b| relative to max |b| (0 when both are 0)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))
                 / max(float(np.max(np.abs(b))), 1e-300))


def control_y_u(plant, cands, w, t, r):
    """y and the mixed controller output of ``u = C_r[r] - C_y[y]``, ``C_r = sum w_n C_n^r``
    (the derivative drops out of ``C_n^r`` on the measurement) by python-control's algebra;
    ``u`` is None when ``C_r/(1 + G C_y)`` is improper (an ideal derivative on the error)."""
    s = control.tf("s")
    G = control.tf(*plant)
    Cr = Cy = 0 * s
    for c, wn in zip(cands, w, strict=True):
        if isinstance(c, PID):
            pi = c.Kp + c.Ki / s
            dd = c.Kd * s if c.N is None else c.Kd * c.N * s / (s + c.N)
            Cy = Cy + wn * (pi + dd)
            Cr = Cr + wn * (pi + (dd if c.derivative == "error" else 0 * s))
        else:
            Cn = control.tf(*c)
            Cy, Cr = Cy + wn * Cn, Cr + wn * Cn
    T_y = control.minreal(G * Cr / (1 + G * Cy), verbose=False)
    T_u = control.minreal(Cr / (1 + G * Cy), verbose=False)
    y = control.forced_response(T_y, t, r).outputs
    proper = np.size(T_u.num[0][0]) <= np.size(T_u.den[0][0])
    u = control.forced_response(T_u, t, r).outputs if proper else None
    return y, u


# ----------------------------------------------------------------- one candidate: that PID
@pytest.mark.parametrize("plant", [MOTOR, INTEGRATING, FIRST_ORDER],
                         ids=["dc-motor", "integrating", "relative-degree-1"])
@pytest.mark.parametrize("form", list(FORMS))
@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_one_candidate_is_that_pid_loop(plant, form, dt):
    pid = PID(100.0, 200.0, 10.0, **FORMS[form]) if plant is MOTOR else \
        PID(2.0, 1.0, 0.5, **FORMS[form])
    t = grid(3.0, dt)
    a = simulate_adaptive(plant, [pid], t, alpha=0.0)
    s = simulate(plant, pid, t)
    assert np.all(a.w == 1.0)
    assert rel(a.y, s.y) < SIM_TOL
    assert rel(a.u[:, 0], s.u) < SIM_TOL
    assert rel(a.i, s.u) < SIM_TOL


def test_dc_motor_derivative_kick_gap_is_gone():
    """The issue's case: an ideal derivative on the error on the DC motor (the old sampled
    model was 0.43 off in y at every dt).  Now equal to numeric.simulate at 10, 1 and 0.1 ms,
    and the kick is there: the error form differs from the measurement form by O(1) (a test
    that could not tell them apart would pass with the bug)."""
    pid = PID(100.0, 200.0, 10.0)
    for dt in (1e-2, 1e-3, 1e-4):
        t = grid(2.0, dt)
        a = simulate_adaptive(MOTOR, [pid], t, alpha=0.0)
        s = simulate(MOTOR, pid, t)
        assert rel(a.y, s.y) < SIM_TOL, dt
    meas = simulate_adaptive(MOTOR, [PID(100.0, 200.0, 10.0, derivative="measurement")], t,
                             alpha=0.0)
    assert np.max(np.abs(a.y - meas.y)) > 0.3
    # the kick: the impulse Kd r(0) delta at t = 0 makes the current jump, so after one step
    # y ~ dt^2 (with the measurement form ~ dt^3: Kp steps the voltage)
    assert a.y[0, 1] > 100.0 * meas.y[0, 1] > 0.0


# ----------------------------------------------------- several candidates: the weighted sum
@pytest.mark.parametrize("form", list(FORMS))
def test_several_candidates_are_the_weighted_sum(form):
    gains = np.array([[60.0, 100.0, 4.0], [30.0, 150.0, 8.0], [20.0, 40.0, 2.0]])
    w0 = np.array([0.5, 2.0, 1.0])
    cands = [PID(*g, **FORMS[form]) for g in gains]
    summed = PID(*(w0 @ gains), **FORMS[form])
    t = grid(3.0, 1e-3)
    a = simulate_adaptive(MOTOR, cands, t, alpha=0.0, w0=w0)
    s = simulate(MOTOR, summed, t)
    assert np.all(a.w == w0[None, :, None])
    assert rel(a.y, s.y) < SIM_TOL
    assert rel(a.i, s.u) < SIM_TOL
    np.testing.assert_allclose(a.i, np.einsum("bk,bkn->bn", a.w[:, :, 0], a.u), rtol=1e-13,
                               atol=1e-13 * np.max(np.abs(a.i)))


@pytest.mark.parametrize("form", list(FORMS))
def test_one_candidate_against_python_control(form):
    pid = PID(100.0, 200.0, 10.0, **FORMS[form])
    t = grid(3.0, 1e-3)
    r = 1.0 + 0.5 * np.sin(2.0 * t)  # linear between samples in both simulators
    a = simulate_adaptive(MOTOR, [pid], t, alpha=0.0, reference=r)
    y, u = control_y_u(MOTOR, [pid], [1.0], t, r)
    assert rel(a.y[0], y) < CONTROL_TOL
    if form == "ideal-error":
        assert u is None  # improper: the kick is an impulse in u
    else:
        assert rel(a.i[0], u) < CONTROL_TOL
    # the oracle of numeric.simulate's own tests agrees (closed_loop_tf)
    T_r = closed_loop_tf(*MOTOR, pid)[0]
    assert rel(a.y[0], control.forced_response(T_r, t, r).outputs) < CONTROL_TOL


def test_mixed_forms_against_python_control():
    """Candidates of different forms (no single PID is their sum): filtered on the error,
    filtered on the measurement with another N, an ideal derivative on the measurement and a
    general LTI candidate; weighted, against the closed loop of their weighted sum."""
    cands = [PID(60.0, 100.0, 4.0, N=80.0), PID(30.0, 150.0, 8.0, N=30.0,
                                                 derivative="measurement"),
             PID(10.0, 20.0, 1.0, derivative="measurement"), ([5.0, 10.0], [1.0, 2.0])]
    w0 = [0.7, 1.3, 0.5, 2.0]
    t = grid(3.0, 1e-3)
    a = simulate_adaptive(MOTOR, cands, t, alpha=0.0, w0=w0)
    y, u = control_y_u(MOTOR, cands, w0, t, np.ones_like(t))
    assert rel(a.y[0], y) < CONTROL_TOL
    assert rel(a.i[0], u) < CONTROL_TOL


@settings(max_examples=40)
@given(poles=st.lists(st.floats(0.2, 20.0), min_size=2, max_size=3),
       gain=st.floats(0.5, 20.0), zero=st.one_of(st.none(), st.floats(0.5, 10.0)),
       gains=st.lists(st.tuples(st.floats(0.1, 5.0), st.floats(0.0, 5.0),
                                st.floats(0.0, 1.0)), min_size=1, max_size=3),
       weights=st.lists(st.floats(0.1, 2.0), min_size=3, max_size=3),
       form=st.sampled_from(list(FORMS)), ramp=st.booleans())
def test_alpha_zero_reduction_property(poles, gain, zero, gains, weights, form, ramp):
    """Random stable plants (real poles, optional zero, strictly proper) and k = 1..3 random
    PIDs of one form with random weights: y, u = numeric.simulate's with the weighted summed
    gains (SIM_TOL), for a step or a ramp + sine reference (the ideal derivative on the error
    also sees dr/dt between samples)."""
    den = np.poly(-np.asarray(poles)).tolist()
    num = [gain] if zero is None else (gain * np.array([1.0, zero])).tolist()
    if len(num) >= len(den):
        num = [gain]
    kw = FORMS[form]
    cands = [PID(*g, **kw) for g in gains]
    w0 = np.asarray(weights[:len(gains)])
    summed = PID(*(w0 @ np.asarray(gains)), **kw)
    t = grid(2.0, 2e-3)
    r = (lambda t: 1.0 + 0.3 * t + 0.2 * np.sin(5.0 * t)) if ramp else 1.0
    a = simulate_adaptive((num, den), cands, t, alpha=0.0, w0=w0, reference=r)
    s = simulate((num, den), summed, t, reference=r)
    assert np.all(np.isfinite(a.y))
    assert rel(a.y, s.y) < SIM_TOL
    assert rel(a.i, s.u) < SIM_TOL


def test_input_disturbance_and_gain():
    """A constant input disturbance (held = linear between samples) and an input gain g: the
    loop of the plant g G with the disturbance d/g at its input."""
    pid = PID(100.0, 200.0, 10.0, N=100.0)
    t = grid(3.0, 1e-3)
    a = simulate_adaptive(MOTOR, [pid], t, alpha=0.0, input_disturbance=0.3, input_gain=0.7)
    s = simulate(([0.7 * K], MOTOR[1]), pid, t, input_disturbance=0.3 / 0.7)
    assert rel(a.y, s.y) < SIM_TOL
    np.testing.assert_allclose(a.p, 0.7 * a.i + 0.3, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("pid", [PID(2.0, 1.0, 0.5), PID(2.0, 1.0, 0.5, derivative="measurement"),
                                 PID(2.0, 1.0)], ids=["ideal-error", "ideal-measurement", "PI"])
def test_delayed_kick_reaches_the_plant_after_the_delay(pid):
    """Input delay of d samples: nothing reaches the plant before t = d dt (y = 0), and until
    2 d dt the plant sees the open-loop controller output delayed (y has not yet fed back): y =
    g (step response of G C)(t - d dt), with the derivative kick of the error form delivered
    at t = d dt (python-control's ``forced_response`` of G C, proper as G is strictly
    proper).  The delayed signal is linear between samples, exact here (a PID's open-loop step
    response is linear in t)."""
    dt, d, g = 1e-3, 200, 0.8
    t = grid(1.0, dt)
    a = simulate_adaptive(INTEGRATING, [pid], t, alpha=0.0, input_delay=d, input_gain=g)
    s = control.tf("s")
    C = pid.Kp + pid.Ki / s + (pid.Kd * s if pid.derivative == "error" else 0 * s)
    ref = g * control.forced_response(control.tf(*INTEGRATING) * C, t[:d + 1] - t[0],
                                      np.ones(d + 1)).outputs
    assert np.all(a.y[0, :d + 1] == 0.0)
    assert rel(a.y[0, d:2 * d + 1], ref) < CONTROL_TOL


# ------------------------------------------------------------------------- the other loops
CIPS_FORMS = {"ideal": dict(), "filtered-measurement": dict(N=100.0, derivative="measurement"),
              "filtered-error": dict(N=100.0)}


@pytest.mark.parametrize("form", list(CIPS_FORMS))
@pytest.mark.parametrize("kick", [False, True])
@pytest.mark.parametrize("delay", [0, 20])
def test_cips_loops_and_designs_are_the_two_loop_pid(form, kick, delay):
    """Both CIPS readings at alpha = 0 against numeric.cips.simulate_two_loop (thesis model,
    the same filter start and, with a delay, the same buffer convention: u(t - tau) linear
    between samples): the loops reading with w = 1 is the two-loop PID (5.17); the designs
    reading with weights w is the two-loop PID of the weighted summed gains."""
    from numeric.cips import simulate_two_loop

    kw = CIPS_FORMS[form]
    C1, C2 = PID(43.3, 33.796, 2.254, **kw), PID(120.9, 247.43, 10.0, **kw)
    D1, D2 = PID(6.9964, 0.2, 5.0, **kw), PID(50.3294, 5.0, 10.0, **kw)
    t = grid(3.0, 1e-3)
    opts = dict(kick=kick, input_gain=0.8)
    a = simulate_adaptive_cips(C1, C2, t, alpha=0.0, input_delay=delay, **opts)
    s = simulate_two_loop(C1, C2, t, model="thesis", input_delay=delay * 1e-3, **opts)
    assert rel(a.y[0, 0], s.x[0]) < SIM_TOL and rel(a.y[0, 1], s.theta[0]) < SIM_TOL
    assert rel(a.i[0], s.u[0]) < SIM_TOL
    w0 = np.array([0.6, 1.5])
    b = simulate_adaptive_cips_designs([(C1, C2), (D1, D2)], t, alpha=0.0, w0=w0,
                                       input_delay=delay, **opts)
    S1, S2 = (PID(w0[0] * p.Kp + w0[1] * q.Kp, w0[0] * p.Ki + w0[1] * q.Ki,
                  w0[0] * p.Kd + w0[1] * q.Kd, **kw) for p, q in ((C1, D1), (C2, D2)))
    s2 = simulate_two_loop(S1, S2, t, model="thesis", input_delay=delay * 1e-3, **opts)
    assert rel(b.y[0, 0], s2.x[0]) < SIM_TOL and rel(b.y[0, 1], s2.theta[0]) < SIM_TOL


@pytest.mark.parametrize("N", [None, 100.0], ids=["ideal", "filtered"])
def test_two_area_lfc_is_the_fixed_sum_loop(N):
    """The two-area LFC (Case 3) at alpha = 0, loads in both areas at different grid times:
    numeric.lfc.simulate_lfc with each area's PID = C1 + C2 (held loads, exact)."""
    from numeric import lfc

    base = lfc.nominal("two_area")
    p0 = lfc.MultiArea(base.areas, ((0, 1, 0.545 / (2.0 * np.pi)),))
    c1, c2 = PID(1.35, 2.43, 0.27, N=N), PID(1.33, 1.31, 0.23, N=N)
    both = PID(c1.Kp + c2.Kp, c1.Ki + c2.Ki, c1.Kd + c2.Kd, N=N)
    t = grid(10.0, 1e-3)
    a = simulate_adaptive_lfc(p0, [c1, c2], t, alpha=0.0, load=(0.01, 0.005), t_load=(1.0, 3.0))
    r = lfc.simulate_lfc("two_area", p0, (both, both), t, load=(0.01, 0.005),
                         t_load=(1.0, 3.0))
    assert rel(a.y[0, 2:4], r.df[0]) < SIM_TOL
    assert rel(a.y[0, 4:6], r.ptie[0]) < SIM_TOL
    assert rel(a.y[0, 0:2], r.ace[0]) < SIM_TOL


def test_mimo_reference_kick_is_the_siso_kick():
    """simulate_adaptive_mimo with one input and an ideal derivative on the error: the same
    reference kick as the SISO entry point (and hence numeric.simulate)."""
    pid = PID(100.0, 200.0, 10.0)
    t = grid(2.0, 1e-3)
    A, Bm, C, _ = plant_realisation(*MOTOR)
    m = simulate_adaptive_mimo(A, Bm, C, [pid], t, measure=[0], reference=1.0, alpha=0.0)
    s = simulate(MOTOR, pid, t)
    assert rel(m.y[0, 0], s.y[0]) < SIM_TOL


def test_saturated_candidates_are_refused():
    with pytest.raises(InputError):
        simulate_adaptive(MOTOR, [PID(1.0, 1.0, u_min=-1.0, u_max=1.0)], grid(0.1, 1e-3))


# --------------------------------------------------- the per-sample step with moving weights
def test_adaptive_run_is_the_loop_with_its_recorded_weights():
    """alpha > 0: over each sample the loop is the fixed loop of the weights w_n recorded for
    that sample.  Oracle: the closed loop written here directly as an ODE (plant in
    controllable canonical form, per candidate an integrator and a derivative filter, the
    weights piecewise constant from the recorded ``w``) integrated by DOP853 (rtol 1e-12)
    sample by sample; y on the grid agrees to 1e-9 relative (measured 2e-15).  This checks
    the per-sample exponential (numeric.simulate.expm_taylor after the balancing) and the
    reference kick into a filter."""
    from scipy.integrate import solve_ivp

    cands = [PID(1.0, 0.5, 0.1, N=100.0), PID(2.0, 1.0, 0.2, N=50.0, derivative="measurement")]
    t = grid(0.5, 1e-3)
    res = simulate_adaptive(([1.0], [1.0, 3.0, 2.0]), cands, t, alpha=0.2, eps=1e-12)
    w = res.w[0]
    assert np.ptp(w) > 1e-3  # the weights do move
    A = np.array([[-3.0, -2.0], [1.0, 0.0]])
    Bv, Cv = np.array([1.0, 0.0]), np.array([0.0, 1.0])

    def rhs(_t, X, wn):
        x, z, f = X[:2], X[2:4], X[4:6]
        y = Cv @ x
        e = 1.0 - y
        q = np.array([e, -y])
        u = [c.Kp * e + c.Ki * z[n] + c.Kd * c.N * (q[n] - c.N * f[n])
             for n, c in enumerate(cands)]
        p = wn @ u
        return np.concatenate([A @ x + Bv * p, [e, e], q - np.array([c.N for c in cands]) * f])

    X = np.zeros(6)
    y = [0.0]
    for n in range(t.size - 1):
        X = solve_ivp(rhs, (t[n], t[n + 1]), X, args=(w[:, n],), method="DOP853", rtol=1e-12,
                      atol=1e-14).y[:, -1]
        y.append(Cv @ X[:2])
    assert rel(res.y[0], np.array(y)) < 1e-9


def test_expm_taylor_matches_scipy():
    """numeric.simulate.expm_taylor (the per-sample exponential; no balancing of its own) on
    random matrices over norms 1e-3..30 (no scaling and scaling-and-squaring), in one mixed
    batch (grouped by scaling power), in a batch of nearby norms (one power for all) and with
    a non-finite member (which must not spoil the others): scipy's expm to 1e-11 relative
    (measured <= 4e-13)."""
    import scipy.linalg

    from numeric.simulate import expm_taylor

    rng = np.random.default_rng(7)
    A = np.concatenate([rng.standard_normal((4, 7, 7)) * s / 3
                        for s in (1e-3, 0.1, 0.7, 2.0, 30.0)])
    A[3, 2, 2] = np.nan
    got = expm_taylor(A)
    assert np.all(np.isnan(got[3]))
    for i in range(A.shape[0]):
        if i != 3:
            ref = scipy.linalg.expm(A[i])
            assert np.max(np.abs(got[i] - ref)) < 1e-11 * np.max(np.abs(ref)), i
    np.testing.assert_allclose(expm_taylor(A[0]), scipy.linalg.expm(A[0]), rtol=1e-13)
    # one scaling power for a batch of nearby norms (scaling powers 0..3: 3 for all)
    near = A[4:12]
    got = expm_taylor(near)
    for i in range(near.shape[0]):
        ref = scipy.linalg.expm(near[i])
        assert np.max(np.abs(got[i] - ref)) < 1e-11 * np.max(np.abs(ref)), i


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 24))
def test_expm_taylor_sub_batch_with_the_batch_plan_is_bitwise_the_batch(seed, b):
    """numeric.adaptive recomputes the per-sample exponentials only for the cases whose weights
    (or expm_taylor's degree / scaling power) changed, as a sub-batch with the plan of the
    whole batch (numeric.simulate.expm_taylor_plan): each member then equals its exponential
    in the whole batch bit for bit, in every regime (norms 1e-3 to 1e12, NaN members: degree
    12, 16, one power for all, each its own power).  Without the plan a sub-batch can differ
    (its own degree or powers), which is why the plan is passed."""
    from numeric.simulate import expm_taylor, expm_taylor_plan

    rng = np.random.default_rng(seed)
    A = rng.standard_normal((b, 6, 6)) * 10.0 ** rng.uniform(-3, rng.choice([0, 1, 12]),
                                                            (b, 1, 1))
    if rng.random() < 0.2:
        A[rng.integers(b), 1, 2] = np.nan
    with np.errstate(all="ignore"):  # exp of a norm-1e12 matrix overflows (both ways alike)
        full = expm_taylor(A)
        deg, pw = expm_taylor_plan(A)
        ix = np.flatnonzero(rng.random(b) < 0.5)
        ix = ix if ix.size else np.array([b - 1])
        sub = expm_taylor(A[ix], (deg, None if pw is None else pw[ix]))
    np.testing.assert_array_equal(sub, full[ix])
    if pw is not None:
        assert pw.max() - pw.min() > 4 or np.all(pw == pw.max())


def test_delay_line_with_moving_weights():
    """alpha > 0 with an input delay of d samples, an input gain and a held noise input: the
    plant input is ``p = g i(t - d dt) + d_i`` with i linear over each step between the right
    limit ``w_j u_j`` and the left limit ``w_j u_{j+1}`` (the weights jump at the samples; u is
    continuous with filtered derivatives).  Oracle: that p rebuilt from the recorded w and u,
    the plant alone integrated by DOP853 (rtol 1e-12): p at the samples to rounding, y to
    1e-9 relative (measured 1e-14)."""
    from scipy.integrate import solve_ivp

    from numeric.adaptive import band_limited_white_noise

    t = grid(1.0, 1e-3)
    dt, d, g = 1e-3, 25, 0.8
    cands = [PID(1.0, 0.5, 0.1, N=100.0), PID(2.0, 1.0, 0.2, N=50.0, derivative="measurement")]
    dist = band_limited_white_noise(t, 0.01, 1e-3, 4)
    res = simulate_adaptive(([1.0], [1.0, 3.0, 2.0]), cands, t, alpha=0.02, input_delay=d,
                            input_gain=g, input_disturbance=dist)
    w, u, p = res.w[0], res.u[0], res.p[0]
    assert np.ptp(w) > 1.0  # the weights do move
    A = np.array([[-3.0, -2.0], [1.0, 0.0]])
    Bv, Cv = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    X, y = np.zeros(2), [0.0]
    for n in range(t.size - 1):
        j = n - d
        v0, v1 = (w[:, j] @ u[:, j], w[:, j] @ u[:, j + 1]) if j >= 0 else (0.0, 0.0)
        assert abs(p[n] - (g * v0 + dist[n])) <= 1e-14 * (1.0 + abs(p[n]))

        def f(tt, x, n=n, v0=v0, v1=v1):
            return A @ x + Bv * (g * (v0 + (v1 - v0) * (tt - t[n]) / dt) + dist[n])

        X = solve_ivp(f, (t[n], t[n + 1]), X, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        y.append(Cv @ X)
    assert rel(res.y[0], np.array(y)) < 1e-9
