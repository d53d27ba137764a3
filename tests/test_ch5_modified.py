"""Tests of the Section 5.5.3 study (reports/studies/ch5_modified.py): the modified adaptive
policy for the CIPS, Tables 5.16/5.17, Figures 5.37-5.39, 5.41."""

import copy

import numpy as np
import pytest

from numeric.adaptive import simulate_adaptive_cips
from numeric.cips import simulate_two_loop
from numeric.simulate import PID
from reports.studies import ch5_modified as m

ZERO = PID(0.0, 0.0, 0.0, N=100.0, derivative="measurement")
#: the table cases and the extra figure cases where the modified policy must stay bounded
BOUNDED_CASES = ("nominal", "gain_0.5", "gain_2", "delay_0.02", "gain_0.4", "hardware")
#: the stated bound: |x| < 1 m, |theta| < 1 rad over the horizon, weights inside the guard
X_BOUND, TH_BOUND = 1.0, 1.0


def grid(T, dt=1e-3):
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def small_settings():
    """The study's settings with a 3 s horizon, two noise seeds and coarse psi grids (speed);
    every other setting as in the study."""
    s = copy.deepcopy(m.SETTINGS)
    s["horizon"]["value"] = 3.0
    s["noise"]["value"]["seeds"] = [23341, 1]
    s["psi_grid"]["value"] = {"w_max": 2.0, "n": 41, "map_n": 41}
    return s


@pytest.fixture(scope="module")
def study_out():
    return m.modified_policy(small_settings())


@pytest.fixture(scope="module")
def runs():
    return m.runs(small_settings())  # the study's own cache: shared with study_out


# ------------------------------------------------------------------ the candidate simulator
@pytest.mark.parametrize("policy,alpha,clip,n,tol", [
    ("raw", 0.0, None, 501, 1e-12),
    ("raw", 0.01, None, 150, 1e-9),
    ("raw", 1.0, None, 70, 1e-9),
    ("modified", 0.1, (0.5, 1.5), 501, 1e-5),
])
def test_loop_candidates_equal_public_simulator(policy, alpha, clip, n, tol):
    """With candidate 1 = the cart loop only and candidate 2 = the angle loop only, the
    whole-controller case builder is numeric.adaptive.simulate_adaptive_cips (plus dead zero-PID
    states, so equal to rounding).  The ratio-of-rates law amplifies rounding wherever di/dt
    passes near 0 (measured: the unguarded raw law's two runs part after ~0.08-0.17 s and one of
    them diverges), so the comparison covers the first ``n`` samples: alpha = 0 and the guarded
    modified policy the whole 0.5 s (measured max 2e-15; 9e-8 on x, theta and 3.6e-6 on w), the
    raw law up to before that point (measured 1e-11).  Tolerances absolute on x, theta (size
    0.1) and w (size 1)."""
    C1, C2 = m.pids(m.GAINS["LQR"], 100.0)
    t = grid(0.5)
    a = m.simulate_candidates([(C1, ZERO), (ZERO, C2)], t, policy=policy, alpha=alpha, clip=clip)
    b = simulate_adaptive_cips(C1, C2, t, policy=policy, alpha=alpha, clip=clip)
    assert np.all(np.isfinite(b.y[..., :n]))
    np.testing.assert_allclose(a.y[..., :n], b.y[..., :n], rtol=0, atol=tol)
    np.testing.assert_allclose(a.w[..., :n], b.w[..., :n], rtol=0, atol=tol)


def test_fixed_sum_is_the_two_loop_simulator():
    """alpha = 0 with (LQR, SBL) as candidates = the two-loop PID with the summed gains (same
    filter N, so the sum of the filtered PIDs is the filtered PID of the summed gains) of
    numeric.cips.simulate_two_loop: the adaptive loop is continuous over a sample (weights
    held), so equal to rounding at every dt (asserted 1e-10 relative at 1 ms and 0.5 ms).
    (Issue 10 item 5: until then i was held over each sample and this test pinned that O(dt)
    gap, 1.21 dt.)"""
    cands = [m.pids(m.GAINS["LQR"], 100.0), m.pids(m.GAINS["SBL"], 100.0)]
    g = np.add(m.GAINS["LQR"], m.GAINS["SBL"])
    C1, C2 = m.pids(g, 100.0)
    for dt in (1e-3, 5e-4):
        t = grid(2.0, dt)
        a = m.simulate_candidates(cands, t, alpha=0.0)
        s = simulate_two_loop(C1, C2, t, model="thesis", set="exact", theta0=0.1)
        assert np.abs(a.y[0, 0] - s.x[0]).max() < 1e-10 * np.abs(s.x).max()
        assert np.abs(a.y[0, 1] - s.theta[0]).max() < 1e-10 * np.abs(s.theta).max()


def test_theta0_and_alpha_batch_per_case():
    cands = [m.pids(m.GAINS["LQR"], 100.0), m.pids(m.GAINS["SBL"], 100.0)]
    t = grid(0.2)
    r = m.simulate_candidates(cands, t, theta0=[0.1, 0.2], alpha=[0.0, 0.0])
    np.testing.assert_allclose(r.y[1], 2.0 * r.y[0], rtol=1e-12, atol=1e-15)  # linear, w fixed


