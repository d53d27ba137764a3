"""The errata page: the known printed errors of the thesis (``reports/data/ERRATA.md``, a copy of
the project's shared ERRATA) with, per erratum, the ledger claims whose diagnosis cites it.

The file is Markdown: a title, an introduction, ``## `` sections (a chapter, or the conventions
used throughout) and one ``- `` bullet per erratum (continuation lines indented).  Each bullet's
text is rendered by ``markdown-it-py`` with raw HTML disabled (so the text is escaped; without
the library it is shown as plain text).

Which erratum a diagnosis cites is not recorded in the claims files (they say ``ERRATA`` or
``ERRATA: <what>``); :func:`place` finds it, for the claims of the chapters a section is about,
by what the two share: the claim's artifact among the equations/tables/figures/sections the
erratum names (``(5.173)-(5.177)``, ``Tables 5.2, 5.3``, ``6.4.1.2``), those the citing clause
names, and its words (each citation of a diagnosis separately: one diagnosis may cite two
errata).  A citation that matches no erratum well enough
is listed under its chapter's section as not placed, never guessed.  (Written here: no library
links free-text citations to a list of errata.)
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from reports.anchors import claim_anchor

ERRATA = Path(__file__).resolve().parent / "data" / "ERRATA.md"
#: The word a diagnosis cites the errata with.
CITE = "ERRATA"
#: The least score (see :func:`score`) that places a citation on an erratum.
MIN_SCORE = 3.0


def _id(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


def parse(text: str) -> dict:
    """``{"title", "intro": [paragraph texts], "sections": [{"id", "title", "chapters",
    "also", "items": [{"id", "text"}]}]}`` of the errata Markdown."""
    title, intro, sections = "", [], []
    para: list[str] = []
    item: list[str] | None = None

    def close_item():
        nonlocal item
        if item is not None and sections:
            sec = sections[-1]
            sec["items"].append({"id": f"{sec['id']}-{len(sec['items']) + 1}",
                                 "text": " ".join(s.strip() for s in item)})
        item = None

    def close_para():
        if para:
            (intro if not sections else sections[-1]["notes"]).append(
                " ".join(s.strip() for s in para))
            para.clear()

    for line in text.splitlines():
        if line.startswith("# ") and not title:
            title = line[2:].strip()
        elif line.startswith("## "):
            close_item()
            close_para()
            head = line[3:].strip()
            sections.append({"id": "erratum-" + _id(head.split("(")[0]), "title": head,
                             "chapters": chapters_of(head), "also": also_of(head),
                             "items": [], "notes": []})
        elif line.startswith("- "):
            close_item()
            close_para()
            item = [line[2:]]
        elif line.startswith("  ") and item is not None and line.strip():
            item.append(line)
        elif not line.strip():
            close_item()
            close_para()
        else:
            close_item()
            para.append(line)
    close_item()
    close_para()
    return {"title": title, "intro": intro, "sections": sections}


def chapters_of(heading: str) -> list[str]:
    """The chapters a section heading is about: ``Chapter 5 ... and Appendix A`` -> ch5, chA."""
    out = [f"ch{n}" for n in re.findall(r"Chapter (\d+)", heading)]
    out += [f"ch{a}" for a in re.findall(r"Appendix ([A-Z])\b", heading)]
    return out


def also_of(heading: str) -> list[str]:
    """Chapters a heading names in passing (``(also 5.5.2-5.5.3, 6.4.2)`` -> ch5, ch6); the
    conventions used throughout apply to every chapter (``["*"]``)."""
    if "throughout" in heading.lower():
        return ["*"]
    m = re.search(r"\(also ([^)]*)\)", heading)
    if not m:
        return []
    return list(dict.fromkeys(f"ch{n}" for n in re.findall(r"\b(\d+)\.\d", m.group(1))))


# ---------------------------------------------------------------------------------------------
# references and words

_NUM = r"[A-Z0-9]+\.\d+"


def _expand(kind: str, a: str, b: str | None) -> list[str]:
    """``eq:5.173`` .. ``eq:5.177`` for a range in one chapter, else the two ends."""
    if b is None:
        return [f"{kind}:{a}"]
    ca, na = a.split(".")
    cb, nb = b.split(".")
    if ca == cb and na.isdigit() and nb.isdigit() and 0 <= int(nb) - int(na) <= 50:
        return [f"{kind}:{ca}.{k}" for k in range(int(na), int(nb) + 1)]
    return [f"{kind}:{a}", f"{kind}:{b}"]


def refs(text: str) -> set[str]:
    """The equations, tables, figures and sections a text names: ``eq:5.173``, ``table:5.6``,
    ``figure:6.10``, ``sec:6.4.1.2``."""
    out: set[str] = set()
    for m in re.finditer(rf"\(({_NUM})\)(?:\s*[-–]\s*\(({_NUM})\))?", text):
        out.update(_expand("eq", m.group(1), m.group(2)))
    for kind, word in (("table", r"Tables?"), ("figure", r"(?:Figures?|Figs?\.)")):
        for m in re.finditer(rf"\b{word}\s+({_NUM}(?:\s*(?:,|/|and|-|–)\s*{_NUM})*)", text):
            nums = re.findall(rf"{_NUM}|[-–]", m.group(1))
            i = 0
            while i < len(nums):
                if i + 2 < len(nums) and nums[i + 1] in "-–":
                    out.update(_expand(kind, nums[i], nums[i + 2]))
                    i += 3
                elif nums[i] in "-–":
                    i += 1
                else:
                    out.add(f"{kind}:{nums[i]}")
                    i += 1
            # "Tables 6.2 and 6.3": a bare second number is of the same kind
    for m in re.finditer(r"(?<![\d.(])(\d+\.\d+\.\d+(?:\.\d+)*)(?![\d)])", text):
        out.add(f"sec:{m.group(1)}")
    return out


def artifact_refs(artifact: str) -> set[str]:
    """``Eq. 5.173`` -> {``eq:5.173``}; ``Table 5.6`` -> {``table:5.6``}; ``Section 6.4.1.2`` ->
    {``sec:6.4.1.2``, ``sec:6.4.1``} (and the section's parents down to three levels)."""
    m = re.fullmatch(r"(Eq\.|Table|Figure|Section)\s+(\S+)", artifact.strip())
    if not m:
        return set()
    kind = {"Eq.": "eq", "Table": "table", "Figure": "figure", "Section": "sec"}[m.group(1)]
    num = m.group(2)
    if kind != "sec":
        return {f"{kind}:{num}"}
    parts = num.split(".")
    return {f"sec:{'.'.join(parts[:k])}" for k in range(3, len(parts) + 1)} | {f"sec:{num}"}


_STOP = frozenset("the and for with from that this are not its was which when has have but "
                  "into than then only also any all one two per use used gives give printed "
                  "errata thesis value values text".split())


def words(text: str) -> set[str]:
    """The words of a text for matching: lowercase, at least three letters, common words left
    out, cut to their first five letters (``inferred``/``infers`` -> ``infer``); numbers whole."""
    out = set()
    for w in re.findall(r"[a-z0-9][a-z0-9_.]*[a-z0-9]|[a-z]{3,}", text.lower()):
        if len(w) < 3 or w in _STOP:
            continue
        out.add(w if any(ch.isdigit() for ch in w) else w[:5])
    return out


def _clause_after(text: str, i: int) -> str:
    """The text from ``i`` to the end of its clause: ``;``, a ``)`` that closes a parenthesis
    opened before ``i``, or the end of a sentence."""
    depth, j = 0, i
    while j < len(text):
        ch = text[j]
        if ch == "(":
            depth += 1
        elif ch == ")":
            if depth == 0:
                break
            depth -= 1
        elif ch == ";" and depth == 0:
            break
        elif ch == "." and depth == 0 and (j + 1 == len(text) or text[j + 1] == " "):
            break
        j += 1
    return text[i:j].strip()


def _clause_before(text: str, i: int) -> str:
    """The text of the clause that ends at ``i`` (back to ``;``, ``. `` or the start)."""
    start = max(text.rfind(";", 0, i), text.rfind(". ", 0, i))
    return text[start + 1:i].strip(" (")


def quotes(diagnosis: str) -> list[str]:
    """What a diagnosis says of each errata citation: the clause after ``ERRATA:`` (or inside
    ``(ERRATA ...)``), for a bare ``(ERRATA)`` the clause it ends, else the clause around the
    word (``the ERRATA conventions (load path, ...)``)."""
    out = []
    for m in re.finditer(rf"\b{CITE}\b", diagnosis):
        rest = diagnosis[m.end():]
        stripped = rest.lstrip()
        at = m.end() + len(rest) - len(stripped)
        before = _clause_before(diagnosis, m.start())
        if stripped[:1] in (":", ",", "("):
            q = _clause_after(diagnosis, at + 1) or before
        elif stripped[:1] in (")", ";", ".", ""):
            q = before
        else:
            q = (before + " " + _clause_after(diagnosis, at)).strip()
        if q:
            out.append(q)
    return out


def score(claim: dict, quote: str, item: dict) -> float:
    """How well an erratum fits one citation of a claim's diagnosis: 3 when it names the claim's
    artifact, 2 per equation/table/figure/section the quoted clause and the erratum both name,
    up to 6 for the share of the quote's words it contains, up to 2 for the share of the whole
    diagnosis's words."""
    diag = claim.get("diagnosis") or ""
    item_refs = item["refs"]
    s = 3.0 if artifact_refs(claim.get("artifact", "")) & item_refs else 0.0
    s += 2.0 * len(refs(quote) & item_refs)
    iw = item["words"]
    qw = words(quote)
    if qw:
        s += 6.0 * len(qw & iw) / len(qw)
    dw = words(diag)
    if dw:
        s += 2.0 * len(dw & iw) / len(dw)
    return s


def citing(claims: Iterable[dict]) -> list[dict]:
    """The claims whose diagnosis cites the errata."""
    return [c for c in claims if CITE in (c.get("diagnosis") or "")]


def place(doc: dict, claims: list[dict], claim_chapters: dict[str, str]) -> tuple[dict, list]:
    """``({item id: [claims]}, [(claim, section id or None)] not placed)``: each citation of a
    citing claim (:func:`quotes`) on the best-scoring erratum of the sections about the claim's
    chapter (its own chapter's, then those naming it in passing and the conventions, by one
    point less), if that scores :data:`MIN_SCORE` or more; a claim whose citations all fail
    is not placed."""
    items = []
    for sec in doc["sections"]:
        for it in sec["items"]:
            items.append({**it, "section": sec["id"], "chapters": sec["chapters"],
                          "also": sec["also"], "refs": refs(it["text"]),
                          "words": words(it["text"])})
    placed: dict[str, list[dict]] = {}
    unplaced: list[tuple[dict, str | None]] = []
    for c in citing(claims):
        ch = claim_chapters.get(c["id"], "")
        found = []
        for q in quotes(c.get("diagnosis") or "") or [""]:
            best, best_score = None, 0.0
            for it in items:
                if ch in it["chapters"]:
                    bonus = 1.0
                elif ch in it["also"] or "*" in it["also"]:
                    bonus = 0.0
                else:
                    continue
                sc = score(c, q, it) + bonus
                if sc > best_score:
                    best, best_score = it, sc
            if best is not None and best_score >= MIN_SCORE and best["id"] not in found:
                found.append(best["id"])
        for iid in found:
            placed.setdefault(iid, []).append(c)
        if not found:
            home = next((s["id"] for s in doc["sections"] if ch in s["chapters"]), None)
            unplaced.append((c, home))
    return placed, unplaced


# ---------------------------------------------------------------------------------------------
# the page


def _markdown():
    try:
        from markdown_it import MarkdownIt  # noqa: PLC0415
    except ImportError:  # pragma: no cover - markdown-it-py ships with the locked environment
        return None
    return MarkdownIt("commonmark", {"html": False})


def inline(text: str, md=None):
    """A Markdown line as safe markup (raw HTML disabled: escaped), or the plain text."""
    from markupsafe import Markup  # noqa: PLC0415

    md = md if md is not None else _markdown()
    if md is None:
        return text
    return Markup(md.renderInline(text))  # noqa: S704 (markdown-it escapes; html disabled)


def _claim_link(c: dict) -> dict:
    from reports.ledger import verdict  # noqa: PLC0415
    from reports.render import verdict_class  # noqa: PLC0415

    v = verdict(c)
    return {"id": c["id"], "anchor": claim_anchor(c["id"]), "verdict": v,
            "class": verdict_class(v), "artifact": c.get("artifact", "")}


def errata_view(claims: list[dict], claim_chapters: dict[str, str],
                path: str | Path = ERRATA) -> dict:
    """What ``errata.html`` shows: the errata by section, each with the claims citing it."""
    doc = parse(Path(path).read_text(encoding="utf-8"))
    placed, unplaced = place(doc, claims, claim_chapters)
    md = _markdown()
    sections, toc = [], []
    for sec in doc["sections"]:
        items = [{"id": it["id"], "html": inline(it["text"], md),
                  "claims": [_claim_link(c) for c in placed.get(it["id"], [])]}
                 for it in sec["items"]]
        loose = [_claim_link(c) for c, home in unplaced if home == sec["id"]]
        sections.append({"id": sec["id"], "title": sec["title"], "entries": items,
                         "notes": [inline(n, md) for n in sec["notes"]], "unplaced": loose})
        toc.append({"anchor": sec["id"], "title": sec["title"], "children": []})
    homeless = [_claim_link(c) for c, home in unplaced if home is None]
    n_cite = len(citing(claims))
    return {"title": doc["title"], "intro": [inline(p, md) for p in doc["intro"]],
            "sections": sections, "homeless": homeless, "toc": toc, "n_citing": n_cite,
            "n_placed": len({c["id"] for v in placed.values() for c in v}),
            "n_citations": sum(len(v) for v in placed.values()),
            "n_items": sum(len(s["entries"]) for s in sections)}
