"""The ledger page: stable claim anchors (:mod:`reports.anchors`), the size of a difference and
its band (:mod:`reports.difference`), the ledger view (:mod:`reports.ledger_page`) and the page
itself in a real browser (Playwright driving Debian's Chromium from ``file://``).

The browser tests open a report of Chapter 2 built in a temporary folder (about 5 s cold); they
and the other tests of that report are marked ``slow``.
Chromium missing: they fail under CI (``.ci/run`` installs it) and are skipped locally with the
reason, as in ``tests/test_gui_browser.py``.  Speed (first paint) is measured in
``benchmarks/bench_report_pages.py``, never asserted here.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections import Counter
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reports import claims as claims_mod
from reports import ledger, ledger_page, render
from reports.anchors import (
    PREFIX,
    check_unique,
    claim_anchor,
    glossary_anchor,
    glossary_href,
    id_hash,
    plain_anchor,
)
from reports.claims import ClaimsError
from reports.difference import (
    BANDS,
    band,
    difference,
    difference_text,
    relative_difference,
    relative_tolerance,
    within_tolerance,
)

ANCHOR = re.compile(r"claim-[a-z0-9._-]+")


def project_ids() -> list[str]:
    return [c.id for c in claims_mod.load_chapters(list(claims_mod.claim_files()))]


# ---------------------------------------------------------------------------------------------
# anchors


def test_anchor_rule_on_known_ids():
    assert claim_anchor("T3.1/ex1/proposed/ref/ISE") == "claim-t3.1-ex1-proposed-ref-ise"
    assert claim_anchor("T2.1/P/Kp") == "claim-t2.1-p-kp"
    assert claim_anchor("T5.2/dMc=-1.4/x") == "claim-t5.2-dmc--1.4-x"
    assert plain_anchor("Eq5.45/Mc_lower") == "claim-eq5.45-mc_lower"


def test_anchors_are_unique_and_well_formed_over_the_project_claims():
    ids = project_ids()
    assert len(ids) > 1000
    anchors = [claim_anchor(i) for i in ids]
    assert len(set(anchors)) == len(ids)
    assert all(ANCHOR.fullmatch(a) for a in anchors)
    assert check_unique(ids) == dict(zip(ids, anchors, strict=True))


def test_ids_that_differ_only_in_case_get_the_hash_of_the_id():
    ids = set(project_ids())
    pair = ["T5.5/M/nominal", "T5.5/m/nominal"]
    if not set(pair) <= ids:
        pytest.skip("the claims files no longer hold both T5.5/M/nominal and T5.5/m/nominal")
    a, b = (claim_anchor(i) for i in pair)
    assert a != b
    assert a == "claim-t5.5-m-nominal-" + id_hash(pair[0])
    assert b == "claim-t5.5-m-nominal-" + id_hash(pair[1])
    # every other id keeps its plain anchor
    counts = Counter(plain_anchor(i) for i in ids)
    plain = [i for i in ids if counts[plain_anchor(i)] == 1]
    assert all(claim_anchor(i) == plain_anchor(i) for i in plain)


def test_anchor_is_stable_text():
    """The anchor is a function of the id alone: the SHA-256 prefix is fixed by the id."""
    import hashlib

    assert id_hash("T5.5/M/nominal") == hashlib.sha256(b"T5.5/M/nominal").hexdigest()[:8]
    assert id_hash("T5.5/M/nominal") == "e2342f5e"
    assert re.fullmatch(r"[0-9a-f]{8}", id_hash("x"))


def test_colliding_ids_outside_the_project_are_a_clear_error():
    with pytest.raises(ClaimsError, match="same ledger anchor"):
        check_unique(["X9.9/a b", "X9.9/a-b"])
    with pytest.raises(ValueError, match="non-empty string"):
        claim_anchor("")


@given(st.text(min_size=1, max_size=40))
def test_any_id_gives_a_valid_html_id(claim_id):
    a = claim_anchor(claim_id)
    assert a.startswith(PREFIX) and re.fullmatch(r"[a-z0-9._-]+", a[len(PREFIX):] or "x")


# ---------------------------------------------------------------------------------------------
# differences and bands


def entry(printed, regenerated, tolerance=None, scale=1.0):
    return {"printed": printed, "regenerated": regenerated, "scale": scale,
            "tolerance": tolerance if tolerance is not None else {"rel": 0.01}}


@pytest.mark.parametrize("e, rel, bnd, text", [
    (entry(13.53, 13.79), (13.79 - 13.53) / 13.53, "lt10", "1.9 %"),
    (entry(0.165, 1598.6), (1598.6 - 0.165) / 0.165, "x10", "×10⁴"),
    (entry(2.0, 0.001), 0.9995, "x10", "×10⁻³"),
    (entry(2.0, 0.0), 1.0, "x10", "×0"),
    (entry(2.0, 1.2), 0.4, "lt100", "40 %"),
    (entry(3, 10.0), 7 / 3, "ge100", "×3.3"),
    (entry(3, -3.0), 2.0, "ge100", "opposite sign, 200 %"),
    (entry(3, -300.0), 101.0, "x10", "opposite sign, ×10²"),
    (entry(1.0, 1.004), 0.004, "within", "0.4 %"),
    (entry(44.35, 44.35e-4, scale=1e-4), abs(44.35e-4 - 44.35 * 1e-4) / (44.35e-4), "within",
     "< 0.01 %"),
    (entry("inf", "inf", {"abs": 0.0}), 0.0, "within", "0"),
    (entry("inf", 3.0, {"abs": 0.0}), math.inf, "x10", "∞ vs finite"),
    (entry(2.0, "inf", {"abs": 0.0}), math.inf, "x10", "∞ vs finite"),
    (entry("-inf", "inf", {"abs": 0.0}), math.inf, "x10", "opposite infinity"),
])
def test_hand_cases(e, rel, bnd, text):
    got = relative_difference(e)
    assert got == pytest.approx(rel, rel=1e-12) if math.isfinite(rel) else got == rel
    d = difference(e)
    assert (d["band"], d["text"]) == (bnd, text)


@pytest.mark.parametrize("e, bnd, text", [
    (entry(0, 1e-5, {"abs": 1e-12}), "na", "|Δ| = 1e-05"),   # printed 0: no relative size
    (entry(0, 1e-13, {"abs": 1e-12}), "within", "|Δ| = 1e-13"),
    (entry(0, 0.0, {"abs": 1e-12}), "within", "0"),
    (entry("Stable", "Stable", {"abs": 0.0}), "within", "equal"),
    (entry("Kd1*w**2", "Kd1*w", {"abs": 0.0}), "na", "not numeric"),
    (entry(2.0, None), "na", "no value"),
    (entry(2.0, float("nan")), "na", "no value"),
    (entry(2.0, [1.0, 2.0]), "na", "not numeric"),
    (entry(True, True), "na", "not numeric"),  # a bool is not a number
])
def test_no_relative_size(e, bnd, text):
    assert relative_difference(e) is None
    d = difference(e)
    assert (d["band"], d["text"]) == (bnd, text)


def test_band_from_numbers():
    assert band(0.005, 0.01) == "within"
    assert band(0.01, 0.01) == "within"  # the tolerance is inclusive, as in the ledger
    assert band(0.05, 0.01) == "lt10"
    assert band(0.5, 0.01, 1.5) == "lt100"
    assert band(0.5, 0.01) == "lt100"
    assert band(0.95, 0.01, 0.05) == "x10"  # 20 times too small: an order of magnitude
    assert band(2.0, 0.01, 3.0) == "ge100"
    assert band(9.0, 0.01) == "x10"  # |r| = 10 |t| when the sign is the same
    assert band(math.inf, 0.0) == "x10"
    assert band(None, 0.01) == "na" and band(math.nan, 0.01) == "na"
    assert list(BANDS) == ["within", "lt10", "lt100", "ge100", "x10", "na"]


def test_relative_tolerance():
    assert relative_tolerance(entry(2.0, 2.0, {"rel": 0.01})) == pytest.approx(0.01)
    assert relative_tolerance(entry(2.0, 2.0, {"abs": 0.1, "rel": 0.01})) == pytest.approx(0.05)
    assert relative_tolerance(entry(0, 0.0, {"abs": 0.1})) == 0.0
    assert relative_tolerance(entry("inf", "inf", {"abs": 0.0})) == 0.0
    assert ledger_page.tolerance_text(entry(2.0, 2.0, {"rel": 1e-9})) == "exact"
    assert ledger_page.tolerance_text(entry(2.0, 2.0, {"rel": 0.01})) == "±1 %"
    assert ledger_page.tolerance_text(entry(0, 0.0, {"abs": 5e-5})) == "±5e-05"
    assert ledger_page.tolerance_text(entry("Stable", "Stable", {"abs": 0.0})) == "exact"


finite = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False).filter(
    lambda x: x == 0 or abs(x) > 1e-12)


@given(finite, finite, st.floats(min_value=0, max_value=0.5), st.floats(min_value=0, max_value=1))
def test_band_within_is_the_ledger_rule(printed, regenerated, rel, abs_):
    """``within`` exactly when :func:`reports.ledger.within` says so, and the bands grow with
    the relative difference otherwise."""
    e = entry(printed, regenerated, {"rel": rel, "abs": abs_})
    claim = SimpleNamespace(value=float(printed), tolerance=e["tolerance"])
    d = difference(e)
    assert (d["band"] == "within") == ledger.within(regenerated, claim) == within_tolerance(e)
    r = relative_difference(e)
    if d["band"] != "within" and r is not None:
        f = abs(regenerated) / abs(printed)
        if f == 0 or f >= 10 or f <= 0.1:
            assert d["band"] == "x10"
        else:
            assert d["band"] == ("lt10" if r < 0.1 else "lt100" if r < 1 else "ge100")
    assert isinstance(difference_text(e), str) and difference_text(e)


# ---------------------------------------------------------------------------------------------
# the ledger view (synthetic entries)


def fake_entry(cid, status="reproduced", study="chX/s", settings=None, **kw):
    base = {"id": cid, "artifact": kw.pop("artifact", "Table 9.1"), "printed": 1.0,
            "scale": 1.0, "regenerated": 1.0, "corrected": None, "status": status,
            "basis": "computed", "basis_note": "", "quantity": "index", "diagnosis": "",
            "settings": settings or {}, "tolerance": {"rel": 0.01}, "tolerance_reason": "",
            "group": cid.rsplit("/", 1)[0], "group_status": status, "study": study,
            "note": ""}
    base.update(kw)
    return base


HORIZON = {"value": 20.0, "reason": "not printed; <b>responses</b> settle by 10 s"}


def fake_doc():
    claims = [
        fake_entry("T9.1/a/ISE", settings={"horizon": HORIZON}),
        fake_entry("T9.1/b/ISE", settings={"horizon": HORIZON}, regenerated=1.5,
                   status="differs-diagnosed", diagnosis="the thesis used another horizon"),
        fake_entry("T9.1/c/ISE", settings={"horizon": {"value": 30.0, "reason": "longer"}}),
        fake_entry("T9.2/x", study="chX/t", settings={"horizon": HORIZON}, artifact="Table 9.2"),
        fake_entry("T9.2/y", study=None, status="differs-undiagnosed", regenerated=None),
    ]
    return {"schema": 1, "claims": claims, "artifacts": [],
            "provenance": {"git": "abc", "git_dirty": False, "chapters": ["chX"],
                           "partial": False}}


def test_rows_hold_every_claim_once_in_ledger_order():
    doc = fake_doc()
    rows = ledger_page.ledger_rows(doc["claims"], {c["id"]: "chX" for c in doc["claims"]})
    assert [r["id"] for r in rows] == [c["id"] for c in doc["claims"]]
    assert [r["a"] for r in rows] == [claim_anchor(c["id"]) for c in doc["claims"]]
    b = rows[1]
    assert (b["b"], b["d"], b["st"], b["v"], b["dg"]) == (
        "lt100", "50 %", "differs-diagnosed", "differs-diagnosed",
        "the thesis used another horizon")
    assert rows[4]["b"] == "na" and rows[4]["r"] == "—" and rows[4]["sd"] == ""
    assert rows[0]["set"] == "horizon" and rows[4]["set"] == ""


def test_settings_are_listed_once_per_study():
    doc = fake_doc()
    settings = ledger_page.study_settings(doc["claims"])
    assert [s["study"] for s in settings] == ["chX/s", "chX/t"]
    s = settings[0]
    assert s["anchor"] == "settings-chx-s"
    assert [(e["name"], e["value"], e["claims"]) for e in s["entries"]] == [
        ("horizon", "20.0", 2), ("horizon", "30.0", 1)]
    assert s["entries"][0]["artifacts"] == ["Table 9.1"]
    keys = [(x["study"], e["name"], e["value"], e["reason"]) for x in settings
            for e in x["entries"]]
    assert len(keys) == len(set(keys))


def read_data(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    prefix = f"window.{ledger_page.DATA_GLOBAL} = "
    assert text.startswith(prefix) and text.endswith(";\n")
    return json.loads(text[len(prefix):-2])


def unpack(data: dict) -> list[dict]:
    out = []
    for r in data["rows"]:
        row = dict(zip(data["fields"], r, strict=True))
        for f in data["strings_fields"]:
            row[f] = data["strings"][row[f]]
        out.append(row)
    return out


def write_fake(dest: Path) -> None:
    doc = fake_doc()
    env = render.environment()
    common = {"chapters": [{"name": "chX", "label": "Chapter X"}], "partial": False,
              "provenance": doc["provenance"], "summary": ledger.summary(doc)}
    ledger_page.write_ledger(dest, env, doc=doc, claim_chapters={c["id"]: "chX"
                                                                 for c in doc["claims"]},
                             common=common)
    ledger_page.copy_static(dest)


def test_page_and_data_files(tmp_path):
    write_fake(tmp_path / "a")
    html = (tmp_path / "a" / "ledger.html").read_text(encoding="utf-8")
    data = read_data(tmp_path / "a" / ledger_page.DATA_FILE)
    rows = unpack(data)
    assert [r["id"] for r in rows] == [c["id"] for c in fake_doc()["claims"]]
    # the settings: once per study in the page (escaped; chX/s has it for two claims, chX/t
    # for one), never in the rows
    assert html.count("not printed; &lt;b&gt;responses&lt;/b&gt; settle by 10 s") == 2
    assert "<b>responses</b>" not in html
    assert "settle by 10 s" not in (tmp_path / "a" / ledger_page.DATA_FILE).read_text()
    assert 'id="settings-chx-s"' in html and 'id="settings-chx-t"' in html
    assert data["settings_anchors"] == {"chX/s": "settings-chx-s", "chX/t": "settings-chx-t"}
    # the page loads what the report ships (style.css is written by render.write_pages)
    for src in re.findall(r'(?:src|href)="([^"#?]+\.(?:js|css))"', html):
        assert src == "style.css" or (tmp_path / "a" / src).is_file(), src
    vendor = tmp_path / "a" / ledger_page.vendor_dir()
    assert (vendor / "LICENSE").is_file() and (vendor / "tabulator.min.js").is_file()
    # each filter offers the values present, with counts
    assert '<option value="differs-diagnosed">differs-diagnosed (1)</option>' in html
    assert '<option value="lt100">&lt; 100 % (1)</option>' in html
    # deterministic bytes
    write_fake(tmp_path / "b")
    for name in ("ledger.html", ledger_page.DATA_FILE):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


# ---------------------------------------------------------------------------------------------
# a real report (Chapter 2)


@pytest.fixture(scope="module")
def report(tmp_path_factory, seeded_build):
    out = tmp_path_factory.mktemp("ledger-report")
    result = seeded_build(out, chapters=["ch2"])
    assert result.summary["n_claims"] > 20
    return out / "report"


@pytest.mark.slow
def test_report_rows_match_the_ledger(report):
    doc = json.loads((report / "ledger.json").read_text(encoding="utf-8"))
    rows = unpack(read_data(report / ledger_page.DATA_FILE))
    assert [r["id"] for r in rows] == [c["id"] for c in doc["claims"]]
    assert len({r["a"] for r in rows}) == len(rows)
    for r, c in zip(rows, doc["claims"], strict=True):
        assert r["a"] == claim_anchor(c["id"]) and r["st"] == c["status"]
        assert r["v"] == ledger.verdict(c)
        assert r["ch"] == "ch2"
        if c["status"] in ledger.REPRODUCED:  # a reproduction is within tolerance
            assert r["b"] == "within", c["id"]
        elif c["status"].startswith("differs") and isinstance(c["regenerated"], (int, float)):
            assert r["b"] != "within", c["id"]
    html = (report / "ledger.html").read_text(encoding="utf-8")
    assert len(html) < 100_000  # the rows are data, not markup
    for s in ledger_page.study_settings(doc["claims"]):
        assert html.count(f'id="{s["anchor"]}"') == 1


# ---------------------------------------------------------------------------------------------
# in the browser


@pytest.fixture
def open_ledger(browser, report):
    pages = []

    def go(suffix: str = ""):
        ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
        page = ctx.new_page()
        page.set_default_timeout(30_000)
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        requests: list[str] = []
        page.on("request", lambda r: requests.append(r.url))
        page.goto((report / "ledger.html").as_uri() + suffix)
        page.wait_for_selector("body[data-ledger-ready]")
        page.errors, page.requests = errors, requests
        pages.append(ctx)
        return page

    yield go
    for ctx in pages:
        ctx.close()


def ledger_doc(report) -> dict:
    return json.loads((report / "ledger.json").read_text(encoding="utf-8"))


def count_text(page) -> str:
    return page.locator("#ledger-count").inner_text()


def shown_ids(page) -> list[str]:
    return page.eval_on_selector_all(
        "#ledger-table .tabulator-row", "rs => rs.map(r => r.querySelector('code').textContent)")


@pytest.mark.slow
def test_page_opens_offline_without_errors(open_ledger, report):
    page = open_ledger()
    n = len(ledger_doc(report)["claims"])
    assert count_text(page) == f"{n} claims"
    assert page.errors == []
    assert all(u.startswith("file://") for u in page.requests), page.requests
    assert len(shown_ids(page)) > 5
    # the header stays on top while the rows scroll: Tabulator's fixed header in its own box
    holder = page.locator("#ledger-table .tabulator-tableholder")
    header_y = page.locator("#ledger-table .tabulator-header").bounding_box()["y"]
    holder.evaluate("h => { h.scrollTop = h.scrollHeight / 2; }")
    page.wait_for_timeout(100)
    assert page.locator("#ledger-table .tabulator-header").bounding_box()["y"] == header_y
    assert shown_ids(page)[0] != ledger_doc(report)["claims"][0]["id"]


@pytest.mark.slow
def test_search_filters_rows_and_goes_into_the_url(open_ledger, report):
    page = open_ledger()
    claims = ledger_doc(report)["claims"]
    want = [c["id"] for c in claims if "t2.5/pid" in c["id"].lower()]
    assert 0 < len(want) < len(claims)
    page.fill("#search", "T2.5/PID")
    page.wait_for_function(f"document.getElementById('ledger-count').textContent"
                           f".startsWith('{len(want)} of')")
    assert set(shown_ids(page)) <= set(want)
    assert "q=T2.5%2FPID" in page.evaluate("location.search")
    # two words must both occur (in the id, the diagnosis, the notes ...)
    page.fill("#search", "T2.5/PID ERRATA")
    both = [c["id"] for c in claims if "t2.5/pid" in c["id"].lower()
            and "errata" in (c["diagnosis"] + c["note"]).lower()]
    page.wait_for_function(f"document.getElementById('ledger-count').textContent"
                           f".startsWith('{len(both)} of')")
    assert page.errors == []


@pytest.mark.slow
def test_filters_from_the_url_are_applied(open_ledger, report):
    claims = ledger_doc(report)["claims"]
    n = sum(c["status"] == "differs-diagnosed" for c in claims)
    assert 0 < n < len(claims)
    page = open_ledger("?status=differs-diagnosed&chapter=ch2")
    assert page.input_value("#status-filter") == "differs-diagnosed"
    assert count_text(page) == f"{n} of {len(claims)} claims match"
    by_id = {c["id"]: c for c in claims}
    assert all(by_id[i]["status"] == "differs-diagnosed" for i in shown_ids(page))
    page.select_option("#basis-filter", "computed")
    assert "basis=computed" in page.evaluate("location.search")
    assert "status=differs-diagnosed" in page.evaluate("location.search")
    page.click("#clear-filters")
    page.wait_for_function(f"document.getElementById('ledger-count').textContent"
                           f" === '{len(claims)} claims'")
    assert page.evaluate("location.search") == ""
    assert page.errors == []


@pytest.mark.slow
def test_anchor_link_highlights_its_row_even_when_filtered_out(open_ledger, report):
    claims = ledger_doc(report)["claims"]
    # the last claim hidden by the filter, below the first view: Tabulator has to scroll to it
    target = next(c for c in reversed(claims) if c["status"] != "differs-diagnosed")
    anchor = claim_anchor(target["id"])
    page = open_ledger(f"?status=differs-diagnosed#{anchor}")
    page.wait_for_function(f"document.body.getAttribute('data-ledger-target') === '{anchor}'")
    row = page.locator(f'#ledger-table .tabulator-row[id="{anchor}"]')
    assert "is-target" in row.get_attribute("class")
    assert page.input_value("#status-filter") == ""  # the filter that hid it is cleared
    box, holder = row.bounding_box(), page.locator(
        "#ledger-table .tabulator-tableholder").bounding_box()
    assert holder["y"] <= box["y"] and box["y"] + box["height"] <= holder["y"] + holder["height"]
    assert page.locator(".tabulator-row.is-target").count() == 1
    # a link inside the page moves the highlight
    other = claim_anchor(claims[0]["id"])
    page.evaluate(f"location.hash = '#{other}'")
    page.wait_for_function(f"document.body.getAttribute('data-ledger-target') === '{other}'")
    assert page.locator(".tabulator-row.is-target").count() == 1
    assert page.errors == []


@pytest.mark.slow
def test_sort_by_difference_and_settings_links(open_ledger, report):
    page = open_ledger()
    page.click("#ledger-table .tabulator-col[tabulator-field='dk'] .tabulator-col-title")
    page.click("#ledger-table .tabulator-col[tabulator-field='dk'] .tabulator-col-title")
    rows = unpack(read_data(report / ledger_page.DATA_FILE))
    largest = max((r for r in rows if r["dk"] is not None), key=lambda r: r["dk"])
    assert shown_ids(page)[0] == largest["id"]
    link = page.locator("#ledger-table a.setting").first
    if link.count():
        href = link.get_attribute("href")
        link.click()
        page.wait_for_function(f"document.getElementById('{href[1:]}').open")
    assert page.errors == []


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("PIDKIT_LEDGER_SCREENSHOT"), reason="on request")
def test_screenshot(open_ledger):  # pragma: no cover - a picture for people
    page = open_ledger("?band=lt10")
    page.screenshot(path=os.environ["PIDKIT_LEDGER_SCREENSHOT"])


# ---------------------------------------------------------------------------------------------
# links from the ledger: glossary entries, back to the chapter pages; one set of band colours


def test_glossary_anchor_rule():
    assert glossary_anchor("status", "reproduced") == "status-reproduced"
    assert glossary_anchor("basis", "as-printed-formula") == "basis-as-printed-formula"
    assert glossary_href("artifact", "not-regenerable") == "index.html#artifact-not-regenerable"
    assert glossary_anchor("band", "x10") == "band-x10"
    with pytest.raises(ValueError, match="unknown glossary kind"):
        glossary_anchor("verdict", "reproduced")
    with pytest.raises(ValueError, match="non-empty string"):
        glossary_anchor("status", "")


def test_chapter_places_take_the_first_place_in_page_order():
    fig_claim = {"id": "F9.1/peak"}
    chapters = [{"name": "chX", "studies": [
        {"tables": [{"id": "Table 9.1", "anchor": "table-9.1", "claim_ids": ["T9.1/a", "T9.1/b"]}],
         "figures": [{"id": "Figure 9.1", "anchor": "figure-9.1",
                      "claims": [fig_claim, {"id": "T9.1/a"}]}],
         "extra_tables": [{"title": "Equations", "anchor": "s-equations",
                           "claim_ids": ["Eq9.1/x"]}]}],
        "unplaced": [{"title": "Other claims", "anchor": "unplaced-other",
                      "claim_ids": ["T9.9/lost"]}]}]
    places = ledger_page.chapter_places(chapters)
    assert places == {
        "T9.1/a": {"href": "chX.html#table-9.1", "label": "Table 9.1"},
        "T9.1/b": {"href": "chX.html#table-9.1", "label": "Table 9.1"},
        "F9.1/peak": {"href": "chX.html#figure-9.1", "label": "Figure 9.1"},
        "Eq9.1/x": {"href": "chX.html#s-equations", "label": "Equations table"},
        "T9.9/lost": {"href": "chX.html#unplaced-other",
                      "label": "Other claims table (no study)"},
    }
    doc = fake_doc()
    rows = ledger_page.ledger_rows(doc["claims"], {}, {doc["claims"][0]["id"]: places["T9.1/a"]})
    assert (rows[0]["w"], rows[0]["wl"]) == ("chX.html#table-9.1", "Table 9.1")
    assert (rows[1]["w"], rows[1]["wl"]) == ("", "")  # a claim no chapter page shows


def css_rules(text: str) -> list[tuple[list[str], str]]:
    """(selectors, body) of every rule of a style sheet, @media blocks included."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"@media[^{]*\{((?:[^{}]*\{[^{}]*\})*)\s*\}", r"\1", text)
    return [([s.strip() for s in sel.split(",")], body)
            for sel, body in re.findall(r"([^{}]+)\{([^{}]*)\}", text)]


def test_band_colours_are_defined_once_for_both_pages():
    style = (render.TEMPLATES / "style.css").read_text(encoding="utf-8")
    ledger_css = (ledger_page.STATIC / "ledger.css").read_text(encoding="utf-8")
    ledger_js = (ledger_page.STATIC / "ledger.js").read_text(encoding="utf-8")
    for b in BANDS:
        cls = re.compile(rf"\.band-{re.escape(b)}(?![\w-])")
        defs = [(name, sel) for name, text in (("style.css", style), ("ledger.css", ledger_css))
                for sels, body in css_rules(text) for sel in sels
                if cls.search(sel) and "background" in body]
        # the colour of the pill once, in style.css; the claim cells' tints are td.claim.band-*
        pills = [d for d in defs if not d[1].startswith("td.claim")]
        assert pills == [("style.css", f".band-{b}")], (b, defs)
    assert not re.search(r"\.band(?![\w-])", ledger_css)  # no second pill class
    # the ledger draws its pills with style.css's classes, as the chapter pages do
    assert '"diff band-" + d.b' in ledger_js and '"band band-' not in ledger_js
    macros = (render.TEMPLATES / "_macros.html").read_text(encoding="utf-8")
    assert 'class="diff band-{{ c.band }}"' in macros


@pytest.mark.slow
def test_ledger_and_chapter_pages_use_the_same_band_and_glossary_names(report):
    ledger_html = (report / "ledger.html").read_text(encoding="utf-8")
    chapter = (report / "ch2.html").read_text(encoding="utf-8")
    index = (report / "index.html").read_text(encoding="utf-8")
    assert '<link rel="stylesheet" href="style.css">' in ledger_html  # via base.html
    for b in BANDS:
        assert f'class="diff band-{b}"' in ledger_html and f'class="diff band-{b}"' in chapter
    ids = set(re.findall(r'id="([^"]+)"', index))
    data = read_data(report / ledger_page.DATA_FILE)
    assert set(data["glossary"]) == {"status", "basis"}
    assert data["glossary"]["status"] == {s: glossary_href("status", s) for s in ledger.STATUSES}
    assert data["glossary"]["basis"] == {b: glossary_href("basis", b) for b in claims_mod.BASES}
    for hrefs in data["glossary"].values():
        for href in hrefs.values():
            page, _, frag = href.partition("#")
            assert page == "index.html" and frag in ids, href
    # the chapter page's badges link to the same entries (one anchor function for both)
    used = set(re.findall(r'href="index\.html#([^"]+)"', chapter))
    assert used and used <= ids
    assert {f"status-{s}" for s in Counter(r["st"] for r in unpack(data))} & used


class _Subtrees(HTMLParser):
    """For every element with an id: the hrefs of the links inside it (itself included)."""

    VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta",
            "source", "track", "wbr"}

    def __init__(self):
        super().__init__()
        self.stack: list[str | None] = []
        self.hrefs: dict[str, list[str]] = {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        ident = a.get("id")
        if ident is not None:
            self.hrefs.setdefault(ident, [])
        if tag == "a" and a.get("href"):
            for open_id in [*self.stack, ident]:
                if open_id is not None:
                    self.hrefs[open_id].append(a["href"])
        if tag not in self.VOID:
            self.stack.append(ident)

    def handle_endtag(self, tag):
        if tag not in self.VOID and self.stack:
            self.stack.pop()


@pytest.mark.slow
def test_every_ledger_row_links_back_to_where_its_chapter_page_shows_it(report):
    rows = unpack(read_data(report / ledger_page.DATA_FILE))
    pages: dict[str, _Subtrees] = {}
    for r in rows:
        assert r["w"], f"{r['id']}: no place on its chapter page"
        page, _, anchor = r["w"].partition("#")
        assert page == f"{r['ch']}.html"
        if page not in pages:
            pages[page] = _Subtrees()
            pages[page].feed((report / page).read_text(encoding="utf-8"))
        ids = pages[page].hrefs
        assert anchor in ids, r["w"]
        # the element there shows this very claim: its cell links to the claim's ledger row
        assert f"ledger.html#{r['a']}" in ids[anchor], (r["id"], r["w"])
        assert r["wl"]
    kinds = Counter(r["wl"].split(" ")[0] for r in rows)
    assert kinds["Table"] > 0 and kinds["Equations"] > 0, kinds


@pytest.mark.slow
def test_back_link_and_glossary_links_in_the_browser(open_ledger, report):
    rows = unpack(read_data(report / ledger_page.DATA_FILE))
    page = open_ledger()
    first = page.locator("#ledger-table .tabulator-row").first
    back = first.locator("a.back")
    assert back.get_attribute("href") == rows[0]["w"]
    assert first.locator("a.badge").first.get_attribute("href") == \
        data_glossary(report)["status"][rows[0]["st"]]
    assert first.locator("a.basis").get_attribute("href") == \
        data_glossary(report)["basis"][rows[0]["ba"]]
    # the pill colours are the chapter page's
    colour = "e => getComputedStyle(e).backgroundColor"
    ledger_colours = {b: page.locator(f"#band-legend .band-{b}").evaluate(colour) for b in BANDS}
    back.click()
    page.wait_for_load_state("load")
    assert page.url.endswith(rows[0]["w"])
    anchor = rows[0]["w"].partition("#")[2]
    assert page.locator(f'[id="{anchor}"]').count() == 1
    assert page.locator(f'[id="{anchor}"] a[href="ledger.html#{rows[0]["a"]}"]').count() >= 1
    chapter_colours = {b: page.locator(f"#legend .band-{b}").first.evaluate(colour)
                       for b in BANDS}
    assert ledger_colours == chapter_colours
    assert len(set(ledger_colours.values())) == len(BANDS)
    assert page.errors == []


def data_glossary(report) -> dict:
    return read_data(report / ledger_page.DATA_FILE)["glossary"]


def test_expression_values_read_as_on_the_chapter_pages():
    """A printed/regenerated expression string shows in the readable spelling of the chapter
    pages (``Kd1·w^2``), the exact value (``rf``) keeps SymPy's str form."""
    c = {"id": "Eq5.137/x", "artifact": "(5.137)", "printed": "Kd1*w**2",
         "regenerated": "Kd1*w**2 - Ki1", "corrected": None, "status": "differs-diagnosed",
         "tolerance": {"abs": 0.0}, "scale": 1.0}
    row = ledger_page.ledger_rows([c], {"Eq5.137/x": "ch5"})[0]
    assert row["p"] == "Kd1·w^2" and row["r"] == "Kd1·w^2 - Ki1"
    assert row["rf"] == "Kd1*w**2 - Ki1" and "**" not in row["p"] + row["r"]
