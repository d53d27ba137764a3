"""``pidkit sweep``: sweep a plant file's parameter box (Monte Carlo or grid), locally or on dask.

    pidkit sweep FILE [--samples N | --grid N] [--seed S] [--workers N | --scheduler ADDRESS]
                 [--kp KP --ki KI [--kd KD]] [--n N] [--chunk-size N] [--stability-only]
                 [--out DIR] [--json]

``FILE`` is a plant file (``docs/plant-file.md``, read by :func:`numeric.plant.load`) with at
least one uncertain parameter.  The PID is the file's design (or ``[controller]``) as ``pidkit
plant analyse`` computes it, unless ``--kp --ki [--kd]`` give one; ``--n`` adds the derivative
filter ``Kd N s/(s + N)``.  ``--samples N`` Monte Carlo points (default ``[analysis] samples``)
with ``--seed S`` (default ``[analysis] seed``), or ``--grid N`` points per uncertain
parameter.  Every sample gets the closed-loop stability (roots of the generated loop
polynomial), the Routh margin and, when stable, a step simulation's specs and indices (2.32)
(``--stability-only`` skips the simulation).  The result (:func:`numeric.sweep.sweep`):
``stable_fraction``, ``routh``, and per metric in ``metrics`` the worst case with its
parameters, percentiles 5/50/95, a histogram; ``sampling`` (method, seed, chunks),
``controller``, ``simulation`` (horizon, grid), ``execution`` and ``timings`` (how it ran: these
two differ between runs, everything else is identical for the same file, seed and chunk size,
whether it ran locally, ``--workers N`` on a ``dask.distributed.LocalCluster`` or
``--scheduler ADDRESS`` on an existing dask cluster).  ``--out DIR`` writes ``sweep.json`` (the
result, strict JSON) and the figures ``sweep-histograms.svg`` and ``sweep-stability.svg``
(deterministic SVG, :func:`reports.figures.render_svg`).  Bad input (no uncertain parameter,
``N <= 0``, both ``--samples`` and ``--grid``, an unreachable scheduler) is one line, exit 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from derive.errors import InputError
from reports.commands._common import fmt_number as _g
from reports.commands._common import negative_values

NAME = "sweep"
FIGURES = ("sweep-histograms", "sweep-stability")
LABELS = {"routh_margin": "Routh margin", "spectral_abscissa": "spectral abscissa",
          "overshoot": "overshoot", "settling_time": "settling time", "rise_time": "rise time"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME, help="sweep a plant file's parameter box: stability, Routh margin, step specs and "
                   "indices (Monte Carlo or grid; locally or on dask)",
        description="Monte Carlo or grid sweep of the uncertain parameters of a plant file with "
                    "its designed (or a given) PID: the stable fraction, the Routh margin, step "
                    "specs and indices (2.32) of a batched simulation, worst cases, percentiles "
                    "and histograms.  Chunks of samples run in-process, on a dask LocalCluster "
                    "(--workers) or an existing dask cluster (--scheduler), with identical "
                    "results for the same seed.")
    negative_values(p)
    p.add_argument("file", metavar="FILE", help="the plant file (TOML)")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--samples", type=int, metavar="N",
                     help="Monte Carlo samples, uniform in the box (default: [analysis] samples)")
    how.add_argument("--grid", type=int, metavar="N", help="N grid points per uncertain parameter")
    p.add_argument("--seed", type=int, metavar="S",
                   help="seed of the Monte Carlo samples (default: [analysis] seed)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="run the chunks on a dask LocalCluster of N worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the chunks on the dask cluster at ADDRESS (tcp://host:port)")
    p.add_argument("--kp", type=float, help="a PID of your own: Kp (with --ki)")
    p.add_argument("--ki", type=float, help="Ki (with --kp)")
    p.add_argument("--kd", type=float, help="Kd (default 0; with --kp --ki)")
    p.add_argument("--n", type=float, metavar="N",
                   help="derivative filter Kd N s/(s + N) (default: ideal derivative)")
    p.add_argument("--chunk-size", type=int, metavar="N",
                   help="samples per task (default 4096; the Monte Carlo samples depend on it)")
    p.add_argument("--stability-only", action="store_true",
                   help="stability and Routh margin only (no step simulation)")
    p.add_argument("--out", metavar="DIR", help="write sweep.json and the figures (SVG) to DIR")
    if "--json" not in p._option_string_actions:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
    return p


def _out_dir(text: str) -> Path:
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {text}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {text}: cannot create: {exc.strerror or exc}") from None
    return path


def run(args) -> dict:
    from numeric import sweep as sw
    from numeric.plant import load

    out = _out_dir(args.out) if args.out else None  # fail before the work
    pf = load(args.file)
    ctl = sw.controller_for(pf, args.kp, args.ki, args.kd, args.n)
    res = sw.sweep(pf, samples=args.samples, grid=args.grid,
                   seed=pf.analysis.seed if args.seed is None else args.seed,
                   controller=ctl, simulate=not args.stability_only,
                   chunk_size=sw.CHUNK_SIZE if args.chunk_size is None else args.chunk_size,
                   workers=args.workers, scheduler=args.scheduler)
    result = res.to_json()
    if out is not None:
        result["out"] = str(out)
        result["figures"] = write_figures(res, out)
        from reports.strict_json import dumps

        (out / "sweep.json").write_text(dumps(result, indent=1) + "\n", encoding="utf-8")
    return result


# --------------------------------------------------------------------------------------------
# figures


def _bars(hist: dict) -> tuple[list[float], list[float]]:
    """The outline of a histogram as one closed polygon."""
    e, c = hist["edges"], hist["counts"]
    x, y = [e[0]], [0.0]
    for i, n in enumerate(c):
        x += [e[i], e[i + 1]]
        y += [float(n), float(n)]
    x.append(e[-1])
    y.append(0.0)
    return x, y


def histogram_figure(result: dict) -> dict:
    panels = []
    for name, m in result["metrics"].items():
        h = m.get("histogram")
        if not h:
            continue
        x, y = _bars(h)
        top = max(h["counts"]) or 1
        series = [{"label": "samples", "x": x, "y": y, "fill": True, "color": "tab:blue"}]
        pc = m["percentiles"]
        series.append({"label": "median", "x": [pc["p50"]] * 2, "y": [0, top], "style": "-",
                       "color": "black"})
        series.append({"label": "5 % and 95 %", "x": [pc["p5"], pc["p5"], None, pc["p95"],
                                                     pc["p95"]],
                       "y": [0, top, None, 0, top], "style": "--", "color": "tab:gray"})
        unit = m.get("unit") or ""
        label = LABELS.get(name, name)
        panels.append({"title": f"{label} (n = {m['finite']})",
                       "xlabel": f"{label} [{unit}]" if unit else label, "ylabel": "samples",
                       "series": series})
    cols = 3 if len(panels) > 4 else max(1, len(panels))
    rows = -(-len(panels) // cols)
    s = result["sampling"]
    what = (f"{s['samples']} Monte Carlo samples, seed {s['seed']}" if s["method"] ==
            "monte-carlo" else f"grid of {s['points_per_parameter']} points per parameter")
    return {"id": FIGURES[0], "title": f"{result['plant']['name']}: sweep ({what})",
            "panels": panels, "layout": [rows, cols]}


def stability_figure(res) -> dict:
    """Stable and unstable samples over the first two uncertain parameters (one: the parameter
    against the Routh margin), at most :data:`numeric.sweep.MAX_SCATTER` samples."""
    import numpy as np

    from numeric.sweep import MAX_SCATTER

    a = res.arrays
    n = a["stable"].size
    idx = np.unique(np.linspace(0, n - 1, min(n, MAX_SCATTER)).round().astype(int))
    names = res.plan.names
    x = a["params"][idx, 0]
    if len(names) >= 2:
        y, ylabel = a["params"][idx, 1], names[1]
    else:
        y, ylabel = a["routh_margin"][idx], "Routh margin"
    st = a["stable"][idx]
    series = []
    for mask, label, color in ((st, "stable", "tab:blue"), (~st, "unstable", "tab:red")):
        if mask.any():
            yy = [float(v) if np.isfinite(v) else None for v in y[mask]]
            series.append({"label": f"{label} ({int(mask.sum())})", "x": x[mask].tolist(),
                           "y": yy, "style": ".", "color": color})
    frac = res.summary["stable_fraction"]
    shown = "" if idx.size == n else f", {idx.size} of {n} samples shown"
    return {"id": FIGURES[1],
            "title": f"{res.plant['name']}: stable fraction {frac:.4g}{shown}",
            "panels": [{"title": f"stable fraction {frac:.4g}{shown}", "xlabel": names[0],
                        "ylabel": ylabel, "series": series}], "layout": [1, 1]}


def write_figures(res, out: Path) -> list[str]:
    from reports.figures import render_svg
    from reports.strict_json import strict

    result = strict(res.to_json())
    written = []
    for fig in (histogram_figure(result), stability_figure(res)):
        if not fig["panels"] or not any(p["series"] for p in fig["panels"]):
            continue
        path = out / f"{fig['id']}.svg"
        path.write_text(render_svg(fig), encoding="utf-8")
        written.append(str(path))
    return written


# --------------------------------------------------------------------------------------------
# text output


def format_text(result: dict) -> str:
    s, c, e = result["sampling"], result["controller"], result["execution"]
    how = (f"{s['samples']} Monte Carlo samples (seed {s['seed']})" if s["method"] ==
           "monte-carlo" else f"grid {s['points_per_parameter']}^{len(s['parameters'])} = "
           f"{s['samples']} points")
    box = ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in s["parameters"].items())
    lines = [f"{result['plant']['name']}  ({result['plant']['source']})",
             f"  {how} over {box}; {s['chunks']} chunks of {s['chunk_size']}",
             f"  PID ({c['source']}): Kp = {_g(c['Kp'])}  Ki = {_g(c['Ki'])}  Kd = {_g(c['Kd'])}"
             + (f"  N = {_g(c['N'])}" if c["N"] is not None else ""),
             f"  stable fraction {result['stable_fraction']:.6g} ({result['stable']} of "
             f"{result['samples']}); Routh verdict disagrees on {result['routh']['disagreements']}"]
    sim = result["simulation"]
    if sim.get("simulated"):
        lines.append(f"  simulated {result['simulated']} stable loops on [0, {sim['horizon']:.4g}]"
                     f" s ({sim['n_time']} points); unsettled {sim['unsettled']}")
    elif sim.get("reason"):
        lines.append(f"  not simulated: {sim['reason']}")
    lines.append("  metric            worst           p5            p50           p95   "
                 "   worst at")
    for name, m in result["metrics"].items():
        if m["worst"] is None:
            continue
        pc = m["percentiles"] or {}
        at = ", ".join(f"{k}={v:.5g}" for k, v in m["worst"]["parameters"].items())
        lines.append(f"  {name:<17} {_g(m['worst']['value']):<15} {_g(pc.get('p5')):<13} "
                     f"{_g(pc.get('p50')):<13} {_g(pc.get('p95')):<13} {at}")
    rate = e.get("samples_per_second")
    lines.append(f"  ran {e['mode']} ({e['workers']} worker{'s' if e['workers'] != 1 else ''})"
                 f": {_g(rate)} samples/s, startup {e['startup_s']:.2f} s, total "
                 f"{result['timings']['total_s']:.2f} s")
    if result.get("figures") is not None:
        lines.append(f"  wrote {result['out']}/sweep.json and {len(result['figures'])} figures")
    return "\n".join(lines)
