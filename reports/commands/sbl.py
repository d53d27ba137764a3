"""``pidkit sbl``: the stability boundary locus of a plant for a fixed Kd (thesis Section 2.7).

    pidkit sbl --num NUM --den DEN --kd KD [--wmax W] [--kp-range LO,HI] [--ki-range LO,HI]
               [--resolution N] [--point KP,KI] [--json]

Any proper plant ``NUM/DEN`` (coefficients or a polynomial in ``s``, :mod:`derive.parse`).
The output (``--json``): ``boundary`` (``w``, ``Kp``, ``Ki`` of the corrected (2.30)-(2.31) for
``w`` in ``[0, wmax]``, at most 2000 samples, ``null`` where ``N(jw) = 0``), ``stable_regions``
(polygons, lists of ``[Kp, Ki]``, from :func:`numeric.sbl.stable_region`: built from the exact
boundary curves, within ``tolerance`` (absolute ``kp``/``ki``) of the true boundary), their
``areas``, ``clipped`` flags (cut by the box) and ``holes``, ``bbox`` (from the locus: the
stable region's closure with a 10 % margin, or ``--kp-range``/``--ki-range``), ``bounded``
(whether the whole stable set is bounded), ``stabilising_kp`` (the exact ``Kp`` intervals for
which some ``Ki`` stabilises, ``null`` for an unbounded end), ``ki_zero_line`` (the ``w = 0``
part of the boundary), ``kd``, ``wmax``, ``w_close``; with ``--point`` also ``point_stable`` (the
exact Routh test of the closed-loop polynomial), ``rhp_roots``, ``closed_loop_roots``,
``point_in_region`` (the region's verdict, the same exact test) and ``point_in_drawing`` (the
polygons' verdict: the same except within ``tolerance`` of the boundary).  No stable region is
not an error: ``stable_regions`` is empty and ``note`` says so; ``rounding_note`` appears when
the locus's rounding, not the resolution, sets the tolerance.  ``--wmax`` must lie in
``[1e-150, 1e150]`` (the sampled ``w`` and ``w^2`` stay normal doubles).
"""

from __future__ import annotations

import argparse

from derive.errors import InputError
from derive.parse import parse_number, parse_plant, parse_vector
from reports.commands._common import floats, negative_values

NAME = "sbl"
MAX_BOUNDARY_POINTS = 2000


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="stability boundary locus and stable (Kp, Ki) regions of NUM/DEN for a fixed Kd",
        description=(
            "Stability boundary locus (thesis Section 2.7, corrected (2.30)-(2.31)): the curve "
            "Kp(w), Ki(w) where the PID loop s*den + num*(Kd s^2 + Kp s + Ki) has a root at jw, "
            "and the stable regions of the (Kp, Ki) plane: the cells cut by the locus, Ki = 0 "
            "and the infinite-root line, each labelled by the exact Routh test."
        ),
    )
    negative_values(p)
    p.add_argument("--num", required=True, help="numerator (coefficients or polynomial in s)")
    p.add_argument(
        "--den", required=True,
        help="denominator: coefficients highest power first ('1 4 6 4 1') or a polynomial in "
        "s ('(s+1)^4')",
    )
    p.add_argument("--kd", required=True, help="the fixed derivative gain Kd")
    p.add_argument(
        "--wmax", help="largest frequency of the sampled locus (default: where it closes on "
        "Ki = 0, or twice the largest plant root or locus feature frequency); the regions use "
        "the whole locus",
    )
    p.add_argument("--kp-range", help="LO,HI: the Kp extent of the box (default: from the locus)")
    p.add_argument("--ki-range", help="LO,HI: the Ki extent of the box (default: from the locus)")
    p.add_argument(
        "--resolution", help="N in 8..2001 (default 241): grid points per axis of the root-count "
        "grid; the drawing tolerance is 1/(4N) of the box",
    )
    p.add_argument("--point", help="KP,KI: does this PID stabilise the plant?")
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def _point(text: str) -> tuple[float, float]:
    values = parse_vector(text, what="--point")
    if len(values) != 2:
        raise InputError(f"--point must be two numbers KP,KI, got {len(values)}")
    return float(values[0]), float(values[1])


def _box(text: str | None, what: str) -> tuple[float, float] | None:
    if text is None:
        return None
    lo, hi = floats(text, what, 2, "LO,HI")
    if not lo < hi:
        raise InputError(f"{what} must have LO < HI, got {lo:g},{hi:g}")
    return lo, hi


def _resolution(text: str | None) -> int | None:
    if text is None:
        return None
    value = parse_number(text, what="--resolution")
    if not value.is_integer or not 8 <= int(value) <= 2001:
        raise InputError(f"--resolution must be an integer in 8..2001, got {text}")
    return int(value)


def _ki_zero_note(num) -> str:
    if num[-1] != 0:
        return (
            "the line Ki = 0 is part of the stability boundary (w = 0: Delta(0) = Ki N(0), a "
            "closed-loop root crosses s = 0)"
        )
    return (
        "N(0) = 0: s = 0 is a closed-loop root for every (Kp, Ki) (the integrator cancels the "
        "plant's zero at the origin), so no PID stabilises this loop"
    )


def _interval_text(lo, hi) -> str:
    a = "-inf" if lo is None else f"{lo:.6g}"
    b = "inf" if hi is None else f"{hi:.6g}"
    return f"({a}, {b})"


