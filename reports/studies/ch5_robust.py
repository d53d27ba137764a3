"""Section 5.5.1 regenerated: Kharitonov + SBL for the perturbed CIPS (Tables 5.5-5.11,
Figures 5.14-5.19, 5.21, 5.22).

Reads like the section:

1. **Perturbed model** (5.64)-(5.71), Table 5.5: every parameter 20 % about its Table 5.1 value.
   The interval bounds (5.79), (5.82) of ``b1 = 1/(M + m)``, ``b2 = m L/((J + m L^2)(M + m))``
   and ``a3 = m g L/(J + m L^2)`` (the approximated set, ``m^2 L^2`` neglected) bound every
   occurrence of a parameter on its own, and need ``delta_J = 20 %`` of ``J`` (ERRATA; not in
   Table 5.5).  The actuator gain ``alpha = 15`` multiplies ``b1``, ``b2`` (5.112), not ``a3``.
2. **Kharitonov polynomials** (5.78)-(5.83) of the two loop polynomials (5.74), (5.77) from
   :mod:`derive.kharitonov`, and their **SBL** (5.84)-(5.111): Figures 5.14/5.15 show the four
   loci of each loop and their common stable region (:func:`numeric.sbl.common_stable_region`)
   with the chosen gains (5.18); Figure 5.22 the nominal SBL of Section 5.5.2.2.
3. **The 16 combined polynomials** (5.115)-(5.130), Table 5.6, as the thesis forms them
   (:func:`derive.cips_kharitonov.cips_combined_polynomials`): they reproduce with **+-10 %**
   perturbations although the text says +-20 % (ERRATA); with +-20 % four of them are unstable.
   They are not characteristic polynomials of the two-loop system (the x-loop sign, ERRATA):
   the *true* answer, ``1 - P1 C1 + P2 C2 = 0`` over the +-20 % parameter box (all vertices and a
   seeded quasi-random sample), has unstable members at mixed-sign corners.
4. **Simulations** (Tables 5.7-5.10, Figures 5.16-5.19): the two-loop PID of Figure 5.2
   (``u = C1 x - C2 theta``, the thesis's angle sign) from ``theta(0) = 0.1 rad``, 10 s, derivative
   on the measurement with the filter ``N = 100`` started at the measurement (no derivative
   kick), the exact linear plant (ERRATA); the nonlinear tables with the nonlinear model
   (all through :func:`numeric.cips.simulate_two_loop`: exact discretisation for the linear
   plant, RK4 at 2 ms for the nonlinear one; the input delay of Figure 5.18 by its buffer).
   Hardware Table 5.11 / Figure 5.21: a simulated counterpart (nonlinear model, nominal and
   ``Max delta``), labelled as such.

Our own code here is only the thesis-specific arithmetic: the bounds (5.79)/(5.82) (printed
formulas, each parameter occurrence bounded on its own) and the assembly of tables and figures;
the Kharitonov polynomials, the 16 combinations, the box check, the SBL regions and the
simulators are the shared modules'.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy

from derive import cips_kharitonov as dck
from derive import codegen
from derive import kharitonov as dk
from numeric import cips_intervals
from numeric import kharitonov as nk
from numeric.cips_kharitonov import combined_polynomials
from numeric.indices import performance_indices
from numeric.kharitonov import IntervalPlant, box_check, loop_intervals
from numeric.sbl import AffineLoop, common_stable_region, stable_region
from reports import content
from reports.cips_loops import (
    ACTUATOR_GAIN,
    DERIVATIVE_FILTER,
    GAIN_NAMES,
    GAINS,
    GRAVITY,
    HORIZON,
    INDICES,
    MAX_POINTS,
    TABLE_5_1,
    THETA0,
    approx_coefficients,
    simulate,
)
from reports.kit import claim, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"

# --- inputs stated by the thesis -----------------------------------------------------------

# Table 5.1, the candidate PIDs (5.17)/(5.18) and the loop: reports.cips_loops (shared by the
# Chapter 5 studies).

#: Table 5.5 rows: key -> (label, Table 5.1 key, unit).
TABLE_5_5_ROWS = {"M": ("Cart mass (M)", "M", "kg"), "m": ("Pendulum mass (m)", "m", "kg"),
                  "L": ("Pendulum length (L)", "l", "m")}

CONTROLLERS = ("LQR", "SBL")
LABELS = {"LQR": "LQR PID [1]", "SBL": "proposed (SBL) PID"}
CASES = ("nominal", "min", "max")
CASE_LABELS = {"nominal": "Nominal values", "min": "Min δ", "max": "Max δ"}
BOUND_NAMES = cips_intervals.BOUND_NAMES

#: Table 5.6 rows in print order: (cart K_x^i, angle K_theta^j), equations (5.115)-(5.130).
PAIRS = [(i, j) for i in range(1, 5) for j in range(1, 5)]

# --- unstated settings (recorded) -----------------------------------------------------------

SETTINGS = {
    "gravity": GRAVITY,
    "actuator_gain": ACTUATOR_GAIN,
    "perturbation": setting(
        0.2, "Table 5.5 and the text: +-20 % of M, m, L (the printed delta_m = 0.040 kg is a typo "
             "for 0.046: the printed range [0.184, 0.276] is +-0.046)"),
    "delta_J": setting(0.2, "ERRATA: the printed bounds (5.112) need delta_J = 20 % of J, which "
                            "Table 5.5 does not list"),
    "table_5_6_perturbation": setting(
        0.1, "ERRATA: Table 5.6 regenerates digit for digit with +-10 % (also of J), not the "
             "+-20 % of the text; the +-20 % version is regenerated beside it"),
    "sbl_figures_perturbation": setting(0.2, "Figures 5.14-5.15: the bounds (5.112) of the text"),
    "box": setting(
        {"parameters": ["M", "m", "L", "J"], "perturbation": 0.2, "model": "approximated",
         "dense": 4096, "seed": 20261212},
        "the true robustness question: 1 - P1 C1 + P2 C2 = 0 for every parameter set in the "
        "+-20 % box (16 vertices + a seeded Sobol sample); the model the section designs with"),
    "model": setting(
        "exact linear (numeric.cips 'linearised', exact set, no friction)",
        "ERRATA: Tables 5.7, 5.8 regenerate with the exact linear plant (b1 = 15 sigma/psi, "
        "b2 = 15 m l/psi, a2 = m g l (Mc+m)/psi, x'' = b1 u + (m^2 l^2 g/psi) theta)"),
    "horizon": HORIZON,
    "dt": setting(1e-3, "fixed step of the simulation grid; exact (matrix-exponential) "
                        "discretisation of the linear loop"),
    "dt_nonlinear": setting(2e-3, "fixed RK4 step of the nonlinear model (numeric.cips); 1 ms "
                                  "and 0.5 ms change the indices by < 1e-5 relative"),
    "derivative_filter": DERIVATIVE_FILTER,
    "theta0": THETA0,
    "cases": setting(
        {"min": "M, m, L, J all -20 %", "max": "M, m, L, J all +20 %"},
        "'Min delta' / 'Max delta' of Tables 5.7-5.10: every parameter at its bound together "
        "(J with them, as for (5.112))"),
    "input_gain": setting(0.5, "Figure 5.17: the decreased input gain is not printed; 0.5 as in "
                               "Section 5.5.2"),
    "input_delay": setting(0.02, "Figure 5.18: the input delay is not printed; 0.02 s as in "
                                 "Section 5.5.2"),
    "hardware_counterpart": setting(
        {"model": "nonlinear", "theta0": 0.2, "cases": ["nominal", "max"], "horizon": 10.0},
        "Table 5.11 / Figure 5.21 are measurements; the simulated counterpart starts where the "
        "controller takes over on the rig (theta = 0.2 rad) — a simulation, not a measurement"),
}


# --- Table 5.5 and the interval bounds (5.79), (5.82), (5.112) ------------------------------


def table_5_5(frac: float, p: dict = TABLE_5_1) -> dict:
    """Table 5.5: nominal, perturbation ``frac * nominal`` and the range, per row."""
    out = {}
    for key, (_, pkey, _) in TABLE_5_5_ROWS.items():
        v = p[pkey]
        d = frac * v
        out[key] = {"nominal": v, "delta": d, "min": v - d, "max": v + d}
    return out


def interval_bounds(frac: float, frac_J: float, p: dict = TABLE_5_1) -> dict:
    """(5.79), (5.82): ``x1, y1`` (b1), ``x2, y2`` (b2), ``x3, y3`` (a3), **without** the actuator
    gain, every parameter occurrence bounded on its own as printed."""
    return cips_intervals.interval_bounds(p["M"], p["m"], p["l"], p["J"], p["g"], frac, frac_J)


def scaled_bounds(frac: float, frac_J: float, ka: float = TABLE_5_1["ka"]) -> dict:
    """(5.112): the bounds with the actuator gain on ``b1``, ``b2`` (``x1, y1, x2, y2``)."""
    p = TABLE_5_1
    return cips_intervals.interval_bounds(p["M"], p["m"], p["l"], p["J"], p["g"], frac, frac_J,
                                          ka=ka)


# --- Kharitonov polynomials and the 16 combinations -------------------------------------------


def interval_plants(bounds: dict) -> tuple[IntervalPlant, IntervalPlant]:
    """The interval plants ``b1/s^2`` (5.66) and ``b2/(s^2 - a3)`` (5.70) at ``bounds`` (with the
    actuator gain), coefficients constant term first."""
    cart = IntervalPlant((bounds["x1"],), (bounds["y1"],), (0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    angle = IntervalPlant((bounds["x2"],), (bounds["y2"],), (-bounds["y3"], 0.0, 1.0),
                          (-bounds["x3"], 0.0, 1.0))
    return cart, angle


def _split_gains(gains) -> tuple[tuple, tuple]:
    return tuple(gains[:3]), tuple(gains[3:])


def sorted_roots(coeffs_high_first) -> np.ndarray:
    """Roots sorted as Table 5.6 prints them: by real part (most negative first), then the
    positive imaginary part first."""
    r = np.roots(coeffs_high_first)
    return np.array(sorted(r, key=lambda z: (round(z.real, 9), -z.imag)))


def sixteen(bounds: dict, gains=GAINS["SBL"]) -> list[dict]:
    """(5.115)-(5.130) at ``bounds`` as the thesis forms them
    (:func:`numeric.kharitonov.combined_polynomials`, ``form="thesis"``): coefficients (highest
    first), roots in print order, remark."""
    rows = []
    for cp in combined_polynomials(*interval_plants(bounds), _split_gains(gains), form="thesis"):
        c = np.asarray(cp.coefficients, dtype=float)[::-1]
        r = sorted_roots(c)
        rows.append({"pair": (cp.i, cp.j), "eq": cp.equation, "coeffs": c, "roots": r,
                     "remark": "Stable" if cp.hurwitz else "Unstable"})
    return rows


def loop_kharitonov(bounds: dict, gains=GAINS["SBL"]) -> dict:
    """The four Kharitonov polynomials of each loop (5.80), (5.83) (constant term first)."""
    cart, angle = interval_plants(bounds)
    g1, g2 = _split_gains(gains)
    return {"cart": nk.kharitonov_polynomials(*loop_intervals(cart, *g1)),
            "angle": nk.kharitonov_polynomials(*loop_intervals(angle, *g2))}


def sbl_loops(bounds: dict, loop: str, kd: float) -> list[AffineLoop]:
    """The SBL polynomials (5.84)-(5.109) of one loop's four Kharitonov polynomials as affine
    loops ``B(s) + Kp P(s) + Ki I(s)`` (the thesis puts different interval ends on the ``Kp``,
    ``Ki`` and ``Kd`` terms).  The rows are read off the Kharitonov polynomials by linearity in
    ``(Kp, Ki)`` (exact: the patterns do not depend on nonnegative gains)."""
    plant = interval_plants(bounds)[0 if loop == "cart" else 1]

    def kh(kp, ki):
        return nk.kharitonov_polynomials(*loop_intervals(plant, kp, ki, kd))

    base, p1, i1 = kh(0.0, 0.0), kh(1.0, 0.0), kh(0.0, 1.0)
    sym = "x" if loop == "cart" else "θ"
    return [AffineLoop(base[k][::-1], (p1[k] - base[k])[::-1], (i1[k] - base[k])[::-1],
                       label=f"K_{sym}^{k[1]}") for k in dk.KHARITONOV_NAMES]


# --- the true two-loop characteristic polynomial over the parameter box ----------------------


@functools.cache
def _true_poly_function():
    """``1 - P1 C1 + P2 C2 = 0`` with ``P1 = b1/s^2``, ``P2 = b2/(s^2 - a3)`` from
    :func:`derive.cips_kharitonov.true_combination`, generated code over ``b1, b2, a3`` and the
    gains."""
    b1, b2, a3 = sympy.symbols("b1 b2 a3", positive=True)
    g = sympy.symbols("Kp1 Ki1 Kd1 Kp2 Ki2 Kd2", real=True)
    P = dck.true_combination([b1], [0, 0, 1], [b2], [-a3, 0, 1], (g[0], g[1], g[2]),
                            (g[3], g[4], g[5]))
    coeffs = {f"c{k}": c for k, c in enumerate(P.all_coeffs())}
    fn = codegen.generate("cips_true_polynomial", coeffs, (b1, b2, a3, *g),
                          doc="Coefficients (highest first) of 1 - P1 C1 + P2 C2 (5.16).",
                          cse=False, arg_docs={
                              "b1": "cart-channel gain b1 of P1 = b1/s^2",
                              "b2": "pendulum-channel gain b2 of P2 = b2/(s^2 - a3)",
                              "a3": "pendulum-channel pole a3 of P2",
                              **{s.name: f"PID gain {s.name}" for s in g}})
    return lambda *x: list(fn(*x).values())


def true_polynomial(params: dict, gains) -> np.ndarray:
    """Coefficients (highest first) of the true two-loop characteristic polynomial (5.16)."""
    b1, b2, a3 = (float(v) for v in approx_coefficients(params["M"], params["m"], params["L"],
                                                         params["J"]))
    return np.array([float(x) for x in _true_poly_function()(b1, b2, a3, *gains)])


def true_box(gains, frac: float, dense: int, seed: int) -> dict:
    """The true answer (:func:`numeric.kharitonov.box_check`): ``1 - P1 C1 + P2 C2`` at the 16
    vertices and a seeded Sobol sample of the ``+-frac`` box of ``(M, m, L, J)``."""
    f = _true_poly_function()
    nom = {"M": TABLE_5_1["M"], "m": TABLE_5_1["m"], "L": TABLE_5_1["l"], "J": TABLE_5_1["J"]}
    box = {k: (v * (1 - frac), v * (1 + frac)) for k, v in nom.items()}

    def char(M, m, L, J):
        b1, b2, a3 = approx_coefficients(M, m, L, J)
        c = f(b1, b2, a3, *gains)
        return np.stack([np.broadcast_to(np.asarray(x, dtype=float), np.shape(M)) for x in c],
                        axis=-1)[..., ::-1]

    res = box_check(char, box, dense, seed=seed, vectorized=True)
    corners = []
    for p in res.unstable_points:
        if p["vertex"]:
            corners.append("".join("+" if p["point"][k] > nom[k] else "-" for k in nom))
    return {"result": res, "unstable_corners": corners, "nominal": nom}


# --- SBL figures (Figures 5.14, 5.15, 5.22) ---------------------------------------------------

#: Plot windows (not printed): wide enough to show the chosen gains and the region's corner.
SBL_WINDOWS = {
    "cart": {"kd": 5.0, "kp_range": (-1.0, 12.0), "ki_range": (-10.0, 150.0), "wmax": 10.0},
    "angle": {"kd": 10.0, "kp_range": (0.0, 80.0), "ki_range": (-10.0, 300.0), "wmax": 12.0},
}


def _ring_series(polygons, label: str) -> list[dict]:
    out = []
    for k, ring in enumerate(polygons):
        ring = np.asarray(ring)
        out.append({"label": label if k == 0 else None, "x": ring[:, 0], "y": ring[:, 1],
                    "fill": True, "alpha": 0.25})
    return out


def kharitonov_sbl(bounds: dict, loop: str, resolution: int = 121) -> dict:
    """Common stable region of the four Kharitonov SBL polynomials of one loop (Figs 5.14/5.15)
    and whether the chosen gains (5.18) lie in it and in each loop's own region."""
    win = SBL_WINDOWS[loop]
    loops = sbl_loops(bounds, loop, win["kd"])
    reg = common_stable_region(loops, wmax=win["wmax"], kp_range=win["kp_range"],
                               ki_range=win["ki_range"], resolution=resolution)
    g = GAINS["SBL"]
    pt = (g[0], g[1]) if loop == "cart" else (g[3], g[4])
    own = [bool(reg.plant_contains(k, *pt)) for k in range(4)]
    return {"region": reg, "loops": loops, "point": pt, "in_common": bool(reg.contains(*pt)),
            "in_each": own}


