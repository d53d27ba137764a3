"""``pidkit build --pdf`` (:mod:`reports.pdf`): the whole report as one PDF printed by Chromium.

The printing tests build Chapter 2 into a temporary folder and print it (about 15 s); they are
marked ``slow``.  Chromium missing: they fail under CI (``.ci/run`` installs it) and are skipped
locally with the reason, as in ``tests/test_gui_browser.py``.  The PDF is read with the
standard library only (no PDF library is a dependency): Chromium (Skia) writes PDF 1.4 with
plain objects, so the outline, the links and the named destinations are found by their
dictionaries.
"""

from __future__ import annotations

import hashlib
import json
import re
import sys
from pathlib import Path

import pytest

from derive.errors import InputError
from reports import cli, pdf, pipeline

# ---------------------------------------------------------------------------------------------
# without a browser


def fake_report(folder: Path, chapters=("ch2", "ch9"), pages=("index.html", "ch2.html",
                                                              "errata.html", "ledger.html")):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "ledger.json").write_text(json.dumps({"provenance": {"chapters": list(chapters)}}),
                                        encoding="utf-8")
    for p in pages:
        (folder / p).write_text("<main></main>", encoding="utf-8")
    return folder


def test_page_order_is_index_chapters_errata_provenance(tmp_path):
    report = fake_report(tmp_path / "r", pages=("provenance.html", "ledger.html", "ch2.html",
                                                "errata.html", "index.html", "derivations.html"))
    # ch9 has no page; the ledger is never printed
    assert pdf.page_order(report) == ["index.html", "ch2.html", "errata.html",
                                      "derivations.html", "provenance.html"]
    with pytest.raises(InputError, match="not a built report"):
        pdf.page_order(tmp_path / "nothing")


PRINTED = (b"%PDF-1.4\n1 0 obj\n<</Creator (Chromium)\n/CreationDate (D:20261221203817+00'00')\n"
           b"/ModDate (D:20261221203817+00'00')>>\nendobj\nxref\n0 2\ntrailer\n%%EOF\n")


def test_print_dates_are_blanked_or_set_from_source_date_epoch_at_the_same_length():
    blank = pdf.normalise(PRINTED)
    assert len(blank) == len(PRINTED)
    assert b"D:2026" not in blank and b"/CreationDate" not in blank
    assert blank.replace(b" ", b"") == re.sub(rb"/(Creation|Mod)Date \(D:[^)]*\)", b"",
                                              PRINTED).replace(b" ", b"")
    dated = pdf.normalise(PRINTED, "0")
    assert len(dated) == len(PRINTED)
    assert b"/CreationDate (D:19700101000000Z)" in dated
    assert b"/ModDate (D:19700101000000Z)" in dated
    assert pdf.normalise(dated) == pdf.normalise(PRINTED)  # idempotent on its own output
    with pytest.raises(InputError, match="SOURCE_DATE_EPOCH"):
        pdf.normalise(PRINTED, "yesterday")


def test_structure_ids_are_renumbered_in_order():
    """Chromium's accessibility node numbers shift between two prints of the same page."""
    def tagged(first):
        ids = [first + 3, first, first + 3, first + 12]
        return b"".join(b"<</S /TH\n/ID (node%08d)>>\n" % i for i in ids)

    one, two = pdf.normalise(tagged(141)), pdf.normalise(tagged(142))
    assert one == two and len(one) == len(tagged(141))
    assert re.findall(rb"node(\d{8})", one) == [b"00000002", b"00000001", b"00000002",
                                                 b"00000003"]


