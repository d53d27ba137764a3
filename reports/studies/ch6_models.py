"""Section 6.3 regenerated: the LFC models (6.1)-(6.7), (6.13)-(6.15), Table 6.1 and the
worst-case plant selection of 6.3.3 (used in 6.4.1.2).

1. **Table 6.1** (nomenclature) rendered with the values the studies use
   (:func:`numeric.lfc.nominal`); the Case 1 data printed in 6.4.1.1 are claims.
2. **Model equations**: each printed equation beside the one derived from the block diagram,
   :func:`derive.models.lfc.compare_printed` (symbolic, exact zero test).
3. **Worst-case selection** (6.8)-(6.12), Theorem 6.1 (:func:`numeric.worst_case.worst_case`):
   the characteristic polynomial of the droop-closed plant divided by R, each coefficient
   bounded over the printed parameter box, g3 = δ^{+-}; the Kharitonov polynomials and their
   Hurwitz verdicts.  The printed non-reheat G3 regenerates; the reheat one is compared both
   with the true reheat plant and with (6.4) as printed (``c T_R + 1``).
"""

from __future__ import annotations

from derive.models import lfc as dlfc
from numeric import lfc
from numeric import worst_case as nwc
from reports import content
from reports.study import StudyOutput, setting, study

CHAPTER = "ch6"

#: Table 6.1 rows: symbol, meaning as printed, unit, key of numeric.lfc.AreaParams (or None).
TABLE_6_1 = (
    ("Δf", "Incremental frequency deviation", "Hz", None),
    ("ΔP_d", "Load disturbance", "p.u. MW", None),
    ("f", "Reference load frequency input", "", None),
    ("u", "Control signal", "", None),
    ("K_P", "Electric system gain", "Hz/p.u. MW", "K_P"),
    ("T_P", "Electric system time constant", "s", "T_P"),
    ("K_G", "Governor gain constant", "", None),
    ("T_G", "Governor time constant", "s", "T_G"),
    ("K_T", "Turbine gain constant", "", None),
    ("T_T", "Turbine time constant", "s", "T_T"),
    ("R", "Speed regulation due to governor action", "Hz/p.u. MW", "R"),
    ("ΔP_G", "Incremental change in generator output", "p.u. MW", None),
    ("ΔX_G", "Incremental change in governor valve position", "", None),
)

#: Case 1 data of 6.4.1.1 (from [208]); K_G = K_T = 1 are built into the models.
CASE1 = ("K_P", "T_P", "K_T", "T_T", "K_G", "T_G", "R")

BOX_CASES = {"case1": "nonreheat", "case2": "reheat"}

SETTINGS = {
    "reheat_g3_form": setting(
        "true (c T_R s + 1)", "(6.3)/(6.4) print c T_R + 1 (ERRATA); the regenerated G3 uses the "
                              "true reheat turbine; the as-printed form is the 'corrected' "
                              "column's counterpart, shown in the table"),
}


def _poly(c, var="s") -> str:
    terms = []
    for k, v in enumerate(c):
        terms.append(f"{v:.6g}" + ("" if k == 0 else f" {var}" if k == 1 else f" {var}^{k}"))
    return " + ".join(terms)


