"""Section 5.5.2 study (reports/studies/ch5_adaptive.py): the blended two-design CIPS loop, the
fixed-sum baseline, the ensemble of the rounding-sensitive raw law, divergence reporting, the
tables/artifacts of the study.  Short horizons keep the file fast; only the slow test at the end
(the study's own ensemble against the claims' diagnoses) reads the claims file."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy

from numeric import cips
from numeric.sbl import boundary
from reports import content
from reports.cips_loops import pids
from reports.studies import ch5_adaptive as m

ARTIFACTS_552 = {"Table 5.12", "Table 5.13", "Table 5.14", "Table 5.15",
                 *(f"Figure 5.{k}" for k in range(24, 32)),
                 *(f"Figure 5.{k}" for k in range(33, 37))}


def grid(T, dt=1e-3):
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def _short(**over):
    s = {k: dict(v) for k, v in m.SETTINGS.items()}
    s["horizon"]["value"] = 2.0
    s["noise"]["value"] = dict(s["noise"]["value"], seeds=[23341, 1])
    s["ensemble"]["value"] = dict(s["ensemble"]["value"], k_max=1, k_max_dist=1)
    hw = dict(s["hardware_counterpart"]["value"])
    hw.update(horizon=3.0, push={"times": [1.0, 2.0], "amplitude": 2.0, "width": 0.1})
    s["hardware_counterpart"]["value"] = hw
    for k, v in over.items():
        s[k]["value"] = v
    return s


@pytest.fixture(scope="module")
def output():
    return m.adaptive_cips(_short())


# ------------------------------------------------------------------ the blended loop itself
def test_alpha_zero_is_the_two_loop_pid_with_weighted_gains():
    """alpha = 0 holds the weights: the blend is one two-loop PID with gains w1 LQR + w2 SBL
    (w = (1, 1): the fixed-sum baseline; (1, 0), (0, 1): each candidate alone).  The adaptive
    loop is continuous over a sample (weights held), so it equals
    numeric.cips.simulate_two_loop to rounding at every dt (asserted 1e-10 relative at 2 ms and
    1 ms).  (Issue 10 item 5: until then the mixed output was held over a sample and this
    test pinned that O(dt) gap, ~1.0-1.2 dt.)"""
    W = np.array([(1.0, 1.0), (1.0, 0.0), (0.0, 1.0)])
    cs = [pids(m.summed_gains(w), 100.0) for w in W]
    for dt in (2e-3, 1e-3):
        t = grid(3.0, dt)
        a = m.run_blend(t, alpha=0.0, w0=W)
        r = cips.simulate_two_loop([c[0] for c in cs], [c[1] for c in cs], t, params=m.params(),
                                   model="linearised", set="exact", damping=False, theta0=0.1)
        assert np.all(a.w == W[:, :, None])  # weights held bitwise
        assert np.all(np.abs(a.y[:, 0] - r.x).max(axis=1)
                      < 1e-10 * np.abs(r.x).max(axis=1))
        assert np.all(np.abs(a.y[:, 1] - r.theta).max(axis=1)
                      < 1e-10 * np.abs(r.theta).max(axis=1))


def test_grouping_per_design_is_exact():
    """Summing each design's two PID rows is exact: two designs with w = (1, 1) equal one
    'design' with the summed gains (linearity; rel/abs 1e-9), and the candidate outputs u_n
    add up to the mixed signal i at w = (1, 1) (abs 1e-9)."""
    t = grid(1.0)
    two = m.run_blend(t, alpha=0.0, w0=[1.0, 1.0])
    one = m.run_blend(t, alpha=0.0, w0=[1.0], designs=(m.summed_gains(),))
    np.testing.assert_allclose(two.y, one.y, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(two.u.sum(axis=1), two.i, rtol=0, atol=1e-9)
    assert two.u.shape == (1, 2, t.size)


def test_adaptive_run_moves_weights_from_the_fixed_sum():
    t = grid(0.5)
    a = m.run_blend(t, alpha=1.0, w0=[1.0, 1.0])
    w = a.w[0]
    assert np.all(w[:, 0] == 1.0) and np.any(np.abs(w[:, -1] - 1.0) > 1e-6)
    # the update is the ratio-of-rates rule with e_inst = x^2 + theta^2 (cost (2, 2)):
    # dropping the x term changes the weights
    b = m.run_blend(t, alpha=1.0, w0=[1.0, 1.0], cost=(0.0, 2.0))
    assert not np.allclose(a.w, b.w)


# ------------------------------------------------------ the raw law: rounding-sensitive
def _ens(horizon, cases, seeds=(23341, 1), k_max=4, k_max_dist=1):
    s = _short()
    s["horizon"]["value"] = horizon
    s["noise"]["value"] = dict(s["noise"]["value"], seeds=list(seeds))
    s["ensemble"]["value"] = dict(s["ensemble"]["value"], cases=list(cases), k_max=k_max,
                                  k_max_dist=k_max_dist)
    return s


@pytest.fixture(scope="module")
def dist_ensemble():
    """The raw law with disturbance over the study's 8 seeds, θ(0) + k 1e-12 rad, k = -1..1,
    1 s (a causal simulation: its first second is the first second of the 10 s runs)."""
    s = _ens(1.0, ("dist",), seeds=m.SETTINGS["noise"]["value"]["seeds"])
    return s, m.run_ensemble(s)


def test_raw_law_fate_is_rounding_sensitive(dist_ensemble):
    """The property behind Tables 5.12's cells: under perturbations of θ(0) far below any
    physical meaning (1e-12 rad) and over noise seeds, some runs of the raw law diverge and some
    stay bounded (0 < fraction < 1); and within one seed the perturbation alone flips the fate
    (rounding, not the disturbance).  A single run's fate is not a property of the law."""
    s, ens = dist_ensemble
    members = ens[("proposed", "dist")]
    st = m.ensemble_stats(members, "theta", "ISE")
    assert st["n"] == 8 * 3 and 0 < st["fraction"] < 1
    fates = {}
    for mem in members:
        fates.setdefault(mem["seed"], set()).add(mem["idx"] is None)
    assert any(f == {True, False} for f in fates.values())
    for mem in members:  # a diverged run has no index, and its diagnosis says when
        assert (mem["idx"] is None) == bool(mem["run"]) and mem["peak_i"] > 0
        if mem["idx"] is None:
            assert "diverged" in mem["run"] and "t = " in mem["run"] and mem["peak_i"] == math.inf
    assert [mem["theta0"] - 0.1 for mem in members[:3]] == pytest.approx([-1e-12, 0, 1e-12],
                                                                         abs=1e-17)


