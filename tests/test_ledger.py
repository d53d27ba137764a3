"""Ledger statuses, comparison rules, artifact entries and the canonical ledger.json text."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reports.catalogue import parse
from reports.claims import Claim, ClaimsError
from reports.ledger import (
    DOWNSTREAM_DIAGNOSIS,
    STATUSES,
    VERDICTS,
    artifact_entries,
    assess,
    claim_entries,
    document,
    dumps,
    group_status,
    summary,
    verdict,
    within,
)
from reports.study import StudyOutput


def claim(printed=1.0, *, rel=None, abs_=None, scale=1.0, kind="computed", diagnosis="",
          cid="c", settings=None, basis="computed", quantity=None, group="", basis_note=""):
    tol = {}
    if rel is not None:
        tol["rel"] = rel
    if abs_ is not None:
        tol["abs"] = abs_
    return Claim(id=cid, artifact="Table 7.1", printed=printed, tolerance=tol or {"rel": 1e-3},
                 scale=scale, kind=kind, diagnosis=diagnosis, settings=settings or {},
                 chapter="ch7", source="ch7.toml", basis=basis, quantity=quantity, group=group,
                 basis_note=basis_note)


def value(regenerated, **kw):
    out = StudyOutput()
    out.value("c", regenerated, **kw)
    return out.values["c"]


# --- the five statuses ------------------------------------------------------------------------

def test_reproduced_within_relative_tolerance():
    e = assess(claim(0.3361, rel=1e-3), value(0.33625), "ch7/a")
    assert e["status"] == "reproduced" and e["regenerated"] == 0.33625 and e["study"] == "ch7/a"


def test_reproduced_downstream_needs_and_gets_a_diagnosis():
    e = assess(claim(2.0), value(2.0, downstream=True, note="from the printed Kp"), "ch7/a")
    assert e["status"] == "reproduced-downstream"
    assert e["diagnosis"] == "from the printed Kp"
    e = assess(claim(2.0), value(2.0, downstream=True), "ch7/a")
    assert e["diagnosis"] == DOWNSTREAM_DIAGNOSIS
    e = assess(claim(2.0, diagnosis="own words"), value(2.0, downstream=True), "ch7/a")
    assert e["diagnosis"] == "own words"


def test_differs_diagnosed_and_undiagnosed():
    assert assess(claim(1.0, diagnosis="typo"), value(1.5))["status"] == "differs-diagnosed"
    assert assess(claim(1.0), value(1.5))["status"] == "differs-undiagnosed"


def test_not_reproducible_for_hardware_even_with_a_simulated_value():
    e = assess(claim(3.0, kind="hardware", diagnosis="measured"), value(2.0))
    assert e["status"] == "not-reproducible" and e["regenerated"] == 2.0
    e = assess(claim(3.0, kind="not-reproducible", diagnosis="data lost"), None)
    assert e["status"] == "not-reproducible" and e["regenerated"] is None


def test_study_gives_none_needs_a_diagnosis():
    e = assess(claim(1.0, diagnosis="cannot come from a stable loop"), value(None, note="why"))
    assert e["status"] == "not-reproducible"
    e = assess(claim(1.0), value(None, note="why"))
    assert e["status"] == "differs-undiagnosed" and "no diagnosis" in e["note"]
    # a NaN (or None without a reason) is a defect, even when the claim has a diagnosis
    e = assess(claim(1.0, diagnosis="cannot come from a stable loop"), value(float("nan")))
    assert e["status"] == "differs-undiagnosed" and "no note" in e["note"]


def test_missing_claim_is_undiagnosed_with_null_regenerated():
    e = assess(claim(1.0), None)
    assert e["status"] == "differs-undiagnosed"
    assert e["regenerated"] is None and e["study"] is None and e["note"].startswith("missing")


def test_corrected_value_kept_and_requires_diagnosis():
    e = assess(claim(4.0, diagnosis="(3.54) uses a1 for a2"), value(4.0, corrected=5.0))
    assert (e["status"], e["regenerated"], e["corrected"]) == ("reproduced", 4.0, 5.0)
    e = assess(claim(4.0), value(4.0, corrected=5.0))
    assert e["status"] == "differs-undiagnosed" and e["corrected"] == 5.0


def test_every_status_is_one_of_design():
    cases = [assess(claim(1.0), value(1.0)), assess(claim(1.0), None),
             assess(claim(1.0, kind="hardware", diagnosis="x"), None)]
    assert all(e["status"] in STATUSES for e in cases)


# --- comparison ---------------------------------------------------------------------------------

def test_infinity_compares_equal_to_infinity_only():
    assert within(math.inf, claim("inf"))
    assert within("inf", claim("inf"))
    assert within("inf", claim(math.inf))
    assert not within("-inf", claim("inf"))
    assert not within(1e300, claim("inf"))
    assert not within("inf", claim(1e300))
    assert assess(claim("inf"), value(float("inf")))["status"] == "reproduced"


def test_scale_and_absolute_tolerance():
    c = claim(0.3361, scale=1e-4, abs_=1e-8)
    assert within(3.3605e-5, c)        # |diff| = 5e-9 <= 1e-8
    assert not within(3.3625e-5, c)    # |diff| = 1.5e-8
    assert not within(0.3361, c)       # the printed number itself is not the value


def test_non_numbers_never_match_numbers_and_strings_match_strings():
    assert not within([1.0, 0.0], claim(1.0))
    assert not within(None, claim(1.0))
    assert not within("n/a", claim(1.0))
    assert within(" unstable ", claim("unstable"))
    assert not within("stable", claim("unstable"))


@given(v=st.floats(min_value=-1e6, max_value=1e6).filter(lambda x: abs(x) > 1e-3),
       rel=st.floats(min_value=1e-6, max_value=0.1))
def test_relative_tolerance_boundary(v, rel):
    c = claim(v, rel=rel)
    assert within(v * (1 + 0.9 * rel), c)
    assert within(v * (1 - 0.9 * rel), c)
    assert not within(v * (1 + 1.1 * rel), c)
    assert not within(v * (1 - 1.1 * rel), c)


@given(v=st.floats(min_value=-1e3, max_value=1e3), tol=st.floats(min_value=1e-6, max_value=1.0))
def test_absolute_tolerance_boundary(v, tol):
    c = claim(v, abs_=tol)
    assert within(v + 0.9 * tol, c) and within(v - 0.9 * tol, c)
    assert not within(v + 1.1 * tol, c) and not within(v - 1.1 * tol, c)


# --- settings, typo guard, order ------------------------------------------------------------

def test_settings_merge_study_and_claim():
    s = {"horizon": {"value": 10.0, "reason": "study"}, "dt": {"value": 1e-3, "reason": "grid"}}
    c = claim(1.0, settings={"horizon": {"value": 20.0, "reason": "claim says"}})
    e = assess(c, value(1.0, settings=s))
    assert e["settings"]["horizon"] == {"value": 20.0, "reason": "claim says"}
    assert e["settings"]["dt"]["value"] == 1e-3


def test_study_value_without_claim_is_an_error():
    claims = [claim(1.0, cid="a")]
    with pytest.raises(ClaimsError, match=r"'b' \(study ch7/x\)"):
        claim_entries(claims, {"a": ("ch7/x", value(1.0)), "b": ("ch7/x", value(2.0))})


def test_claims_keep_claims_file_order():
    claims = [claim(1.0, cid=c) for c in ("z", "a", "m")]
    entries = claim_entries(claims, {"a": ("s", value(1.0)), "z": ("s", value(1.0))})
    assert [e["id"] for e in entries] == ["z", "a", "m"]
    assert summary(document(entries, [], {}))["missing_claims"] == ["m"]


# --- artifacts -------------------------------------------------------------------------------

CAT = parse(
    "kind\tid\tchapter\tclass\tcaption\n"
    "Table\t7.1\t7\tcomputed\tIndices\n"
    "Figure\t7.1\t7\tdiagram\tBlock diagram\n"
    "Figure\t7.2\t7\tphoto\tSet-up\n"
    "Figure\t7.3\t7\tcomputed\tResponses\n"
    "Table\t7.2\t7\thardware-measurement\tMeasured\n",
    "test",
)


def test_artifact_statuses():
    arts = artifact_entries(
        CAT,
        {"Table 7.1": {"status": "regenerated", "reason": ""},
         "Table 7.2": {"status": "simulated-counterpart", "reason": "simulation of the rig"}},
        {"Table 7.1": ["tables/table-7.1.tex", "tables/table-7.1.csv"],
         "Figure 7.3": ["figures/figure-7.3.svg"]},
    )
    by = {a["id"]: a for a in arts}
    assert [a["id"] for a in arts] == ["Table 7.1", "Figure 7.1", "Figure 7.2", "Figure 7.3",
                                       "Table 7.2"]
    assert by["Table 7.1"] == {"id": "Table 7.1", "kind": "table", "class": "computed",
                               "status": "regenerated", "reason": "",
                               "files": ["tables/table-7.1.csv", "tables/table-7.1.tex"]}
    assert (by["Figure 7.1"]["status"], by["Figure 7.1"]["reason"]) == ("not-regenerable",
                                                                         "diagram")
    assert by["Figure 7.2"]["reason"] == "photograph"
    assert by["Figure 7.3"]["status"] == "missing" and "declares no status" in \
        by["Figure 7.3"]["reason"]
    assert by["Table 7.2"]["status"] == "simulated-counterpart"


# --- canonical text ----------------------------------------------------------------------------

def test_dumps_is_canonical_and_rejects_nan():
    doc = document([assess(claim(0.1), value(0.1 + 0.2))], [], {"git": "x", "versions": {}})
    text = dumps(doc)
    assert text == dumps(json.loads(text))
    assert "0.30000000000000004" in text  # repr precision
    assert list(json.loads(text)) == ["artifacts", "claims", "provenance", "schema"]
    assert set(json.loads(text)["claims"][0]) >= {"id", "artifact", "printed", "regenerated",
                                                  "corrected", "status", "basis", "diagnosis",
                                                  "settings", "group", "group_status"}
    with pytest.raises(ValueError):
        dumps({"x": math.nan})


# --- basis, verdicts, groups (issue 11) ----------------------------------------------------------

def _values(**recs):
    return {cid: ("ch7/x", rec) for cid, rec in recs.items()}


def test_every_entry_records_its_basis_and_the_status_keeps_its_meaning():
    for basis in ("computed", "as-printed-formula", "fitted", "by-construction", "input"):
        note = "Q chosen" if basis in ("fitted", "by-construction") else ""
        e = assess(claim(2.0, basis=basis, basis_note=note), value(2.0))
        assert e["status"] == "reproduced" and e["basis"] == basis and e["basis_note"] == note


def test_only_computed_agreement_counts_as_reproduced():
    claims = [claim(1.0, cid="a/1"), claim(1.0, cid="b/1", basis="input"),
              claim(1.0, cid="c/1", basis="fitted", basis_note="Q"),
              claim(1.0, cid="d/1", basis="by-construction", basis_note="Kd1"),
              claim(1.0, cid="e/1", basis="as-printed-formula"),
              claim(1.0, cid="f/1", basis="as-printed-formula", diagnosis="wrong formula")]
    entries = claim_entries(claims, _values(**{
        "a/1": value(1.0), "b/1": value(1.0), "c/1": value(1.0), "d/1": value(1.0),
        "e/1": value(1.0, downstream=True, note="thesis arithmetic"), "f/1": value(3.0)}))
    assert [verdict(e) for e in entries] == [
        "reproduced", "reproduced (input echo)", "reproduced (fitted)",
        "reproduced (by construction)", "reproduced-downstream (as-printed formula)",
        "differs-diagnosed"]
    s = summary(document(entries, [], {}))
    assert s["claims"] == {"differs-diagnosed": 1, "reproduced": 4, "reproduced-downstream": 1}
    assert s["reproduced_by_computation"] == 1
    assert list(s["verdicts"]) == [v for v in VERDICTS if v in s["verdicts"]]  # display order
    assert s["verdicts"]["reproduced (fitted)"] == 1
    assert s["bases"] == {"computed": {"reproduced": 1}, "as-printed-formula": {
        "reproduced-downstream": 1, "differs-diagnosed": 1}, "fitted": {"reproduced": 1},
        "by-construction": {"reproduced": 1}, "input": {"reproduced": 1}}


def test_study_declared_basis_must_agree_with_the_claims_file():
    with pytest.raises(ClaimsError, match="basis 'computed' in the claims file, but study "
                                          "ch7/x declares 'input'"):
        claim_entries([claim(1.0)], _values(c=value(1.0, basis="input")))
    # a study that declares bases answers for all its values: undeclared ones are computed
    claims = [claim(1.0, cid="a", basis="input"), claim(1.0, cid="b", basis="fitted",
                                                         basis_note="Q")]
    with pytest.raises(ClaimsError, match="claim 'b': basis 'fitted'.*declares 'computed'"):
        claim_entries(claims, _values(a=value(1.0, basis="input"), b=value(1.0)))
    # a study that declares nothing leaves the basis to the claims file
    e = claim_entries(claims, _values(a=value(1.0), b=value(1.0)))
    assert [x["basis"] for x in e] == ["input", "fitted"]
    with pytest.raises(ValueError, match="unknown basis"):
        value(1.0, basis="echo")


def test_group_verdict_catches_a_coincidence():
    """T4.2/ex2/ZN/ref: IAE within 1 % while its sibling indices are 16-53 % off."""
    ids = ("T/ZN/ref/ISE", "T/ZN/ref/IAE", "T/ZN/ref/ITSE")
    claims = [claim(1.0, cid=i, rel=0.01, quantity="index", diagnosis="unstated setup")
              for i in ids] + [claim(1.0, cid="T/LQR/ref/ISE", rel=0.01, quantity="index")]
    entries = claim_entries(claims, _values(**{
        ids[0]: value(1.3), ids[1]: value(1.009), ids[2]: value(0.5),
        "T/LQR/ref/ISE": value(1.0)}))
    by = {e["id"]: e for e in entries}
    assert by[ids[1]]["status"] == "reproduced" and by[ids[1]]["group"] == "T/ZN/ref"
    assert by[ids[1]]["group_status"] == "differs-diagnosed"
    assert verdict(by[ids[1]]) == "reproduced (group differs)"
    assert verdict(by["T/LQR/ref/ISE"]) == "reproduced"
    s = summary(document(entries, [], {}))
    assert s["group_differs"] == [ids[1]] and s["reproduced_by_computation"] == 1


def test_groups_default_by_quantity_and_can_be_declared():
    # values held to their printed digits are their own group (a typo in one printed gain does
    # not make its sibling a coincidence); a declared group joins claims of one computation
    claims = [claim(1.0, cid="D/Kp", quantity="rounded"), claim(1.0, cid="D/Ki", quantity="rounded",
                                                              diagnosis="typo"),
              claim(1.0, cid="E/Kp", quantity="rounded", group="E"),
              claim(1.0, cid="E/Ki", quantity="rounded", group="E", diagnosis="off"),
              claim(1.0, cid="H/x", kind="hardware", diagnosis="rig", group="E")]
    entries = claim_entries(claims, _values(**{"D/Kp": value(1.0), "D/Ki": value(2.0),
                                               "E/Kp": value(1.0), "E/Ki": value(2.0)}))
    by = {e["id"]: e for e in entries}
    assert by["D/Kp"]["group"] == "D/Kp" and verdict(by["D/Kp"]) == "reproduced"
    assert verdict(by["E/Kp"]) == "reproduced (group differs)"
    assert by["H/x"]["group_status"] == "differs-diagnosed"  # not a member that counts


@pytest.mark.parametrize("statuses, want", [
    ([], "not-reproducible"),
    (["reproduced", "reproduced"], "reproduced"),
    (["reproduced", "reproduced-downstream"], "reproduced-downstream"),
    (["reproduced", "not-reproducible"], "not-reproducible"),
    (["reproduced", "differs-diagnosed", "not-reproducible"], "differs-diagnosed"),
    (["differs-diagnosed", "differs-undiagnosed"], "differs-undiagnosed"),
])
def test_group_status(statuses, want):
    assert group_status(statuses) == want


def test_summary_of_an_old_ledger_without_basis():
    """ledger.json files written before the basis field: every claim counts as computed."""
    doc = {"claims": [{"id": "a", "status": "reproduced"}, {"id": "b", "status": "reproduced"}],
           "artifacts": []}
    s = summary(doc)
    assert s["reproduced_by_computation"] == 2 and s["bases"] == {"computed": {"reproduced": 2}}


def test_ledger_and_build_commands_report_computed_apart(tmp_path):
    """``pidkit ledger`` (text, --json, --basis) and the ``pidkit build`` summary: reproduced by
    computation apart from the other bases and from reproduced claims whose group differs."""
    import argparse

    from reports.commands import build as build_cmd
    from reports.commands import ledger as ledger_cmd

    claims = [claim(1.0, cid="a/1"), claim(1.0, cid="b/1", basis="input"),
              claim(1.0, cid="g/ISE", quantity="index", rel=0.01),
              claim(1.0, cid="g/IAE", quantity="index", rel=0.01, diagnosis="setup")]
    entries = claim_entries(claims, _values(**{"a/1": value(1.0), "b/1": value(1.0),
                                               "g/ISE": value(1.0), "g/IAE": value(2.0)}))
    doc = document(entries, [], {"chapters": ["ch7"], "partial": False})
    (tmp_path / "report").mkdir()
    (tmp_path / "report" / "ledger.json").write_text(dumps(doc), encoding="utf-8")

    def args(**kw):
        return argparse.Namespace(**({"status": None, "basis": None, "out": str(tmp_path)} | kw))

    r = ledger_cmd.run(args())
    assert r["counts"] == {"differs-diagnosed": 1, "reproduced": 3}
    assert r["reproduced_by_computation"] == 1 and r["group_differs"] == ["g/ISE"]
    assert r["verdicts"] == {"reproduced": 1, "reproduced (group differs)": 1,
                             "reproduced (input echo)": 1, "differs-diagnosed": 1}
    assert r["bases"] == {"computed": {"reproduced": 2, "differs-diagnosed": 1},
                          "input": {"reproduced": 1}}
    text = ledger_cmd.format_text(r)
    rows = {line.split()[0]: line for line in text.splitlines()[1:5]}
    assert rows["b/1"].endswith("reproduced (input echo)")
    assert rows["g/ISE"].endswith("reproduced (group differs)")
    assert "reproduced by computation: 1" in text
    only = ledger_cmd.run(args(basis=["input"]))
    assert [c["id"] for c in only["claims"]] == ["b/1"] and only["counts"] == r["counts"]
    both = ledger_cmd.run(args(status=["reproduced"], basis=["computed"]))
    assert [c["id"] for c in both["claims"]] == ["a/1", "g/ISE"]

    s = summary(doc)
    out = build_cmd.format_text({"report": "R", "chapters": ["ch7"], "partial": False, **s,
                                 "crashed": [], "studies": 1, "cache_hits": 0,
                                 "cache_misses": 1, "wall_time": 0.1})
    assert ("claims (4): differs-diagnosed 1, reproduced 1, reproduced (group differs) 1, "
            "reproduced (input echo) 1") in out
    assert "reproduced by computation 1; claims by basis: computed 3, input 1" in out
    assert "reproduced while their group differs (1): g/ISE" in out


def test_a_declaring_study_agrees_with_the_claims_file():
    """The project's own declarations: ch5/qrawcp declares by-construction (Kd1), inputs and the
    as-printed (5.174)-(5.178); the claims file must say the same of every one of its values."""
    import copy

    from reports.claims import CLAIMS_DIR, load_file
    from reports.studies import ch5_qrawcp

    f = ch5_qrawcp.qrawcp_cips
    out = f(copy.deepcopy(f.spec.settings))
    claims = [c for c in load_file(CLAIMS_DIR / "ch5.toml") if c.id in out.values]
    assert len(claims) == len(out.values)
    entries = claim_entries(claims, {cid: (f.spec.key, rec) for cid, rec in out.values.items()})
    by = {e["id"]: e for e in entries}
    assert by["Eq5.178/Kd1"]["basis"] == "by-construction"
    assert verdict(by["Eq5.178/Kd1"]) == "reproduced (by construction)"
    assert by["Eq5.178/Kp1"]["basis"] == "as-printed-formula"
