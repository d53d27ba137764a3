"""Section 5.5.2 regenerated: the adaptive policy for the CIPS (Tables 5.12-5.15, Figures
5.24-5.31, 5.33-5.36).

Reads like the section:

1. **Candidates** (5.5.2.2): LQR-PID [1] (gains quoted from [1], whose Q, R are not given) and
   SBL-PID [2] (a point picked in the nominal stable regions of Figure 5.22, (5.131)-(5.146)).
   Both are inputs (``reports.cips_loops.GAINS``); the study checks the SBL pick against the nominal
   regions of :func:`numeric.sbl.is_stabilising` and the coupled loop of each candidate (and of
   their sum) by :func:`numeric.cips.closed_loop_poles`.  The SBL boundary formulas
   (5.137)/(5.138)/(5.145)/(5.146) are re-derived with SymPy from (5.133)/(5.141).
2. **Adaptive runs** (5.5.2.3): ``i = w1 u1 + w2 u2`` (5.151) where, as the text of 5.5.2.4 reads
   ("more weight to w1 ... to resemble LQR-PID[1]"), **candidate n is the whole two-loop
   controller of design n**: ``u_n = C2^n[e_θ] - C1^n[e_x]`` (n = 1 LQR-PID, n = 2 SBL-PID).  The
   update is the ERRATA rule ``g_n = u_n (d e_inst/dt)/(di/dt)``, ``e_inst = θ^2 + x^2`` (5.152)
   (the factor 2 of (5.160)), ``w_n <- w_n - alpha g_n``, alpha = 1, w = (1, 1), one update per
   1 ms sample, derivatives from the state-space model, regularised division -
   :func:`numeric.adaptive.simulate_adaptive_cips_designs` (whole designs as the candidates;
   ``simulate_adaptive_cips`` mixes the two *loops* instead, which is not the section's
   reading).  The **fixed-sum baseline** (alpha = 0,
   w = (1, 1): one two-loop PID with the summed gains) and each candidate alone (w = (1, 0),
   (0, 1), alpha = 0) run through the same simulator (a continuous loop, the weights held
   over a sample).  The raw policy is
   **rounding-sensitive**: whether a run diverges, and the index of a bounded one, change when
   θ(0) moves by 1e-12 rad.  Its cells are therefore statistics over an ensemble (setting
   ``ensemble``: θ(0) + k·1e-12 rad, k = -K..K, times the noise seeds; one batch, so the same
   settings give the same bits): the fraction of runs that diverge and the median / min / max
   of the index over the bounded runs (regenerated value: the median; inf only when every run
   diverges), :func:`run_ensemble`, :func:`ensemble_stats`.  The fixed loops (alpha = 0) are
   checked to be insensitive.  A weight-guarded run is shown beside the raw one.
3. **Cases** (5.5.2.4): no disturbance, seeded band-limited white noise at the plant input
   (statistics over several seeds; MATLAB's stream cannot be matched), input gain 0.5, 0.4, 2
   and an input delay of 0.02 s.  Exact linear plant (ERRATA), θ(0) = 0.1 rad, 10 s.
4. **Hardware** (5.5.2.5, Table 5.15, Figures 5.33-5.36): simulated counterparts on the same
   exact linear model from θ(0) = 0.2 rad (``numeric.adaptive`` steps linear models only), the
   manual pushes of Figure 5.35 as input pulses - simulations, not measurements.

Our own code is only the assembly: the per-design grouping of the candidates' output rows, the
case grid, statistics over seeds and perturbations, tables, figures and the baseline comparison.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import sympy

from derive import sbl as dsbl
from numeric import cips, ensemble
from numeric.adaptive import (
    AdaptiveResult,
    band_limited_white_noise,
    simulate_adaptive_cips_designs,
)
from numeric.indices import fixed_sum_share
from numeric.sbl import is_stabilising
from reports import content
from reports.cips_loops import GAIN_NAMES, GAINS, INDICES, TABLE_5_1, pids
from reports.cips_loops import approx_coefficients as robust_approx
from reports.kit import divergence_bound, panel, regulation_indices, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"

CANDIDATES = ("LQR", "SBL")
CAND_LABELS = {"LQR": "LQR PID [1]", "SBL": "SBL PID [2]"}
#: run variants: the adaptive policy (raw, and weight-guarded), the fixed sum, each candidate.
VARIANTS = ("proposed", "guarded", "sum", "LQR", "SBL")
LABELS = {"proposed": "proposed (adaptive, raw)", "guarded": "proposed, weight-guarded",
          "sum": "fixed sum (alpha = 0)", "LQR": "LQR PID [1]", "SBL": "SBL PID [2]"}
STYLES = {"proposed": "-", "guarded": "-.", "sum": "--", "LQR": ":", "SBL": ":"}
#: the table columns of Tables 5.12-5.14 and the extra case of Figure 5.29.
CASES = ("nodist", "dist", "gain0.5", "gain2", "delay")
FIG_CASES = CASES[:3] + ("gain0.4",) + CASES[3:]
CASE_LABELS = {"nodist": "Without disturbance", "dist": "With disturbance",
               "gain0.5": "Decreasing gain 0.5", "gain0.4": "Decreasing gain 0.4",
               "gain2": "Increasing gain 2", "delay": "Input delay 0.02"}
TABLES = {"proposed": ("T5.12", "Table 5.12", "Integral performance indices for CIPS using "
                                              "proposed approach"),
          "LQR": ("T5.13", "Table 5.13", "Integral performance indices for CIPS using LQR PID[1] "
                                         "controller"),
          "SBL": ("T5.14", "Table 5.14", "Integral performance indices for CIPS using SBL PID[2] "
                                         "controller")}
FIGURES = {"nodist": ("Figure 5.24", "Time domain responses without disturbance"),
           "dist": ("Figure 5.26", "Time domain responses in presence of disturbance"),
           "gain0.5": ("Figure 5.28", "Time domain responses as input gain decreases to 0.5"),
           "gain0.4": ("Figure 5.29", "Time domain response as input gain decreases to 0.4"),
           "gain2": ("Figure 5.30", "Time domain responses as input gain increases to 2"),
           "delay": ("Figure 5.31", "Time domain responses with time delay 0.02 sec")}
HW_CASES = ("hw_nodist", "hw_push")
#: variants of the hardware counterparts (one 40 s batch; the guarded run would need a second).
HW_VARIANTS = ("proposed", "sum", "LQR", "SBL")
SIGNALS = ("x", "theta")
#: the value of the setting ``divergence_bound`` (m or rad; also in the text of ``ensemble``).
DIVERGED = 1e3
#: weight trajectories are drawn while |w| stays below this (a diverging law leaves the scale).
WEIGHT_PLOT_MAX = 100.0

SETTINGS = {
    "divergence_bound": divergence_bound(
        DIVERGED, "a run diverged (its indices are unbounded) when an output (x or theta) is "
                  "non-finite or beyond 1e3 (m, rad) at some sample"),
    "gravity": setting(9.81, "ERRATA: g = 9.81 reproduces the printed coefficients"),
    "actuator_gain": setting(15.0, "5.5.2.3: the DC-motor conversion factor 15 [1] on b1, b2"),
    "model": setting("exact linear (numeric.cips 'linearised', exact set, no friction)",
                     "ERRATA: the Chapter 5 simulation tables regenerate with the exact linear "
                     "plant; 5.5.2.3 linearises with b, d = 0"),
    "horizon": setting(10.0, "not printed; the Chapter 5 tables regenerate with 10 s"),
    "dt": setting(1e-3, "ERRATA: one weight update per 1 ms sample (the noise sample time)"),
    "derivative_filter": setting({"N": 100.0, "on": "measurement", "kick": False},
                                 "ERRATA: N = 100 without derivative kick (Chapter 5 convention)"),
    "theta0": setting(0.1, "5.5.2.4: 'initial angle 0.1 rad'"),
    "alpha": setting(1.0, "5.5.2.4: 'results are obtained for alpha = 1'"),
    "w0": setting([1.0, 1.0], "5.5.2.3: 'Initialize w1, w2 and alpha to one' (the start is the "
                              "fixed sum of the candidates)"),
    "eps": setting(1e-6, "regularised division x y/(y^2 + eps^2) of the ratio of rates (ERRATA)"),
    "cost": setting([2.0, 2.0], "(5.152): e_inst = x^2 + theta^2; (5.160)-(5.161) carry the 2"),
    "candidates": setting(
        "per design: u_n = C2^n[e_theta] - C1^n[e_x], n = 1 LQR-PID [1], n = 2 SBL-PID [2]",
        "5.5.2.4 ties w1 to LQR-PID[1] and w2 to SBL-PID[2]; each candidate is a whole two-loop "
        "controller (the loop sign of numeric.cips: 1 - P1 C1 + P2 C2 = 0)"),
    "noise": setting({"power": 0.01, "sample_time": 1e-3,
                      "seeds": [23341, 1, 2, 3, 4, 5, 6, 7]},
                     "Case 2: white Gaussian noise, power 0.01, 1 ms, at the plant input; "
                     "MATLAB's seed-23341 stream cannot be matched (ERRATA): numpy seeds, "
                     "statistics over seeds (table cells: mean)"),
    "input_gains": setting({"gain0.5": 0.5, "gain0.4": 0.4, "gain2": 2.0},
                           "Case 3: constant input gain from t = 0 (the time profile of "
                           "'amplified and attenuated with time' is not printed)"),
    "input_delay": setting(0.02, "Case 4: 0.02 s input delay (20 samples of 1 ms)"),
    "guard": setting([0.5, 2.0], "our addition, labelled: a weight guard (clip) for a bounded "
                                 "run beside the raw policy, not in the thesis; every frozen w "
                                 "in the box gives a stable coupled loop (checked on a grid)"),
    "sbl_check_set": setting("approximated", "Figure 5.22 and (5.132)/(5.140) use the "
                                             "approximated b1, b2, a3 (alpha = 15 on b1, b2)"),
    "hardware_counterpart": setting(
        {"model": "exact linear", "theta0": 0.2, "horizon": 40.0, "dt": 1e-3,
         "push": {"times": [20.0, 30.0], "amplitude": 2.0, "width": 0.1}},
        "Table 5.15 / Figures 5.33-5.36 are measurements: simulated counterpart on the exact "
        "linear model (numeric.adaptive steps linear plants only) from theta = 0.2 rad, 40 s; the "
        "manual pushes at 20 s and 30 s as input pulses (amplitude, width not printed); 1 ms "
        "samples as in 5.5.2.4 (with 2 ms the raw run diverges at once: the law depends on dt)"),
    "ensemble": setting(
        {"variant": "proposed", "cases": list(FIG_CASES), "theta0_step": 1e-12, "k_max": 4,
         "k_max_dist": 1, "seeds": "the noise seeds (disturbance case)",
         "diverged": f"an output (x or theta) non-finite or beyond {DIVERGED:g} at some sample",
         "statistic": "median over the bounded runs", "check": {"variant": "LQR", "k": 4}},
        "issue 11 item 7: the raw law's fate and index depend on floating-point rounding, so a "
        "raw cell is a statistic over runs from theta(0) + k*1e-12 rad, k = -K..K (K = 4; with "
        "disturbance K = 1 for each noise seed), in one batch; the fixed LQR-PID loop (alpha = "
        "0, Table 5.13) is checked at k = 4 against its nominal run"),
}


def params() -> cips.Params:
    """Table 5.1 with g = 9.81 and the actuator gain 15."""
    return cips.table_5_1(g=TABLE_5_1["g"], ka=TABLE_5_1["ka"])


def summed_gains(w=(1.0, 1.0)) -> tuple:
    """The two-loop PID equal to ``w1 LQR + w2 SBL`` (the fixed sum for w = (1, 1))."""
    return tuple(w[0] * a + w[1] * b for a, b in zip(GAINS["LQR"], GAINS["SBL"], strict=True))


# --- the candidates (5.5.2.2) ----------------------------------------------------------------


@functools.cache
def sbl_formulas() -> dict:
    """(5.137), (5.138), (5.145), (5.146) re-derived: the SBL boundary of (5.133) (cart loop
    ``b1/s^2``) and (5.141) (angle loop ``b2/(s^2 - a3)``) by :func:`derive.sbl.boundary_functions`
    (real and imaginary parts of the loop polynomial at ``s = jω`` solved for ``(Ki, Kp)``), in
    the names of the section; values are ``str`` of the solutions."""
    w, b1, b2, a3 = sympy.symbols("w b1 b2 a3", positive=True)
    out = {}
    for loop, (num, den), kd in (("1", ([b1], [1, 0, 0]), "Kd1"),
                                 ("2", ([b2], [1, 0, -a3]), "Kd2")):
        names = {dsbl.Kd: sympy.Symbol(kd, real=True), dsbl.w: w}
        b = dsbl.boundary_functions(num, den)
        ki, kp = (str(b[k].subs(names)) for k in ("Ki", "Kp"))
        eq_ki, eq_kp = ("5.137", "5.138") if loop == "1" else ("5.145", "5.146")
        out[f"Eq{eq_ki}/Ki{loop}"] = ki
        out[f"Eq{eq_kp}/Kp{loop}"] = kp
    return out


def max_real_part(gains, input_gain: float = 1.0) -> float:
    """Max real part of the poles of the continuous coupled exact linear two-loop system with
    one two-loop PID (ideal derivatives), :func:`numeric.cips.closed_loop_poles`."""
    c1, c2 = pids(gains, None)
    poles = cips.closed_loop_poles(c1, c2, params(), model="linearised", set="exact",
                                   damping=False, input_gain=input_gain)[0]
    return float(np.max(poles.real))


def guard_box_max_re(guard, n: int = 5) -> float:
    """Worst max real part over an ``n x n`` grid of frozen weights in the guard box
    ``[lo, hi]^2`` (the blend ``w1 LQR + w2 SBL`` is one two-loop PID)."""
    ws = np.linspace(float(guard[0]), float(guard[1]), n)
    return max(max_real_part(summed_gains((a, b))) for a in ws for b in ws)


def candidate_checks(guard=(0.5, 2.0)) -> dict:
    """Nominal SBL stability of the SBL pick per loop ((5.131), (5.139), approximated set), the
    max real part of the coupled exact linear loop for each candidate and the fixed sum, and
    the worst one over the guard box of frozen weights."""
    b1, b2, a3 = (float(v) for v in robust_approx(TABLE_5_1["M"], TABLE_5_1["m"],
                                                  TABLE_5_1["l"], TABLE_5_1["J"]))
    g = GAINS["SBL"]
    out = {"b1": b1, "b2": b2, "a3": a3,
           "cart_stable": is_stabilising([b1], [1.0, 0.0, 0.0], g[0], g[1], g[2]),
           "angle_stable": is_stabilising([b2], [1.0, 0.0, -a3], g[3], g[4], g[5])}
    for name, gains in (("LQR", GAINS["LQR"]), ("SBL", GAINS["SBL"]), ("sum", summed_gains())):
        out[f"max_re/{name}"] = max_real_part(gains)
    out["max_re/guard_box"] = guard_box_max_re(guard)
    for gain in (0.4, 0.5, 2.0):
        for name, gains in (("LQR", GAINS["LQR"]), ("SBL", GAINS["SBL"]),
                            ("sum", summed_gains())):
            out[f"max_re/{name}/gain{gain:g}"] = max_real_part(gains, gain)
    return out


# --- the blended loop ------------------------------------------------------------------------


def run_blend(t, *, alpha, w0, input_gain=1.0, input_delay=0, disturbance=0.0,
              theta0: float = 0.1, N: float | None = 100.0, eps: float = 1e-6, clip=None,
              cost=(2.0, 2.0), designs=(GAINS["LQR"], GAINS["SBL"])) -> AdaptiveResult:
    """A batch of blended CIPS runs: each candidate a whole two-loop design ``(Kp1, Ki1, Kd1,
    Kp2, Ki2, Kd2)``, ``u_n = C2^n[e_θ] - C1^n[e_x]``, on the exact linear plant without
    friction, through :func:`numeric.adaptive.simulate_adaptive_cips_designs` (raw policy).
    ``alpha`` [B] or scalar, ``w0`` [B, k] or [k], ``input_gain`` [B], ``input_delay`` whole
    samples [B], ``disturbance`` scalar, [nt] or [B, nt] at the plant input.  ``y`` [B, 2, nt].
    """
    res = simulate_adaptive_cips_designs(
        [pids(g, N) for g in designs], t, model="linearised", theta0=theta0, cost=cost,
        alpha=alpha, w0=w0, eps=eps, clip=clip, policy="raw", median_window=1,
        input_disturbance=disturbance, input_gain=input_gain, input_delay=input_delay)
    res.settings.update(N=N)
    return res


def indices_of_run(t, y, bound: float = DIVERGED) -> dict | None:
    """ISE, IAE, ITSE, ITAE of the regulation errors ``-x``, ``-θ`` (2.32); ``None`` when the run
    diverged (an unbounded index; ``bound``: the setting ``divergence_bound``)."""
    return regulation_indices(t, y, SIGNALS, bound=bound)


def _grid(T: float, dt: float) -> np.ndarray:
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def _variant_args(v: str, s: Settings) -> tuple[float, list]:
    return {"proposed": (s.alpha, s.w0), "guarded": (s.alpha, s.w0),
            "sum": (0.0, s.w0), "LQR": (0.0, [1.0, 0.0]),
            "SBL": (0.0, [0.0, 1.0])}[v]


def run_cases(s: Settings, cases=FIG_CASES, variants=VARIANTS, *, horizon=None, theta0=None,
              push=None, dt=None) -> dict:
    """Every (variant, case) run in two batches (unguarded, guarded): ``{(variant, case): run}``
    with ``run = {"t", "x", "theta", "i", "w", "diverged_at", "discarded", "idx", "d"}``; the
    disturbance case has one run per seed (``"dist"`` -> list)."""
    s = Settings.of(s)
    T = horizon or s.horizon
    dt = dt or s.dt
    t = _grid(T, dt)
    th0 = s.theta0 if theta0 is None else theta0
    rows = []  # (variant, case, seed index, gain, delay, disturbance)
    for v in variants:
        for c in cases:
            if c == "dist":
                for j, seed in enumerate(s.noise["seeds"]):
                    rows.append((v, c, j, *_case_input(s, c, t, dt, seed)))
                continue
            rows.append((v, c, None, *_case_input(s, c, t, dt, push=push)))
    runs: dict = {}
    for guarded in (False, True):
        sel = [r for r in rows if (r[0] == "guarded") == guarded]
        if not sel:
            continue
        res = _run_rows(s, t, sel, th0, guarded)
        for b, (v, c, j, *_rest) in enumerate(sel):
            run = {"t": t, "x": res.y[b, 0], "theta": res.y[b, 1], "i": res.i[b], "w": res.w[b],
                   "diverged_at": int(res.diverged_at[b]), "discarded": int(res.discarded[b]),
                   "idx": indices_of_run(t, res.y[b], s.divergence_bound), "d": sel[b][5]}
            if j is None:
                runs[(v, c)] = run
            else:
                runs.setdefault((v, c), []).append(run)
    return runs


def _case_input(s: Settings, c: str, t, dt: float, seed=None, push=None) -> tuple:
    """``(input gain, input delay in samples, disturbance [nt])`` of case ``c`` (the noise of
    ``seed`` for the disturbance case, the pulses of ``push`` for ``hw_push``)."""
    if c == "dist":
        nz = s.noise
        return 1.0, 0, band_limited_white_noise(t, nz["power"], nz["sample_time"], seed)
    d = np.zeros_like(t)
    if c == "hw_push":
        for tp in push["times"]:
            d = d + push["amplitude"] * ((t >= tp) & (t < tp + push["width"]))
    delay = int(round(s.input_delay / dt)) if c == "delay" else 0
    return s.input_gains.get(c, 1.0), delay, d


def _run_rows(s: Settings, t, rows: list, theta0, guarded: bool = False) -> AdaptiveResult:
    """One batch: ``rows`` = ``(variant, case, tag, gain, delay, disturbance)``, ``theta0``
    scalar or per row."""
    av = [_variant_args(r[0], s) for r in rows]
    return run_blend(t, alpha=np.array([a for a, _ in av]), w0=np.array([w for _, w in av]),
                     input_gain=np.array([r[3] for r in rows]),
                     input_delay=np.array([r[4] for r in rows]),
                     disturbance=np.stack([r[5] for r in rows]), theta0=theta0,
                     N=s.derivative_filter["N"], eps=s.eps,
                     clip=tuple(s.guard) if guarded else None, cost=s.cost)


# --- the ensemble of the rounding-sensitive raw law (issue 11 item 7) ------------------------


def ensemble_plan(s: Settings, cases=None) -> list[tuple]:
    """The runs of the ensemble, ``(variant, case, seed, k)``: the raw law from θ(0) + k·step,
    k = -K..K (``k_max``; the disturbance case ``k_max_dist`` for each noise seed), and the
    check of the fixed LQR-PID loop at k = ``check.k`` (seed: the first)."""
    s = Settings.of(s)
    e = s.ensemble
    seeds = s.noise["seeds"]
    plan = []
    for c in e["cases"] if cases is None else cases:
        K = e["k_max_dist"] if c == "dist" else e["k_max"]
        for seed in (seeds if c == "dist" else [None]):
            plan += [(e["variant"], c, seed, k) for k in range(-K, K + 1)]
    for c in e["cases"] if cases is None else cases:
        plan.append((e["check"]["variant"], c, seeds[0] if c == "dist" else None,
                     e["check"]["k"]))
    return plan


def run_ensemble(s: Settings, cases=None) -> dict:
    """Every run of :func:`ensemble_plan` in one batch: ``{(variant, case): [member]}``,
    ``member = {"seed", "k", "theta0", "idx" (None: diverged), "peak_i", "run"}`` (``run``:
    the diagnosis of a diverged member, :func:`divergence`).  The same settings give the same
    members bit for bit (the batch is fixed by the plan)."""
    s = Settings.of(s)
    e = s.ensemble
    dt = s.dt
    t = _grid(s.horizon, dt)
    plan = ensemble_plan(s, cases)
    rows = [(v, c, seed, *_case_input(s, c, t, dt, seed)) for v, c, seed, _k in plan]
    th0 = s.theta0 + e["theta0_step"] * np.array([k for *_r, k in plan], float)
    res = _run_rows(s, t, rows, th0)
    out: dict = {}
    for b, (v, c, seed, k) in enumerate(plan):
        idx = indices_of_run(t, res.y[b], s.divergence_bound)
        run = {"t": t, "x": res.y[b, 0], "theta": res.y[b, 1], "w": res.w[b],
               "diverged_at": int(res.diverged_at[b]), "discarded": int(res.discarded[b])}
        out.setdefault((v, c), []).append(
            {"seed": seed, "k": k, "theta0": float(th0[b]), "idx": idx,
             "peak_i": float(np.max(np.abs(res.i[b]))) if idx is not None else math.inf,
             "run": "" if idx is not None else divergence(run)})
    return out


def ensemble_stats(members: list[dict], sig: str, q: str) -> dict:
    """Over the members of one cell: runs, diverged, fraction diverged, and min / median / max
    of the index over the bounded runs (all ``inf`` when every run diverged):
    :func:`numeric.ensemble.stats`."""
    return ensemble.stats(None if m["idx"] is None else m["idx"][sig][q] for m in members)


def ensemble_note(s: Settings, members: list[dict], sig: str, q: str) -> str:
    """The cell's note: how many runs diverge, the range and median over the bounded runs."""
    s = Settings.of(s)
    e = s.ensemble
    st = ensemble_stats(members, sig, q)
    seeds = list(dict.fromkeys(m["seed"] for m in members if m["seed"] is not None))
    ks = sorted({m["k"] for m in members})
    who = (f"seeds {seeds}, " if seeds else "") + (
        f"theta(0) = {s.theta0:g} + k*{e['theta0_step']:g} rad, k = {ks[0]}..{ks[-1]}")
    nominal = next((m for m in members if m["k"] == 0), members[0])
    return ensemble.describe(st, runs_of="the raw law", who=who,
                             diverged=f"diverged: {e['diverged']}", q=q, sig=sig,
                             prefix="the raw law is rounding-sensitive",
                             unbounded=f" (k = 0: {nominal['run']})")


