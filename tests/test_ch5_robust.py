"""Section 5.5.1 study (Kharitonov + SBL for the perturbed CIPS): reports/studies/ch5_robust.py.

The interval bounds are checked against the physical coefficient range over the box, Table 5.6
against an independent numpy construction of the thesis's combination, the true loop against the
closed-loop poles of numeric.cips, the common SBL region against root counting, the linear
simulation against scipy's solve_ivp on an independently built closed loop, and the claims file
against the study's output (every id both ways, no undiagnosed difference).
"""

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from numeric import cips
from numeric.indices import performance_indices
from reports import cips_loops
from reports.claims import load_file
from reports.ledger import assess
from reports.studies import ch5_robust as cr

CLAIMS = Path(cr.__file__).resolve().parents[1] / "claims" / "ch5.toml"
PREFIXES = ("T5.5/", "Eq5.112/", "S5.5.1/", "T5.6/", "S5.5.1.4/", "T5.7/", "T5.8/", "T5.9/",
            "T5.10/", "T5.11/")
# Table 5.1 typed again (independent of the study)
M0, m0, L0, J0, G, KA = 2.4, 0.23, 0.4, 0.099, 9.81, 15.0
SBL = (6.9964, 0.2, 5.0, 50.3294, 5.0, 10.0)


@pytest.fixture(scope="module")
def output():
    return cr.perturbed_cips(cr.SETTINGS).to_dict()


@pytest.fixture(scope="module")
def claims():
    return [c for c in load_file(CLAIMS) if c.id.startswith(PREFIXES)]


# --- bounds -----------------------------------------------------------------------------


def test_printed_bounds_need_delta_J_20_percent():
    b = cr.interval_bounds(0.2, 0.2)
    assert b["x2"] == pytest.approx(0.10229, abs=5e-6)
    assert b["y3"] == pytest.approx(13.25589, abs=5e-6)
    b0 = cr.interval_bounds(0.2, 0.0)  # without delta_J the printed x2, y2, x3, y3 fail
    assert abs(b0["x2"] - 0.10229) > 1e-3 and abs(b0["y3"] - 13.25589) > 1e-1


@given(st.tuples(*[st.floats(-1.0, 1.0)] * 4))
def test_interval_bounds_contain_the_physical_range(u):
    """Every parameter set in the box has b1, b2, a3 (approximated set, numeric.cips) inside the
    bounds (5.79), (5.82) x alpha: the interval over-bounds the family."""
    p = [v * (1 + 0.2 * x) for v, x in zip((M0, m0, L0, J0), u, strict=True)]
    c = cips.coefficients(cips.table_5_1().replace(Mc=p[0], m=p[1], l=p[2], J=p[3]),
                          set="approximated")
    sb = cr.scaled_bounds(0.2, 0.2)
    eps = 1e-12
    assert sb["x1"] - eps <= c["b1"] <= sb["y1"] + eps
    assert sb["x2"] - eps <= c["b2"] <= sb["y2"] + eps
    assert sb["x3"] - eps <= c["a2"] <= sb["y3"] + eps


def test_b2_interval_is_strictly_wider_than_the_family():
    """(5.82) bounds each occurrence on its own: the vertices of the box do not reach x2, y2."""
    vals = []
    for s in itertools.product((-1, 1), repeat=4):
        p = [v * (1 + 0.2 * x) for v, x in zip((M0, m0, L0, J0), s, strict=True)]
        vals.append(KA * p[1] * p[2] / ((p[3] + p[1] * p[2] ** 2) * (p[0] + p[1])))
    sb = cr.scaled_bounds(0.2, 0.2)
    assert sb["x2"] < min(vals) and max(vals) < sb["y2"]


# --- Table 5.6 --------------------------------------------------------------------------


def _thesis16_independent(b: dict, g=SBL) -> list[np.ndarray]:
    """(D1 D2 - N1 D2 + N2 D1)/s typed from (5.80), (5.83), numpy only (highest first)."""
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = g
    x1, y1, x2, y2, x3, y3 = (b[k] for k in ("x1", "y1", "x2", "y2", "x3", "y3"))
    KX = [(x1 * Ki1, x1 * Kp1, y1 * Kd1), (x1 * Ki1, y1 * Kp1, y1 * Kd1),
          (y1 * Ki1, x1 * Kp1, x1 * Kd1), (y1 * Ki1, y1 * Kp1, x1 * Kd1)]
    KT = [(x2 * Ki2, x2 * Kp2 - y3, y2 * Kd2), (x2 * Ki2, y2 * Kp2 - x3, y2 * Kd2),
          (y2 * Ki2, x2 * Kp2 - y3, x2 * Kd2), (y2 * Ki2, y2 * Kp2 - x3, x2 * Kd2)]
    out = []
    for (N1, B1, A1), (N2, B2, A2) in itertools.product(KX, KT):
        D1, D2 = np.array([1.0, A1, B1]), np.array([1.0, A2, B2])
        out.append(np.polyadd(np.polymul([1.0, 0.0], np.polymul(D1, D2)),
                              np.polyadd(-N1 * D2, N2 * D1)))
    return out


