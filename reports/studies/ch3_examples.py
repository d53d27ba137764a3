"""Section 3.3 regenerated: the four illustrative examples, Table 3.1 and Figures 3.1-3.4.

Reads like the section.  For every example the study

1. re-runs the QRAWCP design of the text with the LQR on the canonical form (3.12) with
   ``B = e_n``, ``Q = I``, ``R = 1`` (ERRATA: "unless a section states otherwise"), evaluating the
   thesis's formula *as printed* (``regenerated``) and the corrected one (``corrected``);
2. simulates every controller of Table 3.1 with the gains **as printed** (so the table is
   regenerated downstream of the thesis's own numbers) and with the corrected design gains, for
   a unit set-point step and for the 0.5 output disturbance at t = 0, and computes ISE, IAE, ITSE,
   ITAE (2.32).

Conventions found by regeneration (recorded as settings): the derivative acts on the measured
output (with the derivative on the error, Example 1's ISE would be 0.0505 instead of the
printed 0.3361; on the measurement it is 0.3362), and the disturbance does not pass through the
derivative (the printed disturbance indices are exactly 1/4 and 1/2 of the set-point ones, which
is what a 0.5 output step added after the derivative tap gives: it acts like a -0.5 set-point
step).
"""

from __future__ import annotations

import numpy as np

from numeric import tuning
from numeric.lqr import canonical_form, lqr
from numeric.qrawcp import design
from numeric.simulate import PID, simulate
from reports import content
from reports.kit import INDICES, claim, indices, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch3"

SETTINGS = {
    "weights": setting(
        {"Q": "identity", "R": 1.0},
        "Section 3.3 states no weights; ERRATA: Q = I, R = 1 unless a section states otherwise",
    ),
    "derivative": setting(
        "measurement",
        "Example 1's printed indices (ISE 0.3361) regenerate only with the derivative on the "
        "measured output (0.3362); on the error they would be 0.0505",
    ),
    "disturbance": setting(
        {"kind": "output step", "amplitude": 0.5, "t0": 0.0, "through_derivative": False},
        "text: 'a step disturbance of amplitude 0.5 at t = 0'; ERRATA: at the plant output; the "
        "printed disturbance indices are 1/4 (ISE, ITSE) and 1/2 (IAE, ITAE) of the set-point "
        "ones, so the derivative does not see the disturbance (it acts as a -0.5 set-point step)",
    ),
    "horizon": setting(
        {"ex1": 20.0, "ex2": 1.0, "ex3": 50.0, "ex4": 20.0},
        "never printed; ex1-ex3: long enough for the proposed loop to settle (ex2's loop settles "
        "in 0.1 s); ex4: the printed IAE and ITAE of its two PI rows accumulate to their printed "
        "values at t = 20 s (its QRAWCP-PI loop has a pole at -2.6e-4 and never settles)",
    ),
    "samples": setting(
        20001,
        "uniform grid; the simulator is exact for piecewise-linear inputs, so the grid only sets "
        "the trapezoidal quadrature of the indices (changes < 1e-4 relative when halved)",
    ),
    "imc_lambda": setting(
        1.0,
        "lambda of the IMC-PID and SIMC designs of Example 1 is not printed; lambda = 1 s, the "
        "plant's time constant",
    ),
}

# --- the examples as printed -------------------------------------------------------------

#: Example plants (num, den highest power first) as the thesis defines them (3.47), (3.55),
#: (3.58), (3.64).
PLANTS = {
    "ex1": ([1.0], [1.0, 2.0, 1.0]),
    "ex2": ([1.362e8], [1.0, 1000.0, 8.476e4]),
    "ex3": ([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]),
    "ex4": ([10.0], [1.0, 87.0, 1970.0, 3600.0, 0.0]),
}

#: Example 4's coefficients as printed after (3.65): a1 = 4, a0 = 1 were copied from Example 3.
EX4_PRINTED_DEN = [1.0, 87.0, 1970.0, 4.0, 1.0]

#: Gains as printed in the text of Section 3.3 (inputs to the downstream regeneration of
#: Table 3.1; each is also a claim checked against our own design below).
PRINTED_GAINS = {
    "ex1": {"proposed": (21.1421, 20.7279, 10.0)},
    "ex2": {
        "proposed": (3.1121e-4, 0.0264, 4.1191e-6),
    },
    "ex3": {"proposed": (1.374, 0.2025, 2.23), "sblpi": (0.35, 0.3, 0.0),
            "qrawcppi": (1.0841, 0.1921, 0.0)},
    "ex4": {"proposed": (6537.9, 456.28, 3004.0), "sblpi": (1000.0, 187.16, 0.0),
            "qrawcppi": (101.43, 0.025929, 0.0)},
}

