"""Chapter 4 regenerated: the adaptive control policy on Examples 1 and 2 (Tables 4.1, 4.2,
Figures 4.3, 4.4, 4.6, 4.7).

Reads like Section 4.3:

1. **Plants** (4.15) flexible robotic arm ``(s + 500)/(s (s + 0.0325)(s^2 + 2.57 s + 6.667))`` and
   (4.37) DC servo ``0.042/(2.424e-8 s^3 + 1.755e-4 s^2 + 1.764e-3 s)``.
2. **Candidate controllers** (not printed; reconstructed as the text describes, every choice a
   recorded setting): C1 "LQR-PID" by :func:`numeric.qrawcp.design` (the thesis's (4.20) cannot
   place five poles with three gains, ERRATA; QRAWCP is the project's LQR-to-PID matching; for
   Example 1 it is designed on the all-pole part ``500/den`` because QRAWCP needs an all-pole
   plant), C2 "SBL-PID/PI" as a point of the stable (Kp, Ki) region of
   :func:`numeric.sbl.stable_region` (the centroid of its stable grid points, scaled), C3
   (Example 2) Ziegler-Nichols' ultimate-gain rule :func:`numeric.tuning.evaluate` ``zn2``
   with the exact ultimate gain and period of the third-order servo (Routh: ``Ku = a2 a1/(a3 b0)``,
   ``wu = sqrt(a1/a3)``).
3. **Adaptive runs** with :func:`numeric.adaptive.simulate_adaptive` (the ERRATA rule
   ``g_n = u_n (d e_inst/dt)/(di/dt)``, ``w_n <- w_n - alpha g_n``, alpha = 1, all initial
   weights 1, output derivatives from the state-space model, regularised division), the
   **fixed-sum baseline** (alpha = 0: the sum of the candidates, the adaptive run's starting
   controller) and each candidate alone (one candidate, alpha = 0: the same simulator, a
   continuous loop with the weights held over a sample).
   Not printed, as an extra row and trace: the **modified policy of Section 4.4**
   (``policy="modified"``: median-filtered gradient, (4.60) read with damping, weight guard) with
   the readings of ``reports/studies/ch5_modified.py`` (alpha = 0.1, window 5, epsilon 0.9,
   damping 0.9, guard [0.5, 1.5]); the guard box is checked frozen-weight stable here with the
   closed-loop oracle :func:`numeric.simulate.closed_loop_tf`.  The baseline section says which
   of raw / modified, guarded / unguarded keeps each example bounded.
4. **Indices** (2.32) by :func:`numeric.indices.performance_indices` against a unit step.

Our own code is only the assembly (candidate choice, tables, figures, the baseline comparison).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from numeric import qrawcp, sbl, tuning
from numeric.adaptive import AdaptiveResult, simulate_adaptive
from numeric.indices import baseline_share
from numeric.simulate import PID, closed_loop_tf
from reports import content
from reports.kit import INDICES, claim, divergence_bound, indices, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch4"

#: (4.15) flexible robotic arm: zero, pole 0.0325, quadratic s^2 + 2.57 s + 6.667.
EX1_NUM = [1.0, 500.0]
EX1_DEN = np.polymul(np.polymul([1.0, 0.0], [1.0, 0.0325]), [1.0, 2.57, 6.667]).tolist()
#: (4.37) DC servo (Feedback PMS manual).
EX2_NUM = [0.042]
EX2_DEN = [2.424e-8, 1.755e-4, 0.001764, 0.0]

def plant_data(ex1=(EX1_NUM, EX1_DEN), ex2=(EX2_NUM, EX2_DEN)) -> dict:
    """The printed plant data (4.15), (4.37) read back from the coefficient lists the designs and
    simulations use (claim id -> value): the echo checks what is simulated, not a second copy.

    (4.15): the zero from the numerator ``s + z``; the pole ``p`` and the quadratic
    ``s^2 + a1 s + a0`` from the roots of ``s (s + p)(s^2 + a1 s + a0)``.  (4.37): the
    coefficients as they stand.
    """
    num1, den1 = (np.asarray(x, dtype=float) for x in ex1)
    zero = num1[1] / num1[0]
    roots = np.roots(den1)
    real = [r.real for r in roots if abs(r.imag) < 1e-12 and abs(r) > 1e-12]
    pair = [r for r in roots if abs(r.imag) >= 1e-12]
    if len(real) != 1 or len(pair) != 2 or np.abs(roots).min() > 1e-12:
        raise ValueError("(4.15) is s (s + p)(s^2 + a1 s + a0): one zero, one real, one pair")
    quad = np.real(np.poly(pair)) * den1[0]
    num2, den2 = ex2
    return {
        "E4.15/zero": float(zero), "E4.15/pole": float(-real[0]),
        "E4.15/a1": float(quad[1]), "E4.15/a0": float(quad[2]),
        "E4.37/b0": float(num2[0]), "E4.37/a3": float(den2[0]), "E4.37/a2": float(den2[1]),
        "E4.37/a1": float(den2[2]),
    }


#: label of the extra (not printed) row / trace of the modified policy.
MODIFIED_LABEL = "Modified policy (4.4), not printed"
#: extra rows of Tables 4.1, 4.2 after the printed ones, in order (the fixed sum stays last).
EXTRA_ROWS = ("modified", "sum")
#: a run counts as bounded if finite with max |y| below this (the reference is 1; the
#: candidates and the fixed sum overshoot to < 2).
Y_BOUND = 10.0

EX = {
    "ex1": {"table": "Table 4.1", "rows": ("proposed", "LQR", "SBL"),
            "labels": {"proposed": "Proposed (adaptive)", "LQR": "LQR-PID", "SBL": "SBL-PID",
                       "modified": MODIFIED_LABEL, "sum": "Fixed sum (alpha = 0)"},
            "figs": ("Figure 4.3", "Figure 4.4")},
    "ex2": {"table": "Table 4.2", "rows": ("proposed", "LQR", "SBL", "ZN"),
            "labels": {"proposed": "Proposed (adaptive)", "LQR": "LQR-PID", "SBL": "SBL-PI",
                       "ZN": "ZNPID", "modified": MODIFIED_LABEL, "sum": "Fixed sum (alpha = 0)"},
            "figs": ("Figure 4.6", "Figure 4.7")},
}

SETTINGS = {
    "alpha": setting(1.0, "not printed; ERRATA: implied alpha = 1 (0 < alpha < 1 is stated, "
                          "no value)"),
    "w0": setting(1.0, "ERRATA: implied initial weights 1 (the start is the fixed sum)"),
    "eps": setting(1e-6, "regularised division x y/(y^2 + eps^2) of the ratio of rates (ERRATA)"),
    "divergence_bound": divergence_bound(
        1e6, "a run whose error is non-finite or beyond 1e6 at some sample diverged: its indices "
             "are unbounded (inf in Tables 4.1, 4.2)"),
    "ex1_dt": setting(1e-3, "ERRATA: one update per 1 ms sample"),
    "ex1_horizon": setting(20.0, "not printed; the candidates settle within 20 s"),
    "ex1_N": setting(100.0, "derivative filter N of every candidate (not printed)"),
    "ex1_lqr_q": setting([1.0, 1.0, 1.0, 1.0], "Q, R of the LQR not printed: Q = I, R = 1"),
    "ex1_lqr_rule": setting("dominant:2", "compensating pole at 2 x the dominant LQR real part "
                                          "(the s3 rule gives an unstable loop here)"),
    "ex1_lqr_plant": setting("500/den", "QRAWCP needs an all-pole plant: the zero s + 500 is "
                                        "replaced by its static gain 500 for the design only"),
    "ex1_sbl_kd": setting(0.0, "SBL-PID of [57]: Kd not printed; Kd = 0 (with Kd = Kd of C1 the "
                               "fixed sum of the two candidates is unstable)"),
    "ex1_sbl_scale": setting(1.0, "the chosen SBL point is not printed: the centroid of the "
                                  "stable (Kp, Ki) grid points (sbl_point)"),
    "ex2_dt": setting(1e-4, "0.1 ms: with 1 ms samples the alpha = 1 update diverges on this "
                            "plant (pole at -7230 rad/s, ZN crossover near 270 rad/s)"),
    "ex2_horizon": setting(0.5, "not printed; the candidates settle within 0.5 s"),
    "ex2_N": setting(1e4, "derivative filter N (not printed; 1e4 keeps ZN's derivative action "
                          "at its 270 rad/s crossover)"),
    "ex2_lqr_q": setting([1e11, 1.0, 1.0], "Q not printed: q1 = 1e11 (b0/a3 = 1.7e6 makes "
                                           "Q = I give Kp ~ 1e-6); R = 1"),
    "ex2_lqr_rule": setting("dominant:5", "compensating pole at 5 x the dominant LQR real part"),
    "ex2_sbl_scale": setting(0.5, "SBL-PI (Kd = 0), chosen point not printed: half the centroid "
                                  "of the stable region, so the sum of the three stays stable"),
    "ex2_zn": setting("zn2", "ZN ultimate-gain rule (classical) with the exact Ku, Tu"),
    # the modified policy of Section 4.4 (extra row, not printed): ch5_modified's readings
    "modified_alpha": setting(0.1, "(4.58) needs 0 < alpha < 1, value not printed: 0.1 (as "
                                   "reports/studies/ch5_modified.py)"),
    "modified_median_window": setting(5, "median-filter window not printed (ERRATA): 5 samples "
                                         "(as ch5_modified)"),
    "modified_flat_eps": setting(0.9, "the printed 'lambda = 0.9' (5.5.3) read as the epsilon of "
                                      "(4.60) (as ch5_modified)"),
    "modified_damping": setting(0.9, "(4.60) as printed never decays (ERRATA): damping 0.9 makes "
                                     "it decay (as ch5_modified)"),
    "modified_clip": setting([0.5, 1.5], "ch5_modified's weight guard [0.5, 1.5]^k (ERRATA: the "
                                         "modified policy needs one); checked here: every "
                                         "frozen-weight loop on an 11^k grid of the box is "
                                         "stable for both examples (baseline section)"),
}


def _pid(g, N):
    return PID(float(g[0]), float(g[1]), float(g[2]), N=float(N))


def sbl_point(num, den, kd, scale):
    """``scale`` x the centroid of the stable grid points of the SBL (Kp, Ki) region at ``kd``
    (right-half-plane root count 0); if that point is not stabilising (a non-convex region), the
    stable grid point nearest to it (scaled)."""
    reg = sbl.stable_region(num, den, kd=kd)
    kk, ii = np.meshgrid(reg.kp_axis, reg.ki_axis)
    ok = reg.rhp == 0
    pts = np.stack([kk[ok], ii[ok]], axis=1)
    c = pts.mean(axis=0)
    if not sbl.is_stabilising(num, den, c[0], c[1], kd):
        scl = np.ptp(pts, axis=0) + 1e-300
        c = pts[np.argmin(np.sum(((pts - c) / scl) ** 2, axis=1))]
    return float(scale * c[0]), float(scale * c[1])


@functools.lru_cache(maxsize=4)
def _candidates(ex: str, key: str) -> dict:
    s = Settings.from_key(key)
    if ex == "ex1":
        static = [float(np.polyval(EX1_NUM, 0.0))]  # the all-pole part (setting ex1_lqr_plant)
        d = qrawcp.design(static, EX1_DEN, q=s["ex1_lqr_q"], lam_rule=s["ex1_lqr_rule"])
        kp, ki = sbl_point(EX1_NUM, EX1_DEN, s["ex1_sbl_kd"], s["ex1_sbl_scale"])
        return {"LQR": (d.Kp, d.Ki, d.Kd), "SBL": (kp, ki, s["ex1_sbl_kd"]),
                "_lam": d.lam}
    d = qrawcp.design(EX2_NUM, EX2_DEN, q=s["ex2_lqr_q"], lam_rule=s["ex2_lqr_rule"])
    kp, ki = sbl_point(EX2_NUM, EX2_DEN, 0.0, s["ex2_sbl_scale"])
    a3, a2, a1 = EX2_DEN[:3]
    ku = a2 * a1 / (a3 * EX2_NUM[0])
    tu = 2 * np.pi / np.sqrt(a1 / a3)
    zn = tuning.evaluate(s["ex2_zn"], "PID", Kc=ku, Tc=tu)
    return {"LQR": (d.Kp, d.Ki, d.Kd), "SBL": (kp, ki, 0.0),
            "ZN": (zn["Kp"], zn["Ki"], zn["Kd"]), "_lam": d.lam, "_Ku": ku, "_Tu": tu}


def run_example(ex: str, settings: Settings) -> dict:
    """Candidates, each alone, the fixed sum and the adaptive run of example ``ex``."""
    s = Settings.of(settings)
    cands = _candidates(ex, s.key())
    num, den = (EX1_NUM, EX1_DEN) if ex == "ex1" else (EX2_NUM, EX2_DEN)
    dt, hor, N = s[f"{ex}_dt"], s[f"{ex}_horizon"], s[f"{ex}_N"]
    t = np.linspace(0.0, hor, int(round(hor / dt)) + 1)
    names = [n for n in EX[ex]["rows"] if n != "proposed"]
    pids = [_pid(cands[n], N) for n in names]
    runs = {}
    for n, p in zip(names, pids, strict=True):
        runs[n] = simulate_adaptive((num, den), [p], t, alpha=0.0)
    runs["sum"] = simulate_adaptive((num, den), pids, t, alpha=0.0, w0=s["w0"])
    runs["proposed"] = simulate_adaptive((num, den), pids, t, alpha=s["alpha"], w0=s["w0"],
                                         eps=s["eps"])
    variants = _modified_runs((num, den), pids, t, s)
    variants["raw"] = runs["proposed"]
    runs["modified"] = variants["mod_guard"]
    idx = {n: indices(t, r.e[0], bound=s.divergence_bound) for n, r in runs.items()}
    return {"t": t, "cands": cands, "names": names, "runs": runs, "idx": idx,
            "variants": variants, "bound": s.divergence_bound}


#: the boundedness comparison of the baseline section: key -> (role, policy, alpha setting,
#: guard); "alpha" = the study's alpha, "modified_alpha" = the modified policy's.
VARIANTS = {
    "raw": (" (the proposed row)", "raw", "alpha", False),
    "raw_guard": ("", "raw", "alpha", True),
    "mod_noguard": ("", "modified", "modified_alpha", False),
    "mod_noguard_a1": ("", "modified", "alpha", False),
    "mod_guard": (" (the modified row)", "modified", "modified_alpha", True),
    "mod_guard_a1": ("", "modified", "alpha", True),
}


def variant_label(key: str, s: Settings) -> str:
    """``"<policy>, alpha = <a>, guard|no guard<role>"`` of a :data:`VARIANTS` key (settings
    values ``s``)."""
    role, pol, a, guard = VARIANTS[key]
    return f"{pol}, alpha = {s[a]:g}, {'guard' if guard else 'no guard'}{role}"


def modified_description(s: Settings) -> str:
    """The modified policy's settings in words (settings values ``s``)."""
    lo, hi = s["modified_clip"]
    return (f"alpha {s['modified_alpha']:g}, median window {s['modified_median_window']}, "
            f"epsilon {s['modified_flat_eps']:g}, damping {s['modified_damping']:g}, weight "
            f"guard [{lo:g}, {hi:g}]")


