"""``pidkit build [--only CHAPTER ...] [--jobs N] [--no-cache] [--out DIR] [--pdf [PATH]]``:
regenerate the report (``--pdf``: then print it to one PDF, :mod:`reports.pdf`).

Prints a progress bar on stderr when it is a terminal (study names and times; one plain line per
finished study otherwise) and, at the end, the claim and artifact statuses, the missing claims and
artifacts, crashed studies, the wall time, the cache hits and the time of every study (``*``: a
cached result, with the time of the run that computed it; also in ``timings`` of ``--json`` and in
``<build folder>/timings.json``, never in the reproducible report).  A build whose inputs have not
changed leaves the report as it is ("report unchanged").
The summary also says how many of the derivations' quick checks (:mod:`reports.quick_checks`)
passed and names each failed one.
Exit status 0 even when claims differ (that is what the ledger records), 1 when a study crashed
(the report is still written, with that study's claims missing) or a quick check failed (the
report is still written, the check shown failed), 2 on bad input (unknown chapter,
invalid claims file, a study value without a claim) and when the report cannot be written
(``--out ''``, ``--out`` naming a file, a read-only or full output folder: one line, ``cannot
write the report to DIR: permission denied``; the previous report is kept).  Generated code goes
to ``DIR/gen`` (unless ``$PIDKIT_GEN_DIR`` is set), the cache to ``DIR/cache``; an unusable
cache entry is recomputed with one ``pidkit: warning:`` line on stderr.
"""

from __future__ import annotations

import argparse

#: Studies record divergence and overflow as data; the runner's floating-point guard is off.
NUMERIC_GUARD = False


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, not {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, not {n}")
    return n


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("build", help="regenerate the report (build/report/)",
                              description="Regenerate the report: run the chapter studies "
                              "(cached), put every printed claim beside its regenerated value, "
                              "write build/report/.")
    p.add_argument("--only", metavar="CHAPTER", nargs="+", action="extend",
                   help="build only these chapters (ch2, ch3, ...); the report then holds only "
                   "them and replaces the previous one")
    p.add_argument("--jobs", "-j", metavar="N", type=_jobs, default=None,
                   help="run studies and render figures in N processes (default: the usable "
                   "cores; 1: serially, in this process)")
    p.add_argument("--no-cache", action="store_true",
                   help="recompute every study (fresh results are still written to the cache)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="build folder (default: $PIDKIT_BUILD_DIR or build/ beside "
                   "pyproject.toml); the report goes to DIR/report, the cache to DIR/cache, "
                   "generated code to DIR/gen (unless $PIDKIT_GEN_DIR is set)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--pdf", metavar="PATH", nargs="?", const="", default=None,
                   help="then print the report to one PDF with Chromium (index, chapters, "
                   "errata, derivations, provenance; default PATH: <report>/report.pdf); needs "
                   "chromium and Playwright for Python")
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    from reports.pipeline import build

    pdf = getattr(args, "pdf", None)
    if pdf is not None:  # fail before the studies run
        from reports import pdf as pdf_mod

        pdf_mod.check_available()
    result = build(chapters=args.only, jobs=args.jobs, use_cache=not args.no_cache,
                   out=args.out, progress=not args.json)
    out = result.to_dict()
    if pdf is not None:
        out["pdf"] = str(pdf_mod.print_report(result.report_dir, pdf or None))
    return out


def exit_status(result: dict) -> int:
    return 1 if result.get("crashed") or result.get("quick_checks", {}).get("failed") else 0


def _counts(counts: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in counts.items()) or "none"


def _bases(result: dict) -> list[str]:
    """Reproduced by computation apart from the other bases (reports.ledger.summary)."""
    if "bases" not in result:
        return []
    bases = ", ".join(f"{b} {sum(n.values())}" for b, n in result["bases"].items())
    return [f"  reproduced by computation {result['reproduced_by_computation']}; claims by "
            f"basis: {bases or 'none'}"]


def _listing(title: str, items: list[str], limit: int = 12) -> list[str]:
    if not items:
        return []
    more = f" (+{len(items) - limit} more)" if len(items) > limit else ""
    return [f"{title} ({len(items)}): " + ", ".join(items[:limit]) + more]


def format_text(result: dict) -> str:
    lines = [
        f"report: {result['report']}/index.html"
        + (f"  (partial: {', '.join(result['chapters'])})" if result["partial"]
           else f"  ({', '.join(result['chapters'])})"),
        f"claims ({result['n_claims']}): "
        f"{_counts(dict(sorted(result.get('verdicts', result['claims']).items())))}",
        *_bases(result),
        f"artifacts ({result['n_artifacts']}): {_counts(result['artifacts'])}",
    ]
    lines += _listing("reproduced while their group differs", result.get("group_differs", []))
    lines += _listing("missing claims", result["missing_claims"])
    lines += _listing("missing artifacts", result["missing_artifacts"])
    lines += _listing("undiagnosed differences", result["undiagnosed"])
    for c in result["crashed"]:
        lines.append(f"CRASHED {c['study']}: {c['error']}")
    qc = result.get("quick_checks") or {}
    if qc.get("total"):
        lines.append(f"quick checks of the derivations: {qc['passed']} of {qc['total']} passed"
                     + (f", {len(qc['failed'])} FAILED (derivations.html)" if qc["failed"]
                        else ""))
        lines += [f"QUICK CHECK FAILED {k}" for k in qc["failed"]]
    lines.append(f"studies {result['studies']}, cache hits {result['cache_hits']}, "
                 f"recomputed {result['cache_misses']}; wall time {result['wall_time']:.2f} s"
                 + ("; report unchanged (nothing rewritten)" if result.get("unchanged") else ""))
    lines += _times(result.get("timings", []))
    lines += [f"pdf: {result['pdf']}"] if result.get("pdf") else []
    return "\n".join(lines)


def _times(rows: list[dict], per_line: int = 4) -> list[str]:
    """Study times, slowest first: this build's time, or (``*``) the computing run's time of a
    cached result (``?`` when unknown)."""
    if not rows:
        return []

    def seconds(r):
        t = r["seconds"] if not r["cached"] else r.get("computed_seconds")
        return -1.0 if t is None else t

    cells = []
    for r in sorted(rows, key=seconds, reverse=True):
        t = seconds(r)
        shown = "?" if t < 0 else f"{t:.2f}"
        cells.append(f"{r['study']} {shown}{'*' if r['cached'] else ''}"
                     f"{' CRASHED' if r.get('crashed') else ''}")
    out = ["study times (s; * from the cache, as computed):"]
    out += ["  " + ",  ".join(cells[i:i + per_line]) for i in range(0, len(cells), per_line)]
    return out
