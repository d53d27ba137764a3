"""Section 3.4 (solar tracker) study: reports/studies/ch3_solar.py.

The design chain is checked against independent computations (python-control ``lqr``, numpy
polynomial products and a direct linear solve of the matched coefficients), the simulation of the
nominal QRAWCP loop against python-control ``forced_response`` where the saturation is inactive,
and the claims file against the study's output (every id both ways).
"""

import copy
import math
from pathlib import Path

import control
import numpy as np
import pytest

from numeric.stepspecs import step_specs
from reports import content
from reports.claims import load_file
from reports.ledger import assess
from reports.studies import ch3_solar as cs
from reports.study import decimate

CLAIMS = Path(cs.__file__).resolve().parents[1] / "claims" / "ch3.toml"
SOLAR_PREFIXES = ("S3.4/", "T3.2/", "T3.3/", "T3.4/", "T3.5/", "T3.6/", "T3.7/")

# Table 3.2 typed again here (independent of the study's dict)
KE, K, KS, RA, LA = 0.001, 1e4, 1.0, 6.25, 1e-3
KT, KB, J, B, N = 0.01125, 0.0125, 1e-6, 1e-6, 1 / 800
A4 = KS * K * KE * KT * N
B1, B2, B3 = LA * J, B * LA + RA * J, RA * B + KT * KB


@pytest.fixture(scope="module")
def output():
    return cs.solar_tracker(cs.SETTINGS).to_dict()


@pytest.fixture(scope="module")
def chain():
    return cs.design_chain()


@pytest.fixture(scope="module")
def sims(chain):
    """The study's batch with the recorded settings (saturated)."""
    return cs.responses(cs.SETTINGS, chain["gains"])


def _lqr_oracle():
    """python-control LQR on (3.73) with B = e3, Q = I, R = 1e-5."""
    A = np.array([[0, 1, 0], [0, 0, 1], [0, -B3 / B1, -B2 / B1]], dtype=float)
    Bm = np.array([[0.0], [0.0], [1.0]])
    Kc, _, E = control.lqr(A, Bm, np.eye(3), 1e-5)
    return np.asarray(Kc).ravel(), np.sort(np.real(E))


# ---------------------------------------------------------------------------- model


def test_plant_coefficients_are_3_72():
    co = cs.coefficients(cs.PARAMS)
    for k, v in {"a4": A4, "b1": B1, "b2": B2, "b3": B3, "b4": 0.0}.items():
        assert co[k] == pytest.approx(v, rel=1e-12)


def test_perturbed_plants_scale_all_but_N():
    """(3.109) with every parameter but N scaled: a4 ~ f^4, b1, b2, b3 ~ f^2, so the monic plant
    keeps b2/b1 and b3/b1 and only its gain a4/b1 scales by f^2."""
    nom = cs.coefficients(cs.PARAMS)
    for f in (0.5, 1.5):
        p = cs.coefficients(cs.perturbed(cs.PARAMS, f))
        assert p["a4"] / p["b1"] == pytest.approx(f**2 * nom["a4"] / nom["b1"], rel=1e-12)
        assert p["b2"] / p["b1"] == pytest.approx(nom["b2"] / nom["b1"], rel=1e-12)
        assert p["b3"] / p["b1"] == pytest.approx(nom["b3"] / nom["b1"], rel=1e-12)
        assert cs.perturbed(cs.PARAMS, f)["N"] == cs.PARAMS["N"]


# ---------------------------------------------------------------------- design chain


def test_lqr_gain_and_poles_match_python_control(chain):
    Kc, E = _lqr_oracle()
    # tolerance: two ARE solvers on the same problem agree to ~1e-10 relative
    np.testing.assert_allclose(chain["K_l"], Kc, rtol=1e-8)
    np.testing.assert_allclose(chain["lqr_poles"], E, rtol=1e-8)


def test_as_printed_lambda4_and_target_polynomial(chain):
    Kc, E = _lqr_oracle()
    pcl = np.real(np.poly(E))  # s^3 + c2 s^2 + c1 s + c0
    lam4 = -(pcl[1] + B2 / B1)  # (3.95) with the printed sign slip
    assert chain["lam4"] == pytest.approx(lam4, rel=1e-9)
    assert chain["lam4_delta"] == pytest.approx(lam4 + 1e4, rel=1e-9)
    target = np.polymul([1.0, -(lam4 + 1e4)], pcl)  # (s - lambda4)(...)
    np.testing.assert_allclose(chain["p"], target[1:], rtol=1e-9)
    # the s^3 coefficient is not matched: residual p1 - b2/b1
    assert chain["residual_s3"] == pytest.approx(target[1] - B2 / B1, rel=1e-9)
    assert chain["residual_s3"] > 2000  # far from matched (about 2518)