# ------------------------------------------------------------------------------- the policies
def test_modified_policy_stays_bounded(runs):
    """Every regenerated case of the modified policy except gain 0.04 (where even the fixed sum
    is unstable, next test): finite, |x| < 1 m, |theta| < 1 rad, weights inside the guard."""
    lo, hi = m.SETTINGS["modified"]["value"]["clip"]
    r = runs["res"]["modified"]
    keys = runs["keys"]
    cases = [k for k in keys if k in BOUNDED_CASES or k.startswith("noise/")]
    assert set(BOUNDED_CASES) <= set(cases)
    for k in cases:
        b = keys.index(k)
        assert np.all(np.isfinite(r.y[b])), k
        assert np.abs(r.y[b, 0]).max() < X_BOUND, k
        assert np.abs(r.y[b, 1]).max() < TH_BOUND, k
        assert lo <= r.w[b].min() and r.w[b].max() <= hi, k
        assert runs["idx"]["modified"][k] is not None


def test_gain_004_is_unstable_even_for_the_fixed_sum(runs):
    """Figure 5.39's printed gain 0.04: the frozen fixed-sum loop has right-half-plane poles
    (so 0.4 is the plausible reading); at 0.4 and 1 it is stable."""
    assert m.frozen_poles(1.0, 1.0, 0.04).real.max() > 0
    assert m.frozen_poles(1.0, 1.0, 0.4).real.max() < 0
    assert m.frozen_poles(1.0, 1.0, 1.0).real.max() < 0


def test_existing_logic_is_an_ensemble_statistic(runs, study_out):
    """The existing logic (raw law, alpha = 1) is rounding-sensitive, so each Table 5.17 cell
    is a statistic over its ensemble (issue 11 item 7), not one run's fate: the cell is the
    median of the index over the bounded runs (inf exactly when every run diverged) and its note
    says how many of how many runs diverge; the ensemble has 2K + 1 = 9 runs per case (K = 1 for
    each noise seed)."""
    s = small_settings()
    ens = runs["ensemble"]
    seeds = s["noise"]["value"]["seeds"]
    assert {c: len(v) for c, v in ens.items()} == {
        c: 3 * len(seeds) if c == "noise" else 9 for c in m.CASES}
    for case in m.CASES:
        for sig in m.SIGNALS:
            for q in m.INDICES:
                vals = [mm["idx"][sig][q] for mm in ens[case] if mm["idx"] is not None]
                v = study_out.values[f"T5.17/{case}/{sig}/{q}"]
                if vals:
                    assert v["regenerated"] == pytest.approx(float(np.median(vals)), rel=1e-12)
                else:
                    assert v["regenerated"] == "inf" and "the index is unbounded" in v["note"]
                nd = len(ens[case]) - len(vals)
                assert f"{nd} of {len(ens[case])} runs" in v["note"]
    for cid, val in study_out.values.items():
        if cid.startswith(("T5.16/", "T5.17/")):
            reg = val["regenerated"]
            assert reg == "inf" or (isinstance(reg, float) and np.isfinite(reg) and reg >= 0)
            if cid.startswith("T5.16/"):
                assert (reg == "inf") == bool(val["note"])


def test_existing_logic_fate_depends_on_rounding():
    """Why the ensemble: the existing logic's runs change fate or index under 1e-12 rad
    changes of theta(0): in some case both fates occur or the bounded runs' ISE spreads by more
    than 1e-6 relative (the fixed loops move by ~1e-11 under such a change).  Even the batch a
    run is computed in matters: the k = 0 member differs from the study's single run of the
    same case (measured 5 % in ISE of x on these settings): the matrix exponential's scaling is
    shared within a batch, which changes the rounding."""
    s = small_settings()
    R = m.runs(s)
    spread = []
    for case in m.CASES:
        st = m.ensemble_cell(R["ensemble"][case], "x", "ISE")
        both = 0 < st["diverged"] < st["n"]
        spread.append(both or (st["diverged"] == 0 and st["max"] > st["min"] * (1 + 1e-6)))
    assert any(spread)


def test_fixed_sum_weights_are_held_at_one(runs):
    assert np.all(runs["res"]["sum"].w == 1.0)


