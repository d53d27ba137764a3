"""``pidkit lfc``: load frequency control tools (thesis Chapter 6).

    pidkit lfc worst-case --model nonreheat|reheat|newengland [--set NAME=LO:HI,...]
                          [--gains KP,KI,KD] [--printed] [--json]
    pidkit lfc design --model nonreheat|reheat|newengland [--set NAME=VALUE,...]
                      [--q Q1,Q2,...] [--r R] [--rule RULE] [--worst] [--json]

``worst-case`` (Section 6.3.3, :func:`numeric.worst_case.worst_case`): the bounds of every
coefficient of the droop-closed plant's denominator divided by R (with ``--gains``: of the PID
loop's characteristic polynomial) over the parameter box, Theorem 6.1's ``g3`` and the four
Kharitonov polynomials (all **constant term first**) with their exact Hurwitz verdicts.
Parameter names: ``K_P, T_P, T_G, T_T, R`` (non-reheat), plus ``T_R, c`` (reheat); ``H, D,
T_G, T_T, R`` (New England).  ``NAME=V`` fixes a parameter.  Names not set keep the thesis's
box (Section 6.4.1.2: ±50 % of the nominal values for the single-area plants; New England
``H in [26, 34], D in [8, 14], T_G in [0.1, 0.15]`` with ``T_T = 0.3, R = 0.05`` fixed),
listed in ``defaults``.  ``--printed``: the reheat plant as printed ((6.4)'s ``c T_R + 1``).

``design`` (Section 6.4.1, :func:`numeric.lfc_design.qrawcp_lfc`): the QRAWCP PID of the
all-pole LFC plant (6.13) at the given parameter values (default: the thesis's nominal ones),
``--worst`` on g3 of the thesis's box instead; rule ``kn`` (default; the corrected (6.29)-(6.32))
or any rule of ``pidkit qrawcp``; ``Q`` defaults to the inferred diag(100, 100, 1000) (padded
with ones for the 4th-order reheat plant).  For third-order plants the output also has the
printed and corrected (6.32) evaluated (``formula_632``).  Exit status 2 for bad input.
"""

from __future__ import annotations

import argparse

from derive.errors import InputError
from derive.parse import parse_number
from reports.commands._common import assignments, floats, fmt_poly_ascending, negative_values

NAME = "lfc"
MODELS = ("nonreheat", "reheat", "newengland")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME, help="load frequency control (Chapter 6): worst-case, design",
        description="Load frequency control tools (thesis Chapter 6).",
    )
    sub = p.add_subparsers(dest="lfc_command", metavar="SUBCOMMAND", parser_class=type(p))
    wc = sub.add_parser(
        "worst-case",
        help="coefficient bounds, g3 and Kharitonov polynomials over a parameter box (6.3.3)",
        description="Worst-case plant selection (thesis Section 6.3.3, Theorem 6.1).",
    )
    ds = sub.add_parser(
        "design", help="QRAWCP PID for an LFC plant (6.4.1)",
        description="QRAWCP-PID for the LFC plant (thesis (6.13)-(6.32), corrected).",
    )
    negative_values(p, wc, ds)
    for parser in (wc, ds):
        parser.add_argument("--model", default="nonreheat", choices=MODELS,
                            help="nonreheat (6.2, default), reheat (6.4), newengland (6.33)")
        parser.add_argument("--json", action="store_true", help="print one JSON object")
    wc.add_argument("--set", dest="set_params", default=None,
                    help="intervals NAME=LO:HI (or NAME=V to fix), comma separated")
    wc.add_argument("--gains", default=None,
                    help="Kp,Ki,Kd: bound the PID loop's characteristic polynomial instead")
    wc.add_argument("--printed", action="store_true",
                    help="reheat plant as printed in (6.4) (c T_R + 1, no s)")
    wc.set_defaults(func=run_worst_case)
    ds.add_argument("--set", dest="set_params", default=None,
                    help="parameter values NAME=VALUE, comma separated (default: nominal)")
    ds.add_argument("--q", default=None, help="diagonal of Q (default: 100,100,1000[,1])")
    ds.add_argument("--r", default="1", help="the scalar R (our convention B = e_n; default 1)")
    ds.add_argument("--rule", default="kn",
                    help="kn (default: added pole at -k_n) | coefficient | s3 | value:X | "
                    "dominant:M")
    ds.add_argument("--worst", action="store_true",
                    help="design on g3 of the thesis's box (the thesis's worst-case plant)")
    ds.set_defaults(func=run_design)
    p.set_defaults(func=_need_subcommand)
    return p


def _need_subcommand(args) -> dict:
    raise InputError("lfc needs a subcommand (one of: worst-case, design)")


def _items(text: str | None, model: str):
    from derive.worst_case import PARAMETERS

    return assignments(text, PARAMETERS[model], context=f" for model {model}")


def _positive(value: str, what: str) -> float:
    v = float(parse_number(value, what=what))
    if v <= 0:
        kind = "time constant " if what.split()[-1].startswith("T_") else ""
        raise InputError(f"{what}: the {kind}value must be positive, got {value}")
    return v