def _case(r: AdaptiveResult, b: int) -> AdaptiveResult:
    sl = slice(b, b + 1)
    return AdaptiveResult(t=r.t, y=r.y[sl], i=r.i[sl], p=r.p[sl], e=r.e[sl], u=r.u[sl],
                          w=r.w[sl], discarded=r.discarded[sl], diverged_at=r.diverged_at[sl],
                          settings=r.settings)


def _modified_runs(plant, pids, t, s: Settings) -> dict:
    """The :data:`VARIANTS` other than ``raw`` (three calls: a guard and a policy cannot be
    batched, the learning rates can)."""
    mod = dict(policy="modified", median_window=s["modified_median_window"],
               flat_eps=s["modified_flat_eps"], damping=s["modified_damping"])
    guard = tuple(s["modified_clip"])
    out = {}
    for keys, kw in ((("raw_guard",), dict(policy="raw", clip=guard)),
                     (("mod_noguard", "mod_noguard_a1"), dict(mod, clip=None)),
                     (("mod_guard", "mod_guard_a1"), dict(mod, clip=guard))):
        alpha = np.array([s[VARIANTS[k][2]] for k in keys], dtype=float)
        r = simulate_adaptive(plant, pids, t, alpha=alpha, w0=s["w0"], eps=s["eps"], **kw)
        out.update({k: _case(r, b) for b, k in enumerate(keys)})
    return out


