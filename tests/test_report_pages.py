"""The report's pages (issue 14): claim cells, footnotes, every claim on its chapter page, formulas
in full, escaping of study output, the thesis named on the index, the errata page.

Fake studies and claims in ``tmp_path`` (the real studies take minutes); the errata and thesis
data are the project's own files (``reports/data/``).
"""

from __future__ import annotations

import json
import re
from html import unescape
from html.parser import HTMLParser
from pathlib import Path

import pytest
import sympy

from derive import plaintext
from reports import cache, catalogue, content, errata, pages, pipeline
from reports.anchors import claim_anchor
from reports.difference import BANDS
from reports.study import StudyOutput, StudySpec

SHARED = Path(__file__).resolve().parents[2] / "shared" / "thesis"

CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\n"
    "Table\t7.1\t7\tcomputed\tPerformance indices\n"
    "Figure\t7.1\t7\tcomputed\tStep responses\n"
    "Table\t7.2\t7\tcomputed\tFormulas\n",
    "test-catalogue",
)

CH7 = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "t/ok"
artifact = "Table 7.1"
printed = 0.5

[[claim]]
id = "t/far"
artifact = "Table 7.1"
printed = 1.0
diagnosis = "the thesis used a different horizon (ERRATA: the horizon is never printed)"

[[claim]]
id = "t/near"
artifact = "Table 7.1"
printed = 2.0
diagnosis = "the thesis used a different horizon (ERRATA: the horizon is never printed)"

[[claim]]
id = "t/open"
artifact = "Table 7.1"
printed = 3.0

[[claim]]
id = "t/rig"
artifact = "Table 7.1"
printed = 7.0
kind = "hardware"
diagnosis = "measured on the rig"

[[claim]]
id = "eq/gain"
artifact = "Eq. 7.4"
printed = 4.0
diagnosis = "(7.4) uses a1 where a2 belongs"

[[claim]]
id = "sec/peak"
artifact = "Section 7.2"
printed = 1.25

[[claim]]
id = "fig/settling"
artifact = "Figure 7.1"
printed = 2.5
diagnosis = "read off the figure"

[[claim]]
id = "t/missing"
artifact = "Table 7.1"
printed = 9.0

