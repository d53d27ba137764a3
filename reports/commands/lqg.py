"""``pidkit lqg``: the LQG compensator of an all-pole plant (thesis Section 3.5, (3.110)-(3.128)).

    pidkit lqg --num NUM --den DEN [--q Q1,...,Qn] [--r R] [--w W] [--v V] [--json]

The plant ``b0/den`` is realised in controllable canonical form (3.12): input column ``e_n``,
output row ``[b0, 0, ..., 0]`` (den monic), process noise entering with the input (``G = B``).
``Q = diag(q)`` (default ones), ``R = r`` (default 1), noise intensities ``W = w`` (default 1,
``w >= 0``) and ``V = v`` (default 1, ``v > 0``).  The output is
:meth:`numeric.lqg.LqgResult.to_json`: ``K``, ``L``, the compensator ``H(s) = K (sI - A + BK +
LC)^-1 L`` as ``num``/``den`` (highest power first, ``u = -H y``), its poles and DC gain, and the
regulator, filter and closed-loop poles.  Plants with zeros are not supported (the realisation's
output row would need the numerator coefficients).
"""

from __future__ import annotations

import argparse

from derive.errors import InputError
from derive.parse import parse_number
from reports.commands._common import (
    add_json,
    add_plant_arguments,
    add_weight_arguments,
    all_pole_plant,
    floats,
    fmt_poles,
    fmt_poly,
    negative_values,
)

NAME = "lqg"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME,
        help="LQG compensator (LQR + Kalman filter) for an all-pole plant NUM/DEN",
        description=(
            "LQG design on the controllable canonical form (B = e_n, C = [b0, 0, ...], process "
            "noise with the input): LQR weights Q = diag(q), R = r; noise intensities W = w, "
            "V = v (thesis (3.110)-(3.128))."
        ),
    )
    negative_values(p)
    add_plant_arguments(p)
    add_weight_arguments(p)
    p.add_argument("--w", default="1", help="process-noise intensity W >= 0 (default 1)")
    p.add_argument("--v", default="1", help="measurement-noise intensity V > 0 (default 1)")
    add_json(p)
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    import numpy as np

    from numeric.lqg import canonical_realisation, lqg

    plant = all_pole_plant(args.num, args.den,
                           "pidkit lqg (its realisation's output row is [b0, 0, ..., 0])")
    num, den = plant.as_floats()
    n = plant.order
    if args.q is None:
        q = [1.0] * n
    else:
        q = floats(args.q, "--q")
        if len(q) != n:
            raise InputError(f"--q needs {n} entries (one per state), got {len(q)}")
        if min(q) < 0:
            raise InputError("--q: Q must be positive semi-definite (a weight is negative)")
    r = float(parse_number(args.r, what="--r"))
    w = float(parse_number(args.w, what="--w"))
    v = float(parse_number(args.v, what="--v"))
    if r <= 0:
        raise InputError(f"--r must be positive, got {args.r}")
    if w < 0:
        raise InputError(f"--w must be >= 0 (a noise intensity), got {args.w}")
    if v <= 0:
        raise InputError(f"--v must be positive, got {args.v}")
    A, B, C = canonical_realisation(num, den)
    res = lqg(A, B, C, np.diag(q), [[r]], [[w]], [[v]])
    out = res.to_json()
    out.update({"q": q, "r": r, "w": w, "v": v,
                "realisation": {"A": A.tolist(), "B": B.tolist(), "C": C.tolist()}})
    return out


def format_text(result: dict) -> str:
    """A readable summary of an LQG design."""
    vec = ", ".join
    lines = [
        f"LQG design (Q = diag({vec(f'{x:g}' for x in result['q'])}), R = {result['r']:g}, "
        f"W = {result['w']:g}, V = {result['v']:g})",
        f"  K = [{vec(f'{x:.6g}' for x in result['K'][0])}]",
        f"  L = [{vec(f'{row[0]:.6g}' for row in result['L'])}]^T",
        f"  compensator H(s) (u = -H y): ({fmt_poly(result['num'])}) / "
        f"({fmt_poly(result['den'])})",
        f"  compensator poles: {fmt_poles(result['compensator_poles'])}",
        f"  compensator DC gain: {result['compensator_dc_gain']}",
        f"  regulator poles: {fmt_poles(result['regulator_poles'])}",
        f"  filter poles: {fmt_poles(result['filter_poles'])}",
        f"  closed-loop poles: {fmt_poles(result['closed_loop_poles'])}",
    ]
    return "\n".join(lines)
