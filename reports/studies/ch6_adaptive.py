"""Section 6.4.2 regenerated: the adaptive policy for LFC (Table 6.9, Figures 6.16-6.19; the law
(6.34)-(6.39)).

Reads like the section:

1. **Plant**: the single-area non-reheat system of Case 1 (``numeric.lfc``: K_P = 120, T_P =
   20, T_G = 0.08, T_T = 0.3, R = 2.4) with the droop closed, :func:`numeric.lfc.loop_plant`;
   the ±50 % plants scale every parameter together (ERRATA).
2. **Candidates** as the text names them: Case 1 C1 = Tan [58], C2 = Saxena & Hote [190];
   Case 2 C1 = Anwar & Pan [59], C2 = Padhan & Majhi [208].  Their gains are not printed:
   :func:`numeric.lfc_comparison.comparison_gains` (every set labelled with its ``origin``;
   today all ``inferred`` from Table 6.4's nominal column).
3. **Adaptive runs** with :func:`numeric.adaptive.simulate_adaptive` (``U = w1 u1 + w2 u2``
   (6.34), ``w_n <- w_n - alpha g_n`` with the ERRATA rule ``g_n = u_n (d e_inst/dt)/(dU/dt)``,
   alpha = 1 and w = 1 implied, one update per 1 ms sample), in one batch per case with each
   candidate alone, the **fixed sum** (alpha = 0: the adaptive run's starting controller) and a
   larger learning rate.  The load enters at the power-system input, not at the plant input
   simulate_adaptive knows: by linearity ``Δf = y_U + Δf_d`` with ``Δf_d`` the droop-only load
   response (:func:`numeric.lfc.simulate_lfc` with a zero controller), so the loop is run with
   the reference ``r = -Δf_d`` (then ``e = r - y_U = -Δf`` exactly, the controllers see -Δf).
   The law then uses ``d e_inst/dt = Δf dy_U/dt``, the rate the *controller* causes (the
   plant's response to U, which is what (6.36) models), not the measured ``dΔf/dt``.
4. **Indices** ISE and ITSE of Δf (Hz) over 30 s (Table 6.9, x 1e-6), and the share of the
   printed improvement the fixed sum already gives.
5. **The law**: :func:`derive.adaptive.thesis_law` ``("lfc")`` -- (6.39) is the ratio-of-rates
   rule, (6.35) drops 1/σ -- and the (6.35) coefficients as printed vs the plant's.

6. **Case 3** (two areas, Figure 6.20): :func:`numeric.adaptive.simulate_adaptive_lfc` on the
   two-area non-reheat system (B = 0.425, the tie line read as 2 pi T12 = 0.545 as in
   ``numeric.lfc.TWO_AREA_T12_READ``): area i's control ``U_i = w1 u_1,i + w2 u_2,i``, ``u_n,i =
   C_n[-ACE_i]`` with C1 = Anwar & Pan [59], C2 = Padhan & Majhi [208] in both areas, global
   weights, the cost (6.37) summed over both areas' Δf (our reading, see
   :func:`numeric.adaptive.simulate_adaptive_mimo`); the load enters exactly through the
   power-system inputs (no reference trick needed), 0.01 p.u. in area 1 at t = 1 s.  The thesis
   prints no numbers for Case 3, so no claims: the figure and a table of indices (adaptive,
   fixed sum, each candidate alone) are shown as computed values.
Own code: the batch assembly, tables, figures.
"""

from __future__ import annotations

import functools

import numpy as np

from derive.adaptive import thesis_law
from numeric import lfc
from numeric.adaptive import simulate_adaptive, simulate_adaptive_lfc
from numeric.indices import baseline_share
from numeric.lfc_comparison import METHODS, comparison_gains
from numeric.simulate import PID
from reports import content
from reports.kit import divergence_bound, indices, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch6"

INDICES = ("ISE", "ITSE")
SCALES = {"nominal": 1.0, "lower": 0.5, "upper": 1.5}
CASES = {
    "case1": {"candidates": ("tan", "saxena_hote"), "figs": ("Figure 6.16", "Figure 6.17")},
    "case2": {"candidates": ("anwar_pan", "padhan_majhi"),
              "figs": ("Figure 6.18", "Figure 6.19")},
}

