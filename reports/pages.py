"""The report's pages: what the index, chapter, errata and provenance pages show (views built
from the ledger and the study results), written with the templates (:func:`write_pages`).

A chapter page has a table of contents, and per study its sections (structured text,
:mod:`reports.content`), its tables (claim cells, :func:`reports.render.table_view`), its figures
(lazy-loaded images, with the artifact status and the figure's own claims beside them) and the
tables "Equations", "Sections" and "Other claims" of its claims that no study table shows; every
table and figure links to the study's code (``provenance.html#study-<key>``).  The index names the
thesis (``reports/data/thesis.toml``), draws a bar per chapter linking to the filtered ledger and
holds the glossary (``reports/data/glossary.toml``) every badge links to.  Ids are stable (from
table/figure ids, study names and section titles) and unique per page.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import tomllib
from collections import Counter
from pathlib import Path
from urllib.parse import quote

from reports import content, render
from reports.catalogue import Entry
from reports.claims import BASES
from reports.difference import BANDS
from reports.ledger import MISSING, STATUSES, VERDICTS
from reports.render import (
    TEMPLATES,
    _chapter_label,
    _settings_view,
    _verdict_counts,
    claim_view,
    environment,
    html_id,
    number_footnotes,
    verdict_class,
    with_tex,
)
from reports.study import ARTIFACT_STATUSES

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parent.parent

#: The vendored KaTeX (``reports/static/vendor/katex-<version>``, copied to the report's
#: ``static/``), loaded by the pages that show formulas.
KATEX = "static/vendor/katex-0.19.1"


# --- study sources (showyourwork-style links from each table and figure to its code) ---------


def study_anchor(key: str) -> str:
    """The id of a study's entry on the provenance page: ``ch5/model`` -> ``study-ch5-model``."""
    return "study-" + html_id(key)


def study_source(run) -> dict:
    """Where the study's code is: ``{"module", "file", "function", "line"}`` (file relative to the
    repository; ``""`` where unknown, e.g. a module that failed to import)."""
    module = getattr(run, "module", "") or ""
    name = getattr(run, "function", "") or ""
    out = {"module": module, "file": "", "function": name, "line": 0}
    mod = sys.modules.get(module)
    if mod is None and module:
        try:
            mod = importlib.import_module(module)
        except Exception:  # noqa: BLE001 - a study module that fails to import has no source link
            return out
    func = getattr(mod, name, None) if name else None
    target = func if func is not None else mod
    if target is None:
        return out
    try:
        path = Path(inspect.getsourcefile(target) or "")
        out["line"] = inspect.getsourcelines(func)[1] if func is not None else 0
    except (OSError, TypeError):
        return out
    try:
        out["file"] = path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        out["file"] = path.name
    return out


# --- chapter pages ----------------------------------------------------------------------------


class _Ids:
    """Unique HTML ids on one page (a repeated id gets ``-2``, ``-3``: deterministic)."""

    def __init__(self, taken=()):
        self.used = set(taken)

    def __call__(self, base: str) -> str:
        ident, n = base, 1
        while ident in self.used:
            n += 1
            ident = f"{base}-{n}"
        self.used.add(ident)
        return ident


#: The per-study tables of claims that no study table shows: (key, title, test on the artifact).
EXTRA_TABLES = (
    ("equations", "Equations", lambda a: a.startswith("Eq.")),
    ("sections", "Sections", lambda a: a.startswith("Section")),
    ("other", "Other claims", lambda a: True),
)


def _extra_tables(claims: list[dict], key: str, label: str) -> list[dict]:
    """Claim tables ("Equations", "Sections", "Other claims") of ``claims``: columns claim,
    artifact and the claim cell (same cells as the study tables)."""
    out = []
    left = list(claims)
    for kind, title, test in EXTRA_TABLES:
        mine = [c for c in left if test(c["artifact"])]
        left = [c for c in left if not test(c["artifact"])]
        if not mine:
            continue
        rows = [[{"kind": "text", "text": c["id"], "raw": c["id"]},
                 {"kind": "text", "text": c["artifact"], "raw": c["artifact"]},
                 claim_view(c)] for c in mine]
        s = f"{key}-{kind}"
        out.append({"id": f"{title} ({label})", "title": title, "slug": s, "notes": "",
                    "columns": ["Claim", "Artifact", "Printed | regenerated"], "rows": rows,
                    "claim_cols": [False, False, True], "corr_cols": [False, False, False],
                    "has_claims": True, "has_corrected": any(r[2]["corrected"] is not None
                                                            for r in rows),
                    "files": [], "footnotes": number_footnotes(rows, s), "artifact": "",
                    "has_math": False, "claim_ids": [c["id"] for c in mine], "extra": True})
    return out