def check_change(s: Settings, ens: dict, runs: dict, c: str) -> float:
    """The largest relative change of an index of the check variant (the fixed LQR-PID loop)
    from its nominal run (``runs``; disturbance: the first seed) to its perturbed ensemble run
    of case ``c`` (``inf`` if either diverged)."""
    s = Settings.of(s)
    v = s.ensemble["check"]["variant"]
    nom = runs[(v, c)]
    nom = nom[0] if isinstance(nom, list) else nom
    worst = 0.0
    for m_ in ens[(v, c)]:
        if m_["idx"] is None or nom["idx"] is None:
            return math.inf
        for sig in SIGNALS:
            for q in INDICES:
                a, b = m_["idx"][sig][q], nom["idx"][sig][q]
                worst = max(worst, abs(a - b) / abs(b) if b else abs(a))
    return worst


def seed_stats(rs: list[dict]) -> dict:
    """Mean, min, max over seeds of every index; mean = inf when any seed diverged."""
    out = {"n": len(rs), "diverged": sum(r["idx"] is None for r in rs)}
    for sig in SIGNALS:
        for q in INDICES:
            vals = [r["idx"][sig][q] for r in rs if r["idx"] is not None]
            if out["diverged"] or not vals:
                m = math.inf
            else:
                m = float(np.mean(vals))
            out[(sig, q)] = {"mean": m, "min": min(vals) if vals else math.inf,
                             "max": max(vals) if vals else math.inf}
    return out


