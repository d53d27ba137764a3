"""``pidkit plant``: your own plant, end to end (the plant file of ``docs/plant-file.md``).

    pidkit plant new NAME [--out FILE] [--force] [--json]
    pidkit plant analyse FILE [--no-cache] [--json]
    pidkit plant report FILE --out DIR [--no-cache] [--json]

``new`` writes ``NAME.toml`` (or ``--out FILE``; an existing file is kept unless ``--force``):
a commented template that itself analyses cleanly.  ``analyse`` reads the plant file
(:func:`numeric.plant.load`: a bad file is ONE line naming the file, the key and the problem,
exit 2) and prints :func:`numeric.plant_analysis.analyse`: ``design`` {Kp, Ki, Kd, lam, rule,
rule_reason, stable, closed_loop_poles, ...}, ``loop_polynomial``, ``bounds`` {name:
{stable_intervals (``null`` for an infinite end), critical_values, ...}}, ``kharitonov``
{coefficient_intervals (constant term first), stable, box_stable, ...}, ``sbl``,
``adaptive_law``, ``specs`` (step specs, indices (2.32), margins), ``cross_checks`` [{id,
symbolic, numeric, tolerance, agree, note}] and ``cross_checks_agree``.  ``report`` writes
the plant's report into ``DIR/report`` as ``pidkit build --out DIR`` writes the thesis's
(:mod:`reports.plant_report`: figures, tables, pages and a ledger of the cross-checks).

Cache.  The result is stored under ``$PIDKIT_CACHE_DIR/plant`` (default: the user's cache
folder, ``platformdirs.user_cache_dir("pidkit")/plant``) keyed by the sha256 of the file's
bytes and path, the source of ``derive/``, ``numeric/`` (:func:`reports.cache.source_digest`)
and the library versions, as verified entries of :class:`reports.cache.Cache`; a second
``analyse`` of the same file with the same code is a lookup (``--no-cache`` recomputes and
refreshes the entry).  The generated numeric code of the plant's coefficients and of its
adaptive law lives, as all generated code, in the folder of :mod:`derive.codegen`.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

from derive.errors import InputError
from reports.commands._common import fmt_number as _g

NAME = "plant"

TEMPLATE = """\
# A plant file for `pidkit plant analyse` (format: docs/plant-file.md).
# Everything below is an example: replace it with your plant.
name = {name}

[plant]
# Numerator and denominator: polynomials in s and the parameters declared below.
# Operators + - * / ^ (or **), parentheses, numbers; multiplication is written (2*s, not 2s);
# division only by numbers (write a rational form multiplied through: m*s^2 + b*s + k).
# Here: a mass-spring-damper driven through an actuator lag tau.
num = "k_a"
den = "(m*s^2 + c*s + k)*(tau*s + 1)"

[parameters]
# A number, or {{ nominal = x, interval = [lo, hi] }} for an uncertain parameter.
m = {{ nominal = 1.0, interval = [0.8, 1.2] }}   # mass [kg]
c = 0.5                                        # damping [N s/m]
k = 2.0                                        # stiffness [N/m]
tau = 0.1                                      # actuator time constant [s]
k_a = 1.0                                      # actuator gain [N/V]

[design]
# QRAWCP PID (thesis Sections 3.2-3.3); all optional.
q = [1, 1, 1]         # diagonal of Q, one weight per state (default: ones)
r = 1.0               # R > 0
lam_rule = "auto"     # auto | kd | value:X | coefficient | s3 | dominant:M

# [controller]        # instead of [design]: a fixed PID Kp + Ki/s + Kd s
# Kp = 10.0
# Ki = 5.0
# Kd = 1.0

