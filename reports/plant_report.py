"""``pidkit plant report FILE --out DIR``: the report of a user's own plant file, built with the
thesis report's pipeline (``docs/own-plant.md``).

The report goes to ``DIR/report`` as ``pidkit build --out DIR`` writes its own: built in a
temporary folder and moved into place by :mod:`reports.pipeline` (:func:`~reports.pipeline.
prepare_output`, the build lock, :func:`~reports.pipeline.recover`, :func:`~reports.pipeline.
report_tmp`, :func:`~reports.pipeline.swap_in`), so a failed or interrupted report keeps the
previous one; output-folder problems are the pipeline's one line (``cannot write the report to
DIR: ...``, exit 2).  A ``DIR/report`` that is not a plant report (a thesis report, the user's
own files) is never replaced.  Figures are SVG through the pipeline's cached renderer
(:mod:`reports.figures`, cache in ``DIR/cache``), tables CSV and LaTeX through
:mod:`reports.render`, pages Jinja templates with autoescape (``plant.html``,
``plant_ledger.html``).  Generated code goes where ``pidkit plant analyse`` puts it
(:mod:`derive.codegen`), so a report after an analysis reuses it.

Contents, computed from the analysis (:func:`reports.commands.plant.cached_analysis`, the cached
:func:`numeric.plant_analysis.analyse`) and the plant file:

* **Designs**: the file's design (the QRAWCP PID, thesis Sections 3.2-3.3, or its
  ``[controller]``), with a ``[controller]`` also the QRAWCP PID of the default options, and a
  stability-boundary-locus candidate: the area centroid of the nominal SBL region's polygon
  holding the design (Section 2.7, at the design's ``Kd``; moved towards the design until the
  exact Routh test says it stabilises).  Step responses of each (:func:`numeric.simulate.
  simulate` on the analysis's grid, ideal PID on the error), specs and indices (2.32).
* **SBL region** of the nominal plant and the common region of the Kharitonov plants (5.5.1.3)
  with the design points.
* **Routh bounds**: the largest real part of the closed-loop poles against each parameter of
  ``[analysis] bounds`` across a range holding its interval and its Routh/Krishnamurthi interval
  ends (5.22)-(5.30), the stable intervals shaded.
* **Kharitonov**: the value set of the loop's coefficient box at a few frequencies (the
  rectangles spanned by the four Kharitonov polynomials (5.78), divided by the nominal loop
  polynomial so that the nominal is 1 and robust stability is "the origin stays outside"), with
  sampled members of the parameter box; and the box check (the sampled members' largest real
  part against each uncertain parameter).
* **Adaptive run** (Chapter 4, :func:`numeric.adaptive.simulate_adaptive`): the two candidates
  (the file's design and the SBL candidate, or with a ``[controller]`` and no SBL candidate the
  default QRAWCP PID) mixed from equal weights by the raw law (4.8)/(4.13) and by the modified
  policy of Section 4.4 with a weight guard, against the fixed-sum baseline (``alpha = 0``).

**Ledger** (``ledger.json``, :func:`reports.ledger.document` and :func:`reports.ledger.dumps`,
the thesis ledger's writer): a new plant has no printed numbers, so every entry is a
cross-check: ``expected`` is the value of the independent computation, ``regenerated`` the
derived one, ``printed`` is ``null``, ``basis`` ``computed``, ``status`` ``reproduced`` when they
agree within the stated tolerance (text: ``tolerance``) else ``differs-undiagnosed``.  The
entries are the analysis's cross-checks and the report's own (the Routh sweep against the
intervals, the zero exclusion against the Kharitonov verdict, the SBL candidate's polygon
membership against the exact Routh test, the adaptive module's fixed sum against
:func:`numeric.simulate.simulate`).  No file reads a clock: the same file and code give the
same ``ledger.json``, tables and figures.

Our own code: the assembly (candidate choice, ranges, figure and table data) and the polygon
centroid (the shoelace formula).
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from derive.errors import InputError
from numeric.plant_analysis import CrossCheck
from numeric.plant_analysis import _quiet as quiet
from reports import ledger, pipeline, provenance, render
from reports.study import decimate, jsonable, setting

#: the public API (re-exported as ``reports.build_report``); the rest serves it and the CLI
__all__ = ["build_report"]

KIND = "plant"
"""``ledger.json`` ``kind`` of a plant report (a thesis report has none)."""
STUDY = "plant"

SETTINGS = {
    "adaptive_alpha": setting(1.0, "learning rate of the raw law (4.8)/(4.13): the thesis's "
                                   "implied alpha = 1 (0 < alpha < 1 is stated, no value)"),
    "adaptive_w0": setting(0.5, "initial weights 1/2 each: the fixed-sum baseline is the mean "
                                "of the two candidates (the thesis's weights 1 would double "
                                "the gains)"),
    "adaptive_eps": setting(1e-6, "regularised ratio x y/(y^2 + eps^2) of the law (as the "
                                  "thesis studies)"),
    "adaptive_samples": setting(6001, "at most this many samples (one weight update each) over "
                                       "the baseline loop's step-response horizon"),
    "modified_alpha": setting(0.1, "the modified policy of Section 4.4: (4.58) needs 0 < alpha "
                                   "< 1, no value printed: 0.1 (as the thesis studies)"),
    "modified_median_window": setting(5, "median-filter window of the modified policy (not "
                                         "printed): 5 samples (as the thesis studies)"),
    "modified_flat_eps": setting(0.9, "the printed 'lambda = 0.9' (5.5.3) read as the epsilon "
                                      "of (4.60) (as the thesis studies)"),
    "modified_damping": setting(0.9, "(4.60) as printed never decays: damping 0.9 (as the "
                                     "thesis studies)"),
    "modified_clip": setting([0.25, 0.75], "weight guard: the thesis studies' [0.5, 1.5] x the "
                                           "initial weights; every frozen-weight loop on an "
                                           "11 x 11 grid of it is checked (the report says "
                                           "whether all are stable)"),
    "sweep_points": setting(401, "points of each Routh bound sweep (and of its zoom)"),
    "value_set_frequencies": setting(6, "frequencies of the value-set figure, log-spaced from "
                                        "0.3 x the smallest to 3 x the largest nominal "
                                        "closed-loop pole magnitude"),
    "zero_exclusion_points": setting(4001, "frequencies of the zero-exclusion check: 0 and a "
                                           "log grid from 1e-3 x the smallest to 1e3 x the "
                                           "largest pole magnitude"),
    "figure_members": setting(1024, "members of the parameter box in the box-check figure: the "
                                    "first of the analysis's vertices + Sobol points"),
    "value_set_members": setting(128, "of these, members drawn in the value-set figure"),
    "figure_y_clip": setting(10.0, "an adaptive run is bounded while |y| < 10 (the reference "
                                   "is 1); values beyond are left out of the figure"),
}

#: The figures and tables of a plant report, in page order: id -> kind.
FIGURES = ("Step responses", "SBL region", "Kharitonov value set", "Box check", "Adaptive run")
TABLES = ("Parameters", "Designs", "Routh bounds", "Coefficient box", "Adaptive run results",
          "Cross-checks")
PARAMETER_PANELS = 4
"""At most this many uncertain parameters get a panel of the box-check figure."""


def _s(name: str):
    return SETTINGS[name]["value"]


# --------------------------------------------------------------------------------------------
# designs


def _centroid(ring: np.ndarray) -> tuple[float, float, float]:
    """Area centroid and signed area of a closed polygon (shoelace formula; our own), computed
    about the vertices' mean: far from the origin the products would cancel."""
    x0, y0 = ring[:-1].mean(axis=0)
    x, y = ring[:, 0] - x0, ring[:, 1] - y0
    cross = x[:-1] * y[1:] - x[1:] * y[:-1]
    area = cross.sum() / 2.0
    if area == 0:
        return float(x0), float(y0), 0.0
    cx = ((x[:-1] + x[1:]) * cross).sum() / (6.0 * area)
    cy = ((y[:-1] + y[1:]) * cross).sum() / (6.0 * area)
    return float(x0 + cx), float(y0 + cy), float(area)


