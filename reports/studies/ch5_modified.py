"""Section 5.5.3 regenerated: the modified adaptive policy for the CIPS (the ψ(w1, w2) map of
5.5.3.1, Tables 5.16, 5.17, Figures 5.37-5.39, the simulated counterpart of Figure 5.41).

Reads like the section:

1. **Candidates and weights** (5.162), (5.163): two candidate controllers, each a two-loop PID
   (cart and angle), mixed as ``i = w1 u1 + w2 u2`` with ``u_k = C_k2[e_θ] - C_k1[e_x]``:
   candidate 1 = LQR-PID [1] (5.17), candidate 2 = SBL-PID (5.18)
   (``reports.cips_loops.GAINS``).  The printed δ's of (5.163) index the gains ``K_{.kj}`` by
   candidate k and loop j, so a weight scales *both* loops of its candidate (the thesis's
   (4.57)), which is what is simulated here.
2. **5.5.3.1, Figure 5.37**: the quintic (5.163) with frozen weights, all six Routh first-column
   entries and ψ (the ``s^1`` entry, (5.165)) as functions of (w1, w2)
   (:mod:`derive.adaptive_stability`, :func:`derive.routh.routh_array`), evaluated on a grid by
   generated code (:func:`derive.codegen.generate`); the oracle is the largest real part of the
   numeric roots.  ψ > 0 is necessary, not sufficient (ERRATA): the map shows where ψ > 0 and the
   loop is nonetheless unstable.
3. **5.5.3.2, Tables 5.16, 5.17, Figures 5.38, 5.39**: the adaptive runs on the thesis's linear
   plant (``numeric.cips.linear_model(model="thesis")``, exact set) by
   :func:`simulate_candidates`: a candidate is a whole two-loop controller
   (:func:`numeric.adaptive.simulate_adaptive_cips_designs`;
   :func:`numeric.adaptive.simulate_adaptive_cips` takes the two *loops* as the candidates —
   tested against it).  Table 5.16 = the
   modified policy (median filter, (4.60) with damping, weight guard), Table 5.17 = the
   existing logic [2] = the raw policy of 5.5.2 with α = 1; each with the fixed-sum baseline
   (α = 0, w = (1, 1)) beside it, and the existing logic also guarded like the modified one
   (a like-for-like comparison).
4. **Percentages** of the closing paragraph: ``100 ISE_x(Table 5.16)/ISE_x(Table 5.17)`` per
   case, from the regenerated tables.
5. **Figure 5.41** (hardware): a simulated counterpart (same linear plant, θ(0) = 0.2 rad and a
   short input pulse as the "mild disturbance"), labelled "simulation, not a measurement".

Our own code is the assembly of the section (the simulators are :mod:`numeric.adaptive`).
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from derive import adaptive_stability as das
from derive.codegen import generate
from numeric import adaptive as na
from numeric import ensemble
from numeric.cips import closed_loop_poles
from reports import cips_loops, content
from reports.cips_loops import GAINS, pids
from reports.kit import INDICES, divergence_bound, panel, regulation_indices, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"
SIGNALS = ("x", "theta")
#: Table 5.16/5.17 columns in print order.
CASES = ("nominal", "noise", "gain_0.5", "gain_2", "delay_0.02")
CASE_LABELS = {"nominal": "Without dist.", "noise": "With dist.", "gain_0.5": "↓ gain 0.5",
               "gain_2": "↑ gain 2", "delay_0.02": "Input time delay 0.02"}
#: the closing paragraph's percentages (claim ids) in print order.
PERCENT_IDS = {c: f"P5.5.3/ISE-x-ratio/{c}" for c in CASES}
#: the rows of the tables: policy key -> label.
POLICIES = {"modified": "Proposed (modified) adaptive logic", "existing": "Existing logic [2] "
            "(raw, α = 1)", "existing_guarded": "Existing logic [2], guarded like the modified",
            "sum": "Fixed sum (α = 0, w = (1, 1))"}
#: the value of the setting ``divergence_bound`` (also in the text of the setting ``ensemble``).
UNBOUNDED = 10.0

SETTINGS = {
    "divergence_bound": divergence_bound(
        UNBOUNDED, "a run diverged (its indices are unbounded) when x or theta is non-finite or "
                   "beyond 10 (m, rad) at some sample: far outside the linear model's range; an "
                   "unstable loop passes it within the horizon"),
    "gravity": cips_loops.GRAVITY,
    "actuator_gain": cips_loops.ACTUATOR_GAIN,
    "candidates": setting(
        {"w1": "LQR PID [1] (5.17)", "w2": "SBL PID (5.18)", "scope": "both loops"},
        "(5.163) indexes the gains K_{.kj} by candidate k and loop j; 5.5.2.4 gives w1 to "
        "LQR-PID [1], w2 to SBL-PID [2]; a weight scales both loops of its candidate (4.57)"),
    "model": setting(
        "thesis reduced plants, exact set: P1 = b1/s^2, P2 = +b2/(s^2 - a2), b = d = 0",
        "(5.149)-(5.150) and (5.163) are this plant (numeric.cips.linear_model(model='thesis'))"),
    "psi_grid": setting(
        {"w_max": 2.0, "n": 201, "map_n": 201},
        "the thesis varies w1, w2 over [0, 1]; the ψ lines extend to 2 to show the guard box; "
        "the stability map is on [0, 1]^2 with step 0.005 (w = 0 excluded where δ4 = 0)"),
    "psi_pid": setting("ideal PID Kp + Ki/s + Kd s", "(5.163) is the ideal-PID quintic"),
    "horizon": cips_loops.HORIZON,
    "dt": setting(1e-3, "ERRATA: one weight update per 1 ms sample"),
    "theta0": cips_loops.THETA0,
    "derivative_filter": cips_loops.DERIVATIVE_FILTER,
    "modified": setting(
        {"alpha": 0.1, "median_window": 5, "flat_eps": 0.9, "damping": 0.9,
         "clip": [0.5, 1.5], "eps": 1e-6},
        "(4.58) needs 0 < alpha < 1 (value not printed: 0.1); the median window is not printed "
        "(5 samples); the printed 'lambda = 0.9' read as the epsilon of (4.60); damping 0.9 makes "
        "(4.60) decay (ERRATA); guard [0.5, 1.5]^2 inside the Routh-stable box of Figure 5.37"),
    "existing": setting(
        {"alpha": 1.0, "clip": None, "eps": 1e-6},
        "the existing logic [2] = the raw policy of 5.5.2 with alpha = 1 (5.5.2.4), unguarded"),
    "existing_guarded": setting(
        {"alpha": 0.1, "clip": [0.5, 1.5], "eps": 1e-6},
        "like-for-like: the raw law with the modified policy's alpha and weight guard"),
    "ensemble": setting(
        {"policy": "existing", "theta0_step": 1e-12, "k_max": 4, "k_max_noise": 1,
         "diverged": f"x or theta non-finite or beyond {UNBOUNDED:g} at some sample",
         "statistic": "median over the bounded runs"},
        "issue 11 item 7: the existing logic (raw law, alpha = 1) is rounding-sensitive (its "
        "fate flips with a 1e-12 rad change of theta(0)), so a Table 5.17 cell is a statistic "
        "over runs from theta(0) + k*1e-12 rad, k = -K..K (K = 4; with disturbance K = 1 for "
        "each noise seed), in one batch"),
    "noise": setting(
        {"power": 0.01, "sample_time": 1e-3, "seeds": [23341, 1, 2, 3, 4]},
        "5.5.2.4: white Gaussian noise of power 0.01 at 1 ms on the plant input; MATLAB's "
        "generator cannot be matched (ERRATA): the table cell is the mean over these seeds"),
    "cases": setting(
        {"gain_down": 0.5, "gain_up": 2.0, "delay": 0.02},
        "the column heads of Tables 5.16, 5.17"),
    "figure_5_39_gains": setting(
        [0.04, 0.4], "Figure 5.39's caption prints 0.04; 0.4 (Figure 5.29) is shown beside it"),
    "hardware_counterpart": setting(
        {"theta0": 0.2, "pulse": {"t0": 5.0, "width": 0.1, "amplitude": 2.0}},
        "Figure 5.41 is a measurement: the counterpart starts where the rig's controller takes "
        "over (theta = 0.2 rad) with a short input pulse as the 'mild disturbance' — a "
        "simulation, not a measurement"),
}


# --- the frozen-weight stability map (5.5.3.1, Figure 5.37) -----------------------------------


def candidate_gains() -> dict:
    """``{1: GAINS["LQR"], 2: GAINS["SBL"]}`` as exact strings (repr of the floats)."""
    return {1: tuple(repr(float(v)) for v in GAINS["LQR"]),
            2: tuple(repr(float(v)) for v in GAINS["SBL"])}


@functools.lru_cache(maxsize=2)
def _map_functions(plant: str = "exact"):
    smap = das.stability_map(candidate_gains(), plant)
    exprs = {f"c{k}": e for k, e in enumerate(smap.first_column)}
    exprs["psi_printed"] = smap.psi_printed
    exprs["psi_num"] = smap.psi_numerator_printed
    for n, v in smap.deltas.items():
        exprs[n] = v
    f = generate("ch5_modified_routh", exprs, [das.W1, das.W2])
    return smap, f


def evaluate_map(w1, w2, plant: str = "exact") -> dict:
    """All first-column entries (``col`` [6, ...]), ψ as printed, the (5.166) numerator, the
    δ's and the largest real part of the numeric roots (``max_re``) at weights ``w1, w2``."""
    _, f = _map_functions(plant)
    w1, w2 = np.broadcast_arrays(np.asarray(w1, float), np.asarray(w2, float))
    with np.errstate(all="ignore"):
        r = f(w1, w2)
    col = np.array([np.broadcast_to(r[f"c{k}"], w1.shape) for k in range(6)], float)
    d = np.array([np.broadcast_to(r[n], w1.shape) for n in das.DELTA_NAMES], float)
    comp = np.zeros(w1.shape + (5, 5))
    comp[..., 0, :] = -np.moveaxis(d, 0, -1)
    comp[..., np.arange(1, 5), np.arange(4)] = 1.0
    max_re = np.linalg.eigvals(comp).real.max(axis=-1)
    return {"col": col, "psi": col[4],
            "psi_printed": np.broadcast_to(r["psi_printed"], w1.shape).astype(float),
            "psi_numerator": np.broadcast_to(r["psi_num"], w1.shape).astype(float),
            "deltas": d, "max_re": max_re, "routh_stable": np.all(col > 0, axis=0)}


