"""The built report in a real browser: Playwright driving Debian's Chromium (``executable_path``;
browsers cannot be downloaded here) opens every HTML page of a report from ``file://``.

Checked on every page: no console error and no uncaught script error; every ``<a href>`` to a
local file resolves, and its ``#anchor`` exists in the target page (for ``ledger.html#claim-…``
the anchors are those of the ledger's rows, drawn by Tabulator only when in view: read from
``ledger-data.js``); every ``<img src>``, ``<script src>`` and ``<link href>`` is a local file
that exists (the report works offline); no request leaves ``file://``; the visible text
(``document.body.innerText`` after KaTeX ran, code blocks left out) shows no raw LaTeX command
and no Python-syntax power ``**``; every formula (``[data-tex]``) was rendered by KaTeX; its
plain-text form (shown in print, ``data-text``) has neither, nor Python's ``*`` and
``sqrt(``; and the page opened with JavaScript off (what a reader without it, or a text
browser, sees: every formula as its plain text) shows no raw LaTeX and no ``**`` either.

The ledger page: the search box filters the rows (every shown row holds the words; a word
no claim has leaves none and says so), the status and chapter filters show exactly the claims
of that status / chapter (counted from ``ledger.json`` and ``ledger-data.js``), a filter change
rewrites the address bar, ``ledger.html?status=…&chapter=…`` opens filtered, and
``ledger.html#claim-…`` scrolls to that claim's row and highlights it.

The report: ``PIDKIT_BROWSER_REPORT=<report folder>`` (e.g. a full report built with
``pidkit build --out /tmp/x``, then ``/tmp/x/report``) tests that one; otherwise Chapters 2 and
3 are built (cold, no cache: about 30 s on two busy cores) into a temporary folder, and the
pages are visited once (module fixtures; one Chromium).  Chapter 2
has the rule tables and Chapter 3 the most formulas (symbolic derivations in tables and text),
the pages where raw LaTeX and ``**`` were seen; with them the index, ledger, errata and
provenance pages are all built.  Chapter 4 alone takes about as long as both (its study ~27 s);
Chapters 5 and 6 take minutes cold, too long for every run.  What they show that Chapters 2 and
3 do not (a claim whose printed value is an expression, ``Kd1*w**2``; a formula given as LaTeX
with its text in SymPy's str form, as the Chapter 6 model table does; equations with a LaTeX
left side; matrices; a note made from an expression) is built from a small fixture study
(:data:`FIXTURE_CLAIMS`, :func:`fixture_study`, a second report in about a second), and the
text checks run on its page too.  With ``PIDKIT_BROWSER_REPORT`` set to a full report they
cover Chapters 5 and 6 themselves.

First paint is measured in ``benchmarks/bench_report_pages.py``, never asserted here.

Chromium missing: the tests fail under CI (``.ci/run`` installs it) and are skipped locally
with the reason.
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
import sympy

from derive import plaintext
from reports import catalogue, content, pipeline
from reports.study import StudyOutput, StudySpec

#: one worker runs them all under ``pytest -n`` (``--dist loadgroup``): one Chromium at a time
pytestmark = [pytest.mark.xdist_group("browser"), pytest.mark.slow]

CHAPTERS = ["ch2", "ch3"]
WAIT = 60_000  # ms: loading a page
CHANGE = 30_000  # ms: the ledger answering a filter (seconds on a busy machine, not minutes)
#: a LaTeX control word as it would show if left unrendered: ``\frac``, ``\omega``, ``\left``
RAW_LATEX = re.compile(r"\\[a-zA-Z]+")
#: a power in Python syntax: ``l**2``, ``(s + 1)**3``
PY_POWER = re.compile(r"\*\*")
#: Python's product, square root and matrix in a formula's plain text: ``l*m``, ``sqrt(x)``,
#: ``Matrix([[...]])``
PY_PRODUCT = re.compile(r"\*|\bsqrt\(|\bMatrix\(")

#: the page's text without code blocks (``code``, ``pre``, ``kbd``, ``samp``: source text on
#: purpose), read with innerText so that only what is rendered counts
VISIBLE_TEXT_JS = """() => {
    const hidden = [];
    for (const e of document.querySelectorAll('code, pre, kbd, samp')) {
        hidden.push([e, e.style.display]);
        e.style.display = 'none';
    }
    const text = document.body.innerText;
    for (const [e, d] of hidden) { e.style.display = d; }
    return text;
}"""

COLLECT_JS = """() => {
    const abs = (e, attr) => e[attr] || '';
    const where = e => {
        const h = e.parentElement ? e.parentElement.closest('[id]') : null;
        const text = (e.getAttribute('data-text') ?? e.textContent).trim().slice(0, 60);
        return (h ? '#' + h.id + ' ' : '') + e.tagName.toLowerCase()
            + (text ? ' "' + text + '"' : '');
    };
    return {
        ids: Array.from(document.querySelectorAll('[id]'), e => e.id)
            .concat(Array.from(document.querySelectorAll('a[name]'), e => e.name)),
        links: Array.from(document.querySelectorAll('a[href]'),
                          e => [e.getAttribute('href'), abs(e, 'href'), where(e)]),
        resources: [].concat(
            Array.from(document.querySelectorAll('img[src]'),
                       e => [e.getAttribute('src'), abs(e, 'src'), where(e)]),
            Array.from(document.querySelectorAll('script[src]'),
                       e => [e.getAttribute('src'), abs(e, 'src'), where(e)]),
            Array.from(document.querySelectorAll('link[href]'),
                       e => [e.getAttribute('href'), abs(e, 'href'), where(e)])),
        formulas: Array.from(document.querySelectorAll('[data-tex]'), e => ({
            tex: e.getAttribute('data-tex').slice(0, 120),
            text: e.getAttribute('data-text') ?? e.textContent,
            rendered: e.classList.contains('rendered'),
            where: where(e)})),
    };
}"""


@pytest.fixture(scope="module")
def report(tmp_path_factory, request) -> Path:
    given = os.environ.get("PIDKIT_BROWSER_REPORT")
    if given:
        path = Path(given)
        assert (path / "index.html").is_file(), f"PIDKIT_BROWSER_REPORT={given}: no index.html"
        return path
    out = tmp_path_factory.mktemp("browser-report")
    result = request.getfixturevalue("seeded_build")(out, chapters=CHAPTERS)
    assert not result.crashed, result.crashed
    return out / "report"


#: The fixture chapter: claims of the forms Chapters 5 and 6 print (see the module docstring).
FIXTURE_CLAIMS = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "fx/Ki1"
artifact = "Eq. 9.137"
printed = "Kd1*w**2"
quantity = "exact"

[[claim]]
id = "fx/Kp2"
artifact = "Eq. 9.146"
printed = "(a3 + w**2)/b2"
quantity = "exact"
diagnosis = "the printed formula drops a3 (fixture)"

[[claim]]
id = "fx/gain"
artifact = "Table 9.1"
printed = 2.0
"""

