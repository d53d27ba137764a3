"""derive/inputs.py: the thesis input tables stored once (derive/data/inputs.toml)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import sympy

from derive import cips_mass, inputs
from derive.errors import InputError
from numeric import cips
from reports import cips_loops

ROOT = Path(__file__).resolve().parents[1]


def test_tables_are_exact_strings_and_copies():
    t = inputs.table("table_5_1")
    assert t["caption"].startswith("Table 5.1")
    assert t["values"]["Mc"] == "2.4" and t["values"]["g"] == "9.8"  # as printed
    t["values"]["Mc"] = "99"
    assert inputs.values("table_5_1")["Mc"] == "2.4"  # the caller got a copy
    with pytest.raises(InputError, match="no thesis input table 'nope'"):
        inputs.table("nope")


def test_every_use_reads_the_one_copy():
    printed = inputs.values("table_5_1")
    assert cips.TABLE_5_1 == {k: float(v) for k, v in printed.items()}
    assert all(cips_mass.NOMINAL[k] == sympy.Rational(printed[k]) for k in ("Mc", "m", "l", "J"))
    assert cips_mass.NOMINAL["g"] == sympy.Rational("9.81")  # the recorded deviation (ERRATA)
    assert cips_mass.GAINS_LQR == tuple(inputs.values("gains_5_17"))
    assert cips_loops.GAINS["SBL"] == tuple(float(v) for v in inputs.values("gains_5_18"))


def test_the_printed_designs_are_not_typed_again_in_code():
    """A literal run of three printed gains of (5.17) or (5.18) in a source file is a second
    copy of the datum."""
    runs = []
    for name in ("gains_5_17", "gains_5_18"):
        v = inputs.values(name)
        runs += [", ".join(v[i:i + 3]) for i in range(len(v) - 2)]
    pattern = re.compile("|".join(re.escape(r).replace(r",\ ", r"\.?0*,\s*") for r in runs))
    found = []
    for top in ("derive", "numeric", "reports", "gui"):
        for path in (ROOT / top).rglob("*.py"):
            if pattern.search(path.read_text(encoding="utf-8")):
                found.append(str(path.relative_to(ROOT)))
    assert not found, found


def test_the_lfc_data_are_read_from_the_one_copy():
    from numeric import lfc
    from numeric.worst_case import THESIS_NOMINAL

    case1 = {k: float(v) for k, v in inputs.values("lfc_case_1").items()}
    a = lfc.nominal("nonreheat")
    assert {k: getattr(a, k) for k in case1} == case1 == dict(THESIS_NOMINAL["nonreheat"])
    assert lfc.nominal("reheat").T_R == float(inputs.values("lfc_reheat_centre")["T_R"])
    rows = inputs.values("table_6_7")
    ne = lfc.nominal("newengland")
    assert [[ar.H, ar.D, ar.T_G, ar.T_T] for ar in ne.areas] == [
        [float(v) for v in row] for row in rows.values()]
    assert all(ar.R == float(inputs.values("lfc_case_4")["R"]) for ar in ne.areas)
    assert THESIS_NOMINAL["newengland"]["H"] == float(rows["G3"][0])


def test_the_lfc_case_1_is_not_typed_again_in_code():
    pattern = re.compile(r'K_P=120|"K_P":\s*120')  # code, not the docstrings' 'K_P = 120'
    found = [str(p.relative_to(ROOT)) for top in ("derive", "numeric", "reports", "gui")
             for p in (ROOT / top).rglob("*.py") if pattern.search(p.read_text("utf-8"))]
    assert not found, found
