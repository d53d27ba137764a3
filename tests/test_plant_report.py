"""``pidkit plant report FILE --out DIR`` (reports/plant_report.py): the example plant files
report; the report's files, ledger (one entry per cross-check, ``expected`` from the independent
computation) and determinism (two runs give byte-identical ledger.json, tables and figures);
bad input and output folders as one line, a foreign ``DIR/report`` never replaced.

The SBL grids are coarser than the command's (61 and 41 points instead of 121 and 81) to keep
the suite fast; the code path is the same."""

from __future__ import annotations

import csv
import errno
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from numeric import plant_analysis as pa
from reports import cli, ledger, pipeline
from reports import plant_report as pr

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
DC = EXAMPLES / "dc_motor.toml"

FIGURES = {"figures/step-responses.svg", "figures/sbl-region.svg",
           "figures/routh-bounds-1-j.svg", "figures/kharitonov-value-set.svg",
           "figures/box-check.svg", "figures/adaptive-run.svg"}
TABLES = {f"tables/{n}.{ext}" for n in ("parameters", "designs", "routh-bounds",
                                        "coefficient-box", "adaptive-run-results",
                                        "cross-checks") for ext in ("csv", "tex")}
PAGES = {"index.html", "ledger.html", "ledger.json", "analysis.json", "plant.toml", "style.css"}


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """Caches and generated code in a temporary folder, coarse SBL grids."""
    root = tmp_path_factory.mktemp("plant-report")
    mp = pytest.MonkeyPatch()
    mp.setenv("PIDKIT_CACHE_DIR", str(root / "cache"))
    mp.setenv("PIDKIT_GEN_DIR", str(root / "gen"))
    mp.setattr(pa, "SBL_RESOLUTION", 61)
    mp.setattr(pa, "COMMON_RESOLUTION", 41)
    yield root
    mp.undo()


def _csv(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.reader(fh))


