"""The one response type (:mod:`numeric.response`) and the two kernels
(:mod:`numeric.discretise`) of issue 16 item 4.

**Bit identity.**  The simulators' results feed the thesis report's ledger, so moving their
stepping into the shared kernels must not change one bit.  Each simulator is run on thesis cases
(gains (5.17), (5.18) on the CIPS, the RIPS LQR and PID pair, the GUI's loops) twice: as it is
now and with the code it had before the kernels, kept verbatim at the end of this file (the old
``numeric.cips._rk4_loop``, ``numeric.pendulum_loop.simulate``, the inline RK4 and ``_zoh`` of
``numeric.rips.simulate``, the generator and step lines of ``numeric.simulate`` and of
``numeric.cips``'s linear simulator), swapped in with ``monkeypatch``; the two must be equal
with ``np.array_equal`` (nan where both are nan).

**Kernels.**  :func:`numeric.discretise.discretise` against ``scipy.signal.cont2discrete``
(ZOH) and the closed form of a first-order hold; :func:`numeric.discretise.rk4_step` is of
order 4 (error ratio 16 per halving).

**Response.**  Every simulator's result is a :class:`numeric.response.Response`; its signals are
``[B, ..., nt]``, the exports agree with each other (columns, CSV, pandas), python-control
accepts :meth:`to_timeresponse` (``step_info`` on its arrays equals ``step_info`` on ours) and
divergence comes from each simulator's record.
"""

from __future__ import annotations

import io
import math

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from hypothesis import given
from hypothesis import strategies as st

from derive import inputs
from derive.errors import InputError
from numeric import cips, rips
from numeric import pendulum_loop as pl
from numeric import simulate as ns
from numeric.discretise import discretise, exact_step, hold_generator, rk4_step
from numeric.response import Response

G517 = [float(v) for v in inputs.values("gains_5_17")]
G518 = [float(v) for v in inputs.values("gains_5_18")]


def _pids(g, N=None, derivative="error"):
    return (ns.PID(g[0], g[1], g[2], N=N, derivative=derivative),
            ns.PID(g[3], g[4], g[5], N=N, derivative=derivative))


