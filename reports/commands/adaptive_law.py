"""``pidkit adaptive-law``: the adaptive weight-update law (thesis Section 4.2, (4.8)-(4.14))
derived symbolically for any proper plant.

    pidkit adaptive-law --num NUM --den DEN [--json]

NUM/DEN as in :mod:`derive.parse` (coefficients or a polynomial in ``s``; the denominator is made
monic).  Output (``--json``): ``gradient`` ((4.13) without alpha: ``w_n <- w_n - alpha*gradient``),
``denominator`` (the long denominator ``v`` of (4.14)), ``ratio_rule``
(``u_n (d/dt e_inst)/(di/dt)``), ``denominator_on_trajectory`` (``v`` with the plant equation
substituted), ``reduces`` (True when (4.13) equals the ratio rule on every trajectory, proven by
SymPy), ``denominator_is_b0_di``, ``order``, ``b0``, ``symbols``.  The strings are SymPy text
(``y0, y1, ...`` output and derivatives, ``i0, i1, ...`` plant input and derivatives, ``u_n``,
``r``); input is never ``sympify``-ed.
"""

from __future__ import annotations

import argparse

from derive.parse import parse_plant
from reports.commands._common import negative_values

NAME = "adaptive-law"
MAX_CLI_ORDER = 12
"""Highest plant order the command accepts (the symbolic elimination grows with the order)."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="the adaptive weight-update law (4.13)-(4.14) of NUM/DEN and its ratio-of-rates form",
        description=(
            "Derive the gradient-descent weight update (thesis (4.8)-(4.14)) for the plant "
            "NUM/DEN and prove that on every trajectory it is the ratio-of-rates rule "
            "g_n = u_n (d/dt e_inst)/(d/dt i)."
        ),
    )
    negative_values(p)
    p.add_argument("--num", required=True, help="numerator (coefficients or polynomial in s)")
    p.add_argument("--den", required=True, help="denominator (coefficients or polynomial in s)")
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    from derive.adaptive import law

    plant = parse_plant(args.num, args.den, max_order=MAX_CLI_ORDER)
    lw = law(list(plant.num), list(plant.den))
    return {"plant": str(plant), **lw.to_json()}


def format_text(result: dict) -> str:
    """A short human-readable summary."""
    lines = [
        f"Adaptive law for {result['plant']} (order {result['order']}, b0 = {result['b0']})",
        "  w_n <- w_n - alpha * g_n,",
        f"  g_n = {result['gradient']}",
        f"  v   = {result['denominator']}",
        f"  v on trajectories = {result['denominator_on_trajectory']}",
        f"  ratio-of-rates rule: {result['ratio_rule']}",
        f"  reduces to the ratio rule (proven): {result['reduces']}",
    ]
    return "\n".join(lines)
