"""Section 6.4.1 (6.4.1.1 nominal plant, 6.4.1.2 worst-case plant) regenerated: the QRAWCP-PID
gains, Tables 6.2-6.6 and Figures 6.5, 6.6, 6.8, 6.9, 6.10, 6.13.

Reads like the section:

1. **Gains.**  The printed non-reheat gains (6.5208, 8.7649, 3.1385) follow from the *nominal*
   plant (6.13) (b0 corrected, ERRATA) with the corrected matching (rule ``kn``: added pole at
   ``-k_n``, :mod:`numeric.lfc_design`) and the diagonal Q that the inverse search
   :func:`numeric.infer_weights.infer_weights` finds (the thesis never states Q; recorded as the
   setting ``q`` with its reason).  Section 6.4.1.2 says they come from the worst-case G3: the
   G3 design is regenerated beside them (it does not give them; G3 is not even Hurwitz).  The
   printed (6.32) is evaluated as printed and corrected (:func:`numeric.lfc_design.compare_632`).
   The reheat gains (27.9082, 19.1910, 14.3941) are compared with the same Q on the reheat G3.
2. **Simulations** (:func:`numeric.lfc.simulate_lfc`; ERRATA conventions): load path
   ``Δf/ΔP_d = -G_P/(1 + G_G G_T G_P (1/R + C))``, 0.01 p.u. step at t = 1 s, 30 s horizon, time
   weight from 0, ideal derivative, +-50 % = every parameter scaled together (reheat: T_R, c
   kept nominal, which regenerates Table 6.5's proposed rows), Δf in Hz.  GRC and
   GDB (Case 2, case (b) columns): a rate limit of 0.1 p.u./min inside the turbine stage with
   conditional integration of the PID (anti-windup), and a backlash of width 0.06 % on the
   governor output — the placement is not printed (ERRATA); L1's simulator records it.
3. **Comparison controllers** (Tan [58], Padhan & Majhi [208], Anwar & Pan [59], Saxena & Hote
   [190]): their gains are not printed; :mod:`numeric.lfc_comparison` **infers** them from the
   nominal column of Table 6.4 case 1(a) (non-reheat) and Table 6.5 case 2(a) (reheat).  Those
   fitted cells are flagged downstream (they reproduce by construction); every other column of
   theirs is a genuine test of the inferred PID.  Every table shows the origin.
4. **Two areas** (Case 3): two identical non-reheat areas, B = 0.425 and 2 pi T12 = 0.545
   (Note 2's 0.545 read as the coefficient with 2 pi: literally as T12 the proposed loop
   diverges; ERRATA: the "T = 4.2, B = 0.35" of Case 3 are the reheat T_R, c), PID on each ACE,
   loads
   0.01 p.u. in area 1 at 1 s and in area 2 at 15 s; the indices are of each area's Δf.  The
   comparison controllers of the single area are used in both areas (the thesis: "identical to
   the one used for the single area situation").
"""

from __future__ import annotations

import functools

import numpy as np

from numeric import lfc
from numeric import lfc_comparison as lc
from numeric import lfc_design as ld
from numeric.infer_weights import infer_weights
from numeric.simulate import PID
from reports import content
from reports.kit import INDICES, indices, panel, series
from reports.study import StudyOutput, setting, study

CHAPTER = "ch6"

PLANTS = ("nominal", "lower", "upper")
SCALE_OF = {"nominal": 1.0, "lower": 0.5, "upper": 1.5}
PLANT_LABELS = {"nominal": "Nominal plant", "lower": "Lower -50% plant",
                "upper": "Upper +50% plant"}
#: Scales as printed: Tables 6.2, 6.3 x1e-4 for all; Tables 6.4-6.6 ISE, ITSE x1e-6, IAE, ITAE
#: x1e-4 (ERRATA).
SCALE_1E4 = dict.fromkeys(INDICES, 1e-4)
SCALE_MIXED = {"ISE": 1e-6, "IAE": 1e-4, "ITSE": 1e-6, "ITAE": 1e-4}
MAX_POINTS = 1200

PROPOSED = "proposed"
LABEL = {PROPOSED: "Proposed (QRAWCP-PID)", "tan": "Tan [58]", "padhan_majhi":
         "Padhan & Majhi [208]", "anwar_pan": "Anwar & Pan [59]",
         "saxena_hote": "Saxena & Hote [190]"}