def cell(runs: dict, v: str, c: str, sig: str, q: str) -> float:
    """A table cell: the index (mean over seeds for the disturbance case); inf if diverged.
    The raw law (``proposed``) where ``runs`` holds its ensemble (key ``("ensemble", c)``,
    :func:`run_ensemble`): the median over the bounded runs (inf if every run diverged)."""
    if v == "proposed" and ("ensemble", c) in runs:
        return ensemble_stats(runs[("ensemble", c)], sig, q)["median"]
    r = runs[(v, c)]
    if isinstance(r, list):
        return seed_stats(r)[(sig, q)]["mean"]
    return math.inf if r["idx"] is None else r["idx"][sig][q]


def divergence(run: dict) -> str:
    """One-line diagnosis of a diverged raw run: where, and what the weights did."""
    t, w = run["t"], run["w"]
    bad = np.where(~np.isfinite(run["x"]) | (np.abs(run["x"]) > DIVERGED)
                   | ~np.isfinite(run["theta"]) | (np.abs(run["theta"]) > DIVERGED))[0]
    k = int(bad[0]) if bad.size else int(run["diverged_at"])
    fw = np.isfinite(w).all(axis=0) & (np.abs(w) < 1e6).all(axis=0)
    if fw.all():
        ww = f"weights stayed in [{np.min(w):.3g}, {np.max(w):.3g}]"
    else:
        ww = f"|w| > 1e6 from t = {t[int(np.argmin(fw))]:.3f} s"
    return (f"run diverged: {ww}, outputs beyond {DIVERGED:g} from t = {t[k]:.3f} s "
            f"({run['discarded']} non-finite updates discarded)")


