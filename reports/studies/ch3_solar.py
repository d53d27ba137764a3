"""Section 3.4 regenerated: the solar tracker (Tables 3.2-3.7, Figures 3.7-3.12).

Reads like the section:

1. **Model** (3.69)-(3.73): ``G(s) = a4/(b1 s^3 + b2 s^2 + b3 s + b4)`` with ``a4 = Ks K Ke Kt N``,
   ``b1 = La J``, ``b2 = b La + Ra J``, ``b3 = Ra b + Kt Kb``, ``b4 = 0`` and the Table 3.2 values.
2. **QRAWCP design, steps 1-10** (3.74)-(3.102): LQR on the controllable canonical form with the
   input column normalised to ``B = e_3`` (ERRATA: ``a4/b1`` enters only in the matching),
   ``Q = diag[1, 1, 1]``, ``R = 1e-5`` -> ``K_l`` (3.90), the eigenvalues of ``A - B K_l``
   (3.92) and the closed-loop polynomial ``s^3 + c2 s^2 + c1 s + c0``.  The added pole:

   * *as printed* (``regenerated``): (3.95) with the sign of ``b2/b1`` slipped,
     ``lam4 = -(c2 + b2/b1)``, then (3.96) ``lam4 + delta`` with ``delta = 1e4``; the gains
     follow from the s^2, s^1, s^0 coefficients of ``(s - lam4)(s^3 + c2 s^2 + c1 s + c0)``
     (:func:`numeric.qrawcp.design` with the rule ``value:lam4``);
   * *corrected*: the exact s^3 match gives ``lam4 = c2 - b2/b1 = +k3`` (a right-half-plane
     pole: ERRATA (3.21)), and the same ``delta`` moves it further right
     (:func:`numeric.qrawcp.design` with the rule ``coefficient`` and ``delta``).  The corrected
     gains are negative and the loop unstable: the printed design works *because* of the sign
     slip; in effect the thesis chose the added pole at ``-2510``.

   The printed algebra (3.91)-(3.101) with ``(p33 a4/b1 + 1) a4/b1`` is garbled; it is
   regenerated from the polynomial product instead, and the residual on the unmatched s^3
   coefficient (``p1 - b2/b1``) is reported.
3. **Time response** (Table 3.4, Figs 3.7-3.10): unit step, PID output saturated at +-50 V,
   derivative on the measured output, the disturbance (3.103) at the plant input (Fig 3.9) or
   the output (Fig 3.10).  The QRAWCP gains are the regenerated ones; the PSO/FFA/CSA gains are
   Table 3.3's, quoted from [35] (their printed rows come from [35]'s own loop: they are
   computed here on this model anyway and the ledger shows the difference).
4. **Loop robustness** (Table 3.5): GM, PM, crossovers, ``||S||_inf`` and DM (3.106) of (3.105).
5. **Integral indices** (Tables 3.6, 3.7, Figs 3.11, 3.12): ISE, IAE, ITAE (3.107) for the
   nominal plant and the -50 %/+50 % plants of (3.108)-(3.109) (every Table 3.2 parameter but N
   scaled together), without and with the input disturbance.

One batched simulation (four controllers x three plants x {no disturbance, input disturbance}
plus the output-disturbance case: 28 loops) runs the whole section.
"""

from __future__ import annotations

import math

import numpy as np

from derive import qrawcp as dq
from numeric.indices import performance_indices
from numeric.lqr import canonical_form, lqr
from numeric.margins import loop_robustness, pid_loop
from numeric.qrawcp import design
from numeric.signals import disturbance_3_103
from numeric.simulate import PID, simulate
from numeric.stepspecs import step_specs
from reports import content
from reports.kit import Claims, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch3"

# --- inputs stated by the thesis -----------------------------------------------------------

#: Table 3.2: symbol -> (description, value, unit) as printed.
TABLE_3_2 = {
    "Ke": ("Error discriminator (K_e)", 0.001, "V/rad"),
    "K": ("Amplifier gain (K)", 10000.0, "V/V"),
    "Ks": ("Servo amplifier (K_s)", 1.0, "V/V"),
    "Ra": ("Armature resistance (R_a)", 6.25, "ohm"),
    "La": ("Armature inductance (L_a)", 0.001, "H"),
    "Kt": ("Torque constant (K_t)", 0.01125, "Nm/A"),
    "Kb": ("Back emf constant (K_b)", 0.0125, "Nm/A"),
    "J": ("Inertia of motor rotor (J)", 1e-6, "kgm^2/rad"),
    "b": ("Friction coefficient (b)", 0.000001, "Nm"),
    "N": ("Gear ratio (N)", 1.0 / 800.0, "-"),
}
PARAMS = {k: v[1] for k, v in TABLE_3_2.items()}