def run(argv, capsys):
    status = cli.main(["plant", "report", *argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def dc(env):
    """The DC-motor report three times: cold, from the analysis and figure caches (another
    folder), and ``--no-cache`` (replacing the first)."""
    a = pr.build_report(DC, env / "dc1")
    b = pr.build_report(DC, env / "dc2")
    a_files = {p: (env / "dc1" / "report" / p).read_bytes() for p in a["files"]}
    c = pr.build_report(DC, env / "dc1", use_cache=False)
    return {"root": env, "cold": a, "warm": b, "nocache": c, "cold_bytes": a_files}


def test_dc_motor_report_files(dc):
    a = dc["cold"]
    assert set(a["files"]) == PAGES | FIGURES | TABLES
    assert a["differs"] == [] and a["skipped"] == []
    assert a["cross_checks"] == {"reproduced": a["n_cross_checks"]}
    assert a["analysis_cached"] is False and dc["warm"]["analysis_cached"] is True
    assert dc["warm"]["figure_cache_hits"] == 0  # its own DIR/cache
    report = Path(a["report"])
    assert report == dc["root"] / "dc1" / "report"
    html = (report / "index.html").read_text(encoding="utf-8")
    for f in FIGURES | {t for t in TABLES if t.endswith(".csv")}:
        assert f'"{f}"' in html, f
    for f in FIGURES:
        svg = (report / f).read_text(encoding="utf-8")
        assert svg.startswith("<?xml") and svg.rstrip().endswith("</svg>")
    assert "DC motor, position" in html and "pidkit plant report" in html
    assert (report / "plant.toml").read_bytes() == DC.read_bytes()
    assert not list((dc["root"] / "dc1").glob(".report-*"))  # no temporary folder left


def test_dc_motor_ledger(dc):
    report = Path(dc["cold"]["report"])
    doc = json.loads((report / "ledger.json").read_text(encoding="utf-8"))
    analysis = json.loads((report / "analysis.json").read_text(encoding="utf-8"))
    assert doc["schema"] == ledger.SCHEMA and doc["kind"] == "plant"
    assert doc["provenance"]["kind"] == "plant"
    assert doc["provenance"]["plant"]["name"] == "DC motor, position"
    assert "timings" not in analysis and "cached" not in analysis
    checks = analysis["cross_checks"]
    entries = doc["claims"]
    assert [e["id"] for e in entries[:len(checks)]] == [c["id"] for c in checks]
    for e, c in zip(entries, checks, strict=False):
        assert e["expected"] == c["numeric"] and e["regenerated"] == c["symbolic"]
        assert e["printed"] is None and e["basis"] == "computed"
        assert e["status"] == ("reproduced" if c["agree"] else "differs-undiagnosed")
        assert e["study"] == "plant analyse"
    own = {e["id"] for e in entries[len(checks):]}
    assert own == {"report/bounds/J/sweep", "report/kharitonov/zero-exclusion",
                   "report/adaptive/fixed-sum", "report/sbl/candidate"}
    assert all(e["status"] == "reproduced" for e in entries)
    arts = {a["id"]: a for a in doc["artifacts"]}
    assert {a["status"] for a in arts.values()} == {"regenerated"}
    assert arts["Step responses"]["files"] == ["figures/step-responses.svg"]
    assert ledger.summary(doc)["reproduced_by_computation"] == len(entries)
    html = (report / "ledger.html").read_text(encoding="utf-8")
    assert html.count('data-status="reproduced"') == len(entries)


def test_report_is_deterministic(dc):
    """Cold, cached and --no-cache runs give the same bytes (ledger, tables, figures, the
    analysis and the pages)."""
    warm = Path(dc["warm"]["report"])
    nocache = Path(dc["nocache"]["report"])
    for name, data in dc["cold_bytes"].items():
        assert (warm / name).read_bytes() == data, name
        assert (nocache / name).read_bytes() == data, name


def test_designs_and_adaptive_run(dc):
    report = Path(dc["cold"]["report"])
    rows = _csv(report / "tables" / "designs.csv")
    assert rows[0][:4] == ["Design", "Kp", "Ki", "Kd"]
    assert [r[0] for r in rows[1:]] == ["QRAWCP PID", "SBL candidate"]
    assert [r[5] for r in rows[1:]] == ["stable", "stable"]
    runs = _csv(report / "tables" / "adaptive-run-results.csv")
    assert [r[0].split(",")[0] for r in runs[1:]] == [
        "fixed sum (alpha = 0)", "raw law", "modified policy"]
    assert runs[1][1] == "yes"  # the fixed sum is bounded
    assert float(runs[1][2]) > 0  # its ISE


@pytest.mark.parametrize("name", ["ball_beam", "maglev", "mass_spring_damper"])
def test_examples_report(env, capsys, name):
    status, out, err = run([str(EXAMPLES / f"{name}.toml"), "--out", str(env / name), "--json"],
                           capsys)
    assert status == 0, err
    j = json.loads(out)
    assert j["differs"] == [] and j["n_cross_checks"] >= 20
    assert {"Step responses", "SBL region", "Kharitonov value set", "Box check",
            "Adaptive run"} <= set(j["figures"])
    assert any(f.startswith("Routh bounds") for f in j["figures"])
    assert (env / name / "report" / "index.html").is_file()
    status, out, err = run([str(EXAMPLES / f"{name}.toml"), "--out", str(env / name)], capsys)
    assert status == 0 and out.startswith(f"report: {env / name}/report/index.html")
    assert f"cross-checks ({j['n_cross_checks']}): reproduced {j['n_cross_checks']}" in out


# --------------------------------------------------------------------------------------------
# small plants (fast)

CONTROLLER = """\
name = "<b>Fixed & PID</b>"
[plant]
num = "2"
den = "(s + 1)*(s + 3)"
[controller]
Kp = 4.0
Ki = 2.0
Kd = 0.5
"""

ORDER1 = """\
[plant]
num = "1"
den = "T*s + 1"
[parameters]
T = { nominal = 1.0, interval = [0.5, 2.0] }
[analysis]
bounds = ["T"]
"""


def test_controller_plant_without_box(env, tmp_path, capsys):
    f = tmp_path / "fixed.toml"
    f.write_text(CONTROLLER, encoding="utf-8")
    status, out, err = run([str(f), "--out", str(tmp_path / "o"), "--json"], capsys)
    assert status == 0, err
    j = json.loads(out)
    assert j["differs"] == []
    assert {s["id"] for s in j["skipped"]} == {"Kharitonov value set", "Box check"}
    assert all("no uncertain parameter" in s["reason"] for s in j["skipped"])
    report = tmp_path / "o" / "report"
    rows = _csv(report / "tables" / "designs.csv")
    assert [r[0] for r in rows[1:]] == ["[controller] PID",
                                                   "QRAWCP PID (default options)",
                                                   "SBL candidate"]
    html = (report / "index.html").read_text(encoding="utf-8")
    assert "&lt;b&gt;Fixed &amp; PID&lt;/b&gt;" in html and "<b>Fixed" not in html
    doc = json.loads((report / "ledger.json").read_text())
    skipped = [a for a in doc["artifacts"] if a["status"] == "not-regenerable"]
    assert {a["id"] for a in skipped} == {"Kharitonov value set", "Box check"}


def test_a_failed_design_still_reports(env, tmp_path, capsys):
    f = tmp_path / "first.toml"
    f.write_text(ORDER1, encoding="utf-8")
    status, out, err = run([str(f), "--out", str(tmp_path / "o"), "--json"], capsys)
    assert status == 0
    assert "no controller: the QRAWCP design failed" in err
    j = json.loads(out)
    assert j["figures"] == [] and "Step responses" in {s["id"] for s in j["skipped"]}
    assert j["n_cross_checks"] == 1  # the adaptive law's check needs no controller
    html = (tmp_path / "o" / "report" / "index.html").read_text(encoding="utf-8")
    assert "No QRAWCP design for these options" in html


# --------------------------------------------------------------------------------------------
# errors


def test_bad_input_is_one_line(tmp_path, capsys):
    out_dir = tmp_path / "never"
    status, out, err = run([str(tmp_path / "missing.toml"), "--out", str(out_dir)], capsys)
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "missing.toml: file not found" in err and not out_dir.exists()
    bad = tmp_path / "bad.toml"
    bad.write_text('[plant]\nnum = "K"\nden = "s + 1"\n', encoding="utf-8")
    status, _, err = run([str(bad), "--out", str(out_dir)], capsys)
    assert status == 2 and "plant.num: unknown name 'K'" in err and not out_dir.exists()
    status, _, err = run([str(DC)], capsys)
    assert status == 2 and "--out" in err and err.count("\n") == 1
    status, _, err = run([str(DC), "--out", ""], capsys)
    assert status == 2 and "the folder name is empty" in err
    a_file = tmp_path / "file"
    a_file.write_text("x")
    status, _, err = run([str(DC), "--out", str(a_file)], capsys)
    assert status == 2 and "not a directory" in err


@pytest.mark.parametrize("content", ["user", "thesis"])
def test_a_foreign_report_folder_is_never_replaced(tmp_path, capsys, content):
    report = tmp_path / "out" / "report"
    report.mkdir(parents=True)
    if content == "user":
        (report / "notes.txt").write_text("mine")
    else:
        (report / "ledger.json").write_text(json.dumps({"schema": 1, "claims": []}))
    before = sorted(p.name for p in report.iterdir())
    status, out, err = run([str(DC), "--out", str(tmp_path / "out")], capsys)
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "holds something other than a pidkit plant report" in err
    assert sorted(p.name for p in report.iterdir()) == before


def test_an_unwritable_report_keeps_the_old_one(dc, tmp_path, capsys, monkeypatch):
    """An output error while moving the report into place is one line (exit 2), and the
    previous plant report stays whole."""
    build = dc["root"] / "dc2"
    before = (build / "report" / "ledger.json").read_bytes()

    def refuse(tmp, folder):
        raise PermissionError(errno.EACCES, "Permission denied", str(folder / "report"))

    monkeypatch.setattr(pipeline, "swap_in", refuse)
    status, out, err = run([str(DC), "--out", str(build)], capsys)
    assert status == 2 and out == ""
    assert err.strip() == f"pidkit: error: cannot write the report to {build}: permission denied"
    assert (build / "report" / "ledger.json").read_bytes() == before
    assert not list(build.glob(".report-tmp-*"))


# --------------------------------------------------------------------------------------------
# pieces


def test_a_disagreeing_check_is_an_undiagnosed_difference():
    check = pa.CrossCheck("x/y", 1.0, 2.0, "1e-9 relative", False, "what").to_json()
    e = pr.entry(check, "plant analyse")
    assert e["status"] == "differs-undiagnosed" == e["group_status"]
    assert e["printed"] is None and e["expected"] == 2.0 and e["regenerated"] == 1.0
    doc = ledger.document([e, pr.entry({**check, "agree": True}, "plant report")], [], {})
    s = ledger.summary(doc)
    assert s["claims"] == {"differs-undiagnosed": 1, "reproduced": 1}
    assert s["undiagnosed"] == ["x/y"] and s["missing_claims"] == []


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(1e-3, 1e3),
       st.floats(1e-3, 1e3), st.booleans())
def test_centroid_of_a_rectangle_is_its_centre(x0, y0, w, h, clockwise):
    ring = np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h], [x0, y0]])
    if clockwise:
        ring = ring[::-1]
    cx, cy, area = pr._centroid(ring)
    assert math.isclose(cx, x0 + w / 2, rel_tol=1e-9, abs_tol=1e-9 * (abs(x0) + w))
    assert math.isclose(cy, y0 + h / 2, rel_tol=1e-9, abs_tol=1e-9 * (abs(y0) + h))
    assert math.isclose(abs(area), w * h, rel_tol=1e-6)


