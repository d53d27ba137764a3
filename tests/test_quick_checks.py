"""The derivations' quick checks (reports/quick_checks.py) and how a build shows them.

- every quick check is keyed by a registered, checked derivation (``module.function`` of
  :func:`derive.checks.registry`), and every one passes on the current derivations;
- a check that measures too large a difference, raises, or returns NaN is *failed* (with its
  error line), and the others still run;
- the result is cached by the sources it belongs to (no second run for the same key, a new run
  for other sources) and holds no time;
- the page and the build summary show a failed check (a synthetic failing check in a build of
  fake studies: the report is written, the page marks it failed, ``pidkit build`` names it and
  exits 1).
"""

from __future__ import annotations

import dataclasses
import html
import importlib
import json
import math
import types

import pytest

from derive import checks
from reports import quick_checks as qc
from reports import render
from reports.cache import Cache
from reports.commands import build as build_cmd
from reports.derivations_page import derivations_view


@pytest.fixture(scope="module")
def registered() -> dict[str, dict]:
    return {f"{r['module']}.{r['function']}": r for r in checks.registry()}


@pytest.fixture(scope="module")
def current() -> dict:
    return qc.run(sources="current")


def test_every_quick_check_names_a_registered_checked_derivation(registered):
    assert qc.QUICK_CHECKS, "quick checks are declared"
    for key, check in qc.QUICK_CHECKS.items():
        assert key in registered, f"{key} names no registered derivation"
        assert registered[key]["status"] == "checked", key
        assert check.key == key and check.compares and check.tolerance >= 0


def test_every_quick_check_passes_on_the_current_derivations(current):
    failed = {k: r for k, r in current["results"].items() if r["status"] != "passed"}
    assert not failed, failed
    for r in current["results"].values():
        assert r["error"] is None and 0 <= r["difference"] <= r["tolerance"]


def test_the_result_is_deterministic_json_without_times(current):
    again = qc.run(sources="current")
    assert json.dumps(again, sort_keys=True) == json.dumps(current, sort_keys=True)
    assert set(current) == {"format", "sources", "results"}
    for r in current["results"].values():
        assert set(r) == {"status", "difference", "tolerance", "compares", "error"}


def _fake(func, tolerance=1e-9, key="derive.routh.root_counts"):
    return qc.QuickCheck(key, "a synthetic check", tolerance, func)


def _boom():
    raise ZeroDivisionError("no\nsecond line")


def test_a_failing_raising_or_nan_check_is_failed_and_the_others_run():
    checks_ = {"a.too_large": _fake(lambda: 1e-3), "b.raises": _fake(_boom),
               "c.nan": _fake(lambda: math.nan), "d.passes": _fake(lambda: 1e-12),
               "e.exact": _fake(lambda: 0.0, tolerance=0.0)}
    res = qc.run(checks_, sources="x")["results"]
    assert list(res) == sorted(checks_)
    assert res["a.too_large"]["status"] == "failed" and res["a.too_large"]["difference"] == 1e-3
    assert res["b.raises"] == {"status": "failed", "difference": None, "tolerance": 1e-9,
                               "compares": "a synthetic check",
                               "error": "ZeroDivisionError: no"}
    assert res["c.nan"]["status"] == "failed" and "nan" in res["c.nan"]["error"]
    assert res["d.passes"]["status"] == "passed" and res["e.exact"]["status"] == "passed"
    assert qc.summary({"results": res}) == {"total": 5, "passed": 2,
                                            "failed": ["a.too_large", "b.raises", "c.nan"]}


def test_declaring_refuses_a_second_check_and_a_bad_tolerance():
    key = next(iter(qc.QUICK_CHECKS))
    with pytest.raises(ValueError, match="has a quick check already"):
        qc.quick(key, "again", tolerance=1.0)
    for tol in (-1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="tolerance"):
            qc.quick("derive.x.y", "c", tolerance=tol)


