"""Chapter 6 part B: Appendix C data, the New England study pieces (worst case, exact QRAWCP
inverse, Case 4 simulation) and the adaptive-LFC pieces (reference form of the load, fixed sum,
the law table).  The full studies are built by the pipeline; here only fast pieces run."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from numeric import lfc
from numeric import lfc_design as ld
from numeric.adaptive import simulate_adaptive
from numeric.infer_weights import design_with_rule
from numeric.simulate import PID
from reports.studies import ch6_adaptive as ad
from reports.studies import ch6_newengland as ne

# comparison PIDs of the order numeric.lfc_comparison infers (literal here: the inference is
# slow; these tests check the plumbing, not the gains)
C1 = (0.24, 0.64, 0.18)
C2 = (1.66, 2.69, 0.18)


# ------------------------------------------------------------------------ Appendix C
def _rows(name):
    with open(ne.DATA / name, newline="") as f:
        return list(csv.reader(f))


def test_appendix_c_row_counts_and_header_units():
    bus, line = _rows("bus_data.csv"), _rows("line_data.csv")
    assert len(bus) == 1 + 39  # Table C.1 prints 39 buses
    assert len(line) == 1 + 39  # Table C.2 prints 39 lines (the text says 46)
    assert all(len(r) == 11 for r in bus) and all(len(r) == 8 for r in line)
    assert "(p.u.)" in bus[0][1] and "(kV)" in bus[0][10] and "(p.u.)" in line[0][4]


@pytest.mark.parametrize("row, col, value", [
    (2, 2, 11.04), (2, 1, 10.0), (3, 1, 6.5), (7, 1, 5.6), (9, 1, 8.3), (1, 6, -1.5),
    (14, 4, 1.84), (32, 4, 0.88), (39, 7, 0.979)])
def test_bus_data_spot_values(row, col, value):
    data = ne.appendix_c()["bus"]
    r = data[row - 1]
    assert r[0] == row
    assert r[col] == pytest.approx(value, abs=0)


@pytest.mark.parametrize("row, cells", [
    (1, (39, 30, 0.0007, 0.0138, 0.0, 1, 5.0)), (23, (26, 29, 0.0057, 0.0625, 1.029, 0, 3.0)),
    (32, (19, 2, 0.0010, 0.0250, 1.2, 0, 4.0)), (39, (34, 14, 0.0008, 0.0129, 0.1382, 0, 2.5))])
def test_line_data_spot_values(row, cells):
    r = ne.appendix_c()["line"][row - 1]
    assert r[0] == row
    assert tuple(r[1:]) == pytest.approx(cells, abs=0)


def test_network_facts():
    f = ne.network_facts(ne.appendix_c())
    assert (f["buses"], f["generators"], f["non_generator_buses"], f["lines"]) == (39, 10, 29, 39)
    assert f["generator_buses"] == list(range(1, 11))
    assert f["loaded_buses"] == 19 and f["transformers"] == 12
    assert f["components"] > 1  # as printed the network is not connected
    assert 11 in f["outside_main_component"] and 13 in f["outside_main_component"]
    assert not (f["tie_1_39"] and f["tie_3_4"])


def test_table_6_7_p_op_matches_table_c1():
    bus = {r[0]: r for r in ne.appendix_c()["bus"]}
    printed = {"G3": 6.50, "G7": 5.60, "G9": 8.30}  # Table 6.7
    for name, b in ne.AREA_BUS.items():
        assert bus[b][1] == pytest.approx(printed[name], abs=1e-12)


# -------------------------------------------------------------------- worst case and gains
def test_worst_case_g3_needs_h_36():
    from numeric.worst_case import worst_case
    printed = [34.0, 55.2, 21.04, 3.24]
    assert worst_case("newengland", box=ne._box(36.0)).g3 == pytest.approx(printed, rel=1e-12)
    g = worst_case("newengland").g3  # printed box H in [26, 34]
    assert g[:3] == pytest.approx(printed[:3], rel=1e-12)
    assert g[3] == pytest.approx(2 * 34 * 0.15 * 0.3, rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(0.05, 50.0), min_size=3, max_size=3))
def test_lqr_inverse_recovers_diagonal_q(q):
    """Forward rule-kn design with a diagonal Q, then the exact inverse: one real candidate L
    has a Hurwitz c(s) and exactly that Q (1e-6 relative: polynomial root finding)."""
    num, den = ld.lfc_plant("newengland", worst=True)
    d = design_with_rule(num, den, q, 1.0, "kn")
    cands = [c for c in ne.lqr_inverse(num, den, (d.Kp, d.Ki, d.Kd), "kn")
             if c["diagonal_q_exists"]]
    assert any(np.allclose(c["q"], q, rtol=1e-6, atol=1e-9) for c in cands)


def test_lqr_inverse_full_rule_roundtrip():
    """Rule 'full' (all four coefficients matched) on an LQR cubic times (s + L)."""
    num, den = ld.lfc_plant("newengland", worst=True)
    a = np.asarray(den) / den[0]
    from numeric.lqr import canonical_form, lqr
    A, B = canonical_form(a)
    q = [3.0, 0.7, 0.2]
    K = lqr(A, B, np.diag(q), np.array([[1.0]])).K.ravel()
    c = [1.0, a[1] + K[2], a[2] + K[1], a[3] + K[0]]
    L = a[1] - c[1]  # the s^3 coefficient of the loop is a2: L = -k3 < 0 (ERRATA)
    assert L < 0
    target = np.polymul(c, [1.0, L])
    b0 = num[0] / den[0]
    kd, kp, ki = (target[2] - a[2]) / b0, (target[3] - a[3]) / b0, target[4] / b0
    hits = [r for r in ne.lqr_inverse(num, den, (kp, ki, kd), "full")
            if abs(r["L"] - L) < 1e-8]
    assert hits and np.allclose(hits[0]["q"], q, rtol=1e-8)


def test_printed_newengland_gains_need_nondiagonal_q_on_the_nominal_plant():
    gains = ld.PRINTED_GAINS["newengland"]
    for box in (ne._box(36.0), None):
        num, den = ld.lfc_plant("newengland", worst=True, box=box)
        for rule in ("kn", "full"):
            assert not any(c["kalman_ok"] for c in ne.lqr_inverse(num, den, gains, rule))
    area1 = lfc.nominal("newengland").areas[0]
    num, den = ld.lfc_plant("newengland", area1)
    found = [c for c in ne.lqr_inverse(num, den, gains, "kn") if c["kalman_ok"]]
    assert found and not any(c["diagonal_q_exists"] for c in found)
    Q = np.asarray(found[0]["Q"])
    assert np.all(np.linalg.eigvalsh(Q) >= -1e-9)  # positive semi-definite
    assert ne.kn_gains(num, den, Q) == pytest.approx(gains, rel=1e-9)


def test_kn_gains_matches_design_with_rule():
    num, den = ld.lfc_plant("newengland", worst=True)
    d = design_with_rule(num, den, [2.0, 3.0, 0.5], 1.0, "kn")
    assert ne.kn_gains(num, den, np.diag([2.0, 3.0, 0.5])) == pytest.approx(
        (d.Kp, d.Ki, d.Kd), rel=1e-9)


# ------------------------------------------------------------------------- Case 4
@pytest.fixture(scope="module")
def case4():
    return ne.simulate_case4(dict(ne.SETTINGS))


def test_case4_loads_and_shapes(case4):
    nl = case4["nonlinear"]
    assert nl.settings["load"] == list(ne.LOADS) and nl.settings["t_load"] == list(ne.LOAD_TIMES)
    assert nl.df.shape == (1, 3, case4["t"].size) and nl.ptie.shape == nl.df.shape
    # no area moves before its load step... area 2's frequency moves at 1 s through the ties,
    # but nothing moves before the first step
    assert np.all(nl.df[0][:, case4["t"] < 1.0] == 0.0)
    # the net tie-line powers of the three areas sum to zero (lossless ties)
    assert np.max(np.abs(nl.ptie[0].sum(axis=0))) < 1e-12


def test_case4_indices_magnitude(case4):
    """Area 1's ISE with the printed gains has Table 6.8's magnitude (0.21e-6), within 10 %
    (tie lines and GDB model assumed, see the study's settings)."""
    idx = ne._idx(case4["t"], case4["nonlinear"].df[0])
    assert idx["ISE"][0] == pytest.approx(0.21e-6, rel=0.10)
    lin = ne._idx(case4["t"], case4["linear"].df[0])
    assert np.all(lin["ISE"] < idx["ISE"])  # the dead band's describing function costs


# --------------------------------------------------------------------- adaptive pieces
def _setup(dt, horizon, f=1.0):
    p = lfc.nominal("nonreheat").scaled(f) if f != 1.0 else lfc.nominal("nonreheat")
    t = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)
    dfd = lfc.simulate_lfc("nonreheat", p, PID(0.0, 0.0, 0.0), t).df[0, 0]
    return p, t, lfc.loop_plant("nonreheat", p), dfd


