"""The pipeline end to end on fake studies and claims in tmp_path: statuses, cache, atomic swap.

The fake studies are module-level functions (picklable, for ``jobs > 1``) registered in a fake
registry passed to :func:`reports.pipeline.build`; the fake source tree ``root`` keeps the cache
keys independent of the real repository (other helpers edit it while these tests run).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from derive.errors import InputError
from reports import catalogue, content, pipeline, render
from reports.claims import ClaimsError
from reports.study import StudyOutput, StudySpec, setting

CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\n"
    "Table\t7.1\t7\tcomputed\tPerformance indices\n"
    "Figure\t7.1\t7\tcomputed\tStep responses\n"
    "Figure\t7.2\t7\tdiagram\tBlock diagram\n"
    "Figure\t7.3\t7\tphoto\tSet-up\n"
    "Table\t7.2\t7\tcomputed\tNobody regenerates this\n"
    "Table\t8.1\t8\tcomputed\tOther chapter\n",
    "test-catalogue",
)

CH7 = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "c/reproduced"
artifact = "Table 7.1"
printed = 0.5

[[claim]]
id = "c/downstream"
artifact = "Table 7.1"
printed = 2.0
diagnosis = "follows from the printed gains"

[[claim]]
id = "c/diagnosed"
artifact = "Table 7.1"
printed = 1.0
diagnosis = "the thesis used a different horizon"

[[claim]]
id = "c/undiagnosed"
artifact = "Table 7.1"
printed = 1.0

[[claim]]
id = "c/hardware"
artifact = "Table 7.1"
printed = 7.0
kind = "hardware"
diagnosis = "measured on the rig"

[[claim]]
id = "c/none"
artifact = "Table 7.1"
printed = 1e17
diagnosis = "cannot come from a stable linear loop"

[[claim]]
id = "c/missing"
artifact = "Table 7.1"
printed = 3.0

[[claim]]
id = "c/inf"
artifact = "Table 7.1"
printed = "inf"

[[claim]]
id = "c/corrected"
artifact = "Eq. 7.4"
printed = 4.0
diagnosis = "(7.4) uses a1 where a2 belongs"

[[claim]]
id = "c/scaled"
artifact = "Table 7.1"
printed = 0.3361
scale = 1e-4
"""

CH8 = """
[[claim]]
id = "c8/a"
artifact = "Table 8.1"
printed = 1.0
tolerance = {abs = 1e-9}
"""

SETTINGS = {"horizon": setting(10.0, "not printed; the responses settle by 5 s")}


def study_alpha(settings):
    out = StudyOutput()
    h = settings["horizon"]["value"]
    out.value("c/reproduced", 0.5 + 1e-4 * h / 10.0, settings={"horizon": settings["horizon"]})
    out.value("c/downstream", 2.0, downstream=True)
    out.value("c/diagnosed", 1.5)
    out.value("c/undiagnosed", 3.0)
    out.value("c/inf", float("inf"))
    out.value("c/scaled", 3.36042e-5)
    out.table("Table 7.1", "Indices <b>escaped</b>", ["Case", "ISE", "extra"], [
        ["proposed", {"claim": "c/reproduced"}, {"value": 0.25}],
        ["scaled", {"claim": "c/scaled"}, 3],
        ["missing", {"claim": "c/missing"}, "—"],
    ], notes="notes & more")
    t = [0.0, 0.5, 1.0, 1.5, 2.0]
    out.figure("Figure 7.1", "Step responses", [
        {"title": "(a)", "xlabel": "t (s)", "ylabel": "y",
         "series": [{"label": "proposed", "x": t, "y": [0, 0.6, 0.9, 1.0, 1.0], "style": "-"},
                    {"label": "LQR", "x": t, "y": [0, 0.4, 0.7, 0.9, 1.0], "style": "--"}]},
    ])
    out.artifact("Table 7.1", "regenerated")
    out.artifact("Figure 7.1", "regenerated")
    out.section("Derivation", content.p("K", content.sub("p"), " = ", content.em("formula")))
    return out