def _sbl_panel(res: dict, loop: str, title: str) -> dict:
    reg = res["region"]
    n = "1" if loop == "cart" else "2"
    lines = _ring_series(reg.polygons, "common stable region (all four)")
    for lp, b in zip(res["loops"], reg.boundaries, strict=True):
        ok = np.isfinite(b["kp"]) & np.isfinite(b["ki"])
        lines.append(series(b["kp"][ok], b["ki"][ok], lp.label, n=MAX_POINTS))
    lines.append(series([res["point"][0]], [res["point"][1]],
                        f"chosen (5.18): Kp{n} = {res['point'][0]}, Ki{n} = {res['point'][1]}",
                        ">"))
    win = SBL_WINDOWS[loop]
    return panel(title, f"K_p{n}", f"K_i{n}", lines, xlim=list(win["kp_range"]),
                 ylim=list(win["ki_range"]))


def nominal_sbl() -> dict:
    """Figure 5.22 (Section 5.5.2.2, (5.137)-(5.138), (5.145)-(5.146)): the nominal SBL of
    ``P1 = b1/s^2`` for ``Kd1 = 5`` and ``4`` (omega in [0, 5]) and of ``P2 = b2/(s^2 - a3)``
    for ``Kd2 = 10`` (omega in [0, 1]); approximated nominal coefficients with alpha = 15."""
    b1, b2, a3 = (float(v) for v in approx_coefficients(
        TABLE_5_1["M"], TABLE_5_1["m"], TABLE_5_1["l"], TABLE_5_1["J"]))
    cart = {kd: stable_region([b1], [1.0, 0.0, 0.0], kd, wmax=5.0, kp_range=(-0.5, 8.0),
                              ki_range=(-10.0, 160.0), resolution=121) for kd in (5.0, 4.0)}
    angle = stable_region([b2], [1.0, 0.0, -a3], 10.0, wmax=1.0, kp_range=(0.0, 60.0),
                          ki_range=(-1.0, 12.0), resolution=121)
    return {"cart": cart, "angle": angle, "coefficients": {"b1": b1, "b2": b2, "a3": a3}}