def baseline_share(runs: dict, c: str, sig: str, q: str) -> dict:
    """Best candidate, fixed sum, adaptive (raw, guarded) of one index; ``share`` = (best - sum)
    / (best - adaptive): the part of the adaptive run's improvement the fixed sum already gives
    (None when the adaptive run is not better than the best candidate or diverged)."""
    best = min(cell(runs, n, c, sig, q) for n in CANDIDATES)
    fs = cell(runs, "sum", c, sig, q)
    out = {"best": best, "sum": fs}
    for v in ("proposed", "guarded"):
        ad = cell(runs, v, c, sig, q)
        out[v] = ad
        out[f"share/{v}"] = fixed_sum_share(best, fs, ad)
    return out


# --- the study -------------------------------------------------------------------------------


def _used(s: Settings, *extra: str) -> dict:
    names = ("gravity", "actuator_gain", "model", "horizon", "dt", "derivative_filter", "theta0",
             "alpha", "w0", "eps", "cost", "candidates", "divergence_bound") + extra
    return s.pick(*names)


@study(CHAPTER, "adaptive", title="5.5.2 Adaptive policy for CIPS", settings=SETTINGS)
def adaptive_cips(s: Settings) -> StudyOutput:
    out = StudyOutput()
    chk = _candidates(out, s)
    runs = run_cases(s)
    ens = run_ensemble(s)
    e = s.ensemble
    for c in e["cases"]:
        runs[("ensemble", c)] = ens[(e["variant"], c)]
    _tables(out, s, runs, ens)
    _ensemble_table(out, s, runs)
    _figures(out, s, runs)
    _text_claims(out, s, runs, chk)
    hw = _hardware(out, s)
    out.section("Fixed-sum baseline: how much of the improvement is the sum", *_baseline(runs))
    out.section("Raw policy: rounding sensitivity, divergence and the guarded run",
                *_divergence(s, runs, hw))
    out.section("Candidates: checks of the inputs", *_candidates_text(s, chk))
    return out


