"""The report's files: HTML pages (Jinja2), tables as CSV and LaTeX, figures as SVG.

Layout of a report folder (``build/report/``)::

    index.html  ch2.html ch3.html ...  ledger.html  errata.html  provenance.html  style.css
    ledger.json  tables/table-3.1.csv  tables/table-3.1.tex  figures/figure-3.1.svg  static/

Claim cells (``{"claim": id}``) of a study table show printed | regenerated | (corrected), the
verdict badge (linked to its glossary entry on the index), the size of the difference beside the
tolerance (:mod:`reports.difference`, colour-coded by band) and, for a claim that is not plainly
reproduced, a footnote marker; the diagnoses are numbered footnotes under the table (one per
distinct text).  Each cell links to the claim's ledger row (:func:`reports.anchors.claim_anchor`).
HTML, CSV and LaTeX give the regenerated values in the units *as printed* (``regenerated /
scale``) so they can be read against the printed column; ``ledger.json`` keeps the value as
computed together with the scale.  CSV numbers are written at ``repr`` precision; HTML and LaTeX
show 6 significant digits.  A formula cell (:func:`reports.content.math`) is LaTeX rendered by the
vendored KaTeX on the page (its readable plain text without JavaScript and in print), its SymPy
str form in CSV (complete, machine-readable) and its LaTeX in the ``.tex`` file.  A claim value
that is an expression in SymPy's str form (``Kd1*w**2``) is shown in the formulas' spelling
(:func:`show_text`); CSV and ``ledger.json`` keep it as it is.

The pages themselves (index, chapters, errata, provenance) are :mod:`reports.pages`; the ledger
page :mod:`reports.ledger_page`.  All HTML comes from the templates with autoescape: study output
(section blocks, table cells, titles) is data, rendered as text (:mod:`reports.content`); no
module builds markup.  Nothing here reads a clock: the same inputs give the same bytes.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections import Counter
from collections.abc import Callable
from decimal import Decimal
from pathlib import Path
from typing import Any

import jinja2

from reports import content
from reports.anchors import claim_anchor, glossary_anchor, glossary_href
from reports.catalogue import Entry
from reports.difference import difference
from reports.ledger import REPRODUCED, STATUSES, VERDICTS, dumps, verdict

TEMPLATES = Path(__file__).resolve().parent / "templates"

#: A formula longer than this (characters of LaTeX) is shown in a scrolling box.
LONG_FORMULA = 160


def slug(artifact_id: str) -> str:
    """``"Table 3.1"`` -> ``"table-3.1"`` (file names of tables and figures)."""
    s = re.sub(r"[^a-z0-9.]+", "-", artifact_id.lower()).strip("-.")
    if not s:
        raise ValueError(f"no file name can be made from the id {artifact_id!r}")
    return s


def html_id(text: str) -> str:
    """A readable HTML id: lowercase, runs of other characters as ``-`` (``"x"`` if empty)."""
    return re.sub(r"[^a-z0-9._]+", "-", text.lower()).strip("-._") or "x"


def table_files(table_id: str) -> list[str]:
    return [f"tables/{slug(table_id)}.csv", f"tables/{slug(table_id)}.tex"]


def figure_file(figure_id: str) -> str:
    return f"figures/{slug(figure_id)}.svg"


def planned_files(runs) -> dict[str, list[str]]:
    """Artifact id -> the report-relative files the studies' tables and figures will write."""
    files: dict[str, list[str]] = {}

    def add(ident: str, names: list[str]) -> None:
        files.setdefault(ident, []).extend(names)
        m = _ARTIFACT_PREFIX.match(ident)  # "Table 6.6 area 1" is a part of Table 6.6
        if m and m.group(0) != ident:
            files.setdefault(m.group(0), []).extend(names)

    for run in runs:
        out = run.output or {}
        for t in out.get("tables", []):
            add(t["id"], table_files(t["id"]))
        for f in out.get("figures", []):
            add(f["id"], [figure_file(f["id"])])
    return files


#: a catalogue id at the start of a table/figure id: "Table 6.6", "Figure B.1"
_ARTIFACT_PREFIX = re.compile(r"(Table|Figure) [A-Z0-9]+\.\d+(?=\s|$)")


