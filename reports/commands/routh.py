"""``pidkit routh``: symbolic Routh array of a polynomial in ``s`` with one parameter (thesis
Section 5.4: Routh array (5.24), Krishnamurthi's corollary (5.26)-(5.30)).

    pidkit routh POLY --param P [--json]

POLY is a polynomial in ``s`` whose coefficients are polynomials in the parameter ``P`` (e.g.
``"s^3 + 3*s^2 + 2*s + K"`` with ``--param K``), parsed by :func:`derive.routh.parse_param_poly`
(no ``eval``; the only names are ``s`` and ``P``).  Output (``--json``): ``stable_intervals``
(open intervals ``[lo, hi]`` of ``P`` for which the polynomial is Hurwitz, ``null`` for an
infinite end; floats), ``stable_intervals_exact`` (the ends as SymPy text), ``critical_values``
(Krishnamurthi: the real roots of the ``s^1``-row entry; floats) and ``critical_values_exact``,
``first_column`` (SymPy-parsable text, ``s^n`` first), ``rows`` ({"s^k": [...]}), ``events``
(where the epsilon or auxiliary-polynomial rule was used), ``degree_drop`` (values of ``P`` where
the leading coefficient vanishes), ``param``, ``degree``, ``polynomial``, ``lowest_terms``.
``root_counts``: ``null`` when POLY depends on ``P``; for a numeric POLY the exact numbers of
roots (with multiplicity) ``rhp``, ``lhp``, ``imaginary_axis`` (summing to the degree) from
:func:`derive.routh.root_counts`: the factor ``gcd(p(s), p(-s))`` (``common_factor``, its roots
symmetric about the origin, counted exactly, ``common_factor_roots``) is split off and the
Routh array of the quotient (``reduced_polynomial``, ``reduced_rows``,
``reduced_first_column``) counts the rest; ``rules`` says which rule was applied where
(``{"rule": "common factor", "factor": ...}``, ``{"rule": "epsilon", "row": "s^k", "table":
"reduced"}``), ``array_sign_changes`` is the sign-change count of POLY's own array (the epsilon
method alone, wrong when POLY has roots on the imaginary axis).  Limits: degree <=
``MAX_CLI_DEGREE`` in ``s`` and <= ``MAX_CLI_PARAM_DEGREE`` in ``P``.
"""

from __future__ import annotations

import argparse
import re

from derive.errors import InputError

NAME = "routh"

_MINUS_VALUE = re.compile(r"^-(?!-|h$)")

