"""Argument helpers shared by the ``pidkit`` commands (not a command: the name starts with ``_``,
so :mod:`reports.cli` does not register it).

- :func:`negative_values`: option values such as ``-1,1``, ``-1e-3`` or ``-0.5`` are values here
  (no pidkit option looks like a negative number; argparse's default pattern only accepts ``-1``
  and ``-.5``).
- :func:`add_plant_arguments` / :func:`all_pole_plant`: ``--num`` / ``--den`` parsed by the safe
  parser of :mod:`derive.parse`, and the all-pole check of the QRAWCP/LQG realisations.
- :func:`assignments`: ``NAME=VALUE,...`` lists (``--set``) with a whitelist of names.
- Text output: :func:`fmt_number`, :func:`fmt_poly` (highest power first),
  :func:`fmt_poly_ascending` (constant first), :func:`fmt_poles`.
"""

from __future__ import annotations

import re

from derive.errors import InputError
from derive.parse import Plant, parse_floats, parse_plant

NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def negative_values(*parsers) -> None:
    for p in parsers:
        if hasattr(p, "_negative_number_matcher"):
            p._negative_number_matcher = NEGATIVE_VALUE


def add_json(p) -> None:
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")


def add_plant_arguments(p) -> None:
    p.add_argument("--num", required=True, help="numerator: a constant b0 (all-pole plant)")
    p.add_argument(
        "--den", required=True,
        help="denominator: coefficients highest power first ('1 2 1', '1,2,1') or a "
        "polynomial in s ('(s+1)^2')",
    )


def all_pole_plant(num: str, den: str, why: str) -> Plant:
    """The plant ``num/den``; ``InputError`` unless the numerator is a constant (``why`` says
    which method needs that)."""
    plant = parse_plant(num, den)
    if not plant.is_all_pole:
        raise InputError(f"{why} supports all-pole plants b0/den only: the numerator must be "
                         f"a constant (it has degree {len(plant.num) - 1})")
    return plant


def assignments(text: str | None, names, *, what: str = "--set",
                context: str = "") -> list[tuple[str, str]]:
    """``"a=1,b=2:3"`` -> ``[("a", "1"), ("b", "2:3")]``: names from ``names`` only, each once
    (the values are left to the caller's parser)."""
    if text is None:
        return []
    if not text.strip():
        raise InputError(f"{what} is empty (expected NAME=VALUE,...)")
    seen, out = set(), []
    for item in text.split(","):
        if "=" not in item:
            raise InputError(f"{what} item {item.strip()!r} is not NAME=VALUE")
        name, value = (t.strip() for t in item.split("=", 1))
        if name not in names:
            raise InputError(f"{what}: unknown name {name!r}{context} (known: "
                             f"{', '.join(names)})")
        if name in seen:
            raise InputError(f"{what}: {name} given twice")
        seen.add(name)
        out.append((name, value))
    return out


def floats(text: str, what: str, count: int | None = None, names: str = "",
           noun: str = "numbers") -> list[float]:
    """A comma/space separated list of numbers (the safe parser), optionally exactly ``count``
    of them (``names`` says which, e.g. ``"Kp,Ki,Kd"``; ``noun`` what they are)."""
    v = parse_floats(text, what=what)
    if count is not None and len(v) != count:
        raise InputError(f"{what} needs {count} {noun}{' ' + names if names else ''}, "
                         f"got {len(v)}")
    return v


def add_weight_arguments(p, r_help: str = "the scalar R > 0 (default 1)") -> None:
    """``--q`` (diagonal of Q) and ``--r`` of the LQR-based commands."""
    p.add_argument("--q", help="diagonal of Q, comma separated (default: all ones)")
    p.add_argument("--r", default="1", help=r_help)


# --------------------------------------------------------------------------------------------
# text output of the commands


def fmt_number(x) -> str:
    """``-`` for None, a string as it is, else 6 significant digits."""
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    return f"{x:.6g}"


def fmt_poly(coeffs) -> str:
    """``+1*s^2 +2*s +1`` from coefficients highest power first."""
    n = len(coeffs) - 1
    return " ".join(f"{c:+.6g}*s^{n - i}" if n - i > 1 else
                    (f"{c:+.6g}*s" if n - i == 1 else f"{c:+.6g}")
                    for i, c in enumerate(coeffs))


def fmt_poly_ascending(c) -> str:
    """``+1 +2*s +1*s^2`` from coefficients constant first."""
    return " ".join(f"{v:+.6g}" if k == 0 else f"{v:+.6g}*s" if k == 1 else f"{v:+.6g}*s^{k}"
                    for k, v in enumerate(c))


def fmt_poles(poles) -> str:
    """``-1, -2+3j`` from ``(re, im)`` pairs."""
    return ", ".join(f"{re:.6g}" if im == 0 else f"{re:.6g}{im:+.6g}j" for re, im in poles)