def stable_box(lo: float, hi: float, n: int = 101) -> bool:
    """Whether every frozen-weight loop with ``w1, w2 in [lo, hi]`` is Hurwitz (Routh, grid)."""
    w = np.linspace(lo, hi, n)
    W1, W2 = np.meshgrid(w, w)
    return bool(np.all(evaluate_map(W1, W2)["routh_stable"]))


def frozen_poles(w1: float, w2: float, input_gain: float = 1.0) -> np.ndarray:
    """Closed-loop poles of the frozen-weight loop (ideal PIDs ``w1 C_1j + w2 C_2j``) from
    :func:`numeric.cips.closed_loop_poles` (the oracle of (5.163))."""
    g = w1 * np.asarray(GAINS["LQR"]) + w2 * np.asarray(GAINS["SBL"])
    C1, C2 = pids(g, None)
    return closed_loop_poles(C1, C2, model="thesis", set="exact", input_gain=input_gain)[0]


# --- the adaptive runs (5.5.3.2) ---------------------------------------------------------------


def simulate_candidates(cands, t, *, policy="raw", alpha=1.0, w0=1.0, eps=1e-6, clip=None,
                        median_window=5, flat_eps=0.5, damping=0.9, input_disturbance=0.0,
                        input_gain=1.0, input_delay=0, theta0=0.1, x0=0.0, kick=False,
                        cost=(2.0, 2.0)) -> na.AdaptiveResult:
    """The adaptive CIPS of (5.151)/(5.162) with **whole two-loop controllers** as candidates:
    ``cands = [(C_11, C_12), (C_21, C_22), ...]`` (cart PID, angle PID of candidate k; a part may
    be a zero PID), ``u_k = C_k2[e_θ] - C_k1[e_x]``, ``i = sum w_k u_k``.  Same plant, update
    rule, policies, keywords and result as :func:`numeric.adaptive.simulate_adaptive_cips`
    (``input_delay`` in whole samples; ``input_gain``, ``input_delay``, ``theta0``, ``alpha``
    and a ``[B, nt]`` ``input_disturbance`` batch the cases).

    Delegates to :func:`numeric.adaptive.simulate_adaptive_cips_designs` (the public entry point
    for whole designs) on the thesis's reduced plant."""
    kw = dict(policy=policy, alpha=alpha, w0=w0, eps=eps, clip=clip,
              median_window=median_window, flat_eps=flat_eps, damping=damping,
              input_disturbance=input_disturbance, input_gain=input_gain,
              input_delay=input_delay, theta0=theta0, x0=x0, kick=kick, cost=cost)
    return na.simulate_adaptive_cips_designs([tuple(c) for c in cands], t, set="exact",
                                             model="thesis", **kw)


