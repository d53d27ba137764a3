"""Rewrite the diagnoses of the rounding-sensitive raw-law tables (5.12, 5.17) from the studies'
own ensembles (issue 11 item 7), so that a diagnosis says where the printed value lies against
the ensemble the build computes.  Run after a change of the adaptive simulator:

    .venv/bin/python scripts/ensemble_diagnoses.py [--check]

``--check`` only reports the claims whose diagnosis would change (exit 1 if any).  The tests
``tests/test_ch5_adaptive.py::test_claims_diagnoses_agree_with_the_study_ensemble`` and
``tests/test_ch5_modified.py::test_t517_diagnoses_agree_with_the_ensemble`` check the result.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from numeric import ensemble  # noqa: E402
from reports.claims import load_file  # noqa: E402
from reports.studies import ch5_adaptive as ad  # noqa: E402
from reports.studies import ch5_modified as mo  # noqa: E402

CLAIMS = ROOT / "reports" / "claims" / "ch5.toml"

T512_HEAD = (
    "The raw adaptive law ((5.160)-(5.161) = the ratio-of-rates rule, alpha = 1, w1 = w2 = 1 at "
    "start, 1 ms updates) is rounding-sensitive on the exact linear CIPS: moving theta(0) by "
    "1e-12 rad (or changing the noise seed) changes whether a run diverges and moves the index "
    "of a bounded run by up to orders of magnitude, so no single run is the law's value. The "
    "cell is a statistic over the study's ensemble (setting 'ensemble'; the note gives how many "
    "of its runs diverge and the range [min, max] and median of the index over the bounded "
    "runs; regenerated value: the median). ")
T517_HEAD = (
    "Table 5.17 (existing logic [2]) regenerated as the raw ratio-of-rates law of 5.5.2 with "
    "alpha = 1 (5.5.2.4), unguarded, same plant, candidates and cases as Table 5.16. The law is "
    "rounding-sensitive (a 1e-12 rad change of theta(0), or the batch a run is computed in, "
    "changes its fate and its index), so the cell is a statistic over the study's ensemble "
    "(setting 'ensemble'; the note gives how many of its runs diverge and the range [min, max] "
    "and median of the index over the bounded runs; regenerated value: the median). ")
NONE_DIVERGE = ("In this case no run of the ensemble diverges, but the index of its bounded runs "
                "spreads (range in the note). ")
SOME_DIVERGE = "In this case both fates occur: some runs of the ensemble diverge. "
INSIDE = ("The printed value lies inside the range of the bounded runs: it can come from the "
          "printed law, as one realisation among them, but a rounding-sensitive run does not "
          "fix its digits")
INSIDE_512 = INSIDE + (", and the candidates' own indices already differ from the print for "
                       "unstated simulation settings (Tables 5.13/5.14).")
INSIDE_517 = INSIDE + " (unprinted settings, noise generator)."
OUTSIDE_512 = ("The printed value lies outside ({side}) the range of the bounded runs: no run "
               "of the ensemble gives it. The candidates' own indices already differ from the "
               "print for unstated simulation settings (Tables 5.13/5.14: the 5.5.2 setup is not "
               "recovered), so the law's runs on this setup need not bracket it.")
OUTSIDE_517 = ("The printed value lies outside ({side}) the range of the bounded runs: no run "
               "of the ensemble gives it (the 5.5.3 setup is not fully printed: Table 5.16's "
               "modified-policy cells differ from the print as well).")
ALL_512 = ("Every run of the ensemble diverges in this case (the division by di/dt gives "
           "unbounded updates at its zero crossings and the weights leave the stabilising set): "
           "the index is unbounded across the ensemble, and the printed finite value does not "
           "come from the printed law on this model with these settings. A weight-guarded run "
           "is shown beside it.")
ALL_517 = ("Every run of the ensemble diverges in this case (x or theta non-finite or beyond "
           f"{mo.UNBOUNDED:g}): the index is unbounded across the ensemble, and the printed finite "
           "value does not come from the law on this plant with these settings.")
TAIL_512 = {"dist": " The noise stream cannot be matched (MATLAB seed 23341): the ensemble runs "
                    "over numpy seeds.",
            "gain0.5": " The time profile of the input gain is not printed (constant from t = 0 "
                       "used).",
            "gain2": " The time profile of the input gain is not printed (constant from t = 0 "
                     "used)."}


def diagnosis(table: str, case: str, st: dict, printed: float) -> str:
    v = ensemble.verdict(st, printed)
    head = T512_HEAD if table == "T5.12" else T517_HEAD
    if v != "all diverge":
        head += NONE_DIVERGE if st["diverged"] == 0 else SOME_DIVERGE
    if v == "all diverge":
        body = ALL_512 if table == "T5.12" else ALL_517
    elif v == "inside":
        body = INSIDE_512 if table == "T5.12" else INSIDE_517
    else:
        body = (OUTSIDE_512 if table == "T5.12" else OUTSIDE_517).format(side=v)
    return head + body + (TAIL_512.get(case, "") if table == "T5.12" else "")


def expected() -> dict[str, str]:
    """claim id -> the diagnosis its study's ensemble gives."""
    every = {c.id: c for c in load_file(CLAIMS, chapter="ch5")}
    out = {}
    s = {k: dict(v) for k, v in ad.SETTINGS.items()}
    ens = ad.run_ensemble(s)
    for cid, c in every.items():
        if cid.startswith("T5.12/"):
            _t, case, sig, q = cid.split("/")
            out[cid] = diagnosis("T5.12", case, ad.ensemble_stats(ens[("proposed", case)], sig, q),
                                 c.value)
    R = mo.runs({k: dict(v) for k, v in mo.SETTINGS.items()})
    for cid, c in every.items():
        if cid.startswith("T5.17/"):
            _t, case, sig, q = cid.split("/")
            out[cid] = diagnosis("T5.17", case, mo.ensemble_cell(R["ensemble"][case], sig, q),
                                 c.value)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    want = expected()
    text = CLAIMS.read_text(encoding="utf-8")
    changed = []

    def repl(m):
        cid = m.group(1)
        if cid not in want:
            return m.group(0)
        if m.group(3) != want[cid]:
            changed.append(cid)
        return m.group(0)[:m.start(3) - m.start(0)] + want[cid] + '"""'

    pat = re.compile(r'id = "([^"]+)"\n(?:(?!\[\[claim\]\])[^\n]*\n)*?(diagnosis = """)(.*?)"""',
                     re.S)
    new = pat.sub(repl, text)
    print(f"{len(changed)} diagnoses {'would change' if a.check else 'changed'}: "
          + ", ".join(changed))
    if not a.check:
        CLAIMS.write_text(new, encoding="utf-8")
    return 1 if (a.check and changed) else 0


if __name__ == "__main__":
    raise SystemExit(main())
