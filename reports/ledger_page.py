"""The ledger page (``ledger.html``): every claim in one searchable, sortable, filterable table.

The page is small HTML (filters, legend, the settings of each study once) and the rows are data:
``ledger-data.js`` sets ``window.PIDKIT_LEDGER`` (a script, not JSON fetched at run time, so that
the page works from ``file://``), and the vendored Tabulator (``static/vendor/tabulator-*``,
shipped with the report) draws only the rows in view.  ``static/ledger.js`` wires filters,
search and the URL.

**Shareable URLs** (query parameters, any combination; names are the row fields below):
``ledger.html?chapter=ch5&status=differs-diagnosed&band=x10&q=ITAE`` opens with those filters;
``chapter`` (``ch2`` ...), ``status`` (:data:`reports.ledger.STATUSES`), ``verdict``
(:func:`reports.ledger.verdict`), ``basis``, ``artifact`` (``Table 5.6``), ``band``
(:data:`reports.difference.BANDS`) and ``q`` (free text: every word must occur in the claim id,
artifact, study, group, quantity, values, diagnosis or notes).  ``ledger.html#<anchor>``
(:func:`reports.anchors.claim_anchor`) scrolls to that claim's row and highlights it, clearing
any filter that hides it.  Changing a filter rewrites the query of the address bar.

**Links**: a row's artifact links back to where its chapter page shows the claim (the table,
figure or "Equations"/"Sections"/"Other claims" table: :func:`chapter_places`, from the ids the
chapter views give them); its status badges and basis word link to their glossary entries on
the index (:func:`reports.anchors.glossary_href`, the function the chapter pages' badges use).
The difference pills have the classes of the chapter pages (``diff band-<band>``), whose
colours are defined once, in ``style.css`` (which the page loads through ``base.html``).

**Settings** of the claims (what a study assumed where the thesis is silent) are shown once per
study, in a section below the table (each distinct name/value/reason once, with the number of
claims and the artifacts it applies to); a row lists only the names, linking there.

Long texts (diagnoses, notes) are stored once in a string table and referred to by index;
rows are lists in the order of :data:`FIELDS`.  The output is deterministic (claims in ledger
order, sorted keys, no clock).
"""

from __future__ import annotations

import json
import math
import re
import shutil
from collections import Counter
from pathlib import Path
from typing import Any

import jinja2

from reports import render
from reports.anchors import check_unique, glossary_href
from reports.claims import BASES, EXACT_ABS_AT_ZERO, EXACT_REL
from reports.difference import BANDS, difference, relative_tolerance
from reports.ledger import STATUSES, VERDICTS, verdict
from reports.render import (
    _chapter_label,
    _scale_text,
    exact,
    in_printed_units,
    show,
    show_printed,
    verdict_class,
)

STATIC = Path(__file__).resolve().parent / "static"
DATA_FILE = "ledger-data.js"
DATA_GLOBAL = "PIDKIT_LEDGER"

#: The row fields of ``ledger-data.js``, in row order; ``*`` marks an index into ``strings``.
FIELDS = (
    "a",    # anchor (HTML id of the row)
    "id",   # claim id
    "ch",   # chapter name (ch5)
    "art",  # artifact (Table 5.6)
    "p",    # printed, as printed
    "sc",   # scale text (×0.0001) or ""
    "pv",   # printed value (number) for sorting, or null
    "r",    # regenerated, in printed units, 6 significant digits
    "rf",   # regenerated at full precision (as computed)
    "rv",   # regenerated (number, printed units) for sorting, or null
    "c",    # corrected, in printed units, or ""
    "tol",  # tolerance text (±1 %)
    "d",    # difference text (2.0 %, ×10⁴)
    "b",    # difference band
    "dk",   # difference sort key (relative difference; null none; 1e300 infinite)
    "st",   # status
    "v",    # verdict
    "ba",   # basis
    "bn*",  # basis note
    "g",    # group
    "gs",   # group status
    "dg*",  # diagnosis
    "n*",   # note
    "tr*",  # tolerance reason
    "q",    # quantity or ""
    "sd",   # study key or ""
    "set*",  # setting names, ", "-separated
    "w*",   # where its chapter page shows it: "ch2.html#table-2.1", or ""
    "wl*",  # what is there: "Table 2.1", "Figure 2.4", "Equations table", or ""
)
_STRING_FIELDS = tuple(f for f in FIELDS if f.endswith("*"))
_INF_KEY = 1e300


def tolerance_text(claim: dict) -> str:
    """The claim's tolerance for people, comparable with the difference column: ``±1 %`` (the
    half-width relative to the value), ``±5e-05`` at a printed 0 (absolute, printed units),
    ``exact`` for strings, infinities and floating-point round-off only (the ``exact`` policy,
    :data:`reports.claims.EXACT_REL` / :data:`~reports.claims.EXACT_ABS_AT_ZERO`)."""
    tol = claim.get("tolerance") or {}
    rel = relative_tolerance(claim)
    if 0 < rel <= EXACT_REL * (1 + 1e-6):
        return "exact"
    if rel > 0:
        pct = rel * 100
        return f"±{pct:.2g} %" if pct < 10 else f"±{pct:.0f} %"
    a = tol.get("abs", 0.0)
    value = claim.get("printed")
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value == 0 and a:
        return "exact" if a <= EXACT_ABS_AT_ZERO else f"±{a / claim.get('scale', 1.0):.2g}"
    return "exact"