def _candidates(out: StudyOutput, s: Settings) -> None:
    f = sbl_formulas()
    for cid, expr in f.items():
        out.value(cid, expr, note="re-derived with SymPy from (5.133)/(5.141) at s = jω "
                                  "(str of the solution)")
    chk = candidate_checks(s.guard)
    for ctrl, tag in (("LQR", "LQR"), ("SBL", "SBL")):
        for name in GAIN_NAMES:
            if ctrl == "LQR":
                note = ("quoted from [1] (LQR + pole placement; its Q, R are not given): an input; "
                        f"coupled exact linear loop max Re = {chk['max_re/LQR']:.4f}")
            else:
                note = ("picked in the nominal SBL stable regions of Figure 5.22 (marker '+'), not "
                        f"computed: cart loop stable {chk['cart_stable']}, angle loop stable "
                        f"{chk['angle_stable']}; coupled exact linear loop max Re = "
                        f"{chk['max_re/SBL']:.4f}")
            out.value(f"S5.5.2.2/{tag}/{name}", None, note=note)
    sg = summed_gains()
    out.table("S5.5.2.2 candidates", "Candidate controllers of 5.5.2.2 and their fixed sum",
              ["Controller", *GAIN_NAMES, "max Re (coupled loop)"],
              [[CAND_LABELS["LQR"], *[{"claim": f"S5.5.2.2/LQR/{n}"} for n in GAIN_NAMES],
                {"value": chk["max_re/LQR"]}],
               [CAND_LABELS["SBL"], *[{"claim": f"S5.5.2.2/SBL/{n}"} for n in GAIN_NAMES],
                {"value": chk["max_re/SBL"]}],
               ["fixed sum (w = (1, 1))", *[{"value": g} for g in sg],
                {"value": chk["max_re/sum"]}]],
              notes="Both candidate gain sets are design inputs (quoted / picked), not computed. "
                    "The fixed sum is the adaptive run's starting controller. Poles of the "
                    "continuous exact linear two-loop system (numeric.cips.closed_loop_poles, "
                    "ideal derivatives).")
    return chk


def _candidates_text(s: Settings, chk: dict) -> list[dict]:
    rows = [[LABELS[n]] + [f"{chk[f'max_re/{n}/gain{g:g}']:.4f}" for g in (0.4, 0.5, 2.0)]
            for n in ("LQR", "SBL", "sum")]
    return [
        content.p(
            "The SBL-PID pick (Kp1 = 6.9964, Ki1 = 0.2, Kd1 = 5; Kp2 = 50.3294, Ki2 = 5, "
            "Kd2 = 10) stabilises each loop of 5.5.2.2 on its own (nominal approximated set, "
            f"b1 = {chk['b1']:.4f}, b2 = {chk['b2']:.4f}, a3 = {chk['a3']:.4f}): cart "
            f"{chk['cart_stable']}, angle {chk['angle_stable']}. Coupled exact linear loop, max "
            f"real part of the poles: LQR-PID {chk['max_re/LQR']:.4f}, SBL-PID "
            f"{chk['max_re/SBL']:.4f}, fixed sum {chk['max_re/sum']:.4f}; worst over the guard "
            f"box {s.guard}^2 of frozen weights {chk['max_re/guard_box']:.4f}."),
        content.p("Under a constant input gain (max real part):"),
        content.table(["controller", "gain 0.4", "gain 0.5", "gain 2"], rows),
        content.p("Case 3 of the text says LQR-PID [1] alone loses stability at gain 0.4; on the "
                  "exact linear model it "
                  + ("does not (negative max real part above)" if chk["max_re/LQR/gain0.4"] < 0
                     else "does (non-negative max real part above)") + "."),
    ]


