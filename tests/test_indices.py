"""Tests of numeric.indices: (2.32) by the trapezoidal rule against closed forms and against the
Lyapunov oracles (exact, no sampling or truncation).

Tolerances: the trapezoidal rule's leading error is the Euler-Maclaurin term
``dt^2/12 (f'(T) - f'(0))`` of the integrand ``f``; the tests allow twice that term (computed from
the samples) plus 1e-9 relative; horizons are long enough for the truncated tail to be below
1e-12.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from numeric.indices import INDEX_NAMES, ise_lyapunov, performance_indices, step_error_indices
from numeric.margins import pid_loop
from numeric.simulate import PID, simulate

REL = 1e-9


def _em_tol(t, f, exact):
    """2 x the Euler-Maclaurin dt^2/12 term of the trapezoidal rule for integrand f, + REL."""
    dt = t[1] - t[0]
    d0 = (-3 * f[0] + 4 * f[1] - f[2]) / (2 * dt)
    d1 = (3 * f[-1] - 4 * f[-2] + f[-3]) / (2 * dt)
    return 2 * dt**2 / 12 * abs(d1 - d0) + REL * abs(exact)


def _integrands(t, e):
    return {"IE": e, "ISE": e * e, "IAE": np.abs(e), "ITSE": t * e * e, "ITAE": t * np.abs(e)}


def test_closed_forms_of_exponential_error():
    # e = exp(-a t): IE = 1/a, ISE = 1/(2a), IAE = 1/a, ITSE = 1/(4a^2), ITAE = 1/a^2
    a = 2.0
    t = np.linspace(0.0, 30.0, 30001)
    e = np.exp(-a * t)
    got = performance_indices(t, e)
    exact = {"IE": 1 / a, "ISE": 1 / (2 * a), "IAE": 1 / a, "ITSE": 1 / (4 * a**2),
             "ITAE": 1 / a**2}
    f = _integrands(t, e)
    for k in INDEX_NAMES:
        assert abs(got[k] - exact[k]) <= _em_tol(t, f[k], exact[k])
    assert abs(got["ISE"] - exact["ISE"]) > 0.25 * _em_tol(t, f["ISE"], 0.0)  # the term is real
    # a sign change: IAE != |IE|
    e = np.exp(-t) * np.cos(3 * t)
    got = performance_indices(t, e)
    assert abs(got["IE"] - 0.1) <= _em_tol(t, e, 0.1)  # Re 1/(1 + 3j)
    assert got["IAE"] > abs(got["IE"])


def test_batched_arrays_in_arrays_out():
    t = np.linspace(0.0, 5.0, 501)
    e = np.stack([np.exp(-t), np.exp(-2 * t) * np.sin(t), 1 - t / 5])
    got = performance_indices(t, e)
    for k in INDEX_NAMES:
        assert got[k].shape == (3,)
        for b in range(3):
            assert got[k][b] == performance_indices(t, e[b])[k]
    got3 = performance_indices(t, e.reshape(1, 3, -1))
    assert got3["ISE"].shape == (1, 3)


def test_lyapunov_first_order_loop():
    # L = K/s: e(t) = exp(-K t): ISE = 1/(2K), ITSE = 1/(4K^2)
    K = 3.0
    got = step_error_indices([K], [1.0, 0.0])
    assert got["ISE"] == pytest.approx(1 / (2 * K), rel=1e-12)
    assert got["ITSE"] == pytest.approx(1 / (4 * K**2), rel=1e-12)


@pytest.mark.parametrize(
    "num, den, pid",
    [
        ([1.0], [1.0, 3.0, 3.0, 1.0], PID(1.0, 0.4, 0.8)),
        ([2.0], [1.0, 1.0, 0.0], PID(3.0, 0.5, 1.0)),
        ([1.0, 2.0], [1.0, 4.0, 5.0, 2.0], PID(2.0, 1.0, 0.5, N=20.0)),
    ],
)
def test_simulated_ise_equals_lyapunov(num, den, pid):
    """ISE/ITSE of a simulated step error (python-control step of E(s) and our simulator, long
    fine grid, trapezoidal) equal the Lyapunov values (Euler-Maclaurin tolerance)."""
    Ln, Ld = pid_loop(num, den, pid.Kp, pid.Ki, pid.Kd, pid.N)
    exact = step_error_indices(Ln, Ld)
    t = np.linspace(0.0, 80.0, 80001)
    E = control.tf(Ld, np.polyadd(Ld, Ln))  # e = r - y = 1/(1+L) r
    e_pc = control.step_response(E, t).outputs
    e_sim = simulate((num, den), pid, t).e[0]
    for e in (e_pc, e_sim):
        got = performance_indices(t, e)
        f = _integrands(t, e)
        for k in ("ISE", "ITSE"):
            assert abs(got[k] - exact[k]) <= _em_tol(t, f[k], exact[k])


def test_ise_lyapunov_initial_state_and_impulse():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])  # poles -1, -2
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    # impulse response of 1/((s+1)(s+2)) = exp(-t) - exp(-2t): ISE = 1/2 - 2/3 + 1/4 = 1/12
    assert ise_lyapunov(A, B, C) == pytest.approx(1 / 12, rel=1e-12)
    ise, itse = ise_lyapunov(A, B, C, itse=True)
    # ∫ t (e^-t - e^-2t)^2 = 1/4 - 2/9 + 1/16
    assert itse == pytest.approx(1 / 4 - 2 / 9 + 1 / 16, rel=1e-12)
    # initial state x0 = [1, 0]: y = 2 e^-t - e^-2t: ISE = 2 - 4/3 + 1/4
    assert ise_lyapunov(A, B, C, x0=[1.0, 0.0]) == pytest.approx(2 - 4 / 3 + 1 / 4, rel=1e-12)


def test_lyapunov_of_a_realisation_equals_simulated_impulse():
    sysd = scipy.signal.tf2ss([1.0, 0.5], [1.0, 2.0, 3.0, 1.0])
    t = np.linspace(0.0, 60.0, 60001)
    _, y = scipy.signal.impulse(sysd, T=t)
    got = performance_indices(t, y)
    ise, itse = ise_lyapunov(*sysd[:3], itse=True)
    f = _integrands(t, y)
    assert abs(got["ISE"] - ise) <= _em_tol(t, f["ISE"], ise)
    assert abs(got["ITSE"] - itse) <= _em_tol(t, f["ITSE"], itse)


@settings(max_examples=40, deadline=None)
@given(c=st.floats(-5, 5).filter(lambda x: abs(x) > 1e-3), w=st.floats(0.1, 10.0),
       a=st.floats(0.1, 3.0))
def test_property_index_laws(c, w, a):
    t = np.linspace(0.0, 10.0, 1001)
    e = np.exp(-a * t) * np.cos(w * t)
    base = performance_indices(t, e)
    scaled = performance_indices(t, c * e)
    assert scaled["ISE"] == pytest.approx(c * c * base["ISE"], rel=1e-12)
    assert scaled["IAE"] == pytest.approx(abs(c) * base["IAE"], rel=1e-12)
    assert scaled["IE"] == pytest.approx(c * base["IE"], rel=1e-12)
    assert base["IAE"] >= abs(base["IE"]) - 1e-15
    assert base["ISE"] >= 0 and base["ITSE"] >= 0 and base["ITAE"] >= 0


@pytest.mark.parametrize(
    "call",
    [
        lambda: performance_indices([0, 1, 2], [1, 2]),
        lambda: performance_indices([0, 2, 1], [1, 2, 3]),
        lambda: performance_indices([0, 1, 2], [1, np.inf, 3]),
        lambda: performance_indices([0], [1]),
        lambda: step_error_indices([1.0], [1.0, 1.0]),  # no integrator: ISE infinite
        lambda: step_error_indices([-5.0], [1.0, 1.0, 0.0]),  # unstable loop
        lambda: ise_lyapunov([[1.0]], [[1.0]], [[1.0]]),  # unstable
        lambda: ise_lyapunov([[-1.0]], [[1.0]], [[1.0]], D=[[1.0]]),  # impulse through D
    ],
)
def test_bad_input(call):
    with pytest.raises(InputError):
        call()


def test_fixed_sum_share_hand_cases():
    from numeric.indices import baseline_share, fixed_sum_share

    assert fixed_sum_share(10.0, 8.0, 6.0) == 0.5  # the sum gives half of the improvement
    assert fixed_sum_share(10.0, 8.0, 10.0) is None  # adaptive not better than the best
    assert fixed_sum_share(10.0, 8.0, float("nan")) is None
    assert fixed_sum_share(10.0, 8.0, float("inf")) is None
    assert fixed_sum_share(10.0, None, 6.0) is None
    assert fixed_sum_share(10.0, 12.0, 6.0) == -0.5  # the sum is worse than the best candidate
    idx = {"a": {"ISE": 10.0}, "b": {"ISE": 11.0}, "c": None, "sum": {"ISE": 8.0},
           "proposed": {"ISE": 6.0}}
    assert baseline_share(idx, ["a", "b", "c"]) == {"best": 10.0, "sum": 8.0, "adaptive": 6.0,
                                                   "share": 0.5}
    assert baseline_share({**idx, "proposed": None}, ["a"])["share"] is None
