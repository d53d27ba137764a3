"""``pidkit build --pdf``: the whole report as one PDF, printed by Chromium (Playwright).

The PDF holds, in this order, the index, the chapter pages, the errata, the derivations and the
provenance page (:func:`page_order`), as one document: Chromium's print-to-PDF prints one page
at a time, and no PDF merger is among the project's dependencies, so the pages are put into one
document in the browser first (``templates/pdf_book.js``: each page's ``<main>`` as it was
rendered there, KaTeX formulas included) and that document is printed once, with the report's
print style sheet (``style.css``, ``@media print``: A4 landscape, tables that wrap, collapsed
blocks open, every figure loaded), an outline of the headings and page numbers. Links between
the pages become links inside the PDF; links to what the PDF does not hold (the ledger, CSV and
SVG files) are left as text.

The ledger page is left out: its 2,000 rows are a Tabulator table made for the screen, and every
claim is already in the PDF on its chapter page (value, status, difference, tolerance and the
diagnosis as a footnote).  ``ledger.json`` / ``ledger.html`` stay the place to search them.

**Reproducible**: Chromium writes the print time as ``/CreationDate`` and ``/ModDate``; they are
replaced by ``$SOURCE_DATE_EPOCH`` when it is set (the reproducible-builds convention), else
blanked, and the ids of the tagged PDF's structure elements (the outline needs the tagged PDF),
which are Chromium's accessibility node numbers and shift (even change order) between runs,
are renumbered in the order of their elements' objects, the /IDTree re-sorted (:func:`normalise`;
same lengths, so the cross-reference offsets stay valid).  With no
time and no file path in it (links to the report's other files are dropped), the same report
printed by the same Chromium gives the same bytes (tested).

The default file is ``<report>/report.pdf``; it is added to the report's manifest
(:data:`reports.pipeline.MANIFEST`), so that a warm build that leaves the report as it is keeps
it, and any build that rewrites the report drops it (a PDF is never older than the pages beside
it).  The report's own files are untouched: their byte-identity is not affected.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
from pathlib import Path

from derive.errors import InputError

PDF_NAME = "report.pdf"
#: The pages of the PDF in order, ``{chapters}`` standing for the chapter pages.
ORDER = ("index.html", "{chapters}", "errata.html", "derivations.html", "provenance.html")
TEMPLATES = Path(__file__).resolve().parent / "templates"
BOOK_JS = TEMPLATES / "pdf_book.js"
#: How long one page may take to load and render in the browser (ms).
PAGE_TIMEOUT = 120_000

_DATE = re.compile(rb"/(CreationDate|ModDate) \(D:[0-9]{14}(?:Z|[+-][0-9]{2}'[0-9]{2}')?\)")
#: The ids of the tagged PDF's structure elements (Chromium's accessibility node ids).
_NODE = re.compile(rb"\(node([0-9]{8})\)")


def chromium() -> str:
    """The Chromium to print with (``shutil.which``), or :class:`InputError` (one line)."""
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        raise InputError("--pdf needs Chromium, which is not installed (apt-get install chromium)")
    return path


def check_available() -> str:
    """Chromium's path when Chromium and Playwright for Python are both there, else
    :class:`InputError` (checked before a build, so that ``--pdf`` fails before the studies
    run)."""
    try:
        import playwright.sync_api  # noqa: F401, PLC0415
    except ImportError:
        raise InputError("--pdf needs Playwright for Python, which is not installed "
                         "(pip install playwright)") from None
    return chromium()


def page_order(report: Path) -> list[str]:
    """The report-relative pages of the PDF (:data:`ORDER`; the chapters as the ledger lists
    them), those that exist."""
    report = Path(report)
    try:
        doc = json.loads((report / "ledger.json").read_text(encoding="utf-8"))
        chapters = list(doc["provenance"]["chapters"])
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"{report} is not a built report (no readable ledger.json): "
                         f"run 'pidkit build' first") from None
    pages: list[str] = []
    for name in ORDER:
        pages += [f"{ch}.html" for ch in chapters] if name == "{chapters}" else [name]
    return [p for p in pages if (report / p).is_file()]


def normalise(data: bytes, epoch: str | None = None) -> bytes:
    """The PDF's print dates replaced by ``epoch`` (seconds since 1970, UTC; the value of
    ``$SOURCE_DATE_EPOCH``) or, without one, by spaces, and the ids of its structure elements
    (``(node00000142)``) renumbered in order: same lengths, so every offset of the
    cross-reference table stays right."""
    stamp = None
    if epoch:
        try:
            stamp = time.strftime("%Y%m%d%H%M%S", time.gmtime(int(epoch)))
        except (ValueError, OverflowError, OSError):
            raise InputError(f"SOURCE_DATE_EPOCH must be an integer number of seconds, "
                             f"not {epoch!r}") from None

    def repl(m: re.Match) -> bytes:
        old = m.group(0)
        if stamp is None:
            return b" " * len(old)
        new = f"/{m.group(1).decode()} (D:{stamp}Z)".encode()
        return new.ljust(len(old)) if len(new) <= len(old) else b" " * len(old)

    data = _DATE.sub(repl, data)
    return _renumber_ids(data)


#: One leaf of the structure tree's /IDTree: its key range and its (id, element) pairs.
_ID_LEAF = re.compile(rb"/Limits \[\(node[0-9]{8}\) \(node[0-9]{8}\)\]\n/Names \[([^\]]*)\]")
_ID_PAIR = re.compile(rb"\(node([0-9]{8})\) ([0-9]+) 0 R")


def _renumber_ids(data: bytes) -> bytes:
    """The structure elements' ids renumbered ``1, 2, ...`` at the same width (so every offset
    of the cross-reference table stays right).

    The ids are Chromium's accessibility node numbers: from one print to the next they shift,
    and even their order can change.  The order that does not change is that of the elements'
    PDF objects, so with the /IDTree of one leaf (the ``(id) object 0 R`` pairs, as Chromium
    writes it) the ids are numbered in the order of their elements' object numbers and the
    leaf's pairs and limits are rewritten sorted by the new ids (a name tree's keys are
    sorted); the pairs are permuted, so the leaf keeps its length.  Without such a tree the ids
    are numbered in their numeric order."""
    leaves = list(_ID_LEAF.finditer(data))
    pairs = _ID_PAIR.findall(leaves[0].group(1)) if len(leaves) == 1 else []
    ids = set(_NODE.findall(data))
    if pairs and {k for k, _ in pairs} == ids and len(pairs) == len(ids):
        order = [k for k, _ in sorted(pairs, key=lambda kv: int(kv[1]))]
    else:
        order = sorted(ids, key=int)
    new = {old: b"%08d" % i for i, old in enumerate(order, start=1)}
    out = _NODE.sub(lambda m: b"(node" + new[m.group(1)] + b")", data)
    if not pairs or len(pairs) != len(ids):
        return out
    leaf = _ID_LEAF.search(out)
    body = leaf.group(1)
    items = sorted(_ID_PAIR.findall(body), key=lambda kv: int(kv[0]))
    seps = _ID_PAIR.split(body)[::3]  # the text around the pairs: kept in place
    rebuilt = seps[0] + b"".join(b"(node%s) %s 0 R" % kv + sep
                                 for kv, sep in zip(items, seps[1:], strict=True))
    limits = b"/Limits [(node%s) (node%s)]\n/Names [" % (items[0][0], items[-1][0])
    return out[:leaf.start()] + limits + rebuilt + b"]" + out[leaf.end():]


def _margin(part: str, title: str) -> str:
    """The running header or footer (``templates/pdf_footer.html``)."""
    import jinja2  # noqa: PLC0415

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                             undefined=jinja2.StrictUndefined)
    return env.get_template("pdf_footer.html").render(part=part, title=title).strip()


def _wait_rendered(page) -> None:
    """Until the page has loaded and report.js has rendered (or given up on) every formula."""
    page.wait_for_load_state("load")
    page.wait_for_function(
        "() => typeof katex === 'undefined' || Array.prototype.every.call("
        "document.querySelectorAll('[data-tex]'), e => e.classList.contains('rendered') "
        "|| e.classList.contains('unrendered'))")


def print_pdf(report: Path, pages: list[str], title: str) -> bytes:
    """The PDF of ``pages`` (report-relative) of the report folder ``report``, as Chromium
    prints it (not normalised)."""
    from playwright.sync_api import Error, sync_playwright  # noqa: PLC0415

    exe = check_available()
    report = Path(report).resolve()
    book_js = BOOK_JS.read_text(encoding="utf-8")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
            try:
                ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
                book, src = ctx.new_page(), ctx.new_page()
                for pg in (book, src):
                    pg.set_default_timeout(PAGE_TIMEOUT)
                parts = []
                for i, name in enumerate(pages):
                    view = book if i == 0 else src
                    view.goto((report / name).as_uri())
                    _wait_rendered(view)
                    parts.append((name, view.evaluate(
                        "() => ({html: document.querySelector('main').innerHTML, css: "
                        "Array.from(document.querySelectorAll('link[rel=stylesheet]'), "
                        "l => l.getAttribute('href'))})")))
                book.add_script_tag(content=book_js)
                for i, (name, part) in enumerate(parts):
                    book.evaluate("a => window.pidkitBook(a)",
                                  {"page": name, "pages": pages, "first": i == 0,
                                   "title": title, **part})
                src.close()
                book.wait_for_function(
                    "() => Array.prototype.every.call(document.images, i => i.complete)")
                book.evaluate("() => document.fonts.ready.then(() => true)")
                book.emulate_media(media="print")
                return book.pdf(prefer_css_page_size=True, print_background=True, outline=True,
                                tagged=True, display_header_footer=True,
                                header_template=_margin("header", title),
                                footer_template=_margin("footer", title))
            finally:
                browser.close()
    except Error as exc:
        first_line = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise InputError(f"Chromium could not print the report: {first_line}") from None


def print_report(report: Path, dest: Path | str | None = None) -> Path:
    """Print the report folder ``report`` to one PDF, ``dest`` (default
    ``<report>/report.pdf``), written atomically; return its path."""
    report = Path(report)
    dest = Path(dest) if dest else report / PDF_NAME
    pages = page_order(report)
    if not pages:
        raise InputError(f"{report} holds no page to print")
    data = normalise(print_pdf(report, pages, "pidkit report"),
                     os.environ.get("SOURCE_DATE_EPOCH"))
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(f".{dest.name}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, dest)
    except OSError as exc:
        raise InputError(f"cannot write the PDF to {dest}: {exc.strerror or exc}") from None
    if dest.resolve().parent == report.resolve():
        _register(report, dest.name, data)
    return dest


def _register(report: Path, name: str, data: bytes) -> None:
    """Add the PDF to the report's manifest (its sha256 beside the other files'), so a warm build
    that finds the report unchanged keeps it; no manifest (a report written by hand): nothing."""
    from reports import pipeline  # noqa: PLC0415

    path = report / pipeline.MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
        files = manifest["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    if not isinstance(files, dict):
        return
    files[name] = hashlib.sha256(data).hexdigest()
    pipeline.write_manifest(report, manifest["inputs"], files, manifest["result"])