def bounded(r: AdaptiveResult, bound: float = Y_BOUND) -> dict:
    """Boundedness of a (one-case) run: ``ok`` (finite and max |y| < ``bound``), ``max_y`` (over
    the finite samples), ``t_div`` (first time |y| >= bound or y non-finite, None if none) and
    the weight range ``w_min``, ``w_max`` (finite samples), the final weights ``w_end`` and the
    final error ``e_end``."""
    y = r.y[0]
    bad = ~np.isfinite(y) | (np.abs(np.where(np.isfinite(y), y, 0.0)) >= bound)
    fin = np.isfinite(y)
    w = r.w[0]
    wf = w[np.isfinite(w)]
    return {"ok": not bool(bad.any()),
            "max_y": float(np.max(np.abs(y[fin]))) if fin.any() else math.inf,
            "t_div": float(r.t[np.argmax(bad)]) if bad.any() else None,
            "w_min": float(wf.min()) if wf.size else math.nan,
            "w_max": float(wf.max()) if wf.size else math.nan,
            "w_end": [float(v) for v in w[:, -1]], "e_end": float(r.e[0, -1])}


def guard_box_max_re(ex: str, settings: Settings, n: int = 11) -> float:
    """Largest real part of the closed-loop poles (:func:`numeric.simulate.closed_loop_tf`, the
    polynomial oracle) over the frozen-weight loops ``sum_n w_n C_n`` with every ``w_n`` on an
    ``n``-point grid of the guard ``modified_clip`` (the candidates share N, so the mix is one
    PID with the weighted gains).  Negative: every frozen loop in the box is stable."""
    s = Settings.of(settings)
    cands = _candidates(ex, s.key())
    num, den = (EX1_NUM, EX1_DEN) if ex == "ex1" else (EX2_NUM, EX2_DEN)
    G = np.array([cands[n] for n in EX[ex]["rows"] if n != "proposed"], dtype=float)
    lo, hi = s["modified_clip"]
    axes = np.meshgrid(*[np.linspace(lo, hi, n)] * G.shape[0], indexing="ij")
    W = np.stack([a.ravel() for a in axes], axis=1)
    worst = -math.inf
    for g in W @ G:
        poles = closed_loop_tf(num, den, _pid(g, s[f"{ex}_N"]))[0].poles()
        worst = max(worst, float(np.max(poles.real)))
    return worst