# --- simulations (Tables 5.7-5.11, Figures 5.16-5.19, 5.21) -----------------------------------


def indices_of(t, x, th) -> dict:
    """ISE, IAE, ITSE, ITAE (2.32) of the regulation errors ``-x``, ``-theta``."""
    return {"x": performance_indices(t, -np.asarray(x)),
            "theta": performance_indices(t, -np.asarray(th))}


def _sim_panels(sims: dict, keys: list, labels: dict, T: float) -> list[dict]:
    panels = []
    for sig, ylabel, title in (("x", "x (m)", "(a) cart position"),
                               ("theta", "θ (rad)", "(b) pendulum angle"),
                               ("u", "u (V)", "(c) control effort")):
        lines = [series(sims[k]["t"], sims[k][sig], labels[k], "--" if k[0] == "LQR" else "-",
                        n=MAX_POINTS) for k in keys]
        panels.append(panel(title, "t (s)", ylabel, lines, xlim=[0.0, T]))
    return panels


# --- the study --------------------------------------------------------------------------------


#: Table 5.6 rows (1-based) whose printed roots n, n+1 are a complex pair (claims re/im).
PRINTED_COMPLEX = {4: (2, 3), 8: (2, 3), 12: (2, 3), 13: (3, 4), 16: (2, 3)}
TABLE_5_6_COLUMNS = ["From eq.", "s^4", "s^3", "s^2", "s^1", "s^0", "root 1", "root 2", "root 3",
                     "root 4", "root 5", "Im (pair)", "Im (pair, conj.)", "Remark"]