def test_ensemble_is_reproducible():
    """Same settings, same seeds: the same members bit for bit (fates, indices, peaks)."""
    s = _ens(0.5, ("dist", "gain0.5"), k_max=1)
    a, b = m.run_ensemble(s), m.run_ensemble(s)
    assert a.keys() == b.keys()
    for key in a:
        for x, y in zip(a[key], b[key], strict=True):
            assert (x["seed"], x["k"], x["theta0"], x["idx"], x["peak_i"], x["run"]) == \
                (y["seed"], y["k"], y["theta0"], y["idx"], y["peak_i"], y["run"])
    assert m.ensemble_plan(s)[:3] == [("proposed", "dist", 23341, -1),
                                      ("proposed", "dist", 23341, 0),
                                      ("proposed", "dist", 23341, 1)]


def test_fixed_loop_is_not_rounding_sensitive_and_the_raw_law_is():
    """alpha = 0 (LQR-PID alone, Table 5.13) is a fixed linear loop: θ(0) + 4e-12 rad moves its
    indices by ~1e-10 relative (2 dθ/θ; asserted < 1e-8).  The raw law's bounded runs over the
    same perturbations spread far wider (asserted > 1e-3 relative)."""
    s = _ens(2.0, ("nodist",))
    ens = m.run_ensemble(s)
    runs = m.run_cases(s, cases=("nodist",), variants=("LQR",))
    assert m.check_change(s, ens, runs, "nodist") < 1e-8
    st = m.ensemble_stats(ens[("proposed", "nodist")], "theta", "ISE")
    assert st["n"] == 9 and st["max"] > st["min"] * (1 + 1e-3)