#: (3.108)-(3.109): the parameters given a +-50 % range (all but the gear ratio N).
PERTURBED = ("Ke", "K", "Ks", "La", "Ra", "Kt", "J", "b", "Kb")

#: Section 3.4.2: LQR weights and the compensation factor delta.
Q_DIAG = (1.0, 1.0, 1.0)
R_WEIGHT = 1e-5
DELTA = 1e4

#: Table 3.3, rows quoted from [35] (inputs here: an optimisation run of the cited paper).
QUOTED_GAINS = {
    "PSO": (9.51202, 7.49203, 0.00022),
    "FFA": (9.72083, 7.44047, 0.00010),
    "CSA": (9.99999, 8.11378, 0.00010),
}
METHODS = ("QRAWCP", "PSO", "FFA", "CSA")
LABELS = {"QRAWCP": "QRAWCP PID (proposed)", "PSO": "PSO PID [35]", "FFA": "FFA PID [35]",
          "CSA": "CSA PID [35]"}
PLANT_CASES = ("nominal", "lower", "upper")
PLANT_LABELS = {"nominal": "nominal", "lower": "-50 % (lower bound)",
                "upper": "+50 % (upper bound)"}
SPECS = ("tr", "ts", "Mp", "Atp", "tp", "ess")
MARGINS = ("GM", "wgc", "PM", "wpc", "S", "DM")
INDICES = ("ISE", "IAE", "ITAE")
MAX_POINTS = 2000  # per figure series

# --- unstated settings (recorded) -----------------------------------------------------------

SETTINGS = {
    "lqr_realisation": setting(
        "controllable canonical form (3.73) with B = e3",
        "ERRATA: the printed K_l is the LQR of the normalised input column; a4/b1 enters only "
        "in the matching",
    ),
    "lambda4": setting(
        "as printed: -(c2 + b2/b1) + delta; corrected: c2 - b2/b1 + delta",
        "(3.95)'s sign slip gives the printed -1.2510e4; the exact s^3 match is c2 - b2/b1",
    ),
    "saturation": setting(
        50.0,
        "3.4.2.1: +-50 V on the PID output (before the input disturbance is added); without "
        "it the QRAWCP ISE would be 0.0217 instead of the printed 0.0315",
    ),
    "derivative": setting(
        "measurement",
        "ERRATA; on the error the Kd = 111.7 kick at t = 0 is an impulse the saturation clips, "
        "so the step rows are the same either way",
    ),
    "derivative_filter": setting(
        None,
        "none stated: ideal derivative (exact dy/dt from the plant state); a filter N = 100 "
        "would give IAE 0.0580 instead of the printed 0.0532",
    ),
    "anti_windup": setting(
        "none", "not stated; the integrator (Ki = 5.6) barely winds up during 20 ms of saturation"
    ),
    "dt": setting(
        1e-4,
        "fixed step of the exact per-mode discretisation; halving it changes the indices by "
        "< 1e-6 relative",
    ),
    "horizon_step": setting(
        1.0,
        "Tables 3.4, 3.6, Figs 3.7, 3.11 (not printed): of 0.5, 1, 2, 5, 10 s only 1 s gives "
        "the QRAWCP IAE/ITAE (the loop's 2.2e-3 1/s mode makes them grow with the horizon)",
    ),
    "horizon_disturbance": setting(
        5.0,
        "Table 3.7, Figs 3.9, 3.10, 3.12 (not printed): must cover the disturbance (2-4 s); of "
        "4, 5, 6, 10 s only 5 s gives the QRAWCP ITAE",
    ),
    "disturbance": setting(
        "d(t) of (3.103) as printed (sin 4 pi t twice), 2 s <= t <= 4 s",
        "input case: added to the plant input after the saturation; output case: added to the "
        "measured output (Fig 3.10)",
    ),
    "perturbation": setting(
        {"lower": 0.5, "upper": 1.5, "scaled": list(PERTURBED)},
        "(3.108)-(3.109): every Table 3.2 parameter but N scaled together (ERRATA)",
    ),
    "step_specs": setting(
        "relative to the reference r = 1 (MATLAB stepinfo(y, t, 1)); M_p as a fraction",
        "Table 3.4's QRAWCP M_p = 0.00011 and t_s = 0.1775 are relative to r; relative to "
        "y(T) they would be 0 and 0.1777; t_r 10-90 %, t_s 2 % band, e_ss = |r - y(T)|",
    ),
    "qrawcp_gains": setting(
        "the regenerated design gains (Kd = 111.71603)",
        "computed, not copied; Table 3.3's Kd = 111.721 is a typo (text and Table 3.5 use "
        "111.716)",
    ),
}