def _grid(s: Settings) -> np.ndarray:
    T, dt = s.horizon, s.dt
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def scenario_batch(s: Settings, t: np.ndarray) -> dict:
    """The cases of Tables 5.16/5.17, Figure 5.39 and the Figure 5.41 counterpart as one batch:
    keys, input gains, delays (samples), θ(0) and the input disturbance [B, nt] (one noise case
    per seed; the counterpart's pulse)."""
    c = s.cases
    nz = s.noise
    hw = s.hardware_counterpart
    dt = s.dt
    th0 = s.theta0
    keys, gain, delay, dist, theta0 = [], [], [], [], []

    def add(key, g=1.0, d=0, n=None, th=th0, sig=None):
        keys.append(key)
        gain.append(g)
        delay.append(d)
        theta0.append(th)
        if n is not None:
            sig = na.band_limited_white_noise(t, nz["power"], nz["sample_time"], n)
        dist.append(np.zeros(t.size) if sig is None else sig)

    add("nominal")
    for seed in nz["seeds"]:
        add(f"noise/{seed}", n=seed)
    add("gain_0.5", g=c["gain_down"])
    add("gain_2", g=c["gain_up"])
    add("delay_0.02", d=int(round(c["delay"] / dt)))
    for g in s.figure_5_39_gains:
        add(f"gain_{g}", g=g)
    pu = hw["pulse"]
    add("hardware", th=hw["theta0"],
        sig=np.where((t >= pu["t0"]) & (t < pu["t0"] + pu["width"]), pu["amplitude"], 0.0))
    return {"keys": keys, "input_gain": gain, "input_delay": delay, "theta0": theta0,
            "input_disturbance": np.stack(dist)}


def _policy_kwargs(s: Settings, name: str) -> dict:
    if name == "sum":
        return {"policy": "raw", "alpha": 0.0}
    v = dict(s[name])
    clip = v.pop("clip")
    kw = {"policy": "modified" if name == "modified" else "raw", "clip": None if clip is None
          else tuple(clip), **v}
    return kw


@functools.lru_cache(maxsize=2)
def _runs_cached(key: str) -> dict:
    return run_policies(Settings.from_key(key))


