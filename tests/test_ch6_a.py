"""Chapter 6 part A: the comparison controllers (numeric.lfc_comparison) and the studies of
Sections 6.3-6.4.1.2 (reports/studies/ch6_models.py, ch6_qrawcp.py).

Tolerances: exact-vs-exact simulators 1e-9 of the peak (two exact discretisations of the same
linear loop); fitted indices 1e-3 relative (the fit's stopping rule is an rms log-residual of
1e-3); printed gains 1e-4 relative (five printed figures); printed G3 coefficients half a unit of
the last printed digit.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.errors import InputError
from numeric import lfc
from numeric import lfc_comparison as lc
from numeric.simulate import PID

CLAIMS_DIR = Path(__file__).resolve().parents[1] / "reports" / "claims"
T = np.linspace(0.0, 30.0, 6001)


# --- numeric.lfc_comparison --------------------------------------------------------------------

@pytest.mark.parametrize("model,gains", [("nonreheat", (6.5208, 8.7649, 3.1385)),
                                         ("nonreheat", (0.4, 0.6, 0.2)),
                                         ("reheat", (27.9082, 19.1910, 14.3941)),
                                         ("reheat", (3.0, 1.2, 0.8))])
def test_load_response_matches_simulate_lfc(model, gains):
    p = lfc.nominal(model)
    mine = lc.load_response(p, gains, T, model=model)
    ref = lfc.simulate_lfc(model, p, PID(*gains), T).df[0, 0]
    assert np.max(np.abs(mine - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_load_response_nonuniform_grid_equals_uniform():
    p = lc.area("nonreheat")
    t = np.sort(np.concatenate([T, [1.0001, 2.5003, 17.77]]))
    a = lc.load_response(p, (1.0, 1.0, 0.2), t)
    b = lc.load_response(p, (1.0, 1.0, 0.2), T)
    assert np.allclose(np.interp(T, t, a), b, atol=1e-7 * np.max(np.abs(b)))


@settings(max_examples=15, deadline=None)
@given(kp=st.floats(0.2, 5.0), ki=st.floats(0.2, 5.0), kd=st.floats(0.05, 1.0),
       amp=st.floats(0.001, 0.1))
def test_load_response_linear_in_load_and_returns_to_zero(kp, ki, kd, amp):
    p = lc.area("nonreheat")
    try:
        y1 = lc.load_response(p, (kp, ki, kd), T, load=0.01)
    except InputError:  # an unstable combination is refused, never simulated
        return
    ya = lc.load_response(p, (kp, ki, kd), T, load=amp)
    assert np.allclose(ya, y1 * amp / 0.01, rtol=1e-10, atol=1e-15)
    assert np.all(y1[T < 1.0] == 0.0)
    assert np.all(y1[(T > 1.0) & (T < 1.05)] < 0.0)  # a load increase lowers the frequency


def test_unstable_gains_are_refused():
    with pytest.raises(InputError):
        lc.load_response(lc.area("nonreheat"), (-5.0, 1.0, 0.0), T)


def test_infer_gains_recovers_known_pid():
    p = lc.area("nonreheat")
    true = (1.1, 1.7, 0.3)
    v = lc.load_indices(p, true)
    printed = [v[k] / lc.INDEX_SCALE[k] for k in lc.INDICES]
    g, fit = lc.infer_gains(p, printed)
    assert fit["rms_log_residual"] < 1e-3
    for k in lc.INDICES:
        assert fit["regenerated"][k] == pytest.approx(v[k], rel=3e-3)
    assert np.allclose(g, true, rtol=5e-2)


def test_gainset_origin_is_checked():
    with pytest.raises(InputError):
        lc.GainSet("tan", "nonreheat", 1.0, 1.0, 1.0, origin="published", basis="")


def test_comparison_gains_are_inferred_and_fit_their_column():
    gs = lc.comparison_gains("nonreheat")
    assert set(gs) == {"tan", "padhan_majhi", "anwar_pan", "saxena_hote"}
    for method, g in gs.items():
        assert g.origin == "inferred"
        assert g.to_json()["origin"] == "inferred"
        _, _, printed = lc.INFERENCE_BASIS[("nonreheat", method)]
        v = lc.load_indices(lc.area("nonreheat"), g.gains)
        for k, pv in zip(lc.INDICES, printed, strict=True):
            assert v[k] == pytest.approx(pv * lc.INDEX_SCALE[k], rel=3e-3)
    with pytest.raises(InputError):
        lc.comparison_gains("newengland")


# --- the studies -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def models_out():
    from reports.studies import ch6_models
    return ch6_models.models_study(ch6_models.SETTINGS)


@pytest.fixture(scope="module")
def qrawcp_out():
    from reports.studies import ch6_qrawcp
    return ch6_qrawcp.qrawcp_lfc_study(ch6_qrawcp.SETTINGS)


def test_models_worst_case_g3_nonreheat(models_out):
    printed = (151.0, 10.19, 1.906, 1.62)
    for k, p in enumerate(printed):
        assert models_out.values[f"S6.4.1.2/case1/G3/s{k}"]["regenerated"] == pytest.approx(
            p, abs=5e-3)


def test_models_equation_verdicts(models_out):
    rows = {r[0]: r[3] for r in next(t for t in models_out.tables
                                     if t["id"] == "Model equations")["rows"]}
    assert rows["(6.2)"] == "yes" and rows["(6.15)"] == "yes" and rows["(6.7)"] == "yes"
    assert rows["(6.13) b0"] == "NO" and rows["(6.14)"] == "NO" and rows["(6.4)"] == "NO"


def test_qrawcp_gains(qrawcp_out):
    """The printed gains come back from the nominal design with the Q inferred from them: an
    agreement by fitting (basis fitted, the fitted parameter named), not a reproduction."""
    v = qrawcp_out.values
    for name, p in zip(("Kp", "Ki", "Kd"), (6.5208, 8.7649, 3.1385), strict=True):
        rec = v[f"S6.4.1.1/gains/{name}"]
        assert rec["regenerated"] == pytest.approx(p, rel=1e-4)
        assert rec["basis"] == "fitted" and "Q = diag(100, 100, 1000)" in rec["basis_note"]
        # the worst-case G3 design (what 6.4.1.2 says) does not give them
        assert abs(v[f"S6.4.1.2/case1/gains/{name}"]["regenerated"] / p - 1.0) > 0.5
        assert v[f"S6.4.1.2/case1/gains/{name}"]["basis"] == "fitted"
        assert v[f"S6.4.1.2/case2/gains/{name}"]["basis"] is None  # reheat: Q not fitted to it


def test_two_area_echoes_come_from_the_simulated_system(qrawcp_out):
    from reports.studies import ch6_qrawcp as q
    v = qrawcp_out.values
    p = q.two_area_plant()
    assert v["S6.4.1.1/case3/T12"]["regenerated"] == p.ties[0][2] == q.TIE_COEFFICIENT
    assert v["S6.4.1.1/case3/B"]["regenerated"] == p.areas[0].B == 0.425
    assert v["S6.4.1.1/case3/load"]["regenerated"] == q.TWO_AREA_LOADS[0]
    assert all(v[f"S6.4.1.1/case3/{k}"]["basis"] == "input" for k in ("T12", "B", "load"))


def test_qrawcp_fitted_cells_are_downstream_and_others_not(qrawcp_out):
    v = qrawcp_out.values
    assert v["T6.4/1a/tan/nominal/ISE"]["downstream"]
    assert v["T6.4/1a/tan/nominal/ISE"]["basis"] == "fitted"
    assert not v["T6.4/1a/tan/upper/ISE"]["downstream"]
    assert v["T6.4/1a/tan/upper/ISE"]["basis"] is None
    assert not v["T6.4/1a/proposed/nominal/ISE"]["downstream"]
    # the proposed controller's -50 % IAE regenerates (printed 12.73e-4)
    assert v["T6.4/1a/proposed/lower/IAE"]["regenerated"] == pytest.approx(12.73e-4, rel=1e-2)


def test_qrawcp_origin_column_in_every_index_table(qrawcp_out):
    for t in qrawcp_out.tables:
        if t["id"].startswith("Table 6."):
            assert t["columns"][2] == "Origin"
            for row in t["rows"]:
                assert row[2] == ("inferred" if "Proposed" not in row[1] else
                                  "QRAWCP (printed gains)")


def test_two_area_tie_setting_reason():
    """The setting's reason: with T12 = 0.545 in (6.6) the proposed PID on the ACE diverges,
    with 2 pi T12 = 0.545 it does not."""
    from reports.studies import ch6_qrawcp as q
    base = lfc.nominal("two_area")
    c = PID(6.5208, 8.7649, 3.1385)
    res = {}
    for tie in (0.545, q.TIE_COEFFICIENT):
        p = lfc.MultiArea(base.areas, ((0, 1, tie),))
        r = lfc.simulate_lfc("two_area", p, (c, c), T, load=(0.01, 0.01), t_load=(1.0, 15.0))
        res[tie] = np.max(np.abs(r.df[0, 0, -200:]))
    assert res[0.545] > 1.0
    assert res[q.TIE_COEFFICIENT] < 1e-4


def test_claims_match_study_values(models_out, qrawcp_out):
    """Every value the two studies give has a claim.  Before the lead's merge: the staging file
    holds exactly these claims, each with its own tolerance (no [defaults]); after it, ch6.toml
    holds (at least) them."""
    ours = set(models_out.values) | set(qrawcp_out.values)
    staging = CLAIMS_DIR / "_ch6_a.toml"
    if staging.exists():
        data = tomllib.loads(staging.read_text())
        assert "defaults" not in data
        ids = [c["id"] for c in data["claim"]]
        assert len(ids) == len(set(ids))
        assert all("tolerance" in c for c in data["claim"])
        assert set(ids) == ours
    else:
        data = tomllib.loads((CLAIMS_DIR / "ch6.toml").read_text())
        assert ours <= {c["id"] for c in data["claim"]}


def test_reheat_uncertainty_keeps_reheat_parameters(qrawcp_out):
    from reports.studies import ch6_qrawcp as q
    p0, lo = lfc.nominal("reheat"), q.plant_case("reheat", "lower")
    assert lo.K_P == pytest.approx(0.5 * p0.K_P) and lo.R == pytest.approx(0.5 * p0.R)
    assert lo.T_R == p0.T_R and lo.c == p0.c
    # with it, the inferred reheat PIDs (fitted to the nominal column only) regenerate the
    # printed -50 % and +50 % columns: an out-of-sample check (printed x1e-6, rel 1e-2)
    v = qrawcp_out.values
    for cid, printed in (("T6.5/2a/tan/lower/ISE", 39.30), ("T6.5/2a/anwar_pan/upper/ITSE", 16.50),
                         ("T6.5/2a/padhan_majhi/upper/ISE", 39.20)):
        assert not v[cid]["downstream"]
        assert v[cid]["regenerated"] == pytest.approx(printed * 1e-6, rel=1e-2)


def test_note_2_intervals_are_thirty_percent_not_fifty():
    """Note 2 prints 1/T_t in [2.564, 4.762] 'for -50 %/+50 %': that is +-30 % (0.3 / 0.7 and
    0.3 / 1.3); the stated +-50 % gives [2.222, 6.667].  1/T_p's bounds are the +-50 % ones."""
    from numeric import lfc
    from reports.studies import ch6_models as m

    p = lfc.nominal("nonreheat")
    f = m.NOTE_2["inv_Tt"][0]
    lo30, hi30 = m.note_2_interval(f, p, 0.3)
    assert abs(lo30 - 1 / 0.39) < 1e-12 and abs(hi30 - 1 / 0.21) < 1e-12
    assert m.note_2_interval(f, p, 0.5) == pytest.approx((1 / 0.45, 1 / 0.15), rel=1e-12)
    assert m.note_2_interval(m.NOTE_2["inv_Tp"][0], p, 0.5) == pytest.approx((1 / 30, 0.1))