def artifact_of(ident: str) -> str:
    """The catalogue id a table/figure id belongs to (``"Table 6.6 area 1"`` -> ``"Table 6.6"``),
    else the id itself."""
    m = _ARTIFACT_PREFIX.match(ident)
    return m.group(0) if m else ident


#: Plain-text stand-ins of the few TeX commands of printed captions (``$\\pm 50\\%$``), for the
#: text a formula shows until KaTeX renders it.
_TEX_TEXT = {r"\pm": "±", r"\times": "×", r"\Delta": "Δ", r"\%": "%", r"\,": " ",
             r"\mathrm": "", r"\text": ""}


def with_tex(text: str) -> list:
    """A text with ``$...$`` LaTeX in it (the thesis catalogue's captions) as inline parts: the
    text between as strings, each ``$...$`` a :func:`math` part (its plain text a readable
    stand-in)."""
    out: list = []
    for i, piece in enumerate(re.split(r"(?<!\\)\$", str(text))):
        if i % 2 == 0:
            if piece:
                out.append(piece)
            continue
        plain_text = piece
        for cmd, rep in _TEX_TEXT.items():
            plain_text = plain_text.replace(cmd, rep)
        plain_text = re.sub(r"[{}]", "", plain_text).strip()
        out.append({"math": piece, "text": plain_text})
    if len(out) > 1 and text.count("$") % 2:  # an unpaired $: keep the text as it is
        return [str(text)]
    return out


# ---------------------------------------------------------------------------------------------
# number formatting


def _is_num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _inf(x: Any) -> float | None:
    if isinstance(x, str) and x.strip().lower() in ("inf", "+inf", "-inf"):
        return float(x.strip().lower())
    return None


def in_printed_units(x: Any, scale: float) -> Any:
    """A regenerated value expressed in the units of the printed number (``x / scale``).

    Divided in decimal (shortest ``repr`` digits), so that ``3.36042e-05`` at scale ``1e-4`` is
    ``0.336042`` and not the binary quotient ``0.33604199999999995``.
    """
    if _is_num(x) and scale != 1.0 and math.isfinite(x):
        return float(Decimal(repr(float(x))) / Decimal(repr(float(scale))))
    return x


def show(x: Any, digits: int = 6) -> str:
    """A value for people: ``digits`` significant digits, ``∞``, ``—`` for none."""
    if x is None:
        return "—"
    inf = _inf(x)
    if inf is not None:
        return "∞" if inf > 0 else "−∞"
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        return f"{x:.{digits}g}"
    if isinstance(x, list):
        return "[" + ", ".join(show(v, digits) for v in x) + "]"
    return str(x)


def show_printed(x: Any) -> str:
    """A printed value as printed (up to 12 significant digits, so ``0.3361`` stays ``0.3361``)."""
    return show(x, 12) if isinstance(x, float) else show(x)


def show_text(x: Any, shown: str) -> str:
    """What a claim cell shows for a value ``x`` (``shown``: its :func:`show` text): a value that
    is an expression in SymPy's str form (``"Kd1*w**2"``, the transcription of a printed
    formula) in the readable spelling of the report's formulas (``Kd1·w^2``,
    :func:`derive.plaintext.readable_expression`: tokenized by :mod:`derive.parse`, never
    evaluated); any other value as ``shown``.  CSV and ``ledger.json`` keep the value."""
    if isinstance(x, str):
        from derive.plaintext import readable_expression  # noqa: PLC0415 (SymPy: on first use)

        return readable_expression(shown)
    return shown


def exact(x: Any) -> str:
    """A value at full precision (CSV): ``repr`` of floats, JSON for lists."""
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(x)
    if isinstance(x, (list, dict)):
        return json.dumps(x, sort_keys=True)
    return str(x)


def _scale_text(scale: float) -> str:
    return "" if scale == 1.0 else f"×{scale:g}"


# ---------------------------------------------------------------------------------------------
# claim cells