def test_reference_form_of_the_load_matches_the_load_path():
    """alpha = 0, one candidate: the reference r = -Δf_d reproduces the continuous load path
    -G_P/(1 + G_G G_T G_P (1/R + C)) (numeric.lfc.simulate_lfc with the same filtered PID) to
    O(dt^2): simulate_adaptive's loop is continuous and takes r linear between its samples
    (measured 9.8e-7 and 2.5e-7 of the peak at dt = 1 and 0.5 ms): < 1e-5 of the peak, and
    halving dt quarters the error (ratio within [3.5, 4.5]).  (Issue 10 item 5: the mixed
    output was held over a sample until then, and this test pinned that O(dt).)"""
    err = {}
    for dt in (1e-3, 5e-4):
        p, t, loop, dfd = _setup(dt, 3.0)
        pid = PID(*C2, N=100.0)
        a = simulate_adaptive(loop, [pid], t, alpha=0.0, reference=-dfd)
        ref = lfc.simulate_lfc("nonreheat", p, pid, t).df[0, 0]
        err[dt] = np.max(np.abs(-a.e[0] - ref)) / np.max(np.abs(ref))
    assert err[1e-3] < 1e-5
    assert 3.5 < err[1e-3] / err[5e-4] < 4.5


def test_fixed_sum_is_the_summed_pid_and_alpha_one_hardly_acts():
    """alpha = 0 with both candidates at weight 1 is the loop of the summed PID (to rounding).
    With alpha = 1 (the implied rate) the weights move (max |w - 1| measured 0.047 over the run)
    but the adaptation hardly acts, the study's finding (S6.4.2, fixed-sum baseline): its error
    stays within 5 % of the distance between the fixed sum and the better single candidate,
    both in the peak difference (measured 3.2 %) and in ISE (measured 0.8 %).  (Until issue 10
    item 5 the output was held over a sample and the weights moved < 1 %; the continuous loop
    is more sensitive where di/dt passes near 0, so a bound on the weights alone was a property
    of the held model.)"""
    p, t, loop, dfd = _setup(1e-3, 8.0)
    c1, c2 = PID(*C1, N=100.0), PID(*C2, N=100.0)
    both = PID(*np.add(C1, C2), N=100.0)
    r = simulate_adaptive([loop] * 5, [[c1, c2], [c1, c2], [both, both], [c1, c1], [c2, c2]], t,
                          alpha=np.array([0.0, 1.0, 0.0, 0.0, 0.0]),
                          w0=np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 0.0], [1.0, 0.0],
                                       [1.0, 0.0]]), reference=-dfd)
    e_sum, e_ad = r.e[0], r.e[1]
    assert np.max(np.abs(e_sum - r.e[2])) < 1e-12  # linear: the same loop (Δf ~ 1e-3 Hz)
    assert np.all(r.discarded == 0) and np.all(np.isfinite(r.e))
    w = r.w[1]
    assert 1e-3 < np.max(np.abs(w - 1.0)) < 0.1  # the weights do move, by a few per cent

    def ise(x):
        return float(np.trapezoid(x ** 2, t))
    best = min((3, 4), key=lambda b: ise(r.e[b]))
    gap_peak = np.max(np.abs(r.e[best] - e_sum))
    assert np.max(np.abs(e_ad - e_sum)) < 0.05 * gap_peak
    assert abs(ise(e_ad) - ise(e_sum)) < 0.05 * abs(ise(r.e[best]) - ise(e_sum))