def parse_box(text: str | None, model: str) -> dict:
    """``"K_P=60:180,R=2.4"`` -> ``{"K_P": (60.0, 180.0), "R": (2.4, 2.4)}`` (validated)."""
    box = {}
    for name, value in _items(text, model):
        lo_t, sep, hi_t = value.partition(":")
        lo = _positive(lo_t, f"--set {name}")
        hi = _positive(hi_t, f"--set {name}") if sep else lo
        if lo > hi:
            raise InputError(f"--set {name}: empty interval, lower {lo_t} > upper {hi_t}")
        box[name] = (lo, hi)
    return box


def parse_values(text: str | None, model: str) -> dict:
    """``"K_P=100,R=2"`` -> ``{"K_P": 100.0, "R": 2.0}`` (validated, positive)."""
    return {name: _positive(value, f"--set {name}") for name, value in _items(text, model)}


def _gains(text):
    return floats(text, "--gains", 3, "Kp,Ki,Kd", "gains")


def run_worst_case(args) -> dict:
    from numeric.worst_case import THESIS_BOXES, worst_case

    box = parse_box(args.set_params, args.model)
    gains = None if args.gains is None else _gains(args.gains)
    res = worst_case(args.model, box, gains=gains, printed=args.printed).to_json()
    res["defaults"] = {k: list(v) for k, v in THESIS_BOXES[args.model].items() if k not in box}
    res["set"] = {k: list(v) for k, v in box.items()}
    return res


def run_design(args) -> dict:
    from numeric.lfc_design import INFERRED_Q, compare_632, lfc_plant, qrawcp_lfc

    params = parse_values(args.set_params, args.model)
    q = None if args.q is None else floats(args.q, "--q")
    r = float(parse_number(args.r, what="--r"))
    num, den = lfc_plant(args.model, params, worst=args.worst)
    res = qrawcp_lfc(args.model, params, q, r, args.rule, worst=args.worst)
    out = res.to_json()
    out.update(model=args.model, plant={"num": num, "den": den}, worst=bool(args.worst),
               params=params,
               q_source="given" if q is not None else
               f"inferred for the printed non-reheat gains: diag{tuple(INFERRED_Q)} "
               "(numeric.lfc_design.INFERRED_Q)")
    if len(den) == 4 and args.rule.strip().lower() == "kn":
        out["formula_632"] = compare_632(args.model, params, res.q, r,
                                         worst=args.worst).to_json()
        out["formula_632"].pop("design", None)
    return out


def format_text(result: dict) -> str:
    """A readable summary (worst-case or design)."""
    if "g3" in result:
        lines = [f"LFC worst case, model {result['model']} (coefficients constant term first)"]
        for name, iv in result["box"].items():
            if iv[0] == iv[1]:
                lines.append(f"  {name} = {iv[0]:g} (fixed)")
                continue
            tag = " (thesis box)" if name in result.get("defaults", {}) else ""
            lines.append(f"  {name} in [{iv[0]:g}, {iv[1]:g}]{tag}")
        for j, (lo, hi, how) in enumerate(zip(result["lower"], result["upper"],
                                              result["method"], strict=True)):
            lines.append(f"  s^{j}: [{lo:.6g}, {hi:.6g}]  ({how})")
        lines.append(f"  g3 [{' '.join(result['g3_pattern'])}]: {fmt_poly_ascending(result['g3'])}"
                     f"   Hurwitz: {'yes' if result['hurwitz']['g3'] else 'NO'}")
        for name, c in result["kharitonov"].items():
            lines.append(f"  {name}: {fmt_poly_ascending(c)}   Hurwitz: "
                         f"{'yes' if result['hurwitz'][name] else 'NO'}")
        lines.append(f"  robustly stable (box of coefficients): "
                     f"{'yes' if result['robustly_stable'] else 'NO'}")
        return "\n".join(lines)
    lines = [
        f"LFC QRAWCP design, model {result['model']}{' (worst-case g3)' if result['worst'] else ''}"
        f", rule {result['rule']}, Q = diag({', '.join(f'{v:g}' for v in result['q'])}), "
        f"R = {result['r']:g}",
        f"  plant: {result['plant']['num'][0]:.6g} / ({' '.join(f'{v:+.6g}' for v in result['plant']['den'])})",  # noqa: E501
        f"  Kp = {result['Kp']:.6g}   Ki = {result['Ki']:.6g}   Kd = {result['Kd']:.6g}",
        f"  added pole lam = {result['lam']:.6g}   matched powers {result['matched']}",
        f"  residual: {result['residual'] or 'none'}",
        f"  stable: {'yes' if result['stable'] else 'NO'}",
    ]
    if "formula_632" in result:
        f = result["formula_632"]
        lines.append("  (6.32) printed  : " + ", ".join(f"{k} = {v:.6g}"
                                                        for k, v in f["printed"].items()))
        lines.append("  (6.32) corrected: " + ", ".join(f"{k} = {v:.6g}"
                                                        for k, v in f["corrected"].items()))
    return "\n".join(lines)