def sbl_candidate(num, den, sbl: dict) -> tuple[dict | None, str]:
    """The SBL candidate ``(Kp, Ki, Kd)`` and how it was chosen, or ``(None, why not)``.

    The area centroid of the nominal SBL region's polygon (``sbl.nominal.regions``) that holds
    the design, else of the largest one, at the design's ``Kd``; if the exact Routh test
    (:func:`numeric.sbl.is_stabilising`) says the centroid does not stabilise (a region that is
    not convex), the point moved halfway towards the design, repeatedly (at most 40 times).

    Parameters
    ----------
    num, den : array_like
        The nominal plant's coefficients, highest power first.
    sbl : dict
        The analysis's ``"sbl"`` section (regions of :mod:`numeric.sbl`, the design, ``kd``).

    Returns
    -------
    candidate : dict or None
        ``{"Kp", "Ki", "Kd"}``, or ``None``.
    how : str
        How it was chosen, or why there is none.
    """
    from matplotlib.path import Path as MplPath

    from numeric.sbl import is_stabilising

    if sbl.get("skipped"):
        return None, sbl["reason"]
    regions = sbl["nominal"]["regions"]
    if not regions:
        return None, "the nominal SBL region at the design's Kd is empty"
    kd = float(sbl["kd"])
    kp0, ki0 = float(sbl["design"]["Kp"]), float(sbl["design"]["Ki"])
    rings = [np.asarray(r["polygon"], dtype=float) for r in regions]
    holding = [i for i, r in enumerate(rings) if MplPath(r).contains_point((kp0, ki0))]
    if holding:
        k, how = holding[0], "the polygon holding the design"
    else:
        k = max(range(len(rings)), key=lambda i: abs(_centroid(rings[i])[2]))
        how = "the largest polygon (the design lies in none)"
    cx, cy, _ = _centroid(rings[k])
    clipped = " (clipped by the plotted box)" if regions[k]["clipped"] else ""
    for step in range(41):
        if is_stabilising(num, den, cx, cy, kd):
            moved = "" if step == 0 else f", moved {step} times halfway towards the design"
            return ({"Kp": cx, "Ki": cy, "Kd": kd},
                    f"area centroid of {how}{clipped}{moved}")
        cx, cy = (cx + kp0) / 2.0, (cy + ki0) / 2.0
    return None, "no stabilising point found between the region's centroid and the design"


def designs(pf, a: dict) -> tuple[list[dict], list[str]]:
    """The report's designs (see the module docstring): ``[{key, label, Kp, Ki, Kd, lam, note,
    stable}]`` and notes on the designs that could not be made.

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).

    Returns
    -------
    designs : list of dict
    notes : list of str
    """
    from numeric.qrawcp import design as qrawcp_design
    from numeric.sbl import is_stabilising

    num, den = pf.as_floats()
    out, notes = [], []
    d = a["design"]
    if d.get("exists", True) and d.get("Kp") is not None:
        label = "QRAWCP PID" if d["source"] == "qrawcp" else "[controller] PID"
        out.append({"key": "design", "label": label, "Kp": d["Kp"], "Ki": d["Ki"],
                    "Kd": d["Kd"], "lam": d.get("lam"),
                    "note": (f"rule {d['rule']}: {d.get('rule_reason') or ''}"
                             if d["source"] == "qrawcp" else "the plant file's fixed PID")})
    if d["source"] == "controller":
        try:
            q = qrawcp_design(num, den)
            out.append({"key": "qrawcp-default", "label": "QRAWCP PID (default options)",
                        "Kp": q.Kp, "Ki": q.Ki, "Kd": q.Kd, "lam": q.lam,
                        "note": f"q = ones, r = 1, rule {q.rule}, for comparison"})
        except InputError as exc:
            notes.append(f"no QRAWCP PID of the default options for comparison: {exc}")
    if out and out[0]["key"] == "design":
        cand, how = sbl_candidate(num, den, a["sbl"])
        if cand is None:
            notes.append(f"no SBL candidate: {how}")
        else:
            out.append({"key": "sbl", "label": "SBL candidate", **cand, "lam": None, "note": how})
    for x in out:
        x["stable"] = bool(is_stabilising(num, den, x["Kp"], x["Ki"], x["Kd"]))
    return out, notes


def _grid(pf, T_r) -> np.ndarray:
    """The analysis's step-response grid for the loop ``T_r`` (numeric.plant_analysis: the
    horizon from the response's modes or ``[analysis] horizon``)."""
    from numeric.plant_analysis import response_grid

    return response_grid(pf, T_r)[0]


def step_responses(pf, ds: list[dict]) -> dict:
    """``{key: {t, y, u, specs, indices}}`` of every stabilising design (``None`` otherwise).

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    ds : list of dict
        The designs (:func:`designs`).

    Returns
    -------
    dict
    """
    from numeric.indices import performance_indices
    from numeric.simulate import PID, closed_loop_tf, simulate
    from numeric.stepspecs import step_specs

    num, den = pf.as_floats()
    out = {}
    for d in ds:
        if not d["stable"]:
            out[d["key"]] = None
            continue
        pid = PID(d["Kp"], d["Ki"], d["Kd"])
        with quiet():
            T_r = closed_loop_tf(num, den, pid)[0]
            t = _grid(pf, T_r)
            sim = simulate((num, den), pid, t)
        y, e, u = sim.y[0], sim.e[0], sim.u[0]
        specs = step_specs(t, y, r=1.0, unsettled="nan")
        out[d["key"]] = {"t": t, "y": y, "u": u, "specs": jsonable(specs),
                         "indices": jsonable(performance_indices(t, e))}
    return out


# --------------------------------------------------------------------------------------------
# figures


def _series(x, y, **kw) -> dict:
    xs, ys = decimate(np.asarray(x, float), np.where(np.isfinite(y), y, np.nan), 1200)
    return {"x": jsonable(xs), "y": jsonable(ys), **kw}


def _finite(values) -> list:
    return [float(v) if v is not None and math.isfinite(v) else None for v in values]