def _tables(out: StudyOutput, s: Settings, runs: dict, ens: dict) -> None:
    st = _used(s, "noise", "input_gains", "input_delay")
    st_raw = _used(s, "noise", "input_gains", "input_delay", "ensemble")
    chk = s.ensemble["check"]
    change = {c: check_change(s, ens, runs, c) for c in CASES}
    cols = ["Perf. Indices"] + [f"{CASE_LABELS[c]} {sig}" for c in CASES
                                for sig in ("x", "θ")]
    for v, (tag, tid, title) in TABLES.items():
        rows = []
        for q in INDICES:
            cells = [q]
            for c in CASES:
                for sig in SIGNALS:
                    cid = f"{tag}/{c}/{sig}/{q}"
                    val = cell(runs, v, c, sig, q)
                    note = ""
                    r = runs[(v, c)]
                    if v == "proposed" and ("ensemble", c) in runs:
                        out.value(cid, val, settings=st_raw,
                                  note=ensemble_note(s, runs[("ensemble", c)], sig, q))
                        cells.append({"claim": cid})
                        continue
                    if c == "dist":
                        ss = seed_stats(r)
                        note = (f"mean over {ss['n']} seeds {s.noise['seeds']} "
                                f"({ss['diverged']} diverged: mean inf if any); over the "
                                f"{ss['n'] - ss['diverged']} bounded seeds min "
                                f"{ss[(sig, q)]['min']:.5g}, max {ss[(sig, q)]['max']:.5g}")
                    elif not math.isfinite(val):
                        note = divergence(r) + " (the index is unbounded)"
                    if v == chk["variant"]:
                        note = _join(note, f"alpha = 0 holds the weights (a fixed linear loop): "
                                           f"theta(0) + {chk['k']}*"
                                           f"{s.ensemble['theta0_step']:g} rad moves "
                                           f"its indices by {change[c]:.1e} relative at most "
                                           "(not rounding-sensitive)")
                    out.value(cid, val, settings=st, note=note)
                    cells.append({"claim": cid})
            rows.append(cells)
        extra = ["sum"] + (["guarded"] if v == "proposed" else [])
        for e in extra:
            for q in INDICES:
                rows.append([f"{LABELS[e]}: {q}"] + [{"value": cell(runs, e, c, sig, q)}
                                                      for c in CASES for sig in SIGNALS])
        raw = ("The raw law is rounding-sensitive: each of its cells is the median over the "
               "bounded runs of an ensemble (θ(0) perturbed by k·1e-12 rad, and the noise "
               "seeds): see 'Table 5.12 ensemble'; inf = every run of the ensemble diverged. "
               if v == "proposed" else "")
        out.table(tid, title + " (extra rows: regenerated baselines, not printed)", cols, rows,
                  notes=raw + "Exact linear CIPS, θ(0) = 0.1 rad, 10 s, 1 ms samples, N = 100; "
                        "'With disturbance': mean over the seeds (see the seed table); inf = "
                        "a run diverged (unbounded index, see the divergence section).")
        out.artifact(tid, "regenerated")
    # seed statistics of the disturbance case
    srows = []
    for v in VARIANTS:
        ss = seed_stats(runs[(v, "dist")])
        for sig in SIGNALS:
            srows.append([LABELS[v], "x" if sig == "x" else "θ",
                          *[f"{ss[(sig, q)]['mean']:.5g} [{ss[(sig, q)]['min']:.5g}, "
                            f"{ss[(sig, q)]['max']:.5g}]" for q in INDICES],
                          f"{ss['diverged']}/{ss['n']}"])
    out.table("Tables 5.12-5.14 disturbance seeds", "With disturbance: mean [min, max] over "
              f"seeds {s.noise['seeds']}", ["Controller", "signal", *INDICES, "diverged"],
              srows, notes="Band-limited white noise, power 0.01, 1 ms, numpy default_rng(seed); "
                           "MATLAB's generator cannot be matched (ERRATA).")


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _ensemble_table(out: StudyOutput, s: Settings, runs: dict) -> None:
    """Per raw-law cell: the runs of the ensemble, how many diverge, and the median / min / max
    over the bounded runs beside the printed value (the claim column)."""
    e = s.ensemble
    rows = []
    for c in e["cases"]:
        members = runs[("ensemble", c)]
        for sig in SIGNALS:
            for q in INDICES:
                st = ensemble_stats(members, sig, q)
                med = ({"claim": f"{TABLES['proposed'][0]}/{c}/{sig}/{q}"} if c in CASES
                       else {"value": st["median"]})
                rows.append([CASE_LABELS[c], "x" if sig == "x" else "θ", q, med,
                             {"value": st["n"]}, f"{st['diverged']} ({100 * st['fraction']:.0f} %)",
                             {"value": st["min"]}, {"value": st["max"]}])
    out.table("Table 5.12 ensemble", "Proposed approach (raw law): statistics over perturbed "
              "initial states and noise seeds (regenerated, not printed)",
              ["Case", "signal", "Index", "median of the bounded runs", "runs", "diverged",
               "bounded min", "bounded max"], rows,
              notes=f"Runs from θ(0) = {s.theta0:g} + k·{e['theta0_step']:g} rad, k = "
                    f"-{e['k_max']}..{e['k_max']} (with disturbance: k = -{e['k_max_dist']}.."
                    f"{e['k_max_dist']} for each of the seeds {s.noise['seeds']}), one "
                    f"batch; diverged: {e['diverged']}. The printed value can come from the law "
                    "where it lies in [bounded min, bounded max]; a single run's fate or index "
                    "is not the law's (the figures draw the nominal run, k = 0, of another "
                    "batch). 'Decreasing gain 0.4' has no printed column (Figure 5.29 only).")


def _text_claims(out: StudyOutput, s: Settings, runs: dict, chk: dict) -> None:
    """The qualitative statements of 5.5.2.4 that can be checked: Case 3 'if the actuator signal
    is attenuated by a factor of 0.4, then the system stability fails, under the influence of
    LQR-PID[1] alone'; Case 1 'the peak control voltage lies within that using LQR-PID[1]'."""
    st = _used(s, "input_gains")
    r = runs[("LQR", "gain0.4")]
    stable = r["idx"] is not None and chk["max_re/LQR/gain0.4"] < 0
    out.value("S5.5.2.4/case3/LQR/gain0.4", "stable" if stable else "unstable", settings=st,
              note=f"coupled exact linear loop at input gain 0.4: max Re = "
                   f"{chk['max_re/LQR/gain0.4']:.4f} (ideal derivatives); the 1 ms run with "
                   f"N = 100 {'stays bounded' if r['idx'] is not None else 'diverges'}")
    peak = {}
    for v in ("proposed", "LQR", "guarded"):
        t, i = _trim(runs[(v, "nodist")], "i")
        peak[v] = float(np.max(np.abs(i))) if i.size else math.inf
    members = runs.get(("ensemble", "nodist"))
    if members is not None:  # the raw law is rounding-sensitive: the verdict of the median run
        pk = np.array([m_["peak_i"] for m_ in members if m_["idx"] is not None], float)
        med = float(np.median(pk)) if pk.size else math.inf
        within = med <= peak["LQR"]
        rng = f"in [{pk.min():.4g}, {pk.max():.4g}] (median {med:.4g})" if pk.size else "none"
        note = (f"raw law ensemble (setting 'ensemble'): {len(members) - pk.size} of "
                f"{len(members)} runs diverge; peak |i| of the bounded runs {rng}, "
                f"{int(np.sum(pk <= peak['LQR']))} of {pk.size} within LQR-PID's "
                f"{peak['LQR']:.4g} (the verdict: the median's); guarded {peak['guarded']:.4g}")
        out.value("S5.5.2.4/case1/peak-u-within-LQR", "true" if within else "false",
                  settings=_used(s, "ensemble"), note=note)
        return
    raw_ok = runs[("proposed", "nodist")]["idx"] is not None
    within = raw_ok and peak["proposed"] <= peak["LQR"]
    out.value("S5.5.2.4/case1/peak-u-within-LQR", "true" if within else "false", settings=st,
              note=("" if raw_ok else "the raw run diverges; ")
              + f"peak |i|: proposed (raw, up to divergence) {peak['proposed']:.4g}, LQR-PID "
                f"{peak['LQR']:.4g}, guarded {peak['guarded']:.4g}")


def _trim(run: dict, sig: str):
    """The series up to the first diverged sample (so a diverging raw run stays plottable)."""
    y = np.asarray(run[sig], float)
    bad = ~np.isfinite(y) | (np.abs(y) > DIVERGED)
    bad |= ~np.isfinite(run["x"]) | (np.abs(run["x"]) > DIVERGED)
    bad |= ~np.isfinite(run["theta"]) | (np.abs(run["theta"]) > DIVERGED)
    n = int(np.argmax(bad)) if bad.any() else y.size
    return run["t"][:n], y[:n]