@study(CHAPTER, "models", title="6.3 Mathematical modelling of LFC", settings=SETTINGS)
def models_study(settings):
    out = StudyOutput()
    p = lfc.nominal("nonreheat")

    # ---- Table 6.1 and the Case 1 data -------------------------------------------------------
    rows = []
    for sym, meaning, unit, key in TABLE_6_1:
        val = getattr(p, key) if key else (1.0 if sym in ("K_G", "K_T") else "")
        rows.append([sym, meaning, unit, {"value": val} if val != "" else "—"])
    out.table("Table 6.1", "Nomenclature of LFC (with the Case 1 values used)",
              ["Symbol", "Meaning", "Unit", "Case 1 value"], rows,
              notes="Values from 6.4.1.1 Case 1 ([208]); K_G = K_T = 1 are built into the models.")
    out.artifact("Table 6.1", "rendered-input", "nomenclature; values of 6.4.1.1 Case 1")
    # echoed from the model: K_P, T_P, T_G, T_T, R from the parameters the simulations use;
    # K_G, K_T (no parameter of the model) as the static gains of its governor and turbine
    S = dlfc.symbols()
    static = {"K_G": dlfc.governor(S).subs(S.s, 0), "K_T": dlfc.turbine(False, S).subs(S.s, 0)}
    for key in CASE1:
        v = float(static[key]) if key in static else getattr(p, key)
        out.value(f"S6.4.1.1/case1/{key}", v, basis="input",
                  note="static gain of the model's block 1/(1 + s T) (derive.models.lfc)"
                  if key in static else "numeric.lfc.nominal('nonreheat')")

    # ---- model equations ------------------------------------------------------------------------
    eq = dlfc.compare_printed()
    out.table("Model equations", "Printed vs derived model equations (symbolic)",
              ["Equation", "Printed", "Derived", "Equal", "Note"],
              [[r["equation"], content.math(tex=r["printed_latex"], text=r["printed"]),
                content.math(tex=r["derived_latex"], text=r["derived"]),
                "—" if r["equal"] is None else "yes" if r["equal"] else "NO", r["note"]]
               for r in eq],
              notes="derive.models.lfc.compare_printed(): exact symbolic zero test of printed - "
                    "derived ((6.14) through its transfer function).")

    _note_2(out, p)

    # ---- worst-case selection (6.3.3, used in 6.4.1.2) -----------------------------------------
    wrows, krows = [], []
    for case, model in BOX_CASES.items():
        w = nwc.worst_case(model)
        nom = nwc.THESIS_NOMINAL[model]
        # the printed boxes are +-50 % of the nominal values: regenerated as 0.5x and 1.5x
        for name in nwc.thesis_box(model):
            out.value(f"S6.4.1.2/{case}/box/{name}/lo", 0.5 * nom[name])
            out.value(f"S6.4.1.2/{case}/box/{name}/hi", 1.5 * nom[name])
        wp = nwc.worst_case(model, printed=True) if model == "reheat" else None
        for k, v in enumerate(w.g3):
            out.value(f"S6.4.1.2/{case}/G3/s{k}", v,
                      settings=settings.pick("reheat_g3_form")
                      if model == "reheat" else {},
                      note="" if wp is None else f"with (6.4) as printed: {wp.g3[k]:.6g}")
        wrows.append([f"6.4.1.2 {case} ({model})", _poly(w.lower), _poly(w.upper),
                      _poly(w.g3), "Hurwitz" if w.hurwitz["g3"] else "NOT Hurwitz",
                      "yes" if w.robustly_stable else "no"])
        if wp is not None:
            wrows.append([f"6.4.1.2 {case} ({model}, (6.4) as printed)", _poly(wp.lower),
                          _poly(wp.upper), _poly(wp.g3),
                          "Hurwitz" if wp.hurwitz["g3"] else "NOT Hurwitz",
                          "yes" if wp.robustly_stable else "no"])
        for kname, poly in w.kharitonov.items():
            krows.append([f"{case} ({model})", kname, _poly(poly),
                          "Hurwitz" if w.hurwitz[kname] else "not Hurwitz"])
    out.table("Worst-case G3", "Coefficient bounds over the printed box and g3 (constant term "
              "first)", ["Case", "lower", "upper", "g3 = δ^{+-}", "g3", "robustly stable box"],
              wrows, notes="numeric.worst_case: characteristic polynomial divided by R; every "
                           "coefficient monotone in the parameters, bounded at vertices (exact).")
    out.table("Kharitonov polynomials", "The four Kharitonov polynomials (6.9)-(6.12) of the "
              "coefficient box", ["Case", "polynomial", "coefficients (constant first)",
                                  "verdict"], krows)
    out.section("Worst-case selection", content.p(
        "Theorem 6.1 (degree 3): g3 alone decides robust stability of the interval "
        "polynomial. For the printed box the non-reheat g3 is not Hurwitz, so the coefficient "
        "box is not robustly stable (the box over-bounds the physical family: "
        "numeric.worst_case.sample_coefficients gives plants actually in it)."))
    return out


#: Note 2's derived intervals: name -> (function of AreaParams, printed lo, printed hi).
NOTE_2 = {
    "inv_Tt": (lambda a: 1.0 / a.T_T, 2.564, 4.762),
    "inv_Tg": (lambda a: 1.0 / a.T_G, 9.615, 17.857),
    "inv_RTg": (lambda a: 1.0 / (a.R * a.T_G), 3.081, 10.639),
    "Kp_over_Tp": (lambda a: a.K_P / a.T_P, 4.0, 12.0),
    "inv_Tp": (lambda a: 1.0 / a.T_P, 0.033, 0.1),
}


def note_2_interval(f, p, frac: float, together: tuple[str, ...] | None = None) -> tuple:
    """Bounds of ``f(params)`` over the box ``(1 +- frac) x nominal`` of every parameter
    (vertices: each f is monotone in each parameter); ``together``: only these parameters vary."""
    import itertools

    names = together or ("K_P", "T_P", "T_G", "T_T", "R")
    vals = []
    for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
        q = p.replace(**{n: getattr(p, n) * (1.0 + s * frac) for n, s in zip(names, signs,
                                                                               strict=True)})
        vals.append(f(q))
    return min(vals), max(vals)


def _note_2(out: StudyOutput, p) -> None:
    """Note 2 (after Table 6.7): the intervals of 1/T_t, 1/T_g, 1/(R T_g), K_p/T_p, 1/T_p
    "for -50 % / +50 %".  Regenerated over the stated +-50 % box; the readings that do give the
    printed bounds are searched (a common +-x %, or K_p held nominal) and named in the note."""
    rows = []
    for name, (f, plo, phi) in NOTE_2.items():
        lo, hi = note_2_interval(f, p, 0.5)
        alt = []
        for frac in (0.3, 0.5):
            for together in (None, ("T_P",)):
                a, b = note_2_interval(f, p, frac, together)
                if abs(a - plo) <= 5e-3 * abs(plo) + 1e-3 and abs(b - phi) <= 5e-3 * abs(phi):
                    alt.append(f"+-{frac:.0%} of "
                               f"{'every parameter' if together is None else 'T_P only'}")
        reading = ("the printed bounds follow from " + " or ".join(alt)) if alt else \
            "no +-30 %/+-50 % reading tried gives the printed bounds"
        for end, v in (("lo", lo), ("hi", hi)):
            out.value(f"S6.4.1.2/note2/{name}/{end}", v, note=reading)
        rows.append([name, f"[{plo:g}, {phi:g}]", f"[{lo:.4g}, {hi:.4g}]", reading])
    out.table("Note 2 intervals", "Note 2: the derived parameter intervals, printed vs the "
              "stated +-50 % box", ["Quantity", "Printed", "+-50 % box", "Reading"], rows,
              notes="Vertices of the box of K_P, T_P, T_G, T_T, R around the Case 1 values.")