def test_law_table_and_635_coefficients():
    from reports.study import StudyOutput
    out = StudyOutput()
    ad._law(out)
    law = next(tb for tb in out.tables if tb["id"] == "S6.4.2 law")
    verdict = {r[0]: r[2] for r in law["rows"]}
    assert verdict["(6.39)"] == "holds" and verdict["(6.35)"] == "does not hold"
    coef = {r[0]: (r[1]["value"], r[2]["value"]) for r in next(
        tb for tb in out.tables if tb["id"] == "S6.4.2 (6.35)")["rows"]}
    sig = 0.08 * 0.3 * 20.0
    assert coef["K"][0] == pytest.approx(coef["K"][1], rel=1e-12)
    assert coef["b1"][1] == pytest.approx(coef["b1"][0] / sig, rel=1e-12)
    assert coef["b2"][1] == pytest.approx(coef["b2"][0] / sig, rel=1e-12)
    assert coef["b0"][1] == pytest.approx((1 + 120 / 2.4) / sig, rel=1e-12)


def test_newengland_study_parts_emit_consistent_values():
    """Inputs, Appendix C and the worst-case/gains part of the study: every table cell that
    names a claim names a value the study emits; G3 and the gains are as computed above."""
    from reports.study import StudyOutput
    out = StudyOutput()
    s = dict(ne.SETTINGS)
    ne._inputs(out, s)
    ne._appendix(out)
    ne._worst_and_gains(out, s)
    for tb in out.tables:
        for row in tb["rows"]:
            for cell in row:
                if isinstance(cell, dict) and "claim" in cell:
                    assert cell["claim"] in out.values
    v = out.values
    assert v["S6.4.1.3/G3/c3"]["regenerated"] == pytest.approx(3.06, rel=1e-12)
    assert v["S6.4.1.3/G3/c3"]["corrected"] == pytest.approx(3.24, rel=1e-12)
    assert v["S6.4.1.3/G3/c0"]["corrected"] is None
    assert v["S6.4.1.3/gains/from-worst-case-G3"]["regenerated"] == "false"
    assert v["SC/lines"]["regenerated"] == 39 and v["SC/load-buses"]["regenerated"] == 29
    d = ld.qrawcp_lfc("newengland", q=[1.0, 1.0, 1.0], worst=True, box=ne._box(36.0))
    assert v["S6.4.1.3/gains/Kp"]["regenerated"] == pytest.approx(d.Kp, rel=1e-12)