def _section_view(s: dict) -> dict:
    blocks = s.get("blocks")
    if blocks is None and "html" in s:  # an entry of the old format: its text, escaped
        blocks = [{"p": [str(s.get("html", ""))]}]
    blocks = content.blocks(blocks if blocks is not None else [])
    has_math = any(isinstance(p, dict) and "math" in p for p in _all_parts(blocks))
    return {"title": str(s.get("title", "")), "blocks": blocks, "has_math": has_math}


def _all_parts(blocks: list[dict]):
    for b in blocks:
        (kind, value), = b.items()
        if kind in ("p", "h"):
            yield from value
        elif kind == "ul":
            for item in value:
                yield from item
        elif kind == "table":
            for row in [value["header"], *value["rows"]]:
                for cell in row:
                    yield from cell


def _figure_view(f: dict, art_by_id: dict, claims_of_artifact: dict) -> dict:
    """A figure with its artifact status and its own claims (the printed key values), their
    footnotes numbered like a table's."""
    art = art_by_id.get(f["id"]) or art_by_id.get(f["artifact"]) or {}
    claims = [claim_view(c) for c in claims_of_artifact.get(f["id"], [])
              or claims_of_artifact.get(f["artifact"], [])]
    return {**f, "status": art.get("status", ""), "reason": art.get("reason", ""),
            "claims": claims, "footnotes": number_footnotes([claims], f["slug"])}


def chapter_view(ch: str, *, runs, doc: dict, claim_chapters: dict, tables: dict, figures: dict,
                 entries: list[Entry]) -> dict:
    """Everything a chapter page shows, with its table of contents."""
    ids = _Ids(("top", "legend", "contents", "artifacts", "unplaced"))
    captions = {e.id: e.caption for e in entries}
    chapter_of_entry = {e.id: e.chapter_name for e in entries}
    art_by_id = {a["id"]: a for a in doc["artifacts"]}
    ch_runs = [r for r in runs if r.chapter == ch]
    ch_claims = [c for c in doc["claims"] if claim_chapters.get(c["id"]) == ch]
    shown = {cid for r in ch_runs for t in tables.get(r.key, []) for cid in t["claim_ids"]}
    by_artifact: dict[str, list[dict]] = {}
    for c in ch_claims:
        by_artifact.setdefault(c["artifact"], []).append(c)
    fig_ids = {f[k] for r in ch_runs for f in figures.get(r.key, []) for k in ("id", "artifact")}
    unshown = [c for c in ch_claims if c["id"] not in shown and c["artifact"] not in fig_ids]
    studies, toc = [], []
    known = {r.key for r in ch_runs}
    for r in ch_runs:
        sid = ids(f"study-{html_id(r.name)}")
        sections = [dict(_section_view(s), anchor=ids(f"{sid}-{html_id(s.get('title', ''))}"))
                    for s in (r.output or {}).get("sections", [])]
        tviews = [dict(t, anchor=ids(t["slug"])) for t in tables.get(r.key, [])]
        fviews = [dict(_figure_view(f, art_by_id, by_artifact), anchor=ids(f["slug"]))
                  for f in figures.get(r.key, [])]
        extra = [dict(t, anchor=ids(t["slug"])) for t in _extra_tables(
            [c for c in unshown if c.get("study") == r.key], html_id(r.name), r.title)]
        studies.append({
            "key": r.key, "name": r.name, "title": r.title, "anchor": sid, "error": r.error,
            "traceback": r.traceback, "sections": sections, "tables": tviews,
            "figures": fviews, "extra_tables": extra, "source": study_source(r),
            "provenance": f"provenance.html#{study_anchor(r.key)}",
        })
        toc.append({"anchor": sid, "title": r.title, "children": [
            *({"anchor": s["anchor"], "title": s["title"]} for s in sections),
            *({"anchor": t["anchor"], "title": f"{t['id']}: {t['title']}"} for t in tviews),
            *({"anchor": f["anchor"], "title": f"{f['id']}: {f['title']}"} for f in fviews),
            *({"anchor": t["anchor"], "title": f"{t['title']} (claims without a table)"}
              for t in extra)]})
    # claims no study of this chapter regenerates (missing, or a crashed study's)
    orphans = [c for c in unshown if c.get("study") not in known]
    unplaced = [dict(t, anchor=ids(t["slug"])) for t in _extra_tables(
        orphans, "unplaced", "no study")]
    if unplaced:
        toc.append({"anchor": "unplaced", "title": "Claims no study regenerates",
                    "children": [{"anchor": t["anchor"], "title": t["title"]}
                                 for t in unplaced]})
    ch_arts = [dict(art_by_id[aid], caption=captions.get(aid, ""),
                    caption_parts=with_tex(captions.get(aid, "")),
                    anchor=next((t["anchor"] for s in studies for t in s["tables"]
                                 if t["artifact"] == aid), None)
                    or next((f["anchor"] for s in studies for f in s["figures"]
                             if f["artifact"] == aid), None))
               for aid in art_by_id if chapter_of_entry.get(aid) == ch]
    toc.append({"anchor": "artifacts", "title": "Tables and figures of the chapter",
                "children": []})
    has_math = (any(s["has_math"] for st in studies for s in st["sections"])
                or any(t["has_math"] for st in studies for t in st["tables"])
                or any(isinstance(p, dict) for a in ch_arts for p in a["caption_parts"]))
    return {
        "name": ch, "label": _chapter_label(ch), "studies": studies, "toc": toc,
        "crashed": sum(1 for r in ch_runs if r.error),
        "claim_counts": _verdict_counts(ch_claims), "n_claims": len(ch_claims),
        "status_counts": dict(Counter(c["status"] for c in ch_claims)),
        "artifact_counts": dict(sorted(Counter(a["status"] for a in ch_arts).items())),
        "artifacts": ch_arts, "unplaced": unplaced, "has_math": has_math,
        "claim_ids": [c["id"] for c in ch_claims],
    }


