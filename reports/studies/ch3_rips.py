"""Section 3.6.3 and Appendix B: the rotary inverted pendulum (RIPS).

- Table B.1 rendered (input data; ``J_r = M_r L_r^2/12``, ``J_p = M_p L_p^2/12``, g = 9.81, no
  viscous damping: ERRATA).
- (3.145)-(3.146) regenerated from the Euler-Lagrange model (:mod:`derive.models.rips`): every
  printed entry gets the *as-printed reading* (the back-EMF term scaled by ``k_m/R_m`` once too
  often, the reading that reproduces the printed numbers) as ``regenerated`` and, where the
  printed number is wrong, the derivation as ``corrected``; the decisions are computed
  (:func:`derive.models.rips.compare_printed`), including the printed (B.1)-(B.8).
- The designs of 3.6.3: the LQG compensator ``H(s) = K (sI - A + BK + LC)^-1 L`` (the text's
  "proposed approach using LQG"), the LQR with ``Q = I4``, ``R = 1`` (velocities from a
  filtered derivative, the text's "derivative function"), and the SIMO QRAWCP PID pairs
  (3.33)/(3.39) from the LQG compensator poles (LQG-QRAWCP) and from the LQR poles (LQR-PID).
- Simulated counterparts (the nonlinear model, +-10 V, seeded measurement noise) of Figures
  3.20 (LQG) and 3.21 (LQR) and of Table 3.9: "simulation, not a measurement"; the printed
  hardware values stay not-reproducible claims beside them.
"""

from __future__ import annotations

import numpy as np

from derive.models import rips as drips
from numeric import rips as nrips
from numeric.indices import performance_indices
from numeric.lqg import lqg
from numeric.lqr import lqr
from reports import content
from reports.kit import Claims, panel, series
from reports.study import Settings, StudyOutput, setting, study

SETTINGS = {
    "model": setting(
        {"Jr": "Mr Lr^2/12", "Jp": "Mp Lp^2/12", "g": 9.81, "Dr": 0.0, "Dp": 0.0,
         "alpha": "0 upright, sign of (3.146)"},
        "Table B.1 gives the inertias as formulas; g and the damping are not given (ERRATA)"),
    "weights": setting({"Q": "I4", "R": 1.0},
                       "printed for the LQR compensator; assumed the same for the LQG regulator"),
    "lqg_noise": setting(
        {"W": 1.0, "G": "B", "V": 0.03},
        "not given (ERRATA: 'the LQG weights are never given'); process noise with the input; "
        "V = 0.03 I2 keeps the compensator stable (V = I2 makes it unstable)"),
    "lam_rule": setting(6.0, "compensating pole at 6x the real part of the slowest target "
                             "pole, the rule the thesis states for the QUBE LQR-PID"),
    "free_gain": setting("minimum norm", "(3.39) gives 5 equations for 6 gains; the thesis does "
                                         "not say which gain it fixed"),
    "derivative_filter": setting(100.0, "N (rad/s) of N s/(s + N) for the velocities of the "
                                        "LQR and the PID derivatives; not stated"),
    "sample_time": setting(0.002, "controller sampled at 500 Hz (ZOH), plant by RK4 per "
                                  "sample; not stated"),
    "horizon": setting(30.0, "not stated; Table 3.9's ITAE/IAE and ITSE/ISE of theta (about "
                             "14 s) suggest errors spread over about 30 s"),
    "reference": setting({"amplitude": 0.35, "period": 8.0},
                         "text: 'square wave input trajectory given to rotary arm'; amplitude "
                         "(+-20 deg) and period not stated"),
    "alpha0": setting(0.1, "initial pendulum angle (rad) near upright, where balancing is "
                           "engaged; not stated"),
    "noise": setting({"std": 8.9e-4, "seed": 3609},
                     "measurement noise on theta and alpha: the quantisation std q/sqrt(12) of "
                     "a 2048-count encoder, Gaussian, seeded"),
    "u_limit": setting(10.0, "the +-10 V limit also used for the QUBE cases"),
}

_SIM = ("lqg_noise", "weights", "derivative_filter", "sample_time", "horizon", "reference",
        "alpha0", "noise", "u_limit", "model")