[[claim]]
id = "eq/expr"
artifact = "Eq. 7.5"
printed = "Kd*omega**2"
quantity = "exact"
"""

#: A long derived expression: its full text must reach the page, the CSV and the LaTeX.
X, Y = sympy.symbols("x y")
LONG = sympy.expand((X + 2 * Y + 3) ** 7)
FORGED = '<script>alert("forged")</script>'


def study(settings):
    out = StudyOutput()
    out.value("t/ok", 0.5)
    out.value("t/far", 1.0e4)
    out.value("t/near", 2.1)
    out.value("t/open", 3.3)
    out.value("t/rig", 6.9, note="simulated counterpart")
    out.value("eq/gain", 4.4)
    out.value("sec/peak", 1.25)
    out.value("fig/settling", 2.6)
    out.value("eq/expr", "Kd*omega**2", corrected="(a3 + omega**2)/b2")
    out.table("Table 7.1", "Indices", ["Case", "ISE"], [
        ["ok", {"claim": "t/ok"}], ["far", {"claim": "t/far"}], ["near", {"claim": "t/near"}],
        ["open", {"claim": "t/open"}], ["rig", {"claim": "t/rig"}],
        ["missing", {"claim": "t/missing"}]])
    out.table("Table 7.2", "Derived formulas", ["name", "formula"],
              [["long", content.math(LONG)], ["short", content.math(X**2 * Y**2)]])
    out.figure("Figure 7.1", "Step responses", [
        {"title": "(a)", "xlabel": "t", "ylabel": "y",
         "series": [{"label": "y", "x": [0, 1, 2], "y": [0, 1, 1], "style": "-"}]}])
    out.artifact("Table 7.1", "regenerated")
    out.artifact("Table 7.2", "regenerated")
    out.artifact("Figure 7.1", "regenerated")
    out.section("Derivation", content.p("The gain is ", content.equation("K_p", LONG / X), "."),
                content.ul("plain", [content.code("code"), " and ", content.sub("sub")]),
                "a plain <b>string</b> is a paragraph of text")
    return out


@pytest.fixture(scope="module")
def project(tmp_path_factory, project_dirs):
    tmp = tmp_path_factory.mktemp("pages")
    claims, root = project_dirs(tmp, {"ch7.toml": CH7})
    spec = StudySpec("ch7", "pages", "7.1 The study", study, {}, __name__)
    kw = {"registry": {"ch7": [spec]}, "claims_dir": claims, "catalogue": CATALOGUE,
          "root": root, "out": tmp / "build"}
    pipeline.build(**kw)
    report = tmp / "build" / "report"
    return {"kw": kw, "report": report, "ch7": (report / "ch7.html").read_text("utf-8"),
            "ledger": json.loads((report / "ledger.json").read_text("utf-8"))}


class Links(HTMLParser):
    """Every href and id of a page, and the text of each element with an id."""

    def __init__(self):
        super().__init__()
        self.hrefs: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "href" in a:
            self.hrefs.append(a["href"])
        if "id" in a:
            self.ids.add(a["id"])


def links(html: str) -> Links:
    p = Links()
    p.feed(html)
    return p


def test_every_claim_of_the_chapter_links_to_its_ledger_row(project):
    page = links(project["ch7"])
    ids = [c["id"] for c in project["ledger"]["claims"]]
    assert ids  # the test can fail: every claim must be linked
    for cid in ids:
        assert f"ledger.html#{claim_anchor(cid)}" in page.hrefs, cid
    # claims of no table: an "Equations" and a "Sections" table; the figure's claim beside it
    assert "Equations" in project["ch7"] and "Sections" in project["ch7"]
    fig = project["ch7"].split('id="figure-7.1"', 1)[1].split("</figure>", 1)[0]
    assert claim_anchor("fig/settling") in fig and "Printed key values" in fig
    assert 'loading="lazy"' in fig and "<svg" not in project["ch7"]


def test_footnotes_for_every_claim_that_differs(project):
    html = project["ch7"]
    page = links(html)
    for c in project["ledger"]["claims"]:
        if c["status"] == "reproduced" and c["group_status"] == "reproduced":
            continue
        anchor = f"ledger.html#{claim_anchor(c['id'])}"
        cell = html.split(anchor, 1)[1].split("</td>", 1)[0].split("</li>", 1)[0]
        m = re.search(r'<sup class="fn"><a href="#(fn-[^"]+)">(\d+)</a></sup>', cell)
        assert m, c["id"]
        assert m.group(1) in page.ids
        note = html.split(f'id="{m.group(1)}"', 1)[1].split("</li>", 1)[0]
        if c["status"] == "reproduced":  # reproduced alone: its group differs
            assert "not the other values of its computation" in note, c["id"]
        else:
            assert (c["diagnosis"] or "No diagnosis") in note, c["id"]
    # one footnote for the two cells with the same diagnosis, and a count
    assert html.count("the thesis used a different horizon") == 1
    assert "(2 cells)" in html


def test_claim_cell_shows_difference_beside_tolerance(project):
    html = project["ch7"]
    far = html.split(f"ledger.html#{claim_anchor('t/far')}", 1)[1].split("</td>", 1)[0]
    assert "band-x10" in far and "×10⁴" in far and "tol. ±0.1 %" in far
    near = html.split(f"ledger.html#{claim_anchor('t/near')}", 1)[1].split("</td>", 1)[0]
    assert "band-lt10" in near and "5 %" in near
    assert 'href="index.html#status-differs-diagnosed"' in far
    for b in BANDS:  # the legend names every band
        assert f'href="index.html#band-{b}"' in html


def test_formulas_are_latex_in_full_and_never_truncated(project):
    html = project["ch7"]
    full = sympy.sstr(LONG)
    readable = plaintext.plain(LONG)
    assert len(full) > 300 and len(readable) > 300
    assert "..." not in html and "…" not in html.replace("ledger.html#claim-…", "")
    assert f'data-tex="{sympy.latex(LONG)}"' in html
    # the plain-text fallback (no JavaScript, print), complete and readable: not Python syntax
    assert readable in html and "x^7" in readable and "**" not in readable
    assert full not in html
    assert 'src="static/vendor/katex-' in html and 'src="static/report.js"' in html
    # the CSV keeps the machine-readable str form, complete
    csv = (project["report"] / "tables" / "table-7.2.csv").read_text("utf-8")
    assert full in csv and "..." not in csv
    assert f"short,{sympy.sstr(X**2 * Y**2)}\n" in csv
    tex = (project["report"] / "tables" / "table-7.2.tex").read_text("utf-8")
    assert f"${sympy.latex(LONG)}$" in tex
    assert (project["report"] / "static" / "report.js").is_file()
    assert list((project["report"] / "static" / "vendor").glob("katex-*/katex.min.js"))


def test_section_blocks_render_escaped(project):
    html = project["ch7"]
    assert "<li><code>code</code> and <sub>sub</sub></li>" in html
    assert "a plain &lt;b&gt;string&lt;/b&gt; is a paragraph of text" in html
    assert f'data-tex="K_{{p}} = {sympy.latex(LONG / X)}"' in html  # the name as SymPy writes it
    assert f">K_p = {plaintext.plain(LONG / X)}</span>" in html


def test_formula_plain_text_is_readable(project):
    """No formula's text on a page is Python syntax or LaTeX (what shows without JavaScript,
    in print, and what report.js keeps as data-text)."""
    html = project["ch7"]
    texts = [unescape(t) for t in re.findall(r'<span class="math[^"]*" data-tex="[^"]*">([^<]*)'
                                             r'</span>', html)]
    assert len(texts) >= 3
    for t in texts:
        assert "**" not in t and not re.search(r"\\[A-Za-z]+", t), t
        assert "*" not in t and "sqrt(" not in t, t


def test_expression_values_are_shown_readably(project):
    """A claim whose value is an expression in SymPy's str form (a printed formula transcribed):
    shown in the formulas' spelling on the page, kept as is in ledger.json and the CSV."""
    html = project["ch7"]
    cell = html.split(f"ledger.html#{claim_anchor('eq/expr')}", 1)[1].split("</td>", 1)[0]
    assert '<span class="printed">Kd·ω^2</span>' in cell
    assert '<span class="regen">Kd·ω^2</span>' in cell
    assert '<span class="corr">(a3 + ω^2)/b2</span>' in cell
    assert "**" not in html
    claim = next(c for c in project["ledger"]["claims"] if c["id"] == "eq/expr")
    assert claim["printed"] == claim["regenerated"] == "Kd*omega**2"
    assert claim["corrected"] == "(a3 + omega**2)/b2"


