"""``pidkit ledger [--status STATUS] [--basis BASIS] [--json] [--out DIR]``: the ledger of the last
build.

Reads ``build/report/ledger.json``; prints id, printed, regenerated (in the units as printed) and
status per claim, the status of a reproduced claim qualified by its basis or its group
(``reproduced (input echo)``, ``reproduced (group differs)``: :func:`reports.ledger.verdict`), then
the counts: reproduced by computation apart from the other bases.  With ``--json``
``{"claims": [...], "counts": {status: n}, "verdicts": {...}, "reproduced_by_computation": n,
"bases": {basis: {status: n}}, "group_differs": [...], "chapters": [...], "partial": bool}``
(counts over all claims of the build, whatever the filters).  No build yet: one error line, exit 2.
"""

from __future__ import annotations

import argparse

from reports.claims import BASES
from reports.ledger import STATUSES


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("ledger", help="the ledger of the last build",
                              description="Show the claims of the last build with their status "
                              "and basis; only computed agreement counts as reproduced.")
    p.add_argument("--status", choices=STATUSES, action="append", default=None,
                   help="only claims with this status (repeatable)")
    p.add_argument("--basis", choices=tuple(BASES), action="append", default=None,
                   help="only claims with this basis (repeatable)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="build folder of that build (default: $PIDKIT_BUILD_DIR or build/)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    from reports.ledger import summary
    from reports.pipeline import read_ledger

    doc = read_ledger(args.out)
    claims = doc.get("claims", [])
    if args.status:
        claims = [c for c in claims if c.get("status") in set(args.status)]
    if args.basis:
        claims = [c for c in claims if c.get("basis", "computed") in set(args.basis)]
    s = summary(doc)
    return {
        "claims": claims,
        "counts": s["claims"],
        "verdicts": s["verdicts"],
        "reproduced_by_computation": s["reproduced_by_computation"],
        "bases": s["bases"],
        "group_differs": s["group_differs"],
        "chapters": doc.get("provenance", {}).get("chapters", []),
        "partial": doc.get("provenance", {}).get("partial", False),
    }


def format_text(result: dict) -> str:
    from reports.ledger import verdict
    from reports.render import in_printed_units, show, show_printed

    rows = [("id", "printed", "regenerated", "status")]
    for c in result["claims"]:
        reg = in_printed_units(c.get("regenerated"), c.get("scale", 1.0))
        rows.append((c["id"], show_printed(c.get("printed")), show(reg), verdict(c)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    verdicts = ", ".join(f"{k} {v}" for k, v in result["verdicts"].items()) or "no claims"
    scope = ", ".join(result["chapters"]) + (" (partial build)" if result["partial"] else "")
    lines.append(f"{len(result['claims'])} shown; all claims of {scope}: {verdicts}")
    lines.append(f"reproduced by computation: {result['reproduced_by_computation']} "
                 f"(the other bases and the reproduced claims whose group differs are counted "
                 f"apart)")
    return "\n".join(lines)
