"""Tests of numeric.adaptive: the adaptive mixing of candidate controllers (Chapter 4, 5.5.3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from numeric.adaptive import (
    band_limited_white_noise,
    flat_spot_increments,
    simulate_adaptive,
    simulate_adaptive_cips,
    simulate_adaptive_cips_designs,
)
from numeric.simulate import PID, simulate

P2 = ([1.0], [1.0, 3.0, 2.0])
P1 = ([1.0], [1.0, 1.0])
CANDS = [PID(1.0, 0.5, 0.1, N=100, derivative="measurement"),
         PID(2.0, 1.0, 0.2, N=100, derivative="measurement")]
SUM = PID(3.0, 1.5, 0.3, N=100, derivative="measurement")


def grid(T, dt=1e-3):
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


# ------------------------------------------------------------------------ fixed-sum baseline
def test_alpha_zero_is_the_fixed_sum_baseline_bitwise():
    t = grid(3.0)
    noise = band_limited_white_noise(t, 0.01, 1e-3, 5)
    base = simulate_adaptive(P2, CANDS, t, alpha=0.0, input_disturbance=noise)
    assert np.all(base.w == 1.0)  # all weights held at their initial value 1, bitwise
    # the modified policy and the guard change nothing when alpha = 0 (bitwise)
    mod = simulate_adaptive(P2, CANDS, t, alpha=0.0, policy="modified", clip=(-5, 5),
                            input_disturbance=noise)
    np.testing.assert_array_equal(mod.y, base.y)
    np.testing.assert_array_equal(mod.w, base.w)
    # i is the plain sum of the candidates' outputs, bitwise
    np.testing.assert_array_equal(base.i, base.u[:, 0] + base.u[:, 1])


def test_alpha_zero_equals_single_summed_controller():
    """Same simulator, one summed PID instead of two candidates: different state ordering, so
    equal to rounding (tolerance 1e-12 absolute on y of size ~1)."""
    t = grid(5.0)
    a = simulate_adaptive(P2, CANDS, t, alpha=0.0)
    b = simulate_adaptive(P2, [SUM], t, alpha=0.0)
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.i, b.i, rtol=0, atol=1e-11)


@pytest.mark.parametrize("cands,ref", [(CANDS, SUM),
                                       ([PID(1.0, 0.5, 0.1, derivative="measurement"),
                                         PID(2.0, 1.0, 0.2, derivative="measurement")],
                                        PID(3.0, 1.5, 0.3, derivative="measurement"))])
def test_alpha_zero_equals_numeric_simulate(cands, ref):
    """numeric.simulate is the continuous loop, and so is the adaptive loop with its weights
    held over a sample (numeric.simulate's realisation, exact discretisation): equal to
    rounding at every dt (1e-10 relative; measured ~1e-14).  Until issue 10 item 5 the mixed
    output was sampled and held here, O(dt) off (this test then asserted that O(dt)); the
    reduction for every form is tests/test_adaptive_reduction.py."""
    for dt in (2e-3, 1e-3):
        t = grid(5.0, dt)
        a = simulate_adaptive(P2, cands, t, alpha=0.0)
        s = simulate(P2, ref, t)
        assert np.abs(a.y - s.y).max() < 1e-10 * np.abs(s.y).max()


# ------------------------------------------------------------------------------- the update
def test_update_is_the_ratio_of_rates_rule():
    """Recompute g_n = u_n (y - r) dy/dt / (di/dt) from the recorded signals of a first-order
    plant y' = -y + p (dy/dt = -y + p exact, di/dt = sum w_n (Kp_n de/dt + Ki_n e))."""
    t = grid(1.0)
    c = [PID(1.0, 2.0), PID(0.5, 1.0)]
    res = simulate_adaptive(P1, c, t, alpha=0.01, eps=1e-12)
    y, p, e, u, w = res.y[0], res.p[0], res.e[0], res.u[0], res.w[0]
    yd = -y + p
    didt = sum(w[n] * (c[n].Kp * (-yd) + c[n].Ki * e) for n in range(2))
    g = u * ((y - 1.0) * yd / didt)
    np.testing.assert_allclose(w[:, 1:], w[:, :-1] - 0.01 * g[:, :-1], rtol=1e-9, atol=1e-13)


def test_weights_move_to_reduce_e_inst_when_the_rate_ratio_has_the_plant_sign():
    """Integral candidates on 1/(s+1): while y < r, dy/dt > 0 and di/dt = sum w Ki e > 0, so
    dy/dt / (di/dt) > 0 (the plant's sign); the weights must grow (more control) and the
    error at t = 0.5 s must be smaller than the baseline's."""
    t = grid(0.5)
    c = [PID(0.0, 1.0), PID(0.0, 0.5)]
    ad = simulate_adaptive(P1, c, t, alpha=0.01)
    base = simulate_adaptive(P1, c, t, alpha=0.0)
    dw = np.diff(ad.w[0], axis=1)
    assert np.all(ad.y[0] < 1.0)
    assert np.all(dw[:, 1:] > 0)  # first step: y = 0, dy/dt = 0 so g = 0
    assert ad.e[0, -1] < base.e[0, -1]
    # and alpha < 0 (gradient ascent) does the opposite
    asc = simulate_adaptive(P1, c, t, alpha=-0.01)
    assert asc.e[0, -1] > base.e[0, -1]


def test_proportional_candidates_rate_ratio_is_minus_one_over_gain():
    """Finding (reported): under pure proportional feedback i = K (r - y), so di/dt = -K dy/dt
    and the law's sensitivity estimate dy/dt / (di/dt) = -1/K has the wrong sign; the weights
    then shrink while y < r (less control) - even at alpha = 0.01.  Checked through the
    recorded update."""
    t = grid(0.5)
    c = [PID(1.0), PID(0.5)]
    res = simulate_adaptive(P1, c, t, alpha=0.01, eps=1e-12)
    w, u, e = res.w[0], res.u[0], res.e[0]
    K = w[0] * 1.0 + w[1] * 0.5
    # g_n = u_n (y - r) (-1/K) = u_n e / K
    g = u * e / K
    np.testing.assert_allclose(np.diff(w, axis=1), -0.01 * g[:, :-1], rtol=1e-9, atol=1e-15)
    # while the loop gain K = sum w_n Kp_n is not small the weights shrink monotonically
    # (the 1/K makes them accelerate: K reaches 0 after ~100 samples, then the signs flip)
    mask = K[:-1] > 0.5
    assert mask.sum() > 50
    assert np.all(np.diff(w, axis=1)[:, mask] < 0)


# ------------------------------------------------------------------------- modified policy
def test_flat_spot_recursion_needs_damping():
    """(4.60) in increments: roots 1 and -eps, increments tend to (d0 + eps d-1)/(1 + eps) != 0
    (never decay); damped by rho = 0.9 they decay like lambda^n, lambda the dominant root of
    lambda^2 - rho (1 - eps) lambda - rho eps (0.9326 here)."""
    eps = 0.5
    und = flat_spot_increments(1.0, 0.0, 2000, flat_eps=eps, damping=1.0)
    np.testing.assert_allclose(und[-1], 1.0 / (1.0 + eps), rtol=1e-12)
    assert np.min(np.abs(und[-100:])) > 0.6
    dam = flat_spot_increments(1.0, 0.0, 2000, flat_eps=eps, damping=0.9)
    lam = np.max(np.abs(np.roots([1.0, -0.9 * (1 - eps), -0.9 * eps])))
    assert lam < 1.0
    np.testing.assert_allclose(dam[-1] / dam[-2], lam, rtol=1e-9)
    assert np.abs(dam[-1]) < 1e-50


def test_modified_policy_bounded_on_noise_seeds():
    """Second-order plant, three candidates, noise seeds 0-7, alpha = 1 (the implied default):
    the modified policy (median window 5, eps 0.5, damping 0.9) stays bounded on every seed
    (measured max |y| 8.2, max |w| 267).  The raw law is ill-conditioned where di/dt passes
    near 0 (a gradient up to |d e_inst/dt| / (2 eps)): its weights reach |w| ~ 10^2-10^4 and
    it diverges on rare seeds (measured: 1 of 48, seed 8, and not robust -- a 1e-13 relative
    change of that input removes it), so no raw divergence is pinned here."""
    t = grid(10.0)
    c = [PID(1.0, 0.5, 0.1, N=100), PID(2.0, 1.0, 0.0), PID(0.5, 0.2, 0.05, N=100)]
    d = np.stack([band_limited_white_noise(t, 0.01, 1e-3, s) for s in range(8)])
    mod = simulate_adaptive(P2, c, t, alpha=1.0, policy="modified", input_disturbance=d)
    assert np.all(mod.diverged_at == -1) and np.all(mod.discarded == 0)
    assert np.all(np.isfinite(mod.y)) and np.abs(mod.w).max() < 1e3
    assert np.abs(mod.y).max() < 20.0
    assert np.abs(mod.w - 1.0).max() > 10.0  # the weights do move


def test_non_finite_updates_are_discarded_and_counted():
    """An unstable plant 1/(s - 100) with weak candidates and a weight guard that keeps them
    weak (w <= 1.5, loop gain <= 4.5 < 100): the loop diverges deterministically and overflows
    (measured at t = 7.25 s); every update from there on is non-finite, discarded and
    counted, and the weights stay finite (frozen)."""
    t = grid(10.0)
    raw = simulate_adaptive(([1.0], [1.0, -100.0]), [PID(1.0, 0.5), PID(2.0, 0.5)], t,
                            alpha=1.0, clip=(0.5, 1.5))
    assert np.all(np.isfinite(raw.w))  # non-finite increments never reach the weights
    k0 = raw.diverged_at[0]
    nt = t.size
    assert k0 > 0 and raw.discarded[0] >= nt - k0  # every update from k0 on is non-finite
    # after divergence every update is discarded: the weights freeze
    assert np.all(raw.w[0, :, -1] == raw.w[0, :, k0 + 1])


def test_guard_clips_weights():
    t = grid(10.0)
    c = [PID(1.0, 0.5, 0.1, N=100), PID(2.0, 1.0, 0.0), PID(0.5, 0.2, 0.05, N=100)]
    d = band_limited_white_noise(t, 0.01, 1e-3, 3)
    res = simulate_adaptive(P2, c, t, alpha=1.0, clip=(0.0, 3.0), input_disturbance=d)
    assert res.w.min() >= 0.0 and res.w.max() <= 3.0


# ------------------------------------------------------------------------------ noise, cases
def test_noise_seeded_and_statistics():
    t = grid(20.0)
    a = band_limited_white_noise(t, 0.01, 1e-3, 23341)
    b = band_limited_white_noise(t, 0.01, 1e-3, 23341)
    c = band_limited_white_noise(t, 0.01, 1e-3, 1)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # variance power / sample_time = 10; n = 20001 samples: 5 sigma of the sample variance
    n = a.size
    assert abs(a.var() - 10.0) < 5 * 10.0 * np.sqrt(2.0 / n)
    assert abs(a.mean()) < 5 * np.sqrt(10.0 / n)
    # held over the sample time on a finer grid
    tf = grid(0.01, 1e-4)
    h = band_limited_white_noise(tf, 0.01, 1e-3, 7)
    assert np.all(h[:10] == h[0]) and h[10] != h[9]


def test_seeded_runs_reproducible_and_batched_equals_single():
    """Repeated runs are bitwise equal; a batch member equals its single run bitwise when the
    batch has the same layout (here: delays in both, so the delay columns), to rounding
    otherwise (alpha = 0: 1e-13; with alpha > 0 the law amplifies rounding where di/dt
    passes near 0, so runs of different layouts may separate)."""
    t = grid(2.0)
    seeds = [1, 2, 3]
    d = np.stack([band_limited_white_noise(t, 0.01, 1e-3, s) for s in seeds])
    kw = dict(input_disturbance=d, input_gain=[1.0, 1.5, 0.8], input_delay=[0, 3, 10])
    batch = simulate_adaptive(P2, CANDS, t, alpha=0.5, **kw)
    again = simulate_adaptive(P2, CANDS, t, alpha=0.5, **kw)
    np.testing.assert_array_equal(batch.y, again.y)
    for b, (g, dl) in enumerate(zip([1.0, 1.5, 0.8], [0, 3, 10], strict=True)):
        if dl:
            one = simulate_adaptive(P2, CANDS, t, alpha=0.5, input_disturbance=d[b],
                                    input_gain=g, input_delay=dl)
            np.testing.assert_array_equal(one.y[0], batch.y[b])
            np.testing.assert_array_equal(one.w[0], batch.w[b])
    nodelay = simulate_adaptive(P2, CANDS, t, alpha=0.5, input_disturbance=d[:1])
    pair = simulate_adaptive(P2, CANDS, t, alpha=0.5, input_disturbance=d[[0, 0]])
    np.testing.assert_array_equal(nodelay.y[0], pair.y[1])
    frozen = simulate_adaptive(P2, CANDS, t, alpha=0.0, **kw)
    one = simulate_adaptive(P2, CANDS, t, alpha=0.0, input_disturbance=d[0])
    np.testing.assert_allclose(one.y[0], frozen.y[0], rtol=0, atol=1e-13)


def test_gain_and_delay_buffer():
    """p_k = g i_{k-d} + d_k exactly (whole-sample buffer, zeros before t = d dt)."""
    t = grid(1.0)
    d = band_limited_white_noise(t, 0.01, 1e-3, 9)
    res = simulate_adaptive(P2, CANDS, t, alpha=0.3, input_disturbance=d, input_gain=1.7,
                            input_delay=25)
    i, p = res.i[0], res.p[0]
    np.testing.assert_array_equal(p[25:], 1.7 * i[:-25] + d[25:])
    np.testing.assert_array_equal(p[:25], d[:25])


def test_general_lti_candidates():
    """A PI as (num, den) = ((Kp s + Ki), s) equals the PID(Kp, Ki) candidate (1e-12)."""
    t = grid(3.0)
    a = simulate_adaptive(P2, [([2.0, 1.0], [1.0, 0.0]), PID(1.0, 0.5)], t, alpha=0.2)
    b = simulate_adaptive(P2, [PID(2.0, 1.0), PID(1.0, 0.5)], t, alpha=0.2)
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.w, b.w, rtol=0, atol=1e-10)