def test_gains_solve_the_matched_coefficients(chain):
    """(3.102) from a direct linear solve of s^2, s^1, s^0 of s den + a4 (Kd s^2 + Kp s + Ki)."""
    p = np.asarray(chain["p"])
    g = A4 / B1
    M = np.diag([g, g, g])  # unknowns [Kd, Kp, Ki]
    rhs = np.array([p[1] - B3 / B1, p[2] - 0.0, p[3]])
    Kd, Kp, Ki = np.linalg.solve(M, rhs)
    np.testing.assert_allclose(chain["gains"], (Kp, Ki, Kd), rtol=1e-9)
    # the printed design is stable: roots of the achieved loop polynomial
    achieved = np.array([1.0, B2 / B1, B3 / B1 + g * Kd, g * Kp, g * Ki])
    assert np.all(np.roots(achieved).real < 0)


def test_corrected_lambda4_is_the_exact_s3_match_and_unstable(chain):
    Kc, _ = _lqr_oracle()
    # c2 = b2/b1 + k3, so the exact s^3 match c2 + L = b2/b1 gives lambda4 = -L = k3 > 0
    assert chain["lam4_corrected"] == pytest.approx(Kc[2], rel=1e-8)
    assert chain["lam4_corrected"] > 0
    assert chain["lam4_delta_corrected"] == pytest.approx(Kc[2] + 1e4, rel=1e-8)
    Kp, Ki, Kd = chain["gains_corrected"]
    g = A4 / B1
    achieved = np.array([1.0, B2 / B1, B3 / B1 + g * Kd, g * Kp, g * Ki])
    assert np.max(np.roots(achieved).real) > 0
    assert not chain["corrected"].stable


# -------------------------------------------------------------------------- simulation


def _linear_error_oracle(gains, t):
    """Error of the unsaturated loop, derivative on the measurement, by python-control:
    E = 1 - G (Kp + Ki/s) / (1 + G (Kp + Ki/s + Kd s)) for a unit step."""
    Kp, Ki, Kd = gains
    s = control.tf("s")
    G = control.tf([A4], [B1, B2, B3, 0.0])
    Cpi = Kp + Ki / s
    T = control.minreal(G * Cpi / (1 + G * (Cpi + Kd * s)), verbose=False)
    _, y = control.forced_response(T, t, np.ones_like(t))
    return 1.0 - y


def test_unsaturated_nominal_ise_matches_forced_response(chain):
    st = copy.deepcopy(cs.SETTINGS)
    st["saturation"]["value"] = None
    st["horizon_disturbance"]["value"] = 1.0
    sims = cs.responses(st, chain["gains"])
    t = sims["t"]
    e = sims[("QRAWCP", "nominal", "none")]["e"]
    e_ref = _linear_error_oracle(chain["gains"], t)
    ise, ise_ref = np.trapezoid(e**2, t), np.trapezoid(e_ref**2, t)
    # both discretisations are exact for a step input on the grid: agreement to rounding of the
    # matrix exponentials of a stiff loop (poles up to 3.9e3 1/s); 1e-6 relative is generous
    assert ise == pytest.approx(ise_ref, rel=1e-6)
    np.testing.assert_allclose(e, e_ref, atol=1e-7)


def test_saturation_is_active_in_the_nominal_step(chain, sims):
    t = sims["t"]
    m = t <= 1.0 + 1e-12
    u = sims[("QRAWCP", "nominal", "none")]["u"]
    assert np.max(np.abs(u)) == pytest.approx(50.0)
    e = sims[("QRAWCP", "nominal", "none")]["e"][m]
    e_lin = _linear_error_oracle(chain["gains"], t[m])
    # the +-50 V limit changes the ISE by far more than any tolerance (0.0315 vs 0.0217)
    assert np.trapezoid(e**2, t[m]) > 1.3 * np.trapezoid(e_lin**2, t[m])


def test_disturbance_runs_are_causal(sims):
    """Before t = 2 s the input/output disturbance runs equal the undisturbed run."""
    t = sims["t"]
    before = t < 2.0
    for m in cs.METHODS:
        y0 = sims[(m, "nominal", "none")]["y"][before]
        for dist in ("input", "output"):
            np.testing.assert_allclose(sims[(m, "nominal", dist)]["y"][before], y0,
                                       rtol=0, atol=1e-12)
        assert np.max(np.abs(sims[(m, "nominal", "input")]["y"] - sims[(m, "nominal", "none")]
                             ["y"])) > 1e-6


# --------------------------------------------------------------------------- step specs