def _same(a, b) -> bool:
    """Bitwise equal arrays (nan where both are nan)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def _same_result(r1, r2):
    assert r1.signal_names == r2.signal_names
    for n in r1.signal_names:
        assert _same(r1.signal(n), r2.signal(n)), n


# ------------------------------------------------------------------------ bit identity
CIPS_NONLINEAR = [
    dict(C=_pids(G517), kw={}),
    dict(C=_pids(G517, N=100.0), kw=dict(substeps=3)),
    dict(C=_pids(G518, derivative="measurement"), kw=dict(theta0=0.2, noise_std=1e-3, seed=7)),
    dict(C=_pids(G517, N=100.0), kw=dict(input_delay=[0.0, 0.02], input_gain=[1.0, 0.8])),
    dict(C=_pids(G517), kw=dict(theta0=1.4)),  # falls: the nan path of a diverged element
]


@pytest.mark.parametrize("case", CIPS_NONLINEAR, ids=range(len(CIPS_NONLINEAR)))
def test_cips_nonlinear_rk4_bit_identical_to_old_loop(case, monkeypatch):
    t = np.arange(0.0, 3.0 + 1e-12, 1e-2)
    kw = dict(model="nonlinear", **case["kw"])
    new = cips.simulate_two_loop(*case["C"], t, **kw)
    monkeypatch.setattr(cips, "_rk4_loop", _old_cips_rk4_loop)
    old = cips.simulate_two_loop(*case["C"], t, **kw)
    _same_result(new, old)
    assert np.isfinite(new.theta).any()


def _old_cips_phi(A, B, ramps):
    """The generator as numeric.cips._simulate_linear built it before the kernel."""
    Acl = np.concatenate([A, B], axis=2)
    Bn, M, W = Acl.shape
    G = np.zeros((Bn, W, W))
    G[:, :M, :] = Acl
    G[:, M:M + cips._NSIG, M + cips._NSIG:] = np.eye(cips._NSIG)
    return G


@pytest.mark.parametrize("model", ["thesis", "linearised"])
@pytest.mark.parametrize("kw", [{}, dict(input_delay=0.03), dict(input_delay=0.03,
                                delay_method="pade"), dict(N=50.0, noise_std=1e-3, x_ref=0.1)],
                         ids=["plain", "buffer", "pade", "noise"])
def test_cips_linear_exact_step_bit_identical_to_old(model, kw, monkeypatch):
    t = np.arange(0.0, 2.0 + 1e-12, 1e-2)
    C = ([_pids(G517)[0], _pids(G518)[0]], [_pids(G517)[1], _pids(G518)[1]])
    new = cips.simulate_two_loop(*C, t, model=model, **kw)
    monkeypatch.setattr(cips, "hold_generator", _old_cips_phi)
    monkeypatch.setattr(cips, "exact_step", lambda G, dt, M: ns.expm(G * dt)[:, :M, :])
    old = cips.simulate_two_loop(*C, t, model=model, **kw)
    _same_result(new, old)


def _old_sim_generator(M: int, A, Bs, Bd, bc) -> np.ndarray:
    """numeric.simulate._generator before the kernel (verbatim)."""
    m = A.shape[0]
    W = M + 2 * ns._NSIG + 1
    G = np.zeros((W, W))
    G[:m, :m] = A
    G[:m, M:M + ns._NSIG] = Bs
    G[:m, M + ns._NSIG:M + 2 * ns._NSIG] = Bd
    G[:m, -1] = bc
    G[M:M + ns._NSIG, M + ns._NSIG:M + 2 * ns._NSIG] = np.eye(ns._NSIG)
    return G


SIM_CASES = [
    ([([1.0], [1.0, 3.0, 3.0, 1.0]), ([2.0], [1.0, 2.0, 1.0])],
     [ns.PID(1.2, 0.5, 0.8, N=20.0), ns.PID(2.0, 1.0, 0.3)], {}),
    ([([136.2e6], [1.0, 1000.0, 84760.0, 0.0])], [ns.PID(0.5, 2.0, 0.01, N=500.0,
                                                          u_min=-50.0, u_max=50.0)], {}),
    ([([1.0], [1.0, 1.0, 0.0])], [ns.PID(20.0, 30.0, 2.0, u_min=-1.0, u_max=1.0,
                                         anti_windup="clamp", derivative="measurement")],
     dict(input_disturbance=0.2)),
]


@pytest.mark.parametrize("plants,pids,kw", SIM_CASES, ids=range(len(SIM_CASES)))
def test_simulate_exact_step_bit_identical_to_old(plants, pids, kw, monkeypatch):
    t = np.linspace(0.0, 5.0, 1001)
    new = ns.simulate(plants, pids, t, **kw)
    monkeypatch.setattr(ns, "_generator", _old_sim_generator)
    monkeypatch.setattr(ns, "exact_step", lambda G, dt, M: ns.expm(G * dt)[:, :, :M])
    old = ns.simulate(plants, pids, t, **kw)
    _same_result(new, old)


def _rips_controllers():
    from numeric.lqr import lqr

    A, B, _, _ = rips.linear_model()
    K = lqr(A, B, np.eye(4), np.eye(1)).K
    return [rips.state_feedback(K, N=100.0),
            rips.pid_pair([-2.0, -0.5, -0.3, 30.0, 5.0, 2.5], N=100.0)]


@pytest.mark.parametrize("kw", [dict(), dict(u_limit=5.0, noise_std=(1e-3, 1e-3), seed=3)],
                         ids=["plain", "saturated-noise"])
def test_rips_zoh_and_rk4_bit_identical_to_old(kw, monkeypatch):
    t = np.arange(0.0, 3.0, 2e-3)
    ctrls = _rips_controllers()
    ref = lambda tt: 0.2 * np.sign(np.sin(2 * np.pi * tt / 2.0))  # noqa: E731
    new = rips.simulate(ctrls, t, [0.0, 0.1, 0.0, 0.0], ref, **kw)
    monkeypatch.setattr(rips, "_zoh", _old_rips_zoh)
    monkeypatch.setattr(rips, "rk4_step", _old_rips_rk4)
    old = rips.simulate(ctrls, t, [0.0, 0.1, 0.0, 0.0], ref, **kw)
    for key in ("x", "u", "r"):
        assert _same(new[key], old[key]), key


def _pendulum_cases():
    cp, rp = pl.cips_plant(), pl.rips_plant()
    from numeric.lqr import lqr

    K = lqr(cp.A, cp.B.reshape(4, 1), np.diag([10.0, 1, 10, 1]), np.eye(1)).K
    return [
        (cp, pl.cips_two_loop_pid(G517), dict(model="nonlinear", u_limit=20.0 / 15.0)),
        (cp, pl.cips_two_loop_pid(G517, 100.0), dict(model="nonlinear")),
        (cp, pl.cips_two_loop_pid(G518, 100.0), dict(model="linear", reference=0.1)),
        (cp, pl.state_feedback(K, pl.reference_gain(cp.A, cp.B, K)),
         dict(model="nonlinear", reference=lambda tt: 0.2 * (tt > 1.0), substeps=2)),
        (rp, pl.from_rips_controller(_rips_controllers()[1]), dict(model="nonlinear")),
        (cp, pl.state_feedback(np.zeros(4)), dict(model="linear")),  # unstable: diverges
    ]


@pytest.mark.parametrize("i", range(6))
def test_pendulum_loop_rk4_bit_identical_to_old(i):
    plant, ctrl, kw = _pendulum_cases()[i]
    x0 = [0.0, 0.0, 0.1, 0.0] if plant.name == "cips" else [0.0, 0.1, 0.0, 0.0]
    t = np.arange(0.0, 4.0 + 1e-12 if i != 5 else 10.0, 1e-2)
    new = pl.simulate(plant, ctrl, t, x0, **kw)
    old = _old_pendulum_simulate(plant, ctrl, t, x0, **kw)
    for key in ("X", "u", "u_demand", "r"):
        assert _same(getattr(new, key), getattr(old, key)), key
    assert new.diverged_at == old.diverged_at and new.saturated == old.saturated
    assert new.settings == old.settings
    assert (new.diverged_at is not None) == (i == 5)


# ------------------------------------------------------------------------------ kernels
@given(st.integers(1, 4), st.integers(1, 3), st.integers(0, 2**31 - 1),
       st.floats(1e-3, 0.5))
def test_zoh_equals_scipy_cont2discrete(n, m, seed, dt):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    Ad, Bd = discretise(A, B, dt)
    ref = scipy.signal.cont2discrete((A, B, np.eye(n), np.zeros((n, m))), dt, method="zoh")
    scale = np.exp(np.abs(A).sum(axis=0).max() * dt)  # ||expm(A dt)|| <= e^(||A|| dt)
    np.testing.assert_allclose(Ad, ref[0], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(Bd, ref[1], rtol=0, atol=1e-13 * scale)


def test_zoh_batched_equals_one_by_one_and_scipy_expm_option():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(5, 3, 3))
    B = rng.normal(size=(5, 3, 2))
    Ad, Bd = discretise(A, B, 0.1)
    for b in range(5):
        a1, b1 = discretise(A[b], B[b], 0.1)
        assert _same(a1, Ad[b]) and _same(b1, Bd[b])
        a2, b2 = discretise(A[b], B[b], 0.1, expm=scipy.linalg.expm)
        np.testing.assert_allclose(a2, a1, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(b2, b1, rtol=1e-13, atol=1e-15)


def test_first_order_hold_is_exact_for_a_ramp():
    """x' = a x + s with s(t) = s0 + c t: x(h) = e^(ah) x0 + s0 (e^(ah) - 1)/a
    + c ((e^(ah) - 1)/a^2 - h/a); the inputs are [s, sdot] (ramps=1)."""
    a, h, x0, s0, c = -2.0, 0.3, 0.7, 0.4, 1.5
    E = exact_step(hold_generator([[a]], [[1.0, 0.0]], ramps=1), h, 1)
    got = E[0] @ np.array([x0, s0, c])
    e = math.exp(a * h)
    want = e * x0 + s0 * (e - 1) / a + c * ((e - 1) / a**2 - h / a)
    assert abs(got - want) < 1e-15
    with pytest.raises(ValueError):
        hold_generator([[a]], [[1.0]], ramps=1)  # a ramp needs its slope input


def test_rk4_is_fourth_order_and_uses_the_stage_inputs():
    """x' = -x + s(t), s = sin t given at the stage times: global error ratio ~16 per halving
    (between 14 and 18: order 4)."""
    def run(n):
        h, x = 1.0 / n, np.array([1.0])
        for k in range(n):
            tk = k * h
            x = rk4_step(lambda x, s: -x + s, x, h,
                         (math.sin(tk), math.sin(tk + h / 2), math.sin(tk + h)))
        return x[0]

    exact = 1.5 * math.exp(-1.0) + 0.5 * (math.sin(1.0) - math.cos(1.0))
    e1, e2 = abs(run(20) - exact), abs(run(40) - exact)
    assert 14.0 < e1 / e2 < 18.0


def test_rk4_k1_given_is_not_recomputed():
    calls = []

    def f(x, s):
        calls.append(s)
        return -x

    x = np.array([1.0])
    assert _same(rk4_step(f, x, 0.1, (0, 1, 2), k1=-x), rk4_step(f, x, 0.1, (0, 1, 2)))
    assert calls == [1, 1, 2, 0, 1, 1, 2]


# ----------------------------------------------------------------------------- Response
def _adaptive():
    from numeric.adaptive import simulate_adaptive

    t = np.linspace(0.0, 2.0, 201)
    return simulate_adaptive(([1.0], [1.0, 2.0, 1.0]), [ns.PID(1.0, 1.0), ns.PID(3.0, 0.5)],
                             t, alpha=[0.0, 50.0])


def _lfc():
    from numeric import lfc

    return lfc.simulate_lfc("nonreheat", lfc.nominal("nonreheat"), ns.PID(-0.5, -0.3, 0.0),
                            np.linspace(0.0, 5.0, 501))


def test_every_simulator_returns_a_response():
    t = np.linspace(0.0, 1.0, 101)
    results = {
        "simulate": ns.simulate(([1.0], [1.0, 1.0]), ns.PID(1.0, 1.0), t),
        "cips": cips.simulate_two_loop(*_pids(G517), t),
        "pendulum": pl.simulate(pl.cips_plant(), pl.cips_two_loop_pid(G517), t,
                                [0, 0, 0.1, 0]),
        "adaptive": _adaptive(),
        "lfc": _lfc(),
    }
    for name, res in results.items():
        assert isinstance(res, Response), name
        assert isinstance(res.settings, dict), name
        nt = np.asarray(res.t).size
        for sig, a in res.signals().items():
            assert a.shape[0] == res.n_cases and a.shape[-1] == nt, (name, sig, a.shape)
        assert res.diverged.shape == res.divergence_time.shape == (res.n_cases,)
    assert results["pendulum"].signal("X").shape == (1, 4, 101)
    assert _same(results["pendulum"].signal("X")[0], results["pendulum"].X.T)
    assert results["cips"].labels("states") == ["[x]", "[xdot]", "[theta]", "[thetadot]"]
    assert "ptie" not in results["lfc"].signal_names  # one area: ptie is None


def test_columns_csv_and_dataframe_agree():
    t = np.linspace(0.0, 1.0, 51)
    res = cips.simulate_two_loop([_pids(G517)[0]] * 2, [_pids(G517)[1]] * 2, t,
                                 input_gain=[1.0, 0.9])
    cols = res.columns()
    assert list(cols)[:3] == ["case", "t", "x"]
    assert all(v.shape == (2 * t.size,) for v in cols.values())
    assert _same(cols["states[theta]"][t.size:], res.states[1, 2])
    back = np.loadtxt(io.StringIO(res.to_csv()), delimiter=",", skiprows=1)
    assert _same(back, np.column_stack(list(cols.values())))  # %.17g round-trips
    assert io.StringIO(res.to_csv()).readline().strip().split(",") == list(cols)
    df = res.to_dataframe(case=1)
    assert list(df.columns) == list(res.columns(1))
    assert _same(df["theta"].to_numpy(), res.theta[1])


def test_to_timeresponse_is_accepted_by_python_control():
    """step_info (python-control) on the converted response equals step_info on our arrays,
    and the response is python-control's type with our labels."""
    t = np.linspace(0.0, 10.0, 2001)
    res = ns.simulate([([1.0], [1.0, 2.0, 1.0])] * 2, [ns.PID(2.0, 1.0, 0.5, N=20.0),
                                                        ns.PID(1.0, 0.5)], t)
    tr = res.to_timeresponse(case=1)
    assert isinstance(tr, control.TimeResponseData)
    assert tr.output_labels == ["y"] and tr.input_labels == ["r"]
    assert _same(tr.time, t) and _same(tr.outputs, res.y[1])
    assert control.step_info(tr.outputs, tr.time) == control.step_info(res.y[1], t)
    assert control.step_info(tr.outputs, tr.time)["SettlingTime"] > 0
    assert _same(tr.to_pandas()["y"].to_numpy(), res.y[1])
    two = res.to_timeresponse(case=0, outputs=("y", "u"), inputs=())
    assert two.outputs.shape == (2, t.size) and two.output_labels == ["y", "u"]
    c = cips.simulate_two_loop(*_pids(G517), t[:201])
    ct = c.to_timeresponse()
    assert ct.state_labels == ["states[x]", "states[xdot]", "states[theta]",
                               "states[thetadot]"]
    assert _same(ct.states[2], c.theta[0])