SETTINGS = {
    "divergence_bound": divergence_bound(
        1e3, "a run diverged (its indices are unbounded) when an output (Δf in Hz, or any output "
             "of the two-area case) is non-finite or beyond 1e3 at some sample"),
    "alpha": setting(1.0, "not printed; ERRATA: implied alpha = 1"),
    "w0": setting(1.0, "printed: the algorithm starts with w1 = w2 = 1 (the fixed sum)"),
    "eps": setting(1e-6, "regularised division x y/(y^2 + eps^2) of the ratio of rates"),
    "dt": setting(1e-3, "ERRATA: one update per 1 ms sample"),
    "horizon": setting(30.0, "ERRATA: 30 s horizon, time weight from 0"),
    "load": setting(0.01, "printed: a sudden load disturbance of 0.01 p.u. MW, at t = 1 s "
                          "(ERRATA)"),
    "t_load": setting(1.0, "ERRATA: the load step at t = 1 s"),
    "N": setting(100.0, "derivative filter of every candidate (not printed; our reading: "
                        "N = 100, the default filter coefficient of Simulink's PID Controller "
                        "block); the load reaches the controllers through the reference "
                        "r = -Δf_d, which simulate_adaptive takes linear between samples and "
                        "differentiates like numeric.simulate (issue 10 item 5)"),
    "disturbance": setting("reference r = -Δf_d", "the load enters at the power-system input; "
                                                  "linearity: Δf = y_U + Δf_d"),
    "alpha_sensitivity": setting(100.0, "one larger learning rate shown beside alpha = 1 "
                                        "(alpha = 1e4 diverges)"),
    "case3": setting({"B": 0.425, "T12": lfc.TWO_AREA_T12_READ, "load": 0.01, "t_load": 1.0,
                      "feedback": "ace", "derivative": "ideal"},
                     "Case 3 (two areas): Note 2's B = 0.425 and 0.545 read as 2 pi T12 (the "
                     "setting of ch6_qrawcp's two-area case, reused); a 0.01 p.u. step in area 1 "
                     "at 1 s (not printed for Case 3); candidates on each ACE (6.5); ideal "
                     "derivative (the load enters through the power-system inputs exactly, so "
                     "no filter is needed; the inferred gains are for an ideal derivative); "
                     "cost (6.37) summed over both areas' Δf"),
}


# --------------------------------------------------------------------------------- runs
RUNS = ("c1", "c2", "sum", "proposed", "alpha2")


@functools.lru_cache(maxsize=2)
def _run_all(key: str) -> dict:
    """Both cases in one :func:`simulate_adaptive` batch (cases x runs x plants)."""
    s = Settings.from_key(key)
    gains = comparison_gains("nonreheat")
    hor, dt = float(s["horizon"]), float(s["dt"])
    t = np.linspace(0.0, hor, int(round(hor / dt)) + 1)
    base = lfc.nominal("nonreheat")
    params = [base.scaled(f) if f != 1.0 else base for f in SCALES.values()]
    loops = [lfc.loop_plant("nonreheat", p) for p in params]
    dfd = lfc.simulate_lfc("nonreheat", params, PID(0.0, 0.0, 0.0), t, load=s["load"],
                           t_load=s["t_load"]).df[:, 0, :]
    w_of = {"c1": (1.0, 0.0), "c2": (0.0, 1.0), "sum": (s["w0"], s["w0"]),
            "proposed": (s["w0"], s["w0"]), "alpha2": (s["w0"], s["w0"])}
    a_of = {"c1": 0.0, "c2": 0.0, "sum": 0.0, "proposed": s["alpha"],
            "alpha2": s["alpha_sensitivity"]}
    cands = {c: [PID(*gains[n].gains, N=float(s["N"])) for n in spec["candidates"]]
             for c, spec in CASES.items()}
    order = [(c, r, p) for c in CASES for r in RUNS for p in range(len(params))]
    res = simulate_adaptive([loops[p] for _, _, p in order], [cands[c] for c, _, _ in order],
                            t, alpha=np.array([a_of[r] for _, r, _ in order]),
                            w0=np.array([w_of[r] for _, r, _ in order]), eps=float(s["eps"]),
                            reference=-np.stack([dfd[p] for _, _, p in order]))
    out = {c: {"t": t, "names": CASES[c]["candidates"],
               "gains": {n: gains[n] for n in CASES[c]["candidates"]}, "runs": {}}
           for c in CASES}
    for b, (c, r, p) in enumerate(order):
        df = -res.e[b]
        idx = indices(t, df, bound=s.divergence_bound)
        ok = idx is not None
        out[c]["runs"][(r, list(SCALES)[p])] = {"df": df if ok else None, "w": res.w[b],
                                                "idx": idx, "discarded": int(res.discarded[b])}
    return out