def footnote_text(c: dict) -> str:
    """What a claim cell's footnote says, or ``""`` for a plain reproduction: the diagnosis (for
    an undiagnosed difference, the note), and why a reproduced claim is qualified (its group)."""
    status = c["status"]
    group = c.get("group_status", status)
    parts = []
    if status != "reproduced":
        text = (c.get("diagnosis") or "").strip()
        if not text:
            note = (c.get("note") or "").strip()
            text = "No diagnosis" + (f" ({note})" if note else "") + "."
        parts.append(text)
    if status in REPRODUCED and group not in REPRODUCED:
        parts.append(f"Reproduced alone, but not the other values of its computation "
                     f"(group {c.get('group', '')}: {group}).")
    return " ".join(parts)


def claim_view(c: dict) -> dict:
    """A claim as a cell: values in printed units, verdict, ledger anchor, difference and
    tolerance texts, band, footnote text (numbered later, per table)."""
    from reports.ledger_page import tolerance_text  # noqa: PLC0415 (it imports this module)

    scale = c.get("scale", 1.0)
    reg = in_printed_units(c["regenerated"], scale)
    cor = in_printed_units(c["corrected"], scale)
    v = verdict(c)
    diff = difference(c)
    title = c["id"] + (f" (values {_scale_text(scale)})" if scale != 1.0 else "")
    return {"kind": "claim", "id": c["id"], "anchor": claim_anchor(c["id"]),
            "status": c["status"], "verdict": v, "verdict_class": verdict_class(v),
            "artifact": c["artifact"],
            "printed": show_text(c["printed"], show_printed(c["printed"])),
            "regenerated": show_text(reg, show(reg)),
            "corrected": None if c["corrected"] is None else show_text(cor, show(cor)),
            "band": diff["band"], "difference": diff["text"], "tolerance": tolerance_text(c),
            "title": title, "note_text": footnote_text(c), "fn": None,
            "raw": (c["printed"], reg, cor)}


def _math_view(cell: dict) -> dict:
    m = content.part(cell)
    return {"kind": "math", "tex": m["math"], "text": m["text"], "raw": m["text"],
            "str": content.machine_text(m), "long": len(m["math"]) > LONG_FORMULA}


def _cell(cell: Any, claims: dict[str, dict]) -> dict:
    if isinstance(cell, dict) and "claim" in cell:
        return claim_view(claims[cell["claim"]])
    if content.is_math(cell):
        return _math_view(cell)
    if isinstance(cell, dict) and "value" in cell:
        return {"kind": "value", "text": show(cell["value"]), "raw": cell["value"]}
    if isinstance(cell, str):
        return {"kind": "text", "text": cell, "raw": cell}
    if isinstance(cell, (dict, list)):  # unknown shape (the cache is untrusted): its text
        text = content.plain(cell)
        return {"kind": "text", "text": text, "raw": text}
    return {"kind": "value", "text": show(cell), "raw": cell}


def number_footnotes(rows: list[list[dict]], key: str) -> list[dict]:
    """Give every claim cell with a footnote text its number (identical texts share one, in
    order of first appearance); return the footnotes ``[{"n", "id", "text", "claims"}]``."""
    notes: dict[str, dict] = {}
    for row in rows:
        for cell in row:
            if cell["kind"] != "claim" or not cell["note_text"]:
                continue
            fn = notes.get(cell["note_text"])
            if fn is None:
                n = len(notes) + 1
                fn = notes[cell["note_text"]] = {"n": n, "id": f"fn-{key}-{n}",
                                                 "text": cell["note_text"], "claims": 0,
                                                 "statuses": []}
            fn["claims"] += 1
            if cell["verdict"] not in fn["statuses"]:
                fn["statuses"].append(cell["verdict"])
            cell["fn"] = fn["n"]
            cell["fn_id"] = fn["id"]
    return list(notes.values())


def table_view(table: dict, claims: dict[str, dict]) -> dict:
    """The table with its cells resolved against the ledger (claim ids must exist)."""
    rows = [[_cell(c, claims) for c in row] for row in table.get("rows", [])]
    ncol = len(table["columns"])
    for i, row in enumerate(rows, start=1):
        if len(row) != ncol:
            raise ValueError(f"{table['id']}: row {i} has {len(row)} cells, not {ncol}")
    claim_cols = [any(r[j]["kind"] == "claim" for r in rows) for j in range(ncol)]
    corr_cols = [any(r[j]["kind"] == "claim" and r[j]["corrected"] is not None for r in rows)
                 for j in range(ncol)]
    s = slug(table["id"])
    return {
        "id": table["id"], "title": table.get("title", ""), "notes": table.get("notes", ""),
        "slug": s, "columns": list(table["columns"]), "rows": rows,
        "claim_cols": claim_cols, "corr_cols": corr_cols, "has_claims": any(claim_cols),
        "has_corrected": any(corr_cols), "files": table_files(table["id"]),
        "footnotes": number_footnotes(rows, s), "artifact": artifact_of(table["id"]),
        "has_math": any(c["kind"] == "math" for r in rows for c in r),
        "claim_ids": [c["id"] for r in rows for c in r if c["kind"] == "claim"],
    }


