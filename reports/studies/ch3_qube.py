"""Sections 3.5-3.6.2: the LQG compensator and LQG-QRAWCP on the QUBE-Servo 2.

- Section 3.5 (3.110)-(3.128): the LQG design (:mod:`numeric.lqg`; closed forms for n = 1, 2 in
  :mod:`derive.lqg`), shown as formulas.
- 3.6.1 position (3.129)-(3.139) and 3.6.2 velocity (3.140)-(3.144): the proposed LQG-QRAWCP
  matches the LQG compensator's characteristic polynomial ``det(sI - A + BK + LC)`` times one
  compensating pole against the PID loop polynomial, for a chosen ``Kd`` (position) or
  ``Kd, Ki`` (velocity).  The matching formulas are derived in :func:`derive.lqg.
  position_matching` / :func:`derive.lqg.velocity_matching` (the printed position formulas are
  right; the printed velocity ones are garbled: both are evaluated).  The LQG weights are never
  given (ERRATA): they are recorded settings, and a least-squares search over diagonal weights
  shows whether any reproduce the printed numbers.
- The cited LQR-PID baselines ("the pole at six times the real part of the dominant pole"): LQR
  only, Q = I, R = 1 (kept from the earlier study).
- Table 3.8 and Figures 3.15-3.18 are hardware measurements: their simulated counterparts run the
  printed gains (the controllers the hardware ran) on the model (3.130) with the settings below
  (unit set-point step, +-10 V command limit, seeded measurement noise).  Section 3.6.3 (RIPS,
  Figures 3.19-3.21, Table 3.9) is the study ``reports/studies/ch3_rips.py``.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize
import sympy

from derive import codegen
from derive import lqg as dl
from numeric.indices import performance_indices
from numeric.lqg import lqg
from numeric.lqr import lqr
from numeric.qrawcp import design
from numeric.simulate import PID, simulate
from reports import content
from reports.kit import panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch3"

#: (3.130): model steady-state gain, time constant and the coefficient a0.
K_QUBE, TAU_QUBE, A0_QUBE = 26.5, 0.155, 1.0

#: Printed gains of Section 3.6 (what the hardware ran): position proposed (Kd chosen 0.08),
#: position LQR-PID, velocity proposed (Kd, Ki chosen), velocity LQR-PID.
PRINTED_GAINS = {
    ("position", "proposed"): (5.66285, 0.903277, 0.08),
    ("position", "lqrpid"): (2.1, 3.5, 1.0),
    ("velocity", "proposed"): (2.1, 3.5, 1.0),
    ("velocity", "lqrpid"): (2.1, 3.5, 1.0),
}

SETTINGS = {
    "weights": setting(
        {"Q": "identity", "R": 1.0},
        "Section 3.6 gives R = [1/r] without r and no Q; ERRATA: Q = I, R = 1 unless stated",
    ),
    "multiple": setting(6, "text: 'six times of the real part of the dominant pole'"),
    "velocity_kd": setting(1.0, "text: 'K_d is selected same as in LQG' and K_d = 1 for LQG"),
    "lqg_realisation": setting(
        "(3.132): A = [[0, 1], [0, -a0/tau]], B = [0, K/tau]^T, C = [1, 0]; velocity: "
        "A = -1/tau, B = K/tau, C = 1",
        "(3.132) as printed (B = [0, beta1]); C is not printed: the measured output is the "
        "position (velocity)",
    ),
    "lqg_weights": setting(
        {"Q": "identity", "R": 1.0, "W": 1.0, "V": 1.0, "G": "B"},
        "the LQG weights and noise intensities are never given (ERRATA): Q = I, R = 1 as for "
        "the LQR-PID, unit noise intensities, process noise entering with the input",
    ),
    "position_kd": setting(0.08, "text: 'On assuming K_d = 0.08'"),
    "velocity_lqg_gains": setting({"Kd": 1.0, "Ki": 3.5},
                                  "text: 'we assume K_d = 1 and K_i = 3.5'"),
    "weight_search": setting(
        {"starts": [[0, 0, 0], [5, 0, 5], [-5, -5, 10], [10, 5, 0]], "params": "ln q1, ln q2, "
         "ln(W/V)", "R": 1.0, "V": 1.0},
        "diagonal weights: only Q/R and W/V matter; least squares on the logarithms from "
        "four starts (scipy least_squares)",
    ),
    "infer_weights": setting(
        {"starts": 4, "bounds": [1e-6, 1e6], "seed": 0, "R": 1.0},
        "numeric.infer_weights (diagonal Q, R = 1) on the position LQR-PID; 4 seeded starts "
        "keep the study fast"),
    "sim_gains": setting("printed", "the hardware ran the printed gains: the simulated "
                                    "counterparts use them"),
    "sim_reference": setting(
        {"position": 1.0, "velocity": 1.0, "t0": 0.0},
        "the text says only 'set-point tracking'; Table 3.8's ISE/IAE ~ 0.5 is that of an "
        "error of unit amplitude: a unit step (1 rad, 1 rad/s) at t = 0",
    ),
    "sim_horizon": setting(10.0, "not stated; 10 s (the indices weight the slow tails)"),
    "sim_dt": setting(0.002, "500 Hz, the QUBE-Servo 2 courseware sample rate (not stated)"),
    "sim_voltage_limit": setting(
        10.0, "not stated in the thesis; +-10 V is the standard command limit of the Quanser "
              "QUBE-Servo 2 courseware models"),
    "sim_derivative": setting(
        {"N": 100.0, "on": "measurement"},
        "not stated; a filtered derivative (N = 100 rad/s) of the measured output, as in "
        "Section 3.4: no derivative kick on the set-point step, noise kept below the limit"),
    "sim_noise": setting(
        {"position_std": 0.00307, "velocity_std": 0.02, "seed": 36, "kind": "white Gaussian "
         "per sample, linear between samples"},
        "encoder resolution 2 pi/2048 rad for the position; a derived velocity noise of "
        "0.02 rad/s (not stated); seeded; the indices use the measured error r - y_measured, "
        "as a hardware log does"),
}


# ---- LQR-PID baselines (kept) ----------------------------------------------------------------

def position_lqr_pid(s: Settings) -> dict:
    """(3.136)-(3.139): G = K/(tau s^2 + a0 s), LQR-PID with the pole at 6x the dominant pole."""
    s = Settings.of(s)
    num = [K_QUBE]
    den = [TAU_QUBE, A0_QUBE, 0.0]
    d = design(num, den, lam_rule=f"dominant:{s.multiple}")
    return {"Kp": d.Kp, "Ki": d.Ki, "Kd": d.Kd, "lam": d.lam, "stable": d.stable}


def velocity_lqr_pid(s: Settings) -> dict:
    """(3.141)-(3.144) for P = K/(tau s + 1) with Kd fixed.

    The printed (3.143)-(3.144) are garbled (s^2 twice, (1 + K_d) for tau + K K_d).  Matching
    ``(tau + K Kd) s^2 + (1 + K Kp) s + K Ki`` against ``(tau + K Kd)(s + l1)(s + l2)`` with
    ``-l1`` the LQR pole (Q = R = 1 on x' = -x/tau + u) and ``l2 = 6 l1`` gives
    ``Kp = ((l1 + l2)(tau + K Kd) - 1)/K`` and ``Ki = l1 l2 (tau + K Kd)/K``.
    """
    s = Settings.of(s)
    a = 1.0 / TAU_QUBE
    res = lqr(np.array([[-a]]), np.array([[1.0]]), np.eye(1), np.eye(1))
    l1 = -float(np.real(res.poles[0]))
    l2 = s.multiple * l1
    kd = s.velocity_kd
    lead = TAU_QUBE + K_QUBE * kd
    return {"Kp": ((l1 + l2) * lead - 1.0) / K_QUBE, "Ki": l1 * l2 * lead / K_QUBE, "Kd": kd,
            "lam": -l2}


def lqrpid_weight_inference(s: Settings) -> dict:
    """Whether any diagonal weights reproduce the printed LQR-PID gains (2.1, 3.5, 1).

    Position: :func:`numeric.infer_weights.infer_weights` with rule ``dominant:6``.  Velocity:
    the LQR pole of x' = -x/tau + u is ``-l1``, ``l1 = sqrt(1/tau^2 + q/r) >= 1/tau``; the
    printed Kp with the stated Kd needs ``7 l1 (tau + K Kd) = K Kp + 1``, i.e. the ``l1`` below.
    """
    s = Settings.of(s)
    from numeric.infer_weights import infer_weights

    cfg = s.infer_weights
    kp, ki, kd = PRINTED_GAINS[("position", "lqrpid")]
    m = s.multiple
    res = infer_weights([K_QUBE], [TAU_QUBE, A0_QUBE, 0.0], [kp, ki, kd],
                        lam_rule=f"dominant:{m}", r=float(cfg["R"]), bounds=tuple(cfg["bounds"]),
                        starts=int(cfg["starts"]), seed=int(cfg["seed"]))
    vkp, vki, vkd = PRINTED_GAINS[("velocity", "lqrpid")]
    lead = TAU_QUBE + K_QUBE * vkd
    l1_needed = (K_QUBE * vkp + 1.0) / ((1 + m) * lead)
    return {"position": res, "velocity_l1_needed": l1_needed,
            "velocity_l1_min": 1.0 / TAU_QUBE,
            "velocity_ki_at_l1": m * l1_needed**2 * lead / K_QUBE}


# ---- LQG-QRAWCP (proposed) --------------------------------------------------------------------

def position_model() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(3.132) for (3.129)-(3.130): monic den s^2 + (a0/tau) s, beta1 = K/tau, C = [1, 0]."""
    A = np.array([[0.0, 1.0], [0.0, -A0_QUBE / TAU_QUBE]])
    B = np.array([[0.0], [K_QUBE / TAU_QUBE]])
    C = np.array([[1.0, 0.0]])
    return A, B, C


def velocity_model() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(3.140): x' = -x/tau + (K/tau) u, y = x."""
    return (np.array([[-1.0 / TAU_QUBE]]), np.array([[K_QUBE / TAU_QUBE]]),
            np.array([[1.0]]))


def _lqg_design(model, q: np.ndarray, w: float, r: float = 1.0, v: float = 1.0):
    A, B, C = model
    return lqg(A, B, C, q, [[r]], [[w]], [[v]])


def _eval(expr: sympy.Expr, **vals) -> float:
    subs = {dl.Kq: K_QUBE, dl.tau: TAU_QUBE, dl.a0q: A0_QUBE}
    names = {"l1": dl.l1, "l2": dl.l2, "Kd": dl.Kd, "Ki": dl.Ki, "Kp": dl.Kp, "lam": dl.lam}
    subs.update({names[k]: x for k, x in vals.items()})
    return float(expr.subs(subs))


def position_lqg(s: Settings, q=None, w=None) -> dict:
    """(3.133)-(3.135): l1, l2 of the LQG compensator, then lambda_3, Kp, Ki for the chosen Kd."""
    s = Settings.of(s)
    wts = s.lqg_weights
    q = np.eye(2) if q is None else q
    w = float(wts["W"]) if w is None else w
    res = _lqg_design(position_model(), q, w, float(wts["R"]), float(wts["V"]))
    l1, l2 = res.den[1], res.den[2]
    kd = float(s.position_kd)
    m = dl.position_matching()
    lam = _eval(m["lam"], l1=l1, Kd=kd)
    kp = _eval(m["Kp"], l1=l1, l2=l2, Kd=kd)
    ki = _eval(m["Ki"], l1=l1, l2=l2, Kd=kd)
    loop = [TAU_QUBE, K_QUBE * kd + A0_QUBE, K_QUBE * kp, K_QUBE * ki]
    return {"l1": l1, "l2": l2, "lam": lam, "Kp": kp, "Ki": ki, "Kd": kd, "lqg": res,
            "loop_roots": np.roots(loop), "stable": bool(np.max(np.roots(loop).real) < 0)}


def velocity_lqg(s: Settings) -> dict:
    """(3.141)-(3.142): l1 of the LQG compensator, lambda_2 and Kp (derived and as printed)."""
    s = Settings.of(s)
    wts = s.lqg_weights
    res = _lqg_design(velocity_model(), np.eye(1), float(wts["W"]), float(wts["R"]),
                      float(wts["V"]))
    l1 = res.den[1]
    g = s.velocity_lqg_gains
    kd, ki = float(g["Kd"]), float(g["Ki"])
    m = dl.velocity_matching()
    return {"l1": l1, "Kd": kd, "Ki": ki, "lqg": res,
            "lam": _eval(m["lam"], l1=l1, Kd=kd, Ki=ki),
            "Kp": _eval(m["Kp"], l1=l1, Kd=kd, Ki=ki),
            "lam_printed": _eval(m["printed_lam"], l1=l1, Kd=kd, Ki=ki),
            "Kp_printed": _eval(m["printed_Kp"], l1=l1, Kd=kd, Ki=ki)}


def implied_position(s: Settings) -> dict:
    """What the printed lambda_3 and Kp imply: l1 from lambda_3, l2 from Kp, then Ki."""
    s = Settings.of(s)
    kd = float(s.position_kd)
    lam = -129.8462
    kp_printed = PRINTED_GAINS[("position", "proposed")][0]
    lead = (K_QUBE * kd + A0_QUBE) / TAU_QUBE
    l1 = lead - lam
    l2 = kp_printed * K_QUBE / TAU_QUBE - l1 * lam
    return {"l1": l1, "l2": l2, "Ki": _eval(dl.position_matching()["Ki"], l1=l1, l2=l2, Kd=kd),
            "l1_max_for_stable_pole": lead}


#: the arguments of the generated LQG compensator coefficients (the plant b/(s^2 + a1 s + a0)
#: with output c, weights Q = diag(q1, q2), R = r, noise intensities W = w, V = v)
LQG_ARG_DOCS = {"a0": "plant coefficient a0", "a1": "plant coefficient a1",
                "b": "input gain b", "c": "output gain c", "q1": "state weight q1",
                "q2": "state weight q2", "r": "input weight r",
                "w": "process-noise intensity w", "v": "measurement-noise intensity v"}


def _compensator_coefficients():
    """Generated ``f(a0, a1, b, c, q1, q2, r, w, v) -> {l1, l2}`` from :func:`derive.lqg.
    lqg_symbolic` (n = 2; closed form, checked against scipy in tests/test_lqg.py)."""
    sol = dl.lqg_symbolic(2)
    return codegen.generate("lqg_compensator_n2", {"l1": sol.den[1], "l2": sol.den[2]},
                            [dl.a0, dl.a1, dl.b, dl.c, dl.q1, dl.q2, dl.r, dl.w, dl.v],
                            doc="LQG compensator det(sI - A + BK + LC) = s^2 + l1 s + l2, "
                                "(3.133); derive/lqg.py.",
                            arg_docs=LQG_ARG_DOCS)


def weight_search(s: Settings, target: tuple[float, float]) -> dict:
    """Least squares over diagonal (q1, q2, W/V) for the compensator coefficients (l1, l2)."""
    s = Settings.of(s)
    cfg = s.weight_search
    f = _compensator_coefficients()
    l1t, l2t = target
    a1, b = A0_QUBE / TAU_QUBE, K_QUBE / TAU_QUBE
    r, v = float(cfg["R"]), float(cfg["V"])

    def coeffs(p):
        q1, q2, w = np.exp(p)
        out = f(0.0, a1, b, 1.0, q1, q2, r, w, v)
        return float(out["l1"]), float(out["l2"])

    def resid(p):
        c1, c2 = coeffs(p)
        return [np.log(c1 / l1t), np.log(c2 / l2t)]

    best = None
    for x0 in cfg["starts"]:
        sol = scipy.optimize.least_squares(resid, np.array(x0, float), xtol=1e-12, ftol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    q1, q2, w = np.exp(best.x)
    c1, c2 = coeffs(best.x)
    return {"q1": q1, "q2": q2, "w": w, "l1": c1, "l2": c2,
            "max_log_residual": float(np.max(np.abs(best.fun)))}


# ---- simulated counterparts (Table 3.8, Figures 3.15-3.18) ------------------------------------

def simulate_cases(s: Settings) -> dict:
    """The four printed PIDs on the model (3.130), unit step, +-10 V, seeded noise."""
    s = Settings.of(s)
    T = float(s.sim_horizon)
    dt = float(s.sim_dt)
    t = np.arange(0.0, T + dt / 2, dt)
    ulim = float(s.sim_voltage_limit)
    der = s.sim_derivative
    noise = s.sim_noise
    ref = s.sim_reference
    rng = np.random.default_rng(int(noise["seed"]))
    cases = list(PRINTED_GAINS)
    plants, pids, refs, dist = [], [], [], []
    for case, method in cases:
        kp, ki, kd = PRINTED_GAINS[(case, method)]
        if case == "position":
            plants.append(([K_QUBE], [TAU_QUBE, A0_QUBE, 0.0]))
            std = float(noise["position_std"])
        else:
            plants.append(([K_QUBE], [TAU_QUBE, 1.0]))
            std = float(noise["velocity_std"])
        pids.append(PID(kp, ki, kd, N=float(der["N"]), derivative=der["on"], u_min=-ulim,
                        u_max=ulim))
        refs.append(np.full(t.size, float(ref[case])))
        dist.append(std * rng.standard_normal(t.size))
    res = simulate(plants, pids, t, reference=np.array(refs),
                   output_disturbance=np.array(dist))
    idx = performance_indices(t, res.e)
    out = {"t": t, "cases": cases, "y": res.y, "u": res.u, "r": res.r}
    for i, key in enumerate(cases):
        out[key] = {k: float(idx[k][i]) for k in ("ISE", "IAE", "ITSE", "ITAE")}
    return out


def _figure(out: StudyOutput, fig_id: str, title: str, sims: dict, i: int, ylabel: str):
    t = sims["t"]
    out.figure(fig_id, title, [
        panel("(a) output", "t (s)", ylabel,
              [series(t, sims["r"][i], "reference", "--"),
               series(t, sims["y"][i], "output (simulated, with sensor noise)")]),
        panel("(b) control signal", "t (s)", "u (V)", [series(t, sims["u"][i], "u")]),
    ], layout=[1, 2], note="Simulation, not a measurement: the printed gains on the model "
                           "(3.130), unit step, +-10 V limit, seeded measurement noise.")


def _formulas() -> list[dict]:
    sub, sup = content.sub, content.sup
    sol2 = dl.lqg_symbolic(2)
    pm, vm = dl.position_matching(), dl.velocity_matching()
    items = [
        (["Regulator (3.116)-(3.117), n = 2, B = b e", sub("2")], sol2.K),
        (["Kalman gain (3.120)-(3.121), n = 2, C = c e", sub("1"), sup("T"), ", G = B"], sol2.L),
        (["Compensator denominator det(sI - A + BK + LC)"], sympy.Matrix([sol2.den])),
        (["Position (3.135): lambda_3"], pm["lam"]), (["Position: Kp"], pm["Kp"]),
        (["Position: Ki"], pm["Ki"]),
        (["Velocity (3.142), derived: lambda_2"], vm["lam"]),
        (["Velocity, derived: Kp"], vm["Kp"]),
        (["Velocity, as printed: lambda_2"], vm["printed_lam"]),
        (["Velocity, as printed: Kp"], vm["printed_Kp"]),
    ]
    return [
        content.p("LQG (Section 3.5): u = -K x\u0302, K = R", sup("-1"), "B", sup("T"),
                  "P, L = P", sub("e"), "C", sup("T"), "V", sup("-1"),
                  "; the compensator U(s) = -H(s)Y(s) with H(s) = K(sI - A + BK + LC)",
                  sup("-1"), "L (3.128)/(3.133).  Closed forms from the return-difference "
                  "identities (derive/lqg.py), checked against scipy."),
        content.ul(*[[*t, ": ", content.math(e)] for t, e in items]),
        content.p("The position formulas (3.135) are the exact coefficient match.  The printed "
                  "velocity formulas put tau(1 + K", sub("d"), ") for tau + K K", sub("d"),
                  ", l", sub("1"), " lambda_2 for lambda_2 and drop a", sub("0"),
                  ".  A negative lambda (the thesis's -129.8462) means the factor (s + lambda) "
                  "is a right-half-plane pole."),
    ]


@study("ch3", "experimental", title="3.5-3.6.2 LQG-QRAWCP and the QUBE servo",
       settings=SETTINGS)
def experimental(s: Settings) -> StudyOutput:
    out = StudyOutput()
    # ---- LQR-PID baselines ----
    st = s.pick("weights", "multiple")
    pos = position_lqr_pid(s)
    pos_cells = [out.value(f"S3.6/position/lqrpid/{g}", pos[g], settings=st)
                 for g in ("Kp", "Ki", "Kd")]
    vel = velocity_lqr_pid(s)
    vel_cells = [out.value(f"S3.6/velocity/lqrpid/{g}", vel[g],
                           settings=st | s.pick("velocity_kd")) for g in ("Kp", "Ki")]
    inf = lqrpid_weight_inference(s)
    ipos = inf["position"]
    out.value("S3.6/position/lqrpid/multiple", s.multiple,
              settings=s.pick("multiple"), note="an input: the added-pole rule")
    out.value("S3.6/velocity/lqrpid/multiple", s.multiple,
              settings=s.pick("multiple"), note="an input: the added-pole rule")
    vel_cells += [out.value("S3.6/velocity/lqrpid/Kd", vel["Kd"], settings=s.pick("velocity_kd"),
                            note="an input: 'K_d is selected same as in LQG'")]

    # ---- model and chosen gains (inputs) ----
    out.value("Eq3.130/K", K_QUBE, note="model parameter (input)")
    out.value("Eq3.130/tau", TAU_QUBE, note="model parameter (input)")
    out.value("Eq3.130/a0", A0_QUBE, note="model parameter (input)")
    p_kd = out.value("S3.6/position/lqg/Kd", s.position_kd, settings=s.pick("position_kd"),
                     note="an input of the design")
    vg = s.velocity_lqg_gains
    v_kd = out.value("S3.6/velocity/lqg/Kd", vg["Kd"], settings=s.pick("velocity_lqg_gains"),
                     note="an input of the design")
    v_ki = out.value("S3.6/velocity/lqg/Ki", vg["Ki"], settings=s.pick("velocity_lqg_gains"),
                     note="an input of the design")

    # ---- LQG-QRAWCP position ----
    pset = s.pick("lqg_realisation", "lqg_weights", "position_kd")
    p = position_lqg(s)
    imp = implied_position(s)
    srch = weight_search(s, (imp["l1"], imp["l2"]))
    cl = "stable" if p["stable"] else "unstable"
    p_lam = out.value("S3.6/position/lqg/lam", p["lam"], settings=pset,
                      note=f"l1 = {p['l1']:.6g}, l2 = {p['l2']:.6g} with the recorded weights; the "
                           f"printed lambda_3 needs l1 = {imp['l1']:.6g}")
    p_kp = out.value("S3.6/position/lqg/Kp", p["Kp"], settings=pset,
                     note=f"the PID loop with the regenerated gains is {cl}")
    p_ki = out.value("S3.6/position/lqg/Ki", p["Ki"], settings=pset,
                     note=f"from the printed lambda_3 and Kp the same formula gives Ki = "
                          f"{imp['Ki']:.6g}")
    # ---- LQG-QRAWCP velocity ----
    v = velocity_lqg(s)
    v_kp = out.value("S3.6/velocity/lqg/Kp", v["Kp_printed"], corrected=v["Kp"],
                     settings=s.pick("lqg_realisation", "lqg_weights", "velocity_lqg_gains"),
                     note=f"l1 = {v['l1']:.6g} with the recorded weights; the printed formulas "
                          f"give lambda_2 = {v['lam_printed']:.6g}, the derived (corrected) ones "
                          f"lambda_2 = {v['lam']:.6g}; l1 >= 1/tau = {1 / TAU_QUBE:.6g} for any "
                          "weights")

    out.table(
        "S3.6 LQG-QRAWCP",
        "LQG-QRAWCP designs of Sections 3.6.1-3.6.2 (recorded weights: Q = I, R = 1, W = V = 1)",
        ["Case", "l1", "l2", "lambda", "Kp", "Ki", "Kd", "PID loop"],
        [["Position (3.135)", {"value": p["l1"]}, {"value": p["l2"]},
          p_lam, p_kp, p_ki, p_kd, cl],
         ["Position, implied by the printed lambda_3 and Kp", {"value": imp["l1"]},
          {"value": imp["l2"]}, {"value": -129.8462}, {"value": 5.66285},
          {"value": imp["Ki"]}, {"value": p["Kd"]}, "-"],
         ["Velocity (3.142), derived", {"value": v["l1"]}, "-", {"value": v["lam"]},
          v_kp, v_ki, v_kd, "stable"],
         ["Velocity, printed formulas", {"value": v["l1"]}, "-", {"value": v["lam_printed"]},
          {"value": v["Kp_printed"]}, {"value": v["Ki"]}, {"value": v["Kd"]}, "-"]],
        notes=(
            "The three printed position numbers are inconsistent: lambda_3 = -129.8462 needs "
            f"l1 = {imp['l1']:.6g}; Kp = 5.66285 then needs l2 = {imp['l2']:.6g}; and Ki then "
            f"follows as {imp['Ki']:.6g}, not 0.903277.  No diagonal weights give that "
            f"compensator: the best (q1 = {srch['q1']:.3g}, q2 = {srch['q2']:.3g}, W/V = "
            f"{srch['w']:.3g}) reaches l1 = {srch['l1']:.6g}, l2 = {srch['l2']:.6g} (largest "
            f"log residual {srch['max_log_residual']:.3g}).  A positive (stable) compensating "
            f"pole needs l1 < (K Kd + a0)/tau = {imp['l1_max_for_stable_pole']:.6g}."
        ),
    )
    out.table(
        "S3.6 LQR-PID",
        "Cited LQR-PID gains of Section 3.6 (pole at 6x the dominant LQR pole)",
        ["Case", "Kp", "Ki", "Kd"],
        [["Position (3.139)", *pos_cells], ["Velocity (3.144)", *vel_cells]],
        notes=(
            "The printed gains are the same (2.1, 3.5, 1) for both cases and for the LQG "
            "velocity design (ERRATA: copied between cases).  Position: "
            f"numeric.infer_weights (exists={ipos.exists}, max relative residual "
            f"{ipos.max_residual:.3g}): {ipos.message}; best gains "
            f"{', '.join(f'{g:.4g}' for g in ipos.gains)}.  "
            f"Velocity: the printed Kp needs an LQR pole at -{inf['velocity_l1_needed']:.4g}, "
            f"but |LQR pole| >= 1/tau = {inf['velocity_l1_min']:.4g} for every weight "
            "(and that pole would give Ki = "
            f"{inf['velocity_ki_at_l1']:.4g}, not 3.5): no weights reproduce them."
        ),
    )

    # ---- simulated counterparts ----
    sims = simulate_cases(s)
    simset = s.pick("sim_gains", "sim_reference", "sim_horizon", "sim_dt",
                  "sim_voltage_limit", "sim_derivative", "sim_noise")
    rows = []
    for case, method in sims["cases"]:
        row = [case, "Proposed" if method == "proposed" else "LQR-PID"]
        for k in ("ISE", "IAE", "ITSE", "ITAE"):
            cid = f"T3.8/{case}/{method}/{k}"
            out.value(cid, sims[(case, method)][k], settings=simset,
                      note="simulation, not a measurement (printed gains, model (3.130))")
            row.append({"claim": cid})
        rows.append(row)
    out.table("Table 3.8", "Integral error performance indices of the QUBE servo "
              "(simulation, not a measurement)", ["Example", "Method", "ISE", "IAE", "ITSE",
                                                  "ITAE"], rows,
              notes="Simulation, not a measurement: the printed values are hardware "
                    "measurements; 'regenerated' runs the printed gains on the model (3.130). "
                    "The velocity 'proposed' and LQR-PID gains are printed identical, so their "
                    "simulations differ only by the noise sample.")
    out.artifact("Table 3.8", "simulated-counterpart",
                 "hardware measurement; the printed gains simulated on the model (labelled)")
    figs = [("Figure 3.15", ("position", "proposed"), "position control, proposed",
             "theta (rad)"),
            ("Figure 3.16", ("position", "lqrpid"), "position control, LQR-PID", "theta (rad)"),
            ("Figure 3.17", ("velocity", "proposed"), "velocity control, proposed",
             "omega (rad/s)"),
            ("Figure 3.18", ("velocity", "lqrpid"), "velocity control, LQR-PID",
             "omega (rad/s)")]
    for fid, key, what, ylabel in figs:
        _figure(out, fid, f"QUBE servo {what} (simulation, not a measurement)", sims,
                sims["cases"].index(key), ylabel)
        out.artifact(fid, "simulated-counterpart",
                     "hardware measurement; the printed gains simulated on the model (labelled)")
    out.section("LQG and LQG-QRAWCP (derived)", *_formulas())
    return out