ROWS = {
    "ex1": [("proposed", "Proposed"), ("imcpid", "IMCPID"), ("simc", "SIMC")],
    "ex2": [("proposed", "Proposed"), ("lqrpid_x2", "LQR-PIDx2"), ("lqrpid_x4", "LQR-PIDx4"),
            ("lqrpid_x6", "LQR-PIDx6")],
    "ex3": [("proposed", "Proposed"), ("sblpi", "SBLPI"), ("qrawcppi", "QRAWCP-PI")],
    "ex4": [("proposed", "Proposed"), ("sblpi", "SBLPI"), ("qrawcppi", "QRAWCP-PI")],
}


def _p_last_column(den):
    """LQR with Q = I, R = 1 on the canonical form: P's last column p_{1n}..p_{nn} and K."""
    A, B = canonical_form(den)
    n = A.shape[0]
    res = lqr(A, B, np.eye(n), np.eye(1))
    return np.asarray(res.P)[:, -1], res


# --- the designs ---------------------------------------------------------------------------

def example1_design(out: StudyOutput, s: Settings) -> dict:
    """Example 1 (3.47)-(3.54): Kd = 10 chosen, lambda from the s^2 coefficient."""
    num, den = PLANTS["ex1"]
    A, B = canonical_form(den)
    res = lqr(A, B, np.eye(2), np.eye(1))
    P = np.asarray(res.P)
    p11, p12 = P[0, 0], P[0, 1]
    a1 = den[1]  # the thesis's names: s^2 + a1 s + a2
    kd = 10.0
    # as printed: (3.53) with P(1,1) where p22 belongs, (3.54) with a1 where a2 belongs
    lam_printed = -(kd - p11)
    L = -lam_printed
    kp_printed = p12 + L * (a1 + p12)
    ki_printed = L * (a1 + p12)
    corr = design(num, den, lam_rule="kd", kd=kd)
    st = s.pick("weights")
    out.value("Eq3.53/ex1/lam", lam_printed, corrected=corr.lam, settings=st)
    out.value("Eq3.54/ex1/Kp", kp_printed, corrected=corr.Kp, settings=st)
    out.value("Eq3.54/ex1/Ki", ki_printed, corrected=corr.Ki, settings=st)
    return {"proposed": (corr.Kp, corr.Ki, corr.Kd)}


def example2_design(out: StudyOutput, s: Settings) -> dict:
    """Example 2 (3.55)-(3.57): proposed (Kd chosen) and the cited LQR-PID x2, x4, x6 [1]."""
    num, den = PLANTS["ex2"]
    st = s.pick("weights")
    corrected = {}
    for m in (2, 4, 6):
        d = design(num, den, lam_rule=f"dominant:{m}")
        out.value(f"S3.3/ex2/lqrpid_x{m}/lam", d.lam, settings=st)
        out.value(f"S3.3/ex2/lqrpid_x{m}/Kp", d.Kp, settings=st)
        out.value(f"S3.3/ex2/lqrpid_x{m}/Ki", d.Ki, settings=st)
        out.value(f"S3.3/ex2/lqrpid_x{m}/Kd", d.Kd, settings=st)
        corrected[f"lqrpid_x{m}"] = (d.Kp, d.Ki, d.Kd)
    kd = 4.1191e-6
    d = design(num, den, lam_rule="kd", kd=kd)
    out.value("S3.3/ex2/proposed/lam", d.lam, settings=st,
              note="kd rule with the printed Kd: lambda from the s^2 coefficient")
    out.value("S3.3/ex2/proposed/Kp", d.Kp, settings=st)
    out.value("S3.3/ex2/proposed/Ki", d.Ki, settings=st)
    corrected["proposed"] = (d.Kp, d.Ki, d.Kd)
    return corrected