def square_wave(t, amplitude: float, period: float):
    """``+A`` for the first half of each period, ``-A`` for the second."""
    t = np.asarray(t, float)
    return np.where((t % period) < period / 2, amplitude, -amplitude)


def designs(s: Settings) -> dict:
    """LQR, LQG and the two SIMO QRAWCP PID pairs at Table B.1 (corrected model)."""
    s = Settings.of(s)
    A, B, C, _ = nrips.linear_model()
    Q, R = np.eye(4), np.eye(1) * s.weights["R"]
    K, _, rpoles = lqr(A, B, Q, R)
    W = np.eye(1) * s.lqg_noise["W"]
    V = np.eye(2) * s.lqg_noise["V"]
    g = lqg(A, B, C, Q, R, W, V)
    mult = s.lam_rule
    out = {"A": A, "B": B, "C": C, "K": np.asarray(K), "lqr_poles": np.asarray(rpoles),
           "lqg": g, "Q": Q, "R": R}
    for name, poles in (("lqrpid", np.asarray(rpoles)), ("lqgpid", g.compensator_poles)):
        slow = min(np.real(poles), key=abs)
        out[name] = nrips.simo_qrawcp(poles, mult * slow)
        out[name]["lam"] = mult * slow
    return out


def simulations(s: Settings, d: dict) -> dict:
    """The four controllers on the nonlinear RIPS (one batch)."""
    s = Settings.of(s)
    dt = s.sample_time
    t = np.arange(0.0, s.horizon + dt / 2, dt)
    ref = s.reference
    Nf = s.derivative_filter
    g = d["lqg"]
    ctrls = [
        nrips.observer(d["A"], d["B"], d["C"], g.K, g.L, label="proposed (LQG)"),
        nrips.state_feedback(d["K"], N=Nf, label="LQR"),
        nrips.pid_pair([d["lqgpid"]["gains"][k] for k in nrips.GAIN_NAMES], N=Nf,
                       label="LQG-QRAWCP PID pair"),
        nrips.pid_pair([d["lqrpid"]["gains"][k] for k in nrips.GAIN_NAMES], N=Nf,
                       label="LQR-PID pair"),
    ]
    noise = s.noise
    res = nrips.simulate(
        ctrls, t, [0.0, s.alpha0, 0.0, 0.0],
        lambda tt: square_wave(tt, ref["amplitude"], ref["period"]),
        u_limit=s.u_limit, noise_std=(noise["std"], noise["std"]),
        seed=noise["seed"])
    res["upright"] = [bool(np.all(np.isfinite(x)) and np.max(np.abs(x[:, 1])) < np.pi / 2)
                      for x in res["x"]]
    res["indices"] = []
    for b in range(len(ctrls)):
        if res["upright"][b]:
            ia = performance_indices(t, res["x"][b][:, 1])
            it = performance_indices(t, res["r"] - res["x"][b][:, 0])
            res["indices"].append({"alpha": ia, "theta": it})
        else:
            res["indices"].append(None)
    return res


def _figure(out, fig_id, title, res, b):
    t, x = res["t"], res["x"][b]
    out.figure(fig_id, title, [
        panel("(a) rotary arm", "t (s)", "theta (rad)",
              [series(t, res["r"], "reference", "--"), series(t, x[:, 0], "theta")]),
        panel("(b) pendulum angle", "t (s)", "alpha (rad)", [series(t, x[:, 1], "alpha")]),
        panel("(c) control signal", "t (s)", "V_m (V)", [series(t, res["u"][b], "V_m")]),
    ], layout=[1, 3], note="Simulation, not a measurement: the nonlinear Euler-Lagrange model "
                           "at Table B.1, square-wave arm reference, +-10 V, seeded noise "
                           "(settings in the ledger).")


def _model_claims(out: StudyOutput, s: Settings) -> list[dict]:
    rows = drips.compare_printed()
    st = s.pick("model")
    for r in rows:
        if r["equation"] not in ("3.145", "3.146"):
            continue
        cid = f"Eq{r['equation']}/{r['entry']}"
        corrected = None if r["equal"] else r["value_derived"]
        out.value(cid, r["value_reading"], corrected=corrected, settings=st,
                  note=r["note"], basis="computed" if r["equal"] else "as-printed-formula")
    return rows