@pytest.mark.parametrize("frac", [0.1, 0.2])
def test_sixteen_match_independent_construction(frac):
    b = cr.scaled_bounds(frac, frac)
    rows = cr.sixteen(b)
    for r, ref in zip(rows, _thesis16_independent(b), strict=True):
        np.testing.assert_allclose(r["coeffs"], ref, rtol=1e-12)
        np.testing.assert_allclose(np.sort_complex(r["roots"]), np.sort_complex(np.roots(ref)),
                                   rtol=1e-9)
    assert [r["eq"] for r in rows] == [f"(5.{k})" for k in range(115, 131)]


def test_sixteen_at_20_percent_four_unstable_with_negative_constant():
    rows = cr.sixteen(cr.scaled_bounds(0.2, 0.2))
    bad = [r for r in rows if r["remark"] != "Stable"]
    assert [r["pair"][1] for r in bad] == [2, 2, 2, 2]
    assert all(r["coeffs"][-1] < 0 for r in bad)


def test_sorted_roots_print_order():
    r = cr.sorted_roots(np.poly([-1.0, -3.0, -2 + 1j, -2 - 1j]))
    np.testing.assert_allclose(r, [-3.0, -2 + 1j, -2 - 1j, -1.0], atol=1e-9)


# --- the true loop over the box -----------------------------------------------------------


def test_true_polynomial_roots_are_closed_loop_poles():
    params = {"M": 2.1, "m": 0.2, "L": 0.45, "J": 0.11}
    roots = np.roots(cr.true_polynomial(params, SBL))
    P = cips.table_5_1().replace(Mc=2.1, m=0.2, l=0.45, J=0.11)
    C1, C2 = cips_loops.pids(SBL, None)
    poles = cips.closed_loop_poles(C1, C2, P, model="thesis", set="approximated")[0]
    for z in roots:
        assert np.min(np.abs(poles - z)) < 1e-6 * max(1.0, abs(z))


def test_true_box_finds_the_negative_s4_corners():
    """Independent reason for the instability: at (M-, m-, L-, J+) the s^4 coefficient
    -b1 Kd1 + b2 Kd2 of (5.16) is negative, so the box check must report that corner."""
    M, m, L, J = M0 * 0.8, m0 * 0.8, L0 * 0.8, J0 * 1.2
    b1 = KA / (M + m)
    b2 = KA * m * L / ((J + m * L * L) * (M + m))
    assert -b1 * SBL[2] + b2 * SBL[5] < 0
    res = cr.true_box(SBL, 0.2, 256, 7)
    assert "---+" in res["unstable_corners"] and not res["result"].stable
    assert cr.true_box(SBL, 0.1, 256, 7)["result"].stable


# --- SBL regions ------------------------------------------------------------------------


@pytest.mark.parametrize("loop", ["cart", "angle"])
def test_common_region_points_stabilise_all_four(loop):
    res = cr.kharitonov_sbl(cr.scaled_bounds(0.2, 0.2), loop, resolution=81)
    reg = res["region"]
    assert res["in_common"] and all(res["in_each"])
    kp, ki = np.meshgrid(reg.kp_axis[2:-2:7], reg.ki_axis[2:-2:7])
    inside = reg.contains(kp, ki)
    dk = np.diff(reg.kp_axis[:2])[0] * 2
    di = np.diff(reg.ki_axis[:2])[0] * 2
    checked = 0
    for a, b, ins in zip(kp.ravel(), ki.ravel(), inside.ravel(), strict=True):
        # skip points within two grid steps of the boundary (outline accuracy ~ one step)
        near = [reg.contains(a + da, b + db) != ins for da in (-dk, dk) for db in (-di, di)]
        if any(near):
            continue
        stable = all(np.all(np.roots(lp.evaluate(a, b)).real < 0) for lp in res["loops"])
        assert stable == bool(ins)
        checked += 1
    assert checked > 20