#: The tables: id -> (model, rows as (case, nonlinear, methods)), scale.
TABLES = {
    "Table 6.2": ("nonreheat", [("", False, (PROPOSED, "tan", "padhan_majhi", "anwar_pan",
                                             "saxena_hote"))], SCALE_1E4),
    "Table 6.3": ("nonreheat", [("", True, (PROPOSED, "tan", "padhan_majhi", "anwar_pan",
                                            "saxena_hote"))], SCALE_1E4),
    "Table 6.4": ("nonreheat", [("1a", False, (PROPOSED, "anwar_pan", "padhan_majhi",
                                               "saxena_hote", "tan")),
                                ("1b", True, (PROPOSED, "anwar_pan", "padhan_majhi",
                                              "saxena_hote", "tan"))], SCALE_MIXED),
    "Table 6.5": ("reheat", [("2a", False, (PROPOSED, "anwar_pan", "padhan_majhi", "tan")),
                             ("2b", True, (PROPOSED, "anwar_pan", "padhan_majhi", "tan"))],
                  SCALE_MIXED),
}
TWO_AREA_METHODS = (PROPOSED, "tan", "anwar_pan")

#: Two-area tie line: the printed 0.545 read as the coefficient 2 pi T12 of (6.6) (see the
#: setting ``two_area``); one home, :data:`numeric.lfc.TWO_AREA_T12_READ`.
TIE_COEFFICIENT = lfc.TWO_AREA_T12_READ

GRC = {"rate": 0.1 / 60.0, "where": "turbine"}
#: Case 3 load steps (p.u. MW) in areas 1 and 2 and their times (s), as simulated.
TWO_AREA_LOADS = (0.01, 0.01)
TWO_AREA_LOAD_TIMES = (1.0, 15.0)
GDB = {"model": "backlash", "width": 0.0006}

SETTINGS = {
    "q": setting(list(ld.INFERRED_Q),
                 "not printed: the diagonal Q that numeric.infer_weights finds for the printed "
                 "gains on the nominal plant (rule kn, R = 1): 100.018, 100.004, 1000.006, "
                 "rounded; the thesis's own condition q11 > q22 > q33 does not hold for it"),
    "r": setting(ld.INFERRED_R, "R = 1 (our convention B = e_3; the thesis's R is r K^2)"),
    "rule": setting("kn", "corrected (6.29)-(6.32): the added pole at -k_n (ERRATA: lambda "
                          "positive, the same structure as Chapter 3); s^3 is not matched"),
    "horizon": setting(30.0, "ERRATA: the proposed controller's indices regenerate with 30 s"),
    "dt": setting(0.005, "simulation step; exact discretisation of the linear loop"),
    "load": setting({"amplitude": 0.01, "t": 1.0}, "6.4.1.1: 0.01 p.u. MW step at 1 s"),
    "derivative_filter": setting(None, "not stated; ideal derivative (ERRATA: a filter changes "
                                       "the indices by a few percent)"),
    "uncertainty": setting({"lower": 0.5, "upper": 1.5},
                           "ERRATA: +-50 % = every parameter (K_P, T_P, T_G, T_T, R; T_R, c) "
                           "scaled together"),
    "reheat_uncertainty": setting(
        {"scaled": ["K_P", "T_P", "T_G", "T_T", "R"], "nominal": ["T_R", "c"]},
        "Table 6.5: with T_R and c kept nominal the proposed controller's -50 % IAE/ITAE "
        "regenerate within 1 % (11.32 vs 11.39, 32.62 vs 32.68); scaling them too gives 8.94 and "
        "18.87 (the Case 2 box of 6.4.1.2 does vary them, the simulations evidently did not)"),
    "grc": setting(dict(GRC, anti_windup=True),
                   "0.1 p.u./min = 0.001667 p.u./s (Case 2); placement not printed: inside the "
                   "turbine stage with conditional integration of the PID (a literal limiter "
                   "without anti-windup diverges, ERRATA)"),
    "gdb": setting(GDB, "0.06 % (Case 2); placement not printed: backlash on the governor "
                        "output (the describing-function form N1 = 0.8, N2 = -0.2 makes the "
                        "proposed loop unstable)"),
    "indices_signal": setting("Δf (Hz) of the area, time weight from t = 0",
                              "ERRATA: regenerates the proposed controller's indices"),
    "comparison": setting("inferred",
                          "the comparison controllers' gains are not printed: fitted to the "
                          "nominal columns of Tables 6.4 (case 1(a)) and 6.5 (case 2(a)) by "
                          "numeric.lfc_comparison, labelled inferred"),
    "two_area": setting({"B": 0.425, "T12": lfc.TWO_AREA_T12_READ,
                         "loads": list(TWO_AREA_LOADS), "t_load": list(TWO_AREA_LOAD_TIMES)},
                        "Note 2 values (ERRATA two-area conflict: Case 3's 4.2 and 0.35 are the "
                        "reheat T_R and c); 0.545 read as 2 pi T12 (our assumption: with "
                        "T12 = 0.545 in (6.6) the proposed PID on the ACE diverges); loads as in "
                        "6.4.1.1 Case 3; the ties scale with the +-50 % plants"),
}