def _example4th(out: StudyOutput, s: Settings, ex: str, den_printed, den_true) -> dict:
    """Examples 3 and 4 (3.58)-(3.68): lambda5 from the s^3 coefficient (3.63), PID and PI.

    As printed, lambda5 = -p34/(a3 + p44) is the coefficient L of the factor (s + L) that
    matches s^3 exactly; it is negative (a right-half-plane pole).  The thesis then uses
    |lambda5| in (3.63), i.e. the stable factor (s + |L|), and matches s^0..s^2 only.
    ``regenerated`` = that procedure on the plant as printed; ``corrected`` = the same
    procedure on the true plant (it differs for Example 4 only), with the residual reported.
    """
    num = PLANTS[ex][0]
    st = s.pick("weights")

    def procedure(den):
        exact = design(num, den, lam_rule="s3")
        L = exact.lam  # location of the exact-match pole: +|L| (RHP) for these plants
        stable = design(num, den, lam_rule=f"value:{-abs(L)}")
        exact_pi = design(num, den, lam_rule="s3", pi=True)
        stable_pi = design(num, den, lam_rule=f"value:{-abs(exact_pi.lam)}", pi=True)
        return exact, stable, exact_pi, stable_pi

    pr = procedure(den_printed)
    tr = procedure(den_true)
    _, stable, _, stable_pi = pr
    _, stable_t, _, stable_pi_t = tr
    out.value(f"S3.3/{ex}/proposed/lam", -pr[0].lam, corrected=-tr[0].lam, settings=st,
              note="(3.63) lambda5 = -p34/(a3+p44); the exact s^3 match puts the pole at "
                   f"s = {pr[0].lam:+.4g} (right half plane)")
    out.value(f"S3.3/{ex}/proposed/Kp", stable.Kp, corrected=stable_t.Kp, settings=st)
    out.value(f"S3.3/{ex}/proposed/Ki", stable.Ki, corrected=stable_t.Ki, settings=st)
    out.value(f"S3.3/{ex}/proposed/Kd", stable.Kd, corrected=stable_t.Kd, settings=st)
    out.value(f"S3.3/{ex}/qrawcppi/lam", stable_pi.lam, corrected=stable_pi_t.lam, settings=st)
    out.value(f"S3.3/{ex}/qrawcppi/Kp", stable_pi.Kp, corrected=stable_pi_t.Kp, settings=st)
    out.value(f"S3.3/{ex}/qrawcppi/Ki", stable_pi.Ki, corrected=stable_pi_t.Ki, settings=st)
    return {
        "proposed": (stable_t.Kp, stable_t.Ki, stable_t.Kd),
        "qrawcppi": (stable_pi_t.Kp, stable_pi_t.Ki, 0.0),
        "_designs": {"printed": pr, "true": tr},
    }


def example4_coefficients(out: StudyOutput) -> None:
    """(3.65): the coefficients of s(s+2)(s+40)(s+45), expanded, against the printed ones."""
    den = np.poly([0.0, -2.0, -40.0, -45.0])
    names = {"a3": 1, "a2": 2, "a1": 3, "a0": 4}
    for name, i in names.items():
        out.value(f"S3.3/ex4/{name}", float(den[i]))
    out.value("S3.3/ex4/b0", PLANTS["ex4"][0][0])


# --- Table 3.1 -----------------------------------------------------------------------------

def _baselines_ex1(lam: float) -> dict:
    """IMC-PID as the text states it (Kp = Ki = Kd = 1/lambda) and corrected (2.20), SIMC."""
    imc_text = (1.0 / lam, 1.0 / lam, 1.0 / lam)
    # G1 = 1/(s+1)^2 in the form (2.9): (a0 s + a1)/(b0 s^2 + b1 s + b2)
    imc = tuning.evaluate("imc_pid", "PID", variant="corrected", a0=0.0, a1=1.0, b0=1.0,
                          b1=2.0, b2=1.0, lam=lam)
    simc = tuning.evaluate("simc", "PID", k=1.0, tau1=1.0, tau2=1.0, theta=0.0, tau_c=lam)
    return {
        "imcpid": (imc_text, (imc["Kp"], imc["Ki"], imc["Kd"])),
        "simc": ((simc["Kp"], simc["Ki"], simc["Kd"]), None),
    }


def _indices_batch(num, den, gains: list[tuple], horizon: float, samples: int, s: Settings):
    """Set-point and disturbance indices for a list of (Kp, Ki, Kd): one batched simulation.

    Returns (indices [case][controller] dicts, t, y, u) with case 0 = set point, 1 = disturbance.
    """
    t = np.linspace(0.0, horizon, samples)
    dist = s.disturbance
    pids = [PID(kp, ki, kd, derivative=s.derivative) for kp, ki, kd in gains]
    k = len(pids)
    # the disturbance does not pass the derivative: it acts as a set-point step of -amplitude
    ref = np.concatenate([np.ones((k, t.size)), np.full((k, t.size), -dist["amplitude"])])
    res = simulate((num, den), pids + pids, t, reference=ref)
    out = [[indices(t, res.e[c * k + j]) for j in range(k)] for c in range(2)]
    y = res.y.copy()
    y[k:] = y[k:] + dist["amplitude"]  # measured output = plant output + the output step
    return out, t, y, res.u


def table_3_1_id(ex: str, key: str, case: str, index: str) -> str:
    """The claim id of one Table 3.1 cell (``case``: ``ref`` or ``dist``)."""
    return f"T3.1/{ex}/{key}/{case}/{index}"


