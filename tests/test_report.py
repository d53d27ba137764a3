"""The real report: Chapters 2-3, 4, 5 and 6 built into temporary folders (not fakes).

Checks the promises of the foundation and robust-analysis issues: every table and figure of the
built chapters in the catalogue has a status, every claim that is not reproduced is diagnosed or
marked undiagnosed, no claim is missing a regenerated value, the key design chains reproduce,
and a cached and an uncached build give byte-identical ledger and tables.

Each build is a module fixture; its tests carry ``xdist_group("report-<fixture>")`` so that under
``pytest -n`` (``--dist loadgroup``) every build is made once, on one worker, and the four builds
spread over the workers.  The builds start from the cache of the run's one cold build of the
whole report (``conftest.thesis_cache``/``seeded_build``): the studies are computed once per run,
the pages, tables and ledger are written by each build; the cached-and-uncached test compares a
chapter's cold build with it.  All of it is ``slow`` (not in ``make test-fast``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reports import catalogue, pipeline

pytestmark = pytest.mark.slow

OK_CLAIM = {"reproduced", "reproduced-downstream", "differs-diagnosed", "differs-undiagnosed",
            "not-reproducible"}
OK_ARTIFACT = {"regenerated", "simulated-counterpart", "rendered-input", "rule-table",
               "not-regenerable"}


def _build(tmp_path_factory, seeded_build, chapters):
    out = tmp_path_factory.mktemp("build-" + "-".join(chapters))
    res = seeded_build(out, chapters=list(chapters))
    ledger = json.loads((out / "report" / "ledger.json").read_text())
    return out, res, ledger, chapters


@pytest.fixture(scope="module")
def built(tmp_path_factory, seeded_build):
    """Chapters 2 and 3 (the foundation issue)."""
    return _build(tmp_path_factory, seeded_build, ("ch2", "ch3"))


@pytest.fixture(scope="module")
def built_ch5(tmp_path_factory, seeded_build):
    """Chapter 5 (the robust-analysis issue)."""
    return _build(tmp_path_factory, seeded_build, ("ch5",))


@pytest.fixture(scope="module")
def built_ch4(tmp_path_factory, seeded_build):
    """Chapter 4 (the adaptive-policy issue, Chapter 4 part)."""
    return _build(tmp_path_factory, seeded_build, ("ch4",))


@pytest.fixture(scope="module")
def built_ch6(tmp_path_factory, seeded_build):
    """Chapter 6 (the load-frequency-control issue)."""
    return _build(tmp_path_factory, seeded_build, ("ch6",))


def on(fixture: str):
    """The xdist group of the tests that use the build ``fixture`` (see the module docstring)."""
    return pytest.mark.xdist_group(f"report-{fixture}")


BUILDS = pytest.mark.parametrize("which", [
    pytest.param(f, marks=on(f)) for f in ("built", "built_ch4", "built_ch5", "built_ch6")])


@BUILDS
def test_no_study_crashed(which, request):
    _, res, _, _ = request.getfixturevalue(which)
    assert res.crashed == []


@BUILDS
def test_every_catalogue_artifact_has_a_status(which, request):
    _, _, ledger, chapters = request.getfixturevalue(which)
    wanted = {e.id for e in catalogue.load() if f"ch{e.chapter}" in chapters}
    have = {a["id"]: a for a in ledger["artifacts"]}
    assert wanted <= set(have), sorted(wanted - set(have))
    bad = {i: have[i]["status"] for i in wanted if have[i]["status"] not in OK_ARTIFACT}
    assert bad == {}
    for a in ledger["artifacts"]:
        if a["status"] in ("regenerated", "rule-table", "rendered-input"):
            assert a["files"], a["id"]


@BUILDS
def test_every_claim_has_a_value_status_and_diagnosis(which, request):
    _, _, ledger, chapters = request.getfixturevalue(which)
    claims = ledger["claims"]
    assert len(claims) > (30 if chapters == ("ch4",) else 300)
    for c in claims:
        assert c["status"] in OK_CLAIM, c["id"]
        if c["status"] not in ("reproduced", "differs-undiagnosed"):
            assert c["diagnosis"].strip(), c["id"]
        if c["status"] != "not-reproducible":
            assert c["regenerated"] is not None, c["id"]
        if c["corrected"] is not None:
            assert c["diagnosis"].strip(), c["id"]


KEY_REPRODUCED = (
    # the twelve Example 2 LQR-PID numbers
    [f"S3.3/ex2/lqrpid_x{m}/{g}" for m in (2, 4, 6) for g in ("lam", "Kp", "Ki", "Kd")]
    # Example 1 regenerates from the printed gains (downstream) with the recorded conventions
    + [f"T3.1/ex1/proposed/{c}/{n}" for c in ("ref", "dist") for n in ("ISE", "IAE", "ITAE")]
)


@on("built")
def test_key_claims_reproduce(built):
    _, _, ledger, _ = built
    status = {c["id"]: c["status"] for c in ledger["claims"]}
    missing = [i for i in KEY_REPRODUCED if i not in status]
    assert missing == []
    bad = {i: status[i] for i in KEY_REPRODUCED
           if status[i] not in ("reproduced", "reproduced-downstream")}
    assert bad == {}


#: cells of the QRAWCP rows that differ for a stated reason: the printed ||S||inf (1.2293) is a
#: coarse-grid maximum; the true peak of |S(jw)| is 1.22968 (test_margins checks the method).
KNOWN_DIFFERENCES = {"T3.5/QRAWCP/S"}


@on("built")
def test_solar_tracker_chain_and_qrawcp_rows_reproduce(built):
    """The solar-tracker design chain and the QRAWCP rows of Tables 3.4-3.7 (issue 'done')."""
    _, _, ledger, _ = built
    claims = {c["id"]: c for c in ledger["claims"]}
    chain = [i for i in claims if i.startswith("S3.4/")]
    rows = [i for i in claims if i.split("/")[0] in ("T3.4", "T3.5", "T3.6", "T3.7")
            and "/qrawcp/" in i.lower()]
    assert len(chain) >= 15 and len(rows) >= 30
    bad = {i: claims[i]["status"] for i in chain + rows
           if claims[i]["status"] not in ("reproduced", "reproduced-downstream")
           and claims[i]["corrected"] is None}
    assert set(bad) == KNOWN_DIFFERENCES
    assert all(claims[i]["status"] == "differs-diagnosed" for i in KNOWN_DIFFERENCES)


def _files(report: Path) -> dict[str, bytes]:
    keep = [report / "ledger.json", *sorted((report / "tables").glob("*"))]
    return {p.name: p.read_bytes() for p in keep}


@on("built")
def test_cached_and_uncached_builds_are_byte_identical(built, tmp_path):
    out, _, _, _ = built
    first = _files(out / "report")
    warm = pipeline.build(chapters=["ch2", "ch3"], out=out, jobs=1)
    assert warm.cache_misses == 0
    assert _files(out / "report") == first
    cold = pipeline.build(chapters=["ch2", "ch3"], out=tmp_path, jobs=2, use_cache=False)
    assert cold.cache_hits == 0
    assert _files(tmp_path / "report") == first


#: Table 5.6 cells that differ for a stated reason: two printing slips ("4367 x 10^4" for 4367,
#: 784.4 for 784.48); every other cell regenerates with the stated +-10 % perturbation.
TABLE_5_6_SLIPS = 2


@on("built_ch5")
def test_table_5_6_regenerates_with_its_perturbation_stated(built_ch5):
    _, _, ledger, _ = built_ch5
    cells = [c for c in ledger["claims"] if c["id"].startswith("T5.6/")]
    assert len(cells) > 150
    differ = [c for c in cells if c["status"] != "reproduced"]
    assert len(differ) == TABLE_5_6_SLIPS
    assert all(c["status"] == "differs-diagnosed" for c in differ)
    # the perturbation size is a recorded setting of every cell
    assert all(any("perturb" in k or "frac" in k for k in c["settings"]) for c in cells)


@on("built_ch6")
def test_lfc_gains_and_worst_case_polynomial_reproduce(built_ch6):
    """ERRATA: the non-reheat gains follow from the nominal plant (the inverse search finds the
    Q), and the non-reheat worst-case G3 regenerates exactly (and is itself not Hurwitz)."""
    _, _, ledger, _ = built_ch6
    status = {c["id"]: c["status"] for c in ledger["claims"]}
    ids = [f"S6.4.1.1/gains/{g}" for g in ("Kp", "Ki", "Kd")]
    ids += [i for i in status if i.startswith("S6.4.1.2/case1/G3/")]
    assert len(ids) >= 7
    assert {i: status[i] for i in ids if status[i] != "reproduced"} == {}


@pytest.mark.parametrize("which, ids", [
    pytest.param("built", ("Table B.1",), marks=on("built")),
    pytest.param("built_ch6", ("Table C.1", "Table C.2"), marks=on("built_ch6"))])
def test_appendix_tables_are_in_the_ledger(which, ids, request):
    """Tables B.1 (ch3's RIPS study) and C.1, C.2 (ch6's New England study) are appendix
    artifacts declared by chapter studies (one case per build, so each runs beside its build)."""
    have = {a["id"]: a["status"] for a in request.getfixturevalue(which)[2]["artifacts"]}
    assert all(have.get(i) == "rendered-input" for i in ids), have