FIXTURE_CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\n"
    "Table\t9.1\t9\tcomputed\tGains for $\\pm 50\\%$ uncertainty\n",
    "browser-fixture-catalogue",
)


def fixture_study(settings):
    """Formulas and values as the Chapter 5 and 6 studies make them."""
    s, w, K, zeta, omega_n = sympy.symbols("s w K zeta omega_n")
    l_, m_, psi = sympy.symbols("l m psi")
    Kd1, a3, b2 = sympy.symbols("Kd1 a3 b2")
    tf = K / (s**3 + 2 * zeta * omega_n * s**2 + omega_n**2 * s + 1)
    A = sympy.Matrix([[0, 1, 0], [0, 0, 1], [-1, -omega_n**2, -2 * zeta * omega_n]])
    out = StudyOutput()
    out.value("fx/Ki1", sympy.sstr(Kd1 * w**2))
    out.value("fx/Kp2", sympy.sstr(w**2 / b2), corrected=sympy.sstr((a3 + w**2) / b2))
    out.value("fx/gain", 2.0)
    out.table("Table 9.1", "Gains", ["name", "printed", "derived", "gain"], [
        # as the Chapter 6 model table: LaTeX with its text in SymPy's str form
        ["(9.1)", content.math(tex=sympy.latex(tf), text=sympy.sstr(tf)),
         content.math(tf.subs(zeta, sympy.Rational(1, 2))), {"claim": "fx/gain"}],
        ["(9.2)", content.math(tex=sympy.latex(A), text=sympy.sstr(A)),
         content.math(sympy.sqrt(l_**2 * m_**2 + psi) / psi),
         {"value": 1.5}],
    ])
    out.artifact("Table 9.1", "regenerated")
    out.section(
        "Formulas",
        content.p("As Chapter 5's model: ",
                  content.equation("b2", sympy.Symbol("k_a") * l_ * m_ / psi, lhs_tex="b_2"),
                  " and ", content.equation("K_p(ω)", (a3 + w**2) / b2, lhs_tex=r"K_p(\omega)")),
        content.ul(content.math(sympy.expand((s + omega_n) ** 6)),
                   content.math(sympy.Eq(sympy.Symbol("lambda4"), -zeta * omega_n))),
        content.p("A note made from an expression: C (sI - A)^-1 B is "
                  + plaintext.plain(tf) + "."),
    )
    return out