def test_divergence_from_each_simulators_record():
    t = np.arange(0.0, 10.0, 1e-2)
    fall = pl.simulate(pl.cips_plant(), pl.state_feedback(np.zeros(4)), t, [0, 0, 0.1, 0],
                       model="linear")  # no control: the linear model grows without bound
    assert fall.diverged_at is not None
    assert fall.diverged.tolist() == [True] and fall.divergence_time[0] == fall.diverged_at
    a = _adaptive()
    a.diverged_at = np.array([-1, 57])
    assert a.diverged.tolist() == [False, True]
    assert math.isnan(a.divergence_time[0]) and a.divergence_time[1] == a.t[57]
    lf = _lfc()
    assert lf.diverged.tolist() == [False]
    lf.finite = np.array([False])
    assert lf.diverged.tolist() == [True]
    s = ns.simulate(([1.0], [1.0, 1.0]), ns.PID(1.0), np.linspace(0, 1, 11))
    assert s.diverged.tolist() == [False]
    s.y[0, 4:] = np.nan
    assert s.diverged.tolist() == [True] and s.divergence_time[0] == s.t[4]


def test_bad_case_and_signal_are_input_errors():
    res = ns.simulate(([1.0], [1.0, 1.0]), ns.PID(1.0), np.linspace(0, 1, 11))
    for bad in (1, -2, 0.5, True, "0"):
        with pytest.raises(InputError, match="case must be"):
            res.to_timeresponse(bad)
    with pytest.raises(InputError, match="no signal"):
        res.signal("theta")
    with pytest.raises(InputError, match="no signal"):
        res.to_timeresponse(outputs=("theta",))