[analysis]
# All optional.
bounds = ["m"]        # Routh/Krishnamurthi stability intervals of these parameters
# samples = 4096      # Sobol points of the sampled box check
# seed = 0
# horizon = 20.0      # step-response horizon [s] (default: from the response's modes)
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME, help="your own plant: plant new NAME | plant analyse FILE | plant report FILE "
                   "--out DIR",
        description="Plant files (TOML): a transfer function in named parameters with nominal "
                    "values and intervals; write a template, analyse one, or build its report.",
    )
    sub = p.add_subparsers(dest="plant_command", metavar="SUBCOMMAND", parser_class=type(p))
    new = sub.add_parser("new", help="write a commented template plant file NAME.toml",
                         description="Write a commented template plant file.")
    new.add_argument("plant_name", metavar="NAME", help="the plant's name (file NAME.toml)")
    new.add_argument("--out", help="write to FILE instead of NAME.toml")
    new.add_argument("--force", action="store_true", help="overwrite an existing file")
    an = sub.add_parser(
        "analyse", aliases=["analyze"],
        help="design, Routh bounds, Kharitonov, SBL, adaptive law, specs, cross-checks",
        description="Analyse a plant file: QRAWCP design, loop polynomial, Routh/Krishnamurthi "
                    "bounds, Kharitonov and box verdicts, SBL regions, the adaptive law, step "
                    "specs, indices and margins, each with its numeric cross-check.")
    an.add_argument("file", metavar="FILE", help="the plant file (TOML)")
    an.add_argument("--no-cache", action="store_true",
                    help="recompute (and refresh the cached result)")
    rep = sub.add_parser(
        "report", help="the plant's report (figures, tables, a ledger of the cross-checks)",
        description="Build the report of a plant file with the thesis report's pipeline: "
                    "designs and step responses, SBL region, Routh bound sweeps, Kharitonov "
                    "value set and box check, an adaptive run against the fixed-sum baseline, "
                    "and a ledger whose entries are the cross-checks.")
    rep.add_argument("file", metavar="FILE", help="the plant file (TOML)")
    rep.add_argument("--out", metavar="DIR", required=True,
                     help="output folder: the report goes to DIR/report (built aside and moved "
                          "into place; a DIR/report that is not a plant report is never "
                          "replaced), the figure cache to DIR/cache")
    rep.add_argument("--no-cache", action="store_true",
                     help="recompute the analysis and the figures (and refresh the caches)")
    for parser in (new, an, rep):
        parser.add_argument("--json", action="store_true", help="print one JSON object")
    new.set_defaults(func=run_new)
    an.set_defaults(func=run_analyse)
    rep.set_defaults(func=run_report)
    p.set_defaults(func=_need_subcommand)
    return p


def _need_subcommand(args) -> dict:
    raise InputError("plant needs a subcommand (one of: new, analyse, report)")


# --------------------------------------------------------------------------------------------
# new

_PLAIN = re.compile(r"^[^/\\\x00]+$")


def template(name: str) -> str:
    """The template plant file for ``name`` (a TOML basic string, escaped)."""
    return TEMPLATE.format(name=json.dumps(name))


def run_new(args) -> dict:
    name = args.plant_name
    if not name.strip() or len(name) > 200:
        raise InputError("NAME must be non-empty text of at most 200 characters")
    if args.out is not None:
        path = Path(args.out)
    else:
        if not _PLAIN.match(name) or name in (".", ".."):
            raise InputError(f"NAME {name!r} is not a plain file name: use --out FILE")
        path = Path(f"{name}.toml")
    text = template(name)
    if path.exists() and not args.force:
        raise InputError(f"{path}: exists (use --force to overwrite)")
    if path.exists() and not path.is_file():
        raise InputError(f"{path}: exists and is not a regular file")
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    return {"written": str(path), "name": name, "bytes": len(text.encode("utf-8"))}


# --------------------------------------------------------------------------------------------
# analyse


def cache_dir() -> Path:
    """``$PIDKIT_CACHE_DIR/plant``, else ``platformdirs.user_cache_dir("pidkit")/plant``."""
    env = os.environ.get("PIDKIT_CACHE_DIR")
    if env:
        return Path(env) / "plant"
    import platformdirs

    return Path(platformdirs.user_cache_dir("pidkit")) / "plant"


def _cache_key(path: str, data: bytes) -> str:
    import hashlib

    from numeric.plant_analysis import FORMAT
    from reports.cache import canonical_json, library_versions, sha256_text, source_digest

    return sha256_text(canonical_json({
        "command": "plant analyse", "format": FORMAT, "path": path,
        "file": hashlib.sha256(data).hexdigest(),
        "sources": source_digest(), "versions": library_versions(),
    }))


def _payload_problem(payload) -> str | None:
    if not isinstance(payload, dict) or "cross_checks" not in payload or "design" not in payload:
        return "not a plant analysis"
    return None


def cached_analysis(path: str, *, read: bool = True) -> dict:
    """The analysis JSON of the plant file at ``path`` (:meth:`numeric.plant_analysis.
    PlantAnalysis.to_json`, strict JSON values), from the result cache when it holds this
    file's bytes analysed by this code (``read=False``: recompute and refresh the entry);
    ``"cached"`` says which.  ``pidkit plant report`` can build on this."""
    from numeric.plant import read_bytes
    from reports.cache import Cache
    from reports.strict_json import strict

    data = read_bytes(path)
    cache = Cache(cache_dir(), read=read)
    key = _cache_key(str(path), data)
    result = cache.load(key, check=_payload_problem)
    if result is None:
        from numeric.plant import load
        from numeric.plant_analysis import analyse

        result = strict(analyse(load(path)).to_json())
        cache.store(key, result)
        result["cached"] = False
    else:
        result["cached"] = True
    return result


def run_analyse(args) -> dict:
    result = cached_analysis(args.file, read=not args.no_cache)
    for w in result.get("warnings", []):
        sys.stderr.write(f"pidkit: warning: {args.file}: {w}\n")
    return result


# --------------------------------------------------------------------------------------------
# report


def run_report(args) -> dict:
    from reports.plant_report import build_report

    result = build_report(args.file, args.out, use_cache=not args.no_cache)
    for w in result.get("warnings", []):
        sys.stderr.write(f"pidkit: warning: {args.file}: {w}\n")
    return result