def _number(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _sort_key(rel: float | None) -> float | None:
    if rel is None:
        return None
    return _INF_KEY if math.isinf(rel) else rel


def settings_key(name: str, setting: dict) -> tuple[str, str, str]:
    """One setting as (name, value as JSON text, reason): its identity within a study."""
    value = json.dumps(setting.get("value"), sort_keys=True, ensure_ascii=False)
    return name, value, setting.get("reason", "")


def chapter_places(chapters: list[dict]) -> dict[str, dict]:
    """Where each claim is shown on its chapter page: ``{claim id: {"href", "label"}}``, e.g.
    ``{"href": "ch2.html#table-2.1", "label": "Table 2.1"}``, from the chapter views of
    :func:`reports.pages.chapter_view` (the ids they give the tables, figures and the
    "Equations"/"Sections"/"Other claims" tables).  A claim shown twice (a table and a figure's
    key values) gets the first place in page order."""
    places: dict[str, dict] = {}

    def put(page: str, ids, anchor: str, label: str) -> None:
        for cid in ids:
            places.setdefault(cid, {"href": f"{page}#{anchor}", "label": label})

    for ch in chapters:
        page = f"{ch['name']}.html"
        for run in ch.get("studies", []):
            for t in run["tables"]:
                put(page, t["claim_ids"], t["anchor"], t["id"])
            for f in run["figures"]:
                put(page, [c["id"] for c in f["claims"]], f["anchor"], f["id"])
            for t in run["extra_tables"]:
                put(page, t["claim_ids"], t["anchor"], f"{t['title']} table")
        for t in ch.get("unplaced", []):
            put(page, t["claim_ids"], t["anchor"], f"{t['title']} table (no study)")
    return places


def ledger_rows(claims: list[dict], claim_chapters: dict[str, str],
                places: dict[str, dict] | None = None) -> list[dict]:
    """One view row per ledger entry (ledger order), with its anchor, verdict, difference and
    tolerance texts and the place of its chapter page that shows it (``places``:
    :func:`chapter_places`); the anchors are checked to be distinct
    (:func:`reports.anchors.check_unique`).
    """
    anchors = check_unique(c["id"] for c in claims)
    places = places or {}
    rows = []
    for c in claims:
        where = places.get(c["id"], {})
        v = verdict(c)
        scale = c.get("scale", 1.0)
        reg = in_printed_units(c["regenerated"], scale)
        cor = in_printed_units(c["corrected"], scale)
        diff = difference(c)
        rows.append({
            "a": anchors[c["id"]], "id": c["id"], "ch": claim_chapters.get(c["id"], ""),
            "art": c["artifact"], "p": render.show_text(c["printed"], show_printed(c["printed"])),
            "sc": _scale_text(scale), "pv": _number(c["printed"]),
            "r": render.show_text(reg, show(reg)), "rf": exact(c["regenerated"]),
            "rv": _number(reg),
            "c": "" if c["corrected"] is None else render.show_text(cor, show(cor)),
            "tol": tolerance_text(c), "d": diff["text"], "b": diff["band"],
            "dk": _sort_key(diff["rel"]), "st": c["status"], "v": v,
            "ba": c.get("basis", "computed"), "bn": c.get("basis_note", ""),
            "g": c.get("group", ""), "gs": c.get("group_status", c["status"]),
            "dg": c.get("diagnosis", ""), "n": c.get("note", ""),
            "tr": c.get("tolerance_reason", ""), "q": c.get("quantity") or "",
            "sd": c.get("study") or "", "set": ", ".join(sorted(c.get("settings") or {})),
            "w": where.get("href", ""), "wl": where.get("label", ""),
        })
    return rows


def study_settings(claims: list[dict]) -> list[dict]:
    """The settings of each study, once: ``[{"study", "anchor", "entries": [{"name", "value",
    "reason", "claims", "artifacts"}]}]`` (studies in ledger order, items by name then value);
    ``claims`` is how many of the study's claims use the setting, ``artifacts`` which."""
    per: dict[str, dict[tuple, dict]] = {}
    for c in claims:
        study = c.get("study") or ""
        for name, s in sorted((c.get("settings") or {}).items()):
            key = settings_key(name, s)
            item = per.setdefault(study, {}).setdefault(key, {"claims": 0, "artifacts": {}})
            item["claims"] += 1
            item["artifacts"].setdefault(c["artifact"], None)
    out = []
    for study, items in per.items():
        out.append({"study": study or "(no study)", "anchor": settings_anchor(study),
                    "entries": [{"name": n, "value": v, "reason": r, "claims": it["claims"],
                               "artifacts": list(it["artifacts"])}
                              for (n, v, r), it in sorted(items.items())]})
    return out


def settings_anchor(study: str) -> str:
    """The HTML id of a study's settings block: ``ch3/examples`` -> ``settings-ch3-examples``."""
    return "settings-" + (re.sub(r"[^a-z0-9._-]", "-", study.lower()) or "none")


def data_js(rows: list[dict]) -> str:
    """The text of ``ledger-data.js``: ``window.PIDKIT_LEDGER = {"fields", "strings", "rows",
    "strings_fields", "settings_anchors", "chapters", "verdict_classes", "glossary"}`` with the
    long texts of :data:`FIELDS` marked ``*`` stored once in ``strings`` (``strings_fields``
    names them), each study's settings anchor, each chapter's label, each verdict's CSS class
    and the glossary links of the statuses and bases (:func:`reports.anchors.glossary_href`)."""
    strings: list[str] = []
    index: dict[str, int] = {}

    def ref(text: str) -> int:
        if text not in index:
            index[text] = len(strings)
            strings.append(text)
        return index[text]

    ref("")
    packed = []
    for row in rows:
        packed.append([ref(row[f[:-1]]) if f in _STRING_FIELDS else row[f] for f in FIELDS])
    studies = sorted({row["sd"] for row in rows if row["set"]})  # those with settings
    doc = {"fields": [f.rstrip("*") for f in FIELDS], "strings": strings, "rows": packed,
           "strings_fields": [f[:-1] for f in _STRING_FIELDS],
           "settings_anchors": {s: settings_anchor(s) for s in studies},
           "chapters": {r["ch"]: _chapter_label(r["ch"]) for r in rows if r["ch"]},
           "verdict_classes": {r["v"]: verdict_class(r["v"]) for r in rows},
           "glossary": {"status": {s: glossary_href("status", s) for s in STATUSES},
                        "basis": {b: glossary_href("basis", b) for b in BASES}}}
    body = json.dumps(doc, ensure_ascii=False, allow_nan=False, sort_keys=True,
                      separators=(",", ":"))
    # one row a line: a diff of two reports stays readable
    body = body.replace("],[", "],\n[")
    return f"window.{DATA_GLOBAL} = {body};\n"


def _options(values: list[str], counts: Counter, labels: dict | None = None) -> list[dict]:
    return [{"value": v, "label": (labels or {}).get(v, v), "n": counts.get(v, 0)}
            for v in values if counts.get(v)]


def filters(rows: list[dict], statuses, verdicts, bases) -> dict:
    """The options (value, label, count) of each filter of the page, in display order."""
    def count(field):
        return Counter(r[field] for r in rows)

    chapters = list(dict.fromkeys(r["ch"] for r in rows if r["ch"]))
    artifacts = list(dict.fromkeys(r["art"] for r in rows))
    return {
        "chapter": _options(chapters, count("ch"), {c: _chapter_label(c) for c in chapters}),
        "status": _options(list(statuses), count("st")),
        "verdict": _options(list(verdicts), count("v")),
        "basis": _options(list(bases), count("ba")),
        "artifact": _options(artifacts, count("art")),
        "band": _options(list(BANDS), count("b"), BANDS),
    }


def vendor_dir() -> str:
    """The report-relative folder of the vendored Tabulator (``static/vendor/tabulator-X.Y.Z``)."""
    found = sorted(p.name for p in (STATIC / "vendor").glob("tabulator-*") if p.is_dir())
    if len(found) != 1:
        raise RuntimeError(f"expected one vendored Tabulator in {STATIC / 'vendor'}, "
                           f"found {found}")
    return f"static/vendor/{found[0]}"


def write_ledger(dest: Path, env: jinja2.Environment, *, doc: dict,
                 claim_chapters: dict[str, str], common: dict) -> None:
    """Write ``ledger.html`` and ``ledger-data.js`` into the report folder ``dest``."""
    rows = ledger_rows(doc["claims"], claim_chapters, chapter_places(common["chapters"]))
    render.write_text(Path(dest) / DATA_FILE, data_js(rows))
    page = env.get_template("ledger.html").render(
        page_title="Ledger", n_claims=len(rows), filters=filters(rows, STATUSES, VERDICTS, BASES),
        bands=BANDS, settings=study_settings(doc["claims"]), data_file=DATA_FILE,
        vendor=vendor_dir(), **common)
    render.write_text(Path(dest) / "ledger.html", page)


def copy_static(dest: Path) -> list[str]:
    """Copy ``reports/static/`` into ``dest/static/`` (bytes only, sorted; caches skipped);
    return the report-relative files written."""
    written = []
    for src in sorted(STATIC.rglob("*")):
        rel = src.relative_to(STATIC)
        if not src.is_file() or "__pycache__" in rel.parts or src.name.startswith("."):
            continue
        target = Path(dest) / "static" / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, target)
        written.append(f"static/{rel.as_posix()}")
    return written