@pytest.mark.parametrize("kw", [dict(alpha=np.nan), dict(eps=0.0), dict(policy="x"),
                                dict(clip=(1.0, 0.0)), dict(input_delay=1.5),
                                dict(median_window=0), dict(flat_eps=1.0), dict(damping=1.5),
                                dict(input_disturbance=np.zeros(7))])
def test_bad_input(kw):
    with pytest.raises(InputError):
        simulate_adaptive(P2, CANDS, grid(0.1), **kw)


def test_bad_plant_and_controller():
    t = grid(0.1)
    with pytest.raises(InputError):
        simulate_adaptive(([1.0, 1.0], [1.0, 1.0]), CANDS, t)  # not strictly proper
    with pytest.raises(InputError):
        simulate_adaptive(P2, [([1.0, 0.0, 0.0], [1.0, 1.0])], t)  # improper controller
    with pytest.raises(InputError):
        simulate_adaptive(P2, ["pid"], t)


# ------------------------------------------------------------------------------ two-loop CIPS
@pytest.mark.parametrize("filtered", [False, True])
def test_cips_alpha_zero_is_the_two_loop_pid(filtered):
    """w = (1, 1) is the two-loop PID u = C2[e_th] - C1[e_x] of numeric.cips: equal to
    rounding (1e-10 relative; the loop is continuous over a sample, as there; until issue 10
    item 5 i was held over a sample and this test asserted the O(dt) gap).  More forms,
    delays and the designs reading: tests/test_adaptive_reduction.py."""
    from numeric.cips import simulate_two_loop

    kw = dict(N=100.0, derivative="measurement") if filtered else {}
    C1, C2 = PID(43.3, 33.796, 2.254, **kw), PID(120.9, 247.43, 10.0, **kw)  # (5.17)
    t = grid(5.0)
    a = simulate_adaptive_cips(C1, C2, t, alpha=0.0)
    s = simulate_two_loop(C1, C2, t, model="thesis")
    assert np.all(a.w == 1.0)
    assert np.abs(a.y[0, 0] - s.x[0]).max() < 1e-10 * np.abs(s.x).max()
    assert np.abs(a.y[0, 1] - s.theta[0]).max() < 1e-10 * np.abs(s.theta).max()