def table_3_1(out: StudyOutput, s: Settings, corrected_gains: dict) -> dict:
    """Table 3.1: every row with the printed gains (regenerated) and the corrected ones."""
    lam = s.imc_lambda
    ex1_base = _baselines_ex1(lam)
    samples = s.samples
    curves = {}
    for ex, rows in ROWS.items():
        num, den = PLANTS[ex]
        printed, corrected = [], []
        for key, _ in rows:
            if ex == "ex1" and key in ex1_base:
                p, c = ex1_base[key]
            elif key.startswith("lqrpid"):
                # the cited LQR-PID gains regenerate (Section 3.3 claims): simulate ours
                p, c = corrected_gains[ex][key], None
            else:
                p = PRINTED_GAINS[ex][key]
                c = corrected_gains.get(ex, {}).get(key)
            printed.append(p)
            corrected.append(c)
        have_c = [g for g in corrected if g is not None]
        horizon = s.horizon[ex]
        reg, t, y, u = _indices_batch(num, den, printed, horizon, samples, s)
        cor = _indices_batch(num, den, have_c, horizon, samples, s)[0] if have_c else [[], []]
        curves[ex] = (t, y, u, [lbl for _, lbl in rows])
        ci = 0
        for j, (key, _) in enumerate(rows):
            c_vals = None
            if corrected[j] is not None:
                c_vals = (cor[0][ci], cor[1][ci])
                ci += 1
            for case_i, case in enumerate(("ref", "dist")):
                for name in INDICES:
                    out.value(
                        table_3_1_id(ex, key, case, name),
                        reg[case_i][j][name],
                        corrected=None if c_vals is None else c_vals[case_i][name],
                        downstream=not ((ex == "ex1" and key in ex1_base)
                                        or key.startswith("lqrpid")),
                        settings=s.pick("derivative", "disturbance", "horizon", "samples",
                                        "weights")
                        | (s.pick("imc_lambda") if ex == "ex1" and key != "proposed"
                           else {}),
                    )
    rows_out = []
    for ex, rows in ROWS.items():
        for j, (key, label) in enumerate(rows):
            rows_out.append(
                [f"Example{ex[-1]}" if j == 0 else "", label]
                + [claim(table_3_1_id(ex, key, case, n)) for case in ("ref", "dist")
                   for n in INDICES]
            )
    out.table(
        "Table 3.1",
        "Comparison of performance indices for illustrative examples",
        ["Examples", "Method"] + [f"{'Ref.' if c == 'ref' else 'Dist.'} {n}"
                                  for c in ("ref", "dist") for n in INDICES],
        rows_out,
        notes="Regenerated with the gains as printed in Section 3.3 (downstream); 'corrected' "
              "uses the corrected QRAWCP designs (Q = I, R = 1).",
    )
    return curves


STYLES = ("-", "--", ":", "-.")


def figures(out: StudyOutput, curves: dict) -> None:
    """Figures 3.1-3.4: (a) set-point output, (b) disturbance output, (c), (d) control."""
    for i, ex in enumerate(("ex1", "ex2", "ex3", "ex4"), start=1):
        t, y, u, labels = curves[ex]
        k = len(labels)

        def lines(arr, off, t=t, labels=labels):
            return [series(t, arr[off + j], lbl, STYLES[j % len(STYLES)])
                    for j, lbl in enumerate(labels)]

        panels = [panel("(a) set-point tracking", "time (s)", "y", lines(y, 0)),
                  panel("(b) disturbance rejection", "time (s)", "y", lines(y, k)),
                  panel("(c) control, set point", "time (s)", "u", lines(u, 0)),
                  panel("(d) control, disturbance", "time (s)", "u", lines(u, k))]
        out.figure(f"Figure 3.{i}", f"Example {i}: step set point and output disturbance",
                   panels, layout=[2, 2],
                   note="gains as printed; derivative on the measurement; 0.5 output step")
        out.artifact(f"Figure 3.{i}", "regenerated")


@study("ch3", "examples", title="3.3 Illustrative examples", settings=SETTINGS)
def illustrative_examples(s: Settings) -> StudyOutput:
    out = StudyOutput()
    corrected = {
        "ex1": example1_design(out, s),
        "ex2": example2_design(out, s),
        "ex3": _example4th(out, s, "ex3", PLANTS["ex3"][1], PLANTS["ex3"][1]),
        "ex4": _example4th(out, s, "ex4", EX4_PRINTED_DEN, PLANTS["ex4"][1]),
    }
    example4_coefficients(out)
    for ex in ("ex3", "ex4"):
        corrected[ex].pop("_designs")
    curves = table_3_1(out, s, corrected)
    figures(out, curves)
    out.artifact("Table 3.1", "regenerated")
    out.section(
        "Conventions",
        content.p("LQR on the controllable canonical form with B = e", content.sub("n"),
                  ", Q = I, R = 1. Derivative on the measured output; the 0.5 disturbance is "
                  "added to the output after the derivative tap. Each cell shows the value from "
                  "the printed gains (regenerated) and from the corrected designs (corrected)."),
    )
    return out