@pytest.fixture(scope="module")
def fixture_report(tmp_path_factory, project_dirs) -> Path:
    """A one-chapter report of :func:`fixture_study` (about a second)."""
    tmp = tmp_path_factory.mktemp("browser-fixture")
    claims, root = project_dirs(tmp, {"ch9.toml": FIXTURE_CLAIMS})
    spec = StudySpec("ch9", "fixture", "9.1 Formulas as Chapters 5 and 6 make them",
                     fixture_study, {}, __name__)
    result = pipeline.build(registry={"ch9": [spec]}, claims_dir=claims,
                            catalogue=FIXTURE_CATALOGUE, root=root, out=tmp / "build")
    assert not result.crashed, result.crashed
    return tmp / "build" / "report"


def _ledger_data(report: Path) -> dict:
    text = (report / "ledger-data.js").read_text("utf-8").strip()
    head = "window.PIDKIT_LEDGER = "
    assert text.startswith(head) and text.endswith(";"), "ledger-data.js: unexpected form"
    data = json.loads(text[len(head):-1])
    return {"fields": data["fields"],
            "rows": [dict(zip(data["fields"], r, strict=True)) for r in data["rows"]]}


@pytest.fixture(scope="module")
def ledger_rows(report) -> list[dict]:
    """The rows of ``ledger-data.js`` as dicts (long-text fields left as string indexes)."""
    return _ledger_data(report)["rows"]


def _open(browser, url: str, ledger: bool = False):
    """``(context, page, problems)``: the page loaded (and, for the ledger, its table built),
    with its console errors, uncaught errors and requests that left ``file://`` or failed
    collected in ``problems``."""
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = ctx.new_page()
    page.set_default_timeout(WAIT)
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url} "
                                                       f"({r.failure})"))
    page.on("request", lambda r: problems.append(f"request off file://: {r.url}")
            if not r.url.startswith(("file://", "data:", "blob:", "about:")) else None)
    page.goto(url, wait_until="load")
    if ledger:
        page.wait_for_selector("body[data-ledger-ready]")
    return ctx, page, problems


def _visit_all(browser, report: Path, pages=None) -> dict[str, dict]:
    out = {}
    for path in sorted(report.glob("*.html")) if pages is None else pages:
        ctx, page, problems = _open(browser, path.as_uri(), ledger=path.name == "ledger.html")
        try:
            # lazy figures: bring each into view so that a broken one fails to load here too
            page.evaluate("""async () => {
                for (const img of document.querySelectorAll('img[loading=lazy]')) {
                    img.loading = 'eager';
                }
            }""")
            page.wait_for_load_state("load")
            page.wait_for_function("Array.from(document.images).every(i => i.complete)")
            info = page.evaluate(COLLECT_JS)
            info["broken_images"] = page.evaluate(
                "Array.from(document.images).filter(i => i.complete && i.naturalWidth === 0)"
                ".map(i => i.getAttribute('src'))")
            info["text"] = page.evaluate(VISIBLE_TEXT_JS)
            info["problems"] = list(problems)
        finally:
            ctx.close()
        out[path.name] = info
    return out


@pytest.fixture(scope="module")
def visits(browser, report) -> dict[str, dict]:
    """Every HTML page of the report, opened once: ``{name: {"problems", "ids", "links",
    "resources", "formulas", "text"}}``."""
    return _visit_all(browser, report)


@pytest.fixture(scope="module")
def fixture_visits(browser, fixture_report) -> dict[str, dict]:
    """The fixture chapter's page, opened once (as :func:`visits`)."""
    return _visit_all(browser, fixture_report, [fixture_report / "ch9.html"])


def _visible_without_js(browser, pages) -> dict[str, str]:
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000},
                              java_script_enabled=False)
    out = {}
    try:
        for path in pages:
            page = ctx.new_page()
            page.set_default_timeout(WAIT)
            page.goto(path.as_uri(), wait_until="load")
            # Playwright's own evaluation still runs; the page's scripts (KaTeX) did not
            assert page.evaluate("document.querySelectorAll('.math.rendered').length") == 0
            out[path.name] = page.evaluate(VISIBLE_TEXT_JS)
            page.close()
    finally:
        ctx.close()
    return out