def test_cips_update_rule_uses_both_outputs():
    """g_n = u_n (2 x dx/dt + 2 th dth/dt) / (di/dt) ((5.155)-(5.161), e_inst = th^2 + x^2):
    with cost = (0, 2) the x term is dropped and the weights differ."""
    C1, C2 = PID(43.3, 33.796, 2.254), PID(120.9, 247.43, 10.0)
    t = grid(1.0)
    both = simulate_adaptive_cips(C1, C2, t, alpha=0.01)
    only_th = simulate_adaptive_cips(C1, C2, t, alpha=0.01, cost=(0.0, 2.0))
    assert not np.allclose(both.w, only_th.w)
    assert both.y.shape == (1, 2, t.size) and both.w.shape == (1, 2, t.size)


def test_noise_setting_one_case_per_seed_and_recorded():
    t = grid(1.0)
    seeds = [11, 12, 13]
    res = simulate_adaptive(P2, CANDS, t, alpha=0.5, noise=dict(power=0.01, sample_time=1e-3,
                                                                seeds=seeds))
    d = np.stack([band_limited_white_noise(t, 0.01, 1e-3, s) for s in seeds])
    ref = simulate_adaptive(P2, CANDS, t, alpha=0.5, input_disturbance=d)
    np.testing.assert_array_equal(res.y, ref.y)
    assert res.settings["noise"]["seeds"] == seeds
    assert res.settings["noise"]["power"] == 0.01
    assert res.y.shape == (3, t.size) and len({tuple(row[-5:]) for row in res.y}) == 3
    cips = simulate_adaptive_cips(PID(43.3, 33.796, 2.254), PID(120.9, 247.43, 10.0), t,
                                  alpha=0.0, noise=dict(seeds=[1, 2]))
    assert cips.y.shape == (2, 2, t.size) and cips.settings["noise"]["seeds"] == [1, 2]
    with pytest.raises(InputError):
        simulate_adaptive(P2, CANDS, t, noise=dict(seeds=[1.5]))