def run(args) -> dict:
    from numeric import sbl

    plant = parse_plant(args.num, args.den)
    num, den = plant.as_floats()
    kd = float(parse_number(args.kd, what="--kd"))
    wmax = None
    if args.wmax is not None:
        wmax = sbl.validate_wmax(float(parse_number(args.wmax, what="--wmax")), "--wmax")
    kp_range = _box(args.kp_range, "--kp-range")
    ki_range = _box(args.ki_range, "--ki-range")
    resolution = _resolution(args.resolution)
    point = None if args.point is None else _point(args.point)
    extra = {} if resolution is None else {"resolution": resolution}
    try:
        region = sbl.stable_region(num, den, kd, wmax, kp_range=kp_range, ki_range=ki_range,
                                   **extra)
    except InputError as exc:  # name the option a box error came from
        text = str(exc)
        for key, opt in (("kp_range", "--kp-range"), ("ki_range", "--ki-range")):
            text = text.replace(key, opt)
        raise InputError(text) from None
    w, kp, ki = sbl.decimate(region.w, region.kp, region.ki, MAX_BOUNDARY_POINTS)
    j = region.to_json()
    out = {
        "plant": {"num": num, "den": den},
        "kd": kd,
        "wmax": region.wmax,
        "w_close": region.w_close,
        "boundary": {"w": w.tolist(), "Kp": sbl.nan_to_none(kp), "Ki": sbl.nan_to_none(ki)},
        "bbox": j["bbox"],
        "grid": j["grid"],
        "tolerance": {"kp": region.tolerance["kp"], "ki": region.tolerance["ki"]},
        "stable_regions": [r["polygon"] for r in j["regions"]],
        "areas": [r["area"] for r in j["regions"]],
        "clipped": [r["clipped"] for r in j["regions"]],
        "holes": [r["hole"] for r in j["regions"]],
        "bounded": region.bounded,
        "stabilising_kp": j["stabilising_kp"],
        "ki_zero_line": _ki_zero_note(num),
    }
    if not region.kp_intervals:
        out["note"] = ("no stable region: no (Kp, Ki) stabilises this loop at this Kd (every "
                       "cell of the plane is unstable)")
    elif not region.polygons:
        out["note"] = "no stable region inside the box (the stabilising Kp are in stabilising_kp)"
    elif not region.bounded:
        out["note"] = ("the stable region is unbounded: the box shows its finite corners and the "
                       "locus up to twice the plant's largest frequency")
    elif any(out["clipped"]):
        out["note"] = "a stable region is cut by the box: it extends beyond it"
    if region.tolerance["relative"] > 0.25 / len(region.kp_axis) * (1 + 1e-9):
        out["rounding_note"] = (
            "the locus is computed with rounding errors comparable to the box: the drawing is "
            "only accurate to the stated tolerance (membership, point_in_region, is exact)")
    if point is not None:
        pt = sbl.closed_loop_point(num, den, point[0], point[1], kd)
        out["point"] = list(point)
        out["point_stable"] = bool(pt["stable"])
        out["rhp_roots"] = int(pt["rhp"])
        out["closed_loop_roots"] = [[float(r.real), float(r.imag)] for r in pt["roots"]]
        out["point_in_region"] = bool(region.contains(point[0], point[1]))
        out["point_in_drawing"] = bool(region.polygon_contains(point[0], point[1]))
    return out


def format_text(result: dict) -> str:
    """A readable summary of the locus and the regions."""
    bb = result["bbox"]
    wc = result["w_close"]
    kps = ", ".join(_interval_text(lo, hi) for lo, hi in result["stabilising_kp"]) or "none"
    lines = [
        f"SBL for Kd = {result['kd']:g}: locus for w in [0, {result['wmax']:.6g}]"
        + (f" (closes on Ki = 0 at w = {wc:.6g})" if wc is not None else " (does not close)"),
        f"  box: Kp in [{bb['kp'][0]:.6g}, {bb['kp'][1]:.6g}], "
        f"Ki in [{bb['ki'][0]:.6g}, {bb['ki'][1]:.6g}]",
        f"  {result['ki_zero_line']}",
        f"  stabilising Kp (some Ki stabilises): {kps}"
        + ("" if result["bounded"] or not result["stabilising_kp"] else "; unbounded region"),
        f"  stable regions: {len(result['stable_regions'])}",
    ]
    for k, (poly, area, cut) in enumerate(
        zip(result["stable_regions"], result["areas"], result["clipped"], strict=True)
    ):
        xs = [p[0] for p in poly]
        ys = [p[1] for p in poly]
        lines.append(
            f"    {k + 1}: area {area:.6g}, Kp in [{min(xs):.6g}, {max(xs):.6g}], "
            f"Ki in [{min(ys):.6g}, {max(ys):.6g}]" + (" (cut by the box)" if cut else "")
        )
    if "note" in result:
        lines.append(f"  note: {result['note']}")
    if "point" in result:
        kp, ki = result["point"]
        verdict = "stabilising" if result["point_stable"] else "NOT stabilising"
        lines.append(
            f"  point Kp = {kp:.6g}, Ki = {ki:.6g}: {verdict} "
            f"({result['rhp_roots']} closed-loop root(s) with Re >= 0)"
        )
    return "\n".join(lines)