def test_the_result_is_cached_by_its_sources(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(qc, "QUICK_CHECKS", {"derive.routh.root_counts": _fake(
        lambda: calls.append(1) or 0.0)})
    monkeypatch.setattr(qc, "_MEMORY", {})
    versions = {"numpy": "1"}
    first = qc.results(Cache(tmp_path / "cache"), "sources-1", versions)
    assert calls == [1] and first["sources"] == "sources-1"
    monkeypatch.setattr(qc, "_MEMORY", {})  # a new process: only the cache is left
    again = qc.results(Cache(tmp_path / "cache"), "sources-1", versions)
    assert calls == [1] and again == first
    other = qc.results(Cache(tmp_path / "cache"), "sources-2", versions)
    assert other["sources"] == "sources-2"
    assert qc.cache_key("sources-1", versions) != qc.cache_key("sources-2", versions)
    assert qc.cache_key("sources-1", versions) != qc.cache_key("sources-1", {"numpy": "2"})


def test_a_stored_result_of_another_shape_is_recomputed(tmp_path, monkeypatch):
    monkeypatch.setattr(qc, "QUICK_CHECKS", {"derive.routh.root_counts": _fake(lambda: 0.0)})
    monkeypatch.setattr(qc, "_MEMORY", {})
    cache = Cache(tmp_path / "cache")
    cache.store(qc.cache_key("s", {}), {"format": qc.FORMAT, "sources": "s",
                                        "results": {"k": {"status": "maybe"}}})
    assert qc.payload_problem({"format": qc.FORMAT, "sources": "s",
                               "results": {"k": {"status": "maybe"}}})
    got = qc.results(Cache(tmp_path / "cache"), "s", {})
    assert got["results"]["derive.routh.root_counts"]["status"] == "passed"


def _failing_result(registered) -> dict:
    key = "derive.routh.root_counts"
    assert key in registered
    return qc.run({key: _fake(lambda: 2.0, tolerance=0.0, key=key),
                   "derive.routh.routh_array": _fake(lambda: 0.0, tolerance=0.0)},
                  sources="0123456789abcdef0123")


def test_the_page_shows_each_last_result(registered):
    quick = _failing_result(registered)
    view = derivations_view({}, quick)
    rows = {f"{m['name']}.{f['function']}": f for m in view["modules"] for f in m["functions"]}
    assert rows["derive.routh.root_counts"]["last"]["state"] == "failed"
    assert rows["derive.routh.routh_array"]["last"]["state"] == "passed"
    assert view["quick"]["failed"] == ["derive.routh.root_counts"]
    assert view["quick"]["n_passed"] == 1 and view["quick"]["n_failed"] == 1
    # a checked derivation without a quick check says why it was not run
    others = [f for k, f in rows.items() if f["status"] == "checked" and k not in quick["results"]]
    assert others and all(f["last"]["state"] == "not run" for f in others)
    assert all("make test" in f["last"]["text"] or "study check" in f["last"]["text"]
               for f in others)
    study = [f for f in others if any(c["kind"] == "study" for c in f["checks"])]
    assert study and all("the values of ch" in f["last"]["text"] for f in study)
    assert all(f["last"]["state"] == "none" for f in rows.values()
               if f["status"] == "not a derivation")
    env = render.environment()
    page = html.unescape(env.get_template("derivations.html").render(
        page_title="Derivations and their checks", d=view, chapters=[], partial=False,
        summary={}, provenance={"git": "0123abc", "git_dirty": False},
        thesis={"title": "T", "author": "A", "institution": "I", "year": 2000}, katex={},
        has_math=False, toc=view["toc"]))
    assert '<span class="quick failed">failed</span>' in page
    assert "difference 2 > tolerance 0" in page
    assert "1 failed" in page and "0123456789abcdef" in page
    assert '<span class="quick passed">passed</span>' in page


def test_without_quick_checks_the_page_says_none_ran():
    view = derivations_view({})
    assert not view["quick"]["ran"]
    assert all(f["last"]["state"] in ("not run", "none") for m in view["modules"]
               for f in m["functions"])


def test_a_build_shows_a_failing_quick_check_and_still_writes_the_report(
        project, monkeypatch, registered):
    from reports import pipeline

    key = "derive.routh.root_counts"
    monkeypatch.setattr(qc, "QUICK_CHECKS", {
        key: _fake(lambda: 2.0, tolerance=0.0, key=key),
        "derive.routh.routh_array": _fake(lambda: 0.0, tolerance=0.0)})
    monkeypatch.setattr(qc, "_MEMORY", {})
    result = pipeline.build(**project)
    assert result.quick_checks == {"total": 2, "passed": 1, "failed": [key]}
    page = (project["out"] / "report" / "derivations.html").read_text(encoding="utf-8")
    assert '<span class="quick failed">failed</span>' in page
    out = result.to_dict()
    text = build_cmd.format_text(out)
    assert f"QUICK CHECK FAILED {key}" in text and "1 of 2 passed" in text
    assert build_cmd.exit_status(out) == 1
    # a warm build that rewrites nothing still reports it
    warm = pipeline.build(**project)
    assert warm.unchanged and warm.quick_checks == result.quick_checks


@pytest.fixture
def project(tmp_path):
    from tests import test_pipeline as tp

    claims = tmp_path / "claims"
    claims.mkdir()
    (claims / "ch7.toml").write_text(tp.CH7, encoding="utf-8")
    (claims / "ch8.toml").write_text(tp.CH8, encoding="utf-8")
    root = tmp_path / "src"
    (root / "derive").mkdir(parents=True)
    (root / "derive" / "a.py").write_text("x = 1\n", encoding="utf-8")
    return {"registry": tp.registry(), "claims_dir": claims, "catalogue": tp.CATALOGUE,
            "root": root, "out": tmp_path / "build"}


def _scaled(value, factor=1.001):
    return {k: v * factor for k, v in value.items()} if isinstance(value, dict) else value * factor


#: (registry key, how the derivation is broken): each quick check must catch its derivation
#: going wrong by a small amount (a check that cannot fail is a defect).
MUTATIONS = {
    "derive.polynomials.pid_loop_polynomial": lambda p: p + 1e-3,
    "derive.polynomials.pi_loop_polynomial": lambda p: p + 1e-3,
    "derive.polynomials.poly_from_roots": lambda p: p + 1,
    "derive.routh.root_counts": lambda c: types.SimpleNamespace(rhp=c.rhp + 1),
    "derive.routh.critical_values": lambda v: [x * 1.001 for x in v],
    "derive.sbl.characteristic": lambda e: e + 1e-3,
    "derive.sbl.boundary_functions": lambda b: {"Kp": b["Kp"] * 1.001, "Ki": b["Ki"]},
    "derive.models.lfc.plant": _scaled,
    "derive.worst_case.loop_polynomial": lambda c: tuple(x * 1.001 if k == 0 else x
                                                         for k, x in enumerate(c)),
    "derive.worst_case.characteristic_polynomial": lambda c: (c[0] * 1.001, *c[1:]),
    "derive.lqg.lqg_symbolic": lambda sol: dataclasses.replace(sol, K=sol.K * 1.001),
    "derive.kharitonov.kharitonov_polynomials": lambda d: {**d, "K1": d["K2"]},
    "derive.cips_mass.printed_quadratic_roots": lambda r: (r[0] * 1.001, r[1]),
    "derive.models.lfc.open_loop": _scaled,
    "derive.models.lfc.load_path": lambda e: e * 1.001,
    "derive.worst_case.block_plant": lambda nd: (nd[0] * 1.001, nd[1]),
    "derive.sbl.delta_jw": lambda ri: (ri[0] * 1.001, ri[1]),
    "derive.routh.hurwitz_intervals": lambda v: [(float(_end(i, 0)), float(_end(i, 1)) * 1.01)
                                                 for i in v],
    "derive.imc.pid_gains": lambda g: {**g, "Ki": g["Ki"] * 1.001},
    "derive.sbl.even_odd": lambda eo: (eo[0], eo[1] * 1.001),
    "derive.sbl.closed_form": lambda b: {**b, "Ki": b["Ki"] * 1.001},
    "derive.sbl.printed_boundary": lambda b: {**b, "Kp": b["Kp"] * 1.001},
    "derive.models.lfc.governor": lambda e: e * 1.001,
    "derive.models.lfc.turbine": lambda e: e * 1.001,
    "derive.models.lfc.power_system": lambda e: e * 1.001,
}


def _end(interval, k):
    return (interval.start, interval.end)[k] if hasattr(interval, "start") else interval[k]


def test_every_quick_check_has_a_mutation():
    assert set(MUTATIONS) <= set(qc.QUICK_CHECKS)
    missing = set(qc.QUICK_CHECKS) - set(MUTATIONS) - {"derive.routh.routh_array"}
    assert not missing, f"give these a mutation: {sorted(missing)}"


@pytest.mark.parametrize("key", sorted(MUTATIONS))
def test_a_quick_check_fails_when_its_derivation_is_wrong(key, monkeypatch):
    module_name, _, name = key.rpartition(".")
    module = importlib.import_module(module_name)
    original = getattr(module, name)
    mutate = MUTATIONS[key]
    monkeypatch.setattr(module, name, lambda *a, **k: mutate(original(*a, **k)))
    res = qc.run_one(qc.QUICK_CHECKS[key])
    assert res["status"] == "failed", res


def test_the_routh_array_check_fails_on_a_wrong_first_column(monkeypatch):
    from derive import routh

    original = routh.routh_array

    def flipped(*a, **k):
        arr = original(*a, **k)
        last = len(arr.rows) - 1  # the s^0 row: one sign change more
        return dataclasses.replace(arr, rows=[[-r[0], *r[1:]] if i == last else r
                                              for i, r in enumerate(arr.rows)])

    monkeypatch.setattr(routh, "routh_array", flipped)
    assert qc.run_one(qc.QUICK_CHECKS["derive.routh.routh_array"])["status"] == "failed"