def tagged_pdf(numbers: dict[int, int]) -> bytes:
    """Structure elements (object -> Chromium node number), a table header cell referring to
    the first, and the /IDTree leaf Chromium writes (pairs sorted by node number)."""
    elems = b"".join(b"%d 0 obj\n<</S /TH\n/ID (node%08d)>>\nendobj\n" % (o, n)
                     for o, n in sorted(numbers.items()))
    first = numbers[min(numbers)]
    header = b"9 0 obj\n<</A [<</O /Table\n/Headers [(node%08d)]>>]>>\nendobj\n" % first
    pairs = sorted((n, o) for o, n in numbers.items())
    leaf = (b"20 0 obj\n<</Limits [(node%08d) (node%08d)]\n/Names [" % (pairs[0][0], pairs[-1][0])
            + b" ".join(b"(node%08d) %d 0 R" % p for p in pairs) + b"]>>\nendobj\n")
    return b"%PDF-1.4\n" + elems + header + leaf + b"%%EOF\n"


def test_structure_ids_follow_the_elements_even_when_chromium_reorders_them():
    """Between two prints Chromium's node numbers can change order, not only shift (seen in CI:
    a table header's id came out 2 in one print and 4 in the next).  The ids are numbered in
    the order of the elements' objects and the /IDTree is re-sorted: the same bytes."""
    one = tagged_pdf({317: 140, 319: 141, 321: 139, 1000: 150})
    two = tagged_pdf({317: 242, 319: 240, 321: 241, 1000: 250})
    a, b = pdf.normalise(one), pdf.normalise(two)
    assert a == b and len(a) == len(one) and len(b) == len(two)
    assert b"317 0 obj\n<</S /TH\n/ID (node00000001)" in a
    assert b"/Headers [(node00000001)]" in a
    assert b"/Limits [(node00000001) (node00000004)]" in a
    assert re.search(rb"/Names \[\(node00000001\) 317 0 R \(node00000002\) 319 0 R "
                     rb"\(node00000003\) 321 0 R \(node00000004\) 1000 0 R\]", a)
    assert pdf.normalise(a) == a


