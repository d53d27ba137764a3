"""``pidkit kharitonov``: Kharitonov's robust-stability test of an interval polynomial.

    pidkit kharitonov --lower C0,...,Cn --upper C0,...,Cn [--json]

Coefficients are given **constant term first** (DESIGN.md): the family is
``{d0 + d1 s + ... + dn s^n : lower_k <= d_k <= upper_k}``.  The output has the four Kharitonov
polynomials (``polynomials``, K1..K4, constant term first; patterns in ``patterns``), their
``roots`` (``[[re, im], ...]``), ``hurwitz`` per polynomial, ``robustly_stable`` (all four
Hurwitz, exact Routh test) and ``test_set``: the reduced set of Anderson, Jury & Mansour (1987)
for low degrees (Theorem 6.1 for degree 3) with its own verdict, which always agrees.  The
reduced sets assume every coefficient interval strictly on the leading coefficient's side of 0;
``test_set.sign_condition`` checks that first, and a box reaching 0 there is "not robustly
stable" (e.g. "the box contains polynomials with a_0 <= 0").  ``reason`` says why in one line;
``witness`` is a member of the box that is not Hurwitz (a failing Kharitonov polynomial), or
``null``.  See :mod:`numeric.kharitonov`.  Exit status 0 whatever the verdict; 2 for bad input
(including a leading interval containing 0: Kharitonov's theorem needs it of fixed sign).
"""

from __future__ import annotations

import argparse

from derive.errors import InputError
from derive.parse import parse_vector
from reports.commands._common import fmt_poly_ascending, negative_values

NAME = "kharitonov"
MAX_COEFFICIENTS = 51  # degree <= 50


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="Kharitonov polynomials and the robust-stability verdict of an interval polynomial",
        description=(
            "Kharitonov's theorem for the interval polynomial with coefficient bounds "
            "--lower/--upper (constant term first): the four Kharitonov polynomials, their "
            "roots, the verdict, and the reduced test set for degree <= 5."
        ),
    )
    negative_values(p)
    p.add_argument("--lower", required=True,
                   help="lower bounds C0,...,Cn (constant term first, comma or space separated)")
    p.add_argument("--upper", required=True, help="upper bounds C0,...,Cn (constant term first)")
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def _bounds(text: str, what: str) -> list[float]:
    values = parse_vector(text, min_len=1, max_len=10_000, what=what)
    if len(values) > MAX_COEFFICIENTS:
        raise InputError(
            f"{what} has {len(values)} coefficients: at most {MAX_COEFFICIENTS} (degree 50)"
        )
    return [float(v) for v in values]


def run(args) -> dict:
    from numeric.kharitonov import kharitonov_analysis

    lower = _bounds(args.lower, "--lower")
    upper = _bounds(args.upper, "--upper")
    return kharitonov_analysis(lower, upper).to_json()


def _fmt_roots(rs) -> str:
    return ", ".join(f"{re:.6g}" if im == 0 else f"{re:.6g}{im:+.6g}j" for re, im in rs)


def format_text(result: dict) -> str:
    """A readable summary."""
    n = len(result["lower"]) - 1
    lines = [f"Interval polynomial of degree {n} (coefficients constant term first)"]
    agree = result.get("roots_agree") or [True] * len(result["names"])
    for name, c, rs, ok, pat, ag in zip(result["names"], result["polynomials"], result["roots"],
                                        result["hurwitz"], result["patterns"].values(), agree,
                                        strict=True):
        lines.append(f"  {name} [{' '.join(pat)}]: {fmt_poly_ascending(c)}")
        lines.append(f"     roots: {_fmt_roots(rs)}   Hurwitz: {'yes' if ok else 'NO'}")
        if not ag:
            lines.append("     (the floating-point roots disagree with the exact Routh verdict: "
                         "ill-conditioned or on the axis; the verdict is the exact one)")
    ts = result["test_set"]
    tested = ", ".join(ts["polynomials"]) or "coefficient signs only"
    if not ts.get("sign_condition", {}).get("holds", True):
        tested = "not applicable"
    lines.append(f"  reduced test set: {tested} ({ts['rule']}) -> "
                 f"{'stable' if ts['verdict'] else 'not robust'}")
    lines.append(f"  robustly stable: {'yes' if result['robustly_stable'] else 'NO'}"
                 f" ({result['reason']})")
    w = result.get("witness")
    if w:
        lines.append(f"  witness (a member of the box, not Hurwitz): {w['name']} = "
                     f"{fmt_poly_ascending(w['coefficients'])}")
    return "\n".join(lines)