def test_figure_6_20_is_regenerated_with_the_weight_panel():
    """Case 3 (two areas): Figure 6.20 is declared regenerated (no longer not-regenerable),
    has the Δf1, Δf2, ΔP_tie and weight panels, and the Case 3 table has the adaptive,
    fixed-sum and single-candidate rows (literal gains: the plumbing, not the inference;
    8 s horizon for speed)."""
    from numeric.lfc_comparison import GainSet
    from reports.study import StudyOutput

    gains = {"anwar_pan": GainSet("anwar_pan", "nonreheat", *C2, origin="inferred",
                                  basis="test"),
             "padhan_majhi": GainSet("padhan_majhi", "nonreheat", *C1, origin="inferred",
                                     basis="test")}
    s = dict(ad.SETTINGS, horizon={"value": 8.0, "reason": "test"})
    out = StudyOutput()
    ad._case3(out, s, gains)
    assert {"id": "Figure 6.20", "status": "regenerated", "reason": ""} in out.artifacts
    assert not any(a["status"] == "not-regenerable" for a in out.artifacts)
    fig = next(f for f in out.figures if f["id"] == "Figure 6.20")
    titles = [p["title"] for p in fig["panels"]]
    assert titles == ["(a) Δf1", "(b) Δf2", "(c) tie-line power", "(d) weights"]
    wpanel = fig["panels"][3]
    labels = [sr["label"] for sr in wpanel["series"]]
    assert any(lb.startswith("w1 Anwar & Pan") for lb in labels)
    assert any(lb.startswith("w2 Padhan & Majhi") for lb in labels)
    for sr in fig["panels"][0]["series"]:
        assert np.all(np.isfinite(sr["y"]))
    assert any("(inferred)" in sr["label"] for sr in fig["panels"][0]["series"])
    tb = next(t for t in out.tables if t["id"] == "S6.4.2 Case 3")
    rows = {r[0]: r[1:] for r in tb["rows"]}
    fixed = rows["Fixed sum (alpha = 0)"]
    assert [c["value"] for c in fixed[-2:]] == [1.0, 1.0]
    alone = [rows[k] for k in rows if "(inferred)" in k]
    assert len(alone) == 2
    # the fixed sum beats each candidate alone on area 1's ISE here (more gain, linear loop)
    assert all(fixed[0]["value"] < a[0]["value"] for a in alone)
    assert not out.values  # the thesis prints no numbers for Case 3: no claims