def _index_id(tab: str, case: str, sig: str, index: str) -> str:
    """The claim id of one cell of Tables 5.7-5.10."""
    return f"{tab}/{case}/{sig}/{index}"


def _index_table(out: StudyOutput, tab: str, title: str, notes: str) -> None:
    """Tables 5.7-5.10: the indices (rows) of x and θ for every case (columns)."""
    out.table(tab.replace("T", "Table "), title,
              ["Perfor. indices"] + [f"{CASE_LABELS[c]} {sig}" for c in CASES
                                     for sig in ("x", "θ")],
              [[k] + [claim(_index_id(tab, c, sig, k)) for c in CASES for sig in ("x", "theta")]
               for k in INDICES], notes=notes)
    out.artifact(tab.replace("T", "Table "), "regenerated")


def _table_5_6_rows(rows: list[dict]) -> list[list]:
    """Table 5.6 rows of plain regenerated values (the ±20 % table: no claims)."""
    out = []
    for r in rows:
        cz = [z for z in r["roots"] if abs(z.imag) > 1e-9][:2]
        out.append([r["eq"], *[{"value": c} for c in r["coeffs"][1:]],
                    *[{"value": float(z.real)} for z in r["roots"]],
                    *[{"value": float(z.imag)} for z in cz] + [""] * (2 - len(cz)),
                    r["remark"]])
    return out