def test_centroid_of_a_triangle_and_the_candidate():
    ring = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 6.0], [0.0, 0.0]])
    cx, cy, area = pr._centroid(ring)
    assert (cx, cy, area) == pytest.approx((1.0, 2.0, 9.0))
    # 1/(s+1)^3 at Kd = 0: the centroid of a triangle inside the stable region is returned as
    # it is
    sbl = {"kd": 0.0, "design": {"Kp": 0.5, "Ki": 0.2},
           "nominal": {"regions": [{"polygon": [[0.0, 0.1], [1.0, 0.1], [0.0, 0.5],
                                                [0.0, 0.1]], "clipped": False}]}}
    from numeric.sbl import is_stabilising

    assert is_stabilising([1.0], [1.0, 3.0, 3.0, 1.0], 1 / 3, 0.7 / 3, 0.0)
    cand, how = pr.sbl_candidate([1.0], [1.0, 3.0, 3.0, 1.0], sbl)
    assert cand == pytest.approx({"Kp": 1 / 3, "Ki": 0.7 / 3, "Kd": 0.0})
    assert "polygon holding the design" in how
    # a polygon whose centroid is unstable: moved towards the (stable) design
    sbl["nominal"]["regions"][0]["polygon"] = [[0.0, 0.1], [40.0, 0.1], [0.0, 60.0],
                                               [0.0, 0.1]]
    assert not is_stabilising([1.0], [1.0, 3.0, 3.0, 1.0], 40 / 3, 60.2 / 3, 0.0)
    cand, how = pr.sbl_candidate([1.0], [1.0, 3.0, 3.0, 1.0], sbl)
    assert cand is not None and "moved" in how
    assert is_stabilising([1.0], [1.0, 3.0, 3.0, 1.0], cand["Kp"], cand["Ki"], 0.0)