def _report_text(result: dict) -> str:
    counts = ", ".join(f"{k} {v}" for k, v in result["cross_checks"].items()) or "none"
    lines = [f"report: {result['report']}/index.html  ({result['plant']})",
             f"cross-checks ({result['n_cross_checks']}): {counts}"]
    if result["differs"]:
        lines.append("  DISAGREE: " + ", ".join(result["differs"]))
    lines.append(f"figures {len(result['figures'])}, tables {len(result['tables'])}"
                 + (f"; not drawn: {', '.join(s['id'] for s in result['skipped'])}"
                    if result["skipped"] else ""))
    lines.append(f"analysis {'from the cache' if result['analysis_cached'] else 'computed'}; "
                 f"wall time {result['wall_time']:.2f} s")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# text output


def _interval(lo, hi, name) -> str:
    a = "-inf" if lo is None else f"{lo:.6g}"
    b = "inf" if hi is None else f"{hi:.6g}"
    return f"{a} < {name} < {b}"


def format_text(result: dict) -> str:
    """A readable summary of ``plant new``, ``plant analyse`` or ``plant report``."""
    if result.get("command") == "plant report":
        return _report_text(result)
    if "written" in result:
        return f"wrote {result['written']} (template for {result['name']!r}; edit it, then " \
               f"pidkit plant analyse {result['written']})"
    p = result["plant"]
    d = result["design"]
    lines = [f"{p['name']}  ({p['source']}; order {p['order']}, relative degree "
             f"{p['relative_degree']})",
             f"  nominal plant: {p['nominal']['text']}"]
    unc = p["uncertain"]
    if unc:
        lines.append("  uncertain: " + ", ".join(
            f"{k} in [{p['parameters'][k]['interval'][0]:g}, {p['parameters'][k]['interval'][1]:g}]"
            for k in unc))
    if not d.get("exists", True):
        lines.append(f"  design: none ({d['error']})")
    else:
        src = "QRAWCP" if d["source"] == "qrawcp" else "fixed controller"
        lines.append(f"  {src}: Kp = {_g(d['Kp'])}  Ki = {_g(d['Ki'])}  Kd = {_g(d['Kd'])}"
                     + (f"  lam = {_g(d['lam'])}" if d.get("lam") is not None else "")
                     + f"  (rule {d['rule']}: {d.get('rule_reason')})")
        lines.append(f"  nominal closed loop: {'stable' if d.get('stable') else 'UNSTABLE'}")
    for name, b in result["bounds"].items():
        if b.get("skipped"):
            continue
        ivs = "; ".join(_interval(lo, hi, name) for lo, hi in b["stable_intervals"]) or "none"
        crit = ", ".join(_g(c) for c in b["critical_values"]) or "none"
        lines.append(f"  Routh bounds of {name} (others nominal): {ivs}; Krishnamurthi values "
                     f"{crit}")
    k = result["kharitonov"]
    if not k.get("skipped"):
        verdict = "robustly stable" if k["stable"] else "not robustly stable"
        lines.append(f"  Kharitonov (coefficient box): {verdict} -- {k['reason']}")
        lines.append(f"  parameter box: {'stable' if k['box_stable'] else 'NOT stable'} "
                     f"({k['box_method']})")
    s = result["sbl"]
    if not s.get("skipped"):
        n = s["nominal"]
        where = "inside" if n["design_inside"] else "outside"
        lines.append(f"  SBL at Kd = {_g(s['kd'])}: design {where} the nominal region")
        if s.get("kharitonov"):
            lines.append("  common region of the Kharitonov plants: design "
                         + ("inside" if s["kharitonov"]["design_inside"] else "outside"))
    a = result["adaptive_law"]
    if a.get("derived"):
        lines.append(f"  adaptive law: g_n = {a['gradient']}")
    else:
        lines.append(f"  adaptive law: not derived ({a.get('error')})")
    sp = result["specs"]
    if not sp.get("skipped"):
        if sp.get("simulated"):
            st = sp["step"]
            lines.append(f"  step: rise {_g(st['rise_time'])} s, settling {_g(st['settling_time'])}"
                         f" s, overshoot {_g(st['overshoot'])} %; ISE {_g(sp['indices']['ISE'])}, "
                         f"IAE {_g(sp['indices']['IAE'])}")
        else:
            lines.append(f"  step: not simulated ({sp.get('reason')})")
        m = sp.get("margins", {})
        if "error" not in m:
            lines.append(f"  margins: GM {_g(m['gm_db'])} dB, PM {_g(m['pm_deg'])} deg, "
                         f"Ms {_g(m['sensitivity_peak'])}")
    lines.append("  cross-checks:")
    for c in result["cross_checks"]:
        lines.append(f"    {'ok       ' if c['agree'] else 'DISAGREE '} {c['id']}  "
                     f"(tolerance {c['tolerance']})")
    if result.get("cached"):
        lines.append("  (cached result)")
    return "\n".join(lines)