def test_missing_chromium_is_one_line_before_the_build(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(pdf.shutil, "which", lambda name: None)
    with pytest.raises(InputError, match="needs Chromium"):
        pdf.check_available()
    out = tmp_path / "b"
    assert cli.main(["build", "--only", "ch2", "--out", str(out), "--pdf"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pidkit: error: --pdf needs Chromium")
    assert not (out / "report").exists()  # nothing was built


def test_missing_playwright_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "playwright.sync_api", None)  # import fails
    with pytest.raises(InputError, match="needs Playwright for Python"):
        pdf.check_available()


def test_written_atomically_and_added_to_the_manifest(tmp_path, monkeypatch):
    report = fake_report(tmp_path / "r")
    monkeypatch.setattr(pdf, "print_pdf", lambda report, pages, title: PRINTED)
    pipeline.write_manifest(report, "inputs", {"index.html": "x"}, {"summary": {}})
    path = pdf.print_report(report)
    assert path == report / pdf.PDF_NAME and path.read_bytes() == pdf.normalise(PRINTED)
    manifest = json.loads((report / pipeline.MANIFEST).read_text(encoding="utf-8"))
    assert manifest["files"] == {"index.html": "x", pdf.PDF_NAME:
                                 hashlib.sha256(path.read_bytes()).hexdigest()}
    assert manifest["inputs"] == "inputs"
    assert not list(report.glob(".*.tmp"))
    # elsewhere: the manifest is left alone
    other = pdf.print_report(report, tmp_path / "elsewhere" / "r.pdf")
    assert other.is_file()
    again = json.loads((report / pipeline.MANIFEST).read_text(encoding="utf-8"))
    assert again == manifest
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="cannot write the PDF"):
        pdf.print_report(report, tmp_path / "file" / "r.pdf")


# ---------------------------------------------------------------------------------------------
# printed by Chromium


@pytest.fixture(scope="module")
def printed(chromium_path, tmp_path_factory, seed_thesis_cache):
    """``pidkit build --only ch2 --pdf`` into a temporary folder (its cache seeded from the run's
    cold build, ``conftest.thesis_cache``): (build folder, PDF bytes)."""
    out = seed_thesis_cache(tmp_path_factory.mktemp("pdf-build"))
    assert cli.main(["build", "--only", "ch2", "--out", str(out), "--pdf"]) == 0
    path = out / "report" / pdf.PDF_NAME
    return out, path.read_bytes()


def objects(data: bytes) -> dict[int, bytes]:
    """The dictionaries of the PDF's objects (streams' data left out)."""
    out = {}
    for m in re.finditer(rb"(?m)^(\d+) 0 obj\n(.*?)(?:\nstream\n|\nendobj)", data, re.S):
        out[int(m.group(1))] = m.group(2)
    return out


def ref(body: bytes, key: bytes) -> int | None:
    m = re.search(rb"/" + key + rb" (\d+) 0 R", body)
    return int(m.group(1)) if m else None


def pdf_text(raw: bytes) -> str:
    """A PDF string as text: ``(literal)`` or ``<FEFF...>`` (UTF-16BE)."""
    if raw.startswith(b"<"):
        return bytes.fromhex(raw[1:-1].decode()).decode("utf-16-be").lstrip("\ufeff")
    body = raw[1:-1]
    body = re.sub(rb"\\([()\\])", rb"\1", body)
    return body.decode("latin-1")


def outline_top(data: bytes) -> list[str]:
    """The titles of the outline's top level, in order."""
    objs = objects(data)
    catalog = next(b for b in objs.values() if b"/Type /Catalog" in b)
    item = ref(objs[ref(catalog, b"Outlines")], b"First")
    titles = []
    while item is not None:
        m = re.search(rb"/Title (\((?:\\.|[^\\)])*\)|<[0-9A-Fa-f]*>)", objs[item])
        titles.append(pdf_text(m.group(1)))
        item = ref(objs[item], b"Next")
    return titles


def named_dests(data: bytes) -> set[str]:
    objs = objects(data)
    catalog = next(b for b in objs.values() if b"/Type /Catalog" in b)
    return {n.decode() for n in re.findall(rb"/([^\s/\[\]<>()]+) \[", objs[ref(catalog, b"Dests")])}


@pytest.mark.slow
def test_one_pdf_of_index_chapters_errata_derivations_and_provenance(printed):
    out, data = printed
    assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")
    n_pages = len(re.findall(rb"/Type /Page\b", data))
    assert n_pages >= 5
    top = outline_top(data)
    assert top[0] == "pidkit: the thesis regenerated"
    assert top[1] == "Chapter 2"
    assert top[2].startswith("Errata") and top[3] == "Derivations and their checks"
    assert top[4] == "Provenance"
    assert "Ledger" not in top  # left out: every claim is on its chapter page
    assert b"/Tagged true" in data or b"/StructTreeRoot" in data


@pytest.mark.slow
def test_links_stay_inside_the_pdf(printed):
    out, data = printed
    dests = named_dests(data)
    linked = {d.decode() for d in re.findall(rb"/Dest /([^\s/>\]]+)", data)}
    assert linked and linked <= dests
    # a chapter page's badge -> the glossary; a table -> its study's code on provenance; the
    # site of a page -> that page
    assert any(d.startswith("index--status-") for d in linked)
    assert any(d.startswith("provenance--study-ch2-") for d in linked)
    assert any(d.startswith("ch2--") for d in linked)
    # nothing points outside: no web or file links, no path of the build folder
    assert b"/URI" not in data
    assert str(out).encode() not in data


@pytest.mark.slow
def test_same_report_same_bytes(printed, tmp_path):
    out, data = printed
    assert b"/CreationDate (D:" not in data and b"/ModDate (D:" not in data
    again = pdf.print_report(out / "report", tmp_path / "again.pdf")
    assert again.read_bytes() == data


@pytest.mark.slow
def test_a_warm_build_keeps_the_pdf_and_a_rewrite_drops_it(printed):
    out, data = printed
    report = out / "report"
    result = pipeline.build(chapters=["ch2"], out=out)
    assert result.unchanged  # the PDF is in the manifest: the report is as it was
    assert (report / pdf.PDF_NAME).read_bytes() == data
    pipeline.build(chapters=["ch2"], out=out, use_cache=False)
    assert not (report / pdf.PDF_NAME).exists()  # a rewritten report has no stale PDF