def runs(s: Settings) -> dict:
    """:func:`run_policies`, cached on the settings (their JSON text)."""
    return _runs_cached(Settings.of(s).key())


def _slice(r: na.AdaptiveResult, sl: slice) -> na.AdaptiveResult:
    return na.AdaptiveResult(t=r.t, y=r.y[sl], i=r.i[sl], p=r.p[sl], e=r.e[sl], u=r.u[sl],
                             w=r.w[sl], discarded=r.discarded[sl], diverged_at=r.diverged_at[sl],
                             settings=r.settings)


def run_policies(s: Settings) -> dict:
    """Every policy on every case: ``{"t", "keys", "res": {policy: AdaptiveResult}, "idx":
    {policy: {case key: indices or None}}}``.  Three batched calls: the modified policy, the
    existing logic (raw, unguarded) and the guarded raw law together with the fixed sum (the same
    guard; α = 0 holds w = (1, 1), inside it)."""
    t = _grid(s)
    sc = scenario_batch(s, t)
    B = len(sc["keys"])
    N = s.derivative_filter["N"]
    cands = [pids(GAINS["LQR"], N), pids(GAINS["SBL"], N)]
    batch = {k: sc[k] for k in ("input_gain", "input_delay", "theta0", "input_disturbance")}
    res = {}
    for name in ("modified", "existing"):
        res[name] = simulate_candidates(cands, t, **batch, **_policy_kwargs(s, name))
    kw = _policy_kwargs(s, "existing_guarded")
    both = {k: np.concatenate([np.asarray(v)] * 2) for k, v in batch.items()}
    kw["alpha"] = np.concatenate([np.full(B, kw["alpha"]), np.zeros(B)])
    r = simulate_candidates(cands, t, **both, **kw)
    res["existing_guarded"] = _slice(r, slice(0, B))
    res["sum"] = _slice(r, slice(B, 2 * B))
    bound = s.divergence_bound
    idx = {name: {k: regulation_indices(t, res[name].y[b], SIGNALS, bound=bound)
                  for b, k in enumerate(sc["keys"])}
           for name in POLICIES}
    return {"t": t, "keys": sc["keys"], "res": res, "idx": idx, "cands": cands,
            "ensemble": run_ensemble(s, t, sc, cands)}


def ensemble_plan(s: Settings) -> list[tuple]:
    """The runs of the Table 5.17 ensemble, ``(case, key, k)``: each table case's scenario key
    (``noise/<seed>`` for every seed of the disturbance case) from θ(0) + k·step, k = -K..K."""
    e = s.ensemble
    plan = []
    for case in CASES:
        keys = ([f"noise/{sd}" for sd in s.noise["seeds"]] if case == "noise"
                else [case])
        K = e["k_max_noise"] if case == "noise" else e["k_max"]
        plan += [(case, key, k) for key in keys for k in ensemble.perturbations(K)]
    return plan


def run_ensemble(s: Settings, t: np.ndarray, sc: dict, cands: list) -> dict:
    """Every run of :func:`ensemble_plan` in one batch (the policy of setting ``ensemble``):
    ``{case: [{"key", "k", "theta0", "idx" (None: diverged)}]}``."""
    e = s.ensemble
    plan = ensemble_plan(s)
    rows = [sc["keys"].index(key) for _c, key, _k in plan]
    th0 = np.array([sc["theta0"][b] + e["theta0_step"] * k
                    for b, (_c, _key, k) in zip(rows, plan, strict=True)])
    batch = {"input_gain": [sc["input_gain"][b] for b in rows],
             "input_delay": [sc["input_delay"][b] for b in rows], "theta0": th0,
             "input_disturbance": sc["input_disturbance"][rows]}
    res = simulate_candidates(cands, t, **batch, **_policy_kwargs(s, e["policy"]))
    out: dict = {}
    for b, (case, key, k) in enumerate(plan):
        out.setdefault(case, []).append({"key": key, "k": k, "theta0": float(th0[b]),
                                         "idx": regulation_indices(
                                             t, res.y[b], SIGNALS, bound=s.divergence_bound)})
    return out


def ensemble_cell(members: list[dict], sig: str, k: str) -> dict:
    """:func:`numeric.ensemble.stats` of one index over a case's ensemble members."""
    return ensemble.stats(None if m["idx"] is None else m["idx"][sig][k] for m in members)


def ensemble_note(s: Settings, members: list[dict], sig: str, k: str) -> str:
    """How many runs of the cell's ensemble diverge, and the range and median of the bounded."""
    e = s.ensemble
    st = ensemble_cell(members, sig, k)
    seeds = sorted({m["key"].split("/")[1] for m in members if m["key"].startswith("noise/")},
                   key=int)
    ks = sorted({m["k"] for m in members})
    who = (f"seeds {', '.join(seeds)}; " if seeds else "") + (
        f"theta(0) + k*{e['theta0_step']:g} rad, k = {ks[0]}..{ks[-1]}")
    return ensemble.describe(st, runs_of="the existing logic", who=who, diverged=e["diverged"],
                             q=k, sig=sig)