MAX_CLI_DEGREE = 12
"""Highest degree in ``s`` the command accepts (the symbolic array's cost grows quickly)."""
MAX_CLI_PARAM_DEGREE = 6
"""Highest degree in the parameter the command accepts."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="Routh array, Krishnamurthi critical values and the stable intervals of a "
        "one-parameter polynomial",
        description=(
            "Routh array of POLY (a polynomial in s with one parameter P), epsilon method for a "
            "zero pivot, auxiliary polynomial for a zero row; Krishnamurthi's critical values "
            "(s^1 row = 0) and the exact open intervals of P for which POLY is Hurwitz "
            "(thesis Section 5.4)."
        ),
    )
    if hasattr(p, "_negative_number_matcher"):
        # POLY may start with a minus sign ("-s^2 - s - K"): every "-x" other than -h is a
        # value here (this command has no single-dash options besides -h)
        p._negative_number_matcher = _MINUS_VALUE
    p.add_argument("poly", metavar="POLY",
                   help="polynomial in s and P, e.g. 's^3 + 3*s^2 + 2*s + K'")
    p.add_argument("--param", required=True, metavar="P", help="the parameter's name, e.g. K")
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def _float(x) -> float | None:
    return None if x is None else float(x.evalf(30))


def _text(x) -> str | None:
    return None if x is None else str(x)


def run(args) -> dict:
    from derive.routh import parse_param_poly, root_counts, routh_analysis

    if args.param == "s":
        raise InputError("--param: the parameter name must differ from the variable 's'")
    coeffs, s, p = parse_param_poly(
        args.poly, args.param, what="POLY",
        max_degree=MAX_CLI_DEGREE, max_param_degree=MAX_CLI_PARAM_DEGREE,
    )
    res = routh_analysis(coeffs, p, s)
    arr = res.array
    numeric = not any(c.free_symbols for c in arr.coeffs)
    counts = root_counts(arr.coeffs, s).to_json() if numeric else None
    return {
        "param": str(p),
        "degree": arr.degree,
        "polynomial": _poly_text(arr.coeffs),
        "stable_intervals": [[_float(lo), _float(hi)] for lo, hi in res.stable_intervals],
        "stable_intervals_exact": [[_text(lo), _text(hi)] for lo, hi in res.stable_intervals],
        "critical_values": [_float(c) for c in res.critical_values],
        "critical_values_exact": [str(c) for c in res.critical_values],
        "degree_drop": [_float(c) for c in res.degree_drop],
        "first_column": [str(c) for c in arr.first_column],
        "rows": {f"s^{k}": [str(c) for c in r] for k, r in zip(arr.powers, arr.rows, strict=True)},
        "events": list(arr.events),
        "lowest_terms": arr.lowest_terms,
        "root_counts": counts,
    }


def _poly_text(coeffs) -> str:
    """``c_n*s**n + ... + c_0`` in descending powers (SymPy-parsable)."""
    n = len(coeffs) - 1
    terms = []
    for k, c in enumerate(coeffs):
        if c == 0:
            continue
        power = n - k
        mono = "" if power == 0 else ("s" if power == 1 else f"s**{power}")
        text = str(c)
        if not mono:
            terms.append(f"({text})" if c.is_Add else text)
        elif c == 1:
            terms.append(mono)
        elif c == -1:
            terms.append(f"-{mono}")
        else:
            terms.append(f"({text})*{mono}" if c.is_Add else f"{text}*{mono}")
    return " + ".join(terms).replace("+ -", "- ")


def _end(x, inf: str) -> str:
    return inf if x is None else f"{x:.10g}"


def format_text(result: dict) -> str:
    """A readable summary: the array, the critical values and the stable intervals."""
    p = result["param"]
    lines = [f"Routh array of {result['polynomial']} (parameter {p})"]
    width = max(len(k) for k in result["rows"])
    for k, row in result["rows"].items():
        lines.append(f"  {k.rjust(width)} | " + "   ".join(row))
    for e in result["events"]:
        if e["rule"] == "epsilon":
            lines.append(f"  s^{e['power']}: zero pivot replaced by epsilon (limit epsilon -> 0+)")
        else:
            lines.append(f"  s^{e['power']}: zero row; auxiliary polynomial {e['auxiliary']} "
                         "(roots symmetric about the origin)")
    counts = result.get("root_counts")
    if counts is not None:
        lines.append(f"  Roots: {counts['rhp']} in the right half plane, {counts['lhp']} in the "
                     f"left, {counts['imaginary_axis']} on the imaginary axis (with multiplicity)")
        for r in counts["rules"]:
            if r["rule"] == "common factor":
                lines.append(f"    gcd(p(s), p(-s)) = {r['factor']} split off (roots symmetric "
                             "about the origin, counted exactly)")
            else:
                lines.append(f"    reduced polynomial {counts['reduced_polynomial']}: {r['rule']} "
                             f"at {r['row']}")
    crit = ", ".join(f"{v:.10g}" for v in result["critical_values"]) or "none"
    lines.append(f"  Krishnamurthi critical values (s^1 row = 0): {crit}")
    if result["stable_intervals"]:
        parts = [f"{_end(lo, '-inf')} < {p} < {_end(hi, 'inf')}"
                 for lo, hi in result["stable_intervals"]]
        lines.append("  Hurwitz for: " + ";  ".join(parts))
    else:
        lines.append(f"  Hurwitz for no value of {p}")
    return "\n".join(lines)