def study_beta(settings):
    out = StudyOutput()
    out.value("c/none", None, note="the loop is stable; 1e17 cannot be an index")
    out.value("c/corrected", 4.0, corrected=5.0)
    out.value("c/hardware", 6.9, note="simulated counterpart")
    return out


def study_ch8(settings):
    out = StudyOutput()
    out.value("c8/a", 1.0)
    return out


def study_typo(settings):
    out = StudyOutput()
    out.value("c/reproducedd", 0.5)
    return out


def study_crash(settings):
    raise RuntimeError("solver diverged")


def spec(chapter, name, func, settings=None):
    return StudySpec(chapter, name, f"Study {name}", func, dict(settings or {}), __name__)


def registry(*extra):
    reg = {
        "ch7": [spec("ch7", "alpha", study_alpha, SETTINGS), spec("ch7", "beta", study_beta)],
        "ch8": [spec("ch8", "gamma", study_ch8)],
    }
    for s in extra:
        reg.setdefault(s.chapter, []).append(s)
    return reg


@pytest.fixture
def project(tmp_path):
    claims = tmp_path / "claims"
    claims.mkdir()
    (claims / "ch7.toml").write_text(CH7, encoding="utf-8")
    (claims / "ch8.toml").write_text(CH8, encoding="utf-8")
    root = tmp_path / "src"
    (root / "derive").mkdir(parents=True)
    (root / "derive" / "a.py").write_text("x = 1\n", encoding="utf-8")
    return {"registry": registry(), "claims_dir": claims, "catalogue": CATALOGUE, "root": root,
            "out": tmp_path / "build"}


def tree(path: Path) -> dict[str, bytes]:
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


def ledger_of(project) -> dict:
    return json.loads((project["out"] / "report" / "ledger.json").read_text(encoding="utf-8"))


# --- statuses and files ------------------------------------------------------------------------

def test_build_assigns_each_status_and_lists_defects(project):
    result = pipeline.build(**project)
    doc = ledger_of(project)
    status = {c["id"]: c["status"] for c in doc["claims"]}
    assert status == {
        "c/reproduced": "reproduced",
        "c/downstream": "reproduced-downstream",
        "c/diagnosed": "differs-diagnosed",
        "c/undiagnosed": "differs-undiagnosed",
        "c/hardware": "not-reproducible",
        "c/none": "not-reproducible",
        "c/missing": "differs-undiagnosed",
        "c/inf": "reproduced",
        "c/corrected": "reproduced",
        "c/scaled": "reproduced",
        "c8/a": "reproduced",
    }
    assert [c["id"] for c in doc["claims"]][:3] == ["c/reproduced", "c/downstream", "c/diagnosed"]
    by = {c["id"]: c for c in doc["claims"]}
    assert by["c/missing"]["regenerated"] is None
    assert by["c/corrected"]["corrected"] == 5.0
    assert by["c/inf"]["regenerated"] == "inf"
    assert by["c/reproduced"]["settings"]["horizon"]["value"] == 10.0
    assert by["c/hardware"]["regenerated"] == 6.9
    for c in doc["claims"]:  # the before-stop honesty rule
        if c["status"] not in ("reproduced", "differs-undiagnosed"):
            assert c["diagnosis"].strip(), c["id"]
    assert result.summary["missing_claims"] == ["c/missing"]
    assert result.summary["missing_artifacts"] == ["Table 7.2", "Table 8.1"]
    assert result.crashed == [] and result.partial is False
    arts = {a["id"]: a for a in doc["artifacts"]}
    assert arts["Table 7.1"]["files"] == ["tables/table-7.1.csv", "tables/table-7.1.tex"]
    assert arts["Figure 7.1"]["files"] == ["figures/figure-7.1.svg"]
    assert arts["Figure 7.2"]["status"] == "not-regenerable"
    assert arts["Figure 7.3"]["reason"] == "photograph"
    assert doc["schema"] == 1 and doc["provenance"]["chapters"] == ["ch7", "ch8"]
    assert set(doc["provenance"]["versions"]) >= {"python", "numpy", "scipy", "sympy", "control",
                                                   "matplotlib"}
    files = tree(project["out"] / "report")
    for f in ("index.html", "ch7.html", "ch8.html", "ledger.html", "provenance.html",
              "style.css", "ledger.json", "tables/table-7.1.csv", "tables/table-7.1.tex",
              "figures/figure-7.1.svg"):
        assert f in files, f