def policy_cell(R: dict, pol: str, case: str, sig: str, k: str, seeds: list) -> float:
    """A cell of policy ``pol``: the ensemble median for the ensemble's policy (the existing
    logic), else :func:`table_cell` of its run."""
    if pol == R.get("ensemble_policy", "existing") and "ensemble" in R:
        return ensemble_cell(R["ensemble"][case], sig, k)["median"]
    return table_cell(R["idx"][pol], case, sig, k, seeds)


def noise_stats(idx: dict, seeds: list) -> dict | None:
    """Mean, min, max over the noise seeds of every index ({sig: {index: {...}}}); None if a
    seed's run is unbounded (the mean is then unbounded)."""
    vals = [idx[f"noise/{sd}"] for sd in seeds]
    if any(v is None for v in vals):
        return None
    return {sig: {k: {"mean": float(np.mean([v[sig][k] for v in vals])),
                      "min": float(np.min([v[sig][k] for v in vals])),
                      "max": float(np.max([v[sig][k] for v in vals]))}
                  for k in INDICES} for sig in SIGNALS}


def table_cell(idx: dict, case: str, sig: str, k: str, seeds: list) -> float:
    """One regenerated cell: the case's index (the seed mean for ``noise``), ``inf`` when the run
    is unbounded."""
    if case == "noise":
        st = noise_stats(idx, seeds)
        return np.inf if st is None else st[sig][k]["mean"]
    v = idx[case]
    return np.inf if v is None else v[sig][k]


def percentage(mod: float, ext: float) -> float:
    """The closing paragraph's formula: ``100 ISE_x(Table 5.16) / ISE_x(Table 5.17)``."""
    if not np.isfinite(mod):
        return np.inf
    return 0.0 if not np.isfinite(ext) else 100.0 * mod / ext


# --- the study -------------------------------------------------------------------------------


def _used(s: Settings, *names) -> dict:
    base = ("model", "candidates", "horizon", "dt", "theta0", "derivative_filter", "gravity",
            "actuator_gain", "cases", "noise", "divergence_bound")
    return s.pick(*base + names)


@study(CHAPTER, "modified", title="5.5.3 Modified adaptive policy for CIPS", settings=SETTINGS)
def modified_policy(s: Settings) -> StudyOutput:
    out = StudyOutput()
    _psi_section(out, s)
    R = runs(s)
    seeds = s.noise["seeds"]
    _tables(out, s, R, seeds)
    _figures(out, s, R)
    _hardware(out, s, R)
    return out


def _psi_section(out: StudyOutput, s: Settings) -> None:
    g = s.psi_grid
    st = s.pick("psi_grid", "psi_pid", "model", "candidates", "gravity", "actuator_gain")
    smap, _ = _map_functions("exact")
    cmp = das.compare_printed()
    # the map on (0, 1]^2
    w = np.linspace(0.0, 1.0, g["map_n"])[1:]
    W1, W2 = np.meshgrid(w, w)
    m = evaluate_map(W1, W2)
    psi_pos = m["psi"] > 0
    stable = m["routh_stable"]
    roots_stable = m["max_re"] < 0
    agree = int(np.sum(stable == roots_stable))
    out.value("C5.37/psi-positive", "true" if bool(np.all(psi_pos)) else "false", settings=st,
              note=f"ψ > 0 at {int(psi_pos.sum())} of {psi_pos.size} grid points of (0, 1]^2")
    out.value("C5.37/stable", "true" if bool(np.all(stable)) else "false", settings=st,
              note=f"Routh-stable at {int(stable.sum())} of {stable.size} grid points; ψ > 0 but "
                   f"unstable at {int(np.sum(psi_pos & ~stable))}")
    sym_same = sp.simplify(smap.psi - smap.psi_printed) == 0
    guard = s.modified["clip"]
    box_ok = stable_box(*guard)
    rows = [
        ["printed δ's (5.163) = derived polynomial", "yes" if cmp["match"] else "no"],
        ["ψ as printed (5.165) = derived s^1 entry", "yes" if sym_same else "no"],
        ["grid points in (0, 1]^2", {"value": psi_pos.size}],
        ["ψ > 0", {"value": int(psi_pos.sum())}],
        ["Routh-stable (every first-column entry > 0)", {"value": int(stable.sum())}],
        ["ψ > 0 but unstable", {"value": int(np.sum(psi_pos & ~stable))}],
        ["(5.166) numerator > 0 but unstable",
         {"value": int(np.sum((m["psi_numerator"] > 0) & ~stable))}],
        ["Routh verdict = numeric-roots verdict", {"value": agree}],
        ["smallest w1 = w2 that is stable (diagonal)",
         {"value": float(w[np.argmax(np.diag(stable))])}],
        [f"guard box [{guard[0]}, {guard[1]}]^2 Routh-stable", "yes" if box_ok else "no"],
    ]
    for k, lab in enumerate(das.ROW_LABELS):
        rows.append([f"first-column {lab} <= 0 at", {"value": int(np.sum(m["col"][k] <= 0))}])
    out.table("Figure 5.37 stability", "Frozen-weight stability of (5.163) on (0, 1]^2 "
              f"(step {1.0 / (g['map_n'] - 1):g}): ψ against every Routh first-column entry",
              ["quantity", "value"], rows,
              notes="ERRATA: ψ > 0 (5.166) is necessary, not sufficient.")
    # Figure 5.37: (a) ψ lines, (b) the map, (c) max real part of the roots (oracle)
    wl = np.linspace(0.0, g["w_max"], g["n"])[1:]
    lines, re_lines = [], []
    for w2 in (0.05, 0.1, 0.25, 0.5, 1.0):
        mm = evaluate_map(wl, np.full_like(wl, w2))
        ok = np.isfinite(mm["psi"]) & (np.abs(mm["psi"]) < 5e3)
        lines.append({"label": f"w2 = {w2}", "x": wl[ok], "y": mm["psi"][ok]})
        re_lines.append({"label": f"w2 = {w2}", "x": wl, "y": mm["max_re"]})
    pa = panel("(a) ψ(w1, w2), s^1 entry of (5.164)", "w1", "ψ",
               lines + [{"label": "ψ = 0", "x": [0, g["w_max"]], "y": [0, 0], "style": "k:"}])
    bad = ~stable & psi_pos
    neg = ~psi_pos
    unst = ~stable & ~bad
    points = [{"label": lab, "x": W1[mask], "y": W2[mask], "style": sty}
              for mask, lab, sty in ((bad, "ψ > 0 but unstable", "r."), (neg, "ψ <= 0", "kx"),
                                     (unst & ~neg, "unstable", "b.")) if mask.any()]
    lo, hi = guard
    points.append({"label": "weight guard (modified policy)", "x": [lo, hi, hi, lo, lo],
                   "y": [lo, lo, hi, hi, lo], "style": "g-"})
    pb = panel("(b) unstable weights (Routh: some first-column entry <= 0)", "w1", "w2", points,
               xlim=[0, 1], ylim=[0, 1])
    pc = panel("(c) oracle: max Re(root) of (5.163)", "w1", "max Re(s)",
               re_lines + [{"label": "0", "x": [0, g["w_max"]], "y": [0, 0], "style": "k:"}])
    out.figure("Figure 5.37", "ψ vs w1 and w2 for CIPS, and where the loop is actually stable",
               [pa, pb, pc], layout=[1, 3],
               note="Candidates LQR-PID [1] (w1) and SBL-PID (w2), ideal PIDs, thesis plant "
                    "(exact set). Red: ψ > 0 although a Routh entry is negative.")
    out.artifact("Figure 5.37", "regenerated")
    bad_rows = [lab for k, lab in enumerate(das.ROW_LABELS)
                if np.any((m["col"][k] <= 0) & psi_pos & ~stable)]
    wmax_bad = float(max(W1[bad].max(), W2[bad].max())) if bad.any() else 0.0
    out.section("5.5.3.1: ψ > 0 is necessary, not sufficient",
                *_psi(smap, cmp, rows, bad_rows, wmax_bad))