SIM_SETTINGS = ("horizon", "dt", "load", "derivative_filter", "uncertainty", "indices_signal")


def _grid(settings) -> np.ndarray:
    T, dt = settings.horizon, settings.dt
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


@functools.cache
def _proposed_gains() -> dict:
    """QRAWCP designs: nominal non-reheat (the printed gains' origin), worst-case G3 non-reheat
    and reheat (what Section 6.4.1.2 says)."""
    return {"nonreheat": ld.qrawcp_lfc("nonreheat"),
            "nonreheat_worst": ld.qrawcp_lfc("nonreheat", worst=True),
            "reheat_worst": ld.qrawcp_lfc("reheat", worst=True),
            "reheat_nominal": ld.qrawcp_lfc("reheat")}


def controllers(model: str) -> dict[str, PID]:
    """The PIDs compared for ``model``: the printed proposed gains (the thesis simulates them)
    and the inferred comparison sets."""
    out = {PROPOSED: PID(*ld.PRINTED_GAINS["reheat" if model == "reheat" else "nonreheat"])}
    base = "reheat" if model == "reheat" else "nonreheat"
    for k, g in lc.comparison_gains(base).items():
        out[k] = g.pid()
    return out


def plant_case(model: str, plant: str):
    """The single-area parameters of ``plant`` (nominal / lower / upper): every parameter
    scaled together; for the reheat plant T_R and c stay nominal (setting
    ``reheat_uncertainty``)."""
    p0 = lfc.nominal(model)
    f = SCALE_OF[plant]
    if f == 1.0:
        return p0
    p = p0.scaled(f)
    return p.replace(T_R=p0.T_R, c=p0.c) if model == "reheat" else p


@functools.cache
def _single(model: str, nonlinear: bool, horizon: float, dt: float):
    """Simulate every controller x {nominal, lower, upper} in one batch; returns
    (t, {(method, plant): Δf}, settings)."""
    t = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)
    ctr = controllers(model)
    keys = [(m, pl) for pl in PLANTS for m in ctr]
    params = [plant_case(model, pl) for _, pl in keys]
    pids = [ctr[m] for m, _ in keys]
    kw = {"grc": GRC, "gdb": GDB} if nonlinear else {}
    r = lfc.simulate_lfc(model, params, pids, t, load=0.01, t_load=1.0, **kw)
    return t, {k: r.df[i, 0] for i, k in enumerate(keys)}, r.settings


def two_area_plant():
    """The nominal two-area system the Case 3 simulations use: lfc.nominal's areas (B = 0.425)
    with the tie coefficient :data:`TIE_COEFFICIENT` (setting ``two_area``)."""
    base = lfc.nominal("two_area")
    return lfc.MultiArea(base.areas, ((0, 1, TIE_COEFFICIENT),))


