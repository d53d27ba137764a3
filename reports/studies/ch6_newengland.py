"""Section 6.4.1.3 regenerated: the New England (10 machine, 39 bus) system as the thesis reduces
it -- three control areas with one regulating unit each (G3, G7, G9), model (6.33) with
Table 6.7 -- and Appendix C's bus and line data (Tables C.1, C.2, Figure 6.14, Table 6.8).

Reads like the section:

1. **Inputs** (rendered): Table 6.7 (the area parameters as :func:`numeric.lfc.nominal` holds
   them; P_op read from Table C.1's P_G of buses 3, 7, 9, a cross-check of the two tables),
   Case 4's data (R = 0.05, the GRC rates, N1, N2 of the governor dead band, the parameter box)
   and Appendix C (``reports/data/appendix_c/*.csv``, transcribed from Tables C.1, C.2; the
   counts the text states are recomputed from them).
2. **Worst-case plant** G3 by :func:`numeric.worst_case.worst_case` (the droop-closed
   denominator of (6.33) divided by R, coefficient bounds over the box, Theorem 6.1's pattern):
   the printed ``3.24 s^3`` needs H up to 36 (ERRATA); the printed box [26, 34] gives 3.06.
3. **QRAWCP-PID gains**: regenerated with :func:`numeric.lfc_design.qrawcp_lfc` (Q = I, R = 1,
   rule ``kn``) on that G3, and the printed gains inverted: :func:`numeric.infer_weights`
   (numeric search over diagonal Q) and our exact inverse :func:`lqr_inverse` (below), which
   decides for *every* Q >= 0 whether the printed gains are a QRAWCP design of a plant.
4. **Case 4 simulation** (Table 6.8, Figure 6.14) with :func:`numeric.lfc.simulate_lfc`: the
   printed gains in all three areas, the three load steps (0.038, 0.064, 0.043 p.u. MW at 1, 50,
   80 s), with GRC and GDB (the text's test system) and without; indices (2.32) of Δf_i in p.u.

Own code here: :func:`lqr_inverse` (no library inverts a QRAWCP design exactly: it is the
return-difference identity of LQR written for the canonical form) and the assembly.
"""

from __future__ import annotations

import csv
import functools
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from numeric import lfc
from numeric import lfc_design as ld
from numeric.indices import performance_indices
from numeric.infer_weights import infer_weights
from numeric.lqr import canonical_form, lqr
from numeric.simulate import PID
from numeric.worst_case import THESIS_BOXES, worst_case
from reports import content
from reports.kit import INDICES, panel, series
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch6"

DATA = Path(__file__).resolve().parent.parent / "data" / "appendix_c"
AREAS = ("G3", "G7", "G9")
#: the buses of the regulating units in Table C.1's numbering (generator buses 1-10)
AREA_BUS = {"G3": 3, "G7": 7, "G9": 9}
#: Table 6.8 prints ISE, ITSE x 1e-6 and IAE, ITAE x 1e-4
SCALE = {"ISE": 1e-6, "IAE": 1e-4, "ITSE": 1e-6, "ITAE": 1e-4}
#: Case 4's printed data (used as given; claims compare the values the study used)
PRINTED_GAINS = ld.PRINTED_GAINS["newengland"]
LOADS = (0.038, 0.064, 0.043)
LOAD_TIMES = (1.0, 50.0, 80.0)