def _psi(smap, cmp, rows, bad_rows, wmax_bad) -> list[dict]:
    sub = content.sub
    vals = {r[0]: r[1]["value"] if isinstance(r[1], dict) else r[1] for r in rows}
    return [
        content.p("(5.163) is derived as the numerator of 1 − P1 (w1 C", sub("11"), " + w2 C",
                  sub("21"), ") + P2 (w1 C", sub("12"), " + w2 C", sub("22"), ") times "
                  "s³(s² − a2); the printed δ's "
                  f"{'agree' if cmp['match'] else 'do not agree'} with it symbolically. With "
                  "the two candidates it is:"),
        content.ul(*[content.equation(n, sp.N(v, 6)) for n, v in smap.deltas.items()]),
        content.p("ψ is the s¹ entry of the Routh array; the thesis checks only ψ > 0 and "
                  "concludes stability on [0, 1]². On the grid ψ > 0 at "
                  f"{vals['ψ > 0']} of {vals['grid points in (0, 1]^2']} points, but the loop "
                  f"is Routh-stable at only {vals['Routh-stable (every first-column entry > 0)']}"
                  f": at {vals['ψ > 0 but unstable']} points ψ > 0 while the "
                  f"{', '.join(bad_rows) or '-'} entry is not positive (all of them with "
                  f"max(w1, w2) ≤ {wmax_bad:.3g}). The Routh verdict agrees with the numeric "
                  f"roots at {vals['Routh verdict = numeric-roots verdict']} points."),
    ]