def test_ideal_derivative_relative_degree_one_algebraic_loops():
    """Ideal derivatives on 1/(s+1): i and di/dt are algebraic (C B = 1), solved exactly.
    alpha = 0 equals numeric.simulate to rounding (1e-10 relative, at 2 ms and 1 ms); the
    update equals the rule recomputed from the recorded signals with dy/dt = -y + p and
    di/dt = (-Kp_w dy/dt + Ki_w e + Kd_w dy/dt) / (1 + Kd_w) (Kp_w = sum w_n Kp_n, ...), to
    1e-11."""
    c = [PID(1.0, 0.5, 0.2, derivative="measurement"), PID(0.5, 1.0, 0.1, derivative="measurement")]
    ref = PID(1.5, 1.5, 0.3, derivative="measurement")
    for dt in (2e-3, 1e-3):
        t = grid(5.0, dt)
        s = simulate(P1, ref, t)
        err = np.abs(simulate_adaptive(P1, c, t, alpha=0.0).y - s.y).max()
        assert err < 1e-10 * np.abs(s.y).max()
    t = grid(2.0)
    a = simulate_adaptive(P1, c, t, alpha=0.05, eps=1e-12)
    y, p, e, u, w = a.y[0], a.p[0], a.e[0], a.u[0], a.w[0]
    yd = -y + p
    Kp, Ki, Kd = (np.array(v)[:, None] for v in ([1.0, 0.5], [0.5, 1.0], [0.2, 0.1]))
    kdw = (w * Kd).sum(0)
    didt = ((w * Kp).sum(0) * -yd + (w * Ki).sum(0) * e + kdw * yd) / (1.0 + kdw)
    with np.errstate(all="ignore"):
        g = u * ((y - 1.0) * yd / didt)
    ok = np.abs(didt[:-1]) > 1e-6
    assert ok.sum() > 0.9 * ok.size
    np.testing.assert_allclose(w[:, 1:][:, ok], (w[:, :-1] - 0.05 * g[:, :-1])[:, ok],
                               rtol=0, atol=1e-11)