def _forge(kw, mutate):
    """Rewrite the (only) cached study entry with ``mutate(payload)``, validly hashed (the hash
    is an integrity check, not a secret: anyone who can write the cache can recompute it)."""
    entries = [p for p in (kw["out"] / "cache").glob("*.json")
               if '"values"' in p.read_text("utf-8")[:200000]]
    assert len(entries) == 1
    path = entries[0]
    entry = json.loads(path.read_text("utf-8"))
    payload = entry["payload"]
    mutate(payload)
    text = cache.canonical_json(payload)
    entry["payload"] = payload
    entry["sha256"] = cache.entry_hash(entry["key"], text)
    path.write_text(json.dumps(entry), encoding="utf-8")


def test_forged_cache_entry_is_escaped(project, tmp_path):
    kw = dict(project["kw"], out=tmp_path / "build")
    pipeline.build(**kw)

    def mutate(p):
        p["sections"].append({"title": FORGED, "blocks": [
            {"p": [FORGED, {"code": FORGED}, {"math": '"><script>x()</script>', "text": FORGED}]},
            {"ul": [[FORGED]]}, {"table": {"header": [[FORGED]], "rows": [[[FORGED]]]}},
            {"weird": FORGED}, FORGED]})
        p["tables"][0]["title"] = FORGED
        p["tables"][0]["rows"][0][0] = FORGED
        p["figures"][0]["title"] = FORGED

    _forge(kw, mutate)
    result = pipeline.build(**kw)
    assert result.cache_hits == 1  # the forged entry was used ...
    html = (kw["out"] / "report" / "ch7.html").read_text("utf-8")
    assert "<script>alert" not in html and "<script>x()" not in html  # ... but escaped
    assert "&lt;script&gt;alert(&#34;forged&#34;)&lt;/script&gt;" in html
    scripts = re.findall(r"<script\b[^>]*>", html)
    assert scripts and all("src=" in s for s in scripts), scripts  # only the page's own files