def step_figure(ds, responses) -> dict | None:
    """The "Step responses" figure (output and controller output of each stabilising design),
    or ``None`` when no design stabilises the plant.

    Parameters
    ----------
    ds : list of dict
        The designs (:func:`designs`).
    responses : dict
        The step responses (:func:`step_responses`).

    Returns
    -------
    dict or None
        The figure's data (:mod:`reports.figures`).
    """
    shown = [(d, responses[d["key"]]) for d in ds if responses.get(d["key"])]
    if not shown:
        return None
    ys, us = [], []
    for i, (d, r) in enumerate(shown):
        color = f"C{i}"
        ys.append(_series(r["t"], r["y"], label=d["label"], color=color))
        us.append(_series(r["t"], r["u"], label=d["label"], color=color))
    t_end = max(float(r["t"][-1]) for _, r in shown)
    settle = [r["specs"].get("settling_time") for _, r in shown]
    if all(isinstance(v, float) for v in settle):  # none unsettled: up to 1.5 x the slowest
        t_end = min(t_end, 1.5 * max(settle)) or t_end
    ys.append({"label": "reference", "x": [0.0, t_end], "y": [1.0, 1.0], "style": ":",
               "color": "k"})
    return {"id": "Step responses", "title": "Unit reference step, nominal plant",
            "layout": [1, 2], "note": "ideal PID Kp + Ki/s + Kd s on the error; each loop on "
            "its own grid (the analysis's: every mode above 1e-4 decayed)",
            "panels": [{"title": "output y", "xlabel": "t [s]", "ylabel": "y", "series": ys,
                        "xlim": [0.0, t_end]},
                       {"title": "controller output u", "xlabel": "t [s]", "ylabel": "u",
                        "series": us, "xlim": [0.0, t_end]}]}


def _region_series(regions, label, color) -> list[dict]:
    out = []
    for i, r in enumerate(regions):
        p = np.asarray(r["polygon"], dtype=float)
        out.append({"label": label if i == 0 else "", "x": p[:, 0].tolist(),
                    "y": p[:, 1].tolist(), "fill": True, "color": color, "alpha": 0.3})
    return out


def sbl_figure(a: dict, ds: list[dict]) -> dict | None:
    """The "SBL region" figure: the nominal plant's stable ``(Kp, Ki)`` region at the design's
    ``Kd`` and the Kharitonov plants' common one, with the designs; ``None`` when the analysis
    skipped the SBL.

    Parameters
    ----------
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).
    ds : list of dict
        The designs (:func:`designs`).

    Returns
    -------
    dict or None
        The figure's data.
    """
    s = a["sbl"]
    if s.get("skipped"):
        return None
    n = s["nominal"]
    marks = [{"label": d["label"], "x": [d["Kp"]], "y": [d["Ki"]], "style": "o" if i == 0
              else "s", "color": f"C{i}"} for i, d in enumerate(ds)
             if d["Kd"] == s["kd"]]
    series = _region_series(n["regions"], "stable region", "tab:green")
    b = n["boundary"]
    series.append({"label": "boundary locus", "x": b["kp"], "y": b["ki"], "color": "tab:gray"})
    panels = [{"title": f"nominal plant, Kd = {render.show(s['kd'])}", "xlabel": "Kp",
               "ylabel": "Ki", "series": series + marks, "xlim": n["bbox"]["kp"],
               "ylim": n["bbox"]["ki"]}]
    kh = s.get("kharitonov")
    if kh:
        panels.append({"title": f"common region of the {len(kh['plants'])} Kharitonov plants",
                       "xlabel": "Kp", "ylabel": "Ki",
                       "series": _region_series(kh["regions"], "common stable region",
                                                "tab:olive") + marks[:1],
                       "xlim": kh["bbox"]["kp"], "ylim": kh["bbox"]["ki"]})
    return {"id": "SBL region", "title": "Stable (Kp, Ki) regions at the design's Kd (Section "
            "2.7, 5.5.1.3)", "layout": [1, len(panels)], "panels": panels,
            "note": "regions from numeric.sbl (polygons; a clipped polygon is cut by the box)"}


def _max_real(C: np.ndarray) -> np.ndarray:
    """Largest real part of the roots of each coefficient row (constant term first); ``nan``
    where the leading coefficient vanishes (numeric.sbl.batch_roots)."""
    from numeric.sbl import batch_roots

    with quiet():
        r = batch_roots(np.asarray(C, dtype=float)[:, ::-1])
        return np.max(r.real, axis=1)


def _root_scale(C: np.ndarray) -> np.ndarray:
    from numeric.sbl import batch_roots

    with quiet():
        r = batch_roots(np.asarray(C, dtype=float)[:, ::-1])
        return np.maximum(1.0, np.nanmax(np.abs(r), axis=1))


def _inside(intervals, x: float) -> bool:
    return any((lo is None or lo < x) and (hi is None or x < hi) for lo, hi in intervals)


def _sweep_range(b: dict) -> list[tuple[float, float]]:
    """The full range (every finite interval end, the uncertainty interval and the nominal,
    15 % beyond) and, when the uncertainty interval is under a fifth of it, a zoom on it."""
    marks = [b["nominal"]] + (b["interval"] or [])
    marks += [e for iv in b["stable_intervals"] for e in iv if e is not None]
    lo, hi = min(marks), max(marks)
    span = hi - lo or max(abs(b["nominal"]), 1.0)
    ranges = [(lo - 0.15 * span, hi + 0.15 * span)]
    iv = b["interval"]
    if iv is not None:
        w = iv[1] - iv[0] or 0.1 * max(abs(iv[0]), 1e-12)
        if w < 0.2 * (ranges[0][1] - ranges[0][0]):
            ranges.append((iv[0] - w, iv[1] + w))
    return ranges


def _sweep_panel(name: str, b: dict, x, mr, lo: float, hi: float, *, zoom: bool) -> dict:
    """One panel of a Routh bound sweep.  The y range is cut at 4 x |max Re| at the nominal
    (the sign is what matters; near a degree drop a root escapes to infinity); a zoom on the
    uncertainty interval is drawn against ``name / nominal``."""
    unit = b["nominal"] if zoom and b["nominal"] != 0 else 1.0
    fin = mr[np.isfinite(mr)]
    ymin = float(fin.min()) if fin.size else -1.0
    ymax = float(fin.max()) if fin.size else 1.0
    k_nom = int(np.argmin(np.abs(x - b["nominal"])))
    at_nom = float(mr[k_nom]) if math.isfinite(mr[k_nom]) else math.nan
    sigma = abs(at_nom) if math.isfinite(at_nom) and at_nom != 0 else \
        max(ymax - ymin, 1e-12) / 10.0
    ylo, yhi = max(ymin, -4.0 * sigma), min(ymax, 4.0 * sigma)
    ylo, yhi = min(ylo, -0.5 * sigma), max(yhi, 0.5 * sigma)
    pad = 0.05 * (yhi - ylo)
    ylim = [ylo - pad, yhi + pad]
    series = []
    for k, (a_, b_) in enumerate(b["stable_intervals"]):
        xa = lo if a_ is None else max(lo, a_)
        xb = hi if b_ is None else min(hi, b_)
        if xa < xb:
            series.append({"label": "stable (Routh)" if k == 0 else "",
                           "x": [xa / unit, xb / unit], "y": [ylim[0]] * 2,
                           "y2": [ylim[1]] * 2, "color": "tab:green", "alpha": 0.15})
    if b["interval"] is not None:
        series.append({"label": "uncertainty interval", "x": [v / unit for v in b["interval"]],
                       "y": [ylim[0]] * 2, "y2": [ylim[1]] * 2, "color": "tab:orange",
                       "alpha": 0.3})
    series.append({"label": "max Re(closed-loop pole)", "x": (x / unit).tolist(),
                   "y": _finite(mr), "color": "tab:blue"})
    series.append({"x": [lo / unit, hi / unit], "y": [0.0, 0.0], "style": ":", "color": "k"})
    if lo <= b["nominal"] <= hi and math.isfinite(at_nom):
        series.append({"label": "nominal", "x": [b["nominal"] / unit], "y": [at_nom],
                       "style": "o", "color": "tab:red"})
    label = f"{name} / {render.show(unit)}" if unit != 1.0 else name
    return {"title": f"{name}: {'its interval' if zoom else 'full range'} (others nominal)",
            "xlabel": label, "ylabel": "max Re(pole)", "series": series,
            "xlim": [lo / unit, hi / unit], "ylim": ylim}