# ------------------------------------------------------------------------- values and tables
def test_every_claim_and_artifact_is_produced(study_out):
    ids = set(study_out.values)
    for tag in ("T5.16", "T5.17"):
        for case in m.CASES:
            for sig in m.SIGNALS:
                for k in m.INDICES:
                    assert f"{tag}/{case}/{sig}/{k}" in ids
    for case in m.CASES:
        assert m.PERCENT_IDS[case] in ids
    assert {"P5.5.3/best-case", "C5.37/psi-positive", "C5.37/stable"} <= ids
    assert len(ids) == 2 * 40 + 5 + 3
    arts = {a["id"]: a["status"] for a in study_out.artifacts}
    assert arts == {"Figure 5.37": "regenerated", "Figure 5.38": "regenerated",
                    "Figure 5.39": "regenerated", "Table 5.16": "regenerated",
                    "Table 5.17": "regenerated", "Figure 5.41": "simulated-counterpart"}
    fig = {f["id"]: f for f in study_out.figures}
    assert "NOT A MEASUREMENT" in fig["Figure 5.41"]["title"]
    # every table row has the printed column count (5 cases x 2 signals + label)
    for t in study_out.tables:
        if t["id"] in ("Table 5.16", "Table 5.17"):
            assert all(len(r) == 11 for r in t["rows"])
            assert any("Fixed sum" in str(r[0]) for r in t["rows"])


def test_percentages_follow_the_formula(study_out):
    """P = 100 ISE_x(T5.16)/ISE_x(T5.17) of the regenerated cells (0 where T5.17 is inf)."""
    v = study_out.values
    for case in m.CASES:
        mod = v[f"T5.16/{case}/x/ISE"]["regenerated"]
        ext = v[f"T5.17/{case}/x/ISE"]["regenerated"]
        p = v[m.PERCENT_IDS[case]]["regenerated"]
        if ext == "inf":
            assert p == 0.0
        else:
            assert p == pytest.approx(100.0 * mod / ext, rel=1e-12)
    assert m.percentage(1.0, 2.0) == 50.0
    assert m.percentage(1.0, np.inf) == 0.0
    assert m.percentage(np.inf, 1.0) == np.inf


def test_psi_claims_say_psi_is_not_sufficient(study_out):
    """On (0, 1]^2 the frozen loop is not stable everywhere although the thesis says so."""
    assert study_out.values["C5.37/stable"]["regenerated"] == "false"
    tab = {t["id"]: t for t in study_out.tables}["Figure 5.37 stability"]
    rows = {r[0]: r[1] for r in tab["rows"]}
    assert rows["printed δ's (5.163) = derived polynomial"] == "yes"
    assert rows["ψ > 0 but unstable"]["value"] > 0
    n = rows["grid points in (0, 1]^2"]["value"]
    assert rows["Routh verdict = numeric-roots verdict"]["value"] == n


def test_guard_box_is_routh_stable_and_matches_poles():
    lo, hi = m.SETTINGS["modified"]["value"]["clip"]
    assert m.stable_box(lo, hi, n=21)
    for w in ((lo, lo), (lo, hi), (hi, lo), (hi, hi)):
        assert m.frozen_poles(*w).real.max() < 0
    assert not m.stable_box(0.05, hi, n=21)


def test_noise_stats_and_cells():
    idx = {"noise/1": {"x": {k: 1.0 for k in m.INDICES}, "theta": {k: 2.0 for k in m.INDICES}},
           "noise/2": {"x": {k: 3.0 for k in m.INDICES}, "theta": {k: 4.0 for k in m.INDICES}}}
    s = m.noise_stats(idx, [1, 2])
    assert s["x"]["ISE"] == {"mean": 2.0, "min": 1.0, "max": 3.0}
    assert m.table_cell(idx, "noise", "theta", "IAE", [1, 2]) == 3.0
    idx["noise/2"] = None
    assert m.noise_stats(idx, [1, 2]) is None
    assert m.table_cell(idx, "noise", "x", "ISE", [1, 2]) == np.inf


@pytest.mark.slow
def test_t517_diagnoses_agree_with_the_ensemble():
    """The diagnoses of Table 5.17 (reports/claims/ch5.toml) say what the study's ensemble (its
    own settings, 10 s) shows: 'lies inside' exactly where the printed value is within [min,
    max] of the bounded runs, 'lies outside' where it is not and some run is bounded, 'Every
    run of the ensemble diverges' exactly where all do, 'both fates occur' exactly where some
    but not all do.  Rewritten by ``scripts/ensemble_diagnoses.py`` after a simulator change."""
    from pathlib import Path

    from reports.claims import load_file

    R = m.runs({k: dict(v) for k, v in m.SETTINGS.items()})
    path = Path(__file__).resolve().parents[1] / "reports" / "claims" / "ch5.toml"
    claims = {c.id: c for c in load_file(path, chapter="ch5") if c.id.startswith("T5.17/")}
    assert len(claims) == len(m.CASES) * len(m.SIGNALS) * len(m.INDICES)
    for cid, c in claims.items():
        _t, case, sig, q = cid.split("/")
        st = m.ensemble_cell(R["ensemble"][case], sig, q)
        inside = st["min"] <= c.value <= st["max"]
        assert ("lies inside the range of the bounded runs" in c.diagnosis) == inside, (cid, st)
        assert ("lies outside" in c.diagnosis) == (not inside and st["diverged"] < st["n"]), cid
        assert ("Every run of the ensemble diverges" in c.diagnosis) == \
            (st["diverged"] == st["n"]), cid
        assert ("both fates occur" in c.diagnosis) == (0 < st["diverged"] < st["n"]), cid
        assert c.quantity == "index"