@settings(max_examples=50, deadline=None)
@given(eps=st.floats(0.01, 0.99), rho=st.floats(0.0, 0.95), d0=st.floats(-10, 10),
       dm1=st.floats(-10, 10))
def test_flat_spot_law_property(eps, rho, d0, dm1):
    """For every eps in (0, 1): undamped (4.60) increments tend to (d0 + eps d-1)/(1 + eps)
    (the invariant Δ(t) + eps Δ(t-1) is conserved); damped (rho <= 0.95: spectral radius <=
    sqrt(0.95), 0.975^3000 ~ 1e-33) they decay below 1e-9 of the start."""
    und = flat_spot_increments(d0, dm1, 3000, flat_eps=eps, damping=1.0)
    np.testing.assert_allclose(und[-1], (d0 + eps * dm1) / (1 + eps), rtol=1e-9, atol=1e-9)
    dam = flat_spot_increments(d0, dm1, 3000, flat_eps=eps, damping=rho)
    assert abs(dam[-1]) <= 1e-9 * (abs(d0) + abs(dm1)) + 1e-300


# ------------------------------------------------------------- whole designs as candidates
LQR_PIDS = (PID(43.3, 33.796, 2.254, N=100.0, derivative="measurement"),
            PID(120.9, 247.43, 10.0, N=100.0, derivative="measurement"))  # (5.17)