@study("ch3", "rips", title="3.6.3 Case 3: Rotary inverted pendulum system (RIPS)",
       settings=SETTINGS)
def rips(s: Settings) -> StudyOutput:
    out = StudyOutput()
    # ---- Table B.1 ---------------------------------------------------------------------
    tb = nrips.table_b_1()
    tb1, t39 = Claims(out, "TB.1"), Claims(out, "T3.9")
    table_rows = []
    for name, sym, desc, text, unit in drips.TABLE_B_1_ROWS:
        if name in ("Jr", "Jp"):
            table_rows.append([sym, desc, f"{text} = {tb[name]:.6g}", unit])
        else:  # echoed from the parameters the model uses; the others are rendered as printed
            used = name in tb
            cell = tb1.value(name, float(tb[name]) if used else float(text),
                             settings=s.pick("model"), basis="input",
                             note="the value the model uses (numeric.rips.table_b_1)" if used
                             else "not used by the model (rendered as printed)")
            table_rows.append([sym, desc, cell, unit])
    out.table("Table B.1", "Quanser Qube servo2 setup parameters",
              ["Symbol", "Description", "Value", "Units"], table_rows,
              notes="Input data.  The model uses R_m, k_t, k_m, M_r, L_r, M_p, L_p and the "
                    "inertias; g = 9.81 and D_r = D_p = 0 are not given (ERRATA).")
    out.artifact("Table B.1", "rendered-input", "parameter table (input data)")
    # ---- (3.145)-(3.146) and (B.1)-(B.8) -------------------------------------------------
    rows = _model_claims(out, s)
    out.table("Eq. 3.146", "State-space model (3.146): printed, as-printed reading, corrected",
              ["Entry", "Printed", "As-printed reading", "Corrected", "Note"],
              [[r["entry"], {"claim": f"Eq3.146/{r['entry']}"},
                {"value": r["value_reading"]}, {"value": r["value_derived"]}, r["note"]]
               for r in rows if r["equation"] == "3.146"],
              notes="As-printed reading: the back-EMF term scaled by k_m/R_m once too often.")
    out.table("Eq. 3.145", "Transfer functions (3.145): printed, as-printed reading, corrected",
              ["Coefficient", "Printed", "As-printed reading", "Corrected", "Note"],
              [[r["entry"], {"claim": f"Eq3.145/{r['entry']}"}, {"value": r["value_reading"]},
                {"value": r["value_derived"]}, r["note"]]
               for r in rows if r["equation"] == "3.145"])
    out.table("Appendix B equations", "Appendix B (B.1)-(B.8) against the Euler-Lagrange model",
              ["Equation", "Holds in the convention of (3.146)", "Note"],
              [[r["equation"], "yes" if r["equal"] else "no", r["note"]]
               for r in rows if r["equation"].startswith("B.")])
    # ---- designs ---------------------------------------------------------------------
    d = designs(s)
    wst = s.pick("weights")
    Qd = np.diag(d["Q"])  # the weights the LQR/LQG designs use
    for i in range(4):
        out.value(f"S3.6/rips/lqr/Q{i + 1}{i + 1}", float(Qd[i]), settings=wst, basis="input")
    out.value("S3.6/rips/lqr/R", float(d["R"][0, 0]), settings=wst, basis="input")
    g = d["lqg"]
    design_rows = [
        ["LQR gain K (Q = I4, R = 1)", str(np.round(d["K"].ravel(), 4).tolist())],
        ["LQR closed-loop poles", str(np.round(d["lqr_poles"], 4).tolist())],
        ["Kalman gain L", str(np.round(np.asarray(g.L), 4).tolist())],
        ["LQG compensator poles", str(np.round(g.compensator_poles, 4).tolist())],
        ["LQG closed-loop poles", str(np.round(g.closed_loop_poles, 4).tolist())],
    ]
    for key, what in (("lqgpid", "LQG-QRAWCP PID pair"), ("lqrpid", "LQR-PID pair")):
        gains = d[key]["gains"]
        design_rows.append([f"{what}: compensating pole", f"{d[key]['lam']:.6g}"])
        design_rows.append([f"{what}: gains (kp1, ki1, kd1; kp2, ki2, kd2)",
                            ", ".join(f"{k} = {gains[k]:.6g}" for k in nrips.GAIN_NAMES)])
    out.table("S3.6.3 designs", "RIPS designs of Section 3.6.3 (regenerated; the thesis "
              "prints none of these numbers)", ["Quantity", "Value"], design_rows,
              notes="SIMO QRAWCP on the common-denominator plant (3.145): the loop (3.33) "
                    "matched to the four target poles and the compensating pole, minimum-norm "
                    "gains (one gain is free).")
    # ---- simulations -------------------------------------------------------------------
    res = simulations(s, d)
    sst = s.pick(*_SIM)
    keys = (("proposed", 0), ("lqrpid", 1))
    for key, b in keys:
        idx = res["indices"][b]
        for sig in ("alpha", "theta"):
            for k in ("ISE", "IAE", "ITSE", "ITAE"):
                val = None if idx is None else float(idx[sig][k])
                t39.value((key, sig, k), val, settings=sst,
                          note="simulation, not a measurement" + (
                              "" if idx is not None else ": the pendulum falls"))
    t9 = []
    for key, label in (("proposed", "Proposed (LQG)"), ("lqrpid", "LQR-PID (LQR)")):
        t9.append([label] + [t39.cell(key, sig, k) for sig in ("alpha", "theta")
                             for k in ("ISE", "IAE", "ITSE", "ITAE")])
    for b, label in ((2, "LQG-QRAWCP PID pair (not in the thesis's table)"),
                     (3, "LQR-PID pair (not in the thesis's table)")):
        idx = res["indices"][b]
        t9.append([label] + [("falls" if idx is None else {"value": float(idx[sig][k])})
                             for sig in ("alpha", "theta") for k in ("ISE", "IAE", "ITSE",
                                                                     "ITAE")])
    t9_note = (
        "Simulation, not a measurement: the printed values are hardware measurements.  "
        "'Regenerated' is the nonlinear model with the settings in the ledger (alpha: error "
        "from upright; theta: reference - theta).  The two PID-pair rows are the SIMO QRAWCP "
        "designs (not in the thesis's table): the LQG-QRAWCP pair inherits the fast LQG "
        "compensator poles, needs gains of order 10^2-10^3 and does not balance with the "
        "N = 100 derivative filter, 500 Hz sampling and +-10 V.")
    cols = ["Method"] + [f"{sig} {k}" for sig in ("alpha", "theta")
                         for k in ("ISE", "IAE", "ITSE", "ITAE")]
    out.table("Table 3.9", "Performance indices for RIPS (simulation, not a measurement)", cols,
              t9, notes=t9_note)
    reason = "hardware measurement; simulated on the nonlinear model (labelled)"
    out.artifact("Table 3.9", "simulated-counterpart", reason)
    _figure(out, "Figure 3.20", "Qube servo RIPS control, proposed (LQG) (simulation, not a "
            "measurement)", res, 0)
    _figure(out, "Figure 3.21", "Qube servo RIPS control by LQR (simulation, not a "
            "measurement)", res, 1)
    for fid in ("Figure 3.20", "Figure 3.21"):
        out.artifact(fid, "simulated-counterpart", reason)
    out.section("RIPS model (Appendix B)", _model())
    return out


def _model() -> dict:
    sub = content.sub
    return content.p(
        "Euler-Lagrange model of the Furuta pendulum (Quanser's form (B.1)-(B.2), α = 0 upright, "
        "the sign of α chosen so that the signs of (3.146) follow), motor torque τ = k",
        sub("t"), "(V", sub("m"), " - k", sub("m"), "θ')/R", sub("m"), " (B.3).  The printed "
        "(3.146) equals the derivation except the back-EMF column, which is scaled by k",
        sub("m"), "/R", sub("m"), " once too often (A43, and A33 with a further typo); (3.145) "
        "inherits that reading (d1), flips the sign of d3 and drops the exponent of b2; a2 and "
        "a3 are exactly zero in the derivation.  (B.2) and (B.5)-(B.7) hold only for α measured "
        "from the hanging position with the opposite sign (table 'Appendix B equations').")