def test_old_html_sections_are_not_trusted(project, tmp_path):
    """A cached entry of the old format (section ``html``) is rejected and recomputed."""
    kw = dict(project["kw"], out=tmp_path / "build")
    pipeline.build(**kw)
    _forge(kw, lambda p: p["sections"].__setitem__(0, {"title": "x", "html": FORGED}))
    result = pipeline.build(**kw)
    assert result.cache_hits == 0 and any("invalid payload" in w for w in result.warnings)
    assert FORGED not in (kw["out"] / "report" / "ch7.html").read_text("utf-8")


def test_content_normalises_any_json():
    junk = [{"p": ["a", {"code": 1}, {"evil": "<x>"}, 3]}, {"ul": "nope"}, "text", 5,
            {"table": {"header": "h", "rows": [["c"], "d"]}}, {"math": "x", "extra": 1}]
    out = content.blocks(junk)
    assert out[0] == {"p": ["a", {"code": "1"}, "<x>", "3"]}
    assert all(len(b) == 1 and next(iter(b)) in content.BLOCKS for b in out)
    assert content.plain(content.p("a", content.math(X**2), "b")) == "ax^2b"
    # a formula's str form survives the canonical form (the CSV reads it)
    m = content.part({"math": "x^{2}", "text": "x^2", "str": "x**2"})
    assert m == {"math": "x^{2}", "text": "x^2", "str": "x**2"}
    assert content.machine_text(m) == "x**2"
    assert content.machine_text(content.part({"math": "x"})) == "x"


def test_math_parts_carry_plain_text_and_str_form():
    m = content.math(X**2 * Y**2)
    assert m == {"math": "x^{2} y^{2}", "text": "x^2·y^2", "str": "x**2*y**2"}
    assert content.math(X) == {"math": "x", "text": "x"}  # no str form where it is the same
    # a given text in str form is shown respelled, and kept for machines
    m = content.math(tex=r"\frac{a}{b}", text="a*b**2")
    assert m == {"math": r"\frac{a}{b}", "text": "a·b^2", "str": "a*b**2"}
    e = content.equation("K_p(ω)", X**2 / Y, lhs_tex=r"K_p(\omega)")
    assert e == {"math": r"K_p(\omega) = \frac{x^{2}}{y}", "text": "K_p(ω) = x^2/y",
                 "str": "K_p(ω) = x**2/y"}
    # a plain name on the left is written as SymPy writes the symbol; other text is kept
    assert content.equation("delta4", X)["math"] == r"\delta_{4} = x"
    assert content.equation("delta4", X)["text"] == "δ4 = x"
    assert content.equation("C(s)", X)["math"] == "C(s) = x"
    with pytest.raises(ValueError, match="needs text="):
        content.math(tex=r"\alpha")


def test_index_names_the_thesis_and_defines_every_status(project):
    html = (project["report"] / "index.html").read_text("utf-8")
    t = pages.thesis()
    for key in ("title", "author", "institution"):
        assert t[key] in html, key
    assert str(t["year"]) in html
    g = pages.glossary()
    ids = links(html).ids
    for part, prefix in (("status", "status-"), ("basis", "basis-"), ("artifact", "artifact-"),
                         ("band", "band-")):
        for entry in g[part]:
            assert prefix + entry[0] in ids
    # the status bar links to the filtered ledger
    assert "ledger.html?chapter=ch7&amp;status=differs-diagnosed" in html
    # every badge of the chapter page links to an entry of the glossary
    for href in links(project["ch7"]).hrefs:
        if href.startswith("index.html#"):
            assert href.split("#", 1)[1] in ids, href