def _used(ex: str) -> list[str]:
    common = ["alpha", "w0", "eps", "divergence_bound"]
    return common + sorted(k for k in SETTINGS if k.startswith(ex + "_"))


def _fmt(x) -> str:
    return "diverged" if x is None else f"{x:.4g}"


@study(CHAPTER, "examples", title="4.3 Illustrative examples (adaptive policy)",
       settings=SETTINGS)
def illustrative_examples(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    for cid, v in plant_data().items():
        out.value(cid, v, basis="input",
                  note="printed plant data, read back from the plant the study simulates")
    baseline_rows = []
    for ex, spec in EX.items():
        res = run_example(ex, settings)
        used = settings.pick(*_used(ex))
        idx = res["idx"]
        tab = "T4.1" if ex == "ex1" else "T4.2"
        rows = []
        for row in spec["rows"] + EXTRA_ROWS:
            cells = [spec["labels"][row]]
            for q in INDICES:
                val = None if idx[row] is None else idx[row][q]
                if row in EXTRA_ROWS:  # not printed: no claim
                    cells.append({"value": val})
                    continue
                cid = f"{tab}/{ex}/{row}/ref/{q}"
                note = ("" if val is not None else "the adaptive run diverged (weights "
                        "non-finite): the index is unbounded")
                # a diverged run is a computed result (an unbounded index), not missing data
                out.value(cid, math.inf if val is None else val, settings=used, note=note)
                cells.append(claim(cid))
            rows.append(cells)
        out.table(spec["table"], f"Performance indices for example {ex[-1]} (unit step; "
                  "extra rows, not printed: the modified policy of 4.4 and, last, the fixed-sum "
                  "baseline)",
                  ["Method", *INDICES], rows,
                  notes="Candidates reconstructed (settings); indices (2.32) over the horizon; "
                        f"modified policy: {modified_description(settings)} (settings modified_*); "
                        "'diverged' = unbounded.")
        out.artifact(spec["table"], "regenerated")
        # the qualitative claim of the text: the proposed policy has the least value of all four
        ok = idx["proposed"] is not None and all(
            idx[n] is not None and idx["proposed"][q] <= idx[n][q]
            for n in res["names"] for q in INDICES)
        out.value(f"C4/{ex}/proposed-least", "true" if ok else "false", settings=used)
        # candidate gains (regenerated, not printed)
        gains = [[spec["labels"][n], *[{"value": g} for g in res["cands"][n]]]
                 for n in res["names"]]
        out.table(f"{spec['table']} candidates", f"Reconstructed candidate controllers, "
                  f"example {ex[-1]} (not printed)", ["Candidate", "Kp", "Ki", "Kd"], gains)
        _figures(out, ex, spec, res)
        baseline_rows.append((ex, res, guard_box_max_re(ex, settings)))
    _baseline_section(out, baseline_rows, settings)
    return out


def _figures(out: StudyOutput, ex: str, spec: dict, res: dict) -> None:
    t, runs = res["t"], res["runs"]
    order = list(res["names"]) + ["sum", "proposed", "modified"]
    style = {"sum": "--", "proposed": "-", "modified": "-."}

    def lines(sig):  # the finite runs
        return [series(t, sig(runs[n]), spec["labels"][n], style.get(n, ":")) for n in order
                if np.all(np.isfinite(sig(runs[n])))]

    out_panel = panel("output", "t (s)", "theta_y", [
        series([0.0, float(t[-1])], [1.0, 1.0], "reference", "k-"), *lines(lambda r: r.y[0])])
    out.figure(spec["figs"][0], f"Output response for example {ex[-1]}", [out_panel],
               note="Reconstructed candidates; diverged runs are omitted; dash-dot: the "
                    "modified policy of 4.4 (not printed).")
    ctl = panel("(a) control signal i(t)", "t (s)", "i", lines(lambda r: r.i[0]))
    wser = []
    for key, tag, sty in (("proposed", "", "-"), ("modified", ", modified (4.4)", "-.")):
        w = runs[key].w[0]
        if res["idx"][key] is None or not np.all(np.isfinite(w)):  # diverged: omitted
            continue
        wser += [series(t, w[kk], f"w{kk + 1} ({spec['labels'][n]}){tag}", sty)
                 for kk, n in enumerate(res["names"])]
    wpanel = panel("(b) weights", "t (s)", "w", wser)
    out.figure(spec["figs"][1], f"Control signal and weight response for example {ex[-1]}",
               [ctl, wpanel], note="Diverged runs are omitted; dash-dot: the modified policy of "
                                   "4.4 (not printed).")
    for f in spec["figs"]:
        out.artifact(f, "regenerated")


def _baseline_section(out: StudyOutput, rows, s: Settings) -> None:
    em = content.em
    table = []
    for ex, res, _ in rows:
        for q in INDICES:
            b = baseline_share(res["idx"], res["names"], q)
            share = "n/a" if b["share"] is None else f"{100 * b['share']:.0f} %"
            m = res["idx"]["modified"]
            table.append([ex, q, _fmt(b["best"]), _fmt(b["sum"]), _fmt(b["adaptive"]), share,
                          _fmt(None if m is None else m[q])])
    out.section(
        "Fixed-sum baseline: how much of the improvement is the sum",
        content.p("The adaptive run starts from all weights 1, i.e. from the ", em("sum"),
                  " of the candidates. The table shows, per index, the best single candidate, "
                  "that fixed sum (alpha = 0) and the adaptive run; ", em("share"),
                  " = (best - sum)/(best - adaptive) is the part of the adaptive improvement the "
                  "fixed sum already gives (above 1: the fixed sum is better than the adaptive "
                  "run). The last column is the modified policy of 4.4 (not printed; "
                  f"{modified_description(s)})."),
        content.table(["example", "index", "best candidate", "fixed sum", "adaptive", "share",
                       "modified (4.4)"], table),
        *_boundedness(rows, s),
    )


def boundedness(res: dict) -> dict:
    """:func:`bounded` and the ISE of every :data:`VARIANTS` run of one example."""
    t = res["t"]
    out = {}
    for k, r in res["variants"].items():
        b = bounded(r)
        ix = indices(t, r.e[0], bound=res["bound"]) if b["ok"] else None
        out[k] = {**b, "ISE": None if ix is None else ix["ISE"]}
    return out


def _weights(w) -> str:
    return ", ".join("diverged" if not math.isfinite(v) or abs(v) > 1e6 else f"{v:.3g}"
                     for v in w)


def _verdict(bd: dict, fs_ise, s: Settings) -> str:
    """One sentence: does the modified policy alone, or the guard, keep the run bounded?"""
    def tell(k):
        b = bd[k]
        return ("bounded" if b["ok"] else
                f"unbounded (from t = {b['t_div']:.4g} s, max |y| {b['max_y']:.3g})")
    raw, mod = tell("raw"), tell("mod_noguard")
    guarded = [k for k in VARIANTS if VARIANTS[k][3]]
    g_ok = all(bd[k]["ok"] for k in guarded)
    m = bd["mod_guard"]
    return (f"the raw run (alpha = {s['alpha']:g}) is {raw}; the modified policy alone "
            f"(alpha = {s['modified_alpha']:g}, no guard) is {mod}; with the guard every run is "
            f"{'bounded' if g_ok else 'NOT bounded'} (the modified row: max |y| "
            f"{m['max_y']:.4g}, ISE {_fmt(m['ISE'])}{_rel(m['ISE'], fs_ise)}, final weights "
            f"{_weights(m['w_end'])}).")


def _rel(x, ref) -> str:
    if x is None or ref is None:
        return ""
    return f" = {100 * (x / ref - 1):+.0f} % against the fixed sum's {ref:.4g}"


def _boundedness(rows, s: Settings) -> list[dict]:
    table, verdicts = [], []
    for ex, res, box in rows:
        bd = boundedness(res)
        fs = None if res["idx"]["sum"] is None else res["idx"]["sum"]["ISE"]
        for k in VARIANTS:
            b, label = bd[k], variant_label(k, s)
            td = "-" if b["t_div"] is None else f"{b['t_div']:.4g}"
            table.append([ex, label, "yes" if b["ok"] else "no", f"{b['max_y']:.4g}", td,
                          f"{b['w_min']:.3g} .. {b['w_max']:.3g}", _weights(b["w_end"]),
                          _weights([b["e_end"]]), _fmt(b["ISE"])])
        verdicts.append(
            f"{ex}: {_verdict(bd, fs, s)} Frozen-weight loops over the guard box: max "
            f"Re(pole) = {box:.4g} ({'all stable' if box < 0 else 'NOT all stable'}).")
    return [
        content.p(content.strong("Does the modified policy or the guard keep the runs bounded?"),
                  f" Bounded = finite with max |y| < {Y_BOUND:g} over the whole horizon "
                  f"(modified policy: {modified_description(s)}; the guard on every weight)."),
        content.table(["example", "run", "bounded", "max |y|", "unbounded from t (s)",
                       "weights min .. max", "final weights", "final e", "ISE"], table),
        content.ul(*verdicts),
    ]