def _flat(view: dict, fmt: Callable[[Any], str], printed_fmt: Callable[[Any], str],
          math_fmt: Callable[[dict], str]):
    """Header and rows with each claim column expanded to printed/regenerated/(corrected)/status
    (``math_fmt`` writes a formula cell)."""
    header: list[str] = []
    for col, is_claim, has_corr in zip(view["columns"], view["claim_cols"], view["corr_cols"],
                                       strict=True):
        if is_claim:
            header += [f"{col} printed", f"{col} regenerated"]
            header += [f"{col} corrected"] if has_corr else []
            header += [f"{col} status"]
        else:
            header.append(col)
    rows = []
    for row in view["rows"]:
        out: list[str] = []
        for cell, is_claim, has_corr in zip(row, view["claim_cols"], view["corr_cols"],
                                            strict=True):
            if cell["kind"] == "math":
                text = math_fmt(cell)
                out += [text] if not is_claim else [text, ""] + ([""] if has_corr else []) + [""]
                continue
            if not is_claim:
                out.append(cell["raw"] if cell["kind"] == "text" else fmt(cell["raw"]))
                continue
            if cell["kind"] == "claim":
                printed, reg, cor = cell["raw"]
                vals = [printed_fmt(printed), fmt(reg)] + ([fmt(cor)] if has_corr else [])
                out += vals + [cell["status"]]
            elif cell["kind"] == "text":
                out += [cell["raw"], ""] + ([""] if has_corr else []) + [""]
            else:
                out += ["", fmt(cell["raw"])] + ([""] if has_corr else []) + [""]
        rows.append(out)
    return header, rows