def routh_sweeps(pf, a: dict) -> tuple[list[dict], list[CrossCheck]]:
    """One figure per bounded parameter and its check against the Routh intervals.

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).

    Returns
    -------
    figures : list of dict
    checks : list of numeric.plant_analysis.CrossCheck
    """
    gains = (a["design"]["Kp"], a["design"]["Ki"], a["design"]["Kd"])
    figs, checks = [], []
    for i, (name, b) in enumerate(_in_file_order(a["bounds"], pf.analysis.bounds), start=1):
        if b.get("skipped"):
            continue
        panels, wrong, decided, total = [], [], 0, 0
        ends = [e for iv in b["stable_intervals"] for e in iv if e is not None]
        for j, (lo, hi) in enumerate(_sweep_range(b)):
            x = np.unique(np.concatenate([np.linspace(lo, hi, _s("sweep_points")),
                                          [v for v in [b["nominal"], *(b["interval"] or [])]
                                           if lo <= v <= hi]]))
            with quiet():
                C = pf.coefficients({name: x}, gains)[2]
            mr = _max_real(C)
            scale = _root_scale(C)
            for xv, m, sc in zip(x, mr, scale, strict=True):
                total += 1
                near = any(abs(xv - e) <= 1e-6 * (hi - lo) for e in ends)
                if near or not math.isfinite(m) or abs(m) <= 1e-9 * sc:
                    continue
                decided += 1
                if (m < 0) != _inside(b["stable_intervals"], float(xv)):
                    wrong.append(float(xv))
            panels.append(_sweep_panel(name, b, x, mr, lo, hi, zoom=j > 0))
        figs.append({"id": f"Routh bounds {i} ({name})", "title": f"Routh bounds of {name}",
                     "layout": [1, len(panels)], "panels": panels,
                     "note": "largest real part of the closed-loop poles with the designed PID "
                     "(numpy eigenvalues); green: the exact Hurwitz intervals (derive.routh)"})
        checks.append(CrossCheck(
            f"report/bounds/{name}/sweep", b["stable_intervals"],
            {"points": total, "decided": decided, "wrong": wrong},
            "points within 1e-6 of the range from an interval end, or with |max Re| <= 1e-9 "
            "max(1, |root|), are not decided", not wrong and decided >= total // 2,
            f"the figure's sweep of {name}: max Re(pole) < 0 exactly inside the Routh "
            "intervals"))
    return figs, checks


def _coeff_values(C: np.ndarray, s: complex) -> np.ndarray:
    """``p(s)`` of each row of constant-first coefficients."""
    return np.asarray(C, dtype=float) @ (s ** np.arange(np.shape(C)[-1]))


def _members(pf, a, limit: int):
    """The first ``limit`` of the analysis's parameter-box members (vertices, then Sobol) and
    their loop coefficients."""
    from numeric.plant_analysis import _sample_points

    pts = {k: v[:limit] for k, v in _sample_points(pf).items()}
    gains = (a["design"]["Kp"], a["design"]["Ki"], a["design"]["Kd"])
    with quiet():
        C = pf.coefficients(pts, gains)[2]
    return pts, C


def _pole_magnitudes(a: dict) -> np.ndarray:
    nominal = np.asarray(a["loop_polynomial"]["nominal"], dtype=float)
    with quiet():
        r = np.roots(nominal[::-1])
    m = np.abs(r)
    m = m[m > 1e-12 * max(1.0, float(m.max(initial=0.0)))]
    return m if m.size else np.array([1.0])


def kharitonov_figures(pf, a: dict) -> tuple[list[dict], list[CrossCheck], list[dict]]:
    """The value-set and box-check figures, the zero-exclusion check, and skipped figures.

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).

    Returns
    -------
    figures : list of dict
    checks : list of numeric.plant_analysis.CrossCheck
    skipped : list of dict
        ``{"id", "kind", "reason"}`` of each figure that could not be drawn.
    """
    kh = a["kharitonov"]
    skipped = []
    if kh.get("skipped"):
        why = kh["reason"]
        return [], [], [{"id": f, "kind": "figure", "reason": why}
                        for f in ("Kharitonov value set", "Box check")]
    if not kh.get("uncertain"):
        why = "no uncertain parameter: the plant has no box"
        return [], [], [{"id": f, "kind": "figure", "reason": why}
                        for f in ("Kharitonov value set", "Box check")]
    figs, checks = [], []
    pts, C = _members(pf, a, _s("figure_members"))
    nominal = np.asarray(a["loop_polynomial"]["nominal"], dtype=float)
    mags = _pole_magnitudes(a)
    polys = kh.get("polynomials") or {}
    if not polys:
        skipped.append({"id": "Kharitonov value set", "kind": "figure",
                        "reason": f"Kharitonov's theorem does not apply: {kh['reason']}"})
    elif not a["design"].get("stable"):
        skipped.append({"id": "Kharitonov value set", "kind": "figure",
                        "reason": "the nominal loop is unstable: no nominal to divide by"})
    else:
        K = np.array([polys[k] for k in sorted(polys)], dtype=float)
        series = []
        freqs = np.geomspace(0.3 * mags.min(), 3.0 * mags.max(), _s("value_set_frequencies"))
        for i, w in enumerate(freqs):
            with quiet():
                p0 = _coeff_values(nominal[None, :], 1j * w)[0]
                v = _coeff_values(K, 1j * w)
                m = _coeff_values(C[:_s("value_set_members")], 1j * w) / p0
            re, im = (v.real.min(), v.real.max()), (v.imag.min(), v.imag.max())
            corners = np.array([re[0] + 1j * im[0], re[1] + 1j * im[0], re[1] + 1j * im[1],
                                re[0] + 1j * im[1], re[0] + 1j * im[0]]) / p0
            color = f"C{i}"
            series.append({"label": f"ω = {w:.3g}", "x": corners.real.tolist(),
                           "y": corners.imag.tolist(), "fill": True, "color": color,
                           "alpha": 0.2})
            series.append({"x": m.real.tolist(), "y": m.imag.tolist(), "style": ".",
                           "color": color})
        series.append({"label": "origin", "x": [0.0], "y": [0.0], "style": "k+"})
        series.append({"label": "nominal (1)", "x": [1.0], "y": [0.0], "style": "kx"})
        figs.append({"id": "Kharitonov value set", "title": "Value set of the loop's coefficient "
                     "box at jω, divided by the nominal loop polynomial", "layout": [1, 1],
                     "panels": [{"title": "rectangles: coefficient box; dots: members",
                                "xlabel": "Re p(jω)/p0(jω)",
                                "ylabel": "Im p(jω)/p0(jω)", "series": series}],
                     "note": "robust stability of the coefficient box: the origin outside "
                     "every rectangle at every ω (zero exclusion); the members fill only part "
                     "of the rectangles (the box over-bounds)"})
        # the zero-exclusion check on a dense grid
        ws = np.concatenate([[0.0], np.geomspace(1e-3 * mags.min(), 1e3 * mags.max(),
                                                 _s("zero_exclusion_points") - 1)])
        with quiet():
            V = (K @ (1j * ws[None, :]) ** np.arange(K.shape[1])[:, None])
        re_lo, re_hi = V.real.min(axis=0), V.real.max(axis=0)
        im_lo, im_hi = V.imag.min(axis=0), V.imag.max(axis=0)
        hits = (re_lo <= 0) & (re_hi >= 0) & (im_lo <= 0) & (im_hi >= 0)
        excluded = not bool(hits.any())
        first = None if excluded else float(ws[int(np.argmax(hits))])
        checks.append(CrossCheck(
            "report/kharitonov/zero-exclusion", bool(kh["stable"]),
            {"origin_excluded": excluded, "frequencies": int(ws.size), "first_inclusion": first},
            "exact verdicts (implication)", (not kh["stable"]) or excluded,
            "robustly stable (Kharitonov) implies the origin lies outside the value set (the "
            "rectangle of the four Kharitonov polynomials at jω) at every frequency of the grid; "
            "the converse needs every frequency"))
    # box check: the members' largest real part against each uncertain parameter
    mr = _max_real(C)
    names = list(pts)
    n_vert = 2 ** len(names)
    panels = []
    for name in names[:PARAMETER_PANELS]:
        x = np.asarray(pts[name], dtype=float)
        panels.append({"title": f"against {name}", "xlabel": name, "ylabel": "max Re(pole)",
                       "series": [
                           {"label": "Sobol members", "x": x[n_vert:].tolist(),
                            "y": _finite(mr[n_vert:]), "style": ".", "color": "tab:blue"},
                           {"label": "vertices", "x": x[:n_vert].tolist(),
                            "y": _finite(mr[:n_vert]), "style": "o", "color": "tab:red"},
                           {"x": [float(x.min()), float(x.max())], "y": [0.0, 0.0],
                            "style": ":", "color": "k"}]})
    cols = min(len(panels), 2)
    figs.append({"id": "Box check", "title": "Largest real part of the closed-loop poles over "
                 "sampled members of the parameter box", "layout": [math.ceil(len(panels) / cols),
                                                                    cols],
                 "panels": panels, "note": f"{mr.size} of the analysis's members (vertices + "
                 "seeded Sobol points); below 0: stable"})
    return figs, checks, skipped