# -------------------------------------------------- references: the old code, verbatim
def _old_rips_zoh(Ak, Bk, dt):
    """numeric.rips._zoh before the kernel (verbatim)."""
    n, m = Bk.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = Ak, Bk
    E = scipy.linalg.expm(M * dt)
    return E[:n, :n], E[:n, n:]


def _old_rips_rk4(rhs, x, dt, inputs):
    """The RK4 lines of numeric.rips.simulate before the kernel (verbatim; u held)."""
    u = inputs[0]
    k1 = rhs(x, u)
    k2 = rhs(x + 0.5 * dt * k1, u)
    k3 = rhs(x + 0.5 * dt * k2, u)
    k4 = rhs(x + dt * k3, u)
    x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _old_cips_rk4_loop(sysn, Y, at, uh, Yout, Uout, Vout, nt, substeps, h, t0, any_buf):
    """Classical RK4 on the internal grid; an element that has diverged (non-finite state)
    stays non-finite (nan) from then on."""
    for k in range(nt):
        i0 = k * substeps
        e0 = at(k, 0.0, t0 + i0 * h, max(i0 - 1, 0))
        dY1, u1, v1 = sysn(Y, e0)
        if any_buf:
            uh[:, i0] = u1
        Yout[k], Uout[:, k], Vout[:, k] = Y, u1, v1
        if k + 1 == nt:
            break
        kk = min(k, nt - 2)
        for j in range(substeps):
            i = i0 + j
            T = t0 + i * h
            if j:
                dY1, u1, _ = sysn(Y, at(kk, j * h, T, max(i - 1, 0)))
                if any_buf:
                    uh[:, i] = u1
            ea = at(kk, (j + 0.5) * h, T + 0.5 * h, i)
            dY2, _, _ = sysn(Y + 0.5 * h * dY1, ea)
            dY3, _, _ = sysn(Y + 0.5 * h * dY2, ea)
            dY4, _, _ = sysn(Y + h * dY3, at(kk, (j + 1.0) * h, T + h, i, left=True))
            Y = Y + (h / 6.0) * (dY1 + 2.0 * dY2 + 2.0 * dY3 + dY4)
        if not np.all(np.isfinite(Y)):
            Y = np.where(np.isfinite(Y).all(axis=1, keepdims=True), Y, np.nan)
            if np.isnan(Y).all():
                Yout[k + 1:] = np.nan
                Uout[:, k + 1:] = np.nan
                Vout[:, k + 1:] = np.nan
                return


