"""Section 5.5.4 regenerated: the QRAWCP-PID for the CIPS (5.169)-(5.179), Figure 5.42.

Reads like the section:

1. **Model**: the exact coefficient set of the linearised CIPS (ERRATA: ``b1 = 15 sigma/psi``,
   ``b2 = 15 m l/psi``, ``a2 = m g l (Mc + m)/psi``, g = 9.81), ``P1 = b1/s^2``,
   ``P2 = b2/(s^2 - a2)``, and the two-loop equation ``1 - P1 C1 + P2 C2 = 0`` (5.169) whose
   numerator is (5.170).  (5.170) is the SIMO polynomial (3.36) of :mod:`derive.simo` with
   ``a10 = a11 = a21 = 0``, ``a20 = -a2`` and ``b1 -> -b1`` (the x-loop sign), which the study
   checks symbolically.
2. **Proposed design** (5.171)-(5.177): LQR on the 4-state model, the quartic (5.171), one
   compensating pole (5.172), ``Kd1``, ``Kd2`` fixed, the pole from the s^4 coefficient and the
   four other gains from s^3..s^0.  The LQR is :func:`numeric.qrawcp.solve_simo`'s (block-diagonal
   canonical form with ``B = [0, -b1, 0, b2]``; Q, R are not given: ``Q = I``, ``R = 1``,
   ERRATA), and the gains come from its 5 x 5 solve with ``Kd2`` fixed (which returns ``Kd1``
   back: a check).  *As printed* (``regenerated``): (5.173) with ``p1 lambda5`` for the
   undefined ``K1 lambda5``, (5.174) with its signs, (5.177) without ``a2``.  *Corrected*: the
   exact match, pole at ``-(b2 Kd2 - b1 Kd1 - p1)``.  The printed ``lambda5 = -46.1606`` needs
   ``p1 = -19.75`` (an unstable LQR): no Q, R gives it; the printed gains (5.178) put no
   closed-loop pole at -46.16 (the study lists their closed-loop poles).
3. **LQR-PID [1]** (5.179): the cited gains (Q, R of [1] unknown).  Its rule, the added pole at
   six times the real part of the dominant pole, is checked: solving for ``Kp1`` with the other
   printed gains gives 43.3, so the printed 44.3 is a typo (ERRATA).
4. **Figure 5.42**: responses from ``theta(0) = 0.1 rad`` without and with the derivative filter
   (N = 100), and with the step output noise (0.05 on the angle, 5 s to 5.5 s).
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.optimize
import sympy

from derive import simo
from numeric import cips, cips_qrawcp
from reports import cips_loops, content
from reports.kit import panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"

#: (5.178) Kd1, Kd2 "assumed the same as computed by LQR-PID in [1]".
KD = (2.254, 10.0)
#: (5.179) the cited LQR-PID [1] gains, with Kp1 = 43.3 (ERRATA: 44.3 is a typo; (5.17) prints
#: 43.3).  Input: the cited design, the one copy of (5.17) (:data:`reports.cips_loops.GAINS`).
LQR_PID = cips_loops.GAINS["LQR"]
#: (5.178) the printed proposed gains (used only to show where they put the closed-loop poles
#: and to simulate the printed design beside the regenerated one).
PRINTED_PROPOSED = (124.8050, 100.7733, 2.254, 325.9798, 782.5889, 10.0)
GAIN_NAMES = ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")
MULTIPLE = 6.0

SETTINGS = {
    "gravity": cips_loops.GRAVITY,
    "model": setting("exact coefficient set",
                     "ERRATA: 5.5.4 and [1] use the exact set b1 = 15 sigma/psi, "
                     "b2 = 15 m l/psi, a2 = m g l (Mc+m)/psi"),
    "weights": setting({"Q": "identity", "R": 1.0},
                       "Q, R are not given (ERRATA); Q = I, R = 1 unless a section states "
                       "otherwise"),
    "lqr_realisation": setting(
        "block-diagonal canonical form, B = [0, -b1, 0, b2] (numeric.qrawcp.solve_simo)",
        "the two subsystems x'' = b1 u, theta'' = a2 theta + b2 u; the x-loop enters with a "
        "minus (1 - P1 C1 + P2 C2); the sign of b1 does not change the LQR poles"),
    "k1_reading": setting("p1", "(5.173) prints 'K1 lambda5' in the s^3 coefficient; K1 is "
                                "undefined: the product gives p1 lambda5 (ERRATA)"),
    "simulation": setting(
        {"theta0": 0.1, "horizon": 10.0, "dt": 1e-3, "N": 100.0,
         "derivative": "measurement, filter started at y(0)"},
        "not printed for 5.5.4; the conventions of Section 5.5.1 (ERRATA)"),
    "noise": setting({"channel": "theta", "amplitude": 0.05, "t0": 5.0, "duration": 0.5},
                     "5.5.4.1: step noise of 0.05 on the pendulum-angle channel at 5 s for 0.5 s"),
}


# --- (5.169)-(5.170) and the SIMO form -----------------------------------------------------


def coefficients() -> dict:
    """Nominal exact coefficients (Appendix A): b1, b2, a2."""
    p = cips_loops.TABLE_5_1
    c = cips.coefficients(cips_loops.params_of(p["M"], p["m"], p["l"], p["J"]), set="exact")
    return {k: float(c[k]) for k in ("b1", "b2", "a2")}


@functools.cache
def symbolic_5_170() -> dict:
    """(5.170) derived two ways: from ``1 - P1 C1 + P2 C2`` directly and from the SIMO polynomial
    (3.36) with ``a10 = a11 = a21 = 0``, ``a20 = -a2``, ``b1 -> -b1``; plus (5.170) as printed.
    Returns the three Polys in ``s`` (same symbols)."""
    S = simo.simo_symbols()
    s, b1, b2 = S.s, S.b1, S.b2
    a2 = sympy.Symbol("a2", positive=True)
    kp1, ki1, kd1, kp2, ki2, kd2 = S.gains
    C1 = (kd1 * s**2 + kp1 * s + ki1) / s
    C2 = (kd2 * s**2 + kp2 * s + ki2) / s
    direct = sympy.Poly(sympy.expand(sympy.cancel(
        (1 - b1 / s**2 * C1 + b2 / (s**2 - a2) * C2) * s**3 * (s**2 - a2))), s)
    via_simo = sympy.Poly(simo.characteristic_polynomial().as_expr().subs(
        {S.a10: 0, S.a11: 0, S.a21: 0, S.a20: -a2, S.b1: -b1}, simultaneous=True), s)
    printed = sympy.Poly(
        s**5 + (-b1 * kd1 + b2 * kd2) * s**4 + (-a2 - b1 * kp1 + b2 * kp2) * s**3
        + (-b1 * ki1 + a2 * b1 * kd1 + b2 * ki2) * s**2 + a2 * b1 * kp1 * s + a2 * b1 * ki1, s)
    return {"direct": direct, "simo": via_simo, "printed": printed, "a2": a2}


def char_poly(c: dict, gains) -> np.ndarray:
    """(5.170) numerically (highest power first)."""
    b1, b2, a2 = c["b1"], c["b2"], c["a2"]
    Kp1, Ki1, Kd1, Kp2, Ki2, Kd2 = gains
    return np.array([1.0, -b1 * Kd1 + b2 * Kd2, -a2 - b1 * Kp1 + b2 * Kp2,
                     -b1 * Ki1 + a2 * b1 * Kd1 + b2 * Ki2, a2 * b1 * Kp1, a2 * b1 * Ki1])


# --- the proposed design (5.171)-(5.177) ----------------------------------------------------


def lqr_quartic(c: dict) -> tuple[np.ndarray, np.ndarray]:
    """(5.171): the LQR closed-loop quartic ``[1, p1, p2, p3, p4]`` and its poles
    (:func:`numeric.cips_qrawcp.lqr_quartic`, Q = I, R = 1)."""
    return cips_qrawcp.lqr_quartic(c, KD[1])


def printed_design(c: dict, p: np.ndarray) -> dict:
    """(5.173)-(5.177) as printed: ``lambda5 = Kd1 b1 + p1 - b2 Kd2`` (5.174) in the factor
    ``(s + lambda5)`` (5.172), ``k2 = p2 + p1 lambda5`` (the 'K1' of (5.173) read as p1),
    (5.176), and (5.177) without ``a2``."""
    b1, b2, a2 = c["b1"], c["b2"], c["a2"]
    kd1, kd2 = KD
    _, p1, p2, p3, p4 = p
    lam = kd1 * b1 + p1 - b2 * kd2
    k2, k3, k4, k5 = p2 + p1 * lam, p3 + p2 * lam, p4 + p3 * lam, p4 * lam
    kp1 = k4 / (a2 * b1)
    ki1 = k5 / (a2 * b1)
    kp2 = (k2 + b1 * kp1) / b2
    ki2 = (k3 - a2 * b1 * kd1 + b1 * ki1) / b2
    return {"lam5": lam, "gains": (kp1, ki1, kd1, kp2, ki2, kd2)}


def corrected_design(c: dict, p: np.ndarray) -> dict:
    """The exact match: ``L = b2 Kd2 - b1 Kd1 - p1`` (the s^4 coefficient), the pole at ``-L``,
    the gains from :func:`numeric.qrawcp.solve_simo` (5 x 5 solve with ``Kd2`` fixed; it returns
    ``Kd1``), cross-checked against the closed forms (5.176)-(5.177) with ``a2`` restored."""
    b1, b2, a2 = c["b1"], c["b2"], c["a2"]
    kd1, kd2 = KD
    _, p1, p2, p3, p4 = p
    design = cips_qrawcp.corrected_design(c, p, kd1, kd2)
    L = -design["lam5"]
    k2, k3, k4, k5 = p2 + p1 * L, p3 + p2 * L, p4 + p3 * L, p4 * L
    kp1 = k4 / (a2 * b1)
    ki1 = k5 / (a2 * b1)
    closed = (kp1, ki1, kd1, (k2 + a2 + b1 * kp1) / b2, (k3 - a2 * b1 * kd1 + b1 * ki1) / b2,
              kd2)
    g = design["gains"]  # [kp1, ki1, kd1, kp2, ki2, kd2], SIMO sign convention (b1 -> -b1)
    return {"lam5": -L, "gains": tuple(g), "closed_form": closed,
            "poles": np.roots(char_poly(c, g))}


def kp1_from_rule(c: dict, gains=LQR_PID, multiple: float = MULTIPLE) -> float:
    """The ``Kp1`` for which the loop with the other cited gains has a real pole at ``multiple``
    times the real part of its dominant pole ([1]'s rule)."""
    def gap(kp1):
        g = (kp1, *gains[1:])
        r = np.roots(char_poly(c, g))
        dom = max(r.real)
        real = r[np.abs(r.imag) < 1e-9].real
        return float(min(real) - multiple * dom) if real.size else np.nan

    return float(scipy.optimize.brentq(gap, 0.9 * gains[0], 1.1 * gains[0], xtol=1e-10))


def kp1_typo_check(c: dict, printed_kp1: float = 44.3, gains=LQR_PID,
                   multiple: float = MULTIPLE) -> dict:
    """Which ``Kp1`` between the two printed values (43.3 of (5.17), 44.3 of (5.179)) satisfies
    [1]'s rule (a real pole at ``multiple`` x the real part of the dominant pole), the other
    cited gains fixed; and the ratio at each printed value."""
    def ratio(kp1):
        r = np.roots(char_poly(c, (kp1, *gains[1:])))
        real = r[np.abs(r.imag) < 1e-9].real
        return float(real.min() / r.real.max()) if real.size else np.nan

    lo, hi = sorted((gains[0], printed_kp1))
    kp1 = float(scipy.optimize.brentq(lambda k: ratio(k) - multiple, lo, hi, xtol=1e-10))
    return {"Kp1": kp1, "ratio": {lo: ratio(lo), hi: ratio(hi)}}


# --- Figure 5.42 ------------------------------------------------------------------------------

DESIGNS = ("corrected", "printed", "LQR")
DESIGN_LABELS = {"corrected": "QRAWCP-PID (regenerated, Q = I, R = 1)",
                 "printed": "QRAWCP-PID (5.178) as printed", "LQR": "LQR-PID [1] (5.179)"}
SCENARIOS = {"ideal": "without D-filter", "filter": "with D-filter N = 100",
             "noise": "with D-filter, step output noise on θ"}


def _noise(spec: dict):
    a, t0, dur = spec["amplitude"], spec["t0"], spec["duration"]
    return lambda t: np.where((t >= t0) & (t < t0 + dur), a, 0.0)


def figure_5_42_sims(gains: dict, s: Settings) -> dict:
    """Figure 5.42: every design x {ideal derivative, filter, filter + noise}, one batch per
    scenario on the exact linear plant (nominal parameters)."""
    sim = s.simulation
    t = np.linspace(0.0, sim["horizon"], int(round(sim["horizon"] / sim["dt"])) + 1)
    out = {}
    for sc in SCENARIOS:
        N = None if sc == "ideal" else sim["N"]
        runs = [{"gains": gains[d], "case": "nominal", "N": N} for d in DESIGNS]
        kw = {"output_noise": {"theta": _noise(s.noise)}} if sc == "noise" else {}
        res = cips_loops.simulate(runs, t, model="linearised", set="exact", damping=False,
                              theta0=sim["theta0"], **kw)
        for d, r in zip(DESIGNS, res, strict=True):
            out[(d, sc)] = r
    return out


def _panels(sims: dict, sc: str, T: float, letters: str) -> list[dict]:
    panels = []
    for (sig, ylabel, what), letter in zip((("x", "x (m)", "cart position"),
                                            ("theta", "θ (rad)", "pendulum angle"),
                                            ("u", "u (V)", "control action")), letters,
                                           strict=True):
        lines = [series(sims[(d, sc)]["t"], sims[(d, sc)][sig], DESIGN_LABELS[d],
                        {"corrected": "-", "printed": "-.", "LQR": "--"}[d],
                        n=cips_loops.MAX_POINTS) for d in DESIGNS]
        panels.append(panel(f"({letter}) {what}, {SCENARIOS[sc]}", "t (s)", ylabel, lines,
                            xlim=[0.0, T]))
    return panels


# --- the study --------------------------------------------------------------------------------


#: Eq5.178/Kd1 agrees by construction: 2.254 is an input of the solve that returns it.
KD1_BASIS = ("Kd1 = 2.254 is a design input of the 5 x 5 solve (5.5.4.1: 'assumed the same as "
             "computed by LQR-PID in [1]'); the solve returns it")


@study("ch5", "qrawcp", title="5.5.4 QRAWCP-PID for the CIPS", settings=SETTINGS)
def qrawcp_cips(s: Settings) -> StudyOutput:
    out = StudyOutput()
    c = coefficients()
    st_m = s.pick("gravity", "model")
    for k in ("b1", "b2", "a2"):
        out.value(f"S5.5.4/{k}", c[k], settings=st_m)
    sym = symbolic_5_170()
    same = {k: sympy.expand(sym[k].as_expr() - sym["printed"].as_expr()) == 0
            for k in ("direct", "simo")}

    p, lqr_poles = lqr_quartic(c)
    pr = printed_design(c, p)
    co = corrected_design(c, p)
    st_d = st_m | s.pick("weights", "lqr_realisation", "k1_reading")
    lam5 = out.value("S5.5.4/lam5", pr["lam5"], corrected=co["lam5"], settings=st_d,
                     basis="as-printed-formula",
                     note=f"p1 = {p[1]:.4f}; the printed -46.1606 would need p1 = "
                          f"{-46.1606 - KD[0] * c['b1'] + KD[1] * c['b2']:.4f}")
    for k, name in enumerate(GAIN_NAMES):
        if name == "Kd2":
            out.value("Eq5.178/Kd2", None, note="design input: 'assumed the same as in [1]'",
                      basis="input")
            continue
        if name == "Kd1":  # the design input 2.254 of the solve: it returns what it was given
            out.value("Eq5.178/Kd1", co["gains"][2], settings=st_d, basis="by-construction",
                      basis_note=KD1_BASIS,
                      note="returned by solve_simo's 5 x 5 solve with Kd2 = 10 and the pole from "
                           "the s^4 coefficient")
            continue
        out.value(f"Eq5.178/{name}", pr["gains"][k], corrected=co["gains"][k], settings=st_d,
                  basis="as-printed-formula")
    typo = kp1_typo_check(c)
    out.value("Eq5.179/Kp1", typo["Kp1"], settings=st_m, downstream=True,
              note="the Kp1 in [43.3, 44.3] for which the cited gains put a real pole at 6x the "
                   "real part of the dominant pole; ratio at 43.3: "
                   f"{typo['ratio'][43.3]:.4f}, at 44.3: {typo['ratio'][44.3]:.4f}")
    for name in GAIN_NAMES[1:]:
        out.value(f"Eq5.179/{name}", None, note="cited from [1]: its Q, R are not given",
                  basis="input")

    printed_poles = np.roots(char_poly(c, PRINTED_PROPOSED))
    rows = [
        ["λ5 (pole location)", lam5, {"value": co["lam5"]}],
        *[[n, {"claim": f"Eq5.178/{n}"}, {"value": co["gains"][k]}]
          for k, n in enumerate(GAIN_NAMES)],
    ]
    out.table("Eq. 5.178", "QRAWCP-PID for the CIPS (5.174)-(5.178): as printed and corrected "
              "(Q = I, R = 1)", ["Quantity", "printed | as printed | status", "corrected"],
              rows, notes="As printed: (5.174) with its signs in the factor (s + λ5), so the pole "
                          "is at +13.66 and the gains are negative; corrected: the exact match.")
    out.table("Eq. 5.179", "LQR-PID [1] (5.179)", ["Gain", "printed | regenerated | status"],
              [[n, {"claim": f"Eq5.179/{n}"}] for n in GAIN_NAMES],
              notes="Kp1 regenerated from [1]'s 6x rule with the other cited gains.")
    out.table("S5.5.4 closed-loop poles", "Closed-loop poles of (5.170)",
              ["Design", "poles"],
              [["LQR quartic (5.171), Q = I, R = 1", _poles(lqr_poles)],
               ["QRAWCP corrected", _poles(co["poles"])],
               ["QRAWCP (5.178) as printed", _poles(printed_poles)],
               ["LQR-PID [1] (5.179), Kp1 = 43.3", _poles(np.roots(char_poly(c, LQR_PID)))]],
              notes="The printed (5.178) gains place no pole at the printed λ5 = -46.1606.")

    gains = {"corrected": co["gains"], "printed": PRINTED_PROPOSED, "LQR": LQR_PID}
    sims = figure_5_42_sims(gains, s)
    T = s.simulation["horizon"]
    panels = (_panels(sims, "ideal", T, "abc") + _panels(sims, "filter", T, "def")
              + _panels(sims, "noise", T, "ghi"))
    out.figure("Figure 5.42", "Output CIPS for D-filter cases: (a-c) without filter, (d-f) with "
               "D-filter, (g-i) with D-filter and output noise", panels, layout=[3, 3],
               note="The caption's (d-f) is the D-filter case; the text's (d-f) is the noise "
                    "case: both are shown. The ideal derivative with output noise would "
                    "differentiate the noise steps (impulses) and is not simulated.")
    out.artifact("Figure 5.42", "regenerated")
    out.section("QRAWCP-PID for the CIPS (5.169)-(5.178)", *_text(c, p, pr, co, same, typo))
    return out


def _poles(z) -> str:
    z = sorted(np.asarray(z, dtype=complex), key=lambda v: (v.real, -v.imag))
    return ", ".join(f"{v.real:.4f}" if abs(v.imag) < 1e-9 else f"{v.real:.4f}{v.imag:+.4f}i"
                     for v in z)


def _text(c, p, pr, co, same, typo) -> list[dict]:
    return [
        content.p(f"Exact nominal coefficients: b1 = {c['b1']:.4f}, b2 = {c['b2']:.4f}, "
                  f"a2 = {c['a2']:.4f}. (5.170) equals the derived numerator of (5.169): "
                  f"{same['direct']}; and the SIMO polynomial (3.36) with a10 = a11 = a21 = 0, "
                  f"a20 = -a2, b1 -> -b1: {same['simo']}."),
        content.p(f"LQR quartic (5.171) with Q = I, R = 1: s^4 + {p[1]:.4f} s^3 + {p[2]:.4f} s^2 "
                  f"+ {p[3]:.4f} s + {p[4]:.4f}. With Kd1 = {KD[0]}, Kd2 = {KD[1]:g} the s^4 "
                  f"coefficient fixes the added pole at {co['lam5']:.4f} (corrected); (5.174) as "
                  f"printed gives λ5 = {pr['lam5']:.4f} in the factor (s + λ5), a pole at "
                  f"{-pr['lam5']:.4f}."),
        content.p("Corrected gains: "
                  + ", ".join(f"{n} = {g:.4f}" for n, g in zip(GAIN_NAMES, co["gains"],
                                                               strict=True))
                  + f". [1]'s rule gives Kp1 = {typo['Kp1']:.4f} for the cited LQR-PID: the "
                  "printed 44.3 of (5.179) is a typo for 43.3."),
    ]