def status_bar(view: dict) -> list[dict]:
    """The segments of a chapter's bar on the index: per verdict (display order) its count,
    percentage and the filtered-ledger link."""
    n = view["n_claims"] or 1
    out = []
    for v, k in view["claim_counts"].items():
        status = v.split(" (")[0]
        param = f"status={status}" if v == status else "verdict=" + _url(v)
        out.append({"verdict": v, "status": status, "n": k, "pct": 100.0 * k / n,
                    "pct_text": f"{100.0 * k / n:.1f} %", "class": verdict_class(v),
                    "href": f"ledger.html?chapter={view['name']}&{param}"})
    return out


def _url(text: str) -> str:
    return quote(text, safe="")


# --- shared data: the thesis, the glossary ----------------------------------------------------


def thesis() -> dict:
    """The thesis this report regenerates (``reports/data/thesis.toml``)."""
    return tomllib.loads((DATA / "thesis.toml").read_text(encoding="utf-8"))


def glossary() -> dict:
    """Definitions of every status, basis, artifact status and difference band
    (``reports/data/glossary.toml``), checked to cover the names the code uses."""
    g = tomllib.loads((DATA / "glossary.toml").read_text(encoding="utf-8"))
    need = {"status": STATUSES, "basis": BASES, "artifact": (*ARTIFACT_STATUSES, MISSING),
            "band": tuple(BANDS)}
    for part, names in need.items():
        missing = set(names) - set(g.get(part, {}))
        if missing:
            raise RuntimeError(f"reports/data/glossary.toml: no [{part}] entry for "
                               f"{sorted(missing)}")
    return {"status": [(s, g["status"][s]) for s in STATUSES],
            "qualified": g.get("qualified", {}),
            "basis": [(b, g["basis"][b]) for b in BASES],
            "artifact": [(a, g["artifact"][a]) for a in (*ARTIFACT_STATUSES, MISSING)],
            "band": [(b, BANDS[b], g["band"][b]) for b in BANDS]}