@functools.cache
def _two_area(nonlinear: bool, horizon: float, dt: float):
    t = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)
    ctr = controllers("nonreheat")
    p0 = two_area_plant()
    keys = [(m, pl) for pl in PLANTS for m in TWO_AREA_METHODS]
    params = [p0.scaled(SCALE_OF[pl]) if SCALE_OF[pl] != 1.0 else p0 for _, pl in keys]
    pids = [(ctr[m], ctr[m]) for m, _ in keys]
    kw = {"grc": GRC, "gdb": GDB} if nonlinear else {}
    r = lfc.simulate_lfc("two_area", params, pids, t, load=TWO_AREA_LOADS,
                         t_load=TWO_AREA_LOAD_TIMES, **kw)
    return t, {k: (r.df[i], r.ptie[i]) for i, k in enumerate(keys)}, r.settings


def _indices(t, y) -> dict:
    """The indices of ``y``; NaN (printed as such) when it is non-finite (no bound)."""
    return indices(t, y, names=INDICES) or dict.fromkeys(INDICES, float("nan"))


def single_indices(model: str, nonlinear: bool, settings=SETTINGS) -> dict:
    """{(method, plant): {ISE, IAE, ITSE, ITAE}} (absolute units)."""
    t, df, _ = _single(model, nonlinear, settings.horizon, settings.dt)
    return {k: _indices(t, y) for k, y in df.items()}


def two_area_indices(nonlinear: bool, settings=SETTINGS) -> dict:
    """{(area, method, plant): indices} of each area's Δf."""
    t, res, _ = _two_area(nonlinear, settings.horizon, settings.dt)
    return {(a + 1, m, pl): _indices(t, df[a]) for (m, pl), (df, _) in res.items()
            for a in range(2)}


def _claim_id(table: str, case: str, method: str, plant: str, index: str, area=None) -> str:
    tid = table.replace("Table ", "T")
    parts = [tid] + ([f"area{area}"] if area else []) + ([case] if case else [])
    return "/".join(parts + [method, plant, index])


def _fitted(table: str, case: str, method: str, plant: str) -> bool:
    """The cells the comparison gains were fitted to (Table 6.2's nominal column is the same
    data as Table 6.4 case 1(a)'s)."""
    return (method != PROPOSED and plant == "nominal"
            and (table, case) in (("Table 6.2", ""), ("Table 6.4", "1a"), ("Table 6.5", "2a")))


#: The gain claims the weights Q were inferred from: the printed non-reheat gains (6.5208,
#: 8.7649, 3.1385), which 6.4.1.1 and 6.4.1.2 Cases 1 and 3 print.
FITTED_GAINS = ("S6.4.1.1/gains", "S6.4.1.2/case1/gains", "S6.4.1.2/case3/gains")
Q_FITTED = ("Q = diag(100, 100, 1000) (R = 1, rule kn) was inferred from these printed gains "
            "(numeric.infer_weights); the weights are not identifiable from the gains")
CELL_FITTED = ("the comparison PID's gains were fitted to this column (numeric.lfc_comparison "
               "infers them from the nominal column of Table 6.4 case 1(a) / Table 6.5 case "
               "2(a))")


def _origin(method: str) -> str:
    return "QRAWCP (printed gains)" if method == PROPOSED else "inferred"


def _index_table(out: StudyOutput, table: str, title: str, rows_spec, values, scale,
                 settings, notes: str, area=None):
    cols = ["Case", "Method", "Origin"] + [f"{PLANT_LABELS[p]}: {i} (x{scale[i]:.0e})"
                                           for p in PLANTS for i in INDICES]
    rows = []
    for case, nonlinear, methods in rows_spec:
        for m in methods:
            row = [case or ("with GRC/GDB" if nonlinear else "linear"), LABEL[m], _origin(m)]
            for pl in PLANTS:
                for ix in INDICES:
                    cid = _claim_id(table, case, m, pl, ix, area)
                    v = values[(case, m, pl)][ix]
                    fitted = _fitted(table, case, m, pl)
                    names = list(SIM_SETTINGS) + (["grc", "gdb"] if nonlinear else []) + \
                        ([] if m == PROPOSED else ["comparison"]) + (["two_area"] if area else []) \
                        + (["reheat_uncertainty"] if table == "Table 6.5" else [])
                    out.value(cid, v, settings=settings.pick(*names), downstream=fitted,
                              note=("fitted cell: the inferred gains were fitted to this "
                                    "column (reproduces by construction)") if fitted else "",
                              basis="fitted" if fitted else None,
                              basis_note=CELL_FITTED if fitted else "")
                    row.append({"claim": cid})
            rows.append(row)
    out.table(table if area is None else f"{table} (area {area})", title, cols, rows, notes)