def _tables(out: StudyOutput, s: Settings, R: dict, seeds: list) -> None:
    idx = R["idx"]
    specs = (("T5.16", "Table 5.16", "modified", "Proposed Adaptive Logic with Median filter",
              ("sum",)),
             ("T5.17", "Table 5.17", "existing", "Existing Adaptive control logic [2]",
              ("existing_guarded", "sum")))
    cells = {}
    for tag, tab, pol, title, extra in specs:
        st = _used(s, pol, *(("ensemble",) if pol == s.ensemble["policy"] else ()))
        rows = []
        for k in INDICES:
            row = [k]
            for case in CASES:
                for sig in SIGNALS:
                    v = policy_cell(R, pol, case, sig, k, seeds)
                    cid = f"{tag}/{case}/{sig}/{k}"
                    if pol == s.ensemble["policy"]:
                        note = ensemble_note(s, R["ensemble"][case], sig, k)
                    else:
                        note = "" if np.isfinite(v) else (
                            "the run diverged (non-finite or |x|, |θ| > "
                            f"{s.divergence_bound:g}): the index is unbounded")
                    out.value(cid, v, settings=st, note=note)
                    cells[cid] = v
                    row.append({"claim": cid})
            rows.append(row)
        for e in extra:
            for k in INDICES:
                row = [f"{k}: {POLICIES[e]}"]
                for case in CASES:
                    for sig in SIGNALS:
                        v = table_cell(idx[e], case, sig, k, seeds)
                        row.append({"value": v if np.isfinite(v) else "unbounded"})
                rows.append(row)
        out.table(tab, f"{title} (regenerated; extra rows: {', '.join(POLICIES[e] for e in extra)}"
                  ", not printed)", ["Perf. Indices"] + [f"{CASE_LABELS[c]} {g}" for c in CASES
                                                         for g in ("x", "θ")], rows,
                  notes=f"{POLICIES[pol]}; thesis plant, θ(0) = 0.1 rad, 10 s, N = 100; 'With "
                        f"dist.' = mean over the noise seeds {seeds}; unbounded runs = inf."
                        + (" The existing logic is rounding-sensitive: its cells are the median "
                           "of the bounded runs of an ensemble (setting 'ensemble'; each cell's "
                           "note gives how many runs diverge and the range); inf = every run "
                           "diverged." if pol == s.ensemble["policy"] else ""))
        out.artifact(tab, "regenerated")
    # the percentages of the closing paragraph
    st = _used(s, "modified", "existing", "ensemble")
    pct = {}
    for case in CASES:
        p = percentage(cells[f"T5.16/{case}/x/ISE"], cells[f"T5.17/{case}/x/ISE"])
        pct[case] = p
        out.value(PERCENT_IDS[case], p, settings=st,
                  note="100 ISE_x(T5.16)/ISE_x(T5.17) of the regenerated tables"
                       + ("; every run of the existing logic's ensemble diverges there" if p == 0.0
                          else ""))
    fin = {c: p for c, p in pct.items() if np.isfinite(p) and p > 0}
    best = min(fin, key=fin.get) if fin else "none"
    out.value("P5.5.3/best-case", best, settings=st,
              note="the case with the smallest regenerated ratio (the existing logic's "
                   "ensemble median bounded)")
    # like-for-like percentages and the noise statistics (not printed)
    rows = []
    for case in CASES:
        m = cells[f"T5.16/{case}/x/ISE"]
        g = table_cell(idx["existing_guarded"], case, "x", "ISE", seeds)
        fs = table_cell(idx["sum"], case, "x", "ISE", seeds)
        rows.append([CASE_LABELS[case], {"value": pct[case]},
                     {"value": percentage(m, g)}, {"value": percentage(m, fs)}])
    out.table("Table 5.16 percentages", "ISE_x ratios in percent: modified / existing (printed "
              "formula), modified / existing guarded, modified / fixed sum",
              ["case", "/ existing [2] (α = 1)", "/ existing, guarded", "/ fixed sum"], rows)
    rows = []
    for pol in POLICIES:
        stt = noise_stats(idx[pol], seeds)
        for sig in SIGNALS:
            if pol == s.ensemble["policy"]:
                st_ = ensemble_cell(R["ensemble"]["noise"], sig, "ISE")
                rows.append([POLICIES[pol] + f" (ensemble: {st_['diverged']} of {st_['n']} "
                             "runs diverge; median)", sig, {"value": st_["median"]},
                             {"value": st_["min"]}, {"value": st_["max"]}])
                continue
            if stt is None:
                rows.append([POLICIES[pol], sig, "unbounded for some seed", "", ""])
                continue
            v = stt[sig]["ISE"]
            rows.append([POLICIES[pol], sig, {"value": v["mean"]}, {"value": v["min"]},
                         {"value": v["max"]}])
    out.table("Table 5.16 noise", f"ISE with the Gaussian input disturbance over seeds {seeds}",
              ["policy", "signal", "mean", "min", "max"], rows)
    out.section("5.5.3.2: what the regenerated tables say", *_tables_text(R, pct, seeds))


def _fmt(v) -> str:
    return "unbounded" if not np.isfinite(v) else f"{v:.4g}"


def _tables_text(R, pct, seeds) -> list[dict]:
    table = [[CASE_LABELS[case]]
             + [_fmt(policy_cell(R, p, case, "x", "ISE", seeds)) for p in POLICIES]
             + [_fmt(pct[case])] for case in CASES]
    out = [
        content.p("ISE of x per case: the modified policy, the existing logic [2] as the thesis "
                  "runs it (raw law, α = 1, no guard), the same law guarded like the modified "
                  "policy, and the fixed sum of the two candidates (α = 0: the starting "
                  "controller of every adaptive run)."),
        content.table(["case", *POLICIES.values(), "printed formula (%)"], table),
    ]
    idx = R["idx"]
    div = [CASE_LABELS[c] for c in CASES
           if not np.isfinite(policy_cell(R, "existing", c, "x", "ISE", seeds))]
    part = [f"{CASE_LABELS[c]} ({st['diverged']} of {st['n']})" for c in CASES
            for st in [ensemble_cell(R["ensemble"][c], "x", "ISE")] if 0 < st["diverged"] < st["n"]]
    rel = [table_cell(idx["modified"], c, "x", "ISE", seeds)
           / table_cell(idx["sum"], c, "x", "ISE", seeds) - 1.0 for c in CASES]
    rel = [r for r in rel if np.isfinite(r)]
    if rel:
        out.append(content.p(
            "The existing logic (α = 1) is a statistic over its ensemble (the median of the "
            f"bounded runs); every run diverges in: {', '.join(div) or 'no case'} (its "
            f"percentage is then 0); some runs diverge in: {', '.join(part) or 'no case'}. "
            "ISE of x of the modified policy relative to the fixed sum: "
            f"{min(rel) * 100:+.1f} % to {max(rel) * 100:+.1f} % over the bounded cases "
            "(negative: the modified policy is better than the sum of the candidates it starts "
            "from)."))
    return out