# --- model (3.69)-(3.73) ---------------------------------------------------------------------


def perturbed(params: dict, factor: float) -> dict:
    """(3.108)-(3.109): every parameter in :data:`PERTURBED` multiplied by ``factor``."""
    return {k: (v * factor if k in PERTURBED else v) for k, v in params.items()}


def coefficients(p: dict) -> dict:
    """(3.71)-(3.72): ``a4 = Ks K Ke Kt N``, ``b1 = La J``, ``b2 = b La + Ra J``,
    ``b3 = Ra b + Kt Kb``, ``b4 = 0``."""
    return {
        "a4": p["Ks"] * p["K"] * p["Ke"] * p["Kt"] * p["N"],
        "b1": p["La"] * p["J"],
        "b2": p["b"] * p["La"] + p["Ra"] * p["J"],
        "b3": p["Ra"] * p["b"] + p["Kt"] * p["Kb"],
        "b4": 0.0,
    }


def plant(p: dict) -> tuple[list, list]:
    """``(num, den)`` of (3.72), highest power first."""
    c = coefficients(p)
    return [c["a4"]], [c["b1"], c["b2"], c["b3"], c["b4"]]


def plants(params: dict = PARAMS) -> dict:
    """The nominal, -50 % and +50 % plants (3.109)."""
    factors = {"nominal": 1.0, "lower": 0.5, "upper": 1.5}
    return {case: plant(perturbed(params, f)) for case, f in factors.items()}


# --- QRAWCP design, steps 1-10 (3.74)-(3.102) --------------------------------------------------


def design_chain(params: dict = PARAMS) -> dict:
    """The numbers of Section 3.4.2's design paragraph, as printed and corrected.

    Returns ``K_l`` (state order x1 = theta first), the LQR poles (3.92) (most negative first),
    ``c`` = [c2, c1, c0], ``lam4`` (3.95) and ``lam4_delta`` (3.96) as printed, the matched
    target ``p`` = [p1, p2, p3, p4] (3.99)-(3.100), the gains (3.102), the residual on s^3, and
    ``printed`` / ``corrected`` :class:`numeric.qrawcp.QrawcpResult` objects.
    """
    num, den = plant(params)
    co = coefficients(params)
    b1, b2 = co["b1"], co["b2"]
    # steps 4-7: LQR on (3.73) with B = e3 (also inside design(); done here for (3.90)-(3.92))
    A, B = canonical_form(den)
    res = lqr(A, B, np.diag(Q_DIAG), np.array([[R_WEIGHT]]))
    K = res.K[0]
    poles = np.sort(res.poles.real)  # all real here
    a = np.asarray(den[::-1][:3], float) / den[0]  # a0, a1, a2
    c = a + K  # c_i = a_i + k_{i+1}: s^3 + c2 s^2 + c1 s + c0
    # step 9, as printed: (3.95) with +b2/b1, then (3.96)
    lam4 = float(-(c[2] + b2 / b1))
    lam4_delta = lam4 + DELTA
    printed = design(num, den, q=list(Q_DIAG), r=R_WEIGHT, lam_rule=f"value:{lam4_delta!r}")
    # corrected: the exact s^3 match, with and without delta
    exact = design(num, den, q=list(Q_DIAG), r=R_WEIGHT, lam_rule="coefficient")
    corrected = design(num, den, q=list(Q_DIAG), r=R_WEIGHT, lam_rule="coefficient", delta=DELTA)
    return {
        "coefficients": co,
        "K_l": [float(v) for v in K],
        "lqr_poles": [float(v) for v in poles],
        "c": [float(c[2]), float(c[1]), float(c[0])],
        "lam4": float(lam4),
        "lam4_delta": float(lam4_delta),
        "lam4_corrected": float(exact.lam),
        "lam4_delta_corrected": float(corrected.lam),
        "p": [float(v) for v in printed.target_poly[1:]],
        "p_corrected": [float(v) for v in corrected.target_poly[1:]],
        "gains": (printed.Kp, printed.Ki, printed.Kd),
        "gains_corrected": (corrected.Kp, corrected.Ki, corrected.Kd),
        "residual_s3": float(printed.residual["s^3"]),
        "printed": printed,
        "exact": exact,
        "corrected": corrected,
    }