def test_ensemble_stats_and_note():
    def mem(v, k=0, seed=None):
        return {"seed": seed, "k": k, "theta0": 0.1, "peak_i": 1.0 if v else math.inf,
                "idx": None if v is None else {sig: {q: v for q in m.INDICES}
                                               for sig in m.SIGNALS},
                "run": "" if v is not None else "run diverged: at t = 1 s"}

    st = m.ensemble_stats([mem(1.0, -1), mem(None, 0), mem(4.0, 1), mem(2.0, 2)], "x", "ISE")
    assert st == {"n": 4, "diverged": 1, "fraction": 0.25, "min": 1.0, "median": 2.0,
                  "max": 4.0}
    s = _short()
    note = m.ensemble_note(s, [mem(1.0, -1), mem(None, 0), mem(3.0, 1)], "x", "ISE")
    assert note.startswith("the raw law is rounding-sensitive: both fates occur; ")
    assert "1 of 3 runs" in note and "k = -1..1" in note and "in [1, 3] (median 2" in note
    none = m.ensemble_stats([mem(None, 0), mem(None, 1)], "x", "ISE")
    assert none["fraction"] == 1.0 and none["median"] == math.inf == none["min"]
    note = m.ensemble_note(s, [mem(None, 0, 5), mem(None, 1, 5)], "x", "ISE")
    assert "2 of 2 runs (seeds [5]" in note and "unbounded (k = 0: run diverged" in note
    assert "rounding-sensitive" not in note  # one fate only: not claimed
    runs = {("ensemble", "c"): [mem(1.0, -1), mem(None, 0), mem(4.0, 1)],
            ("proposed", "c"): mem(None)}
    assert m.cell(runs, "proposed", "c", "x", "ISE") == 2.5  # the median, not the k = 0 run


def test_divergence_message_with_bounded_weights():
    """A guarded run can diverge with bounded weights: the diagnosis says so (no |w| claim)."""
    t = grid(1.0)
    x = np.where(t > 0.5, 2 * m.DIVERGED, 0.0)
    run = {"t": t, "x": x, "theta": 0 * t, "w": np.full((2, t.size), 0.5), "diverged_at": -1,
           "discarded": 0}
    msg = m.divergence(run)
    assert "weights stayed in [0.5, 0.5]" in msg and "t = 0.501 s" in msg


def test_indices_of_run_none_for_nonfinite_and_large():
    t = grid(1.0)
    y = np.zeros((2, t.size))
    assert m.indices_of_run(t, y)["x"]["ISE"] == 0.0
    y[0, -1] = np.nan
    assert m.indices_of_run(t, y) is None
    y[0, -1] = 2 * m.DIVERGED
    assert m.indices_of_run(t, y) is None


def test_seed_stats_and_baseline_share_arithmetic():
    def run(v):
        return {"idx": None if v is None else {sig: {q: v for q in m.INDICES}
                                               for sig in m.SIGNALS}}

    st = m.seed_stats([run(1.0), run(3.0)])
    assert st[("x", "ISE")] == {"mean": 2.0, "min": 1.0, "max": 3.0} and st["diverged"] == 0
    st = m.seed_stats([run(1.0), run(None)])
    assert st[("x", "ISE")]["mean"] == math.inf and st["diverged"] == 1
    runs = {("LQR", "c"): run(4.0), ("SBL", "c"): run(5.0), ("sum", "c"): run(3.0),
            ("proposed", "c"): run(2.0), ("guarded", "c"): run(None)}
    b = m.baseline_share(runs, "c", "x", "ISE")
    assert b["best"] == 4.0 and b["share/proposed"] == pytest.approx(0.5, rel=1e-12)
    assert b["share/guarded"] is None


# --------------------------------------------------------------------------- candidates
def test_sbl_formulas_put_a_root_on_the_imaginary_axis():
    """(5.137)/(5.138), (5.145)/(5.146) as re-derived: at Kp, Ki from the formulas the loop
    polynomials (5.133)/(5.141) vanish at s = jω (numeric, abs 1e-9), and agree with
    numeric.sbl.boundary for the same Kd (rel 1e-9)."""
    f = m.sbl_formulas()
    w, b1, b2, a3 = sympy.symbols("w b1 b2 a3", positive=True)
    kd1, kd2 = sympy.symbols("Kd1 Kd2", real=True)
    vals = {w: 1.7, b1: 5.703, b2: 3.864, a3: 6.646, kd1: 5.0, kd2: 10.0}
    ki1, kp1 = (float(sympy.sympify(f[k], locals={"w": w, "b1": b1, "Kd1": kd1}).subs(vals))
                for k in ("Eq5.137/Ki1", "Eq5.138/Kp1"))
    ki2, kp2 = (float(sympy.sympify(f[k], locals={"w": w, "b2": b2, "a3": a3, "Kd2": kd2})
                      .subs(vals)) for k in ("Eq5.145/Ki2", "Eq5.146/Kp2"))
    s = 1j * 1.7
    assert abs(s**3 + 5.703 * (5.0 * s**2 + kp1 * s + ki1)) < 1e-9
    assert abs(s**3 + 3.864 * 10.0 * s**2 + (3.864 * kp2 - 6.646) * s + 3.864 * ki2) < 1e-9
    kp, ki = boundary([5.703], [1.0, 0.0, 0.0], kd=5.0, w=np.array([1.7]))
    assert kp[0] == pytest.approx(kp1, rel=1e-9) and ki[0] == pytest.approx(ki1, rel=1e-9)
    kp, ki = boundary([3.864], [1.0, 0.0, -6.646], kd=10.0, w=np.array([1.7]))
    assert kp[0] == pytest.approx(kp2, rel=1e-9) and ki[0] == pytest.approx(ki2, rel=1e-9)