def _bounded(y) -> bool:
    return bool(np.all(np.isfinite(y)) and np.max(np.abs(y)) < _s("figure_y_clip"))


def guard_box_stable(num, den, c1: dict, c2: dict, n: int = 11) -> bool:
    """Every frozen-weight loop ``w1 C1 + w2 C2`` with the weights on an ``n x n`` grid of the
    guard ``modified_clip`` stabilises the nominal plant (exact Routh test).

    Parameters
    ----------
    num, den : array_like
        The nominal plant's coefficients, highest power first.
    c1, c2 : dict
        The two candidates' gains ``{"Kp", "Ki", "Kd"}``.
    n : int, optional
        Grid points per weight.

    Returns
    -------
    bool

    Examples
    --------
    ``1/(s - 1)`` under ``Kp + Ki/s`` is stable for ``Kp > 1``, ``Ki > 0``; the weights range
    over ``[0.25, 0.75]``:

    >>> guard_box_stable([1.0], [1.0, -1.0], {"Kp": 0.5, "Ki": 0.1, "Kd": 0.0},
    ...                  {"Kp": 4.0, "Ki": 1.0, "Kd": 0.0})
    True
    >>> guard_box_stable([1.0], [1.0, -1.0], {"Kp": 0.5, "Ki": 0.1, "Kd": 0.0},
    ...                  {"Kp": 2.0, "Ki": 1.0, "Kd": 0.0})
    False
    """
    from numeric.sbl import is_stabilising

    lo, hi = _s("modified_clip")
    grid = np.linspace(lo, hi, n)
    return all(is_stabilising(num, den, *(w1 * c1[k] + w2 * c2[k] for k in ("Kp", "Ki", "Kd")))
               for w1 in grid for w2 in grid)


def adaptive_run(pf, ds: list[dict]) -> tuple[dict | None, str, list[CrossCheck]]:
    """The adaptive runs of the file's design and the second candidate (the SBL candidate, or
    the QRAWCP PID of the default options) against the fixed sum: ``(run, candidates text,
    checks)``; ``run`` is ``None`` with the reason as the text.  Runs: the fixed sum (alpha =
    0), the raw law (4.8)/(4.13) and the modified policy of Section 4.4 with a weight guard
    (the readings of the thesis studies, :data:`SETTINGS`).

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    ds : list of dict
        The designs (:func:`designs`).

    Returns
    -------
    run : dict or None
        ``{"t", "runs", "candidates", "dt", "guard_stable"}``.
    text : str
        The candidates, or why there is no run.
    checks : list of numeric.plant_analysis.CrossCheck
    """
    from numeric.adaptive import simulate_adaptive
    from numeric.indices import performance_indices
    from numeric.sbl import is_stabilising
    from numeric.simulate import PID, closed_loop_tf, simulate

    by_key = {d["key"]: d for d in ds}
    c1 = by_key.get("design")
    c2 = by_key.get("sbl") or by_key.get("qrawcp-default")
    if c1 is None or c2 is None:
        return None, "needs two candidates: the file's design and an SBL candidate", []
    num, den = pf.as_floats()
    w0 = _s("adaptive_w0")
    mix = {k: w0 * (c1[k] + c2[k]) for k in ("Kp", "Ki", "Kd")}
    text = f"{c1['label']} and {c2['label']}, weights {w0:g} each"
    if not is_stabilising(num, den, mix["Kp"], mix["Ki"], mix["Kd"]):
        return None, (f"{text}: their fixed sum does not stabilise the nominal plant (exact "
                      "Routh test)"), []
    pids = [PID(c["Kp"], c["Ki"], c["Kd"]) for c in (c1, c2)]
    mean = PID(mix["Kp"], mix["Ki"], mix["Kd"])
    with quiet():
        T_r = closed_loop_tf(num, den, mean)[0]
        t0 = _grid(pf, T_r)
    t = np.linspace(0.0, float(t0[-1]), min(t0.size, _s("adaptive_samples")))
    eps = _s("adaptive_eps")
    with quiet():
        raw = simulate_adaptive((num, den), pids, t, alpha=np.array([0.0, _s("adaptive_alpha")]),
                                w0=w0, eps=eps)
        mod = simulate_adaptive((num, den), pids, t, alpha=_s("modified_alpha"), w0=w0, eps=eps,
                                policy="modified", median_window=_s("modified_median_window"),
                                flat_eps=_s("modified_flat_eps"), damping=_s("modified_damping"),
                                clip=tuple(_s("modified_clip")))
        base = simulate((num, den), mean, t)
    y_fixed, y_ref = raw.y[0], base.y[0]
    ymax = max(1.0, float(np.max(np.abs(y_ref))))
    diff = float(np.max(np.abs(y_fixed - y_ref))) if np.all(np.isfinite(y_fixed)) else math.inf
    check = CrossCheck(
        "report/adaptive/fixed-sum", "numeric.adaptive.simulate_adaptive, alpha = 0",
        {"max_abs_difference": diff}, f"{1e-6 * ymax:.3g} absolute (1e-6 of max |y|)",
        diff <= 1e-6 * ymax,
        "the adaptive module's fixed-sum baseline (alpha = 0, weights held over each sample) "
        "against numeric.simulate of the single PID with the summed gains on the same grid")
    lo, hi = _s("modified_clip")
    runs = []
    for res, b, label in (
            (raw, 0, "fixed sum (alpha = 0)"),
            (raw, 1, f"raw law, alpha = {_s('adaptive_alpha'):g}"),
            (mod, 0, f"modified policy, alpha = {_s('modified_alpha'):g}, guard "
                     f"[{lo:g}, {hi:g}]")):
        y, e, w = res.y[b], res.e[b], res.w[b]
        fin = np.isfinite(y)
        runs.append({"label": label, "y": y, "w": w, "bounded": _bounded(y),
                     "indices": jsonable(performance_indices(t, e)) if fin.all() else None,
                     "max_y": float(np.max(np.abs(y[fin]))) if fin.any() else None,
                     "w_end": _finite(w[:, -1]), "diverged_at": int(res.diverged_at[b]),
                     "discarded": int(res.discarded[b])})
    return ({"t": t, "runs": runs, "candidates": [c1, c2], "dt": float(t[1] - t[0]),
             "guard_stable": guard_box_stable(num, den, c1, c2)}, text, [check])


