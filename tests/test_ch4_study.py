"""Chapter 4 study (reports/studies/ch4.py): plants, reconstructed candidates, the fixed-sum
baseline, the claims file against the study's output.  Short horizons keep the file fast."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from numeric import sbl
from numeric.adaptive import simulate_adaptive
from numeric.simulate import PID
from reports import content
from reports.claims import load_file
from reports.studies import ch4

CLAIMS = Path(ch4.__file__).resolve().parents[1] / "claims" / "ch4.toml"


def _short(**over):
    s = {k: dict(v) for k, v in ch4.SETTINGS.items()}
    s["ex1_horizon"]["value"] = 2.0
    s["ex2_horizon"]["value"] = 0.05
    for k, v in over.items():
        s[k]["value"] = v
    return s


@pytest.fixture(scope="module")
def output():
    return ch4.illustrative_examples(_short())


def test_plant_4_15_roots():
    # (4.15): poles 0, -0.0325 and the roots of s^2 + 2.57 s + 6.667 (rel 1e-9)
    r = np.sort_complex(np.roots(ch4.EX1_DEN))
    q = np.roots([1.0, 2.57, 6.667])
    want = np.sort_complex(np.concatenate([[0.0, -0.0325], q]))
    np.testing.assert_allclose(r, want, rtol=1e-9, atol=1e-12)
    assert ch4.EX1_NUM == [1.0, 500.0]


def test_plant_echo_reads_the_simulated_plant():
    """The (4.15)/(4.37) echo claims come from the coefficient lists the study simulates: a typo
    in the simulated copy changes the echoed value (and so fails the claim), it cannot pass."""
    d = ch4.plant_data()
    assert d["E4.15/zero"] == 500.0 and d["E4.37/a3"] == 2.424e-8
    assert d["E4.15/pole"] == pytest.approx(0.0325, rel=1e-12)
    assert d["E4.15/a1"] == pytest.approx(2.57, rel=1e-12)
    assert d["E4.15/a0"] == pytest.approx(6.667, rel=1e-12)
    typo = np.polymul(np.polymul([1.0, 0.0], [1.0, 0.0352]), [1.0, 2.57, 6.667]).tolist()
    assert ch4.plant_data(ex1=(ch4.EX1_NUM, typo))["E4.15/pole"] == pytest.approx(0.0352)
    bad = ch4.plant_data(ex2=([0.042], [2.424e-8, 1.755e-4, 0.0017, 0.0]))
    assert bad["E4.37/a1"] == 0.0017
    claims = {c.id: c for c in load_file(CLAIMS)}
    for cid in d:
        assert claims[cid].basis == "input" and claims[cid].quantity == "exact", cid
    with pytest.raises(ValueError, match="one zero"):
        ch4.plant_data(ex1=([1.0, 500.0], [1.0, 1.0, 1.0]))


def test_sbl_points_are_stabilising():
    kp, ki = ch4.sbl_point(ch4.EX2_NUM, ch4.EX2_DEN, 0.0, 0.5)
    assert sbl.is_stabilising(ch4.EX2_NUM, ch4.EX2_DEN, kp, ki, 0.0)
    kp1, ki1 = ch4.sbl_point(ch4.EX1_NUM, ch4.EX1_DEN, 0.0, 1.0)
    assert sbl.is_stabilising(ch4.EX1_NUM, ch4.EX1_DEN, kp1, ki1, 0.0)


def test_zn_ultimate_gain_is_the_stability_limit():
    # Ku, wu of the servo: s (a3 s^2 + a2 s + a1) + b0 Ku has roots +-j wu (rel 1e-6)
    c = ch4._candidates("ex2", ch4.Settings(ch4.SETTINGS).key())
    ku, tu = c["_Ku"], c["_Tu"]
    a3, a2, a1, _ = ch4.EX2_DEN
    roots = np.roots([a3, a2, a1, ch4.EX2_NUM[0] * ku])
    imag = roots[np.argmax(np.abs(roots.imag))]
    assert abs(imag.real) < 1e-6 * abs(imag)
    assert abs(abs(imag.imag) - 2 * np.pi / tu) < 1e-6 * abs(imag.imag)
    assert c["ZN"][0] == pytest.approx(0.6 * ku, rel=1e-12)  # classical ZN2 Kp = 0.6 Ku


def test_fixed_sum_is_one_pid_with_summed_gains():
    # alpha = 0, weights 1: the mixed loop equals one PID with the summed gains (same N);
    # linearity of the candidates, checked to rel 1e-8
    s = _short()
    res = ch4.run_example("ex2", s)
    cands = res["cands"]
    N = s["ex2_N"]["value"]
    g = np.sum([cands[n] for n in res["names"]], axis=0)
    one = simulate_adaptive((ch4.EX2_NUM, ch4.EX2_DEN), [PID(*g, N=N)], res["t"], alpha=0.0)
    np.testing.assert_allclose(res["runs"]["sum"].y[0], one.y[0], rtol=1e-8, atol=1e-10)
    assert np.all(res["runs"]["sum"].w == 1.0)
    # the adaptive run starts at the sum and moves the weights
    w = res["runs"]["proposed"].w[0]
    assert np.all(w[:, 0] == 1.0) and np.any(w[:, -1] != 1.0)


def test_baseline_share_arithmetic():
    idx = {"A": {"ISE": 4.0}, "B": {"ISE": 5.0}, "sum": {"ISE": 3.0}, "proposed": {"ISE": 2.0}}
    b = ch4.baseline_share(idx, ["A", "B"])
    assert b == {"best": 4.0, "sum": 3.0, "adaptive": 2.0, "share": 0.5}
    idx["proposed"] = None
    assert ch4.baseline_share(idx, ["A", "B"])["share"] is None


def test_claims_match_study_output(output):
    claims = load_file(CLAIMS)
    assert {c.id for c in claims} == set(output.values)
    for c in claims:
        v = output.values[c.id]
        if v["regenerated"] is None:
            assert v["note"] and c.diagnosis, c.id


def test_tables_figures_and_baseline_section(output):
    ids = {t["id"] for t in output.tables}
    assert {"Table 4.1", "Table 4.2"} <= ids
    for t in output.tables:
        if t["id"] in ("Table 4.1", "Table 4.2"):
            assert t["rows"][-1][0].startswith("Fixed sum")
    figs = {f["id"] for f in output.figures}
    assert figs == {"Figure 4.3", "Figure 4.4", "Figure 4.6", "Figure 4.7"}
    assert any("Fixed-sum" in s["title"] for s in output.sections)


# --- the modified policy of Section 4.4 (extra row / trace, not printed) -----------------------

#: the boundedness bound of the tests: the reference is 1 and every candidate, the fixed sum and
#: the guarded runs overshoot to < 1.8; an unstable run passes 2 long before the horizon ends.
Y_MAX = 2.0


def _plant_pids(ex):
    s = {k: v["value"] for k, v in ch4.SETTINGS.items()}
    cands = ch4._candidates(ex, ch4.Settings(ch4.SETTINGS).key())
    plant = (ch4.EX1_NUM, ch4.EX1_DEN) if ex == "ex1" else (ch4.EX2_NUM, ch4.EX2_DEN)
    names = [n for n in ch4.EX[ex]["rows"] if n != "proposed"]
    pids = [ch4._pid(cands[n], s[f"{ex}_N"]) for n in names]
    hor, dt = s[f"{ex}_horizon"], s[f"{ex}_dt"]
    t = np.linspace(0.0, hor, int(round(hor / dt)) + 1)
    return s, plant, pids, t


def test_modified_settings_are_ch5_modified_readings():
    from reports.studies import ch5_modified

    m = ch5_modified.SETTINGS["modified"]["value"]
    s = ch4.SETTINGS
    assert s["modified_alpha"]["value"] == m["alpha"] < 1.0  # (4.58): alpha < 1
    assert s["modified_median_window"]["value"] == m["median_window"]
    assert s["modified_flat_eps"]["value"] == m["flat_eps"]
    assert s["modified_damping"]["value"] == m["damping"] < 1.0  # damped (4.60)
    assert list(s["modified_clip"]["value"]) == list(m["clip"])
    assert all(s[k]["reason"] for k in s if k.startswith("modified_"))


@pytest.mark.parametrize("ex", ["ex1", "ex2"])
def test_modified_policy_bounded_full_horizon(ex):
    # the modified row's run (alpha 0.1, guard) over the study's whole horizon: finite,
    # max |y| < Y_MAX, weights inside the guard, and the weights do move (alpha > 0)
    s, plant, pids, t = _plant_pids(ex)
    lo, hi = s["modified_clip"]
    r = simulate_adaptive(plant, pids, t, alpha=s["modified_alpha"], w0=s["w0"], eps=s["eps"],
                          policy="modified", median_window=s["modified_median_window"],
                          flat_eps=s["modified_flat_eps"], damping=s["modified_damping"],
                          clip=(lo, hi))
    y, w = r.y[0], r.w[0]
    assert np.all(np.isfinite(y)) and r.diverged_at[0] == -1
    assert np.max(np.abs(y)) < Y_MAX
    assert np.all((w >= lo) & (w <= hi))
    assert np.max(np.abs(w - 1.0)) > 0.1


def test_example1_needs_the_guard():
    # the finding of the baseline section: on Example 1 the modified policy *without* the guard
    # diverges like the raw law (non-finite or |y| > Y_MAX before the horizon ends)
    s, plant, pids, t = _plant_pids("ex1")
    r = simulate_adaptive(plant, pids, t, alpha=s["modified_alpha"], w0=s["w0"], eps=s["eps"],
                          policy="modified", median_window=s["modified_median_window"],
                          flat_eps=s["modified_flat_eps"], damping=s["modified_damping"])
    b = ch4.bounded(r, Y_MAX)
    assert not b["ok"] and b["t_div"] < t[-1]


def test_guard_box_frozen_loops_stable():
    # every frozen-weight loop with weights on a grid of the guard box is stable; the study's
    # value (control-based oracle) equals np.roots of the characteristic polynomial at the box
    # corners' maximum to 1e-6 (the grid includes the corners, so the grid max >= corner max)
    import itertools

    for ex in ("ex1", "ex2"):
        s, plant, pids, t = _plant_pids(ex)
        box = ch4.guard_box_max_re(ex, ch4.SETTINGS, n=3)
        assert box < 0.0, ex
        lo, hi = s["modified_clip"]
        G = np.array([[p.Kp, p.Ki, p.Kd] for p in pids])
        N = s[f"{ex}_N"]
        corner = -np.inf
        for wv in itertools.product((lo, hi), repeat=len(pids)):
            kp, ki, kd = np.array(wv) @ G
            cn = np.polyadd(np.polymul([kp, ki], [1.0, N]), [kd * N, 0.0, 0.0])
            char = np.polyadd(np.polymul(plant[1], [1.0, N, 0.0]), np.polymul(plant[0], cn))
            corner = max(corner, float(np.max(np.roots(char).real)))
        assert corner < 0.0
        assert box >= corner - 1e-6 * abs(corner)


def test_bounded_helper():
    t = np.linspace(0.0, 1.0, 11)
    y = np.full((1, 11), 0.5)
    y[0, 6] = np.nan
    w = np.ones((1, 2, 11))
    r = ch4.AdaptiveResult(t=t, y=y, i=y, p=y, e=1 - y, u=w, w=w, discarded=np.zeros(1),
                           diverged_at=np.array([6]))
    b = ch4.bounded(r, 2.0)
    assert not b["ok"] and b["t_div"] == pytest.approx(0.6) and b["max_y"] == 0.5
    y[0, 6] = 3.0  # finite but above the bound from t = 0.6
    assert ch4.bounded(r, 2.0)["t_div"] == pytest.approx(0.6)
    assert ch4.bounded(r, 4.0) == {"ok": True, "max_y": 3.0, "t_div": None, "w_min": 1.0,
                                        "w_max": 1.0, "w_end": [1.0, 1.0], "e_end": 0.5}


def test_modified_row_and_traces(output):
    for tab in ("Table 4.1", "Table 4.2"):
        t = next(t for t in output.tables if t["id"] == tab)
        labels = [r[0] for r in t["rows"]]
        assert labels.count(ch4.MODIFIED_LABEL) == 1
        assert labels[-2] == ch4.MODIFIED_LABEL and labels[-1].startswith("Fixed sum")
        row = t["rows"][-2]
        assert len(row) == 1 + len(ch4.INDICES)
        # no claim on the modified row: plain values, finite on the short horizon
        assert all(set(c) == {"value"} and np.isfinite(c["value"]) for c in row[1:])
    for f in output.figures:
        labels = [s["label"] for p in f["panels"] for s in p["series"]]
        assert any(ch4.MODIFIED_LABEL in lab or "modified (4.4)" in lab for lab in labels), f["id"]
    body = content.plain(next(s for s in output.sections if "Fixed-sum" in s["title"])["blocks"])
    assert "modified policy alone" in body and "Frozen-weight loops over the guard box" in body