def test_candidate_checks_and_guard_box():
    chk = m.candidate_checks((0.5, 2.0))
    assert chk["cart_stable"] and chk["angle_stable"]
    assert chk["max_re/LQR"] < 0 and chk["max_re/SBL"] < 0 and chk["max_re/sum"] < 0
    assert chk["max_re/guard_box"] < 0
    # a box reaching w = (0, 0) (no control: the open-loop unstable pendulum) is not stable
    assert m.guard_box_max_re((0.0, 1.0), n=2) > 0


# ------------------------------------------------------------------------------- the study
def test_tables_have_every_case_and_index(output):
    v = output.values
    for tag in ("T5.12", "T5.13", "T5.14"):
        ids = {f"{tag}/{c}/{sig}/{q}" for c in m.CASES for sig in m.SIGNALS for q in m.INDICES}
        assert ids <= set(v)
        for cid in ids:
            r = v[cid]["regenerated"]
            assert r == "inf" or (isinstance(r, float) and r >= 0)  # diverged -> "inf"
            if r == "inf":
                assert "diverged" in v[cid]["note"]
    ids15 = {f"T5.15/{k}/{sig}/{q}" for k in ("proposed", "LQR", "SBL") for sig in m.SIGNALS
             for q in m.INDICES}
    assert ids15 <= set(v)
    assert all("not a measurement" in v[c]["note"] for c in ids15)
    tabs = {t["id"]: t for t in output.tables}
    t512 = tabs["Table 5.12"]
    labels = [r[0] for r in t512["rows"]]
    assert labels[:4] == list(m.INDICES)
    assert any(lab.startswith(m.LABELS["sum"]) for lab in labels)  # fixed-sum baseline rows
    assert any(lab.startswith(m.LABELS["guarded"]) for lab in labels)
    assert len(t512["columns"]) == 1 + 2 * len(m.CASES)
    assert all(len(r) == len(t512["columns"]) for r in t512["rows"])
    for tid in ("Table 5.13", "Table 5.14"):
        assert any(r[0].startswith(m.LABELS["sum"]) for r in tabs[tid]["rows"])


def test_disturbance_cell_is_the_seed_mean(output):
    """The disturbance cell of the LQR table is the mean of the per-seed indices."""
    s = _short()
    runs = m.run_cases(s, cases=("dist",), variants=("LQR",))
    per = [r["idx"]["x"]["ISE"] for r in runs[("LQR", "dist")]]
    assert len(per) == 2 and per[0] != per[1]
    assert output.values["T5.13/dist/x/ISE"]["regenerated"] == pytest.approx(np.mean(per),
                                                                              rel=1e-12)


def test_artifacts_declared(output):
    st = {a["id"]: a["status"] for a in output.artifacts}
    assert ARTIFACTS_552 <= set(st)
    assert "Figure 5.32" not in st  # a photo: automatic
    for a in ("Table 5.15", "Figure 5.33", "Figure 5.34", "Figure 5.35", "Figure 5.36"):
        assert st[a] == "simulated-counterpart"
    figs = {f["id"]: f for f in output.figures}
    for a in ("Figure 5.33", "Figure 5.34", "Figure 5.35", "Figure 5.36"):
        assert "not a measurement" in figs[a]["title"]
    # the time-response figures carry a weight panel with both weights of the adaptive run
    wpanel = figs["Figure 5.24"]["panels"][-1]
    assert wpanel["ylabel"] == "w" and any(se["label"].startswith("w1") for se in
                                           wpanel["series"])
    assert any(se["label"].startswith("w2") for se in wpanel["series"])


