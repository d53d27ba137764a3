"""Section 5.3 (and Appendix A) regenerated: the CIPS model.

1. **Table 5.1**: the parameters as the models use them (rendered input; ERRATA: g = 9.81
   reproduces the printed coefficients although the table prints 9.8).
2. **Printed vs derived**: every printed model equation (5.1)-(5.16) and (A.1)-(A.11) beside the
   one derived by Lagrange's equations and the linearisation (:mod:`derive.models.cips`,
   :func:`~derive.models.cips.compare_printed`, decided symbolically), with the verdict.
3. **The coefficients** b1, b2, a2 of both coefficient sets (exact, approximated) at Table 5.1
   with the actuator gain ka = 15 (regenerated values; the thesis prints no numbers for
   (5.8)-(5.13) except ``m^2 l^2 = 0.0085``).
"""

from __future__ import annotations

import sympy as sp

from reports import content
from reports.study import Settings, StudyOutput, setting, study

CHAPTER = "ch5"

#: Table 5.1: symbol -> (parameter, key of numeric.cips.TABLE_5_1 (the values as printed), unit).
TABLE_5_1 = {
    "Mc": ("Cart mass", "Mc", "kg"),
    "m": ("Mass of pendulum", "m", "kg"),
    "l": ("Length of pendulum", "l", "m"),
    "g": ("Gravitational constant", "g", "m/s^2"),
    "F": ("Applied force to cart (+-)", "F_max", "N"),
    "b": ("Cart friction", "b", "Ns/m"),
    "J": ("Moment of inertia", "J", "kgm^2"),
    "d": ("Damping coefficient", "d", "Nms/rad"),
}

SETTINGS = {
    "g": setting(9.81, "ERRATA: g = 9.81 reproduces the printed coefficients of Chapter 5 "
                 "(Table 5.1 prints 9.8)"),
    "ka": setting(15.0, "5.4.1 / [1]: 'the actuator DC motor gain is considered to be 15'; it "
                  "multiplies b1 and b2 (ERRATA)"),
}

def _eq_key(eq: str) -> tuple:
    """Natural order of equation labels: (5.2) < (5.10) < (5.147) < (A.1) < (A.10)."""
    head, _, rest = eq.partition(" ")
    chapter, _, number = head.partition(".")
    num = int(number) if number.isdigit() else 10**6
    return (chapter.isalpha(), chapter, num, rest)


def _formula(row: dict, side: str):
    """A cell of the comparison table: the formula in full (LaTeX and its plain text), or the
    text where that side is not a formula ("residual on the derived motion")."""
    tex = row.get(f"{side}_latex")
    text = " ".join(str(row[side]).split())
    return text if tex is None else content.math(tex=tex, text=text)


@study("ch5", "model", title="5.3 Mathematical modelling of CIPS (and Appendix A)",
       settings=SETTINGS)
def cips_model(settings: Settings) -> StudyOutput:
    from derive.models import cips
    from numeric.cips import TABLE_5_1 as PRINTED

    out = StudyOutput()
    g = float(settings.g)
    ka = float(settings.ka)

    # ---- Table 5.1: echoed from the parameters the models use (numeric.cips.table_5_1) -------
    from numeric.cips import table_5_1

    params = table_5_1(g=g, ka=ka)
    used = {k: float(getattr(params, key)) if hasattr(params, key) else float(PRINTED[key])
            for k, (_d, key, _u) in TABLE_5_1.items()}
    cells = {k: out.value(f"T5.1/{k}", used[k], settings=settings.pick("g") if k == "g" else None,
                          basis="input",
                          note="input data (the value the models use)" if hasattr(params, key)
                          else "not used by the models (rendered as printed)")
             for k, (_d, key, _u) in TABLE_5_1.items()}
    out.table(
        "Table 5.1", "Parameters of the CIPS", ["Symbol", "Parameter", "Value", "Unit"],
        [[k, desc, cells[k], unit] for k, (desc, _v, unit) in TABLE_5_1.items()],
        notes="Input data; the models use g = 9.81 (ERRATA) and the actuator gain ka = 15 "
              "(F = ka u). b and d enter only the nonlinear model (the thesis neglects them "
              "from (5.5) on).",
    )
    out.artifact("Table 5.1", "rendered-input", "parameter table (input data)")

    # ---- (5.7): the neglected m^2 l^2 ---------------------------------------------------------
    m, l_, J = used["m"], used["l"], used["J"]
    out.value("Eq5.7/m2l2", m * m * l_ * l_, note="m^2 l^2 at Table 5.1")

    # ---- printed vs derived -------------------------------------------------------------------
    rows = []
    verdicts = {"correct": 0, "wrong": 0}
    for r in sorted(cips.compare_printed(), key=lambda r: _eq_key(r["eq"])):
        ok = bool(r["correct"])
        verdicts["correct" if ok else "wrong"] += 1
        rows.append([f"({r['eq']})", "correct" if ok else "WRONG", r.get("convention", ""),
                     _formula(r, "printed"), _formula(r, "derived"),
                     "0" if ok else _formula(r, "difference"), " ".join(r.get("note", "").split())])
    out.table(
        "S5.3 printed vs derived", "Printed model equations (5.1)-(5.16), (5.147)-(5.150), "
        "(5.170), (A.1)-(A.11) vs derived (SymPy)",
        ["eq", "verdict", "angle convention", "printed", "derived", "printed - derived",
         "note"], rows,
        notes=f"{verdicts['correct']} correct, {verdicts['wrong']} wrong; decided symbolically "
              "by derive.models.cips.compare_printed (exact zero test of printed - derived; "
              "relations must hold on the derived equations of motion).",
    )

    # ---- the coefficient sets at Table 5.1 ----------------------------------------------------
    S = cips.symbols()
    sub = {S.Mc: sp.Rational(str(used["Mc"])), S.m: sp.Rational(str(m)),
           S.l: sp.Rational(str(l_)), S.J: sp.Rational(str(J)), S.g: sp.Rational(str(g)),
           S.ka: sp.Rational(str(ka))}
    crow = []
    formulas = []
    for set_ in cips.SETS:
        c = cips.coefficients(set_, "u")
        named = cips.named_coefficients(set_, "u")
        crow.append([set_] + [{"value": float(c[k].xreplace(sub))} for k in ("b1", "b2", "a2")])
        formulas.append([f"{set_}: "] + [part for k in ("b1", "b2", "a2") for part in (
            ", " if k != "b1" else "", content.equation(k, named[k], lhs_tex=f"{k[0]}_{k[1]}"))])
    out.table(
        "S5.3 coefficients", "Plant coefficients at Table 5.1 (g = 9.81, ka = 15)",
        ["set", "b1", "b2", "a2"], crow,
        notes="P1 = b1/s^2, P2 = b2/(s^2 - a2) (thesis angle); exact: the reduced coefficients "
              "of the full linearisation, approximated: m^2 l^2 neglected ((5.7)-(5.12)).",
    )
    out.section(
        "5.3 Coefficient sets (derived by SymPy)",
        content.ul(*formulas),
        content.p("The full exact transfer functions (5.5)-(5.6) keep the zero of x/F at s^2 = "
                  "m g l/sigma; the approximated set cancels it against the pendulum pole "
                  "(m^2 l^2 = 0.0085 neglected)."),
    )
    return out