SBL_PIDS = (PID(6.9964, 0.2, 5.0, N=100.0, derivative="measurement"),
            PID(50.3294, 5.0, 10.0, N=100.0, derivative="measurement"))  # (5.18)


@pytest.mark.parametrize("policy,alpha,clip", [("raw", 0.0, None), ("raw", 0.01, None),
                                               ("modified", 0.1, (0.5, 1.5))])
def test_designs_with_one_loop_each_are_the_loop_candidates_exactly(policy, alpha, clip):
    """Design 1 = the cart loop alone, design 2 = the angle loop alone is the loops reading of
    simulate_adaptive_cips: the same augmented system, so bit-for-bit equal."""
    C1, C2 = LQR_PIDS
    t = grid(0.5)
    a = simulate_adaptive_cips_designs([(C1, None), (None, C2)], t, policy=policy,
                                       alpha=alpha, clip=clip)
    b = simulate_adaptive_cips(C1, C2, t, policy=policy, alpha=alpha, clip=clip)
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.w, b.w)


def test_designs_fixed_sum_is_the_summed_two_loop_pid():
    """alpha = 0, w = 1: the sum of two filtered designs (same N) is the two-loop PID with the
    summed gains: equal to numeric.cips.simulate_two_loop to rounding (1e-10 relative; the
    O(dt) of the former held mixing is gone)."""
    from numeric.cips import simulate_two_loop

    g1 = [PID(a.Kp + b.Kp, a.Ki + b.Ki, a.Kd + b.Kd, N=100.0, derivative="measurement")
          for a, b in zip(LQR_PIDS, SBL_PIDS, strict=True)]
    t = grid(3.0)
    a = simulate_adaptive_cips_designs([LQR_PIDS, SBL_PIDS], t, alpha=0.0)
    s = simulate_two_loop(g1[0], g1[1], t, model="thesis")
    assert np.abs(a.y[0, 0] - s.x[0]).max() < 1e-10 * np.abs(s.x).max()
    assert np.abs(a.y[0, 1] - s.theta[0]).max() < 1e-10 * np.abs(s.theta).max()


def test_designs_theta0_batch_and_bad_input():
    t = grid(0.2)
    res = simulate_adaptive_cips_designs([LQR_PIDS, SBL_PIDS], t, alpha=0.0,
                                         theta0=np.array([0.1, 0.2]))
    assert res.y.shape == (2, 2, t.size)
    np.testing.assert_allclose(res.y[:, 1, 0], [0.1, 0.2])
    np.testing.assert_allclose(res.y[1], 2.0 * res.y[0], rtol=1e-9, atol=1e-12)  # linear
    for bad in ([], [(None, None)], [(LQR_PIDS[0],)], [("x", LQR_PIDS[1])]):
        with pytest.raises(InputError):
            simulate_adaptive_cips_designs(bad, t)
    with pytest.raises(InputError):
        simulate_adaptive_cips_designs([LQR_PIDS], t, model="nonlinear")