@pytest.mark.skipif(not (SHARED / "000_d468730016ed2ac4.txt").is_file(),
                    reason="the shared thesis text is not in this checkout")
def test_thesis_data_matches_the_thesis_text():
    text = (SHARED / "000_d468730016ed2ac4.txt").read_text("utf-8")[:5000]
    t = pages.thesis()
    assert t["title"].upper() in text
    assert t["author"] in text and t["institution"] in text and str(t["year"]) in text


@pytest.mark.skipif(not (SHARED / "ERRATA.md").is_file(),
                    reason="the shared ERRATA is not in this checkout")
def test_errata_copy_is_the_shared_file():
    assert errata.ERRATA.read_text("utf-8") == (SHARED / "ERRATA.md").read_text("utf-8")


def test_errata_page_lists_every_erratum(project):
    md = errata.ERRATA.read_text("utf-8")
    bullets = [line for line in md.splitlines() if line.startswith("- ")]
    html = (project["report"] / "errata.html").read_text("utf-8")
    items = re.findall(r'<li id="(erratum-[^"]+)">', html)
    assert len(items) == len(bullets) == len(set(items)) > 30
    text = unescape(re.sub(r"<[^>]+>", "", html))
    for b in bullets:  # the first words of each erratum are on the page
        words = re.sub(r"[`*]", "", b[2:]).split()[:4]
        assert " ".join(words) in text, b
    assert "<script" not in html.split("</head>", 1)[1]


def test_errata_places_a_citation_on_its_erratum():
    doc = errata.parse(errata.ERRATA.read_text("utf-8"))
    claims = [{"id": "x/174", "artifact": "Eq. 5.174", "status": "differs-diagnosed",
               "diagnosis": "ERRATA: (5.174) has its signs reversed"},
              {"id": "x/grc", "artifact": "Table 6.4", "status": "differs-diagnosed",
               "diagnosis": "GRC/GDB: model and placement not printed (ERRATA). Then more."},
              {"id": "x/none", "artifact": "Table 5.2", "status": "differs-diagnosed",
               "diagnosis": "no citation"},
              {"id": "x/vague", "artifact": "Table 9.9", "status": "differs-diagnosed",
               "diagnosis": "zzz (ERRATA)"}]
    chapters = {"x/174": "ch5", "x/grc": "ch6", "x/none": "ch5", "x/vague": "ch5"}
    placed, unplaced = errata.place(doc, claims, chapters)
    where = {c["id"]: iid for iid, cs in placed.items() for c in cs}
    text = {it["id"]: it["text"] for s in doc["sections"] for it in s["items"]}
    assert "(5.174) has its signs reversed" in text[where["x/174"]]
    assert "GRC (0.1 p.u./min)" in text[where["x/grc"]]
    assert "x/none" not in where
    assert [c["id"] for c, _ in unplaced] == ["x/vague"]


def test_pages_are_byte_reproducible(project, tmp_path):
    kw = dict(project["kw"], out=tmp_path / "again")
    pipeline.build(**kw)
    for name in ("index.html", "ch7.html", "errata.html", "derivations.html", "provenance.html",
                 "tables/table-7.2.csv", "tables/table-7.2.tex"):
        assert (tmp_path / "again" / "report" / name).read_bytes() == \
            (project["report"] / name).read_bytes(), name


def test_tables_and_figures_link_to_the_study_code(project):
    html = project["ch7"]
    prov = (project["report"] / "provenance.html").read_text("utf-8")
    anchor = pages.study_anchor("ch7/pages")
    assert f'href="provenance.html#{anchor}"' in html
    assert f'id="{anchor}"' in prov and "tests/test_report_pages.py" in prov
    assert "<code>study()</code>" in prov or "function <code>study()</code>" in prov
    table = html.split('id="table-7.1"', 1)[1].split("</table>", 1)[0]
    assert "made by" in table and f"provenance.html#{anchor}" in table
    assert 'href="ledger.html?artifact=Table%207.1"' in table