def run_case(case: str, settings: Settings) -> dict:
    """Every run of ``case`` (``"case1"``, ``"case2"``): ``runs[(run, plant)]`` with ``run`` in
    :data:`RUNS` and ``plant`` in :data:`SCALES`; ``df`` (Hz, None if diverged), ``w`` [2, nt],
    ``idx`` (ISE, IAE, ITSE, ITAE or None)."""
    return _run_all(Settings.of(settings).key())[case]


# -------------------------------------------------------------------------------- study
LABEL = {"proposed": "Proposed (adaptive, alpha = 1)", "sum": "Fixed sum (alpha = 0)"}


def _label(case_res: dict, run: str, settings: Settings) -> str:
    if run in ("c1", "c2"):
        n = case_res["names"][0 if run == "c1" else 1]
        g = case_res["gains"][n]
        return f"{METHODS[n][0]} {METHODS[n][1]} ({g.origin})"
    if run == "alpha2":
        return f"Adaptive, alpha = {settings.alpha_sensitivity:g}"
    return LABEL[run]


def _claim_row(run: str, res: dict) -> str:
    return {"proposed": "proposed", "c1": res["names"][0], "c2": res["names"][1]}[run]


@study(CHAPTER, "adaptive", title="6.4.2 Adaptive policy for LFC", settings=SETTINGS)
def adaptive_lfc(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    used = settings.pick(*[k for k in SETTINGS if k != "case3"])
    # echoed from the settings the simulations read (s["w0"], s["load"] above)
    out.value("S6.4.2/w0", settings.w0, note="initial weights w1 = w2 used",
              basis="input")
    out.value("S6.4.2/load", settings.load, note="load step used (p.u. MW) in the "
              "single-area cases", basis="input")
    results = {c: run_case(c, settings) for c in CASES}
    rows, shares = [], []
    for case, res in results.items():
        for run in ("proposed", "c1", "c2", "sum", "alpha2"):
            cells = [case.replace("case", "Case "), _label(res, run, settings)]
            for plant in SCALES:
                idx = res["runs"][(run, plant)]["idx"]
                for q in INDICES:
                    val = float("inf") if idx is None else idx[q]
                    if run in ("sum", "alpha2"):
                        cells.append({"value": None if idx is None else val})
                        continue
                    cid = f"T6.9/{case}/{_claim_row(run, res)}/{plant}/{q}"
                    out.value(cid, val, settings=used,
                              note="" if idx is not None else "the run diverged")
                    cells.append({"claim": cid})
            rows.append(cells)
        _text_claims(out, case, res, used)
        _figures(out, case, res, settings)
        shares.append((case, res))
    out.table("Table 6.9", "Performance indices (x 1e-6): Δf (Hz) for a 0.01 p.u. load step",
              ["Case", "Method", *[f"{p} {q}" for p in SCALES for q in INDICES]], rows,
              notes="Printed x 1e-6 (the claims carry the scale); regenerated and value cells "
                    "are raw (Hz^2 s, Hz^2 s^2). The fixed-sum and larger-alpha rows are not "
                    "printed. Candidate gains are those of numeric.lfc_comparison (origin in "
                    "the label).")
    out.artifact("Table 6.9", "regenerated")
    cand_rows = []
    for case, res in results.items():
        for n in res["names"]:
            g = res["gains"][n]
            cand_rows.append([case, f"{METHODS[n][0]} {METHODS[n][1]}", *[{"value": v}
                              for v in g.gains], g.origin, g.basis])
    out.table("S6.4.2 candidates", "Candidate controllers (not printed)",
              ["Case", "Candidate", "Kp", "Ki", "Kd", "origin", "basis"], cand_rows)
    _case3(out, settings)
    _baseline(out, shares)
    _law(out)
    return out


def _text_claims(out: StudyOutput, case: str, res: dict, used: dict) -> None:
    idx = {r: res["runs"][(r, "nominal")]["idx"] for r in RUNS}
    least = all(
        res["runs"][("proposed", p)]["idx"] is not None
        and all(res["runs"][(c, p)]["idx"] is not None
                and res["runs"][("proposed", p)]["idx"][q] <= res["runs"][(c, p)]["idx"][q]
                for c in ("c1", "c2") for q in INDICES)
        for p in SCALES)
    out.value(f"C6.9/{case}/proposed-least", "true" if least else "false", settings=used,
              note="the proposed row has the least ISE and ITSE of its case in every column")
    w = res["runs"][("proposed", "nominal")]["w"][:, -1]
    if case == "case1":
        ok = bool(w[1] < w[0])
        note = (f"final weights w1 (Tan) = {w[0]:.6g}, w2 (Saxena & Hote) = {w[1]:.6g}: "
                "less importance to [190] means w2 < w1")
    else:
        ok = bool(w[0] > 1.0 and w[1] < 1.0)
        note = (f"final weights w1 (Anwar & Pan) = {w[0]:.6g}, w2 (Padhan & Majhi) = "
                f"{w[1]:.6g}: 'enhances [59], decreases [208]' means w1 > 1 > w2")
    out.value(f"S6.4.2/{case}/weights", "true" if ok else "false", settings=used, note=note)
    del idx


def _figures(out: StudyOutput, case: str, res: dict, settings: Settings) -> None:
    t = res["t"]
    style = {"c1": ":", "c2": "-.", "sum": "--", "proposed": "-", "alpha2": "-"}

    def lines(plant, runs):  # the bounded runs
        return [series(t, res["runs"][(r, plant)]["df"], _label(res, r, settings), style[r])
                for r in runs if res["runs"][(r, plant)]["df"] is not None]

    f1, f2 = CASES[case]["figs"]
    resp = panel("(a) frequency deviation, nominal", "t (s)", "Δf (Hz)",
                 lines("nominal", ("c1", "c2", "sum", "proposed")))
    wser = []
    for run in ("proposed", "alpha2"):
        w = res["runs"][(run, "nominal")]["w"]
        if not np.all(np.isfinite(w)):
            continue
        wser += [series(t, w[k], f"w{k + 1} {METHODS[n][0]} ({_label(res, run, settings)})",
                        "-" if run == "proposed" else "--") for k, n in enumerate(res["names"])]
    wpanel = panel("(b) weights", "t (s)", "w", wser)
    n = case[-1]
    out.figure(f1, f"Time response and weight update pattern for Case {n}", [resp, wpanel],
               note="Candidates as in Table 6.9; the fixed sum is the adaptive run's start.")
    panels = [panel(f"({'ab'[i]}) {p} plant (x{SCALES[p]:g})", "t (s)", "Δf (Hz)",
                    lines(p, ("c1", "c2", "sum", "proposed")))
              for i, p in enumerate(("lower", "upper"))]
    out.figure(f2, f"Response under parametric uncertainty in Case {n}", panels)
    out.artifact(f1, "regenerated")
    out.artifact(f2, "regenerated")


def _baseline(out: StudyOutput, shares) -> None:
    def f(x):
        return "diverged" if x is None else f"{x * 1e6:.4g}"

    table = []
    for case, res in shares:
        for plant in SCALES:
            idx = {"c1": res["runs"][("c1", plant)]["idx"],
                   "c2": res["runs"][("c2", plant)]["idx"],
                   "sum": res["runs"][("sum", plant)]["idx"],
                   "proposed": res["runs"][("proposed", plant)]["idx"]}
            for q in INDICES:
                b = baseline_share(idx, ["c1", "c2"], q)
                share = "n/a" if b["share"] is None else f"{100 * b['share']:.1f} %"
                table.append([case, plant, f"{q} (x1e-6)", f(b["best"]), f(b["sum"]),
                              f(b["adaptive"]), share])
    moves = []
    for case, res in shares:
        dw = max(float(np.max(np.abs(res["runs"][("proposed", p)]["w"] - 1.0)))
                 for p in SCALES)
        moves.append(f"{case}: {dw:.3g}")
    em = content.em
    out.section(
        "Fixed-sum baseline: how much of the improvement is the sum",
        content.p("The adaptive run starts from w1 = w2 = 1, i.e. from the ", em("sum"),
                  " of the two candidates. Per case, plant and index: the best candidate alone, "
                  "that fixed sum (alpha = 0), the adaptive run, and ", em("share"),
                  " = (best - sum)/(best - adaptive), the part of the adaptive improvement over "
                  "the best candidate that the fixed sum already gives (100 %: all of it; above "
                  "100 %: the fixed sum is better than the adaptive run)."),
        content.table(["case", "plant", "index", "best candidate", "fixed sum", "adaptive",
                       "share"], table),
        content.p("Largest weight change of the adaptive run (alpha = 1), max over the run and "
                  "the three plants: " + "; ".join(moves) + ". With the implied learning rate "
                  "the adaptation hardly acts: the improvement over the candidates comes from "
                  "the fixed sum."),
    )


def _law(out: StudyOutput) -> None:
    lw = thesis_law("lfc")
    rows = [[v.label, v.claim, "holds" if v.holds else "does not hold", v.residual]
            for v in lw.compare()]
    out.table("S6.4.2 law", "The law (6.34)-(6.39) vs derive.adaptive.law",
              ["Equation", "Claim", "Verdict", "Residual"], rows,
              notes="derive.adaptive.thesis_law('lfc').compare(): computed verdicts.")
    p = lfc.nominal("nonreheat")
    sig = p.T_G * p.T_T * p.T_P
    printed = {"K": p.K_P / sig, "b0": p.K_P / (p.R * sig), "b1": p.T_G + p.T_T + p.T_P,
               "b2": p.T_G * p.T_T + p.T_G * p.T_P + p.T_T * p.T_P}
    num, den = lfc.loop_plant("nonreheat", p)
    num = np.asarray(num, float) / den[0]
    den = np.asarray(den, float) / den[0]
    true = {"K": num[-1], "b0": den[3], "b1": den[2], "b2": den[1]}
    rows = [[k, {"value": printed[k]}, {"value": true[k]}] for k in printed]
    out.table("S6.4.2 (6.35)", "(6.35)'s coefficients as printed vs the plant "
              "K/(s^3 + b2 s^2 + b1 s + b0) (nominal Case 1 data)",
              ["Coefficient", "(6.35) as printed", "numeric.lfc.loop_plant (monic)"], rows,
              notes="(6.35) drops the 1/σ normalisation of b1, b2 and the 1/σ term of b0 "
                    "(ERRATA); K agrees.")


# ------------------------------------------------------------------------------- Case 3
CASE3 = ("anwar_pan", "padhan_majhi")


@functools.lru_cache(maxsize=2)
def _run_case3(key: str, gkey: tuple) -> dict:
    s = Settings.from_key(key)
    c3 = dict(s["case3"])
    hor, dt = float(s["horizon"]), float(s["dt"])
    t = np.linspace(0.0, hor, int(round(hor / dt)) + 1)
    base = lfc.nominal("two_area")
    areas = tuple(a.replace(B=float(c3["B"])) for a in base.areas)
    params = lfc.MultiArea(areas, ((0, 1, float(c3["T12"])),))
    if c3["derivative"] != "ideal":
        raise ValueError(f"case3 derivative {c3['derivative']!r} is not supported")
    cands = [PID(*g) for _, g in gkey]
    w0, al = float(s["w0"]), float(s["alpha"])
    w_of = {"c1": (1.0, 0.0), "c2": (0.0, 1.0), "sum": (w0, w0), "proposed": (w0, w0),
            "alpha2": (w0, w0)}
    a_of = {"c1": 0.0, "c2": 0.0, "sum": 0.0, "proposed": al,
            "alpha2": float(s["alpha_sensitivity"])}
    res = simulate_adaptive_lfc(params, cands, t, feedback=c3["feedback"], load=c3["load"],
                                t_load=c3["t_load"], alpha=np.array([a_of[r] for r in RUNS]),
                                w0=np.array([w_of[r] for r in RUNS]), eps=float(s["eps"]))
    out = {"t": t, "names": CASE3, "runs": {}, "outputs": res.settings["outputs"]}
    for b, r in enumerate(RUNS):
        y = res.y[b]  # rows ACE1, ACE2, df1, df2, ...: the rule looks at every output
        idx = indices(t, {1: y[2], 2: y[3]}, bound=s.divergence_bound, of=y, names=INDICES)
        ok = idx is not None
        out["runs"][r] = {"df": (y[2], y[3]) if ok else None, "ptie": y[4] if ok else None,
                          "w": res.w[b], "idx": idx, "discarded": int(res.discarded[b])}
    return out


def run_case3(settings: Settings, gains=None) -> dict:
    """Every run of Case 3: ``runs[run]`` (``run`` in :data:`RUNS`) with ``df`` (Δf1, Δf2 in
    Hz; None if diverged), ``ptie`` (ΔP_tie,1), ``w`` [2, nt], ``idx[area]`` (ISE, ITSE of that
    area's Δf).  ``gains``: ``{method: GainSet}`` (default
    :func:`numeric.lfc_comparison.comparison_gains` ``("nonreheat")``, the single-area sets
    used in both areas)."""
    gains = comparison_gains("nonreheat") if gains is None else gains
    gkey = tuple((n, tuple(gains[n].gains)) for n in CASE3)
    out = dict(_run_case3(Settings.of(settings).key(), gkey))
    out["gains"] = {n: gains[n] for n in CASE3}
    return out


def _case3(out: StudyOutput, settings: Settings, gains=None) -> None:
    """Figure 6.20 (Δf1, Δf2, ΔP_tie,1, weights) and the table of Case 3 indices."""
    settings = Settings.of(settings)
    res = run_case3(settings, gains)
    t = res["t"]
    style = {"c1": ":", "c2": "-.", "sum": "--", "proposed": "-", "alpha2": "-"}

    def label(r):
        if r in ("c1", "c2"):
            n = res["names"][0 if r == "c1" else 1]
            return f"{METHODS[n][0]} {METHODS[n][1]} ({res['gains'][n].origin})"
        return _label(res, r, settings)

    def response(title, ylabel, pick_y):  # the bounded runs
        return panel(title, "t (s)", ylabel, [
            series(t, pick_y(res["runs"][r]), label(r), style[r])
            for r in ("c1", "c2", "sum", "proposed") if res["runs"][r]["df"] is not None])

    wser = []
    for r in ("proposed", "alpha2"):
        w = res["runs"][r]["w"]
        if not np.all(np.isfinite(w)):
            continue
        wser += [series(t, w[k], f"w{k + 1} {METHODS[n][0]} ({label(r)})",
                        "-" if r == "proposed" else "--") for k, n in enumerate(res["names"])]
    panels = [response("(a) Δf1", "Δf1 (Hz)", lambda run: run["df"][0]),
              response("(b) Δf2", "Δf2 (Hz)", lambda run: run["df"][1]),
              response("(c) tie-line power", "ΔP_tie,1 (p.u.)", lambda run: run["ptie"]),
              panel("(d) weights", "t (s)", "w", wser)]
    c3 = settings.case3
    out.figure("Figure 6.20", "Time response for Case 3", panels, layout=[2, 2],
               note=(f"Two areas, B = {c3['B']:g}, 2 pi T12 = {2 * np.pi * c3['T12']:.4g}; "
                     f"{c3['load']:g} p.u. load in area 1 at t = {c3['t_load']:g} s; "
                     "candidates on each ACE, global weights, cost over both areas' Δf; the "
                     "fixed sum (alpha = 0) is the adaptive run's start."))
    out.artifact("Figure 6.20", "regenerated")
    rows = []
    for r in ("proposed", "sum", "c1", "c2", "alpha2"):
        run = res["runs"][r]
        cells = [label(r)]
        for area in (1, 2):
            for q in INDICES:
                cells.append({"value": None if run["idx"] is None else run["idx"][area][q]})
        cells += [{"value": float(run["w"][k, -1])} for k in range(2)]
        rows.append(cells)
    wp = res["runs"]["proposed"]["w"][:, -1]
    out.table("S6.4.2 Case 3", "Case 3 (two areas): indices of each area's Δf (Hz) over "
              f"{settings.horizon:g} s and the final weights (not printed)",
              ["Method", *[f"area {a} {q}" for a in (1, 2) for q in INDICES],
               "final w1", "final w2"], rows,
              notes="The thesis prints no numbers for Case 3 (text only: 'follows [59] and "
                    "less weightage is given to [208]'), so these are computed values, not "
                    f"claims. Adaptive run (alpha = {settings.alpha:g}): final "
                    f"w1 ([59]) = {wp[0]:.6g}, w2 ([208]) = {wp[1]:.6g} "
                    f"({'w1 > w2' if wp[0] > wp[1] else 'w1 <= w2'}). Raw units (Hz^2 s, "
                    "Hz^2 s^2); candidate gains from numeric.lfc_comparison (origin in the "
                    "label).")