def _panel(title, t, lines, ylabel="Δf (Hz)"):
    return panel(title, "t (s)", ylabel, [series(t, y, label, style, n=MAX_POINTS, color=color)
                                          for label, y, style, color in lines], xlim=[0, 30])


STYLE = {PROPOSED: "-", "tan": "--", "padhan_majhi": "-.", "anwar_pan": ":",
         "saxena_hote": "-"}
COLOR = {PROPOSED: "k", "tan": "tab:red", "padhan_majhi": "tab:blue", "anwar_pan": "tab:green",
         "saxena_hote": "tab:orange"}


def _style(m):
    return STYLE[m]


def _single_panels(model, nonlinear, settings, methods=None, tag=""):
    t, df, _ = _single(model, nonlinear, settings.horizon, settings.dt)
    methods = methods or list(controllers(model))
    return [_panel(f"{tag}{PLANT_LABELS[pl]}", t,
                   [(f"{LABEL[m]}" + ("" if m == PROPOSED else " (inferred)"), df[(m, pl)],
                     _style(m), COLOR[m]) for m in methods]) for pl in PLANTS]


def _two_area_panels(nonlinear, settings, plants=PLANTS, tag=""):
    t, res, _ = _two_area(nonlinear, settings.horizon, settings.dt)
    panels = []
    for pl in plants:
        for what, ylabel in (("Δf1", "Δf1 (Hz)"), ("Δf2", "Δf2 (Hz)"),
                             ("ΔPtie1", "ΔPtie,1 (p.u.)")):
            ser = []
            for m in TWO_AREA_METHODS:
                df, pt = res[(m, pl)]
                y = df[0] if what == "Δf1" else df[1] if what == "Δf2" else pt[0]
                ser.append((LABEL[m] + ("" if m == PROPOSED else " (inferred)"), y, _style(m),
                            COLOR[m]))
            panels.append(_panel(f"{tag}{PLANT_LABELS[pl]}: {what}", t, ser, ylabel))
    return panels


MODEL_NOTE = ("Simulated with numeric.lfc.simulate_lfc: 0.01 p.u. load step at 1 s, ideal "
              "derivative, ±50 % = all parameters scaled together. With GRC/GDB: rate limit "
              "0.1 p.u./min inside the turbine stage (anti-windup: conditional integration of "
              "the PID) and a 0.06 % backlash on the governor output — the thesis does not state "
              "the placement. Comparison controllers: gains INFERRED from the thesis's tables "
              "(numeric.lfc_comparison), not the published tunings.")