# --- simulations ---------------------------------------------------------------------------------


def controllers(settings: Settings, qrawcp_gains) -> dict:
    """The four PIDs of Table 3.3 with the loop settings (saturation, derivative, filter)."""
    sat = settings.saturation
    lim = {} if sat is None else {"u_min": -float(sat), "u_max": float(sat)}
    gains = {"QRAWCP": tuple(qrawcp_gains), **QUOTED_GAINS}
    return {
        m: PID(*gains[m], N=settings.derivative_filter,
               derivative=settings.derivative,
               anti_windup=settings.anti_windup, **lim)
        for m in METHODS
    }


def responses(settings: Settings, qrawcp_gains, params: dict = PARAMS) -> dict:
    """One batched simulation of every case of Section 3.4.2.

    Returns ``{"t": grid, case: {"y", "u", "e"}}`` with cases ``(method, plant, dist)`` for
    ``dist`` in ``"none"``, ``"input"`` (all plants) and ``"output"`` (nominal plant), each
    ``[nt]`` on ``t = 0 .. horizon_disturbance``.  The no-disturbance case cut at
    ``horizon_step`` is the step-response horizon (the simulation is causal).
    """
    settings = Settings.of(settings)
    dt = float(settings.dt)
    T = max(float(settings.horizon_disturbance),
            float(settings.horizon_step))
    nt = int(round(T / dt)) + 1
    t = np.arange(nt) * dt
    pl = plants(params)
    pids = controllers(settings, qrawcp_gains)
    d = disturbance_3_103(t)
    cases = [(m, p, "none") for p in PLANT_CASES for m in METHODS]
    cases += [(m, p, "input") for p in PLANT_CASES for m in METHODS]
    cases += [(m, "nominal", "output") for m in METHODS]
    di = np.array([d if c[2] == "input" else np.zeros(nt) for c in cases])
    do = np.array([d if c[2] == "output" else np.zeros(nt) for c in cases])
    sim = simulate([pl[c[1]] for c in cases], [pids[c[0]] for c in cases], t,
                   reference=1.0, input_disturbance=di, output_disturbance=do)
    out = {"t": t, "d": d}
    for i, c in enumerate(cases):
        out[c] = {"y": sim.y[i], "u": sim.u[i], "e": sim.e[i]}
    return out