def write_pages(dest: Path, *, doc: dict, runs, entries: list[Entry], summary: dict,
                chapters: list[str], claim_chapters: dict[str, str], tables: dict,
                figures: dict, quick_checks: dict | None = None) -> None:
    """index.html, one page per chapter, ledger.html, errata.html, derivations.html (with the
    build's ``quick_checks`` result), provenance.html, style.css and the static files."""
    from reports import errata as errata_mod  # noqa: PLC0415
    from reports import ledger_page  # noqa: PLC0415 (it imports this module)

    env = environment()
    prov = doc["provenance"]
    chapter_views = [chapter_view(ch, runs=runs, doc=doc, claim_chapters=claim_chapters,
                                  tables=tables, figures=figures, entries=entries)
                     for ch in chapters]
    for view in chapter_views:
        view["bar"] = status_bar(view)
    common = {"chapters": chapter_views, "partial": prov.get("partial", False),
              "provenance": prov, "summary": summary, "claim_statuses": STATUSES,
              "claim_verdicts": VERDICTS, "claim_bases": list(BASES),
              "verdict_class": verdict_class, "thesis": thesis(), "katex": KATEX,
              "has_math": False, "toc": []}
    crashed = [r for r in runs if r.error]
    index_toc = [{"anchor": a, "title": t, "children": []} for a, t in (
        ("thesis", "The thesis"), ("chapters", "Chapters"), ("verdicts", "Claims by verdict"),
        ("bases", "Claims by basis and status"), ("artifact-summary", "Tables and figures"),
        *((("defects", "Defects"),) if crashed or summary.get("missing_claims")
          or summary.get("missing_artifacts") else ()),
        ("glossary", "Glossary"), ("also", "Also"))]
    index_toc[-2]["children"] = [{"anchor": a, "title": t} for a, t in (
        ("glossary-status", "Claim statuses"), ("glossary-basis", "Bases"),
        ("glossary-artifact", "Statuses of tables and figures"),
        ("glossary-band", "Size of a difference"))]
    render.write_text(dest / "index.html", env.get_template("index.html").render(
        page_title="Report", crashed=crashed, glossary=glossary(), bands=BANDS,
        **(common | {"toc": index_toc})))
    for view in chapter_views:
        render.write_text(dest / f"{view['name']}.html", env.get_template("chapter.html").render(
            page_title=view["label"], chapter=view, bands=BANDS,
            **(common | {"has_math": view["has_math"], "toc": view["toc"]})))
    ledger_page.write_ledger(dest, env, doc=doc, claim_chapters=claim_chapters, common=common)
    ledger_page.copy_static(dest)
    er = errata_mod.errata_view(doc["claims"], claim_chapters)
    render.write_text(dest / "errata.html", env.get_template("errata.html").render(
        page_title="Errata", errata=er, **(common | {"toc": er["toc"]})))
    from reports.derivations_page import derivations_view  # noqa: PLC0415 (imports SymPy)

    dv = derivations_view({r.key: r.error for r in runs}, quick_checks)
    render.write_text(dest / "derivations.html", env.get_template("derivations.html").render(
        page_title="Derivations and their checks", d=dv, **(common | {"toc": dv["toc"]})))
    sources = {r.key: study_source(r) for r in runs}
    studies = [(key, {**s, "settings": list(_settings_view(s.get("settings") or {}).items()),
                      "anchor": study_anchor(key),
                      "source": sources.get(key, {"module": s.get("module", ""), "file": "",
                                                  "function": "", "line": 0}),
                      "page": next((f"{v['name']}.html#{st['anchor']}" for v in chapter_views
                                    for st in v["studies"] if st["key"] == key), "")})
               for key, s in prov.get("studies", {}).items()]
    prov_toc = [{"anchor": "versions", "title": "Versions", "children": []},
                {"anchor": "studies", "title": "Studies", "children": [
                    {"anchor": s["anchor"], "title": key} for key, s in studies]}]
    render.write_text(dest / "provenance.html", env.get_template("provenance.html").render(
        page_title="Provenance", studies=studies, **(common | {"toc": prov_toc})))
    render.write_text(dest / "style.css", (TEMPLATES / "style.css").read_text(encoding="utf-8"))