@pytest.fixture(scope="module")
def texts_without_js(browser, report, fixture_report) -> dict[str, str]:
    """The visible text of every page (and the fixture chapter's) with JavaScript off."""
    pages = sorted(report.glob("*.html"))
    texts = _visible_without_js(browser, pages)
    texts.update({f"fixture:{k}": v for k, v in
                  _visible_without_js(browser, [fixture_report / "ch9.html"]).items()})
    return texts


@pytest.fixture(scope="module", params=["report", "fixture"])
def checked_visits(request) -> dict[str, dict]:
    """The report's pages, then the fixture chapter's (the text checks run on both)."""
    return request.getfixturevalue("visits" if request.param == "report" else "fixture_visits")


def test_every_page_is_visited(report, visits):
    expected = {"index.html", "ledger.html", "errata.html", "derivations.html",
                "provenance.html"}
    expected |= {p.name for p in report.glob("ch*.html")}
    assert expected <= set(visits), sorted(expected - set(visits))
    assert any(n.startswith("ch") for n in visits), "no chapter page"


def test_no_console_or_script_errors(visits):
    bad = {name: v["problems"] for name, v in visits.items() if v["problems"]}
    assert not bad, json.dumps(bad, indent=1)


def _local(report: Path, url: str) -> tuple[Path, str] | None:
    """``(file, fragment)`` of a ``file://`` URL, ``None`` for another scheme."""
    parts = urlsplit(url)
    if parts.scheme != "file":
        return None
    return Path(unquote(parts.path)), unquote(parts.fragment)


def _ids_of(report: Path, target: Path, visits: dict, ledger_anchors: set[str]) -> set[str]:
    ids = set(visits[target.name]["ids"]) if target.parent == report and \
        target.name in visits else _html_ids(target)
    if target == report / "ledger.html":
        ids |= ledger_anchors
    return ids


def _html_ids(path: Path) -> set[str]:
    text = path.read_text("utf-8", errors="replace")
    return set(re.findall(r'\b(?:id|name)="([^"]+)"', text))


def test_links_resolve(report, visits, ledger_rows):
    anchors = {r["a"] for r in ledger_rows}
    bad = []
    checked = 0
    for name, v in visits.items():
        for raw, url, where in v["links"]:
            loc = _local(report, url)
            if loc is None:
                if not url.startswith(("mailto:", "http:", "https:")):
                    bad.append(f"{name}: {where}: href={raw!r}: unexpected scheme")
                continue
            target, fragment = loc
            checked += 1
            if not target.exists():
                bad.append(f"{name}: {where}: href={raw!r}: no file {target}")
                continue
            if fragment and target.suffix == ".html" and \
                    fragment not in _ids_of(report, target, visits, anchors):
                bad.append(f"{name}: {where}: href={raw!r}: no id {fragment!r} in {target.name}")
    assert checked > 0
    assert not bad, f"{len(bad)} broken links:\n" + "\n".join(bad[:80])


def test_images_scripts_and_styles_are_local_files(report, visits):
    bad = []
    for name, v in visits.items():
        for raw, url, where in v["resources"]:
            loc = _local(report, url)
            if loc is None:
                bad.append(f"{name}: {where}: {raw!r} is not a local file (offline report)")
            elif not loc[0].is_file():
                bad.append(f"{name}: {where}: {raw!r}: no file {loc[0]}")
        bad += [f"{name}: image {src!r} did not load" for src in v["broken_images"]]
    assert not bad, "\n".join(bad[:80])


def _hits(pattern: re.Pattern, text: str, width: int = 40) -> list[str]:
    return [text[max(0, m.start() - width):m.end() + width].replace("\n", " ")
            for m in pattern.finditer(text)]


@pytest.mark.parametrize("pattern", [RAW_LATEX, PY_POWER], ids=["raw-latex", "python-power"])
def test_visible_text_has_no_raw_latex_or_python_powers(checked_visits, pattern):
    bad = {name: _hits(pattern, v["text"]) for name, v in checked_visits.items()}
    bad = {name: hits for name, hits in bad.items() if hits}
    assert not bad, "\n".join(f"{name} ({len(h)}): " + " | ".join(h[:8])
                              for name, h in bad.items())