def _panels(runs: dict, c: str, T: float, seed_pos: int = 0, weights: bool = True) -> list:
    def one(v):
        r = runs[(v, c)]
        return r[seed_pos] if isinstance(r, list) else r

    panels = []
    for sig, ylabel, title in (("x", "x (m)", "(a) cart position"),
                               ("theta", "θ (rad)", "(b) pendulum angle"),
                               ("i", "u (V)", "(c) control signal i = w1 u1 + w2 u2")):
        lines = []
        bounded = []  # ranges of the runs that stay bounded: the axis limits
        for v in ("LQR", "SBL", "sum", "proposed", "guarded"):
            if (v, c) not in runs:
                continue
            r = one(v)
            t, y = _trim(r, sig)
            if t.size < 2:
                continue
            whole = t.size == r["t"].size
            if whole:
                bounded += [float(np.min(y)), float(np.max(y))]
            lab = LABELS[v] + ("" if whole else f" (diverges at t = {t[-1]:.2f} s, off scale)")
            lines.append(series(t, y, lab, STYLES[v]))
        p = panel(title, "t (s)", ylabel, lines, xlim=[0.0, T])
        if bounded and len(bounded) < 2 * len(lines):  # a diverging run would flatten the rest
            lo, hi = min(bounded), max(bounded)
            pad = 0.15 * (hi - lo) or 1.0
            p["ylim"] = [lo - pad, hi + pad]
        panels.append(p)
    if weights:
        panels.append(_weight_panel(runs, c, T, seed_pos, "(d) weights"))
    return panels


def _weight_panel(runs: dict, c: str, T: float, seed_pos: int, title: str) -> dict:
    lines = []
    for v in ("proposed", "guarded"):
        if (v, c) not in runs:
            continue
        r = runs[(v, c)]
        r = r[seed_pos] if isinstance(r, list) else r
        for kk, name in enumerate(CANDIDATES):
            w = r["w"][kk]
            ok = np.isfinite(w) & (np.abs(w) < WEIGHT_PLOT_MAX)
            n = int(np.argmin(ok)) if not ok.all() else w.size
            if n < 2:
                continue
            lines.append(series(r["t"][:n], w[:n], f"w{kk + 1} ({CAND_LABELS[name]}), {LABELS[v]}"
                                + ("" if n == w.size else
                                   f" (|w| > {WEIGHT_PLOT_MAX:g} at t = {r['t'][n]:.2f} s)"),
                                "-" if kk == 0 else "--"))
    return panel(title, "t (s)", "w", lines, xlim=[0.0, T])


def _figures(out: StudyOutput, s: Settings, runs: dict) -> None:
    T = s.horizon
    seed = s.noise["seeds"][0]
    for c in FIG_CASES:
        fid, title = FIGURES[c]
        note = ("Exact linear CIPS; raw runs are drawn up to their divergence; the guarded run "
                f"clips the weights to {s.guard} (our addition). The raw law is "
                "rounding-sensitive: the raw run drawn is one realisation (θ(0) = 0.1 rad "
                "exactly); its fate over perturbed initial states is in 'Table 5.12 ensemble'.")
        if c == "dist":
            note += f" Disturbance: numpy seed {seed} (one of the seeds of the table)."
        out.figure(fid, title, _panels(runs, c, T), layout=[2, 2], note=note)
        out.artifact(fid, "regenerated")
    out.figure("Figure 5.25", "Weights w_1, w_2 responses without disturbance",
               [_weight_panel(runs, "nodist", T, 0, "weights, no disturbance")])
    out.artifact("Figure 5.25", "regenerated")
    run = runs[("sum", "dist")][0]
    out.figure("Figure 5.27", "Input Gaussian disturbance and weight response",
               [panel(f"(a) input disturbance (numpy seed {seed}, power 0.01, 1 ms)", "t (s)",
                      "d", [series(run["t"], run["d"], "disturbance")], xlim=[0.0, T]),
                _weight_panel(runs, "dist", T, 0, "(b) weights")],
               note="The thesis's MATLAB stream (seed 23341) cannot be matched.")
    out.artifact("Figure 5.27", "regenerated")


def _hardware(out: StudyOutput, s: Settings) -> dict:
    hw = s.hardware_counterpart
    runs = run_cases(s, HW_CASES, HW_VARIANTS, horizon=hw["horizon"], theta0=hw["theta0"],
                     push=hw["push"], dt=hw["dt"])
    st = _used(s, "hardware_counterpart")
    for v, key in (("proposed", "proposed"), ("LQR", "LQR"), ("SBL", "SBL")):
        r = runs[(v, "hw_nodist")]
        for sig in SIGNALS:
            for q in INDICES:
                val = math.inf if r["idx"] is None else r["idx"][sig][q]
                note = "simulated counterpart (exact linear model), not a measurement"
                if r["idx"] is None:
                    note += "; " + divergence(r)
                if v == "proposed":
                    note += ("; one run of the rounding-sensitive raw law (its fate over "
                             "perturbed initial states at 10 s: 'Table 5.12 ensemble')")
                out.value(f"T5.15/{key}/{sig}/{q}", val, settings=st, note=note)
    rows = [[q] + [{"claim": f"T5.15/{k}/{sig}/{q}"} for k in ("proposed", "LQR", "SBL")
                   for sig in SIGNALS] for q in INDICES]
    for e in ("sum",):
        r = runs[(e, "hw_nodist")]
        for q in INDICES:
            rows.append([f"{LABELS[e]}: {q}"]
                        + [{"value": math.inf if r["idx"] is None else r["idx"][sig][q]}
                           for sig in SIGNALS] + [""] * 4)
    out.table("Table 5.15", "Performance indices of experimental CIPS: SIMULATED COUNTERPART "
              "(simulation, not a measurement)",
              ["Perf. Indices", "Proposed x", "Proposed θ", "LQR PID x", "LQR PID θ",
               "SBL PID x", "SBL PID θ"], rows,
              notes=f"Exact linear CIPS from θ(0) = {hw['theta0']} rad, {hw['horizon']:g} s, "
                    f"{1e3 * hw['dt']:g} ms samples; "
                    "the printed values are rig measurements (not reproducible).")
    out.artifact("Table 5.15", "simulated-counterpart",
                 "hardware measurement; an exact-linear simulation of the same controllers is "
                 "shown")
    H = hw["horizon"]
    for c, (fo, to), (fw, tw) in (
            ("hw_nodist", ("Figure 5.33", "Performance of the hardware setup using the proposed "
                                          "method, LQR PID and, SBL PID in absence of external "
                                          "disturbances"),
             ("Figure 5.34", "Variations of w_1, w_2 with time during the experimental "
                             "validation")),
            ("hw_push", ("Figure 5.35", "Experimental analysis of hardware setup in presence of "
                                        "external disturbances"),
             ("Figure 5.36", "Weight update profile during experimental analysis in presence "
                             "of external disturbances"))):
        note = (f"Simulation, not a measurement: exact linear model, θ(0) = {hw['theta0']} rad, "
                f"{1e3 * hw['dt']:g} ms samples"
                + (f"; pushes as input pulses {hw['push']}" if c == "hw_push" else ""))
        out.figure(fo, "SIMULATED COUNTERPART (simulation, not a measurement): " + to,
                   _panels(runs, c, H, weights=False), layout=[1, 3], note=note)
        out.figure(fw, "SIMULATED COUNTERPART (simulation, not a measurement): " + tw,
                   [_weight_panel(runs, c, H, 0, "weights")], note=note)
        for f in (fo, fw):
            out.artifact(f, "simulated-counterpart",
                         "hardware measurement; an exact-linear simulation is shown")
    return runs