def adaptive_figure(run: dict | None) -> dict | None:
    """The "Adaptive run" figure (outputs and weights of the runs of :func:`adaptive_run`), or
    ``None`` without a run.

    Parameters
    ----------
    run : dict or None
        The run of :func:`adaptive_run`.

    Returns
    -------
    dict or None
        The figure's data.
    """
    if run is None:
        return None
    t = run["t"]
    clip = _s("figure_y_clip")
    ys, ws = [], []
    styles = ("-", "-", "--")
    for i, r in enumerate(run["runs"]):
        y = np.where(np.abs(r["y"]) <= clip, r["y"], np.nan)
        ys.append(_series(t, y, label=r["label"], color=f"C{i}", style=styles[i]))
        if i == 0:
            continue
        for k, c in enumerate(run["candidates"]):
            w = np.where(np.abs(r["w"][k]) <= clip, r["w"][k], np.nan)
            ws.append(_series(t, w, label=f"w{k + 1} ({c['label']}), {r['label'].split(',')[0]}",
                              color=f"C{2 * i + k + 1}", style=styles[i]))
    ys.append({"label": "reference", "x": [0.0, float(t[-1])], "y": [1.0, 1.0], "style": ":",
               "color": "k"})
    ws.append({"label": "fixed sum", "x": [0.0, float(t[-1])], "y": [_s("adaptive_w0")] * 2,
               "style": ":", "color": "k"})
    return {"id": "Adaptive run", "title": "Adaptive mixing of the two candidates (Chapter 4) "
            "against the fixed-sum baseline", "layout": [1, 2],
            "note": f"numeric.adaptive; one weight update per sample (dt = {run['dt']:.3g} s); "
            f"values beyond ±{clip:g} left out",
            "panels": [{"title": "output y", "xlabel": "t [s]", "ylabel": "y", "series": ys},
                       {"title": "weights", "xlabel": "t [s]", "ylabel": "w", "series": ws}]}


# --------------------------------------------------------------------------------------------
# tables


def _v(x) -> dict:
    return {"value": x}


def _interval_text(lo, hi) -> str:
    a = "−∞" if lo is None else render.show(lo)
    b = "∞" if hi is None else render.show(hi)
    return f"({a}, {b})"


def _in_file_order(section: dict, names) -> list[tuple[str, dict]]:
    """``section``'s items in the plant file's order (a cached analysis has sorted keys)."""
    return [(k, section[k]) for k in names if k in section]


def tables(pf, a: dict, ds: list[dict], responses: dict, run: dict | None) -> list[dict]:
    """The report's tables of :data:`TABLES` except "Cross-checks" (:func:`checks_table`); a
    table without rows is left out.

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).
    ds : list of dict
        The designs (:func:`designs`).
    responses : dict
        The step responses (:func:`step_responses`).
    run : dict or None
        The adaptive run (:func:`adaptive_run`).

    Returns
    -------
    list of dict
        ``{"id", "title", "columns", "rows", "notes"}`` each (:mod:`reports.render`).
    """
    p = a["plant"]
    out = [{"id": "Parameters", "title": f"Parameters of {p['name']}",
            "columns": ["Parameter", "Nominal", "Lower", "Upper", "Uncertain"],
            "rows": [[k, _v(v["nominal"]), _v(None if v["interval"] is None else
                                               v["interval"][0]),
                      _v(None if v["interval"] is None else v["interval"][1]),
                      "yes" if v["uncertain"] else "no"]
                     for k, v in _in_file_order(p["parameters"], pf.parameters)],
            "notes": f"G(s) = ({p['num']}) / ({p['den']})"}]
    rows = []
    for d in ds:
        r = responses.get(d["key"])
        sp, ix = (r["specs"], r["indices"]) if r else ({}, {})
        rows.append([d["label"], _v(d["Kp"]), _v(d["Ki"]), _v(d["Kd"]), _v(d.get("lam")),
                     "stable" if d["stable"] else "unstable", _v(sp.get("rise_time")),
                     _v(sp.get("settling_time")), _v(sp.get("overshoot")), _v(ix.get("ISE")),
                     _v(ix.get("IAE"))])
    out.append({"id": "Designs", "title": "Designs and their nominal unit-step responses",
                "columns": ["Design", "Kp", "Ki", "Kd", "added pole", "nominal loop",
                            "rise time [s]", "settling time [s]", "overshoot [%]", "ISE",
                            "IAE"], "rows": rows,
                "notes": "; ".join(f"{d['label']}: {d['note']}" for d in ds)})
    rows = []
    for name, b in _in_file_order(a["bounds"], pf.analysis.bounds):
        if b.get("skipped"):
            continue
        ivs = " ∪ ".join(_interval_text(lo, hi) for lo, hi in b["stable_intervals"]) or "none"
        box = b["interval"]
        rows.append([name, _v(b["nominal"]),
                     "—" if box is None else f"[{render.show(box[0])}, {render.show(box[1])}]",
                     ivs, _v(b["critical_values"]),
                     "—" if b["interval_stable"] is None else
                     ("stable" if b["interval_stable"] else "NOT stable")])
    if rows:
        out.append({"id": "Routh bounds", "title": "Stability intervals of each parameter, the "
                    "others nominal (Routh, Krishnamurthi)", "rows": rows,
                    "columns": ["Parameter", "Nominal", "Uncertainty interval",
                                "Stable intervals (exact)", "Krishnamurthi values",
                                "Whole interval"],
                    "notes": "open intervals; Krishnamurthi values: the s^1 row of the Routh "
                    "array vanishes"})
    kh = a["kharitonov"]
    if not kh.get("skipped"):
        out.append({"id": "Coefficient box", "title": "Loop-polynomial coefficients over the "
                    "parameter box (constant term first)",
                    "columns": ["Power", "Coefficient", "Lower", "Upper", "Method"],
                    "rows": [[f"s^{k}", c, _v(lo), _v(hi), m] for k, (c, (lo, hi), m) in
                             enumerate(zip(kh["coefficients"], kh["coefficient_intervals"],
                                           kh["method"], strict=True))],
                    "notes": "exact extremes over the box (derive.worst_case), rounded "
                    "outwards"})
    if run is not None:
        out.append({"id": "Adaptive run results", "title": "Adaptive run and fixed-sum baseline",
                    "columns": ["Run", "bounded", "ISE", "IAE", "ITSE", "ITAE", "max |y|",
                                "final w1", "final w2"],
                    "rows": [[r["label"], "yes" if r["bounded"] else "no",
                              *(_v((r["indices"] or {}).get(k))
                                for k in ("ISE", "IAE", "ITSE", "ITAE")),
                              _v(r["max_y"]), _v(r["w_end"][0]), _v(r["w_end"][1])]
                             for r in run["runs"]],
                    "notes": f"indices (2.32) of the error against the unit step, {len(run['t'])}"
                    f" samples; bounded: |y| < {_s('figure_y_clip'):g} throughout; every "
                    "frozen-weight loop of the guard box (11 x 11 grid) "
                    + ("stabilises" if run["guard_stable"] else "does NOT stabilise")
                    + " the nominal plant"})
    return [t for t in out if t["rows"]]