def test_pages_escape_text_and_render_sections(project):
    pipeline.build(**project)
    report = project["out"] / "report"
    ch7 = (report / "ch7.html").read_text(encoding="utf-8")
    assert "Indices &lt;b&gt;escaped&lt;/b&gt;" in ch7
    assert "notes &amp; more" in ch7
    assert "<p>K<sub>p</sub> = <em>formula</em></p>" in ch7
    assert '<img src="figures/figure-7.1.svg"' in ch7
    assert "st-differs-undiagnosed" in ch7  # the missing claim's cell
    ledger_html = (report / "ledger.html").read_text(encoding="utf-8")
    ledger_data = (report / "ledger-data.js").read_text(encoding="utf-8")  # the rows, as data
    assert 'id="status-filter"' in ledger_html and '"differs-diagnosed"' in ledger_data
    assert "the thesis used a different horizon" in ledger_data
    prov = (report / "provenance.html").read_text(encoding="utf-8")
    doc = ledger_of(project)
    for key, s in doc["provenance"]["studies"].items():
        assert key in prov and s["cache_key"] in prov


def test_table_csv_and_tex_put_printed_beside_regenerated(project):
    pipeline.build(**project)
    text = (project["out"] / "report" / "tables" / "table-7.1.csv").read_text(encoding="utf-8")
    lines = text.splitlines()
    assert lines[0] == "Case,ISE printed,ISE regenerated,ISE status,extra"
    assert lines[1] == "proposed,0.5,0.5001,reproduced,0.25"
    # in the units as printed: 3.36042e-5 / 1e-4
    assert lines[2].startswith("scaled,0.3361,0.336042") and lines[2].endswith(",reproduced,3")
    assert lines[3] == "missing,3.0,,differs-undiagnosed,—"
    tex = (project["out"] / "report" / "tables" / "table-7.1.tex").read_text(encoding="utf-8")
    assert r"\begin{tabular}{lllll}" in tex and r"notes \& more" in tex
    assert "Indices <b>escaped</b>" in tex


def test_study_value_without_claim_is_an_error_and_keeps_the_report(project):
    pipeline.build(**project)
    before = tree(project["out"] / "report")
    project["registry"] = registry(spec("ch7", "typo", study_typo))
    with pytest.raises(ClaimsError, match="c/reproducedd"):
        pipeline.build(**project)
    assert tree(project["out"] / "report") == before


def test_crashed_study_is_reported_and_its_claims_missing(project):
    project["registry"] = {"ch8": [spec("ch8", "gamma", study_crash)]}
    project["chapters"] = ["ch8"]
    result = pipeline.build(**project)
    assert result.crashed == [{"study": "ch8/gamma", "error": "RuntimeError: solver diverged"}]
    assert result.summary["missing_claims"] == ["c8/a"]
    page = (project["out"] / "report" / "ch8.html").read_text(encoding="utf-8")
    assert "solver diverged" in page
    assert ledger_of(project)["provenance"]["studies"]["ch8/gamma"]["status"] == "crashed"


def test_only_builds_the_chapter_and_says_so(project):
    pipeline.build(**project)
    result = pipeline.build(chapters=["ch8"], **project)
    doc = ledger_of(project)
    assert result.partial and result.chapters == ["ch8"]
    assert [c["id"] for c in doc["claims"]] == ["c8/a"]
    assert [a["id"] for a in doc["artifacts"]] == ["Table 8.1"]
    assert doc["provenance"]["partial"] is True
    index = (project["out"] / "report" / "index.html").read_text(encoding="utf-8")
    assert "Partial build" in index
    assert not (project["out"] / "report" / "ch7.html").exists()  # replaced, not merged


def test_unknown_chapter_is_an_input_error(project):
    with pytest.raises(InputError, match=r"unknown chapter 'ch99' \(known: ch7, ch8\)"):
        pipeline.build(chapters=["ch99"], **project)


# --- cache -------------------------------------------------------------------------------------