SETTINGS = {
    "g3_H_max": setting(36.0, "ERRATA: the printed s^3 coefficient 3.24 = 2 x 36 x 0.15 x 0.3 "
                              "needs H up to 36; the printed box says 34 (Table 6.7 has 35.8)"),
    "design_q": setting([1.0, 1.0, 1.0], "Q not printed for Case 4: Q = I, R = 1 (convention)"),
    "design_rule": setting("kn", "added pole at -k_n, the corrected (6.29)-(6.32) "
                                 "(numeric.lfc_design default)"),
    "infer_starts": setting(4, "seeded starts of the numeric inverse search (the exact "
                               "inverse lqr_inverse decides it anyway)"),
    "horizon": setting(150.0, "not printed; the last load step is at 80 s and every response "
                              "settles by 120 s (ITAE changes < 0.1 % from 150 to 200 s)"),
    "dt": setting(0.01, "exact ZOH step of simulate_lfc; the linear result is exact for any "
                        "step, the GRC mode switch is O(dt)"),
    "derivative": setting("ideal", "no derivative filter is stated; ideal Kd s (N = 100 "
                                   "changes the indices by < 1 %)"),
    "ties": setting([list(t) for t in lfc.NEWENGLAND_TIES],
                    "tie-line coefficients T_ij (p.u./rad) not printed: numeric.lfc's "
                    "assumption, lines 1-2, 2-3 and the equivalent 1-3 line"),
    "grc_rate": setting(0.1, "Case 4: P_up = 0.1, P_down = -0.1, read as p.u./s on the "
                             "turbine output (rate limit inside the turbine's integrator and "
                             "the PID integrator clamped: numeric.lfc anti_windup='clamp')"),
    "gdb": setting({"model": "describing", "N1": 0.8, "N2": -0.2, "omega0": float(np.pi)},
                   "Case 4 gives the describing-function coefficients N1, N2 of the dead band; "
                   "omega0 = pi (0.5 Hz) is the usual choice (not printed)"),
    "limits": setting("not modelled", "P_max = 2 P_op, P_min = -P_op are never reached (the "
                                      "largest generation change is < 0.1 p.u. << P_op)"),
}