def checks_table(entries: list[dict]) -> dict:
    """The "Cross-checks" table: one row per ledger entry.

    Parameters
    ----------
    entries : list of dict
        The ledger entries (:func:`entry`).

    Returns
    -------
    dict

    Examples
    --------
    >>> e = entry({"id": "report/sbl/candidate", "numeric": True, "symbolic": False,
    ...            "tolerance": "exact verdicts", "agree": False, "note": "..."}, "plant report")
    >>> checks_table([e])["rows"]
    [['report/sbl/candidate', 'differs-undiagnosed', 'exact verdicts', '...']]
    """
    return {"id": "Cross-checks", "title": "Cross-checks (the ledger)",
            "columns": ["Check", "Status", "Tolerance", "What"],
            "rows": [[e["id"], e["status"], e["tolerance"], e["note"]] for e in entries],
            "notes": "expected and regenerated values: ledger.json"}


# --------------------------------------------------------------------------------------------
# ledger


def _artifact_of(check_id: str) -> str:
    head = check_id.removeprefix("report/").split("/")[0]
    return {"design": "Designs", "loop": "Loop polynomial", "bounds": "Routh bounds",
            "kharitonov": "Coefficient box", "sbl": "SBL region", "adaptive": "Adaptive law",
            "specs": "Step responses", "margins": "Designs"}.get(head, "Cross-check")


def entry(check: dict, study: str, settings: dict | None = None) -> dict:
    """The ledger entry of one cross-check (:class:`numeric.plant_analysis.CrossCheck` JSON):
    the thesis ledger's keys (:func:`reports.ledger.assess`) with ``printed`` ``null`` and the
    independent computation's value as ``expected``.

    Parameters
    ----------
    check : dict
        The cross-check's JSON (``id``, ``numeric``, ``symbolic``, ``tolerance``, ``agree``,
        ``note``).
    study : str
        What made the check (``"plant analyse"``, ``"plant report"``).
    settings : dict or None, optional
        The settings the check depends on.

    Returns
    -------
    dict

    Examples
    --------
    >>> e = entry({"id": "report/sbl/candidate", "numeric": True, "symbolic": True,
    ...            "tolerance": "exact verdicts", "agree": True, "note": ""}, "plant report")
    >>> e["status"], e["artifact"], e["printed"], e["basis"]
    ('reproduced', 'SBL region', None, 'computed')
    """
    status = "reproduced" if check["agree"] else "differs-undiagnosed"
    artifact = "Adaptive run" if check["id"].startswith("report/adaptive") else \
        _artifact_of(check["id"])
    return {
        "id": check["id"], "artifact": artifact, "printed": None, "expected": check["numeric"],
        "scale": 1.0, "regenerated": check["symbolic"], "corrected": None, "status": status,
        "basis": "computed", "basis_note": "", "quantity": check["id"].split("/")[0],
        "diagnosis": "", "settings": settings or {}, "tolerance": check["tolerance"],
        "tolerance_reason": "", "group": check["id"], "group_status": status, "study": study,
        "note": check["note"],
    }


def _value_text(x) -> str:
    if isinstance(x, dict):
        return "; ".join(f"{k}: {_value_text(v)}" for k, v in x.items())
    return render.show(x)


# --------------------------------------------------------------------------------------------
# building


def _replaceable(report: Path) -> None:
    """Refuse to replace a ``DIR/report`` that is not a plant report."""
    if not (report.exists() or report.is_symlink()):
        return
    problem = None
    if report.is_symlink() or not report.is_dir():
        problem = "is not a folder"
    else:
        try:
            kind = json.loads((report / "ledger.json").read_text(encoding="utf-8")).get("kind")
        except (OSError, ValueError, AttributeError):
            kind = None
        if kind != KIND:
            problem = "holds something other than a pidkit plant report"
    if problem:
        raise InputError(f"cannot write the report to {report.parent}: {report} {problem} (a "
                         "thesis report or your own files are never replaced): choose another "
                         "output folder")


def compute(pf, a: dict) -> dict:
    """Designs, figures, tables and the report's own checks for the plant file ``pf`` and its
    analysis JSON ``a`` (see the module docstring).

    Parameters
    ----------
    pf : numeric.plant.PlantFile
        The plant file (:func:`numeric.plant.load`).
    a : dict
        The analysis JSON (:func:`numeric.plant_analysis.analyse`, through
        :func:`reports.commands.plant.cached_analysis`).

    Returns
    -------
    dict
        ``designs``, ``design_notes``, ``responses``, ``figures``, ``skipped``, ``checks``,
        ``tables``, ``run``, ``run_text``.
    """
    ds, notes = designs(pf, a)
    responses = step_responses(pf, ds)
    figs, skipped, checks = [], [], []
    f = step_figure(ds, responses)
    figs += [f] if f else []
    if not f:
        skipped.append({"id": "Step responses", "kind": "figure",
                        "reason": "no design stabilises the nominal plant"})
    f = sbl_figure(a, ds)
    figs += [f] if f else []
    if not f:
        skipped.append({"id": "SBL region", "kind": "figure", "reason": a["sbl"]["reason"]})
    if a["design"].get("Kp") is not None:
        rf, rc = routh_sweeps(pf, a)
        kf, kc, ks = kharitonov_figures(pf, a)
    else:
        rf, rc, kf, kc = [], [], [], []
        ks = [{"id": x, "kind": "figure", "reason": a["kharitonov"]["reason"]}
              for x in ("Kharitonov value set", "Box check")]
    figs += rf + kf
    skipped += ks
    checks += rc + kc
    run, run_text, ac = adaptive_run(pf, ds)
    checks += ac
    f = adaptive_figure(run)
    figs += [f] if f else []
    if not f:
        skipped.append({"id": "Adaptive run", "kind": "figure", "reason": run_text})
    sbl_check = _candidate_check(pf, a, ds)
    checks += sbl_check
    return {"designs": ds, "design_notes": notes, "responses": responses, "figures": figs,
            "skipped": skipped, "checks": [c.to_json() for c in checks],
            "tables": tables(pf, a, ds, responses, run), "run": run, "run_text": run_text}


