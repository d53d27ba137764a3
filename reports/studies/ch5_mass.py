"""Section 5.4 regenerated: the cart-mass bounds (Routh + Krishnamurthi), Tables 5.2-5.4 and
Figures 5.3-5.9, 5.11-5.13.

Reads like the section:

1. **Steps 1-3** (5.19)-(5.35): the two-loop quintic with the total cart mass ``M_c`` symbolic
   and its Routh array (:mod:`derive.cips_mass`, :mod:`derive.routh`).  ERRATA: (5.19) omits the
   actuator gain ka = 15 and the s^1-row condition is ``p2 Θ Γ − p4 Γ^2 − p0 Θ^2 ≥ 0``.
2. **Steps 4-5** (5.36)-(5.55) for the LQR-PID (5.17) and the SBL-PID (5.18):

   * the printed quadratics (5.36)/(5.46) as *printed reading* (``regenerated``: (5.19)-(5.23)
     as printed — no ka, g = 9.8 of Table 5.1 — and the condition (5.30)) and *corrected*
     (ka = 15, g = 9.81).  Neither reproduces them (nor does any other reading tried);
   * what follows from the printed quadratics is the thesis's own arithmetic: (5.36) -> (5.37)
     normalisation, the roots, ``ΔM_c = M_c − 2.4`` and the cases (5.40)-(5.44), (5.50)-(5.54)
     (``downstream``);
   * the bounds (5.45)/(5.55) themselves: the exact Hurwitz set of ``M_c``
     (:func:`derive.routh.hurwitz_intervals`): only the positive root of the corrected quadratic
     is a stability limit; the lower end is ``M_c = −m`` (the leading coefficient vanishes), so
     every positive mass below the upper limit is stable.
3. **Simulation** (Tables 5.2, 5.3, Figures 5.4-5.9): the linear two-loop loop
   ``u = C1[x] − C2[θ]`` (which gives 1 − P1 C1 + P2 C2 = 0) of
   :func:`numeric.cips.simulate_two_loop`, θ(0) = 0.1 rad, 10 s, derivative filter N = 100
   acting on the measurement (no derivative kick).  Table 5.2 regenerates best on
   the approximated plant, Table 5.3 on the exact one (both are computed; the notes give the
   other).
4. **Actuator rating** (5.59)-(5.63): the printed arithmetic (it uses gravity for a horizontal
   cart and the 40 N span for a peak force: ERRATA).
5. **Hardware** (Table 5.4, Figures 5.11-5.13): simulated counterparts, labelled as such.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from derive import cips_mass as cm
from reports import content
from reports.kit import panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"

CONTROLLERS = {"LQR": cm.GAINS_LQR, "SBL": cm.GAINS_SBL}
LABELS = {"LQR": "LQR-PID (5.17)", "SBL": "SBL-PID (5.18)"}
MC0 = 2.4

#: The printed quadratics (5.36) and (5.46): coefficients of M_c^2, M_c, 1.
PRINTED_QUADRATIC = {
    "LQR": ("-8.4639e30", "-1.0059e32", "2.1467e33"),
    "SBL": ("-2.9348e50", "-2.8079e53", "3.8432e54"),
}
#: The printed normalised quadratics (5.37) and (5.47) (f = -M^2 + b1 M + b0).
PRINTED_NORMALISED = {"LQR": ("-11.8843", "253.6351"), "SBL": ("-956.7615", "13095")}
#: The cases (5.40)-(5.44) and (5.50)-(5.54): equation -> M_c.
CASES = {
    "LQR": {"5.40": -23, "5.41": -2, "5.42": 3, "5.43": 4.3, "5.44": 12},
    "SBL": {"5.50": -971, "5.51": -23, "5.52": 4.3, "5.53": 12, "5.54": 14},
}
EQ = {  # equation numbers per controller: quadratic, normalised, lower, upper, bound
    "LQR": {"quad": "5.36", "norm": "5.37", "lo": "5.38", "hi": "5.39", "bound": "5.45"},
    "SBL": {"quad": "5.46", "norm": "5.47", "lo": "5.48", "hi": "5.49", "bound": "5.55"},
}

#: (5.58): the additional masses; Table 5.2 (LQR) and 5.3 (SBL) rows.
DMC_558 = (0.0, -1.4, 1.0, 1.9, 8.5, 8.7, 9.6, 11.0)
ROWS = {"LQR": (0.0, -1.4, 1.0, 1.9, 8.5, 8.7, 9.6),
        "SBL": (0.0, -1.4, 1.9, 9.6, 11.0, 11.5, 12.0)}
TABLE_ID = {"LQR": "Table 5.2", "SBL": "Table 5.3"}
HW_ROWS = (0.0, 0.5, 1.0, 1.9)  # Table 5.4 (LQR-PID, hardware)
SIGNALS = ("x", "theta", "u")
RAIL, ANGLE = 0.5, 0.2  # 5.4.1: cart rail +-0.5 m, |theta| < 0.2 rad

SETTINGS = {
    "g": setting(9.81, "ERRATA: g = 9.81 reproduces the printed coefficients (Table 5.1: 9.8)"),
    "ka": setting(15.0, "5.4.1 / [1]: actuator gain 15 multiplies b1 and b2 (ERRATA); (5.19) "
                  "omits it"),
    "bound_model": setting("approx", "Section 5.4 uses the approximated set (m^2 l^2 "
                           "neglected, (5.9), (5.12)); the exact set is given in the notes"),
    "printed_reading": setting(
        "(5.19)-(5.23) as printed (approximated model, no ka, g = 9.8) with the condition "
        "(5.30)", "the 'regenerated' value of the printed quadratics: the thesis's formula as "
        "printed; 'corrected' adds ka = 15 and g = 9.81"),
    "horizon": setting(10.0, "ERRATA: the simulation tables regenerate with a 10 s horizon"),
    "dt": setting(1e-3, "grid of the exact (matrix-exponential) discretisation of the linear "
                  "closed loop (numeric.cips.simulate_two_loop); the maxima are over the samples"),
    "theta0": setting(0.1, "5.4.1: 'initial angle theta_0 = 0.1 rad'; all other states zero"),
    "derivative_filter": setting(
        100.0, "ERRATA: N = 100, Kd N s/(s + N), on the measurement with its state started at "
        "the initial measurement (no derivative kick): u(0) = -Kp2 theta(0), the printed u"),
    "loop": setting("u = C1[x] - C2[theta], reference 0",
                    "the sign structure of (5.14): 1 - P1 C1 + P2 C2 = 0"),
    "sim_model_T5.2": setting(
        "approx", "Table 5.2 (LQR-PID) regenerates within 0.5 % on the approximated plant "
        "(exact plant: 0.6-1.2 %) except its dMc = -1.4 row"),
    "sim_model_T5.3": setting(
        "exact", "Table 5.3 (SBL-PID) regenerates on the exact linear plant (ERRATA); the "
        "approximated plant is 0.5-0.7 % off"),
    "sim_model_figures": setting(
        "as the table of the same cases; Figs 5.8, 5.9, 5.11-5.13: exact",
        "the exact linear plant (5.5)-(5.6) is the more faithful one where no table decides"),
    "delta_l": setting({"value": 0.08, "J": "unchanged"},
                       "5.4.1 (iv): l = 0.4 + 0.08 m; J (about the centre of mass) not restated"),
    "force_span": setting([7.5, 15.0, 22.5],
                          "5.4.1 (iv): 'actual force is 15 N ... +-50 %': the actuator gain ka"),
    "rating": setting({"F": 40.0, "a": 9.81, "m_b": 0.1},
                      "(5.59)-(5.61) as printed (ERRATA: gravity for a horizontal cart, the "
                      "40 N span of (5.56) for a peak force)"),
}


# --- the bounds -------------------------------------------------------------------------------


def bounds(gains, model: str, g: float, ka: float) -> dict:
    """The exact stability bounds and the s^1-row quadratic of one controller."""
    b = cm.mass_bound(gains, model=model, params={"g": g, "ka": ka})
    return {"bound": b, "quad": [float(c) for c in b.condition.coefficients],
            "norm": [float(c) for c in b.condition.normalised()],
            "roots": b.condition.roots, "intervals": b.stable_intervals}


def printed_reading(gains) -> dict:
    """(5.19)-(5.23) exactly as printed (no ka, Table 5.1's g = 9.8) with the condition (5.30)."""
    loop = cm.loop_polynomial(gains, model="printed", params={"g": "9.8"})
    c = cm.s1_condition(loop)
    return {"quad": [float(v) for v in c.coefficients],
            "norm": [float(v) for v in c.normalised()], "roots": c.roots}


def max_real_part(gains, masses, model="approx", g=9.81, ka=15.0) -> np.ndarray:
    """Largest real part of the quintic's roots at each mass (numeric check of the bound)."""
    loop = cm.loop_polynomial(gains, model=model, params={"g": g, "ka": ka})
    lin = [(float(c.subs(cm.Mc, 0)), float(sp.diff(c, cm.Mc))) for c in loop.coeffs]
    out = []
    for mass in np.atleast_1d(masses):
        out.append(max(np.roots([a + b * mass for a, b in lin]).real))
    return np.array(out)


# --- the two-loop linear simulation (numeric.cips) ------------------------------------------

#: study model name -> numeric.cips.simulate_two_loop(model=, set=, damping=)
SIM_MODELS = {
    "approx": {"model": "thesis", "set": "approximated", "damping": None},
    "exact": {"model": "linearised", "set": "exact", "damping": False},
}


def simulate_cases(cases: list[dict], settings: Settings) -> dict:
    """Simulate a batch of cases ``{"gains", "Mc", "l", "ka", "model"}`` with
    :func:`numeric.cips.simulate_two_loop` (linear, exact discretisation): t, x, theta, u [B, nt].

    ``approx``: the thesis's reduced plants P1 = b1/s^2, P2 = b2/(s^2 - a2), approximated set;
    ``exact``: the linearisation (5.3)-(5.4) without friction (b = d = 0, as from (5.5) on).
    Both PIDs: filtered derivative N on the measurement, no derivative kick.
    """
    from numeric.cips import simulate_two_loop, table_5_1
    from numeric.simulate import PID

    settings = Settings.of(settings)
    T = float(settings.horizon)
    dt = float(settings.dt)
    N = float(settings.derivative_filter)
    th0 = float(settings.theta0)
    base = table_5_1(g=float(settings.g), ka=float(settings.ka))
    t = np.linspace(0.0, T, int(round(T / dt)) + 1)
    out = {k: np.empty((len(cases), t.size)) for k in ("x", "theta", "u")}
    for name, kw in SIM_MODELS.items():
        idx = [i for i, c in enumerate(cases) if c["model"] == name]
        if not idx:
            continue
        c1, c2, params = [], [], []
        for i in idx:
            Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = (float(v) for v in cases[i]["gains"])
            c1.append(PID(Kp1, Ki1, Kd1, N=N, derivative="measurement"))
            c2.append(PID(Kp2, Ki2, Kd2, N=N, derivative="measurement"))
            params.append(base.replace(Mc=float(cases[i]["Mc"]),
                                       l=float(cases[i].get("l", base.l)),
                                       ka=float(cases[i].get("ka", base.ka))))
        r = simulate_two_loop(c1, c2, t, params=params, theta0=th0, kick=False, **kw)
        for k in out:
            out[k][idx] = getattr(r, k)
    return {"t": t, **out}


def peak(y: np.ndarray) -> float:
    """The printed 'maximum value': the sample of largest magnitude, with its sign."""
    return float(y[int(np.argmax(np.abs(y)))])


def _fmt(x, digits=6) -> str:
    return "none" if x is None else f"{x:.{digits}g}"


def _response_figure(out, fig_id, title, sims, idx_labels, note="", limits=True):
    t = sims["t"]
    panels = []
    for sig, ylabel, lim in (("x", "x (m)", RAIL), ("theta", "theta (rad)", ANGLE),
                             ("u", "u (V)", None)):
        lines = [series(t, sims[sig][i], label, style) for i, label, style in idx_labels]
        if limits and lim is not None:
            lines += [series([0.0, float(t[-1])], [sgn * lim] * 2,
                             f"limit +-{lim:g}" if sgn > 0 else None, ":", color="grey")
                      for sgn in (1, -1)]
        panels.append(panel(f"({'abc'[len(panels)]}) {sig}", "t (s)", ylabel, lines))
    out.figure(fig_id, title, panels, layout=[1, 3], note=note)


@study("ch5", "mass", title="5.4 Stability analysis for M_c and m (Routh + Krishnamurthi)",
       settings=SETTINGS)
def mass_analysis(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    S = settings
    g = float(S.g)
    ka = float(S.ka)
    bset = S.pick("g", "ka", "bound_model")
    pset = S.pick("g", "ka", "printed_reading")

    # ---- the gains (5.17), (5.18): quoted inputs ----------------------------------------------
    for ctl, eq in (("LQR", "5.17"), ("SBL", "5.18")):
        for name in cm.GAIN_NAMES:
            out.value(f"Eq{eq}/{name}", None,
                      note="quoted from " + ("[1]" if ctl == "LQR" else "[57, 166]")
                      + "; an input of this section")

    # ---- Steps 1-5 ---------------------------------------------------------------------------
    res = {}
    for ctl, gains in CONTROLLERS.items():
        res[ctl] = {
            "approx": bounds(gains, "approx", g, ka),
            "exact": bounds(gains, "exact", g, ka),
            "printed": printed_reading(gains),
        }
    mass_rows = []
    for ctl in CONTROLLERS:
        e = EQ[ctl]
        r, rp, rx = res[ctl]["approx"], res[ctl]["printed"], res[ctl]["exact"]
        pq = PRINTED_QUADRATIC[ctl]
        for j, name in enumerate(("a2", "a1", "a0")):
            out.value(f"Eq{e['quad']}/{name}", rp["quad"][j], corrected=r["quad"][j],
                      settings=pset,
                      note="the condition is homogeneous: its scale is arbitrary; compare the "
                           f"normalised form (Eq{e['norm']})")
        # (5.36) -> (5.37): the thesis's normalisation of its own quadratic
        norm_printed = cm.normalise_quadratic(*pq)
        for j, name in ((1, "b1"), (2, "b0")):
            out.value(f"Eq{e['norm']}/{name}", norm_printed[j], corrected=r["norm"][j],
                      settings=pset, downstream=True,
                      note=f"regenerated: (Eq{e['quad']}) divided by |a2| as printed; corrected:"
                           " the corrected condition normalised")
        lo_p, hi_p = cm.printed_quadratic_roots("-1", *PRINTED_NORMALISED[ctl])
        lo_c, hi_c = r["roots"]
        out.value(f"Eq{e['norm']}/Mc1", lo_p, corrected=lo_c, settings=pset, downstream=True,
                  note="roots of the printed quadratic; corrected: the negative root of the "
                       "corrected condition (not a stability limit)")
        out.value(f"Eq{e['norm']}/Mc2", hi_p, corrected=hi_c, settings=pset, downstream=True,
                  note="roots of the printed quadratic; corrected: the positive root of the "
                       "corrected condition = the stability limit")
        out.value(f"Eq{e['lo']}/dMc1", lo_p - MC0, corrected=lo_c - MC0, settings=pset,
                  downstream=True, note="Mc1 - 2.4")
        out.value(f"Eq{e['hi']}/dMc2", hi_p - MC0, corrected=hi_c - MC0, settings=pset,
                  downstream=True, note="Mc2 - 2.4")
        # cases: the printed quadratic evaluated term by term
        for eq, mass in CASES[ctl].items():
            terms = cm.quadratic_terms(*pq, mass)
            corr_val = float(np.polyval(r["quad"], mass))
            verdict = "stable" if (max_real_part(CONTROLLERS[ctl], [mass], g=g, ka=ka)[0] < 0
                                   and mass > -0.23) else "not stable"
            for name, v in zip(("t2", "t1", "t0", "f"), terms, strict=True):
                out.value(f"Eq{eq}/{name}", v, settings=pset, downstream=True,
                          note=f"the printed (Eq{e['quad']}) at M_c = {mass:g}; the corrected "
                               f"f({mass:g}) = {corr_val:.4g} (its sign "
                               f"{'>' if corr_val > 0 else '<'} 0); the quintic at this mass "
                               f"is {verdict}")
        # the bounds (5.45)/(5.55): the exact Hurwitz set of M_c
        (ivlo, ivhi), = r["intervals"]
        bnote = (f"exact Hurwitz set of M_c (approximated model): ({_fmt(ivlo)}, {_fmt(ivhi)}); "
                 f"exact model: ({_fmt(rx['intervals'][0][0])}, {_fmt(rx['intervals'][0][1])})")
        out.value(f"Eq{e['bound']}/Mc_lower", ivlo, settings=bset,
                  note=bnote + "; the lower end is M_c = -m where the leading coefficient "
                               "vanishes: no positive lower limit")
        out.value(f"Eq{e['bound']}/Mc_upper", ivhi, settings=bset, note=bnote)
        out.value(f"Eq{e['bound']}/dMc_lower", ivlo - MC0, settings=bset, note="Mc_lower - 2.4")
        out.value(f"Eq{e['bound']}/dMc_upper", ivhi - MC0, settings=bset, note="Mc_upper - 2.4")
        out.value(f"S5.4/{ctl}/dMc_max", ivhi - MC0, settings=bset,
                  note="text after (5.55): the maximum additional mass")
        out.value(f"S5.4.1/{ctl}/dMc_margin", ivhi - MC0, settings=bset,
                  note="5.4.1 (iii): 'the stability margin ... Delta M_c <'")
        mass_rows.append([
            LABELS[ctl], ", ".join(pq), ", ".join(_fmt(v) for v in rp["quad"]),
            ", ".join(_fmt(v) for v in r["quad"]), f"{_fmt(lo_p)}, {_fmt(hi_p)}",
            f"{_fmt(lo_c)}, {_fmt(hi_c)}", f"({_fmt(ivlo)}, {_fmt(ivhi)})",
            f"({_fmt(rx['intervals'][0][0])}, {_fmt(rx['intervals'][0][1])})"])

    loop = cm.loop_polynomial(cm.GAINS_LQR, "approx", {"g": g, "ka": ka})
    cond = cm.s1_condition(loop)
    sub, sup = content.sub, content.sup
    out.section(
        "5.4 Cart-mass bounds: printed, as-printed reading, corrected",
        content.p("The quintic (5.22) with M", sub("c"), " symbolic (approximated model, "
                  "ka = 15, g = 9.81), for the LQR-PID (5.17):"),
        content.ul(*[content.equation(f"p{5 - i}", sp.sympify(c).evalf(6),
                                      lhs_tex=f"p_{{{5 - i}}}")
                     for i, c in enumerate(loop.coeffs)]),
        content.p("s", sup("1"), "-row condition (corrected (5.30)): ",
                  content.math(cond.f.as_expr().evalf(6),
                               tex=r"f(M_c) = p_2 \Theta \Gamma - p_4 \Gamma^2 - p_0 \Theta^2 = "
                               + sp.latex(cond.f.as_expr().evalf(6)),
                               text="f(M_c) = p2 Θ Γ − p4 Γ^2 − p0 Θ^2 = "
                               + sp.sstr(cond.f.as_expr().evalf(6)))),
        content.table(["controller", "printed quadratic", "as-printed reading (no ka, g = 9.8)",
                       "corrected quadratic", "printed roots", "corrected roots",
                       "Hurwitz set (approx)", "Hurwitz set (exact)"], mass_rows),
        content.p("The condition is homogeneous (any positive multiple has the same roots), so "
                  "the printed magnitudes 10", sup("30"), "/10", sup("50"), " depend on an "
                  "unstated scaling; the normalised forms (5.37)/(5.47) differ from the "
                  "corrected ones and from every reading tried (ka omitted, ka on b1 or b2 only, "
                  "g = 9.8, K", sub("p1"), " = 44.3, σ = J)."),
    )

    # ---- Figure 5.3: stability along M_c ------------------------------------------------------
    grid = np.linspace(0.05, 20.0, 400)
    p_f, p_r = [], []
    for ctl, gains in CONTROLLERS.items():
        r = res[ctl]["approx"]
        fn = np.polyval(r["norm"], grid)
        p_f.append({"label": f"{LABELS[ctl]}: f(M_c)/|a2| (corrected)", "x": grid.tolist(),
                    "y": fn.tolist(), "style": "-" if ctl == "LQR" else "--"})
        p_r.append({"label": LABELS[ctl], "x": grid.tolist(),
                    "y": max_real_part(gains, grid, g=g, ka=ka).tolist(),
                    "style": "-" if ctl == "LQR" else "--"})
    for ctl in CONTROLLERS:
        hi = res[ctl]["approx"]["intervals"][0][1]
        p_r.append({"label": f"limit {ctl}: {hi:.4f}", "x": [hi, hi], "y": [-2.5, 0.5],
                    "style": ":"})
    zero = {"label": None, "x": [0.05, 20.0], "y": [0.0, 0.0], "style": "-", "color": "grey"}
    out.figure(
        "Figure 5.3", "Different stability cases for total cart mass M_c",
        [panel("(a) s^1-row condition, normalised", "M_c (kg)", "f(M_c)/|a2|", p_f + [zero],
               yscale="symlog"),
         panel("(b) largest real part of the closed-loop poles", "M_c (kg)", "max Re(s)",
               p_r + [zero], ylim=[-2.5, 0.5])],
        note="Regenerated: the corrected condition and the quintic's roots (approximated "
             "model, ka = 15, g = 9.81); stable for 0 < M_c < the limit marked.",
    )
    out.artifact("Figure 5.3", "regenerated",
                 "stability along M_c from the corrected s^1-row condition and the poles")

    # ---- (5.58) --------------------------------------------------------------------------------
    for d in DMC_558:
        out.value(f"Eq5.58/Mc/{d:g}", MC0 + d, note="M_c = 2.4 + Delta M_c")

    # ---- simulations: Tables 5.2, 5.3 and the figures ----------------------------------------
    cases, keys = [], []

    def add(key, ctl, dmc, model, l=0.4, kaf=ka):
        keys.append(key)
        cases.append({"gains": CONTROLLERS[ctl], "Mc": MC0 + dmc, "l": l, "ka": kaf,
                      "model": model})

    tmodel = {"LQR": S["sim_model_T5.2"], "SBL": S["sim_model_T5.3"]}
    other = {"approx": "exact", "exact": "approx"}
    for ctl in CONTROLLERS:
        for d in ROWS[ctl]:
            add((ctl, d, "table"), ctl, d, tmodel[ctl])
            add((ctl, d, "other"), ctl, d, other[tmodel[ctl]])
    dl = float(S.delta_l["value"])
    for ctl in CONTROLLERS:
        for d in (0.0, 1.9):
            add((ctl, d, "dl"), ctl, d, "exact", l=0.4 + dl)
        for kaf in S.force_span:
            add((ctl, 1.9, "force", kaf), ctl, 1.9, "exact", l=0.4 + dl, kaf=kaf)
    for d in HW_ROWS:
        add(("LQR", d, "hw"), "LQR", d, "exact")
    for d in (0.0, 1.9):
        add(("SBL", d, "hw"), "SBL", d, "exact")
    sims = simulate_cases(cases, S)
    at = {k: i for i, k in enumerate(keys)}
    simset = ("horizon", "dt", "theta0", "derivative_filter", "loop", "g", "ka")

    for ctl in CONTROLLERS:
        tid = TABLE_ID[ctl]
        tkey = "sim_model_T5.2" if ctl == "LQR" else "sim_model_T5.3"
        rows = []
        for d in ROWS[ctl]:
            i, j = at[(ctl, d, "table")], at[(ctl, d, "other")]
            row = [f"{d:g}", f"{MC0 + d:g}"]
            for sig in SIGNALS:
                cid = f"T{tid[6:]}/dMc={d:g}/{sig}"
                alt = peak(sims[sig][j])
                out.value(cid, peak(sims[sig][i]), settings=S.pick(*simset, tkey),
                          note=f"{other[tmodel[ctl]]} plant: {alt:.4f}")
                row.append({"claim": cid})
            rows.append(row)
        out.table(tid, f"Maximum value at different cases for {ctl} PID",
                  ["dMc (kg)", "Mc (kg)", "x (m)", "theta (rad)", "u (V)"], rows,
                  notes=f"Linear two-loop simulation ({tmodel[ctl]} plant), theta(0) = 0.1 rad, "
                        "10 s, N = 100, no derivative kick; 'maximum' = the sample of largest "
                        "magnitude with its sign.")
        out.artifact(tid, "regenerated", f"linear two-loop simulation ({tmodel[ctl]} plant)")

    def labels(ctl, ds, kind, styles=("-", "--", "-.", ":")):
        return [(at[(ctl, d, kind)], f"dMc = {d:g} kg", st)
                for d, st in zip(ds, styles[:len(ds)], strict=True)]

    _response_figure(out, "Figure 5.4", "Response of CIPS using LQR PID for dMc", sims,
                     labels("LQR", (0.0, -1.4, 1.0, 1.9), "table"),
                     note=f"Linear simulation, {tmodel['LQR']} plant, theta(0) = 0.1 rad.")
    _response_figure(out, "Figure 5.5", "Response of CIPS using LQR PID for extreme dMc", sims,
                     labels("LQR", (8.5, 8.7, 9.6), "table"),
                     note="dotted: the rail (+-0.5 m) and angle (+-0.2 rad) limits of 5.4.1.")
    _response_figure(out, "Figure 5.6", "Response of CIPS using SBL PID for dMc", sims,
                     labels("SBL", (0.0, -1.4, 1.9, 9.6), "table"),
                     note=f"Linear simulation, {tmodel['SBL']} plant, theta(0) = 0.1 rad.")
    _response_figure(out, "Figure 5.7", "Response of CIPS using SBL PID for extreme dMc", sims,
                     labels("SBL", (11.0, 11.5, 12.0), "table"),
                     note="dotted: the rail and angle limits of 5.4.1.")
    _response_figure(
        out, "Figure 5.8", "Comparison of SBL and LQR PID's response for dMc at dl = 0.08 m",
        sims, [(at[(c, d, "dl")], f"{c}, dMc = {d:g}", st)
               for c, d, st in (("LQR", 0.0, "-"), ("LQR", 1.9, "--"), ("SBL", 0.0, "-."),
                                ("SBL", 1.9, ":"))],
        note="Exact linear plant, l = 0.48 m (J unchanged).")
    styles = {7.5: "--", 15.0: "-", 22.5: ":"}
    _response_figure(
        out, "Figure 5.9",
        "Comparison of system response for du using SBL and LQR PID, dMc = 1.9 kg, dl = 0.08 m",
        sims, [(at[(c, 1.9, "force", k)], f"{c}, ka = {k:g}", styles[k] if c == "LQR" else
                {"--": "-.", "-": "-", ":": ":"}[styles[k]])
               for c in CONTROLLERS for k in S.force_span],
        note="Exact linear plant; the applied-force gain 15 N/V varied by +-50 % (7.5, 22.5).")
    for fid in ("Figure 5.4", "Figure 5.5", "Figure 5.6", "Figure 5.7", "Figure 5.8",
                "Figure 5.9"):
        out.artifact(fid, "regenerated", "linear two-loop simulation")

    # ---- actuator rating (5.59)-(5.63) --------------------------------------------------------
    rt = S.rating
    mx = 0.23 + rt["m_b"]
    mc_par = rt["F"] / rt["a"] - mx
    rset = S.pick("rating")
    out.value("Eq5.61/m_plus_mb", mx, settings=rset, note="m + m_b = 0.23 + 0.1")
    out.value("Eq5.62/Mc", mc_par, settings=rset,
              note="40 = (M_c + 0.33) 9.81 as printed: a horizontal cart needs no force against "
                   "gravity, and 40 N is the span of -20..20 N, not a peak (ERRATA)")
    upper = {c: res[c]["approx"]["intervals"][0][1] - MC0 for c in CONTROLLERS}
    for ctl in CONTROLLERS:
        out.value(f"S5.4.2/{ctl}/SMDC", upper[ctl], settings=bset,
                  note="Omega_Mc: the stability margin (the corrected upper dMc)")
        out.value(f"Eq5.63/{ctl}/dP", min(upper[ctl], mc_par), settings=S.pick("rating", "g"),
                  note="min(Omega, Pi) as printed; note it compares an additional mass with a "
                       "total mass")
    out.value("S5.4.2/SBL/PAR", mc_par, settings=rset,
              note="the text says Pi = 13.4968 'calculated in (5.62)'; (5.62) gives this")

    # ---- hardware: simulated counterparts -----------------------------------------------------
    rows = []
    for d in HW_ROWS:
        i = at[("LQR", d, "hw")]
        row = [f"{d:g}", f"{MC0 + d:g}"]
        for sig in SIGNALS:
            cid = f"T5.4/dMc={d:g}/{sig}"
            out.value(cid, peak(sims[sig][i]), settings=S.pick(*simset),
                      note="simulation, not a measurement (exact linear plant, theta(0) = 0.1 "
                           "rad; the hardware started from the hand swing-up near pi)")
            row.append({"claim": cid})
        rows.append(row)
    out.table("Table 5.4", "Real-time maximum values of LQR PID for different cases "
              "(simulation, not a measurement)",
              ["dMc (kg)", "Mc (kg)", "x (m)", "theta (rad)", "u (V)"], rows,
              notes="Simulation, not a measurement: the printed values are hardware "
                    "measurements; 'regenerated' is the linear simulation of the same cases.")
    out.artifact("Table 5.4", "simulated-counterpart",
                 "hardware measurement; the same cases simulated (labelled)")
    _response_figure(
        out, "Figure 5.11", "LQR PID response of CIPS for dMc (simulation, not a measurement)",
        sims, labels("LQR", HW_ROWS, "hw"),
        note="Simulation, not a measurement: exact linear plant, theta(0) = 0.1 rad.")
    _response_figure(
        out, "Figure 5.12",
        "CIPS response with LQR PID for dMc at dl = 0.08 m (simulation, not a measurement)",
        sims, [(at[("LQR", 0.0, "hw")], "dMc = 0, l = 0.4", "-"),
               (at[("LQR", 0.0, "dl")], "dMc = 0, l = 0.48", "--"),
               (at[("LQR", 1.9, "dl")], "dMc = 1.9, l = 0.48", ":")],
        note="Simulation, not a measurement.")
    _response_figure(
        out, "Figure 5.13",
        "CIPS response with SBL PID for dMc at dl = 0.08 m (simulation, not a measurement)",
        sims, [(at[("SBL", 0.0, "hw")], "dMc = 0, l = 0.4", "-"),
               (at[("SBL", 1.9, "hw")], "dMc = 1.9, l = 0.4", "-."),
               (at[("SBL", 0.0, "dl")], "dMc = 0, l = 0.48", "--"),
               (at[("SBL", 1.9, "dl")], "dMc = 1.9, l = 0.48", ":")],
        note="Simulation, not a measurement.")
    for fid in ("Figure 5.11", "Figure 5.12", "Figure 5.13"):
        out.artifact(fid, "simulated-counterpart",
                     "hardware measurement; the same cases simulated (labelled)")
    return out