# ------------------------------------------------------- several plant inputs (two-area LFC)
def _two_area():
    from numeric import lfc
    base = lfc.nominal("two_area")
    return lfc, lfc.MultiArea(base.areas, ((0, 1, 0.545 / (2.0 * np.pi)),))


TA_C1, TA_C2 = PID(1.35, 2.43, 0.27), PID(1.33, 1.31, 0.23)  # of the order of [59], [208]


def test_mimo_alpha_zero_two_area_is_simulate_lfc():
    """alpha = 0, w = 1: the two-area adaptive loop is the fixed-sum loop (each area's PID =
    C1 + C2 on its ACE) of numeric.lfc.simulate_lfc: equal to rounding (1e-10 relative; both
    continuous with the loads held, exact on the grid).  Loads in both areas at different
    times."""
    from numeric.adaptive import simulate_adaptive_lfc

    lfc, p0 = _two_area()
    both = PID(TA_C1.Kp + TA_C2.Kp, TA_C1.Ki + TA_C2.Ki, TA_C1.Kd + TA_C2.Kd)
    t = grid(10.0, 2e-3)
    a = simulate_adaptive_lfc(p0, [TA_C1, TA_C2], t, alpha=0.0, load=(0.01, 0.005),
                              t_load=(1.0, 3.0))
    r = lfc.simulate_lfc("two_area", p0, (both, both), t, load=(0.01, 0.005),
                         t_load=(1.0, 3.0))
    assert a.settings["outputs"][:6] == ["ACE1", "ACE2", "df1", "df2", "ptie1", "ptie2"]
    assert np.all(a.w == 1.0)
    assert np.abs(r.df[0]).max() > 0.005  # the comparison is not trivially small
    for got, want in ((a.y[0, 2:4], r.df[0]), (a.y[0, 4:6], r.ptie[0]), (a.y[0, 0:2], r.ace[0])):
        assert np.abs(got - want).max() < 1e-10 * np.abs(want).max()


@pytest.mark.parametrize("plant,cands,alpha,kw", [
    (P1, [PID(0.0, 1.0), PID(0.0, 0.5)], 0.01, {}),
    (P2, [PID(1.0, 0.5, 0.1, N=100, derivative="measurement"), PID(2.0, 1.0, 0.2, N=100)],
     0.01, {"clip": (0.5, 1.5)}),
    (P2, [PID(1.0, 0.5, 0.1), PID(2.0, 1.0, 0.2)], 0.5, {}),
    (P2, [PID(1.0, 0.5, 0.1), PID(2.0, 1.0, 0.2)], 0.5, {"policy": "modified"}),
    (P1, [PID(1.0, 0.5, 0.1), PID(2.0, 1.0, 0.2)], 0.0, {}),  # algebraic loop (rel. degree 1)
])
def test_mimo_one_input_equals_simulate_adaptive(plant, cands, alpha, kw):
    """One plant input: simulate_adaptive_mimo on the same realisation is simulate_adaptive
    (the same law; different summation order, so equal to rounding: 1e-12 on y ~ 1, 1e-10 on
    w).  Well-conditioned cases: where di/dt passes near 0 the law amplifies rounding (both
    simulators then separate after a while, as any two orderings would)."""
    from numeric.adaptive import simulate_adaptive_mimo
    from numeric.simulate import plant_realisation

    t = grid(2.0)
    s = simulate_adaptive(plant, cands, t, alpha=alpha, **kw)
    A, Bm, C, _ = plant_realisation(*plant)
    m = simulate_adaptive_mimo(A, Bm, C, cands, t, measure=[0], reference=1.0, alpha=alpha,
                               **kw)
    assert m.y.shape == (1, 1, t.size) and m.u.shape == (1, 2, 1, t.size)
    np.testing.assert_allclose(m.y[:, 0], s.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.w, s.w, rtol=0, atol=1e-10)
    np.testing.assert_allclose(m.u[:, :, 0], s.u, rtol=0, atol=1e-10)
    if alpha:
        assert np.ptp(s.w) > 1e-3  # the weights do move