@pytest.mark.parametrize("pattern", [RAW_LATEX, PY_POWER], ids=["raw-latex", "python-power"])
def test_text_without_javascript_has_no_raw_latex_or_python_powers(texts_without_js, pattern):
    """With JavaScript off every formula shows its plain text: readable, not LaTeX or Python."""
    assert any("·" in t or "^" in t for t in texts_without_js.values()), "no formula text seen"
    bad = {name: _hits(pattern, t) for name, t in texts_without_js.items()}
    bad = {name: hits for name, hits in bad.items() if hits}
    assert not bad, "\n".join(f"{name} ({len(h)}): " + " | ".join(h[:8])
                              for name, h in bad.items())


def test_formulas_are_rendered_by_katex(checked_visits):
    n = sum(len(v["formulas"]) for v in checked_visits.values())
    assert n > 0, "no formula ([data-tex]) on any page"
    bad = [f"{name}: {f['where']}: KaTeX did not render {f['tex']!r}"
           for name, v in checked_visits.items() for f in v["formulas"] if not f["rendered"]]
    assert not bad, f"{len(bad)} of {n} formulas:\n" + "\n".join(bad[:60])


def test_formula_plain_text_has_no_raw_latex_or_python_syntax(checked_visits):
    bad = []
    n = 0
    for name, v in checked_visits.items():
        for f in v["formulas"]:
            n += 1
            for pattern, what in ((RAW_LATEX, "raw LaTeX"), (PY_POWER, "'**'"),
                                  (PY_PRODUCT, "'*', 'sqrt(' or 'Matrix('")):
                if pattern.search(f["text"] or ""):
                    bad.append(f"{name}: {f['where']}: plain text has {what}: {f['text'][:120]!r}")
    assert n > 0, "no formula on any page"
    assert not bad, f"{len(bad)} formulas:\n" + "\n".join(bad[:60])


def test_fixture_expression_values_are_shown_readably(fixture_visits):
    """The printed expressions of the fixture's claims (Chapter 5's form) read as formulas."""
    text = fixture_visits["ch9.html"]["text"]
    assert "Kd1·w^2" in text and "(a3 + w^2)/b2" in text and "w^2/b2" in text
    formulas = [f["text"] for f in fixture_visits["ch9.html"]["formulas"]]
    assert "[0, 1, 0; 0, 0, 1; -1, -ω_n^2, -2·ω_n·ζ]" in formulas  # a matrix given in str form


# -- the ledger page ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ledger_json(report) -> dict:
    return json.loads((report / "ledger.json").read_text("utf-8"))


def _ledger(browser, report: Path, query: str = ""):
    return _open(browser, (report / "ledger.html").as_uri() + query, ledger=True)


ACTIVE_JS = """() => {
    const t = Tabulator.findTable('#ledger-table')[0];
    return t.getData('active').map(r => ({a: r.a, id: r.id, st: r.st, ch: r.ch, hay: r._hay}));
}"""


def _count_text(page) -> str:
    return page.locator("#ledger-count").inner_text()


def _wait_count(page, old: str) -> str:
    page.wait_for_function("old => document.getElementById('ledger-count').textContent !== old",
                           arg=old, timeout=CHANGE)
    return _count_text(page)


def test_ledger_lists_every_claim(browser, report, ledger_json):
    ctx, page, problems = _ledger(browser, report)
    try:
        active = page.evaluate(ACTIVE_JS)
        assert len(active) == len(ledger_json["claims"])
        assert {r["id"] for r in active} == {c["id"] for c in ledger_json["claims"]}
        assert _count_text(page) == f"{len(active)} claims"
        assert page.locator("#ledger-table .tabulator-row").count() > 0
    finally:
        ctx.close()
    assert not problems, problems


def test_ledger_search_filters_rows(browser, report, ledger_json):
    claims = ledger_json["claims"]
    # a word of a claim id that a few claims, not all, have
    words = Counter(w for c in claims for w in set(re.findall(r"[A-Za-z]{3,}", c["id"].lower())))
    word = next(w for w, n in sorted(words.items(), key=lambda kv: (kv[1], kv[0]))
                if 1 < n < len(claims))
    ctx, page, problems = _ledger(browser, report)
    try:
        old = _count_text(page)
        page.fill("#search", word)
        text = _wait_count(page, old)
        active = page.evaluate(ACTIVE_JS)
        assert 0 < len(active) < len(claims)
        assert all(word in r["hay"] for r in active), word
        # every claim whose id has the word is shown (other fields may add more)
        having = {c["id"] for c in claims if word in c["id"].lower()}
        assert having <= {r["id"] for r in active}
        assert text == f"{len(active)} of {len(claims)} claims match"
        assert f"q={word}" in page.url
        # the rows drawn are rows that match
        drawn = page.eval_on_selector_all("#ledger-table .tabulator-row", "rs => rs.map(r => r.id)")
        assert drawn and set(drawn) <= {r["a"] for r in active}
        # a word no claim has
        old = _count_text(page)
        page.fill("#search", "zzqxnotaclaimzz")
        _wait_count(page, old)
        assert page.evaluate(ACTIVE_JS) == []
        assert page.locator("#ledger-table").inner_text().find("No claim matches") >= 0
        # cleared: all again
        old = _count_text(page)
        page.click("#clear-filters")
        assert _wait_count(page, old) == f"{len(claims)} claims"
    finally:
        ctx.close()
    assert not problems, problems