@study(CHAPTER, "qrawcp", title="6.4.1 QRAWCP-PID approach for LFC", settings=SETTINGS)
def qrawcp_lfc_study(settings):
    out = StudyOutput()
    S = settings
    g = _proposed_gains()

    # ---- gains -------------------------------------------------------------------------------
    num, den = ld.lfc_plant("nonreheat")
    inv = infer_weights(num, den, ld.PRINTED_GAINS["nonreheat"], lam_rule="kn")
    c632 = ld.compare_632()
    as_printed = {"Kp": c632.printed["rho_p"], "Ki": c632.printed["rho_i"],
                  "Kd": c632.printed["rho_d"]}
    gain_rows = []
    for cid_base, key, label in (("S6.4.1.1/gains", "nonreheat", "6.4.1.1 nominal plant"),
                                 ("S6.4.1.2/case1/gains", "nonreheat_worst",
                                  "6.4.1.2 Case 1 (text: worst-case G3)"),
                                 ("S6.4.1.2/case3/gains", "nonreheat_worst",
                                  "6.4.1.2 Case 3 (text: as Case 1)"),
                                 ("S6.4.1.2/case2/gains", "reheat_worst",
                                  "6.4.1.2 Case 2 reheat (text: worst-case G3)")):
        r = g[key]
        row = [label, "nominal" if key == "nonreheat" else "worst-case g3"]
        for name in ("Kp", "Ki", "Kd"):
            cid = f"{cid_base}/{name}"
            note = (f"(6.32) as printed (same LQR) gives {as_printed[name]:.6g}; the value is the "
                    "corrected matching's" if key == "nonreheat" else "")
            fitted = cid_base in FITTED_GAINS
            out.value(cid, getattr(r, name), settings=S.pick("q", "r", "rule"), note=note,
                      basis="fitted" if fitted else None,
                      basis_note=Q_FITTED if fitted else "")
            row.append({"claim": cid})
        row.append({"value": float(r.lam)})
        row.append("stable" if r.stable else "UNSTABLE")
        gain_rows.append(row)
    rn = g["reheat_nominal"]
    gain_rows.append(["6.4.1.2 Case 2 reheat, nominal plant (for comparison)", "nominal",
                      {"value": rn.Kp}, {"value": rn.Ki}, {"value": rn.Kd}, {"value": rn.lam},
                      "stable" if rn.stable else "UNSTABLE"])
    out.table("QRAWCP gains", "QRAWCP-PID gains: printed vs regenerated (Q = diag(100, 100, "
              "1000), R = 1, rule kn)", ["Where", "Plant", "Kp", "Ki", "Kd", "λ", "loop"],
              gain_rows,
              notes=("Inverse search (numeric.infer_weights, rule kn, nominal plant): "
                     f"Q = diag({', '.join(f'{v:.6g}' for v in inv.q)}), exists = {inv.exists}, "
                     f"max residual {inv.max_residual:.2e}. The printed gains follow from the "
                     "nominal plant, not from the worst-case G3 the text of 6.4.1.2 names."))
    out.table("(6.32)", "(6.32) evaluated as printed and corrected (nominal plant, same LQR)",
              ["Formula", "ρp", "ρi", "ρd", "λ", "loop"],
              [["as printed", {"value": c632.printed["rho_p"]}, {"value": c632.printed["rho_i"]},
                {"value": c632.printed["rho_d"]}, {"value": c632.printed["lam"]},
                "stable" if c632.printed_loop_stable else "unstable"],
               ["corrected", {"value": c632.corrected["rho_p"]},
                {"value": c632.corrected["rho_i"]}, {"value": c632.corrected["rho_d"]},
                {"value": c632.corrected["lam"]},
                "= design" if c632.corrected_matches_design else "≠ design"]],
              notes="; ".join(c632.notes))

    # ---- data of Cases 2 and 3 (6.4.1.1) ------------------------------------------------------
    out.value("S6.4.1.1/case2/GRC_per_min", GRC["rate"] * 60.0, settings=S.pick("grc"),
              basis="input")
    out.value("S6.4.1.1/case2/GRC_per_s", GRC["rate"], settings=S.pick("grc"), basis="input")
    out.value("S6.4.1.1/case2/GDB_percent", GDB["width"] * 100.0, settings=S.pick("gdb"),
              basis="input")
    out.value("S6.4.1.1/case2/GDB_Hz", GDB["width"] * 60.0, settings=S.pick("gdb"),
              note="0.06 % of 60 Hz", basis="input")
    # echoed from the objects the simulations use (never a second copy)
    p_two = two_area_plant()
    out.value("S6.4.1.1/case3/T12", p_two.ties[0][2], settings=S.pick("two_area"),
              basis="input")
    out.value("S6.4.1.1/case3/B", p_two.areas[0].B, settings=S.pick("two_area"), basis="input")
    out.value("S6.4.1.1/case3/load", TWO_AREA_LOADS[0], settings=S.pick("two_area"),
              basis="input")

    # ---- comparison gains (origin shown) ---------------------------------------------------------
    crow = []
    for model in ("nonreheat", "reheat"):
        for k, gs in lc.comparison_gains(model).items():
            crow.append([model, LABEL[k], gs.origin, {"value": gs.Kp}, {"value": gs.Ki},
                         {"value": gs.Kd}, {"value": gs.fit["rms_log_residual"]}, gs.basis])
    out.table("Comparison gains", "Comparison controllers (gains not printed: inferred)",
              ["Model", "Method", "origin", "Kp", "Ki", "Kd", "rms log-residual of the fit",
               "basis"], crow,
              notes="numeric.lfc_comparison: least-squares fit of the four printed indices of "
                    "one column; the other columns test the inferred PID. None is the published "
                    "tuning evaluated.")

    # ---- Tables 6.2-6.5 ------------------------------------------------------------------------
    titles = {"Table 6.2": "Performance indices for Non-reheated turbine (x1e-4)",
              "Table 6.3": "Performance indices in the presence of GRC and GDB (x1e-4)",
              "Table 6.4": "NR-turbine single area without (case 1(a)) and with (case 1(b)) "
                           "GRC and GDB",
              "Table 6.5": "R-turbine single area without (case 2(a)) and with (case 2(b)) GRC "
                           "and GDB"}
    for table, (model, rows_spec, scale) in TABLES.items():
        values = {}
        for case, nonlinear, methods in rows_spec:
            ind = single_indices(model, nonlinear, S)
            for m in methods:
                for pl in PLANTS:
                    values[(case, m, pl)] = ind[(m, pl)]
        _index_table(out, table, titles[table], rows_spec, values, scale, S,
                     notes=MODEL_NOTE + " Scales as printed (ERRATA units).")
        out.artifact(table, "regenerated", "proposed: printed gains simulated; comparison "
                                           "rows: inferred gains (origin column)")

    # ---- Table 6.6 (two areas) -----------------------------------------------------------------
    for area in (1, 2):
        values = {}
        spec = []
        for case, nonlinear in (("3a", False), ("3b", True)):
            ind = two_area_indices(nonlinear, S)
            for m in TWO_AREA_METHODS:
                for pl in PLANTS:
                    values[(case, m, pl)] = ind[(area, m, pl)]
            spec.append((case, nonlinear, TWO_AREA_METHODS))
        _index_table(out, "Table 6.6", f"NR-turbine two-area system, area {area}: case 3(a) "
                     "without and 3(b) with GRC and GDB", spec, values, SCALE_MIXED, S,
                     notes=MODEL_NOTE + " The printed title swaps (a)/(b) and its Area 2 "
                                        "rows repeat for both cases (ERRATA).", area=area)
    out.artifact("Table 6.6", "regenerated", "two areas, Note 2 data; comparison rows inferred")

    # ---- figures ------------------------------------------------------------------------------
    out.figure("Figure 6.5", "Case 1: Δf, non-reheat single area, nominal / -50 % / +50 %",
               _single_panels("nonreheat", False, S), note=MODEL_NOTE + " Without GRC/GDB.")
    out.figure("Figure 6.6", "Case 2: Δf with GRC and GDB, nominal / -50 % / +50 %",
               _single_panels("nonreheat", True, S), note=MODEL_NOTE + " With GRC and GDB.")
    out.figure("Figure 6.8", "Case 3: two areas (nominal), Δf1, Δf2, ΔPtie",
               _two_area_panels(False, S, plants=("nominal",)), layout=[1, 3],
               note=MODEL_NOTE + " Loads 0.01 p.u. in area 1 at 1 s and in area 2 at 15 s.")
    out.figure("Figure 6.9", "R-turbine single area: (a)-(c) without, (d)-(f) with GRC/GDB",
               _single_panels("reheat", False, S, tag="(a-c) ")
               + _single_panels("reheat", True, S, tag="(d-f) "), layout=[2, 3],
               note=MODEL_NOTE + " Proposed: the printed reheat gains.")
    out.figure("Figure 6.10", "NR-turbine two areas: without (top) and with GRC/GDB (bottom)",
               _two_area_panels(False, S) + _two_area_panels(True, S, tag="GRC/GDB "),
               layout=[6, 3], note=MODEL_NOTE)
    out.figure("Figure 6.13", "NR-turbine single area: (a)-(c) without, (d)-(f) with GRC/GDB",
               _single_panels("nonreheat", False, S, tag="(a-c) ")
               + _single_panels("nonreheat", True, S, tag="(d-f) "), layout=[2, 3],
               note=MODEL_NOTE + " The gains of 6.4.1.2 Case 1 are those of 6.4.1.1, so this "
                                 "is Figures 6.5 and 6.6 again.")
    for fid in ("Figure 6.5", "Figure 6.6", "Figure 6.8", "Figure 6.9", "Figure 6.10",
                "Figure 6.13"):
        out.artifact(fid, "regenerated", "simulated; comparison controllers inferred")

    out.section("Modelling choices", content.p(MODEL_NOTE),
                content.p("Inverse search for Q: " + inv.message))
    return out