def test_nominal_sbl_cart_boundary_is_the_printed_line():
    nom = cr.nominal_sbl()
    b1 = nom["coefficients"]["b1"]
    reg = nom["cart"][5.0]
    ok = np.isfinite(reg.kp) & (reg.w > 0)
    np.testing.assert_allclose(reg.kp[ok], reg.w[ok] ** 2 / b1, rtol=1e-9)  # (5.138)
    np.testing.assert_allclose(reg.ki[ok], 5.0 * reg.w[ok] ** 2, rtol=1e-9)  # (5.137)


# --- simulation -------------------------------------------------------------------------


def test_linear_simulation_against_solve_ivp():
    """SBL-PID, nominal, exact linear plant, N = 100 on the measurement, filter started at y(0),
    theta(0) = 0.1: indices from an independently typed closed loop integrated by solve_ivp."""
    sig, psi = J0 + m0 * L0**2, J0 * (M0 + m0) + M0 * m0 * L0**2
    b1, b2, a2, k = KA * sig / psi, KA * m0 * L0 / psi, m0 * G * L0 * (M0 + m0) / psi, \
        m0**2 * L0**2 * G / psi
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = SBL
    N = 100.0

    def f(_, z):
        x, xd, th, thd, ix, ith, fx, fth = z
        u = (Kp1 * x + Ki1 * ix + Kd1 * N * (x - fx)) \
            - (Kp2 * th + Ki2 * ith + Kd2 * N * (th - fth))
        return [xd, b1 * u + k * th, thd, a2 * th + b2 * u, x, th, N * (x - fx), N * (th - fth)]

    t = np.linspace(0, 10, 10001)
    sol = solve_ivp(f, (0, 10), [0, 0, 0.1, 0, 0, 0, 0, 0.1], t_eval=t, rtol=1e-10, atol=1e-12,
                    method="DOP853")
    ref = performance_indices(t, -sol.y[0])["ISE"], performance_indices(t, -sol.y[2])["ITAE"]
    run = cips_loops.simulate([{"gains": SBL, "case": "nominal", "N": N}], t, model="linearised",
                      set="exact", damping=False, theta0=0.1)[0]
    got = cr.indices_of(t, run["x"], run["theta"])
    assert got["x"]["ISE"] == pytest.approx(ref[0], rel=1e-6)
    assert got["theta"]["ITAE"] == pytest.approx(ref[1], rel=1e-6)


# --- the study and its claims -------------------------------------------------------------


def test_claim_ids_both_ways(output, claims):
    produced = {k for k in output["values"] if k.startswith(PREFIXES)}
    assert produced == {c.id for c in claims}


def test_no_undiagnosed_claim(output, claims):
    bad = [c.id for c in claims
           if assess(c, output["values"].get(c.id))["status"] == "differs-undiagnosed"]
    assert bad == []


def test_table_5_6_reproduces_with_10_percent(output, claims):
    t56 = [c for c in claims if c.id.startswith("T5.6/")]
    status = {c.id: assess(c, output["values"][c.id])["status"] for c in t56}
    wrong = {k: v for k, v in status.items() if v != "reproduced"}
    assert set(wrong) == {"T5.6/r09/c1", "T5.6/r11/c3"}  # the two printing slips (diagnosed)
    assert len(status) == 16 * 11 + 2 * len(cr.PRINTED_COMPLEX)  # complex pairs: re + im


def test_thesis_verdict_disagrees_with_true_loop(output):
    v = output["values"]
    assert v["S5.5.1.4/verdict/true_box"]["regenerated"] == "Unstable"
    assert v["S5.5.1.4/verdict/thesis16_pm20"]["regenerated"] == "Unstable"


def test_artifacts(output):
    status = {a["id"]: a["status"] for a in output["artifacts"]}
    assert status["Table 5.11"] == status["Figure 5.21"] == "simulated-counterpart"
    # the adaptive sections 5.5.2-5.5.3 are the studies ch5_adaptive / ch5_modified
    assert not any(f"Figure 5.{n}" in status for n in (24, 31, 37, 41))
    assert not any(f"Table 5.{n}" in status for n in range(12, 18))
    for a in ("Table 5.5", "Table 5.6", "Table 5.7", "Table 5.8", "Table 5.9", "Table 5.10",
              "Figure 5.14", "Figure 5.15", "Figure 5.16", "Figure 5.17", "Figure 5.18",
              "Figure 5.19", "Figure 5.22"):
        assert status[a] == "regenerated"
    assert {f["id"] for f in output["figures"]} >= {"Figure 5.14", "Figure 5.22", "Figure 5.21"}
    assert "SIMULATED" in next(f for f in output["figures"] if f["id"] == "Figure 5.21")["title"]