def test_cached_and_uncached_builds_are_byte_identical(project):
    cold = pipeline.build(**project)
    assert (cold.cache_hits, cold.cache_misses) == (0, 3)
    first = tree(project["out"] / "report")
    warm = pipeline.build(**project)
    assert (warm.cache_hits, warm.cache_misses) == (3, 0)
    assert warm.figure_cache_hits == 1
    assert tree(project["out"] / "report") == first
    fresh = pipeline.build(use_cache=False, **project)
    assert fresh.cache_hits == 0
    assert tree(project["out"] / "report") == first


def test_parallel_build_is_byte_identical_to_serial(project, tmp_path):
    pipeline.build(**project)
    serial = tree(project["out"] / "report")
    project["out"] = tmp_path / "build-parallel"
    pipeline.build(jobs=2, **project)
    assert tree(project["out"] / "report") == serial


def test_parallel_build_reports_a_crash_in_a_worker(project):
    local = spec("ch8", "local", lambda settings: StudyOutput())  # not picklable: in-process
    project["registry"] = registry(spec("ch8", "boom", study_crash), local)
    result = pipeline.build(jobs=2, **project)
    assert result.crashed == [{"study": "ch8/boom", "error": "RuntimeError: solver diverged"}]
    assert "ch8/local" in ledger_of(project)["provenance"]["studies"]
    assert {c["id"]: c["status"] for c in ledger_of(project)["claims"]}["c8/a"] == "reproduced"


def test_corrupt_or_tampered_cache_entries_are_recomputed(project):
    pipeline.build(**project)
    first = tree(project["out"] / "report")
    doc = ledger_of(project)
    keys = [s["cache_key"] for s in doc["provenance"]["studies"].values()]
    cache = project["out"] / "cache"
    (cache / f"{keys[0]}.json").write_text("{not json", encoding="utf-8")
    entry = json.loads((cache / f"{keys[1]}.json").read_text(encoding="utf-8"))
    entry["payload"]["values"]["c/none"]["regenerated"] = 1e17  # sha256 no longer matches
    (cache / f"{keys[1]}.json").write_text(json.dumps(entry), encoding="utf-8")
    (cache / f"{keys[2]}.json").unlink()
    result = pipeline.build(**project)
    assert (result.cache_hits, result.cache_misses) == (0, 3)
    assert tree(project["out"] / "report") == first
    assert [w.split(" ")[2] for w in result.warnings] == [  # one line each; absent: silent
        str(cache / f"{keys[0]}.json"), str(cache / f"{keys[1]}.json")]
    assert "not valid JSON" in result.warnings[0] and "hash" in result.warnings[1]
    rewritten = json.loads((cache / f"{keys[1]}.json").read_text(encoding="utf-8"))
    assert rewritten["payload"]["values"]["c/none"]["regenerated"] is None


def test_cache_key_follows_settings_and_sources(project):
    pipeline.build(**project)
    key0 = ledger_of(project)["provenance"]["studies"]["ch7/alpha"]["cache_key"]
    (project["root"] / "derive" / "a.py").write_text("x = 2\n", encoding="utf-8")
    result = pipeline.build(**project)
    assert result.cache_misses == 3
    key1 = ledger_of(project)["provenance"]["studies"]["ch7/alpha"]["cache_key"]
    project["registry"]["ch7"][0] = spec("ch7", "alpha", study_alpha,
                                         {"horizon": setting(20.0, "longer")})
    pipeline.build(**project)
    doc = ledger_of(project)
    key2 = doc["provenance"]["studies"]["ch7/alpha"]["cache_key"]
    assert len({key0, key1, key2}) == 3
    assert {c["id"]: c for c in doc["claims"]}["c/reproduced"]["regenerated"] == 0.5002


# --- atomic report -----------------------------------------------------------------------------

def test_interrupted_build_keeps_the_previous_report(project, monkeypatch):
    pipeline.build(**project)
    before = tree(project["out"] / "report")

    def broken(dest, **kw):
        (dest / "index.html").write_text("half a page", encoding="utf-8")
        raise KeyboardInterrupt

    monkeypatch.setattr(render, "write_pages", broken)
    with pytest.raises(KeyboardInterrupt):  # a build with work to do (an identical rebuild
        pipeline.build(use_cache=False, **project)  # leaves the report as it is)
    assert tree(project["out"] / "report") == before
    leftovers = [p.name for p in project["out"].iterdir() if p.name.startswith(".report-")]
    assert leftovers == []


