"""``numeric.plant_analysis.analyse`` on the shipped examples and on small plant files: every
section against the test's own independent numbers, every cross-check agreeing, and cross-checks
that do fail when the symbolic side is wrong."""

from __future__ import annotations

import json
import math
import types
from pathlib import Path

import numpy as np
import pytest
import sympy

from numeric import plant_analysis as pa
from numeric.plant import from_mapping, load
from reports.strict_json import dumps

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((REPO / "examples").glob("*.toml"))
KEYS = {"design", "bounds", "kharitonov", "sbl", "adaptive_law", "specs", "cross_checks"}
DESIGN_KEYS = {"Kp", "Ki", "Kd", "lam", "rule", "stable", "closed_loop_poles"}


@pytest.fixture(scope="module", autouse=True)
def _fast_grids(tmp_path_factory):
    """Coarser SBL grids (the region outlines are not what these tests check) and a private
    generated-code folder."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pa, "SBL_RESOLUTION", 61)
        mp.setattr(pa, "COMMON_RESOLUTION", 41)
        mp.setenv("PIDKIT_GEN_DIR", str(tmp_path_factory.mktemp("gen")))
        yield


_CACHE: dict = {}


def analysed(path) -> dict:
    key = str(path)
    if key not in _CACHE:
        _CACHE[key] = pa.analyse(load(path)).to_json()
    return _CACHE[key]


def _max_re(coeffs_low) -> float:
    c = np.trim_zeros(np.asarray(coeffs_low, dtype=float)[::-1], "f")
    return float(np.max(np.roots(c).real))


# ------------------------------------------------------------------------ the examples


def test_six_examples_are_shipped():
    names = {p.stem for p in EXAMPLES}
    assert {"dc_motor", "ball_beam", "maglev", "mass_spring_damper", "cips",
            "solar_tracker"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_analyses(path):
    j = analysed(path)
    assert KEYS <= set(j)
    assert DESIGN_KEYS <= set(j["design"])
    text = dumps(j)  # strict JSON: no NaN, no Infinity
    assert "NaN" not in text and "Infinity" not in text
    json.loads(text)
    ids = [c["id"] for c in j["cross_checks"]]
    assert len(ids) == len(set(ids)) and len(ids) >= 10
    bad = [c["id"] for c in j["cross_checks"] if not c["agree"]]
    assert not bad, bad
    for c in j["cross_checks"]:
        assert set(c) >= {"id", "symbolic", "numeric", "tolerance", "agree"}
        assert isinstance(c["agree"], bool) and c["tolerance"]
    # the design's stability is the truth about the nominal loop (numpy, independently)
    poles = np.roots(np.polyadd(np.polymul([1.0, 0.0], j["plant"]["nominal"]["den"]),
                                np.polymul(j["plant"]["nominal"]["num"],
                                           [j["design"]["Kd"], j["design"]["Kp"],
                                            j["design"]["Ki"]])))
    assert j["design"]["stable"] == bool(np.all(poles.real < 0))
    if not j["design"]["stable"]:
        assert any("does not stabilise" in w for w in j["warnings"])
    for b in j["bounds"].values():
        assert set(b) >= {"stable_intervals", "critical_values"}
    k = j["kharitonov"]
    assert set(k) >= {"coefficient_intervals", "stable", "box_stable"}
    assert len(k["coefficient_intervals"]) == j["loop_polynomial"]["degree"] + 1
    assert j["adaptive_law"]["derived"] and j["adaptive_law"]["reduces"]


def test_dc_motor_sections():
    j = analysed(REPO / "examples" / "dc_motor.toml")
    d = j["design"]
    Kp, Ki, Kd = d["Kp"], d["Ki"], d["Kd"]
    b, K, L, R = 0.1, 0.01, 0.5, 1.0

    def loop(J):  # constant first, from the physical formula, not from the analysis
        return [K * Ki, K * Kp, b * R + K**2 + K * Kd, J * R + b * L, J * L]

    # bounds: our own scan of J against the reported intervals
    ivs = j["bounds"]["J"]["stable_intervals"]

    def inside(J):
        return any((lo is None or lo < J) and (hi is None or J < hi) for lo, hi in ivs)

    ends = [e for iv in ivs for e in iv if e is not None]
    for J in np.concatenate([np.linspace(-2, 2, 801), np.geomspace(1e-4, 1e3, 200)]):
        if any(abs(J - e) < 1e-6 * max(1, abs(e)) for e in ends) or J == 0:
            continue
        assert (_max_re(loop(J)) < 0) == inside(J), J
    assert j["bounds"]["J"]["nominal_stable"] == d["stable"]
    # coefficient intervals: every coefficient is monotone in J > 0, extremes at the ends
    lo = np.minimum(loop(0.008), loop(0.015))
    hi = np.maximum(loop(0.008), loop(0.015))
    got = np.array(j["kharitonov"]["coefficient_intervals"])
    np.testing.assert_allclose(got[:, 0], lo, rtol=1e-12)
    np.testing.assert_allclose(got[:, 1], hi, rtol=1e-12)
    assert j["kharitonov"]["exact"] == [True] * 5
    # box verdict: a fine grid of J in its interval
    grid = all(_max_re(loop(J)) < 0 for J in np.linspace(0.008, 0.015, 301))
    assert j["kharitonov"]["box_stable"] == grid
    assert j["kharitonov"]["box_method"].startswith("exact")
    # SBL membership is the exact answer
    assert j["sbl"]["nominal"]["design_stable_exact"] == d["stable"]


def test_mass_spring_damper_edge_theorem_and_cips_sampled():
    j = analysed(REPO / "examples" / "mass_spring_damper.toml")
    assert j["kharitonov"]["box_method"].startswith("edge theorem")
    assert any(c["id"] == "kharitonov/box" for c in j["cross_checks"])
    # affine family: the loop's coefficient intervals are the obvious ones
    d = j["design"]
    want = [[d["Ki"], d["Ki"]], [0.8 + d["Kp"], 1.2 + d["Kp"]], [0.2 + d["Kd"], 0.6 + d["Kd"]],
            [0.5, 2.0]]
    np.testing.assert_allclose(j["kharitonov"]["coefficient_intervals"], want, rtol=1e-12)
    j = analysed(REPO / "examples" / "cips.toml")
    assert j["kharitonov"]["box_method"].startswith("sampled")
    assert "not a proof" in j["kharitonov"]["box_method"]


def test_roundtrip_from_json():
    j = analysed(REPO / "examples" / "ball_beam.toml")
    a = pa.PlantAnalysis.from_json(j)
    assert a.to_json()["cross_checks"] == j["cross_checks"]
    assert a.cross_checks_agree == j["cross_checks_agree"]


# ------------------------------------------------------------------------ small plant files


def _analyse(data) -> dict:
    return pa.analyse(from_mapping(data, "t.toml")).to_json()


def test_plant_with_zeros_and_fixed_controller():
    data = {"plant": {"num": "k*(s + 2)", "den": "s*(J*s + 1)*(s + 5)"},
            "parameters": {"k": 1.0, "J": {"nominal": 1.0, "interval": [0.5, 1.5]}},
            "controller": {"Kp": 2.0, "Ki": 0.5, "Kd": 0.1}, "analysis": {"bounds": ["J"]}}
    j = _analyse(data)
    assert j["design"]["source"] == "controller" and j["design"]["rule"] == "fixed"
    poles = np.roots(np.polyadd(np.polymul([1, 0], np.polymul([1, 1, 0], [1, 5])),
                                np.polymul([1, 2], [0.1, 2.0, 0.5])))
    got = np.array([complex(*p) for p in j["design"]["closed_loop_poles"]])
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(poles), rtol=1e-9)
    assert j["cross_checks_agree"]
    assert not j["plant"]["relative_degree"] == 0


def test_no_uncertain_parameters():
    j = _analyse({"plant": {"num": "2", "den": "(s + 1)*(s + 2)*(s + 3)"},
                  "design": {"lam_rule": "s3"}})
    k = j["kharitonov"]
    assert all(lo == hi for lo, hi in k["coefficient_intervals"])
    assert k["box_method"].startswith("no uncertain") and k["box_stable"] == j["design"]["stable"]
    assert j["sbl"]["kharitonov"] is None
    assert j["cross_checks_agree"]


def test_design_failure_is_stated():
    j = _analyse({"plant": {"num": "1", "den": "T*s + 1"}, "parameters": {"T": 1.0}})
    assert j["design"]["exists"] is False and "order" in j["design"]["error"]
    assert j["kharitonov"]["skipped"] and "no controller" in j["kharitonov"]["reason"]
    assert any("no controller" in w for w in j["warnings"])
    assert j["adaptive_law"]["derived"]  # the plant's law needs no controller
    dumps(j)


# ------------------------------------------------------------------------ failing checks


def _context():
    pf = load(REPO / "examples" / "dc_motor.toml")
    gains, _design = pa.design_gains(pf)
    return pa._Context(pf, gains)


def test_root_scan_check_detects_wrong_intervals():
    ctx = _context()
    ra = ctx.routh_in("J")
    pa._scan_check(ctx, "J", ra)
    assert all(c.agree for c in ctx.checks)
    wrong = types.SimpleNamespace(stable_intervals=[(sympy.Integer(0), sympy.Rational(1, 100))],
                                  critical_values=[sympy.Rational(1, 3)], degree_drop=[])
    assert wrong.stable_intervals != ra.stable_intervals
    ctx.checks.clear()
    pa._scan_check(ctx, "J", wrong)
    by_id = {c.id: c for c in ctx.checks}
    assert by_id["bounds/J/root-scan"].agree is False
    assert by_id["bounds/J/critical-values"].agree is False


def test_coefficient_interval_check_detects_wrong_bounds(monkeypatch):
    ctx = _context()
    real = pa._coefficient_box

    def shrunk(exprs, pf):
        cb = real(exprs, pf)
        cb["upper"] = list(cb["upper"])
        cb["upper"][-1] = cb["lower"][-1]  # the leading coefficient's upper bound too low
        return cb

    monkeypatch.setattr(pa, "_coefficient_box", shrunk)
    pa._kharitonov(ctx)
    by_id = {c.id: c for c in ctx.checks}
    assert by_id["kharitonov/coefficient-intervals"].agree is False


def test_membership_check_detects_a_wrong_region():
    ctx = _context()
    Kp, Ki, Kd = ctx.gains
    num, den = ctx.pf.as_floats()
    exact = pa._exact_stable(num, den, Kp, Ki, Kd)
    fake = types.SimpleNamespace(
        contains=lambda kp, ki: not exact, bbox=(Kp - 1e-9, Kp + 1e-9, Ki - 1e-9, Ki + 1e-9),
        kp_axis=np.zeros(2001), ki_axis=np.zeros(2001))
    out = pa._membership_check(ctx, "sbl/test", fake, [(num, den)], "fake region")
    assert ctx.checks[-1].agree is False and out["design_inside"] is not exact
    assert math.isfinite(Kp)


def test_design_of_a_plant_with_zeros():
    """Any proper plant: the QRAWCP design matches the full loop polynomial; its matched
    coefficients and residuals are reported and cross-checked."""
    j = _analyse({"plant": {"num": "k*(s + 2)", "den": "(s + 1)*(s + a)*(s + 3)"},
                  "parameters": {"k": 1.0, "a": {"nominal": 2.0, "interval": [1.5, 2.5]}}})
    d = j["design"]
    assert d["exists"] and d["source"] == "qrawcp" and d["matched"]
    ids = {c["id"]: c for c in j["cross_checks"]}
    assert ids["design/matching"]["agree"] and ids["design/closed-loop-poles"]["agree"]
    assert j["cross_checks_agree"]
    # the achieved polynomial is s den + num (Kd s^2 + Kp s + Ki) of the nominal plant
    want = np.polyadd(np.polymul([1, 0], np.polymul([1, 1], np.polymul([1, 2], [1, 3]))),
                      np.polymul([1, 2], [d["Kd"], d["Kp"], d["Ki"]]))
    np.testing.assert_allclose(d["achieved_poly"], want / want[0], rtol=1e-9)


def test_no_stabilising_design_is_stated():
    j = _analyse({"plant": {"num": "1 - s", "den": "s*(s - 2)*(s + 1)"},
                  "design": {"q": [1, 1, 1]}})
    d = j["design"]
    poles = np.roots(np.polyadd(np.polymul([1, 0], [1, -1, -2, 0]),
                                np.polymul([-1, 1], [d["Kd"], d["Kp"], d["Ki"]])))
    assert d["stable"] == bool(np.all(poles.real < 0))
    if not d["stable"]:
        assert any("does not stabilise" in w for w in j["warnings"])
        assert j["specs"]["simulated"] is False
        assert "unstable" in j["specs"]["reason"]
    assert j["cross_checks_agree"]


def test_zero_at_the_origin():
    """b0 = 0: no adaptive law (4.13) (0/0 on every trajectory), and the loop keeps the root
    s = 0 whatever the PID: stated, not simulated."""
    j = _analyse({"plant": {"num": "k*s", "den": "(s + 1)*(s + 2)*(s + 3)"},
                  "parameters": {"k": 1.0}, "controller": {"Kp": 1.0, "Ki": 0.5, "Kd": 0.1}})
    assert j["adaptive_law"]["derived"] is False and "b0 = 0" in j["adaptive_law"]["error"]
    assert j["design"]["stable"] is False and j["specs"]["simulated"] is False
    assert j["cross_checks_agree"]