def _old_pendulum_simulate(plant, controller, t, x0, reference=0.0, *,
             model: str = "linear", u_limit: float | None = None,
             substeps: int | None = None) :
    """Run ``controller`` on ``plant`` from ``x0`` (4 states) over the uniform grid ``t``
    (module docstring).  The reference is linear between its samples; ``u_limit``: the plant
    input is ``clip(u, -u_limit, u_limit)``."""
    t, dt = pl.uniform_grid(t)
    if model not in pl.MODELS:
        raise ValueError(f"model must be 'linear' or 'nonlinear', got {model!r}")
    x0 = np.asarray(x0, float).reshape(-1)
    if x0.size != 4 or not np.all(np.isfinite(x0)):
        raise ValueError("the initial state needs 4 finite numbers")
    lim = None
    if u_limit is not None:
        lim = pl.finite(u_limit, "actuator limit")
        if lim <= 0:
            raise ValueError(f"the actuator limit must be positive, got {lim}")
    r = pl._reference(reference, t)
    c = controller
    n = c.order
    Mcl = pl.closed_loop_matrix(plant, c)
    rho = float(np.max(np.abs(np.linalg.eigvals(Mcl)))) if Mcl.size else 0.0
    if substeps is None:
        substeps = max(1, math.ceil(dt * rho / pl.H_RHO - 1e-9)) if rho > 0 else 1
    elif isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    if substeps * (t.size - 1) > pl.MAX_STEPS:
        raise ValueError(f"the closed loop is too fast for this horizon ({substeps} RK4 "
                         f"steps per sample of {dt:g} s); shorten the run or slow the design")
    h = dt / substeps
    y0 = np.concatenate([[r[0]], x0])
    z0 = c.initial(y0) if c.initial is not None else np.zeros(n)

    # plain-float copies for the inner loop
    A = [list(map(float, row)) for row in plant.A]
    Bv = [float(v) for v in plant.B.reshape(-1)]
    Ak = [list(map(float, row)) for row in c.Ak]
    Bk = [list(map(float, row)) for row in c.Bk]
    Ck = [float(v) for v in c.Ck.reshape(-1)]
    Dk = [float(v) for v in c.Dk.reshape(-1)]
    rng = range(n)
    lin = model == "linear"
    f_nl = plant.rhs
    hi = lim if lim is not None else math.inf

    a = [tuple(row) for row in A]
    Dr, D0, D1, D2, D3 = Dk
    ctrl_rows = [(tuple(Ak[i]), *Bk[i]) for i in rng]
    zc = tuple(Ck)

    def deriv(X, z, rr):
        x0_, x1_, x2_, x3_ = X
        u = Dr * rr + D0 * x0_ + D1 * x1_ + D2 * x2_ + D3 * x3_
        for ci, zi in zip(zc, z, strict=False):
            u += ci * zi
        v = -hi if u < -hi else (hi if u > hi else u)
        if lin:
            dX = [ai[0] * x0_ + ai[1] * x1_ + ai[2] * x2_ + ai[3] * x3_ + bi * v
                  for ai, bi in zip(a, Bv, strict=False)]
        else:
            dX = f_nl(X, v)
        dz = [sum(aij * zj for aij, zj in zip(ai, z, strict=False)) + br * rr + b0 * x0_ + b1 * x1_
              + b2 * x2_ + b3 * x3_ for ai, br, b0, b1, b2, b3 in ctrl_rows]
        return dX, dz, u, v

    nt = t.size
    Xout = np.full((nt, 4), np.nan)
    U = np.full(nt, np.nan)
    Ud = np.full(nt, np.nan)
    X = [float(v) for v in x0]
    z = [float(v) for v in z0]
    diverged = None
    try:
        for k in range(nt):
            dX1, dz1, u1, v1 = deriv(X, z, r[k])
            Xout[k] = X
            U[k], Ud[k] = v1, u1
            if k + 1 == nt:
                break
            r0, r1 = r[k], r[k + 1]
            for j in range(substeps):
                ra = r0 + (r1 - r0) * (j / substeps)
                rm = r0 + (r1 - r0) * ((j + 0.5) / substeps)
                rb = r0 + (r1 - r0) * ((j + 1) / substeps)
                if j:
                    dX1, dz1, _, _ = deriv(X, z, ra)
                hh = 0.5 * h
                dX2, dz2, _, _ = deriv([X[i] + hh * dX1[i] for i in range(4)],
                                       [z[i] + hh * dz1[i] for i in rng], rm)
                dX3, dz3, _, _ = deriv([X[i] + hh * dX2[i] for i in range(4)],
                                       [z[i] + hh * dz2[i] for i in rng], rm)
                dX4, dz4, _, _ = deriv([X[i] + h * dX3[i] for i in range(4)],
                                       [z[i] + h * dz3[i] for i in rng], rb)
                h6 = h / 6.0
                X = [X[i] + h6 * (dX1[i] + 2.0 * dX2[i] + 2.0 * dX3[i] + dX4[i])
                     for i in range(4)]
                z = [z[i] + h6 * (dz1[i] + 2.0 * dz2[i] + 2.0 * dz3[i] + dz4[i]) for i in rng]
            if not all(abs(v) < pl.DIVERGED for v in X):
                diverged = float(t[k + 1])
                break
    except (OverflowError, ValueError, ZeroDivisionError):
        diverged = float(t[min(k + 1, nt - 1)])
    settings = {
        "model": model, "plant": plant.name, "controller": c.label, "dt": dt,
        "substeps": substeps, "rk4_step": h, "closed_loop_spectral_radius": rho,
        "u_limit": lim, "method": "classical RK4, u evaluated (and saturated) at every stage",
    }
    valid = np.isfinite(U)
    sat = float(np.mean(U[valid] != Ud[valid])) if lim is not None and valid.any() else 0.0
    return pl.LoopResult(t=t, X=Xout, u=U, u_demand=Ud, r=r, saturated=sat, diverged_at=diverged,
                      settings=settings)