def _candidate_check(pf, a: dict, ds: list[dict]) -> list[CrossCheck]:
    """The SBL candidate inside the drawn polygons vs the exact Routh test."""
    from matplotlib.path import Path as MplPath

    cand = next((d for d in ds if d["key"] == "sbl"), None)
    if cand is None:
        return []
    rings = [np.asarray(r["polygon"], dtype=float) for r in a["sbl"]["nominal"]["regions"]]
    inside = any(MplPath(r).contains_point((cand["Kp"], cand["Ki"])) for r in rings)
    return [CrossCheck("report/sbl/candidate", inside, cand["stable"], "exact verdicts",
                       inside == cand["stable"],
                       "the SBL candidate inside the nominal region's polygons vs the exact "
                       "Routh test of its loop (numeric.sbl.is_stabilising)")]


def _provenance(path: str, data: bytes, pf) -> dict:
    from numeric.plant_analysis import FORMAT
    from reports.cache import source_digest

    return {"kind": KIND, **provenance.git_state(), "versions": provenance.versions(),
            "sources": source_digest(), "analysis_format": FORMAT,
            "plant": {"name": pf.name, "path": str(path),
                      "sha256": hashlib.sha256(data).hexdigest()},
            "settings": SETTINGS}


def build_report(path: str | Path, out: str | Path, *, use_cache: bool = True) -> dict:
    """Write the report of the plant file at ``path`` into ``<out>/report`` (see the module
    docstring) and return its summary (the ``--json`` object of ``pidkit plant report``).

    Parameters
    ----------
    path : str or Path
        The plant file.
    out : str or Path
        The output folder (the report goes to ``<out>/report``, the figure cache to
        ``<out>/cache``).
    use_cache : bool, optional
        Read the cached analysis and figures (``False``: recompute them).

    Returns
    -------
    dict
        The summary: ``report``, ``plant``, ``cross_checks``, ``differs``, ``figures``,
        ``tables``, ``skipped``, ``files``, ``wall_time``, ...
    """
    from numeric.plant import load, read_bytes

    t0 = time.perf_counter()
    path = str(path)
    pf = load(path)  # a bad file is one line before the output folder is touched
    build = pipeline.prepare_output(out)
    try:
        with pipeline._Lock(build):
            pipeline.recover(build)
            _replaceable(build / pipeline.REPORT)
            tmp = pipeline.report_tmp(build)
            try:
                result = _build_into(tmp, build, path, read_bytes(path), pf, use_cache)
                pipeline.swap_in(tmp, build)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
    except OSError as exc:
        err = pipeline.output_error(build, exc)
        if err is None:
            raise
        raise err from None
    result["wall_time"] = round(time.perf_counter() - t0, 3)
    return result


def _build_into(tmp: Path, build: Path, path: str, data: bytes, pf, use_cache: bool) -> dict:
    from reports.cache import Cache, Warnings, library_versions
    from reports.commands.plant import cached_analysis

    a = cached_analysis(path, read=use_cache)
    cached = bool(a.pop("cached", False))
    timings = a.pop("timings", {})
    a = json.loads(ledger.dumps(a))  # one key order, fresh or cached
    c = compute(pf, a)
    entries = [entry(x, "plant analyse") for x in a["cross_checks"]]
    entries += [entry(x, "plant report", {k: SETTINGS[k] for k in SETTINGS
                                           if k.startswith("adaptive")}
                      if x["id"].startswith("report/adaptive") else None) for x in c["checks"]]
    tabs = c["tables"] + [checks_table(entries)]
    warn = Warnings(lambda line: sys.stderr.write(line + "\n"))
    fig_cache = Cache(build / "cache", read=use_cache, warn=warn)
    run = pipeline.StudyRun(key=STUDY, chapter=STUDY, name=STUDY, title=pf.name,
                            module=__name__, settings=SETTINGS,
                            output={"tables": tabs, "figures": c["figures"]})
    table_views = render.write_tables(tmp, [run], {})[STUDY]
    figure_views = render.write_figures(tmp, [run], pipeline._figure_svg(
        fig_cache, library_versions()))[STUDY]
    artifacts = [{"id": v["id"], "kind": "table", "class": "computed", "status": "regenerated",
                  "files": list(v["files"]), "reason": ""} for v in table_views]
    artifacts += [{"id": v["id"], "kind": "figure", "class": "computed",
                   "status": "regenerated", "files": [v["file"]], "reason": ""}
                  for v in figure_views]
    artifacts += [{"id": s["id"], "kind": s["kind"], "class": "computed",
                   "status": "not-regenerable", "files": [], "reason": s["reason"]}
                  for s in c["skipped"]]
    prov = _provenance(path, data, pf)
    doc = ledger.document(entries, artifacts, prov)
    doc["kind"] = KIND
    summary = ledger.summary(doc)
    render.write_text(tmp / "ledger.json", ledger.dumps(doc))
    render.write_text(tmp / "analysis.json", ledger.dumps(a))
    (tmp / "plant.toml").write_bytes(data)
    _write_pages(tmp, a=a, c=c, entries=entries, summary=summary, prov=prov,
                 tables={v["id"]: v for v in table_views},
                 figures={v["id"]: v for v in figure_views})
    files = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if p.is_file())
    return {
        "command": "plant report", "report": str(build / pipeline.REPORT),
        "plant": pf.name, "cross_checks": summary["claims"], "n_cross_checks": len(entries),
        "differs": [e["id"] for e in entries if e["status"] != "reproduced"],
        "figures": [v["id"] for v in figure_views], "tables": [v["id"] for v in table_views],
        "skipped": [{"id": s["id"], "reason": s["reason"]} for s in c["skipped"]],
        "files": files, "analysis_cached": cached, "analysis_timings": timings,
        "figure_cache_hits": fig_cache.hits, "warnings": list(a.get("warnings", [])),
        "cache_warnings": list(warn.messages),  # already on stderr
    }


def _write_pages(dest: Path, *, a, c, entries, summary, prov, tables, figures) -> None:
    env = render.environment()
    common = {"plant": a["plant"], "provenance": prov, "summary": summary, "partial": False,
              "chapters": [], "show": render.show, "value_text": _value_text}
    rows = [{**e, "expected_text": _value_text(e["expected"]),
             "regenerated_text": _value_text(e["regenerated"]),
             "expected_full": render.exact(e["expected"]),
             "regenerated_full": render.exact(e["regenerated"])} for e in entries]
    run = c["run"]
    render.write_text(dest / "index.html", env.get_template("plant.html").render(
        page_title=a["plant"]["name"], a=a, designs=c["designs"],
        design_notes=c["design_notes"], tables=tables, figures=figures, skipped=c["skipped"],
        run_text=c["run_text"], run_dt=None if run is None else run["dt"],
        differs=[e for e in entries if e["status"] != "reproduced"], n_entries=len(entries),
        settings=SETTINGS, **common))
    render.write_text(dest / "ledger.html", env.get_template("plant_ledger.html").render(
        page_title=f"Cross-check ledger: {a['plant']['name']}", entries=rows, **common))
    render.write_text(dest / "style.css",
                      (render.TEMPLATES / "style.css").read_text(encoding="utf-8"))