def reference_step_specs(t, y, r: float = 1.0, band: float = 0.02) -> dict:
    """Table 3.4's step specs measured against the reference ``r`` (MATLAB
    ``stepinfo(y, t, r)``): ``tr`` (10 -> 90 % of r), ``ts`` (last exit from the +-2 % band of
    r, interpolated; NaN if the response is outside it at the end of the horizon), ``Mp``
    ((max y - r)/r as a fraction, >= 0), ``Atp`` (max |y|), ``tp`` and ``ess`` (``|r - y(T)|``).

    Local helper (ours, not :func:`numeric.stepspecs.step_specs`): that function measures
    t_r, t_s and M_p against the last sample ``y(T)`` and has no option for the reference; the
    printed QRAWCP row is relative to r (see the ``step_specs`` setting).  ``Atp``, ``tp`` and
    ``ess`` are the same in both conventions (tests/test_ch3_solar.py compares them).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)

    def crossing(level):
        idx = np.flatnonzero(y >= level)
        if idx.size == 0:
            return math.nan
        i = idx[0]
        if i == 0:
            return float(t[0])
        return float(t[i - 1] + (level - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1]))

    dev = np.abs(y - r) - band * abs(r)
    outside = np.flatnonzero(dev > 0)
    if outside.size == 0:
        ts = 0.0
    elif outside[-1] == y.size - 1:
        ts = math.nan  # not settled within the horizon
    else:
        i = outside[-1]
        ts = float(t[i] + dev[i] / (dev[i] - dev[i + 1]) * (t[i + 1] - t[i]))
    ip = int(np.argmax(np.abs(y)))
    return {
        "tr": crossing(0.9 * r) - crossing(0.1 * r),
        "ts": ts,
        "Mp": max(0.0, (float(y.max()) - r) / r),
        "Atp": float(abs(y[ip])),
        "tp": float(t[ip]),
        "ess": float(abs(r - y[-1])),
    }


# --- figures -----------------------------------------------------------------------------------


STYLES = {"QRAWCP": "-", "PSO": "--", "FFA": "-.", "CSA": ":"}


def _panel(title, ylabel, lines, xlim):
    return panel(title, "t (s)", ylabel, lines, xlim=list(xlim))


def _response_panels(sims, plant_case, dist, T, letter=("a", "b")):
    t = sims["t"]
    m = t <= T + 1e-12
    ys = [series(t[m], sims[(k, plant_case, dist)]["y"][m], LABELS[k], STYLES[k], n=MAX_POINTS)
          for k in METHODS]
    us = [series(t[m], sims[(k, plant_case, dist)]["u"][m], LABELS[k], STYLES[k], n=MAX_POINTS)
          for k in METHODS]
    ys.append(series(t[m], np.ones(int(m.sum())), "reference", "k:", n=MAX_POINTS))
    where = "" if plant_case == "nominal" else f", {PLANT_LABELS[plant_case]} plant"
    return [
        _panel(f"({letter[0]}) output theta_y{where}", "theta_y (rad)", ys, (0, T)),
        _panel(f"({letter[1]}) control signal{where}", "u (V)", us, (0, T)),
    ]


# --- the study ----------------------------------------------------------------------------------


def _fmt(x, digits=6):
    return f"{x:.{digits}g}"


@study("ch3", "solar-tracker", title="3.4 Comprehensive analysis for solar tracker system",
       settings=SETTINGS)
def solar_tracker(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    S = settings
    ids = {tab: Claims(out, tab) for tab in ("T3.2", "T3.3", "T3.4", "T3.5", "T3.6", "T3.7")}

    # ---- Table 3.2 and (3.109): the inputs --------------------------------------------------
    for k in TABLE_3_2:
        ids["T3.2"].value(k, PARAMS[k], note="input data (the value the model uses)",
                  basis="input")
    out.table(
        "Table 3.2", "Parameters of sun tracker system", ["Parameter", "Value", "Unit"],
        [[desc, ids["T3.2"].cell(k), unit] for k, (desc, _, unit) in TABLE_3_2.items()],
        notes="Input data; the model's values are the claims' regenerated values.",
    )
    out.artifact("Table 3.2", "rendered-input", "parameter table (input data)")
    for f, side in ((0.5, "lower"), (1.5, "upper")):
        pp = perturbed(PARAMS, f)
        for k in PERTURBED:
            out.value(f"S3.4/bounds/{k}/{side}", pp[k], settings=S.pick("perturbation"))

    # ---- design chain (3.88)-(3.102) ----------------------------------------------------------
    dc = design_chain(PARAMS)
    ds = S.pick("lqr_realisation")
    K = dc["K_l"]
    for i in range(3):  # printed in reverse order: K_l = [k3, k2, k1]
        out.value(f"S3.4/K_l/{i + 1}", K[2 - i], settings=ds,
                  note=f"printed position {i + 1} holds k{3 - i} (the gain of x{3 - i}): "
                       "the printed vector is in reverse state order (as MATLAB's tf2ss orders "
                       "the states)")
    for i in range(3):
        out.value(f"S3.4/lambda{i + 1}", dc["lqr_poles"][i], settings=ds)
    ls = S.pick("lqr_realisation", "lambda4")
    ap = "as-printed-formula"  # regenerated = the printed (3.95) chain, corrected beside it
    out.value("S3.4/lambda4", dc["lam4"], corrected=dc["lam4_corrected"], settings=ls,
              note="as printed: -(c2 + b2/b1); corrected (exact s^3 match): c2 - b2/b1 = k3 > 0",
              basis=ap)
    out.value("S3.4/lambda4_delta", dc["lam4_delta"], corrected=dc["lam4_delta_corrected"],
              settings=ls, note=f"lambda4 + delta, delta = {DELTA:g}", basis=ap)
    for i in range(4):
        out.value(f"S3.4/p{i + 1}", dc["p"][i], corrected=dc["p_corrected"][i], settings=ls,
                  note=("p1 is not matched: residual p1 - b2/b1 = "
                        f"{_fmt(dc['residual_s3'])}") if i == 0 else "", basis=ap)
    for name, g, gc in zip(("Kp", "Ki", "Kd"), dc["gains"], dc["gains_corrected"], strict=True):
        out.value(f"S3.4/{name}", g, corrected=gc, settings=ls, basis=ap,
                  note="corrected: the loop with the correct-sign lambda4 + delta is unstable")

    # ---- Table 3.3 -----------------------------------------------------------------------------
    for name, g in zip(("Kp", "Ki", "Kd"), dc["gains"], strict=True):
        ids["T3.3"].value(("QRAWCP", name), g, settings=ls, basis=ap)  # the S3.4 gains
    for m in QUOTED_GAINS:
        for name in ("Kp", "Ki", "Kd"):
            ids["T3.3"].value((m, name), None, basis="input",
                      note="quoted from [35]; used as an input of the simulations")
    out.table(
        "Table 3.3", "PID controller parameters", ["Method", "K_p", "K_i", "K_d"],
        [[LABELS[m]] + [ids["T3.3"].cell(m, n) for n in ("Kp", "Ki", "Kd")]
         for m in METHODS],
        notes="QRAWCP: regenerated by the design chain; PSO/FFA/CSA: quoted from [35].",
    )

    # ---- simulations ---------------------------------------------------------------------------
    sims = responses(S, dc["gains"], PARAMS)
    t = sims["t"]
    T1 = float(S.horizon_step)
    T5 = float(S.horizon_disturbance)
    m1 = t <= T1 + 1e-12
    m5 = t <= T5 + 1e-12
    sim_set = ("saturation", "derivative", "derivative_filter", "anti_windup", "dt")

    # Table 3.4 (step specs, horizon_step)
    ss = S.pick(*sim_set, "horizon_step", "step_specs")
    yq = np.array([sims[(m, "nominal", "none")]["y"][m1] for m in METHODS])
    last = step_specs(t[m1], yq, unsettled="nan")  # the y(T)-relative convention, for notes
    for j, m in enumerate(METHODS):
        sp = reference_step_specs(t[m1], yq[j])
        alt = {"tr": last["rise_time"][j], "ts": last["settling_time"][j],
               "Mp": last["overshoot"][j] / 100.0}
        for k in SPECS:
            note = ""
            if k in alt:
                note = (f"relative to y(T) instead of r (numeric.stepspecs): "
                        f"{_fmt(alt[k], 5)}" if math.isfinite(alt[k]) else
                        "relative to y(T): not settled")
            if k == "ts" and not math.isfinite(sp[k]):
                note = (f"not settled within the {T1:g} s horizon: |r - y(T)| = "
                        f"{_fmt(sp['ess'], 4)} > 2 %")
            ids["T3.4"].value((m, k), sp[k] if math.isfinite(sp[k]) else None,
                      settings=ss, note=note)
    out.table(
        "Table 3.4", "Output response of system",
        ["Method", "t_r (s)", "t_s (s)", "M_p", "A_tp", "t_p (s)", "e_ss"],
        [[LABELS[m]] + [ids["T3.4"].cell(m, k) for k in SPECS] for m in METHODS],
        notes=(f"Unit step, nominal plant, horizon {T1:g} s; specs relative to r = 1. The "
               "PSO/FFA/CSA rows print M_p in percent (100 (A_tp - 1)), the QRAWCP row as a "
               "fraction."),
    )

    # Table 3.5 (loop robustness)
    pl = plants(PARAMS)
    gains = {"QRAWCP": dc["gains"], **QUOTED_GAINS}
    key = {"GM": "gm_db", "wgc": "wgc", "PM": "pm_deg", "wpc": "wpc", "S": "sensitivity_peak",
           "DM": "delay_margin"}
    for m in METHODS:
        rob = loop_robustness(*pid_loop(*pl["nominal"], *gains[m]))
        for k in MARGINS:
            ids["T3.5"].value((m, k), rob[key[k]], settings=S.pick("derivative_filter"),
                      note="" if rob["closed_loop_stable"] else "closed loop unstable")
    out.table(
        "Table 3.5", "Loop robustness of PID compensated system",
        ["Method", "GM (dB)", "w_gc (rad/s)", "PM (deg)", "w_pc (rad/s)", "||S||_inf",
         "DM (s)"],
        [[LABELS[m]] + [ids["T3.5"].cell(m, k) for k in MARGINS] for m in METHODS],
        notes="L(s) = G(s) C(s) (3.105), nominal plant, ideal derivative; DM (3.106).",
    )

    # Tables 3.6 and 3.7 (integral indices)
    for tab, dist, mask, hz in (("T3.6", "none", m1, "horizon_step"),
                                ("T3.7", "input", m5, "horizon_disturbance")):
        st = S.pick(*sim_set, hz, "perturbation", *(("disturbance",) if dist == "input" else ()))
        e = np.array([sims[(m, p, dist)]["e"][mask] for p in PLANT_CASES for m in METHODS])
        ix = performance_indices(t[mask], e)
        j = 0
        for p in PLANT_CASES:
            for m in METHODS:
                for k in INDICES:
                    ids[tab].value((m, p, k), ix[k][j], settings=st)
                j += 1
    cols = ["Method"] + [f"{k} ({c})" for c in PLANT_CASES for k in INDICES]
    out.table(
        "Table 3.6", "Integral performance indices for +-50 % perturbation without disturbance",
        cols, [[LABELS[m]] + [ids["T3.6"].cell(m, p, k) for p in PLANT_CASES
                              for k in INDICES] for m in METHODS],
        notes=f"Unit step, horizon {T1:g} s; lower/upper: every parameter but N x0.5/x1.5.",
    )
    out.table(
        "Table 3.7", "Integral performance indices for +-50 % perturbation with input "
        "disturbance", cols,
        [[LABELS[m]] + [ids["T3.7"].cell(m, p, k) for p in PLANT_CASES
                        for k in INDICES] for m in METHODS],
        notes=f"Unit step and d(t) (3.103) at the plant input, horizon {T5:g} s.",
    )
    for a in ("Table 3.3", "Table 3.4", "Table 3.5", "Table 3.6", "Table 3.7"):
        out.artifact(a, "regenerated")

    # ---- figures ---------------------------------------------------------------------------------
    out.figure("Figure 3.7", "Step responses of system with PID without disturbance",
               _response_panels(sims, "nominal", "none", T1))
    out.figure("Figure 3.8", "Disturbance (d(t)) applied to system",
               [_panel("d(t) (3.103)", "d(t)", [series(t[m5], sims["d"][m5], "d(t)",
                                                       n=MAX_POINTS)], (0, T5))])
    out.figure("Figure 3.9", "Step responses of system with input disturbance",
               _response_panels(sims, "nominal", "input", T5))
    out.figure("Figure 3.10", "Step responses of system with output disturbance",
               _response_panels(sims, "nominal", "output", T5),
               note="theta_y is the measured output (plant output + d(t)). The +-50 V spikes "
                    "at 2 s and 4 s are the ideal derivative of the jumps of d(t) in the "
                    "measured output: an impulse, clipped by the saturation to one time step.")
    for fid, dist, T, title in (
        ("Figure 3.11", "none", T1,
         "Response for +-50 % parametric uncertainties in system without disturbance"),
        ("Figure 3.12", "input", T5,
         "Response for +-50 % parametric uncertainties with input disturbance in system"),
    ):
        lo = _response_panels(sims, "lower", dist, T, ("a", "c"))
        up = _response_panels(sims, "upper", dist, T, ("b", "d"))
        out.figure(fid, title, [lo[0], up[0], lo[1], up[1]], layout=[2, 2])
    for f in ("Figure 3.7", "Figure 3.8", "Figure 3.9", "Figure 3.10", "Figure 3.11",
              "Figure 3.12"):
        out.artifact(f, "regenerated")
    out.artifact("Figure 3.5", "not-regenerable", "diagram (sun tracker layout)")
    out.artifact("Figure 3.6", "not-regenerable", "diagram (model of the solar tracker)")

    out.section("QRAWCP design for the solar tracker (3.72)-(3.102)", *_derivation(dc))
    return out


def _derivation(dc: dict) -> list[dict]:
    co = dc["coefficients"]
    rows = [
        ("a4/b1, b2/b1, b3/b1", ", ".join(_fmt(co[k] / co["b1"]) for k in ("a4", "b2", "b3"))),
        ("K_l = [k1, k2, k3] (state order; printed reversed)", ", ".join(map(_fmt, dc["K_l"]))),
        ("LQR poles (3.92)", ", ".join(map(_fmt, dc["lqr_poles"]))),
        ("c2, c1, c0 (s^3 + c2 s^2 + c1 s + c0)", ", ".join(map(_fmt, dc["c"]))),
        ("lambda4 as printed -(c2 + b2/b1)", _fmt(dc["lam4"])),
        ("lambda4 corrected c2 - b2/b1 (exact s^3 match; RHP)", _fmt(dc["lam4_corrected"])),
        ("lambda4 + delta as printed", _fmt(dc["lam4_delta"])),
        ("lambda4 + delta corrected", _fmt(dc["lam4_delta_corrected"])),
        ("p1..p4 = (s - lambda4)(s^3 + c2 s^2 + c1 s + c0)", ", ".join(map(_fmt, dc["p"]))),
        ("residual on s^3: p1 - b2/b1 (not matched)", _fmt(dc["residual_s3"])),
        ("Kp, Ki, Kd (as printed)", ", ".join(map(_fmt, dc["gains"]))),
        ("closed-loop poles with these gains",
         ", ".join(f"{_fmt(r)}{'+' if i >= 0 else '-'}{_fmt(abs(i))}j" if i else _fmt(r)
                   for r, i in dc["printed"].closed_loop_poles)),
        ("Kp, Ki, Kd (corrected lambda4 + delta)", ", ".join(map(_fmt, dc["gains_corrected"]))),
        ("closed loop stable (corrected)", str(dc["corrected"].stable)),
    ]

    def formulas(result) -> dict:
        """The design's formulas (its ``formulas``: LaTeX only, from the generated code's
        manifest) as formulas with their plain text: the SymPy expressions are those of the same
        matching (:func:`derive.qrawcp.matching`, cached; checked to give the same LaTeX)."""
        names = {"Kp": ("K_p", "Kp"), "Ki": ("K_i", "Ki"), "Kd": ("K_d", "Kd"),
                 "L": ("L", "L"), "lam": (r"\lambda", "λ"),
                 "residual_s3": (r"\text{residual}_{s^3}", "residual on s^3")}
        kind, _, _ = result.rule.partition("+")
        mt = dq.matching(len(result.den) - 1, kind.partition(":")[0],
                         result.rule.endswith("+pi"), len(result.num) - 1)
        if mt.latex() != result.formulas:
            raise RuntimeError(f"the formulas of rule {result.rule!r} are not those of its "
                               "matching")
        exprs = {**mt.staged, **{f"residual_s{p}": v for p, v in mt.residual.items()}}

        def name(k: str) -> tuple[str, str]:
            return names.get(k, (r"\mathrm{" + k.replace("_", r"\_") + "}", k))

        return content.ul(*[content.equation(name(k)[1], exprs[k], lhs_tex=name(k)[0])
                            for k in result.formulas])

    return [
        content.p("Plant (3.72) in monic form b0/(s^3 + a2 s^2 + a1 s + a0) with b0 = a4/b1, "
                  "a2 = b2/b1, a1 = b3/b1, a0 = b4/b1 = 0. LQR on (3.73) with B = e3, Q = I, "
                  f"R = {R_WEIGHT:g}; c_i = a_i + k_(i+1). The target (s + L)(s^3 + c2 s^2 + "
                  "c1 s + c0), L = -lambda4, is matched on s^2, s^1, s^0 only (three gains): "
                  "(3.102) regenerated from the polynomial product (the printed (3.91)-(3.101) "
                  "algebra is garbled)."),
        content.p("As printed (rule value: L = -lambda4 given by (3.95)-(3.96)):"),
        formulas(dc["printed"]),
        content.p("Corrected (rule coefficient: L from the s^3 coefficient, lambda = -L + "
                  "delta):"),
        formulas(dc["corrected"]),
        content.table(["quantity", "value"], rows),
        content.p("(3.95) as printed has the sign of b2/b1 wrong; the exact s^3 match puts the "
                  "added pole at c2 - b2/b1 = k3 > 0 (right half plane), and delta = 1e4 moves "
                  "it further right: the correct-sign design is unstable. The thesis's gains are "
                  "those of the added pole at lambda4 = -2510 (rule value:-2510), which leaves "
                  "the s^3 coefficient unmatched."),
    ]