def _record_5_6(out: StudyOutput, rows: list[dict], st: dict) -> list[list]:
    """Claims of Table 5.6: coefficients, roots (re/im where the thesis prints a complex pair,
    whatever the regenerated root is), remark; returns the table rows of their cells."""
    table = []
    for k, r in enumerate(rows, start=1):
        tag = f"T5.6/r{k:02d}"
        coeffs = [out.value(f"{tag}/c{p}", c, settings=st)
                  for p, c in zip(range(4, -1, -1), r["coeffs"][1:], strict=True)]
        roots, ims = [], []
        for n, z in enumerate(r["roots"], start=1):
            if n in PRINTED_COMPLEX.get(k, ()):
                roots.append(out.value(f"{tag}/root{n}/re", z.real, settings=st))
                ims.append(out.value(f"{tag}/root{n}/im", z.imag, settings=st))
            else:
                roots.append(out.value(
                    f"{tag}/root{n}", z.real, settings=st,
                    note="" if abs(z.imag) < 1e-9 else f"regenerated root is complex: "
                                                        f"{z.real:.4f}{z.imag:+.4f}i"))
        remark = out.value(f"{tag}/remark", r["remark"], settings=st)
        table.append([r["eq"], *coeffs, *roots, *(ims or ["", ""]), remark])
    return table


def _kharitonov_table(kh: dict) -> list[list]:
    rows = []
    for loop, sym in (("cart", "K_x"), ("angle", "K_θ")):
        for name in dk.KHARITONOV_NAMES:
            c = kh[loop][name]
            rows.append([f"{sym}^{name[1]}", *[{"value": float(v)} for v in c[:3]],
                         {"value": float(c[3])} if len(c) > 3 else ""])
    return rows


def _grid(s: Settings, horizon: float | None = None, step: str = "dt") -> np.ndarray:
    T, dt = horizon or s.horizon, s[step]
    return np.linspace(0.0, T, int(round(T / dt)) + 1)


def _sims(s: Settings) -> dict:
    """Every linear simulation of the section, keyed ``(controller, scenario, case)``: one batch
    (exact linear plant = the Jacobian of the nonlinear model without friction, exact set)."""
    N = s.derivative_filter["N"]
    keys, runs = [], []
    for ctrl in CONTROLLERS:
        for case in CASES:
            keys.append((ctrl, "linear", case))
            runs.append({"gains": GAINS[ctrl], "case": case, "N": N})
        keys.append((ctrl, "gain", "max"))
        runs.append({"gains": GAINS[ctrl], "case": "max", "N": N,
                     "input_gain": s.input_gain})
        keys.append((ctrl, "delay", "max"))
        runs.append({"gains": GAINS[ctrl], "case": "max", "N": N,
                     "input_delay": s.input_delay})
    res = simulate(runs, _grid(s), model="linearised", set="exact", damping=False,
                   theta0=s.theta0)
    return dict(zip(keys, res, strict=True))