def _chapters(ledger_rows) -> Counter:
    return Counter(r["ch"] for r in ledger_rows)


def test_ledger_status_and_chapter_filters(browser, report, ledger_json, ledger_rows):
    statuses = Counter(c["status"] for c in ledger_json["claims"])
    chapters = _chapters(ledger_rows)
    chapter_of = {r["id"]: r["ch"] for r in ledger_rows}
    status = min(statuses, key=lambda s: (statuses[s], s))
    chapter = max(chapters, key=lambda c: (chapters[c], c))
    ctx, page, problems = _ledger(browser, report)
    try:
        old = _count_text(page)
        page.select_option("#status-filter", status)
        _wait_count(page, old)
        active = page.evaluate(ACTIVE_JS)
        assert len(active) == statuses[status]
        assert {r["st"] for r in active} == {status}
        assert f"status={status}" in page.url

        old = _count_text(page)
        page.select_option("#chapter-filter", chapter)
        both = sum(1 for c in ledger_json["claims"]
                   if c["status"] == status and chapter_of[c["id"]] == chapter)
        if both != statuses[status]:
            _wait_count(page, old)
        active = page.evaluate(ACTIVE_JS)
        assert len(active) == both
        assert all(r["st"] == status and r["ch"] == chapter for r in active)
        assert f"chapter={chapter}" in page.url

        old = _count_text(page)
        page.select_option("#status-filter", "")
        _wait_count(page, old)
        active = page.evaluate(ACTIVE_JS)
        assert len(active) == chapters[chapter]
        assert {r["ch"] for r in active} == {chapter}
        assert "status=" not in page.url
    finally:
        ctx.close()
    assert not problems, problems


def test_ledger_url_opens_filtered(browser, report, ledger_json, ledger_rows):
    chapter_of = {r["id"]: r["ch"] for r in ledger_rows}
    pairs = Counter((c["status"], chapter_of[c["id"]]) for c in ledger_json["claims"])
    (status, chapter), n = max(pairs.items(), key=lambda kv: (kv[1], kv[0]))
    ctx, page, problems = _ledger(browser, report, f"?status={status}&chapter={chapter}")
    try:
        assert page.locator("#status-filter").input_value() == status
        assert page.locator("#chapter-filter").input_value() == chapter
        active = page.evaluate(ACTIVE_JS)
        assert len(active) == n
        assert all(r["st"] == status and r["ch"] == chapter for r in active)
        total = len(ledger_json["claims"])
        assert _count_text(page) == (f"{total} claims" if n == total
                                     else f"{n} of {total} claims match")
    finally:
        ctx.close()
    assert not problems, problems


def test_ledger_claim_anchor_highlights_its_row(browser, report, ledger_rows):
    row = ledger_rows[len(ledger_rows) * 2 // 3]  # far down: the table must scroll to it
    # also through a filter that hides it: the filter is cleared
    other = next(s for s in sorted({r["st"] for r in ledger_rows}) if s != row["st"]) \
        if len({r["st"] for r in ledger_rows}) > 1 else None
    query = f"?status={other}" if other else ""
    ctx, page, problems = _ledger(browser, report, f"{query}#{row['a']}")
    try:
        page.wait_for_function("a => document.body.getAttribute('data-ledger-target') === a",
                               arg=row["a"], timeout=CHANGE)
        target = page.locator("#ledger-table .tabulator-row.is-target")
        assert target.count() == 1
        assert target.get_attribute("id") == row["a"]
        assert row["id"] in target.inner_text()
        box = target.bounding_box()
        assert box is not None and 0 <= box["y"] < 1000 and box["height"] > 0, box
        if other:
            assert page.locator("#status-filter").input_value() == ""
    finally:
        ctx.close()
    assert not problems, problems