def test_mimo_update_sums_the_areas_ratio_of_rates():
    """Two decoupled first-order areas y_j' = -y_j + p_j + d_j, PI candidates, global weights:
    recompute g_n = sum_j u_nj (y_j - r_j) dy_j/dt / (dU_j/dt) from the recorded signals
    (dy_j/dt = -y_j + p_j + d_j, dU_j/dt = sum_n w_n (Kp_n de_j/dt + Ki_n e_j)); the per-area
    candidates' outputs are recorded in u [B, k, m, nt]."""
    from numeric.adaptive import simulate_adaptive_mimo

    t = grid(1.0)
    c = [PID(1.0, 2.0), PID(0.5, 1.0)]
    A, Bu, C = -np.eye(2), np.eye(2), np.eye(2)
    d = np.vstack([np.zeros(t.size), 0.3 * (t >= 0.2)])
    res = simulate_adaptive_mimo(A, Bu, C, c, t, measure=[0, 1], E=np.eye(2), disturbance=d,
                                 reference=np.vstack([np.ones(t.size), 0.5 * np.ones(t.size)]),
                                 alpha=0.01, eps=1e-12)
    y, p, e, u, w = res.y[0], res.p[0], res.e[0], res.u[0], res.w[0]
    assert u.shape == (2, 2, t.size) and w.shape == (2, t.size)
    yd = -y + p + d
    rr = np.array([[1.0], [0.5]])
    g = np.zeros((2, t.size))
    for j in range(2):
        didt = sum(w[n] * (c[n].Kp * (-yd[j]) + c[n].Ki * e[j]) for n in range(2))
        g += u[:, j] * ((y[j] - rr[j]) * yd[j] / didt)
    np.testing.assert_allclose(w[:, 1:], w[:, :-1] - 0.01 * g[:, :-1], rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(res.i[0], np.einsum("kn,kjn->jn", w, u), rtol=1e-12,
                               atol=1e-14)


def test_mimo_bad_input():
    from numeric.adaptive import simulate_adaptive_lfc, simulate_adaptive_mimo

    t = grid(0.1)
    A, Bu, C = -np.eye(2), np.eye(2), np.eye(2)
    c = [PID(1.0, 1.0)]
    for kw in ({"measure": [0]}, {"measure": [0, 2]}, {"measure": [0, 0.5]},
               {"measure": [0, 1], "cost": [0, 5]}, {"measure": [0, 1], "cost": -np.eye(2)},
               {"measure": [0, 1], "E": np.eye(3)}, {"measure": [0, 1], "disturbance": [1.0]},
               {"measure": [0, 1], "reference": np.ones((3, t.size))},
               {"measure": [0, 1], "x0": [0.0]}, {"measure": [0, 1], "policy": "x"}):
        with pytest.raises(InputError):
            simulate_adaptive_mimo(A, Bu, C, c, t, **kw)
    for args in ((np.ones((2, 3)), Bu, C, c), (A, np.ones((3, 2)), C, c),
                 (A, Bu, np.ones((2, 3)), c), (A, Bu, C, []), (A, Bu, C, ["pid"]),
                 (A, Bu, C, [[PID(1.0)], [PID(1.0), PID(2.0)]]), (A, Bu, C, [[PID(1.0)]] * 3),
                 ([[np.nan, 0], [0, 1]], Bu, C, c)):
        with pytest.raises(InputError):
            simulate_adaptive_mimo(*args, t, measure=[0, 1])
    _, p0 = _two_area()
    for kw in ({"feedback": "tie"}, {"load": (0.01, 0.0, 0.0)}, {"t_load": (1.0, 2.0, 3.0)},
               {"load": float("nan")}):
        with pytest.raises(InputError):
            simulate_adaptive_lfc(p0, [TA_C1], t, **kw)
    with pytest.raises(InputError):
        simulate_adaptive_lfc("two_area", [TA_C1], t)