@study("ch5", "robust", title="5.5.1 SBL for the perturbed CIPS (Kharitonov)", settings=SETTINGS)
def perturbed_cips(s: Settings) -> StudyOutput:
    out = StudyOutput()
    frac, fJ = s.perturbation, s.delta_J
    ka = s.actuator_gain
    st_p = s.pick("perturbation")
    st_b = st_p | s.pick("delta_J", "gravity")

    # Table 5.5
    t55 = table_5_5(frac)
    rows = []
    for key, (label, _, unit) in TABLE_5_5_ROWS.items():
        for col in ("nominal", "delta", "min", "max"):
            out.value(f"T5.5/{key}/{col}", t55[key][col], settings=st_p,
                      basis="input" if col == "nominal" else None)
        rows.append([f"{label} [{unit}]"] + [{"claim": f"T5.5/{key}/{c}"} for c in
                                               ("nominal", "delta", "min", "max")])
    out.table("Table 5.5", "Perturb parameters of cart inverted pendulum system",
              ["Parameter", "Nominal", "Perturbation δ", "Min δ", "Max δ"], rows,
              notes="δ = 20 % of the Table 5.1 value. The printed δ_m = 0.040 kg does not match "
                    "its own range [0.184, 0.276] (±0.046). δ_J = 20 % of J is also needed for "
                    "(5.112) but is not listed.")
    out.artifact("Table 5.5", "regenerated")

    # (5.79), (5.82), (5.112)
    b = interval_bounds(frac, fJ)
    for k in BOUND_NAMES:
        out.value(f"Eq5.112/{k}", b[k], settings=st_b)
    sb = scaled_bounds(frac, fJ, ka)
    st_k = st_b | s.pick("actuator_gain")
    for coef, (lo, hi) in (("b1", ("x1", "y1")), ("b2", ("x2", "y2")), ("a3", ("x3", "y3"))):
        out.value(f"Eq5.112/{coef}/lo", sb[lo], settings=st_k)
        out.value(f"Eq5.112/{coef}/hi", sb[hi], settings=st_k)
    out.table("Eq. 5.112", "Interval bounds (5.79), (5.82) and the coefficient intervals (5.112)",
              ["Quantity", "lower", "upper"],
              [["b1 bounds x1, y1 (5.79)", {"claim": "Eq5.112/x1"}, {"claim": "Eq5.112/y1"}],
               ["b2 bounds x2, y2 (5.82)", {"claim": "Eq5.112/x2"}, {"claim": "Eq5.112/y2"}],
               ["a3 bounds x3, y3 (5.82)", {"claim": "Eq5.112/x3"}, {"claim": "Eq5.112/y3"}],
               ["b1 (x alpha = 15)", {"claim": "Eq5.112/b1/lo"}, {"claim": "Eq5.112/b1/hi"}],
               ["b2 (x alpha = 15)", {"claim": "Eq5.112/b2/lo"}, {"claim": "Eq5.112/b2/hi"}],
               ["a3", {"claim": "Eq5.112/a3/lo"}, {"claim": "Eq5.112/a3/hi"}]],
              notes="Each occurrence of a parameter is bounded on its own, as printed; the "
                    "actuator gain multiplies b1 and b2 only.")

    # Kharitonov polynomials of both loops (5.80), (5.83) at the (5.112) bounds
    kh = loop_kharitonov(sb)
    out.table("S5.5.1.1 Kharitonov", "Kharitonov polynomials (5.80), (5.83) at the bounds (5.112) "
              "with the SBL-PID gains (5.18)", ["Polynomial", "s^0", "s^1", "s^2", "s^3"],
              _kharitonov_table(kh),
              notes="Patterns of derive.kharitonov: K1 = l0 + l1 s + u2 s^2 + s^3, K2 = l0 + u1 s "
                    "+ u2 s^2, K3 = u0 + l1 s + l2 s^2, K4 = u0 + u1 s + l2 s^2 (the thesis's "
                    "numbering of (5.78), (5.81)).")

    # Figures 5.14, 5.15: the SBL of the four Kharitonov polynomials and their common region
    fb = scaled_bounds(s.sbl_figures_perturbation, fJ, ka)
    sbl = {loop: kharitonov_sbl(fb, loop) for loop in ("cart", "angle")}
    out.figure("Figure 5.14", "SBL of four Kharitonov polynomials for cart control (Kd1 = 5)",
               [_sbl_panel(sbl["cart"], "cart", "K_x^1..K_x^4, ±20 % (5.112)")],
               note=f"Chosen gains in the common region: {sbl['cart']['in_common']}.")
    out.figure("Figure 5.15", "SBL of four Kharitonov polynomials for angle control (Kd2 = 10)",
               [_sbl_panel(sbl["angle"], "angle", "K_θ^1..K_θ^4, ±20 % (5.112)")],
               note=f"Chosen gains in the common region: {sbl['angle']['in_common']}.")
    for f in ("Figure 5.14", "Figure 5.15"):
        out.artifact(f, "regenerated")
    gain_note = ("a trial-and-error choice in the common stable region (5.5.1.3), not computed; "
                 "the study checks it lies there: cart {c}, angle {a}").format(
        c=sbl["cart"]["in_common"], a=sbl["angle"]["in_common"])
    for name in GAIN_NAMES:
        out.value(f"S5.5.1/gains/{name}", None, note=gain_note, basis="input")

    # Figure 5.22: nominal SBL (Section 5.5.2.2)
    nom = nominal_sbl()
    cart_series = _ring_series(nom["cart"][5.0].polygons, "stable region, Kd1 = 5") + [
        series(nom["cart"][kd].kp, nom["cart"][kd].ki, f"SBL, Kd1 = {kd:g} (ω in [0, 5])", style,
               n=MAX_POINTS) for kd, style in ((5.0, "-"), (4.0, "--"))] + [
        series([GAINS["SBL"][0]], [GAINS["SBL"][1]], "chosen Kp1 = 6.9964, Ki1 = 0.2", "+")]
    angle_series = _ring_series(nom["angle"].polygons, "stable region, Kd2 = 10") + [
        series(nom["angle"].kp, nom["angle"].ki, "SBL, Kd2 = 10 (ω in [0, 1])", n=MAX_POINTS),
        series([GAINS["SBL"][3]], [GAINS["SBL"][4]], "chosen Kp2 = 50.3294, Ki2 = 5", "+")]
    out.figure("Figure 5.22", "Stability boundary locus for CIP system (a) Cart position control "
               "(b) Angle control",
               [panel("(a) cart: K_i1 = K_d1 ω², K_p1 = ω²/b1", "K_p1", "K_i1", cart_series,
                      xlim=[-0.5, 8.0], ylim=[-10.0, 160.0]),
                panel("(b) angle: K_i2 = K_d2 ω², K_p2 = (ω² + a3)/b2", "K_p2", "K_i2",
                      angle_series, xlim=[0.0, 60.0], ylim=[-1.0, 12.0])],
               note="Nominal approximated coefficients with alpha = 15: b1 = {b1:.4f}, "
                    "b2 = {b2:.4f}, a3 = {a3:.4f}.".format(**nom["coefficients"]))
    out.artifact("Figure 5.22", "regenerated")

    # Table 5.6: the 16 polynomials as the thesis forms them (+-10 %), and at +-20 %
    f56 = s.table_5_6_perturbation
    st6 = s.pick("table_5_6_perturbation", "gravity", "actuator_gain")
    rows10 = sixteen(scaled_bounds(f56, f56, ka))
    rows10_cells = _record_5_6(out, rows10, st6)
    out.table("Table 5.6", "Roots of sixteen Kharitonov polynomials (as the thesis forms them, "
              f"±{100 * f56:g} %)", TABLE_5_6_COLUMNS, rows10_cells,
              notes="Regenerated with ±10 % perturbations (also of J), which reproduces every "
                    "printed digit; the text says ±20 % (see the next table). These are not "
                    "characteristic polynomials of the two-loop system (x-loop sign).")
    out.artifact("Table 5.6", "regenerated")
    rows20 = sixteen(sb)
    out.table("Table 5.6 (±20 %)", "The sixteen polynomials at the ±20 % bounds (5.112) the text "
              "states", TABLE_5_6_COLUMNS, _table_5_6_rows(rows20),
              notes=f"{sum(r['remark'] != 'Stable' for r in rows20)} of 16 are unstable: with the "
                    "bounds the text states, the thesis's own test fails.")
    n20 = sum(r["remark"] != "Stable" for r in rows20)
    out.value("S5.5.1.4/verdict/thesis16_pm20", "Stable" if n20 == 0 else "Unstable",
              settings=st_k, note=f"{n20} of the 16 thesis polynomials at ±20 % are unstable")
    bx = s.box
    verdicts = {}
    for ctrl in CONTROLLERS:
        verdicts[ctrl] = true_box(GAINS[ctrl], bx["perturbation"], bx["dense"], bx["seed"])
    verdicts["SBL10"] = true_box(GAINS["SBL"], f56, bx["dense"], bx["seed"])
    tb = verdicts["SBL"]["result"]
    out.value("S5.5.1.4/verdict/true_box", "Stable" if tb.stable else "Unstable",
              settings=s.pick("box", "gravity"),
              note=f"true loop 1 - P1 C1 + P2 C2 over the ±20 % box: {tb.n_unstable_vertices} of "
                   f"{tb.n_vertices} vertices ({', '.join(verdicts['SBL']['unstable_corners'])} "
                   f"in M, m, L, J) and {tb.n_unstable_dense} of {tb.n_dense} sampled points "
                   f"unstable; worst max Re = {tb.worst_max_real_part:.4f}")
    box_rows = []
    for ctrl in CONTROLLERS:
        r = verdicts[ctrl]["result"]
        box_rows.append([LABELS[ctrl], "stable" if r.stable else "UNSTABLE",
                         f"{r.n_unstable_vertices}/{r.n_vertices}",
                         f"{r.n_unstable_dense}/{r.n_dense}",
                         ", ".join(verdicts[ctrl]["unstable_corners"]) or "-",
                         {"value": r.worst_max_real_part},
                         ", ".join(f"{k} = {v:.4g}" for k, v in r.worst_point.items())])
    out.table("S5.5.1.4 true box", "The true answer: 1 - P1 C1 + P2 C2 = 0 over the ±20 % "
              "parameter box (numeric.kharitonov.box_check)",
              ["Controller", "verdict", "unstable vertices", "unstable samples",
               "unstable corners (M m L J)", "worst max Re", "worst point"], box_rows,
              notes=f"Approximated model, seeded Sobol sample (seed {bx['seed']}). The thesis's "
                    "'all sixteen stable, hence the system is stable' does not hold for the "
                    "coupled loop: it loses stability where m, L are low and J high (the s^4 "
                    "coefficient -b1 Kd1 + b2 Kd2 turns negative).")

    # simulations
    sims = _sims(s)
    st_sim = s.pick("model", "horizon", "dt", "derivative_filter", "theta0", "cases", "gravity",
                    "actuator_gain")
    for tab, ctrl in (("T5.7", "LQR"), ("T5.8", "SBL")):
        for case in CASES:
            r = sims[(ctrl, "linear", case)]
            ind = indices_of(r["t"], r["x"], r["theta"])
            for sig in ("x", "theta"):
                for k in INDICES:
                    out.value(_index_id(tab, case, sig, k), ind[sig][k], settings=st_sim)
    for tab, title in (("T5.7", "Performance indices using LQR PID [1] for linear model"),
                       ("T5.8", "Performance indices using proposed PID for linear model")):
        _index_table(out, tab, title, "Exact linear plant, θ(0) = 0.1 rad, 10 s, derivative "
                                      "filter N = 100 on the measurement (no kick).")
    T = s.horizon
    labels = {(c, sc, k): f"{LABELS[c]}, {CASE_LABELS[k]}" for c in CONTROLLERS
              for sc in ("linear", "gain", "delay") for k in CASES}
    out.figure("Figure 5.16", "Response of CIPS without disturbance (linear interval model)",
               _sim_panels(sims, [(c, "linear", k) for c in CONTROLLERS for k in CASES],
                           labels, T), layout=[1, 3])
    out.figure("Figure 5.17", "Effects of decreasing input gain at +20% perturbed CIP linear "
               f"model (input gain {s.input_gain:g})",
               _sim_panels(sims, [(c, "gain", "max") for c in CONTROLLERS], labels, T),
               layout=[1, 3])
    out.figure("Figure 5.18", "Effect of time delay input at +20% perturbed CIP linear model "
               f"(delay {s.input_delay:g} s)",
               _sim_panels(sims, [(c, "delay", "max") for c in CONTROLLERS], labels, T),
               layout=[1, 3])
    for f in ("Figure 5.16", "Figure 5.17", "Figure 5.18"):
        out.artifact(f, "regenerated")

    _nonlinear(out, s)

    out.section("Kharitonov + SBL for the perturbed CIPS", *_text(sb, rows10, rows20, verdicts))
    return out