def _panels(t, series_of, keys, labels) -> list[dict]:
    panels = []
    for sig, ylabel, title in (("x", "x (m)", "cart position"), ("theta", "θ (rad)",
                                                                  "pendulum angle"),
                               ("i", "i (V)", "control signal"), ("w", "w", "weights")):
        lines = [series(t, y, f"{lab}{sl}", None) for key, lab in zip(keys, labels, strict=True)
                 for y, sl in series_of(sig, key) if np.all(np.isfinite(y))]
        panels.append(panel(title, "t (s)", ylabel, lines))
    return panels


def _series_fn(R):
    keys = R["keys"]

    def fn(sig, key):
        pol, case = key
        r = R["res"][pol]
        b = keys.index(case)
        if R["idx"][pol][case] is None:  # diverged: omitted from every panel
            return []
        if sig == "x":
            return [(r.y[b, 0], "")]
        if sig == "theta":
            return [(r.y[b, 1], "")]
        if sig == "i":
            return [(r.i[b], "")]
        if pol == "sum":
            return []
        return [(r.w[b, 0], " w1"), (r.w[b, 1], " w2")]
    return fn


def _figures(out: StudyOutput, s: Settings, R: dict) -> None:
    t = R["t"]
    fn = _series_fn(R)
    seed0 = s.noise["seeds"][0]
    pols = ("modified", "existing", "sum")
    short = {"modified": "modified", "existing": "existing [2]", "sum": "fixed sum"}
    panels = []
    for case, tag in (("nominal", "without disturbance"), (f"noise/{seed0}",
                                                           f"with disturbance (seed {seed0})")):
        ps = _panels(t, fn, [(p, case) for p in pols], [short[p] for p in pols])
        for p in ps:
            p["title"] = f"{p['title']}, {tag}"
        panels += ps
    out.figure("Figure 5.38", "Response of CIPS without and with disturbance", panels,
               layout=[2, 4], note="The traces are single runs (θ(0) as set); the existing "
                                   "logic's fate is rounding-sensitive (Table 5.17 gives its "
                                   "ensemble statistics); unbounded runs are omitted.")
    out.artifact("Figure 5.38", "regenerated")
    panels = []
    cases = [f"gain_{g}" for g in s.figure_5_39_gains] + ["delay_0.02"]
    for case in cases:
        ps = _panels(t, fn, [(p, case) for p in pols], [short[p] for p in pols])
        for p in ps:
            p["title"] = f"{p['title']}, {case.replace('_', ' ')}"
        panels += ps
    verdict = []
    for g in s.figure_5_39_gains:
        mx = float(np.max(frozen_poles(1.0, 1.0, g).real))
        verdict.append(f"input gain {g}: fixed-sum loop {'stable' if mx < 0 else 'UNSTABLE'} "
                       f"(max Re pole {mx:.3g})")
    for case in cases:
        ok = [short[p] for p in pols if R["idx"][p][case] is not None]
        verdict.append(f"{case.replace('_', ' ')}: bounded runs: {', '.join(ok) or 'none'}")
    out.figure("Figure 5.39", "Response of CIPS with input gain 0.04 (as printed), 0.4 and input "
               "time delay 0.02 s", panels, layout=[3, 4],
               note="; ".join(verdict) + ". Unbounded runs are omitted.")
    out.artifact("Figure 5.39", "regenerated")


def _hardware(out: StudyOutput, s: Settings, R: dict) -> None:
    hw = s.hardware_counterpart
    pu = hw["pulse"]
    ps = _panels(R["t"], _series_fn(R), [("modified", "hardware"), ("existing", "hardware")],
                 ["simulation: modified", "simulation: existing [2]"])
    out.figure("Figure 5.41", "SIMULATION, NOT A MEASUREMENT: counterpart of the real-time CIPS "
               "response (modified vs existing adaptive logic)", ps, layout=[1, 4],
               note=f"Thesis linear plant from θ(0) = {hw['theta0']} rad with an input pulse of "
                    f"{pu['amplitude']} V for {pu['width']} s at t = {pu['t0']} s; the thesis's "
                    "figure is a hardware measurement. Unbounded runs are omitted.")
    out.artifact("Figure 5.41", "simulated-counterpart",
                 "hardware measurement; a linear-plant simulation of the two policies is shown")