def test_report_lost_between_renames_is_restored(project, monkeypatch):
    pipeline.build(**project)
    before = tree(project["out"] / "report")
    build = project["out"]
    (build / "report").rename(build / ".report-old-abc123")  # killed after the first rename
    (build / ".report-tmp-stale").mkdir()
    (build / ".report-tmp-stale" / "index.html").write_text("stale", encoding="utf-8")
    monkeypatch.setattr(render, "write_pages", lambda dest, **kw: 1 / 0)
    with pytest.raises(ZeroDivisionError):  # restored first, then a build with work to do
        pipeline.build(use_cache=False, **project)
    assert tree(build / "report") == before
    assert sorted(p.name for p in build.iterdir() if p.name.startswith(".report-")) == []


# --- paths and the embedded catalogue ----------------------------------------------------------

def test_build_dir_env_override(monkeypatch, tmp_path):
    monkeypatch.setenv("PIDKIT_BUILD_DIR", str(tmp_path / "b"))
    assert pipeline.build_dir() == tmp_path / "b"
    assert pipeline.build_dir(tmp_path / "c") == tmp_path / "c"
    monkeypatch.delenv("PIDKIT_BUILD_DIR")
    assert pipeline.build_dir() == pipeline.repo_root() / "build"
    assert (pipeline.repo_root() / "pyproject.toml").is_file()


def test_read_ledger_without_build(tmp_path):
    with pytest.raises(InputError, match="no build found"):
        pipeline.read_ledger(tmp_path)


SHARED_CATALOGUE = Path(__file__).resolve().parents[2] / "shared" / "thesis" / "catalogue.tsv"


def test_embedded_catalogue_matches_the_shared_one():
    entries = catalogue.load()
    assert len(entries) > 100 and entries[0].id == "Figure 2.1"
    assert {e.cls for e in entries} <= set(catalogue.CLASSES)
    if not SHARED_CATALOGUE.is_file():
        pytest.skip("the shared catalogue is not beside this clone")
    assert catalogue.load(SHARED_CATALOGUE) == entries


def test_slug_names_files_as_the_brief_says():
    assert render.slug("Table 3.1") == "table-3.1"
    assert render.slug("Figure 2.4") == "figure-2.4"
    assert render.figure_file("Figure 3.1") == "figures/figure-3.1.svg"


def test_ledger_lists_appendix_artifacts_declared_by_chapter_studies():
    """Appendix tables (chB, chC) are declared by chapter studies (the RIPS data of Table B.1 by
    ch3): listed when declared in a partial build, always in a full build."""
    from reports import catalogue
    from reports.pipeline import _ledger_entries

    entries = catalogue.load()
    ids = lambda es: {e.id for e in es}  # noqa: E731
    part = ids(_ledger_entries(entries, ["ch3"], True, {"Table B.1": {}}))
    assert "Table B.1" in part and "Figure B.1" not in part and "Table C.1" not in part
    assert "Table 3.1" in part and "Table 5.1" not in part
    full = ids(_ledger_entries(entries, ["ch3"], False, {}))
    assert {"Table B.1", "Figure B.1", "Table C.1", "Table C.2"} <= full


def test_parts_of_a_table_count_as_its_files():
    """A study may split a catalogue table ("Table 6.6 area 1", "Table 6.6 area 2"): the parts'
    files are the artifact's files; ids that are not catalogue ids stay their own."""
    from types import SimpleNamespace

    from reports.render import planned_files

    run = SimpleNamespace(output={"tables": [{"id": "Table 6.6 area 1"}, {"id": "Table 6.6 area 2"},
                                             {"id": "S3.6 LQR-PID"}],
                                  "figures": [{"id": "Figure B.1"}]})
    files = planned_files([run])
    assert len(files["Table 6.6"]) == len(files["Table 6.6 area 1"]) * 2 > 0
    assert "S3.6 LQR-PID" in files and "S3.6" not in files
    assert files["Figure B.1"]