def _nonlinear(out: StudyOutput, s: Settings) -> None:
    """Tables 5.9, 5.10, Figure 5.19 (nonlinear model, (5.64)/(5.67) read as the full nonlinear
    CIPS of Appendix A with Table 5.1's friction b and damping d) and the simulated counterpart
    of the hardware Table 5.11 / Figure 5.21."""
    N = s.derivative_filter["N"]
    keys = [(c, k) for c in CONTROLLERS for k in CASES]
    res = simulate([{"gains": GAINS[c], "case": k, "N": N} for c, k in keys],
                   _grid(s, step="dt_nonlinear"), model="nonlinear", theta0=s.theta0)
    sims = {(c, "nonlinear", k): r for (c, k), r in zip(keys, res, strict=True)}
    st = s.pick("horizon", "dt_nonlinear", "derivative_filter", "theta0", "cases", "gravity",
                "actuator_gain")
    st["model"] = setting("nonlinear (Appendix A, with b and d of Table 5.1), RK4 at dt",
                          "5.5.1.5(b): 'the non-linear model using (5.64) and (5.67)'")
    for tab, ctrl in (("T5.9", "LQR"), ("T5.10", "SBL")):
        for case in CASES:
            r = sims[(ctrl, "nonlinear", case)]
            ind = indices_of(r["t"], r["x"], r["theta"])
            for sig in ("x", "theta"):
                for k in INDICES:
                    out.value(_index_id(tab, case, sig, k), ind[sig][k], settings=st)
    for tab, title in (("T5.9", "Performance indices using LQR PID [1] for non-linear model"),
                       ("T5.10", "Performance indices using proposed PID for non-linear model")):
        _index_table(out, tab, title, "Nonlinear CIPS (numeric.cips), θ(0) = 0.1 rad, 10 s, "
                                      "N = 100. ERRATA: these tables do not regenerate from any "
                                      "nonlinear model tried.")
    T = s.horizon
    labels = {(c, "nonlinear", k): f"{LABELS[c]}, {CASE_LABELS[k]}" for c, k in keys}
    out.figure("Figure 5.19", "Response of non-linear model using LQR PID and Proposed PID",
               _sim_panels(sims, list(labels), labels, T), layout=[1, 3])
    out.artifact("Figure 5.19", "regenerated")

    hw = s.hardware_counterpart
    hk = [("SBL", k) for k in hw["cases"]]
    hres = simulate([{"gains": GAINS["SBL"], "case": k, "N": N} for _, k in hk],
                    _grid(s, hw["horizon"], "dt_nonlinear"), model="nonlinear",
                    theta0=hw["theta0"])
    hsims = {(c, "hardware", k): r for (c, k), r in zip(hk, hres, strict=True)}
    sth = st | s.pick("hardware_counterpart")
    for (_, k), r in zip(hk, hres, strict=True):
        ind = indices_of(r["t"], r["x"], r["theta"])
        for sig in ("x", "theta"):
            for i in INDICES:
                out.value(f"T5.11/{k}/{sig}/{i}", ind[sig][i], settings=sth,
                          note="simulated counterpart (nonlinear model), not a measurement")
    out.table("Table 5.11", "Performance indices for proposed PID: SIMULATED COUNTERPART of the "
              "hardware table (simulation, not a measurement)",
              ["Performance indices"] + [f"{CASE_LABELS[c]} {sig}" for c in hw["cases"]
                                         for sig in ("x", "θ")],
              [[i] + [{"claim": f"T5.11/{c}/{sig}/{i}"} for c in hw["cases"]
                      for sig in ("x", "theta")] for i in INDICES],
              notes="The printed values are measurements on the rig (pendulum lifted by hand, "
                    "sensor noise, cart oscillations): the regenerated column is a nonlinear "
                    "simulation from θ(0) = 0.2 rad and is not expected to match.")
    out.artifact("Table 5.11", "simulated-counterpart",
                 "hardware measurement; a nonlinear simulation of the same two cases is shown")
    hl = {key: f"simulation: {LABELS['SBL']}, {CASE_LABELS[key[2]]}" for key in hsims}
    out.figure("Figure 5.21", "SIMULATED COUNTERPART (not a measurement): response of proposed "
               "PID for nominal and perturbed parameters of CIP system",
               _sim_panels(hsims, list(hsims), hl, hw["horizon"]), layout=[1, 3],
               note="Nonlinear simulation from θ(0) = 0.2 rad, where the rig's controller takes "
                    "over; the thesis's figure is a hardware measurement.")
    out.artifact("Figure 5.21", "simulated-counterpart",
                 "hardware measurement; a nonlinear simulation of the same two cases is shown")