def table_csv(view: dict) -> str:
    header, rows = _flat(view, exact, exact, lambda m: m["str"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


_TEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
        "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}

#: TeX primitives a formula from the (untrusted) study cache must not bring into a ``.tex``
#: file: file access, definitions, catcodes.  Such a formula is exported as escaped text.
_TEX_UNSAFE = re.compile(r"\\(input|include|openin|openout|read|write|immediate|def|edef|gdef|"
                         r"xdef|let|catcode|csname|newcommand|renewcommand|special|usepackage|"
                         r"directlua|makeatletter)(?![A-Za-z])|\$")


def tex_escape(text: str) -> str:
    return "".join(_TEX.get(ch, ch) for ch in str(text))


def _tex_num(x: Any) -> str:
    s = show(x)
    return {"—": "--", "∞": r"$\infty$", "−∞": r"$-\infty$"}.get(s, s)


def _tex_math(cell: dict) -> str:
    tex = cell["tex"]
    if _TEX_UNSAFE.search(tex) or "\n\n" in tex:
        return cell["text"] if not cell["text"].startswith("$") else " " + cell["text"]
    return f"${tex}$"


def table_tex(view: dict) -> str:
    header, rows = _flat(view, _tex_num, lambda x: _tex_num(x) if _is_num(x) else show(x),
                         _tex_math)
    lines = [
        f"% {view['id']}: generated by pidkit build; do not edit",
        r"\begin{table}[htbp]",
        r"\centering",
        rf"\caption{{{tex_escape(view['title'])}}}",
        rf"\label{{tab:{view['slug']}}}",
        r"\begin{tabular}{" + "l" * len(header) + "}",
        r"\hline",
        " & ".join(tex_escape(h) for h in header) + r" \\",
        r"\hline",
    ]
    for row in rows:
        lines.append(" & ".join(c if c.startswith("$") else tex_escape(c) for c in row) + r" \\")
    lines += [r"\hline", r"\end{tabular}"]
    if view["notes"]:
        lines.append(rf"\par\footnotesize {tex_escape(view['notes'])}")
    lines += [r"\end{table}", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# pages


def environment() -> jinja2.Environment:
    """The templates' environment (autoescape); globals: ``glossary_anchor``/``glossary_href``
    (:mod:`reports.anchors`), which imported macros see too."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        autoescape=jinja2.select_autoescape(["html"], default_for_string=True),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=False,
    )
    env.globals.update(glossary_anchor=glossary_anchor, glossary_href=glossary_href)
    return env


def _settings_view(settings: dict) -> dict:
    return {name: {"value_text": json.dumps(s.get("value"), sort_keys=True, ensure_ascii=False),
                   "reason": s.get("reason", "")}
            for name, s in sorted(settings.items())}


def verdict_class(v: str) -> str:
    """CSS class of a verdict badge: the status's, or ``st-qualified`` for a reproduced claim of
    another basis or whose group differs (reproduced, but not by computation)."""
    if v in REPRODUCED or v in STATUSES:
        return f"st-{v}"
    return "st-qualified"


def _verdict_counts(claims: list[dict]) -> dict:
    counts = Counter(verdict(c) for c in claims)
    return {v: counts[v] for v in VERDICTS if counts.get(v)}


def _chapter_label(name: str) -> str:
    m = re.fullmatch(r"ch(\d+)", name)
    return f"Chapter {m.group(1)}" if m else f"Appendix {name[2:]}" if name.startswith("ch") \
        else name


def write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8", newline="\n")


def write_tables(dest: Path, runs, claims_by_id: dict[str, dict]) -> dict[str, list[dict]]:
    """Write every study table as CSV and LaTeX; return the table views per study key."""
    views: dict[str, list[dict]] = {}
    for run in runs:
        views[run.key] = []
        for table in (run.output or {}).get("tables", []):
            view = table_view(table, claims_by_id)
            csv_file, tex_file = view["files"]
            write_text(dest / csv_file, table_csv(view))
            write_text(dest / tex_file, table_tex(view))
            views[run.key].append(view)
    return views


def write_figures(dest: Path, runs, svg: Callable[[dict], str]) -> dict[str, list[dict]]:
    """Write every study figure as SVG (``svg(figure) -> text``); return views per study key."""
    views: dict[str, list[dict]] = {}
    for run in runs:
        views[run.key] = []
        for fig in (run.output or {}).get("figures", []):
            file = figure_file(fig["id"])
            write_text(dest / file, svg(fig))
            views[run.key].append({"id": fig["id"], "title": fig.get("title", ""),
                                   "note": fig.get("note", ""), "slug": slug(fig["id"]),
                                   "file": file, "artifact": artifact_of(fig["id"])})
    return views


def write_pages(dest: Path, **views) -> None:
    """The HTML pages, style sheet and static files (:func:`reports.pages.write_pages`)."""
    from reports import pages  # noqa: PLC0415 (it imports this module)

    pages.write_pages(dest, **views)


def write_report(dest: Path, *, doc: dict, runs, entries: list[Entry], summary: dict,
                 chapters: list[str], claim_chapters: dict[str, str],
                 svg: Callable[[dict], str], quick_checks: dict | None = None) -> None:
    """Write the whole report into ``dest`` (an empty temporary folder; see the pipeline).

    ``runs``: the studies run (:class:`reports.pipeline.StudyRun`); ``entries``: the catalogue
    entries of the built chapters; ``claim_chapters``: claim id -> chapter; ``svg``: figure dict
    -> SVG text (the pipeline's cached :func:`reports.figures.render_svg`); ``quick_checks``:
    the build's quick-check result (:func:`reports.quick_checks.results`), for the derivations
    page.
    """
    dest = Path(dest)
    claims_by_id = {c["id"]: c for c in doc["claims"]}
    tables = write_tables(dest, runs, claims_by_id)
    figures = write_figures(dest, runs, svg)
    write_pages(dest, doc=doc, runs=runs, entries=entries, summary=summary, chapters=chapters,
                claim_chapters=claim_chapters, tables=tables, figures=figures,
                quick_checks=quick_checks)
    write_text(dest / "ledger.json", dumps(doc))