# ------------------------------------------------------------------------ Appendix C data
def _read(name: str) -> tuple[list[str], list[list[str]]]:
    with open(DATA / name, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@functools.cache
def appendix_c() -> dict:
    """Tables C.1 and C.2 as ``{"bus_header", "bus", "line_header", "line"}`` (floats; bus and
    line numbers as ints)."""
    bh, br = _read("bus_data.csv")
    lh, lr = _read("line_data.csv")
    bus = [[int(r[0])] + [float(v) for v in r[1:]] for r in br]
    line = [[int(r[0]), int(r[1]), int(r[2])] + [float(v) for v in r[3:]] for r in lr]
    return {"bus_header": bh, "bus": bus, "line_header": lh, "line": line}


def network_facts(data: dict) -> dict:
    """Counts and connectivity of the network as Tables C.1, C.2 print it."""
    bus, line = data["bus"], data["line"]
    nb = len(bus)
    gen = [r[0] for r in bus if r[1] > 0]
    loaded = [r[0] for r in bus if r[2] > 0]
    f = np.array([r[1] - 1 for r in line])
    t = np.array([r[2] - 1 for r in line])
    g = coo_matrix((np.ones(len(line)), (f, t)), shape=(nb, nb))
    ncomp, labels = connected_components(g, directed=False)
    sizes = np.bincount(labels)
    main = int(np.argmax(sizes))
    isolated = [i + 1 for i in range(nb) if labels[i] != main]
    pairs = {frozenset((r[1], r[2])) for r in line}
    return {
        "buses": nb, "lines": len(line), "generators": len(gen), "generator_buses": gen,
        "non_generator_buses": nb - len(gen), "loaded_buses": len(loaded),
        "transformers": sum(1 for r in line if r[6] != 0), "components": int(ncomp),
        "outside_main_component": isolated,
        "P_G_total": float(sum(r[1] for r in bus)), "P_D_total": float(sum(r[2] for r in bus)),
        "tie_1_39": frozenset((1, 39)) in pairs, "tie_3_4": frozenset((3, 4)) in pairs,
    }


# --------------------------------------------------------------------- exact LQR inverse
def _mag2_even(p) -> np.ndarray:
    """|p(jw)|^2 as a polynomial in w^2, coefficients low first (p highest power first)."""
    lo = np.asarray(p, float)[::-1]
    n = lo.size - 1
    out = np.zeros(2 * n + 1)
    for k in range(n + 1):
        for m in range(n + 1):
            out[k + m] += lo[k] * lo[m] * ((1j) ** k * (-1j) ** m).real
    return out[0::2]


def lqr_inverse(num, den, gains, rule: str = "kn") -> list[dict]:
    """Exact inverse of a QRAWCP design of the all-pole third-order plant ``num/den`` (den
    monic, ``num = [b0]``): every added pole ``L`` that, with the rule's matching, turns the PID
    ``gains = (Kp, Ki, Kd)`` into an LQR closed-loop polynomial ``c(s)``, and for each the
    diagonal Q that ``c`` needs.

    LQR on the canonical form (B = e_3, R = 1) satisfies the return-difference identity
    ``|c(jw)|^2 - |a(jw)|^2 = q1 + q2 w^2 + q3 w^4`` for diagonal Q (Kalman): the diagonal Q is
    unique given c, and for a general Q >= 0 this even polynomial must be >= 0 for every w
    (Kalman's inequality, necessary for any optimal state feedback).  So ``c`` is an LQR
    polynomial for some diagonal Q >= 0 iff c is Hurwitz and q1, q2, q3 >= 0.

    Rules: ``"kn"`` matches s^2, s^1, s^0 of ``(s + L) c(s)`` with ``L = c2 - a2`` (a quartic
    in L); ``"full"`` matches all four coefficients (rules value/coefficient/s3: ``-L`` is a real
    root of the achieved loop polynomial).  Returns ``[{"L", "c", "hurwitz", "q",
    "diagonal_q_exists", "kalman_ok"}]`` over the real candidates.
    """
    a = np.asarray(den, float)
    b0 = float(num[-1]) / a[0]
    a = a / a[0]
    if a.size != 4:
        raise ValueError("lqr_inverse is written for third-order plants")
    kp, ki, kd = (float(g) for g in gains)
    a2, a1, a0 = a[1], a[2], a[3]
    cands = []
    if rule == "kn":
        P = np.poly1d
        s = P([1.0, 0.0])
        c2 = P([a2]) + s
        c1 = P([a1 + b0 * kd]) - c2 * s
        c0 = P([a0 + b0 * kp]) - c1 * s
        for L in (c0 * s - P([b0 * ki])).roots:
            if abs(L.imag) < 1e-9:
                L = float(L.real)
                cands.append((L, [1.0, c2(L), c1(L), c0(L)]))
    elif rule == "full":
        ach = np.polyadd(np.polymul(a, [1.0, 0.0]), b0 * np.array([kd, kp, ki]))
        for z in np.roots(ach):
            if abs(z.imag) < 1e-9:
                L = float(-z.real)
                c, _ = np.polydiv(ach, [1.0, L])
                cands.append((L, [float(v) for v in c]))
    else:
        raise ValueError(f"unknown rule {rule!r}")
    out = []
    for L, c in cands:
        q = (_mag2_even(c) - _mag2_even(a))[:3]
        hur = bool(np.all(np.roots(c).real < 0))
        # Phi(x) = q1 + q2 x + q3 x^2 >= 0 for all x = w^2 >= 0, decided exactly
        kal = bool(q[0] >= 0 and q[2] >= 0 and q[1] >= -2.0 * np.sqrt(q[0] * q[2]))
        rec = {"L": L, "c": [float(v) for v in c], "hurwitz": hur, "q": [float(v) for v in q],
               "diagonal_q_exists": hur and bool(np.all(q >= 0)),
               "kalman_ok": hur and kal, "Q": None}
        if rec["kalman_ok"]:
            # spectral factor h(s) = h0 + h1 s + h2 s^2 with |h(jw)|^2 = Phi: Q = h h^T
            h0, h2 = np.sqrt(q[0]), np.sqrt(q[2])
            h = np.array([h0, np.sqrt(max(q[1] + 2.0 * h0 * h2, 0.0)), h2])
            rec["Q"] = np.outer(h, h).tolist()
        out.append(rec)
    return out


def kn_gains(num, den, Q, r: float = 1.0) -> tuple[float, float, float]:
    """Forward check of :func:`lqr_inverse`: the rule-``kn`` QRAWCP gains of ``num/den`` for a
    full weight matrix ``Q`` (LQR by :func:`numeric.lqr.lqr` on the canonical form)."""
    a = np.asarray(den, float)
    b0 = float(num[-1]) / a[0]
    a = a / a[0]
    A, Bm = canonical_form(a)
    res = lqr(A, Bm, np.asarray(Q, float), np.array([[r]]))
    k = np.asarray(res.K, float).ravel()
    c0, c1, c2 = a[3] + k[0], a[2] + k[1], a[1] + k[2]
    L = c2 - a[1]
    return ((c0 + c1 * L - a[3]) / b0, c0 * L / b0, (c1 + c2 * L - a[2]) / b0)


# ------------------------------------------------------------------------------- design
def _box(hmax: float) -> dict:
    box = dict(THESIS_BOXES["newengland"])
    box["H"] = (box["H"][0], float(hmax))
    return box


@functools.lru_cache(maxsize=4)
def _design(hmax: float, q: tuple, rule: str, starts: int) -> dict:
    wc_printed = worst_case("newengland")
    wc = worst_case("newengland", box=_box(hmax))
    d = ld.qrawcp_lfc("newengland", q=list(q), rule=rule, worst=True, box=_box(hmax))
    wname = f"worst-case G3 (H <= {hmax:g})"
    plants = {
        wname: ld.lfc_plant("newengland", worst=True, box=_box(hmax)),
        "worst-case G3 (printed box, H <= 34)": ld.lfc_plant("newengland", worst=True),
    }
    for name, a in zip(AREAS, lfc.nominal("newengland").areas, strict=True):
        plants[f"{name} nominal (Table 6.7)"] = ld.lfc_plant("newengland", a)
    inverse = {name: {r: lqr_inverse(*p, PRINTED_GAINS, r) for r in ("kn", "full")}
               for name, p in plants.items()}
    num, den = plants[wname]
    inf = infer_weights(num, den, PRINTED_GAINS, lam_rule=rule, starts=starts)
    return {"wc_printed": wc_printed, "wc": wc, "design": d, "inverse": inverse,
            "infer": inf, "plants": plants}


def _params(settings: Settings) -> lfc.MultiArea:
    base = lfc.nominal("newengland")
    ties = tuple((int(i), int(j), float(T)) for i, j, T in settings.ties)
    return lfc.MultiArea(base.areas, ties)


def simulate_case4(settings: Settings, gains=PRINTED_GAINS) -> dict:
    """Case 4 with and without GRC/GDB: {"linear"|"nonlinear": LfcResult}."""
    s = Settings.of(settings)
    hor, dt = s["horizon"], s["dt"]
    t = np.linspace(0.0, hor, int(round(hor / dt)) + 1)
    pid = PID(*(float(g) for g in gains))
    p = _params(s)
    kw = dict(load=LOADS, t_load=LOAD_TIMES, N=None)
    lin = lfc.simulate_lfc("newengland", p, (pid, pid, pid), t, **kw)
    nl = lfc.simulate_lfc("newengland", p, (pid, pid, pid), t, grc={"rate": s["grc_rate"]},
                          gdb=dict(s["gdb"]), anti_windup="clamp", **kw)
    return {"t": t, "linear": lin, "nonlinear": nl}


def _idx(t, df) -> dict:
    d = performance_indices(t, df)
    return {q: np.asarray(d[q], float) for q in INDICES}


# --------------------------------------------------------------------------------- study
@study(CHAPTER, "newengland", title="6.4.1.3 New England (10 machine 39 bus) power system",
       settings=SETTINGS)
def newengland(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    _inputs(out, settings)
    _appendix(out)
    _worst_and_gains(out, settings)
    _case4(out, settings)
    return out


def _inputs(out: StudyOutput, settings: Settings) -> None:
    settings = Settings.of(settings)
    areas = lfc.nominal("newengland").areas
    bus = {r[0]: r for r in appendix_c()["bus"]}
    rows = []
    for name, a in zip(AREAS, areas, strict=True):
        vals = {"H": a.H, "D": a.D, "T_G": a.T_G, "T_T": a.T_T, "P_op": bus[AREA_BUS[name]][1]}
        cells = [name]
        for k, v in vals.items():
            cid = f"T6.7/{name}/{k}"
            note = (f"Table C.1's P_G of bus {AREA_BUS[name]} (cross-check of Tables 6.7 and "
                    "C.1)") if k == "P_op" else "numeric.lfc.nominal('newengland')"
            out.value(cid, v, note=note, basis="input")
            cells.append({"claim": cid})
        rows.append(cells)
    out.table("Table 6.7", "System parameters (the three regulating units)",
              ["Unit", "H", "D", "T_G", "T_T", "P_op"], rows,
              notes="H, D, T_G, T_T as numeric.lfc holds them; P_op from Table C.1.")
    out.artifact("Table 6.7", "rendered-input")
    # Case 4 data, as the study uses them
    R = {a.R for a in areas}
    used = settings.pick("grc_rate", "gdb")
    out.value("S6.4.1.3/case4/R", R.pop() if len(R) == 1 else None, basis="input",
              note="R of every area in numeric.lfc.nominal('newengland')")
    out.value("S6.4.1.3/case4/P_up", settings.grc_rate, settings=used,
              note="the GRC rising rate used", basis="input")
    out.value("S6.4.1.3/case4/P_down", -settings.grc_rate, settings=used,
              note="the GRC falling rate used", basis="input")
    out.value("S6.4.1.3/case4/N1", settings.gdb["N1"], settings=used,
              basis="input")
    out.value("S6.4.1.3/case4/N2", settings.gdb["N2"], settings=used,
              basis="input")
    box = THESIS_BOXES["newengland"]
    for k, (lo, hi) in box.items():
        out.value(f"S6.4.1.3/case4/box/{k}/lo", lo, note="numeric.worst_case.THESIS_BOXES",
                  basis="input")
        out.value(f"S6.4.1.3/case4/box/{k}/hi", hi, note="numeric.worst_case.THESIS_BOXES",
                  basis="input")


def _appendix(out: StudyOutput) -> None:
    data = appendix_c()
    f = network_facts(data)
    out.value("SC/buses", f["buses"], note="rows of Table C.1")
    out.value("SC/generators", f["generators"], note="buses of Table C.1 with P_G > 0")
    out.value("SC/load-buses", f["non_generator_buses"],
              note=f"non-generator buses of Table C.1 ({f['loaded_buses']} of them carry a "
                   "nonzero P_D)")
    out.value("SC/lines", f["lines"], note="rows of Table C.2")
    out.value("SC/base-kV", sorted({r[10] for r in data["bus"]})[0]
              if len({r[10] for r in data["bus"]}) == 1 else None,
              note="Base kV column of Table C.1 (one value for every bus)")
    for tid, key, title in (("Table C.1", "bus", "Bus data for the 39-bus New England Power "
                             "System (in p.u.)"),
                            ("Table C.2", "line", "Transmission line data for the 39-bus New "
                             "England Power System (in p.u.)")):
        hdr = data[f"{key}_header"]
        rows = [[str(v) if isinstance(v, int) else v for v in r] for r in data[key]]
        out.table(tid, title, hdr, rows,
                  notes=f"reports/data/appendix_c/{key}_data.csv, transcribed from the thesis.")
        out.artifact(tid, "rendered-input")
    iso = ", ".join(str(b) for b in f["outside_main_component"]) or "none"
    out.section(
        "Appendix C as printed",
        content.p(
        "Tables C.1 and C.2 (at 100 MVA) as transcribed: "
        f"{f['buses']} buses, {f['generators']} generator buses "
        f"({', '.join(map(str, f['generator_buses']))}), {f['non_generator_buses']} other "
        f"buses of which {f['loaded_buses']} carry load, {f['lines']} lines "
        f"({f['transformers']} with a transformer tap). The text says 46 transmission lines: "
        f"Table C.2 prints {f['lines']}. As printed the network has {f['components']} "
        f"connected components; buses outside the main one: {iso}. Total "
        f"P_G = {f['P_G_total']:.4f} p.u., total P_D = {f['P_D_total']:.4f} p.u. The tie "
        "lines the text names (bus 1-39 and bus 3-4) are "
        f"{'present' if f['tie_1_39'] and f['tie_3_4'] else 'not both present'} in Table "
        "C.2 (its bus numbering puts the generators at buses 1-10). The 3-area study does "
        "not use these tables: it uses the reduced model (6.33) with Table 6.7 (ERRATA)."))


def _worst_and_gains(out: StudyOutput, settings: Settings) -> None:
    settings = Settings.of(settings)
    s = Settings.of(settings)
    res = _design(float(s["g3_H_max"]), tuple(s["design_q"]), s["design_rule"],
                  int(s["infer_starts"]))
    wcp, wc, d = res["wc_printed"], res["wc"], res["design"]
    st_g3 = settings.pick("g3_H_max")
    g3_cells = []
    for k in range(4):
        corr = wc.g3[k] if abs(wc.g3[k] - wcp.g3[k]) > 1e-12 else None
        note = ("g3 (constant term first) over the printed box H in [26, 34]"
                + ("" if corr is None else f"; with H <= {s['g3_H_max']:g}: {corr:.6g}"))
        g3_cells.append(out.value(f"S6.4.1.3/G3/c{k}", wcp.g3[k], corrected=corr,
                                  settings=st_g3, note=note))
    out.table("S6.4.1.3 worst case", "Worst-case polynomial G3 (constant term first)",
              ["Box", "c0", "c1", "c2", "c3", "robustly stable"],
              [["printed box (H in [26, 34])", *g3_cells,
                str(wcp.robustly_stable)],
               [f"H in [26, {s['g3_H_max']:g}]", *[{"value": v} for v in wc.g3],
                str(wc.robustly_stable)]],
              notes="numeric.worst_case.worst_case('newengland'); lower/upper bounds "
                    f"{[round(v, 6) for v in wc.lower]} / {[round(v, 6) for v in wc.upper]}.")
    st_d = settings.pick("g3_H_max", "design_q", "design_rule")
    for name, v in zip(("Kp", "Ki", "Kd"), (d.Kp, d.Ki, d.Kd), strict=True):
        out.value(f"S6.4.1.3/gains/{name}", v, settings=st_d,
                  note="QRAWCP (numeric.lfc_design.qrawcp_lfc) on the worst-case G3 with "
                       "Q = I, R = 1; the printed gains follow from no Q >= 0 (exact inverse)")
    inf = res["infer"]
    rows = []
    found = []
    for plant, by_rule in res["inverse"].items():
        for rule, cands in by_rule.items():
            for c in cands:
                fwd = "-"
                if c["Q"] is not None and rule == "kn":
                    g = kn_gains(*res["plants"][plant], c["Q"])
                    fwd = ", ".join(f"{v:.5g}" for v in g)
                    found.append((plant, c["Q"], g))
                rows.append([plant, rule, {"value": c["L"]}, str(c["hurwitz"]),
                             *[{"value": q} for q in c["q"]],
                             "yes" if c["diagonal_q_exists"] else "no",
                             "yes" if c["kalman_ok"] else "no", fwd])
    out.table("S6.4.1.3 inverse", "Which Q gives the printed gains (4.3644, 1.1676, 1.6518)? "
              "Exact inverse (lqr_inverse)",
              ["Plant", "Rule", "L", "c(s) Hurwitz", "q1", "q2", "q3", "diagonal Q >= 0",
               "some Q >= 0 (Kalman)", "kn gains with Q = h h^T"], rows,
              notes="For each real added pole L the LQR polynomial c(s) is fixed by the gains; "
                    "q_i are the coefficients of |c(jw)|^2 - |a(jw)|^2 (diagonal Q is unique); "
                    "where that polynomial is >= 0 a rank-one Q = h h^T (its spectral factor) "
                    "exists, and the last column recomputes the gains from it (numeric.lqr). "
                    f"Numeric search over diagonal Q (numeric.infer_weights, rule "
                    f"{s['design_rule']}, worst-case G3): {inf.message}")
    if found:
        plant, Q, g = found[0]
        h = np.sqrt(np.diag(Q))
        out.section("Case 4 gains: where they come from",
                    content.p(
                        "No diagonal Q and no Q at all reproduces the printed gains on the "
                        f"worst-case G3 (the text's plant). On the plant {plant} the rule-kn "
                        "design with the rank-one weight Q = h h", content.sup("T"),
                        f", |h| = ({', '.join(f'{v:.5g}' for v in h)}) gives Kp, Ki, Kd = "
                        f"{', '.join(f'{v:.5g}' for v in g)}: the printed gains are a QRAWCP "
                        "design of the nominal area-1 plant with a non-diagonal Q (not "
                        "unique), as the single-area gains are of the nominal plant (ERRATA)."))
    exists = any(c["kalman_ok"] for plant, by in res["inverse"].items()
                 if plant.startswith("worst-case") for cs in by.values() for c in cs)
    out.value("S6.4.1.3/gains/from-worst-case-G3", "true" if exists else "false",
              settings=settings.pick("g3_H_max"),
              note="some Q >= 0 (rule kn or full) makes the printed gains a QRAWCP design of "
                   "the worst-case G3 (either box): exact inverse lqr_inverse")


def _case4(out: StudyOutput, settings: Settings) -> None:
    sim = simulate_case4(settings)
    t = sim["t"]
    nl, lin = sim["nonlinear"], sim["linear"]
    used = settings.pick("horizon", "dt", "derivative", "ties", "grc_rate", "gdb", "limits")
    for k, (amp, tl) in enumerate(zip(nl.settings["load"], nl.settings["t_load"],
                                      strict=True)):
        out.value(f"S6.4.1.3/case4/load/area{k + 1}", amp, note="load step simulated",
                  basis="input")
        out.value(f"S6.4.1.3/case4/t_load/area{k + 1}", tl, note="time of the load step "
                  "simulated", basis="input")
    inl = _idx(t, nl.df[0])
    ilin = _idx(t, lin.df[0])
    rows = []
    for a in range(3):
        cells = [f"Area {a + 1}", "Proposed (GRC + GDB)"]
        for q in INDICES:
            cid = f"T6.8/area{a + 1}/proposed/{q}"
            out.value(cid, float(inl[q][a]), settings=used,
                      note="printed gains, Δf in p.u., GRC + describing-function GDB")
            cells.append({"claim": cid})
        rows.append(cells)
        rows.append([f"Area {a + 1}", "Proposed (linear)",
                     *[{"value": float(ilin[q][a])} for q in INDICES]])
        cells = [f"Area {a + 1}", "IMC PID [61]"]
        for q in INDICES:
            cid = f"T6.8/area{a + 1}/IMC/{q}"
            out.value(cid, None, note="the IMC PID of [61] is not given (gains nor tuning "
                                      "data): not regenerated")
            cells.append({"claim": cid})
        rows.append(cells)
    out.table("Table 6.8", "Performance indices for Case 4 New England 39 bus power system",
              ["Area", "Method", *INDICES], rows,
              notes="ISE, ITSE x 1e-6 and IAE, ITAE x 1e-4 as printed (the claims carry the "
                    "scale); value cells are raw. Tie-line coefficients assumed (settings).")
    out.artifact("Table 6.8", "regenerated")
    panels = []
    letters = iter("abcd")
    for tag, r in (("with GRC and GDB", nl), ("linear (no GRC/GDB)", lin)):
        panels.append(panel(f"({next(letters)}) Δf, {tag}", "t (s)", "Δf (p.u.)",
                            [series(t, r.df[0, a], f"Δf{a + 1}", None) for a in range(3)]))
        panels.append(panel(f"({next(letters)}) ΔP_tie, {tag}", "t (s)", "ΔP_tie (p.u.)",
                            [series(t, r.ptie[0, a], f"ΔPtie{a + 1}", None) for a in range(3)]))
    out.figure("Figure 6.14", "Time response of Case 4 New England 39 Bus system Δf and tie-line "
               "power ΔP_tie", panels, layout=[2, 2],
               note="Printed gains in all areas; loads 0.038, 0.064, 0.043 p.u. at 1, 50, 80 s; "
                    "tie-line coefficients assumed (settings).")
    out.artifact("Figure 6.14", "regenerated")