def test_baseline_section_and_text_claims(output):
    titles = [sec["title"] for sec in output.sections]
    assert any("Fixed-sum baseline" in t for t in titles)
    text = content.plain(next(sec["blocks"] for sec in output.sections
                              if "Fixed-sum" in sec["title"]))
    for c in m.FIG_CASES:
        assert m.CASE_LABELS[c] in text
    assert output.values["S5.5.2.4/case3/LQR/gain0.4"]["regenerated"] in ("stable", "unstable")
    assert output.values["S5.5.2.4/case1/peak-u-within-LQR"]["regenerated"] in ("true", "false")
    # candidate gains are inputs: no number is passed off as regenerated
    for name in ("Kp1", "Ki2"):
        assert output.values[f"S5.5.2.2/SBL/{name}"]["regenerated"] is None
        assert output.values[f"S5.5.2.2/LQR/{name}"]["note"]


def test_raw_cells_are_the_ensemble_medians(output):
    """Table 5.12's cells are the medians over the bounded runs of the study's ensemble (the same
    settings give the same ensemble), with the fate counts in the note; the ensemble table has a
    row per case, signal and index; Table 5.13's notes carry the fixed-loop check."""
    s = _short()
    ens = m.run_ensemble(s)
    v = output.values
    for c in m.CASES:
        members = ens[("proposed", c)]
        for sig in m.SIGNALS:
            for q in m.INDICES:
                rec = v[f"T5.12/{c}/{sig}/{q}"]
                med = m.ensemble_stats(members, sig, q)["median"]
                assert rec["regenerated"] == ("inf" if med == math.inf else med)
                assert rec["note"].startswith(("ensemble of the raw law", "the raw law is "))
                assert f"of {len(members)} runs" in rec["note"]
                assert "ensemble" in rec["settings"]
                assert "not rounding-sensitive" in v[f"T5.13/{c}/{sig}/{q}"]["note"]
    (tab,) = [t for t in output.tables if t["id"] == "Table 5.12 ensemble"]
    assert len(tab["rows"]) == len(m.FIG_CASES) * len(m.SIGNALS) * len(m.INDICES)
    claims = [r[3]["claim"] for r in tab["rows"] if "claim" in r[3]]
    assert len(claims) == len(m.CASES) * 8 and all(cid.startswith("T5.12/") for cid in claims)
    sizes = {r[0]: r[4]["value"] for r in tab["rows"]}
    assert sizes[m.CASE_LABELS["dist"]] == 2 * 3 and sizes[m.CASE_LABELS["nodist"]] == 3
    assert "ensemble" in v["S5.5.2.4/case1/peak-u-within-LQR"]["note"]


@pytest.mark.slow
def test_claims_diagnoses_agree_with_the_study_ensemble():
    """The diagnoses of Table 5.12 (reports/claims/ch5.toml) say what the study's own ensemble
    (its settings, 10 s) shows: 'lies inside' exactly where the printed value is within [min,
    max] of the bounded runs (and then never that it cannot come from the law), 'Every run of
    the ensemble diverges' exactly where all do; the Case 1 peak statement's diagnosis matches
    the median bounded run.  Rerun when the simulator changes (~75 runs of 10 s); the
    diagnoses are rewritten from the ensembles by ``scripts/ensemble_diagnoses.py``."""
    from pathlib import Path

    from reports.claims import load_file

    s = {k: dict(v) for k, v in m.SETTINGS.items()}
    ens = m.run_ensemble(s)
    path = Path(__file__).resolve().parents[1] / "reports" / "claims" / "ch5.toml"
    every = {c.id: c for c in load_file(path, chapter="ch5")}
    lqr = m.run_cases(s, cases=("nodist",), variants=("LQR",))[("LQR", "nodist")]
    peaks = [mem["peak_i"] for mem in ens[("proposed", "nodist")] if mem["idx"] is not None]
    within = float(np.median(peaks)) <= float(np.max(np.abs(lqr["i"])))
    assert ("is not within that of LQR-PID[1]" in
            every["S5.5.2.4/case1/peak-u-within-LQR"].diagnosis) == (not within)
    claims = {cid: c for cid, c in every.items() if cid.startswith("T5.12/")}
    assert len(claims) == len(m.CASES) * 8
    for cid, c in claims.items():
        _t, case, sig, q = cid.split("/")
        st = m.ensemble_stats(ens[("proposed", case)], sig, q)
        inside = st["min"] <= c.value <= st["max"]
        assert ("lies inside the range of the bounded runs" in c.diagnosis) == inside, (cid, st)
        assert ("lies outside" in c.diagnosis) == (not inside and st["diverged"] < st["n"]), cid
        assert ("Every run of the ensemble diverges" in c.diagnosis) == \
            (st["diverged"] == st["n"]), cid
        if inside:
            assert "cannot come from" not in c.diagnosis and "does not come" not in c.diagnosis
        assert c.quantity == "index" and not c.tolerance_reason