def _fmt(x: float, d: int = 5) -> str:
    return f"{x:.{d}f}"


def _text(sb: dict, rows10: list, rows20: list, verdicts: dict) -> list[dict]:
    n20 = sum(r["remark"] != "Stable" for r in rows20)
    bad20 = ", ".join(r["eq"] for r in rows20 if r["remark"] != "Stable")
    tb = verdicts["SBL"]["result"]
    t10 = verdicts["SBL10"]["result"]
    return [
        content.p("Interval coefficients (5.112), each parameter occurrence bounded on its own, "
                  "δ = 20 % of M, m, L and J (δ_J is needed and not in Table 5.5): "
                  f"b1 ∈ [{_fmt(sb['x1'], 4)}, {_fmt(sb['y1'], 4)}], "
                  f"b2 ∈ [{_fmt(sb['x2'], 4)}, {_fmt(sb['y2'], 4)}], "
                  f"a3 ∈ [{_fmt(sb['x3'], 4)}, {_fmt(sb['y3'], 4)}]."),
        content.p("Table 5.6 is (D1 D2 − N1 D2 + N2 D1)/s of the Kharitonov polynomials K = N + D "
                  "of the two loops (the thesis's '1 − {P1C1} + {P2C2}'); it reproduces digit "
                  f"for digit with ±10 % perturbations. At the ±20 % of the text {n20} of the 16 "
                  f"are unstable ({bad20}: negative constant terms)."),
        content.p("Neither is the characteristic polynomial of the coupled loop 1 − P1 C1 + P2 C2 "
                  f"= 0. Over the ±20 % parameter box that loop is unstable at "
                  f"{tb.n_unstable_vertices} of {tb.n_vertices} vertices "
                  f"({', '.join(verdicts['SBL']['unstable_corners'])} in M, m, L, J) and "
                  f"{tb.n_unstable_dense} of {tb.n_dense} sampled points for the SBL-PID (worst "
                  f"max Re {tb.worst_max_real_part:.3f}): the thesis's verdict 'all sixteen "
                  "stable, hence the system is stable' is wrong for ±20 %. At ±10 % the coupled "
                  f"loop is {'stable at every' if t10.stable else 'unstable at some'} box point "
                  f"evaluated ({t10.n_vertices} vertices + {t10.n_dense} samples)."),
    ]