def test_reference_step_specs_second_order_oracle():
    """Underdamped 2nd order with unit DC gain: overshoot exp(-zeta pi / sqrt(1 - zeta^2)),
    peak time pi / wd (fine grid: tolerance 1e-4 relative for the peak time, one step)."""
    zeta, wn = 0.3, 2.0
    sysc = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    t = np.linspace(0, 20, 200001)
    _, y = control.step_response(sysc, t)
    sp = cs.reference_step_specs(t, y)
    assert sp["Mp"] == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)),
                                     rel=1e-6)
    assert sp["tp"] == pytest.approx(math.pi / (wn * math.sqrt(1 - zeta**2)), abs=2e-4)


def test_reference_step_specs_agree_with_pidkit_where_conventions_coincide(sims):
    t = sims["t"]
    m = t <= 1.0 + 1e-12
    y = sims[("QRAWCP", "nominal", "none")]["y"][m]
    ours = cs.reference_step_specs(t[m], y)
    ref = step_specs(t[m], y)
    assert ours["Atp"] == pytest.approx(ref["peak"], rel=1e-12)
    assert ours["tp"] == pytest.approx(ref["peak_time"], rel=1e-12)
    assert ours["ess"] == pytest.approx(ref["steady_state_error"], rel=1e-12)
    # y(T) = 1.000114: the band around r and around y(T) differ, the times only slightly
    assert ours["tr"] == pytest.approx(ref["rise_time"], rel=1e-3)
    assert ours["ts"] < ref["settling_time"]
    # M_p relative to r is the overshoot of A_tp over 1; relative to y(T) it is ~0
    assert ours["Mp"] == pytest.approx(ours["Atp"] - 1.0, rel=1e-9)
    assert ref["overshoot"] < 1e-4


def test_unsettled_response_has_no_settling_time():
    t = np.linspace(0, 1, 1001)
    y = 1 - np.exp(-t)  # still 37 % away at the end
    assert math.isnan(cs.reference_step_specs(t, y)["ts"])


# ---------------------------------------------------------------------------- figures


def test_decimate_bounds_points_and_keeps_extremes():
    x = np.linspace(0, 5, 50001)
    y = np.sin(x)
    y[12345] = 40.0  # a one-sample spike
    xs, ys = decimate(x, y)
    assert len(xs) <= cs.MAX_POINTS and len(xs) == len(ys)
    assert max(ys) == 40.0 and min(ys) == pytest.approx(y.min())
    assert xs[0] == 0.0 and xs[-1] == 5.0 and np.all(np.diff(xs) > 0)


def test_study_output_structure(output):
    ids = set(output["values"])
    for tab in output["tables"]:
        for row in tab["rows"]:
            for cell in row:
                if isinstance(cell, dict) and "claim" in cell:
                    assert cell["claim"] in ids
    figs = {f["id"]: f for f in output["figures"]}
    assert set(figs) == {f"Figure 3.{i}" for i in range(7, 13)}
    for f in figs.values():
        for p in f["panels"]:
            for s in p["series"]:
                assert 2 <= len(s["x"]) <= cs.MAX_POINTS and len(s["x"]) == len(s["y"])
    status = {a["id"]: a["status"] for a in output["artifacts"]}
    assert status["Table 3.2"] == "rendered-input"
    assert status["Figure 3.5"] == status["Figure 3.6"] == "not-regenerable"
    for a in ("Table 3.3", "Table 3.4", "Table 3.5", "Table 3.6", "Table 3.7",
              *(f"Figure 3.{i}" for i in range(7, 13))):
        assert status[a] == "regenerated"
    blocks = output["sections"][0]["blocks"]
    formulas = [part for b in blocks for item in b.get("ul", []) for part in item
                if content.is_math(part)]
    assert len(formulas) >= 6 and "Kp = " in content.plain(blocks)
    assert any(f["math"].startswith("K_p = ") for f in formulas)


# ----------------------------------------------------------------------------- claims


def test_claim_ids_match_the_study_both_ways(output):
    claims = [c for c in load_file(CLAIMS, chapter="ch3") if c.id.startswith(SOLAR_PREFIXES)]
    ids = [c.id for c in claims]
    assert len(ids) == len(set(ids))
    assert set(ids) == set(output["values"])


def test_qrawcp_rows_reproduce_with_the_recorded_settings(output):
    """The QRAWCP rows of Tables 3.4, 3.6, 3.7 and the design chain are within the claims'
    stated tolerances (regression guard for the settings; the comparison rows are [35]'s)."""
    claims = {c.id: c for c in load_file(CLAIMS, chapter="ch3")}
    wanted = [i for i in claims if i.startswith(("T3.4/QRAWCP", "T3.6/QRAWCP", "T3.7/QRAWCP",
                                                 "S3.4/"))]
    assert len(wanted) == 6 + 9 + 9 + 33
    bad = {i: output["values"][i]["regenerated"] for i in wanted
           if assess(claims[i], output["values"][i])["status"] != "reproduced"}
    assert not bad
