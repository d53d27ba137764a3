"""``pidkit qrawcp``: a QRAWCP PID for a proper plant (thesis Sections 3.2-3.3).

    pidkit qrawcp --num NUM --den DEN [--q Q1,Q2,...] [--r R] [--kd KD | --lam-rule RULE]
                  [--delta D] [--pi] [--json]

``--kd KD`` implies ``--lam-rule kd`` (2nd-order plants).  Without ``--kd`` or ``--lam-rule``
the rule is ``auto`` (:mod:`numeric.qrawcp`): the thesis's reading (``s3`` with the added pole
mirrored into the left half-plane, or ``dominant:2`` for a 2nd-order PID), and if that loop is
unstable a search of the added-pole location for a stabilising design; the output says which
rule was used and why (``rule``, ``rule_reason``).  Plants with zeros are matched on the full
loop polynomial ``s den + num (Kd s^2 + Kp s + Ki)``.
The output is the dict of :meth:`numeric.qrawcp.QrawcpResult.to_json`.
"""

from __future__ import annotations

import argparse

from derive.errors import InputError
from derive.parse import parse_float, parse_plant_floats
from reports.commands._common import (
    add_json,
    add_weight_arguments,
    floats,
    fmt_poles,
    fmt_poly,
    negative_values,
)

NAME = "qrawcp"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="QRAWCP PID (LQR + compensating pole) for a proper plant NUM/DEN",
        description=(
            "QRAWCP PID design: LQR on the controllable canonical form (B = e_n, Q = diag(q), "
            "R = r), one compensating pole, coefficient matching with the PID loop "
            "s*den + num*(Kd s^2 + Kp s + Ki) (thesis (3.11)-(3.21))."
        ),
    )
    negative_values(p)
    p.add_argument("--num", required=True,
                   help="numerator: coefficients highest power first or a polynomial in s")
    p.add_argument(
        "--den", required=True,
        help="denominator: coefficients highest power first ('1 2 1', '1,2,1') or a "
        "polynomial in s ('(s+1)^2')",
    )
    add_weight_arguments(p, "the scalar R (default 1)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--kd", help="derivative gain Kd (implies --lam-rule kd; order 2)")
    g.add_argument(
        "--lam-rule", dest="lam_rule",
        help="auto (default) | kd | value:X (lam = X) | coefficient | s3 | dominant:M (lam = "
        "M x Re of the dominant LQR pole)",
    )
    p.add_argument(
        "--delta", default="0",
        help="shift added to lam with --lam-rule coefficient (solar-tracker rule)",
    )
    p.add_argument("--pi", action="store_true", help="QRAWCP-PI (Kd = 0)")
    add_json(p)
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    from numeric.qrawcp import AUTO, design

    num, den = parse_plant_floats(args.num, args.den)  # no SymPy for lists and numbers
    order = len(den) - 1
    q = None
    if args.q is not None:
        q = floats(args.q, "--q")
        if len(q) != order:
            raise InputError(f"--q has {len(q)} entr{'y' if len(q) == 1 else 'ies'} but the "
                             f"plant has order {order}")
    r = parse_float(args.r, what="--r")
    delta = parse_float(args.delta, what="--delta")
    kd = None if args.kd is None else parse_float(args.kd, what="--kd")
    if kd is not None:
        rule = "kd"
    elif args.lam_rule is not None:
        rule = args.lam_rule
    else:
        rule = AUTO
    if delta != 0.0 and rule.strip().lower() != "coefficient":
        raise InputError("--delta applies only to --lam-rule coefficient")
    return design(num, den, q=q, r=r, lam_rule=rule, kd=kd, delta=delta,
                  pi=args.pi).to_json()


def format_text(result: dict) -> str:
    """A readable summary of a QRAWCP design."""
    qdiag = ", ".join(f"{v:g}" for v in result["q"])
    lines = [
        f"QRAWCP design (rule {result['rule']}, Q = diag({qdiag}), R = {result['r']:g})",
        f"  Kp = {result['Kp']:.6g}   Ki = {result['Ki']:.6g}   Kd = {result['Kd']:.6g}",
        f"  added pole lam = {result['lam']:.6g}",
        f"  LQR gain K = [{', '.join(f'{v:.6g}' for v in result['lqr_gain'])}]",
        f"  LQR poles: {fmt_poles(result['lqr_poles'])}",
        f"  target   : {fmt_poly(result['target_poly'])}",
        f"  achieved : {fmt_poly(result['achieved_poly'])}",
        f"  matched powers of s: {result['matched']}",
    ]
    if result["residual"]:
        res = ", ".join(f"{k}: {v:.6g}" for k, v in result["residual"].items())
        lines.append(f"  residual (target - achieved): {res}")
    else:
        lines.append("  residual: none (every coefficient matched)")
    lines.append(f"  closed-loop poles: {fmt_poles(result['closed_loop_poles'])}")
    lines.append(f"  stable: {'yes' if result['stable'] else 'NO'}")
    if result.get("rule_reason"):
        lines.append(f"  why this rule: {result['rule_reason']}")
        if result.get("explicit_rule") and result["explicit_rule"] != result["rule"]:
            pi = " --pi" if "(PI)" in result["rule"] else ""
            lines.append("  the same design with an explicit rule: --lam-rule "
                         f"{result['explicit_rule']}{pi}")
    lines.append("  formulas:")
    for k, v in result["formulas"].items():
        lines.append(f"    {k} = {v}")
    return "\n".join(lines)