def _fmt(x) -> str:
    if x is None:
        return "n/a"
    return "inf (diverged)" if not math.isfinite(x) else f"{x:.4g}"


def baseline_counts(runs: dict, c: str) -> dict:
    """Per case, out of the 8 (signal, index) cells: how often the fixed sum, the raw and the
    guarded adaptive runs beat the best single candidate, and the adaptive runs beat the sum."""
    n = {"cells": 0, "sum<best": 0, "raw<best": 0, "guarded<best": 0, "raw<sum": 0,
         "guarded<sum": 0, "raw diverged": 0}
    for sig in SIGNALS:
        for q in INDICES:
            b = baseline_share(runs, c, sig, q)
            n["cells"] += 1
            n["sum<best"] += b["sum"] < b["best"]
            n["raw<best"] += b["proposed"] < b["best"]
            n["guarded<best"] += b["guarded"] < b["best"]
            n["raw<sum"] += b["proposed"] < b["sum"]
            n["guarded<sum"] += b["guarded"] < b["sum"]
            n["raw diverged"] += not math.isfinite(b["proposed"])
    return n


def _baseline(runs: dict) -> list[dict]:
    summary = []
    for c in FIG_CASES:
        n = baseline_counts(runs, c)
        b = {sig: baseline_share(runs, c, sig, "ISE") for sig in SIGNALS}
        rel = {sig: 100 * (b[sig]["sum"] / b[sig]["best"] - 1) for sig in SIGNALS}
        raw = ("diverges in every run of its ensemble (unbounded indices)"
               if n["raw diverged"] == n["cells"] else
               f"(median of the bounded runs of its ensemble) beats the best candidate in "
               f"{n['raw<best']}/{n['cells']} cells and the fixed sum in "
               f"{n['raw<sum']}/{n['cells']}")
        summary.append([
            content.strong(CASE_LABELS[c]),
            f": the fixed sum beats the best single "
            f"candidate in {n['sum<best']}/{n['cells']} cells (ISE x {rel['x']:+.0f} %, ISE θ "
            f"{rel['theta']:+.0f} % against the best candidate); the raw adaptive run {raw}; the "
            f"guarded run beats the best candidate in {n['guarded<best']}/{n['cells']} and the "
            f"fixed sum in {n['guarded<sum']}/{n['cells']}."])
    em = content.em
    table = []
    for c in FIG_CASES:
        for sig in SIGNALS:
            for q in INDICES:
                b = baseline_share(runs, c, sig, q)
                sh = {v: "n/a" if b[f"share/{v}"] is None else f"{100 * b[f'share/{v}']:.0f} %"
                      for v in ("proposed", "guarded")}
                rel = 100 * (b["sum"] / b["best"] - 1) if math.isfinite(b["sum"]) else math.inf
                table.append([CASE_LABELS[c], sig, q, _fmt(b["best"]), _fmt(b["sum"]),
                              _fmt(b["proposed"]), sh["proposed"], _fmt(b["guarded"]),
                              sh["guarded"], f"{rel:+.0f} %"])
    return [
        content.p("In plain terms (regenerated values; cells = x and θ times ISE, IAE, ITSE, "
                  "ITAE; disturbance case: means over the seeds; the raw adaptive law: medians "
                  "over the bounded runs of its ensemble, 'Table 5.12 ensemble'):"),
        content.ul(*summary),
        content.p("The printed Table 5.12 is to be read against this: the adaptive run starts "
                  "from the fixed sum, so any improvement the sum gives is not the policy's. The "
                  "rows below give the numbers per cell."),
        content.p("The adaptive run starts from w = (1, 1), i.e. from the ", em("sum"), " of the "
                  "two candidate designs (one two-loop PID with the summed gains). Per case, "
                  "signal and index: the best single candidate, the fixed sum (alpha = 0), the "
                  "raw adaptive run and the guarded run; ", em("share"), " = (best − sum)/(best "
                  "− adaptive), the part of the adaptive improvement over the best candidate "
                  "that the fixed sum already gives (above 100 %: the fixed sum is better than "
                  "the adaptive run; n/a: the adaptive run is not better than the best "
                  "candidate, or diverged)."),
        content.table(["case", "signal", "index", "best candidate", "fixed sum",
                       "adaptive (raw)", "share", "guarded", "share", "sum vs best"], table),
    ]


def _divergence(s: Settings, runs: dict, hw: dict) -> list[dict]:
    e = s.ensemble
    fates = []
    for c in e["cases"]:
        members = runs[("ensemble", c)]
        st = ensemble_stats(members, "theta", "ISE")
        fates.append(f"{CASE_LABELS[c]}: {st['diverged']} of {st['n']} runs "
                     f"diverge" + ("" if st["diverged"] == st["n"] else
                                   f"; ISE θ of the bounded runs in [{st['min']:.4g}, "
                                   f"{st['max']:.4g}], median {st['median']:.4g}"))
    items = []
    for key, r in list(runs.items()) + list(hw.items()):
        v, c = key
        if v not in ("proposed", "guarded"):
            continue
        rs = r if isinstance(r, list) else [r]
        nd = sum(x["idx"] is None for x in rs)
        if nd:
            first = next(x for x in rs if x["idx"] is None)
            items.append(f"{LABELS[v]}, {c}: {nd}/{len(rs)} runs diverged; {divergence(first)}")
    return [
        content.p(
            "The raw policy (alpha = 1, w = (1, 1), (5.160)-(5.161) as the ratio-of-rates "
            "rule) divides by di/dt; each zero crossing of di/dt gives a large update (bounded "
            f"only by the regularisation eps = {s.eps:g}), and a weight that leaves the "
            "stabilising set makes the blended loop diverge (ERRATA: ψ > 0 is not sufficient). "
            "Whether that happens depends on floating-point rounding: moving θ(0) by 1e-12 rad "
            "(or changing the noise seed) turns a bounded run into a diverging one and back, "
            "and moves the index of a bounded run by orders of magnitude. The raw law's cells "
            "are therefore statistics over an ensemble (setting 'ensemble': θ(0) + k·"
            f"{e['theta0_step']:g} rad, k = -{e['k_max']}..{e['k_max']}, with disturbance k = "
            f"-{e['k_max_dist']}..{e['k_max_dist']} per seed; diverged: {e['diverged']}), "
            "never one run's fate:"),
        content.ul(*fates),
        content.p("The runs of the figures and of the hardware counterpart are single "
                  "realisations (θ(0) exactly as stated); those that diverge:"),
        content.ul(*(items or ["no run diverged"])),
        content.p(f"The guarded run clips both weights to {s.guard} after each update "
                  "(our addition, not in the thesis)."),
    ]
