"""Claims files: loading, defaults, validation errors that name the file and the claim."""

from __future__ import annotations

import math

import pytest

from derive.errors import InputError
from reports.claims import (
    ClaimsError,
    as_number,
    claim_files,
    load_chapters,
    load_file,
    same_tolerance,
)

GOOD = """
[defaults]
tolerance = {rel = 0.005}

[[claim]]
id = "T7.1/a/ISE"
artifact = "Table 7.1"
printed = 0.3361
scale = 1e-4
settings = {horizon = {value = 20.0, reason = "not printed; responses settle by 10 s"}}

[[claim]]
id = "T7.1/a/GM"
artifact = "Table 7.1"
printed = "inf"
tolerance = {abs = 0.01}

[[claim]]
id = "T7.8/hw"
artifact = "Table 7.8"
printed = 12
kind = "hardware"
diagnosis = "measured on the rig"
note = "from the lab notebook"
"""


def write(tmp_path, text, name="ch7.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_loads_with_defaults_scale_and_kinds(tmp_path):
    claims = load_file(write(tmp_path, GOOD))
    assert [c.id for c in claims] == ["T7.1/a/ISE", "T7.1/a/GM", "T7.8/hw"]
    ise, gm, hw = claims
    assert ise.chapter == "ch7"
    assert ise.tolerance == {"rel": 0.005}
    assert ise.value == pytest.approx(0.3361e-4, rel=1e-15)
    assert ise.settings["horizon"]["value"] == 20.0
    assert gm.tolerance == {"abs": 0.01}
    assert gm.value == math.inf
    assert hw.kind == "hardware" and not hw.computable and hw.diagnosis == "measured on the rig"
    assert ise.kind == "computed" and ise.computable


@pytest.mark.parametrize(
    "body, fragment",
    [
        ('[[claim]]\nid = "x"\nartifact = "Table 1"\nprinted = 1\n'
         '[[claim]]\nid = "x"\nartifact = "Table 1"\nprinted = 2\n', "duplicate id"),
        ('[[claim]]\nid = "x"\nprinted = 1\n', "missing required key 'artifact'"),
        ('[[claim]]\nid = "x"\nartifact = "Table 1"\n', "missing required key 'printed'"),
        ('[[claim]]\nartifact = "Table 1"\nprinted = 1\n', "non-empty string id"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\ndiagnoses = "typo"\n',
         "unknown key(s) diagnoses"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\ntolerance = {rell = 1}\n',
         "tolerance must be"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\ntolerance = {rel = -1}\n',
         "finite number >= 0"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\nkind = "measured"\n', "kind must be"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\nkind = "hardware"\n',
         "needs a diagnosis"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\nscale = 0\n', "scale must be"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = true\n', "printed must be"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\nsettings = {h = {value = 1}}\n',
         "must be {value = ..., reason = ...}"),
        ('[[claim]]\nid = "x"\nartifact = "T"\nprinted = 1\n'
         'settings = {h = {value = 1, reason = " "}}\n', "needs a one-line reason"),
    ],
)
def test_invalid_claims_name_file_and_claim(tmp_path, body, fragment):
    text = "[defaults]\ntolerance = {rel = 0.01}\n" + body
    path = write(tmp_path, text)
    with pytest.raises(ClaimsError) as err:
        load_file(path)
    msg = str(err.value)
    assert fragment in msg
    assert str(path) in msg
    assert "\n" not in msg
    assert isinstance(err.value, InputError)


def test_claim_named_in_error(tmp_path):
    path = write(tmp_path, '[[claim]]\nid = "T9/x"\nartifact = "T"\nprinted = 1\n')
    with pytest.raises(ClaimsError, match=r"claim 'T9/x': no tolerance"):
        load_file(path)


def test_invalid_toml_and_unknown_tables(tmp_path):
    with pytest.raises(ClaimsError, match="invalid TOML"):
        load_file(write(tmp_path, "[[claim]\nid = 1"))
    with pytest.raises(ClaimsError, match="unknown table"):
        load_file(write(tmp_path, "[claims]\nx = 1\n"))
    with pytest.raises(ClaimsError,
                       match="only basis, kind, quantity, scale, tolerance may have defaults"):
        load_file(write(tmp_path, "[defaults]\ndiagnosis = 'x'\n"))


def test_load_chapters_orders_by_chapter_and_rejects_cross_file_duplicates(tmp_path):
    write(tmp_path, GOOD, "ch7.toml")
    write(tmp_path, '[[claim]]\nid = "c8"\nartifact = "T"\nprinted = 1\n'
          'tolerance = {rel = 0.1}\n', "ch8.toml")
    write(tmp_path, GOOD, "_ch7_staging.toml")  # not named after a chapter: ignored
    assert set(claim_files(tmp_path)) == {"ch7", "ch8"}
    ids = [c.id for c in load_chapters(["ch8", "ch7"], tmp_path)]
    assert ids == ["c8", "T7.1/a/ISE", "T7.1/a/GM", "T7.8/hw"]  # order of the request
    assert [c.id for c in load_chapters(["ch9"], tmp_path)] == []
    write(tmp_path, '[[claim]]\nid = "c8"\nartifact = "T"\nprinted = 1\n'
          'tolerance = {rel = 0.1}\n', "ch9.toml")
    with pytest.raises(ClaimsError, match="id also used in"):
        load_chapters(["ch8", "ch9"], tmp_path)


# --- basis, tolerance policy, groups ------------------------------------------------------------

POLICY = """
[defaults]
basis = "computed"

[[claim]]
id = "T7.2/a/ISE"
artifact = "Table 7.2"
printed = 0.3361
quantity = "index"

[[claim]]
id = "T7.2/a/IAE"
artifact = "Table 7.2"
printed = 0.13
quantity = "rounded"
decimals = 3
basis = "input"

[[claim]]
id = "T7.2/gain"
artifact = "Table 7.2"
printed = 2.5
quantity = "rounded"
tolerance = {rel = 1e-4}
tolerance_reason = "tighter: the design is exact"
basis = "fitted"
basis_note = "Q chosen to match"
group = "T7.2/design"
"""


def test_policy_tolerance_basis_and_group(tmp_path):
    ise, iae, gain = load_file(write(tmp_path, POLICY))
    assert ise.tolerance == {"abs": pytest.approx(5e-5, rel=1e-5), "rel": 0.01}
    assert ise.basis == "computed" and ise.group_id == "T7.2/a"   # an index row is grouped
    assert iae.tolerance == {"abs": pytest.approx(5e-4, rel=1e-5)}  # 0.130: three decimals
    assert iae.basis == "input" and iae.group_id == "T7.2/a/IAE"    # a rounded value is not
    assert gain.tolerance == {"rel": 1e-4} and gain.policy["abs"] == pytest.approx(0.05, rel=1e-5)
    assert gain.basis == "fitted" and gain.basis_note == "Q chosen to match"
    assert gain.group_id == "T7.2/design"


def test_policy_kinds():
    from reports.claims import half_unit, policy_tolerance, printed_decimals

    assert [printed_decimals(x) for x in (0.3361, 2621.8, 2, 1.5857e7, 0.0, "inf", "x")] == \
        [4, 1, 0, -3, 0, None, None]
    assert half_unit(0.13) == pytest.approx(0.005 * (1 - 1e-6), rel=1e-12)
    assert abs(0.13 - 0.125) > half_unit(0.13)  # an exact tie (1/8 printed 0.13) is not accepted
    assert abs(790.9 - 790.9492) < half_unit(790.9)  # 790.949 rounds to 790.9
    assert policy_tolerance("exact", 2.5) == {"rel": 1e-9}
    assert policy_tolerance("exact", 0) == {"abs": 1e-12}
    assert policy_tolerance("exact", "inf") == {"abs": 0.0}
    assert policy_tolerance("propagated", 12.5) == {"abs": pytest.approx(0.05, rel=1e-5),
                                                   "rel": 5e-4}
    assert policy_tolerance("figure", 3.0, scale=1e-4)["abs"] == pytest.approx(0.5e-4, rel=1e-5)
    with pytest.raises(ValueError):
        policy_tolerance("guess", 1.0)


@pytest.mark.parametrize(
    "body, fragment",
    [
        ('printed = 1.5\nquantity = "rounded"\ntolerance = {rel = 0.05}\n', "departs from the"),
        ('printed = 1.5\nquantity = "rounded"\ntolerance_reason = "x"\n',
         "tolerance_reason without"),
        ('printed = 1.5\nquantity = "rounded"\ntolerance = {abs = 0.05}\n'
         'tolerance_reason = "x"\n', "the tolerance is the policy's"),
        ('printed = 1.5\nquantity = "exactly"\n', "quantity must be"),
        ('printed = 1.5\nquantity = "rounded"\nbasis = "echo"\n', "basis must be"),
        ('printed = 1.5\nquantity = "rounded"\nbasis = "fitted"\n', "needs a basis_note"),
        ('printed = 1.5\nquantity = "rounded"\nbasis = "by-construction"\n', "needs a basis_note"),
        ('printed = 1.5\nquantity = "rounded"\ndecimals = 0\n', "decimals = 0 but"),
        ('printed = 1.5\ndecimals = 2\ntolerance = {rel = 0.1}\n', "needs a quantity"),
        ('printed = 1.5\nquantity = "rounded"\ngroup = " "\n', "group must be"),
        ('printed = 1.5\nquantity = "exact"\ndecimals = 2\n', "means nothing for an exact"),
        ('printed = 1.5\n', "no tolerance"),
    ],
)
def test_policy_errors(tmp_path, body, fragment):
    path = write(tmp_path, '[[claim]]\nid = "x"\nartifact = "T"\n' + body)
    with pytest.raises(ClaimsError, match=fragment):
        load_file(path)


# --- hygiene of the project's claims files ----------------------------------------------------

def _raw_files():
    import tomllib

    return {ch: tomllib.loads(p.read_text(encoding="utf-8")) for ch, p in claim_files().items()}


def test_every_claim_of_the_project_declares_its_basis():
    from reports.claims import BASES

    for ch, data in _raw_files().items():
        default = data.get("defaults", {}).get("basis")
        for c in data["claim"]:
            basis = c.get("basis", default)
            assert basis in BASES, (ch, c["id"], "no basis (claim or [defaults])")


def test_every_computable_claim_follows_the_tolerance_policy():
    """A quantity on every computable claim (its tolerance is derived from it; a claim whose
    tolerance departs gives its reason: the loader enforces that) and no tolerance looser than
    the index policy's 1 % without a reason."""
    claims = load_chapters(list(claim_files()))
    assert len(claims) > 1500
    for c in claims:
        if not c.computable:
            continue
        assert c.quantity is not None, c.id
        x = as_number(c.printed)
        value = c.printed if x is None else x * c.scale
        assert same_tolerance(c.tolerance, c.policy, value) != bool(c.tolerance_reason), c.id
        if x is not None and math.isfinite(x) and x != 0:
            width = max(c.tolerance.get("abs", 0.0), c.tolerance.get("rel", 0.0) * abs(x) * c.scale)
            loosest = 0.05 if c.quantity == "figure" else 0.01
            assert width <= max(loosest * abs(x) * c.scale, c.policy.get("abs", 0.0)) * (1 + 1e-9) \
                or c.tolerance_reason, (c.id, c.tolerance)


def test_fitted_and_by_construction_claims_say_which_parameter():
    for c in load_chapters(list(claim_files())):
        if c.basis in ("fitted", "by-construction"):
            assert len(c.basis_note) > 20, c.id


def test_the_issue_11_bases():
    """The bases issue 11 names (echoes, fitted Q, by-construction Kd1, as-printed S3.4)."""
    claims = {c.id: c for c in load_chapters(list(claim_files()))}
    for cid in ("TB.1/Rm", "T3.2/Ra", "T5.1/Mc", "T5.5/M/nominal", "T6.7/G3/H", "S6.4.2/w0",
                "S6.4.2/load", "E4.15/zero", "E4.37/b0"):
        assert claims[cid].basis == "input", cid
    for cid in ("S6.4.1.1/gains/Kp", "S6.4.1.1/gains/Ki", "S6.4.1.1/gains/Kd"):
        assert claims[cid].basis == "fitted" and "Q = diag(100, 100, 1000)" in \
            claims[cid].basis_note, cid
    assert claims["Eq5.178/Kd1"].basis == "by-construction"
    for cid in ("S3.4/Kp", "S3.4/Ki", "S3.4/Kd", "S3.4/lambda4", "Eq3.54/ex1/Kp",
                "Eq3.145/d1", "Eq3.146/A43"):
        assert claims[cid].basis == "as-printed-formula", cid
    for cid in ("Eq2.20/Ki", "Eq2.31/Ki"):  # derivation checks: the printed formula is wrong
        assert claims[cid].printed == "true" and claims[cid].diagnosis, cid


def test_no_test_asserts_reproduced_for_a_fitted_or_by_construction_claim():
    """A test that asserts 'reproduced' for a claim whose agreement is guaranteed cannot fail;
    assert the basis and the value instead."""
    import re
    from pathlib import Path

    guarded = {c.id for c in load_chapters(list(claim_files()))
               if c.basis in ("fitted", "by-construction")}
    here = Path(__file__).resolve().parent
    quoted = re.compile(r"[\"']([^\"']+)[\"']")
    for path in sorted(here.glob("test_*.py")):
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            strings = set(quoted.findall(line))
            if not strings & {"reproduced", "reproduced-downstream"}:
                continue  # a qualified verdict ("reproduced (fitted)") is what they should say
            ids = strings & guarded
            assert not ids, f"{path.name}:{n} asserts a status for {sorted(ids)}"
