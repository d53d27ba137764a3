"""Section 3.2 regenerated: the QRAWCP formulas, derived by SymPy, beside the printed ones.

Nothing numeric is printed in Section 3.2; the study shows the derived matching formulas for the
orders the chapter uses (n = 2 with K_d chosen, (3.51)-(3.54); n = 4 with the s^3 rule,
(3.62)-(3.63); the generic (3.21)), and the SIMO system (3.40) entry by entry against the print.
"""

from __future__ import annotations

from derive import qrawcp as dq
from derive import simo
from reports import content
from reports.study import Settings, StudyOutput, study

CHAPTER = "ch3"

CASES = (
    (2, "kd", False, "n = 2, K_d chosen: (3.51)-(3.54) corrected"),
    (3, "coefficient", False, "n = 3, exact s^3 match: the generic (3.21)"),
    (4, "s3", False, "n = 4, lambda from s^3: (3.62)-(3.63)"),
    (4, "s3", True, "n = 4, QRAWCP-PI"),
)


def _formula_block(n: int, rule: str, pi: bool, title: str) -> list[dict]:
    m = dq.matching(n, rule, pi)
    in_p = dq.in_terms_of_P(m, staged=True)
    rows = [[name, content.math(m.staged[name]), content.math(in_p[name])]
            for name in ("L", "Kp", "Ki", "Kd") if name in m.staged]
    resid: list = []
    for p, v in m.residual.items():
        resid += [", " if resid else "", f"s^{p}: ", content.math(v)]
    return [
        content.h(title),
        content.p(f"matched powers: {list(m.matched)}; residual on the others: ",
                  *(resid or ["none"])),
        content.table(["gain", ["in c", content.sub("i"), " (LQR closed loop)"], "in P entries"],
                      rows),
    ]


@study("ch3", "formulas", title="3.2 QRAWCP scheme (derived formulas)")
def qrawcp_formulas(settings: Settings) -> StudyOutput:
    out = StudyOutput()
    blocks = [b for case in CASES for b in _formula_block(*case)]
    printed = dq.thesis_3_21()
    blocks += [
        content.h("(3.21) as printed"),
        content.ul(*[content.equation(k, v) for k, v in printed.items()]),
        content.p("With c", content.sub("i"), " = a", content.sub("i"), " + b", content.sub("0"),
                  "k", content.sub("i+1"), " the printed lambda' = -b0 k_n is the exact s^n "
                  "match; it is negative whenever b0 k_n > 0, so the added pole at -lambda' lies "
                  "in the right half plane (ERRATA)."),
    ]
    out.section("Derived QRAWCP matching (SymPy)", *blocks)

    diffs = simo.compare_with_printed()
    rows = [[f"s^{d['power']}", d["column"], content.math(d["printed"]),
             content.math(d["derived"])] for d in diffs]
    out.table(
        "S3.2 (3.40)",
        "SIMO system (3.40): entries where the printed matrix differs from the derivation",
        ["row (power)", "column", "printed", "derived from (3.36)-(3.39)"],
        rows,
        notes=f"{len(diffs)} entries differ; all other entries of the printed (3.40) agree.",
    )
    return out
