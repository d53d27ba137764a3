"""The study kit (reports/kit.py) and the Settings of the study contract (reports/study.py).

Hand cases: the values a study reads, the records it passes to the ledger, the divergence rule
of the indices (non-finite, beyond the bound, exactly at it), the figure shapes, claim ids.
The indices are checked against the trapezoidal integral written out (tolerance 1e-12 rel)."""

from __future__ import annotations

import copy
import json
import math
import pickle

import numpy as np
import pytest

from reports import kit
from reports.study import REGISTRY, Settings, StudyOutput, setting, study

RECORDS = {"horizon": setting(20.0, "not printed"), "weights": setting({"Q": "I", "R": 1.0}, "x")}


def test_settings_values_and_records():
    s = Settings(RECORDS)
    assert s.horizon == 20.0 and s["horizon"] == 20.0 and s.weights["R"] == 1.0
    assert dict(s) == {"horizon": 20.0, "weights": {"Q": "I", "R": 1.0}}
    assert s.pick("weights") == {"weights": RECORDS["weights"]}
    assert s.pick("weights")["weights"] is RECORDS["weights"]  # the registered record itself
    assert list(s.pick("weights", "horizon")) == ["weights", "horizon"]
    assert s.records is RECORDS and Settings.of(s) is s
    with pytest.raises(AttributeError, match="no setting 'dt'"):
        _ = s.dt
    with pytest.raises(KeyError):
        _ = s["dt"]
    with pytest.raises(AttributeError):
        s.horizon = 1.0


def test_settings_reject_bad_records_and_shadowing_names():
    with pytest.raises(ValueError, match="not a record"):
        Settings({"horizon": 20.0})
    with pytest.raises(ValueError, match="shadows"):
        Settings({"pick": setting(1, "x")})


def test_settings_key_round_trip_and_pickle():
    s = Settings(RECORDS)
    key = s.key()
    assert isinstance(hash(key), int) and json.loads(key) == RECORDS
    assert dict(Settings.from_key(key)) == dict(s)
    assert Settings(copy.deepcopy(RECORDS)).key() == key
    assert dict(pickle.loads(pickle.dumps(s))) == dict(s)


def test_study_decorator_passes_settings_and_keeps_the_records():
    seen = []

    @study("chtest", "kit-settings", title="t", settings=RECORDS)
    def f(s):
        seen.append(s)
        out = StudyOutput()
        out.value("X/1", s.horizon, settings=s.pick("horizon"))
        return out

    try:
        for arg in (copy.deepcopy(RECORDS), Settings(RECORDS)):
            out = f(arg)
            assert out.values["X/1"]["settings"] == {"horizon": RECORDS["horizon"]}
            assert out.values["X/1"]["regenerated"] == 20.0
        assert all(isinstance(x, Settings) for x in seen)
        assert f.spec.settings == RECORDS and f.spec.func is f and f.__name__ == "f"
    finally:
        REGISTRY.pop("chtest")


def _trapz(t, y):
    return float(sum((t[i + 1] - t[i]) * (y[i + 1] + y[i]) / 2 for i in range(len(t) - 1)))


def test_indices_against_the_trapezoid_written_out():
    t = np.linspace(0.0, 2.0, 41)
    e = np.exp(-t) * np.cos(3 * t)
    got = kit.indices(t, e)
    assert list(got) == list(kit.INDICES)
    want = {"ISE": _trapz(t, e * e), "IAE": _trapz(t, np.abs(e)),
            "ITSE": _trapz(t, t * e * e), "ITAE": _trapz(t, t * np.abs(e))}
    for k, v in want.items():
        assert math.isclose(got[k], v, rel_tol=1e-12), k
    assert kit.indices(t, e, names=("ISE",)) == {"ISE": got["ISE"]}


def test_divergence_rule_nonfinite_beyond_and_at_the_bound():
    t = np.linspace(0.0, 1.0, 11)
    e = np.zeros(11)
    assert kit.indices(t, e, bound=10.0)["ISE"] == 0.0
    e[-1] = 10.0  # at the bound: not beyond it
    assert kit.indices(t, e, bound=10.0) is not None
    e[-1] = np.nextafter(10.0, 11.0)
    assert kit.indices(t, e, bound=10.0) is None
    assert kit.indices(t, e) is not None  # no bound: only non-finite diverges
    e[-1] = np.nan
    assert kit.indices(t, e) is None
    assert kit.diverged([np.inf]) and not kit.diverged([1e300])


def test_indices_of_several_signals_and_of_another_response():
    t = np.linspace(0.0, 1.0, 11)
    y = np.vstack([np.ones(11), 2 * np.ones(11)])
    r = kit.regulation_indices(t, y, ("x", "theta"), bound=5.0)
    assert math.isclose(r["x"]["ISE"], 1.0) and math.isclose(r["theta"]["ISE"], 4.0)
    y[1, 3] = 6.0  # one output beyond the bound: the whole run diverged
    assert kit.regulation_indices(t, y, ("x", "theta"), bound=5.0) is None
    # the rule may look at a response other than the errors
    assert kit.indices(t, {1: np.zeros(11)}, bound=5.0, of=y) is None
    assert kit.indices(t, {1: np.zeros(11)}, bound=7.0, of=y) == {1: dict.fromkeys(kit.INDICES,
                                                                                   0.0)}


def test_series_and_panel_shapes():
    t = np.linspace(0.0, 1.0, 5000)
    s = kit.series(t, np.sin(t), "sin", "--", n=300, color="k")
    assert s["label"] == "sin" and s["style"] == "--" and s["color"] == "k"
    assert len(s["x"]) == len(s["y"]) <= 300 and s["x"][0] == 0.0 and s["x"][-1] == 1.0
    short = kit.series([0.0, 2.0], [1.0, 1.0], "ref")
    assert short == {"label": "ref", "x": [0.0, 2.0], "y": [1.0, 1.0], "style": "-"}
    p = kit.panel("(a)", "t (s)", "y", [short])
    assert p == {"title": "(a)", "xlabel": "t (s)", "ylabel": "y", "series": [short]}
    assert kit.panel("(a)", "t", "y", [], xlim=[0, 3])["xlim"] == [0, 3]


def test_claims_record_and_refer_once():
    out = StudyOutput()
    c = kit.Claims(out, "T9.9")
    cell = c.value(("ex1", "ISE"), 1.5, note="n")
    assert cell == {"claim": "T9.9/ex1/ISE"} == c.cell("ex1", "ISE") == kit.claim(c.id("ex1",
                                                                                     "ISE"))
    assert out.values["T9.9/ex1/ISE"]["regenerated"] == 1.5
    with pytest.raises(ValueError, match="twice"):
        c.value(("ex1", "ISE"), 2.0)
