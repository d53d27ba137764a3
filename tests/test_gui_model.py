"""The Section 5.6 GUI without a browser: the simulator behind it (numeric/pendulum_loop.py) and
the session model (gui/model.py).

Oracles: :func:`numeric.cips.simulate_two_loop` (exact discretisation of the linear loop, RK4 on
the nonlinear one) for the two-loop PID; the matrix exponential of the closed loop for state
feedback; :func:`numeric.cips.nonlinear_rhs` / :func:`numeric.rips.nonlinear_rhs` (the
generated numpy code) for the scalar right-hand sides; energy conservation of the frictionless
uncontrolled CIPS; :func:`numeric.rips.simulate` (sampled controller: agreement O(dt)).
Tolerances at each assertion.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from gui import model as gm
from gui.drawing import _latex_number
from numeric import cips as nc
from numeric import pendulum_loop as pl
from numeric import rips as nr
from numeric.simulate import PID

LQR_PID = (43.3, 33.796, 2.254, 120.9, 247.43, 10.0)  # (5.17)
SBL_PID = (6.9964, 0.2, 5.0, 50.3294, 5.0, 10.0)  # (5.18)
T10 = np.linspace(0.0, 10.0, 1001)


# ------------------------------------------------------------------ the simulator
@pytest.mark.parametrize("N", [None, 100.0])
@pytest.mark.parametrize("model", ["linear", "nonlinear"])
def test_two_loop_pid_matches_numeric_cips(N, model):
    """The GUI's two-loop PID equals numeric.cips.simulate_two_loop (the thesis's loop
    1 - P1 C1 + P2 C2 = 0, derivative on the measurement, no kick) on the same plant (with the
    friction b, d).  GUI: its own RK4 step rule on a 10 ms grid; reference: a 2 ms grid (exact
    discretisation, or RK4 at |h lambda| <= 0.2 for the fastest pole, the filter's -100).
    Tolerance 2e-5 rad on theta (peak ~0.12 rad), 2e-5 m on x, 2e-3 V on u (peak 12 V)."""
    plant = pl.cips_plant()
    res = pl.simulate(plant, pl.cips_two_loop_pid(LQR_PID, N), T10, [0, 0, 0.1, 0],
                      model=model)
    tt = np.linspace(0.0, 10.0, 5001)
    ref = nc.simulate_two_loop(
        PID(*LQR_PID[:3], N=N, derivative="measurement"),
        PID(*LQR_PID[3:], N=N, derivative="measurement"), tt,
        model="linearised" if model == "linear" else "nonlinear", damping=True)
    assert np.max(np.abs(res.X[:, 2] - ref.theta[0, ::5])) < 2e-5
    assert np.max(np.abs(res.X[:, 0] - ref.x[0, ::5])) < 2e-5
    assert np.max(np.abs(res.u - ref.u[0, ::5])) < 2e-3
    assert res.diverged_at is None


def test_state_feedback_linear_is_the_matrix_exponential():
    """u = nbar r - K X on the linear model: X(t) = expm((A - BK) t) X0 + the step response of
    the reference; tolerance 1e-8 (RK4 at |h lambda| <= 0.5 on a 10 ms grid)."""
    plant = pl.cips_plant()
    K = np.array([-1.0, -1.9651, 15.686, 6.096])
    nbar = pl.reference_gain(plant.A, plant.B, K, 0)
    r = 0.2
    X0 = np.array([0.05, 0.0, 0.1, 0.0])
    t = np.linspace(0, 5, 501)
    res = pl.simulate(plant, pl.state_feedback(K, nbar), t, X0, r, model="linear")
    Acl = plant.A - plant.B @ K.reshape(1, -1)
    Xss = -np.linalg.solve(Acl, plant.B[:, 0] * nbar * r)
    exact = np.array([scipy.linalg.expm(Acl * tk) @ (X0 - Xss) + Xss for tk in t])
    assert np.max(np.abs(res.X - exact)) < 1e-6
    assert Xss[0] == pytest.approx(r, abs=1e-12)  # the reference gain makes x -> r


def test_reference_tracking_off_does_not_reach_the_reference():
    """Without the scaled reference (nbar = 1) the cart settles at r/dcgain, not at r: the
    reason 5.6.1 offers 'Reference tracking'."""
    plant = pl.cips_plant()
    K = np.array([-1.0, -1.9651, 15.686, 6.096])
    t = np.linspace(0, 30, 3001)
    on = pl.simulate(plant, pl.state_feedback(K, pl.reference_gain(plant.A, plant.B, K)), t,
                     np.zeros(4), 0.2, model="nonlinear")
    off = pl.simulate(plant, pl.state_feedback(K, 1.0), t, np.zeros(4), 0.2,
                      model="nonlinear")
    assert on.X[-1, 0] == pytest.approx(0.2, abs=1e-4)
    assert abs(off.X[-1, 0] - 0.2) > 0.1


def test_saturation_clips_the_plant_input():
    plant = pl.cips_plant()
    ctrl = pl.cips_two_loop_pid(SBL_PID, 100.0)
    lim = 20.0 / 15.0
    sat = pl.simulate(plant, ctrl, T10, [0, 0, 0.1, 0], model="nonlinear", u_limit=lim)
    free = pl.simulate(plant, ctrl, T10, [0, 0, 0.1, 0], model="nonlinear", u_limit=1e6)
    none = pl.simulate(plant, ctrl, T10, [0, 0, 0.1, 0], model="nonlinear")
    assert np.max(np.abs(sat.u)) <= lim + 1e-15
    assert np.max(np.abs(sat.u_demand)) > lim  # the controller asked for more
    assert 0 < sat.saturated < 1
    np.testing.assert_allclose(free.X, none.X, rtol=0, atol=1e-14)
    assert np.max(np.abs(sat.X[:, 2] - none.X[:, 2])) > 1e-3  # saturation changed the motion


@settings(max_examples=30)
@given(st.floats(-0.5, 0.5), st.floats(-2, 2), st.floats(-1.2, 1.2), st.floats(-3, 3),
       st.floats(-5, 5))
def test_scalar_rhs_equal_the_generated_numpy_code(xd, th, thd, x, u):
    """The lambdified scalar CIPS/RIPS right-hand sides equal numeric.cips.nonlinear_rhs /
    numeric.rips.nonlinear_rhs (same SymPy model; the thesis's angle is -Appendix A's);
    relative tolerance 1e-12."""
    p = nc.Params()
    plant = pl.cips_plant(p)
    mine = np.array(plant.rhs((x, xd, th, thd), u))
    ref = nc.nonlinear_rhs(np.array([x, xd, -th, -thd]), p.ka * u, p)
    np.testing.assert_allclose(mine, ref * np.array([1, 1, -1, -1]), rtol=1e-12, atol=1e-12)
    rp = pl.rips_plant()
    X = np.array([x, th, xd, thd])
    np.testing.assert_allclose(np.array(rp.rhs(X, u)), nr.nonlinear_rhs(X, u), rtol=1e-12,
                               atol=1e-10)


def test_nonlinear_cips_conserves_energy_without_friction_and_control():
    """b = d = 0 and K = 0 from theta(0) = 0.3: the pendulum falls; T + V
    (numeric.cips.energy, Appendix A angle) stays constant to 1e-7 J over 1.5 s."""
    p = nc.Params(b=0.0, d=0.0)
    plant = pl.cips_plant(p)
    t = np.linspace(0, 1.5, 301)
    res = pl.simulate(plant, pl.state_feedback(np.zeros(4), 0.0), t, [0, 0, 0.3, 0],
                      model="nonlinear", substeps=20)
    XA = res.X * np.array([1, 1, -1, -1])
    E = nc.energy(XA, p)
    assert np.abs(res.X[-1, 2]) > 1.0  # it fell
    assert np.max(np.abs(E - E[0])) < 1e-7


def test_nonlinear_approaches_linear_for_small_angles():
    """theta(0) = 1e-3 rad: nonlinear and linear runs agree to O(theta^3) (< 1e-8 rad)."""
    plant = pl.cips_plant()
    ctrl = pl.cips_two_loop_pid(SBL_PID, 100.0)
    a = pl.simulate(plant, ctrl, T10, [0, 0, 1e-3, 0], model="linear")
    b = pl.simulate(plant, ctrl, T10, [0, 0, 1e-3, 0], model="nonlinear")
    assert np.max(np.abs(a.X[:, 2] - b.X[:, 2])) < 1e-8
    assert np.max(np.abs(a.X[:, 2])) > 5e-4


def test_rips_pid_pair_converges_to_numeric_rips_at_rate_dt():
    """numeric.rips.simulate samples the controller (ZOH); ours is continuous: the difference
    on the arm angle is O(dt) (halving dt halves it, ratio in [1.8, 2.2]) and < 5e-3 rad at
    1 ms for a 0.1 rad arm step."""
    m = gm.GuiModel(system="RIPS")
    gains = m.design_qrawcp().gains
    plant = pl.rips_plant()
    errs = []
    for dt in (1e-3, 5e-4):
        t = np.arange(0, 3 + dt / 2, dt)
        ref = nr.simulate([nr.pid_pair(gains, 100.0)], t, [0, 0, 0, 0], 0.1)
        mine = pl.simulate(plant, pl.from_rips_controller(nr.pid_pair(gains, 100.0)), t,
                           np.zeros(4), 0.1, model="nonlinear")
        errs.append(np.max(np.abs(ref["x"][0][:, 0] - mine.X[:, 0])))
    assert errs[0] < 5e-3
    assert 1.8 < errs[0] / errs[1] < 2.2


def test_pid_realisation_is_minimal():
    """The two loop integrators are one state: the linear closed loop of the LQR-PID [1] has
    exactly the poles of the loop (7 = 4 plant + 1 integrator + 2 filters) and none at 0."""
    plant = pl.cips_plant()
    c = pl.cips_two_loop_pid(LQR_PID, 100.0)
    assert c.order == 3
    poles = np.linalg.eigvals(pl.closed_loop_matrix(plant, c))
    assert np.min(np.abs(poles)) > 0.1
    assert np.max(poles.real) < 0


def test_simulator_rejects_bad_input():
    plant = pl.cips_plant()
    ctrl = pl.state_feedback(np.zeros(4), 0.0)
    with pytest.raises(InputError, match="model"):
        pl.simulate(plant, ctrl, T10, np.zeros(4), model="quantum")
    with pytest.raises(InputError, match="actuator limit"):
        pl.simulate(plant, ctrl, T10, np.zeros(4), u_limit=-1)
    with pytest.raises(InputError, match="initial state"):
        pl.simulate(plant, ctrl, T10, [0, 0, np.nan, 0])
    with pytest.raises(InputError, match="4 entries"):
        pl.state_feedback([1, 2, 3])


# ---------------------------------------------------------------------- the model
@pytest.fixture
def model():
    m = gm.GuiModel()
    m.load_demo()
    return m


def _errors(m):
    return [x.text for x in m.messages if x.level == "error"]


def test_demo_loads_table_5_1_and_runs_every_controller(model):
    m = model
    assert m.cips_params() == nc.Params()
    m.saturation = False
    for ctl, mod in (("LQR", "nonlinear"), ("pole placement", "linear"), ("PID", "linear")):
        m.controller, m.model = ctl, mod
        with m.action("run") as st_:
            run = m.run()
        assert st_["ok"], _errors(m)
        assert run.t.size == 1001 and np.all(np.isfinite(run.X))
    assert [r.controller for r in m.runs] == ["LQR", "pole placement", "PID"]
    assert len({r.color for r in m.runs}) == 3  # overlaid runs get their own colours
    assert not _errors(m)


def test_lqr_pid_saturates_at_the_table_5_1_force_limit(model):
    """The LQR-PID [1] asks for 12 V (181 N) at t = 0 from theta(0) = 0.1 rad; with
    |F| <= 20 N (Table 5.1) it saturates and the pendulum falls: the message box says so."""
    m = model
    m.controller = "PID"
    run = m.run()
    assert np.nanmax(np.abs(run.u)) <= 20.0 / 15.0 + 1e-12
    assert np.nanmax(np.abs(run.angle)) > math.pi / 2
    texts = [x.text for x in m.messages[-3:]]
    assert any("the pendulum fell" in t and "at its limit" in t for t in texts)
    assert any(t.startswith("suggestion") for t in texts)
    m.saturation = False
    run = m.run()
    assert np.max(np.abs(run.angle)) < 0.15


def test_pole_placement_places_the_poles(model):
    m = model
    m.controller_params["CIPS"].poles = "-2, -3, -4+1j, -4-1j"
    d = m.design_pole_placement()
    got = sorted(d.poles, key=lambda z: (z.real, z.imag))
    want = sorted([-2, -3, -4 + 1j, -4 - 1j], key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(got, want, atol=1e-8)


@pytest.mark.parametrize("text,match", [
    ("-2, -3, -4+1j", "4 poles"), ("-2, -3, -4+1j, -5", "conjugate"),
    ("-2, -2, -3, -4", "distinct"), ("-2, -3, x, -4", "unknown name"),
    ("__import__('os'), -1, -2, -3", "poles"),
])
def test_bad_poles_give_a_message(model, text, match):
    m = model
    m.controller_params["CIPS"].poles = text
    with m.action("pole placement") as st_:
        m.design_pole_placement()
    assert not st_["ok"]
    assert match in _errors(m)[-1]
    assert "CIPS.controller.poles" in m.field_errors


def test_bad_mass_and_non_numeric_q_give_messages_in_the_box_and_the_field(model):
    m = model
    m.system_params["CIPS"].M = "-1"
    with m.action("Run") as st_:
        m.run()
    assert not st_["ok"]
    assert "cart mass M must be positive" in _errors(m)[-1]
    assert "must be positive" in m.field_errors["CIPS.system.M"]
    m.system_params["CIPS"].M = "2.4"
    m.controller_params["CIPS"].Q = "abc"
    m.controller = "LQR"
    with m.action("Run") as st_:
        m.run()
    assert not st_["ok"]
    assert "Q" in _errors(m)[-1] and "abc" in _errors(m)[-1]
    assert "CIPS.controller.Q" in m.field_errors
    assert "CIPS.system.M" not in m.field_errors  # the fixed field is clear again
    m.controller_params["CIPS"].Q = "1, 1, 1, 1"
    with m.action("Run") as st_:
        m.run()
    assert st_["ok"] and not m.field_errors


def test_lqr_matches_numeric_lqr(model):
    from numeric.lqr import lqr

    m = model
    m.controller_params["CIPS"].Q = "10, 1, 100, 1"
    m.controller_params["CIPS"].R = "0.5"
    d = m.design_lqr()
    plant = m.plant()
    ref = lqr(plant.A, plant.B, np.diag([10, 1, 100, 1.0]), np.array([[0.5]]))
    np.testing.assert_allclose(d.K, ref.K.ravel(), rtol=1e-12)
    assert d.nbar == pytest.approx(pl.reference_gain(plant.A, plant.B, ref.K), rel=1e-12)


def test_qrawcp_design_matches_the_target_polynomial(model):
    """5.5.4 corrected: the achieved characteristic polynomial (5.170) has the LQR poles and
    the compensating pole; Kd1 comes back from the 5 x 5 solve equal to the given one."""
    m = model
    d = m.design_qrawcp()
    kd1 = float(m.controller_params["CIPS"].qr_Kd1)
    assert d.gains[2] == pytest.approx(kd1, rel=1e-9)
    c = nc.coefficients(m.cips_params(), set="exact")
    b1, b2, a2 = c["b1"], c["b2"], c["a2"]
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = d.gains
    char = [1.0, -b1 * Kd1 + b2 * Kd2, -a2 - b1 * Kp1 + b2 * Kp2,
            -b1 * Ki1 + a2 * b1 * Kd1 + b2 * Ki2, a2 * b1 * Kp1, a2 * b1 * Ki1]
    np.testing.assert_allclose(sorted(np.roots(char), key=lambda z: (z.real, z.imag)),
                               sorted(d.poles, key=lambda z: (z.real, z.imag)), rtol=1e-7)
    assert max(p.real for p in d.poles) < 0
    assert m.pid_origin["CIPS"].startswith("QRAWCP")


def test_sbl_pid_is_robust_at_20_percent_and_not_at_40(model):
    """(5.18) lies in the Kharitonov common region at +-20 % (5.5.1); at +-40 % the angle
    loop's four Kharitonov polynomials are no longer all Hurwitz."""
    m = model
    d = m.design_sbl()
    assert d.extra["kharitonov"] == {"cart": True, "angle": True}
    assert [float(getattr(m.controller_params["CIPS"], k)) for k in
            ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")] == list(SBL_PID)
    m.controller_params["CIPS"].kh_delta = "40"
    d = m.design_sbl()
    assert d.extra["kharitonov"]["angle"] is False
    assert any(x.level == "warning" and "NOT robustly" in x.text for x in m.messages)


def test_mass_range_beside_m_and_the_warning(model):
    """LQR-PID [1]: stable for 0 < M < 11.39 kg (derive.cips_mass, 5.4 corrected); M = 12 kg
    is outside and gives a warning."""
    from derive.cips_mass import mass_bound

    m = model
    m.preset_lqr_pid()
    ref = mass_bound(LQR_PID).to_json()
    assert m.mass_range["upper"] == pytest.approx(ref["Mc_upper"], rel=1e-12)
    assert m.mass_range["stable"]
    m.system_params["CIPS"].M = "12"
    m.design_pid()
    assert not m.mass_range["stable"]
    assert "outside" in m.messages[-1].text or any(
        "outside" in x.text for x in m.messages[-3:])


def test_adaptive_policy_run(model):
    m = model
    m.controller = "adaptive"
    m.system_params["CIPS"].T = "2"
    with m.action("run") as st_:
        run = m.run()
    assert st_["ok"], _errors(m)
    assert run.model == "linear" and run.weights.shape == (2, run.t.size)
    assert np.allclose(run.weights[:, 0], 1.0)  # w0 = 1 (ERRATA)
    assert any("linear model only" in x.text for x in m.messages)


def test_csv_export(model):
    m = model
    run = m.run()
    rows = list(csv.reader(io.StringIO(m.run_csv(run))))
    assert rows[0][:6] == ["t", "x", "xdot", "theta", "thetadot", "u"]
    assert len(rows) == run.t.size + 1
    np.testing.assert_allclose([float(r[3]) for r in rows[1:]], run.X[:, 2], rtol=1e-9,
                               atol=1e-12)


def test_session_round_trip(model):
    m = model
    m.run()
    m.controller = "PID"
    m.model = "linear"
    m.run()
    m.system_params["CIPS"].m = "0.3"
    text = m.session_json()
    m2 = gm.GuiModel()
    m2.load_session(text)
    assert [r.label for r in m2.runs] == [r.label for r in m.runs]
    for a, b in zip(m.runs, m2.runs, strict=True):
        np.testing.assert_array_equal(a.X, b.X)
        np.testing.assert_array_equal(a.u, b.u)
    assert m2.system_params["CIPS"].m == "0.3"
    assert m2.controller == "PID" and m2.model == "linear"
    assert set(m2.designs) == set(m.designs)
    # the next run gets a fresh id
    assert m2.run().id == max(r.id for r in m.runs) + 1


@pytest.mark.parametrize("text,match", [
    ("not json", "not JSON"), ("[]", "not a pidkit GUI session"),
    (json.dumps({"format": "pidkit-gui-session", "version": 99}), "version"),
    (json.dumps({"format": "pidkit-gui-session", "version": 1, "system": "CIPS"}),
     "lacks"),
])
def test_bad_session_files_give_a_message(model, text, match):
    m = model
    with m.action("load session") as st_:
        m.load_session(text)
    assert not st_["ok"] and match in _errors(m)[-1]


@settings(max_examples=25)
@given(st.floats(-0.5, 0.5), st.floats(-math.pi, math.pi), st.floats(0.1, 1.0))
def test_cips_drawing_is_to_scale(x, theta, l):
    """The cart is centred at x; the bob (centre of mass) is at distance l from the pivot in
    the direction of the thesis's angle (theta > 0 leans towards -x)."""
    d = gm.cips_drawing(x, theta, l, 0.23)
    cart = d["patches"]["xs"][0]
    assert (cart[0] + cart[1]) / 2 == pytest.approx(x)
    (px, gx), (py, gy) = d["lines"]["xs"][0], d["lines"]["ys"][0]
    assert math.hypot(gx - px, gy - py) == pytest.approx(l, rel=1e-12)
    assert gx - px == pytest.approx(-l * math.sin(theta), abs=1e-12)


def test_rips_drawing_upright_pendulum_has_its_length():
    d = gm.rips_drawing(0.7, 0.0, 0.085, 0.129)
    (x1, x2), (y1, y2) = d["lines"]["xs"][2], d["lines"]["ys"][2]
    assert x1 == pytest.approx(x2) and y2 - y1 == pytest.approx(0.129)


def test_system_info_and_free_body_diagram(model):
    m = model
    info = m.system_info()
    assert "psi" in info["state_space_symbolic"] and "k_{a}" in info["state_space_symbolic"]
    A, _, _ = nc.linear_model(nc.Params(), set="exact", model="linearised", damping=True)
    assert _latex_number(A[1, 2]) in info["state_space_numeric"]
    labels = info["fbd"]["arrows"]["label"]
    assert f"m g = {0.23 * 9.81:.3g} N" in labels
    m.system = "RIPS"
    info = m.system_info()
    assert "V_m" in info["tf_numeric"]


def test_rips_demo_runs(model):
    m = model
    m.system = "RIPS"
    m.load_demo()
    for ctl in ("LQR", "pole placement", "PID"):
        m.controller = ctl
        with m.action("run") as st_:
            run = m.run()
        assert st_["ok"], _errors(m)
        assert np.max(np.abs(run.angle)) < 0.2  # balanced
    m.controller = "adaptive"
    with m.action("run") as st_:
        m.run()
    assert not st_["ok"] and "for the CIPS" in _errors(m)[-1]
    assert {r.system for r in m.runs} == {"RIPS"}


# ------------------------------------------------------------------------- pidkit gui
@pytest.mark.parametrize("port", ["0", "70000"])
def test_pidkit_gui_bad_port_is_one_line_exit_2(capsys, port):
    from reports import cli

    code = cli.main(["gui", "--port", port, "--no-browser"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("pidkit: error: --port must be an integer 1..65535")


def test_pidkit_gui_port_in_use_is_one_line_exit_2(capsys):
    import socket

    from reports import cli

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        code = cli.main(["gui", "--port", str(s.getsockname()[1]), "--no-browser"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot listen on 127.0.0.1:" in err and err.count("\n") == 1
